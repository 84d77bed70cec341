"""Type stubs of the compiled module (re-exported by ``adhesion``). Units in the names."""

from os import PathLike
from typing import Any, Dict, Iterable, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str

_Path = Union[str, "PathLike[str]"]
_Patch = Union[str, Tuple[float, float, str]]
_Columns = Dict[str, npt.NDArray[Any]]
_Array = npt.ArrayLike

class Vehicle:
    """A rail vehicle: the bundled BR Mk3 coach or a vehicle TOML."""

    @staticmethod
    def mk3() -> "Vehicle":
        """The bundled BR Mk3 coach (fixtures/vehicles/mk3.toml)."""
    @staticmethod
    def from_toml(path: _Path) -> "Vehicle":
        """A vehicle TOML (ValueError naming the field if invalid, OSError if unreadable)."""
    @property
    def path(self) -> Optional[str]:
        """The TOML it was read from (None for the bundled Mk3)."""
    @property
    def wheelset_offsets_m(self) -> List[float]:
        """Distance of each wheelset behind the leading one [m]."""

def simulate(
    vehicle: Optional[Vehicle] = None,
    *,
    speed_mps: Optional[float] = None,
    duration_s: Optional[float] = None,
    condition: Optional[str] = None,
    patches: Optional[Iterable[_Patch]] = None,
    seed: Optional[int] = None,
    irregularity_scale: Optional[float] = None,
    irregularity_level: Optional[str] = None,
    sample_rate_hz: Optional[float] = None,
    accel_noise_mps2: Optional[float] = None,
    gyro_noise_radps: Optional[float] = None,
    sensor_preset: Optional[str] = None,
    step_at_s: Optional[float] = None,
    step_to: Optional[str] = None,
    curves: Optional[Sequence[str]] = None,
    as_frame: bool = False,
) -> Any:
    """Simulate the vehicle: the columns of ``adhesion-cli simulate`` (time_s, distance_m,
    speed_mps, the 14 sensors, the truth forces and states, ws1..4_adhesion_true, track
    geometry) as a dict of NumPy arrays, or a pandas DataFrame with ``as_frame=True``.

    Unspecified arguments take the CLI's defaults: 30 m/s (2-100), 60 s (0-3600], dry,
    seed 1, 200 Hz (10-2000), ERRI B176 low irregularity at scale 1 (0-10), ideal sensors
    with 0.02 m/s² and 0.001 rad/s noise. ``patches``: "START_M:END_M:NAME" or
    (start_m, end_m, name), along the leading wheelset's distance. ``curves``:
    "START_M:TRANSITION_M:LENGTH_M:RADIUS_M:CANT_MM". ``step_at_s``/``step_to``: the
    paper's step test.
    """

class Estimator:
    """The Kalman-Bucy creep-force estimator (``adhesion-cli estimate``)."""

    def __init__(
        self,
        vehicle: Optional[Vehicle] = None,
        *,
        tuning: Optional[_Path] = None,
        schedule: Union[None, bool, _Path] = None,
        fixed_prior: bool = False,
        lag_s: float = 0.0,
        sample_rate_hz: Optional[float] = None,
        allow_vehicle_mismatch: bool = False,
    ) -> None:
        """``schedule``: True for the bundled speed schedule or a schedule TOML (default:
        the bundled schedule when the data have speed_mps and no tuning is given, as the
        CLI); ``lag_s`` (0-10 s): fixed-lag smoother in ``run``; ``sample_rate_hz``
        (default 200, 10-2000): the sample rate of ``step``. A speed schedule or tuning
        made for another vehicle than ``vehicle`` is refused (ValueError naming both
        vehicles) unless ``allow_vehicle_mismatch`` (studies; then a UserWarning)."""
    def run(self, sensors: Mapping[str, _Array], *, as_frame: bool = False) -> Any:
        """Estimate every row of ``sensors`` (time_s uniform, the 14 sensor columns,
        speed_mps): time_s, ws1..4_force_lat_est_n [N], ws1..4_torque_yaw_est_nm [N·m]."""
    def step(self, sensors: Sequence[float], speed_mps: float) -> npt.NDArray[np.float64]:
        """One sample (the 14 sensors in ``sensor_columns()`` order, NaN = gap; speed
        [m/s]) -> the 8 estimates (ws1..4 force [N], ws1..4 torque [N·m])."""

class Classifier:
    """The fuzzy adhesion classifier with its estimator and multiple-model tracker
    (``adhesion-cli classify`` on sensor input, standalone mode)."""

    def __init__(
        self,
        calibration: Optional[_Path] = None,
        *,
        vehicle: Optional[Vehicle] = None,
        imm: bool = True,
        tuning: Optional[_Path] = None,
        schedule: Union[None, bool, _Path] = None,
        fixed_prior: bool = False,
        sample_rate_hz: Optional[float] = None,
        allow_vehicle_mismatch: bool = False,
    ) -> None:
        """``calibration``: a calibration TOML (default the bundled Mk3 one). A
        calibration, speed schedule or tuning made for another vehicle than ``vehicle`` is
        refused (ValueError naming both vehicles, when the chain is first built by ``run``
        or ``step``) unless ``allow_vehicle_mismatch`` (studies; then a UserWarning)."""
    @property
    def classes(self) -> List[str]:
        """The calibration's classes."""
    def run(self, sensors: Mapping[str, _Array], *, as_frame: bool = False) -> Any:
        """Classify every row (time_s, the 14 sensors, speed_mps 1-100 m/s, optional
        distance_m): the columns of ``adhesion-cli classify``."""
    def step(self, sensors: Sequence[float], speed_mps: float) -> Dict[str, Any]:
        """One sample -> condition, confidence, crisp_class, indicators, coordinates,
        IMM mode probabilities."""

def run_chain(
    vehicle: Optional[Vehicle] = None,
    *,
    speed_mps: Optional[float] = None,
    duration_s: Optional[float] = None,
    condition: Optional[str] = None,
    patches: Optional[Iterable[_Patch]] = None,
    seed: Optional[int] = None,
    irregularity_scale: Optional[float] = None,
    irregularity_level: Optional[str] = None,
    sample_rate_hz: Optional[float] = None,
    accel_noise_mps2: Optional[float] = None,
    gyro_noise_radps: Optional[float] = None,
    sensor_preset: Optional[str] = None,
    step_at_s: Optional[float] = None,
    step_to: Optional[str] = None,
    curves: Optional[Sequence[str]] = None,
    calibration: Optional[_Path] = None,
    imm: bool = True,
    tuning: Optional[_Path] = None,
    schedule: Union[None, bool, _Path] = None,
    fixed_prior: bool = False,
    score_settle_s: Optional[float] = None,
    evaluate_settle_s: Optional[float] = None,
    min_alarm_s: Optional[float] = None,
    allow_vehicle_mismatch: bool = False,
    as_frame: bool = False,
) -> Dict[str, Any]:
    """The whole chain in memory (``adhesion-cli run``): {"estimates", "classification",
    "scores"}. The scenario is the main job (160 s at 30 m/s, dry with a wet, a low and a
    very-low patch); condition/patches/step/conditions_file replace its adhesion layout,
    the other arguments override its values. Scores: "estimator" (R², rms per
    channel after ``score_settle_s``, default 2 s), "classification" (the fused
    evaluation's metrics after ``evaluate_settle_s``, default 10 s; ``min_alarm_s``
    default 1 s), "methods" (each method alone), "classes"."""

def creep_curve(
    conditions: Optional[Sequence[str]] = None,
    *,
    speed_mps: Optional[float] = None,
    normal_load_n: Optional[float] = None,
    creepage_max: Optional[float] = None,
    points: Optional[int] = None,
    direction_deg: Optional[float] = None,
    with_kalker: bool = False,
    as_frame: bool = False,
) -> Any:
    """Creep curves (``adhesion-cli creep-curve``): condition, creepage [-],
    creepage_longitudinal, creepage_lateral, force_coefficient [-], force_n,
    force_longitudinal_n, force_lateral_n [N], speed_mps, normal_load_n."""

def psd(
    x: _Array,
    sample_interval_s: float,
    *,
    segment_s: Optional[float] = None,
    overlap_fraction: Optional[float] = None,
) -> Tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    """Welch PSD: (frequencies [Hz], PSD [unit²/Hz]); Hann window, 10 s segments, 50 %."""

def cwt(
    x: _Array,
    sample_interval_s: float,
    *,
    count: Optional[int] = None,
    min_frequency_hz: Optional[float] = None,
    max_frequency_hz: Optional[float] = None,
) -> Tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    """Real-Morlet CWT: (pseudo-frequencies [Hz], coefficients (scales, samples));
    default 20 scales from 10 Hz down to 0.2 Hz."""

def ar_eigenvalues(
    x: _Array,
    sample_interval_s: float,
    *,
    order: Optional[int] = None,
    window_s: Optional[float] = None,
    average_s: Optional[float] = None,
) -> Tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    """Output-regressor identification: (dominant eigenvalue real part [1/s], its moving
    average); order 1 (1-8), 5 s window, 2 s average."""

def sprague_geers(measured: _Array, computed: _Array) -> Dict[str, float]:
    """Sprague & Geers magnitude, phase and comprehensive error (dimensionless)."""

def r_squared(measured: _Array, computed: _Array) -> float:
    """Whole-record R² of ``computed`` against ``measured`` (dimensionless, at most 1);
    ``ValueError`` when ``measured`` is constant (R² undefined)."""

def sensor_columns() -> List[str]:
    """The 14 sensor column names, in the order ``step`` takes them."""
