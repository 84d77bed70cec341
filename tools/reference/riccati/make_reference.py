#!/usr/bin/env python3
"""Reference values for the `estimator` crate (Riccati, expm, discretisation).

Independent solvers:
  * CARE: scipy.linalg.solve_continuous_are (ordered generalized Schur / QZ method,
    Arnold & Laub 1984, with scipy's own balancing) -- not the sign function used in Rust.
  * expm: scipy.linalg.expm.
  * ZOH: scipy.signal.cont2discrete(method="zoh").
  * Van Loan Qd: adaptive quadrature scipy.integrate.quad_vec of
    expm(A t) W expm(A t)^T over [0, Ts] (not Van Loan's block exponential).

Run:  python3 tools/reference/riccati/make_reference.py
Writes reference_values.rs (Rust constant tables, included by the crate's tests) beside
this script, with the numpy/scipy/python versions in its header.
"""
import platform
from pathlib import Path

import numpy as np
import scipy
from scipy import integrate, linalg, signal

OUT = Path(__file__).with_name("reference_values.rs")
rng = np.random.default_rng(20261213)

lines = []


def fmt(v):
    r = repr(float(v))
    if "e" not in r and "." not in r and "inf" not in r and "nan" not in r:
        r += ".0"
    return r


def emit(name, m, doc):
    m = np.atleast_2d(np.asarray(m, dtype=float))
    lines.append(f"/// {doc}")
    rows = ",\n    ".join("&[" + ", ".join(fmt(x) for x in row) + "]" for row in m)
    lines.append(f"pub const {name}: &[&[f64]] = &[\n    {rows},\n];")


def emit_scalar(name, v, doc):
    lines.append(f"/// {doc}")
    lines.append(f"pub const {name}: f64 = {fmt(v)};")


def rel_res(a, b, q, r, x):
    g = b @ np.linalg.solve(r, b.T)
    res = a.T @ x + x @ a - x @ g @ x + q
    den = np.linalg.norm(q) + 2 * np.linalg.norm(a.T @ x) + np.linalg.norm(x @ g @ x)
    return np.linalg.norm(res) / den


# ---- CARE 1: small hand-made control problem (3 states, 1 input) ----
a1 = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [-2.0, -3.0, 1.5]])
b1 = np.array([[0.0], [0.0], [1.0]])
q1 = np.diag([10.0, 1.0, 0.1])
r1 = np.array([[0.5]])
x1 = linalg.solve_continuous_are(a1, b1, q1, r1)
for n, m in [("CARE3_A", a1), ("CARE3_B", b1), ("CARE3_Q", q1), ("CARE3_R", r1)]:
    emit(n, m, f"3-state control CARE input {n[-1]}.")
emit("CARE3_X", x1, f"scipy solve_continuous_are solution (relative residual {rel_res(a1, b1, q1, r1, x1):.2e}).")

# ---- CARE 2: 10 states, 3 inputs, mixed scales (1e-4 .. 1e3) ----
n = 10
a0 = rng.standard_normal((n, n)) - 0.5 * np.eye(n)
b0 = rng.standard_normal((n, 3))
c0 = rng.standard_normal((4, n))
q0 = c0.T @ c0 + 0.1 * np.eye(n)
r0 = np.diag([1.0, 0.5, 2.0])
d = np.logspace(-4, 3, n)  # typical magnitude of each physical state
dm = np.diag(d)
dinv = np.diag(1 / d)
a2 = dm @ a0 @ dinv
b2 = dm @ b0
q2 = dinv @ q0 @ dinv
q2 = 0.5 * (q2 + q2.T)
r2 = r0
x2 = linalg.solve_continuous_are(a2, b2, q2, r2)
for nm, m in [("CARE10_A", a2), ("CARE10_B", b2), ("CARE10_Q", q2), ("CARE10_R", r2)]:
    emit(nm, m, f"10-state mixed-scale control CARE input {nm[-1]} (states scaled by logspace(-4, 3)).")
emit("CARE10_D", [d], "Typical state magnitudes used to build the mixed-scale problem.")
emit("CARE10_X", x2, f"scipy solve_continuous_are solution (relative residual {rel_res(a2, b2, q2, r2, x2):.2e}).")

# ---- CARE 3: filter form, 4 states, 2 noise inputs, 2 outputs ----
af = np.array([[0.0, 1.0, 0.0, 0.0], [-4.0, -0.4, 2.0, 0.0], [0.0, 0.0, 0.0, 1.0], [1.0, 0.0, -9.0, -0.3]])
gf = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 0.0], [0.0, 1.0]])
qf = np.array([[2.0, 0.3], [0.3, 1.0]])
cf = np.array([[1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.5]])
rf = np.array([[0.01, 0.0], [0.0, 0.04]])
pf = linalg.solve_continuous_are(af.T, cf.T, gf @ qf @ gf.T, rf)
kf = pf @ cf.T @ np.linalg.inv(rf)
for nm, m in [("FILT_A", af), ("FILT_G", gf), ("FILT_Q", qf), ("FILT_C", cf), ("FILT_R", rf)]:
    emit(nm, m, f"4-state filter CARE input {nm.split('_')[1]}.")
emit("FILT_P", pf, "scipy solve_continuous_are(A^T, C^T, G Q G^T, R) solution P.")
emit("FILT_K", kf, "Kalman gain K = P C^T R^-1.")

# ---- expm ----
e_small = np.array([[0.001, 0.002], [-0.003, 0.0005]])  # Pade 3 branch
e_mid = np.array([[0.1, 0.05, 0.0], [0.0, -0.2, 0.1], [0.02, 0.0, 0.05]])  # Pade 5/7
e_big = rng.standard_normal((5, 5)) * 3.0  # scaling and squaring
e_nonnormal = np.array([[-1.0, 50.0, 0.0], [0.0, -2.0, 40.0], [0.0, 0.0, -3.0]])
for nm, m in [("EXPM_SMALL", e_small), ("EXPM_MID", e_mid), ("EXPM_BIG", e_big), ("EXPM_NONNORMAL", e_nonnormal)]:
    emit(nm, m, f"expm input, 1-norm {np.linalg.norm(m, 1):.3g}.")
    emit(nm + "_EXP", linalg.expm(m), "scipy.linalg.expm of the matrix above.")

# ---- ZOH ----
az = np.array([[0.0, 1.0, 0.0], [-25.0, -1.0, 5.0], [0.0, 0.0, -10.0]])
bz = np.array([[0.0, 0.0], [0.0, 1.0], [10.0, 0.0]])
emit("ZOH_A", az, "ZOH test state matrix.")
emit("ZOH_B", bz, "ZOH test input matrix.")
for ts, tag in [(0.01, "TS001"), (0.5, "TS05")]:
    phi, gam, *_ = signal.cont2discrete((az, bz, np.eye(3), np.zeros((3, 2))), ts, method="zoh")
    emit_scalar(f"ZOH_{tag}", ts, "Sample interval [s].")
    emit(f"ZOH_{tag}_PHI", phi, f"scipy.signal.cont2discrete zoh Phi, Ts = {ts} s.")
    emit(f"ZOH_{tag}_GAMMA", gam, f"scipy.signal.cont2discrete zoh Gamma, Ts = {ts} s.")

# ---- Van Loan Qd by quadrature ----
gv = np.array([[0.0], [1.0], [0.5]])
qv = np.array([[3.0]])
wv = gv @ qv @ gv.T
tsv = 0.2
qd, err = integrate.quad_vec(lambda t: linalg.expm(az * t) @ wv @ linalg.expm(az * t).T, 0.0, tsv,
                             epsabs=1e-15, epsrel=1e-13)
emit("QD_G", gv, "Process-noise input matrix for the Qd reference.")
emit("QD_Q", qv, "Process-noise intensity for the Qd reference.")
emit_scalar("QD_TS", tsv, "Sample interval [s] for the Qd reference.")
emit("QD_QD", qd, f"Qd = int_0^Ts e^(A t) G Q G^T e^(A^T t) dt by scipy.integrate.quad_vec (abs error estimate {err:.1e}).")

header = f"""// @generated by tools/reference/riccati/make_reference.py -- do not edit by hand.
// python {platform.python_version()}, numpy {np.__version__}, scipy {scipy.__version__}
// Regenerate: python3 tools/reference/riccati/make_reference.py
// Included by crates/estimator/tests/*.rs inside a `mod reference`.
"""
OUT.write_text(header + "\n".join(lines) + "\n")
(Path(__file__).with_name("VERSIONS.txt")).write_text(
    f"python {platform.python_version()}\nnumpy {np.__version__}\nscipy {scipy.__version__}\n"
)
print(f"wrote {OUT}")
