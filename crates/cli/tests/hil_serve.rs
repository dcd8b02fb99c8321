//! `hydrohil serve` + `hydrohil controller pd` as real processes over loopback UDP.
//! Every test uses its own free ports (`--set io.bind=… --set io.peer=…`), so they can run
//! in parallel. Real-time tests assert on counts and states, never on latency or wall
//! time, and never sleep before asserting: they wait for the processes' own readiness and
//! status lines on stderr (the limits on those waits only catch hangs).

use std::io::{BufRead, BufReader};
use std::net::UdpSocket;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_hydrohil");

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn scenario() -> PathBuf {
    root().join("scenarios/fig9-hil.toml")
}

/// A free loopback UDP port (bound and released; racy only in theory).
fn free_port() -> u16 {
    UdpSocket::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

/// `--set` arguments giving the target and the controller their own ports.
fn ports() -> Vec<String> {
    let (t, c) = (free_port(), free_port());
    vec![
        "--set".into(),
        format!("io.bind=\"127.0.0.1:{t}\""),
        "--set".into(),
        format!("io.peer=\"127.0.0.1:{c}\""),
    ]
}

fn spawn(args: &[String]) -> Child {
    Command::new(BIN)
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

fn strs(a: &[&str]) -> Vec<String> {
    a.iter().map(|s| s.to_string()).collect()
}

/// Waits for `child` at most `limit`, killing it on timeout.
fn finish(mut child: Child, limit: Duration, what: &str) -> Output {
    let t0 = Instant::now();
    loop {
        if child.try_wait().unwrap().is_some() {
            return child.wait_with_output().unwrap();
        }
        if t0.elapsed() > limit {
            let _ = child.kill();
            let o = child.wait_with_output().unwrap();
            panic!(
                "{what} still running after {limit:?}\nstdout:\n{}\nstderr:\n{}",
                String::from_utf8_lossy(&o.stdout),
                String::from_utf8_lossy(&o.stderr)
            );
        }
        std::thread::sleep(Duration::from_millis(10));
    }
}

fn text(o: &Output) -> (String, String) {
    (
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

/// The number after `key ` in the run report.
fn report_num(report: &str, key: &str) -> u64 {
    let i = report
        .find(&format!("{key} "))
        .unwrap_or_else(|| panic!("no `{key}` in report:\n{report}"));
    report[i + key.len() + 1..]
        .split_whitespace()
        .next()
        .unwrap()
        .trim_end_matches(',')
        .parse()
        .unwrap_or_else(|e| panic!("`{key}` in report: {e}\n{report}"))
}

/// The number just before ` key` in the run report (e.g. "1000 accepted,").
fn report_num_before(report: &str, key: &str) -> u64 {
    let i = report
        .find(&format!(" {key}"))
        .unwrap_or_else(|| panic!("no `{key}` in report:\n{report}"));
    report[..i]
        .rsplit(' ')
        .next()
        .unwrap()
        .parse()
        .unwrap_or_else(|e| panic!("`{key}` in report: {e}\n{report}"))
}

struct Csv {
    header: Vec<String>,
    rows: Vec<Vec<f64>>,
}

impl Csv {
    fn read(p: &Path) -> Csv {
        let mut r = csv::ReaderBuilder::new()
            .has_headers(false)
            .flexible(true)
            .from_path(p)
            .unwrap();
        let mut it = r.records();
        let header: Vec<String> = it.next().unwrap().unwrap().iter().map(String::from).collect();
        let rows = it
            .map(|rec| {
                let rec = rec.unwrap();
                assert_eq!(rec.len(), header.len(), "row with {} fields: {rec:?}", rec.len());
                rec.iter().map(|v| v.parse::<f64>().unwrap()).collect()
            })
            .collect();
        Csv { header, rows }
    }
    fn col(&self, name: &str) -> usize {
        self.header.iter().position(|h| h == name).unwrap()
    }
}

/// Offline reference: `hydrohil run scenarios/fig9.toml`.
fn offline(dir: &Path) -> Csv {
    let o = Command::new(BIN)
        .arg("run")
        .arg(root().join("scenarios/fig9.toml"))
        .arg("--out")
        .arg(dir)
        .arg("--no-plot")
        .output()
        .unwrap();
    assert!(o.status.success(), "{:?}", text(&o));
    Csv::read(&dir.join("run.csv"))
}

/// Target (`serve --lockstep --fast`) and controller (`controller pd`) as two processes.
fn lockstep_pair(dir: &Path, extra: &[&str]) -> (Csv, String) {
    let mut common = vec![scenario().display().to_string()];
    common.extend(ports());
    common.extend(strs(extra));
    let mut c = strs(&["controller", "pd"]);
    c.extend(common.clone());
    c.extend(strs(&["--timeout", "1"]));
    let ctl = spawn(&c);
    let mut s = strs(&["serve", "--lockstep", "--fast", "--out"]);
    s.push(dir.display().to_string());
    s.extend(common);
    let srv = spawn(&s);
    let so = finish(srv, Duration::from_secs(120), "serve");
    let co = finish(ctl, Duration::from_secs(30), "controller");
    let (out, err) = text(&so);
    assert!(so.status.success(), "serve failed:\n{out}\n{err}");
    assert!(co.status.success(), "controller failed: {:?}", text(&co));
    assert!(out.contains("ended: completed"), "{out}");
    assert_eq!(report_num(&out, "steps done"), 32000, "{out}");
    assert_eq!(report_num(&out, "lockstep timeouts"), 0, "{out}");
    assert_eq!(report_num(&out, "watchdog:"), 0, "no watchdog trip:\n{out}");
    let (cout, _) = text(&co);
    assert!(cout.contains("replied to 32000 sensor frames"), "{cout}");
    (Csv::read(&dir.join("run.csv")), out)
}

struct Diff {
    max: [f64; 3],
    last: [f64; 3],
    mode_rows: usize,
    rows: usize,
}

fn compare(hil: &Csv, off: &Csv) -> Diff {
    assert_eq!(hil.header, off.header, "same run.csv columns");
    assert_eq!(hil.header.len(), 28);
    // The HIL file holds the rows t = 0 … 16 s − 5 ms (each row is recorded before its
    // step); the offline one also has the final state at t = 16 s.
    assert_eq!(hil.rows.len(), 3200);
    assert_eq!(off.rows.len(), 3201);
    let cols = [hil.col("theta1"), hil.col("theta2"), hil.col("xp")];
    let modes = [hil.col("mode1"), hil.col("mode2"), hil.col("mode3")];
    let mut d = Diff {
        max: [0.0; 3],
        last: [0.0; 3],
        mode_rows: 0,
        rows: hil.rows.len(),
    };
    for (a, b) in hil.rows.iter().zip(&off.rows) {
        assert!(
            (a[0] - b[0]).abs() < 1e-9,
            "same sample times: {} vs {}",
            a[0],
            b[0]
        );
        for i in 0..3 {
            d.max[i] = d.max[i].max((a[cols[i]] - b[cols[i]]).abs());
            d.last[i] = (a[cols[i]] - b[cols[i]]).abs();
        }
        if modes.iter().any(|&m| a[m] != b[m]) {
            d.mode_rows += 1;
        }
        // References come from the same scenario on both sides.
        for r in ["theta1_ref", "xp_ref"] {
            let i = hil.col(r);
            assert!((a[i] - b[i]).abs() < 1e-12, "{r} at t = {}", a[0]);
        }
    }
    let (a, b) = (hil.rows.last().unwrap(), &off.rows[hil.rows.len() - 1]);
    for &m in &modes {
        assert_eq!(a[m], b[m], "final modes");
    }
    d
}

/// Two processes close the Figure 9 loop in lockstep; the target's run.csv matches the
/// offline closed-loop run.
///
/// Where the difference comes from:
/// - Transport delay: none in lockstep. Sensor frame k carries the state after step k,
///   which is the state at the start of step k + 1, where the reply is applied — the
///   offline runner's "command from the state at t, applied over [t, t + h]". Only step 0
///   differs: it runs on the held safe command u = 0 where the offline PD commands
///   3·(2.35619 − 2.355) ≈ 3.6e-3. With 24-bit boards this leaves < 1e-5 rad (measured
///   5.5e-6 rad θ1, 3e-6 rad θ2, 3e-9 m xp). (Free-running real time adds one step of
///   delay: hydrohil-hil's `one_step_transport_delay` test measures 1.3 mrad θ1,
///   2.9 mrad θ2, 71 µm xp.)
/// - Quantisation of the 12-bit boards: LSB = 4.71/4095 = 1.15 mrad for θ and
///   0.2/4095 = 48.8 µm for xp; a measurement error of LSB/2 is a command error of
///   Kp·LSB/2 = 1.7e-3 (vanes), 3.7e-3 (cylinder), plus the filtered derivative's kick of
///   Kd·LSB/(Tf + h) = 0.077 / 0.016 per LSB step. Measured: max |Δθ1| = 1.4 mrad
///   (1.2 LSB), |Δθ2| = 2.7 mrad (2.3 LSB, where θ1 hits its stop and the arm coupling
///   kicks joint 2), |Δxp| = 24 µm (0.5 LSB). Asserted: 4 LSB during the run, 2 LSB at
///   the end, identical final end-stop modes, and mode differences (a stop reached one
///   sample earlier or later) on under 1 % of the rows.
#[test]
fn two_processes_close_the_fig9_loop_in_lockstep() {
    let dir = tempfile::tempdir().unwrap();
    let off = offline(&dir.path().join("offline"));
    let (hil24, _) = lockstep_pair(&dir.path().join("hil24"), &["--set", "io.bits=24"]);
    let d24 = compare(&hil24, &off);
    let (hil12, report) = lockstep_pair(&dir.path().join("hil12"), &[]);
    let d12 = compare(&hil12, &off);
    println!(
        "24-bit: max |Δ| θ1 {:.3e} θ2 {:.3e} xp {:.3e}; 12-bit: θ1 {:.3e} θ2 {:.3e} xp {:.3e}, mode rows {} of {}\n{report}",
        d24.max[0], d24.max[1], d24.max[2], d12.max[0], d12.max[1], d12.max[2], d12.mode_rows, d12.rows
    );
    // 24 bits: only the first step differs.
    assert!(d24.max[0] < 2e-5 && d24.max[1] < 2e-5, "{:?}", d24.max);
    assert!(d24.max[2] < 1e-7, "{:?}", d24.max);
    assert_eq!(d24.mode_rows, 0);
    // 12 bits: about one LSB.
    let lsbs = [4.71 / 4095.0, 4.71 / 4095.0, 0.2 / 4095.0];
    for (a, &lsb) in lsbs.iter().enumerate() {
        assert!(
            d12.max[a] < 4.0 * lsb,
            "axis {a}: max {:e}, LSB {:e}",
            d12.max[a],
            lsb
        );
        assert!(
            d12.last[a] < 2.0 * lsb,
            "axis {a}: final {:e}, LSB {:e}",
            d12.last[a],
            lsb
        );
    }
    assert!(
        d12.mode_rows * 100 < d12.rows,
        "{} mode mismatches",
        d12.mode_rows
    );
    // The valve commands recorded are the applied ones, on the 12-bit grid of ±1.
    let q = 2.0 / 4095.0;
    let u1 = hil12.col("u1");
    for r in hil12.rows.iter().skip(1) {
        let code = (r[u1] + 1.0) / q;
        assert!(
            (code - code.round()).abs() < 1e-6,
            "u1 = {} is not a 12-bit code",
            r[u1]
        );
    }
}

/// The longest any wait below may take before the test calls it a hang.
const HANG: Duration = Duration::from_secs(120);

/// A process whose stderr is read line by line while it runs.
struct Live {
    child: Child,
    lines: mpsc::Receiver<String>,
    err: Vec<String>,
    reader: std::thread::JoinHandle<()>,
    stdout: std::thread::JoinHandle<Vec<u8>>,
    what: String,
}

impl Live {
    fn start(cmd: &mut Command, what: &str) -> Live {
        let mut child = cmd.stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().unwrap();
        let err = child.stderr.take().unwrap();
        let mut out = child.stdout.take().unwrap();
        let (tx, rx) = mpsc::channel();
        let reader = std::thread::spawn(move || {
            for l in BufReader::new(err).lines() {
                let Ok(l) = l else { break };
                if tx.send(l).is_err() {
                    break;
                }
            }
        });
        let stdout = std::thread::spawn(move || {
            let mut v = Vec::new();
            let _ = std::io::Read::read_to_end(&mut out, &mut v);
            v
        });
        Live {
            child,
            lines: rx,
            err: Vec::new(),
            reader,
            stdout,
            what: what.into(),
        }
    }

    fn hydrohil(args: &[String], what: &str) -> Live {
        Live::start(Command::new(BIN).args(args), what)
    }

    /// Waits for the next stderr line satisfying `pred` and returns it.
    fn wait_for(&mut self, pred: impl Fn(&str) -> bool, what: &str) -> String {
        let t0 = Instant::now();
        loop {
            match self.lines.recv_timeout(Duration::from_millis(100)) {
                Ok(l) => {
                    self.err.push(l.clone());
                    if pred(&l) {
                        return l;
                    }
                }
                Err(mpsc::RecvTimeoutError::Disconnected) => {
                    panic!(
                        "{}: ended before {what}; stderr:\n{}",
                        self.what,
                        self.err.join("\n")
                    )
                }
                Err(mpsc::RecvTimeoutError::Timeout) => {}
            }
            if t0.elapsed() > HANG {
                let _ = self.child.kill();
                panic!(
                    "{}: no {what} within {HANG:?}; stderr:\n{}",
                    self.what,
                    self.err.join("\n")
                );
            }
        }
    }

    /// The readiness line of `hydrohil serve`: signal handlers installed, loop starting.
    fn wait_ready(&mut self) {
        self.wait_for(|l| l.starts_with("serve: running"), "readiness line");
    }

    /// Waits for a `--status` line at simulated time ≥ `t` and returns it.
    fn wait_sim_time(&mut self, t: f64) -> String {
        self.wait_for(
            |l| status_time(l).is_some_and(|x| x >= t),
            &format!("status line at t ≥ {t} s"),
        )
    }

    fn signal(&self, sig: &str) {
        let st = Command::new("kill")
            .args([sig, &self.child.id().to_string()])
            .status()
            .unwrap();
        assert!(st.success());
    }

    /// Waits for the exit; returns the output with the whole stderr.
    fn finish(mut self) -> Output {
        let t0 = Instant::now();
        let status = loop {
            if let Some(st) = self.child.try_wait().unwrap() {
                break st;
            }
            if t0.elapsed() > HANG {
                let _ = self.child.kill();
                panic!("{} still running after {HANG:?}", self.what);
            }
            std::thread::sleep(Duration::from_millis(10));
        };
        self.reader.join().unwrap();
        self.err.extend(self.lines.try_iter());
        Output {
            status,
            stdout: self.stdout.join().unwrap(),
            stderr: self.err.join("\n").into_bytes(),
        }
    }
}

/// `t = X s` of a `status:` line.
fn status_time(line: &str) -> Option<f64> {
    let rest = line.strip_prefix("status: t = ")?;
    rest.split_whitespace().next()?.parse().ok()
}

/// The number after `key ` in a status line.
fn status_num(line: &str, key: &str) -> u64 {
    report_num(line, key)
}

fn serve_args(dir: &Path, ports: &[String], extra: &[&str]) -> Vec<String> {
    let mut a = strs(&["serve"]);
    a.push(scenario().display().to_string());
    a.extend(ports.iter().cloned());
    a.extend(strs(extra));
    a.push("--out".into());
    a.push(dir.display().to_string());
    a
}

/// SIGTERM to a real-time `serve` that has run for a second of simulated time: exit
/// status 0, a complete parseable CSV, the timing report printed.
#[test]
fn sigterm_leaves_a_complete_csv_and_a_report() {
    let dir = tempfile::tempdir().unwrap();
    let mut srv = Live::hydrohil(
        &serve_args(dir.path(), &ports(), &["--duration", "inf", "--status", "0.05"]),
        "serve",
    );
    srv.wait_ready();
    srv.wait_sim_time(1.0);
    srv.signal("-TERM");
    let o = srv.finish();
    let (out, err) = text(&o);
    assert_eq!(o.status.code(), Some(0), "SIGTERM: exit status 0\n{out}\n{err}");
    assert!(out.contains("hydrohil-rt run report"), "{out}");
    assert!(out.contains("ended: stopped on request"), "{out}");
    assert!(out.contains("TET"), "{out}");
    let written = report_num(&out, "recorder:");
    assert_eq!(report_num_before(&out, "dropped)"), 0, "no recorder drops: {out}");
    let csv = Csv::read(&dir.path().join("run.csv"));
    assert_eq!(csv.header.len(), 28);
    assert_eq!(csv.rows.len() as u64, written, "every pushed row is in the file");
    for w in csv.rows.windows(2) {
        assert!(w[1][0] > w[0][0], "times increase: {} then {}", w[0][0], w[1][0]);
    }
    let steps = report_num(&out, "steps done");
    let elapsed = report_num(&out, "periods elapsed");
    assert_eq!(steps + report_num(&out, "skipped"), elapsed, "{out}");
    let last_t = csv.rows.last().unwrap()[0];
    // Rows every 10 steps, each recorded after its step: the last is within 10 steps.
    assert!(last_t <= steps as f64 * 5e-4 + 1e-9 && last_t > (steps as f64 - 11.0) * 5e-4);
    assert!(last_t >= 0.99, "ran for a second of simulated time: t = {last_t}");
    // No controller: the watchdog tripped and said so; the valves got exactly their safe
    // value (centred) in every row, before the trip included.
    assert!(err.contains("watchdog TRIPPED"), "{err}");
    let u = [csv.col("u1"), csv.col("u2"), csv.col("u3")];
    for r in &csv.rows {
        assert!(u.iter().all(|&i| r[i] == 0.0), "valves centred at t = {}", r[0]);
    }
}

/// docs/protocol_client.py as the controller of a real-time target: it says when it
/// listens, answers 1000 sensor frames and quits; every period is accounted for, every
/// reply accepted, and the watchdog trips once the client is gone.
#[test]
fn realtime_smoke_with_the_python_client() {
    if Command::new("python3").arg("--version").output().is_err() {
        eprintln!("python3 not found: skipped");
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let p = ports();
    let target = p[1].trim_start_matches("io.bind=").trim_matches('"').to_string();
    let client = p[3].trim_start_matches("io.peer=").trim_matches('"').to_string();
    let mut py = Live::start(
        Command::new("python3")
            .arg(root().join("docs/protocol_client.py"))
            .args(["--target", &target, "--bind", &client])
            .args(["--commands", "3", "--steps", "1000", "--timeout", "60"]),
        "python client",
    );
    py.wait_for(|l| l.starts_with("listening on"), "the client's readiness line");
    let mut srv = Live::hydrohil(
        &serve_args(dir.path(), &p, &["--duration", "inf", "--status", "0.05"]),
        "serve",
    );
    srv.wait_ready();
    let po = py.finish();
    assert!(po.status.success(), "{:?}", text(&po));
    assert!(text(&po).0.contains("replied to 1000 sensor frames"));
    // The client is gone: the watchdog trips with all 1000 replies accepted.
    let line = srv.wait_for(
        |l| l.starts_with("status: t = ") && l.contains("accepted 1000 ") && l.contains("watchdog TRIPPED"),
        "a status line with the watchdog tripped after the 1000 replies",
    );
    assert_eq!(status_num(&line, "rejected"), 0, "{line}");
    srv.signal("-TERM");
    let so = srv.finish();
    let (out, err) = text(&so);
    println!("{out}\n{err}");
    assert_eq!(so.status.code(), Some(0), "{out}\n{err}");
    assert!(out.contains("ended: stopped on request"), "{out}");
    let elapsed = report_num(&out, "periods elapsed");
    let steps = report_num(&out, "steps done");
    let skipped = report_num(&out, "skipped");
    assert_eq!(
        steps + skipped,
        elapsed,
        "steps done + periods skipped = periods elapsed"
    );
    assert!(steps > 1000, "the target outlived the client: {steps}");
    assert_eq!(report_num(&out, "frozen"), 0);
    assert_eq!(report_num_before(&out, "accepted,"), 1000, "{out}");
    assert!(report_num(&out, "watchdog:") >= 1, "{out}");
    assert!(out.contains("TRIPPED at the end"), "{out}");
}

/// No controller: the watchdog trips, valves exactly centred, no crash; a controller
/// started after the trip takes over and control resumes.
#[test]
fn watchdog_trips_without_a_controller_and_recovers_when_one_starts() {
    let dir = tempfile::tempdir().unwrap();
    let p = ports();
    let mut srv = Live::hydrohil(
        &serve_args(dir.path(), &p, &["--duration", "inf", "--status", "0.05"]),
        "serve",
    );
    srv.wait_ready();
    srv.wait_for(|l| l.contains("watchdog TRIPPED"), "the watchdog trip");
    let mut c = strs(&["controller", "pd"]);
    c.push(scenario().display().to_string());
    c.extend(p);
    c.extend(strs(&["--timeout", "0.5"]));
    let ctl = Live::hydrohil(&c, "controller");
    let rec = srv.wait_for(|l| l.contains("watchdog recovered"), "the recovery");
    let t_rec: f64 = rec
        .split("t = ")
        .nth(1)
        .and_then(|x| x.split_whitespace().next())
        .and_then(|x| x.parse().ok())
        .unwrap();
    srv.wait_sim_time(t_rec + 0.5);
    srv.signal("-TERM");
    let so = srv.finish();
    let co = ctl.finish();
    let (out, err) = text(&so);
    println!("{out}\n{err}\n{:?}", text(&co));
    assert_eq!(so.status.code(), Some(0), "{out}\n{err}");
    assert!(co.status.success(), "{:?}", text(&co));
    assert_eq!(report_num(&out, "watchdog:"), 1, "{out}");
    assert!(out.contains("not tripped at the end"), "{out}");
    let csv = Csv::read(&dir.path().join("run.csv"));
    let u = [csv.col("u1"), csv.col("u2"), csv.col("u3")];
    // Until the controller came, exactly the safe value 0; once it commands, the valve
    // commands are 12-bit codes, none of which is exactly 0.
    let first = csv
        .rows
        .iter()
        .position(|r| u.iter().any(|&i| r[i] != 0.0))
        .expect("control resumed");
    assert!(first > 10, "centred for a while first");
    assert!(
        csv.rows[first][0] >= 0.05,
        "commands only after the trip at 50 ms"
    );
    for r in &csv.rows[first..] {
        assert!(u.iter().all(|&i| r[i] != 0.0), "commanded at t = {}", r[0]);
    }
}

/// Malformed and out-of-range command frames: the `--status` line and the run report
/// count every rejected frame by reason and every clamped value.
#[test]
fn rejects_by_reason_and_clamped_values_in_status_and_report() {
    use hydrohil_rt::protocol::{FrameKind, MAX_FRAME_LEN, encode};
    let dir = tempfile::tempdir().unwrap();
    let p = ports();
    let target: std::net::SocketAddr = p[1]
        .trim_start_matches("io.bind=")
        .trim_matches('"')
        .parse()
        .unwrap();
    let peer = p[3].trim_start_matches("io.peer=").trim_matches('"').to_string();
    let ctl = UdpSocket::bind(&peer).unwrap();
    let stranger = UdpSocket::bind("127.0.0.1:0").unwrap();
    let mut srv = Live::hydrohil(
        &serve_args(dir.path(), &p, &["--duration", "inf", "--status", "0.05"]),
        "serve",
    );
    srv.wait_ready();
    let mut buf = [0u8; MAX_FRAME_LEN];
    let mut frame = |kind, seq, volts: &[f32]| {
        let n = encode(kind, seq, 0.0, 0, volts, &mut buf).unwrap();
        buf[..n].to_vec()
    };
    let good = frame(FrameKind::Command, 5, &[0.5, 0.0, -0.5]);
    let clamped = frame(FrameKind::Command, 6, &[12.0, -30.0, 10.0]); // 2 values clamped
    let sensor = frame(FrameKind::Sensor, 7, &[0.0, 0.0, 0.0]);
    let mut bad_magic = good.clone();
    bad_magic[0] = b'X';
    for d in [&bad_magic, &bad_magic, &bad_magic] {
        ctl.send_to(d, target).unwrap();
    }
    ctl.send_to(&good[..20], target).unwrap(); // truncated
    ctl.send_to(&good[..27], target).unwrap(); // truncated
    ctl.send_to(&sensor, target).unwrap(); // wrong_kind
    stranger.send_to(&good, target).unwrap(); // unknown_source
    ctl.send_to(&good, target).unwrap();
    ctl.send_to(&clamped, target).unwrap();
    let want = "rejected 7 (bad_magic 3, wrong_kind 1, truncated 2, unknown_source 1), 2 values clamped";
    let line = srv.wait_for(
        |l| l.starts_with("status: t = ") && l.contains(" rejected 7 ") && l.contains(" 2 values clamped"),
        "7 rejects and 2 clamped values",
    );
    assert!(line.contains(want), "{line}");
    srv.signal("-TERM");
    let so = srv.finish();
    let (out, err) = text(&so);
    assert_eq!(so.status.code(), Some(0), "{out}\n{err}");
    assert!(
        out.contains("rx 9 frames, 2 accepted, 7 rejected (bad_magic 3, wrong_kind 1, truncated 2, unknown_source 1), 2 values clamped"),
        "{out}"
    );
}

/// Busy loops on every core, killed when dropped.
struct Burners(Vec<Child>);

impl Burners {
    fn start() -> Burners {
        let n = std::thread::available_parallelism().map_or(2, |n| n.get()).max(2);
        Burners(
            (0..n)
                .map(|_| {
                    Command::new("sh")
                        .args(["-c", "while :; do :; done"])
                        .spawn()
                        .unwrap()
                })
                .collect(),
        )
    }
}

impl Drop for Burners {
    fn drop(&mut self) {
        for c in &mut self.0 {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}

/// The in-process PD (loopback board) is stepped inside the loop, so the closed loop's
/// result depends on the model and the scenario only: a real-time run while busy loops
/// burn every core records exactly the rows of an unloaded run and of an as-fast-as-
/// possible run, bit for bit (with `overrun = "skip"` a loaded run may skip periods and
/// then stops at fewer steps: its rows are a prefix; with `catch-up` all of them).
#[test]
fn in_process_controller_gives_the_same_run_under_load() {
    let dir = tempfile::tempdir().unwrap();
    let run = |name: &str, extra: &[&str]| -> (String, String) {
        let d = dir.path().join(name);
        let mut a = serve_args(
            &d,
            &strs(&["--set", "io.backend=\"loopback\"", "--duration", "2"]),
            extra,
        );
        a.extend(strs(&["--status", "0.5"]));
        let o = Live::hydrohil(&a, name).finish();
        let (out, err) = text(&o);
        assert!(o.status.success(), "{name}: {out}\n{err}");
        assert!(out.contains("ended: completed"), "{out}");
        assert_eq!(
            report_num(&out, "watchdog:"),
            0,
            "{name}: a command every step\n{out}"
        );
        assert_eq!(report_num(&out, "frozen"), 0);
        assert_eq!(
            report_num(&out, "steps done") + report_num(&out, "skipped"),
            report_num(&out, "periods elapsed")
        );
        (std::fs::read_to_string(d.join("run.csv")).unwrap(), out)
    };
    let (fast, _) = run("fast", &["--fast"]);
    let (calm, _) = run("calm", &[]);
    let (loaded_skip, loaded_catch_up) = {
        let _burn = Burners::start();
        (
            run("loaded-skip", &[]).0,
            run("loaded-catch-up", &["--set", "rt.overrun=\"catch-up\""]).0,
        )
    };
    assert_eq!(fast.lines().count(), 401, "header + 4000 steps / 10");
    assert!(
        calm.lines().count() > 1 && fast.starts_with(&calm),
        "unloaded real time = fast"
    );
    assert!(
        loaded_skip.lines().count() > 1 && fast.starts_with(&loaded_skip),
        "loaded (skip) is a prefix of the fast run"
    );
    assert_eq!(loaded_catch_up, fast, "loaded (catch-up) = fast, bit for bit");
}
