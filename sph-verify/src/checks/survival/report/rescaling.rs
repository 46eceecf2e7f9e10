//! Rescaling: `survival_rescaling.csv`, the dimensionless figures against the volume, and
//! the summary rows.

use super::{SettledFigures, distinct_sets, failure, range_text, range_text_exp};
use crate::checks::survival::rescaling::{
    ROUND_OFF, RescaleRun, Rescaling, SECTION, VOLUME_RATIOS, Variant,
};
use crate::checks::survival::{LITRE, Outcome};
use crate::plot::{Figure, Panel, Series};
use crate::report::{Report, ReportError, SummaryRow, Verdict, max_nan, min_nan};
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

fn summary_rows(study: &Rescaling) -> Vec<SummaryRow> {
    let mut rows: Vec<SummaryRow> = COMPARED
        .into_iter()
        .map(|variant| variant_row(study, variant))
        .collect();
    rows.push(claim_row(study));
    rows
}

/// Per variant: its runs' differences from the base, per volume.
fn variant_row(study: &Rescaling, variant: Variant) -> SummaryRow {
    let per_volume: Vec<String> = VOLUME_RATIOS
        .into_iter()
        .map(|ratio| {
            let of: Vec<&RescaleRun> = study
                .runs
                .iter()
                .filter(|r| r.case.variant == variant && r.case.volume_ratio == ratio)
                .collect();
            let failed = of.iter().filter(|r| r.result.is_err()).count();
            let column = |k: usize| {
                let values = of.iter().map(|r| differences(study, r)[k]);
                match variant {
                    Variant::Rescaled(RescaleMode::KeepCount) => range_text_exp(values),
                    _ => range_text(values, 5),
                }
            };
            format!(
                "{} l: density error {}, pressure error {}, H_s/H {}{}",
                ratio * study.column.volume / LITRE,
                column(0),
                column(1),
                column(2),
                if failed > 0 {
                    format!(" ({failed} failed: {})", failures(&of))
                } else {
                    String::new()
                }
            )
        })
        .collect();
    let criterion = match variant {
        Variant::Rescaled(RescaleMode::KeepCount) => {
            format!("the same dimensionless run: |difference| <= {ROUND_OFF:e} (round-off)")
        }
        Variant::Rescaled(RescaleMode::KeepSpacing) => {
            "the same g H/c^2 at another H/dx: differs by the resolution error".into()
        }
        _ => "g H/c^2 is s times the base's: the density excess scales by s (must disagree)".into(),
    };
    let verdict = match variant {
        Variant::Rescaled(RescaleMode::KeepCount) => {
            Verdict::from_pass(largest_difference(study, variant) <= ROUND_OFF)
        }
        _ => Verdict::Finding,
    };
    SummaryRow::new(
        SECTION,
        format!(
            "{}: difference from the 1-litre run (figure minus base), per volume",
            variant.as_str()
        ),
        per_volume.join("; "),
        criterion,
        verdict,
    )
}

/// The failures' kinds, for a summary.
fn failures(runs: &[&RescaleRun]) -> String {
    let kinds: Vec<String> = runs
        .iter()
        .filter_map(|r| r.result.as_ref().err())
        .map(|reason| super::failure_kind(reason))
        .collect();
    kinds.join(", ")
}

/// The notes' claim: parameters re-derived for rescaling give the same dimensionless results.
fn claim_row(study: &Rescaling) -> SummaryRow {
    let kept = largest_difference(study, Variant::Rescaled(RescaleMode::KeepCount));
    let control = study
        .runs
        .iter()
        .filter(|r| r.case.variant == Variant::UnscaledSoundSpeed)
        .map(|r| differences(study, r)[0].abs());
    let control_min = min_nan(control);
    let spacing = largest_difference(study, Variant::Rescaled(RescaleMode::KeepSpacing));
    SummaryRow::new(
        SECTION,
        "notes: parameters re-derived for rescaling (0.1 l to 10 l) give the same dimensionless \
         results"
            .into(),
        format!(
            "count kept (c by sqrt(s)): largest |difference| {kept:.1e}; the control with c \
             unscaled: density error off by at least {control_min:.1e}; spacing kept: largest \
             |difference| {} (resolution)",
            if spacing.is_nan() {
                "none (a run failed)".to_string()
            } else {
                format!("{spacing:.3}")
            }
        ),
        format!("holds if count kept agrees within {ROUND_OFF:e} while the control does not"),
        Verdict::from_pass(kept <= ROUND_OFF && control_min > ROUND_OFF),
    )
}
