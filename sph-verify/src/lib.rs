//! sph-verify: the checks of sph-lab's SPH claims, their CSV, plots and summary.
//!
//! Each check in [`checks`] is a function returning a result struct; [`report`] turns the
//! results into files, [`plot`] draws them. The `sph-verify` binary runs them; the tests in
//! `tests/` call the same functions at smaller sizes.

pub mod checks;
pub mod plot;
pub mod progress;
pub mod quadrature;
pub mod report;
pub mod run_folder;
pub mod simulate;
