#!/usr/bin/env python3
"""Overhead of the Python package over the Rust loop (issue #18: < 5 % on a 60 s run).

Times ``adhesion.simulate(duration_s=60)`` and ``adhesion.run_chain(duration_s=60,
condition="dry")`` from Python against the same library calls timed from Rust
(``cargo bench -p adhesion-py --bench overhead``), in alternating rounds so that both see
the same machine load; prints the medians and the overhead. Run it with the Python that
has the package installed (a release build: ``pip install ./crates/adhesion-py``):

    v/bin/python tools/python-overhead.py [--rounds 5] [--runs 3]
"""

import argparse
import json
import pathlib
import statistics
import subprocess
import time

import adhesion

ROOT = pathlib.Path(__file__).resolve().parents[1]

CALLS = {
    "simulate": lambda: adhesion.simulate(duration_s=60.0),
    "run_chain": lambda: adhesion.run_chain(duration_s=60.0, condition="dry"),
}


def rust_round(runs):
    out = subprocess.run(
        ["cargo", "bench", "-q", "-p", "adhesion-py", "--bench", "overhead", "--",
         "--runs", str(runs)],
        cwd=ROOT, check=True, capture_output=True, text=True,
    ).stdout
    return {d["case"]: d for d in map(json.loads, filter(None, out.splitlines()))}


def py_round(runs):
    res = {}
    for name, call in CALLS.items():
        call()  # warm-up, as the Rust side
        ts = []
        for _ in range(runs):
            t0 = time.perf_counter()
            call()
            ts.append(time.perf_counter() - t0)
        res[name] = ts
    return res


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--runs", type=int, default=3)
    a = ap.parse_args()
    rust = {k: [] for k in ("simulate_bare", *CALLS)}
    py = {k: [] for k in CALLS}
    for _ in range(a.rounds):
        for k, d in rust_round(a.runs).items():
            rust[k].extend(d["runs_s"])
        for k, ts in py_round(a.runs).items():
            py[k].extend(ts)
    print(f"{a.rounds} rounds x {a.runs} runs, medians (min) in ms")
    print(f"  rust simulation loop alone (no columns kept): "
          f"{1e3 * statistics.median(rust['simulate_bare']):.1f} "
          f"({1e3 * min(rust['simulate_bare']):.1f})")
    for k in CALLS:
        r, p = statistics.median(rust[k]), statistics.median(py[k])
        rm, pm = min(rust[k]), min(py[k])
        print(f"  {k:<9} rust {1e3 * r:7.1f} ({1e3 * rm:6.1f})  python {1e3 * p:7.1f} "
              f"({1e3 * pm:6.1f})  overhead {100 * (p / r - 1):+.1f} % median, "
              f"{100 * (pm / rm - 1):+.1f} % min")


if __name__ == "__main__":
    main()
