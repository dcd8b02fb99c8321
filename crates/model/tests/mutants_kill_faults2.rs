//! More of the fault set's contracts, written against mutants of `fault.rs` after
//! `FaultTarget::resolve` (docs/mutants.md): how faults of one kind combine (docs/config.md:
//! factors multiply, loads and leak flows add; frame losses are independent, link delays
//! add), the supply pressure's ramp and a second supply fault ramping from the first, the
//! set's capacity and duplicate ids, the labels of the active faults, and `reset` of the
//! set and of the command link. Values are binary-exact where the arithmetic allows.

use hydrohil_model::fault::{CommandLink, FaultEvent, MAX_FAULTS, PreparedFault};
use hydrohil_model::{FaultKind, FaultSet, FaultSpec, FaultTarget, Plant, PlantFaults, PlantParams};

const H: f64 = 1.0 / 1024.0;

fn spec(kind: FaultKind, signal: Option<&str>, start: f64, value: Option<f64>) -> FaultSpec {
    FaultSpec::new(kind, FaultTarget::resolve(kind, signal).unwrap(), start, value)
}

fn plant() -> Plant {
    Plant::new(&PlantParams::default(), H).unwrap()
}

#[test]
fn two_faults_of_a_kind_combine_factors_multiply_loads_and_leaks_add() {
    use FaultKind::*;
    let faults = [
        spec(BulkModulus, None, 0.0, Some(0.5)),
        spec(BulkModulus, None, 0.0, Some(0.25)),
        spec(InternalLeak, Some("theta2"), 0.0, Some(4.0)),
        spec(InternalLeak, Some("theta2"), 0.0, Some(0.5)),
        spec(ValveLeak, Some("valve3"), 0.0, Some(3.0)),
        spec(ValveLeak, Some("valve3"), 0.0, Some(0.5)),
        spec(ExternalLeak, Some("p2b"), 0.0, Some(1e-5)),
        spec(ExternalLeak, Some("p2b"), 0.0, Some(2e-5)),
        spec(LoadStep, Some("xp"), 0.0, Some(-6.0)),
        spec(LoadStep, Some("xp"), 0.0, Some(2.5)),
        spec(FrameLoss, None, 0.0, Some(0.5)),
        spec(FrameLoss, None, 0.0, Some(0.5)),
        spec(LinkDelay, None, 0.0, Some(0.25)),
        spec(LinkDelay, None, 0.0, Some(0.5)),
    ];
    let mut set = FaultSet::scripted(H, &faults, |_| [0.0, 1.0]);
    let mut p = plant();
    set.update(0.0, &mut p, |_| {});
    let want = PlantFaults {
        bulk_modulus: 0.125,
        internal_leak: [1.0, 2.0, 1.0],
        valve_leak: [1.0, 1.0, 1.5],
        external_leak: [0.0, 0.0, 0.0, 1e-5 + 2e-5, 0.0, 0.0],
        load: [0.0, 0.0, -3.5],
        ..PlantFaults::NONE
    };
    assert_eq!(*set.plant_faults(), want);
    assert_eq!(*p.faults(), want, "the plant got them");
    let link = set.link();
    assert_eq!(
        link.frame_loss, 0.75,
        "a frame is kept only if neither loss takes it"
    );
    assert_eq!(link.delay, 0.75);
}

#[test]
fn the_supply_pressure_ramps_linearly_and_a_second_fault_ramps_from_the_first() {
    let ps = PlantParams::default().supply.pressure;
    let mut a = spec(FaultKind::SupplyPressure, None, 0.5, Some(60e5));
    a.ramp = 0.25;
    let mut b = spec(FaultKind::SupplyPressure, None, 2.0, Some(20e5));
    b.ramp = 1.0;
    let mut set = FaultSet::scripted(H, &[a, b], |_| [0.0, 1.0]);
    let mut p = plant();
    let at = |set: &mut FaultSet, p: &mut Plant, t: f64| {
        set.update(t, p, |_| {});
        set.plant_faults().supply_pressure
    };
    assert_eq!(at(&mut set, &mut p, 0.25), None);
    let close = |got: Option<f64>, want: f64| {
        let g = got.expect("a supply fault is active");
        assert!((g - want).abs() <= 1e-9 * want, "{g} ≠ {want}");
    };
    close(at(&mut set, &mut p, 0.5), ps);
    close(at(&mut set, &mut p, 0.5625), ps + 0.25 * (60e5 - ps));
    close(at(&mut set, &mut p, 0.6875), ps + 0.75 * (60e5 - ps));
    close(at(&mut set, &mut p, 0.75), 60e5);
    close(at(&mut set, &mut p, 1.5), 60e5);
    assert_eq!(
        p.faults().supply_pressure,
        Some(60e5),
        "held at the end of the ramp"
    );
    // The second starts from the first's 60 bar, not from the plant's Ps.
    close(at(&mut set, &mut p, 2.0), 60e5);
    close(at(&mut set, &mut p, 2.5), 40e5);
    close(at(&mut set, &mut p, 3.0), 20e5);
    close(at(&mut set, &mut p, 9.0), 20e5);
}

#[test]
fn a_set_holds_exactly_max_faults_with_distinct_ids() {
    let f = spec(FaultKind::LoadStep, Some("theta1"), 0.0, Some(1.0));
    let mut set = FaultSet::new(H);
    assert!(set.is_empty());
    assert_eq!(set.len(), 0);
    for id in 0..MAX_FAULTS as u32 {
        set.insert(PreparedFault::new(id, f, H, [0.0, 1.0])).unwrap();
        assert!(!set.is_empty());
    }
    assert_eq!(set.len(), MAX_FAULTS);
    let refused = set
        .insert(PreparedFault::new(1000, f, H, [0.0, 1.0]))
        .unwrap_err();
    assert_eq!(refused.id(), 1000, "the refused fault is handed back");
    assert_eq!(set.len(), MAX_FAULTS);
    // Below the capacity, a duplicate id is still refused, a new one accepted.
    set.remove(3).unwrap();
    assert!(set.insert(PreparedFault::new(5, f, H, [0.0, 1.0])).is_err());
    set.insert(PreparedFault::new(3, f, H, [0.0, 1.0])).unwrap();
    let mut p = plant();
    set.update(0.0, &mut p, |_| {});
    assert_eq!(p.faults().load[0], MAX_FAULTS as f64);
}

#[test]
fn the_active_faults_are_listed_by_label_and_switch_events_say_on_and_off() {
    let faults = [
        spec(FaultKind::SensorGain, Some("p3a"), 1.0, Some(2.0)).until(2.0),
        spec(FaultKind::BulkModulus, None, 0.0, Some(0.5)),
        spec(FaultKind::ValveLeak, Some("valve2"), 3.0, Some(2.0)),
    ];
    let mut set = FaultSet::scripted(H, &faults, |_| [0.0, 1.0]);
    let mut p = plant();
    let mut events: Vec<FaultEvent> = Vec::new();
    let labels = |set: &mut FaultSet, p: &mut Plant, t: f64, events: &mut Vec<FaultEvent>| {
        set.update(t, p, |e| events.push(e));
        set.active().map(|l| l.to_string()).collect::<Vec<_>>()
    };
    assert_eq!(labels(&mut set, &mut p, 0.0, &mut events), ["bulk_modulus"]);
    assert_eq!(
        labels(&mut set, &mut p, 1.0, &mut events),
        ["sensor_gain:p3a", "bulk_modulus"]
    );
    assert_eq!(
        labels(&mut set, &mut p, 3.0, &mut events),
        ["bulk_modulus", "valve_leak:valve2"]
    );
    let seen: Vec<(f64, u32, &str)> = events.iter().map(|e| (e.t, e.id, e.state())).collect();
    assert_eq!(
        seen,
        [(0.0, 2, "on"), (1.0, 1, "on"), (3.0, 1, "off"), (3.0, 3, "on")]
    );
}

#[test]
fn reset_returns_the_set_and_the_link_to_the_start_of_a_run() {
    let mut loss = spec(FaultKind::FrameLoss, None, 0.0, Some(0.5));
    loss.seed = 11;
    let faults = [
        loss,
        spec(FaultKind::LinkDelay, None, 0.0, Some(2.0 * H)),
        spec(FaultKind::BulkModulus, None, 0.0, Some(0.5)),
    ];
    let mut set = FaultSet::scripted(H, &faults, |_| [0.0, 1.0]);
    let mut link = CommandLink::new(H, 4.0 * H, [0.0; 3]);
    let mut p = plant();
    let run = |set: &mut FaultSet, link: &mut CommandLink, p: &mut Plant| {
        (0..64)
            .map(|k| {
                set.update(k as f64 * H, p, |_| {});
                link.pass(set, [k as f64 + 1.0; 3])[0]
            })
            .collect::<Vec<f64>>()
    };
    let first = run(&mut set, &mut link, &mut p);
    let lost = link.lost();
    assert!(lost > 0 && lost < 64, "{lost} of 64 lost");
    assert_eq!(p.faults().bulk_modulus, 0.5);

    set.reset(&mut p);
    assert!(set.iter().all(|(_, _, on)| !on), "every fault inactive");
    assert_eq!(set.active().count(), 0);
    assert_eq!(*set.plant_faults(), PlantFaults::NONE);
    assert_eq!(*p.faults(), PlantFaults::NONE);
    assert_eq!(set.link().frame_loss, 0.0);
    assert_eq!(set.link().delay, 0.0);
    // The link empties and holds the new initial command until a frame arrives.
    link.reset([-1.0; 3]);
    assert_eq!(link.lost(), 0);
    assert_eq!(
        link.pass(&mut set, [7.0; 3]),
        [7.0; 3],
        "no fault active: passed at once"
    );
    link.reset([-1.0; 3]);
    // The same run again: the same frames lost and delivered (generators reseeded).
    let again = run(&mut set, &mut link, &mut p);
    assert_eq!(link.lost(), lost);
    // Before the first delivered frame the link holds the reset's initial command.
    let k0 = first.iter().position(|&u| u != 0.0).unwrap();
    assert!(again[..k0].iter().all(|&u| u == -1.0), "{:?}", &again[..k0 + 1]);
    assert_eq!(again[k0..], first[k0..]);
}

#[test]
fn a_fault_ends_exactly_where_the_time_plus_a_millionth_of_a_step_reaches_its_end() {
    // `start ≤ t + 1e-6·h < end`: half-open at both tolerances, so at the instant where
    // t + 1e-6·h equals the end exactly the fault is off, and where it equals the start,
    // on.
    let h = 1e-3;
    let t = 0.5;
    let edge = t + 1e-6 * h;
    let f = spec(FaultKind::LoadStep, Some("theta1"), 0.0, Some(1.0)).until(edge);
    assert!(!f.active_at(t, h), "off at its end");
    assert!(f.active_at(t - h, h));
    let g = spec(FaultKind::LoadStep, Some("theta1"), edge, Some(1.0));
    assert!(g.active_at(t, h), "on at its start");
    assert!(!g.active_at(t - h, h));
}
