"""Independent reference values for `adhesion-cli analyze` (end-to-end, through the CSVs).

Writes, next to this script:
  input.csv    time_s, x_n, y_n, z_n: 1200 samples at 100 Hz, seeded (numpy default_rng(2026))
  welch.csv    frequency_hz, x_n_psd      scipy.signal.welch(x, fs=100, window='hann',
               nperseg=256, noverlap=128, detrend='constant', scaling='density')
  cwt.csv      time_s, x_n_cwt_s1..s3      pywt.cwt(x, [4, 10.5, 25], 'morl') (method 'conv')
  pca.csv      component, explained_variance, explained_variance_ratio, <col>_loading
               sklearn.decomposition.PCA().fit([x, y, z]) (centred)
  versions.txt the package versions that produced the values

Run: python3 make_reference.py   (numpy, scipy, PyWavelets, scikit-learn)
The Rust test `crates/adhesion-cli/tests/analyze.rs::matches_scipy_pywt_sklearn_references`
runs the CLI on input.csv and compares with these files.
"""
import os
import numpy as np
import scipy
import scipy.signal
import pywt
import sklearn
from sklearn.decomposition import PCA

here = os.path.dirname(os.path.abspath(__file__))
rng = np.random.default_rng(2026)
n, ts = 1200, 0.01
t = np.arange(n) * ts
x = np.sin(2 * np.pi * 3.0 * t) + 0.4 * np.sin(2 * np.pi * 0.7 * t + 0.3) + 0.5 * rng.standard_normal(n)
y = 0.8 * x + 0.3 * rng.standard_normal(n)
z = rng.standard_normal(n)


def fmt(v):
    return repr(float(v))


def write(name, header, cols):
    with open(os.path.join(here, name), "w") as f:
        f.write(",".join(header) + "\n")
        for row in zip(*cols):
            f.write(",".join(fmt(v) for v in row) + "\n")


# The input is written first; every reference below is computed from the values as read
# back, so the CSV round trip cannot differ from what the CLI sees.
write("input.csv", ["time_s", "x_n", "y_n", "z_n"], [t, x, y, z])
data = np.loadtxt(os.path.join(here, "input.csv"), delimiter=",", skiprows=1)
t, x, y, z = data.T

f, p = scipy.signal.welch(x, fs=1 / ts, window="hann", nperseg=256, noverlap=128,
                          detrend="constant", scaling="density")
write("welch.csv", ["frequency_hz", "x_n_psd"], [f, p])

scales = [4.0, 10.5, 25.0]
coef, _ = pywt.cwt(x, scales, "morl")
write("cwt.csv", ["time_s"] + [f"x_n_cwt_s{k + 1}" for k in range(3)], [t] + list(coef))

pca = PCA().fit(np.column_stack([x, y, z]))
comp = pca.components_  # rows = components
write("pca.csv",
      ["component", "explained_variance", "explained_variance_ratio",
       "x_n_loading", "y_n_loading", "z_n_loading"],
      [np.arange(1, 4), pca.explained_variance_, pca.explained_variance_ratio_,
       comp[:, 0], comp[:, 1], comp[:, 2]])

with open(os.path.join(here, "versions.txt"), "w") as fh:
    fh.write(f"numpy {np.__version__}\nscipy {scipy.__version__}\n"
             f"PyWavelets {pywt.__version__}\nscikit-learn {sklearn.__version__}\n")
