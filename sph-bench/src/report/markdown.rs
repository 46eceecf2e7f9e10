//! The README's table: every group and variant at the reference point (3D, 64k fluid
//! particles, 2 threads), with its thread speed-up and its growth from 8k to 512k, and the
//! collapse measure.

use crate::collapse::CollapseRecord;
use crate::report::table::{BenchRow, LIMIT_GROUP, LIMIT_VARIANTS};
use crate::{BLOCK_SIDES_3D, THREADS};
use std::fmt::Write;

/// The reference point of the table: (dimension, fluid particles, threads).
pub const REFERENCE: (usize, usize, usize) = (3, cube(BLOCK_SIDES_3D[1]), THREADS[1]);
/// The sizes the growth is taken between (3D fluid particles, smallest and largest block).
pub const GROWTH: (usize, usize) = (cube(BLOCK_SIDES_3D[0]), cube(BLOCK_SIDES_3D[2]));

const fn cube(n: usize) -> usize {
    n * n * n
}

/// The Markdown of the bench table (rows at [`REFERENCE`]) and, if given, of the collapse
/// measure.
pub fn markdown(rows: &[BenchRow], collapse: Option<&[CollapseRecord]>) -> String {
    let mut text = String::new();
    bench_table(&mut text, rows);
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
         x ours = its wall time per simulated second over ours.\n"
    );
    let _ = writeln!(
        text,
        "| solver | fluid | threads | dt rule | mean dt (s) | steps | wall s / simulated s | max compression | x ours | outcome |"
    );
    let _ = writeln!(text, "|---|---:|---:|---|---:|---:|---:|---:|---:|---|");
    for r in records {
        let _ = writeln!(
            text,
            "| {} | {} | {} | {} | {:.2e} | {} | {:.1} | {:.2} % | {} | {} |",
            r.solver,
            r.n_fluid,
            r.threads,
            r.dt_rule,
            r.mean_dt,
            r.steps,
            r.wall_seconds_per_simulated_second,
            100.0 * r.max_compression,
            or_dash(ours.map(|o| r.wall_seconds_per_simulated_second / o), 2),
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
        let collapse = [CollapseRecord {
            solver: "ours".into(),
            n_fluid: 27_000,
            threads: 2,
            dt_rule: "adaptive".into(),
            mean_dt: 2.2e-4,
            steps: 906,
            wall_seconds_per_simulated_second: 100.0,
            max_compression: 0.0085,
            outcome: "ok".into(),
        }];
        let text = markdown(&rows, Some(&collapse));
        // step/cubic: 400 ns, 8x the limit, 0.08 of salva, 720/400 = 1.8x, 420/300 = 1.4x.
        assert!(
            text.contains("| step | cubic | 400.0 | - | 8.00 | 0.080 | 1.80 | 1.40 |"),
            "{text}"
        );
        assert!(text.contains("| step | salva-dfsph | 5000.0 | - | 100.00 | - | - | - |"));
        assert!(!text.contains("wendland-c2"), "{text}");
        assert!(text.contains(
            "| ours | 27000 | 2 | adaptive | 2.20e-4 | 906 | 100.0 | 0.85 % | 1.00 | ok |"
        ));
        assert!(!markdown(&rows, None).contains("collapse"));
    }
}
