//! Too-dense water: `survival_too_dense.csv`, the density against sound speed and the
//! summary rows.

use super::{SettledFigures, density_text, distinct_sets, range_text, set_colour, settling_row};
use crate::checks::survival::SoundSpeed;
use crate::checks::survival::too_dense::{
    SECTION, TooDense, exact_interior_density_ratio, exact_interior_pressure,
};
use crate::plot::{Figure, Panel, Series};
use crate::report::{Report, ReportError, SummaryRow, Verdict, max_nan, min_nan};
use serde::Serialize;
use sph_core::params::STANDARD_GRAVITY;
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
    let column = &study.column;
    let mut rows: Vec<SummaryRow> = SoundSpeed::ALL
        .into_iter()
        .map(|speed| {
            let c = speed.value(column);
            let per_set: Vec<String> = study
                .runs
                .iter()
                .filter(|r| r.case.sound_speed == speed)
                .map(|r| format!("{} {}", r.case.kernel_set, density_text(&r.result)))
                .collect();
            SummaryRow::new(
                SECTION,
                format!(
                    "settled mean rho/rho0 over the interior, c = {} ({c:.2} m/s, g H/c^2 = \
                     {:.3}), lattice mass, linear EOS",
                    speed.as_str(),
                    STANDARD_GRAVITY * column.height() / (c * c)
                ),
                per_set.join("; "),
                format!(
                    "the exact linear-EOS column over the same interior: {:.4}",
                    exact_interior_density_ratio(column, c)
                ),
                Verdict::Finding,
            )
        })
        .collect();
    rows.push(claim_row(study));
    rows.push(pressure_row(study));
    rows
}

/// The runs at `speed` that reached the end of their window.
fn settled(
    study: &TooDense,
    speed: SoundSpeed,
) -> impl Iterator<Item = &sph_core::survival::calibration::Settled> {
    study
        .runs
        .iter()
        .filter(move |r| r.case.sound_speed == speed)
        .filter_map(|r| r.result.as_ref().ok())
}

/// The notes' claim: with c = 1 m/s the fluid settles too dense. It holds if every run at
/// 1 m/s measured a density excess at least twice the largest at `10 sqrt(g H)`.
fn claim_row(study: &TooDense) -> SummaryRow {
    let column = &study.column;
    let excess = |speed: SoundSpeed| settled(study, speed).map(|s| s.mean_density_ratio - 1.0);
    let over_exact = |speed: SoundSpeed| {
        let exact = exact_interior_density_ratio(column, speed.value(column)) - 1.0;
        range_text(excess(speed).map(|e| e / exact), 2)
    };
    let notes = study
        .runs
        .iter()
        .filter(|r| r.case.sound_speed == SoundSpeed::Notes);
    let failed = notes.clone().filter(|r| r.result.is_err()).count();
    let escaped = range_text(
        settled(study, SoundSpeed::Notes).map(|s| 100.0 * s.escaped_fraction),
        0,
    );
    let measured = notes.count() - failed;
    let verdict = match measured {
        0 => "not measurable",
        _ if failed == 0
            && min_nan(excess(SoundSpeed::Notes))
                > 2.0 * max_nan(excess(SoundSpeed::TenRootGh)) =>
        {
            "holds"
        }
        _ => "not supported",
    };
    let at_notes = match measured {
        0 => format!("all {failed} runs end with no interior particles (the fluid ran out)"),
        _ => format!(
            "{}lose {escaped} % of the fluid through the floor and what is left is too dense \
             by {} (rho/rho0 - 1)",
            match failed {
                0 => "the runs ".to_string(),
                _ => format!("{failed} runs end with no interior particles, the others "),
            },
            range_text(excess(SoundSpeed::Notes), 3)
        ),
    };
    SummaryRow::new(
        SECTION,
        "notes: with c = 1 m/s the fluid settles too dense".into(),
        format!(
            "{verdict}: at 1 m/s (below the free-fall speed sqrt(2 g H) = {:.2} m/s) {at_notes}, \
             against {} at 10 sqrt(gH); measured excess over the exact column's: 3 m/s {}, 10 \
             sqrt(gH) {}",
            column.free_fall_speed(),
            range_text(excess(SoundSpeed::TenRootGh), 4),
            over_exact(SoundSpeed::Three),
            over_exact(SoundSpeed::TenRootGh),
        ),
        "holds if the excess at 1 m/s is at least twice that at 10 sqrt(gH); the exact \
         column's excess is its compression, about g H/(2 c^2): 78 % at 1 m/s, 8.7 % at 3 m/s, \
         0.5 % at 10 sqrt(gH)"
            .into(),
        Verdict::Finding,
    )
}

/// Does the interior's pressure fluctuate around zero with the lattice mass (its time-mean
/// within [`NEAR_ZERO`] of `rho0 g H` at the two sound speeds where the walls hold)?
fn pressure_row(study: &TooDense) -> SummaryRow {
    let column = &study.column;
    let speeds = [SoundSpeed::Three, SoundSpeed::TenRootGh];
    let means = |speed: SoundSpeed| {
        settled(study, speed).map(|s| s.mean_pressure / column.pressure_scale())
    };
    let text: Vec<String> = speeds
        .into_iter()
        .map(|speed| {
            format!(
                "{} {} (exact {:.3})",
                speed.as_str(),
                range_text(means(speed), 3),
                exact_interior_pressure(column, speed.value(column))
            )
        })
        .collect();
    let largest = max_nan(speeds.into_iter().flat_map(means).map(f64::abs));
    SummaryRow::new(
        SECTION,
        "interior time-mean pressure / (rho0 g H) with the lattice mass: does p fluctuate around \
         zero?"
            .into(),
        format!(
            "{}: {}",
            if largest <= NEAR_ZERO { "yes" } else { "no" },
            text.join("; ")
        ),
        format!(
            "yes if within {NEAR_ZERO} of zero; a column at rest holds its weight, so its \
             interior mean is about 0.5 (rho0 g (H - y) averaged over the height)"
        ),
        Verdict::Finding,
    )
}

/// A time-mean pressure within this fraction of `rho0 g H` counts as fluctuating around
/// zero: a fifth of the hydrostatic mean 0.5.
const NEAR_ZERO: f64 = 0.1;
