"""Writes the two small sample CSV files used by sample.toml and the tests.

creep_sample.csv: Polach-shaped creep curves (F/Q against creepage) for three
condition presets, in long format (a `condition` column), made from the closed form
F/Q = (2 mu0 / pi) [kA e / (1 + (kA e)^2) + atan(kS e)] with e = 400 s. Illustrative
numbers only, not a model result.
timeline_sample.csv: a lateral force that drops at t = 15 s when the adhesion label
switches from dry to low.

Run from this folder:  python3 make_samples.py
"""

import math

rows = ["creepage,force_coefficient,condition"]
for cond, (ka, ks, mu0) in {"dry": (1.0, 0.4, 0.55), "wet": (0.3, 0.1, 0.30), "low": (0.1, 0.03, 0.10)}.items():
    for i in range(0, 41):
        s = i * 0.0005
        eps = s * 400.0
        f = (2 * mu0 / math.pi) * (ka * eps / (1 + (ka * eps) ** 2) + math.atan(ks * eps))
        rows.append(f"{s:.4f},{f:.6f},{cond}")
open("creep_sample.csv", "w").write("\n".join(rows) + "\n")

rows = ["time_s,ws1_force_lat_est_n,ws1_adhesion_true"]
for i in range(0, 301):
    t = i * 0.1
    cond = "dry" if t < 15 else "low"
    f = 12000 * math.sin(0.8 * t) * (1.0 if t < 15 else 0.3)
    rows.append(f"{t:.1f},{f:.3f},{cond}")
open("timeline_sample.csv", "w").write("\n".join(rows) + "\n")
