//! The control API (HTTP/JSON + WebSocket, docs/api.yaml) and the dashboard, on a tokio
//! runtime of its own threads (never the real-time thread).

use std::collections::BTreeMap;
use std::net::SocketAddr;
use std::path::PathBuf;
use std::sync::{Arc, PoisonError};
use std::time::Duration;

use axum::Router;
use axum::body::Bytes;
use axum::extract::ws::{Message, WebSocket, WebSocketUpgrade};
use axum::extract::{DefaultBodyLimit, Path, Query, Request, State};
use axum::http::{HeaderMap, HeaderValue, Method, StatusCode, header};
use axum::middleware::{self, Next};
use axum::response::{IntoResponse, Response};
use axum::routing::{get, post};
use futures_util::{SinkExt, StreamExt};
use hydrohil_config::Target as OverrideTarget;
use hydrohil_config::{Override, load_experiment};
use hydrohil_hil::HilCommand;
use hydrohil_model::PreparedParams;
use serde_json::{Value, json};

use crate::files;
use crate::hub::{Format, Frame, Hub};
use crate::params::{Field, ParamSpec};
use crate::target::{Control, FaultError, FaultRecord, Target, send};

/// Largest accepted request body \[bytes\].
pub const BODY_LIMIT: usize = 64 * 1024;
/// Kernel send buffer per connection \[bytes\].
pub const SEND_BUFFER: usize = 32 * 1024;
/// Most WebSocket subscribers at once.
pub const MAX_SUBSCRIBERS: usize = 256;

/// Server settings (docs/security.md).
#[derive(Debug, Clone)]
pub struct ServerConfig {
    /// Address to bind (port 0: an ephemeral port).
    pub addr: SocketAddr,
    /// The token every request must carry; None only with `--no-token` on a loopback
    /// address ([`ServerConfig::without_token`]).
    pub token: Option<String>,
    /// Host names accepted in the `Host` header besides IP literals and `localhost`
    /// (`--allow-host`; a leading dot also accepts every subdomain).
    pub allowed_hosts: Vec<String>,
    /// Directory of the recordings (`--data-dir`), created (0700) if missing.
    pub data_dir: PathBuf,
    /// Directories scenarios may be loaded from (`--scenario-dir`); empty: the served
    /// scenario's own directory.
    pub scenario_dirs: Vec<PathBuf>,
}

impl ServerConfig {
    /// Settings for `addr` with `token`, or a generated one.
    pub fn new(addr: SocketAddr, token: Option<String>) -> ServerConfig {
        ServerConfig {
            addr,
            token: Some(token.unwrap_or_else(generate_token)),
            allowed_hosts: Vec::new(),
            data_dir: PathBuf::from("recordings"),
            scenario_dirs: Vec::new(),
        }
    }

    /// Settings without a token (`--no-token`): loopback addresses only. Any process of
    /// any user of this machine can then control the target.
    pub fn without_token(addr: SocketAddr) -> Result<ServerConfig, String> {
        if !addr.ip().is_loopback() {
            return Err(format!(
                "--no-token is accepted only on a loopback address (127.0.0.1, ::1), not {addr}: anyone who can reach {} could control the target",
                addr.ip()
            ));
        }
        Ok(ServerConfig {
            token: None,
            ..ServerConfig::new(addr, Some(String::new()))
        })
    }
}

/// A random 128-bit token as hex.
pub fn generate_token() -> String {
    let mut b = [0u8; 16];
    getrandom::fill(&mut b).expect("the OS random source");
    b.iter().map(|x| format!("{x:02x}")).collect()
}

/// Shared state of the handlers.
pub struct App {
    /// The target.
    pub target: Arc<Target>,
    /// The hub.
    pub hub: Hub,
    /// Settings (`data_dir` and `scenario_dirs` canonical).
    pub config: ServerConfig,
    /// The token cookie's name, `hydrohil_token_PORT` (cookies are not port-specific).
    pub cookie: String,
}

type S = State<Arc<App>>;

/// A running server.
pub struct Server {
    /// The bound address.
    pub addr: SocketAddr,
    /// Handlers' state.
    pub app: Arc<App>,
    runtime: Option<tokio::runtime::Runtime>,
    shutdown: Option<tokio::sync::oneshot::Sender<()>>,
}

impl Server {
    /// Binds and starts serving on a 2-thread tokio runtime.
    pub fn start(target: Arc<Target>, config: ServerConfig) -> anyhow::Result<Server> {
        let mut config = config;
        config.data_dir = files::prepare_data_dir(&config.data_dir).map_err(|e| {
            anyhow::anyhow!(
                "--data-dir {}: cannot create or open it: {e}",
                config.data_dir.display()
            )
        })?;
        if config.scenario_dirs.is_empty() {
            let c = target.control.lock().unwrap_or_else(PoisonError::into_inner);
            let p = &c.exp.scenario_path;
            let dir = match p.parent() {
                Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
                _ => PathBuf::from("."),
            };
            config.scenario_dirs.push(dir);
        }
        for d in &mut config.scenario_dirs {
            *d = d
                .canonicalize()
                .map_err(|e| anyhow::anyhow!("--scenario-dir {}: {e}", d.display()))?;
        }
        let rt = tokio::runtime::Builder::new_multi_thread()
            .worker_threads(2)
            .thread_name("hydrohil-api")
            .enable_all()
            .build()?;
        let listener = rt.block_on(tokio::net::TcpListener::bind(config.addr))?;
        let addr = listener.local_addr()?;
        let names = hydrohil_sim::COLUMNS.iter().map(|s| s.to_string()).collect();
        let hub = Hub::start(Arc::clone(&target.stream_slot), names);
        let cookie = format!("hydrohil_token_{}", addr.port());
        let app = Arc::new(App {
            target,
            hub,
            config,
            cookie,
        });
        let router = router(Arc::clone(&app));
        let (tx, rx) = tokio::sync::oneshot::channel::<()>();
        // A modest kernel send buffer per connection, so that a subscriber that stops
        // reading shows up in its (counted) queue within a second or so instead of
        // megabytes of socket buffer later.
        let listener = axum::serve::ListenerExt::tap_io(listener, |tcp: &mut tokio::net::TcpStream| {
            let _ = tcp.set_nodelay(true);
            let _ = socket2::SockRef::from(&*tcp).set_send_buffer_size(SEND_BUFFER);
        });
        rt.spawn(async move {
            let _ = axum::serve(listener, router)
                .with_graceful_shutdown(async {
                    let _ = rx.await;
                })
                .await;
        });
        Ok(Server {
            addr,
            app,
            runtime: Some(rt),
            shutdown: Some(tx),
        })
    }

    /// Stops the server, the hub and the target.
    pub fn shutdown(mut self) {
        self.stop();
    }

    fn stop(&mut self) {
        if let Some(tx) = self.shutdown.take() {
            let _ = tx.send(());
        }
        if let Some(rt) = self.runtime.take() {
            rt.shutdown_timeout(Duration::from_secs(2));
        }
        self.app.hub.shutdown();
        self.app.target.shutdown();
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        self.stop();
    }
}

/// The routes.
pub fn router(app: Arc<App>) -> Router {
    Router::new()
        .route("/", get(index))
        .route("/assets/{file}", get(asset))
        .route("/favicon.ico", get(|| async { StatusCode::NO_CONTENT }))
        .route("/api/status", get(status))
        .route("/api/scenario", post(load_scenario))
        .route("/api/start", post(start))
        .route("/api/stop", post(stop))
        .route("/api/reset", post(reset))
        .route("/api/params", get(list_params).put(set_params))
        .route("/api/params/{name}", get(get_param))
        .route("/api/faults", get(list_faults).post(add_fault))
        .route("/api/faults/{id}", axum::routing::delete(delete_fault))
        .route("/api/signals", get(signals))
        .route("/api/stream", get(stream))
        .route("/api/record", get(record_info))
        .route("/api/record/start", post(record_start))
        .route("/api/record/stop", post(record_stop))
        .route("/api/record/{name}", get(record_download))
        .route("/api/openapi.yaml", get(openapi))
        .fallback(not_found)
        .layer(middleware::from_fn_with_state(Arc::clone(&app), guard))
        .layer(middleware::from_fn(json_errors))
        .layer(DefaultBodyLimit::max(BODY_LIMIT))
        .with_state(app)
}

fn err(code: StatusCode, msg: impl Into<String>) -> Response {
    (code, axum::Json(json!({"error": msg.into()}))).into_response()
}

fn ok(v: Value) -> Response {
    (StatusCode::OK, axum::Json(v)).into_response()
}

async fn not_found(req: Request) -> Response {
    err(
        StatusCode::NOT_FOUND,
        format!("no such endpoint: {} {}", req.method(), req.uri().path()),
    )
}

/// Constant-time comparison (the time depends on the lengths only).
fn eq_ct(a: &[u8], b: &[u8]) -> bool {
    a.len() == b.len() && a.iter().zip(b).fold(0u8, |acc, (x, y)| acc | (x ^ y)) == 0
}

fn query_param(q: Option<&str>, key: &str) -> Option<String> {
    q?.split('&').find_map(|kv| {
        let (k, v) = kv.split_once('=')?;
        (k == key).then(|| v.to_string())
    })
}

/// The host name of a `Host` header value (`name`, `name:port`, `[v6]:port`), lowercase.
fn host_name(host: &str) -> String {
    let h = host.trim();
    let name = if let Some(rest) = h.strip_prefix('[') {
        match rest.split_once(']') {
            Some((ip, "")) => ip,
            Some((ip, port))
                if port
                    .strip_prefix(':')
                    .is_some_and(|p| p.bytes().all(|b| b.is_ascii_digit())) =>
            {
                ip
            }
            _ => "",
        }
    } else {
        match h.rsplit_once(':') {
            Some((n, p)) if p.bytes().all(|b| b.is_ascii_digit()) => n,
            _ => h,
        }
    };
    name.trim_end_matches('.').to_ascii_lowercase()
}

/// Whether a `Host` header names this target: an IP literal (a DNS-rebinding page cannot
/// send one of ours), `localhost`, or an `--allow-host` name (`.example.org`: that domain
/// and its subdomains).
pub fn host_allowed(host: &str, allowed: &[String]) -> bool {
    let name = host_name(host);
    if name.is_empty() {
        return false;
    }
    if name.parse::<std::net::IpAddr>().is_ok() || name == "localhost" {
        return true;
    }
    allowed.iter().any(|a| {
        let a = a.trim_end_matches('.').to_ascii_lowercase();
        match a.strip_prefix('.') {
            Some(domain) => name == domain || name.ends_with(&format!(".{domain}")),
            None => name == a,
        }
    })
}

/// Whether `origin` is the dashboard's own: `http(s)://` + the request's `Host`.
fn origin_is_ours(origin: &str, host: &str) -> bool {
    let o = origin.trim().to_ascii_lowercase();
    let h = host.trim().to_ascii_lowercase();
    o.strip_prefix("http://").or_else(|| o.strip_prefix("https://")) == Some(h.as_str())
}

fn is_json_type(v: &HeaderValue) -> bool {
    v.to_str().ok().is_some_and(|t| {
        t.split(';')
            .next()
            .is_some_and(|m| m.trim().eq_ignore_ascii_case("application/json"))
    })
}

fn has_body(h: &HeaderMap) -> bool {
    h.contains_key(header::TRANSFER_ENCODING)
        || h.get(header::CONTENT_LENGTH)
            .and_then(|v| v.to_str().ok())
            .is_some_and(|l| l.trim() != "0")
}

/// Every request, in this order (docs/security.md): `Host` → 403; a foreign `Origin` → 403;
/// CORS preflight → 204 granting nothing; token → 401; a body or `Content-Type` that is
/// not `application/json` → 415.
async fn guard(State(app): S, req: Request, next: Next) -> Response {
    let h = req.headers();
    let host = h.get(header::HOST).and_then(|v| v.to_str().ok()).unwrap_or("");
    if !host_allowed(host, &app.config.allowed_hosts) {
        return err(
            StatusCode::FORBIDDEN,
            "not allowed: the Host header does not name this target (use its IP address or localhost, or start it with --allow-host NAME)",
        );
    }
    if let Some(o) = h.get(header::ORIGIN) {
        if !o.to_str().is_ok_and(|o| origin_is_ours(o, host)) {
            return err(
                StatusCode::FORBIDDEN,
                "not allowed: cross-origin request (the Origin is not this dashboard's)",
            );
        }
    }
    if req.method() == Method::OPTIONS {
        // A preflight: answered, without any Access-Control-Allow-* header.
        return (StatusCode::NO_CONTENT, [(header::ALLOW, "GET, HEAD, POST, PUT")]).into_response();
    }
    let mut set_cookie = None;
    if let Some(token) = &app.config.token {
        let bearer = h
            .get(header::AUTHORIZATION)
            .and_then(|v| v.to_str().ok())
            .and_then(|v| v.strip_prefix("Bearer "))
            .map(|t| t.trim().to_string());
        let prefix = format!("{}=", app.cookie);
        let cookie = h
            .get_all(header::COOKIE)
            .iter()
            .filter_map(|v| v.to_str().ok())
            .flat_map(|c| c.split(';'))
            .find_map(|p| p.trim().strip_prefix(&prefix).map(str::to_string));
        let query = query_param(req.uri().query(), "token");
        let good = |t: &Option<String>| t.as_ref().is_some_and(|t| eq_ct(t.as_bytes(), token.as_bytes()));
        if good(&query) {
            set_cookie = HeaderValue::from_str(&format!(
                "{}={token}; Path=/; HttpOnly; SameSite=Strict",
                app.cookie
            ))
            .ok();
        } else if !(good(&bearer) || good(&cookie)) {
            let mut r = err(
                StatusCode::UNAUTHORIZED,
                "a token is required: open the dashboard URL the target printed (/?token=…), send `Authorization: Bearer TOKEN`, or use hydrohil ctl (it reads the runtime file)",
            );
            r.headers_mut()
                .insert(header::WWW_AUTHENTICATE, HeaderValue::from_static("Bearer"));
            return r;
        }
    }
    let ct = h.get(header::CONTENT_TYPE);
    if ct.is_some_and(|v| !is_json_type(v)) || (ct.is_none() && has_body(h)) {
        return err(
            StatusCode::UNSUPPORTED_MEDIA_TYPE,
            "request bodies are JSON only: send Content-Type: application/json (endpoints without a body take none)",
        );
    }
    let mut r = next.run(req).await;
    if let Some(c) = set_cookie {
        r.headers_mut().insert(header::SET_COOKIE, c);
    }
    r
}

/// Makes every error the documented `{"error": …}`, the framework's own rejections too
/// (405 with an empty body, 413 and extractor errors as text/plain).
async fn json_errors(req: Request, next: Next) -> Response {
    let method = req.method().clone();
    let path = req.uri().path().to_string();
    let r = next.run(req).await;
    let code = r.status();
    let json = r.headers().get(header::CONTENT_TYPE).is_some_and(is_json_type);
    if !(code.is_client_error() || code.is_server_error()) || json {
        return r;
    }
    let (parts, body) = r.into_parts();
    let text = axum::body::to_bytes(body, BODY_LIMIT)
        .await
        .map(|b| String::from_utf8_lossy(&b).trim().to_string())
        .unwrap_or_default();
    let msg = match code {
        StatusCode::METHOD_NOT_ALLOWED => {
            format!("{method} is not allowed on {path} (the Allow header lists the methods)")
        }
        StatusCode::PAYLOAD_TOO_LARGE => format!("the body is larger than {BODY_LIMIT} bytes"),
        _ if text.is_empty() => code.canonical_reason().unwrap_or("error").to_string(),
        _ => text,
    };
    let mut out = err(code, msg);
    for (k, v) in &parts.headers {
        if k != header::CONTENT_TYPE && k != header::CONTENT_LENGTH {
            out.headers_mut().insert(k.clone(), v.clone());
        }
    }
    out
}

/// The API's OpenAPI document (docs/api.yaml, embedded).
pub const OPENAPI: &str = include_str!("../../../docs/api.yaml");

async fn openapi() -> Response {
    ([(header::CONTENT_TYPE, "application/yaml")], OPENAPI).into_response()
}

const INDEX: &str = include_str!("../assets/index.html");
const APP_JS: &str = include_str!("../assets/app.js");
const APP_CSS: &str = include_str!("../assets/app.css");
const UPLOT_JS: &str = include_str!("../assets/uPlot.iife.min.js");
const UPLOT_CSS: &str = include_str!("../assets/uPlot.min.css");
const UPLOT_LICENSE: &str = include_str!("../assets/uPlot.LICENSE");

async fn index() -> Response {
    ([(header::CONTENT_TYPE, "text/html; charset=utf-8")], INDEX).into_response()
}

async fn asset(Path(file): Path<String>) -> Response {
    let (ty, body) = match file.as_str() {
        "app.js" => ("text/javascript; charset=utf-8", APP_JS),
        "app.css" => ("text/css; charset=utf-8", APP_CSS),
        "uPlot.iife.min.js" => ("text/javascript; charset=utf-8", UPLOT_JS),
        "uPlot.min.css" => ("text/css; charset=utf-8", UPLOT_CSS),
        "uPlot.LICENSE" => ("text/plain; charset=utf-8", UPLOT_LICENSE),
        _ => return err(StatusCode::NOT_FOUND, format!("no such asset: {file}")),
    };
    ([(header::CONTENT_TYPE, ty)], body).into_response()
}

fn status_json(app: &App) -> Value {
    let c = app.target.control.lock().unwrap_or_else(PoisonError::into_inner);
    let st = c.session.status.snapshot();
    let state = app.target.lifecycle(&c.session.status);
    let hist_edges: Vec<u64> = hydrohil_rt::LatencyHistogram::new()
        .bins()
        .map(|(lo, _, _)| lo)
        .collect();
    json!({
        "state": state,
        "scenario": c.exp.scenario_path.display().to_string(),
        "sim_time": st.sim_time,
        "period": c.exp.scenario.solver.step,
        "periods_elapsed": st.periods_elapsed,
        "steps_done": st.steps_done,
        "periods_skipped": st.periods_skipped,
        "overruns": st.overruns,
        "tet_last_ns": st.tet_last_ns,
        "tet_mean_ns": st.tet_mean_ns,
        "tet_max_ns": st.tet_max_ns,
        "lateness_last_ns": st.lateness_last_ns,
        "lateness_max_ns": st.lateness_max_ns,
        "lateness_histogram": {"lower_edges_ns": hist_edges, "counts": c.session.status.lateness_histogram().to_vec()},
        "watchdog": {"tripped": st.watchdog_tripped, "trips": st.watchdog_trips},
        "plant_frozen": st.plant_frozen,
        "frames": {"received": st.rx_frames, "accepted": st.rx_accepted, "rejected": st.rejected.total(), "rejected_by_reason": st.rejected, "sent": st.tx_frames, "send_dropped": st.tx_dropped},
        "stream": {"rows_pushed": st.stream_pushed, "rows_dropped": st.stream_dropped, "rows_in_hub": app.hub.rows_in(), "subscribers": app.hub.subscribers()},
        "commands": {"sent": c.commands_sent, "applied": st.commands_applied, "ring_full": c.ring_full},
        "recording": record_json(app),
        "faults": c.session.faults.iter().filter(|f| f.spec.active_at(st.sim_time, c.exp.scenario.solver.step)).map(|f| fault_json(f, st.sim_time, c.exp.scenario.solver.step)).collect::<Vec<_>>(),
        "last_run_end": c.last_end,
        "dropped_samples": st.stream_dropped,
    })
}

async fn status(State(app): S) -> Response {
    ok(status_json(&app))
}

/// One fault as the API shows it (times absolute, sim time \[s\]).
fn fault_json(f: &FaultRecord, now: f64, h: f64) -> Value {
    let e = &f.entry;
    json!({
        "id": f.id,
        "type": e.kind,
        "signal": e.signal,
        "start": f.spec.start,
        "end": f.spec.end.is_finite().then_some(f.spec.end),
        "value": e.value,
        "ramp": e.ramp,
        "seed": e.seed,
        "rail": e.rail,
        "source": if f.scripted { "scenario" } else { "api" },
        "state": if f.spec.active_at(now, h) { "active" } else if now < f.spec.start { "scheduled" } else { "ended" },
    })
}

fn fault_error(e: FaultError) -> Response {
    match e {
        FaultError::Invalid(m) => err(StatusCode::BAD_REQUEST, m),
        FaultError::NotFound(id) => err(
            StatusCode::NOT_FOUND,
            format!("no fault with id {id} (GET /api/faults lists them)"),
        ),
        FaultError::Full => err(
            StatusCode::CONFLICT,
            format!(
                "the target holds {} faults already (the most a run can have); delete one first",
                hydrohil_model::fault::MAX_FAULTS
            ),
        ),
        FaultError::RingFull(m) => err(StatusCode::SERVICE_UNAVAILABLE, m),
    }
}

async fn list_faults(State(app): S) -> Response {
    let c = app.target.control.lock().unwrap_or_else(PoisonError::into_inner);
    let now = c.session.status.snapshot().sim_time;
    let h = c.exp.scenario.solver.step;
    let v: Vec<Value> = c.session.faults.iter().map(|f| fault_json(f, now, h)).collect();
    ok(json!({"sim_time": now, "faults": v}))
}

async fn add_fault(State(app): S, headers: HeaderMap, body: Bytes) -> Response {
    let mut v = match json_body(&headers, &body) {
        Ok(v) => v,
        Err(r) => return r,
    };
    // `start` defaults to 0: now
    if let Some(o) = v.as_object_mut() {
        o.entry("start").or_insert(json!(0.0));
    }
    let entry: hydrohil_config::FaultEntry = match serde_json::from_value(v) {
        Ok(e) => e,
        Err(e) => {
            return err(
                StatusCode::BAD_REQUEST,
                format!("the body is not a fault table: {e}"),
            );
        }
    };
    let mut c = app.target.control.lock().unwrap_or_else(PoisonError::into_inner);
    let now = c.session.status.snapshot().sim_time;
    let h = c.exp.scenario.solver.step;
    let duration = app.target.options.duration.unwrap_or(f64::INFINITY);
    match crate::target::add_fault(&mut c, entry, now, duration) {
        Ok(f) => (StatusCode::CREATED, axum::Json(fault_json(&f, now, h))).into_response(),
        Err(e) => fault_error(e),
    }
}

async fn delete_fault(State(app): S, Path(id): Path<String>) -> Response {
    let Ok(id) = id.parse::<u32>() else {
        return err(
            StatusCode::NOT_FOUND,
            format!("no fault with id {id} (ids are integers; GET /api/faults lists them)"),
        );
    };
    let mut c = app.target.control.lock().unwrap_or_else(PoisonError::into_inner);
    let now = c.session.status.snapshot().sim_time;
    let h = c.exp.scenario.solver.step;
    match crate::target::remove_fault(&mut c, id) {
        Ok(f) => ok(json!({"deleted": fault_json(&f, now, h)})),
        Err(e) => fault_error(e),
    }
}

/// A JSON body: `Content-Type: application/json` (else 415) and valid JSON (else 400).
fn json_body(headers: &HeaderMap, body: &Bytes) -> Result<Value, Response> {
    if !headers.get(header::CONTENT_TYPE).is_some_and(is_json_type) {
        return Err(err(
            StatusCode::UNSUPPORTED_MEDIA_TYPE,
            "this endpoint takes a JSON body: send Content-Type: application/json",
        ));
    }
    serde_json::from_slice(body).map_err(|e| {
        err(
            StatusCode::BAD_REQUEST,
            format!("the body is not valid JSON: {e}"),
        )
    })
}

async fn blocking<T: Send + 'static>(f: impl FnOnce() -> T + Send + 'static) -> T {
    tokio::task::spawn_blocking(f).await.expect("blocking task")
}

async fn load_scenario(State(app): S, headers: HeaderMap, body: Bytes) -> Response {
    let v = match json_body(&headers, &body) {
        Ok(v) => v,
        Err(r) => return r,
    };
    let Some(requested) = v.get("path").and_then(Value::as_str) else {
        return err(
            StatusCode::BAD_REQUEST,
            "give {\"path\": \"scenario.toml\"} (a file in a scenario directory of the target), optionally \"set\": [\"key=value\", …]",
        );
    };
    let path = match files::scenario_path(&app.config.scenario_dirs, requested) {
        Ok(p) => p,
        Err(e) => return err(StatusCode::BAD_REQUEST, e),
    };
    let sets: Vec<String> = match v.get("set") {
        None => Vec::new(),
        Some(Value::Array(a)) if a.iter().all(Value::is_string) => {
            a.iter().filter_map(|x| x.as_str().map(str::to_string)).collect()
        }
        Some(_) => {
            return err(
                StatusCode::BAD_REQUEST,
                "\"set\" must be an array of \"key=value\" strings",
            );
        }
    };
    blocking(move || {
        let overrides = match sets
            .iter()
            .map(|s| Override::parse(s))
            .collect::<Result<Vec<_>, _>>()
        {
            Ok(o) => o,
            Err(e) => return err(StatusCode::BAD_REQUEST, e.to_string()),
        };
        // The scenario file names its plant file; the API does not redirect it elsewhere.
        if let Some(o) = overrides
            .iter()
            .find(|o| o.target == OverrideTarget::Scenario && o.path.first().is_some_and(|k| k == "plant"))
        {
            return err(
                StatusCode::BAD_REQUEST,
                format!(
                    "{}: not allowed over the API: the scenario file names its plant file",
                    o.text
                ),
            );
        }
        let exp = match load_experiment(&path, &overrides, false) {
            Ok(e) => e,
            Err(e) => return err(StatusCode::BAD_REQUEST, e.to_string()),
        };
        match app.target.load(exp) {
            Ok(()) => ok(json!({"loaded": path.display().to_string(), "state": "idle"})),
            Err(e) if e.starts_with("stop the target") => err(StatusCode::CONFLICT, e),
            Err(e) => err(StatusCode::BAD_REQUEST, e),
        }
    })
    .await
}

async fn start(State(app): S) -> Response {
    match app.target.start_run() {
        Ok(()) => ok(json!({"state": "running"})),
        Err(e) => err(StatusCode::CONFLICT, e),
    }
}

async fn stop(State(app): S) -> Response {
    let was = app.target.stop_run();
    let t = Arc::clone(&app.target);
    blocking(move || t.wait_stopped(Duration::from_secs(5))).await;
    let c = app.target.control.lock().unwrap_or_else(PoisonError::into_inner);
    let state = app.target.lifecycle(&c.session.status);
    ok(json!({"state": state, "was_running": was}))
}

async fn reset(State(app): S) -> Response {
    let t = Arc::clone(&app.target);
    match blocking(move || t.reset()).await {
        Ok(()) => {
            let c = app.target.control.lock().unwrap_or_else(PoisonError::into_inner);
            ok(json!({"state": app.target.lifecycle(&c.session.status)}))
        }
        Err(e) => err(StatusCode::SERVICE_UNAVAILABLE, e),
    }
}

fn param_json(p: &ParamSpec, c: &Control) -> Value {
    json!({
        "name": p.name, "unit": p.unit, "min": p.min, "max": p.max.is_finite().then_some(p.max),
        "min_exclusive": p.min_exclusive, "max_exclusive": p.max_exclusive,
        "range": p.range_text(), "description": p.description, "group": p.group,
        "value": p.get(&c.tun),
    })
}

async fn list_params(State(app): S) -> Response {
    let c = app.target.control.lock().unwrap_or_else(PoisonError::into_inner);
    let v: Vec<Value> = c.table.iter().map(|p| param_json(p, &c)).collect();
    ok(json!({"params": v}))
}

async fn get_param(State(app): S, Path(name): Path<String>) -> Response {
    let c = app.target.control.lock().unwrap_or_else(PoisonError::into_inner);
    match c.table.iter().find(|p| p.name == name) {
        Some(p) => ok(param_json(p, &c)),
        None => err(
            StatusCode::NOT_FOUND,
            format!("unknown parameter \"{name}\"; GET /api/params lists them"),
        ),
    }
}

/// Validates and applies `{name: value}`: every name and value is checked first (unknown
/// name, wrong type, out of range → 400 naming it), then the new plant parameters pass
/// `PreparedParams::new` (off the real-time thread), then the commands are pushed.
pub fn apply_params(app: &App, body: &Value) -> Result<Value, (StatusCode, String)> {
    let bad = |m: String| (StatusCode::BAD_REQUEST, m);
    let Value::Object(map) = body else {
        return Err(bad("give a JSON object {\"name\": number, …}".into()));
    };
    if map.is_empty() {
        return Err(bad("no parameters given".into()));
    }
    let mut c = app.target.control.lock().unwrap_or_else(PoisonError::into_inner);
    let mut tun = c.tun.clone();
    let mut plant_changed = false;
    let mut loads_changed = false;
    let mut gains_changed = [false; 3];
    let mut targets = Vec::new();
    // Move times before targets, whatever the order in the body.
    let mut entries: Vec<(&String, &Value)> = map.iter().collect();
    entries.sort_by_key(|(k, _)| k.ends_with(".target"));
    for (name, v) in entries {
        let Some(p) = c.table.iter().find(|p| &p.name == name) else {
            return Err(bad(format!(
                "unknown parameter \"{name}\"; GET /api/params lists them"
            )));
        };
        let Some(x) = v.as_f64() else {
            return Err(bad(format!("{name}: expected a number, got {v}")));
        };
        if !p.contains(x) {
            return Err(bad(format!(
                "{name} = {x} is out of range: must be in {}",
                p.range_text()
            )));
        }
        if !p.set(&mut tun, x) {
            return Err(bad(format!(
                "{name} does not apply to this plant (e.g. the valve is given by pseudo_sections)"
            )));
        }
        match p.field {
            Field::Plant { .. } => plant_changed = true,
            Field::Load(_) => loads_changed = true,
            Field::Gain { axis, .. } => gains_changed[axis] = true,
            Field::Target(a) => targets.push(a),
            Field::MoveTime(_) => {}
        }
    }
    let external = c.session.ctl_tx.is_none();
    if external && gains_changed.iter().any(|g| *g) {
        return Err((
            StatusCode::CONFLICT,
            "PD gains belong to the in-process controller (io.backend = \"loopback\"); this target's controller is an external process".into(),
        ));
    }
    let prepared = if plant_changed {
        Some(PreparedParams::new(&tun.plant).map_err(|e| bad(e.to_string()))?)
    } else {
        None
    };
    // Enough room for every command of this change (atomic: all or nothing).
    let needed = usize::from(plant_changed) + usize::from(loads_changed) + targets.len();
    let needed_ctl =
        gains_changed.iter().filter(|g| **g).count() + usize::from(loads_changed) + targets.len();
    if c.session.plant_tx.slots() < needed
        || c.session.ctl_tx.as_ref().is_some_and(|t| t.slots() < needed_ctl)
    {
        c.ring_full += 1;
        return Err((
            StatusCode::SERVICE_UNAVAILABLE,
            "the command ring is full; try again".into(),
        ));
    }
    if let Some(p) = prepared {
        send(&mut c, true, false, HilCommand::SetParams(p))
            .map_err(|e| (StatusCode::SERVICE_UNAVAILABLE, e))?;
    }
    if loads_changed {
        send(&mut c, true, true, HilCommand::SetLoads(tun.loads))
            .map_err(|e| (StatusCode::SERVICE_UNAVAILABLE, e))?;
    }
    for (a, g) in gains_changed.iter().enumerate() {
        if *g && let Some(gains) = tun.gains[a] {
            send(&mut c, false, true, HilCommand::SetGains { axis: a as u8, gains })
                .map_err(|e| (StatusCode::SERVICE_UNAVAILABLE, e))?;
        }
    }
    for a in targets {
        let cmd = HilCommand::SetReference {
            axis: a as u8,
            target: tun.targets[a],
            duration: tun.move_time[a],
        };
        send(&mut c, true, true, cmd).map_err(|e| (StatusCode::SERVICE_UNAVAILABLE, e))?;
    }
    c.tun = tun;
    let mut out = BTreeMap::new();
    for k in map.keys() {
        if let Some(p) = c.table.iter().find(|p| &p.name == k) {
            out.insert(k.clone(), json!(p.get(&c.tun)));
        }
    }
    Ok(json!({"applied": out}))
}

async fn set_params(State(app): S, headers: HeaderMap, body: Bytes) -> Response {
    let v = match json_body(&headers, &body) {
        Ok(v) => v,
        Err(r) => return r,
    };
    match apply_params(&app, &v) {
        Ok(v) => ok(v),
        Err((code, m)) => err(code, m),
    }
}

fn signal_unit(name: &str) -> &'static str {
    match name {
        "t" => "s",
        n if n.starts_with("theta") => "rad",
        n if n.starts_with("omega") => "rad/s",
        n if n.starts_with("alpha") => "rad/s²",
        n if n.starts_with('p') && n.len() == 3 => "Pa",
        "xp" | "xp_ref" => "m",
        "vp" => "m/s",
        "ap" => "m/s²",
        n if n.starts_with('u') || n.starts_with("xs") => "",
        _ => "",
    }
}

async fn signals(State(app): S) -> Response {
    let period = app
        .target
        .control
        .lock()
        .unwrap_or_else(PoisonError::into_inner)
        .session
        .stream_period;
    let names = app.hub.names();
    let list: Vec<Value> = names
        .iter()
        .map(|n| json!({"name": n, "unit": signal_unit(n)}))
        .collect();
    ok(json!({"signals": list, "stream_rate": 1.0 / period}))
}

async fn stream(
    State(app): S,
    Query(q): Query<BTreeMap<String, String>>,
    ws: Result<WebSocketUpgrade, axum::extract::ws::rejection::WebSocketUpgradeRejection>,
) -> Response {
    let names = app.hub.names();
    let wanted = q.get("signals").map(String::as_str).unwrap_or("");
    let mut cols = Vec::new();
    for s in wanted.split(',').map(str::trim).filter(|s| !s.is_empty()) {
        match names.iter().position(|n| n == s) {
            Some(0) => {}
            Some(i) => cols.push(i),
            None => {
                return err(
                    StatusCode::BAD_REQUEST,
                    format!("unknown signal \"{s}\"; GET /api/signals lists them"),
                );
            }
        }
    }
    if cols.is_empty() {
        return err(
            StatusCode::BAD_REQUEST,
            "give ?signals=name,name (GET /api/signals lists them)",
        );
    }
    let stream_rate = 1.0
        / app
            .target
            .control
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .session
            .stream_period;
    let rate = match q.get("rate").map(|r| r.parse::<f64>()) {
        None => stream_rate,
        Some(Ok(r)) if r.is_finite() && r > 0.0 => r.min(stream_rate),
        Some(_) => {
            return err(
                StatusCode::BAD_REQUEST,
                format!("rate must be a number of samples per second in (0, {stream_rate}]"),
            );
        }
    };
    let format = match q.get("format").map(String::as_str) {
        None | Some("json") => Format::Json,
        Some("compact") => Format::Compact,
        Some(f) => {
            return err(
                StatusCode::BAD_REQUEST,
                format!("unknown format \"{f}\"; use json or compact"),
            );
        }
    };
    let ws = match ws {
        Ok(ws) => ws,
        Err(e) => {
            return err(
                StatusCode::BAD_REQUEST,
                format!("this endpoint is a WebSocket: {e}"),
            );
        }
    };
    if app.hub.subscribers().len() >= MAX_SUBSCRIBERS {
        return err(
            StatusCode::SERVICE_UNAVAILABLE,
            format!("too many subscribers (at most {MAX_SUBSCRIBERS})"),
        );
    }
    let every = (stream_rate / rate).round().max(1.0) as u32;
    let mut sig_names = vec!["t".to_string()];
    sig_names.extend(cols.iter().map(|&i| names[i].clone()));
    let (id, rx, counters) = app.hub.subscribe(cols, every, format);
    let hello = json!({"type": "hello", "id": id, "signals": sig_names, "rate": stream_rate / f64::from(every), "format": if format == Format::Json {"json"} else {"compact"}});
    ws.on_upgrade(move |socket| run_socket(socket, rx, counters, hello))
}

async fn run_socket(
    socket: WebSocket,
    mut rx: tokio::sync::mpsc::Receiver<Frame>,
    counters: Arc<crate::hub::SubCounters>,
    hello: Value,
) {
    let (mut tx, mut inbound) = socket.split();
    if tx.send(Message::Text(hello.to_string().into())).await.is_err() {
        counters.closed.store(true, std::sync::atomic::Ordering::Relaxed);
        return;
    }
    let reader = tokio::spawn(async move {
        while let Some(m) = inbound.next().await {
            match m {
                Ok(Message::Close(_)) | Err(_) => break,
                _ => {}
            }
        }
    });
    loop {
        tokio::select! {
            f = rx.recv() => {
                let Some(f) = f else { break };
                let m = match f {
                    Frame::Text(s) => Message::Text(s.into()),
                    Frame::Binary(b) => Message::Binary(b.into()),
                };
                if tx.send(m).await.is_err() {
                    break;
                }
            }
            _ = tokio::time::sleep(Duration::from_millis(250)) => {
                if reader.is_finished() {
                    break;
                }
            }
        }
    }
    counters.closed.store(true, std::sync::atomic::Ordering::Relaxed);
    reader.abort();
}

fn record_json(app: &App) -> Value {
    let mut v = serde_json::to_value(app.hub.record_info()).unwrap_or(Value::Null);
    let files: Vec<Value> = files::list_recordings(&app.config.data_dir)
        .into_iter()
        .map(|(name, bytes)| json!({"name": name, "bytes": bytes}))
        .collect();
    v["files"] = json!(files);
    v
}

async fn record_info(State(app): S) -> Response {
    ok(record_json(&app))
}

async fn record_start(State(app): S, headers: HeaderMap, body: Bytes) -> Response {
    let v = match json_body(&headers, &body) {
        Ok(v) => v,
        Err(r) => return r,
    };
    let Some(name) = v.get("name").and_then(Value::as_str) else {
        return err(
            StatusCode::BAD_REQUEST,
            "give {\"name\": \"run-1.csv\"} (a file name in the target's recordings directory)",
        );
    };
    if let Err(e) = files::recording_name(name) {
        return err(StatusCode::BAD_REQUEST, e);
    }
    if app.hub.recording() {
        return err(StatusCode::CONFLICT, "already recording; stop it first");
    }
    let file = match files::create_recording(&app.config.data_dir, name) {
        Ok(f) => f,
        Err(files::CreateError::Exists(e)) => return err(StatusCode::CONFLICT, e),
        Err(files::CreateError::Io(e)) => return err(StatusCode::INTERNAL_SERVER_ERROR, e),
    };
    match app.hub.record_start(name.to_string(), file) {
        Ok(()) => ok(json!({"recording": name})),
        Err(e) => {
            // Lost a race with another start: the empty file just made is ours to remove.
            let _ = std::fs::remove_file(app.config.data_dir.join(name));
            err(StatusCode::CONFLICT, e)
        }
    }
}

async fn record_stop(State(app): S) -> Response {
    match app.hub.record_stop() {
        Ok((name, rows)) => ok(json!({"name": name, "rows": rows})),
        Err(e) => err(StatusCode::CONFLICT, e),
    }
}

async fn record_download(State(app): S, Path(name): Path<String>) -> Response {
    let dir = app.config.data_dir.clone();
    let n = name.clone();
    let res = blocking(move || {
        let mut f = files::open_recording(&dir, &n)?;
        let mut text = Vec::new();
        std::io::Read::read_to_end(&mut f, &mut text).map_err(|e| (500, format!("{n}: {e}")))?;
        Ok::<_, (u16, String)>(text)
    })
    .await;
    match res {
        Ok(text) => (
            [
                (header::CONTENT_TYPE, "text/csv; charset=utf-8".to_string()),
                (
                    header::CONTENT_DISPOSITION,
                    format!("attachment; filename=\"{name}\""),
                ),
            ],
            text,
        )
            .into_response(),
        Err((code, e)) => err(StatusCode::from_u16(code).unwrap_or(StatusCode::BAD_REQUEST), e),
    }
}
