//! `collapse`: wall time per simulated second of the 3D block collapse, our WCSPH, IISPH and
//! DFSPH at their CFL steps and salva3d's DFSPH and IISPH at fixed stable steps, on 2 threads
//! (issue 13's user measure, with issue 14's solvers; see [`sph_bench::collapse`]). Writes
//! `data/results/bench_collapse.csv` (or `--out DIR/results/`) atomically.
//!
//! ```text
//! cargo run --release -p sph-bench --features report,peers --bin collapse   # ours and salva
//! cargo run --release -p sph-bench --features report --bin collapse         # ours only
//! cargo run --release -p sph-bench --features report --bin collapse -- --quick
//! ```
//!
//! The defaults, n = 30 (27,000 fluid particles) and T = 0.2 s (0.8 sqrt(H/g): the block
//! is collapsing, its front near the sqrt(2 g H) plateau, max |v| about 3 m/s), take about
//! 4 minutes on the 2 shared cores (15 s our WCSPH, about 20 s each of our implicit solvers,
//! 40 s each salva run): long enough that neither solver's start-up counts, large enough
//! that the per-particle costs are those of the 27k-64k range, and short enough to rerun
//! with every bench report.

use anyhow::Context;
use clap::Parser;
use sph_bench::collapse::{CollapseRun, run_ours, write_csv};
use sph_bench::solve_tally::SolveSummary;
use sph_bench::solver_block::ours;
use sph_bench::workspace_path;
use sph_core::PressureSolver;
use sph_core::io::ensure_folder;
use sph_verify::progress::Progress;
use std::path::PathBuf;

/// salva's default fixed steps (s) and the rule each was found by, measured with salva's
/// DFSPH and `--salva-dt 5e-4,7e-4,1e-3,1.5e-3,2e-3,2.5e-3,3e-3` at the default n and time
/// (salva's default `max_density_error` throughout; max compression 0.50, 1.06-1.09, 2.4,
/// 4.1, 6.7 % at 0.5 to 2 ms, ours 0.85 % at its CFL step; salva's parallel sums vary in the
/// last digits). The first is the issue's measure (the dt each solver needs for about 1 %
/// density error), the second salva at its largest stable dt. salva's IISPH runs at the same
/// two steps.
#[cfg(feature = "peers")]
const SALVA_STEPS: [(f64, &str); 2] = [
    (
        7e-4,
        "fixed dt = 7e-4 s: the largest of 0.5/0.7/1/1.5/2 ms keeping the max compression near 1 % (n = 30, 0.2 s)",
    ),
    (
        2e-3,
        "fixed dt = 2e-3 s: the largest stable of 1/1.5/2/2.5/3 ms (2.5 ms passes 6 sqrt(2 g H); n = 30, 0.2 s)",
    ),
];

/// Wall time per simulated second of the 3D block collapse, ours against salva3d's.
#[derive(Debug, Parser)]
#[command(version)]
struct Args {
    /// Fluid particles per side (n^3 in all).
    #[arg(long, default_value_t = 30)]
    n: usize,
    /// Simulated time (s).
    #[arg(long, default_value_t = 0.2)]
    time: f64,
    /// rayon threads.
    #[arg(long, default_value_t = 2)]
    threads: usize,
    /// salva's fixed steps (s), comma separated, one run each (needs `--features peers`)
    /// [default: 7e-4 (max compression near 1 %) and 2e-3 (its largest stable step)].
    #[arg(long, value_delimiter = ',')]
    salva_dt: Option<Vec<f64>>,
    /// A quick smoke test: n = 12, 0.05 s.
    #[arg(long)]
    quick: bool,
    /// The output folder: the CSV goes to results/ in it [default: the workspace's data/].
    #[arg(long)]
    out: Option<PathBuf>,
}

fn main() -> anyhow::Result<()> {
    let mut args = Args::parse();
    if args.quick {
        (args.n, args.time) = (12, 0.05);
    }
    anyhow::ensure!(args.n >= 2, "--n {} is too small: use at least 2", args.n);
    anyhow::ensure!(
        args.time > 0.0 && args.time.is_finite(),
        "--time {} must be a positive number of seconds",
        args.time
    );
    anyhow::ensure!(args.threads >= 1, "--threads must be at least 1");
    let folder = args
        .out
        .clone()
        .unwrap_or_else(|| workspace_path("data"))
        .join("results");
    ensure_folder(&folder)?;

    let mut runs: Vec<CollapseRun> = PressureSolver::ALL
        .into_iter()
        .map(|solver| {
            let mut progress = bar(&ours(solver), args.time);
            run_ours(solver, args.n, args.time, args.threads, &mut progress)
        })
        .collect();
    runs.extend(salva_runs(&args)?);

    let path = folder.join("bench_collapse.csv");
    write_csv(&path, &runs).with_context(|| format!("writing {}", path.display()))?;
    print_summary(&runs);
    println!("wrote {}", path.display());
    Ok(())
}

#[cfg(feature = "peers")]
fn salva_runs(args: &Args) -> anyhow::Result<Vec<CollapseRun>> {
    use sph_bench::collapse::run_salva;
    use sph_bench::salva::SalvaSolver;
    let steps: Vec<(f64, String)> = match &args.salva_dt {
        Some(list) => list
            .iter()
            .map(|&dt| (dt, format!("fixed dt = {dt:e} s (--salva-dt)")))
            .collect(),
        None => SALVA_STEPS
            .iter()
            .map(|&(dt, rule)| (dt, rule.to_owned()))
            .collect(),
    };
    for &(dt, _) in &steps {
        anyhow::ensure!(
            dt > 0.0 && dt < args.time,
            "--salva-dt {dt} must be positive and below --time {}",
            args.time
        );
    }
    let mut runs = Vec::new();
    for solver in SalvaSolver::ALL {
        for (dt, dt_rule) in &steps {
            let mut progress = bar(&format!("{} {dt:e} s", solver.variant()), args.time);
            let run = run_salva(solver, args.n, args.time, *dt, args.threads, &mut progress);
            let dt_rule = dt_rule.clone();
            runs.push(CollapseRun { dt_rule, ..run });
        }
    }
    Ok(runs)
}

#[cfg(not(feature = "peers"))]
fn salva_runs(_args: &Args) -> anyhow::Result<Vec<CollapseRun>> {
    eprintln!(
        "built without the `peers` feature: running ours only \
         (for salva3d too: cargo run --release -p sph-bench --features report,peers --bin collapse)"
    );
    Ok(Vec::new())
}

/// A progress bar over `end_time` seconds of simulated time, in milliseconds, as a step
/// callback.
fn bar(label: &str, end_time: f64) -> impl FnMut(f64) + Send + use<> {
    let milliseconds = |seconds: f64| (seconds * 1e3).round() as u64;
    let progress = Progress::bar(label);
    progress.set_length(milliseconds(end_time));
    move |time| {
        progress.set_position(milliseconds(time));
        if time >= end_time {
            progress.finish();
        }
    }
}

fn print_summary(runs: &[CollapseRun]) {
    println!(
        "{:<12} {:>7} {:>12} {:>6} {:>9} {:>10} {:>13} {:>9} {:>8} {:>7}  outcome",
        "solver",
        "fluid",
        "mean dt (s)",
        "steps",
        "wall (s)",
        "wall/sim",
        "max compr.",
        "max |v|",
        "iter/st",
        "capped"
    );
    for run in runs {
        let solve =
            |field: fn(&SolveSummary) -> String| run.solve.as_ref().map_or("-".into(), field);
        println!(
            "{:<12} {:>7} {:>12.3e} {:>6} {:>9.2} {:>10.1} {:>12.2}% {:>9.2} {:>8} {:>7}  {}",
            run.solver,
            run.n_fluid,
            run.mean_dt(),
            run.steps,
            run.wall_seconds,
            run.wall_seconds_per_simulated_second(),
            100.0 * run.density.max_compression,
            run.max_speed,
            solve(|s| format!("{:.2}", s.iterations_per_step)),
            solve(|s| s.non_converged_steps.to_string()),
            run.outcome
        );
    }
}
