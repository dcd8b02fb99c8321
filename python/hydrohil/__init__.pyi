# Type stubs of the hydrohil package (the Rust extension hydrohil._native and the Python
# wrappers); see docs/python.md.
import os
from typing import Any, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from . import valve as valve
# The live target is pure Python with inline annotations (target.py).
from .target import ApiError as ApiError, Target as Target

__version__: str
COLUMNS: List[str]
STATE_NAMES: List[str]

_PathLike = Union[str, os.PathLike[str]]
_Set = Union[Mapping[str, Any], Sequence[str], None]

class ConfigError(ValueError): ...
class SimulationError(RuntimeError): ...
class FitError(ValueError): ...

class Plant:
    def __init__(
        self, plant: _PathLike = "plants/scara.toml", step: float = 5e-4, set: _Set = None
    ) -> None: ...
    def step(
        self,
        u1: float,
        u2: float,
        u3: float,
        tau_ext: Tuple[float, float] = (0.0, 0.0),
        f_ext: float = 0.0,
    ) -> np.void: ...
    def simulate(
        self, u: np.ndarray, tau_ext: Tuple[float, float] = (0.0, 0.0), f_ext: float = 0.0
    ) -> np.ndarray: ...
    def reset(self) -> None: ...
    @property
    def state(self) -> np.void: ...
    @property
    def outputs(self) -> np.void: ...
    @property
    def time(self) -> float: ...
    @property
    def step_size(self) -> float: ...
    @property
    def pseudo_sections(self) -> dict[str, float]: ...

def run(
    scenario: _PathLike = "scenarios/fig9.toml",
    set: _Set = None,
    valve_input: Union[_PathLike, np.ndarray, None] = None,
    faults: Optional[Sequence[Mapping[str, Any]]] = None,
    force: bool = False,
    as_frame: Optional[bool] = None,
) -> Any: ...
def sweep(
    spec: Union[_PathLike, Mapping[str, Any]],
    client: Any = None,
    chunk: Optional[int] = None,
    jobs: int = 0,
    as_frame: Optional[bool] = None,
) -> Any: ...
