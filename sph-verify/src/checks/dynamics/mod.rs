//! Check 6: the kernel sets in motion. Four studies, each run for every kernel set x
//! symmetric pressure form (x equation of state where the engine's earlier findings make it
//! matter, see [`configuration`]), which answer the notes' claims that the `muller` set
//! avoids clustering, has a more stable viscosity and damps better at large time steps, and
//! validate the engine against the classic dam-break experiment:
//!
//! - [`clustering`]: the tensile instability in blocks under tension and compression and in
//!   the dam break (nearest-neighbour statistics over time, pair correlation at the end);
//! - [`stability`]: the largest stable fixed time step, by bisection to 5 %;
//! - [`damping`]: the Taylor-Green vortex against its exact decay, and a random velocity
//!   field in a box;
//! - [`dam_break`]: the front and the residual column against Martin & Moyce (1952).

pub mod bisection;
pub mod clustering;
pub mod configuration;
pub mod dam_break;
pub mod damping;
pub mod stability;

use super::{Check, Size, run_part};
use crate::report::{Report, ReportError};

/// The check's subcommand.
const NAME: &str = "dynamics";

/// The dynamics check in [`super::CHECKS`].
#[derive(Debug)]
pub struct Dynamics;

impl Check for Dynamics {
    fn name(&self) -> &'static str {
        NAME
    }

    fn about(&self) -> &'static str {
        "Kernel sets in motion: clustering under tension and compression, the largest stable \
         time step, Taylor-Green and random-field damping, and the dam break against Martin & \
         Moyce's experiment, for every kernel set, pressure form and equation of state"
    }

    fn sections(&self) -> Vec<&'static str> {
        vec![
            clustering::SECTION,
            stability::SECTION,
            damping::SECTION,
            dam_break::SECTION,
        ]
    }

    fn preamble(&self) -> Option<&'static str> {
        Some(include_str!("preamble.md"))
    }

    fn run(&self, size: Size, report: &Report) -> Result<(), ReportError> {
        let clustering = clustering::ClusteringConfig::new(size);
        run_part(
            report,
            clustering::SECTION,
            |p| clustering::run(&clustering, p),
            clustering::write_clustering_report,
        )?;
        let stability = stability::StabilityConfig::new(size);
        run_part(
            report,
            stability::SECTION,
            |p| stability::run(&stability, p),
            stability::write_stability_report,
        )?;
        let damping = damping::DampingConfig::new(size);
        run_part(
            report,
            damping::SECTION,
            |p| damping::run(&damping, p),
            damping::write_damping_report,
        )?;
        let dam_break = dam_break::DamBreakConfig::new(size);
        run_part(
            report,
            dam_break::SECTION,
            |p| dam_break::run(&dam_break, p),
            dam_break::write_dam_break_report,
        )?;
        Ok(())
    }
}
