//! Parameter validation (`PlantParams::validate`): open bounds exclude their ends,
//! closed bounds include them, every cross condition is enforced, and each violation
//! names its key, value and allowed range in the words of docs/config.md.

use hydrohil_model::{PlantParams, PseudoSections};

/// The keys of the violations of `p` (empty when valid).
fn violations(p: &PlantParams) -> Vec<String> {
    match p.validate() {
        Ok(()) => vec![],
        Err(v) => v.into_iter().map(|v| v.to_string()).collect(),
    }
}

fn with(f: impl FnOnce(&mut PlantParams)) -> Vec<String> {
    let mut p = PlantParams::default();
    f(&mut p);
    violations(&p)
}

#[test]
fn open_bounds_exclude_their_ends_and_closed_bounds_include_them() {
    // open (0, 1e9) Pa
    // (a supply of 0 is also not above the tank: the cross condition follows)
    assert_eq!(
        with(|p| p.supply.pressure = 0.0)[0],
        "supply.pressure = 0: must be a finite number in (0, 1e9) Pa"
    );
    assert_eq!(with(|p| p.supply.pressure = 1e9).len(), 1);
    assert!(with(|p| p.supply.pressure = 1e9 * (1.0 - 1e-15)).is_empty());
    assert_eq!(with(|p| p.supply.pressure = f64::NAN).len(), 1);
    assert_eq!(with(|p| p.supply.pressure = f64::INFINITY).len(), 1);
    // closed [0, 1e6] N m s/rad: both ends allowed, beyond refused
    assert!(with(|p| p.vane1.viscous_friction = 0.0).is_empty());
    assert!(with(|p| p.vane1.viscous_friction = 1e6).is_empty());
    assert_eq!(
        with(|p| p.vane1.viscous_friction = -1e-9),
        ["vane1.viscous_friction = -0.000000001: must be a finite number in [0, 1e6] N m s/rad"]
    );
    assert_eq!(with(|p| p.vane1.viscous_friction = 1e6 * (1.0 + 1e-15)).len(), 1);
    assert_eq!(with(|p| p.vane1.viscous_friction = f64::NAN).len(), 1);
    // small and large bounds are printed in scientific notation, ordinary ones plainly
    assert!(with(|p| p.vane2.leakage = 1.0)[0].ends_with("[0, 1e-6] m³/(s Pa)"));
    assert!(with(|p| p.cylinder.gravity = 200.0)[0].ends_with("[-100, 100] m/s²"));
    assert!(with(|p| p.arm.lc1 = 11.0)[0].ends_with("[0, 10] m"));
    assert!(with(|p| p.supply.tank_pressure = -2e5)[0].ends_with("[-100000, 1e8] Pa"));
}

#[test]
fn every_parameter_is_checked_under_its_own_key() {
    // one out-of-range value per key, reported under that key
    let cases: Vec<(&str, Box<dyn Fn(&mut PlantParams)>)> = vec![
        ("supply.pressure", Box::new(|p| p.supply.pressure = 2e9)),
        (
            "supply.tank_pressure",
            Box::new(|p| p.supply.tank_pressure = -1e6),
        ),
        ("fluid.bulk_modulus", Box::new(|p| p.fluid.bulk_modulus = 1e5)),
        ("fluid.min_pressure", Box::new(|p| p.fluid.min_pressure = -2e5)),
        (
            "valve.transition_pressure",
            Box::new(|p| p.valve.transition_pressure = 0.0),
        ),
        (
            "valve.spool.natural_frequency",
            Box::new(|p| p.valve.spool.natural_frequency = 0.0),
        ),
        ("valve.spool.damping", Box::new(|p| p.valve.spool.damping = 10.0)),
        (
            "valve.spool.velocity_limit",
            Box::new(|p| p.valve.spool.velocity_limit = 0.0),
        ),
        (
            "valve.spool.acceleration_limit",
            Box::new(|p| p.valve.spool.acceleration_limit = 0.0),
        ),
        ("vane1.displacement", Box::new(|p| p.vane1.displacement = 0.0)),
        ("vane2.stroke", Box::new(|p| p.vane2.stroke = 7.0)),
        ("vane1.leakage", Box::new(|p| p.vane1.leakage = -1.0)),
        ("vane2.dead_volume_a", Box::new(|p| p.vane2.dead_volume_a = 0.0)),
        ("vane1.dead_volume_b", Box::new(|p| p.vane1.dead_volume_b = 1.0)),
        ("arm.m1", Box::new(|p| p.arm.m1 = 0.0)),
        ("arm.i1", Box::new(|p| p.arm.i1 = -1.0)),
        ("arm.lc1", Box::new(|p| p.arm.lc1 = -0.1)),
        ("arm.l1", Box::new(|p| p.arm.l1 = 0.0)),
        ("arm.m2", Box::new(|p| p.arm.m2 = 1e4)),
        ("arm.i2", Box::new(|p| p.arm.i2 = 1e5)),
        ("arm.lc2", Box::new(|p| p.arm.lc2 = 20.0)),
        ("arm.theta2_offset", Box::new(|p| p.arm.theta2_offset = 5.0)),
        ("cylinder.area_a", Box::new(|p| p.cylinder.area_a = 0.0)),
        ("cylinder.area_b", Box::new(|p| p.cylinder.area_b = 1.0)),
        ("cylinder.stroke", Box::new(|p| p.cylinder.stroke = 0.0)),
        ("cylinder.mass", Box::new(|p| p.cylinder.mass = 0.0)),
        (
            "cylinder.viscous_friction",
            Box::new(|p| p.cylinder.viscous_friction = -1.0),
        ),
        ("cylinder.leakage", Box::new(|p| p.cylinder.leakage = 1e-5)),
        (
            "cylinder.dead_volume_a",
            Box::new(|p| p.cylinder.dead_volume_a = -1.0),
        ),
        (
            "cylinder.dead_volume_b",
            Box::new(|p| p.cylinder.dead_volume_b = 0.0),
        ),
        ("cylinder.gravity", Box::new(|p| p.cylinder.gravity = -101.0)),
        ("initial.theta1", Box::new(|p| p.initial.theta1 = Some(-0.1))),
        ("initial.theta2", Box::new(|p| p.initial.theta2 = Some(4.8))),
        ("initial.xp", Box::new(|p| p.initial.xp = Some(0.21))),
        (
            "initial.pressures[3]",
            Box::new(|p| p.initial.pressures = Some([0.0, 0.0, 0.0, -2e5, 0.0, 0.0])),
        ),
    ];
    for (key, set) in cases {
        let v = with(|p| set(p));
        // (first: a value out of range may also break a cross condition, reported after)
        assert!(
            v.first().is_some_and(|f| f.starts_with(&format!("{key} = "))),
            "{key}: {v:?}"
        );
    }
    // the ends of the ranges that hold the initial state are allowed
    assert!(
        with(|p| {
            p.initial.theta1 = Some(0.0);
            p.initial.theta2 = Some(p.vane2.stroke);
            p.initial.xp = Some(p.cylinder.stroke);
            p.initial.pressures = Some([p.fluid.min_pressure; 6]);
        })
        .is_empty()
    );
}

#[test]
fn cross_conditions_are_enforced() {
    // tank below supply
    let v = with(|p| p.supply.tank_pressure = p.supply.pressure);
    assert_eq!(
        v,
        ["supply.tank_pressure = 14000000: must be below supply.pressure = 14000000"]
    );
    assert!(with(|p| p.supply.tank_pressure = 1e5).is_empty());
    // the cavitation floor not above tank
    let v = with(|p| p.fluid.min_pressure = 1.0);
    assert_eq!(v.len(), 2, "{v:?}"); // out of [−1.01325e5, 0] and above tank
    assert!(v[1].contains("must not exceed supply.tank_pressure = 0"), "{v:?}");
    let v = with(|p| {
        p.supply.tank_pressure = -5e4;
        p.fluid.min_pressure = -4e4;
    });
    assert_eq!(
        v,
        ["fluid.min_pressure = -40000: must not exceed supply.tank_pressure = -50000"]
    );
    assert!(
        with(|p| {
            p.supply.tank_pressure = -5e4;
            p.fluid.min_pressure = -5e4;
        })
        .is_empty()
    );
    // a positive definite inertia matrix: link 2 needs lc2 > 0 or i2 > 0
    let v = with(|p| {
        p.arm.lc2 = 0.0;
        p.arm.i2 = 0.0;
    });
    assert_eq!(v.len(), 1, "{v:?}");
    assert!(v[0].starts_with("arm.i2 = 0: the arm's inertia matrix must be positive definite"));
    // and link 1: lc1, i1 and i2 all 0
    let v = with(|p| {
        p.arm.lc1 = 0.0;
        p.arm.i1 = 0.0;
        p.arm.i2 = 0.0;
    });
    assert_eq!(v.len(), 1, "{v:?}");
    assert!(with(|p| p.arm.i2 = 0.0).is_empty());
    assert!(
        with(|p| {
            p.arm.lc1 = 0.0;
            p.arm.i1 = 0.0;
        })
        .is_empty()
    );
    // a valve that cannot be a valve is named under the key that gave it
    let v = with(|p| p.valve.datasheet.as_mut().unwrap().pressure_gain = -1.0);
    assert_eq!(v.len(), 1);
    assert!(
        v[0].starts_with("valve.datasheet = (the valve): pressure_gain = -1"),
        "{v:?}"
    );
    let v = with(|p| {
        p.valve.datasheet = None;
        p.valve.pseudo_sections = Some(PseudoSections {
            k1: 1e-8,
            k2: 1e-10,
            k3: -1.0,
            k4: 0.0,
            k5: 1e-19,
        });
    });
    assert_eq!(v.len(), 1);
    assert!(
        v[0].starts_with("valve.pseudo_sections = (the valve): k3 = "),
        "{v:?}"
    );
    let v = with(|p| p.valve.datasheet = None);
    assert!(
        v[0].starts_with("valve.pseudo_sections = (the valve): neither"),
        "{v:?}"
    );
}
