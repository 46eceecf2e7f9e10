//! The solvers check's tables, plots and summary rows.
//!
//! - `solvers_runs.csv`: one row per dam break and contender: wall time, steps, iterations,
//!   compression, the front against the experiment;
//! - `solvers_front.csv`: the fronts, `Z = x_front / a` against `T = t sqrt(2 g / a)`;
//! - `solvers_column.csv`: one row per column and contender: pressure errors per region,
//!   compression, how the run ended;
//! - `solvers_front.png/svg` (the fronts with Martin & Moyce's points), `solvers_cost.png/svg`
//!   (compression against wall time per simulated second, log-log; a failed run is marked in
//!   the legend),
//!   `solvers_column.png/svg` (the columns' pressure error against height).

use super::column::ColumnResult;
use super::dam_break::SolverRun;
use super::{NAME, SolversCheck};
use crate::checks::dynamics::dam_break::experiment::{Comparison, compare};
use crate::plot::{LogLogFigure, LogLogPanel, MeasuredFigure, MeasuredPanel, Panel, Series};
use crate::report::{Criterion, Report, ReportError, SummaryRow, max_nan};
use serde::Serialize;
use std::path::PathBuf;

/// Writes the check's tables, plots and summary rows.
pub fn write_solvers_report(
    report: &Report,
    check: &SolversCheck,
) -> Result<Vec<PathBuf>, ReportError> {
    let mut files = vec![
        report.write_csv(
            "solvers_runs.csv",
            check.dam_breaks.iter().map(|r| run_row(check, r)),
        )?,
        report.write_csv("solvers_front.csv", front_rows(check))?,
        report.write_csv("solvers_column.csv", check.columns.iter().map(column_row))?,
    ];
    files.extend(report.save_figure("solvers_front", &front_figure(check))?);
    files.extend(report.save_figure("solvers_cost", &cost_figure(check))?);
    files.extend(report.save_figure("solvers_column", &column_figure(check))?);
    files.push(report.update_summary(NAME, &summary_rows(check))?);
    Ok(files)
}

/// The run's front against Martin & Moyce's Table 2 (points before the far wall), for a
/// sound run.
pub fn front_comparison(check: &SolversCheck, run: &SolverRun) -> Option<Comparison> {
    let cap = run.run.scales.tank / run.run.scales.width;
    run.is_sound()
        .then(|| compare(&run.run.front_curve(), &check.experiment.front, cap))
        .flatten()
}

/// The baseline's (WCSPH at the scene's c) wall time per simulated second over `run`'s, in
/// the same dimension: how many times sooner `run` finishes.
pub fn speedup(check: &SolversCheck, run: &SolverRun) -> f64 {
    check
        .dam_breaks_in(run.run.case.dim)
        .find(|r| r.contender.is_baseline())
        .map_or(f64::NAN, |base| {
            base.seconds_per_simulated_second() / run.seconds_per_simulated_second()
        })
}

#[derive(Serialize)]
struct RunRow {
    dim: usize,
    a_over_dx: usize,
    contender: String,
    solver: &'static str,
    form: &'static str,
    walls: &'static str,
    sound_speed: f64,
    fluid_particles: usize,
    completed: bool,
    fluid_left_tank: bool,
    failure: String,
    simulated_time: f64,
    steps: u64,
    mean_dt: f64,
    wall_seconds: f64,
    seconds_per_simulated_second: f64,
    speedup_over_baseline: f64,
    ns_per_particle_step: f64,
    iterations_per_step: f64,
    max_iterations: u32,
    divergence_iterations_per_step: f64,
    solve_compression_mean: f64,
    solve_compression_max: f64,
    unconverged_steps: u64,
    compression_mean: f64,
    compression_max: f64,
    front_rms: Option<f64>,
    front_shift: Option<f64>,
    front_rms_shifted: Option<f64>,
}

fn run_row(check: &SolversCheck, r: &SolverRun) -> RunRow {
    let t = &r.tally;
    let implicit = r.contender.solver.is_implicit();
    let solve = |v: f64| if implicit { v } else { f64::NAN };
    let front = front_comparison(check, r);
    RunRow {
        dim: r.run.case.dim,
        a_over_dx: r.run.case.a_over_dx,
        contender: r.contender.label(r.sound_speed),
        solver: r.contender.solver.as_str(),
        form: r.contender.form.as_str(),
        walls: r.contender.walls.as_str(),
        sound_speed: r.sound_speed,
        fluid_particles: r.fluid_particles,
        completed: r.run.failure.is_none(),
        fluid_left_tank: r.run.left_tank(),
        failure: r.run.failure.clone().unwrap_or_default(),
        simulated_time: r.time,
        steps: r.run.steps,
        mean_dt: r.time / r.run.steps as f64,
        wall_seconds: r.step_seconds,
        seconds_per_simulated_second: r.seconds_per_simulated_second(),
        speedup_over_baseline: speedup(check, r),
        ns_per_particle_step: r.ns_per_particle_step(),
        iterations_per_step: solve(t.per_step(t.iterations as f64)),
        max_iterations: t.max_iterations,
        divergence_iterations_per_step: solve(t.per_step(t.divergence_iterations as f64)),
        solve_compression_mean: solve(t.per_step(t.solve_error)),
        solve_compression_max: solve(t.max_solve_error),
        unconverged_steps: t.unconverged,
        compression_mean: t.per_step(t.compression),
        compression_max: t.max_compression,
        front_rms: front.map(|c| c.rms),
        front_shift: front.map(|c| c.shift),
        front_rms_shifted: front.map(|c| c.rms_shifted),
    }
}

#[derive(Serialize)]
struct FrontRow {
    dim: usize,
    contender: String,
    time: f64,
    t_scaled: f64,
    z: f64,
}

fn front_rows(check: &SolversCheck) -> Vec<FrontRow> {
    check
        .dam_breaks
        .iter()
        .flat_map(|r| {
            let label = r.contender.label(r.sound_speed);
            let rate = r.run.scales.t_rate();
            r.run
                .front_curve()
                .into_iter()
                .map(move |(t_scaled, z)| FrontRow {
                    dim: r.run.case.dim,
                    contender: label.clone(),
                    time: t_scaled / rate,
                    t_scaled,
                    z,
                })
        })
        .collect()
}

#[derive(Serialize)]
struct ColumnRow {
    dim: usize,
    resolution: usize,
    contender: String,
    solver: &'static str,
    form: &'static str,
    walls: &'static str,
    sound_speed: f64,
    fluid_particles: usize,
    steps: u64,
    outcome: &'static str,
    l2_interior: Option<f64>,
    l2_wall: Option<f64>,
    l2_surface: Option<f64>,
    centre_drop_over_h: Option<f64>,
    core_mean_density_minus_1: Option<f64>,
    gradient_ratio: Option<f64>,
    max_speed_over_sqrt_gh: Option<f64>,
    profile_change: Option<f64>,
}

fn column_row(c: &ColumnResult) -> ColumnRow {
    let m = c.run.metrics;
    ColumnRow {
        dim: c.run.case.dim,
        resolution: c.run.case.resolution,
        contender: c.contender.label(c.sound_speed),
        solver: c.contender.solver.as_str(),
        form: c.contender.form.as_str(),
        walls: c.contender.walls.as_str(),
        sound_speed: c.sound_speed,
        fluid_particles: c.run.fluid_particles,
        steps: c.run.steps,
        outcome: c.run.outcome.as_str(),
        l2_interior: m.map(|m| m.l2_interior),
        l2_wall: m.map(|m| m.l2_wall),
        l2_surface: m.map(|m| m.l2_surface),
        centre_drop_over_h: c.centre_drop(),
        core_mean_density_minus_1: m.map(|m| m.mean_density_ratio - 1.0),
        gradient_ratio: m.map(|m| m.gradient_ratio),
        max_speed_over_sqrt_gh: m.map(|m| m.max_speed_ratio),
        profile_change: m.map(|m| m.profile_change),
    }
}

fn dims(check: &SolversCheck) -> Vec<usize> {
    check
        .config
        .dam_breaks
        .iter()
        .map(|&(dim, _)| dim)
        .collect()
}

fn front_figure(check: &SolversCheck) -> MeasuredFigure {
    let panels = dims(check)
        .into_iter()
        .map(|dim| MeasuredPanel {
            panel: Panel {
                title: format!("{dim}D dam break: the front"),
                x_label: "T = t sqrt(2 g / a)".into(),
                y_label: "Z = x_front / a".into(),
                series: check
                    .dam_breaks_in(dim)
                    .enumerate()
                    .map(|(colour, r)| Series {
                        label: r.contender.label(r.sound_speed),
                        points: r.run.front_curve(),
                        colour,
                    })
                    .collect(),
                y_range: Some(1.0..4.2),
                ..Panel::default()
            },
            measured: check
                .experiment
                .front
                .iter()
                .map(|p| (p.time, p.value))
                .collect(),
            measured_label: "Martin & Moyce 1952".into(),
            legend_left: true,
        })
        .collect();
    MeasuredFigure {
        title: "The dam break's front with each pressure solver".into(),
        panels,
        columns: 2,
    }
}

fn cost_figure(check: &SolversCheck) -> LogLogFigure {
    let panels = dims(check)
        .into_iter()
        .map(|dim| LogLogPanel {
            panel: Panel {
                title: format!("{dim}D dam break to t = {} s", check.config.end_time),
                x_label: format!(
                    "wall time per simulated second (s), {} threads",
                    check.threads
                ),
                y_label: "mean compression max(0, rho/rho0 - 1)".into(),
                series: check
                    .dam_breaks_in(dim)
                    .enumerate()
                    .map(|(colour, r)| Series {
                        label: cost_label(r),
                        points: vec![(
                            r.seconds_per_simulated_second(),
                            r.tally.per_step(r.tally.compression),
                        )],
                        colour,
                    })
                    .collect(),
                markers: true,
                ..Panel::default()
            },
        })
        .collect();
    LogLogFigure {
        title: "Cost against compression: WCSPH's sound speed against the implicit solvers".into(),
        panels,
        columns: 2,
    }
}

/// A run's legend entry in the cost plot: a run that failed is marked, with the time it
/// reached (its cost per simulated second is over that shorter time, its compression not that
/// of a finished run), and so is one that lost fluid over a wall.
fn cost_label(r: &SolverRun) -> String {
    let label = r.contender.label(r.sound_speed);
    match (&r.run.failure, r.run.left_tank()) {
        (Some(_), _) => format!("{label}: FAILED at t = {:.3} s", r.time),
        (None, true) => format!("{label}: fluid left the tank"),
        (None, false) => label,
    }
}

fn column_figure(check: &SolversCheck) -> crate::plot::Figure {
    let panels = check
        .config
        .columns
        .iter()
        .map(|s| {
            let runs: Vec<&ColumnResult> = check.columns_in(s.dim).collect();
            let scale = crate::checks::hydrostatic::Column::water().pressure_scale();
            Panel {
                title: format!("{}D column, H/dx = {}", s.dim, s.resolution),
                x_label: "height y / H".into(),
                y_label: "(p - rho0 g (H - y)) / (rho0 g H)".into(),
                series: runs
                    .iter()
                    .enumerate()
                    .map(|(colour, c)| Series {
                        label: c.contender.label(c.sound_speed),
                        points: c
                            .run
                            .profile
                            .iter()
                            .map(|b| (b.y, (b.pressure - b.reference) / scale))
                            .collect(),
                        colour,
                    })
                    .collect(),
                y_range: Some(-0.3..0.3),
                reference: Some((0.0, "incompressible water".into())),
                ..Panel::default()
            }
        })
        .collect();
    crate::plot::Figure {
        title: "The settled column's pressure error with each pressure solver".into(),
        panels,
        columns: 2,
    }
}

fn summary_rows(check: &SolversCheck) -> Vec<SummaryRow> {
    let mut rows = Vec::new();
    for dim in dims(check) {
        rows.extend(check.dam_breaks_in(dim).map(|r| cost_row(check, r)));
        rows.extend(
            check
                .dam_breaks_in(dim)
                .filter(|r| r.contender.form == sph_core::PressureForm::DensityWeighted)
                .map(|r| compression_row(check, r)),
        );
        rows.extend(tolerance_rows(check, dim));
        rows.extend(
            check
                .dam_breaks_in(dim)
                .filter(|r| r.contender.solver.is_implicit())
                .map(|r| pairing_row(check, r)),
        );
    }
    for s in &check.config.columns {
        rows.extend(
            check
                .columns_in(s.dim)
                .map(|c| column_summary_row(c, s.dim, s.resolution)),
        );
    }
    rows
}

/// "2D dam break (a/dx = 40, 3200 fluid particles, to t = 0.6 s)".
fn dam_break_title(check: &SolversCheck, dim: usize) -> String {
    let run = check.dam_breaks_in(dim).next();
    format!(
        "{dim}D dam break (a/dx = {}, {} fluid particles, to t = {} s)",
        run.map_or(0, |r| r.run.case.a_over_dx),
        run.map_or(0, |r| r.fluid_particles),
        check.config.end_time
    )
}

/// "; fluid left the tank", "; stopped at t = 0.312 s (blow-up)" or "" for a sound run.
fn outcome_text(r: &SolverRun) -> String {
    match (&r.run.failure, r.run.left_tank()) {
        (Some(_), _) => format!("; stopped at t = {:.3} s (blow-up)", r.time),
        (None, true) => "; fluid left the tank".into(),
        (None, false) => String::new(),
    }
}

/// One contender's wall time per simulated second (a finding: the machine's), with its
/// steps and how many times sooner than the baseline it finishes.
fn cost_row(check: &SolversCheck, r: &SolverRun) -> SummaryRow {
    let dim = r.run.case.dim;
    let baseline = check
        .dam_breaks_in(dim)
        .find(|b| b.contender.is_baseline())
        .map_or("the baseline".into(), |b| b.contender.label(b.sound_speed));
    let against = if r.contender.is_baseline() {
        "the baseline".to_owned()
    } else {
        format!("speed-up over {baseline}: {:.2}x", speedup(check, r))
    };
    let issue = if r.contender.solver == sph_core::PressureSolver::Dfsph
        && r.contender.form == sph_core::PressureForm::DensityWeighted
        && r.contender.walls == sph_core::WallTreatment::Adami
    {
        "; issue 14: SPlisHSPlasH's DFSPH 3.6-4x sooner than WCSPH c = 40 m/s in 2D"
    } else {
        ""
    };
    SummaryRow::finding(
        NAME,
        format!(
            "{}: wall time per simulated second, {}, {} threads",
            dam_break_title(check, dim),
            r.contender.label(r.sound_speed),
            check.threads
        ),
        r.seconds_per_simulated_second(),
        "s",
        format!("{} steps, {against}{}{issue}", r.run.steps, outcome_text(r)),
    )
}

/// One contender's mean compression of the summed densities: what a low sound speed costs.
fn compression_row(check: &SolversCheck, r: &SolverRun) -> SummaryRow {
    SummaryRow::finding(
        NAME,
        format!(
            "{}: mean compression max(0, rho/rho0 - 1), {}",
            dam_break_title(check, r.run.case.dim),
            r.contender.label(r.sound_speed)
        ),
        r.tally.per_step(r.tally.compression),
        "",
        format!(
            "largest particle {:.2e}{}; {}",
            r.tally.max_compression,
            outcome_text(r),
            if r.contender.solver.is_implicit() {
                "the implicit solvers should hold 1e-3"
            } else {
                "the notes: a low c makes the water compressible and too dense"
            }
        ),
    )
}

/// The implicit solves hold their tolerance: every implicit run completes with its fluid in
/// the tank, its solves' mean predicted compression within the tolerance, with no more than
/// 1 % of its steps unconverged (the runs report those steps rather than stop: a step at
/// the iteration cap is a cost of the settings, counted, not hidden). One judged row per
/// condition, each over every implicit run (NaN, failing, if there is none).
fn tolerance_rows(check: &SolversCheck, dim: usize) -> [SummaryRow; 3] {
    let tolerance = sph_core::PressureSolve::default().density_tolerance;
    let implicit: Vec<&SolverRun> = check
        .dam_breaks_in(dim)
        .filter(|r| r.contender.solver.is_implicit())
        .collect();
    let title = format!(
        "{}: the implicit solves hold their tolerance",
        dam_break_title(check, dim)
    );
    // The largest of `f` over the implicit runs (NaN if one is NaN or there is none) and the
    // run that has it.
    let worst = |f: &dyn Fn(&SolverRun) -> f64| {
        let value = max_nan(implicit.iter().map(|r| f(r)));
        (value, implicit.iter().find(|r| f(r) == value))
    };
    let label =
        |r: Option<&&SolverRun>| r.map_or("none".into(), |r| r.contender.label(r.sound_speed));
    let unsound = implicit.iter().filter(|r| !r.is_sound()).count();
    let (left, left_by) = worst(&|r| r.tally.per_step(r.tally.solve_error));
    let (unconverged, unconverged_by) =
        worst(&|r| 100.0 * r.tally.unconverged as f64 / r.tally.steps as f64);
    let unconverged_text = match unconverged_by {
        Some(r) if r.tally.unconverged > 0 => format!(
            "worst: {}, {} of {} steps",
            label(Some(r)),
            r.tally.unconverged,
            r.tally.steps
        ),
        Some(_) => "no step missed it".to_owned(),
        None => "no implicit run".to_owned(),
    };
    let iterations = implicit
        .iter()
        .map(|r| r.tally.per_step(r.tally.iterations as f64));
    let (fewest, most) = iterations.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
        (lo.min(v), hi.max(v))
    });
    [
        SummaryRow::judged(
            NAME,
            format!(
                "{title}: implicit runs that stopped or lost fluid (of {})",
                implicit.len()
            ),
            if implicit.is_empty() {
                f64::NAN
            } else {
                unsound as f64
            },
            "",
            Criterion::at_most(0.0),
            "every implicit run reaches the end time with its fluid in the tank",
        ),
        SummaryRow::judged(
            NAME,
            format!("{title}: largest mean predicted compression left by the solves"),
            left,
            "",
            Criterion::at_most(tolerance),
            format!(
                "worst: {}; {fewest:.2} to {most:.2} density iterations per step over the \
                 implicit runs",
                label(left_by)
            ),
        ),
        SummaryRow::judged(
            NAME,
            format!("{title}: largest share of steps whose solves missed the tolerance"),
            unconverged,
            "%",
            Criterion::at_most(1.0),
            format!(
                "{unconverged_text}; such a step is reported, not stopped: a cost of the settings"
            ),
        ),
    ]
}

/// An implicit contender's front against Martin & Moyce's (RMS in Z): the pairing's
/// difference, form A against pressure-sum, with its iterations and compression.
fn pairing_row(check: &SolversCheck, r: &SolverRun) -> SummaryRow {
    let front = front_comparison(check, r);
    SummaryRow::finding(
        NAME,
        format!(
            "{}: the implicit solvers' pairing, form A against pressure-sum: front RMS against \
             Martin & Moyce (Z < 4), {}",
            dam_break_title(check, r.run.case.dim),
            r.contender.label(r.sound_speed)
        ),
        front.map_or(f64::NAN, |c| c.rms),
        "",
        format!(
            "{}{:.2} iterations per step, mean compression {:.2e}",
            if front.is_none() {
                "no front fit; "
            } else {
                ""
            },
            r.tally.per_step(r.tally.iterations as f64),
            r.tally.per_step(r.tally.compression),
        ),
    )
}

/// A contender's settled column: its interior pressure error against incompressible water,
/// with the other regions' and the compression (centre-of-mass drop).
fn column_summary_row(c: &ColumnResult, dim: usize, resolution: usize) -> SummaryRow {
    let label = c.contender.label(c.sound_speed);
    let outcome = c.run.outcome.as_str();
    let text = match c.run.metrics {
        Some(m) => format!(
            "{outcome}; wall {:.3}, surface {:.3}; centre-of-mass drop {:.2e} H (the exact \
             column of sound speed c: g H / (3 c^2))",
            m.l2_wall,
            m.l2_surface,
            c.centre_drop().unwrap_or(f64::NAN)
        ),
        None => outcome.to_owned(),
    };
    SummaryRow::finding(
        NAME,
        format!(
            "{dim}D hydrostatic column, H/dx = {resolution}, muller set, linear-clamped: interior \
             pressure error against rho0 g (H - y) (relative L2), {label}"
        ),
        c.run.metrics.map_or(f64::NAN, |m| m.l2_interior),
        "",
        text,
    )
}
