//! `Spool::clamp` at its exact edges: a spool *at* a stroke end (xs = ±1 exactly) is not
//! beyond it — it keeps its velocity, so a spool leaving the stop is not held there; only
//! a spool beyond the end is put back on it and stopped. (Kills `xs > 1` → `xs >= 1` and
//! `xs < −1` → `xs <= −1`.)

use hydrohil_model::PlantParams;
use hydrohil_model::spool::Spool;

fn spool() -> Spool {
    Spool::new(&PlantParams::default().valve.spool)
}

#[test]
fn a_spool_exactly_at_its_stop_keeps_its_velocity_and_one_beyond_is_stopped() {
    let s = spool();
    for (end, inward) in [(1.0, -120.0), (-1.0, 120.0)] {
        // at the end, leaving it: nothing to clamp
        let (mut xs, mut vs) = (end, inward);
        s.clamp(&mut xs, &mut vs);
        assert_eq!((xs, vs), (end, inward), "at {end}, moving inward");
        // at the end, pressing on: the position is in range, the velocity within ±Lv
        let (mut xs, mut vs) = (end, -inward);
        s.clamp(&mut xs, &mut vs);
        assert_eq!((xs, vs), (end, -inward), "at {end}, moving outward");
        // beyond it by the smallest step: back on the end, stopped
        let beyond = if end > 0.0 {
            f64::next_up(1.0)
        } else {
            f64::next_down(-1.0)
        };
        let (mut xs, mut vs) = (beyond, inward);
        s.clamp(&mut xs, &mut vs);
        assert_eq!((xs, vs), (end, 0.0), "beyond {end}");
    }
}
