"""Runs and sweeps: the Rust results as pandas DataFrames (or NumPy structured arrays)."""

from __future__ import annotations

import os
from typing import Any, Mapping, Optional, Sequence, Union

import numpy as np

from . import _native

PathLike = Union[str, "os.PathLike[str]"]


def _pandas():
    try:
        import pandas
    except ImportError:
        return None
    return pandas


def run(
    scenario: PathLike = "scenarios/fig9.toml",
    set: Union[Mapping[str, Any], Sequence[str], None] = None,
    valve_input: Union[PathLike, np.ndarray, None] = None,
    faults: Optional[Sequence[Mapping[str, Any]]] = None,
    force: bool = False,
    as_frame: Optional[bool] = None,
):
    """Run a scenario offline, as ``hydrohil run SCENARIO`` does, and return its rows.

    Parameters
    ----------
    scenario:
        The scenario file (TOML, docs/config.md); its plant file is found relative to it.
    set:
        Overrides of plant or scenario keys, as ``--set``: a dict
        ``{"solver.step": 1e-4, "valve.spool.enabled": False}`` or a list of
        ``"key=value"`` strings (a str value reads as on the command line).
    valve_input:
        Drive the valves open loop instead of the scenario's controllers: the path of a
        CSV with columns ``t,u1,u2,u3`` (``--valve-input``) or an ``(n, 4)`` array of the
        same columns (linearly interpolated, sampled at the start of each step, last value
        held).
    faults:
        Scripted faults replacing the scenario's ``[[faults]]``: a list of dicts with the
        keys of a ``[[faults]]`` table (``type``, ``signal``, ``start``, ``end``,
        ``value``, ...), validated like the file (the same as
        ``--set 'faults=[{...}]'``).
    force:
        Run even if the step exceeds the estimated stability limit of RK4 (``--force``).
    as_frame:
        ``True``: a pandas DataFrame; ``False``: a NumPy structured array; ``None``
        (default): a DataFrame when pandas is importable.

    Returns
    -------
    The ``run.csv`` rows: columns :data:`hydrohil.COLUMNS` (float64, bit for bit the
    numbers ``hydrohil run`` writes). The fault events ``(t, label, "on"|"off")`` (as in
    ``faults.csv``) are in ``df.attrs["faults"]`` of a DataFrame.

    Raises
    ------
    ConfigError
        A file, key, value, fault or valve table is refused (the CLI's message).
    SimulationError
        The simulation diverged.
    """
    table, events = _native.run_rows(
        os.fspath(scenario), set=set, valve_input=valve_input, faults=faults, force=force
    )
    pd = _pandas() if as_frame is not False else None
    if as_frame and pd is None:
        raise ImportError("run(as_frame=True) needs pandas: pip install pandas")
    if pd is not None:
        df = pd.DataFrame(table, columns=list(_native.COLUMNS), copy=False)
        df.attrs["faults"] = list(events)
        return df
    return _records(table, _native.COLUMNS)


def _records(table: np.ndarray, names: Sequence[str]) -> np.ndarray:
    """An (n, k) float64 array as a structured array with k float64 fields (a view)."""
    dtype = np.dtype([(n, "<f8") for n in names])
    return np.ascontiguousarray(table).view(dtype).reshape(-1)


def _run_chunk(path: str, text: str, indices: Sequence[int]):
    """Runs one chunk of a sweep's cases (a Dask task; module-level so it pickles)."""
    return _native.sweep_chunk(path, text, list(indices))


def sweep(
    spec: Union[PathLike, Mapping[str, Any]],
    client: Any = None,
    chunk: Optional[int] = None,
    jobs: int = 0,
    as_frame: Optional[bool] = None,
):
    """Run a sweep (``hydrohil sweep SPEC``) and return its results table in case order.

    Parameters
    ----------
    spec:
        The sweep file (docs/sweep.md), or a dict of its tables (``{"sweep": {...}}``;
        relative paths then count from the working directory).
    client:
        ``None``: run the cases here, on ``jobs`` threads (0: one per core). A
        ``dask.distributed.Client``: submit the cases to its cluster in chunks of
        ``chunk`` cases (default ``hydrohil._native.SWEEP_CHUNK``) and gather the results
        in case order. The workers must be able to import hydrohil and read the sweep's
        scenario, plant and valve-input files at the same (absolute) paths. Cases depend
        only on the sweep's seed and their index, so the table is the same either way.
    as_frame:
        ``True``: a pandas DataFrame; ``False``: a NumPy structured array; ``None``
        (default): a DataFrame when pandas is importable.

    Returns
    -------
    The table of ``results.csv``: ``index``, one column per swept key, one per metric,
    ``status`` (``ok``, ``refused``, ``diverged``, ``metric_error``) and ``message``.

    Raises
    ------
    ConfigError
        The sweep file (or a key it sets) is refused.
    """
    if not isinstance(spec, Mapping):
        spec = os.fspath(spec)
    path, text, header, n = _native.sweep_info(spec)
    if client is None:
        rows = _native.sweep_local(path, text, jobs)
    else:
        size = int(chunk or _native.SWEEP_CHUNK)
        if size < 1:
            raise ValueError(f"chunk = {size}: must be at least 1 case")
        chunks = [list(range(i, min(i + size, n))) for i in range(0, n, size)]
        futures = [client.submit(_run_chunk, path, text, c, pure=False) for c in chunks]
        rows = [r for part in client.gather(futures) for r in part]
    return _table(header, rows, as_frame)


def _table(header: Sequence[str], rows, as_frame: Optional[bool]):
    n_params = len(rows[0][1]) if rows else 0
    params = list(header[1 : 1 + n_params])
    metrics = list(header[1 + n_params : -2])
    index = np.array([r[0] for r in rows], dtype=np.uint64)
    values = np.array([r[1] for r in rows], dtype=np.float64).reshape(len(rows), len(params))
    scores = np.array([r[2] for r in rows], dtype=np.float64).reshape(len(rows), len(metrics))
    status = [r[3] for r in rows]
    message = [r[4] for r in rows]
    columns = {"index": index}
    columns.update({k: values[:, j] for j, k in enumerate(params)})
    columns.update({k: scores[:, j] for j, k in enumerate(metrics)})
    pd = _pandas() if as_frame is not False else None
    if as_frame and pd is None:
        raise ImportError("sweep(as_frame=True) needs pandas: pip install pandas")
    if pd is not None:
        df = pd.DataFrame(columns)
        df["status"] = status
        df["message"] = message
        return df
    width = max([1] + [len(m) for m in message])
    dtype = [("index", "<u8")] + [(k, "<f8") for k in params + metrics]
    dtype += [("status", "U12"), ("message", f"U{width}")]
    out = np.empty(len(rows), dtype=dtype)
    for k, v in columns.items():
        out[k] = v
    out["status"] = status
    out["message"] = message
    return out
