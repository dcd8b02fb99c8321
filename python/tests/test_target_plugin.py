"""The pytest plugin itself (hydrohil.pytest_plugin), through pytester: user-written test
files run in a pytest subprocess that loads the plugin from its entry point."""

import json
import os
import stat
import textwrap
from pathlib import Path

import pytest

pytest_plugins = ["pytester"]

SCENARIO = (Path(__file__).parent / "../../scenarios/fig9-hil.toml").resolve()


def _user_test(pytester, body, marker=True):
    mark = (f'@pytest.mark.hydrohil_scenario({str(SCENARIO)!r}, set=["io.backend=loopback"], '
            f'args=["--duration", "inf"])\n') if marker else ""
    pytester.makepyfile(test_user="import json, os, pytest\n\n" + mark + textwrap.dedent(body))


def _pid_alive(pid):
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    return True


def test_a_user_test_using_the_fixture_passes_and_the_server_is_stopped(pytester, tmp_path):
    record = tmp_path / "server.json"
    _user_test(pytester, f"""
        def test_my_controller(hydrohil_target, hydrohil_server):
            assert hydrohil_target.status()["state"] == "idle"
            hydrohil_target.start()
            with hydrohil_target.stream(["theta1"]) as s:
                rows = s.collect(until=0.05)
            assert rows["t"][-1] >= 0.05
            with open({str(record)!r}, "w") as f:
                json.dump({{"pid": hydrohil_server.process.pid,
                           "runtime": str(hydrohil_server.runtime_dir)}}, f)
    """)
    result = pytester.runpytest_subprocess("-p", "no:cacheprovider")
    result.assert_outcomes(passed=1)
    info = json.loads(record.read_text())
    # After the test: SIGTERM'd and reaped; a clean shutdown removes its runtime file.
    assert not _pid_alive(info["pid"])
    assert list(Path(info["runtime"]).glob("target-*.json")) == []


def test_missing_binary_is_a_clear_error(pytester, monkeypatch):
    _user_test(pytester, """
        def test_x(hydrohil_target):
            pass
    """)
    result = pytester.runpytest_subprocess("--hydrohil-bin", "/nonexistent/hydrohil")
    result.assert_outcomes(errors=1)
    result.stdout.fnmatch_lines(["*hydrohil_target: --hydrohil-bin = '/nonexistent/hydrohil': no such file*"])

    monkeypatch.setenv("HYDROHIL_BIN", "no/such/hydrohil")
    result = pytester.runpytest_subprocess()
    result.assert_outcomes(errors=1)
    result.stdout.fnmatch_lines(["*HYDROHIL_BIN = 'no/such/hydrohil': no such file*"])

    monkeypatch.delenv("HYDROHIL_BIN")
    monkeypatch.setenv("PATH", str(pytester.path))  # no hydrohil on it
    result = pytester.runpytest_subprocess()
    result.assert_outcomes(errors=1)
    result.stdout.fnmatch_lines(["*the hydrohil binary was not found: give --hydrohil-bin PATH, set HYDROHIL_BIN*"])


def _fake_binary(pytester, name, script):
    p = pytester.path / name
    p.write_text("#!/bin/sh\n" + script)
    p.chmod(p.stat().st_mode | stat.S_IXUSR)
    return p


def test_a_server_that_exits_shows_its_output(pytester):
    fake = _fake_binary(pytester, "exits", 'echo "error: $2: bad scenario key" >&2\nexit 2\n')
    _user_test(pytester, """
        def test_x(hydrohil_target):
            pass
    """)
    result = pytester.runpytest_subprocess("--hydrohil-bin", str(fake))
    result.assert_outcomes(errors=1)
    result.stdout.fnmatch_lines([
        "*hydrohil serve exited with status 2 before its API was ready*",
        "*--- hydrohil serve output ---*",
        f"error: {SCENARIO}: bad scenario key",
    ])


def test_a_server_that_never_answers_times_out_and_is_killed(pytester, tmp_path):
    pidfile = tmp_path / "pid"
    fake = _fake_binary(pytester, "hangs", f'echo $$ > {pidfile}\nexec sleep 600\n')
    _user_test(pytester, """
        def test_x(hydrohil_target):
            pass
    """)
    result = pytester.runpytest_subprocess("--hydrohil-bin", str(fake), "--hydrohil-startup-timeout", "1")
    result.assert_outcomes(errors=1)
    result.stdout.fnmatch_lines(["*hydrohil serve: the API did not answer within 1.0 s*"])
    assert not _pid_alive(int(pidfile.read_text()))


def test_a_failing_test_reports_the_server_output(pytester):
    _user_test(pytester, """
        def test_fails(hydrohil_target):
            assert hydrohil_target.state == "running"
    """)
    result = pytester.runpytest_subprocess()
    result.assert_outcomes(failed=1)
    result.stdout.fnmatch_lines(["*- hydrohil serve -*", "*api: listening on http://127.0.0.1:*"])


def test_no_scenario_is_a_usage_error(pytester):
    _user_test(pytester, """
        def test_x(hydrohil_target):
            pass
    """, marker=False)
    result = pytester.runpytest_subprocess()
    assert result.ret != 0
    result.stdout.fnmatch_lines(["*no scenario for hydrohil_target: mark the test @pytest.mark.hydrohil_scenario*"])


def test_scenario_from_the_command_line_and_a_missing_one(pytester):
    _user_test(pytester, """
        def test_x(hydrohil_target):
            assert hydrohil_target.status()["scenario"].endswith("fig9-hil.toml")
    """, marker=False)
    result = pytester.runpytest_subprocess(f"--hydrohil-scenario={SCENARIO}")
    result.assert_outcomes(passed=1)
    result = pytester.runpytest_subprocess("--hydrohil-scenario=nowhere.toml")
    result.assert_outcomes(errors=1)
    result.stdout.fnmatch_lines(["*scenario from --hydrohil-scenario: *nowhere.toml: no such file*"])


@pytest.mark.parametrize("scope, servers", [("function", 2), ("module", 1)])
def test_scope_is_configurable(pytester, tmp_path, scope, servers):
    pids = tmp_path / "pids"
    pytester.makepyfile(test_user=f"""
        import pytest
        pytestmark = pytest.mark.hydrohil_scenario({str(SCENARIO)!r}, set=["io.backend=loopback"])

        def test_a(hydrohil_server):
            open({str(pids)!r}, "a").write(f"{{hydrohil_server.process.pid}}\\n")

        def test_b(hydrohil_server):
            open({str(pids)!r}, "a").write(f"{{hydrohil_server.process.pid}}\\n")
    """)
    pytester.makeini(f"[pytest]\nhydrohil_scope = {scope}\n")
    result = pytester.runpytest_subprocess()
    result.assert_outcomes(passed=2)
    assert len(set(pids.read_text().split())) == servers


def test_a_server_that_dies_during_the_test_fails_the_teardown(pytester):
    _user_test(pytester, """
        def test_kills_it(hydrohil_server):
            hydrohil_server.process.send_signal(9)  # SIGKILL
            hydrohil_server.process.wait()
    """)
    result = pytester.runpytest_subprocess()
    result.assert_outcomes(passed=1, errors=1)
    result.stdout.fnmatch_lines(["*hydrohil serve ended with status -9*", "*api: listening on http://127.0.0.1:*"])
