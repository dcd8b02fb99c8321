//! The runtime file of a running target: its URL and token, readable only by the user who
//! started it (mode 0600 in a 0700 directory), so that `hydrohil ctl` and other clients of
//! the same user find the token without being told (as Jupyter's runtime files).
//!
//! Where: `$HYDROHIL_RUNTIME_DIR`, else `$XDG_RUNTIME_DIR/hydrohil`, else
//! `~/.local/share/hydrohil/runtime`; one file per port, `target-PORT.json`:
//! `{"url": "http://127.0.0.1:8080", "port": 8080, "pid": 1234, "token": "…" | null,
//! "scenario": "…"}`. Written at start (atomically), removed at a clean shutdown.

use std::io::Write;
use std::os::unix::fs::{DirBuilderExt, OpenOptionsExt, PermissionsExt};
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

/// The contents of a runtime file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RuntimeInfo {
    /// The API's base URL.
    pub url: String,
    /// The port (the file's key).
    pub port: u16,
    /// The target's process id.
    pub pid: u32,
    /// The token (null: started with `--no-token`).
    pub token: Option<String>,
    /// The scenario it serves.
    pub scenario: String,
}

/// The runtime directory (see the module's documentation).
pub fn runtime_dir() -> PathBuf {
    let env = |k: &str| std::env::var_os(k).filter(|v| !v.is_empty()).map(PathBuf::from);
    if let Some(d) = env("HYDROHIL_RUNTIME_DIR") {
        return d;
    }
    if let Some(d) = env("XDG_RUNTIME_DIR") {
        return d.join("hydrohil");
    }
    match env("HOME") {
        Some(h) => h.join(".local/share/hydrohil/runtime"),
        None => std::env::temp_dir().join(format!("hydrohil-runtime-{}", current_uid())),
    }
}

fn current_uid() -> u32 {
    // The owner of /proc/self: this process's user, without libc.
    use std::os::unix::fs::MetadataExt;
    std::fs::metadata("/proc/self").map_or(0, |m| m.uid())
}

/// The runtime file of the target on `port`.
pub fn runtime_file(port: u16) -> PathBuf {
    runtime_dir().join(format!("target-{port}.json"))
}

/// Writes the runtime file of `info.port`: the directory is created with mode 0700 (and
/// set to it), the file is written with mode 0600 under a temporary name and renamed.
pub fn write(info: &RuntimeInfo) -> std::io::Result<PathBuf> {
    let dir = runtime_dir();
    std::fs::DirBuilder::new()
        .recursive(true)
        .mode(0o700)
        .create(&dir)?;
    std::fs::set_permissions(&dir, std::fs::Permissions::from_mode(0o700))?;
    let path = runtime_file(info.port);
    let tmp = dir.join(format!(".target-{}.{}.tmp", info.port, std::process::id()));
    let _ = std::fs::remove_file(&tmp);
    let mut f = std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .mode(0o600)
        .open(&tmp)?;
    f.write_all(serde_json::to_string_pretty(info)?.as_bytes())?;
    f.sync_all()?;
    std::fs::rename(&tmp, &path)?;
    Ok(path)
}

/// Reads the runtime file of `port`, if there is one (and it parses).
pub fn read(port: u16) -> Option<RuntimeInfo> {
    read_file(&runtime_file(port))
}

/// Reads a runtime file.
pub fn read_file(p: &Path) -> Option<RuntimeInfo> {
    serde_json::from_str(&std::fs::read_to_string(p).ok()?).ok()
}

/// Removes the runtime file of `port` if it is still this process's.
pub fn remove(port: u16) {
    let p = runtime_file(port);
    if read_file(&p).is_some_and(|i| i.pid == std::process::id()) {
        let _ = std::fs::remove_file(p);
    }
}

/// The port of an `http://host:port/…` URL (80 / 443 by default).
pub fn url_port(url: &str) -> Option<u16> {
    let (scheme, rest) = url.split_once("://")?;
    let authority = rest.split('/').next()?;
    let authority = authority.rsplit_once('@').map_or(authority, |(_, a)| a);
    let port = match authority.rsplit_once(':') {
        Some((h, p)) if !h.is_empty() && !p.contains(']') => Some(p.parse().ok()?),
        _ => None,
    };
    Some(port.unwrap_or(if scheme.eq_ignore_ascii_case("https") {
        443
    } else {
        80
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ports_of_urls() {
        assert_eq!(url_port("http://127.0.0.1:8080"), Some(8080));
        assert_eq!(url_port("http://localhost:9/api"), Some(9));
        assert_eq!(url_port("http://[::1]:8081/"), Some(8081));
        assert_eq!(url_port("http://[::1]/"), Some(80));
        assert_eq!(url_port("https://lab.example"), Some(443));
        assert_eq!(url_port("http://h:x"), None);
        assert_eq!(url_port("nourl"), None);
    }
}
