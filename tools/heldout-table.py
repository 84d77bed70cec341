#!/usr/bin/env python3
"""Per-axis acceptance table of a sweep summary (docs/classify.md "Real sensors and curved track").

Usage: tools/heldout-table.py SUMMARY.csv [AXIS ...]   (default axes: route sensor_preset)

Pools the per-case confusion counts of every group: 4-class accuracy, recall per class,
low-alarm accuracy (low and very-low against dry and wet), entries into low adhesion
detected, false low alarms (a low class held >= 1 s on dry/wet) and their rate per km
of dry/wet travel. Standard library only.
"""
import csv
import sys
from collections import defaultdict

CLASSES = ["dry", "wet", "low", "very-low"]
LOW = {"low", "very-low"}


def main():
    path = sys.argv[1]
    axes = sys.argv[2:] or ["route", "sensor_preset"]
    groups = defaultdict(lambda: defaultdict(float))
    with open(path, newline="") as f:
        for row in csv.DictReader(f):
            if row.get("status", "ok") != "ok":
                continue
            g = groups[tuple(row[a] for a in axes)]
            for t in CLASSES:
                for c in CLASSES:
                    g[(t, c)] += float(row[f"n_{t}_as_{c}"])
            g["changes"] += float(row["low_alarm_changes"] or 0)
            g["detected"] += float(row["low_alarm_detected"] or 0)
            g["false"] += float(row["low_alarm_false_alarms"] or 0)
            g["km"] += float(row["low_alarm_exposure_km"] or 0)
    head = axes + ["4-class", "dry rec", "wet rec", "low rec", "very-low rec",
                   "low-alarm acc", "low entries detected", "false low alarms (per km)"]
    print("|" + "|".join(head) + "|")
    print("|" + "|".join("---" for _ in head) + "|")
    for key in sorted(groups):
        g = groups[key]
        total = sum(g[(t, c)] for t in CLASSES for c in CLASSES)
        right = sum(g[(t, t)] for t in CLASSES)
        rec = []
        for t in CLASSES:
            n = sum(g[(t, c)] for c in CLASSES)
            rec.append(f"{100 * g[(t, t)] / n:.1f} %" if n else "–")
        alarm = sum(g[(t, c)] for t in CLASSES for c in CLASSES if (t in LOW) == (c in LOW))
        rate = g["false"] / g["km"] if g["km"] else float("nan")
        cells = list(key) + [f"{100 * right / total:.1f} %"] + rec + [
            f"{100 * alarm / total:.1f} %",
            f"{g['detected']:.0f}/{g['changes']:.0f}",
            f"{g['false']:.0f} ({rate:.3f})",
        ]
        print("|" + "|".join(cells) + "|")


if __name__ == "__main__":
    main()
