"""Independent reference for the figure tool's CSV loading.

Reads the sample CSV files under tools/figures/examples/ with Python's own csv module
and computes, for every trace that examples/sample.toml asks for (after the row
grouping, y scaling and category mapping), the number of points and the extent and sum
of x and y. The Rust test `reference_values_match_python` loads the same spec with
`adhesion_figures::load_figure_data` and compares.

Run from the repository root:  python3 tools/reference/figures/sample_series.py
Writes tools/reference/figures/sample_series.csv (Python version in its first line).
"""

import csv
import math
import platform
from pathlib import Path

HERE = Path(__file__).resolve().parent
EXAMPLES = HERE.parent.parent / "figures" / "examples"


def read(name):
    with open(EXAMPLES / name, newline="") as f:
        return list(csv.DictReader(f))


def summary(label, pts):
    xs = [p[0] for p in pts]
    ys = [p[1] for p in pts]
    return [label, len(pts), min(xs), max(xs), min(ys), max(ys), math.fsum(xs), math.fsum(ys)]


rows = []
# panel 1: creep curves grouped by condition, in order of first appearance
creep = read("creep_sample.csv")
order = []
for r in creep:
    if r["condition"] not in order:
        order.append(r["condition"])
for cond in order:
    pts = [(float(r["creepage"]), float(r["force_coefficient"])) for r in creep if r["condition"] == cond]
    rows.append(summary(cond, pts))
# panel 2: lateral force in kN
tl = read("timeline_sample.csv")
rows.append(summary("wheelset 1", [(float(r["time_s"]), float(r["ws1_force_lat_est_n"]) * 1e-3) for r in tl]))
# panel 3: adhesion label mapped to category index
cats = ["very-low", "low", "wet", "dry"]
rows.append(summary("truth", [(float(r["time_s"]), float(cats.index(r["ws1_adhesion_true"]))) for r in tl]))

with open(HERE / "sample_series.csv", "w", newline="") as f:
    f.write(f"# made by sample_series.py with Python {platform.python_version()} (csv, math.fsum)\n")
    w = csv.writer(f, lineterminator="\n")
    w.writerow(["label", "n_points", "x_min", "x_max", "y_min", "y_max", "x_sum", "y_sum"])
    for r in rows:
        w.writerow([r[0], r[1]] + [repr(v) for v in r[2:]])
