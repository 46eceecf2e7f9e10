//! Bit-identical results for any number of threads (with the cell reordering in the loop; WCSPH
//! and the implicit solvers), blow-up detection with a stable control, and the typed error of
//! a fixed dt above the bound.

use sph_core::Space;
use sph_core::glam::{DVec2, DVec3};
use sph_core::neighbours::NeighbourGrid;
use sph_core::{
    BlowUpHint, BlowUpQuantity, Integrator, Kind, ParamError, Particles, PermuteScratch, Scene,
    SceneError, Solver, StepError, TimeStep, Vector,
};

/// A small 2D dam break with walls: 15 x 15 fluid particles in a 30 x 20 tank, h = 2 dx.
/// CFL bound at rest: 0.2 h/c = 4e-4 s.
const DAM_2D: &str = r#"
dim = 2
spacing = 0.02
end_time = 1.0
[geometry]
kind = "dam-break"
fluid = [0.3, 0.3]
tank = [0.6, 0.4]
[params]
h = 0.04
rho0 = 1000.0
sound_speed = 20.0
kernel_set = "muller"
eos = { kind = "linear-clamped" }
gravity = 9.81
time_step = { kind = "adaptive", max_dt = 1e-3 }
reorder_interval = 5
"#;

/// A small spinning 3D blob with random velocities, no walls, leapfrog.
const BLOB_3D: &str = r#"
dim = 3
spacing = 0.02
end_time = 1.0
[geometry]
kind = "blob"
radius = 0.08
spin = 3.0
random_velocity = 0.2
seed = 11
[params]
h = 0.04
rho0 = 1000.0
sound_speed = 10.0
kernel_set = "wendland-c2"
pressure_form = "pressure-sum"
viscosity = { kind = "muller", mu = 0.5 }
eos = { kind = "tait", gamma = 7.0 }
gravity = 0.0
integrator = "leapfrog"
time_step = { kind = "adaptive", max_dt = 1e-3 }
reorder_interval = 5
"#;

const CFL_BOUND_2D: f64 = 0.2 * 0.04 / 20.0;

fn scene(text: &str) -> Scene {
    Scene::from_toml_str(text).unwrap_or_else(|e| panic!("{e}\n{text}"))
}

/// The scene after `steps` steps, inside a rayon pool of `threads` threads.
fn run<V: Space>(scene: &Scene, steps: u64, threads: usize) -> Particles<V> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| {
        let mut particles = reversed(scene.build::<V>().unwrap());
        let mut solver = Solver::<V>::new(&scene.params).unwrap();
        for step in 1..=steps {
            solver
                .step(&mut particles, &scene.params)
                .unwrap_or_else(|e| panic!("{threads} threads, step {step}: {e}"));
        }
        particles
    })
}

/// The particles in reverse order: far from cell order (in the build's lattice order a cell of
/// h/2 = dx holds one particle, so the build order is almost cell order), so that a run shows
/// whether the reordering ran.
fn reversed<V: Vector>(mut particles: Particles<V>) -> Particles<V> {
    let order: Vec<usize> = (0..particles.len()).rev().collect();
    particles.permute(&order, &mut PermuteScratch::default());
    particles
}

fn bits<V: Vector>(vectors: &[V]) -> Vec<u64> {
    vectors
        .iter()
        .flat_map(|v| v.embed3().to_array())
        .map(f64::to_bits)
        .collect()
}

/// The positions' bits as a sorted list of particles, independent of their order.
fn sorted_bits<V: Vector>(vectors: &[V]) -> Vec<[u64; 3]> {
    let mut all: Vec<[u64; 3]> = vectors
        .iter()
        .map(|v| v.embed3().to_array().map(f64::to_bits))
        .collect();
    all.sort_unstable();
    all
}

/// The first index where `a` and `b` differ, for the message.
fn first_difference(a: &[u64], b: &[u64]) -> Option<usize> {
    a.iter().zip(b).position(|(x, y)| x != y)
}

/// Where `one` and `other` differ in any bit of order, position, velocity, density or
/// pressure, or `None`.
fn bit_difference<V: Vector>(one: &Particles<V>, other: &Particles<V>) -> Option<String> {
    if one.kind != other.kind {
        return Some("the particle order (kinds) differs".to_owned());
    }
    let scalars = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    [
        ("position", bits(&one.position), bits(&other.position)),
        ("velocity", bits(&one.velocity), bits(&other.velocity)),
        ("density", scalars(&one.density), scalars(&other.density)),
        ("pressure", scalars(&one.pressure), scalars(&other.pressure)),
    ]
    .into_iter()
    .find_map(|(name, a, b)| {
        first_difference(&a, &b).map(|k| {
            format!(
                "{name} differs at component {k}: {} vs {}",
                f64::from_bits(a[k]),
                f64::from_bits(b[k])
            )
        })
    })
}

fn assert_bit_identical<V: Vector>(what: &str, one: &Particles<V>, other: &Particles<V>) {
    if let Some(difference) = bit_difference(one, other) {
        panic!("{what}: {difference} (tolerance: none, the passes are in gather form)");
    }
}

/// The fraction of neighbours in memory that the neighbour grid's cell order also keeps as
/// neighbours (`order[k + 1] == order[k] + 1`): 1 right after a reordering, 0 in the reversed
/// build order the runs start from.
fn cell_ordered_fraction<V: Space>(particles: &Particles<V>, h: f64) -> f64 {
    let mut grid = NeighbourGrid::new(h);
    grid.build(&particles.position);
    let order = grid.sort_order();
    let kept = order.windows(2).filter(|w| w[1] == w[0] + 1).count();
    kept as f64 / (order.len() - 1) as f64
}

fn assert_thread_count_does_not_matter<V: Space>(text: &str, steps: u64) {
    let scene = scene(text);
    let serial = run::<V>(&scene, steps, 1);
    let fluid_moved = serial
        .velocity
        .iter()
        .zip(&serial.kind)
        .any(|(v, &k)| k == Kind::Fluid && v.length() > 1e-3);
    assert!(fluid_moved, "{}D: the fluid should move", V::DIM);
    // the reordering ran (its last one in the last step)
    let h = scene.params.h;
    let (built, ran) = (
        cell_ordered_fraction(&reversed(scene.build::<V>().unwrap()), h),
        cell_ordered_fraction(&serial, h),
    );
    assert!(
        built < 0.75 && ran > 0.95,
        "{}D: fraction in cell order {built} as built, {ran} after the run (expected < 0.75 and \
         > 0.95: the reordering runs every 5 steps)",
        V::DIM
    );
    for threads in [2, 3] {
        let parallel = run::<V>(&scene, steps, threads);
        assert_bit_identical(
            &format!("{}D, 1 vs {threads} threads", V::DIM),
            &serial,
            &parallel,
        );
    }
}

#[test]
fn a_2d_dam_break_is_bit_identical_for_any_thread_count() {
    assert_thread_count_does_not_matter::<DVec2>(DAM_2D, 121);
}

#[test]
fn a_3d_blob_is_bit_identical_for_any_thread_count() {
    assert_thread_count_does_not_matter::<DVec3>(BLOB_3D, 61);
}

/// The continuity density options, after the `[params]` table's other keys.
const CONTINUITY: &str =
    "density = \"continuity\"\ndensity_diffusion = { kind = \"fourtakas\", delta = 0.1 }\n";

#[test]
fn continuity_density_is_bit_identical_for_any_thread_count() {
    assert_thread_count_does_not_matter::<DVec2>(&format!("{DAM_2D}{CONTINUITY}"), 121);
    assert_thread_count_does_not_matter::<DVec3>(&format!("{BLOB_3D}{CONTINUITY}"), 61);
}

/// The implicit solvers on the same dam break (appended `[params]` key), to t = 0.1 s: 101
/// steps, every one at the 1 ms max_dt since the CFL bound 0.2 h/v_max stays above it below
/// 8 m/s. IISPH re-sorts at the start of a step, DFSPH after its drift (before its divergence
/// solve), both in the last step, so the run ends in cell order either way.
#[test]
fn the_implicit_solvers_are_bit_identical_for_any_thread_count() {
    for solver in ["iisph", "dfsph"] {
        assert_thread_count_does_not_matter::<DVec2>(
            &format!("{DAM_2D}solver = \"{solver}\"\n"),
            101,
        );
    }
}

/// Control for the tests above: the comparison does see a change of one ulp.
#[test]
fn the_comparison_sees_one_ulp() {
    let scene = scene(DAM_2D);
    let a = run::<DVec2>(&scene, 3, 1);
    let mut b = a.clone();
    let last = b.density.len() - 1;
    b.density[last] = f64::from_bits(b.density[last].to_bits() + 1);
    assert_eq!(bit_difference(&a, &a.clone()), None);
    let found = bit_difference(&a, &b);
    assert!(
        found.as_deref().is_some_and(|d| d.starts_with("density")),
        "a one-ulp density change must be seen, found {found:?}"
    );
}

/// `DAM_2D` with a fixed step `dt` (s), allowed past the bound or not, and walls kept.
fn fixed_dt(dt: f64, allow_unstable: bool) -> Scene {
    let mut scene = scene(DAM_2D);
    scene.params.time_step = TimeStep::Fixed { dt, allow_unstable };
    scene
}

/// Steps `scene` at most `steps` times; the number of steps taken and the first error.
fn run_until_error(scene: &Scene, steps: u64) -> (Particles<DVec2>, Result<u64, StepError>) {
    let mut particles = scene.build::<DVec2>().unwrap();
    let mut solver = Solver::<DVec2>::new(&scene.params).unwrap();
    for _ in 0..steps {
        if let Err(e) = solver.step(&mut particles, &scene.params) {
            return (particles, Err(e));
        }
    }
    (particles, Ok(solver.steps()))
}

#[test]
fn a_step_far_above_the_bound_is_reported_as_a_blow_up() {
    let max_steps = 200;
    let scene = fixed_dt(50.0 * CFL_BOUND_2D, true);
    scene.validate().unwrap();
    let (particles, result) = run_until_error(&scene, max_steps);
    let error = match result {
        Ok(steps) => panic!("dt = 50 x the CFL bound ran {steps} steps without a blow-up"),
        Err(e) => e,
    };
    let message = error.to_string();
    let StepError::BlowUp {
        step,
        time,
        particle,
        id,
        position,
        quantity,
        hint,
    } = error
    else {
        panic!("expected StepError::BlowUp, got {error:?}");
    };
    assert!((1..=max_steps).contains(&step), "step {step}");
    assert!(
        (time - step as f64 * 50.0 * CFL_BOUND_2D).abs() < 1e-9,
        "time {time} after {step} steps of {}",
        50.0 * CFL_BOUND_2D
    );
    assert!(
        particle < particles.len(),
        "particle {particle} of {}",
        particles.len()
    );
    assert_eq!(
        particles.kind[particle],
        Kind::Fluid,
        "particle {particle} must be fluid"
    );
    assert_eq!(particles.id[particle], id, "the id is the named particle's");
    // The named quantity of the named particle is what went wrong.
    let (x, v) = (particles.position[particle], particles.velocity[particle]);
    let limit = scene.params.speed_limit();
    match quantity {
        BlowUpQuantity::NonFinitePosition(c) => assert!(!x.is_finite(), "{x:?}, value {c}"),
        BlowUpQuantity::NonFiniteVelocity(c) => assert!(!v.is_finite(), "{v:?}, value {c}"),
        BlowUpQuantity::NonFiniteDensity(_) => {
            assert!(!particles.density[particle].is_finite())
        }
        BlowUpQuantity::Speed { speed, limit: l } => {
            assert_eq!(speed, v.length(), "reported speed vs the particle's");
            assert_eq!(l, limit, "reported limit");
            assert!(speed > limit, "speed {speed} not above the limit {limit}");
        }
        BlowUpQuantity::MeanDensityError { ratio, mean, limit } => {
            assert_eq!(ratio, particles.density[particle] / scene.params.rho0);
            assert!(mean > limit, "mean density error {mean} not above {limit}");
        }
    }
    let known = x.embed3().to_array();
    assert!(
        matches!(quantity, BlowUpQuantity::NonFinitePosition(_)) || position == known,
        "reported position {position:?}, particle at {known:?}"
    );
    // 50 x the bound: the advice is about dt.
    assert!(
        matches!(hint, BlowUpHint::TimeStepAboveBound { dt, .. } if dt == 50.0 * CFL_BOUND_2D),
        "hint {hint:?}"
    );
    assert!(
        message.contains(&format!("step {step}"))
            && message.contains(&format!("particle id {id} (index {particle})")),
        "the message must name step {step} and particle {id} (index {particle}): {message:?}"
    );
    for part in [quantity.to_string(), hint.to_string()] {
        assert!(
            message.contains(&part),
            "the message must hold {part:?}: {message:?}"
        );
    }
}

#[test]
fn the_same_scene_at_a_stable_step_runs_without_error() {
    // control for the blow-up: the same number of steps at half the bound
    let scene = fixed_dt(0.5 * CFL_BOUND_2D, false);
    let (particles, result) = run_until_error(&scene, 200);
    let steps = result.unwrap_or_else(|e| panic!("dt = 0.5 x the CFL bound: {e}"));
    assert_eq!(steps, 200);
    let max_speed = particles
        .velocity
        .iter()
        .map(|v| v.length())
        .fold(0.0, f64::max);
    assert!(
        max_speed < scene.params.speed_limit(),
        "max speed {max_speed}, limit {}",
        scene.params.speed_limit()
    );
}

#[test]
fn a_fixed_step_above_the_bound_without_allow_unstable_is_refused_before_stepping() {
    let dt = 2.0 * CFL_BOUND_2D;
    let scene = fixed_dt(dt, false);
    // at load and validation time
    let error = scene.validate().unwrap_err();
    assert!(
        matches!(error, SceneError::Param(ParamError::TimeStepTooLarge { dt: d, .. }) if d == dt),
        "Scene::validate: {error:?}"
    );
    let text = scene.to_toml_string();
    assert!(
        matches!(
            Scene::from_toml_str(&text),
            Err(SceneError::Param(ParamError::TimeStepTooLarge { .. }))
        ),
        "Scene::from_toml_str should refuse it"
    );
    // and by the solver
    let error = Solver::<DVec2>::new(&scene.params).unwrap_err();
    match &error {
        ParamError::TimeStepTooLarge {
            dt: d,
            bound,
            limit,
        } => {
            assert_eq!(*d, dt);
            assert!(
                (bound - CFL_BOUND_2D).abs() < 1e-12 * CFL_BOUND_2D,
                "bound {bound}, expected {CFL_BOUND_2D}"
            );
            assert!(limit.starts_with("CFL"), "{limit}");
        }
        other => panic!("Solver::new: expected Params(TimeStepTooLarge), got {other:?}"),
    }
    assert!(error.to_string().contains("allow_unstable"), "{error}");
}

/// A fixed dt just below the bound at rest passes validation, but the CFL bound
/// `lambda h/(c + v_max)` falls as the fluid speeds up: the step that crosses it is refused
/// with `StepError::TimeStepTooLarge`, and the particles are left as they were.
#[test]
fn a_fixed_step_that_becomes_too_large_during_the_run_is_refused_at_that_step() {
    let dt = 0.999 * CFL_BOUND_2D;
    let scene = fixed_dt(dt, false);
    scene.validate().unwrap();
    let mut particles = scene.build::<DVec2>().unwrap();
    let mut solver = Solver::<DVec2>::new(&scene.params).unwrap();
    let mut last = None;
    for _ in 0..500 {
        let before = particles.clone();
        match solver.step(&mut particles, &scene.params) {
            Ok(report) => last = Some(report),
            Err(error) => {
                let message = error.to_string();
                let StepError::TimeStepTooLarge {
                    step, dt: d, bound, ..
                } = error
                else {
                    panic!("expected TimeStepTooLarge, got {error:?}");
                };
                assert_eq!(d, dt);
                assert!(bound < dt, "bound {bound} not below dt {dt}");
                assert!(
                    step > 1,
                    "at rest the step was within the bound; refused at {step}"
                );
                assert_eq!(step, solver.steps() + 1, "the refused step is the next one");
                // (the step may have re-sorted them by cell before refusing)
                assert_eq!(
                    sorted_bits(&particles.position),
                    sorted_bits(&before.position),
                    "a refused step does not move the particles"
                );
                assert!(message.contains(&format!("step {step}")), "{message}");
                assert!(message.contains("allow_unstable"), "{message}");
                return;
            }
        }
    }
    panic!("500 steps at 0.999 x the rest bound ran without error; last {last:?}");
}

#[test]
fn an_adaptive_step_follows_the_bound() {
    // control for the tests above: the adaptive rule never exceeds the bound
    let mut scene = scene(DAM_2D);
    scene.params.integrator = Integrator::Leapfrog;
    let mut particles = scene.build::<DVec2>().unwrap();
    let mut solver = Solver::<DVec2>::new(&scene.params).unwrap();
    for _ in 0..50 {
        let report = solver.step(&mut particles, &scene.params).unwrap();
        let (bound, _) = report.bounds.limit();
        assert!(report.dt <= bound, "dt {} above bound {bound}", report.dt);
    }
}
