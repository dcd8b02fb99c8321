"""hydrohil: the hydraulic SCARA manipulator simulator from Python.

A thin layer over the Rust crates (no physics in Python), at native speed, with NumPy
arrays in and out:

- :class:`Plant`: the model stepped one step or a whole command array at a time.
- :func:`run`: an offline experiment, the same numbers as ``hydrohil run``.
- :func:`sweep`: a parameter sweep or Monte Carlo study, locally or on a Dask cluster.
- :func:`hydrohil.valve.fit`: k1..k5 from a data sheet or measured points.
- :class:`ConfigError`, :class:`SimulationError`, :class:`FitError`: errors from Rust,
  with the messages of the command line.

See docs/python.md.
"""

from ._native import (
    COLUMNS,
    STATE_NAMES,
    ConfigError,
    FitError,
    Plant,
    SimulationError,
    __version__,
)
from ._api import run, sweep
from . import valve

__all__ = [
    "COLUMNS",
    "STATE_NAMES",
    "ConfigError",
    "FitError",
    "Plant",
    "SimulationError",
    "__version__",
    "run",
    "sweep",
    "valve",
]

# The live target (python/hydrohil/target.py, pure Python): the control API of `hydrohil serve --api`.
from .target import ApiError, Target

__all__ += ["Target", "ApiError"]
