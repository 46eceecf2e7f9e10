//! Too-dense water: `survival_too_dense.csv`, the density against sound speed and the
//! summary rows.

use super::{
    SettledFigures, distinct_sets, extremes, range_text, set_colour, settling_row, unsettled_note,
};
use crate::checks::survival::too_dense::{
    SECTION, TooDense, exact_interior_density_ratio, exact_interior_pressure,
};
use crate::checks::survival::{SettlingRun, SoundSpeed};
use crate::plot::{Figure, Panel, Series};
use crate::report::{Report, ReportError, SummaryRow, max_nan, min_nan};
use serde::Serialize;
use sph_core::params::STANDARD_GRAVITY;
use sph_core::survival::calibration::Settled;
use std::path::PathBuf;

/// The last columns of `survival_too_dense.csv`: the continuum column's figures.
#[derive(Debug, Serialize)]
struct ExactColumn {
    exact_interior_density_ratio: f64,
    exact_interior_pressure_over_rho0_g_h: f64,
    exact_column_density_ratio: f64,
}

/// Writes `results/survival_too_dense.csv`, `plots/survival_too_dense.{png,svg}` and the
/// summary rows.
pub fn write_too_dense(report: &Report, study: &TooDense) -> Result<Vec<PathBuf>, ReportError> {
    let column = &study.column;
    let rows = study.runs.iter().map(|run| {
        let c = run.case.sound_speed.value(column);
        let (row, figures) = settling_row(column, run);
        let exact = ExactColumn {
            exact_interior_density_ratio: exact_interior_density_ratio(column, c),
            exact_interior_pressure_over_rho0_g_h: exact_interior_pressure(column, c),
            exact_column_density_ratio: column.physical(c).mean_density_ratio(),
        };
        (row, figures, exact)
    });
    let mut files = vec![report.write_csv("survival_too_dense.csv", rows)?];
    files.extend(report.save_figure("survival_too_dense", &figure(study))?);
    files.push(report.update_summary(SECTION, &summary_rows(study))?);
    Ok(files)
}

/// Points of the continuum column's curve (few: the panels mark every point).
const EXACT_POINTS: u32 = 16;

/// The settled density, the interior's mean pressure and the escaped fraction against
/// log10 c, per kernel set, with the continuum column's.
fn figure(study: &TooDense) -> Figure {
    let column = &study.column;
    let sets: Vec<_> = distinct_sets(study.runs.iter().map(|r| r.case.kernel_set));
    let curve = |value: fn(&SettledFigures) -> f64| -> Vec<Series> {
        sets.iter()
            .map(|&set| Series {
                label: set.to_string(),
                points: study
                    .runs
                    .iter()
                    .filter(|r| r.case.kernel_set == set)
                    .map(|r| {
                        let c = r.case.sound_speed.value(column);
                        (c.log10(), value(&SettledFigures::of(&r.result)))
                    })
                    .collect(),
                colour: set_colour(set),
            })
            .collect()
    };
    // The continuum column from 0.8 m/s to 15 m/s.
    let exact = |value: fn(&crate::checks::survival::LitreColumn, f64) -> f64| Series {
        label: "exact column (linear EOS)".into(),
        points: (0..=EXACT_POINTS)
            .map(|i| {
                let log_c = 0.8f64.log10()
                    + f64::from(i) / f64::from(EXACT_POINTS) * (15.0f64 / 0.8).log10();
                (log_c, value(column, 10f64.powf(log_c)))
            })
            .collect(),
        colour: 5,
    };
    let x_label = "log10 c (m/s): 1 m/s, 3 m/s, 10 sqrt(gH)".to_string();
    let mut density = curve(|f| f.mean_density_ratio);
    density.push(exact(exact_interior_density_ratio));
    let mut pressure = curve(|f| f.mean_pressure_over_rho0_g_h);
    pressure.push(exact(exact_interior_pressure));
    Figure {
        title: format!(
            "Settled 1-litre column (H/dx = {}), lattice mass, linear EOS: interior means over \
             the window",
            column.resolution
        ),
        panels: vec![
            Panel {
                title: "mean density".into(),
                x_label: x_label.clone(),
                y_label: "rho / rho0".into(),
                series: density,
                reference: Some((1.0, "rho0".into())),
                markers: true,
                ..Panel::default()
            },
            Panel {
                title: "mean pressure (zero: p fluctuates around zero)".into(),
                x_label: x_label.clone(),
                y_label: "p / (rho0 g H)".into(),
                series: pressure,
                reference: Some((0.0, "zero".into())),
                markers: true,
                ..Panel::default()
            },
            Panel {
                title: "fluid escaped through a wall".into(),
                x_label,
                y_label: "fraction of the fluid".into(),
                series: curve(|f| f.escaped_fraction),
                markers: true,
                ..Panel::default()
            },
        ],
        columns: 3,
    }
}

fn summary_rows(study: &TooDense) -> Vec<SummaryRow> {
    let mut rows: Vec<SummaryRow> = SoundSpeed::ALL
        .into_iter()
        .map(|speed| density_row(study, speed))
        .collect();
    rows.push(claim_row(study));
    rows.push(pressure_row(study));
    rows
}

/// The runs at `speed`.
fn at(study: &TooDense, speed: SoundSpeed) -> impl Iterator<Item = &SettlingRun> + Clone {
    study
        .runs
        .iter()
        .filter(move |r| r.case.sound_speed == speed)
}

/// The runs at `speed` that reached the end of their window.
fn settled(study: &TooDense, speed: SoundSpeed) -> impl Iterator<Item = &Settled> + Clone {
    at(study, speed).filter_map(|r| r.result.as_ref().ok())
}

/// The largest settled density over the kernel sets at `speed` (NaN if no run reached the
/// end of its window), against the exact column's over the same interior.
fn density_row(study: &TooDense, speed: SoundSpeed) -> SummaryRow {
    let column = &study.column;
    let c = speed.value(column);
    let exact = exact_interior_density_ratio(column, c);
    let densities = settled(study, speed).map(|s| s.mean_density_ratio);
    let runs = at(study, speed).count();
    let unsettled = unsettled_note(at(study, speed), |r| r.case.kernel_set.to_string());
    let text = match extremes(densities.clone()) {
        None => format!("{unsettled}; the exact linear-EOS column {exact:.4}"),
        Some((lo, _)) => {
            let over_exact = range_text(densities.map(|d| (d - 1.0) / (exact - 1.0)), 2);
            format!(
                "smallest {lo:.4}; the exact linear-EOS column {exact:.4}, the excess {over_exact} \
                 times its{}",
                if unsettled.is_empty() {
                    String::new()
                } else {
                    format!("; {unsettled}")
                }
            )
        }
    };
    SummaryRow::finding(
        SECTION,
        format!(
            "largest settled mean rho/rho0 over the interior (of {runs} kernel sets), c = {} \
             ({c:.2} m/s, g H/c^2 = {:.3}), lattice mass, linear EOS",
            speed.as_str(),
            STANDARD_GRAVITY * column.height() / (c * c)
        ),
        max_nan(settled(study, speed).map(|s| s.mean_density_ratio)),
        "",
        text,
    )
}

/// The notes' claim: with c = 1 m/s the fluid settles too dense. Its figure is the smallest
/// density excess at 1 m/s over the largest at `10 sqrt(g H)` (NaN if no run at 1 m/s
/// measured one); it holds if every run at 1 m/s measured an excess at least twice the
/// largest at `10 sqrt(g H)`.
fn claim_row(study: &TooDense) -> SummaryRow {
    let column = &study.column;
    let excess = |speed: SoundSpeed| settled(study, speed).map(|s| s.mean_density_ratio - 1.0);
    let runs = at(study, SoundSpeed::Notes).count();
    let failed = at(study, SoundSpeed::Notes)
        .filter(|r| r.result.is_err())
        .count();
    let (smallest, largest) = (
        min_nan(excess(SoundSpeed::Notes)),
        max_nan(excess(SoundSpeed::TenRootGh)),
    );
    let verdict = match runs - failed {
        0 => "not measurable",
        _ if failed == 0 && smallest > 2.0 * largest => "holds",
        _ => "not supported",
    };
    let at_notes = match runs - failed {
        0 => format!("all {runs} runs end with no interior particles"),
        _ => format!(
            "{failed} of {runs} runs end with no interior particles, the others lose {} % of the \
             fluid",
            range_text(
                settled(study, SoundSpeed::Notes).map(|s| 100.0 * s.escaped_fraction),
                0
            )
        ),
    };
    SummaryRow::finding(
        SECTION,
        "notes: with c = 1 m/s the fluid settles too dense: smallest rho/rho0 - 1 at 1 m/s over \
         the largest at 10 sqrt(gH)",
        smallest / largest,
        "",
        format!(
            "{verdict} (holds above 2, every run measured): at 1 m/s, below the free-fall speed \
             {:.2} m/s, {at_notes}",
            column.free_fall_speed()
        ),
    )
}

/// Does the interior's pressure fluctuate around zero with the lattice mass? The largest
/// |time-mean| over `rho0 g H` at the two sound speeds where the walls hold: yes if within
/// [`NEAR_ZERO`].
fn pressure_row(study: &TooDense) -> SummaryRow {
    let column = &study.column;
    let speeds = [SoundSpeed::Three, SoundSpeed::TenRootGh];
    let means = |speed: SoundSpeed| {
        settled(study, speed).map(|s| s.mean_pressure / column.pressure_scale())
    };
    let largest = max_nan(speeds.into_iter().flat_map(means).map(f64::abs));
    let [three, ten] = speeds.map(|speed| exact_interior_pressure(column, speed.value(column)));
    SummaryRow::finding(
        SECTION,
        "largest abs(interior time-mean p) with the lattice mass, c = 3 m/s and 10 sqrt(gH): does \
         p fluctuate around zero?",
        largest,
        "rho0 g H",
        format!(
            "{} (yes within {NEAR_ZERO}); a column at rest holds its weight: the exact column's \
             {three:.3} at 3 m/s, {ten:.3} at 10 sqrt(gH)",
            if largest <= NEAR_ZERO { "yes" } else { "no" },
        ),
    )
}

/// A time-mean pressure within this fraction of `rho0 g H` counts as fluctuating around
/// zero: a fifth of the hydrostatic mean 0.5.
const NEAR_ZERO: f64 = 0.1;
