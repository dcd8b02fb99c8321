//! `hydrohil serve` with scripted faults: faults.csv beside run.csv, the switches in the
//! run report.

use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

#[test]
fn serve_writes_faults_csv_and_reports_the_faults() {
    let dir = tempfile::tempdir().unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_hydrohil"))
        .arg("serve")
        .arg(root().join("scenarios/fig9-hil.toml"))
        .args(["--fast", "--lockstep", "--duration", "2", "--out"])
        .arg(dir.path())
        .args([
            "--set",
            "io.backend=\"loopback\"",
            "--set",
            r#"faults=[{type="supply_pressure", start=0.5, end=1.5, value=70e5}, {type="frame_loss", start=1.0, value=0.5, seed=2}]"#,
        ])
        .output()
        .unwrap();
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{out}\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert_eq!(
        std::fs::read_to_string(dir.path().join("faults.csv")).unwrap(),
        "t,fault,state\n0.5,supply_pressure,on\n1,frame_loss,on\n1.5,supply_pressure,off\n"
    );
    assert!(out.contains("faults:\n"), "{out}");
    assert!(out.contains("supply_pressure on"), "{out}");
    assert!(
        out.contains("active at the end: frame_loss; command frames lost to frame_loss: "),
        "{out}"
    );
    assert!(dir.path().join("run.csv").is_file());
}
