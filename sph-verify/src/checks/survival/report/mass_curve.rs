//! Density against mass: `survival_mass_curve.csv`, the curves with the lattice and
//! calibrated masses marked, and the summary rows.

use super::{distinct_sets, extremes, range_text, set_colour, settling_row};
use crate::checks::survival::SoundSpeed;
use crate::checks::survival::calibration::CalibrationStudy;
use crate::checks::survival::mass_curve::{Linearity, MassCurve, SECTION, SOUND_SPEEDS, linearity};
use crate::plot::{Figure, Panel, Series};
use crate::report::{Report, ReportError, SummaryRow, min_nan};
use serde::Serialize;
use sph_kernels::KernelSetName;
use std::path::PathBuf;

/// The last column of `survival_mass_curve.csv`.
#[derive(Debug, Serialize)]
struct Proportional {
    /// The lattice mass's density times the mass ratio: density proportional to mass.
    proportional_density_ratio: f64,
}

/// Writes `results/survival_mass_curve.csv`, `plots/survival_mass_curve.{png,svg}` (with the
/// calibrated masses of `calibration`, where it converged) and the summary rows.
pub fn write_mass_curve(
    report: &Report,
    study: &MassCurve,
    calibration: Option<&CalibrationStudy>,
) -> Result<Vec<PathBuf>, ReportError> {
    let rows = study.runs.iter().map(|run| {
        let at_lattice = study
            .curve(run.case.kernel_set, run.case.sound_speed)
            .find(|r| r.case.mass_factor == 1.0)
            .and_then(|r| r.result.as_ref().ok())
            .map_or(f64::NAN, |s| s.mean_density_ratio);
        let (row, figures) = settling_row(&study.column, run);
        let proportional = Proportional {
            proportional_density_ratio: at_lattice * run.case.mass_factor,
        };
        (row, figures, proportional)
    });
    let mut files = vec![report.write_csv("survival_mass_curve.csv", rows)?];
    files.extend(report.save_figure("survival_mass_curve", &figure(study, calibration))?);
    files.push(report.update_summary(SECTION, &summary_rows(study))?);
    Ok(files)
}

/// The palette index of the lattice mass's mark (purple).
const LATTICE_MARK: usize = 5;

/// Per sound speed, the density and the height against the mass, per kernel set, with the
/// lattice mass and each converged calibration's mass marked by vertical lines.
fn figure(study: &MassCurve, calibration: Option<&CalibrationStudy>) -> Figure {
    let sets = distinct_sets(study.runs.iter().map(|r| r.case.kernel_set));
    let mut panels = Vec::new();
    for speed in SOUND_SPEEDS {
        for (quantity, pick) in [
            ("mean density rho / rho0", 1usize),
            ("settled height H_s / H", 2),
        ] {
            let value = |p: &(f64, f64, f64)| if pick == 1 { p.1 } else { p.2 };
            let mut series: Vec<Series> = sets
                .iter()
                .map(|&set| Series {
                    label: set.to_string(),
                    points: study
                        .points(set, speed)
                        .iter()
                        .map(|p| (p.0, value(p)))
                        .collect(),
                    colour: set_colour(set),
                })
                .collect();
            let values = series.iter().flat_map(|s| s.points.iter().map(|p| p.1));
            let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
                (lo.min(v), hi.max(v))
            });
            let (lo, hi) = if pick == 1 {
                (lo.min(1.0), hi)
            } else {
                (lo, hi)
            };
            let pad = 0.05 * (hi - lo).max(1e-6);
            // Room above the curves for the legend (a line per set and per mark).
            let span = (lo - pad, hi + (hi - lo).max(1e-6));
            let mark = |label: String, x: f64, colour| Series {
                label,
                points: vec![(x, span.0), (x, span.1)],
                colour,
            };
            series.push(mark("lattice mass".into(), 1.0, LATTICE_MARK));
            let mut marked = 0;
            for &set in &sets {
                let calibrated = calibration
                    .and_then(|c| c.of(set, speed))
                    .and_then(|run| Some(run.calibrated()?.mass / run.lattice_mass));
                if let Some(ratio) = calibrated {
                    marked += 1;
                    series.push(mark(
                        format!("{set} calibrated ({ratio:.3})"),
                        ratio,
                        set_colour(set),
                    ));
                }
            }
            panels.push(Panel {
                title: format!(
                    "{quantity}, c = {}{}",
                    speed.as_str(),
                    if marked == 0 {
                        " (no calibration converged)"
                    } else {
                        ""
                    }
                ),
                x_label: "mass / lattice mass".into(),
                y_label: quantity.into(),
                series,
                y_range: Some(span.0..span.1),
                reference: (pick == 1).then(|| (1.0, "rho0".into())),
                markers: true,
            });
        }
    }
    Figure {
        title: format!(
            "Density and height against mass (1 l, H/dx = {}, linear EOS); vertical: lattice \
             and calibrated masses",
            study.column.resolution
        ),
        panels,
        columns: 2,
    }
}

fn summary_rows(study: &MassCurve) -> Vec<SummaryRow> {
    let sets = distinct_sets(study.runs.iter().map(|r| r.case.kernel_set));
    let lo = study
        .runs
        .iter()
        .map(|r| r.case.mass_factor)
        .fold(f64::INFINITY, f64::min);
    let hi = study
        .runs
        .iter()
        .map(|r| r.case.mass_factor)
        .fold(0.0, f64::max);
    let mut rows = Vec::new();
    for speed in SOUND_SPEEDS {
        // Per set: the density's linearity, the height's elasticity, the points measured.
        let per_set: Vec<(Linearity, f64, usize)> = sets
            .iter()
            .map(|&set| {
                let points = study.points(set, speed);
                let density: Vec<(f64, f64)> = points.iter().map(|p| (p.0, p.1)).collect();
                let height: Vec<(f64, f64)> = points.iter().map(|p| (p.0, p.2)).collect();
                (
                    linearity(&density),
                    linearity(&height).elasticity,
                    points.len(),
                )
            })
            .collect();
        let runs = study
            .runs
            .iter()
            .filter(|r| r.case.sound_speed == speed)
            .count();
        let left_out = runs - per_set.iter().map(|p| p.2).sum::<usize>();
        let elasticities = per_set.iter().map(|p| p.0.elasticity);
        rows.push(SummaryRow::finding(
            SECTION,
            format!(
                "largest elasticity d ln rho / d ln m of the settled mean density (of {} kernel \
                 sets), {lo:.2} to {hi:.2} of the lattice mass, c = {} (least squares)",
                sets.len(),
                speed.as_str()
            ),
            extremes(elasticities.clone()).map_or(f64::NAN, |e| e.1),
            "",
            format!(
                "smallest {}; the height's {}; 1: rho proportional to m, 0: m changes only the \
                 volume{}",
                extremes(elasticities).map_or("none".into(), |e| format!("{:.3}", e.0)),
                range_text(per_set.iter().map(|p| p.1), 2),
                match left_out {
                    0 => String::new(),
                    1 => "; 1 failed run left out".to_owned(),
                    n => format!("; {n} failed runs left out"),
                },
            ),
        ));
        // The curves that have a deviation: a settled run at the lattice mass and another.
        let measured = per_set
            .iter()
            .filter(|p| p.2 >= 2)
            .map(|p| p.0.proportionality_deviation)
            .filter(|d| d.is_finite());
        let smallest = min_nan(measured.clone());
        rows.push(SummaryRow::finding(
            SECTION,
            format!(
                "notes: the dependence of density on mass is non-linear, c = {}: smallest over \
                 the kernel sets of the largest deviation abs(rho / (rho_lat m/m_lat) - 1)",
                speed.as_str()
            ),
            smallest,
            "",
            format!(
                "{} (holds above {NON_PROPORTIONAL}, 20 times the density's noise); largest \
                 distance of a point from the least-squares line {}",
                match smallest {
                    _ if measured.count() == 0 => "not measurable",
                    d if d > NON_PROPORTIONAL => "holds, not proportional",
                    _ => "not supported",
                },
                range_text(per_set.iter().map(|p| p.0.line_residual), 4),
            ),
        ));
    }
    rows.push(lowering_row(study, &sets, lo, hi));
    rows
}

/// A curve deviating from proportionality by more than this is not proportional: 20 times
/// the largest run-to-run noise of the settled density (a few 1e-4 at 10 sqrt(g H), 1e-3 at
/// 3 m/s, where the fluid rearranges more).
const NON_PROPORTIONAL: f64 = 0.02;

/// The notes' cure: lowering the mass lowers the settled density towards rho0. Its figure is
/// the smallest change of the density from the lightest to the heaviest mass over the
/// curves (NaN if a sound speed has none); it holds if every curve's density changes by at
/// least half of what proportionality would give.
fn lowering_row(study: &MassCurve, sets: &[KernelSetName], lo: f64, hi: f64) -> SummaryRow {
    let changes = |speed: SoundSpeed, pick: fn(&(f64, f64, f64)) -> f64| -> Vec<f64> {
        sets.iter()
            .filter_map(|&set| {
                let points = study.points(set, speed);
                let first = points.iter().find(|p| p.0 == lo)?;
                let last = points.iter().find(|p| p.0 == hi)?;
                Some(pick(last) - pick(first))
            })
            .collect()
    };
    let smallest = min_nan(SOUND_SPEEDS.map(|speed| min_nan(changes(speed, |p| p.1))));
    let bound = 0.5 * (hi - lo);
    SummaryRow::finding(
        SECTION,
        format!(
            "notes: lowering the mass brings the mean density towards rho0: smallest change of \
             rho/rho0 from {lo:.2} to {hi:.2} of the lattice mass (3 m/s and 10 sqrt(gH))"
        ),
        smallest,
        "",
        format!(
            "{} (holds from {bound:.3}, half of proportionality's): the mass changes the \
             volume, H_s/H by {}; at rest rho = rho0 (1 + g H_s/(2 c^2))",
            if smallest >= bound {
                "holds"
            } else {
                "does not hold"
            },
            range_text(
                SOUND_SPEEDS
                    .into_iter()
                    .flat_map(|speed| changes(speed, |p| p.2)),
                3
            ),
        ),
    )
}
