//! The checks, one folder each: its configuration (with a quick size), its run (a function
//! returning a result struct, which the tests call at their own sizes) and its writer of CSV
//! tables, plots and summary rows, behind a unit type implementing [`Check`].
//!
//! [`CHECKS`] registers them: `sph-verify all` runs them in its order, each is a subcommand
//! with its [`Check::about`] line in `--help`, and the summary lists their sections in its
//! order. To add a check, write its folder `checks/NAME/`, then declare the module here and
//! add its unit type to [`CHECKS`].

pub mod density;
pub mod divergence;
pub mod dynamics;
pub mod hydrostatic;
pub mod impact;
pub mod kernels;
pub mod momentum;
pub mod solvers;
pub mod survival;

use crate::progress::Progress;
use crate::report::{Report, ReportError};
use std::path::PathBuf;
use std::time::Instant;

/// Every check, in the order `all` runs them, `--help` lists them and the summary shows
/// their sections.
pub static CHECKS: &[&dyn Check] = &[
    &kernels::Kernels,
    &momentum::Momentum,
    &hydrostatic::Hydrostatic,
    &divergence::DivergenceTest,
    &density::Density,
    &dynamics::Dynamics,
    &survival::Survival,
    &solvers::Solvers,
    &impact::Impact,
];

/// How large a run: `--quick`, the report's default, or `--full`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Size {
    /// Smaller sweeps, for a fast look (`--quick`: seconds instead of minutes).
    Quick,
    /// The report's sweeps.
    Default,
    /// A longer study where a check has one (`--full`, outside the report's time budget);
    /// the other checks run their default sweeps.
    Full,
}

impl Size {
    /// Its name, as `results/timings.csv` writes it.
    pub fn as_str(self) -> &'static str {
        match self {
            Size::Quick => "quick",
            Size::Default => "default",
            Size::Full => "full",
        }
    }
}

/// A check of the bench: a subcommand of `sph-verify` that writes its files and its sections
/// of the summary.
pub trait Check: Sync {
    /// The subcommand, e.g. "hydrostatic".
    fn name(&self) -> &'static str;

    /// Its line in `--help`.
    fn about(&self) -> &'static str;

    /// Its sections of the summary (the rows' `check` column), in the order it writes them:
    /// by default one, its name.
    fn sections(&self) -> Vec<&'static str> {
        vec![self.name()]
    }

    /// The hand-written opening of its page `results/NAME.md` (title, what it checks, its
    /// set-up, how to read it), which [`crate::pages`] follows with the generated findings,
    /// tables and plots; `None` for a check that writes its whole page itself.
    fn preamble(&self) -> Option<&'static str>;

    /// Runs the check at `size` and writes its CSV tables, plots and summary rows into
    /// `report`, each part with a progress bar and a line on standard output ([`run_part`]).
    fn run(&self, size: Size, report: &Report) -> Result<(), ReportError>;
}

/// Every summary section in the registry's order ([`CHECKS`], then each check's
/// [`Check::sections`]): the order of the summary ([`Report::new`]).
pub fn sections() -> Vec<&'static str> {
    CHECKS.iter().flat_map(|check| check.sections()).collect()
}

/// Runs one part of a check: `measure` under a progress bar labelled `section`, then `write`
/// of its result into `report`; prints `SECTION: N files in S s`.
pub fn run_part<R>(
    report: &Report,
    section: &str,
    measure: impl FnOnce(&Progress) -> R,
    write: impl FnOnce(&Report, &R) -> Result<Vec<PathBuf>, ReportError>,
) -> Result<(), ReportError> {
    let start = Instant::now();
    let progress = Progress::bar(section);
    let result = measure(&progress);
    progress.finish();
    let files = write(report, &result)?;
    report.record(section, &files);
    let seconds = start.elapsed().as_secs_f64();
    report.time(section, seconds);
    println!("{section}: {} files in {seconds:.1} s", files.len());
    Ok(())
}
