//! `hydrohil test` against an external controller: per case, the target (`hydrohil
//! serve --lockstep --fast` on the case's own UDP ports, with the case's overrides and
//! faults) and the suite's controller command run as two processes, started and stopped
//! here; the target's run.csv is then judged like an offline run.

use hydrohil_suite::{Case, CaseResult, judge_case, read_run_csv};
use std::net::UdpSocket;
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// A free loopback UDP port (bound and released).
fn free_port() -> std::io::Result<u16> {
    Ok(UdpSocket::bind("127.0.0.1:0")?.local_addr()?.port())
}

/// The controller command with its placeholders filled in: `{port}` (the controller's
/// UDP port, `io.peer`), `{target_port}` (the target's, `io.bind`), `{scenario}` (the
/// scenario file), `{hydrohil}` (this executable).
pub fn expand(cmd: &[String], port: u16, target_port: u16, scenario: &Path, exe: &Path) -> Vec<String> {
    cmd.iter()
        .map(|a| {
            a.replace("{port}", &port.to_string())
                .replace("{target_port}", &target_port.to_string())
                .replace("{scenario}", &scenario.display().to_string())
                .replace("{hydrohil}", &exe.display().to_string())
        })
        .collect()
}

/// Waits for `child` up to `limit`, killing it (and saying so) if it does not end.
fn wait(mut child: Child, limit: Duration) -> (Option<std::process::ExitStatus>, String) {
    let start = Instant::now();
    loop {
        match child.try_wait() {
            Ok(Some(st)) => {
                let out = child.wait_with_output().map(|o| {
                    format!(
                        "{}{}",
                        String::from_utf8_lossy(&o.stdout),
                        String::from_utf8_lossy(&o.stderr)
                    )
                });
                return (Some(st), out.unwrap_or_default());
            }
            Ok(None) if start.elapsed() < limit => std::thread::sleep(Duration::from_millis(20)),
            _ => {
                let _ = child.kill();
                let out = child.wait_with_output().map(|o| {
                    format!(
                        "{}{}",
                        String::from_utf8_lossy(&o.stdout),
                        String::from_utf8_lossy(&o.stderr)
                    )
                });
                return (None, out.unwrap_or_default());
            }
        }
    }
}

fn tail(s: &str) -> String {
    let lines: Vec<&str> = s.lines().collect();
    lines[lines.len().saturating_sub(8)..].join("\n")
}

/// Runs `case` on the target against the controller `cmd`, writing into `dir`.
pub fn run_case(case: &Case, cmd: &[String], scenario: &Path, dir: &Path) -> CaseResult {
    let result = (|| -> Result<(), String> {
        std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        let exe = std::env::current_exe().map_err(|e| e.to_string())?;
        let (tp, cp) = (
            free_port().map_err(|e| e.to_string())?,
            free_port().map_err(|e| e.to_string())?,
        );
        let mut sets = vec![
            "io.backend=\"udp\"".to_string(),
            format!("io.bind=\"127.0.0.1:{tp}\""),
            format!("io.peer=\"127.0.0.1:{cp}\""),
        ];
        sets.extend(case.overrides.iter().cloned());
        let faults = toml::Value::try_from(&case.fault_entries).map_err(|e| e.to_string())?;
        sets.push(format!("faults={faults}"));
        let argv = expand(cmd, cp, tp, scenario, &exe);
        let controller = Command::new(&argv[0])
            .args(&argv[1..])
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .map_err(|e| format!("suite.controller {:?}: cannot start: {e}", argv[0]))?;
        let mut serve = Command::new(&exe);
        serve
            .arg("serve")
            .arg(scenario)
            .args(["--lockstep", "--fast", "--out"])
            .arg(dir);
        for s in &sets {
            serve.args(["--set", s]);
        }
        let target = serve
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .map_err(|e| format!("the target: cannot start: {e}"))?;
        // lockstep at full speed takes about a second per 16 s of Figure 9; allow for a
        // loaded machine and for lockstep timeouts
        let limit = Duration::from_secs_f64(60.0 + 10.0 * case.experiment.scenario.duration);
        let (st, out) = wait(target, limit);
        let (_, cout) = wait(controller, Duration::from_secs(10));
        match st {
            Some(s) if s.success() => {}
            Some(s) => return Err(format!("the target failed ({s}):\n{}", tail(&out))),
            None => {
                return Err(format!(
                    "the target did not finish within {} s; killed",
                    limit.as_secs()
                ));
            }
        }
        if !out.contains("ended: completed") {
            return Err(format!(
                "the target's run did not complete:\n{}\ncontroller:\n{}",
                tail(&out),
                tail(&cout)
            ));
        }
        // the target writes faults.csv when there are faults; every case has one
        let fcsv = dir.join("faults.csv");
        if !fcsv.exists() {
            std::fs::write(&fcsv, "t,fault,state\n").map_err(|e| format!("{}: {e}", fcsv.display()))?;
        }
        Ok(())
    })();
    let rows = match &result {
        Ok(()) => read_run_csv(&dir.join("run.csv")),
        Err(_) => Ok(Vec::new()),
    };
    match rows {
        Ok(rows) => judge_case(case, rows, Vec::new(), Some(dir), result),
        Err(e) => judge_case(case, Vec::new(), Vec::new(), Some(dir), Err(e)),
    }
}
