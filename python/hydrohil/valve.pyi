import os
from typing import Any, Dict, Union

_Figure = Union[str, float, None]

def fit(
    nominal_flow: _Figure = None,
    leakage: _Figure = None,
    pressure_gain: _Figure = None,
    closed_slope: _Figure = None,
    closed_ratio: _Figure = None,
    points: Union[str, os.PathLike[str], None] = None,
    supply: str = "140bar",
    transition_pressure: str = "0.1bar",
) -> Dict[str, Any]: ...
