//! The bench report (`bench-report`): criterion's estimates as ns per particle and per pair,
//! ratios to the limit pass and to the peers, a CSV, a log-log plot and a Markdown table.
//!
//! [`criterion_estimates`] reads criterion's folder, [`table`] turns the estimates into
//! rows with their ratios (and the `solver_step` rows' windows of steps, from
//! [`step_window`](crate::step_window)'s records) and writes `bench.csv`, `figure` (feature
//! `report`: it draws with sph-verify) the plot, and [`markdown`] the README tables (with our
//! solvers' steps, and the collapse measure of [`collapse`](crate::collapse) when its CSV is
//! there).

pub mod criterion_estimates;
#[cfg(feature = "report")]
pub mod figure;
pub mod markdown;
pub mod table;
