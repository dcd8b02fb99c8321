//! The hydraulic SCARA manipulator as a Functional Mock-up Unit: FMI 2.0 and FMI 3.0
//! co-simulation, Linux x86-64 (see `docs/fmu.md`).
//!
//! One shared library serves both FMI versions: it exports the FMI 2 (`fmi2…`) and the
//! FMI 3 (`fmi3…`) C API side by side (the names do not collide), all hand-written in
//! [`fmi2`] and [`fmi3`] on top of one version-independent instance (`instance.rs`).
//!
//! As a Rust library this crate is the exporter used by `hydrohil fmu`:
//! [`write_fmu`] writes the zip with `modelDescription.xml`, the library (built by
//! `build.rs` and embedded in this crate, see [`library_bytes`]) and
//! `resources/start-values.txt` (the plant file's values, which the library reads at
//! instantiation).

pub mod fmi2;
pub mod fmi3;
mod instance;
pub mod vars;
pub mod xml;
mod zip;

pub use vars::{DEFAULT_STEP, FmuConfig};
pub use xml::{FmiVersion, MODEL_IDENTIFIER, model_description};

use instance::Status;
use std::ffi::{c_int, c_void};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::Path;

/// The FMU's shared library (`libhydrohil_fmu.so`, release build), embedded at compile time.
/// Empty inside the library itself and on targets other than x86_64 Linux.
pub fn library_bytes() -> &'static [u8] {
    include_bytes!(concat!(env!("OUT_DIR"), "/hydrohil_fmu.so"))
}

/// Where the library goes inside the FMU.
pub fn library_path_in_fmu(version: FmiVersion) -> String {
    match version {
        FmiVersion::Fmi2 => format!("binaries/linux64/{MODEL_IDENTIFIER}.so"),
        FmiVersion::Fmi3 => format!("binaries/x86_64-linux/{MODEL_IDENTIFIER}.so"),
    }
}

/// A token identifying this configuration (FMI 2 `guid`, FMI 3 `instantiationToken`):
/// a hash of the FMI version and the start values, in GUID form.
pub fn token(version: FmiVersion, cfg: &FmuConfig) -> String {
    // FNV-1a, 128 bits as two independent 64-bit lanes.
    let text = vars::start_values_text(cfg, "");
    let mut h = [0xcbf29ce484222325u64, 0x84222325cbf29ce4u64];
    let tag: &[u8] = match version {
        FmiVersion::Fmi2 => b"fmi2",
        FmiVersion::Fmi3 => b"fmi3",
    };
    for (lane, hv) in h.iter_mut().enumerate() {
        for &b in tag.iter().chain(text.as_bytes()).chain(&[lane as u8]) {
            *hv ^= b as u64;
            *hv = hv.wrapping_mul(0x100000001b3);
        }
    }
    let x = ((h[0] as u128) << 64) | h[1] as u128;
    let s = format!("{x:032x}");
    format!(
        "{{{}-{}-{}-{}-{}}}",
        &s[0..8],
        &s[8..12],
        &s[12..16],
        &s[16..20],
        &s[20..32]
    )
}

/// Why an FMU could not be written.
#[derive(Debug)]
pub enum ExportError {
    /// The plant parameters are not valid.
    Params(String),
    /// This build has no FMU library embedded (not x86_64 Linux).
    NoLibrary,
    /// Writing failed.
    Io(std::io::Error),
}

impl std::fmt::Display for ExportError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ExportError::Params(m) => write!(f, "{m}"),
            ExportError::NoLibrary => write!(
                f,
                "this hydrohil was built without the FMU library (FMUs are built for x86_64 Linux only)"
            ),
            ExportError::Io(e) => write!(f, "{e}"),
        }
    }
}

impl std::error::Error for ExportError {}

/// The FMU as zip bytes: the model description with `cfg` as start values, the embedded
/// library, and `resources/start-values.txt`.
pub fn fmu_bytes(version: FmiVersion, cfg: &FmuConfig) -> Result<Vec<u8>, ExportError> {
    FmuConfig::from_params(&cfg.plant_params(), cfg.step).map_err(ExportError::Params)?;
    let lib = library_bytes();
    if lib.is_empty() {
        return Err(ExportError::NoLibrary);
    }
    let tok = token(version, cfg);
    let md = model_description(version, cfg, &tok, &now_utc());
    let mut z = zip::ZipWriter::default();
    let io = ExportError::Io;
    z.add("modelDescription.xml", md.as_bytes()).map_err(io)?;
    z.add(&library_path_in_fmu(version), lib).map_err(io)?;
    z.add(
        &format!("resources/{}", vars::START_VALUES_FILE),
        vars::start_values_text(cfg, &tok).as_bytes(),
    )
    .map_err(io)?;
    z.finish().map_err(io)
}

/// Writes the FMU to `out`.
pub fn write_fmu(version: FmiVersion, cfg: &FmuConfig, out: &Path) -> Result<(), ExportError> {
    let bytes = fmu_bytes(version, cfg)?;
    std::fs::write(out, bytes).map_err(ExportError::Io)
}

/// Current time as `xs:dateTime` (UTC).
fn now_utc() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs() as i64)
        .unwrap_or(0);
    let (days, rem) = (secs.div_euclid(86400), secs.rem_euclid(86400));
    // civil-from-days (Howard Hinnant)
    let z = days + 719468;
    let era = z.div_euclid(146097);
    let doe = z - era * 146097;
    let yoe = (doe - doe / 1460 + doe / 36524 - doe / 146096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!(
        "{y:04}-{m:02}-{d:02}T{:02}:{:02}:{:02}Z",
        rem / 3600,
        rem % 3600 / 60,
        rem % 60
    )
}

// ---- helpers shared by the two C APIs ----

/// A C array as a slice (`None` if null with `n > 0`).
///
/// # Safety
/// `p` must point to `n` valid elements when `n > 0`.
unsafe fn slice<'a, T>(p: *const T, n: usize) -> Option<&'a [T]> {
    if n == 0 {
        Some(&[])
    } else if p.is_null() {
        None
    } else {
        // SAFETY: by the caller's contract.
        Some(unsafe { std::slice::from_raw_parts(p, n) })
    }
}

/// A mutable C array as a slice.
///
/// # Safety
/// `p` must point to `n` valid, writable elements when `n > 0`.
unsafe fn slice_mut<'a, T>(p: *mut T, n: usize) -> Option<&'a mut [T]> {
    if n == 0 {
        Some(&mut [])
    } else if p.is_null() {
        None
    } else {
        // SAFETY: by the caller's contract.
        Some(unsafe { std::slice::from_raw_parts_mut(p, n) })
    }
}

fn panic_text(p: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = p.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = p.downcast_ref::<String>() {
        s.clone()
    } else {
        "panic".to_string()
    }
}

/// Runs `f` on the instance behind `ptr`, catching panics (logged; the instance is then
/// refused further steps). A null instance gives an error status.
fn with_instance(ptr: *mut c_void, func: &str, f: impl FnOnce(&mut instance::Instance) -> Status) -> c_int {
    let inst = ptr as *mut instance::Instance;
    if inst.is_null() {
        return Status::Error as c_int;
    }
    let r = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: a non-null instance pointer is one we returned from instantiate and the
        // importer has not freed it (the standard's contract).
        let i = unsafe { &mut *inst };
        i.trace(func);
        f(i)
    }));
    match r {
        Ok(s) => s as c_int,
        Err(p) => {
            let what = panic_text(&*p);
            let _ = catch_unwind(AssertUnwindSafe(|| {
                // SAFETY: as above; the panicking borrow has ended.
                unsafe { (*inst).poison(func, &what) }
            }));
            Status::Error as c_int
        }
    }
}

/// Reads and checks the start values in the FMU's resources folder.
fn load_start(resources: &Path, token: &str) -> Result<FmuConfig, String> {
    let path = resources.join(vars::START_VALUES_FILE);
    let text = std::fs::read_to_string(&path).map_err(|e| {
        format!(
            "cannot read the start values {}: {e} (is the FMU unpacked completely?)",
            path.display()
        )
    })?;
    let (tok, cfg) = vars::parse_start_values(&text).map_err(|e| format!("{}: {e}", path.display()))?;
    if tok != token {
        return Err(format!(
            "instantiation token/GUID {token} does not match this FMU's {tok} (modelDescription.xml and resources/ come from different exports)"
        ));
    }
    Ok(cfg)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn token_depends_on_version_and_values() {
        let cfg = FmuConfig::from_params(&Default::default(), DEFAULT_STEP).unwrap();
        let mut other = cfg;
        other.plant.arm.m2 = 30.0;
        let t = token(FmiVersion::Fmi2, &cfg);
        assert_eq!(t.len(), 38);
        assert_ne!(t, token(FmiVersion::Fmi3, &cfg));
        assert_ne!(t, token(FmiVersion::Fmi2, &other));
        assert_eq!(t, token(FmiVersion::Fmi2, &cfg));
    }

    #[test]
    fn date_is_xs_datetime() {
        let d = now_utc();
        assert_eq!(d.len(), 20, "{d}");
        assert!(d.starts_with("20") && d.ends_with('Z'));
    }
}
