"""Type stubs of the metrobot extension module (python/src)."""

from os import PathLike
from typing import List, Union

import numpy as np
import numpy.typing as npt

ArrayLike = npt.ArrayLike

class InputError(ValueError):
    """Bad user input; the file, line, field, value and message of the C++ InputError."""

    file: str
    line: int
    field: str
    value: str
    message: str

class SingularityMeasures:
    sigma_min: float
    sigma_min_translation: float
    sigma_min_rotation: float
    manipulability_translation: float
    manipulability_rotation: float

class KinematicChain:
    base_link: str
    tip_link: str
    @property
    def dof(self) -> int: ...
    @property
    def joint_names(self) -> List[str]: ...
    @property
    def lower(self) -> np.ndarray: ...
    @property
    def upper(self) -> np.ndarray: ...
    def forward(self, q: ArrayLike) -> np.ndarray:
        """(4, 4) for q of shape (N,); (n, 4, 4) for a batch (n, N)."""
    def jacobian(self, q: ArrayLike, point: ArrayLike = ...) -> np.ndarray:
        """(6, N) for q of shape (N,); (n, 6, N) for a batch (n, N)."""
    def link_frames(self, q: ArrayLike) -> np.ndarray: ...
    def within_limits(self, q: ArrayLike, tol: float = 1e-9) -> bool: ...
    def singularity(self, q: ArrayLike) -> SingularityMeasures: ...

class RobotModel:
    @staticmethod
    def from_urdf(path: Union[str, PathLike]) -> RobotModel: ...
    @staticmethod
    def from_urdf_string(xml: str, source: str = "<string>") -> RobotModel: ...
    @property
    def name(self) -> str: ...
    @property
    def root_link(self) -> str: ...
    @property
    def source(self) -> str: ...
    @property
    def links(self) -> List[str]: ...
    @property
    def joint_names(self) -> List[str]: ...
    @property
    def urdf_text(self) -> str: ...
    def has_link(self, link: str) -> bool: ...
    def chain(self, tip_link: str, base_link: str = "") -> KinematicChain: ...
