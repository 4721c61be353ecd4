"""drake_acrobot: point-mass acrobots on Drake.

State ``x = [q, v]`` (rad, rad/s), ``q = 0`` hanging, ``q1`` from the downward
vertical, later angles relative to the previous link; inputs ``u`` are the
torques (N*m) at the actuated joints. SI units throughout.
"""

from .errors import (
    AcrobotError,
    ParameterError,
    ProblemError,
    SolverUnavailableError,
    UrdfError,
)
from .params import AcrobotParams, default_params
from .plant import AcrobotModel, load_acrobot
from .urdf import acrobot_urdf

__all__ = [
    "AcrobotError",
    "AcrobotModel",
    "AcrobotParams",
    "ParameterError",
    "ProblemError",
    "SolverUnavailableError",
    "UrdfError",
    "acrobot_urdf",
    "default_params",
    "load_acrobot",
]
__version__ = "0.1.0"
