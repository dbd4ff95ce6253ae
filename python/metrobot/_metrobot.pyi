"""Type stubs of metrobot._metrobot (written by python/make_stubs.py from the built module)."""

import enum
from typing import Any, Dict, List, Tuple, overload

import numpy

class InputError(ValueError):
    """Bad user input (a malformed file, an unknown link, a value out of range).
    
    Attributes: file (may be empty), line (1-based, 0 when not applicable), field (the offending
    key, column or argument), value (the offending text), message (what is wrong)."""
    file: str
    line: int
    field: str
    value: str
    message: str

class KinematicChain:
    """A serial chain from base_link to tip_link of a RobotModel. Frames are in the
    base link's frame; q in rad (revolute) or m (prismatic), one entry per movable
    joint, in chain order (joint_names)."""
    base_link: str
    dof: int
    def forward(self: KinematicChain, q: numpy.ndarray) -> numpy.ndarray:
        """T_base_tip(q): the tip link's pose in the base frame as a 4 x 4 homogeneous matrix.
        q of shape (N,) gives (4, 4); a batch of shape (n, N) gives (n, 4, 4) in one call."""
    def jacobian(self: KinematicChain, q: numpy.ndarray, point: numpy.ndarray = ...) -> numpy.ndarray:
        """Geometric Jacobian (6 x N) of `point` (given in the tip frame, default its origin) and of the
        tip's orientation: rows 0-2 the point's linear velocity, rows 3-5 the angular velocity, both
        in the base frame; column i is q[i]. A batch (n, N) gives (n, 6, N)."""
    joint_names: List[str]
    def link_frames(self: KinematicChain, q: numpy.ndarray) -> numpy.ndarray:
        """T_base_link (J, 4, 4) of the child link of every joint of the chain (fixed ones too)."""
    lower: numpy.ndarray
    def singularity(self: KinematicChain, q: numpy.ndarray) -> SingularityMeasures:
        """Singularity measures of the Jacobian at q (SingularityMeasures)."""
    tip_link: str
    upper: numpy.ndarray
    def within_limits(self: KinematicChain, q: numpy.ndarray, tol: float = 1e-09) -> bool:
        """True when every joint of q lies within its limits (tolerance tol)."""

class RobotModel:
    """A robot parsed from a URDF: its links, joints and collision shapes."""
    def chain(self: RobotModel, tip_link: str, base_link: str = '') -> KinematicChain:
        """The chain from base_link (default: the root link) to tip_link. InputError (field 'tip_link')
        when a link is unknown or tip_link is not below base_link."""
    @staticmethod
    def from_urdf(path: object) -> RobotModel:
        """Parses a URDF file (a path, or a shipped robot's name: 'panda', 'ur10e'). InputError naming
        the file, line and element when it is not XML, not a <robot>, or urdfdom rejects it."""
    @staticmethod
    def from_urdf_string(xml: str, source: str = '<string>') -> RobotModel:
        """Parses URDF text; `source` names it in errors."""
    def has_link(self: RobotModel, link: str) -> bool: ...
    joint_names: List[str]
    links: List[str]
    name: str
    root_link: str
    source: str
    urdf_text: str

class RobustLoss(enum.Enum):
    NoLoss = ...
    Huber = ...
    Cauchy = ...

class SingularityMeasures:
    """Singularity measures of the Jacobian at q: the smallest singular values of its
    translation and rotation blocks and of the whole 6 x N matrix, and Yoshikawa's
    manipulability of the two blocks."""
    manipulability_rotation: float
    manipulability_translation: float
    sigma_min: float
    sigma_min_rotation: float
    sigma_min_translation: float

from . import calibration as calibration

from . import handeye as handeye
