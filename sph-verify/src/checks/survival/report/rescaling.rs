//! Rescaling: `survival_rescaling.csv`, the dimensionless figures against the volume, and
//! the summary rows.

use super::{SettledFigures, distinct_sets, failure, grouped_text};
use crate::checks::survival::rescaling::{
    ROUND_OFF, RescaleRun, Rescaling, SECTION, VOLUME_RATIOS, Variant,
};
use crate::checks::survival::{LITRE, Outcome};
use crate::plot::{Figure, Panel, Series};
use crate::report::{Criterion, Report, ReportError, SummaryRow, max_nan, min_nan};
use serde::Serialize;
use sph_core::survival::rescale::RescaleMode;
use sph_kernels::KernelSetName;
use std::path::PathBuf;

/// The variants compared with the base run.
const COMPARED: [Variant; 3] = [
    Variant::Rescaled(RescaleMode::KeepCount),
    Variant::Rescaled(RescaleMode::KeepSpacing),
    Variant::UnscaledSoundSpeed,
];

/// The first columns of `survival_rescaling.csv`, before the run's [`SettledFigures`].
#[derive(Debug, Serialize)]
struct RescaleRow {
    kernel_set: KernelSetName,
    volume_litres: f64,
    variant: &'static str,
    fluid_particles: usize,
    resolution_h_over_dx: f64,
    sound_speed_over_sqrt_g_h: f64,
    outcome: &'static str,
    failure: String,
    density_error: f64,
    density_error_minus_base: f64,
    pressure_error_minus_base: f64,
    settled_height_minus_base: f64,
}

/// The three dimensionless figures the study compares.
fn compared(f: &SettledFigures) -> [f64; 3] {
    [
        f.mean_density_ratio - 1.0,
        f.pressure_error,
        f.settled_height_over_h,
    ]
}

/// The base run's figures for `set`.
fn base(study: &Rescaling, set: KernelSetName) -> SettledFigures {
    let result = study
        .find(set, 1.0, Variant::Base)
        .map_or_else(|| Err(String::new()), |b| b.result.clone());
    SettledFigures::of(&result)
}

/// `run`'s compared figures minus its base run's.
fn differences(study: &Rescaling, run: &RescaleRun) -> [f64; 3] {
    let (own, base) = (
        compared(&SettledFigures::of(&run.result)),
        compared(&base(study, run.case.kernel_set)),
    );
    [own[0] - base[0], own[1] - base[1], own[2] - base[2]]
}

fn rescale_row(study: &Rescaling, run: &RescaleRun) -> (RescaleRow, SettledFigures) {
    let figures = SettledFigures::of(&run.result);
    let [density, pressure, height] = differences(study, run);
    let row = RescaleRow {
        kernel_set: run.case.kernel_set,
        volume_litres: run.case.volume_ratio * study.column.volume / LITRE,
        variant: run.case.variant.as_str(),
        fluid_particles: run.fluid_particles,
        resolution_h_over_dx: run.resolution,
        sound_speed_over_sqrt_g_h: run.sound_speed_ratio,
        outcome: Outcome::of(&run.result).as_str(),
        failure: failure(&run.result),
        density_error: figures.mean_density_ratio - 1.0,
        density_error_minus_base: density,
        pressure_error_minus_base: pressure,
        settled_height_minus_base: height,
    };
    (row, figures)
}

/// Writes `results/survival_rescaling.csv`, `plots/survival_rescaling.{png,svg}` and the
/// summary rows.
pub fn write_rescaling(report: &Report, study: &Rescaling) -> Result<Vec<PathBuf>, ReportError> {
    let mut files = vec![report.write_csv(
        "survival_rescaling.csv",
        study.runs.iter().map(|r| rescale_row(study, r)),
    )?];
    files.extend(report.save_figure("survival_rescaling", &figure(study))?);
    files.push(report.update_summary(SECTION, &summary_rows(study))?);
    Ok(files)
}

/// Per kernel set and figure, the figure against log10 of the volume, one curve per variant
/// through the base run at 1 l.
fn figure(study: &Rescaling) -> Figure {
    let labels = [
        "rho_mean / rho0 - 1",
        "pressure error / (rho0 g H)",
        "settled height H_s / H",
    ];
    let mut panels = Vec::new();
    for set in distinct_sets(study.runs.iter().map(|r| r.case.kernel_set)) {
        for (k, label) in labels.into_iter().enumerate() {
            let series = COMPARED
                .into_iter()
                .enumerate()
                .map(|(colour, variant)| {
                    let mut ratios = vec![(1.0, Variant::Base)];
                    ratios.extend(VOLUME_RATIOS.map(|r| (r, variant)));
                    ratios.sort_by(|a, b| a.0.total_cmp(&b.0));
                    Series {
                        label: variant.as_str().into(),
                        points: ratios
                            .into_iter()
                            .filter_map(|(ratio, v)| {
                                let run = study.find(set, ratio, v)?;
                                let litres = ratio * study.column.volume / LITRE;
                                Some((
                                    litres.log10(),
                                    compared(&SettledFigures::of(&run.result))[k],
                                ))
                            })
                            .collect(),
                        colour,
                    }
                })
                .collect();
            panels.push(Panel {
                title: format!("{set}: {label}"),
                x_label: "log10 volume (litres)".into(),
                y_label: label.into(),
                series,
                markers: true,
                ..Panel::default()
            });
        }
    }
    Figure {
        title: format!(
            "The 1-litre column (H/dx = {}, c = 10 sqrt(gH)) rescaled to 0.1 l and 10 l; count \
             kept is flat through the base",
            study.column.resolution
        ),
        panels,
        columns: 3,
    }
}

/// The largest |difference| from the base over the variant's runs and the three figures
/// (NaN if a run failed or there is none).
fn largest_difference(study: &Rescaling, variant: Variant) -> f64 {
    max_nan(
        study
            .runs
            .iter()
            .filter(|r| r.case.variant == variant)
            .flat_map(|r| differences(study, r).map(f64::abs)),
    )
}

/// The names of the three compared figures, for a summary.
const FIGURES: [&str; 3] = ["density error", "pressure error", "H_s/H"];

fn summary_rows(study: &Rescaling) -> Vec<SummaryRow> {
    let mut rows: Vec<SummaryRow> = COMPARED
        .into_iter()
        .map(|variant| variant_row(study, variant))
        .collect();
    rows.push(control_row(study));
    rows
}

/// Per variant: the largest |difference| of its runs from the base. Count kept is judged
/// (it must agree to round-off, NaN if a run failed: the first half of the notes' claim);
/// the others are findings over the runs that completed.
fn variant_row(study: &Rescaling, variant: Variant) -> SummaryRow {
    let runs: Vec<&RescaleRun> = study
        .runs
        .iter()
        .filter(|r| r.case.variant == variant)
        .collect();
    // The completed runs' differences, each with its figure and volume.
    let measured: Vec<(f64, usize, f64)> = runs
        .iter()
        .filter(|r| r.result.is_ok())
        .flat_map(|r| {
            let litres = r.case.volume_ratio * study.column.volume / LITRE;
            differences(study, r)
                .into_iter()
                .enumerate()
                .map(move |(k, d)| (d.abs(), k, litres))
        })
        .collect();
    let worst = measured
        .iter()
        .filter(|m| m.0.is_finite())
        .max_by(|a, b| a.0.total_cmp(&b.0));
    let worst_text = worst.map_or("no run completed".into(), |&(_, k, litres)| {
        format!("largest: {} at {litres} l", FIGURES[k])
    });
    let failed = failures(study, &runs);
    let failed_text = if failed.is_empty() {
        String::new()
    } else {
        format!("; {failed}")
    };
    let item = format!(
        "{}: largest abs(difference) from the 1-litre run (density error, pressure error, H_s/H at \
         0.1 l and 10 l)",
        variant.as_str()
    );
    match variant {
        Variant::Rescaled(RescaleMode::KeepCount) => SummaryRow::judged(
            SECTION,
            format!("notes: parameters re-derived for rescaling give the same results: {item}"),
            largest_difference(study, variant),
            "",
            Criterion::at_most(ROUND_OFF),
            format!(
                "c by sqrt(s): the same dimensionless run up to round-off; {worst_text}{failed_text}"
            ),
        ),
        Variant::Rescaled(RescaleMode::KeepSpacing) => SummaryRow::finding(
            SECTION,
            item,
            worst.map_or(f64::NAN, |w| w.0),
            "",
            format!(
                "the same g H/c^2 at another H/dx (resolution error); {worst_text}{failed_text}"
            ),
        ),
        _ => SummaryRow::finding(
            SECTION,
            item,
            worst.map_or(f64::NAN, |w| w.0),
            "",
            format!(
                "g H/c^2 is s times the base's, so the density excess scales by s; {worst_text}{failed_text}"
            ),
        ),
    }
}

/// The failed runs grouped by volume and kind, for a summary: "failed at 0.1 l (no interior
/// particles left): wendland-c2, cubic" ("" for none).
fn failures(study: &Rescaling, runs: &[&RescaleRun]) -> String {
    grouped_text(runs.iter().filter_map(|run| {
        let reason = run.result.as_ref().err()?;
        let kind = format!(
            "failed at {} l ({})",
            run.case.volume_ratio * study.column.volume / LITRE,
            super::failure_kind(reason)
        );
        Some((kind, run.case.kernel_set.to_string()))
    }))
}

/// The notes' claim, its second half: the control, count kept with the base's sound speed,
/// must not agree (its smallest abs(density error difference) above round-off), while count
/// kept agrees within round-off (the count-kept row).
fn control_row(study: &Rescaling) -> SummaryRow {
    let control = min_nan(
        study
            .runs
            .iter()
            .filter(|r| r.case.variant == Variant::UnscaledSoundSpeed)
            .map(|r| differences(study, r)[0].abs()),
    );
    SummaryRow::judged(
        SECTION,
        "notes: parameters re-derived for rescaling give the same results: the control (count \
         kept, c unscaled), smallest abs(density error difference) from the 1-litre run",
        control,
        "",
        Criterion::above(ROUND_OFF),
        format!(
            "must disagree beyond round-off while count kept agrees within {ROUND_OFF:e} (the count-kept \
             row)"
        ),
    )
}
