#!/usr/bin/env python3
"""Checks the route-map demo (`just route-demo`) against its truth, headless, with the
Python standard library only (docs/map.md, "The demo").

Usage: tools/route-demo-check.py DIR PASSES

DIR holds passK.csv (+ .route-pass.toml, .scenario.toml sidecars) for K = 0..PASSES-1 and
map.csv, map.stretches.csv, map.alignment.csv, map.geojson from `adhesion-cli map`.

It prints, and exits non-zero when an acceptance criterion of issue #19 fails:
  * alignment: each pass's offset to the reference against the true one, and the largest
    position error over the pass (to the reference, and to the true distance in the
    route frame);
  * stretches: every true low-adhesion patch of >= 50 m found with both edges within
    +-20 m, no stretch on dry rail, the patch of the last 4 passes flagged new and the
    others not;
  * GeoJSON: the RFC 7946 structure (FeatureCollection of LineString Features with
    [lon, lat] positions in range and the properties condition, probability, passes,
    last_seen), rendered to DIR/map.svg.
It also writes DIR/truth.csv (the patches along the true distance) for the figure.
"""

import csv
import json
import sys
import tomllib

EDGE_M = 20.0
OFFSET_M = 5.0
MIN_PATCH_M = 50.0


def rows(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def main():
    d, n = sys.argv[1], int(sys.argv[2])
    failures = []
    odo, patches = [], []
    length = 0.0
    for k in range(n):
        with open(f"{d}/pass{k}.csv.route-pass.toml", "rb") as f:
            t = tomllib.load(f)
        odo.append((t["odometer_offset_m"], t["odometer_scale"]))
        with open(f"{d}/pass{k}.csv.scenario.toml", "rb") as f:
            sc = tomllib.load(f)
        patches.append([(p["start_m"], p["end_m"], p["condition"]) for p in sc["adhesion"].get("patches", [])])
        # The route length a pass covers, from its last odometer reading.
        last = rows(f"{d}/pass{k}.adhesion.csv")[-1]
        length = max(length, (float(last["distance_m"]) - odo[k][0]) / odo[k][1])

    # Alignment: d_ref = a + s d_k with the truth s = c0 / ck, a = o0 - s ok.
    al = rows(f"{d}/map.alignment.csv")
    o0, c0 = odo[0]
    print(f"alignment (reference pass 0; acceptance: offset within +-{OFFSET_M} m)")
    print(f"  {'pass':>4} {'offset_m':>9} {'true_m':>8} {'err_m':>7} {'scale':>8} {'true':>8} {'max_err_m':>9} {'route_max_err_m':>15}")
    worst = 0.0
    for k, r in enumerate(al):
        ok_, ck = odo[k]
        s_true = c0 / ck
        a_true = o0 - s_true * ok_
        a, s = float(r["offset_m"]), float(r["scale"])
        ro, rs = float(r["route_offset_m"]), float(r["route_scale"])
        err = a - a_true
        # Largest position error over the pass (true distance 0..length).
        max_err = max(abs((a + s * (ok_ + ck * x)) - (a_true + s_true * (ok_ + ck * x))) for x in (0.0, length))
        route_err = max(abs(ro + rs * (ok_ + ck * x) - x) for x in (0.0, length))
        worst = max(worst, abs(err))
        print(f"  {k:>4} {a:>9.2f} {a_true:>8.2f} {err:>7.2f} {s:>8.5f} {s_true:>8.5f} {max_err:>9.2f} {route_err:>15.2f}")
    if worst > OFFSET_M:
        failures.append(f"alignment offset error {worst:.2f} m > {OFFSET_M} m")

    # Truth along the route (true distance): patches on every pass, and those of the last 4.
    always = [p for p in patches[0] if all(p in q for q in patches)]
    late = [p for p in patches[-1] if p not in always]
    with open(f"{d}/truth.csv", "w") as f:
        f.write("distance_m,low_all_passes,low_last_passes\n")
        x = -100.0
        while x <= length + 100.0:
            a = any(s <= x < e for s, e, _ in always)
            b = any(s <= x < e for s, e, _ in late)
            f.write(f"{x},{int(a)},{int(b)}\n")
            x += 1.0

    st = rows(f"{d}/map.stretches.csv")
    print(f"stretches found: {len(st)} (acceptance: edges within +-{EDGE_M} m, none on dry rail)")
    used = set()
    for s, e, c in always + late:
        if e - s < MIN_PATCH_M:
            continue
        hit = [i for i, r in enumerate(st) if float(r["start_m"]) < e and s < float(r["end_m"])]
        want_new = (s, e, c) in late
        if not hit:
            failures.append(f"patch {s}-{e} m ({c}) not found")
            print(f"  patch {s:.0f}-{e:.0f} m {c}: NOT FOUND")
            continue
        used.update(hit)
        r = st[hit[0]]
        a, b = float(r["start_m"]), float(r["end_m"])
        ea, eb = a - s, b - e
        new = r["new"] == "true"
        print(f"  patch {s:.0f}-{e:.0f} m {c}: stretch {a:.0f}-{b:.0f} m {r['condition']} ({r['band']}), "
              f"P = {float(r['probability']):.3f}, {r['passes']} passes, edges {ea:+.0f} / {eb:+.0f} m, new = {new}"
              f"{' (split in ' + str(len(hit)) + ')' if len(hit) > 1 else ''}")
        if len(hit) > 1:
            failures.append(f"patch {s}-{e} m reported as {len(hit)} stretches")
        if abs(ea) > EDGE_M or abs(eb) > EDGE_M:
            failures.append(f"patch {s}-{e} m: edges off by {ea:+.0f} / {eb:+.0f} m")
        if new != want_new:
            failures.append(f"patch {s}-{e} m: new = {new}, should be {want_new}")
    for i, r in enumerate(st):
        if i not in used:
            failures.append(f"stretch {r['start_m']}-{r['end_m']} m on dry rail")
            print(f"  FALSE stretch {r['start_m']}-{r['end_m']} m ({r['condition']}, P = {r['probability']})")

    # GeoJSON: structure, then a headless rendering to SVG.
    with open(f"{d}/map.geojson") as f:
        g = json.load(f)
    problems = []
    if g.get("type") != "FeatureCollection" or not isinstance(g.get("features"), list):
        problems.append("not a FeatureCollection with a features array")
    lines = []
    for i, feat in enumerate(g.get("features", [])):
        geom, props = feat.get("geometry", {}), feat.get("properties", {})
        if feat.get("type") != "Feature" or geom.get("type") != "LineString":
            problems.append(f"feature {i}: not a LineString Feature")
            continue
        co = geom.get("coordinates", [])
        if len(co) < 2 or any(len(p) != 2 or not (-180 <= p[0] <= 180 and -90 <= p[1] <= 90) for p in co):
            problems.append(f"feature {i}: coordinates not >= 2 [lon, lat] positions in range")
        for key in ("condition", "probability", "passes", "last_seen"):
            if key not in props:
                problems.append(f"feature {i}: no property {key}")
        lines.append((co, props))
    if problems:
        failures.extend(f"GeoJSON: {p}" for p in problems[:5])
    colours = {"dry": "#2ca02c", "wet": "#1f77b4", "low": "#ff7f0e", "very-low": "#d62728"}
    xs = [p[0] for co, _ in lines for p in co]
    ys = [p[1] for co, _ in lines for p in co]
    if xs:
        w, h, m = 800, 800, 40
        span = max(max(xs) - min(xs), max(ys) - min(ys)) or 1.0
        px = lambda p: (m + (p[0] - min(xs)) / span * (w - 2 * m), h - m - (p[1] - min(ys)) / span * (h - 2 * m))
        svg = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}"><rect width="100%" height="100%" fill="white"/>',
               f'<text x="{m}" y="24" font-family="sans-serif" font-size="16">{g.get("name", "")}: bins by condition, stretches outlined</text>']
        for co, props in lines:
            pts = " ".join(f"{x:.1f},{y:.1f}" for x, y in map(px, co))
            stretch = props.get("kind") == "stretch"
            svg.append(f'<polyline points="{pts}" fill="none" stroke="{"black" if stretch else colours.get(props["condition"], "grey")}" '
                       f'stroke-width="{3 if stretch else 9}" stroke-opacity="{1 if stretch else 0.8}"/>')
        svg.append("</svg>")
        with open(f"{d}/map.svg", "w") as f:
            f.write("\n".join(svg) + "\n")
    print(f"GeoJSON: {len(lines)} LineString features, {'valid' if not problems else 'INVALID'}; rendered to {d}/map.svg")

    if failures:
        print("FAILED:")
        for f in failures:
            print(f"  {f}")
        sys.exit(1)
    print("all acceptance checks passed")


if __name__ == "__main__":
    main()
