//! The damping study's CSV tables, plots and summary rows.
//!
//! The verdict rules, fixed before the numbers:
//! - "damps better" (Taylor-Green): the `muller` set's Müller-viscosity decay-rate error
//!   `|fitted / exact - 1|` of the kinetic energy in the early window, at h = 2 dx, the finest
//!   resolution, the worst over the symmetric forms (a run that stopped counts as infinite),
//!   is the smallest of the kernel sets: supported; otherwise not supported.
//! - "damps better" (random field): the `muller` set's kinetic energy at the end over its
//!   initial value is the smallest of the sets (it removed the most energy at the same mu):
//!   supported; otherwise not supported.
//! - "a more stable viscosity" (random field): the `muller` set's largest stable dt exceeds
//!   every other set's by more than the bisection's width (5 %): supported; otherwise not
//!   supported.
//! - monotone: see [`super::decay::Rise`]; reported per set, with the largest rise.

use super::DampingCheck;
use super::decay::MONOTONE_TOLERANCE;
use super::random_field::{self, RandomFieldRun};
use super::taylor_green::{self, TaylorGreenRun, ViscosityModel, Window};
use crate::plot::{Figure, Panel, Series};
use crate::report::{Report, ReportError, SummaryRow, max_nan};
use serde::Serialize;
use sph_core::{PressureForm, Viscosity};
use sph_kernels::KernelSetName;
use std::path::PathBuf;

/// One Taylor-Green run in `damping.csv`.
#[derive(Debug, Serialize)]
struct TaylorGreenRow {
    kernel_set: String,
    form: String,
    viscosity: ViscosityModel,
    side: usize,
    support_ratio: f64,
    h: f64,
    nu: f64,
    alpha: Option<f64>,
    dt: f64,
    lattice_rate_ratio: f64,
    early_window_end: f64,
    early_energy_rate: f64,
    early_energy_rate_ratio: f64,
    early_speed_rate_ratio: f64,
    late_window_end: f64,
    late_energy_rate: f64,
    late_energy_rate_ratio: f64,
    late_speed_rate_ratio: f64,
    energy_rate_exact: f64,
    speed_rate_exact: f64,
    reached_time: f64,
    final_energy_ratio: f64,
    final_energy_exact: f64,
    failure: String,
}

fn taylor_green_row(run: &TaylorGreenRun) -> TaylorGreenRow {
    let case = &run.case;
    let alpha = match case.params().viscosity {
        Viscosity::Artificial { alpha, .. } => Some(alpha),
        _ => None,
    };
    let (first, last) = (run.samples[0], run.samples[run.samples.len() - 1]);
    TaylorGreenRow {
        kernel_set: case.kernel_set.to_string(),
        form: case.form.to_string(),
        viscosity: case.viscosity,
        side: case.side,
        support_ratio: case.support_ratio,
        h: case.h(),
        nu: case.nu,
        alpha,
        dt: run.dt,
        lattice_rate_ratio: case.lattice_rate_ratio(),
        early_window_end: Window::Early.bounds(run.end_time).1,
        early_energy_rate: run.energy_rate(Window::Early),
        early_energy_rate_ratio: run.energy_rate_ratio(Window::Early),
        early_speed_rate_ratio: run.speed_rate_ratio(Window::Early),
        late_window_end: Window::Late.bounds(run.end_time).1,
        late_energy_rate: run.energy_rate(Window::Late),
        late_energy_rate_ratio: run.energy_rate_ratio(Window::Late),
        late_speed_rate_ratio: run.speed_rate_ratio(Window::Late),
        energy_rate_exact: taylor_green::exact_energy_rate(),
        speed_rate_exact: taylor_green::exact_speed_rate(),
        reached_time: last.t,
        final_energy_ratio: last.kinetic / first.kinetic,
        final_energy_exact: (-taylor_green::exact_energy_rate() * last.t).exp(),
        failure: run.failure.clone().unwrap_or_default(),
    }
}

/// One sample of a Taylor-Green run in `damping_series.csv`.
#[derive(Debug, Serialize)]
struct TaylorGreenSampleRow {
    kernel_set: String,
    form: String,
    viscosity: ViscosityModel,
    side: usize,
    support_ratio: f64,
    t: f64,
    energy_ratio: f64,
    energy_exact: f64,
    max_speed: f64,
    max_speed_exact: f64,
}

fn taylor_green_samples(run: &TaylorGreenRun) -> impl Iterator<Item = TaylorGreenSampleRow> + '_ {
    let (first, case) = (run.samples[0], &run.case);
    run.samples.iter().map(move |s| TaylorGreenSampleRow {
        kernel_set: case.kernel_set.to_string(),
        form: case.form.to_string(),
        viscosity: case.viscosity,
        side: case.side,
        support_ratio: case.support_ratio,
        t: s.t,
        energy_ratio: s.kinetic / first.kinetic,
        energy_exact: (-taylor_green::exact_energy_rate() * s.t).exp(),
        max_speed: s.max_speed,
        max_speed_exact: first.max_speed * (-taylor_green::exact_speed_rate() * s.t).exp(),
    })
}

/// One random-field run in `damping_random.csv`.
#[derive(Debug, Serialize)]
struct RandomFieldRow {
    kernel_set: String,
    side: usize,
    nu: f64,
    dt: f64,
    decay_rate: f64,
    final_energy_ratio: f64,
    monotone: bool,
    largest_rise: f64,
    rise_at: f64,
    rises: usize,
    stable_dt: Option<f64>,
    unstable_dt: Option<f64>,
    stable_dt_over_h_c: Option<f64>,
    stability_time: f64,
    failure: String,
}

fn random_field_row(run: &RandomFieldRun) -> RandomFieldRow {
    let scale = run.case.acoustic_step();
    RandomFieldRow {
        kernel_set: run.case.kernel_set.to_string(),
        side: run.case.side,
        nu: run.case.nu,
        dt: run.dt,
        decay_rate: run.decay_rate(),
        final_energy_ratio: run.final_ratio(),
        monotone: run.is_monotone(),
        largest_rise: run.rise.largest,
        rise_at: run.rise.at,
        rises: run.rise.count,
        stable_dt: run.stability.stable,
        unstable_dt: run.stability.unstable,
        stable_dt_over_h_c: run.stability.stable.map(|dt| dt / scale),
        stability_time: random_field::STABILITY_TIME,
        failure: run.trajectory.failure.clone().unwrap_or_default(),
    }
}

/// One step of a random-field run in `damping_random_series.csv`.
#[derive(Debug, Serialize)]
struct RandomSampleRow {
    kernel_set: String,
    t: f64,
    energy_ratio: f64,
}

fn random_samples(run: &RandomFieldRun) -> impl Iterator<Item = RandomSampleRow> + '_ {
    let series = &run.trajectory.kinetic;
    series.iter().map(move |&(t, ke)| RandomSampleRow {
        kernel_set: run.case.kernel_set.to_string(),
        t,
        energy_ratio: ke / series[0].1,
    })
}

/// Writes the study's CSV tables, plots and summary rows.
pub fn write_damping_report(
    report: &Report,
    check: &DampingCheck,
) -> Result<Vec<PathBuf>, ReportError> {
    let tg = &check.taylor_green;
    let random = &check.random_field;
    let mut files = vec![
        report.write_csv("damping.csv", tg.iter().map(taylor_green_row))?,
        report.write_csv(
            "damping_series.csv",
            tg.iter().flat_map(taylor_green_samples),
        )?,
        report.write_csv("damping_random.csv", random.iter().map(random_field_row))?,
        report.write_csv(
            "damping_random_series.csv",
            random.iter().flat_map(random_samples),
        )?,
    ];
    if !tg.is_empty() {
        files.extend(report.save_figure("damping_taylor_green", &taylor_green_figure(check))?);
    }
    if !random.is_empty() {
        files.extend(report.save_figure("damping_random", &random_figure(check))?);
    }
    files.push(report.update_summary(super::SECTION, &summary_rows(check))?);
    Ok(files)
}

/// `log10(y)`, the plots' axis (NaN for y <= 0, left out of the drawing).
fn log10(y: f64) -> f64 {
    if y > 0.0 { y.log10() } else { f64::NAN }
}

/// The runs of a set drawn in the Taylor-Green figure: form A at the finest resolution, each
/// viscosity at h = 2 dx and Müller's at the widest support.
fn drawn_runs(check: &DampingCheck, set: KernelSetName) -> Vec<&TaylorGreenRun> {
    let finest = check.config.sides.iter().copied().max().unwrap_or(0);
    let widest = check
        .config
        .sweeps
        .iter()
        .map(|s| s.support_ratio)
        .fold(f64::NAN, f64::max);
    check
        .taylor_green
        .iter()
        .filter(|r| {
            let c = &r.case;
            c.kernel_set == set
                && c.form == PressureForm::DensityWeighted
                && c.side == finest
                && (c.support_ratio == 2.0
                    || (c.support_ratio == widest && c.viscosity == ViscosityModel::Muller))
        })
        .collect()
}

fn taylor_green_figure(check: &DampingCheck) -> Figure {
    let panels = check
        .config
        .kernel_sets
        .iter()
        .map(|&set| {
            let runs = drawn_runs(check, set);
            let mut series: Vec<Series> = runs
                .iter()
                .enumerate()
                .map(|(k, run)| Series {
                    label: format!(
                        "{}, h = {} dx, N = {}{}",
                        run.case.viscosity,
                        run.case.support_ratio,
                        run.case.side,
                        if run.failure.is_some() {
                            " (stopped)"
                        } else {
                            ""
                        }
                    ),
                    points: run
                        .samples
                        .iter()
                        .map(|s| (s.t, log10(s.kinetic / run.samples[0].kinetic)))
                        .collect(),
                    colour: k + 1,
                })
                .collect();
            let end = check.config.end_time;
            series.push(Series {
                label: "exact exp(-16 pi^2 t / Re)".into(),
                points: (0..=50)
                    .map(|k| {
                        let t = end * k as f64 / 50.0;
                        (t, log10((-taylor_green::exact_energy_rate() * t).exp()))
                    })
                    .collect(),
                colour: 0,
            });
            Panel {
                title: format!("{set}, form A"),
                x_label: "t (s)".into(),
                y_label: "log10 KE / KE0".into(),
                series,
                y_range: Some(-3.0..0.5),
                ..Panel::default()
            }
        })
        .collect();
    Figure {
        title: format!(
            "Taylor-Green vortex, Re = {}: kinetic energy against the exact decay",
            taylor_green::REYNOLDS
        ),
        panels,
        columns: 2,
    }
}

fn random_figure(check: &DampingCheck) -> Figure {
    let series = check
        .random_field
        .iter()
        .enumerate()
        .map(|(k, run)| Series {
            label: format!(
                "{}{}",
                run.case.kernel_set,
                if run.trajectory.failure.is_some() {
                    " (blew up)"
                } else {
                    ""
                }
            ),
            points: random_samples(run)
                .map(|s| (s.t, log10(s.energy_ratio)))
                .collect(),
            colour: k,
        })
        .collect();
    let nu = check.random_field.first().map_or(f64::NAN, |r| r.case.nu);
    Figure {
        title: format!("Random field in a closed box, nu = {nu} m^2/s"),
        panels: vec![Panel {
            title: "kinetic energy (every step)".into(),
            x_label: "t (s)".into(),
            y_label: "log10 KE / KE0".into(),
            series,
            ..Panel::default()
        }],
        columns: 1,
    }
}

fn summary_rows(check: &DampingCheck) -> Vec<SummaryRow> {
    let mut rows = Vec::new();
    if !check.taylor_green.is_empty() {
        rows.extend(rate_rows(check));
        rows.extend(taylor_green_claim(check));
    }
    if !check.random_field.is_empty() {
        rows.extend(random_rows(check));
    }
    rows
}

/// The runs of one set, form, viscosity and support ratio, by resolution.
fn by_side(
    check: &DampingCheck,
    set: KernelSetName,
    form: PressureForm,
    viscosity: ViscosityModel,
    ratio: f64,
) -> Vec<&TaylorGreenRun> {
    let mut runs: Vec<&TaylorGreenRun> = check
        .taylor_green
        .iter()
        .filter(|r| {
            let c = &r.case;
            c.kernel_set == set
                && c.form == form
                && c.viscosity == viscosity
                && c.support_ratio == ratio
        })
        .collect();
    runs.sort_by_key(|r| r.case.side);
    runs
}

/// A run's energy-rate ratio in `window`, "0.953", or "stopped at t = 0.20 s" if it stopped
/// before the window's end.
fn rate_text(run: &TaylorGreenRun, window: Window) -> String {
    if run.covers(window) {
        format!("{:.3}", run.energy_rate_ratio(window))
    } else {
        format!(
            "stopped at t = {:.2} s",
            run.samples[run.samples.len() - 1].t
        )
    }
}

/// The observed order of the energy-rate error `|ratio - 1|` from the coarsest to the finest
/// run, ", order 0.27", or nothing if it is not finite (a run stopped, or no change).
fn order_text(runs: &[&TaylorGreenRun], window: Window) -> String {
    let [coarse, .., fine] = runs else {
        return String::new();
    };
    let (e0, e1) = (
        (coarse.energy_rate_ratio(window) - 1.0).abs(),
        (fine.energy_rate_ratio(window) - 1.0).abs(),
    );
    let order = (e0 / e1).ln() / (fine.case.side as f64 / coarse.case.side as f64).ln();
    if order.is_finite() {
        format!(", order {order:.2}")
    } else {
        String::new()
    }
}

/// Per support ratio, viscosity and set (form A): the early window's energy-rate ratio at
/// the finest resolution (NaN if that run stopped before the window's end), with the
/// coarsest's, the observed order, the late window's and the lattice operator's ratio.
fn rate_rows(check: &DampingCheck) -> Vec<SummaryRow> {
    let mut rows = Vec::new();
    let form = PressureForm::DensityWeighted;
    for sweep in &check.config.sweeps {
        for &viscosity in &check.config.viscosities {
            for &set in &check.config.kernel_sets {
                let runs = by_side(check, set, form, viscosity, sweep.support_ratio);
                let (Some(&coarse), Some(&fine)) = (runs.first(), runs.last()) else {
                    continue;
                };
                let coarse_text = |window| {
                    if runs.len() < 2 {
                        String::new()
                    } else {
                        format!(
                            "N = {}: {}{}",
                            coarse.case.side,
                            rate_text(coarse, window),
                            order_text(&runs, window)
                        )
                    }
                };
                let lattice = if viscosity == ViscosityModel::Muller {
                    format!(
                        "; on the initial lattice {:.3}",
                        fine.case.lattice_rate_ratio()
                    )
                } else {
                    String::new()
                };
                rows.push(SummaryRow::finding(
                    super::SECTION,
                    format!(
                        "Taylor-Green Re = {}, {viscosity} viscosity, h = {} dx, form A, {set}: \
                         fitted / exact ({:.3}/s) KE decay rate, early window (to {:.3} s), N = {}",
                        taylor_green::REYNOLDS,
                        sweep.support_ratio,
                        taylor_green::exact_energy_rate(),
                        taylor_green::strain_time(),
                        fine.case.side
                    ),
                    fine.energy_rate_ratio(Window::Early),
                    "",
                    format!(
                        "{}; late window (to {} s) {} ({}){lattice}",
                        coarse_text(Window::Early),
                        check.config.end_time,
                        rate_text(fine, Window::Late),
                        coarse_text(Window::Late)
                    ),
                ));
            }
        }
    }
    rows
}

/// The claim's runs of a set: h = 2 dx, the finest resolution, Müller's viscosity.
fn claim_runs(check: &DampingCheck, set: KernelSetName) -> impl Iterator<Item = &TaylorGreenRun> {
    let finest = check.config.sides.iter().copied().max().unwrap_or(0);
    check.taylor_green.iter().filter(move |r| {
        let c = &r.case;
        c.kernel_set == set
            && c.support_ratio == 2.0
            && c.side == finest
            && c.viscosity == ViscosityModel::Muller
    })
}

/// The worst |energy-rate ratio - 1| over the forms of the claim's runs, early window
/// (infinite for a run that stopped before its end).
fn worst_early_error(check: &DampingCheck, set: KernelSetName) -> f64 {
    let errors = claim_runs(check, set).map(|r| {
        if r.covers(Window::Early) {
            (r.energy_rate_ratio(Window::Early) - 1.0).abs()
        } else {
            f64::INFINITY
        }
    });
    max_nan(errors)
}

/// The Taylor-Green claim: a row per set with its worst early error (the verdict in
/// muller's row), and a row for the runs that stopped early.
fn taylor_green_claim(check: &DampingCheck) -> Vec<SummaryRow> {
    let sets = &check.config.kernel_sets;
    let errors: Vec<(KernelSetName, f64)> = sets
        .iter()
        .map(|&s| (s, worst_early_error(check, s)))
        .collect();
    let muller = errors
        .iter()
        .find(|(s, _)| *s == KernelSetName::Muller)
        .map_or(f64::NAN, |e| e.1);
    let supported = errors
        .iter()
        .all(|&(s, e)| s == KernelSetName::Muller || muller < e);
    let finest = check.config.sides.iter().copied().max().unwrap_or(0);
    let mut rows: Vec<SummaryRow> = errors
        .iter()
        .map(|&(set, error)| {
            let lattice = claim_runs(check, set)
                .next()
                .map_or(f64::NAN, |r| r.case.lattice_rate_ratio());
            let verdict = if set == KernelSetName::Muller {
                format!(
                    "; supported if muller's is the smallest: **{}**",
                    supported_text(supported)
                )
            } else {
                String::new()
            };
            SummaryRow::finding(
                super::SECTION,
                format!(
                    "claim: the muller set damps better (Taylor-Green, Müller viscosity, h = 2 \
                     dx, N = {finest}, early window): worst over the forms of abs(fitted / exact \
                     KE rate - 1), {set}"
                ),
                error,
                "",
                format!(
                    "its operator on the initial lattice gives {lattice:.3} of the exact rate; \
                     a stopped run counts as infinite{verdict}"
                ),
            )
        })
        .collect();
    let stopped: Vec<&TaylorGreenRun> = check
        .taylor_green
        .iter()
        .filter(|r| r.failure.is_some())
        .collect();
    let by_set: Vec<String> = sets
        .iter()
        .filter_map(|&set| {
            let n = stopped.iter().filter(|r| r.case.kernel_set == set).count();
            (n > 0).then(|| format!("{set} {n}"))
        })
        .collect();
    rows.push(SummaryRow::finding(
        super::SECTION,
        format!(
            "Taylor-Green runs stopped early, of {}",
            check.taylor_green.len()
        ),
        stopped.len() as f64,
        "",
        if by_set.is_empty() {
            "every run reached its end time".to_owned()
        } else {
            format!(
                "by kernel set: {} (damping.csv names them)",
                by_set.join(", ")
            )
        },
    ));
    rows
}

fn supported_text(supported: bool) -> &'static str {
    if supported {
        "supported"
    } else {
        "not supported"
    }
}

/// The random field, per set: the largest kinetic-energy rise, the kinetic energy at the end
/// (the "damps better" claim) and the largest stable step (the "more stable viscosity"
/// claim), each claim's verdict in muller's row.
fn random_rows(check: &DampingCheck) -> Vec<SummaryRow> {
    let runs = &check.random_field;
    let muller = runs
        .iter()
        .find(|r| r.case.kernel_set == KernelSetName::Muller);
    let others = || {
        runs.iter()
            .filter(|r| r.case.kernel_set != KernelSetName::Muller)
    };
    let damps_better = muller.is_some_and(|m| others().all(|o| m.final_ratio() < o.final_ratio()));
    let more_stable = muller.and_then(|m| m.stability.stable).is_some_and(|m| {
        others().all(|o| {
            o.stability
                .stable
                .is_some_and(|s| m > s * (1.0 + random_field::DT_TOLERANCE))
        })
    });
    let (nu, side) = runs
        .first()
        .map_or((f64::NAN, 0), |r| (r.case.nu, r.case.side));
    let setting =
        format!("random field, closed box {side} x {side}, Müller viscosity nu = {nu} m^2/s");
    let verdict = |run: &RandomFieldRun, rule: &str, supported: bool| {
        if run.case.kernel_set == KernelSetName::Muller {
            format!(
                "; supported if muller's {rule}: **{}**",
                supported_text(supported)
            )
        } else {
            String::new()
        }
    };
    let mut rows: Vec<SummaryRow> = runs
        .iter()
        .map(|r| {
            SummaryRow::finding(
                super::SECTION,
                format!(
                    "{setting}: largest kinetic-energy rise between steps, {}",
                    r.case.kernel_set
                ),
                r.rise.largest,
                "KE0",
                format!(
                    "{} (no rise above {MONOTONE_TOLERANCE:.0e} KE0): {} rising steps, the \
                     largest at t = {:.3} s; sound waves trade kinetic for elastic energy",
                    if r.is_monotone() {
                        "monotone"
                    } else {
                        "not monotone"
                    },
                    r.rise.count,
                    r.rise.at
                ),
            )
        })
        .collect();
    rows.extend(runs.iter().map(|r| {
        SummaryRow::finding(
            super::SECTION,
            format!(
                "claim: the muller set damps better ({setting}): kinetic energy at t = {} s, {}",
                random_field::END_TIME,
                r.case.kernel_set
            ),
            r.final_ratio(),
            "KE0",
            format!(
                "fitted decay rate {:.2}/s{}",
                r.decay_rate(),
                verdict(r, "is the smallest", damps_better)
            ),
        )
    }));
    rows.extend(runs.iter().map(|r| {
        let scale = r.case.acoustic_step();
        let bracket = match (r.stability.stable, r.stability.unstable) {
            (Some(_), Some(u)) => format!("unstable at {:.3} h/c", u / scale),
            (Some(_), None) => format!(
                "stable up to the search's top, {} h/c",
                random_field::DT_RANGE.1
            ),
            (None, _) => format!("none stable down to {} h/c", random_field::DT_RANGE.0),
        };
        SummaryRow::finding(
            super::SECTION,
            format!(
                "claim: the muller set has a more stable viscosity ({setting}): largest stable \
                 fixed dt, symplectic Euler, to {} s, {}",
                random_field::STABILITY_TIME,
                r.case.kernel_set
            ),
            r.stability.stable.map_or(f64::NAN, |dt| dt / scale),
            "h/c",
            format!(
                "{bracket}; stable: no step error, KE never above KE0{}",
                verdict(r, "exceeds every other set's by more than 5 %", more_stable)
            ),
        )
    }));
    rows
}
