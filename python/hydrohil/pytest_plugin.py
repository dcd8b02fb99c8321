"""pytest plugin: HIL tests against a live ``hydrohil serve --api`` target.

Registered through the ``pytest11`` entry point of the ``hydrohil`` package, so it is
active wherever the package is installed. A test asks for the ``hydrohil_target``
fixture and gets a connected :class:`hydrohil.Target`; the plugin starts
``hydrohil serve SCENARIO --api 127.0.0.1:0`` (the server picks a free port) in a
private temporary directory, waits until the API answers, and stops the server after the
test (SIGTERM, then SIGKILL if it has not exited within the stop timeout)::

    import pytest

    @pytest.mark.hydrohil_scenario("scenarios/fig9-hil.toml", set=["io.backend=loopback"])
    def test_holds_position(hydrohil_target):
        hydrohil_target.start()
        with hydrohil_target.stream(["theta2", "theta2_ref"]) as s:
            rows = s.collect(until=1.0)
        assert abs(rows["theta2"][-1] - rows["theta2_ref"][-1]) < 0.01

Configuration (docs/python.md, section "The live target"):

- the scenario: the marker ``@pytest.mark.hydrohil_scenario(PATH, set=[...], args=[...])``
  (PATH relative to the test file's directory; ``set``: ``--set KEY=VALUE`` overrides;
  ``args``: more ``hydrohil serve`` arguments, e.g. ``["--duration", "inf"]``), else
  ``--hydrohil-scenario PATH`` (relative to the directory pytest was started in), else the
  ini option ``hydrohil_scenario`` (relative to the ini file);
- the binary: ``--hydrohil-bin PATH``, else ``$HYDROHIL_BIN``, else ``hydrohil`` on
  ``PATH``;
- the fixtures' scope: ``--hydrohil-scope`` or the ini option ``hydrohil_scope``
  (``function`` by default; ``class``, ``module``, ``package``, ``session`` share one
  server; with ``class``/``module`` the marker is read from the class/module, with
  ``package``/``session`` only the option or the ini option name the scenario);
- ``--hydrohil-startup-timeout S`` (default 60) and ``--hydrohil-stop-timeout S``
  (default 10) bound the waits.

When a test using the fixture fails, the server's output (stdout and stderr) is added to
its report as the section "hydrohil serve".
"""

from __future__ import annotations

import atexit
import json
import os
import shlex
import shutil
import signal
import subprocess
import time
import weakref
from pathlib import Path
from typing import Any, Generator, Iterator, List, Literal, Optional, Sequence, cast

import pytest

from .target import ApiError, Target

SCOPES = ("function", "class", "module", "package", "session")
_Scope = Literal["function", "class", "module", "package", "session"]
_LOG_TAIL = 20000  # characters of the server's output shown in a report


def pytest_addoption(parser: pytest.Parser) -> None:
    """The plugin's command-line and ini options."""
    g = parser.getgroup("hydrohil", "hydrohil live target (hydrohil_target fixture)")
    g.addoption("--hydrohil-bin", dest="hydrohil_bin", default=None, metavar="PATH",
                help="the hydrohil binary (default: $HYDROHIL_BIN, else hydrohil on PATH)")
    g.addoption("--hydrohil-scenario", dest="hydrohil_scenario", default=None, metavar="PATH",
                help="scenario served when a test has no hydrohil_scenario marker")
    g.addoption("--hydrohil-scope", dest="hydrohil_scope", default=None, choices=SCOPES,
                help="scope of the hydrohil_server/hydrohil_target fixtures (default function)")
    g.addoption("--hydrohil-startup-timeout", dest="hydrohil_startup_timeout", type=float, default=60.0,
                metavar="S", help="seconds to wait for the target's API to answer (default 60)")
    g.addoption("--hydrohil-stop-timeout", dest="hydrohil_stop_timeout", type=float, default=10.0,
                metavar="S", help="seconds to wait after SIGTERM before SIGKILL (default 10)")
    parser.addini("hydrohil_scenario", type="paths", default=[],
                  help="scenario served when a test has no hydrohil_scenario marker (relative to the ini file)")
    parser.addini("hydrohil_scope", default="function",
                  help="scope of the hydrohil_server/hydrohil_target fixtures: " + ", ".join(SCOPES))


def pytest_configure(config: pytest.Config) -> None:
    """Registers the marker."""
    config.addinivalue_line(
        "markers",
        "hydrohil_scenario(path, set=(), args=()): the scenario the hydrohil_target fixture serves "
        "(path relative to the test file), with --set overrides and more `hydrohil serve` arguments",
    )


def _scope(fixture_name: str, config: pytest.Config) -> _Scope:
    s = config.getoption("hydrohil_scope") or config.getini("hydrohil_scope") or "function"
    if s not in SCOPES:
        raise pytest.UsageError(f"ini option hydrohil_scope = {s!r}: must be one of {', '.join(SCOPES)}")
    return cast(_Scope, s)


class HydrohilServerError(RuntimeError):
    """The target could not be started (or ended badly); the message has its output."""


def find_binary(config: pytest.Config) -> str:
    """The hydrohil binary: ``--hydrohil-bin``, else ``$HYDROHIL_BIN``, else ``PATH``.

    Raises :class:`HydrohilServerError` naming where the path came from when it is not an
    executable file.
    """
    base = Path(config.invocation_params.dir)
    for source, value in (("--hydrohil-bin", config.getoption("hydrohil_bin")),
                          ("HYDROHIL_BIN", os.environ.get("HYDROHIL_BIN"))):
        if value:
            p = Path(value).expanduser()
            p = p if p.is_absolute() else base / p
            if not p.is_file():
                raise HydrohilServerError(f"{source} = {value!r}: no such file ({p})")
            if not os.access(p, os.X_OK):
                raise HydrohilServerError(f"{source} = {value!r}: not executable ({p})")
            return str(p)
    found = shutil.which("hydrohil")
    if found is None:
        raise HydrohilServerError(
            "the hydrohil binary was not found: give --hydrohil-bin PATH, set HYDROHIL_BIN, "
            "or put hydrohil on PATH (cargo build --release -p hydrohil builds target/release/hydrohil)"
        )
    return found


_LIVE: "weakref.WeakSet[HydrohilServer]" = weakref.WeakSet()


@atexit.register
def _stop_leftovers() -> None:
    """A pytest that ends without running the fixtures' teardown (e.g. an internal error)
    still stops the servers it started."""
    for server in list(_LIVE):
        server.stop(timeout=5.0)


class HydrohilServer:
    """A ``hydrohil serve --api`` process started by the plugin.

    Attributes:
        command: the command line it runs.
        workdir: its private temporary directory (its working directory), holding
            ``runtime/`` (the runtime file), ``recordings/`` (``--data-dir``), ``out/``
            (``--out``) and ``serve.log`` (its stdout and stderr).
        url, port, token: read from its runtime file once it is ready.
        process: the :class:`subprocess.Popen`.
    """

    def __init__(self, binary: str, scenario: Path, workdir: Path, set: Sequence[str] = (),
                 args: Sequence[str] = ()):
        self.workdir = workdir
        self.runtime_dir = workdir / "runtime"
        self.data_dir = workdir / "recordings"
        self.out_dir = workdir / "out"
        self.log_path = workdir / "serve.log"
        self.scenario = scenario
        self.command: List[str] = [binary, "serve", str(scenario), "--api", "127.0.0.1:0",
                                   "--data-dir", str(self.data_dir), "--out", str(self.out_dir)]
        for s in set:
            self.command += ["--set", str(s)]
        self.command += [str(a) for a in args]
        self.process: Optional[subprocess.Popen] = None
        self.url: Optional[str] = None
        self.port: Optional[int] = None
        self.token: Optional[str] = None

    def log(self) -> str:
        """The server's output so far (stdout and stderr)."""
        try:
            return self.log_path.read_text(errors="replace")
        except OSError:
            return ""

    def _describe(self) -> str:
        tail = self.log()[-_LOG_TAIL:]
        return f"command: {shlex.join(self.command)}\n--- hydrohil serve output ---\n{tail}"

    def start(self, timeout: float) -> None:
        """Starts the process and waits (at most ``timeout`` s) until its runtime file
        exists and ``GET /api/status`` answers 200."""
        env = dict(os.environ, HYDROHIL_RUNTIME_DIR=str(self.runtime_dir))
        env.pop("HYDROHIL_TOKEN", None)  # a fresh token, read back from the runtime file
        with open(self.log_path, "wb") as log:
            self.process = subprocess.Popen(self.command, cwd=self.workdir, env=env, stdin=subprocess.DEVNULL,
                                            stdout=log, stderr=subprocess.STDOUT)
        _LIVE.add(self)
        deadline = time.monotonic() + timeout
        info = None
        while True:
            if self.process.poll() is not None:
                raise HydrohilServerError(
                    f"hydrohil serve exited with status {self.process.returncode} before its API was ready\n"
                    + self._describe())
            if info is None:
                info = self._runtime_info()
            if info is not None:
                target = Target(info["url"], info.get("token") or None)
                try:
                    target.status()
                    self.url, self.port, self.token = info["url"], int(info["port"]), info.get("token")
                    return
                except (ConnectionError, ApiError):
                    pass
            if time.monotonic() > deadline:
                self.stop(timeout=5.0)
                raise HydrohilServerError(f"hydrohil serve: the API did not answer within {timeout} s\n"
                                          + self._describe())
            time.sleep(0.05)

    def _runtime_info(self) -> Optional[dict]:
        pid = self.process.pid if self.process else None
        for p in sorted(self.runtime_dir.glob("target-*.json")):
            try:
                info = json.loads(p.read_text())
            except (OSError, ValueError):
                continue  # being written
            if isinstance(info, dict) and info.get("pid") == pid and "url" in info:
                return info
        return None

    def stop(self, timeout: float) -> Optional[int]:
        """SIGTERM, wait up to ``timeout`` s, then SIGKILL; returns the exit status (None
        if never started). Idempotent."""
        p = self.process
        if p is None:
            return None
        if p.poll() is None:
            p.send_signal(signal.SIGTERM)
            try:
                p.wait(timeout=timeout)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()
        return p.returncode

    def target(self) -> Target:
        """A :class:`hydrohil.Target` connected to this server."""
        if self.url is None:
            raise HydrohilServerError("the server is not running")
        return Target(self.url, self.token)


def _scenario_from(request: pytest.FixtureRequest) -> "tuple[Path, List[str], List[str], str]":
    """(scenario path, set overrides, more args, where it came from)."""
    config = request.config
    marker = request.node.get_closest_marker("hydrohil_scenario")
    if marker is not None:
        if len(marker.args) != 1 or set(marker.kwargs) - {"set", "args"}:
            raise pytest.UsageError(
                f"{request.node.nodeid}: hydrohil_scenario takes one path and the keywords set=, args= "
                f"(got args {marker.args!r}, keywords {sorted(marker.kwargs)})")
        path = Path(marker.args[0])
        if not path.is_absolute():
            path = Path(request.node.path).parent / path
        return (path, _strings(marker.kwargs.get("set", ()), "set"), _strings(marker.kwargs.get("args", ()), "args"),
                "the hydrohil_scenario marker")
    opt = config.getoption("hydrohil_scenario")
    if opt:
        path = Path(opt)
        return (path if path.is_absolute() else Path(config.invocation_params.dir) / path, [], [],
                "--hydrohil-scenario")
    ini = config.getini("hydrohil_scenario")
    if ini:
        return Path(ini[0]), [], [], "the ini option hydrohil_scenario"
    raise pytest.UsageError(
        f"{request.node.nodeid}: no scenario for hydrohil_target: mark the test "
        "@pytest.mark.hydrohil_scenario(\"path/to/scenario.toml\"), or give --hydrohil-scenario PATH "
        "or the ini option hydrohil_scenario")


def _strings(v: Any, key: str) -> List[str]:
    if isinstance(v, str) or not all(isinstance(x, str) for x in v):
        raise pytest.UsageError(f"hydrohil_scenario: {key}= must be a list of strings, got {v!r}")
    return list(v)


@pytest.fixture(scope=_scope)
def hydrohil_server(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory) -> Iterator[HydrohilServer]:
    """A ``hydrohil serve --api`` process serving the configured scenario, ready; stopped
    (SIGTERM, then SIGKILL) after the test (or the scope)."""
    config = request.config
    scenario, sets, args, source = _scenario_from(request)
    try:
        if not scenario.is_file():
            raise HydrohilServerError(f"scenario from {source}: {scenario}: no such file")
        binary = find_binary(config)
        server = HydrohilServer(binary, scenario.resolve(), tmp_path_factory.mktemp("hydrohil"), sets, args)
        server.start(config.getoption("hydrohil_startup_timeout"))
    except HydrohilServerError as e:
        pytest.fail(f"hydrohil_target: {e}", pytrace=False)
    try:
        yield server
    finally:
        code = server.stop(config.getoption("hydrohil_stop_timeout"))
    if code not in (0, None):
        pytest.fail(f"hydrohil serve ended with status {code}\n" + server._describe(), pytrace=False)


@pytest.fixture(scope=_scope)
def hydrohil_target(hydrohil_server: HydrohilServer) -> Target:
    """A :class:`hydrohil.Target` connected to the ``hydrohil_server`` of this test (the
    target is idle at t = 0 when the test starts, with function scope)."""
    return hydrohil_server.target()


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item: pytest.Item, call: pytest.CallInfo) -> Generator[None, Any, None]:
    """Adds the server's output to the report of a failed test that used the fixture."""
    outcome = yield
    rep = outcome.get_result()
    if rep.failed and rep.when == "call":
        server = getattr(item, "funcargs", {}).get("hydrohil_server")
        if isinstance(server, HydrohilServer):
            rep.sections.append(("hydrohil serve", server._describe()))
