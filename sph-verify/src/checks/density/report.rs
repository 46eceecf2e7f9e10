//! The density check's tables, plots and summary rows.

use super::{DensityCheck, Run};
use crate::plot::{Figure, Panel, Series};
use crate::report::{Report, ReportError, SummaryRow};
use serde::Serialize;
use std::path::PathBuf;

const CHECK: &str = "density";
/// The speed bound of the verdict, over Ritter's dry-bed front speed `2 sqrt(g H)`, the
/// largest speed of the ideal (shallow-water) dam-break flow: 20 % above it.
pub const SPEED_MARGIN: f64 = 1.2;

/// One row of `dam_break_density.csv`.
#[derive(Debug, Serialize)]
struct SampleRow {
    density: &'static str,
    eos: &'static str,
    time: f64,
    scaled_time: f64,
    front: f64,
    front_over_width: f64,
    max_speed: f64,
    max_speed_over_free_fall: f64,
    mean_density_error: f64,
}

/// One row of `dam_break_density_runs.csv`.
#[derive(Debug, Serialize)]
struct RunRow {
    density: &'static str,
    eos: &'static str,
    completed: bool,
    steps: u64,
    reached_time: f64,
    max_speed: f64,
    max_speed_before_impact: f64,
    ritter_speed: f64,
    impact_time: Option<f64>,
    failure: String,
}

/// Writes the tables, the front and speed plot and the summary rows.
pub fn write_density_report(
    report: &Report,
    check: &DensityCheck,
) -> Result<Vec<PathBuf>, ReportError> {
    let mut files = vec![
        report.write_csv("dam_break_density.csv", sample_rows(check))?,
        report.write_csv(
            "dam_break_density_runs.csv",
            check.runs.iter().map(|r| run_row(check, r)),
        )?,
    ];
    files.extend(report.save_figure("dam_break_density", &figure(check))?);
    files.push(report.update_summary(CHECK, &summary_rows(check))?);
    Ok(files)
}

/// Ritter's dry-bed front speed `2 sqrt(g H)` (m/s).
fn ritter_speed(check: &DensityCheck) -> f64 {
    2.0 * (check.gravity * check.height).sqrt()
}

fn scaled_time(check: &DensityCheck, t: f64) -> f64 {
    t * (2.0 * check.gravity / check.width).sqrt()
}

fn sample_rows(check: &DensityCheck) -> Vec<SampleRow> {
    check
        .runs
        .iter()
        .flat_map(|run| {
            run.samples.iter().map(move |s| SampleRow {
                density: run.variant.density_name(),
                eos: run.variant.eos_name(),
                time: s.time,
                scaled_time: scaled_time(check, s.time),
                front: s.front,
                front_over_width: s.front / check.width,
                max_speed: s.max_speed,
                max_speed_over_free_fall: s.max_speed / check.free_fall_speed(),
                mean_density_error: s.mean_density_error,
            })
        })
        .collect()
}

fn run_row(check: &DensityCheck, run: &Run) -> RunRow {
    RunRow {
        density: run.variant.density_name(),
        eos: run.variant.eos_name(),
        completed: run.failure.is_none(),
        steps: run.steps,
        reached_time: reached_time(run),
        max_speed: run.max_speed,
        max_speed_before_impact: run.max_speed_before_impact,
        ritter_speed: ritter_speed(check),
        impact_time: run.impact_time,
        failure: run.failure.clone().unwrap_or_default(),
    }
}

fn label(run: &Run) -> String {
    format!("{}, {}", run.variant.density_name(), run.variant.eos_name())
}

fn figure(check: &DensityCheck) -> Figure {
    let series = |f: &dyn Fn(&super::Sample) -> (f64, f64)| -> Vec<Series> {
        check
            .runs
            .iter()
            .enumerate()
            .map(|(colour, run)| Series {
                label: label(run),
                points: run.samples.iter().map(f).collect(),
                colour,
            })
            .collect()
    };
    let front = Panel {
        title: "Surge front".into(),
        x_label: "T = t sqrt(2 g / a)".into(),
        y_label: "Z = x_front / a".into(),
        series: series(&|s| (scaled_time(check, s.time), s.front / check.width)),
        ..Panel::default()
    };
    let speed = Panel {
        title: "Largest fluid speed".into(),
        x_label: "t (s)".into(),
        y_label: "max |v| / sqrt(2 g H)".into(),
        series: series(&|s| (s.time, s.max_speed / check.free_fall_speed())),
        reference: Some((
            ritter_speed(check) / check.free_fall_speed(),
            "Ritter 2 sqrt(g H)".into(),
        )),
        y_range: Some(0.0..4.0),
        ..Panel::default()
    };
    Figure {
        title:
            "2D dam break (a = 0.4 m, H = 0.8 m, muller, form A): summation and continuity density"
                .into(),
        panels: vec![front, speed],
        columns: 2,
    }
}

/// One row per run, its largest speed before the front reached the far wall (the figure the
/// rule judges), then the rule's outcome.
pub fn summary_rows(check: &DensityCheck) -> Vec<SummaryRow> {
    let ritter = ritter_speed(check);
    let mut rows: Vec<SummaryRow> = check
        .runs
        .iter()
        .map(|run| {
            let outcome = match &run.failure {
                None => format!("completed to {:.2} s in {} steps", check.end_time, run.steps),
                Some(e) => format!("stopped: {}", short(e)),
            };
            let front = run
                .samples
                .iter()
                .find(|s| s.time >= 0.2 - 1e-9)
                .map_or("not reached".to_owned(), |s| {
                    format!("{:.2}", s.front / check.width)
                });
            SummaryRow::finding(
                CHECK,
                format!(
                    "dam break, {}: largest speed before the front reached the far wall",
                    label(run)
                ),
                run.max_speed_before_impact,
                "m/s",
                format!(
                    "{outcome}; {:.2} x Ritter's 2 sqrt(g H); over the run {:.2} m/s; front Z = x/a at \
                     0.2 s: {front}",
                    run.max_speed_before_impact / ritter,
                    run.max_speed,
                ),
            )
        })
        .collect();
    rows.push(tension_verdict(check, ritter));
    rows
}

/// The time of a run's last sample (s).
fn reached_time(run: &Run) -> f64 {
    run.samples.last().map_or(0.0, |s| s.time)
}

/// A failure message up to its first colon (the blow-up's step and time, without the
/// particle and the advice), at most 60 characters.
fn short(failure: &str) -> String {
    let head = failure.split(':').next().unwrap_or(failure);
    match head.char_indices().nth(60) {
        Some((end, _)) => format!("{}...", &head[..end]),
        None => head.to_owned(),
    }
}

/// Whether continuity density removes the free-surface tension finding (see [`SPEED_MARGIN`]):
/// a finding whose value is the unclamped continuity run's largest speed before the impact,
/// the outcome of the rule in its note.
fn tension_verdict(check: &DensityCheck, ritter: f64) -> SummaryRow {
    use sph_core::{DensityFormulation, Eos};
    let find = |density, eos| {
        check
            .runs
            .iter()
            .find(|r| r.variant.density == density && r.variant.eos == eos)
    };
    let bound = SPEED_MARGIN * ritter;
    let calm = |r: Option<&Run>| {
        r.is_some_and(|r| r.failure.is_none() && r.max_speed_before_impact <= bound)
    };
    let summation = find(DensityFormulation::Summation, Eos::Linear);
    let continuity = find(DensityFormulation::Continuity, Eos::Linear);
    let describe = |r: Option<&Run>| {
        r.map_or("not run".to_owned(), |r| match &r.failure {
            Some(_) => format!(
                "stopped at t = {:.3} s, {:.1} m/s",
                reached_time(r),
                r.max_speed
            ),
            None => format!(
                "completed, {:.2} m/s before the impact",
                r.max_speed_before_impact
            ),
        })
    };
    let verdict = match (calm(continuity), calm(summation)) {
        (true, false) => "removed",
        (true, true) => "no finding to remove at this size",
        (false, _) => "not removed",
    };
    SummaryRow::finding(
        CHECK,
        "continuity density removes the free-surface tension of the unclamped linear EOS: \
         unclamped continuity's largest speed before the impact",
        continuity.map_or(f64::NAN, |r| r.max_speed_before_impact),
        "m/s",
        format!(
            "**{verdict}** (if it completes at most {SPEED_MARGIN} x 2 sqrt(g H) = {bound:.2} m/s \
             and unclamped summation does not): summation {}",
            describe(summation)
        ),
    )
}
