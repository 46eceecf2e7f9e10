//! The largest stable time step: the bisection on known thresholds (with both out-of-range
//! ends), the bracket of a real search rerun at both ends, the criterion's parts with their
//! controls, a lenient criterion as the control that must accept far too large a step, and
//! the engine's default blow-up limit against the example dam break and the rule before it.

use sph_core::{Integrator, Params};
use sph_verify::checks::dynamics::bisection::largest_stable;
use sph_verify::checks::dynamics::configuration::Configuration;
use sph_verify::checks::dynamics::stability::blow_up::{
    BlowUpStudy, Crossing, Health, LimitRun, Limits, run_unlimited, speed_scale,
};
use sph_verify::checks::dynamics::stability::{
    DENSITY_ERROR_BOUND, Failure, FluidState, Run, SPEED_BOUND, StabilityCheck, StabilityScene,
    TOLERANCE, Tank, WALL_TOLERANCE, criterion_failure, default_limit_rows, run_trial, run_watched,
    search,
};
use sph_verify::checks::dynamics::{configuration, stability};
use sph_verify::report::Verdict;

/// The most trials a geometric bisection from `low` to `high` to `tolerance` can take: the
/// two ends, then one per halving of `ln(high/low)` until it is below `ln(1 + tolerance)`.
fn trial_bound(low: f64, high: f64, tolerance: f64) -> usize {
    2 + ((high / low).ln() / tolerance.ln_1p()).log2().ceil() as usize
}

#[test]
fn bisection_brackets_a_known_threshold_within_the_tolerance() {
    let (low, high, tolerance) = (1e-4, 1e-1, 0.05);
    for threshold in [1.5e-4, 3e-3, 7.7e-3, 9e-2] {
        let bracket = largest_stable(low, high, tolerance, |dt| dt < threshold);
        let (stable, unstable) = (bracket.stable.unwrap(), bracket.unstable.unwrap());
        assert!(
            stable < threshold && unstable >= threshold,
            "threshold {threshold}: bracket [{stable}, {unstable}] must hold it"
        );
        // The loop stops as soon as the ratio is within the tolerance; rounding of the
        // geometric mean adds at most a few ulps.
        assert!(
            unstable / stable <= 1.0 + tolerance + 1e-12,
            "threshold {threshold}: width {} above the tolerance {tolerance}",
            unstable / stable - 1.0
        );
        assert!(
            bracket.trials.len() <= trial_bound(low, high, tolerance),
            "threshold {threshold}: {} trials, more than the bound {}",
            bracket.trials.len(),
            trial_bound(low, high, tolerance)
        );
        // Every trial agrees with the threshold: the bracket is what was tried.
        assert!(
            bracket
                .trials
                .iter()
                .all(|t| t.stable == (t.dt < threshold))
        );
    }
    // Control: a bisection to a looser tolerance is wider than the tight one allows.
    let loose = largest_stable(low, high, 0.5, |dt| dt < 3e-3);
    assert!(loose.relative_width().unwrap() > tolerance);
}

#[test]
fn bisection_reports_the_out_of_range_ends() {
    let all = largest_stable(1e-4, 1e-1, 0.05, |_| true);
    assert_eq!((all.stable, all.unstable), (Some(1e-1), None));
    assert_eq!(all.trials.len(), 2, "the low end, then the high end");
    let none = largest_stable(1e-4, 1e-1, 0.05, |_| false);
    assert_eq!((none.stable, none.unstable), (None, Some(1e-4)));
    assert_eq!(none.trials.len(), 1, "the low end only");
    assert_eq!(none.relative_width(), None);
}

#[test]
fn a_search_on_the_dam_break_is_stable_at_its_stable_end_and_not_at_its_unstable_end() {
    let example = Configuration::example();
    let found = search(
        StabilityScene::DamBreak,
        &example,
        Integrator::SymplecticEuler,
    );
    let (stable, unstable) = (
        found.bracket.stable.unwrap(),
        found.bracket.unstable.unwrap(),
    );
    assert!(
        unstable / stable <= 1.0 + TOLERANCE + 1e-12,
        "bracket [{stable}, {unstable}] wider than {TOLERANCE}"
    );
    let scene = |dt| StabilityScene::DamBreak.scene(&example, Integrator::SymplecticEuler, dt);
    let at_stable = run_trial(&scene(stable));
    assert!(at_stable.stable(), "{:?}", at_stable.run.failure);
    // The rerun is the same run, bit for bit (the engine is deterministic).
    assert_eq!(Some(&at_stable), found.stable_trial());
    let at_unstable = run_trial(&scene(unstable));
    assert!(
        !at_unstable.stable(),
        "dt = {unstable} s should fail the criterion"
    );
    // The step is a real limit, above the CFL bound at rest (0.2 h/c) and below the search's
    // top (5 h/c), reported against both scales.
    let over_acoustic = found.stable_over_acoustic();
    assert!(
        over_acoustic > found.cfl && over_acoustic < stability::HIGH,
        "{over_acoustic} h/c"
    );
    assert!(found.stable_over_cfl().unwrap() > 1.0);
}

#[test]
fn a_criterion_that_ignores_blow_ups_accepts_a_step_far_above_the_limit() {
    let example = Configuration::example();
    let scene = StabilityScene::DamBreak;
    let h_over_c = scene.acoustic_step();
    let strict = search(scene, &example, Integrator::SymplecticEuler);
    // The control: the engine's limits lifted and only a run that reaches its end time
    // without a non-finite value counts as failed. The strict search's own top end (25 times
    // the CFL bound at rest) passes it.
    let top = stability::HIGH * h_over_c;
    let lenient = |dt: f64| {
        let scene = scene.scene(&example, Integrator::SymplecticEuler, dt);
        let params = Params {
            max_speed: Some(f64::MAX),
            max_density_error: Some(f64::MAX),
            ..scene.run_params()
        };
        run_watched(&scene, &params, |_, _| None).failure.is_none()
    };
    let accepted = largest_stable(stability::LOW * h_over_c, top, TOLERANCE, lenient);
    let accepted = accepted.stable.unwrap();
    let limit = strict.bracket.stable.unwrap();
    assert!(
        accepted > 2.0 * limit,
        "the lenient criterion accepts {accepted} s, the strict one {limit} s"
    );
    // The strict criterion rejects the step the lenient one accepts.
    let run = run_trial(&scene.scene(&example, Integrator::SymplecticEuler, accepted));
    assert!(
        !run.stable(),
        "dt = {accepted} s passed the strict criterion"
    );
}

#[test]
fn the_criterion_fails_each_bound_and_nan_and_passes_below_them() {
    let free_fall = 4.0;
    let calm = FluidState {
        max_speed: 0.99 * SPEED_BOUND * free_fall,
        mean_density_error: 0.99 * DENSITY_ERROR_BOUND,
        outside: None,
    };
    assert_eq!(criterion_failure(&calm, free_fall, 0.1), None);
    let fast = FluidState {
        max_speed: 1.01 * SPEED_BOUND * free_fall,
        ..calm
    };
    assert!(matches!(
        criterion_failure(&fast, free_fall, 0.1),
        Some(Failure::Speed { .. })
    ));
    let dense = FluidState {
        mean_density_error: 1.01 * DENSITY_ERROR_BOUND,
        ..calm
    };
    assert!(matches!(
        criterion_failure(&dense, free_fall, 0.1),
        Some(Failure::DensityError { .. })
    ));
    let nan = FluidState {
        max_speed: f64::NAN,
        ..calm
    };
    assert!(
        criterion_failure(&nan, free_fall, 0.1).is_some(),
        "NaN must fail"
    );
    let out = FluidState {
        outside: Some([-1.0, 0.5]),
        ..calm
    };
    assert!(matches!(
        criterion_failure(&out, free_fall, 0.1),
        Some(Failure::OutsideTank { .. })
    ));
}

#[test]
fn the_tank_admits_particles_against_the_wall_but_not_through_it() {
    use sph_core::glam::DVec2;
    let tank = Tank {
        width: 1.6,
        height: 1.0,
        spacing: 0.04,
    };
    let t = WALL_TOLERANCE * tank.spacing;
    for inside in [
        DVec2::new(0.02, 0.02),
        DVec2::new(-0.9 * t, 0.5),
        DVec2::new(1.6 + 0.9 * t, 0.5),
        DVec2::new(0.5, -0.9 * t),
        DVec2::new(0.5, 1.0),
    ] {
        assert!(tank.contains(inside), "{inside} is inside");
    }
    for outside in [
        DVec2::new(-1.1 * t, 0.5),
        DVec2::new(1.6 + 1.1 * t, 0.5),
        DVec2::new(0.5, -1.1 * t),
        DVec2::new(0.5, 1.0 + 1e-9),
    ] {
        assert!(!tank.contains(outside), "{outside} is outside");
    }
    // The scene's tank is the geometry's: the example dam break's 1.6 m x 1.0 m.
    let scene = configuration::dam_break_scene(10, 2, &Configuration::example(), 0.1);
    let of_scene = Tank::of(&scene).unwrap();
    assert_eq!((of_scene.width, of_scene.height), (1.6, 1.0));
}

#[test]
fn the_compared_limits_are_the_engines_default_and_its_rule_before_the_study() {
    let example = configuration::dam_break_scene(10, 2, &Configuration::example(), 0.3);
    let with_sound_speed = |c| {
        let mut scene = example.clone();
        scene.params.sound_speed = c;
        scene
    };
    let v_s = speed_scale(&example);
    for scene in [example.clone(), with_sound_speed(20.0)] {
        // The default is what the engine runs with, not a copy of its rule.
        let params = scene.run_params();
        let default = Limits::engine_default(&scene);
        assert_eq!(default.speed_ratio * v_s, params.speed_limit());
        assert_eq!(default.density_error, params.density_error_limit());
    }
    // The previous rule max(c, 10 v_s): c = 40 m/s sets it for the example (v_s = 3.96 m/s);
    // at c = 20 m/s, 10 v_s does. Ratios are exact to rounding of a product and a quotient.
    let previous = |c: f64| Limits::previous(&with_sound_speed(c)).speed_ratio;
    assert!((previous(40.0) - 40.0 / v_s).abs() < 1e-12);
    assert!((previous(20.0) - 10.0).abs() < 1e-12);
    // Control: the study compares two different limits, not the engine with itself.
    assert!(
        Limits::previous(&example).speed_ratio > 1.5 * Limits::engine_default(&example).speed_ratio
    );
}

#[test]
fn the_default_speed_limit_stops_the_unclamped_dam_break_and_not_the_clamped_one() {
    use sph_core::Eos;
    let run = |eos, health| {
        let configuration = Configuration {
            eos,
            ..Configuration::example()
        };
        let scene = configuration::dam_break_scene(10, 2, &configuration, 0.3);
        run_unlimited(&scene, String::new(), health, false)
    };
    let healthy = run(Eos::LinearClamped, Health::Healthy);
    let runaway = run(Eos::Linear, Health::Runaway);
    assert!(healthy.run.failure.is_none() && runaway.run.failure.is_none());
    assert_eq!(
        healthy.default.speed, None,
        "the clamped dam break reached {} v_s",
        healthy.run.max_speed_ratio
    );
    assert!(
        runaway.default.speed.is_some(),
        "the unclamped dam break reached only {} v_s",
        runaway.run.max_speed_ratio
    );
    // The control that must fail: the previous limit, c = 10.1 v_s here, misses this runaway
    // (it reaches 9.4 v_s at a/dx = 10), which is why the default changed.
    assert_eq!(
        runaway.previous.speed, None,
        "the previous limit {} v_s stopped a run at {} v_s",
        runaway.previous_limits.speed_ratio, runaway.run.max_speed_ratio
    );
    // The crossings agree with the run's own maximum, measured separately.
    for run in [&healthy, &runaway] {
        for (crossing, limits) in [
            (run.default, run.default_limits),
            (run.previous, run.previous_limits),
        ] {
            assert_eq!(
                crossing.speed.is_some(),
                run.run.max_speed_ratio > limits.speed_ratio
            );
        }
    }
}

/// Every scene of the study builds for every configuration. (The settling column is the dam
/// break's block in a tank of its own width: the dam break's far-wall probes, added to the
/// example scene later, lay outside that tank and stopped the whole report; the control is
/// the same column with the probes kept, which must be refused.)
#[test]
fn every_study_scene_builds_for_every_configuration() {
    let dt = 1e-4;
    for configuration in Configuration::all() {
        for scene in StabilityScene::ALL {
            let built = scene.scene(&configuration, Integrator::SymplecticEuler, dt);
            assert!(
                built.build::<sph_core::glam::DVec2>().is_ok(),
                "{} {}",
                scene.as_str(),
                configuration.label()
            );
        }
    }
    let example = configuration::dam_break_scene(10, 2, &Configuration::example(), 1.0);
    let mut column =
        StabilityScene::Column.scene(&Configuration::example(), Integrator::SymplecticEuler, dt);
    column.probes = example.probes.clone();
    assert!(
        !column.probes.is_empty() && column.build::<sph_core::glam::DVec2>().is_err(),
        "the far-wall probes must lie outside the column's tank"
    );
}

/// An example run with the default limits at 6 v_s, stopped by them at `stopped_at`.
fn example(health: Health, max_speed_ratio: f64, stopped_at: Option<f64>) -> LimitRun {
    LimitRun {
        label: format!("example dam break a/dx = 10, {}", health.as_str()),
        health,
        previous_limits: Limits {
            speed_ratio: 10.0,
            density_error: 0.5,
        },
        default_limits: Limits {
            speed_ratio: 6.0,
            density_error: 0.5,
        },
        run: Run {
            failure: None,
            steps: 10,
            reached_time: 1.0,
            max_speed_ratio,
            max_density_error: 0.1,
            min_cfl_bound: 1e-3,
        },
        previous: Crossing::default(),
        default: Crossing {
            speed: stopped_at,
            density_error: None,
        },
        samples: Vec::new(),
    }
}

fn verdicts(examples: Vec<LimitRun>) -> Vec<(f64, Verdict)> {
    let check = StabilityCheck {
        searches: Vec::new(),
        wall_searches: Vec::new(),
        blow_up: BlowUpStudy {
            examples,
            unstable_ends: Vec::new(),
        },
    };
    default_limit_rows(&check)
        .iter()
        .map(|r| (r.value, r.verdict))
        .collect()
}

/// The default passes when it spares the healthy run and stops the runaway; stopping the
/// healthy run fails the first row, missing the runaway the second, and no example at all
/// fails both (NaN), so that nothing unmeasured passes.
#[test]
fn the_default_limit_rows_judge_each_condition_apart() {
    let healthy = || example(Health::Healthy, 2.0, None);
    let runaway = || example(Health::Runaway, 10.0, Some(0.05));
    assert_eq!(
        verdicts(vec![healthy(), runaway()]),
        [(0.0, Verdict::Pass), (1.0, Verdict::Pass)]
    );
    let stopped = example(Health::Healthy, 7.0, Some(0.5));
    assert_eq!(
        verdicts(vec![stopped, runaway()]),
        [(1.0, Verdict::Fail), (1.0, Verdict::Pass)]
    );
    let missed = example(Health::Runaway, 5.0, None);
    assert_eq!(
        verdicts(vec![healthy(), missed]),
        [(0.0, Verdict::Pass), (0.0, Verdict::Fail)]
    );
    let (spares, catches) = (verdicts(vec![healthy()]), verdicts(Vec::new()));
    assert!(
        spares[1].0.is_nan() && spares[1].1 == Verdict::Fail,
        "{spares:?}"
    );
    assert!(
        catches
            .iter()
            .all(|&(v, verdict)| v.is_nan() && verdict == Verdict::Fail),
        "{catches:?}"
    );
}
