//! Runs that go wrong stop with an error that names the step, the particle and what to
//! change: a stable step that collapses (the `gravity = 1e160` hang), a fixed step far above
//! its bound (the blob that exited 0 at 70 m/s), a density error or a speed past the scene's
//! own scale, and the advice that follows the cause; each with a healthy control.

use super::scene::{accepted, edit, example_scenes};
use sph_core::Space;
use sph_core::glam::{DVec2, DVec3};
use sph_core::{
    BlowUpHint, BlowUpQuantity, ParamError, Params, Scene, SceneError, Solver, StepError, TimeStep,
};
use std::time::{Duration, Instant};

/// The reliability report's base scene, with room for the huge step estimates of the collapse
/// cases (validation would refuse them).
fn base() -> String {
    format!("{}[limits]\nmax_steps = 1e300\n", super::limits::BASE)
}

/// Runs `scene` with its run parameters to its end time but at most `steps` steps, within
/// `budget`; the steps taken, or the error.
fn run<V: Space>(scene: &Scene, steps: u64, budget: Duration) -> Result<u64, StepError> {
    let params = scene.run_params();
    let mut particles = scene.build::<V>().unwrap();
    let mut solver = Solver::<V>::new(&params)?;
    let start = Instant::now();
    while solver.steps() < steps && solver.time() < scene.end_time {
        solver.step(&mut particles, &params)?;
        assert!(
            start.elapsed() < budget,
            "{} steps took over {budget:?}: time does not advance?",
            solver.steps()
        );
    }
    Ok(solver.steps())
}

fn run_2d(text: &str, steps: u64) -> Result<u64, StepError> {
    run::<DVec2>(&accepted(text), steps, Duration::from_secs(5))
}

/// No number in `message` is printed with more than 12 digits in a row (a speed used to be
/// a 74-digit integer).
fn assert_compact_numbers(message: &str) {
    let longest = message
        .split(|c: char| !c.is_ascii_digit())
        .map(str::len)
        .max()
        .unwrap_or(0);
    assert!(longest <= 12, "a {longest}-digit number in {message:?}");
}

/// `gravity = 1e160` made |a|^2 infinite, the force bound 0 and time stand still (it hung);
/// at 1.4e154 the bound is finite but far below min_dt. Both stop at step 1 naming the
/// force bound and the acceleration. Control: ordinary gravity runs.
#[test]
fn a_collapsing_step_bound_stops_the_run_naming_its_cause() {
    for gravity in ["1e160", "1.4e154"] {
        let text = edit(
            &base(),
            "kernel_set = \"muller\"",
            &format!("kernel_set = \"muller\"\ngravity = {gravity}"),
        );
        let error = run_2d(&text, 100).unwrap_err();
        let message = error.to_string();
        match error {
            StepError::StepCollapsed {
                step, bound, limit, ..
            } => {
                assert_eq!(step, 1, "{message}");
                assert!(bound.is_nan() || bound <= 1e-9, "bound {bound}");
                assert!(limit.starts_with("force"), "{message}");
            }
            other => panic!("gravity = {gravity}: expected StepCollapsed, got {other:?}"),
        }
        for part in [
            "step 1",
            "largest acceleration",
            "at particle",
            "check gravity",
        ] {
            assert!(message.contains(part), "{part:?} in {message:?}");
        }
        assert_compact_numbers(&message);
    }
    assert_eq!(run_2d(&base(), 10), Ok(10), "control: g = 9.81");
}

/// `min_dt` above the step the bounds allow stops the run at once; below it, the run goes
/// on. Validation refuses min_dt above max_dt.
#[test]
fn a_step_below_min_dt_stops_the_run() {
    let adaptive = "time_step = { kind = \"adaptive\", max_dt = 1e-3 }";
    // The CFL bound at rest is 0.2 h / c = 4e-4 s.
    let with_min = |min_dt: &str| {
        edit(
            &base(),
            adaptive,
            &format!("time_step = {{ kind = \"adaptive\", max_dt = 1e-3, min_dt = {min_dt} }}"),
        )
    };
    let error = run_2d(&with_min("5e-4"), 10).unwrap_err();
    assert!(
        matches!(error, StepError::StepCollapsed { step: 1, min_dt, .. } if min_dt == 5e-4),
        "{error:?}"
    );
    assert!(
        error.to_string().contains("below time_step.min_dt"),
        "{error}"
    );
    // control: the base's unclamped surface speeds up at once, and its bound falls to
    // 2.8e-4 s by step 3; a min_dt of 1e-5 s leaves room for that
    assert_eq!(run_2d(&with_min("1e-5"), 10), Ok(10), "control");
    // The default: 1e-3 of the rest bound (here the CFL bound; gravity's 0.25 sqrt(h/g) =
    // 0.023 s is larger).
    let params = accepted(&base()).params;
    assert_eq!(params.min_dt(2), 1e-3 * params.rest_step());
    assert!((params.rest_step() - 0.2 * 0.08 / 40.0).abs() < 1e-18);
    let text = with_min("2e-3");
    match Scene::from_toml_str(&text).unwrap_err() {
        SceneError::Param(ParamError::MinDtAboveMaxDt { min_dt, max_dt }) => {
            assert_eq!((min_dt, max_dt), (2e-3, 1e-3))
        }
        other => panic!("expected MinDtAboveMaxDt, got {other:?}"),
    }
}

/// The example blob with a fixed dt 20 times its bound, allowed past it: it used to exit 0
/// after 125 steps at 70 m/s with a mean density error of 0.79 (c = 10 m/s, initial speeds
/// below 0.3 m/s). Each bound alone stops it within a few steps, with the advice to lower
/// dt; the same blob at its adaptive step runs as many steps without error.
#[test]
fn an_unstable_blob_is_stopped_by_speed_and_by_density() {
    let examples = example_scenes();
    let file = examples
        .iter()
        .find(|f| f.ends_with("blob_3d.toml"))
        .expect("the example blob");
    let blob = Scene::from_file(file).unwrap();
    let mut unstable = blob.clone();
    unstable.params.time_step = TimeStep::Fixed {
        dt: 20.0 * blob.params.rest_step(),
        allow_unstable: true,
    };
    let budget = Duration::from_secs(30);
    // speed alone (the density bound out of the way)
    let mut by_speed = unstable.clone();
    by_speed.params.max_density_error = Some(1e9);
    let limit = by_speed.run_params().speed_limit();
    // v_s = v0 = spin x radius + the random speed's largest norm (2 x 0.1 + 0.05 sqrt 3)
    let v_s = 2.0 * 0.1 + 0.05 * 3f64.sqrt();
    assert!(
        (limit - 6.0 * v_s).abs() < 1e-12,
        "6 v_s = {}: {limit}",
        6.0 * v_s
    );
    match run::<DVec3>(&by_speed, 125, budget).unwrap_err() {
        StepError::BlowUp {
            step,
            quantity: BlowUpQuantity::Speed { speed, limit: l },
            hint,
            ..
        } => {
            assert!(step <= 10, "stopped at step {step}");
            assert!(speed > l && l == limit, "speed {speed}, limit {l}");
            assert!(
                matches!(hint, BlowUpHint::TimeStepAboveBound { .. }),
                "{hint:?}"
            );
        }
        other => panic!("expected a speed blow-up, got {other:?}"),
    }
    // density alone (the speed bound out of the way)
    let mut by_density = unstable.clone();
    by_density.params.max_speed = Some(1e9);
    match run::<DVec3>(&by_density, 125, budget).unwrap_err() {
        StepError::BlowUp {
            step,
            quantity: BlowUpQuantity::MeanDensityError { mean, limit, .. },
            ..
        } => {
            assert!(step <= 10, "stopped at step {step}");
            assert!(mean > limit && limit == 0.5, "mean {mean}, limit {limit}");
        }
        other => panic!("expected a density blow-up, got {other:?}"),
    }
    // control: the same blob at its own adaptive step, 125 steps, default bounds
    assert_eq!(run::<DVec3>(&blob, 125, budget), Ok(125));
}

/// The scene-relative defaults: `max_speed = 6 v_s` (c if v_s = 0), whatever c, and
/// `max_density_error = max(0.5, 10 (v_s/c)^2)`; values a scene sets are kept.
#[test]
fn blow_up_limits_follow_the_scenes_own_scale() {
    let v_s = (2.0f64 * 9.81 * 0.8).sqrt();
    let slow = edit(&base(), "sound_speed = 40.0", "sound_speed = 1.0");
    let params = accepted(&slow).run_params();
    assert_eq!(params.max_speed, Some(6.0 * v_s), "c = 1 m/s: 6 v_s");
    assert_eq!(
        params.max_density_error,
        Some(10.0 * v_s * v_s),
        "10 (v_s/c)^2"
    );
    let params = accepted(&base()).run_params();
    assert_eq!(
        params.max_speed,
        Some(6.0 * v_s),
        "c = 40 m/s: still 6 v_s (the limit does not follow c)"
    );
    assert_eq!(params.max_density_error, Some(0.5));
    let set = edit(
        &base(),
        "kernel_set = \"muller\"",
        "kernel_set = \"muller\"\nmax_speed = 7.0\nmax_density_error = 0.2",
    );
    let params = accepted(&set).run_params();
    assert_eq!(
        (params.max_speed, params.max_density_error),
        (Some(7.0), Some(0.2))
    );
    // Found by the fuzz test: limits that overflow were infinite, which the solver refuses.
    for (old, new) in [
        ("sound_speed = 40.0", "sound_speed = 1e-300"),
        (
            "kernel_set = \"muller\"",
            "kernel_set = \"muller\"\ngravity = 1.7e308",
        ),
    ] {
        let params = accepted(&edit(&base(), old, new)).run_params();
        assert!(Solver::<DVec2>::new(&params).is_ok(), "{new}: {params:?}");
        let limits = [params.max_speed, params.max_density_error];
        assert!(limits.contains(&Some(f64::MAX)), "{new}: {limits:?}");
    }
    // Without a scene, Params keeps its own defaults.
    let params = Params::default();
    assert_eq!(params.speed_limit(), 10.0 * params.sound_speed);
    assert_eq!(params.density_error_limit(), 0.5);
}

/// What a healthy run measured: its steps and a physical quantity of each scene.
#[derive(Debug, Default)]
struct Healthy {
    steps: u64,
    /// The largest fluid speed after any step (m/s).
    max_speed: f64,
    /// The largest front position (largest fluid x) after any step (m).
    max_front: f64,
    /// The largest |vertical centre-of-mass velocity| of the fluid after any step (m/s).
    max_centre_speed: f64,
    /// |P(end) - P(0)| of the fluid (kg m/s).
    momentum_change: f64,
    /// `sum over steps of sum_i m_i |a_i| dt`: the scale of the momentum's round-off.
    impulse_scale: f64,
}

fn run_healthy<V: Space>(scene: &Scene) -> Healthy {
    let params = scene.run_params();
    let mut p = scene.build::<V>().unwrap();
    let mut solver = Solver::<V>::new(&params).unwrap();
    let fluid: Vec<usize> = (0..p.len())
        .filter(|&i| p.kind[i] == sph_core::Kind::Fluid)
        .collect();
    let mass: f64 = fluid.iter().map(|&i| p.mass[i]).sum();
    let momentum = |p: &sph_core::Particles<V>| {
        (0..p.len())
            .filter(|&i| p.kind[i] == sph_core::Kind::Fluid)
            .fold(V::ZERO, |sum, i| sum + p.velocity[i] * p.mass[i])
    };
    let start = momentum(&p);
    let mut h = Healthy::default();
    let clock = Instant::now();
    while solver.time() < scene.end_time {
        let report = solver
            .step(&mut p, &params)
            .unwrap_or_else(|e| panic!("{}D: {e}", V::DIM));
        assert!(
            clock.elapsed() < Duration::from_secs(60),
            "time does not advance?"
        );
        h.steps += 1;
        let fluid = || (0..p.len()).filter(|&i| p.kind[i] == sph_core::Kind::Fluid);
        h.max_speed = fluid()
            .map(|i| p.velocity[i].length())
            .fold(h.max_speed, f64::max);
        h.max_front = fluid()
            .map(|i| p.position[i].component(0))
            .fold(h.max_front, f64::max);
        h.max_centre_speed = h
            .max_centre_speed
            .max((momentum(&p).component(1) / mass).abs());
        h.impulse_scale += fluid()
            .map(|i| p.mass[i] * p.acceleration[i].length() * report.dt)
            .sum::<f64>();
    }
    h.momentum_change = (momentum(&p) - start).length();
    h
}

/// Healthy runs of the example scenes stay below their blow-up limits, and within a physical
/// bound each (the full runs, and the 3D dam break, are in the README: they take a minute):
/// - the blob (no gravity, no walls, pressure-sum pairs, Muller viscosity: every pair force
///   equal and opposite) keeps its momentum to round-off: `|P(t) - P(0)| <= 1e-13 sum over
///   steps of sum m |a| dt`, each step's pair forces cancelling to a few hundred ulps of the
///   forces they add up;
/// - the dam break, through its collapse to 0.3 s (before the front reaches the far wall),
///   stays below Ritter's front speed `U = 2 sqrt(g H)` (5.60 m/s at H = 0.8 m) plus the
///   acoustic velocity `U^2/c` a weakly compressible fluid adds (see the density check's
///   test): `U (1 + U/c)` = 6.39 m/s at c = 40 m/s;
/// - the column (released from the lattice density, c = 20 m/s, H = 0.4 m) oscillates about
///   its compressed state: for the exact linear-law column the largest kinetic energy, at the
///   static state, is the work of gravity over the static drop `g H^2/(3 c^2)` less the
///   elastic energy `M g^2 H^2/(6 c^2)` stored there, `M g^2 H^2/(6 c^2)`; so the centre of
///   mass moves at most at `g H/(sqrt(3) c)` = 0.113 m/s (viscosity only slows it), to 0.5 s.
#[test]
fn healthy_example_runs_stay_below_the_limits() {
    let scene = |name: &str| {
        let file = example_scenes()
            .into_iter()
            .find(|f| f.file_stem().is_some_and(|s| s == name))
            .unwrap();
        Scene::from_file(&file).unwrap()
    };
    let blob = scene("blob_3d");
    assert_eq!(blob.params.gravity, 0.0);
    let run = run_healthy::<DVec3>(&blob);
    eprintln!("blob: {run:?}");
    assert!(run.steps > 100, "blob: {} steps", run.steps);
    assert!(
        run.momentum_change <= 1e-13 * run.impulse_scale,
        "blob: the momentum changed by {:.3e} kg m/s, above 1e-13 of the summed impulses \
         {:.3e} kg m/s (round-off)",
        run.momentum_change,
        run.impulse_scale
    );

    let mut dam = scene("dam_break_2d");
    dam.end_time = 0.3;
    let (g, c) = (dam.params.gravity, dam.params.sound_speed);
    let ritter = 2.0 * (g * dam.geometry.fluid_height()).sqrt();
    let bound = ritter * (1.0 + ritter / c);
    let run = run_healthy::<DVec2>(&dam);
    eprintln!("dam break: {run:?}; bound {bound:.3} m/s");
    let tank = dam.geometry.tank().unwrap()[0];
    assert!(
        run.steps > 100 && run.max_front < tank - dam.spacing,
        "dam break: {run:?}"
    );
    assert!(
        run.max_speed < bound,
        "dam break: {:.3} m/s above U (1 + U/c) = {bound:.3} m/s",
        run.max_speed
    );

    let mut column = scene("column_2d");
    column.end_time = 0.5;
    let (g, c, height) = (
        column.params.gravity,
        column.params.sound_speed,
        column.geometry.fluid_height(),
    );
    let bound = g * height / (3f64.sqrt() * c);
    let run = run_healthy::<DVec2>(&column);
    eprintln!("column: {run:?}; bound {bound:.4} m/s");
    assert!(run.steps > 100, "column: {} steps", run.steps);
    assert!(
        run.max_centre_speed < bound,
        "column: the centre of mass moved at {:.4} m/s, above g H/(sqrt(3) c) = {bound:.4} m/s",
        run.max_centre_speed
    );
}

/// `eos = tait`, `mass = 0.1` (16 times below the lattice mass), `wall_layers = 3`: the
/// fluid starts at 0.06 rho0, the extrapolated wall pressure is below `-rho0 c^2/gamma`, the
/// Tait inverse gives the walls density 0 and the forces are infinite at step 1. The error
/// says so (adaptive: the step collapses; fixed: the velocities blow up); control: the
/// lattice mass runs.
#[test]
fn a_clamped_wall_density_is_named_as_the_cause() {
    let tait = edit(
        &base(),
        "kernel_set = \"muller\"",
        "kernel_set = \"muller\"\neos = { kind = \"tait\", gamma = 7.0 }",
    );
    let light = edit(
        &edit(&tait, "spacing = 0.04", "spacing = 0.04\nmass = 0.1"),
        "tank = [1.6, 1.0]",
        "tank = [1.6, 1.0]\nwall_layers = 3",
    );
    let error = run_2d(&light, 10).unwrap_err();
    let message = error.to_string();
    assert!(
        matches!(error, StepError::StepCollapsed { step: 1, .. }),
        "{error:?}"
    );
    for part in ["wall particle", "density 0", "mass = \"lattice\""] {
        assert!(message.contains(part), "{part:?} in {message:?}");
    }
    let fixed = edit(
        &light,
        "time_step = { kind = \"adaptive\", max_dt = 1e-3 }",
        "time_step = { kind = \"fixed\", dt = 1e-4, allow_unstable = true }",
    );
    match run_2d(&fixed, 10).unwrap_err() {
        StepError::BlowUp { step, hint, .. } => {
            assert_eq!(step, 1);
            assert!(
                matches!(hint, BlowUpHint::WallDensityClamped { fluid_density_ratio, .. }
                    if fluid_density_ratio < 0.1),
                "{hint:?}"
            );
        }
        other => panic!("expected a blow-up, got {other:?}"),
    }
    assert_eq!(run_2d(&tait, 10), Ok(10), "control: the lattice mass");
}

/// A flow faster than the sound speed gets the advice to raise c; the same blow-up at a
/// high c gets the general advice. (A 2D blob spinning at 2 m/s at its rim, stopped by an
/// explicit max_speed of 1.5 m/s at step 1.)
#[test]
fn the_advice_follows_the_sound_speed() {
    let blob = |c: f64| {
        format!(
            "dim = 2\nspacing = 0.01\nend_time = 0.01\n[geometry]\nkind = \"blob\"\n\
             radius = 0.1\nspin = 20.0\n[params]\nh = 0.02\nrho0 = 1000.0\n\
             sound_speed = {c:?}\nkernel_set = \"cubic\"\ngravity = 0.0\nmax_speed = 1.5\n\
             time_step = {{ kind = \"adaptive\", max_dt = 1e-3 }}\n"
        )
    };
    let hint = |c: f64| match run_2d(&blob(c), 10).unwrap_err() {
        StepError::BlowUp {
            step: 1,
            quantity: BlowUpQuantity::Speed { .. },
            hint,
            ..
        } => hint,
        other => panic!("c = {c}: expected a speed blow-up at step 1, got {other:?}"),
    };
    match hint(0.5) {
        BlowUpHint::SoundSpeedBelowFlow { speed, sound_speed } => {
            assert!(speed > 1.9 && sound_speed == 0.5, "{speed} {sound_speed}");
            assert!(hint(0.5).to_string().contains("raise sound_speed"));
        }
        other => panic!("c = 0.5: {other:?}"),
    }
    assert_eq!(hint(50.0), BlowUpHint::General, "control: c = 50 m/s");
}
