//! The density check: the unclamped dam break with continuity density runs calmly, and the
//! same scene with summation density blows up (the engine's earlier finding, the control).

use sph_core::{DensityFormulation, Eos};
use sph_verify::checks::density::{self, DensityCheckConfig};
use sph_verify::progress::Progress;

/// The largest speed the ideal flow allows, with the acoustic part of a weakly compressible
/// one: Ritter's dry-bed front speed `U = 2 sqrt(g H)` (5.60 m/s for H = 0.8 m) is the largest
/// speed of the ideal (shallow-water) dam break; a weakly compressible fluid adds sound waves
/// whose velocity is `c drho/rho0` (linear acoustics), with the density variation
/// `drho/rho0 <= (U/c)^2` the scene's c = 40 m/s is chosen for (the Monaghan rule in
/// `sph_core::survival::sound_speed`): `U^2/c` = 0.78 m/s, so `U (1 + U/c)` = 6.39 m/s, 1.14 U.
/// (The check's own verdict uses 1.2 U, a margin set by choice; the README measured 0.76 to
/// 0.80 U before the far wall.)
const SPEED_BOUND: f64 = RITTER * (1.0 + RITTER / SOUND_SPEED);

/// `2 sqrt(g H)` for g = 9.81 m/s^2, H = 0.8 m (m/s).
const RITTER: f64 = 2.0 * 2.801_428_2;

/// The example dam break's sound speed (m/s).
const SOUND_SPEED: f64 = 40.0;

/// Continuity density keeps the unclamped dam break below [`SPEED_BOUND`] to 0.1 s, where the
/// front has not reached the far wall. Control: the same scene with summation density, for
/// one reason only: the blow-up detector stops it (the README: at t = 0.023 s, a particle at
/// 24.5 m/s above the scene's limit of 23.8 m/s); it neither completes nor fails otherwise.
#[test]
fn continuity_density_keeps_the_unclamped_dam_break_calm_where_summation_blows_up() {
    let config = DensityCheckConfig { end_time: 0.1 };
    let check = density::run(&config, &Progress::hidden());
    assert!(
        (RITTER - 2.0 * (check.gravity * check.height).sqrt()).abs() < 1e-6,
        "Ritter's speed for the scene's H = {} m",
        check.height
    );
    for variant in density::Variant::ALL {
        assert_eq!(variant.scene(0.1).params.sound_speed, SOUND_SPEED);
    }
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
        "continuity: {} m/s against U (1 + U/c) = {SPEED_BOUND:.2} m/s",
        continuity.max_speed
    );
    let summation = find(DensityFormulation::Summation, Eos::Linear);
    let failure = summation.failure.as_deref().unwrap_or("");
    assert!(
        failure.starts_with("blow-up at step"),
        "control: summation with the unclamped law must be stopped as a blow-up, got {:?} \
         (largest speed {} m/s)",
        summation.failure,
        summation.max_speed
    );
    // The clamped example is calm too (the reference the others are read against).
    let example = find(DensityFormulation::Summation, Eos::LinearClamped);
    assert!(example.failure.is_none() && example.max_speed < SPEED_BOUND);
}
