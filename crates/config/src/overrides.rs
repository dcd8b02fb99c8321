//! `--set dotted.key=value` overrides, applied to the parsed TOML before validation.

use crate::error::ConfigError;

/// Which file an override applies to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Target {
    /// The scenario file.
    Scenario,
    /// The plant file.
    Plant,
}

/// One `--set key=value`.
#[derive(Debug, Clone, PartialEq)]
pub struct Override {
    /// The argument as given.
    pub text: String,
    /// Target file.
    pub target: Target,
    /// Key path within the target file.
    pub path: Vec<String>,
    /// The value (a TOML value; bare words are strings).
    pub value: toml::Value,
}

/// Top-level keys of the scenario file; every other key goes to the plant file.
pub(crate) const SCENARIO_KEYS: &[&str] = &[
    "description",
    "duration",
    "plant",
    "solver",
    "output",
    "loads",
    "axis",
    "faults",
    "io",
    "rt",
];

impl Override {
    /// Parses `key=value`. Keys whose first part is a scenario key (`solver.step`) go to
    /// the scenario; `plant.`-prefixed keys and all others (`valve.spool.enabled`) to the
    /// plant. The value is read as TOML (`1e-4`, `false`, `[1, 2]`, `"text"`); a bare word
    /// that is not TOML is taken as a string.
    pub fn parse(text: &str) -> Result<Override, ConfigError> {
        let bad = |message: &str| ConfigError::Override {
            text: text.to_string(),
            message: message.to_string(),
        };
        let (key, raw) = text
            .split_once('=')
            .ok_or_else(|| bad("no '=' between key and value"))?;
        let key = key.trim();
        let raw = raw.trim();
        if key.is_empty() {
            return Err(bad("empty key"));
        }
        let mut path: Vec<String> = key.split('.').map(|s| s.trim().to_string()).collect();
        if path.iter().any(|p| p.is_empty()) {
            return Err(bad("empty part in the dotted key"));
        }
        let target = if path[0] == "plant" && path.len() > 1 {
            path.remove(0);
            Target::Plant
        } else if SCENARIO_KEYS.contains(&path[0].as_str()) {
            Target::Scenario
        } else {
            Target::Plant
        };
        if raw.is_empty() {
            return Err(bad("empty value"));
        }
        let value = match toml::from_str::<toml::Table>(&format!("v = {raw}")) {
            Ok(mut t) => t.remove("v").expect("parsed"),
            Err(_) => toml::Value::String(raw.to_string()),
        };
        Ok(Override {
            text: text.to_string(),
            target,
            path,
            value,
        })
    }

    /// Writes the value into `table`, creating intermediate tables.
    pub(crate) fn apply(&self, table: &mut toml::Table) -> Result<(), ConfigError> {
        let mut t = table;
        for (i, part) in self.path.iter().enumerate() {
            if i + 1 == self.path.len() {
                t.insert(part.clone(), self.value.clone());
                return Ok(());
            }
            let entry = t
                .entry(part.clone())
                .or_insert_with(|| toml::Value::Table(toml::Table::new()));
            t = match entry {
                toml::Value::Table(sub) => sub,
                _ => {
                    return Err(ConfigError::Override {
                        text: self.text.clone(),
                        message: format!("`{}` is a value, not a table", self.path[..=i].join(".")),
                    });
                }
            };
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn routes_keys_to_their_file() {
        let o = Override::parse("solver.step=1e-4").unwrap();
        assert_eq!(
            (o.target, o.path.join(".")),
            (Target::Scenario, "solver.step".into())
        );
        assert_eq!(o.value, toml::Value::Float(1e-4));
        let o = Override::parse("valve.spool.enabled=false").unwrap();
        assert_eq!((o.target, o.value), (Target::Plant, toml::Value::Boolean(false)));
        let o = Override::parse("plant.arm.m2 = 40").unwrap();
        assert_eq!((o.target, o.path.join(".")), (Target::Plant, "arm.m2".into()));
        let o = Override::parse("description=hello world").unwrap();
        assert_eq!(o.value, toml::Value::String("hello world".into()));
    }

    #[test]
    fn malformed_overrides_are_errors() {
        for bad in ["noequals", "=3", "a..b=1", "a="] {
            let e = Override::parse(bad).unwrap_err().to_string();
            assert!(e.starts_with(&format!("--set {bad}:")), "{e}");
        }
    }
}
