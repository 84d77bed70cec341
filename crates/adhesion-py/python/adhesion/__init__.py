"""On-board detection of low wheel/rail adhesion, from Python.

The Rust library ``adhesion`` (simulator, Kalman-Bucy creep-force estimator, indicators
and multiple-model tracker, fuzzy classifier) on NumPy arrays. Every function reaches the
same library call with the same defaults as the command line, so
``simulate(Vehicle.mk3(), seed=3)`` equals ``adhesion-cli simulate --seed 3``.

Units are SI and every column and argument name carries its unit suffix (``_s``, ``_m``,
``_mps``, ``_mps2``, ``_rad``, ``_radps``, ``_n``, ``_nm``, ``_hz``). Bad input raises
``ValueError`` (``OSError`` for a file that cannot be read) with the library's message;
its causes are chained as ``__cause__``. Long runs release the GIL.
"""

from ._adhesion import (
    Classifier,
    Estimator,
    Vehicle,
    __version__,
    ar_eigenvalues,
    creep_curve,
    cwt,
    psd,
    r_squared,
    run_chain,
    sensor_columns,
    simulate,
    sprague_geers,
)

__all__ = [
    "Classifier",
    "Estimator",
    "Vehicle",
    "__version__",
    "ar_eigenvalues",
    "creep_curve",
    "cwt",
    "psd",
    "r_squared",
    "run_chain",
    "sensor_columns",
    "simulate",
    "sprague_geers",
]
