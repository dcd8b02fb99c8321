"""hydrohil: the hydraulic SCARA manipulator simulator from Python."""

from ._native import __version__

__all__ = ["__version__"]
