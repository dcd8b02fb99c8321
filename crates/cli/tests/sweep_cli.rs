//! `hydrohil sweep` and `hydrohil sweep merge`: shards merged equal the one-machine run
//! byte for byte, --keep-runs, refusals with exit status 2.

mod common;
use common::{hydrohil, repo};

const TINY: &str = "crates/sweep/tests/data/tiny.toml";

fn ok(o: &std::process::Output) -> String {
    assert!(
        o.status.success(),
        "{}\n{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout).into_owned()
}

#[test]
fn shards_merge_into_the_one_machine_result_byte_for_byte() {
    let tmp = tempfile::tempdir().unwrap();
    let d = |s: &str| tmp.path().join(s).to_str().unwrap().to_string();
    let out = ok(&hydrohil(&[
        "sweep",
        TINY,
        "--out",
        &d("whole"),
        "--jobs",
        "2",
        "--keep-runs",
    ]));
    assert!(out.contains("8 cases") && out.contains("8 ok"), "{out}");
    assert!(out.contains("2 stability estimates"), "{out}");
    for i in 0..3 {
        let shard = format!("{i}/3");
        ok(&hydrohil(&[
            "sweep",
            TINY,
            "--out",
            &d(&format!("s{i}")),
            "--shard",
            &shard,
            "--jobs",
            "1",
            "--no-plot",
        ]));
    }
    let merged = ok(&hydrohil(&[
        "sweep",
        "merge",
        &d("s2"),
        &d("s0"),
        &d("s1"),
        "--out",
        &d("merged"),
    ]));
    assert!(merged.contains("3 folders, 8 cases"), "{merged}");
    for f in ["results.csv", "results.parquet"] {
        let a = std::fs::read(tmp.path().join("whole").join(f)).unwrap();
        let b = std::fs::read(tmp.path().join("merged").join(f)).unwrap();
        assert!(a == b, "{f} differs");
    }
    let csv = std::fs::read_to_string(tmp.path().join("whole/results.csv")).unwrap();
    assert_eq!(
        csv.lines().next().unwrap(),
        "index,arm.m2,loads.f_ext,axis.xp.controller.kp,theta1_err,xp_rms,status,message"
    );
    assert_eq!(csv.lines().count(), 9);
    // --keep-runs: each case's run.csv, 1 s at 5 ms = 201 rows
    let run = std::fs::read_to_string(tmp.path().join("whole/runs/000007/run.csv")).unwrap();
    assert_eq!(run.lines().count(), 202);
    assert!(tmp.path().join("merged/plots/hist-xp_rms.svg").is_file());
    // merging an incomplete set is refused
    let o = hydrohil(&["sweep", "merge", &d("s0"), &d("s1"), "--out", &d("bad")]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("cases"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
}

#[test]
fn a_bad_sweep_or_shard_is_refused_with_exit_status_2() {
    let tmp = tempfile::tempdir().unwrap();
    let bad = tmp.path().join("bad.toml");
    let scenario = repo().join("scenarios/fig9.toml");
    std::fs::write(
        &bad,
        format!(
            "[sweep]\nscenario = \"{}\"\nsamples = 2\nseed = 1\n[[sweep.param]]\nkey = \"supply.pressure\"\ndist = \"gamma\"\nmean = 1\nsd = 1\n[[sweep.metric]]\nname = \"e\"\nsignal = \"theta1\"\nmetric = \"max\"\nwindow = [0, 1]\n",
            scenario.display()
        ),
    )
    .unwrap();
    let out = tmp.path().join("o");
    let o = hydrohil(&["sweep", bad.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("bad.toml: sweep.param[0].dist = \"gamma\""), "{e}");
    let o = hydrohil(&["sweep", TINY, "--out", out.to_str().unwrap(), "--shard", "3/3"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--shard 3/3"));
}
