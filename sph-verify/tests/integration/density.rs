//! The density check: the unclamped dam break with continuity density runs calmly, and the
//! same scene with summation density blows up (the engine's earlier finding, the control).

use sph_core::{DensityFormulation, Eos};
use sph_verify::checks::density::{
    self, DensityCheck, DensityCheckConfig, Run, SPEED_MARGIN, Sample, Variant, summary_rows,
};
use sph_verify::progress::Progress;
use sph_verify::report::Verdict;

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

/// A run of `variant` that reached its largest speed `speed` before the impact and stopped
/// with `failure`, if any.
fn run(variant: Variant, speed: f64, failure: Option<&str>) -> Run {
    Run {
        variant,
        samples: vec![Sample {
            time: 0.1,
            front: 0.8,
            max_speed: speed,
            mean_density_error: 0.0,
        }],
        steps: 100,
        failure: failure.map(str::to_owned),
        max_speed: speed,
        max_speed_before_impact: speed,
        impact_time: None,
    }
}

/// A check whose unclamped summation run blows up and whose unclamped continuity run
/// reaches `continuity` m/s before the impact.
fn check(continuity: f64) -> DensityCheck {
    let [clamped, linear, continuity_linear, continuity_clamped] = Variant::ALL;
    DensityCheck {
        runs: vec![
            run(clamped, 3.0, None),
            run(
                linear,
                22.7,
                Some("blow-up at step 309 (t = 2.3e-2 s): particle 3893 is too fast"),
            ),
            run(continuity_linear, continuity, None),
            run(continuity_clamped, 3.0, None),
        ],
        width: 0.4,
        height: 0.8,
        tank: 1.6,
        gravity: 9.81,
        end_time: 0.1,
    }
}

#[test]
fn each_run_has_a_row_with_its_speed_before_the_impact() {
    let rows = summary_rows(&check(2.8));
    assert_eq!(rows.len(), 5);
    for (row, expected) in rows.iter().zip([3.0, 22.7, 2.8, 3.0]) {
        assert_eq!(row.value, expected, "{}", row.item);
        assert_eq!(row.unit, "m/s");
        assert_eq!(row.verdict, Verdict::Finding);
        assert!(row.criterion().is_none());
        assert!(row.text.len() <= 160, "{}", row.text);
    }
    // The blow-up is named by its step and time, without the particle.
    assert!(rows[1].text.contains("blow-up at step 309 (t = 2.3e-2 s)"));
    assert!(!rows[1].text.contains("particle"));
}

/// The rule: removed when continuity stays within 1.2 U and summation does not; not
/// removed (the control) when the continuity run is as fast as summation's.
#[test]
fn the_tension_row_applies_the_rule() {
    let removed = summary_rows(&check(2.8)).pop().expect("the rule's row");
    assert_eq!(removed.value, 2.8);
    assert_eq!(removed.verdict, Verdict::Finding);
    assert!(removed.text.starts_with("**removed**"), "{}", removed.text);
    assert!(removed.text.len() <= 160, "{}", removed.text);
    let bound = SPEED_MARGIN * 2.0 * (9.81f64 * 0.8).sqrt();
    let not_removed = summary_rows(&check(bound + 0.1))
        .pop()
        .expect("the rule's row");
    assert!(
        not_removed.text.starts_with("**not removed**"),
        "{}",
        not_removed.text
    );
}
