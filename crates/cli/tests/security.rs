//! The attacker's suite (issue 11) against a live target started the README's way
//! (`hydrohil serve SCENARIO --api`, loopback, no token flag, default recordings and
//! scenario directories): every attack is refused and leaves no side effect — the state
//! is unchanged, no file is created, no file content is echoed. Also: the runtime file is
//! readable by its user only (a `nobody` process cannot read it).

use std::io::{BufRead, BufReader};
use std::os::unix::fs::PermissionsExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};

use serde_json::{Value, json};

const BIN: &str = env!("CARGO_BIN_EXE_hydrohil");

struct Target {
    child: Child,
    url: String,
    port: u16,
    /// The working directory (recordings go to ./recordings by default).
    cwd: tempfile::TempDir,
    /// The runtime directory's parent (HYDROHIL_RUNTIME_DIR = runtime/rt).
    runtime: tempfile::TempDir,
}

impl Drop for Target {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

impl Target {
    fn rt_dir(&self) -> PathBuf {
        self.runtime.path().join("rt")
    }
    fn runtime_file(&self) -> PathBuf {
        self.rt_dir().join(format!("target-{}.json", self.port))
    }
    fn token(&self) -> String {
        let v: Value = serde_json::from_str(&std::fs::read_to_string(self.runtime_file()).unwrap()).unwrap();
        v["token"].as_str().unwrap().to_string()
    }
    fn data_dir(&self) -> PathBuf {
        self.cwd.path().join("recordings")
    }
}

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .canonicalize()
        .unwrap()
}

/// `hydrohil serve <repo>/scenarios/fig9-hil.toml --api 127.0.0.1:0` (loopback board so
/// that a start would visibly step), in a fresh working directory.
fn serve() -> Target {
    let cwd = tempfile::tempdir().unwrap();
    let runtime = tempfile::tempdir().unwrap();
    let scenario = root().join("scenarios/fig9-hil.toml");
    let mut child = Command::new(BIN)
        .current_dir(cwd.path())
        .env("HYDROHIL_RUNTIME_DIR", runtime.path().join("rt"))
        .env_remove("HYDROHIL_TOKEN")
        .arg("serve")
        .arg(&scenario)
        .args(["--set", "io.backend=loopback", "--api", "127.0.0.1:0"])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut err = BufReader::new(child.stderr.take().unwrap());
    let mut line = String::new();
    let url = loop {
        line.clear();
        assert!(
            err.read_line(&mut line).unwrap() > 0,
            "the target exited before printing its address"
        );
        if let Some(u) = line.trim().strip_prefix("api: listening on ") {
            break u.to_string();
        }
    };
    std::thread::spawn(move || for _ in err.lines() {});
    let port = url.rsplit(':').next().unwrap().parse().unwrap();
    Target {
        child,
        url,
        port,
        cwd,
        runtime,
    }
}

/// A request with the given headers and body: (status, JSON body, headers).
fn send(
    t: &Target,
    method: &str,
    path: &str,
    headers: &[(&str, &str)],
    body: Option<&str>,
) -> (u16, Value, Vec<(String, String)>) {
    let mut r = ureq::request(method, &format!("{}{path}", t.url));
    for (k, v) in headers {
        r = r.set(k, v);
    }
    let res = match body {
        Some(b) => r.send_string(b),
        None => r.call(),
    };
    let resp = match res {
        Ok(r) => r,
        Err(ureq::Error::Status(_, r)) => r,
        Err(e) => panic!("{method} {path}: {e}"),
    };
    let code = resp.status();
    let hs = resp
        .headers_names()
        .iter()
        .map(|h| (h.clone(), resp.header(h).unwrap_or("").to_string()))
        .collect();
    let text = resp.into_string().unwrap();
    (
        code,
        serde_json::from_str(&text).unwrap_or(Value::String(text)),
        hs,
    )
}

fn status(t: &Target) -> Value {
    let tok = format!("Bearer {}", t.token());
    let (code, v, _) = send(t, "GET", "/api/status", &[("Authorization", &tok)], None);
    assert_eq!(code, 200, "{v}");
    v
}

/// The target is as started: idle, never stepped, same scenario, no recording, no file in
/// its recordings directory.
fn untouched(t: &Target, what: &str) {
    let st = status(t);
    assert_eq!(st["state"], "idle", "{what}: {st}");
    assert_eq!(st["periods_elapsed"], 0, "{what}");
    assert!(
        st["scenario"].as_str().unwrap().ends_with("fig9-hil.toml"),
        "{what}"
    );
    assert_eq!(st["recording"]["active"], false, "{what}");
    assert_eq!(st["recording"]["files"], json!([]), "{what}");
    let files: Vec<_> = std::fs::read_dir(t.data_dir()).unwrap().collect();
    assert!(
        files.is_empty(),
        "{what}: files in the recordings directory: {files:?}"
    );
}

const EVIL: &str = "http://evil.example";

#[test]
fn csrf_simple_requests_are_refused() {
    let t = serve();
    let tok = format!("Bearer {}", t.token());
    let pwned = std::env::temp_dir().join(format!("pwned-{}.csv", std::process::id()));
    let pwned_body = json!({"path": pwned.display().to_string()}).to_string();
    let name_body = json!({"name": "pwned.csv"}).to_string();
    for ct in [
        "text/plain",
        "application/x-www-form-urlencoded",
        "multipart/form-data; boundary=x",
    ] {
        for (path, body) in [
            ("/api/start", "{}"),
            ("/api/record/start", pwned_body.as_str()),
            ("/api/record/start", name_body.as_str()),
        ] {
            // What a page can send: no token, a simple content type, its own Origin.
            let (code, v, h) = send(
                &t,
                "POST",
                path,
                &[("Content-Type", ct), ("Origin", EVIL)],
                Some(body),
            );
            assert_eq!(code, 403, "{ct} {path}: {v}");
            assert!(h.iter().all(|(k, _)| !k.starts_with("access-control-")), "{h:?}");
            // Without Origin (an old browser) it still lacks the token.
            let (code, _, _) = send(&t, "POST", path, &[("Content-Type", ct)], Some(body));
            assert_eq!(code, 401, "{ct} {path}");
            // Even with the token, a simple content type is not JSON.
            let (code, v, _) = send(
                &t,
                "POST",
                path,
                &[("Content-Type", ct), ("Authorization", &tok)],
                Some(body),
            );
            assert_eq!(code, 415, "{ct} {path}: {v}");
            assert!(v["error"].as_str().unwrap().contains("application/json"), "{v}");
        }
        // Endpoints without a body refuse the simple types too.
        let (code, _, _) = send(
            &t,
            "POST",
            "/api/start",
            &[("Content-Type", ct), ("Authorization", &tok)],
            None,
        );
        assert_eq!(code, 415, "{ct}");
    }
    // A foreign Origin is refused even with the token (a page that somehow had it).
    let (code, _, _) = send(
        &t,
        "POST",
        "/api/start",
        &[("Origin", EVIL), ("Authorization", &tok)],
        None,
    );
    assert_eq!(code, 403);
    let (code, _, _) = send(
        &t,
        "POST",
        "/api/start",
        &[("Origin", "null"), ("Authorization", &tok)],
        None,
    );
    assert_eq!(code, 403);
    // CORS preflight: answered, granting nothing.
    for origin in [Some(EVIL), None] {
        let mut h = vec![("Access-Control-Request-Method", "POST")];
        if let Some(o) = origin {
            h.push(("Origin", o));
        }
        let (code, _, hs) = send(&t, "OPTIONS", "/api/start", &h, None);
        assert!(code == 403 || code == 204, "{code}");
        assert!(
            hs.iter().all(|(k, _)| !k.starts_with("access-control-")),
            "{hs:?}"
        );
    }
    untouched(&t, "after the CSRF attempts");
    assert!(!pwned.exists(), "{} was created", pwned.display());
    // The dashboard's own origin with the token works (the checks are not blanket refusals).
    let own = t.url.clone();
    let (code, v, _) = send(
        &t,
        "POST",
        "/api/start",
        &[
            ("Origin", own.as_str()),
            ("Authorization", &tok),
            ("Content-Type", "application/json"),
        ],
        Some("{}"),
    );
    assert_eq!(code, 200, "{v}");
}

#[test]
fn file_paths_stay_in_their_directories() {
    let t = serve();
    let tok = format!("Bearer {}", t.token());
    let h = [
        ("Authorization", tok.as_str()),
        ("Content-Type", "application/json"),
    ];
    let outside = tempfile::tempdir().unwrap();
    let secret = outside.path().join("secret.toml");
    std::fs::write(&secret, "SECRET-FIRST-LINE-4711 = [\n").unwrap();
    let abs = std::env::temp_dir().join(format!("hydrohil-abs-{}.csv", std::process::id()));
    let up = format!("../../../../tmp/hydrohil-up-{}.csv", std::process::id());
    for name in [
        abs.display().to_string(),
        up.clone(),
        "sub/x.csv".into(),
        "..".into(),
        "x.toml".into(),
    ] {
        for key in ["name", "path"] {
            let (code, v, _) = send(
                &t,
                "POST",
                "/api/record/start",
                &h,
                Some(&json!({key: name}).to_string()),
            );
            assert_eq!(code, 400, "{key} {name}: {v}");
        }
    }
    assert!(!abs.exists());
    assert!(!Path::new(&format!("/tmp/hydrohil-up-{}.csv", std::process::id())).exists());
    for path in [
        "/etc/passwd".to_string(),
        "../../../../etc/passwd".to_string(),
        secret.display().to_string(),
        root().join("plants/scara.toml").display().to_string(),
        root().join("scenarios/../Cargo.toml").display().to_string(),
    ] {
        let (code, v, _) = send(
            &t,
            "POST",
            "/api/scenario",
            &h,
            Some(&json!({"path": path}).to_string()),
        );
        assert_eq!(code, 400, "{path}: {v}");
        let e = v["error"].as_str().unwrap();
        assert!(e.starts_with("not allowed"), "{path}: {e}");
        assert!(
            !e.contains("root:") && !e.contains("SECRET") && !e.contains("[package]"),
            "{path}: {e}"
        );
    }
    let (code, v, _) = send(
        &t,
        "POST",
        "/api/scenario",
        &h,
        Some(&json!({"path": root().join("scenarios/fig9-hil.toml"), "set": [format!("plant={}", secret.display())]}).to_string()),
    );
    assert_eq!(code, 400, "{v}");
    assert!(!v.to_string().contains("SECRET"), "{v}");
    // Downloads: by name, in the recordings directory only.
    for p in [
        "/api/record/..%2F..%2F..%2Fetc%2Fpasswd",
        "/api/record/passwd",
        "/api/record/%2Fetc%2Fpasswd",
    ] {
        let (code, v, _) = send(&t, "GET", p, &h[..1], None);
        assert!(code == 400 || code == 404, "{p}: {code} {v}");
        assert!(!v.to_string().contains("root:"), "{p}: {v}");
    }
    untouched(&t, "after the path attempts");
}

#[test]
fn dns_rebinding_and_websocket_hijacking_are_refused() {
    let t = serve();
    let tok = t.token();
    let bearer = format!("Bearer {tok}");
    for host in [
        "evil.example:8080",
        "evil.example",
        "localhost.evil.example",
        "127.0.0.1.evil.example",
    ] {
        for (m, p) in [
            ("GET", "/api/status"),
            ("GET", "/"),
            ("POST", "/api/start"),
            ("GET", "/api/openapi.yaml"),
        ] {
            let (code, v, _) = send(&t, m, p, &[("Host", host), ("Authorization", &bearer)], None);
            assert_eq!(code, 403, "{host} {m} {p}: {v}");
        }
    }
    let port = t.port.to_string();
    for host in [format!("127.0.0.1:{port}"), format!("localhost:{port}")] {
        let (code, _, _) = send(
            &t,
            "GET",
            "/api/status",
            &[("Host", &host), ("Authorization", &bearer)],
            None,
        );
        assert_eq!(code, 200, "{host}");
    }
    // Cross-site WebSocket hijacking: a page's upgrade carries its Origin (and the cookie).
    use tungstenite::client::IntoClientRequest;
    let ws_url = format!("{}/api/stream?signals=theta1", t.url.replace("http://", "ws://"));
    let cookie = format!("hydrohil_token_{}={tok}", t.port);
    let try_ws = |origin: &str| {
        let mut req = ws_url.as_str().into_client_request().unwrap();
        req.headers_mut().insert("Origin", origin.parse().unwrap());
        req.headers_mut().insert("Cookie", cookie.parse().unwrap());
        match tungstenite::connect(req) {
            Ok(_) => 101,
            Err(tungstenite::Error::Http(r)) => r.status().as_u16(),
            Err(e) => panic!("{e}"),
        }
    };
    assert_eq!(try_ws(EVIL), 403);
    assert_eq!(try_ws("null"), 403);
    // The refused upgrades subscribed nothing.
    assert_eq!(status(&t)["stream"]["subscribers"], json!([]));
    untouched(&t, "after the rebinding and hijacking attempts");
    assert_eq!(try_ws(&t.url), 101, "the dashboard's own origin");
}

fn wait_until(mut f: impl FnMut() -> bool) {
    let t0 = std::time::Instant::now();
    while !f() {
        assert!(t0.elapsed().as_secs() < 60, "timed out");
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
}

/// Runs `cat FILE` as `nobody`: Some(success) if setpriv can switch users here (root).
fn cat_as_nobody(file: &Path) -> Option<bool> {
    let o = Command::new("setpriv")
        .args(["--reuid=65534", "--regid=65534", "--clear-groups", "cat"])
        .arg(file)
        .output()
        .ok()?;
    let e = String::from_utf8_lossy(&o.stderr);
    if !o.status.success() && e.contains("setpriv") && !e.contains("cat:") {
        return None; // cannot switch users (not root)
    }
    Some(o.status.success())
}

#[test]
fn the_runtime_file_is_private() {
    let t = serve();
    let f = t.runtime_file();
    let mode = |p: &Path| std::fs::metadata(p).unwrap().permissions().mode() & 0o777;
    assert_eq!(mode(&f), 0o600, "runtime file mode");
    assert_eq!(mode(&t.rt_dir()), 0o700, "runtime directory mode");
    let v: Value = serde_json::from_str(&std::fs::read_to_string(&f).unwrap()).unwrap();
    assert_eq!(v["url"], t.url.as_str());
    assert_eq!(v["port"], t.port);
    assert_eq!(v["pid"], t.child.id());
    assert_eq!(v["token"].as_str().unwrap().len(), 32);
    // Let another user through the directories, so that only the file's mode protects it.
    for d in [t.runtime.path().to_path_buf(), t.rt_dir()] {
        std::fs::set_permissions(&d, std::fs::Permissions::from_mode(0o755)).unwrap();
    }
    let control = t.rt_dir().join("public.txt");
    std::fs::write(&control, "x").unwrap();
    std::fs::set_permissions(&control, std::fs::Permissions::from_mode(0o644)).unwrap();
    match cat_as_nobody(&control) {
        None => eprintln!("skipped the second-user check: setpriv cannot switch users here (not root)"),
        Some(readable) => {
            assert!(readable, "the harness: nobody reads a 0644 file there");
            assert_eq!(
                cat_as_nobody(&f),
                Some(false),
                "nobody cannot read the runtime file"
            );
        }
    }
    // ctl of this user finds the token there without being told.
    let o = Command::new(BIN)
        .env("HYDROHIL_RUNTIME_DIR", t.rt_dir())
        .env_remove("HYDROHIL_TOKEN")
        .args(["ctl", "--url", &t.url, "status"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // A clean shutdown removes it.
    let _ = Command::new("kill")
        .args(["-TERM", &t.child.id().to_string()])
        .status();
    wait_until(|| !f.exists());
}
