//! The relaxation phase (`[relax]`): it damps a lattice column's kinetic energy, does not move
//! its equilibrium, holds a dam break behind a gate, and its table is validated.

use sph_core::glam::DVec2;
use sph_core::relaxation::{RelaxReport, Relaxation};
use sph_core::simulation::Run;
use sph_core::survival::calibration::{Settled, SettlingOptions, settle};
use sph_core::{Kind, Params, Particles, Scene, SceneError, Solver, Viscosity};
use std::f64::consts::PI;

/// A 2D column of H = 0.16 m, 8 x 16 particles (dx = 0.01 m, h = 2 dx), Wendland C2, form A,
/// artificial viscosity alpha = 0.02, c = 10 sqrt(g H) = 12.5 m/s: the acoustic crossing time
/// H/c is 0.0128 s.
fn column(relax: &str) -> Scene {
    Scene::from_toml_str(&COLUMN.replace("{relax}", relax)).unwrap_or_else(|e| panic!("{e}"))
}

/// The column's scene text, with `{relax}` where a `[relax]` table goes.
pub(super) const COLUMN: &str = r#"
dim = 2
spacing = 0.01
end_time = 0.2
[geometry]
kind = "column"
width = [0.08]
height = 0.16
[params]
h = 0.02
rho0 = 1000.0
sound_speed = 12.53
kernel_set = "wendland-c2"
viscosity = { kind = "artificial", alpha = 0.02, beta = 0.0 }
time_step = { kind = "adaptive", max_dt = 1e-3 }
{relax}
"#;

const CROSSING: f64 = 0.16 / 12.53;

/// Relaxes `scene` (its `[relax]` table) and returns the report.
fn relaxed(scene: &Scene) -> (RelaxReport, Particles<DVec2>) {
    let mut run = Run::<DVec2>::from_scene(scene).unwrap();
    let report = run.relax(&mut ()).unwrap().expect("the scene relaxes");
    (report, run.into_particles())
}

#[test]
fn relaxation_damps_a_lattice_column_and_no_damping_does_not() {
    let ratio = |r: &RelaxReport| r.final_kinetic_energy / r.peak_kinetic_energy;
    // The default rate pi c / H damps the slowest acoustic mode critically: its energy falls
    // by e^-pi per crossing H/c, so after the peak (within the first crossing) and 7 crossings
    // in all it is below e^-6 pi = 6.5e-9 of the peak. What remains is the particles'
    // rearrangement off the square lattice (measured 3.1e-4 of the peak). The bound e^-2 pi
    // (1.9e-3, two crossings' worth of critical damping) fails a damping that is applied once
    // per run instead of per step, or with dt left out; undamped (the control) the energy at
    // the end is about half the peak (measured 0.56).
    let bound = (-2.0 * PI).exp();
    let (damped, _) = relaxed(&column("[relax]"));
    assert!(damped.time >= 7.0 * CROSSING && damped.time < 7.0 * CROSSING + 1e-3);
    assert!(ratio(&damped) < bound, "damped: {:.3e}", ratio(&damped));
    let (undamped, _) = relaxed(&column("[relax]\ndamping = 0.0"));
    assert!(
        ratio(&undamped) > bound,
        "undamped: {:.3e}",
        ratio(&undamped)
    );
}

#[test]
fn relaxation_does_not_move_the_equilibrium() {
    // alpha = 0.1: enough viscosity for the undamped column to settle by itself within 60
    // crossings (at alpha = 0.02 this 8 x 16 column never does: it throws particles out).
    let base = column("");
    let scene = Scene {
        params: Params {
            viscosity: Viscosity::Artificial {
                alpha: 0.1,
                beta: 0.0,
            },
            ..base.params
        },
        ..base
    };
    let mass = scene.mass_value::<DVec2>();
    let window = SettlingOptions {
        window_crossings: 8.0,
        ..SettlingOptions::default()
    };
    let relaxed = settle(&scene, mass, &window).unwrap();
    let undamped = SettlingOptions {
        relax_damping: Some(0.0),
        gap_crossings: 60.0,
        ..window
    };
    let unrelaxed = settle(&scene, mass, &undamped).unwrap();
    // Both hold the column's compression, a mean density g H / (2 c^2) = 0.5 % above rho0
    // (set by the weight above each particle, not by the mass). The tolerance is a tenth of
    // it: a relaxation that moved the equilibrium by a sizeable part of what it is there to
    // reach would fail (measured: 2.8e-5, 0.6 % of it). The control, the same relaxed column
    // at 0.9 c (an equilibrium compressed 1.23 times as much), differs by about 1.2e-3.
    let compression = 9.81 * 0.16 / (2.0 * 12.53 * 12.53);
    let tolerance = 0.1 * compression;
    let difference = |a: &Settled, b: &Settled| (a.mean_density_ratio - b.mean_density_ratio).abs();
    assert!(
        difference(&relaxed, &unrelaxed) < tolerance,
        "{relaxed:?}\n{unrelaxed:?}"
    );
    let slower = Scene {
        params: Params {
            sound_speed: 0.9 * scene.params.sound_speed,
            ..scene.params
        },
        ..scene.clone()
    };
    let softer = settle(&slower, mass, &window).unwrap();
    assert!(difference(&relaxed, &softer) > tolerance, "{softer:?}");
    // The surface: within a quarter spacing (the top layer's lattice scale; measured 0.11 dx,
    // the unrelaxed column having packed a little closer).
    assert!((relaxed.settled_height - unrelaxed.settled_height).abs() < 0.25 * 0.01);
}

#[test]
fn a_dam_break_relaxes_behind_a_gate_that_is_lifted_for_the_run() {
    let scene = Scene::from_toml_str(
        r#"
dim = 2
spacing = 0.01
end_time = 0.1
[geometry]
kind = "dam-break"
fluid = [0.08, 0.16]
tank = [0.32, 0.2]
[params]
h = 0.02
rho0 = 1000.0
sound_speed = 12.53
kernel_set = "wendland-c2"
eos = { kind = "linear-clamped" }
viscosity = { kind = "artificial", alpha = 0.02, beta = 0.0 }
time_step = { kind = "adaptive", max_dt = 1e-3 }
[relax]
time = 0.1
"#,
    )
    .unwrap();
    let front = |p: &Particles<DVec2>| {
        (0..p.len())
            .filter(|&i| p.kind[i] == Kind::Fluid)
            .map(|i| p.position[i].x)
            .fold(f64::NEG_INFINITY, f64::max)
    };
    // The gate (a reflecting box face at x = 0.08) holds the block for the 0.1 s relaxation.
    let (_, mut particles) = relaxed(&scene);
    assert!(front(&particles) <= 0.08, "front {}", front(&particles));
    // Control: the same 0.1 s without the relaxation's gate, the block collapses (the front
    // moves by about sqrt(2 g H) t = 0.18 m); and so it does in the run proper.
    let params = scene.run_params();
    let run = |particles: &mut Particles<DVec2>| {
        let mut solver = Solver::new(&params).unwrap();
        while solver.time() < 0.1 {
            solver.step(particles, &params).unwrap();
        }
    };
    let mut ungated = scene.build::<DVec2>().unwrap();
    run(&mut ungated);
    assert!(front(&ungated) > 0.08 + 0.02, "front {}", front(&ungated));
    run(&mut particles);
    assert!(
        front(&particles) > 0.08 + 0.02,
        "front {}",
        front(&particles)
    );
}

#[test]
fn the_relax_table_is_validated() {
    for (table, field) in [
        ("[relax]\ntime = -1.0", "relax.time"),
        ("[relax]\ntime = nan", "relax.time"),
        ("[relax]\ndamping = -0.5", "relax.damping"),
        ("[relax]\ndamping = inf", "relax.damping"),
    ] {
        let text = COLUMN.replace("{relax}", table);
        match Scene::from_toml_str(&text) {
            Err(error @ SceneError::Field { .. }) => {
                assert!(error.to_string().contains(field), "{error}")
            }
            other => panic!("{table}: expected a field error, got {other:?}"),
        }
    }
    let unknown = Scene::from_toml_str(&COLUMN.replace("{relax}", "[relax]\nrate = 1.0"));
    assert!(
        matches!(unknown, Err(SceneError::Parse { .. })),
        "{unknown:?}"
    );
    // Control: the valid table, and its round trip through TOML.
    let scene = Scene::from_toml_str(&COLUMN.replace("{relax}", "[relax]\ntime = 0.5")).unwrap();
    assert_eq!(
        scene.relax,
        Some(Relaxation {
            time: Some(0.5),
            damping: None
        })
    );
    assert_eq!(
        Scene::from_toml_str(&scene.to_toml_string()).unwrap(),
        scene
    );
}
