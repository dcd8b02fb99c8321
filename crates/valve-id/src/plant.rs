//! Reads the `[valve]` (and, if present, `[supply]`) table of a plant TOML file, without the
//! full plant loader: only those tables are deserialised, with the model's own serde types
//! (unknown keys are errors).

use std::path::Path;

use anyhow::{Context, bail};
use hydrohil_model::{PseudoSections, Supply, ValveParams};

/// The valve of a plant file.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlantValve {
    /// The `[valve]` table as given.
    pub params: ValveParams,
    /// Its pseudo-sections, given or fitted from the data sheet.
    pub sections: PseudoSections,
    /// The `[supply]` table, if the file has one.
    pub supply: Option<Supply>,
}

/// Parses plant TOML text; `origin` names it in errors.
pub fn parse_plant_valve(text: &str, origin: &str) -> anyhow::Result<PlantValve> {
    let mut table: toml::Table = toml::from_str(text).with_context(|| format!("{origin}: not valid TOML"))?;
    let Some(valve) = table.remove("valve") else {
        bail!("{origin}: no [valve] table");
    };
    let params: ValveParams = valve
        .try_into()
        .with_context(|| format!("{origin}: bad [valve] table"))?;
    let sections = params
        .sections()
        .map_err(|e| anyhow::anyhow!("{origin}: [valve]: {e}"))?;
    let supply = match table.remove("supply") {
        Some(s) => Some(
            s.try_into::<Supply>()
                .with_context(|| format!("{origin}: bad [supply] table"))?,
        ),
        None => None,
    };
    Ok(PlantValve {
        params,
        sections,
        supply,
    })
}

/// Reads a plant file's valve; see [`parse_plant_valve`].
pub fn load_plant_valve(path: &Path) -> anyhow::Result<PlantValve> {
    let text = std::fs::read_to_string(path).with_context(|| format!("{}: cannot read", path.display()))?;
    parse_plant_valve(&text, &path.display().to_string())
}

#[cfg(test)]
mod tests {
    use super::*;
    use hydrohil_model::ValveDataSheet;

    const SPOOL: &str = "[valve.spool]\nenabled = true\nnatural_frequency = 80.0\ndamping = 0.7\n\
                         velocity_limit = 200.0\nacceleration_limit = 1e5\n";

    #[test]
    fn reads_both_forms_and_rejects_unknown_keys() {
        let ds = format!(
            "[supply]\npressure = 140e5\ntank_pressure = 0.0\n[valve]\ntransition_pressure = 1e4\n{}{SPOOL}",
            crate::datasheet::datasheet_toml(&ValveDataSheet::default())
        );
        let v = parse_plant_valve(&ds, "plant.toml").unwrap();
        assert_eq!(v.sections, ValveDataSheet::default().fit().unwrap());
        assert_eq!(v.supply.unwrap().pressure, 140e5);
        let ps = format!(
            "[valve]\ntransition_pressure = 1e4\n{}{SPOOL}",
            crate::datasheet::pseudo_sections_toml(&v.sections)
        );
        let w = parse_plant_valve(&ps, "plant.toml").unwrap();
        assert_eq!(w.sections, v.sections);
        assert!(w.supply.is_none());
        let bad = ps.replace("damping", "dampening");
        let e = format!("{:#}", parse_plant_valve(&bad, "plant.toml").unwrap_err());
        assert!(e.contains("plant.toml") && e.contains("dampening"), "{e}");
        let e = format!(
            "{:#}",
            parse_plant_valve("[arm]\nm1 = 1.0\n", "p.toml").unwrap_err()
        );
        assert!(e.contains("no [valve] table"), "{e}");
    }
}
