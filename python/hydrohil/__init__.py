"""hydrohil: the hydraulic SCARA manipulator simulator from Python."""

from ._native import __version__

__all__ = ["__version__"]

# The live target (python/hydrohil/target.py, pure Python): the control API of `hydrohil serve --api`.
from .target import ApiError, Target

__all__ += ["Target", "ApiError"]
