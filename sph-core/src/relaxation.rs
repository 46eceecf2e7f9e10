//! The relaxation phase: a scene's `[relax]` table, run before the run proper.
//!
//! A scene starts on the ideal lattice at rest density. Under gravity that is not its
//! equilibrium: the column compresses (by `g H / c^2` of its height at sound speed c) and,
//! with nothing but the scheme's viscosity to stop it, rings at its acoustic modes for many
//! crossing times. The relaxation phase damps that ringing before the run proper starts:
//! after every step the fluid velocities are scaled by `exp(-gamma dt)`.
//!
//! The default rate is `gamma = pi c / H` ([`Relaxation::rate`]), twice the angular frequency
//! `omega = pi c / (2 H)` of the column's slowest acoustic mode (a quarter wave: closed bottom,
//! free top). That damps the slowest mode critically and every faster one at least at the rate
//! omega: the kinetic energy falls by about `e^-pi` per acoustic crossing time H/c. The default
//! length is [`DEFAULT_RELAX_CROSSINGS`] crossings, after which the slowest mode's energy is
//! `e^-7 pi` (2.8e-10) of its start. Damping scales every velocity by the same factor, so it
//! changes the way to the equilibrium, not the equilibrium itself (there are no forces that
//! depend on the velocity in a state at rest).
//!
//! A dam break's block has no gate: released, it would collapse during the relaxation. While
//! it relaxes it is held at its initial extent by a reflecting box (restitution 0) on its
//! open side, the gate of the experiment, which is lifted when the run proper starts.
//!
//! ```
//! use sph_core::{Scene, Solver, glam::DVec2};
//! let scene = Scene::from_toml_str(r#"
//!     dim = 2
//!     spacing = 0.02
//!     end_time = 0.01
//!     [geometry]
//!     kind = "column"
//!     width = [0.2]
//!     height = 0.4
//!     [params]
//!     h = 0.04
//!     rho0 = 1000.0
//!     sound_speed = 20.0
//!     kernel_set = "wendland-c2"
//!     time_step = { kind = "adaptive", max_dt = 1e-3 }
//!     [relax]
//!     time = 0.1
//! "#)?;
//! let mut particles = scene.build::<DVec2>()?;
//! let params = scene.run_params();
//! let mut solver = Solver::new(&params)?;
//! let phase = scene.relaxation().expect("the scene has a [relax] table");
//! let pi_c_over_h = std::f64::consts::PI * 20.0 / 0.4;
//! assert!((phase.rate - pi_c_over_h).abs() < 1e-12 * pi_c_over_h); // pi c / H, to round-off
//! let report = phase.run(&mut solver, &mut particles, |_, _| {})?;
//! assert!(report.time >= 0.1 && report.final_kinetic_energy < report.peak_kinetic_energy);
//! assert_eq!(solver.time(), 0.0); // the run proper starts its clock at zero
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use crate::{Geometry, Kind, Params, Particles, ReflectingBox, Scene, Solver, StepError};
use crate::{StepReport, Vector};
use serde::{Deserialize, Serialize};

/// The default length of a relaxation, in acoustic crossing times `H / c` of the fluid's
/// height H: the slowest mode's energy falls to `e^-7 pi` of its start (see the module
/// documentation).
pub const DEFAULT_RELAX_CROSSINGS: f64 = 7.0;

/// A scene's `[relax]` table: both fields are optional.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Relaxation {
    /// Length of the phase (s); default [`DEFAULT_RELAX_CROSSINGS`] times `H / c`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub time: Option<f64>,
    /// Damping rate gamma (1/s): velocities are scaled by `exp(-gamma dt)` after every step;
    /// default `pi c / H`, critical for the column's slowest acoustic mode.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub damping: Option<f64>,
}

/// A relaxation resolved for its scene: how long, how fast, and with which parameters (the
/// run's, plus a dam break's gate).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RelaxPhase {
    /// Length (s).
    pub time: f64,
    /// Damping rate gamma (1/s).
    pub rate: f64,
    /// The parameters of the phase's steps.
    pub params: Params,
}

/// What a relaxation did, for the run summary.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RelaxReport {
    /// Steps taken.
    pub steps: u64,
    /// Time relaxed (s): the first step end at or after the phase's length.
    pub time: f64,
    /// The largest fluid kinetic energy after any step of the phase (J; J/m in 2D).
    pub peak_kinetic_energy: f64,
    /// The fluid kinetic energy at the end of the phase (J; J/m in 2D).
    pub final_kinetic_energy: f64,
}

impl Relaxation {
    /// The acoustic crossing time `H / c` of `scene` (s).
    fn crossing_time(scene: &Scene) -> f64 {
        scene.geometry.fluid_height() / scene.params.sound_speed
    }

    /// The phase's length in `scene` (s).
    pub fn duration(&self, scene: &Scene) -> f64 {
        self.time
            .unwrap_or(DEFAULT_RELAX_CROSSINGS * Self::crossing_time(scene))
    }

    /// The damping rate gamma in `scene` (1/s): `damping`, or `pi c / H`.
    pub fn rate(&self, scene: &Scene) -> f64 {
        self.damping
            .unwrap_or(std::f64::consts::PI / Self::crossing_time(scene))
    }

    /// The table's values checked: a positive time, a non-negative rate, both finite.
    pub fn validate(&self) -> Result<(), (&'static str, f64, &'static str)> {
        if let Some(t) = self.time
            && !(t.is_finite() && t > 0.0)
        {
            return Err(("relax.time", t, "use a positive time in seconds"));
        }
        if let Some(g) = self.damping
            && !(g.is_finite() && g >= 0.0)
        {
            return Err((
                "relax.damping",
                g,
                "use a rate of zero or more, in 1/s (default pi c / H)",
            ));
        }
        Ok(())
    }
}

impl RelaxPhase {
    /// The phase for `scene` as the table `relaxation` asks, with the scene's run parameters
    /// (`Scene::run_params`) and, for a dam break, the gate: a reflecting box with restitution
    /// 0 whose face `x = fluid[0]` holds the block (its other faces lie outside the tank).
    pub fn new(scene: &Scene, relaxation: &Relaxation) -> Self {
        let mut params = scene.run_params();
        if let Geometry::DamBreak(d) = &scene.geometry {
            let outside = 10.0 * scene.params.h;
            let mut max = [0.0; 3];
            for (axis, m) in max.iter_mut().enumerate().take(scene.dim) {
                *m = if axis == 0 {
                    d.fluid[0]
                } else {
                    d.tank[axis] + outside
                };
            }
            params.reflecting_box = Some(ReflectingBox {
                min: [-outside; 3],
                max,
                restitution: 0.0,
            });
        }
        Self {
            time: relaxation.duration(scene),
            rate: relaxation.rate(scene),
            params,
        }
    }

    /// Steps `particles` with damping until the solver's clock reaches the phase's length,
    /// calling `on_step` after each step (before the damping), then restarts the solver's
    /// clock at zero for the run proper.
    pub fn run<V: Vector>(
        &self,
        solver: &mut Solver<V>,
        particles: &mut Particles<V>,
        mut on_step: impl FnMut(&Particles<V>, &StepReport),
    ) -> Result<RelaxReport, StepError> {
        let mut report = RelaxReport {
            steps: 0,
            time: 0.0,
            peak_kinetic_energy: 0.0,
            final_kinetic_energy: 0.0,
        };
        while solver.time() < self.time {
            let step = solver.step(particles, &self.params)?;
            on_step(particles, &step);
            damp(particles, self.rate, step.dt);
            solver.invalidate();
            let kinetic = fluid_kinetic_energy(particles);
            report.peak_kinetic_energy = report.peak_kinetic_energy.max(kinetic);
            report.final_kinetic_energy = kinetic;
            report.steps = step.step;
            report.time = step.time;
        }
        solver.restart_clock();
        Ok(report)
    }
}

/// Scales every fluid velocity by `exp(-rate dt)`.
pub fn damp<V: Vector>(particles: &mut Particles<V>, rate: f64, dt: f64) {
    let factor = (-rate * dt).exp();
    for (v, kind) in particles.velocity.iter_mut().zip(&particles.kind) {
        if *kind == Kind::Fluid {
            *v *= factor;
        }
    }
}

/// The fluid's kinetic energy `sum m v^2 / 2` (J; J/m in 2D).
pub fn fluid_kinetic_energy<V: Vector>(particles: &Particles<V>) -> f64 {
    (0..particles.len())
        .filter(|&i| particles.kind[i] == Kind::Fluid)
        .map(|i| 0.5 * particles.mass[i] * particles.velocity[i].length_squared())
        .sum()
}
