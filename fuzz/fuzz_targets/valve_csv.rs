//! The `--valve-input` CSV reader (`hydrohil_sim::ValveTable::from_csv_path`), which reads
//! a file: each input is written to one file in a private temporary folder.
//!
//! Invariants, beyond "no panic":
//! - an error names the file first;
//! - an accepted table gives finite commands at every finite time (the plant must never be
//!   driven with NaN from a table of finite numbers), and holds its end values beyond the
//!   ends.

#![no_main]

use hydrohil_sim::ValveTable;
use libfuzzer_sys::fuzz_target;
use std::path::PathBuf;
use std::sync::OnceLock;

fn file() -> &'static PathBuf {
    static F: OnceLock<PathBuf> = OnceLock::new();
    F.get_or_init(|| {
        let dir = std::env::temp_dir().join(format!("hydrohil-fuzz-valve-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        dir.join("u.csv")
    })
}

fuzz_target!(|data: &[u8]| {
    let path = file();
    std::fs::write(path, data).unwrap();
    match ValveTable::from_csv_path(path) {
        Ok(t) => {
            let far = [t.at(-1e308), t.at(1e308)];
            assert_eq!(t.at(f64::NEG_INFINITY), far[0]);
            assert_eq!(t.at(f64::INFINITY), far[1]);
            // times from the input's own numbers, and a few fixed ones
            let text = String::from_utf8_lossy(data);
            let probes = text
                .split(|c: char| c == ',' || c.is_whitespace())
                .filter_map(|s| s.parse::<f64>().ok())
                .filter(|v| v.is_finite())
                .take(64)
                .flat_map(|v| [v, v * (1.0 + 1e-9), v - 1e-9, v.next_up(), v.next_down()])
                .chain([0.0, -1.0, 0.5, 1.0, 10.0, -1e308, 1e308]);
            for x in probes {
                let u = t.at(x);
                assert!(u.iter().all(|v| v.is_finite()), "at({x:e}) = {u:?}");
            }
        }
        Err(e) => {
            let e = e.to_string();
            assert!(e.starts_with(&format!("{}: ", path.display())), "{e:?}");
        }
    }
});
