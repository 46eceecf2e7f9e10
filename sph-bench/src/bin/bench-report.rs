//! `bench-report`: criterion's results as `data/results/bench.csv`, the log-log plot
//! `data/plots/bench.png` / `.svg`, and the README table `data/results/bench.md` (also
//! printed), with the `solver_step` windows recorded beside criterion's results and the
//! collapse measure of `data/results/bench_collapse.csv` if present.
//! See [`sph_bench::report`] for what each column means.
//!
//! ```text
//! cargo bench -p sph-bench                                   # the engine, grid and kiddo
//!                                                            # (and our solvers: solver_step)
//! cargo bench -p sph-bench --features peers --bench peers    # salva3d
//! cargo run --release -p sph-bench --features report,peers --bin collapse
//! cargo run --release -p sph-bench --features report --bin bench-report
//! ```
//!
//! The ns per pair need the pair counts of each block, counted here with the engine's grid
//! (a few seconds for the 512k blocks).

use anyhow::Context;
use clap::Parser;
use sph_bench::collapse;
use sph_bench::pairs::block_pairs_of;
use sph_bench::report::{criterion_estimates, figure, markdown, table};
use sph_bench::step_window::read_records;
use sph_bench::{criterion_folder, workspace_path};
use sph_core::io::{ensure_folder, write_atomically};
use std::path::PathBuf;

/// criterion's results as bench.csv, a log-log plot and a Markdown table.
#[derive(Debug, Parser)]
#[command(version)]
struct Args {
    /// criterion's output folder [default: $CRITERION_HOME, else $CARGO_TARGET_DIR/criterion,
    /// else the workspace's target/criterion, as criterion finds it].
    #[arg(long)]
    criterion: Option<PathBuf>,
    /// The output folder: results/ and plots/ go inside it [default: the workspace's data/].
    #[arg(long)]
    out: Option<PathBuf>,
}

fn main() -> anyhow::Result<()> {
    let args = Args::parse();
    let criterion = args.criterion.unwrap_or_else(criterion_folder);
    let out = args.out.unwrap_or_else(|| workspace_path("data"));

    let estimates = criterion_estimates::read_estimates(&criterion)?;
    let (measurements, skipped) = table::measurements(&estimates);
    if !skipped.is_empty() {
        eprintln!(
            "left out {} benchmarks not in the `variant-Dd-Tt` / particle-count form: {}",
            skipped.len(),
            skipped.join(", ")
        );
    }
    let mut rows = table::rows(&measurements, |dim, n| {
        eprintln!("counting the neighbour pairs of the {dim}D block of {n} fluid particles");
        block_pairs_of(dim, n)
    });
    let windows = read_records(&criterion, table::SOLVER_STEP_GROUP)?;
    table::attach_windows(&mut rows, table::SOLVER_STEP_GROUP, &windows);

    let (results, plots) = (out.join("results"), out.join("plots"));
    ensure_folder(&results)?;
    ensure_folder(&plots)?;
    let csv_path = results.join("bench.csv");
    table::write_csv(&csv_path, &rows)?;
    let plotted = figure::figure(&rows).save(&plots.join("bench"))?;

    let collapse_path = results.join("bench_collapse.csv");
    let collapse = if collapse_path.is_file() {
        let records = collapse::read_csv(&collapse_path)
            .with_context(|| format!("reading {}", collapse_path.display()))?;
        Some(records)
    } else {
        eprintln!(
            "no {}: run `cargo run --release -p sph-bench --features report,peers --bin collapse` for \
             the collapse measure",
            collapse_path.display()
        );
        None
    };
    let text = markdown::markdown(&rows, &windows, collapse.as_deref());
    let md_path = results.join("bench.md");
    write_atomically(&md_path, |w| w.write_all(text.as_bytes()))?;
    print!("{text}");
    for path in [&csv_path, &md_path].into_iter().chain(&plotted) {
        eprintln!("wrote {}", path.display());
    }
    Ok(())
}
