//! The drift check's tables, plots and summary rows: `momentum_drift.csv` (one row per run),
//! `momentum_drift_series.csv` (the time series, long format), both with a `density` column
//! (`summation` or `continuity`), the plots `momentum_drift` (2D, every form, both
//! integrators), `momentum_drift_energy_{2d,3d}` (energy drift per kernel set) of the
//! summation runs, and `momentum_drift_energy_continuity_{2d,3d}` (the same for the
//! continuity runs, with summation pressure-sum beside them). The summation runs' files and
//! rows are those of the check before continuity density (only the column is new); the
//! continuity runs add their own rows and the pairing verdicts.

use super::{
    ARTIFICIAL_ALPHA, DriftCheck, DriftRun, DriftSample, REFINEMENT_KERNEL_SET, SECTION,
    ViscosityCase, round_off_tolerance,
};
use crate::checks::momentum::CONTROL_THRESHOLD;
use crate::plot::{Figure, Panel, Series};
use crate::report::{Report, ReportError, SummaryRow, Verdict, form_colour, max_nan, min_nan};
use serde::Serialize;
use sph_core::{DensityFormulation, Integrator, PressureForm};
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
    /// "summation" or "continuity".
    density: DensityFormulation,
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
            density: r.density,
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
    density: DensityFormulation,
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
        density: r.density,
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
    let summation = restricted(check, DensityFormulation::Summation);
    let continuity = restricted(check, DensityFormulation::Continuity);
    if let Some(figure) = drift_figure(&summation) {
        files.extend(report.save_figure("momentum_drift", &figure)?);
    }
    for dim in [2, 3] {
        if let Some(figure) = energy_figure(&summation, dim, None) {
            files.extend(report.save_figure(&format!("momentum_drift_energy_{dim}d"), &figure)?);
        }
        if let Some(figure) = energy_figure(&continuity, dim, Some(&summation)) {
            files.extend(
                report.save_figure(&format!("momentum_drift_energy_continuity_{dim}d"), &figure)?,
            );
        }
    }
    files.push(report.update_summary(SECTION, &summary_rows(check))?);
    Ok(files)
}

/// The runs of `check` with one density formulation, in their order: the summation part is
/// what the check measured before continuity density, and is reported as it was.
fn restricted(check: &DriftCheck, density: DensityFormulation) -> DriftCheck {
    DriftCheck {
        steps: check.steps,
        runs: check
            .runs
            .iter()
            .filter(|r| r.density == density)
            .cloned()
            .collect(),
    }
}

/// The suffix that names continuity density in an item ("" for summation, whose items are
/// as they were before continuity density).
fn density_tag(density: DensityFormulation) -> &'static str {
    match density {
        DensityFormulation::Summation => "",
        DensityFormulation::Continuity => ", continuity density",
    }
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
/// symplectic Euler, and form A with artificial viscosity (summation runs only). For the
/// continuity runs (`summation` given: the summation part of the check), the same curves
/// with continuity density, plus pressure-sum with leapfrog and summation density (labelled
/// "summation") for comparison, in the viscous curve's colour (no continuity run has
/// viscosity).
fn energy_figure(check: &DriftCheck, dim: usize, summation: Option<&DriftCheck>) -> Option<Figure> {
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
            let mut add = |check: &DriftCheck, form, integrator, viscosity, colour| {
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
                    if summation.is_some() && r.density == DensityFormulation::Summation {
                        label.push_str(", summation");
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
                check,
                PressureForm::DensityWeighted,
                Integrator::SymplecticEuler,
                ViscosityCase::None,
                others,
            );
            for form in PressureForm::ALL {
                add(
                    check,
                    form,
                    Integrator::Leapfrog,
                    ViscosityCase::None,
                    form_colour(form),
                );
            }
            add(
                check,
                PressureForm::DensityWeighted,
                Integrator::Leapfrog,
                ViscosityCase::Artificial,
                others + 1,
            );
            if let Some(summation) = summation {
                add(
                    summation,
                    PressureForm::PressureSum,
                    Integrator::Leapfrog,
                    ViscosityCase::None,
                    others + 1,
                );
            }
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
    let density = if summation.is_some() {
        ", continuity density"
    } else {
        ""
    };
    Some(Figure {
        title: format!("Energy drift over a free {dim}D blob (kinetic + internal){density}"),
        panels,
        columns: 2,
    })
}

/// Whether a run stopped at its first step: it measured its start (one sample) and took no
/// step, so it has no drift to show.
fn stopped_at_first_step(r: &DriftRun) -> bool {
    !r.completed() && r.steps == 0 && !r.samples.is_empty()
}

/// The summation rows (as before continuity density), then the continuity rows and the
/// pairing verdicts.
fn summary_rows(check: &DriftCheck) -> Vec<SummaryRow> {
    let mut rows = density_rows(
        &restricted(check, DensityFormulation::Summation),
        DensityFormulation::Summation,
    );
    let continuity = restricted(check, DensityFormulation::Continuity);
    if !continuity.runs.is_empty() {
        rows.extend(density_rows(&continuity, DensityFormulation::Continuity));
        rows.extend(pairing_rows(check));
    }
    rows
}

/// The rows of the runs of one density formulation (`check` holds only those).
fn density_rows(check: &DriftCheck, density: DensityFormulation) -> Vec<SummaryRow> {
    let tag = density_tag(density);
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
                    "{name}{tag}: max rel. drift over every step, symmetric forms ({} runs: \
                     {scope})",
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
                    "{name}{tag}: min rel. drift, {} (control, {} runs)",
                    PressureForm::NonConservative,
                    control.len()
                ),
                measured,
                format!("> {CONTROL_THRESHOLD:.0e} (the control must fail)"),
                Verdict::from_pass(ok),
            ));
        }
    }
    rows.extend(energy_rows(check, density));
    rows.extend(viscous_rows(check));
    if density == DensityFormulation::Summation {
        // The continuity refinement runs are reported by [`pairing_rows`].
        rows.extend(refinement_rows(check));
    }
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
                "runs stopped early{tag} (their samples up to the stop are kept above; messages \
                 in momentum_drift.csv): {} of {}",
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
fn energy_rows(check: &DriftCheck, density: DensityFormulation) -> Vec<SummaryRow> {
    let tag = density_tag(density);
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
                    "energy, {form}, {}, no viscosity{tag}: max abs(E - E0) / KE0 over every \
                     step of {t_end:.3} s (final (E - E0) / KE0, at the last step)",
                    integrator.as_str()
                ),
                measured,
                energy_criterion(form, integrator, density),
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

fn energy_criterion(
    form: PressureForm,
    integrator: Integrator,
    density: DensityFormulation,
) -> String {
    let order = match integrator {
        Integrator::SymplecticEuler => "first order, O(dt)",
        Integrator::Leapfrog => "second order, O(dt^2)",
    };
    if density == DensityFormulation::Continuity {
        return match form {
            PressureForm::DensityWeighted => format!(
                "none; variational with its continuity equation (mass-weighted, with the pressure \
                 kernel's gradient) for every kernel set, muller included: integrator error \
                 only, {order}"
            ),
            PressureForm::PressureSum => format!(
                "none; variational with its continuity equation (volume-weighted, with the \
                 pressure kernel's gradient) for every kernel set: integrator error only, {order}"
            ),
            PressureForm::MeanPressure => "none; not variational: given the volume-weighted \
                 rate, whose partner is pressure-sum (its own would be half that rate, no \
                 consistent continuity equation), so about half the pressure force"
                .into(),
            PressureForm::NonConservative => {
                "none; the control: not even momentum-conserving".into()
            }
        };
    }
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

/// The smallest ratio of an error at dt to its error at dt/2 that counts as shrinking at an
/// integrator's order: 1.5 for symplectic Euler (first order gives 2, higher-order terms
/// more) and 3 for leapfrog (second order gives 4); between 1.5 and 3 a leapfrog error
/// shrinks, but slower than second order. A dt-independent error (the form's) gives ~1, so
/// 1.5 separates it from any integrator-limited one.
const fn order_ratio(integrator: Integrator) -> f64 {
    match integrator {
        Integrator::SymplecticEuler => 1.5,
        Integrator::Leapfrog => 3.0,
    }
}

/// Below this ratio (error at dt over error at dt/2) an error does not shrink with dt: it is
/// the form's, not the integrator's.
const SHRINK_RATIO: f64 = 1.5;

/// How a measured ratio (max energy error at dt over at dt/2) reads by the rule of
/// [`order_ratio`] and [`SHRINK_RATIO`].
fn ratio_class(integrator: Integrator, ratio: f64) -> &'static str {
    if ratio >= order_ratio(integrator) {
        "at the integrator's order"
    } else if ratio >= SHRINK_RATIO {
        "shrinks, below the integrator's order"
    } else if ratio.is_nan() {
        "not measured"
    } else {
        "does not shrink"
    }
}

/// The ratios max abs(E - E0) at dt over at dt/2 of the refinement runs of one density
/// formulation and form, as (base, fine, ratio).
fn refinement_ratios(
    check: &DriftCheck,
    density: DensityFormulation,
    form: PressureForm,
) -> Vec<(&DriftRun, &DriftRun, f64)> {
    check
        .runs
        .iter()
        .filter(|r| r.refinement > 1 && r.density == density && r.form == form)
        .filter_map(|fine| check.base_of(fine).map(|base| (base, fine)))
        .map(|(base, fine)| {
            let ratio = if base.completed() && fine.completed() {
                base.max_energy_drift() / fine.max_energy_drift()
            } else {
                f64::NAN
            };
            (base, fine, ratio)
        })
        .collect()
}

/// The pairing verdicts: with continuity density, per symmetric form, the ratio of the max
/// energy error at dt to that at dt/2 for every kernel set and integrator of the refinement
/// runs, read by the rule stated in the criterion; then, per form, which density formulation
/// its error shrinks with.
fn pairing_rows(check: &DriftCheck) -> Vec<SummaryRow> {
    let mut rows = Vec::new();
    let rule = format!(
        "rule: a variational pair leaves only the integrator's error, which halving dt divides \
         by ~2 (symplectic Euler) or ~4 (leapfrog): ratio >= {} resp. >= {} is at the \
         integrator's order; a form's error does not shrink: ratio < {SHRINK_RATIO} (~1)",
        order_ratio(Integrator::SymplecticEuler),
        order_ratio(Integrator::Leapfrog)
    );
    for form in PressureForm::ALL {
        let pairs = refinement_ratios(check, DensityFormulation::Continuity, form);
        let Some(&(first, fine, _)) = pairs.first() else {
            continue;
        };
        let measured: Vec<String> = Integrator::ALL
            .into_iter()
            .filter_map(|integrator| {
                let of: Vec<_> = pairs
                    .iter()
                    .filter(|(base, _, _)| base.integrator == integrator)
                    .collect();
                if of.is_empty() {
                    return None;
                }
                let at_order = of
                    .iter()
                    .filter(|(_, _, ratio)| *ratio >= order_ratio(integrator))
                    .count();
                let shrinking = of
                    .iter()
                    .filter(|(_, _, ratio)| *ratio >= SHRINK_RATIO)
                    .count();
                let sets: Vec<String> = of
                    .iter()
                    .map(|(base, fine, ratio)| {
                        format!(
                            "{} {:.1e} -> {:.1e} (ratio {ratio:.2})",
                            base.kernel_set,
                            base.max_energy_drift(),
                            fine.max_energy_drift()
                        )
                    })
                    .collect();
                Some(format!(
                    "{}: {}; at the integrator's order for {at_order} of {} kernel sets, \
                     shrinking for {shrinking} of {}",
                    integrator.as_str(),
                    sets.join(", "),
                    of.len(),
                    of.len()
                ))
            })
            .collect();
        rows.push(SummaryRow::new(
            SECTION,
            format!(
                "pairing, {form} with continuity density ({}): max abs(E - E0) / KE0 at dt -> \
                 dt/{}, {}D, no viscosity, ratio dt over dt/2",
                continuity_equation(form),
                fine.refinement,
                first.dim
            ),
            measured.join("; "),
            format!("none; {rule}; expected: {}", pairing_expectation(form)),
            Verdict::Finding,
        ));
    }
    rows.extend(pairs_with_rows(check));
    rows
}

/// The continuity equation the engine pairs with a form (`sph_core::continuity`).
fn continuity_equation(form: PressureForm) -> &'static str {
    match form {
        PressureForm::DensityWeighted | PressureForm::NonConservative => {
            "mass-weighted, d rho_i/dt = sum_j m_j v_ij . gradW_ij"
        }
        PressureForm::MeanPressure | PressureForm::PressureSum => {
            "volume-weighted, d rho_i/dt = rho_i sum_j V_j v_ij . gradW_ij"
        }
    }
}

fn pairing_expectation(form: PressureForm) -> &'static str {
    match form {
        PressureForm::DensityWeighted | PressureForm::PressureSum => {
            "variational for every kernel set (gradW of the pressure kernel in both the force \
             and the continuity equation)"
        }
        PressureForm::MeanPressure => {
            "not variational (half the pressure force of the rate it is given)"
        }
        PressureForm::NonConservative => "not variational",
    }
}

/// Per symmetric form with refinement runs of both formulations: with which density
/// formulation its energy error shrinks with dt (every ratio >= [`SHRINK_RATIO`]), on the
/// kernel sets both refined.
fn pairs_with_rows(check: &DriftCheck) -> Vec<SummaryRow> {
    let mut rows = Vec::new();
    for form in PressureForm::ALL {
        let summation = refinement_ratios(check, DensityFormulation::Summation, form);
        let continuity = refinement_ratios(check, DensityFormulation::Continuity, form);
        let both: Vec<KernelSetName> = KernelSetName::ALL
            .into_iter()
            .filter(|&set| {
                summation.iter().any(|(b, _, _)| b.kernel_set == set)
                    && continuity.iter().any(|(b, _, _)| b.kernel_set == set)
            })
            .collect();
        if both.is_empty() {
            continue;
        }
        let verdict = |pairs: &[(&DriftRun, &DriftRun, f64)]| {
            let of: Vec<_> = pairs
                .iter()
                .filter(|(b, _, _)| both.contains(&b.kernel_set))
                .collect();
            let ratios: Vec<String> = of
                .iter()
                .map(|(b, _, ratio)| {
                    format!(
                        "{} {ratio:.2} ({})",
                        b.integrator.as_str(),
                        ratio_class(b.integrator, *ratio)
                    )
                })
                .collect();
            let shrinks = of.iter().all(|(_, _, ratio)| *ratio >= SHRINK_RATIO);
            (shrinks, ratios.join(", "))
        };
        let (with_summation, s_text) = verdict(&summation);
        let (with_continuity, c_text) = verdict(&continuity);
        let pairs_with = match (with_summation, with_continuity) {
            (true, true) => "both",
            (true, false) => "summation only",
            (false, true) => "continuity only",
            (false, false) => "neither",
        };
        let sets: Vec<String> = both.iter().map(ToString::to_string).collect();
        rows.push(SummaryRow::new(
            SECTION,
            format!(
                "pairing, {form}: the density formulation with which its energy error shrinks \
                 with dt (2D {}, ratio max abs(E - E0) at dt over at dt/2)",
                sets.join(", ")
            ),
            format!("{pairs_with}: summation {s_text}; continuity {c_text}"),
            format!(
                "none; shrinks: every ratio >= {SHRINK_RATIO}; expected from the derivation: {}",
                match form {
                    PressureForm::DensityWeighted => "both",
                    PressureForm::PressureSum => "continuity only",
                    _ => "neither",
                }
            ),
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
