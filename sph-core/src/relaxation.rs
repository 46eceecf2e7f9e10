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
//! use sph_core::{Scene, Simulation};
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
//! let phase = scene.relaxation().expect("the scene has a [relax] table");
//! let pi_c_over_h = std::f64::consts::PI * 20.0 / 0.4;
//! assert!((phase.rate - pi_c_over_h).abs() < 1e-12 * pi_c_over_h); // pi c / H, to round-off
//! let mut simulation = Simulation::new(&scene)?;
//! let report = simulation.relax()?.expect("the run relaxes first");
//! assert!(report.time >= 0.1 && report.final_kinetic_energy < report.peak_kinetic_energy);
//! assert_eq!(simulation.time(), 0.0); // the run proper starts its clock at zero
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use crate::{Kind, Params, Particles, ReflectingBox, Vector};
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

/// A relaxation resolved for its scene ([`crate::Scene::relaxation`]): how long, how fast,
/// and a dam break's gate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RelaxPhase {
    /// Length (s).
    pub time: f64,
    /// Damping rate gamma (1/s).
    pub rate: f64,
    /// The reflecting box that holds a dam break's block during the phase (restitution 0,
    /// its face `x = fluid[0]` the experiment's gate): it replaces the run's own box while
    /// the phase lasts.
    pub gate: Option<ReflectingBox>,
}

impl RelaxPhase {
    /// The parameters of the phase's steps: the run's `params`, with the gate (if any) in
    /// place of their reflecting box.
    pub fn params(&self, params: &Params) -> Params {
        Params {
            reflecting_box: self.gate.or(params.reflecting_box),
            ..*params
        }
    }
}

/// What a relaxation did, for the run summary.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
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
    /// The phase's length (s) for a fluid of acoustic crossing time `crossing` = `H / c`.
    pub fn duration(&self, crossing: f64) -> f64 {
        self.time.unwrap_or(DEFAULT_RELAX_CROSSINGS * crossing)
    }

    /// The damping rate gamma (1/s) for a fluid of acoustic crossing time `crossing`:
    /// `damping`, or `pi c / H`.
    pub fn rate(&self, crossing: f64) -> f64 {
        self.damping.unwrap_or(std::f64::consts::PI / crossing)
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
