"""Valve identification: ``hydrohil valve fit`` from Python."""

from __future__ import annotations

import os
from typing import Any, Dict, Optional, Union

from . import _native

__all__ = ["fit"]

Figure = Union[str, float, None]


def fit(
    nominal_flow: Figure = None,
    leakage: Figure = None,
    pressure_gain: Figure = None,
    closed_slope: Figure = None,
    closed_ratio: Figure = None,
    points: Union[str, "os.PathLike[str]", None] = None,
    supply: str = "140bar",
    transition_pressure: str = "0.1bar",
) -> Dict[str, Any]:
    """Fit the valve's pseudo-sections k1..k5, as ``hydrohil valve fit`` does.

    The inputs are those of the command line, as text with units (a number is taken in
    SI units / dimensionless, as the flag would read it): give the data-sheet figures
    ``nominal_flow="4L/min@35bar"``, ``leakage="0.1L/min@100bar"``,
    ``pressure_gain=100`` (optional ``closed_slope``, ``closed_ratio``), or ``points``,
    a CSV of measured static points (columns ``kind,xs,dp,value``; the data sheet, if
    given too, is an extra starting point). ``supply`` is Ps, ``transition_pressure``
    Δp_tr of the points fit.

    Returns a dict: ``k1`` .. ``k5``; ``n_points``; for a points fit ``rms_relative``,
    ``max_relative``, ``r_squared``; ``report`` (the text the CLI prints) and ``toml``
    (the ``[valve.pseudo_sections]`` table the CLI writes with ``--out``).

    Raises :class:`hydrohil.FitError` with the CLI's message on bad input.
    """
    return _native.valve_fit(
        nominal_flow=nominal_flow,
        leakage=leakage,
        pressure_gain=pressure_gain,
        closed_slope=closed_slope,
        closed_ratio=closed_ratio,
        points=None if points is None else os.fspath(points),
        supply=supply,
        transition_pressure=transition_pressure,
    )
