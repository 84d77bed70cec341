"""Quickstart: the data of the paper's Fig. 1 from Python.

Lateral creep force on the leading wheelset, same track (ERRI B176 low irregularity,
seed 1), 30 m/s, 20 s, under the four adhesion conditions dry, wet, low and very low —
the runs of `just fig1` (``adhesion-cli simulate --condition C --speed 30 --duration 20
--seed 1``), here through ``adhesion.simulate``. Plots with matplotlib if it is
installed (saved next to this file as quickstart-fig1.png), otherwise prints a summary.

    python -m venv v && v/bin/pip install ./crates/adhesion-py
    v/bin/python examples/python/quickstart.py
"""

import pathlib

import numpy as np

import adhesion

CONDITIONS = ["dry", "wet", "low", "very-low"]
COLUMN = "ws1_creep_force_lat_true_n"  # lateral creep force, leading wheelset [N]

vehicle = adhesion.Vehicle.mk3()
runs = {
    c: adhesion.simulate(vehicle, condition=c, speed_mps=30.0, duration_s=20.0, seed=1)
    for c in CONDITIONS
}

# The same track under each condition: the creep force shrinks as adhesion falls.
print(f"{'condition':<10} {'rms [kN]':>9} {'peak [kN]':>10}   (5-15 s, {COLUMN})")
for c, run in runs.items():
    window = (run["time_s"] >= 5.0) & (run["time_s"] <= 15.0)
    f_kn = run[COLUMN][window] * 1e-3
    print(f"{c:<10} {np.sqrt(np.mean(f_kn**2)):9.3f} {np.max(np.abs(f_kn)):10.3f}")

# The estimator sees only the sensors: estimate the same force on the dry run.
est = adhesion.Estimator(vehicle, lag_s=0.3).run(runs["dry"])
truth = runs["dry"]["ws1_force_lat_true_n"]
settled = runs["dry"]["time_s"] >= 2.0
r2 = adhesion.r_squared(truth[settled], est["ws1_force_lat_est_n"][settled])
print(f"estimated ws1 lateral force on dry rail (0.3 s smoother): R² = {r2:.3f}")

try:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError:
    print("(matplotlib not installed: no plot; pip install matplotlib for one)")
else:
    fig, ax = plt.subplots(figsize=(10, 4))
    for c, run in runs.items():
        ax.plot(run["time_s"], run[COLUMN] * 1e-3, label=c, lw=0.8)
    ax.set_xlim(5.0, 15.0)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("lateral creep force, ws1 [kN]")
    ax.set_title("Lateral creep force, leading wheelset, 30 m/s, same track (seed 1)")
    ax.legend()
    out = pathlib.Path(__file__).with_name("quickstart-fig1.png")
    fig.savefig(out, dpi=120, bbox_inches="tight")
    print(f"plot written to {out}")
