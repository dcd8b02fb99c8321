//! The dashboard's browser end-to-end test (crates/host/e2e/dashboard.test.mjs: headless
//! Debian Chromium driven by playwright-core) against this build's `hydrohil serve --api`,
//! opened the way a user does: from the printed dashboard URL with its token (the page
//! without the token is refused; the test checks that too).
//! Needs `apt-get install chromium nodejs npm` and `npm ci` in crates/host/e2e, so it is
//! ignored by default; CI runs it with
//! `cargo test -p hydrohil --test dashboard_e2e -- --ignored`.

use std::process::Command;

#[test]
#[ignore = "needs Debian chromium, node and `npm ci` in crates/host/e2e"]
fn dashboard_in_headless_chromium() {
    let e2e = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../host/e2e");
    assert!(
        e2e.join("node_modules/playwright-core").exists(),
        "run `npm ci` in {} first",
        e2e.display()
    );
    let shot = std::env::temp_dir().join("hydrohil-dashboard.png");
    let st = Command::new("node")
        .arg("dashboard.test.mjs")
        .current_dir(&e2e)
        .env("HYDROHIL_BIN", env!("CARGO_BIN_EXE_hydrohil"))
        .env("SCREENSHOT", &shot)
        .status()
        .expect("running node");
    assert!(
        st.success(),
        "dashboard e2e test failed (screenshot: {})",
        shot.display()
    );
}
