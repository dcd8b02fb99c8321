"""hydrohil.Target against a live target started by the plugin's hydrohil_target fixture.

The target serves Figure 9 (HIL) with the in-process PD controller (io.backend =
loopback) and every reference held at its initial value, so the plant rests at its
references and a sensor fault's consequence stands out. Nothing here depends on wall
time: the tests wait for sim times in the streamed rows, and the loop is deterministic
in sim time (a loaded machine only makes it skip periods).
"""

import numpy as np
import pytest

import hydrohil
from hydrohil.target import parse_csv

HOLD = [
    "io.backend=loopback",
    "axis.theta1.reference.segments=[]",
    "axis.xp.reference.segments=[]",
]
pytestmark = pytest.mark.hydrohil_scenario("../../scenarios/fig9-hil.toml", set=HOLD, args=["--duration", "inf"])

STEP = 5e-4  # solver.step of fig9-hil.toml [s]
ROW = 10 * STEP  # one stream/record row every rt.record.decimation = 10 steps
LSB = 4.71 / 4095  # one count of the 12-bit theta channels (range [0, 4.71] rad)


def test_status_of_a_fresh_target(hydrohil_target, hydrohil_server):
    st = hydrohil_target.status()
    assert st["state"] == "idle"
    assert st["sim_time"] == 0.0
    assert st["period"] == STEP
    assert st["scenario"].endswith("fig9-hil.toml")
    assert hydrohil_target.state == "idle"
    # The fixture's token is the one the server wrote to its runtime file.
    assert hydrohil_target.token and hydrohil_target.token == hydrohil_server.token
    assert [s["name"] for s in hydrohil_target.signals()][:3] == ["t", "theta1_ref", "theta1"]
    assert hydrohil_target.stream_rate() == pytest.approx(1 / ROW)


def test_start_stop_reset(hydrohil_target):
    t = hydrohil_target
    assert t.start() == {"state": "running"}
    with pytest.raises(hydrohil.ApiError) as e:
        t.start()
    assert e.value.status == 409
    with t.stream(["theta1"]) as s:
        rows = s.collect(until=0.1)
    assert rows["t"][-1] >= 0.1
    stopped = t.stop()
    assert stopped == {"state": "stopped", "was_running": True}
    assert t.sim_time >= 0.1
    assert t.stop()["was_running"] is False
    assert t.reset()["state"] == "idle"
    assert t.sim_time == 0.0


def test_params_set_and_refused(hydrohil_target):
    t = hydrohil_target
    params = t.params()
    assert params["cylinder.mass"]["value"] == 15.0
    assert params["cylinder.mass"]["unit"] == "kg"
    assert t.set({"cylinder.mass": 30.0}) == {"cylinder.mass": 30.0}
    assert t.get("cylinder.mass") == 30.0
    assert t.set(supply__pressure=1.2e7) == {"supply.pressure": 1.2e7}
    with pytest.raises(hydrohil.ApiError) as e:
        t.set({"cylinder.mass": -3, "supply.pressure": 1e7})
    assert e.value.status == 400
    assert e.value.message == "cylinder.mass = -3 is out of range: must be in (0, 100000) kg"
    assert "out of range" in str(e.value) and "PUT /api/params" in str(e.value)
    # All or nothing: neither value changed.
    assert t.get("cylinder.mass") == 30.0
    assert t.get("supply.pressure") == 1.2e7
    with pytest.raises(hydrohil.ApiError) as e:
        t.set({"cylinder.masss": 1})
    assert e.value.status == 400 and '"cylinder.masss"' in e.value.message
    with pytest.raises(hydrohil.ApiError) as e:
        t.param("no.such")
    assert e.value.status == 404
    with pytest.raises(ValueError):
        t.set({})


def _window(rows, t0, t1):
    # A client starved by a loaded machine may lose stream frames (counted, never waited
    # for): the mean over the rows that arrived is the same physics, so ask for a few only.
    w = (rows["t"] >= t0) & (rows["t"] < t1)
    assert w.sum() >= 20, f"only {w.sum()} rows in [{t0}, {t1})"
    return rows[w]


def test_sensor_offset_fault_moves_the_plant_and_removal_restores_it(hydrohil_target):
    """docs/config.md: a sensor fault changes only what the controller sees; the streamed
    signals are the plant's truth. The PD loop drives the *reading* theta2 + value to
    its reference, so with an offset of value the true theta2 settles at ref - value;
    deleted, the offset is gone and theta2 returns to ref. Settling takes ~0.5 s
    (kp = 3/rad on a valve of ~3 rad/s full flow), so windows start 1 s after a switch;
    the tolerance is 2 converter counts (the loop closes through 12-bit boards)."""
    t = hydrohil_target
    value = 0.05
    t.start()
    with t.stream(["theta2", "theta2_ref", "u2"], rate=200) as s:
        before = s.collect(until=1.0)
        fault = t.insert_fault("sensor_offset", "theta2", value=value)
        assert fault["type"] == "sensor_offset" and fault["signal"] == "theta2"
        assert fault["source"] == "api" and fault["end"] is None
        on = fault["start"]
        assert on >= before["t"][-1] - 1e-9  # start = now, as an absolute sim time
        listed = {f["id"]: f for f in t.faults()}
        assert listed[fault["id"]]["state"] == "active"
        assert [f["id"] for f in t.status()["faults"]] == [fault["id"]]
        during = s.collect(until=on + 2.0)
        deleted = t.delete_fault(fault["id"])
        assert deleted["id"] == fault["id"]
        off = t.sim_time  # the removal takes effect at or before this sim time
        assert fault["id"] not in {f["id"] for f in t.faults()}
        after = s.collect(until=off + 2.0)
    t.stop()

    def err(rows):
        return rows["theta2"] - rows["theta2_ref"]

    base = err(_window(before, 0.5, 1.0))
    assert abs(base.mean()) < 2 * LSB
    shifted = err(_window(during, on + 1.0, on + 2.0))
    assert shifted.mean() == pytest.approx(-value, abs=2 * LSB)
    restored = err(_window(after, off + 1.0, off + 2.0))
    assert abs(restored.mean()) < 2 * LSB
    # The command moved while the truth moved: the valve opened negative at the switch.
    assert during["u2"][(during["t"] >= on) & (during["t"] < on + 0.2)].min() < -0.5 * 3.0 * value


def test_fault_refused_with_the_validators_message(hydrohil_target):
    with pytest.raises(hydrohil.ApiError) as e:
        hydrohil_target.insert_fault("sensor_offset", "theta9", value=0.1)
    assert e.value.status == 400
    assert "theta9" in e.value.message and "must be one of" in e.value.message
    with pytest.raises(hydrohil.ApiError) as e:
        hydrohil_target.insert_fault("sensor_offset", "theta1")
    assert e.value.status == 400 and "needs a value" in e.value.message
    with pytest.raises(hydrohil.ApiError) as e:
        hydrohil_target.delete_fault(99)
    assert e.value.status == 404


@pytest.mark.parametrize("fmt", ["compact", "json"])
def test_stream_blocks(hydrohil_target, fmt):
    t = hydrohil_target
    t.start()
    wanted = ["xp", "theta1", "p1a"]
    blocks = []
    with t.stream(wanted, rate=50, format=fmt) as s:
        assert s.signals == ["t"] + wanted
        assert s.format == fmt and s.rate == 50.0
        for b in s:
            blocks.append(b)
            if b.data["t"][-1] >= 0.5:
                break
    assert s.closed
    t.stop()
    assert len(blocks) >= 2
    for b in blocks:
        assert b.names == ["t"] + wanted
        assert b.data.dtype == np.dtype([(n, "<f8") for n in ["t"] + wanted])
        assert b.array().shape == (len(b), 4)
        np.testing.assert_array_equal(b.array()[:, 1], b["xp"])
    # 50 rows/s of a 200 rows/s stream: every 4th row, 20 ms apart. seq counts every frame
    # made for this subscriber, dropped every one its full queue lost (a slow client), so
    # between two received frames seq advances by one plus the frames dropped in between,
    # and rows are 20 ms apart across frames too when none was dropped.
    for b in blocks:
        np.testing.assert_allclose(np.diff(b["t"]), 0.02, atol=1e-9)
    for a, b in zip(blocks, blocks[1:]):
        assert b.seq - a.seq - 1 == b.dropped - a.dropped >= 0, (a.seq, a.dropped, b.seq, b.dropped)
        gap = b["t"][0] - a["t"][-1]
        if b.seq == a.seq + 1:
            assert gap == pytest.approx(0.02, abs=1e-9)
        else:
            assert gap > 0.02
    rows = np.concatenate([b.data for b in blocks])
    # Resting plant: theta1 at its reference 135°, xp at 100 mm, within 2 counts.
    assert np.all(np.abs(rows["theta1"] - np.radians(135.0)) < 2 * LSB + 1e-3)
    assert np.all(np.abs(rows["xp"] - 0.1) < 2 * 0.2 / 4095 + 1e-3)


def test_stream_refuses_unknown_signal(hydrohil_target):
    with pytest.raises(hydrohil.ApiError) as e:
        hydrohil_target.stream(["theta1", "theta7"])
    assert e.value.status == 400 and 'unknown signal "theta7"' in e.value.message


def test_token_missing_or_wrong_is_refused(hydrohil_target, hydrohil_server, tmp_path, monkeypatch):
    monkeypatch.delenv("HYDROHIL_TOKEN", raising=False)
    url = hydrohil_target.url
    anonymous = hydrohil.Target(url, runtime_dir=tmp_path)  # no runtime file there: no token
    assert anonymous.token is None
    for client in (anonymous, hydrohil.Target(url, token="0" * 32)):
        with pytest.raises(hydrohil.ApiError) as e:
            client.status()
        assert e.value.status == 401
        with pytest.raises(hydrohil.ApiError) as e:
            client.stream(["theta1"])
        assert e.value.status == 401
    # Found in the runtime file of the URL's port, as `hydrohil ctl` finds it.
    found = hydrohil.Target(url, runtime_dir=hydrohil_server.runtime_dir)
    assert found.token == hydrohil_server.token
    assert found.status()["state"] == "idle"
    # ... and from the environment, before the runtime file.
    monkeypatch.setenv("HYDROHIL_TOKEN", hydrohil_server.token)
    assert hydrohil.Target(url, runtime_dir=tmp_path).status()["state"] == "idle"


def test_recording_downloaded_and_parsed(hydrohil_target, tmp_path):
    t = hydrohil_target
    t.start()
    with t.stream(["theta1"]) as s:
        s.collect(until=0.2)
        assert t.record_start("hold.csv") == {"recording": "hold.csv"}
        with pytest.raises(hydrohil.ApiError) as e:
            t.record_start("other.csv")
        assert e.value.status == 409
        s.collect(until=t.sim_time + 0.5)
        stopped = t.record_stop()
    t.stop()
    assert stopped["name"] == "hold.csv" and stopped["rows"] >= 0.5 / ROW * 0.9
    info = t.recordings()
    assert info["active"] is False
    files = {f["name"]: f["bytes"] for f in info["files"]}
    raw = t.download("hold.csv", tmp_path / "hold.csv")
    assert files["hold.csv"] == len(raw) == (tmp_path / "hold.csv").stat().st_size
    rec = t.recording("hold.csv")
    assert len(rec) == stopped["rows"]
    assert list(rec.dtype.names) == [s["name"] for s in t.signals()]
    # Every row the loop pushed, one per record period (unless the loop's stream ring
    # overflowed, which the status counts).
    if t.status()["stream"]["rows_dropped"] == 0:
        np.testing.assert_allclose(np.diff(rec["t"]), ROW, atol=1e-9)
    assert np.all(rec["theta2_ref"] == rec["theta2_ref"][0])
    np.testing.assert_array_equal(parse_csv(raw), rec)
    with pytest.raises(hydrohil.ApiError) as e:
        t.record_start("hold.csv")
    assert e.value.status == 409  # never overwritten
    with pytest.raises(hydrohil.ApiError) as e:
        t.record_start("../escape.csv")
    assert e.value.status == 400 and "not allowed" in e.value.message
    with pytest.raises(hydrohil.ApiError) as e:
        t.download("missing.csv")
    assert e.value.status == 404


def test_parse_csv_errors():
    assert parse_csv("t,a\n0,1\n0.5,\n")["a"][1] != parse_csv("t,a\n0,1\n0.5,\n")["a"][1]  # NaN
    with pytest.raises(ValueError, match=r"line 3, column 'a': 'x' is not a number"):
        parse_csv("t,a\n0,1\n1,x\n")
    with pytest.raises(ValueError, match="line 2: 1 cells, the header has 2"):
        parse_csv("t,a\n0\n")
    with pytest.raises(ValueError, match="empty"):
        parse_csv("")


def test_unreachable_target_is_a_connection_error():
    with pytest.raises(ConnectionError):
        hydrohil.Target("http://127.0.0.1:9", token="x", timeout=2).status()
    with pytest.raises(ValueError, match="expected http://HOST:PORT"):
        hydrohil.Target("127.0.0.1:8080")


def test_host_and_origin_pass_the_targets_checks(hydrohil_target):
    """The target refuses a Host that is not an IP address or localhost, and any foreign
    Origin (docs/security.md); the client sends the URL's own host and no Origin, so a
    `localhost` URL works for HTTP and for the WebSocket."""
    port = hydrohil_target.url.rsplit(":", 1)[1]
    local = hydrohil.Target(f"http://localhost:{port}", hydrohil_target.token)
    assert local.status()["state"] == "idle"
    local.start()
    with local.stream(["theta1"]) as s:
        assert len(s.collect(rows=1)) >= 1
    local.stop()


def test_stream_ends_when_the_target_shuts_down(hydrohil_target, hydrohil_server):
    hydrohil_target.start()
    s = hydrohil_target.stream(["theta1"], timeout=30)
    assert len(s.collect(rows=1)) >= 1
    assert hydrohil_server.stop(timeout=10) == 0  # SIGTERM: a clean shutdown, status 0
    rest = list(s)  # the rows still queued, then the end of the stream (no exception)
    assert s.closed
    assert all(len(b) > 0 for b in rest)
    assert s.next_block() is None


def test_load_a_scenario(hydrohil_target, hydrohil_server):
    t = hydrohil_target
    scenario = str(hydrohil_server.scenario)  # absolute: the target runs in its own directory
    loaded = t.load(scenario, set=HOLD + ["arm.m2=40"])
    assert loaded["state"] == "idle" and loaded["loaded"].endswith("fig9-hil.toml")
    assert t.get("arm.m2") == 40.0
    with pytest.raises(hydrohil.ApiError) as e:
        t.load("/etc/passwd")
    assert e.value.status == 400 and e.value.message.startswith("not allowed")
    t.start()
    with pytest.raises(hydrohil.ApiError) as e:
        t.load(scenario, set=HOLD)
    assert e.value.status == 409
    t.stop()
    assert t.request("GET", "/api/params/arm.m2")["value"] == 40.0


def test_every_public_name_is_documented():
    import inspect

    from hydrohil import pytest_plugin, target

    missing = []
    for mod in (target, pytest_plugin):
        for name, obj in vars(mod).items():
            if name.startswith("_") or getattr(obj, "__module__", None) != mod.__name__:
                continue
            if not inspect.getdoc(obj):
                missing.append(f"{mod.__name__}.{name}")
            if inspect.isclass(obj):
                for m, member in vars(obj).items():
                    public = not m.startswith("_") and (callable(member) or isinstance(member, property))
                    if public and not inspect.getdoc(member):
                        missing.append(f"{mod.__name__}.{name}.{m}")
    assert missing == []
    assert set(target.__all__) >= {"Target", "ApiError", "Stream", "StreamBlock"}
    assert hydrohil.Target is target.Target and hydrohil.ApiError is target.ApiError


def test_stream_of_an_idle_target_times_out(hydrohil_target):
    """An idle target makes no rows, so it sends no frames: the wait is bounded."""
    with hydrohil_target.stream(["theta1"], timeout=0.5) as s:
        with pytest.raises(TimeoutError, match="no stream frame within 0.5 s"):
            next(s)
