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

import sys as _sys

from ._metrobot import (  # noqa: F401
    InputError,
    KinematicChain,
    RobotModel,
    RobustLoss,
    SingularityMeasures,
    calibration,
    handeye,
)

__all__ = ["InputError", "KinematicChain", "RobotModel", "RobustLoss", "SingularityMeasures", "calibration", "handeye"]


def _fields(cls):
    return [n for n, v in vars(cls).items() if isinstance(v, property) and not n.startswith("_")]


def _options_class(cls):
    """Keyword construction (unknown names refused) and a repr listing every field."""
    plain_init = cls.__init__

    def __init__(self, **fields):
        plain_init(self)
        for name, value in fields.items():
            if name not in _fields(cls):
                raise TypeError(f"{cls.__name__} has no field {name!r} (fields: {', '.join(_fields(cls))})")
            setattr(self, name, value)

    def __repr__(self):
        def show(v):
            return f"array({v.tolist()})" if hasattr(v, "tolist") and getattr(v, "ndim", 0) > 0 else repr(v)

        return f"{cls.__name__}(" + ", ".join(f"{n}={show(getattr(self, n))}" for n in _fields(cls)) + ")"

    __init__.__doc__ = f"{cls.__name__}(**fields): every field has its default; " + (cls.__doc__ or "")
    cls.__init__, cls.__repr__ = __init__, __repr__


for _cls in (
    handeye.NoiseModel,
    handeye.SolveOptions,
    handeye.SimulationOptions,
    calibration.SimulationOptions,
    calibration.IdentifyOptions,
):
    _options_class(_cls)

# `import metrobot.handeye` as well as metrobot.handeye.
for _sub in (calibration, handeye):
    _sys.modules[f"{__name__}.{_sub.__name__.rsplit('.', 1)[-1]}"] = _sub
