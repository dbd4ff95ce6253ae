"""metrobot: robotized metrology from Python.

The C++ libraries of metrobot (kinematic calibration, robot cells, scans,
acoustics) with NumPy arrays in and out. Start from a robot::

    import numpy as np
    import metrobot

    model = metrobot.RobotModel.from_urdf("panda")      # a URDF path, or a shipped robot
    chain = model.chain("panda_link8")
    T = chain.forward(np.zeros(chain.dof))               # (4, 4)
    Ts = chain.forward(np.zeros((1000, chain.dof)))      # (1000, 4, 4), one call
    J = chain.jacobian(np.zeros(chain.dof))              # (6, 7)

Bad input raises metrobot.InputError (a ValueError) with .file, .line, .field,
.value and .message.
"""

from ._metrobot import (  # noqa: F401
    InputError,
    KinematicChain,
    RobotModel,
    SingularityMeasures,
)

__all__ = ["InputError", "KinematicChain", "RobotModel", "SingularityMeasures"]
