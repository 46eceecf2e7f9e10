//! The drift check's tables, plots and summary rows: `momentum_drift.csv` (one row per run),
//! `momentum_drift_series.csv` (the time series, long format), the plots `momentum_drift`
//! (2D, every form, both integrators) and `momentum_drift_energy_{2d,3d}` (energy drift per
//! kernel set).

use super::{
    ARTIFICIAL_ALPHA, DriftCheck, DriftRun, DriftSample, REFINEMENT_KERNEL_SET, SECTION,
    ViscosityCase, round_off_tolerance,
};
use crate::checks::momentum::CONTROL_THRESHOLD;
use crate::plot::{Figure, Panel, Series};
use crate::report::{Report, ReportError, SummaryRow, Verdict, form_colour, max_nan, min_nan};
use serde::Serialize;
use sph_core::{Integrator, PressureForm};
use sph_kernels::KernelSetName;
use std::fmt::Write as _;
use std::path::PathBuf;

/// The floor of the log10 plots: an exact zero drift (the first sample, or a run whose
/// round-off cancels) is drawn at log10(1e-17) instead of minus infinity.
const LOG_FLOOR: f64 = 1e-17;
/// The y range of the momentum panels: the floor up to O(1), with room for the legend.
const MOMENTUM_RANGE: std::ops::Range<f64> = -17.5..7.0;
/// The y range of the energy panels: 1e-6 (below that a signed drift only crosses zero) up
/// to the control's 1e2, with room for the legend.
const ENERGY_RANGE: std::ops::Range<f64> = -6.5..5.0;

/// A figure of one sample (a relative drift).
type SampleValue = fn(&DriftSample) -> f64;
/// A figure of one run (a maximum drift).
type RunValue = fn(&DriftRun) -> f64;

/// One row of `momentum_drift.csv`.
#[derive(Debug, Serialize)]
struct RunRow {
    dim: usize,
    form: PressureForm,
    kernel_set: KernelSetName,
    integrator: Integrator,
    viscosity: ViscosityCase,
    /// 1 for the base dt, 2 for the refinement runs at dt/2.
    refinement: u64,
    particles: usize,
    steps: u64,
    dt: f64,
    max_rel_momentum_drift: f64,
    max_rel_angular_momentum_drift: f64,
    max_rel_energy_drift: f64,
    final_rel_energy_drift: f64,
    max_speed: f64,
    relaxation_residual: f64,
    /// "completed" or "failed".
    status: &'static str,
    /// The failure's message, empty if completed.
    message: String,
}

impl From<&DriftRun> for RunRow {
    fn from(r: &DriftRun) -> Self {
        Self {
            dim: r.dim,
            form: r.form,
            kernel_set: r.kernel_set,
            integrator: r.integrator,
            viscosity: r.viscosity,
            refinement: r.refinement,
            particles: r.particles,
            steps: r.steps,
            dt: r.dt,
            max_rel_momentum_drift: r.max_momentum_drift(),
            max_rel_angular_momentum_drift: r.max_angular_momentum_drift(),
            max_rel_energy_drift: r.max_energy_drift(),
            final_rel_energy_drift: r.final_energy_drift(),
            max_speed: r.max_speed(),
            relaxation_residual: r.relaxation_residual,
            status: if r.completed() { "completed" } else { "failed" },
            message: r.failure.clone().unwrap_or_default(),
        }
    }
}

/// One row of `momentum_drift_series.csv`: time to 6 significant digits, drifts to 4.
#[derive(Debug, Serialize)]
struct SeriesRow {
    dim: usize,
    form: PressureForm,
    kernel_set: KernelSetName,
    integrator: Integrator,
    viscosity: ViscosityCase,
    refinement: u64,
    step: u64,
    time: f64,
    rel_momentum_drift: f64,
    rel_angular_momentum_drift: f64,
    rel_energy_drift: f64,
}

/// `x` rounded to `digits` significant digits, so that the long table stays small (its
/// drifts span 17 decades; 4 digits are plenty for them, 6 for the time).
fn rounded(x: f64, digits: usize) -> f64 {
    format!("{x:.*e}", digits.saturating_sub(1))
        .parse()
        .unwrap_or(x)
}

fn series_rows(r: &DriftRun) -> impl Iterator<Item = SeriesRow> + '_ {
    r.samples.iter().map(move |s| SeriesRow {
        dim: r.dim,
        form: r.form,
        kernel_set: r.kernel_set,
        integrator: r.integrator,
        viscosity: r.viscosity,
        refinement: r.refinement,
        step: s.step,
        time: rounded(s.time, 6),
        rel_momentum_drift: rounded(s.momentum, 4),
        rel_angular_momentum_drift: rounded(s.angular_momentum, 4),
        rel_energy_drift: rounded(s.energy, 4),
    })
}

/// Writes the two tables, the plots and the summary rows.
pub fn write_drift_report(
    report: &Report,
    check: &DriftCheck,
) -> Result<Vec<PathBuf>, ReportError> {
    let mut files = vec![
        report.write_csv("momentum_drift.csv", check.runs.iter().map(RunRow::from))?,
        report.write_csv(
            "momentum_drift_series.csv",
            check.runs.iter().flat_map(series_rows),
        )?,
    ];
    if let Some(figure) = drift_figure(check) {
        files.extend(report.save_figure("momentum_drift", &figure)?);
    }
    for dim in [2, 3] {
        if let Some(figure) = energy_figure(check, dim) {
            files.extend(report.save_figure(&format!("momentum_drift_energy_{dim}d"), &figure)?);
        }
    }
    files.push(report.update_summary(SECTION, &summary_rows(check))?);
    Ok(files)
}

/// `log10(max(|value|, 1e-17))`; NaN stays NaN (left out of the drawing).
fn log_drift(value: f64) -> f64 {
    if value.is_nan() {
        f64::NAN
    } else {
        value.abs().max(LOG_FLOOR).log10()
    }
}

/// The points (t, log10 |value|) of a run, without the first sample (zero by definition).
fn log_points(r: &DriftRun, value: SampleValue) -> Vec<(f64, f64)> {
    r.samples
        .iter()
        .skip(1)
        .map(|s| (s.time, log_drift(value(s))))
        .collect()
}

/// The kernel set of the main plot: the refinement one (variational, smooth) if it was run.
fn plotted_kernel_set(check: &DriftCheck) -> Option<KernelSetName> {
    let sets: Vec<KernelSetName> = check.base_runs().map(|r| r.kernel_set).collect();
    if sets.contains(&REFINEMENT_KERNEL_SET) {
        Some(REFINEMENT_KERNEL_SET)
    } else {
        sets.first().copied()
    }
}

/// 2D (or 3D if no 2D), one kernel set, no viscosity: a row of three panels (momentum,
/// angular momentum, energy) per integrator, one curve per form.
fn drift_figure(check: &DriftCheck) -> Option<Figure> {
    let set = plotted_kernel_set(check)?;
    let dim = if check.base_runs().any(|r| r.dim == 2) {
        2
    } else {
        3
    };
    let runs = |integrator| {
        check.base_runs().filter(move |r| {
            r.dim == dim
                && r.kernel_set == set
                && r.integrator == integrator
                && r.viscosity == ViscosityCase::None
        })
    };
    let integrators: Vec<Integrator> = Integrator::ALL
        .into_iter()
        .filter(|&i| runs(i).next().is_some())
        .collect();
    let tolerance = log_drift(check.tolerance());
    let quantities: [(&str, &str, SampleValue, bool); 3] = [
        (
            "linear momentum",
            "log10 |P - P0| / sum m|v0|",
            |s| s.momentum,
            true,
        ),
        (
            "angular momentum (about the centre of mass)",
            "log10 |Lc - Lc0| / sum m|x0 - xc||v0|",
            |s| s.angular_momentum,
            true,
        ),
        (
            "energy (kinetic + internal)",
            "log10 |E - E0| / KE0",
            |s| s.energy,
            false,
        ),
    ];
    let mut panels = Vec::new();
    for &integrator in &integrators {
        for (name, y_label, value, round_off) in quantities {
            let series = runs(integrator)
                .map(|r| Series {
                    label: series_label(r),
                    points: log_points(r, value),
                    colour: form_colour(r.form),
                })
                .collect();
            panels.push(Panel {
                title: format!("{name}, {}", integrator.as_str()),
                x_label: "t (s)".into(),
                y_label: if round_off {
                    format!("{y_label} (floor 1e-17)")
                } else {
                    y_label.to_owned()
                },
                series,
                y_range: Some(if round_off {
                    MOMENTUM_RANGE
                } else {
                    ENERGY_RANGE
                }),
                reference: round_off.then(|| (tolerance, "round-off tolerance".to_owned())),
                markers: false,
            });
        }
    }
    Some(Figure {
        title: format!("Drift over a free {dim}D blob, {set}, no viscosity"),
        panels,
        columns: 3,
    })
}

fn series_label(r: &DriftRun) -> String {
    if r.completed() {
        r.form.to_string()
    } else {
        format!("{} (stopped after {} steps)", r.form, r.steps)
    }
}

/// One panel per kernel set: log10 |energy drift| of every form with leapfrog, form A with
/// symplectic Euler, and form A with artificial viscosity.
fn energy_figure(check: &DriftCheck, dim: usize) -> Option<Figure> {
    let sets: Vec<KernelSetName> = KernelSetName::ALL
        .into_iter()
        .filter(|&s| check.base_runs().any(|r| r.dim == dim && r.kernel_set == s))
        .collect();
    if sets.is_empty() {
        return None;
    }
    let panels = sets
        .into_iter()
        .map(|set| {
            let mut series: Vec<Series> = Vec::new();
            let mut add = |form, integrator, viscosity, colour| {
                let found = check.base_runs().find(|r| {
                    r.dim == dim
                        && r.kernel_set == set
                        && r.form == form
                        && r.integrator == integrator
                        && r.viscosity == viscosity
                });
                if let Some(r) = found {
                    let mut label = format!("{form}, {}", integrator.as_str());
                    if viscosity != ViscosityCase::None {
                        let _ = write!(label, ", {viscosity} viscosity");
                    }
                    if !r.completed() {
                        let _ = write!(label, " (stopped after {} steps)", r.steps);
                    }
                    series.push(Series {
                        label,
                        points: log_points(r, |s| s.energy),
                        colour,
                    });
                }
            };
            let others = PressureForm::ALL.len();
            add(
                PressureForm::DensityWeighted,
                Integrator::SymplecticEuler,
                ViscosityCase::None,
                others,
            );
            for form in PressureForm::ALL {
                add(
                    form,
                    Integrator::Leapfrog,
                    ViscosityCase::None,
                    form_colour(form),
                );
            }
            add(
                PressureForm::DensityWeighted,
                Integrator::Leapfrog,
                ViscosityCase::Artificial,
                others + 1,
            );
            Panel {
                title: set.to_string(),
                x_label: "t (s)".into(),
                y_label: "log10 |E - E0| / KE0".into(),
                series,
                y_range: Some(ENERGY_RANGE),
                ..Panel::default()
            }
        })
        .collect();
    Some(Figure {
        title: format!("Energy drift over a free {dim}D blob (kinetic + internal)"),
        panels,
        columns: 2,
    })
}

/// Whether a run stopped at its first step: it measured its start (one sample) and took no
/// step, so it has no drift to show.
fn stopped_at_first_step(r: &DriftRun) -> bool {
    !r.completed() && r.steps == 0 && !r.samples.is_empty()
}

fn summary_rows(check: &DriftCheck) -> Vec<SummaryRow> {
    let row = |item, measured, criterion, verdict| {
        SummaryRow::new(SECTION, item, measured, criterion, verdict)
    };
    let mut rows = Vec::new();
    let steps = check.steps;
    let tolerance_text = format!(
        "< steps x 100 eps = {:.1e} at {steps} steps ({:.1e} at {})",
        check.tolerance(),
        round_off_tolerance(2 * steps),
        2 * steps
    );
    let conservative: Vec<&DriftRun> = check
        .runs
        .iter()
        .filter(|r| r.form.conserves_momentum() && !r.samples.is_empty())
        .collect();
    // Every control run counts: one that took steps by its drift; one that stopped at its
    // first step (a blow-up at once: it certainly did not conserve) as failing to conserve;
    // one that could not start (no sample) is named, and leaves the control unshown.
    let control: Vec<&DriftRun> = check.of_form(PressureForm::NonConservative).collect();
    let control_measured: Vec<&DriftRun> = control
        .iter()
        .copied()
        .filter(|r| !r.samples.is_empty() && !stopped_at_first_step(r))
        .collect();
    let control_stopped = control.iter().filter(|r| stopped_at_first_step(r)).count();
    let control_unstarted = control.iter().filter(|r| r.samples.is_empty()).count();
    let scope = scope_text(check);
    let quantities: [(&str, RunValue); 2] = [
        ("linear momentum", DriftRun::max_momentum_drift),
        (
            "angular momentum (about the centre of mass)",
            DriftRun::max_angular_momentum_drift,
        ),
    ];
    for (name, drift) in quantities {
        if !conservative.is_empty() {
            let max = max_nan(conservative.iter().map(|r| drift(r)));
            let ok = conservative
                .iter()
                .all(|r| drift(r) < round_off_tolerance(r.steps.max(1)));
            rows.push(row(
                format!(
                    "{name}: max rel. drift over every step, symmetric forms ({} runs: {scope})",
                    conservative.len()
                ),
                format!("{max:.1e}"),
                tolerance_text.clone(),
                Verdict::from_pass(ok),
            ));
        }
        if !control.is_empty() {
            let min = min_nan(control_measured.iter().map(|r| drift(r)));
            let mut measured = if control_measured.is_empty() {
                "no run took a step".to_owned()
            } else if control_measured.len() < control.len() {
                format!(
                    "{min:.1e} ({} runs that took steps)",
                    control_measured.len()
                )
            } else {
                format!("{min:.1e}")
            };
            if control_stopped > 0 {
                let _ = write!(
                    measured,
                    "; {control_stopped} stopped at the first step (a blow-up: counted as failing \
                     to conserve)"
                );
            }
            if control_unstarted > 0 {
                let _ = write!(
                    measured,
                    "; {control_unstarted} did not start (no measurement: not shown to fail)"
                );
            }
            let ok =
                control_unstarted == 0 && (control_measured.is_empty() || min > CONTROL_THRESHOLD);
            rows.push(row(
                format!(
                    "{name}: min rel. drift, {} (control, {} runs)",
                    PressureForm::NonConservative,
                    control.len()
                ),
                measured,
                format!("> {CONTROL_THRESHOLD:.0e} (the control must fail)"),
                Verdict::from_pass(ok),
            ));
        }
    }
    rows.extend(energy_rows(check));
    rows.extend(viscous_rows(check));
    rows.extend(refinement_rows(check));
    let failed: Vec<String> = check
        .runs
        .iter()
        .filter(|r| !r.completed())
        .map(|r| {
            format!(
                "{}D {} {} {}{} after {} steps",
                r.dim,
                r.kernel_set,
                r.form,
                r.integrator.as_str(),
                if r.viscosity == ViscosityCase::None {
                    String::new()
                } else {
                    format!(" {} viscosity", r.viscosity)
                },
                r.steps
            )
        })
        .collect();
    if !failed.is_empty() {
        rows.push(row(
            format!(
                "runs stopped early (their samples up to the stop are kept above; messages in \
                 momentum_drift.csv): {} of {}",
                failed.len(),
                check.runs.len()
            ),
            failed.join("; "),
            "none: a stop is a result (speeds grew until dt exceeded the CFL bound, or a blow-up)"
                .into(),
            Verdict::Finding,
        ));
    }
    rows
}

/// "2D and 3D, 4 kernel sets, 2 integrators" as far as the check ran them.
fn scope_text(check: &DriftCheck) -> String {
    let mut dims: Vec<usize> = check.runs.iter().map(|r| r.dim).collect();
    dims.sort_unstable();
    dims.dedup();
    let dims: Vec<String> = dims.iter().map(|d| format!("{d}D")).collect();
    let sets = KernelSetName::ALL
        .iter()
        .filter(|&&s| check.runs.iter().any(|r| r.kernel_set == s))
        .count();
    let integrators = Integrator::ALL
        .iter()
        .filter(|&&i| check.runs.iter().any(|r| r.integrator == i))
        .count();
    let viscosity = if check
        .runs
        .iter()
        .any(|r| r.viscosity != ViscosityCase::None)
    {
        ", with and without viscosity"
    } else {
        ", no viscosity"
    };
    format!(
        "{}, {sets} kernel sets, {integrators} integrators{viscosity}",
        dims.join(" and ")
    )
}

/// A run's max energy drift, with its final drift beside it (the max is set by the acoustic
/// transient of the first ~10 steps; the final one is what the integrator and form leave
/// after it), marked if the run stopped early.
fn energy_text(r: &DriftRun) -> String {
    let mut text = format!(
        "{:.1e} (final {:+.1e}",
        r.max_energy_drift(),
        r.final_energy_drift()
    );
    if !r.completed() {
        let _ = write!(text, ", stopped after {} steps", r.steps);
    }
    text.push(')');
    text
}

/// Per integrator and form, no viscosity, base dt: max |E - E0| / KE0 per kernel set, and
/// the final (E - E0) / KE0.
fn energy_rows(check: &DriftCheck) -> Vec<SummaryRow> {
    let mut rows = Vec::new();
    for integrator in Integrator::ALL {
        for form in PressureForm::ALL {
            let runs: Vec<&DriftRun> = check
                .of_form(form)
                .filter(|r| r.integrator == integrator && r.viscosity == ViscosityCase::None)
                .collect();
            if runs.is_empty() {
                continue;
            }
            let measured = by_dim(|dim| {
                runs.iter()
                    .filter(|r| r.dim == dim)
                    .map(|r| format!("{} {}", r.kernel_set, energy_text(r)))
                    .collect()
            });
            let (t_end, _) = end_time(&runs);
            rows.push(SummaryRow::new(
                SECTION,
                format!(
                    "energy, {form}, {}, no viscosity: max abs(E - E0) / KE0 over every step of \
                     {t_end:.3} s (final (E - E0) / KE0, at the last step)",
                    integrator.as_str()
                ),
                measured,
                energy_criterion(form, integrator),
                Verdict::Finding,
            ));
        }
    }
    rows
}

/// The simulated time of the longest of `runs`, and whether they all reached it.
fn end_time(runs: &[&DriftRun]) -> (f64, bool) {
    let t = runs
        .iter()
        .filter_map(|r| r.samples.last().map(|s| s.time))
        .fold(0.0, f64::max);
    (t, runs.iter().all(|r| r.completed()))
}

fn energy_criterion(form: PressureForm, integrator: Integrator) -> String {
    let order = match integrator {
        Integrator::SymplecticEuler => "first order, O(dt)",
        Integrator::Leapfrog => "second order, O(dt^2)",
    };
    match form {
        PressureForm::DensityWeighted => format!(
            "none; variational with poly6-only, cubic, wendland-c2 (one kernel for density and \
             gradient): integrator error only, {order}; muller (poly6 density, spiky gradient) \
             is not variational"
        ),
        PressureForm::MeanPressure => "none; not variational: about half the pressure force \
             (conserves ~ KE + U/2, so E = KE + U drifts by ~U/2)"
            .into(),
        PressureForm::PressureSum => {
            "none; not variational with summation density (variational with the continuity \
             equation instead)"
                .into()
        }
        PressureForm::NonConservative => "none; the control: not even momentum-conserving".into(),
    }
}

/// The energy lost to artificial viscosity: final (E - E0) / KE0 per form, over kernel sets.
fn viscous_rows(check: &DriftCheck) -> Vec<SummaryRow> {
    let mut rows = Vec::new();
    for integrator in Integrator::ALL {
        let runs: Vec<&DriftRun> = check
            .base_runs()
            .filter(|r| {
                r.viscosity == ViscosityCase::Artificial
                    && r.integrator == integrator
                    && r.form.conserves_momentum()
            })
            .collect();
        if runs.is_empty() {
            continue;
        }
        let measured = by_dim(|dim| {
            KernelSetName::ALL
                .into_iter()
                .filter_map(|set| {
                    let finals: Vec<f64> = runs
                        .iter()
                        .filter(|r| r.dim == dim && r.kernel_set == set)
                        .map(|r| r.final_energy_drift())
                        .collect();
                    let lo = min_nan(finals.iter().copied());
                    let hi = max_nan(finals.iter().copied());
                    (!finals.is_empty()).then(|| format!("{set} {lo:+.2} to {hi:+.2}"))
                })
                .collect()
        });
        let (t_end, _) = end_time(&runs);
        rows.push(SummaryRow::new(
            SECTION,
            format!(
                "energy with artificial viscosity (alpha = {ARTIFICIAL_ALPHA}, beta = 0), {}: \
                 final (E - E0) / KE0 after {t_end:.3} s, symmetric forms",
                integrator.as_str()
            ),
            measured,
            "none; the viscosity only dissipates, so E falls where the pressure force conserves \
             it (poly6-only, cubic, wendland-c2); not with muller (poly6 density, spiky \
             gradient: not variational), whose pressure force adds energy faster than the \
             viscosity removes it, so E rises instead"
                .into(),
            Verdict::Finding,
        ));
    }
    rows
}

/// Per form: the max energy drift at dt and at dt/2 (same start, same end time).
fn refinement_rows(check: &DriftCheck) -> Vec<SummaryRow> {
    let mut rows = Vec::new();
    for form in PressureForm::ALL {
        let pairs: Vec<(&DriftRun, &DriftRun)> = check
            .runs
            .iter()
            .filter(|r| r.refinement > 1 && r.form == form)
            .filter_map(|fine| check.base_of(fine).map(|base| (base, fine)))
            .collect();
        if pairs.is_empty() {
            continue;
        }
        let measured: Vec<String> = pairs
            .iter()
            .map(|(base, fine)| {
                let (coarse, finer) = (base.max_energy_drift(), fine.max_energy_drift());
                format!(
                    "{}: {} -> {} (ratio of the maxima {:.1})",
                    base.integrator.as_str(),
                    energy_text(base),
                    energy_text(fine),
                    coarse / finer
                )
            })
            .collect();
        let (base, fine) = pairs[0];
        rows.push(SummaryRow::new(
            SECTION,
            format!(
                "energy, {form}, {}D {}: max abs(E - E0) / KE0 at dt = {:.2e} s -> dt/{}",
                base.dim, base.kernel_set, base.dt, fine.refinement
            ),
            measured.join("; "),
            "none; integrator-limited error shrinks by 2 (symplectic Euler) or 4 (leapfrog) per \
             halving, a form's error does not (ratio ~1)"
                .into(),
            Verdict::Finding,
        ));
    }
    rows
}

/// "2D: a, b; 3D: c" from the texts of each dimension (a dimension without any is left out).
fn by_dim(texts: impl Fn(usize) -> Vec<String>) -> String {
    [2, 3]
        .into_iter()
        .filter_map(|dim| {
            let texts = texts(dim);
            (!texts.is_empty()).then(|| format!("{dim}D: {}", texts.join(", ")))
        })
        .collect::<Vec<_>>()
        .join("; ")
}
