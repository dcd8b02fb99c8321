//! `FaultSet::update` skips its pass over the faults between two switch times; these tests
//! pin that the skip never hides a switch, also at the instant where `t + 1e-6·h` equals a
//! start or an end exactly (where `active_at` flips), written against mutants of `fault.rs`
//! (docs/mutants.md).

use hydrohil_model::{FaultKind, FaultSet, FaultSpec, FaultTarget, Plant, PlantParams};

fn load_on_theta1(start: f64, value: f64) -> FaultSpec {
    let kind = FaultKind::LoadStep;
    FaultSpec::new(
        kind,
        FaultTarget::resolve(kind, Some("theta1")).unwrap(),
        start,
        Some(value),
    )
}

#[test]
fn a_switch_exactly_at_t_plus_a_millionth_of_a_step_is_not_skipped() {
    let h = 1e-3;
    let t = 0.5;
    let edge = t + 1e-6 * h; // active_at flips here: on at a start, off at an end
    let faults = [load_on_theta1(edge, 3.0), load_on_theta1(0.0, 5.0).until(edge)];
    let mut set = FaultSet::scripted(h, &faults, |_| [0.0, 1.0]);
    let mut plant = Plant::new(&PlantParams::default(), h).unwrap();
    let mut events = Vec::new();
    // the pass at 0 switches the second fault on and learns the next switch time (edge)
    set.update(0.0, &mut plant, |e| events.push((e.t, e.id, e.on)));
    assert_eq!(set.plant_faults().load[0], 5.0);
    // a step just before: nothing switches, the pass may be skipped
    set.update(t - h, &mut plant, |e| events.push((e.t, e.id, e.on)));
    assert_eq!(set.plant_faults().load[0], 5.0);
    // at t, t + 1e-6·h == edge exactly: the first goes on and the second off in this call
    set.update(t, &mut plant, |e| events.push((e.t, e.id, e.on)));
    assert_eq!(set.plant_faults().load[0], 3.0, "events {events:?}");
    assert_eq!(plant.faults().load[0], 3.0);
    assert_eq!(events.len(), 3, "{events:?}");
    assert!(events[1..].iter().all(|&(et, _, _)| et == t), "{events:?}");
}

#[test]
fn every_switch_time_of_a_run_is_seen_whatever_the_skips() {
    // Faults starting and ending off the step grid and on it: the loads the set reports at
    // each step equal the sum over the faults active at that step by `active_at` alone.
    let h = 0.5e-3;
    let specs = [
        (0.0, Some(0.0123), 1.0),
        (0.0105, Some(0.02), 2.0),
        (0.0105, None, 4.0),
        (0.015, Some(0.0150005), 8.0),
        (0.03 + 1e-6 * h, Some(0.04), 16.0),
    ];
    let faults: Vec<FaultSpec> = specs
        .iter()
        .map(|&(start, end, v)| {
            let f = load_on_theta1(start, v);
            match end {
                Some(e) => f.until(e),
                None => f,
            }
        })
        .collect();
    let mut set = FaultSet::scripted(h, &faults, |_| [0.0, 1.0]);
    let mut plant = Plant::new(&PlantParams::default(), h).unwrap();
    for k in 0..120 {
        let t = k as f64 * h;
        set.update(t, &mut plant, |_| {});
        let want: f64 = faults
            .iter()
            .filter(|f| f.active_at(t, h))
            .map(|f| f.value.unwrap())
            .sum();
        assert_eq!(set.plant_faults().load[0], want, "step {k}, t = {t}");
    }
}

const H: f64 = 1.0 / 1024.0;

fn link_delay(delay: f64) -> FaultSpec {
    let kind = FaultKind::LinkDelay;
    FaultSpec::new(kind, FaultTarget::resolve(kind, None).unwrap(), 0.0, Some(delay))
}

/// Passes commands k + 1 (k = 0..n) through `link` under `set`, stepping the set.
fn pass_ramp(set: &mut FaultSet, link: &mut hydrohil_model::fault::CommandLink, n: usize) -> Vec<f64> {
    let mut p = Plant::new(&PlantParams::default(), H).unwrap();
    (0..n)
        .map(|k| {
            set.update(k as f64 * H, &mut p, |_| {});
            link.pass(set, [k as f64 + 1.0; 3])[0]
        })
        .collect()
}

#[test]
fn a_delay_longer_than_the_links_maximum_is_cut_to_it() {
    // docs: "longer delays are cut to it": a 5-step delay on a link of at most 2 steps
    // delivers each command 2 steps late, the initial command until then.
    let mut set = FaultSet::scripted(H, &[link_delay(5.0 * H)], |_| [0.0, 1.0]);
    let mut link = hydrohil_model::fault::CommandLink::new(H, 2.0 * H, [-1.0; 3]);
    assert_eq!(link.max_delay(), 2.0 * H);
    let got = pass_ramp(&mut set, &mut link, 8);
    assert_eq!(got, [-1.0, -1.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
}

#[test]
fn after_a_reset_the_link_delivers_nothing_of_the_previous_run() {
    let mut set = FaultSet::scripted(H, &[link_delay(2.0 * H)], |_| [0.0, 1.0]);
    let mut link = hydrohil_model::fault::CommandLink::new(H, 2.0 * H, [-1.0; 3]);
    let first = pass_ramp(&mut set, &mut link, 7);
    assert_eq!(first, [-1.0, -1.0, 1.0, 2.0, 3.0, 4.0, 5.0]);
    // the ring now holds frames of the first run in every slot
    set.reset(&mut Plant::new(&PlantParams::default(), H).unwrap());
    link.reset([-7.0; 3]);
    let second = pass_ramp(&mut set, &mut link, 5);
    assert_eq!(
        second,
        [-7.0, -7.0, 1.0, 2.0, 3.0],
        "no frame of the first run comes out"
    );
}
