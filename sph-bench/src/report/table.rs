//! The rows of `bench.csv`: each benchmark as ns per particle and per pair, and as ratios to
//! the limit pass and to its peer.
//!
//! For a benchmark of group g, variant v, dimension D, n fluid particles and T threads,
//! taking t ns per iteration (criterion's median):
//!
//! - `ns_per_particle = t / n`;
//! - `ns_per_pair = t / pairs`, pairs counted on the block ([`crate::pairs`]): (i fluid, j
//!   any) pairs, except (i wall, j fluid) for `wall_pass`, and none for `neighbour_build`,
//!   which visits no pair; peers are divided by the same count (salva's one wall layer
//!   gives it fewer fluid-wall pairs, so its figure is a slight underestimate);
//! - `ratio_to_limit = ns_per_particle / limit_pass's` at the same D, n, T, with the limit
//!   pass over the neighbour list (`list`) if it was measured, else over the grid (`grid`);
//! - `ratio_to_peer = ns_per_particle / the peer's` at the same D, n, T: `step`/`salva-dfsph`
//!   for `step` and for `solver_step`'s `wcsph` and `dfsph`, `step`/`salva-iisph` for
//!   `solver_step`'s `iisph` (salva at its fixed 1 ms step and 5 % tolerance, ours at the CFL
//!   step and 0.1 %: a cost per step, not per simulated second), `kiddo` for
//!   `neighbour_query` and `neighbour_build`; empty for other groups and for the peers' own
//!   rows;
//! - for the `solver_step` group, the window the step was timed over
//!   ([`crate::step_window`]): its density and divergence iterations per step and its mean
//!   dt (s), so that `ns_per_particle / mean_dt` is the cost per simulated second.
//!
//! Benchmarks whose function id is not `{variant}-{D}d-{T}t` ([`crate::parse_function_id`])
//! or whose parameter is not a particle count are left out (and listed by [`measurements`]).

use crate::pairs::PairCounts;
use crate::parse_function_id;
use crate::report::criterion_estimates::Estimate;
use crate::step_window::{BenchmarkWindow, WindowRecord, WindowStats};
use sph_core::io::{OutputError, write_atomically};
use std::collections::BTreeMap;
use std::path::Path;

/// The group every pass is reported against.
pub const LIMIT_GROUP: &str = "limit_pass";
/// The limit pass's variants, preferred first.
pub const LIMIT_VARIANTS: [&str; 2] = ["list", "grid"];

/// The group of the step benchmarks (ours per kernel set, and the peers).
pub const STEP_GROUP: &str = "step";
/// The group of our pressure solvers' steps, timed over a window of steps.
pub const SOLVER_STEP_GROUP: &str = "solver_step";

/// The concepts in report order; other groups follow in name order.
pub const GROUP_ORDER: [&str; 8] = [
    "neighbour_build",
    "neighbour_query",
    LIMIT_GROUP,
    "density_pass",
    "wall_pass",
    "acceleration_pass",
    STEP_GROUP,
    SOLVER_STEP_GROUP,
];

/// One benchmark in the id convention of [`crate::function_id`].
#[derive(Debug, Clone, PartialEq)]
pub struct Measurement {
    /// The concept (criterion group).
    pub group: String,
    /// The variant (kernel set, structure or peer).
    pub variant: String,
    /// 2 or 3.
    pub dim: usize,
    /// Fluid particles.
    pub n: usize,
    /// Threads.
    pub threads: usize,
    /// Median time per iteration (ns).
    pub ns_per_iteration: f64,
}

/// The estimates in the id convention, and the full ids of those that are not.
pub fn measurements(estimates: &[Estimate]) -> (Vec<Measurement>, Vec<String>) {
    let mut kept = Vec::new();
    let mut skipped = Vec::new();
    for estimate in estimates {
        let parsed = estimate.function.as_deref().and_then(parse_function_id);
        let n = estimate.parameter.as_deref().and_then(|p| p.parse().ok());
        match (parsed, n) {
            (Some((variant, dim, threads)), Some(n)) => kept.push(Measurement {
                group: estimate.group.clone(),
                variant,
                dim,
                n,
                threads,
                ns_per_iteration: estimate.median_ns,
            }),
            _ => skipped.push(format!(
                "{}/{}/{}",
                estimate.group,
                estimate.function.as_deref().unwrap_or("-"),
                estimate.parameter.as_deref().unwrap_or("-")
            )),
        }
    }
    (kept, skipped)
}

/// One row of `bench.csv`.
#[derive(Debug, Clone, PartialEq)]
pub struct BenchRow {
    /// The benchmark.
    pub measurement: Measurement,
    /// ns per fluid particle (per iteration).
    pub ns_per_particle: f64,
    /// ns per neighbour pair, if the group visits pairs and the block's are known.
    pub ns_per_pair: Option<f64>,
    /// ns per particle over the limit pass's, if it was measured at this D, n, T.
    pub ratio_to_limit: Option<f64>,
    /// ns per particle over the peer's, if the group has a peer measured at this D, n, T.
    pub ratio_to_peer: Option<f64>,
    /// The window of steps the benchmark was timed over (`solver_step` only, once
    /// [`attach_windows`] has found it).
    pub window: Option<WindowStats>,
}

/// The group and variant a benchmark is compared with, `None` for none (and for the peers).
///
/// ```
/// use sph_bench::report::table::peer_of;
/// assert_eq!(peer_of("step", "cubic"), Some(("step", "salva-dfsph")));
/// assert_eq!(peer_of("step", "salva-iisph"), None);
/// assert_eq!(peer_of("solver_step", "iisph"), Some(("step", "salva-iisph")));
/// assert_eq!(peer_of("solver_step", "wcsph"), Some(("step", "salva-dfsph")));
/// assert_eq!(peer_of("neighbour_query", "grid"), Some(("neighbour_query", "kiddo")));
/// assert_eq!(peer_of("density_pass", "cubic"), None);
/// ```
pub fn peer_of(group: &str, variant: &str) -> Option<(&'static str, &'static str)> {
    if is_peer(variant) {
        return None;
    }
    match (group, variant) {
        (SOLVER_STEP_GROUP, "iisph") => Some((STEP_GROUP, "salva-iisph")),
        (STEP_GROUP | SOLVER_STEP_GROUP, _) => Some((STEP_GROUP, "salva-dfsph")),
        ("neighbour_query", _) => Some(("neighbour_query", "kiddo")),
        ("neighbour_build", _) => Some(("neighbour_build", "kiddo")),
        _ => None,
    }
}

/// True for a peer's variant (kiddo, salva's solvers).
pub fn is_peer(variant: &str) -> bool {
    variant == "kiddo" || variant.starts_with("salva-")
}

/// The pairs a benchmark of `group` divides by, of the block's `pairs`.
fn pairs_of(group: &str, pairs: &PairCounts) -> Option<u64> {
    match group {
        "neighbour_build" => None,
        "wall_pass" => Some(pairs.wall_fluid),
        _ => Some(pairs.fluid_any),
    }
}

/// The rows of `measurements`, in report order, with `pairs(dim, n)` the pair counts of the
/// block of n fluid particles (`None` if unknown: no ns per pair).
pub fn rows(
    measurements: &[Measurement],
    mut pairs: impl FnMut(usize, usize) -> Option<PairCounts>,
) -> Vec<BenchRow> {
    let per_particle = |m: &Measurement| m.ns_per_iteration / m.n as f64;
    let index: BTreeMap<(&str, &str, usize, usize, usize), f64> = measurements
        .iter()
        .map(|m| {
            let key = (m.group.as_str(), m.variant.as_str(), m.dim, m.n, m.threads);
            (key, per_particle(m))
        })
        .collect();
    let at = |group: &str, variant: &str, m: &Measurement| {
        index.get(&(group, variant, m.dim, m.n, m.threads)).copied()
    };
    let mut pair_counts = BTreeMap::new();
    let mut rows: Vec<BenchRow> = measurements
        .iter()
        .map(|m| {
            let ns_per_particle = per_particle(m);
            let counts = *pair_counts
                .entry((m.dim, m.n))
                .or_insert_with(|| pairs(m.dim, m.n));
            let limit = LIMIT_VARIANTS
                .iter()
                .find_map(|variant| at(LIMIT_GROUP, variant, m));
            let peer = peer_of(&m.group, &m.variant).and_then(|(g, peer)| at(g, peer, m));
            BenchRow {
                measurement: m.clone(),
                ns_per_particle,
                ns_per_pair: counts
                    .and_then(|c| pairs_of(&m.group, &c))
                    .map(|p| m.ns_per_iteration / p as f64),
                ratio_to_limit: limit.map(|l| ns_per_particle / l),
                ratio_to_peer: peer.map(|p| ns_per_particle / p),
                window: None,
            }
        })
        .collect();
    rows.sort_by(|a, b| order_key(&a.measurement).cmp(&order_key(&b.measurement)));
    rows
}

/// Gives each row of `group` the window recorded for its benchmark in `windows` (a
/// [`WindowRecord::Measured`] with the row's function id and particle count).
pub fn attach_windows(rows: &mut [BenchRow], group: &str, windows: &[BenchmarkWindow]) {
    for row in rows.iter_mut().filter(|r| r.measurement.group == group) {
        let m = &row.measurement;
        let function = crate::function_id(&m.variant, m.dim, m.threads);
        row.window = windows.iter().find_map(|w| match &w.record {
            WindowRecord::Measured(stats)
                if w.function == function && w.parameter == m.n.to_string() =>
            {
                Some(*stats)
            }
            _ => None,
        });
    }
}

/// The sort key of report order: group (by [`GROUP_ORDER`]), variant, D, n, T.
fn order_key(m: &Measurement) -> (usize, &str, &str, usize, usize, usize) {
    let rank = GROUP_ORDER
        .iter()
        .position(|g| *g == m.group)
        .unwrap_or(GROUP_ORDER.len());
    (rank, &m.group, &m.variant, m.dim, m.n, m.threads)
}

/// The columns of `bench.csv`; the last three are those of the step window (empty for the
/// benchmarks timed without one).
pub const CSV_COLUMNS: [&str; 12] = [
    "group",
    "variant",
    "dim",
    "n",
    "threads",
    "ns_per_particle",
    "ns_per_pair",
    "ratio_to_limit",
    "ratio_to_peer",
    "iterations_per_step",
    "divergence_iterations_per_step",
    "mean_dt",
];

/// Writes `rows` to `path` (atomically); a missing value is an empty field.
pub fn write_csv(path: &Path, rows: &[BenchRow]) -> Result<(), OutputError> {
    let optional =
        |v: Option<f64>, digits: usize| v.map_or_else(String::new, |v| format!("{v:.digits$}"));
    write_atomically(path, |w| {
        let mut csv = csv::Writer::from_writer(w);
        csv.write_record(CSV_COLUMNS)?;
        for row in rows {
            let m = &row.measurement;
            let solve = row.window.and_then(|w| w.solve);
            csv.write_record([
                m.group.clone(),
                m.variant.clone(),
                m.dim.to_string(),
                m.n.to_string(),
                m.threads.to_string(),
                format!("{:.3}", row.ns_per_particle),
                optional(row.ns_per_pair, 4),
                optional(row.ratio_to_limit, 4),
                optional(row.ratio_to_peer, 4),
                optional(solve.map(|s| s.iterations_per_step), 3),
                optional(solve.map(|s| s.divergence_iterations_per_step), 3),
                row.window
                    .map_or_else(String::new, |w| format!("{:.4e}", w.mean_dt())),
            ])?;
        }
        csv.flush()
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::report::criterion_estimates::{fake_criterion_tree, read_estimates};

    const PAIRS: PairCounts = PairCounts {
        fluid_any: 1000,
        wall_fluid: 100,
    };

    fn rows_of(benchmarks: &[(&str, &str, &str, f64)]) -> (Vec<BenchRow>, Vec<String>) {
        let dir = tempfile::tempdir().unwrap();
        fake_criterion_tree(dir.path(), benchmarks);
        let (kept, skipped) = measurements(&read_estimates(dir.path()).unwrap());
        (rows(&kept, |_, _| Some(PAIRS)), skipped)
    }

    fn find<'a>(rows: &'a [BenchRow], group: &str, variant: &str, threads: usize) -> &'a BenchRow {
        rows.iter()
            .find(|r| {
                let m = &r.measurement;
                m.group == group && m.variant == variant && m.threads == threads
            })
            .unwrap_or_else(|| panic!("no row {group}/{variant}/{threads}t in {rows:#?}"))
    }

    #[test]
    fn ratios_to_the_limit_and_to_the_peer() {
        let (rows, skipped) = rows_of(&[
            ("limit_pass", "grid-3d-2t", "100", 2000.0),
            ("density_pass", "cubic-3d-2t", "100", 3000.0),
            ("wall_pass", "cubic-3d-2t", "100", 500.0),
            ("step", "cubic-3d-2t", "100", 10_000.0),
            ("step", "salva-dfsph-3d-2t", "100", 250_000.0),
            ("step", "salva-iisph-3d-2t", "100", 200_000.0),
            ("neighbour_query", "kiddo-3d-2t", "100", 8000.0),
            ("neighbour_query", "grid-3d-2t", "100", 2000.0),
            ("neighbour_build", "grid-3d-2t", "100", 400.0),
            // No limit pass on 1 thread, and no peer: those ratios stay empty.
            ("step", "cubic-3d-1t", "100", 18_000.0),
            // Not in the convention: skipped, not guessed at.
            ("step_3d", "parallel", "8000", 1.0),
            ("kernel_eval_2d", "cubic", "-", 1.0),
        ]);
        assert_eq!(skipped.len(), 2, "{skipped:?}");
        let density = find(&rows, "density_pass", "cubic", 2);
        assert_eq!(density.ns_per_particle, 30.0);
        assert_eq!(density.ns_per_pair, Some(3.0)); // 3000 ns / 1000 fluid pairs
        assert_eq!(density.ratio_to_limit, Some(1.5));
        assert_eq!(density.ratio_to_peer, None);
        // The wall pass divides by the (wall, fluid) pairs.
        assert_eq!(find(&rows, "wall_pass", "cubic", 2).ns_per_pair, Some(5.0));
        let step = find(&rows, "step", "cubic", 2);
        assert_eq!(step.ratio_to_peer, Some(0.04)); // 100 / 2500 ns per particle
        assert_eq!(step.ratio_to_limit, Some(5.0));
        // The peers' own rows have no peer; the build has no pairs.
        assert_eq!(find(&rows, "step", "salva-iisph", 2).ratio_to_peer, None);
        assert_eq!(
            find(&rows, "neighbour_query", "grid", 2).ratio_to_peer,
            Some(0.25)
        );
        let build = find(&rows, "neighbour_build", "grid", 2);
        assert_eq!((build.ns_per_pair, build.ratio_to_limit), (None, Some(0.2)));
        let serial = find(&rows, "step", "cubic", 1);
        assert_eq!((serial.ratio_to_limit, serial.ratio_to_peer), (None, None));
        // Report order: by concept first.
        let groups: Vec<&str> = rows.iter().map(|r| r.measurement.group.as_str()).collect();
        assert_eq!(groups.first(), Some(&"neighbour_build"));
        assert_eq!(groups.last(), Some(&"step"));
    }

    #[test]
    fn the_list_limit_pass_is_preferred_to_the_grid() {
        let (rows, _) = rows_of(&[
            ("limit_pass", "grid-2d-1t", "64", 640.0),
            ("limit_pass", "list-2d-1t", "64", 320.0),
            ("acceleration_pass", "cubic-2d-1t", "64", 960.0),
        ]);
        let acceleration = find(&rows, "acceleration_pass", "cubic", 1);
        assert_eq!(acceleration.ratio_to_limit, Some(3.0)); // 15 / 5, not 15 / 10
        assert_eq!(
            find(&rows, "limit_pass", "grid", 1).ratio_to_limit,
            Some(2.0)
        );
    }

    fn window(iterations: f64, start_time: f64, end_time: f64) -> WindowStats {
        WindowStats {
            settle_steps: 40,
            window_steps: 20,
            start_time,
            end_time,
            solve: Some(crate::solve_tally::SolveSummary {
                iterations_per_step: iterations,
                divergence_iterations_per_step: 1.0,
                max_iterations: 12,
                non_converged_steps: 0,
                mean_density_error: 9e-4,
            }),
        }
    }

    #[test]
    fn solver_steps_follow_the_steps_with_their_peers_and_windows() {
        let (mut rows, _) = rows_of(&[
            ("solver_step", "dfsph-3d-2t", "100", 40_000.0),
            ("solver_step", "iisph-3d-2t", "100", 60_000.0),
            ("solver_step", "wcsph-3d-2t", "100", 10_000.0),
            ("step", "salva-dfsph-3d-2t", "100", 250_000.0),
            ("step", "salva-iisph-3d-2t", "100", 200_000.0),
            ("step", "cubic-3d-2t", "100", 10_000.0),
        ]);
        let measured = |function: &str, parameter: &str, stats| BenchmarkWindow {
            function: function.into(),
            parameter: parameter.into(),
            record: WindowRecord::Measured(stats),
        };
        let dfsph_window = window(4.5, 0.1, 0.14);
        attach_windows(
            &mut rows,
            SOLVER_STEP_GROUP,
            &[
                measured("dfsph-3d-2t", "100", dfsph_window),
                // Controls: another size's window, and a failure, are not attached.
                measured("iisph-3d-2t", "1000", window(9.0, 0.1, 0.12)),
                BenchmarkWindow {
                    function: "wcsph-3d-2t".into(),
                    parameter: "100".into(),
                    record: WindowRecord::Failed {
                        settle_steps: 40,
                        window_steps: 20,
                        reason: "blow-up".into(),
                    },
                },
            ],
        );
        let dfsph = find(&rows, "solver_step", "dfsph", 2);
        assert_eq!(dfsph.ratio_to_peer, Some(0.16)); // 400 / 2500 ns per particle
        assert_eq!(dfsph.window, Some(dfsph_window));
        let iisph = find(&rows, "solver_step", "iisph", 2);
        assert_eq!(iisph.ratio_to_peer, Some(0.3)); // 600 / 2000, salva's IISPH
        assert_eq!(iisph.window, None);
        assert_eq!(find(&rows, "solver_step", "wcsph", 2).window, None);
        // The step rows get no window.
        assert_eq!(find(&rows, "step", "cubic", 2).window, None);
        let groups: Vec<&str> = rows.iter().map(|r| r.measurement.group.as_str()).collect();
        assert_eq!(groups.last(), Some(&"solver_step"));
        assert_eq!(groups.first(), Some(&"step"));
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("bench.csv");
        write_csv(&path, &rows).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        // 0.04 s over 20 steps: a mean dt of 2 ms.
        assert!(
            text.contains(
                "solver_step,dfsph,3,100,2,400.000,40.0000,,0.1600,4.500,1.000,2.0000e-3\n"
            ),
            "{text}"
        );
        assert!(
            text.contains("solver_step,iisph,3,100,2,600.000,60.0000,,0.3000,,,\n"),
            "{text}"
        );
    }

    #[test]
    fn the_csv_has_the_issue_columns_and_empty_fields_for_no_value() {
        let (rows, _) = rows_of(&[("neighbour_build", "kiddo-3d-2t", "64", 6400.0)]);
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("bench.csv");
        write_csv(&path, &rows).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        assert_eq!(
            text,
            "group,variant,dim,n,threads,ns_per_particle,ns_per_pair,ratio_to_limit,ratio_to_peer,\
             iterations_per_step,divergence_iterations_per_step,mean_dt\n\
             neighbour_build,kiddo,3,64,2,100.000,,,,,,\n"
        );
    }
}
