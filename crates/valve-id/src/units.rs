//! Unit-aware quantities for the command line and the points file: `4L/min@35bar`,
//! `0.1 l/min @ 100 bar`, `140bar`, `100`.
//!
//! Every parser takes the name of the argument (or CSV column) it reads, so its errors say
//! which argument, which text, and which forms are accepted. Units are case-sensitive
//! (`MPa` is not `mPa`), except that the litre may be written `L` or `l`.

/// Flow units and their factor to m³/s.
pub const FLOW_UNITS: &[(&str, f64)] = &[
    ("L/min", 1e-3 / 60.0),
    ("l/min", 1e-3 / 60.0),
    ("m3/s", 1.0),
    ("m³/s", 1.0),
    ("cm3/s", 1e-6),
    ("cm³/s", 1e-6),
    // US gallon = 231 in³ = 3.785411784 L
    ("gpm", 3.785411784e-3 / 60.0),
];

/// Pressure units and their factor to Pa.
pub const PRESSURE_UNITS: &[(&str, f64)] = &[
    ("bar", 1e5),
    ("Pa", 1.0),
    ("kPa", 1e3),
    ("MPa", 1e6),
    // lbf/in² = 4.4482216152605 N / (0.0254 m)²
    ("psi", 6894.757293168361),
];

/// A quantity that could not be read.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{arg}: cannot read {text:?}: {reason}; accepted forms: {accepted}")]
pub struct QuantityError {
    /// The argument or column being read, e.g. `--nominal-flow`.
    pub arg: String,
    /// The offending text.
    pub text: String,
    /// What is wrong with it.
    pub reason: String,
    /// The forms that would have been accepted, with examples.
    pub accepted: String,
}

fn unit_list(units: &[(&str, f64)]) -> String {
    units.iter().map(|u| u.0).collect::<Vec<_>>().join(", ")
}

/// The accepted forms of a flow, for error messages and help texts.
pub fn flow_forms() -> String {
    format!(
        "a number with a flow unit ({}), e.g. 4L/min",
        unit_list(FLOW_UNITS)
    )
}

/// The accepted forms of a pressure, for error messages and help texts.
pub fn pressure_forms() -> String {
    format!(
        "a number with a pressure unit ({}), e.g. 35bar",
        unit_list(PRESSURE_UNITS)
    )
}

/// The accepted forms of a flow at a pressure, for error messages and help texts.
pub fn flow_at_forms() -> String {
    format!(
        "FLOW@PRESSURE, e.g. 4L/min@35bar, with flow units {} and pressure units {}",
        unit_list(FLOW_UNITS),
        unit_list(PRESSURE_UNITS)
    )
}

fn error(arg: &str, text: &str, reason: impl Into<String>, accepted: String) -> QuantityError {
    QuantityError {
        arg: arg.to_string(),
        text: text.to_string(),
        reason: reason.into(),
        accepted,
    }
}

/// Splits `text` into a finite number and the (trimmed) unit after it.
fn split_number(text: &str) -> Result<(f64, &str), String> {
    let t = text.trim();
    let end = t
        .char_indices()
        .find(|(_, c)| !(c.is_ascii_digit() || matches!(c, '.' | '+' | '-' | 'e' | 'E')))
        .map(|(i, _)| i)
        .unwrap_or(t.len());
    let (num, unit) = t.split_at(end);
    if num.is_empty() {
        return Err("it does not start with a number".to_string());
    }
    let v: f64 = num.parse().map_err(|_| format!("{num:?} is not a number"))?;
    if !v.is_finite() {
        return Err(format!("{num:?} is not a finite number"));
    }
    Ok((v, unit.trim()))
}

fn parse_with(
    arg: &str,
    text: &str,
    units: &[(&str, f64)],
    what: &str,
    forms: String,
) -> Result<f64, QuantityError> {
    let (v, unit) = split_number(text).map_err(|r| error(arg, text, r, forms.clone()))?;
    if unit.is_empty() {
        return Err(error(arg, text, format!("a {what} needs a unit"), forms));
    }
    match units.iter().find(|u| u.0 == unit) {
        Some((_, factor)) => Ok(v * factor),
        None => Err(error(arg, text, format!("unknown {what} unit {unit:?}"), forms)),
    }
}

/// Reads a flow, e.g. `4L/min`, and returns it in m³/s.
pub fn parse_flow(arg: &str, text: &str) -> Result<f64, QuantityError> {
    parse_with(arg, text, FLOW_UNITS, "flow", flow_forms())
}

/// Reads a pressure, e.g. `35bar`, and returns it in Pa.
pub fn parse_pressure(arg: &str, text: &str) -> Result<f64, QuantityError> {
    parse_with(arg, text, PRESSURE_UNITS, "pressure", pressure_forms())
}

/// Reads a flow at a pressure (drop), e.g. `4L/min@35bar`, and returns (m³/s, Pa).
pub fn parse_flow_at(arg: &str, text: &str) -> Result<(f64, f64), QuantityError> {
    let Some((q, p)) = text.split_once('@') else {
        return Err(error(
            arg,
            text,
            "the pressure is missing (no '@')",
            flow_at_forms(),
        ));
    };
    let q = parse_with(arg, q, FLOW_UNITS, "flow", flow_at_forms()).map_err(|mut e| {
        e.text = text.to_string();
        e
    })?;
    let p = parse_with(arg, p, PRESSURE_UNITS, "pressure", flow_at_forms()).map_err(|mut e| {
        e.text = text.to_string();
        e
    })?;
    Ok((q, p))
}

/// Reads a dimensionless number, e.g. `100` or `0.1`.
pub fn parse_number(arg: &str, text: &str) -> Result<f64, QuantityError> {
    let forms = "a plain number without unit, e.g. 100 or 0.1".to_string();
    let (v, unit) = split_number(text).map_err(|r| error(arg, text, r, forms.clone()))?;
    if !unit.is_empty() {
        return Err(error(
            arg,
            text,
            format!("this quantity is dimensionless, but has the unit {unit:?}"),
            forms,
        ));
    }
    Ok(v)
}

/// Reads a number in SI units, or a flow or pressure with any accepted unit (converted to SI).
/// Used by the points file, whose columns hold m³/s or Pa.
pub fn parse_si_or_unit(arg: &str, text: &str) -> Result<f64, QuantityError> {
    let forms = format!(
        "a plain number in SI units (m³/s or Pa), or {} or {}",
        flow_forms(),
        pressure_forms()
    );
    let (v, unit) = split_number(text).map_err(|r| error(arg, text, r, forms.clone()))?;
    if unit.is_empty() {
        return Ok(v);
    }
    match FLOW_UNITS.iter().chain(PRESSURE_UNITS).find(|u| u.0 == unit) {
        Some((_, factor)) => Ok(v * factor),
        None => Err(error(arg, text, format!("unknown unit {unit:?}"), forms)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() <= 1e-12 * b.abs()
    }

    #[test]
    fn flows_and_pressures_in_every_unit() {
        let (q, p) = parse_flow_at("--nominal-flow", "4L/min@35bar").unwrap();
        assert!(close(q, 4e-3 / 60.0) && close(p, 35e5));
        let (q, p) = parse_flow_at("--leakage", " 0.1 l/min @ 100 bar ").unwrap();
        assert!(close(q, 1e-4 / 60.0) && close(p, 1e7));
        assert!(close(parse_flow("q", "1e-4m3/s").unwrap(), 1e-4));
        assert!(close(parse_flow("q", "2m³/s").unwrap(), 2.0));
        assert!(close(parse_flow("q", "50cm3/s").unwrap(), 50e-6));
        assert!(close(parse_flow("q", "50 cm³/s").unwrap(), 50e-6));
        assert!(close(parse_flow("q", "1gpm").unwrap(), 6.30901964e-5));
        assert!(close(parse_pressure("p", "140bar").unwrap(), 140e5));
        assert!(close(parse_pressure("p", "1e4Pa").unwrap(), 1e4));
        assert!(close(parse_pressure("p", "350kPa").unwrap(), 350e3));
        assert!(close(parse_pressure("p", "21MPa").unwrap(), 21e6));
        assert!(close(parse_pressure("p", "1000psi").unwrap(), 6894757.293168361));
        assert_eq!(parse_number("--pressure-gain", "100").unwrap(), 100.0);
        assert_eq!(parse_number("--closed-ratio", "-0.5").unwrap(), -0.5);
        assert!(close(parse_si_or_unit("value", "3bar").unwrap(), 3e5));
        assert_eq!(parse_si_or_unit("value", "6.5e-5").unwrap(), 6.5e-5);
    }

    #[test]
    fn bad_unit_strings_name_the_argument_the_text_and_the_forms() {
        let e = parse_flow_at("--nominal-flow", "4L/mn@35bar").unwrap_err();
        let m = e.to_string();
        assert!(m.starts_with("--nominal-flow"), "{m}");
        assert!(m.contains("\"4L/mn@35bar\"") && m.contains("\"L/mn\""), "{m}");
        assert!(
            m.contains("4L/min@35bar") && m.contains("gpm") && m.contains("psi"),
            "{m}"
        );
        let m = parse_flow_at("--leakage", "0.1L/min").unwrap_err().to_string();
        assert!(m.contains("'@'"), "{m}");
        let m = parse_pressure("--supply", "140").unwrap_err().to_string();
        assert!(
            m.contains("--supply") && m.contains("needs a unit") && m.contains("bar"),
            "{m}"
        );
        let m = parse_pressure("--supply", "140 mbar").unwrap_err().to_string();
        assert!(m.contains("unknown pressure unit \"mbar\""), "{m}");
        let m = parse_number("--pressure-gain", "100bar").unwrap_err().to_string();
        assert!(m.contains("dimensionless"), "{m}");
        let m = parse_number("--pressure-gain", "abc").unwrap_err().to_string();
        assert!(m.contains("does not start with a number"), "{m}");
        let m = parse_flow("q", "1..2L/min").unwrap_err().to_string();
        assert!(m.contains("is not a number"), "{m}");
    }
}
