"""Type stubs of metrobot.handeye (written by python/make_stubs.py from the built module)."""

import enum
from typing import Any, Dict, List, Tuple, overload

import numpy

class HandEyeResult:
    """X = T_flange_camera (eye-in-hand) or T_base_camera; Z = T_base_target or
    T_flange_target. covariance of [dw_X, dt_X, dw_Z, dt_Z] (refined only), scaled by
    variance_factor = max(1, sigma0^2), as std_X and std_Z are."""
    X: numpy.ndarray
    Z: numpy.ndarray
    def brief_report(self: HandEyeResult) -> str: ...
    chi2: float
    converged: bool
    covariance: numpy.ndarray
    dof: int
    has_covariance: bool
    initial_method: str
    iterations: int
    method: str
    mode: Mode
    motion_consistency: ResidualStats
    pose_residuals: ResidualStats
    sigma0: float
    std_X: numpy.ndarray
    std_Z: numpy.ndarray
    time_s: float
    variance_factor: float

class Method(enum.Enum):
    Park = ...
    Daniilidis = ...
    Shah = ...
    Refined = ...

class Mode(enum.Enum):
    EyeInHand = ...
    EyeToHand = ...

class NoiseModel:
    """Per-axis standard deviations of the measured poses (rad, m)."""
    camera_rotation_rad: float
    camera_translation_m: float
    robot_rotation_rad: float
    robot_translation_m: float
    def __init__(self, **fields: Any) -> None: ...

class ResidualStats:
    count: int
    rotation_max_mrad: float
    rotation_rms_mrad: float
    translation_max_mm: float
    translation_rms_mm: float

class SimulationOptions:
    """Camera stations on a half-sphere around the target, every camera looking at it."""
    X: numpy.ndarray
    Z: numpy.ndarray
    azimuth_offset_rad: float
    azimuths: int
    cycle_rolls: bool
    latitudes_rad: tuple
    mode: Mode
    noise: NoiseModel
    radius_m: float
    rolls_rad: tuple
    tilt_rad: float
    def __init__(self, **fields: Any) -> None: ...

class SolveOptions:
    """How solve() works: mode, method, noise model, loss, degeneracy tests."""
    loss: RobustLoss
    loss_scale: float
    max_iterations: int
    max_pair_angle_rad: float
    max_rotation_mismatch_rad: float
    max_sigma0: float
    method: Method
    min_axis_spread_rad: float
    min_rotation_rad: float
    mode: Mode
    noise: NoiseModel
    def __init__(self, **fields: Any) -> None: ...

def pose_error(estimate: numpy.ndarray, truth: numpy.ndarray) -> tuple:
    """(rotation angle in rad, translation distance in m) between two poses."""

def simulate_half_sphere(options: SimulationOptions = ..., *, seed: int) -> dict:
    """Simulated stations with noise drawn from `seed`: a dict of robot_poses, camera_poses (measured),
    true_robot_poses, true_camera_poses, X and Z."""

def solve(robot_poses: numpy.ndarray, camera_poses: numpy.ndarray, options: SolveOptions = ...) -> HandEyeResult:
    """Hand-eye calibration from (n, 4, 4) robot poses T_base_flange and camera poses T_camera_target.
    InputError for degenerate data (fewer than 3 poses, too little rotation, parallel axes,
    residuals far beyond the noise model)."""
