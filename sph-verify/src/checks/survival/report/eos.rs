//! The equation of state at the free surface: `survival_eos.csv`, the bar chart and the
//! summary rows.

use super::{Metric, SettledFigures, distinct_sets, grouped_text, settling_row, unsettled_note};
use crate::checks::dynamics::configuration::{EOSES, eos_name};
use crate::checks::survival::eos::{EosStudy, SECTION, SOUND_SPEED};
use crate::checks::survival::{Outcome, SettlingRun};
use crate::plot::{Bar, BarFigure, BarGroup, BarPanel};
use crate::report::{Report, ReportError, SummaryRow};
use sph_core::Eos;
use sph_kernels::KernelSetName;
use std::path::PathBuf;

/// Writes `results/survival_eos.csv`, `plots/survival_eos.{png,svg}` and the summary rows.
pub fn write_eos(report: &Report, study: &EosStudy) -> Result<Vec<PathBuf>, ReportError> {
    let mut files = vec![report.write_csv(
        "survival_eos.csv",
        study.runs.iter().map(|r| settling_row(&study.column, r)),
    )?];
    files.extend(report.save_figure("survival_eos", &figure(study))?);
    files.push(report.update_summary(SECTION, &summary_rows(study))?);
    Ok(files)
}

/// The palette index of an equation of state.
fn eos_colour(eos: Eos) -> usize {
    EOSES.iter().position(|&e| e == eos).unwrap_or(0)
}

/// The run of one kernel set and equation of state.
fn find(study: &EosStudy, set: KernelSetName, eos: Eos) -> Option<&SettlingRun> {
    study
        .runs
        .iter()
        .find(|r| r.case.kernel_set == set && r.case.eos == eos)
}

/// Density error, pressure error and largest speed per kernel set, one bar per equation of
/// state (a cross for a run that failed).
fn figure(study: &EosStudy) -> BarFigure {
    let metrics = [
        Metric::new("rho_mean / rho0 - 1", |f: &SettledFigures| {
            f.mean_density_ratio - 1.0
        }),
        Metric::new("pressure error / (rho0 g H)", |f: &SettledFigures| {
            f.pressure_error
        }),
        Metric::new("largest speed / sqrt(2 g H)", |f: &SettledFigures| {
            f.max_speed_over_free_fall
        })
        .with_reference(1.0, "free fall: unstable above"),
    ];
    let sets = distinct_sets(study.runs.iter().map(|r| r.case.kernel_set));
    let panels = metrics
        .into_iter()
        .map(|metric| BarPanel {
            title: metric.label.into(),
            x_label: "kernel set".into(),
            y_label: metric.label.into(),
            groups: sets
                .iter()
                .map(|&set| BarGroup {
                    label: set.to_string(),
                    bars: EOSES
                        .into_iter()
                        .map(|eos| {
                            let run = find(study, set, eos)?;
                            Some(Bar {
                                value: run
                                    .result
                                    .is_ok()
                                    .then(|| (metric.value)(&SettledFigures::of(&run.result))),
                                colour: eos_colour(eos),
                            })
                        })
                        .collect(),
                })
                .collect(),
            legend: EOSES
                .into_iter()
                .map(|eos| (eos_name(eos).into(), eos_colour(eos)))
                .collect(),
            missing_label: "failed (blow-up)".into(),
            reference: metric.reference,
        })
        .collect();
    BarFigure {
        title: format!(
            "Settling column with the lattice mass at c = {} (H/dx = {}): linear, clamped and \
             Tait (gamma 7) equations of state",
            SOUND_SPEED.as_str(),
            study.column.resolution
        ),
        panels,
        columns: 3,
    }
}

fn summary_rows(study: &EosStudy) -> Vec<SummaryRow> {
    let mut rows: Vec<SummaryRow> = distinct_sets(study.runs.iter().map(|r| r.case.kernel_set))
        .into_iter()
        .map(|set| {
            let runs: Vec<&SettlingRun> = EOSES
                .into_iter()
                .filter_map(|eos| find(study, set, eos))
                .collect();
            let settled = runs
                .iter()
                .filter(|r| Outcome::of(&r.result) == Outcome::Settled)
                .count();
            let figures: Vec<String> = runs
                .iter()
                .map(|run| match &run.result {
                    Ok(s) => format!(
                        "{} {:.4} ({:.3})",
                        eos_name(run.case.eos),
                        s.mean_density_ratio,
                        s.pressure_error
                    ),
                    Err(_) => format!("{} -", eos_name(run.case.eos)),
                })
                .collect();
            let unsettled = unsettled_note(runs.iter().copied(), |r| eos_name(r.case.eos).into());
            SummaryRow::finding(
                SECTION,
                format!(
                    "{set}: equations of state the column settles with (of {}: walls held, no \
                     speed above sqrt(2 g H)), lattice mass, c = {}",
                    runs.len(),
                    SOUND_SPEED.as_str()
                ),
                settled as f64,
                "",
                format!(
                    "rho/rho0 (pressure error) {}{}",
                    figures.join(", "),
                    if unsettled.is_empty() {
                        String::new()
                    } else {
                        format!("; {unsettled}")
                    }
                ),
            )
        })
        .collect();
    rows.push(separation_row(study));
    rows
}

/// What undoes a kernel set in the column, from the laws it settles with.
fn cause(study: &EosStudy, set: KernelSetName) -> &'static str {
    let ok =
        |eos| find(study, set, eos).is_some_and(|r| Outcome::of(&r.result) == Outcome::Settled);
    let [linear, clamped, tait] = EOSES.map(ok);
    match (linear, clamped || tait) {
        (true, _) if clamped && tait => "settles with every law",
        (false, true) => TENSION,
        (false, false) => "the kernel set (fails with every law)",
        (true, _) => "settles linear, not every other law",
    }
}

/// The cause of a set that fails with the linear EOS and settles clamped or with Tait.
const TENSION: &str = "the tension (fails linear, settles another law)";

/// Is a set's trouble in the column its kernel set's or the unclamped EOS's? Its figure is
/// the number of sets undone by the tension alone.
fn separation_row(study: &EosStudy) -> SummaryRow {
    let sets = distinct_sets(study.runs.iter().map(|r| r.case.kernel_set));
    let tension = sets
        .iter()
        .filter(|&&set| cause(study, set) == TENSION)
        .count();
    SummaryRow::finding(
        SECTION,
        format!(
            "the muller set thrown apart in a column, the kernel set or the unclamped linear EOS? \
             Kernel sets undone by the tension alone (of {})",
            sets.len()
        ),
        tension as f64,
        "",
        grouped_text(
            sets.iter()
                .map(|&set| (cause(study, set).to_owned(), set.to_string())),
        ),
    )
}
