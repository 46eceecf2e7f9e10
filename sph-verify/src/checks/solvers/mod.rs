//! Check 8: the pressure solvers side by side. WCSPH at the example's sound speed, at a low
//! one and at the notes' 1 m/s, and the implicit solvers IISPH and DFSPH
//! (`sph_core::incompressible`) with the papers' form-A pairing and with the pressure-sum
//! pairing ([`contender`]), on
//!
//! - the example dam break in 2D (a/dx = 40, 3,200 fluid particles) and 3D (a/dx = 10,
//!   2,000), to t = 0.6 s, each run alone on the thread pool and timed ([`dam_break`]):
//!   wall time per simulated second, steps, iterations per step, the compression the solves
//!   left and the summed densities' compression, the front against Martin & Moyce with the
//!   dam-break check's front definition;
//! - the hydrostatic column of Check 3, 2D (H/dx = 40) and 3D (16): the pressure error per
//!   region against incompressible water and the compression ([`column`]).
//!
//! The question it answers is the notes' first one: what does a low sound speed cost, in
//! density error and in wall time, against a solver that keeps the density at rho0?

pub mod column;
pub mod contender;
pub mod dam_break;
mod report;

pub use report::write_solvers_report;

use super::{Check, Size, run_part};
use crate::checks::dynamics::dam_break::experiment::Experiment;
use crate::progress::Progress;
use crate::report::{Report, ReportError};
use column::{ColumnResult, ColumnSetting};
use contender::Contender;
use dam_break::SolverRun;
use rayon::prelude::*;

/// The check's subcommand and summary section.
pub const NAME: &str = "solvers";

/// The solvers check in [`super::CHECKS`].
#[derive(Debug)]
pub struct Solvers;

impl Check for Solvers {
    fn name(&self) -> &'static str {
        NAME
    }

    fn about(&self) -> &'static str {
        "WCSPH at three sound speeds against IISPH and DFSPH: the dam break timed in 2D and 3D \
         (wall time per simulated second, steps, iterations, compression, front) and the \
         hydrostatic column"
    }

    fn preamble(&self) -> Option<&'static str> {
        Some(include_str!("preamble.md"))
    }

    fn run(&self, size: Size, report: &Report) -> Result<(), ReportError> {
        let config = SolversConfig::new(size);
        run_part(report, NAME, |p| run(&config, p), write_solvers_report)
    }
}

/// The sizes of the check.
#[derive(Debug, Clone, PartialEq)]
pub struct SolversConfig {
    /// The contenders, in report order.
    pub contenders: Vec<Contender>,
    /// The dam breaks: (dimension, a/dx).
    pub dam_breaks: Vec<(usize, usize)>,
    /// Their end time (s).
    pub end_time: f64,
    /// The columns.
    pub columns: Vec<ColumnSetting>,
}

impl SolversConfig {
    /// Default: the dam break at a/dx = 40 in 2D and 10 in 3D to 0.6 s, the columns at
    /// H/dx = 40 (2D) and 16 (3D). Quick: a/dx = 20 and 6, H/dx = 20 and 10.
    pub fn new(size: Size) -> Self {
        let (dam_2d, dam_3d, column_2d, column_3d) = match size {
            Size::Default | Size::Full => (40, 10, 40, 16),
            Size::Quick => (20, 6, 20, 10),
        };
        Self {
            contenders: Contender::all(),
            dam_breaks: vec![(2, dam_2d), (3, dam_3d)],
            end_time: 0.6,
            columns: vec![
                ColumnSetting {
                    dim: 2,
                    resolution: column_2d,
                },
                ColumnSetting {
                    dim: 3,
                    resolution: column_3d,
                },
            ],
        }
    }
}

/// Everything the check measured.
#[derive(Debug, Clone, PartialEq)]
pub struct SolversCheck {
    /// Its sizes.
    pub config: SolversConfig,
    /// Dam breaks by [`SolversConfig::dam_breaks`], each by contender.
    pub dam_breaks: Vec<SolverRun>,
    /// Columns by [`SolversConfig::columns`], each by contender.
    pub columns: Vec<ColumnResult>,
    /// Martin & Moyce's tables.
    pub experiment: Experiment,
    /// The threads of the pool the dam breaks were timed on (one run at a time).
    pub threads: usize,
}

impl SolversCheck {
    /// The dam-break runs in `dim` dimensions, in contender order.
    pub fn dam_breaks_in(&self, dim: usize) -> impl Iterator<Item = &SolverRun> {
        self.dam_breaks
            .iter()
            .filter(move |r| r.run.case.dim == dim)
    }

    /// The columns in `dim` dimensions, in contender order.
    pub fn columns_in(&self, dim: usize) -> impl Iterator<Item = &ColumnResult> {
        self.columns.iter().filter(move |c| c.run.case.dim == dim)
    }
}

/// Runs the dam breaks one after the other (each on the whole thread pool, so that its wall
/// time is its own), then the columns in parallel (their wall time is not reported).
pub fn run(config: &SolversConfig, progress: &Progress) -> SolversCheck {
    let contenders = &config.contenders;
    let column_steps: u64 = config
        .columns
        .iter()
        .map(|&s| column::estimated_steps(s))
        .sum();
    let dam_breaks = (config.dam_breaks.len() * contenders.len()) as u64;
    // A dam-break run counts as much as a column's estimated steps on the bar.
    let unit = column_steps / config.columns.len().max(1) as u64;
    progress.set_length(dam_breaks * unit + column_steps * contenders.len() as u64);
    let mut runs = Vec::new();
    for &(dim, a_over_dx) in &config.dam_breaks {
        let case = dam_break::case(dim, a_over_dx);
        for contender in contenders {
            progress.set_message(&format!("{dim}D dam break, {}", contender.solver));
            runs.push(dam_break::run(&case, contender, config.end_time));
            progress.inc(unit);
        }
    }
    let settings: Vec<(ColumnSetting, Contender)> = config
        .columns
        .iter()
        .flat_map(|&s| contenders.iter().map(move |&c| (s, c)))
        .collect();
    let columns = settings
        .par_iter()
        .map(|(setting, contender)| column::run(contender, *setting, progress))
        .collect();
    SolversCheck {
        config: config.clone(),
        threads: rayon::current_num_threads(),
        dam_breaks: runs,
        columns,
        experiment: Experiment::martin_moyce(),
    }
}
