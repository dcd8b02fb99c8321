"""The live target from Python: a client of the control API of ``hydrohil serve --api``.

:class:`Target` covers the whole API of docs/api.yaml: status, start/stop/reset, scenario
loading, the tunable parameters, live faults, recordings, and the WebSocket signal stream
as an iterator of NumPy blocks (:meth:`Target.stream`).

Pure Python: HTTP through :mod:`urllib.request` from the standard library, the stream
through ``websocket-client``. Every answer that is not a 2xx raises :class:`ApiError`
with the HTTP status and the server's own message (``{"error": "..."}``), e.g.
``cylinder.mass = -3 is out of range: must be in (0, 100000) kg``.

Security (docs/security.md): the token goes in an ``Authorization: Bearer`` header on
every request and on the WebSocket upgrade. The ``Host`` header is the URL's own
``host:port`` (an IP address or ``localhost`` is accepted by every target; another name
needs ``serve --allow-host``), and no ``Origin`` header is sent (the server refuses only a
foreign one), so the target's Host/Origin checks pass without weakening them.
"""

from __future__ import annotations

import csv
import io
import json
import os
import struct
import tempfile
import urllib.error
import urllib.parse
import urllib.request
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Dict, Iterator, List, Mapping, Optional, Sequence, Union

import numpy as np

__all__ = ["Target", "ApiError", "Stream", "StreamBlock", "runtime_dir", "runtime_file", "parse_csv"]

DEFAULT_URL = "http://127.0.0.1:8080"

# The compact stream frame's header: u64 seq, u64 dropped, u32 rows, u32 width (little-endian).
_COMPACT_HEADER = struct.Struct("<QQII")


class ApiError(Exception):
    """An answer of the target that is not a 2xx.

    Attributes:
        status: the HTTP status (400 bad input, 401 token, 403 Host/Origin, 404 unknown,
            409 conflicting state, 413, 415, 503 ring full; docs/api.yaml).
        message: the server's message (the ``error`` member of its JSON body), else the
            body as text.
        body: the raw body of the answer.
        method: the request's method, e.g. ``"PUT"``.
        path: the request's path, e.g. ``"/api/params"``.
    """

    def __init__(self, status: int, message: str, body: bytes = b"", method: str = "", path: str = ""):
        self.status = status
        self.message = message
        self.body = body
        self.method = method
        self.path = path
        super().__init__(f"{method} {path}: {status}: {message}" if method else f"{status}: {message}")


def runtime_dir() -> Path:
    """The directory of the targets' runtime files, as ``hydrohil serve`` chooses it.

    ``$HYDROHIL_RUNTIME_DIR``, else ``$XDG_RUNTIME_DIR/hydrohil``, else
    ``~/.local/share/hydrohil/runtime`` (crate hydrohil-host, ``runtime.rs``).
    """
    d = os.environ.get("HYDROHIL_RUNTIME_DIR")
    if d:
        return Path(d)
    d = os.environ.get("XDG_RUNTIME_DIR")
    if d:
        return Path(d) / "hydrohil"
    h = os.environ.get("HOME")
    if h:
        return Path(h) / ".local/share/hydrohil/runtime"
    return Path(tempfile.gettempdir()) / f"hydrohil-runtime-{os.getuid()}"


def runtime_file(port: int, directory: Union[str, os.PathLike, None] = None) -> Path:
    """The runtime file ``target-PORT.json`` of the target on ``port`` (in ``directory``,
    default :func:`runtime_dir`)."""
    return Path(directory if directory is not None else runtime_dir()) / f"target-{port}.json"


def _url_port(url: str) -> Optional[int]:
    p = urllib.parse.urlsplit(url)
    try:
        port = p.port
    except ValueError:
        return None
    if port is not None:
        return port
    return {"http": 80, "https": 443}.get(p.scheme.lower())


def parse_csv(text: Union[str, bytes]) -> np.ndarray:
    """A recording (run.csv format: a header line of names, then one row of numbers per
    sample) as a structured NumPy array with one float64 field per column.

    An empty cell or ``NaN`` reads as NaN. Raises :class:`ValueError` naming the line and
    the column of a cell that is not a number, or a row with the wrong number of cells.
    """
    if isinstance(text, bytes):
        text = text.decode("utf-8")
    rows = csv.reader(io.StringIO(text))
    try:
        header = next(rows)
    except StopIteration:
        raise ValueError("the recording is empty: no header line") from None
    header = [h.strip() for h in header]
    values: List[List[float]] = []
    for lineno, row in enumerate(rows, start=2):
        if not row:
            continue
        if len(row) != len(header):
            raise ValueError(f"line {lineno}: {len(row)} cells, the header has {len(header)}")
        out = []
        for name, cell in zip(header, row):
            cell = cell.strip()
            try:
                out.append(float(cell) if cell else float("nan"))
            except ValueError:
                raise ValueError(f"line {lineno}, column {name!r}: {cell!r} is not a number") from None
        values.append(out)
    dtype = np.dtype([(h, "<f8") for h in header])
    arr = np.array(values, dtype="<f8").reshape(len(values), len(header))
    return _structured(arr, dtype)


def _structured(arr: np.ndarray, dtype: np.dtype) -> np.ndarray:
    """An (n, k) float64 array as a structured array of n records with k float64 fields."""
    arr = np.ascontiguousarray(arr, dtype="<f8")
    return arr.view(dtype).reshape(arr.shape[0])


@dataclass(frozen=True)
class StreamBlock:
    """One frame of the signal stream: the rows the hub sent together (every 20 ms).

    Attributes:
        seq: the frame's sequence number (increases by one per frame sent to this
            subscriber; a gap means frames were dropped because the client was slow).
        dropped: frames dropped for this subscriber so far (its queue was full).
        data: a structured NumPy array, one record per row, one float64 field per signal:
            ``t`` first, then the signals in the order asked for (``block.data["theta1"]``).
            NaN where the target sent none (JSON ``null``).
    """

    seq: int
    dropped: int
    data: np.ndarray

    @property
    def names(self) -> List[str]:
        """The field names: ``["t", signal, …]``."""
        return list(self.data.dtype.names or ())

    def array(self) -> np.ndarray:
        """The rows as a plain ``(n, k)`` float64 array (columns in :attr:`names` order)."""
        return self.data.view("<f8").reshape(len(self.data), len(self.names))

    def __len__(self) -> int:
        return len(self.data)

    def __getitem__(self, name: str) -> np.ndarray:
        """One signal's column, e.g. ``block["theta2"]``."""
        return self.data[name]


class Stream:
    """A subscription to the target's signals over the WebSocket ``/api/stream``.

    Made by :meth:`Target.stream`. Iterating yields :class:`StreamBlock` s until the target
    closes the stream (its server stops) or :meth:`close` is called; a wait longer than
    ``timeout`` seconds for the next frame raises :class:`TimeoutError` (the target sends
    frames only while it runs). Use it as a context manager to close it cleanly (a
    WebSocket close handshake)::

        with target.stream(["theta1", "xp"], rate=50) as s:
            for block in s:
                print(block.seq, block["theta1"][-1])

    Attributes:
        signals: the names of the fields, ``["t", …]`` (from the server's hello message).
        rate: rows per second actually sent (the stream rate divided by a whole number).
        format: ``"compact"`` (binary frames) or ``"json"``.
        id: the subscriber's id (``GET /api/status`` → ``stream.subscribers``).
    """

    def __init__(self, ws: Any, hello: Mapping[str, Any], timeout: Optional[float]):
        self._ws = ws
        self.id: int = int(hello["id"])
        self.signals: List[str] = list(hello["signals"])
        self.rate: float = float(hello["rate"])
        self.format: str = str(hello["format"])
        self.dtype = np.dtype([(s, "<f8") for s in self.signals])
        self._timeout = timeout
        self._closed = False

    def __enter__(self) -> "Stream":
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    def __iter__(self) -> Iterator[StreamBlock]:
        return self

    def __next__(self) -> StreamBlock:
        block = self.next_block()
        if block is None:
            raise StopIteration
        return block

    def next_block(self) -> Optional[StreamBlock]:
        """The next frame as a :class:`StreamBlock`, or None when the stream has ended
        (closed by the target or by :meth:`close`).

        Raises :class:`TimeoutError` after ``timeout`` seconds without a frame, and
        :class:`ValueError` for a frame that does not match the protocol.
        """
        import websocket

        if self._closed:
            return None
        while True:
            try:
                op, payload = self._ws.recv_data(control_frame=False)
            except websocket.WebSocketTimeoutException:
                raise TimeoutError(f"no stream frame within {self._timeout} s (is the target running?)") from None
            except (websocket.WebSocketConnectionClosedException, ConnectionError, OSError):
                self._closed = True
                return None
            if op == websocket.ABNF.OPCODE_CLOSE:
                # websocket-client has answered the target's close frame: the handshake
                # is complete, only the socket is left to close.
                self._closed = True
                self._ws.shutdown()
                return None
            if op == websocket.ABNF.OPCODE_BINARY:
                return self._compact(payload)
            if op == websocket.ABNF.OPCODE_TEXT:
                msg = json.loads(payload.decode("utf-8"))
                if msg.get("type") != "data":
                    continue
                return self._json(msg)

    def collect(self, *, until: Optional[float] = None, rows: Optional[int] = None) -> np.ndarray:
        """Reads blocks until a row with ``t >= until`` has arrived, or at least ``rows``
        rows have (whichever is given; both: the first met), and returns all rows read as
        one structured array. Ends early (with what was read) if the stream ends."""
        if until is None and rows is None:
            raise ValueError("collect: give until= (a sim time) or rows= (a count)")
        parts: List[np.ndarray] = []
        n = 0
        for block in self:
            parts.append(block.data)
            n += len(block)
            if rows is not None and n >= rows:
                break
            if until is not None and len(block) and block.data["t"][-1] >= until:
                break
        if not parts:
            return np.zeros(0, dtype=self.dtype)
        return np.concatenate(parts)

    def close(self) -> None:
        """Closes the WebSocket with a close handshake (the target unsubscribes it)."""
        if not self._closed:
            self._closed = True
            try:
                self._ws.close(timeout=2)
            except Exception:  # already gone: nothing left to close
                pass

    @property
    def closed(self) -> bool:
        """True once the stream has ended or been closed."""
        return self._closed

    def _compact(self, payload: bytes) -> StreamBlock:
        if len(payload) < _COMPACT_HEADER.size:
            raise ValueError(f"compact stream frame of {len(payload)} bytes, shorter than its 24-byte header")
        seq, dropped, rows, width = _COMPACT_HEADER.unpack_from(payload)
        if width != len(self.signals) or len(payload) != _COMPACT_HEADER.size + 8 * rows * width:
            raise ValueError(
                f"compact stream frame: {rows} rows × {width} columns in {len(payload)} bytes "
                f"(expected {len(self.signals)} columns: {self.signals})"
            )
        arr = np.frombuffer(payload, dtype="<f8", offset=_COMPACT_HEADER.size).reshape(rows, width)
        return StreamBlock(seq, dropped, _structured(arr, self.dtype))

    def _json(self, msg: Mapping[str, Any]) -> StreamBlock:
        rows = msg.get("rows", [])
        arr = np.array(
            [[np.nan if v is None else v for v in r] for r in rows], dtype="<f8"
        ).reshape(len(rows), len(self.signals))
        return StreamBlock(int(msg["seq"]), int(msg.get("dropped", 0)), _structured(arr, self.dtype))


class Target:
    """A running ``hydrohil serve --api`` target.

    Args:
        url: the API's base URL, e.g. ``http://127.0.0.1:8080`` (default ``$HYDROHIL_URL``,
            else ``http://127.0.0.1:8080``), as ``hydrohil ctl --url``.
        token: the target's token. Default: ``$HYDROHIL_TOKEN``, else the ``token`` of the
            runtime file ``target-PORT.json`` the target wrote for the URL's port (in
            ``runtime_dir``, default as ``hydrohil serve``: ``$HYDROHIL_RUNTIME_DIR``,
            ``$XDG_RUNTIME_DIR/hydrohil``, ``~/.local/share/hydrohil/runtime``), else none
            (a target started with ``--no-token``).
        timeout: seconds to wait for an HTTP answer (and, for streams, for a frame).
        runtime_dir: where to look for the runtime file instead of the default.

    Every method raises :class:`ApiError` for an answer that is not a 2xx, and
    :class:`ConnectionError` when the target cannot be reached.
    """

    def __init__(
        self,
        url: Optional[str] = None,
        token: Optional[str] = None,
        *,
        timeout: float = 10.0,
        runtime_dir: Union[str, os.PathLike, None] = None,
    ):
        url = url or os.environ.get("HYDROHIL_URL") or DEFAULT_URL
        self.url: str = url.rstrip("/")
        parts = urllib.parse.urlsplit(self.url)
        if parts.scheme not in ("http", "https") or not parts.hostname:
            raise ValueError(f"url = {url!r}: expected http://HOST:PORT (e.g. {DEFAULT_URL})")
        self.timeout = timeout
        if token is None:
            token = os.environ.get("HYDROHIL_TOKEN") or None
        if token is None:
            token = self._runtime_token(runtime_dir)
        self.token: Optional[str] = token

    def _runtime_token(self, directory: Union[str, os.PathLike, None]) -> Optional[str]:
        port = _url_port(self.url)
        if port is None:
            return None
        try:
            info = json.loads(runtime_file(port, directory).read_text())
        except (OSError, ValueError):
            return None
        t = info.get("token") if isinstance(info, dict) else None
        return t if isinstance(t, str) else None

    def __repr__(self) -> str:
        return f"Target({self.url!r})"

    # ------------------------------------------------------------------ HTTP
    def request(self, method: str, path: str, body: Any = None) -> Any:
        """Any call of the API: ``method`` ``path`` with an optional JSON ``body``; returns
        the decoded JSON answer (bytes for a non-JSON one). Raises :class:`ApiError`."""
        raw, ctype = self._raw(method, path, body)
        if ctype.startswith("application/json"):
            return json.loads(raw.decode("utf-8"))
        return raw

    def _raw(self, method: str, path: str, body: Any = None) -> "tuple[bytes, str]":
        headers = {"Accept": "application/json"}
        if self.token is not None:
            headers["Authorization"] = f"Bearer {self.token}"
        data = None
        if body is not None:
            data = json.dumps(body, allow_nan=False).encode("utf-8")
            headers["Content-Type"] = "application/json"
        req = urllib.request.Request(self.url + path, data=data, headers=headers, method=method)
        try:
            with urllib.request.urlopen(req, timeout=self.timeout) as r:
                return r.read(), r.headers.get("Content-Type", "")
        except urllib.error.HTTPError as e:
            raw = e.read()
            raise _api_error(e.code, raw, method, path) from None
        except urllib.error.URLError as e:
            raise ConnectionError(f"{method} {self.url}{path}: {e.reason}") from None
        except (ConnectionError, TimeoutError, OSError) as e:
            raise ConnectionError(f"{method} {self.url}{path}: {e}") from None

    # ------------------------------------------------------------------ life cycle
    def status(self) -> Dict[str, Any]:
        """``GET /api/status``: state, sim time, TET, overruns, watchdog, frames, stream,
        recording, active faults (docs/api.yaml, schema Status)."""
        return self.request("GET", "/api/status")

    @property
    def state(self) -> str:
        """The state now: ``"idle"``, ``"running"``, ``"stopped"`` or ``"faulted"``."""
        return str(self.status()["state"])

    @property
    def sim_time(self) -> float:
        """The target's simulation time now [s]."""
        return float(self.status()["sim_time"])

    def start(self) -> Dict[str, Any]:
        """``POST /api/start``: runs the loop from the current state (409 if running)."""
        return self.request("POST", "/api/start")

    def stop(self) -> Dict[str, Any]:
        """``POST /api/stop``: stops the loop; returns once it has stopped
        (``{"state": …, "was_running": …}``)."""
        return self.request("POST", "/api/stop")

    def reset(self) -> Dict[str, Any]:
        """``POST /api/reset``: the plant back to its initial state at t = 0 (tuned
        parameters kept; docs/api.yaml for running vs. stopped)."""
        return self.request("POST", "/api/reset")

    def load(self, scenario: str, set: Optional[Sequence[str]] = None) -> Dict[str, Any]:
        """``POST /api/scenario``: loads ``scenario`` (a path on the target, inside its
        scenario directories) with ``set`` overrides (``["io.backend=loopback", …]``);
        the target must not be running."""
        body: Dict[str, Any] = {"path": str(scenario)}
        if set:
            body["set"] = list(set)
        return self.request("POST", "/api/scenario", body)

    # ------------------------------------------------------------------ signals, params
    def signals(self) -> List[Dict[str, str]]:
        """``GET /api/signals``: the streamable signals, ``[{"name", "unit"}, …]`` (t first)."""
        return list(self.request("GET", "/api/signals")["signals"])

    def stream_rate(self) -> float:
        """The target's stream rate [rows/s] (the most :meth:`stream` can ask for)."""
        return float(self.request("GET", "/api/signals")["stream_rate"])

    def params(self) -> Dict[str, Dict[str, Any]]:
        """``GET /api/params``: the tunable parameters by name, each a dict with
        ``value``, ``unit``, ``min``, ``max``, ``range``, ``description``, ``group``."""
        return {p["name"]: p for p in self.request("GET", "/api/params")["params"]}

    def param(self, name: str) -> Dict[str, Any]:
        """``GET /api/params/NAME``: one parameter (404 → :class:`ApiError`)."""
        return self.request("GET", "/api/params/" + urllib.parse.quote(name, safe=""))

    def get(self, name: str) -> Optional[float]:
        """The value of one parameter now (None: not set, e.g. an axis target)."""
        v = self.param(name)["value"]
        return None if v is None else float(v)

    def set(self, values: Optional[Mapping[str, float]] = None, **kw: float) -> Dict[str, Optional[float]]:
        """``PUT /api/params``: sets parameters together, all or nothing, at one step
        boundary; returns the values now in force.

        ``values`` maps names to numbers (``{"cylinder.mass": 30}``); keyword arguments
        are added with ``__`` read as ``.`` (``cylinder__mass=30``). An unknown name, a
        value out of range or a plant the model refuses raises :class:`ApiError` (400)
        with the server's message, and nothing is changed.
        """
        body: Dict[str, float] = dict(values or {})
        body.update({k.replace("__", "."): v for k, v in kw.items()})
        if not body:
            raise ValueError("set: give at least one name = value")
        return dict(self.request("PUT", "/api/params", body)["applied"])

    # ------------------------------------------------------------------ faults
    def faults(self) -> List[Dict[str, Any]]:
        """``GET /api/faults``: every fault of the session (scenario and live) with its
        ``id``, ``type``, ``signal``, absolute ``start``/``end``, ``source`` and
        ``state`` (scheduled / active / ended)."""
        return list(self.request("GET", "/api/faults")["faults"])

    def insert_fault(
        self,
        type: str,
        signal: Optional[str] = None,
        *,
        start: Optional[float] = None,
        end: Optional[float] = None,
        value: Optional[float] = None,
        ramp: Optional[float] = None,
        seed: Optional[int] = None,
        rail: Optional[str] = None,
    ) -> Dict[str, Any]:
        """``POST /api/faults``: inserts a fault (a scenario ``[[faults]]`` table,
        docs/config.md, section Faults) and returns it with its ``id``.

        ``start`` and ``end`` count from the target's sim time now (``start`` None: now;
        ``end`` None: until deleted); the answer gives them as absolute sim times.
        Invalid keys or values raise :class:`ApiError` (400) with the validator's message.
        """
        body: Dict[str, Any] = {"type": type}
        for k, v in (("signal", signal), ("start", start), ("end", end), ("value", value),
                     ("ramp", ramp), ("seed", seed), ("rail", rail)):
            if v is not None:
                body[k] = v
        return self.request("POST", "/api/faults", body)

    def delete_fault(self, fault_id: Union[int, Mapping[str, Any]]) -> Dict[str, Any]:
        """``DELETE /api/faults/ID``: removes a fault (an id, or a fault dict as
        :meth:`insert_fault` returns) at the next step boundary; returns it."""
        fid = fault_id["id"] if isinstance(fault_id, Mapping) else fault_id
        return self.request("DELETE", f"/api/faults/{int(fid)}")["deleted"]

    # ------------------------------------------------------------------ recordings
    def recordings(self) -> Dict[str, Any]:
        """``GET /api/record``: ``active``, ``name``, ``rows``, ``seconds`` and the
        ``files`` (``[{"name", "bytes"}]``) in the recordings directory."""
        return self.request("GET", "/api/record")

    def record_start(self, name: str) -> Dict[str, Any]:
        """``POST /api/record/start``: records every stream row to ``name`` (a file name
        ending in ``.csv``, no directories) in the target's recordings directory; an
        existing file is not overwritten (409)."""
        return self.request("POST", "/api/record/start", {"name": name})

    def record_stop(self) -> Dict[str, Any]:
        """``POST /api/record/stop``: stops recording (file flushed and closed);
        returns ``{"name", "rows"}``."""
        return self.request("POST", "/api/record/stop")

    def download(self, name: str, path: Union[str, os.PathLike, None] = None) -> bytes:
        """``GET /api/record/NAME``: the recording's bytes (CSV, run.csv format); also
        written to ``path`` when given."""
        raw, _ = self._raw("GET", "/api/record/" + urllib.parse.quote(name, safe=""))
        if path is not None:
            Path(path).write_bytes(raw)
        return raw

    def recording(self, name: str) -> np.ndarray:
        """A recording downloaded and parsed: a structured array, one float64 field per
        run.csv column (:func:`parse_csv`)."""
        return parse_csv(self.download(name))

    # ------------------------------------------------------------------ stream
    def stream(
        self,
        signals: Union[str, Sequence[str]],
        rate: Optional[float] = None,
        *,
        format: str = "compact",
        timeout: Optional[float] = None,
    ) -> Stream:
        """Subscribes to ``signals`` (names from :meth:`signals`; ``t`` comes first
        anyway) at ``rate`` rows per second (default and most: the stream rate) over the
        WebSocket; returns a :class:`Stream` that yields :class:`StreamBlock` s (structured
        NumPy arrays with fields ``t``, then the signals in the order given).

        ``format``: ``"compact"`` (binary f64 frames, default) or ``"json"``. ``timeout``:
        seconds to wait for a frame (default: the target's ``timeout``). A bad signal
        name or rate raises :class:`ApiError` (400) with the server's message.
        """
        import websocket

        names = [signals] if isinstance(signals, str) else list(signals)
        query: Dict[str, str] = {"signals": ",".join(names), "format": format}
        if rate is not None:
            query["rate"] = repr(float(rate))
        parts = urllib.parse.urlsplit(self.url)
        scheme = "wss" if parts.scheme == "https" else "ws"
        ws_url = urllib.parse.urlunsplit((scheme, parts.netloc, parts.path + "/api/stream",
                                          urllib.parse.urlencode(query, safe=","), ""))
        header = [f"Authorization: Bearer {self.token}"] if self.token is not None else []
        timeout = self.timeout if timeout is None else timeout
        try:
            ws = websocket.create_connection(ws_url, timeout=timeout, header=header,
                                             suppress_origin=True, enable_multithread=False)
        except websocket.WebSocketBadStatusException as e:
            raise _api_error(e.status_code, getattr(e, "resp_body", None) or b"", "GET", "/api/stream") from None
        except (ConnectionError, OSError) as e:
            raise ConnectionError(f"GET {ws_url}: {e}") from None
        try:
            hello = json.loads(ws.recv())
            if hello.get("type") != "hello":
                raise ValueError(f"stream: expected a hello message first, got {hello!r}")
        except BaseException:
            ws.close()
            raise
        return Stream(ws, hello, timeout)


def _api_error(status: int, raw: Union[bytes, str], method: str, path: str) -> ApiError:
    if isinstance(raw, str):
        raw = raw.encode("utf-8")
    text = raw.decode("utf-8", "replace")
    message = text
    try:
        v = json.loads(text)
        if isinstance(v, dict) and isinstance(v.get("error"), str):
            message = v["error"]
    except ValueError:
        pass
    return ApiError(status, message, raw, method, path)
