//! The `ctl` client library: every API call from Rust (blocking; `ureq` for HTTP,
//! `tungstenite` for the stream).

use anyhow::{Context, bail};
use serde_json::Value;

/// A client of one target.
#[derive(Debug, Clone)]
pub struct Client {
    base: String,
    token: Option<String>,
    agent: ureq::Agent,
}

/// An API error: HTTP status and the server's message.
#[derive(Debug, Clone, PartialEq)]
pub struct ApiError {
    /// HTTP status.
    pub status: u16,
    /// The `error` message.
    pub message: String,
}

impl std::fmt::Display for ApiError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "HTTP {}: {}", self.status, self.message)
    }
}

impl std::error::Error for ApiError {}

impl Client {
    /// A client of `url` (e.g. `http://127.0.0.1:8080`), with an optional token.
    pub fn new(url: &str, token: Option<String>) -> Client {
        Client {
            base: url.trim_end_matches('/').to_string(),
            token,
            agent: ureq::AgentBuilder::new()
                .timeout(std::time::Duration::from_secs(30))
                .build(),
        }
    }

    /// The base URL.
    pub fn url(&self) -> &str {
        &self.base
    }

    /// Any call: returns (status, JSON body) for every HTTP status; Err only on transport
    /// problems.
    pub fn raw(&self, method: &str, path: &str, body: Option<&Value>) -> anyhow::Result<(u16, Value)> {
        let url = format!("{}{}", self.base, path);
        let mut req = self.agent.request(method, &url);
        if let Some(t) = &self.token {
            req = req.set("Authorization", &format!("Bearer {t}"));
        }
        let res = match body {
            Some(b) => req
                .set("Content-Type", "application/json")
                .send_string(&b.to_string()),
            None => req.call(),
        };
        let resp = match res {
            Ok(r) => r,
            Err(ureq::Error::Status(_, r)) => r,
            Err(e) => return Err(e).with_context(|| format!("{method} {url}")),
        };
        let status = resp.status();
        let text = resp.into_string().context("reading the response")?;
        let v = serde_json::from_str(&text).unwrap_or(Value::String(text));
        Ok((status, v))
    }

    /// GET `path` as raw bytes (a recording); an [`ApiError`] unless 2xx.
    pub fn download(&self, path: &str) -> anyhow::Result<Vec<u8>> {
        let url = format!("{}{}", self.base, path);
        let mut req = self.agent.get(&url);
        if let Some(t) = &self.token {
            req = req.set("Authorization", &format!("Bearer {t}"));
        }
        match req.call() {
            Ok(r) => {
                let mut v = Vec::new();
                std::io::Read::read_to_end(&mut r.into_reader(), &mut v)?;
                Ok(v)
            }
            Err(ureq::Error::Status(status, r)) => {
                let text = r.into_string().unwrap_or_default();
                let message = serde_json::from_str::<Value>(&text)
                    .ok()
                    .and_then(|v| v.get("error").and_then(Value::as_str).map(str::to_string))
                    .unwrap_or(text);
                Err(ApiError { status, message }.into())
            }
            Err(e) => Err(e).with_context(|| format!("GET {url}")),
        }
    }

    /// A call that must succeed (2xx); otherwise an [`ApiError`].
    pub fn call(&self, method: &str, path: &str, body: Option<&Value>) -> anyhow::Result<Value> {
        let (status, v) = self.raw(method, path, body)?;
        if !(200..300).contains(&status) {
            let message = v
                .get("error")
                .and_then(Value::as_str)
                .map(str::to_string)
                .unwrap_or_else(|| v.to_string());
            return Err(ApiError { status, message }.into());
        }
        Ok(v)
    }

    /// GET /api/status.
    pub fn status(&self) -> anyhow::Result<Value> {
        self.call("GET", "/api/status", None)
    }

    /// POST /api/start, /api/stop or /api/reset.
    pub fn lifecycle(&self, what: &str) -> anyhow::Result<Value> {
        self.call("POST", &format!("/api/{what}"), None)
    }

    /// GET /api/params.
    pub fn params(&self) -> anyhow::Result<Value> {
        self.call("GET", "/api/params", None)
    }

    /// PUT /api/params with `{name: value}`.
    pub fn set(&self, values: &serde_json::Map<String, Value>) -> anyhow::Result<Value> {
        self.call("PUT", "/api/params", Some(&Value::Object(values.clone())))
    }

    /// GET /api/faults.
    pub fn faults(&self) -> anyhow::Result<Value> {
        self.call("GET", "/api/faults", None)
    }

    /// POST /api/faults with a `[[faults]]` table as JSON (times relative to now).
    pub fn add_fault(&self, fault: &Value) -> anyhow::Result<Value> {
        self.call("POST", "/api/faults", Some(fault))
    }

    /// DELETE /api/faults/{id}.
    pub fn clear_fault(&self, id: u32) -> anyhow::Result<Value> {
        self.call("DELETE", &format!("/api/faults/{id}"), None)
    }

    /// Subscribes to `signals` at `rate` Hz (JSON frames) and calls `f` with each frame
    /// (the hello first) until it returns false.
    pub fn watch(&self, signals: &str, rate: f64, mut f: impl FnMut(&Value) -> bool) -> anyhow::Result<()> {
        use tungstenite::client::IntoClientRequest;
        let ws_url = format!(
            "{}/api/stream?signals={signals}&rate={rate}",
            self.base.replacen("http://", "ws://", 1)
        );
        let mut req = ws_url.as_str().into_client_request()?;
        if let Some(t) = &self.token {
            req.headers_mut()
                .insert("Authorization", format!("Bearer {t}").parse()?);
        }
        let (mut ws, _) = match tungstenite::connect(req) {
            Ok(x) => x,
            Err(tungstenite::Error::Http(resp)) => {
                let body = resp
                    .body()
                    .as_ref()
                    .map(|b| String::from_utf8_lossy(b).to_string())
                    .unwrap_or_default();
                let msg = serde_json::from_str::<Value>(&body)
                    .ok()
                    .and_then(|v| v.get("error").and_then(Value::as_str).map(str::to_string))
                    .unwrap_or(body);
                return Err(ApiError {
                    status: resp.status().as_u16(),
                    message: msg,
                }
                .into());
            }
            Err(e) => return Err(e).context(ws_url),
        };
        loop {
            let m = ws.read()?;
            match m {
                tungstenite::Message::Text(t) => {
                    let v: Value = serde_json::from_str(t.as_str())?;
                    if !f(&v) {
                        let _ = ws.close(None);
                        return Ok(());
                    }
                }
                tungstenite::Message::Close(_) => bail!("the target closed the stream"),
                _ => {}
            }
        }
    }
}
