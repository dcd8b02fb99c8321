//! `hydrohil check`: validate and print the stability estimate.

use crate::ScenarioArgs;

pub fn run(a: ScenarioArgs) -> anyhow::Result<()> {
    let exp = a.load()?;
    println!(
        "{}: ok (plant {})",
        exp.scenario_path.display(),
        exp.plant_path.display()
    );
    println!("solver.step = {} s; {}", exp.scenario.solver.step, exp.stability);
    Ok(())
}
