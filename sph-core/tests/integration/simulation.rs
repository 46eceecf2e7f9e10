//! `Simulation` and `Run`: a run steps exactly as the solver does by hand, in either
//! dimension; its observers see the start, every step and the end, in order; an observer's
//! error and a step's error stop the run where they happen.

use sph_core::TimeStep;
use sph_core::glam::{DVec2, DVec3};
use sph_core::simulation::{Observer, Run, RunError, RunStatistics, watch};
use sph_core::{Params, Particles, Scene, Simulation, Solver, Space, StepError, StepReport};
use std::convert::Infallible;

/// A small dam break in `dim` dimensions: 8 x 8 (x 4) fluid particles in a 0.32 m tank.
fn dam_break(dim: usize) -> Scene {
    let (fluid, tank) = match dim {
        2 => ("[0.16, 0.16]", "[0.32, 0.24]"),
        _ => ("[0.16, 0.16, 0.08]", "[0.32, 0.24, 0.08]"),
    };
    Scene::from_toml_str(&format!(
        r#"
        dim = {dim}
        spacing = 0.02
        end_time = 0.05
        [geometry]
        kind = "dam-break"
        fluid = {fluid}
        tank = {tank}
        [params]
        h = 0.04
        rho0 = 1000.0
        sound_speed = 20.0
        kernel_set = "wendland-c2"
        gravity = 9.81
        time_step = {{ kind = "adaptive", max_dt = 1e-3 }}
        "#
    ))
    .unwrap_or_else(|e| panic!("{e}"))
}

/// The scene stepped by hand as `simulate` did before `Run` existed: its run parameters, its
/// domain, `Solver::step` to the end time.
fn by_hand<V: Space>(scene: &Scene) -> (Particles<V>, u64) {
    let params = scene.run_params();
    let mut particles = scene.build::<V>().unwrap();
    let mut solver = Solver::<V>::new(&params).unwrap();
    if let Some(domain) = scene.domain() {
        solver = solver.with_domain(domain);
    }
    while solver.time() < scene.end_time {
        solver.step(&mut particles, &params).unwrap();
    }
    (particles, solver.steps())
}

/// Bit for bit: every position of a run through `Run` is that of the loop by hand. Control:
/// the same run with another sound speed (`from_scene_with`) moves the particles elsewhere,
/// so the comparison sees a change of the parameters a run steps with.
fn same_as_by_hand<V: Space>() {
    let scene = dam_break(V::DIM);
    let (expected, steps) = by_hand::<V>(&scene);
    let mut run = Run::<V>::from_scene(&scene).unwrap();
    run.run_until(scene.end_time, &mut ()).unwrap();
    assert_eq!(run.steps(), steps);
    assert_eq!(run.particles().position, expected.position);
    assert_eq!(run.particles().id, expected.id);

    let mut other = scene.run_params();
    other.sound_speed *= 1.1;
    let mut changed = Run::<V>::from_scene_with(&scene, other).unwrap();
    changed.run_until(scene.end_time, &mut ()).unwrap();
    assert_ne!(changed.particles().position, expected.position);
}

#[test]
fn a_run_steps_exactly_as_the_solver_by_hand_in_2d_and_3d() {
    same_as_by_hand::<DVec2>();
    same_as_by_hand::<DVec3>();
}

#[test]
fn a_simulation_takes_its_dimension_from_the_scene() {
    for dim in [2, 3] {
        let scene = dam_break(dim);
        let mut simulation = Simulation::new(&scene).unwrap();
        assert_eq!(simulation.dim(), dim);
        let mut statistics = RunStatistics::default();
        simulation
            .run_until(scene.end_time, &mut statistics)
            .unwrap();
        assert!(simulation.time() >= scene.end_time);
        assert_eq!(statistics.steps, simulation.steps());
        // Its particles are the scene's in its dimension: the 3D ones have a depth.
        let fluid = match dim {
            2 => scene.build::<DVec2>().unwrap().fluid_count(),
            _ => scene.build::<DVec3>().unwrap().fluid_count(),
        };
        assert_eq!(simulation.fluid_count(), fluid);
        let depth = (0..simulation.len()).map(|i| simulation.particle(i).position[2].abs());
        assert_eq!(depth.fold(0.0, f64::max) > 0.0, dim == 3);
    }
}

/// What an observer saw, in order: `S` start, then each step's number, `F` finish.
#[derive(Default)]
struct Log(Vec<String>);

impl<V: Space> Observer<V> for Log {
    type Error = Infallible;

    fn start(&mut self, run: &mut Run<V>) -> Result<(), Infallible> {
        self.0.push(format!("S{}", run.steps()));
        Ok(())
    }

    fn observe(&mut self, run: &mut Run<V>, report: &StepReport) -> Result<(), Infallible> {
        assert_eq!(
            report.step,
            run.steps(),
            "the report is the step just taken"
        );
        self.0.push(report.step.to_string());
        Ok(())
    }

    fn finish(&mut self, run: &mut Run<V>) -> Result<(), Infallible> {
        self.0.push(format!("F{}", run.steps()));
        Ok(())
    }
}

#[test]
fn observers_see_the_start_every_step_and_the_end_in_order() {
    let scene = dam_break(2);
    let mut run = Run::<DVec2>::from_scene(&scene).unwrap();
    let mut log = Log::default();
    run.run_steps(3, &mut log).unwrap();
    assert_eq!(log.0, ["S0", "1", "2", "3", "F3"]);
    // A pair: both see every step, the first before the second.
    let mut pair = (Log::default(), Log::default());
    run.run_steps(2, &mut pair).unwrap();
    assert_eq!(pair.0.0, ["S3", "4", "5", "F5"]);
    assert_eq!(pair.0.0, pair.1.0);
}

#[test]
fn an_observers_error_stops_the_run_at_its_step() {
    let scene = dam_break(2);
    let mut run = Run::<DVec2>::from_scene(&scene).unwrap();
    let mut stop = watch(|run: &mut Run<DVec2>, _: &StepReport| match run.steps() {
        5 => Err("enough"),
        _ => Ok(()),
    });
    let error = run.run_until(scene.end_time, &mut stop).unwrap_err();
    assert_eq!(error, RunError::Observer("enough"));
    assert_eq!(run.steps(), 5);
    // Control: without the stop the same run goes on to its end time.
    run.run_until(scene.end_time, &mut ()).unwrap();
    assert!(run.steps() > 5 && run.time() >= scene.end_time);
}

/// A step's error stops the run and is returned as it is, and the observer is not told the
/// run finished: a fixed step 100 times the CFL bound, with `allow_unstable`, blows up.
#[test]
fn a_step_error_stops_the_run_without_finishing() {
    let scene = dam_break(2);
    let params = Params {
        time_step: TimeStep::Fixed {
            dt: 100.0 * 0.2 * 0.04 / 20.0,
            allow_unstable: true,
        },
        ..scene.run_params()
    };
    let mut run = Run::<DVec2>::from_scene_with(&scene, params).unwrap();
    let mut log = Log::default();
    let error = run.run_until(scene.end_time, &mut log).unwrap_err();
    assert!(
        matches!(error, RunError::Step(StepError::BlowUp { .. })),
        "{error}"
    );
    assert_eq!(log.0.first().map(String::as_str), Some("S0"));
    assert!(
        log.0.iter().all(|entry| !entry.starts_with('F')),
        "{:?}",
        log.0
    );
}

/// `particles_mut` marks the solver's forces stale: a leapfrog run whose velocities are
/// changed between steps then steps as a fresh solver does from the changed state. Control: a
/// solver by hand that is not told of the change steps with the stored forces of the old
/// velocities (the artificial viscosity depends on them), and ends elsewhere.
#[test]
fn changing_the_particles_invalidates_the_stored_forces() {
    let scene = dam_break(2);
    let params = Params {
        integrator: sph_core::Integrator::Leapfrog,
        reorder_interval: 0,
        ..scene.run_params()
    };
    let halve = |p: &mut Particles<DVec2>| p.velocity.iter_mut().for_each(|v| *v *= 0.5);
    let mut run = Run::<DVec2>::new(scene.build().unwrap(), params).unwrap();
    run.run_steps(3, &mut ()).unwrap();
    halve(run.particles_mut());
    let mut fresh = run.particles().clone();
    run.run_steps(1, &mut ()).unwrap();
    let mut solver = Solver::<DVec2>::new(&params).unwrap();
    solver.step(&mut fresh, &params).unwrap();
    assert_eq!(run.particles().position, fresh.position);

    let mut stale = scene.build::<DVec2>().unwrap();
    let mut solver = Solver::<DVec2>::new(&params).unwrap();
    for _ in 0..3 {
        solver.step(&mut stale, &params).unwrap();
    }
    halve(&mut stale);
    solver.step(&mut stale, &params).unwrap();
    assert_ne!(stale.position, fresh.position);
}
