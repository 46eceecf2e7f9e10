//! The density check: the unclamped dam break with continuity density runs calmly, and the
//! same scene with summation density blows up (the engine's earlier finding, the control).

use sph_core::{DensityFormulation, Eos};
use sph_verify::checks::density::{self, DensityCheckConfig};
use sph_verify::progress::Progress;

/// Ritter's dry-bed front speed `2 sqrt(g H)` for H = 0.8 m, the largest speed of the ideal
/// dam-break flow; before the front reaches the far wall nothing in the flow should exceed it
/// by much (20 % here, the check's own margin).
const SPEED_BOUND: f64 = 1.2 * 2.0 * 2.801_428_2;

#[test]
fn continuity_density_keeps_the_unclamped_dam_break_calm_where_summation_blows_up() {
    let config = DensityCheckConfig { end_time: 0.1 };
    let check = density::run(&config, &Progress::hidden());
    let find = |d, e| {
        check
            .runs
            .iter()
            .find(|r| r.variant.density == d && r.variant.eos == e)
            .expect("the run exists")
    };
    let continuity = find(DensityFormulation::Continuity, Eos::Linear);
    assert!(continuity.failure.is_none(), "{:?}", continuity.failure);
    assert!(
        continuity.max_speed < SPEED_BOUND,
        "continuity: {} m/s",
        continuity.max_speed
    );
    let summation = find(DensityFormulation::Summation, Eos::Linear);
    assert!(
        summation.failure.is_some() || summation.max_speed > SPEED_BOUND,
        "summation with the unclamped law should be violent: {} m/s",
        summation.max_speed
    );
    // The clamped example is calm too (the reference the others are read against).
    let example = find(DensityFormulation::Summation, Eos::LinearClamped);
    assert!(example.failure.is_none() && example.max_speed < SPEED_BOUND);
}
