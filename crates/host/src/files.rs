//! Files the API may touch: recordings by name in one recordings directory, scenarios from
//! configured directories only (docs/security.md). Errors about anything outside them say
//! "not allowed" and never echo a file's contents.

use std::fs::{File, OpenOptions};
use std::io;
use std::os::unix::fs::{DirBuilderExt, OpenOptionsExt};
use std::path::{Path, PathBuf};

/// Longest recording name \[bytes\].
pub const MAX_NAME: usize = 128;

/// Checks a recording name: `[A-Za-z0-9._-]`, not starting with a dot, ending in `.csv`,
/// at most [`MAX_NAME`] bytes. No separators, no `..`, no absolute paths.
pub fn recording_name(name: &str) -> Result<(), String> {
    let what = "a recording is a file name in the recordings directory: letters, digits, '.', '_', '-', not starting with '.', ending in .csv (e.g. run-1.csv)";
    if name.contains('/') || name.contains('\\') || name.contains("..") {
        return Err(format!("not allowed: {what}; paths are not accepted"));
    }
    let ok = !name.is_empty()
        && name.len() <= MAX_NAME
        && !name.starts_with('.')
        && name.ends_with(".csv")
        && name.len() > 4
        && name
            .bytes()
            .all(|b| b.is_ascii_alphanumeric() || matches!(b, b'.' | b'_' | b'-'));
    if ok {
        Ok(())
    } else {
        Err(format!("not allowed: {what}"))
    }
}

/// Why a recording could not be created.
#[derive(Debug)]
pub enum CreateError {
    /// A file of that name exists (it is not overwritten).
    Exists(String),
    /// Anything else (disk full, permissions).
    Io(String),
}

/// Creates `dir/name` for a recording: never overwrites an existing file and never follows
/// a symbolic link (`O_CREAT | O_EXCL`), mode 0600.
pub fn create_recording(dir: &Path, name: &str) -> Result<File, CreateError> {
    OpenOptions::new()
        .write(true)
        .create_new(true)
        .mode(0o600)
        .open(dir.join(name))
        .map_err(|e| match e.kind() {
            io::ErrorKind::AlreadyExists => CreateError::Exists(format!(
                "{name} already exists in the recordings directory; recordings are not overwritten: choose another name"
            )),
            _ => CreateError::Io(format!("{name}: cannot create the file: {e}")),
        })
}

/// Opens the recording `name` of `dir` for download: a regular file, not a link.
pub fn open_recording(dir: &Path, name: &str) -> Result<File, (u16, String)> {
    recording_name(name).map_err(|e| (400, e))?;
    let p = dir.join(name);
    match std::fs::symlink_metadata(&p) {
        Ok(m) if m.file_type().is_file() => {
            File::open(&p).map_err(|e| (500, format!("{name}: cannot read the file: {e}")))
        }
        Ok(_) => Err((403, format!("not allowed: {name} is not a regular file"))),
        Err(_) => Err((404, format!("no recording named {name}"))),
    }
}

/// The recordings in `dir` (valid names of regular files), sorted, with their sizes.
pub fn list_recordings(dir: &Path) -> Vec<(String, u64)> {
    let mut v: Vec<(String, u64)> = std::fs::read_dir(dir)
        .into_iter()
        .flatten()
        .flatten()
        .filter_map(|e| {
            let name = e.file_name().into_string().ok()?;
            let m = e.metadata().ok()?;
            (recording_name(&name).is_ok() && m.file_type().is_file()).then_some((name, m.len()))
        })
        .collect();
    v.sort();
    v
}

/// Creates (0700) the recordings directory if missing and returns its canonical path.
pub fn prepare_data_dir(dir: &Path) -> io::Result<PathBuf> {
    if !dir.exists() {
        std::fs::DirBuilder::new()
            .recursive(true)
            .mode(0o700)
            .create(dir)?;
    }
    dir.canonicalize()
}

/// Resolves `requested` (relative to the server's working directory, or absolute) to a
/// scenario file inside one of `dirs` (canonical). Symbolic links are resolved first, so a
/// link out of a directory is refused. A missing file inside a directory is returned as is
/// (the loader names it); anything else outside the directories is "not allowed", without
/// saying whether it exists.
pub fn scenario_path(dirs: &[PathBuf], requested: &str) -> Result<PathBuf, String> {
    let refuse = || {
        let list: Vec<String> = dirs.iter().map(|d| d.display().to_string()).collect();
        format!(
            "not allowed: scenarios load only from the scenario directories ({}; serve --scenario-dir)",
            list.join(", ")
        )
    };
    let p = Path::new(requested);
    let name = match p.file_name() {
        Some(n) if !requested.ends_with('/') => n,
        _ => return Err(refuse()),
    };
    let parent = match p.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let Ok(parent) = parent.canonicalize() else {
        return Err(refuse());
    };
    let mut full = parent.join(name);
    let exists = full.symlink_metadata().is_ok();
    if exists {
        full = full.canonicalize().map_err(|_| refuse())?;
    }
    let inside = dirs.iter().any(|d| full.starts_with(d));
    if inside && (!exists || full.is_file()) {
        Ok(full)
    } else {
        Err(refuse())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recording_names() {
        for ok in ["run.csv", "run-1.csv", "a_b.c.csv", "X9.csv"] {
            assert!(recording_name(ok).is_ok(), "{ok}");
        }
        for bad in [
            "",
            ".csv",
            ".hidden.csv",
            "run.txt",
            "run",
            "/tmp/x.csv",
            "../x.csv",
            "../../../../tmp/x.csv",
            "a/b.csv",
            "a\\b.csv",
            "a..csv",
            "a b.csv",
            "a\0.csv",
            "é.csv",
        ] {
            let e = recording_name(bad).unwrap_err();
            assert!(e.starts_with("not allowed"), "{bad}: {e}");
        }
        assert!(recording_name(&format!("{}.csv", "a".repeat(MAX_NAME))).is_err());
    }

    #[test]
    fn scenario_paths_stay_in_their_directories() {
        let root = tempfile::tempdir().unwrap();
        let dir = root.path().join("scen");
        std::fs::create_dir(&dir).unwrap();
        std::fs::write(dir.join("a.toml"), "x").unwrap();
        std::fs::write(root.path().join("secret.toml"), "secret").unwrap();
        std::os::unix::fs::symlink(root.path().join("secret.toml"), dir.join("link.toml")).unwrap();
        let dirs = vec![dir.canonicalize().unwrap()];
        let a = dir.join("a.toml");
        assert_eq!(
            scenario_path(&dirs, a.to_str().unwrap()).unwrap(),
            a.canonicalize().unwrap()
        );
        let missing = dir.join("none.toml");
        assert!(
            scenario_path(&dirs, missing.to_str().unwrap()).is_ok(),
            "loader names it"
        );
        for bad in [
            "/etc/passwd".to_string(),
            root.path().join("secret.toml").display().to_string(),
            dir.join("../secret.toml").display().to_string(),
            dir.join("link.toml").display().to_string(),
            root.path().join("nothing.toml").display().to_string(),
            dir.display().to_string(),
            format!("{}/", dir.display()),
        ] {
            let e = scenario_path(&dirs, &bad).unwrap_err();
            assert!(e.starts_with("not allowed"), "{bad}: {e}");
            assert!(!e.contains("secret\n") && !e.contains("root:"), "{e}");
        }
    }

    #[test]
    fn recordings_are_never_overwritten() {
        let d = tempfile::tempdir().unwrap();
        create_recording(d.path(), "a.csv").unwrap();
        assert!(matches!(
            create_recording(d.path(), "a.csv"),
            Err(CreateError::Exists(_))
        ));
        std::os::unix::fs::symlink("/tmp/hydrohil-should-not-exist.csv", d.path().join("l.csv")).unwrap();
        assert!(
            create_recording(d.path(), "l.csv").is_err(),
            "a link is not followed"
        );
        assert!(!Path::new("/tmp/hydrohil-should-not-exist.csv").exists());
        let m = std::fs::metadata(d.path().join("a.csv")).unwrap();
        use std::os::unix::fs::PermissionsExt;
        assert_eq!(m.permissions().mode() & 0o777, 0o600);
        assert_eq!(open_recording(d.path(), "l.csv").unwrap_err().0, 403);
        assert_eq!(open_recording(d.path(), "b.csv").unwrap_err().0, 404);
        assert_eq!(list_recordings(d.path()), vec![("a.csv".to_string(), 0)]);
    }
}
