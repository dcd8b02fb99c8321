#!/usr/bin/env python3
"""Soak test of the real-time target under its control API (issue 9; docs/testing.md, "Soak").

Runs, for DURATION seconds of traffic:
  * `hydrohil serve scenarios/fig9-hil.toml --api` (UDP board on two free loopback ports),
  * `hydrohil controller pd` as the separate process playing the PD controller board,
  * 50 WebSocket subscribers of /api/stream (mixed formats, rates and signals), one of
    them closed (gracefully or abruptly) and replaced every RECONNECT seconds,
  * a recorder (POST /api/record/start|stop), rotated every ROTATE seconds; each file is
    checked (contiguous sim time, one row every decimation steps, row count as answered)
    and removed,
  * a driver that keeps changing parameters (valid and invalid: unknown names, out of
    range, wrong types, all-or-nothing mixes, gains on an external controller), inserting
    and deleting faults (and invalid fault requests), and sending junk datagrams to the
    target's I/O port (each decoder reason; as root spoofed from the controller's address
    through a raw socket, otherwise from another port: unknown_source),
and samples every 10 s the target's RSS (/proc/PID/status VmRSS), TET, lateness and
counters (GET /api/status) into OUT/soak.csv, then draws OUT/soak.png.

After the traffic stops it checks: exit status 0 after SIGTERM and no panic on stderr
(target and controller); every recording contiguous; no stream row dropped; periods
elapsed = steps done + skipped; received = accepted + Σ rejected by reason (and each junk
reason counted exactly as often as it was sent); every subscriber's frame gaps accounted
by its `dropped`; the hub's subscriber list back to the subscribers open; no 5xx and no
unexpected status; RSS growth from the end of the warm-up to the end < 1 MiB.
Prints `soak: 1 passed, 0 failed` or the failing checks and `soak: 0 passed, 1 failed`.

Only the standard library, plus matplotlib for the plot (scripts/soak.sh installs it).
"""
import argparse
import base64
import csv
import http.client
import json
import math
import os
import random
import selectors
import shutil
import socket
import struct
import subprocess
import sys
import tempfile
import time
import traceback

SUBSCRIBERS = 50
SAMPLE_EVERY = 10.0
RSS_LIMIT_KIB = 1024
JUNK_REASONS = ["bad_magic", "bad_version", "wrong_kind", "truncated", "oversized",
                "channel_count", "non_finite"]
ALL_REASONS = ["bad_magic", "bad_version", "wrong_kind", "truncated", "oversized",
               "channel_count", "stale", "duplicate", "non_finite", "unknown_source"]
HEADER = struct.Struct("<4sHHQdHH")


def parse_duration(s):
    s = s.strip()
    mult = {"s": 1, "m": 60, "h": 3600}
    if s and s[-1] in mult:
        return float(s[:-1]) * mult[s[-1]]
    return float(s)


def free_port(kind=socket.SOCK_DGRAM):
    s = socket.socket(socket.AF_INET, kind)
    s.bind(("127.0.0.1", 0))
    p = s.getsockname()[1]
    s.close()
    return p


class Api:
    """A keep-alive HTTP/1.1 client of the control API (bearer token)."""

    def __init__(self, port, token):
        self.port, self.token = port, token
        self.conn = None
        self.by_status = {}

    def call(self, method, path, body=None, raw=None):
        headers = {"Authorization": "Bearer " + self.token}
        data = None
        if body is not None or raw is not None:
            data = raw if raw is not None else json.dumps(body).encode()
            headers["Content-Type"] = "application/json"
        for attempt in range(3):
            try:
                if self.conn is None:
                    self.conn = http.client.HTTPConnection("127.0.0.1", self.port, timeout=20)
                self.conn.request(method, path, body=data, headers=headers)
                r = self.conn.getresponse()
                payload = r.read()
                break
            except (OSError, http.client.HTTPException):
                if self.conn is not None:
                    self.conn.close()
                self.conn = None
                if attempt == 2:
                    raise
                time.sleep(0.2)
        self.by_status[r.status] = self.by_status.get(r.status, 0) + 1
        ctype = r.getheader("Content-Type", "")
        if "json" in ctype:
            return r.status, json.loads(payload)
        return r.status, payload


class Subscriber:
    """A WebSocket client of /api/stream written from RFC 6455 (client frames masked)."""

    def __init__(self, port, token, query, sel, stats):
        self.stats = stats
        self.sock = socket.create_connection(("127.0.0.1", port), timeout=10)
        key = base64.b64encode(os.urandom(16)).decode()
        req = (f"GET /api/stream?{query} HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\n"
               f"Upgrade: websocket\r\nConnection: Upgrade\r\nSec-WebSocket-Key: {key}\r\n"
               f"Sec-WebSocket-Version: 13\r\nAuthorization: Bearer {token}\r\n\r\n")
        self.sock.sendall(req.encode())
        buf = b""
        while b"\r\n\r\n" not in buf:
            chunk = self.sock.recv(4096)
            if not chunk:
                raise OSError("stream: connection closed during the upgrade")
            buf += chunk
        head, _, rest = buf.partition(b"\r\n\r\n")
        if not head.startswith(b"HTTP/1.1 101"):
            raise OSError("stream: upgrade refused: " + head.split(b"\r\n")[0].decode(errors="replace"))
        self.buf = bytearray(rest)
        self.sock.setblocking(False)
        self.sel = sel
        sel.register(self.sock, selectors.EVENT_READ, self)
        self.hello = None
        self.last = None  # (seq, dropped) of the last data frame
        self.frames = 0
        self.closing = False
        self.open = True
        self.parse()

    def send(self, opcode, payload=b""):
        mask = os.urandom(4)
        masked = bytes(b ^ mask[i % 4] for i, b in enumerate(payload))
        try:
            self.sock.settimeout(5)
            self.sock.sendall(bytes([0x80 | opcode, 0x80 | len(payload)]) + mask + masked)
            self.sock.setblocking(False)
        except OSError:
            pass

    def readable(self):
        try:
            chunk = self.sock.recv(1 << 16)
        except BlockingIOError:
            return
        except OSError:
            chunk = b""
        if not chunk:
            if not self.closing:
                self.stats["server_closed"] += 1
            self.shut()
            return
        self.buf += chunk
        self.parse()

    def parse(self):
        b = self.buf
        while len(b) >= 2:
            fin, op, ln, off = b[0] & 0x80, b[0] & 0x0F, b[1] & 0x7F, 2
            if b[1] & 0x80:
                self.error("a masked server frame")
                return
            if ln == 126:
                if len(b) < 4:
                    return
                ln, off = struct.unpack_from(">H", b, 2)[0], 4
            elif ln == 127:
                if len(b) < 10:
                    return
                ln, off = struct.unpack_from(">Q", b, 2)[0], 10
            if len(b) < off + ln:
                return
            payload = bytes(b[off:off + ln])
            del b[:off + ln]
            if not fin:
                self.error("a fragmented frame")
                return
            self.message(op, payload)

    def message(self, op, payload):
        if op == 0x9:  # ping
            self.send(0xA, payload)
            return
        if op == 0xA:
            return
        if op == 0x8:  # close
            if not self.closing:
                self.stats["server_closed"] += 1
            self.shut()
            return
        if self.hello is None:
            if op != 0x1:
                self.error("first message not the text hello")
                return
            self.hello = json.loads(payload)
            if self.hello.get("type") != "hello":
                self.error("first message not the hello")
            return
        if op == 0x2:
            if len(payload) < 24:
                self.error("a compact frame shorter than its header")
                return
            seq, dropped, rows, width = struct.unpack_from("<QQII", payload)
            if len(payload) != 24 + 8 * rows * width or width != len(self.hello["signals"]):
                self.error("a compact frame of the wrong size")
                return
        elif op == 0x1:
            v = json.loads(payload)
            if v.get("type") != "data":
                self.error("a text frame that is not data")
                return
            seq, dropped, rows = v["seq"], v["dropped"], len(v["rows"])
        else:
            self.error(f"opcode {op}")
            return
        if self.last is not None:
            gap = seq - self.last[0] - 1
            if gap < 0 or gap != dropped - self.last[1]:
                self.error(f"frame gap {gap} not accounted by dropped {self.last[1]} -> {dropped}")
        self.last = (seq, dropped)
        self.frames += 1
        self.stats["frames"] += 1
        self.stats["rows"] += rows
        self.stats["dropped_max"] = max(self.stats["dropped_max"], dropped)

    def error(self, what):
        self.stats["errors"].append(what)
        self.shut()

    def close(self, graceful):
        self.closing = True
        if graceful:
            self.send(0x8, struct.pack(">H", 1000))
        else:
            try:  # RST instead of FIN
                self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_LINGER, struct.pack("ii", 1, 0))
            except OSError:
                pass
        self.shut()

    def shut(self):
        if self.open:
            self.open = False
            try:
                self.sel.unregister(self.sock)
            except (KeyError, ValueError):
                pass
            self.sock.close()


class Junk:
    """Junk datagrams to the target's I/O port, counted by the reason they must be rejected for."""

    def __init__(self, target_port, peer_port, n_inputs, rng):
        self.target, self.peer, self.n, self.rng = target_port, peer_port, n_inputs, rng
        self.plain = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.plain.bind(("127.0.0.1", 0))
        try:  # spoof the controller's address: reaches the decoder (root only)
            self.raw = socket.socket(socket.AF_INET, socket.SOCK_RAW, socket.IPPROTO_UDP)
        except OSError:
            self.raw = None
        self.sent = {r: 0 for r in ALL_REASONS}

    def frame(self, reason):
        n, seq = self.n, 0
        volts = [0.0] * n
        magic, version, kind, count, extra = b"HHIL", 1, 2, n, b""
        if reason == "bad_magic":
            magic = b"HHIX"
        elif reason == "bad_version":
            version = 2 + self.rng.randrange(100)
        elif reason == "wrong_kind":
            kind = self.rng.choice([0, 1, 3, 77])
        elif reason == "channel_count":
            count = n + 1 + self.rng.randrange(5)
            volts = [0.0] * count
        elif reason == "oversized":
            extra = bytes(self.rng.randrange(256) for _ in range(1 + self.rng.randrange(8)))
        elif reason == "non_finite":
            volts[self.rng.randrange(n)] = self.rng.choice([math.nan, math.inf, -math.inf])
        body = HEADER.pack(magic, version, kind, seq, 0.0, 0, count) + struct.pack(f"<{len(volts)}f", *volts) + extra
        if reason == "truncated":
            body = body[: self.rng.choice([0, 3, 4, 17, 27, 28 + 4 * n - 1])]
            if len(body) >= 4:  # a truncated frame still carries the magic
                body = b"HHIL" + body[4:]
        return body

    def send_one(self):
        if self.raw is None or self.rng.random() < 0.2:
            reason = "unknown_source"
            self.plain.sendto(self.frame(self.rng.choice(JUNK_REASONS + ["stale"])), ("127.0.0.1", self.target))
        else:
            reason = self.rng.choice(JUNK_REASONS + ["stale"])
            body = self.frame(reason)
            udp = struct.pack("!HHHH", self.peer, self.target, 8 + len(body), 0) + body
            self.raw.sendto(udp, ("127.0.0.1", 0))
        self.sent[reason] += 1


def rss_kib(pid):
    with open(f"/proc/{pid}/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
    raise OSError("no VmRSS")


def p99_upper_edge(edges, counts):
    """The upper edge (ns) of the histogram bin holding the 99th percentile (None: empty)."""
    n = sum(counts)
    if n == 0:
        return None
    want, acc = math.ceil(0.99 * n), 0
    for i, c in enumerate(counts):
        acc += c
        if acc >= want:
            return edges[i + 1] if i + 1 < len(edges) else edges[-1]
    return edges[-1]


def median_sample(samples):
    """The sample whose RSS is the median of these (the lower one of an even count)."""
    return sorted(samples, key=lambda r: r["rss_kib"])[(len(samples) - 1) // 2]


def pct(values, q):
    v = sorted(values)
    return v[min(len(v) - 1, max(0, math.ceil(q * len(v)) - 1))] if v else None


class Soak:
    def __init__(self, a):
        self.a = a
        self.rng = random.Random(a.seed)
        self.out = a.out
        os.makedirs(self.out, exist_ok=True)
        self.work = tempfile.mkdtemp(prefix="soak-")
        self.fail = []
        self.counts = {"params_valid": 0, "params_invalid": 0, "faults_inserted": 0,
                       "faults_deleted": 0, "faults_invalid": 0, "reconnects": 0,
                       "recordings": 0, "recorded_rows": 0, "unexpected": 0}
        self.unexpected = []
        self.sub_stats = {"frames": 0, "rows": 0, "errors": [], "server_closed": 0, "dropped_max": 0}

    def expect(self, what, got, allowed):
        status = got[0]
        if status not in allowed:
            self.counts["unexpected"] += 1
            if len(self.unexpected) < 20:
                self.unexpected.append(f"{what}: {status} (expected {sorted(allowed)}): {str(got[1])[:200]}")
        return status

    # ---------------------------------------------------------------- processes
    def start(self):
        a = self.a
        self.tp, self.cp = free_port(), free_port()
        while self.cp == self.tp:
            self.cp = free_port()
        env = dict(os.environ, HYDROHIL_RUNTIME_DIR=os.path.join(self.work, "rt"))
        sets = ["--set", f'io.bind="127.0.0.1:{self.tp}"', "--set", f'io.peer="127.0.0.1:{self.cp}"',
                "--set", 'io.backend="udp"']
        self.serve_err = open(os.path.join(self.out, "serve.log"), "w")
        self.serve = subprocess.Popen(
            [a.hydrohil, "serve", a.scenario, "--api", "127.0.0.1:0",
             "--data-dir", os.path.join(self.work, "recordings")] + sets,
            stdout=self.serve_err, stderr=subprocess.STDOUT, env=env)
        url = None
        deadline = time.monotonic() + 60
        while url is None:
            if self.serve.poll() is not None or time.monotonic() > deadline:
                raise SystemExit(f"soak: the target did not start (see {self.out}/serve.log)")
            with open(os.path.join(self.out, "serve.log")) as f:
                for line in f:
                    if line.startswith("api: listening on "):
                        url = line.split()[-1]
            time.sleep(0.1)
        self.port = int(url.rsplit(":", 1)[1])
        with open(os.path.join(self.work, "rt", f"target-{self.port}.json")) as f:
            self.token = json.load(f)["token"]
        self.api = Api(self.port, self.token)
        ctl_sets = ["--set", f'io.bind="127.0.0.1:{self.tp}"', "--set", f'io.peer="127.0.0.1:{self.cp}"']
        self.ctl_err = open(os.path.join(self.out, "controller.log"), "w")
        self.ctl = subprocess.Popen([a.hydrohil, "controller", "pd", a.scenario, "--wait", "60"] + ctl_sets,
                                    stdout=self.ctl_err, stderr=subprocess.STDOUT)
        deadline = time.monotonic() + 60
        while True:
            with open(os.path.join(self.out, "controller.log")) as f:
                if "controller pd: listening on" in f.read():
                    break
            if self.ctl.poll() is not None or time.monotonic() > deadline:
                raise SystemExit(f"soak: the controller did not start (see {self.out}/controller.log)")
            time.sleep(0.1)
        _, params = self.api.call("GET", "/api/params")
        self.params = {p["name"]: p for p in params["params"]}
        _, sig = self.api.call("GET", "/api/signals")
        self.signals = [s["name"] for s in sig["signals"] if s["name"] != "t"]
        self.expect("start", self.api.call("POST", "/api/start"), {200})
        scen = self.api.call("GET", "/api/status")[1]
        self.h = scen["period"]
        self.decimation = round(1.0 / (sig["stream_rate"] * self.h))
        self.junk = Junk(self.tp, self.cp, 3, self.rng)

    # ---------------------------------------------------------------- traffic
    def subscribe(self):
        fmt = self.rng.choice(["json", "compact"])
        rate = self.rng.choice([10, 50, 200])
        sigs = ",".join(self.rng.sample(self.signals, self.rng.randint(1, 6)))
        try:
            return Subscriber(self.port, self.token, f"signals={sigs}&rate={rate}&format={fmt}",
                              self.sel, self.sub_stats)
        except OSError as e:
            self.sub_stats["errors"].append(f"subscribe: {e}")
            return None

    def valid_param_change(self):
        p = self.params
        names = [n for n, q in p.items() if q["group"] in ("plant", "valve", "loads", "reference")]
        body = {}
        for name in self.rng.sample(names, self.rng.randint(1, 3)):
            q = p[name]
            v0 = q["value"]
            if q["group"] == "reference" or v0 is None or v0 == 0:
                lo, hi = q["min"], q["max"] if q["max"] is not None else q["min"] + 1
                if q["group"] == "loads":
                    lo, hi = -1.0, 1.0  # small external loads [N m], [N]
                v = lo + (hi - lo) * (0.25 + 0.5 * self.rng.random())
            else:
                v = v0 * (0.95 + 0.1 * self.rng.random())
            body[name] = v
        got = self.api.call("PUT", "/api/params", body)
        if self.expect(f"PUT /api/params {body}", got, {200, 503}) == 200:
            self.counts["params_valid"] += 1
            for k in body:
                if abs(got[1]["applied"][k] - body[k]) > 1e-9 * max(1.0, abs(body[k])):
                    self.unexpected.append(f"PUT /api/params: {k} applied {got[1]['applied'][k]} != {body[k]}")
                    self.counts["unexpected"] += 1

    def invalid_param_change(self):
        p = self.params
        name = self.rng.choice([n for n, q in p.items() if q["group"] == "plant"])
        q = p[name]
        kind = self.rng.randrange(7)
        before = self.api.call("GET", f"/api/params/{name}")[1]["value"]
        raw, allowed = None, {400}
        if kind == 0:
            body = {"soak.no_such_parameter": 1.0}
        elif kind == 1:
            body = {name: q["min"] - 1.0 - abs(q["min"])}
        elif kind == 2:
            body = {name: self.rng.choice(["x", None, [1, 2], {"v": 1}, True])}
        elif kind == 3:
            body = {}
        elif kind == 4:
            body, raw = None, b'{"' + name.encode() + b'": 1.0'
        elif kind == 5:  # all or nothing: a valid value next to an unknown name
            body = {name: q["value"] * 1.01, "soak.no_such_parameter": 1.0}
        else:  # gains on a target with an external controller
            gains = [n for n, g in p.items() if g["group"] == "controller"]
            body, allowed = {self.rng.choice(gains): 1.0}, {409}
        got = self.api.call("PUT", "/api/params", body, raw=raw)
        self.expect(f"PUT /api/params {body if raw is None else raw}", got, allowed)
        after = self.api.call("GET", f"/api/params/{name}")[1]["value"]
        if after != before:
            self.counts["unexpected"] += 1
            self.unexpected.append(f"a refused PUT /api/params changed {name}: {before} -> {after}")
        self.counts["params_invalid"] += 1

    def fault_request(self):
        r = self.rng
        sensor = r.choice(["theta1", "theta2", "xp", "omega1", "p1a", "p3b"])
        axis = r.choice(["theta1", "theta2", "xp"])
        valve = r.choice(["valve1", "valve2", "valve3"])
        choices = [
            {"type": "sensor_offset", "signal": sensor, "value": 0.01},
            {"type": "sensor_gain", "signal": sensor, "value": 1.05},
            {"type": "sensor_noise", "signal": sensor, "value": 0.001, "seed": r.randrange(1000)},
            {"type": "sensor_stuck", "signal": sensor},
            {"type": "sensor_drift", "signal": sensor, "value": 0.001},
            {"type": "sensor_dropout", "signal": sensor, "rail": r.choice(["high", "low"])},
            {"type": "sensor_delay", "signal": sensor, "value": 0.01},
            {"type": "supply_pressure", "value": 11e6, "ramp": 0.2},
            {"type": "valve_stuck", "signal": valve, "value": 0.0},
            {"type": "valve_leak", "signal": valve, "value": 2.0},
            {"type": "internal_leak", "signal": axis, "value": 2.0},
            {"type": "external_leak", "signal": r.choice(["p1a", "p2b", "p3a"]), "value": 1e-6},
            {"type": "bulk_modulus", "value": 0.8},
            {"type": "load_step", "signal": axis, "value": 1.0},
            {"type": "frame_loss", "value": 0.3, "seed": r.randrange(1000)},
            {"type": "link_delay", "value": 0.002},
        ]
        body = dict(r.choice(choices))
        start = round(r.random(), 3) if r.random() < 0.3 else 0.0
        if start > 0:
            body["start"] = start
        if r.random() < 0.5:
            body["end"] = round(start + 0.5 + 3 * r.random(), 3)
        return body

    def insert_fault(self):
        if self.rng.random() < 0.2:
            bad = self.rng.choice([
                {"type": "sensor_offset", "signal": "theta9", "value": 1},
                {"type": "no_such_fault"},
                {"type": "sensor_offset", "signal": "theta1"},
                {"type": "supply_pressure", "value": 1e6, "colour": "red"},
                {"type": "valve_stuck", "signal": "valve1", "value": 3},
            ])
            self.expect(f"POST /api/faults {bad}", self.api.call("POST", "/api/faults", bad), {400})
            self.counts["faults_invalid"] += 1
            return
        body = self.fault_request()
        got = self.api.call("POST", "/api/faults", body)
        if self.expect(f"POST /api/faults {body}", got, {201, 503}) == 201:
            self.counts["faults_inserted"] += 1
            self.live_faults.append((time.monotonic() + 0.5 + 4 * self.rng.random(), got[1]["id"]))

    def delete_due_faults(self, now, everything=False):
        keep = []
        for due, fid in self.live_faults:
            if everything or due <= now:
                got = self.api.call("DELETE", f"/api/faults/{fid}")
                if self.expect(f"DELETE /api/faults/{fid}", got, {200, 503}) == 200:
                    self.counts["faults_deleted"] += 1
                    continue
            keep.append((due, fid))
        self.live_faults = keep
        if not everything and self.rng.random() < 0.05:
            self.expect("DELETE /api/faults/999999", self.api.call("DELETE", "/api/faults/999999"), {404})

    # ---------------------------------------------------------------- recordings
    def record_start(self):
        self.rec_name = f"soak-{self.counts['recordings']:04d}.csv"
        self.expect("POST /api/record/start", self.api.call("POST", "/api/record/start", {"name": self.rec_name}), {200})

    def record_stop_and_check(self):
        got = self.api.call("POST", "/api/record/stop")
        if self.expect("POST /api/record/stop", got, {200}) != 200:
            self.fail.append(f"recording {self.rec_name}: stop refused")
            return
        rows = got[1]["rows"]
        path = os.path.join(self.work, "recordings", self.rec_name)
        steps = []
        with open(path, newline="") as f:
            rd = csv.reader(f)
            col = next(rd).index("t")
            for row in rd:
                steps.append(round(float(row[col]) / self.h))
        self.counts["recordings"] += 1
        self.counts["recorded_rows"] += len(steps)
        if len(steps) != rows:
            self.fail.append(f"recording {self.rec_name}: {len(steps)} rows in the file, the API said {rows}")
        gaps = [(steps[i], steps[i + 1]) for i in range(len(steps) - 1) if steps[i + 1] - steps[i] != self.decimation]
        if gaps:
            self.fail.append(f"recording {self.rec_name}: {len(gaps)} gaps (not {self.decimation} steps apart), first at steps {gaps[0]}")
        if len(steps) == 0:
            self.fail.append(f"recording {self.rec_name}: empty")
        os.remove(path)

    # ---------------------------------------------------------------- sampling
    def sample(self, t0, w):
        st = self.api.call("GET", "/api/status")[1]
        rss = rss_kib(self.serve.pid)
        counts = st["lateness_histogram"]["counts"]
        edges = st["lateness_histogram"]["lower_edges_ns"]
        delta = [c - p for c, p in zip(counts, self.last_hist)] if self.last_hist else counts
        self.last_hist = counts
        fr = st["frames"]
        row = {
            "elapsed_s": round(time.monotonic() - t0, 1), "rss_kib": rss, "sim_time": st["sim_time"],
            "periods_elapsed": st["periods_elapsed"], "steps_done": st["steps_done"],
            "periods_skipped": st["periods_skipped"], "overruns": st["overruns"],
            "tet_last_ns": st["tet_last_ns"], "tet_mean_ns": st["tet_mean_ns"], "tet_max_ns": st["tet_max_ns"],
            "lateness_last_ns": st["lateness_last_ns"], "lateness_max_ns": st["lateness_max_ns"],
            "lateness_p99_interval_ns": p99_upper_edge(edges, delta),
            "lateness_p99_ns": p99_upper_edge(edges, counts),
            "rx": fr["received"], "accepted": fr["accepted"], "rejected": fr["rejected"],
            "tx": fr["sent"], "send_dropped": fr["send_dropped"],
            "rows_pushed": st["stream"]["rows_pushed"], "rows_dropped": st["stream"]["rows_dropped"],
            "subscribers": len(st["stream"]["subscribers"]), "watchdog_trips": st["watchdog"]["trips"],
            "commands_sent": st["commands"]["sent"], "commands_applied": st["commands"]["applied"],
            "commands_ring_full": st["commands"]["ring_full"],
        }
        row.update({k: v for k, v in self.counts.items() if k != "unexpected"})
        row["junk"] = sum(self.junk.sent.values())
        row["ws_frames"] = self.sub_stats["frames"]
        if self.csv_writer is None:
            self.csv_writer = csv.DictWriter(self.csv_file, fieldnames=list(row))
            self.csv_writer.writeheader()
        self.csv_writer.writerow(row)
        self.csv_file.flush()
        self.samples.append(row)
        return st

    # ---------------------------------------------------------------- the run
    def run(self):
        a = self.a
        self.start()
        self.sel = selectors.DefaultSelector()
        self.subs = [s for s in (self.subscribe() for _ in range(a.subscribers)) if s]
        self.live_faults = []
        self.samples, self.last_hist = [], None
        self.csv_file = open(os.path.join(self.out, "soak.csv"), "w", newline="")
        self.csv_writer = None
        # the junk starts once the controller's frames are accepted (a stale junk frame
        # before the first command would be accepted)
        deadline = time.monotonic() + 30
        while self.api.call("GET", "/api/status")[1]["frames"]["accepted"] == 0:
            if time.monotonic() > deadline:
                self.fail.append("no command frame accepted within 30 s of the start")
                break
            time.sleep(0.05)
        if "record" in a.traffic:
            self.record_start()
        t0 = time.monotonic()
        end = t0 + a.duration
        nxt = {"sample": t0, "param": t0, "fault": t0 + 1, "junk": t0, "reconnect": t0 + a.reconnect,
               "rotate": t0 + a.rotate}
        warm_at = None  # index of the first sample at or after the warm-up
        while True:
            now = time.monotonic()
            if now >= end:
                break
            for key, _ in self.sel.select(timeout=0.005):
                key.data.readable()
            now = time.monotonic()
            if now >= nxt["sample"]:
                self.sample(t0, None)
                if warm_at is None and now - t0 >= a.warmup:
                    warm_at = len(self.samples) - 1
                nxt["sample"] += SAMPLE_EVERY
            if now >= nxt["param"] and "params" in a.traffic:
                if self.rng.random() < 0.6:
                    self.valid_param_change()
                else:
                    self.invalid_param_change()
                nxt["param"] = now + a.param_every
            if now >= nxt["fault"] and "faults" in a.traffic:
                self.delete_due_faults(now)
                if len(self.live_faults) < 4:
                    self.insert_fault()
                nxt["fault"] = now + a.fault_every
            if now - nxt["junk"] > 1.0:  # after a stall of the driver: no burst that could
                nxt["junk"] = now         # overflow the target's socket buffer (a lost datagram)
            while now >= nxt["junk"] and "junk" in a.traffic:
                self.junk.send_one()
                nxt["junk"] += a.junk_every
            if now >= nxt["reconnect"] and "reconnect" in a.traffic and self.subs:
                victim = self.rng.randrange(len(self.subs))
                self.subs[victim].close(graceful=self.rng.random() < 0.5)
                new = self.subscribe()
                self.subs[victim] = new if new else self.subs[victim]
                self.counts["reconnects"] += 1
                nxt["reconnect"] = now + a.reconnect
            if now >= nxt["rotate"] and "record" in a.traffic:
                self.record_stop_and_check()
                self.record_start()
                nxt["rotate"] = now + a.rotate
            dead = [i for i, s in enumerate(self.subs) if not s.open]
            for i in dead:  # a subscriber the server closed: counted, replaced
                new = self.subscribe()
                if new:
                    self.subs[i] = new
        # the end of the traffic: the last sample, then quiet
        if time.monotonic() - t0 - self.samples[-1]["elapsed_s"] > 1.0:
            self.sample(t0, None)
        if warm_at is None:
            warm_at = min(len(self.samples) - 1, 1)
        # RSS at a sampling instant includes transient buffers (frames in flight, HTTP
        # bodies): ±300 KiB from sample to sample. Each end is the median of 3 samples.
        self.warm_rss = median_sample(self.samples[warm_at:warm_at + 3])
        self.end_rss = median_sample(self.samples[max(warm_at, len(self.samples) - 3):])
        self.delete_due_faults(time.monotonic(), everything=True)
        for s in self.subs:
            s.close(graceful=True)
        time.sleep(1.0)  # the loop drains the last junk; the hub drops the closed subscribers
        for _ in range(100):
            st = self.api.call("GET", "/api/status")[1]
            if len(st["stream"]["subscribers"]) == 0:
                break
            time.sleep(0.1)
        if st["stream"]["subscribers"]:
            self.fail.append(f"{len(st['stream']['subscribers'])} subscribers still listed after all closed")
        if "record" in a.traffic:
            self.record_stop_and_check()
        self.expect("POST /api/stop", self.api.call("POST", "/api/stop"), {200})
        final = self.api.call("GET", "/api/status")[1]
        self.final = final
        self.check(final)
        self.stop_processes()
        self.report()

    def check(self, st):
        if st["periods_elapsed"] != st["steps_done"] + st["periods_skipped"]:
            self.fail.append(f"periods elapsed {st['periods_elapsed']} != steps {st['steps_done']} + skipped {st['periods_skipped']}")
        if st["plant_frozen"]:
            self.fail.append("the plant froze")
        fr = st["frames"]
        by = fr["rejected_by_reason"]
        if fr["rejected"] != sum(by.values()):
            self.fail.append(f"rejected {fr['rejected']} != the sum by reason {sum(by.values())}")
        if fr["received"] != fr["accepted"] + sum(by.values()):
            self.fail.append(f"received {fr['received']} != accepted {fr['accepted']} + rejected by reason {sum(by.values())} ({by})")
        for r in JUNK_REASONS + ["unknown_source"]:
            if by[r] != self.junk.sent[r]:
                self.fail.append(f"rejected {r} = {by[r]}, junk sent for it {self.junk.sent[r]}")
        if by["stale"] + by["duplicate"] < self.junk.sent["stale"]:
            self.fail.append(f"stale + duplicate {by['stale'] + by['duplicate']} < stale junk sent {self.junk.sent['stale']}")
        if st["stream"]["rows_dropped"] or st["dropped_samples"]:
            self.fail.append(f"the loop dropped {st['stream']['rows_dropped']} stream rows")
        if self.sub_stats["errors"]:
            self.fail.append(f"subscribers: {len(self.sub_stats['errors'])} errors, first: {self.sub_stats['errors'][0]}")
        if self.sub_stats["server_closed"]:
            self.fail.append(f"the server closed {self.sub_stats['server_closed']} subscribers")
        if self.counts["unexpected"]:
            self.fail.append(f"{self.counts['unexpected']} unexpected answers, first: {self.unexpected[:3]}")
        five = {s: n for s, n in self.api.by_status.items() if s >= 500}
        if five:
            self.fail.append(f"5xx answers: {five}")
        growth = self.end_rss["rss_kib"] - self.warm_rss["rss_kib"]
        if growth >= RSS_LIMIT_KIB:
            self.fail.append(f"RSS grew {growth} KiB from the end of the warm-up ({self.warm_rss['rss_kib']} KiB at "
                             f"{self.warm_rss['elapsed_s']} s) to the end ({self.end_rss['rss_kib']} KiB)")
        if {"params", "faults"} <= self.a.traffic and (self.counts["params_valid"] == 0 or self.counts["params_invalid"] == 0
                                                      or self.counts["faults_inserted"] == 0):
            self.fail.append(f"the driver did too little: {self.counts}")

    def stop_processes(self):
        self.serve.terminate()
        try:
            rc = self.serve.wait(timeout=60)
        except subprocess.TimeoutExpired:
            self.serve.kill()
            rc = "killed after 60 s"
        if rc != 0:
            self.fail.append(f"hydrohil serve exited with {rc} after SIGTERM")
        try:
            crc = self.ctl.wait(timeout=30)  # it exits once the target is silent (--timeout 2 s)
        except subprocess.TimeoutExpired:
            self.ctl.kill()
            crc = "killed after 30 s"
        if crc != 0:
            self.fail.append(f"hydrohil controller pd exited with {crc}")
        self.serve_err.close()
        self.ctl_err.close()
        for name in ("serve.log", "controller.log"):
            with open(os.path.join(self.out, name), errors="replace") as f:
                text = f.read()
            for bad in ("panicked", "RUST_BACKTRACE", "fatal runtime error"):
                if bad in text:
                    self.fail.append(f"{name}: '{bad}'")

    def report(self):
        s, st = self.samples, self.final
        tet_last = [r["tet_last_ns"] for r in s]
        lat_last = [r["lateness_last_ns"] for r in s]
        fr = st["frames"]
        summary = {
            "duration_s": self.a.duration, "warmup_s": self.a.warmup,
            "rss_warmup_end_kib": self.warm_rss["rss_kib"], "rss_end_kib": self.end_rss["rss_kib"],
            "rss_growth_kib": self.end_rss["rss_kib"] - self.warm_rss["rss_kib"],
            "periods_elapsed": st["periods_elapsed"], "steps_done": st["steps_done"],
            "periods_skipped": st["periods_skipped"], "overruns": st["overruns"],
            "tet_max_ns": st["tet_max_ns"], "tet_mean_ns": st["tet_mean_ns"],
            "tet_last_samples_max_ns": max(tet_last), "tet_last_samples_p99_ns": pct(tet_last, 0.99),
            "lateness_max_ns": st["lateness_max_ns"],
            "lateness_p99_ns_upper_edge": p99_upper_edge(st["lateness_histogram"]["lower_edges_ns"], st["lateness_histogram"]["counts"]),
            "lateness_last_samples_p99_ns": pct(lat_last, 0.99),
            "frames": fr, "watchdog_trips": st["watchdog"]["trips"],
            "stream_rows_pushed": st["stream"]["rows_pushed"], "stream_rows_dropped": st["stream"]["rows_dropped"],
            "commands": st["commands"],
            "driver": self.counts, "junk_sent": self.junk.sent, "junk_spoofed": self.junk.raw is not None,
            "ws_frames": self.sub_stats["frames"], "ws_rows": self.sub_stats["rows"],
            "ws_dropped_max": self.sub_stats["dropped_max"], "http_by_status": self.api.by_status,
        }
        with open(os.path.join(self.out, "soak-summary.json"), "w") as f:
            json.dump(summary, f, indent=1)
        print(json.dumps(summary, indent=1))
        try:
            plot(self.samples, os.path.join(self.out, "soak.png"), self.a.warmup)
            print(f"soak: wrote {self.out}/soak.csv, {self.out}/soak.png, {self.out}/soak-summary.json")
        except ImportError as e:
            self.fail.append(f"plot: {e} (pip install matplotlib)")


def plot(samples, path, warm):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    t = [r["elapsed_s"] / 60 for r in samples]
    fig, ax = plt.subplots(4, 1, figsize=(9, 11), sharex=True)
    ax[0].plot(t, [r["rss_kib"] / 1024 for r in samples], "k.-")
    ax[0].axvline(warm / 60, color="grey", ls="--", label="end of warm-up")
    ax[0].set_ylabel("RSS [MiB]")
    ax[0].legend()
    for k, lab in (("tet_last_ns", "last"), ("tet_mean_ns", "mean"), ("tet_max_ns", "max (cumulative)")):
        ax[1].plot(t, [r[k] / 1e3 for r in samples], ".-", label=lab)
    ax[1].set_ylabel("TET [µs]")
    ax[1].set_yscale("log")
    ax[1].legend()
    for k, lab in (("lateness_last_ns", "last"), ("lateness_p99_interval_ns", "p99 of the 10 s (bin edge)"),
                   ("lateness_max_ns", "max (cumulative)")):
        ax[2].plot(t, [(r[k] or 0) / 1e3 for r in samples], ".-", label=lab)
    ax[2].set_ylabel("lateness [µs]")
    ax[2].set_yscale("log")
    ax[2].legend()
    for k, lab in (("accepted", "frames accepted"), ("rejected", "frames rejected"),
                   ("periods_skipped", "periods skipped"), ("watchdog_trips", "watchdog trips")):
        ax[3].plot(t, [max(r[k], 0.5) for r in samples], ".-", label=lab)
    ax[3].set_yscale("log")
    ax[3].set_ylabel("count")
    ax[3].set_xlabel("elapsed [min]")
    ax[3].legend()
    fig.suptitle("hydrohil soak: serve --api + controller pd, 50 subscribers, recorder, driver")
    fig.tight_layout()
    fig.savefig(path, dpi=80)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("duration", help="traffic time: seconds, or with s/m/h (120, 2m, 1h)")
    ap.add_argument("--hydrohil", default="target/release/hydrohil")
    ap.add_argument("--scenario", default="scenarios/fig9-hil.toml")
    ap.add_argument("--out", default="out/soak")
    ap.add_argument("--warmup", type=float, help="s (default: a quarter of the duration, 30 … 300 s)")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--param-every", type=float, default=0.5)
    ap.add_argument("--fault-every", type=float, default=1.5)
    ap.add_argument("--junk-every", type=float, default=0.02)
    ap.add_argument("--reconnect", type=float, default=2.0)
    ap.add_argument("--traffic", default="params,faults,junk,reconnect,record",
                    help="what the driver does (comma-separated; default all): params, faults, junk, reconnect, record "
                         "— to find which part of the traffic a drift comes from")
    ap.add_argument("--subscribers", type=int, default=SUBSCRIBERS)
    ap.add_argument("--rotate", type=float, help="s between recording files (default: a fifth of the duration, ≤ 600 s)")
    a = ap.parse_args()
    a.duration = parse_duration(a.duration)
    a.traffic = set(t for t in a.traffic.split(",") if t)
    unknown = a.traffic - {"params", "faults", "junk", "reconnect", "record"}
    if unknown:
        ap.error(f"--traffic {','.join(sorted(unknown))}: must be among params, faults, junk, reconnect, record")
    if not a.duration > 0:
        ap.error(f"duration = {a.duration}: must be > 0")
    if a.warmup is None:
        a.warmup = min(300.0, max(30.0, a.duration / 4))
    if a.warmup >= a.duration:
        ap.error(f"--warmup {a.warmup} must be shorter than the duration {a.duration}")
    if a.rotate is None:
        a.rotate = min(600.0, max(10.0, a.duration / 5))
    soak = Soak(a)
    try:
        soak.run()
    except Exception:  # a driver failure is a failed soak, with its traceback
        soak.fail.append("the soak itself failed:\n" + traceback.format_exc())
    finally:
        shutil.rmtree(soak.work, ignore_errors=True)
        for p in ("serve", "ctl"):
            proc = getattr(soak, p, None)
            if proc is not None and proc.poll() is None:
                proc.kill()
                proc.wait()
    if soak.fail:
        for f in soak.fail:
            print(f"soak: FAILED: {f}")
        print("soak: 0 passed, 1 failed")
        sys.exit(1)
    print("soak: 1 passed, 0 failed")


if __name__ == "__main__":
    main()
