//! The README's table: every group and variant at the reference point (3D, 64k fluid
//! particles, 2 threads), with its thread speed-up and its growth from 8k to 512k; our
//! pressure solvers' steps at every size measured, with their iterations and their cost per
//! simulated second; and the collapse measure.

use crate::collapse::CollapseRecord;
use crate::report::table::{BenchRow, LIMIT_GROUP, LIMIT_VARIANTS, SOLVER_STEP_GROUP};
use crate::step_window::{BenchmarkWindow, WindowRecord};
use crate::{BLOCK_SIDES_3D, THREADS, parse_function_id};
use sph_core::PressureSolver;
use std::fmt::Write;

/// The reference point of the table: (dimension, fluid particles, threads).
pub const REFERENCE: (usize, usize, usize) = (3, cube(BLOCK_SIDES_3D[1]), THREADS[1]);
/// The sizes the growth is taken between (3D fluid particles, smallest and largest block).
pub const GROWTH: (usize, usize) = (cube(BLOCK_SIDES_3D[0]), cube(BLOCK_SIDES_3D[2]));

const fn cube(n: usize) -> usize {
    n * n * n
}

/// The Markdown of the bench table (rows at [`REFERENCE`]), of the solver steps (if any was
/// measured or failed: `windows` are the `solver_step` window records) and, if given, of the
/// collapse measure.
pub fn markdown(
    rows: &[BenchRow],
    windows: &[BenchmarkWindow],
    collapse: Option<&[CollapseRecord]>,
) -> String {
    let mut text = String::new();
    bench_table(&mut text, rows);
    solver_table(&mut text, rows, windows);
    if let Some(records) = collapse {
        collapse_table(&mut text, records);
    }
    text
}

fn bench_table(text: &mut String, rows: &[BenchRow]) {
    let (dim, n, threads) = REFERENCE;
    let limit = LIMIT_VARIANTS
        .iter()
        .find(|v| rows.iter().any(|r| is(r, LIMIT_GROUP, v, dim, n, threads)))
        .unwrap_or(&LIMIT_VARIANTS[1]);
    let _ = writeln!(
        text,
        "Per fluid particle and iteration, {dim}D block of {n} fluid particles, {threads} threads \
         (criterion medians). x limit: over `{LIMIT_GROUP}`/`{limit}`; x peer: over salva3d's \
         DFSPH step (`step`) or kiddo (`neighbour_*`); speed-up: 1-thread time over \
         {threads}-thread time; growth: ns per particle at {} over {} fluid particles, \
         {threads} threads.\n",
        GROWTH.1, GROWTH.0
    );
    let _ = writeln!(
        text,
        "| group | variant | ns/particle | ns/pair | x limit | x peer | speed-up {threads}t/1t | growth {}k to {}k |",
        GROWTH.0 / 1000,
        GROWTH.1 / 1000
    );
    let _ = writeln!(text, "|---|---|---:|---:|---:|---:|---:|---:|");
    for row in rows.iter().filter(|r| {
        let m = &r.measurement;
        (m.dim, m.n, m.threads) == REFERENCE
    }) {
        let m = &row.measurement;
        let at = |n: usize, threads: usize| {
            rows.iter()
                .find(|r| is(r, &m.group, &m.variant, dim, n, threads))
                .map(|r| r.ns_per_particle)
        };
        let speed_up = at(n, THREADS[0]).map(|one| one / row.ns_per_particle);
        let growth = at(GROWTH.1, threads).zip(at(GROWTH.0, threads));
        let _ = writeln!(
            text,
            "| {} | {} | {:.1} | {} | {} | {} | {} | {} |",
            m.group,
            m.variant,
            row.ns_per_particle,
            or_dash(row.ns_per_pair, 2),
            or_dash(row.ratio_to_limit, 2),
            or_dash(row.ratio_to_peer, 3),
            or_dash(speed_up, 2),
            or_dash(growth.map(|(large, small)| large / small), 2),
        );
    }
}

/// Our solvers' steps on the largest thread count, every size measured: the cost per step,
/// the window's iterations and mean dt, and the cost per simulated millisecond, each also
/// over WCSPH's; then the windows that failed, with their reasons.
fn solver_table(text: &mut String, rows: &[BenchRow], windows: &[BenchmarkWindow]) {
    let threads = THREADS[THREADS.len() - 1];
    let solver_rows: Vec<&BenchRow> = rows
        .iter()
        .filter(|r| r.measurement.group == SOLVER_STEP_GROUP && r.measurement.threads == threads)
        .collect();
    let failed: Vec<(&BenchmarkWindow, &str)> = windows
        .iter()
        .filter_map(|w| match &w.record {
            WindowRecord::Failed { reason, .. } => Some((w, reason.as_str())),
            WindowRecord::Measured(_) => None,
        })
        .filter(|(w, _)| parse_function_id(&w.function).is_some_and(|(_, _, t)| t == threads))
        .collect();
    if solver_rows.is_empty() && failed.is_empty() {
        return;
    }
    let _ = writeln!(
        text,
        "\nOur pressure solvers' steps (`{SOLVER_STEP_GROUP}`), {threads} threads, each timed over a \
         window of steps after settling from rest: iterations = density (+ divergence) solve \
         iterations per step, capped = steps whose solve stopped at its iteration limit; \
         per simulated ms = ns/particle-step over the window's mean dt; x wcsph = over WCSPH's \
         at the same size.\n"
    );
    let _ = writeln!(
        text,
        "| D | fluid | solver | ns/particle-step | x wcsph | iterations | capped | steps | mean dt (s) | ns/particle per simulated ms | x wcsph |"
    );
    let _ = writeln!(
        text,
        "|---:|---:|---|---:|---:|---:|---:|---|---:|---:|---:|"
    );
    let per_simulated_ms = |r: &BenchRow| r.window.map(|w| r.ns_per_particle * 1e-3 / w.mean_dt());
    for row in &solver_rows {
        let m = &row.measurement;
        let wcsph = solver_rows.iter().find(|r| {
            let w = &r.measurement;
            w.variant == PressureSolver::Wcsph.as_str() && (w.dim, w.n) == (m.dim, m.n)
        });
        let solve = row.window.and_then(|w| w.solve);
        let ratio = |ours: Option<f64>, theirs: Option<f64>| ours.zip(theirs).map(|(a, b)| a / b);
        let _ = writeln!(
            text,
            "| {} | {} | {} | {:.1} | {} | {} | {} | {} | {} | {} | {} |",
            m.dim,
            m.n,
            m.variant,
            row.ns_per_particle,
            or_dash(
                ratio(Some(row.ns_per_particle), wcsph.map(|w| w.ns_per_particle)),
                2
            ),
            solve.map_or_else(
                || "-".to_owned(),
                |s| if s.divergence_iterations_per_step > 0.0 {
                    format!(
                        "{:.2} + {:.2}",
                        s.iterations_per_step, s.divergence_iterations_per_step
                    )
                } else {
                    format!("{:.2}", s.iterations_per_step)
                }
            ),
            or_dash(solve.map(|s| s.non_converged_steps as f64), 0),
            row.window.map_or_else(
                || "-".to_owned(),
                |w| format!(
                    "{}..{}",
                    w.settle_steps + 1,
                    w.settle_steps + w.window_steps
                )
            ),
            row.window
                .map_or_else(|| "-".to_owned(), |w| format!("{:.2e}", w.mean_dt())),
            or_dash(per_simulated_ms(row), 0),
            or_dash(
                ratio(
                    per_simulated_ms(row),
                    wcsph.and_then(|w| per_simulated_ms(w))
                ),
                2
            ),
        );
    }
    for (window, reason) in failed {
        let _ = writeln!(
            text,
            "\nNot measured: `{SOLVER_STEP_GROUP}/{}/{}`: {reason}",
            window.function, window.parameter
        );
    }
}

fn is(row: &BenchRow, group: &str, variant: &str, dim: usize, n: usize, threads: usize) -> bool {
    let m = &row.measurement;
    m.group == group && m.variant == variant && (m.dim, m.n, m.threads) == (dim, n, threads)
}

fn or_dash(value: Option<f64>, digits: usize) -> String {
    value.map_or_else(|| "-".to_owned(), |v| format!("{v:.digits$}"))
}

fn collapse_table(text: &mut String, records: &[CollapseRecord]) {
    let ours = records
        .iter()
        .find(|r| r.solver == "ours")
        .map(|r| r.wall_seconds_per_simulated_second);
    let _ = writeln!(
        text,
        "\nThe 3D block collapse (`bench_collapse.csv`): wall seconds per simulated second, each \
         solver at its time step; compression = largest max(rho/rho0 - 1, 0) over the run; \
         x ours = its wall time per simulated second over our WCSPH's (`ours`); iterations = \
         our implicit solvers' density-solve iterations per step, capped = their steps whose \
         solve stopped at its iteration limit.\n"
    );
    let _ = writeln!(
        text,
        "| solver | fluid | threads | dt rule | mean dt (s) | steps | wall s / simulated s | max compression | x ours | iterations | capped | outcome |"
    );
    let _ = writeln!(
        text,
        "|---|---:|---:|---|---:|---:|---:|---:|---:|---:|---:|---|"
    );
    for r in records {
        let _ = writeln!(
            text,
            "| {} | {} | {} | {} | {:.2e} | {} | {:.1} | {:.2} % | {} | {} | {} | {} |",
            r.solver,
            r.n_fluid,
            r.threads,
            r.dt_rule,
            r.mean_dt,
            r.steps,
            r.wall_seconds_per_simulated_second,
            100.0 * r.max_compression,
            or_dash(ours.map(|o| r.wall_seconds_per_simulated_second / o), 2),
            or_dash(r.iterations_per_step, 2),
            or_dash(r.non_converged_steps.map(|c| c as f64), 0),
            r.outcome
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::report::table::{Measurement, rows};

    fn measurement(group: &str, variant: &str, n: usize, threads: usize, ns: f64) -> Measurement {
        Measurement {
            group: group.into(),
            variant: variant.into(),
            dim: 3,
            n,
            threads,
            ns_per_iteration: ns * n as f64,
        }
    }

    #[test]
    fn the_table_shows_the_reference_point_with_speed_up_and_growth() {
        let (_, n, _) = REFERENCE;
        let rows = rows(
            &[
                measurement("limit_pass", "grid", n, 2, 50.0),
                measurement("step", "cubic", n, 2, 400.0),
                measurement("step", "cubic", n, 1, 720.0),
                measurement("step", "cubic", GROWTH.0, 2, 300.0),
                measurement("step", "cubic", GROWTH.1, 2, 420.0),
                measurement("step", "salva-dfsph", n, 2, 5000.0),
                // Not at the reference point: no row of its own.
                measurement("step", "wendland-c2", GROWTH.0, 2, 1.0),
            ],
            |_, _| None,
        );
        let record = |solver: &str, wall: f64, iterations: Option<f64>| CollapseRecord {
            solver: solver.into(),
            n_fluid: 27_000,
            threads: 2,
            dt_rule: "adaptive".into(),
            mean_dt: 2.2e-4,
            steps: 906,
            wall_seconds_per_simulated_second: wall,
            max_compression: 0.0085,
            outcome: "ok".into(),
            iterations_per_step: iterations,
            non_converged_steps: iterations.map(|_| 3),
        };
        let collapse = [
            record("ours", 100.0, None),
            record("ours-dfsph", 250.0, Some(6.5)),
        ];
        let text = markdown(&rows, &[], Some(&collapse));
        // step/cubic: 400 ns, 8x the limit, 0.08 of salva, 720/400 = 1.8x, 420/300 = 1.4x.
        assert!(
            text.contains("| step | cubic | 400.0 | - | 8.00 | 0.080 | 1.80 | 1.40 |"),
            "{text}"
        );
        assert!(text.contains("| step | salva-dfsph | 5000.0 | - | 100.00 | - | - | - |"));
        assert!(!text.contains("wendland-c2"), "{text}");
        assert!(text.contains(
            "| ours | 27000 | 2 | adaptive | 2.20e-4 | 906 | 100.0 | 0.85 % | 1.00 | - | - | ok |"
        ));
        assert!(
            text.contains(
                "| ours-dfsph | 27000 | 2 | adaptive | 2.20e-4 | 906 | 250.0 | 0.85 % | 2.50 | 6.50 | 3 | ok |"
            ),
            "{text}"
        );
        assert!(!markdown(&rows, &[], None).contains("collapse"));
        // No solver steps measured: no solver table.
        assert!(!text.contains("solver_step"), "{text}");
    }

    #[test]
    fn the_solver_table_shows_the_iterations_and_the_cost_per_simulated_second() {
        use crate::solve_tally::SolveSummary;
        use crate::step_window::WindowStats;
        let at = |variant: &str, n: usize, threads: usize, ns: f64| Measurement {
            dim: 2,
            ..measurement(SOLVER_STEP_GROUP, variant, n, threads, ns)
        };
        let mut rows = rows(
            &[
                at("wcsph", 8100, 2, 500.0),
                at("dfsph", 8100, 2, 10_000.0),
                at("iisph", 8100, 2, 6000.0),
                // One thread: not in the table.
                at("dfsph", 8100, 1, 19_000.0),
            ],
            |_, _| None,
        );
        let window = |dt: f64, solve: Option<(f64, f64)>| WindowStats {
            settle_steps: 40,
            window_steps: 20,
            start_time: 0.1,
            end_time: 0.1 + 20.0 * dt,
            solve: solve.map(|(density, divergence)| SolveSummary {
                iterations_per_step: density,
                divergence_iterations_per_step: divergence,
                max_iterations: 30,
                non_converged_steps: 1,
                mean_density_error: 9e-4,
            }),
        };
        let measured = |function: &str, stats| BenchmarkWindow {
            function: function.into(),
            parameter: "8100".into(),
            record: WindowRecord::Measured(stats),
        };
        let windows = [
            measured("wcsph-2d-2t", window(1e-4, None)),
            measured("dfsph-2d-2t", window(2e-3, Some((8.0, 1.5)))),
            measured("iisph-2d-2t", window(1e-3, Some((5.0, 0.0)))),
            BenchmarkWindow {
                function: "dfsph-2d-2t".into(),
                parameter: "65536".into(),
                record: WindowRecord::Failed {
                    settle_steps: 40,
                    window_steps: 20,
                    reason: "blow-up at step 11".into(),
                },
            },
        ];
        crate::report::table::attach_windows(&mut rows, SOLVER_STEP_GROUP, &windows);
        let text = markdown(&rows, &windows, None);
        // WCSPH: 500 ns a step of 0.1 ms, 5000 ns per simulated ms.
        assert!(
            text.contains(
                "| 2 | 8100 | wcsph | 500.0 | 1.00 | - | - | 41..60 | 1.00e-4 | 5000 | 1.00 |"
            ),
            "{text}"
        );
        // DFSPH: 20x WCSPH's step, at 20x its dt: 5000 ns per simulated ms, 1.00x.
        assert!(
            text.contains(
                "| 2 | 8100 | dfsph | 10000.0 | 20.00 | 8.00 + 1.50 | 1 | 41..60 | 2.00e-3 | 5000 | 1.00 |"
            ),
            "{text}"
        );
        // IISPH: 12x the step at 10x the dt: 6000 ns per simulated ms, 1.20x.
        assert!(
            text.contains(
                "| 2 | 8100 | iisph | 6000.0 | 12.00 | 5.00 | 1 | 41..60 | 1.00e-3 | 6000 | 1.20 |"
            ),
            "{text}"
        );
        assert!(!text.contains("19000"), "{text}");
        assert!(
            text.contains("Not measured: `solver_step/dfsph-2d-2t/65536`: blow-up at step 11"),
            "{text}"
        );
    }
}
