//! `Spool::clamp` at its exact edges: a spool *at* a stroke end (xs = ±1 exactly) is not
//! beyond it — it keeps its velocity, so a spool leaving the stop is not held there; only
//! a spool beyond the end is put back on it and stopped. (Kills `xs > 1` → `xs >= 1` and
//! `xs < −1` → `xs <= −1`.) And its velocity limit: a spool too fast either way is put
//! on the limit of its own sign.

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

#[test]
fn a_spool_faster_than_its_velocity_limit_is_slowed_to_the_limit_in_its_own_direction() {
    // Inside the stroke `Spool::clamp` is `vs.clamp(−Lv, Lv)` (written out with selects so
    // that a batch computes it packed): a velocity beyond either limit becomes that limit
    // with its own sign, and a velocity within the limits (the limits themselves included)
    // is kept, bit for bit; the position is not touched. In a step the spool only
    // overshoots the limit by the integrator's error, so the run-based tests above cannot
    // tell which limit a too-fast spool is put on.
    let s = spool();
    let lv = s.lv;
    let speeds = [
        -1e3 * lv,
        f64::next_down(-lv),
        -lv,
        -0.5 * lv,
        -0.0,
        0.0,
        0.5 * lv,
        lv,
        f64::next_up(lv),
        1e3 * lv,
    ];
    for xs0 in [-0.999, -0.25, 0.0, 0.5, 1.0] {
        for vs0 in speeds {
            let (mut xs, mut vs) = (xs0, vs0);
            s.clamp(&mut xs, &mut vs);
            let want = vs0.clamp(-lv, lv);
            assert_eq!(
                (xs.to_bits(), vs.to_bits()),
                (xs0.to_bits(), want.to_bits()),
                "xs {xs0}, vs {vs0}: got ({xs}, {vs}), want ({xs0}, {want})"
            );
        }
    }
}

#[test]
fn the_spool_acceleration_is_zero_exactly_while_one_limit_holds_it() {
    // MODEL.md section 2: vs' = ωn²(u − xs) − 2ζωn·vs clamped to ±La, and 0 while the
    // spool is at its velocity limit and that acceleration pushes it faster, or at a
    // stroke end and it pushes outward. Either limit alone holds the spool; moving away
    // from a limit, or between them, it is not held. (The run-based tests cannot tell
    // which condition held it: a spool at full stroke has u − xs = 0 and no velocity.)
    let s = spool();
    let lv = s.lv;
    let free = |u: f64, xs: f64, vs: f64| (s.wn2 * (u - xs) - s.two_zeta_wn * vs).clamp(-s.la, s.la);
    // (u, xs, vs, held by)
    let cases = [
        (1.0, 0.0, lv, Some("the velocity limit, forwards")),
        (-1.0, 0.0, -lv, Some("the velocity limit, backwards")),
        (1.0, 1.0, -0.5 * lv, Some("the stroke end +1")),
        (-1.0, -1.0, 0.5 * lv, Some("the stroke end −1")),
        (-1.0, 0.0, lv, None),  // at the velocity limit, slowing
        (1.0, 0.0, -lv, None),  // at the velocity limit backwards, slowing
        (-1.0, 1.0, 0.0, None), // at the end +1, pulled inward
        (1.0, -1.0, 0.0, None), // at the end −1, pulled inward
        (1.0, 0.5, 0.5 * lv, None),
        (-1.0, -0.5, -0.5 * lv, None),
    ];
    for (u, xs, vs, held) in cases {
        let a = s.acceleration(u, xs, vs);
        match held {
            Some(by) => {
                assert_ne!(free(u, xs, vs), 0.0, "the case is not trivial ({by})");
                assert_eq!(a, 0.0, "u {u}, xs {xs}, vs {vs}: held by {by}");
            }
            None => {
                assert_ne!(free(u, xs, vs), 0.0);
                assert_eq!(a, free(u, xs, vs), "u {u}, xs {xs}, vs {vs}: free");
            }
        }
    }
}
