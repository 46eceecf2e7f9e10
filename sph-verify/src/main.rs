//! `sph-verify`: runs sph-lab's checks and writes the comparison report.

use anyhow::Context;
use clap::{Parser, Subcommand};
use sph_verify::checks::kernels::{self, KernelCheckConfig};
use sph_verify::progress::Progress;
use sph_verify::report::{Report, write_kernel_report};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Runs sph-lab's verification checks and writes CSV tables (results/), plots as PNG and SVG
/// (plots/) and results/summary.md into the output folder.
#[derive(Debug, Parser)]
#[command(version, about, long_about = None)]
struct Cli {
    /// Which check to run (default: all).
    #[command(subcommand)]
    command: Option<Command>,
    /// Output folder (results/ and plots/ go inside it).
    #[arg(long, global = true, default_value_os_t = default_out())]
    out: PathBuf,
    /// Smaller sweeps, for a fast look (seconds instead of minutes).
    #[arg(long, global = true)]
    quick: bool,
}

#[derive(Debug, Clone, Copy, Subcommand)]
enum Command {
    /// Every check, in order.
    All,
    /// Kernel normalisation, derivatives against finite differences, lattice sums.
    Kernels,
}

/// The workspace's `data/` folder.
fn default_out() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map_or_else(|| PathBuf::from("data"), |root| root.join("data"))
}

fn main() -> anyhow::Result<()> {
    let cli = Cli::parse();
    let report =
        Report::new(&cli.out).with_context(|| format!("output folder {}", cli.out.display()))?;
    let command = cli.command.unwrap_or(Command::All);
    if matches!(command, Command::All | Command::Kernels) {
        run_kernels(&report, cli.quick)?;
    }
    println!("summary: {}", report.results().join("summary.md").display());
    Ok(())
}

fn run_kernels(report: &Report, quick: bool) -> anyhow::Result<()> {
    let start = Instant::now();
    let progress = Progress::bar("kernels");
    let check = kernels::run(&KernelCheckConfig::new(quick), &progress);
    progress.finish();
    let files = write_kernel_report(report, &check).context("writing the kernel report")?;
    println!(
        "kernels: {} files in {:.1} s",
        files.len(),
        start.elapsed().as_secs_f64()
    );
    Ok(())
}
