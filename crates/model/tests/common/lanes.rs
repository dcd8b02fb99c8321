//! The batch tests' comparison of a lane with its scalar plant.

use hydrohil_model::{Plant, PlantBatch};

/// Lane `i` of `b` equals `p` bit for bit (state, modes, clock, outputs).
pub fn assert_lane_is<const N: usize>(b: &PlantBatch<N>, i: usize, p: &Plant, k: u64) {
    let (xb, xp) = (b.state(i), *p.state());
    for s in 0..xb.len() {
        assert_eq!(
            xb[s].to_bits(),
            xp[s].to_bits(),
            "lane {i} step {k} state {s}: {} vs {}",
            xb[s],
            xp[s]
        );
    }
    assert_eq!(b.modes(i), p.modes(), "lane {i} step {k}");
    assert_eq!(b.time(i).to_bits(), p.time().to_bits());
    assert_eq!(b.outputs(i), p.outputs(), "lane {i} step {k}");
}
