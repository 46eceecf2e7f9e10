//! sph-verify: the checks of sph-lab's SPH claims, their CSV, plots and summary.
//!
//! Each check is one folder under [`checks`]: its configuration, its run (a function returning
//! a result struct) and its writer of CSV tables, plots and summary rows, registered in
//! [`checks::CHECKS`], from which the `sph-verify` binary takes its subcommands. [`report`]
//! holds what the writers share (the output folder, the summary), [`plot`] draws. The tests in
//! `tests/` call the checks' functions at smaller sizes.

pub mod advise;
pub mod checks;
pub mod pages;
pub mod parallel;
pub mod plot;
pub mod progress;
pub mod quadrature;
pub mod report;
pub mod run_folder;
pub mod simulate;
