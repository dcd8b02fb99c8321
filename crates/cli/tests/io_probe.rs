//! `hydrohil io probe`: without the `comedi` feature it says how to get it; with it, a
//! missing device is a clear error (a real device is probed where one exists).
mod common;

use common::hydrohil;

#[test]
fn probe_explains_itself() {
    let out = hydrohil(&["io", "probe", "/dev/comedi_hydrohil_none"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    says_why(&err);
}

/// With the feature: the missing device is named; without: the build has no Comedi, and
/// how to get one that has.
fn says_why(err: &str) {
    if cfg!(feature = "comedi") {
        assert!(
            err.contains("cannot open Comedi device /dev/comedi_hydrohil_none"),
            "{err}"
        );
    } else {
        assert!(
            err.contains("/dev/comedi_hydrohil_none")
                && err.contains("built without Comedi support")
                && err.contains("--features comedi"),
            "{err}"
        );
    }
}

/// `hydrohil serve scenarios/fig9-comedi.toml` (one board) and `fig9-labpc2.toml` (two):
/// without the feature the backend is refused saying the build has no Comedi (naming
/// every device); with it, the missing device is named with the key that names it. Either
/// way the run does not start and nothing is left running.
#[test]
fn serve_on_a_comedi_scenario_without_a_device_or_the_feature_says_why() {
    for name in ["fig9-comedi.toml", "fig9-labpc2.toml"] {
        let dir = tempfile::tempdir().unwrap();
        let scen = format!("{}/../../scenarios/{name}", env!("CARGO_MANIFEST_DIR"));
        let out = hydrohil(&[
            "serve",
            &scen,
            "--set",
            "io.device=\"/dev/comedi_hydrohil_none\"",
            "--out",
            dir.path().to_str().unwrap(),
        ]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{err}");
        assert!(
            err.contains(&format!("{name}: [io]: cannot open the board")),
            "{err}"
        );
        says_why(&err);
        if cfg!(feature = "comedi") {
            assert!(
                err.contains("io.device = \"/dev/comedi_hydrohil_none\": cannot open"),
                "{err}"
            );
        } else if name == "fig9-labpc2.toml" {
            assert!(
                err.contains("(device /dev/comedi_hydrohil_none, /dev/comedi1)"),
                "{err}"
            );
        }
        assert!(!err.contains("serve: running"), "{err}");
    }
}
