//! The engine's side of issue "Reliability II": scene inputs that could hang a run (a huge
//! `[relax]` time, iteration caps without bound, quadratic probe validation, unbounded probe
//! output) and particles that leave the domain. Each test is the reproducer, with a control
//! inside the bound.

use super::limits::BASE;
use super::scene::{accepted, assert_mentions, edit, rejected};
use sph_core::glam::DVec2;
use sph_core::params::MAX_SOLVE_ITERATIONS;
use sph_core::probes::{MAX_PROBE_NAME_BYTES, MAX_PROBES, ProbeError};
use sph_core::{BlowUpQuantity, Domain, Kind, ParamError, Scene, SceneError, Solver, StepError};

/// D4: `[relax] time = 1e9` was accepted and ran for ever with nothing on stderr, the
/// relaxation's steps counted nowhere. They are in the estimate and the step limit now.
#[test]
fn a_huge_relaxation_is_refused_by_the_step_limit() {
    let (error, message) = rejected(&format!("{BASE}\n[relax]\ntime = 1e9\n"));
    match error {
        SceneError::TooManySteps { estimate, .. } => {
            assert!(estimate.relax_steps > 1e9, "{estimate:?}");
            assert!(
                estimate.steps < 100.0,
                "the run proper is short: {estimate:?}"
            );
        }
        other => panic!("expected TooManySteps, got {other:?}"),
    }
    assert_mentions(&message, &["of [relax]", "relax.time", "limits.max_steps"]);
    // 1000 s, about 1e7 steps: still refused; the control, 0.1 s, is counted and accepted.
    rejected(&format!("{BASE}\n[relax]\ntime = 1000.0\n"));
    let scene = accepted(&format!("{BASE}\n[relax]\ntime = 0.1\n"));
    let estimate = scene.estimate();
    let expected = (0.1 / estimate.initial_dt).ceil();
    assert_eq!(estimate.relax_steps, expected, "{estimate:?}");
}

/// D5: `max_iterations = 4294967295` with a tolerance of 1e-300 made one step never end, and
/// `min_iterations = 200, max_iterations = 10` was silently clamped. Both are refused, with
/// the bound in the message; the control at the bound is accepted.
#[test]
fn iteration_caps_are_bounded_and_min_above_max_is_refused() {
    let implicit = |solve: &str| {
        edit(
            BASE,
            "kernel_set = \"muller\"",
            &format!("kernel_set = \"muller\"\nsolver = \"iisph\"\npressure_solve = {{ {solve} }}"),
        )
    };
    for solve in [
        "density_tolerance = 1e-300, max_iterations = 4294967295, on_non_convergence = \"warn\"",
        "max_divergence_iterations = 10001",
    ] {
        let (error, message) = rejected(&implicit(solve));
        assert!(matches!(
            error,
            SceneError::Param(ParamError::ImplicitSolver { .. })
        ));
        assert_mentions(
            &message,
            &[&MAX_SOLVE_ITERATIONS.to_string(), "max_iterations"],
        );
    }
    let (_, message) = rejected(&implicit("min_iterations = 200, max_iterations = 10"));
    assert_mentions(&message, &["min_iterations <= max_iterations"]);
    accepted(&implicit(&format!(
        "max_iterations = {MAX_SOLVE_ITERATIONS}, min_iterations = {MAX_SOLVE_ITERATIONS}"
    )));
}

/// D5: the estimate counts the solves' iterations at their caps, against
/// `limits.max_solve_iterations`.
#[test]
fn solve_iterations_at_the_caps_count_against_their_limit() {
    let text = edit(
        BASE,
        "kernel_set = \"muller\"",
        "kernel_set = \"muller\"\nsolver = \"dfsph\"\npressure_solve = { max_iterations = 10000, max_divergence_iterations = 10000 }",
    );
    let scene = accepted(&text);
    let estimate = scene.estimate();
    assert_eq!(estimate.solve_iterations, 20_000.0 * estimate.steps);
    let limited = format!(
        "{text}\n[limits]\nmax_solve_iterations = {}\n",
        estimate.solve_iterations - 1.0
    );
    let (error, message) = rejected(&limited);
    assert!(matches!(error, SceneError::TooLarge { .. }), "{error:?}");
    assert_mentions(&message, &["limits.max_solve_iterations", "max_iterations"]);
    // The control: WCSPH has no solve to count.
    assert_eq!(accepted(BASE).estimate().solve_iterations, 0.0);
}

/// `count` probes named `p0`, `p1`, ..., every one inside BASE's tank.
fn probes(count: usize) -> String {
    let mut text = String::with_capacity(count * 40);
    for k in 0..count {
        text.push_str(&format!(
            "[[probes]]\nname = \"p{k}\"\nposition = [1.6, {}]\n",
            (k % 100) as f64 / 100.0
        ));
    }
    text
}

/// D6: validating probe names was quadratic (100k probes took 28 s, 1M did not finish in a
/// minute). A list above MAX_PROBES (100k here) is refused for its count; one at the limit is checked
/// with a hash map, and a late duplicate is still found, naming both places.
#[test]
fn probe_lists_are_bounded_and_checked_in_linear_time() {
    let (error, _) = rejected(&format!("{BASE}{}", probes(100_000)));
    match error {
        SceneError::Probe(ProbeError::TooMany { count }) => assert_eq!(count, 100_000),
        other => panic!("expected TooMany, got {other:?}"),
    }
    let scene = accepted(&format!("{BASE}{}", probes(MAX_PROBES)));
    assert_eq!(scene.probes.len(), MAX_PROBES);
    let duplicate = format!(
        "{BASE}{}[[probes]]\nname = \"p17\"\nposition = [1.6, 0.5]\n",
        probes(MAX_PROBES - 1)
    );
    match rejected(&duplicate).0 {
        SceneError::Probe(ProbeError::DuplicateName { index, first, .. }) => {
            assert_eq!((index, first), (MAX_PROBES - 1, 17));
        }
        other => panic!("expected DuplicateName, got {other:?}"),
    }
}

/// D7: a 52 MB probe name was accepted and written on every row (2.65 GB in 0.05 s). Names
/// are bounded; the probe output is in the estimate, against `limits.max_output_bytes`.
#[test]
fn probe_names_and_output_are_bounded() {
    let name = "n".repeat(MAX_PROBE_NAME_BYTES + 1);
    let long = format!("{BASE}[[probes]]\nname = \"{name}\"\nposition = [1.6, 0.1]\n");
    let (error, message) = rejected(&long);
    assert!(
        matches!(error, SceneError::Probe(ProbeError::LongName { .. })),
        "{error:?}"
    );
    assert!(
        message.len() < 400,
        "the name is not echoed whole: {message}"
    );
    let fits = "n".repeat(MAX_PROBE_NAME_BYTES);
    let top = edit(BASE, "dim = 2", "dim = 2\nprobe_interval = 1e-9");
    let scene = accepted(&format!(
        "{top}\n[[probes]]\nname = \"{fits}\"\nposition = [1.6, 0.1]\n"
    ));
    // At most one sample a step, however small the interval: (steps + 1) rows.
    let estimate = scene.estimate();
    let row = MAX_PROBE_NAME_BYTES as f64 + 8.0 * 25.0;
    let frames = (50.0f64).min(estimate.steps) + 1.0;
    let expected = frames * estimate.particles() * 92.0 + (estimate.steps + 1.0) * row;
    assert_eq!(estimate.output_bytes, expected, "{estimate:?}");
    let limited = format!("{BASE}[limits]\nmax_output_bytes = 1e3\n");
    let (error, message) = rejected(&limited);
    assert!(matches!(error, SceneError::TooLarge { .. }), "{error:?}");
    assert_mentions(&message, &["limits.max_output_bytes"]);
}

/// A column at rest with one more fluid particle in the air beside the tank's left wall
/// (x = -0.036 m: more than h from the wall particles, which end at x = -0.02 m, and inside
/// the domain, which ends at -0.04 m): it falls freely, outside the tank, for ever.
fn column_and_a_stray_particle() -> (Scene, sph_core::Particles<DVec2>, u32) {
    let scene = accepted(
        r#"
dim = 2
spacing = 0.01
end_time = 1.5
[geometry]
kind = "column"
width = [0.1]
height = 0.1
[params]
h = 0.02
rho0 = 1000.0
sound_speed = 20.0
kernel_set = "wendland-c2"
gravity = 9.81
viscosity = { kind = "artificial", alpha = 0.1, beta = 0.0 }
time_step = { kind = "adaptive", max_dt = 1e-3 }
"#,
    );
    let mut particles = scene.build::<DVec2>().unwrap();
    let id = particles.len() as u32;
    let mass = scene.mass_value::<DVec2>();
    particles.push(
        Kind::Fluid,
        DVec2::new(-0.036, 0.05),
        DVec2::ZERO,
        mass,
        1000.0,
    );
    (scene, particles, id)
}

/// D9: a spray particle that left the tank fell until it passed `max_speed`, and the run
/// ended as a "blow-up" with advice that could not help, naming the array index. With the
/// scene's domain, the particle is taken out when it leaves and the run goes on; the
/// control, without a domain, is the old blow-up, which now names the particle's id and
/// prints the speed and the limit with digits enough to tell them apart.
#[test]
fn a_particle_that_leaves_the_tank_is_excluded_not_a_blow_up() {
    let (scene, start, stray) = column_and_a_stray_particle();
    let params = scene.run_params();
    let domain = scene.domain().expect("a tank has a domain");
    // Walls of ceil(h/dx) = 2 layers, then h: the domain ends 0.04 m outside the tank.
    assert_eq!((domain.min[0], domain.min[1]), (-0.04, -0.04));
    // Above the tank (0.125 m) the rise of a particle at max_speed = 6 sqrt(2 g H): 36 H.
    let rise = 36.0 * 0.1;
    assert!((domain.max[1] - (0.125 + rise)).abs() < 1e-12, "{domain:?}");
    let run = |solver: &mut Solver<DVec2>, particles: &mut sph_core::Particles<DVec2>| {
        while solver.time() < scene.end_time {
            solver.step(particles, &params)?;
        }
        Ok::<(), StepError>(())
    };

    let mut particles = start.clone();
    let mut solver = Solver::new(&params).unwrap().with_domain(domain);
    run(&mut solver, &mut particles).unwrap();
    assert_eq!(solver.excluded(), 1);
    assert_eq!(particles.len(), start.len() - 1);
    assert!(!particles.id.contains(&stray), "the stray particle is gone");
    let mut ids = particles.id.clone();
    ids.sort_unstable();
    assert_eq!(ids, (0..stray).collect::<Vec<_>>(), "every other id kept");
    assert!(
        (0..particles.len()).all(|i| domain.contains(particles.position[i])),
        "nothing left outside"
    );

    let mut particles = start.clone();
    let mut solver = Solver::new(&params).unwrap();
    let error = run(&mut solver, &mut particles).unwrap_err();
    let StepError::BlowUp {
        id,
        particle,
        quantity: BlowUpQuantity::Speed { speed, limit },
        ..
    } = &error
    else {
        panic!("expected the free fall to pass max_speed: {error:?}")
    };
    assert_eq!(*id, stray);
    assert_eq!(particles.id[*particle], stray);
    let message = error.to_string();
    assert!(
        message.contains(&format!("particle id {stray} (index {particle})")),
        "{message}"
    );
    let printed: Vec<&str> = message
        .split(" m/s")
        .filter_map(|part| part.rsplit(' ').next())
        .take(2)
        .collect();
    assert!(
        speed > limit && printed[0] != printed[1],
        "{printed:?} in {message}"
    );
}

/// D9: a run that loses more than `max_excluded_fraction` of its fluid stops with an error
/// that says so; the limit 0 makes the stray particle of the test above that run.
#[test]
fn losing_more_than_the_allowed_fraction_stops_the_run() {
    let (scene, mut particles, _) = column_and_a_stray_particle();
    let params = scene.run_params();
    let fluid = particles.fluid_count();
    let domain = Domain {
        max_excluded_fraction: 0.0,
        ..scene.domain().unwrap()
    };
    let mut solver = Solver::new(&params).unwrap().with_domain(domain);
    let error = loop {
        if let Err(error) = solver.step(&mut particles, &params) {
            break error;
        }
        assert!(
            solver.time() < scene.end_time,
            "the run ended without the error"
        );
    };
    match &error {
        StepError::TooManyExcluded {
            excluded,
            fluid: f,
            limit,
            ..
        } => {
            assert_eq!((*excluded, *f, *limit), (1, fluid, 0.0));
        }
        other => panic!("expected TooManyExcluded, got {other:?}"),
    }
    assert_mentions(
        &error.to_string(),
        &["1 of the 101 fluid particles", "max_excluded_fraction"],
    );
}

/// A runaway that leaves the domain is a blow-up, not an exclusion: a particle faster than
/// `max_speed` is never excluded.
#[test]
fn a_runaway_that_leaves_the_domain_is_still_a_blow_up() {
    let (scene, mut particles, stray) = column_and_a_stray_particle();
    let params = scene.run_params();
    let last = particles.len() - 1;
    // 0.1 mm inside the domain's face, leaving at twice the speed limit.
    particles.position[last] = DVec2::new(-0.0399, 0.05);
    particles.velocity[last] = DVec2::new(-2.0 * params.speed_limit(), 0.0);
    let mut solver = Solver::new(&params)
        .unwrap()
        .with_domain(scene.domain().unwrap());
    match solver.step(&mut particles, &params) {
        Err(StepError::BlowUp { id, .. }) => assert_eq!(id, stray),
        other => panic!("expected a blow-up, got {other:?}"),
    }
    assert_eq!(solver.excluded(), 0);
}

/// `[domain]` is validated: corners of D finite numbers, min below max, a fraction in
/// [0, 1], a blob's given whole, and the fluid inside it.
#[test]
fn a_domain_table_is_validated() {
    for (table, expected) in [
        ("min = [0.0]", "give 2 finite coordinates"),
        ("max = [1.0, nan]", "give 2 finite coordinates"),
        ("max_excluded_fraction = 1.5", "from 0 to 1"),
        ("min = [-0.1, -0.1]\nmax = [0.2, 2.0]", "outside the domain"),
        ("min = [3.0, -1.0]\nmax = [2.0, 2.0]", "is not below max[0]"),
    ] {
        let (error, message) = rejected(&format!("{BASE}[domain]\n{table}\n"));
        assert!(matches!(error, SceneError::Domain(_)), "{error:?}");
        assert_mentions(&message, &[expected]);
    }
    let scene = accepted(&format!(
        "{BASE}[domain]\nmin = [-1.0, -1.0]\nmax = [3.0, 4.0]\nmax_excluded_fraction = 0.5\n"
    ));
    assert_eq!(
        scene.domain(),
        Some(Domain::new([-1.0, -1.0, 0.0], [3.0, 4.0, 0.0], 0.5))
    );
    let particles = scene.build::<DVec2>().unwrap();
    let domain = scene.domain().unwrap();
    assert!(particles.position.iter().all(|&x| domain.contains(x)));
}
