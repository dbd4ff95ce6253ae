"""Type stubs of metrobot.calibration (written by python/make_stubs.py from the built module)."""

import enum
from typing import Any, Dict, List, Tuple, overload

import numpy

class Adequacy:
    """The residual against the stated tracker noise: chi2 = sum r^2 / sigma^2 on dof = n - p;
    inadequate when p_value < 0.001 and ratio > 1.1; noise_overstated on the other tail."""
    adequate: bool
    chi2: float
    dof: int
    expected_rms_mm: float
    noise_overstated: bool
    p_value: float
    ratio: float
    residual_rms_mm: float
    sigma_mm: float
    tested: bool

class CalibrationModel:
    """The geometric calibration model of a chain: small errors on every movable
    joint's origin and offset, reduced to a minimal identifiable set (4N + 3M for
    points, 4N + 6 for a full pose)."""
    @staticmethod
    def build(chain: KinematicChain, markers: numpy.ndarray, kind: MeasurementKind = ...) -> CalibrationModel:
        """The model for `chain` with nominal markers (M, 3) in the tool-link frame."""
    def describe(self: CalibrationModel) -> str: ...
    dof: int
    free_indices: List[int]
    def index_of(self: CalibrationModel, name: str) -> int: ...
    def markers(self: CalibrationModel, values: numpy.ndarray) -> numpy.ndarray:
        """Marker positions (M, 3) in the tool-link frame from a value vector."""
    n_free: int
    n_markers: int
    nominal_values: numpy.ndarray
    parameters: List[Parameter]
    def predict(self: CalibrationModel, T_tracker_base: numpy.ndarray, values: numpy.ndarray, q: numpy.ndarray) -> numpy.ndarray:
        """Marker positions (M, 3) in the tracker frame for parameter values and one configuration."""
    rules_verified: bool

class IdentificationResult:
    """values: every candidate parameter (model order); covariance over `estimated`;
    stddev per candidate (0 when not estimated); values in m and rad, figures named *_mm in mm."""
    def T_tracker_base(self: IdentificationResult, model: CalibrationModel) -> numpy.ndarray:
        """The calibrated T_tracker_base (4 x 4): the fit with the first joint's axis error folded in, the
        base of the calibrated URDF (not the frame of `values`: use T_tracker_base_fit with them)."""
    T_tracker_base_fit: numpy.ndarray
    def brief_report(self: IdentificationResult, model: CalibrationModel) -> str: ...
    condition: float
    converged: bool
    covariance: numpy.ndarray
    estimated: List[int]
    final_rms_mm: float
    initial_rms_mm: float
    iterations: int
    n_observations: int
    sigma_m: float
    stddev: numpy.ndarray
    termination: str
    time_s: float
    unidentifiable: List[Tuple[int, str]]
    values: numpy.ndarray

class IdentifyOptions:
    """Levenberg-Marquardt options and the rank threshold."""
    max_iterations: int
    rank_tolerance: float
    robust_loss: RobustLoss
    robust_scale_m: float
    threads: int
    def __init__(self, **fields: Any) -> None: ...

class MeasurementKind(enum.Enum):
    Points = ...
    FullPose = ...

class Parameter:
    """One candidate parameter of the model (SI units)."""
    free: bool
    kind: str
    name: str
    nominal: float
    owner: str
    reason: str
    unit: str

class SimulationOptions:
    """The simulated true robot's errors and the tracker (SI)."""
    joint_offset_sigma_rad: float
    marker_sigma_m: float
    occlusion_probability: float
    origin_rotation_sigma_rad: float
    origin_translation_sigma_m: float
    outlier_magnitude_m: float
    outlier_probability: float
    tracker_distance_m: float
    tracker_noise_m: float
    def __init__(self, **fields: Any) -> None: ...

class TrueRobot:
    """The simulated arm that really moves (truth: for scoring only)."""
    T_tracker_base: numpy.ndarray
    chain: KinematicChain
    joint_offsets: numpy.ndarray
    markers: numpy.ndarray

def assess_adequacy(result: IdentificationResult, noise_m: float) -> Adequacy:
    """Does the model explain the data down to the stated tracker noise (m per axis)? As calibrate identify's
    --tracker-noise: when not adequate, its covariance understates the error by about ratio^2."""

def identify(model: CalibrationModel, q: numpy.ndarray, markers: numpy.ndarray, options: IdentifyOptions = ...) -> IdentificationResult:
    """Identifies the model's parameters from q (n, N) and markers (n, M, 3), NaN = not seen.
    InputError when the data cannot define the base or hold too few independent equations."""

def make_true_robot(nominal: KinematicChain, markers: numpy.ndarray, options: SimulationOptions = ..., *, seed: int) -> TrueRobot:
    """A true robot whose origins, offsets and markers differ from the nominal ones by seeded errors."""

def predicted_rms_error_mm(model: CalibrationModel, result: IdentificationResult, q: numpy.ndarray) -> float:
    """RMS marker error (mm) the covariance predicts at q (n, N), noise excluded."""

def read_measurements(path: object, chain: KinematicChain, n_markers: int) -> tuple:
    """Reads a measurement CSV (q1..qN, m1_x..mM_z): (q (n, N), markers (n, M, 3)). InputError naming
    the file, line and column on bad input."""

def simulate_measurements(robot: TrueRobot, q: numpy.ndarray, options: SimulationOptions = ..., *, seed: int) -> tuple:
    """Tracker readings at q (n, N): (measured (n, M, 3) with noise, occlusions as NaN and outliers;
    the noise-free truth (n, M, 3))."""

def verify(model: CalibrationModel, T_tracker_base: numpy.ndarray, values: numpy.ndarray, q: numpy.ndarray, markers: numpy.ndarray) -> dict:
    """Distances between predicted and observed markers: a dict of mean_mm, rms_mm, max_mm, count, errors_mm."""
