//! `hydrohil io probe`: without the `comedi` feature it says how to get it; with it, a
//! missing device is a clear error (a real device is probed where one exists).
mod common;

use common::hydrohil;

#[test]
fn probe_explains_itself() {
    let out = hydrohil(&["io", "probe", "/dev/comedi_hydrohil_none"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    if cfg!(feature = "comedi") {
        assert!(
            err.contains("cannot open Comedi device /dev/comedi_hydrohil_none"),
            "{err}"
        );
    } else {
        assert!(
            err.contains("/dev/comedi_hydrohil_none") && err.contains("--features comedi"),
            "{err}"
        );
    }
}
