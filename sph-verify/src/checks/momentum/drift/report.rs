//! The drift check's tables, plots and summary rows: `momentum_drift.csv` (one row per run),
//! `momentum_drift_series.csv` (the time series, long format), both with a `density` column
//! (`summation` or `continuity`), the plots `momentum_drift` (2D, every form, both
//! integrators), `momentum_drift_energy_{2d,3d}` (energy drift per kernel set) of the
//! summation runs, and `momentum_drift_energy_continuity_{2d,3d}` (the same for the
//! continuity runs, with summation pressure-sum beside them). The summation runs' files and
//! rows are those of the check before continuity density (only the column is new); the
//! continuity runs add their own rows and the pairing findings.

use super::{
    ARTIFICIAL_ALPHA, DriftCheck, DriftRun, DriftSample, REFINEMENT_KERNEL_SET, SECTION,
    ViscosityCase, round_off_tolerance,
};
use crate::checks::momentum::CONTROL_THRESHOLD;
use crate::plot::{Figure, Panel, Series};
use crate::report::{Criterion, Report, ReportError, SummaryRow, form_colour, max_nan, min_nan};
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
/// pairing findings.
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
    let mut rows = Vec::new();
    let steps = check.steps;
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
            // Each run is held to its own tolerance, its steps x 100 eps (a refinement run
            // takes twice the steps, a stopped one fewer): the judged figure is the largest
            // drift in units of its run's tolerance, which must stay below 1.
            let in_tolerances = |r: &DriftRun| drift(r) / round_off_tolerance(r.steps.max(1));
            let worst = conservative
                .iter()
                .max_by(|a, b| in_tolerances(a).total_cmp(&in_tolerances(b)))
                .copied();
            let max_drift = max_nan(conservative.iter().map(|r| drift(r)));
            rows.push(SummaryRow::judged(
                SECTION,
                format!(
                    "{name}{tag}: max rel. drift over every step, in its run's steps x 100 eps, \
                     symmetric forms ({} runs: {scope})",
                    conservative.len()
                ),
                max_nan(conservative.iter().map(|r| in_tolerances(r))),
                "steps x 100 eps",
                Criterion::below(1.0),
                format!(
                    "worst: {}; largest rel. drift {max_drift:.1e}; steps x 100 eps = {:.1e} at \
                     {steps} steps",
                    worst.map_or_else(String::new, run_name),
                    check.tolerance()
                ),
            ));
        }
        if !control.is_empty() {
            // A run that took steps counts by its drift, one that stopped at its first step
            // as an infinite one (it failed to conserve), one that did not start as NaN (it
            // measured nothing, so the control is not shown to fail).
            let control_drift = |r: &DriftRun| {
                if r.samples.is_empty() {
                    f64::NAN
                } else if stopped_at_first_step(r) {
                    f64::INFINITY
                } else {
                    drift(r)
                }
            };
            let took_steps = control_measured.len();
            let mut notes = Vec::new();
            if took_steps == control.len() {
                let weakest = control_measured
                    .iter()
                    .min_by(|a, b| drift(a).total_cmp(&drift(b)));
                notes.push(format!(
                    "weakest: {}",
                    weakest.map_or_else(String::new, |r| run_name(r))
                ));
            } else if took_steps == 0 {
                notes.push("no run took a step".to_owned());
            } else {
                notes.push(format!("{took_steps} took steps"));
            }
            if control_stopped > 0 {
                notes.push(format!(
                    "{control_stopped} stopped at the first step (a blow-up: counted as failing \
                     to conserve)"
                ));
            }
            if control_unstarted > 0 {
                notes.push(format!(
                    "{control_unstarted} did not start (no measurement: not shown to fail)"
                ));
            }
            rows.push(SummaryRow::judged(
                SECTION,
                format!(
                    "{name}{tag}: min rel. drift, {} (control, {} runs)",
                    PressureForm::NonConservative,
                    control.len()
                ),
                min_nan(control.iter().map(|r| control_drift(r))),
                "",
                Criterion::above(CONTROL_THRESHOLD),
                notes.join("; "),
            ));
        }
    }
    rows.extend(energy_rows(check, density));
    rows.extend(viscous_rows(check));
    if density == DensityFormulation::Summation {
        // The continuity refinement runs are reported by [`pairing_rows`].
        rows.extend(refinement_rows(check));
    }
    let failed: Vec<&DriftRun> = check.runs.iter().filter(|r| !r.completed()).collect();
    if !failed.is_empty() {
        let by_form: Vec<String> = PressureForm::ALL
            .into_iter()
            .filter_map(|form| {
                let n = failed.iter().filter(|r| r.form == form).count();
                (n > 0).then(|| format!("{form} {n}"))
            })
            .collect();
        rows.push(SummaryRow::finding(
            SECTION,
            format!(
                "runs stopped early{tag}, of {} runs (their samples up to the stop are kept \
                 above; messages in momentum_drift.csv)",
                check.runs.len()
            ),
            failed.len() as f64,
            "",
            format!(
                "by form: {}; a stop is a result (speeds took dt past the CFL bound, or a \
                 blow-up)",
                by_form.join(", ")
            ),
        ));
    }
    rows
}

/// "2D muller pressure-sum symplectic-euler": a run's case, with its viscosity and
/// refinement if any.
fn run_name(r: &DriftRun) -> String {
    let mut name = format!(
        "{}D {} {} {}",
        r.dim,
        r.kernel_set,
        r.form,
        r.integrator.as_str()
    );
    if r.viscosity != ViscosityCase::None {
        let _ = write!(name, " {} viscosity", r.viscosity);
    }
    if r.refinement > 1 {
        let _ = write!(name, " dt/{}", r.refinement);
    }
    name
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

/// The kernel sets of `runs`, in report order: "poly6-only, cubic, wendland-c2".
fn set_names(runs: &[&DriftRun]) -> String {
    KernelSetName::ALL
        .into_iter()
        .filter(|&set| runs.iter().any(|r| r.kernel_set == set))
        .map(KernelSetName::as_str)
        .collect::<Vec<_>>()
        .join(", ")
}

/// Whether a kernel set takes the density and the pressure gradient from one kernel (every
/// set but `muller`: poly6 density, spiky gradient).
const fn one_kernel(set: KernelSetName) -> bool {
    match set {
        KernelSetName::Muller => false,
        KernelSetName::Poly6Only | KernelSetName::Cubic | KernelSetName::WendlandC2 => true,
    }
}

/// Whether, by the derivation, `form` with `density` and kernel set `set` is variational
/// (conserves the energy up to the integrator's error): with summation density form A with
/// one kernel for density and gradient; with continuity density form A and pressure-sum,
/// each with its paired continuity equation, for every kernel set (both take the pressure
/// kernel's gradient). The energy rows are grouped by it.
fn variational(density: DensityFormulation, form: PressureForm, set: KernelSetName) -> bool {
    match density {
        DensityFormulation::Summation => form == PressureForm::DensityWeighted && one_kernel(set),
        DensityFormulation::Continuity => {
            matches!(
                form,
                PressureForm::DensityWeighted | PressureForm::PressureSum
            )
        }
    }
}

/// Per integrator and form, no viscosity, base dt: the largest max |E - E0| / KE0 over the
/// kernel sets for which the pair is variational ([`variational`]), and over the others.
/// The max is set by the acoustic transient of the first ~10 steps; the worst run's final
/// drift, what the integrator and form leave after it, is in the note.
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
            let (t_end, _) = end_time(&runs);
            // With summation density `muller` (poly6 density, spiky gradient) is not
            // variational with any form, and its energy error dwarfs the others': its runs
            // have a row of their own. The control's runs stay together.
            let split = density == DensityFormulation::Summation && form.conserves_momentum();
            let groups: Vec<Vec<&DriftRun>> = if split {
                [true, false]
                    .into_iter()
                    .map(|one| {
                        runs.iter()
                            .copied()
                            .filter(|r| one_kernel(r.kernel_set) == one)
                            .collect()
                    })
                    .collect()
            } else {
                vec![runs.clone()]
            };
            for group in groups {
                let Some(worst) = group
                    .iter()
                    .max_by(|a, b| a.max_energy_drift().total_cmp(&b.max_energy_drift()))
                else {
                    continue;
                };
                let mut note = format!(
                    "worst: {}D {}, final {:+.1e} KE0",
                    worst.dim,
                    worst.kernel_set,
                    worst.final_energy_drift()
                );
                let stopped = group.iter().filter(|r| !r.completed()).count();
                if stopped > 0 {
                    let _ = write!(note, "; {stopped} of {} stopped early", group.len());
                }
                let expected = variational(density, form, worst.kernel_set);
                let one = one_kernel(worst.kernel_set);
                let _ = write!(note, "; {}", energy_note(form, integrator, density, one));
                rows.push(SummaryRow::finding(
                    SECTION,
                    format!(
                        "energy, {form}, {}, no viscosity{tag}: max abs(E - E0) over every step \
                         of {t_end:.3} s, {} ({})",
                        integrator.as_str(),
                        set_names(&group),
                        if expected {
                            "variational"
                        } else {
                            "not variational"
                        }
                    ),
                    max_nan(group.iter().map(|r| r.max_energy_drift())),
                    "KE0",
                    note,
                ));
            }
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

/// Why the energy of `form` with `density` drifts as it does, for the kernel sets of one
/// kernel for density and gradient (`one`) or for `muller`.
fn energy_note(
    form: PressureForm,
    integrator: Integrator,
    density: DensityFormulation,
    one: bool,
) -> String {
    let order = match integrator {
        Integrator::SymplecticEuler => "O(dt)",
        Integrator::Leapfrog => "O(dt^2)",
    };
    match (density, form) {
        (_, PressureForm::NonConservative) => "the control: not even momentum-conserving".into(),
        (DensityFormulation::Summation, _) if !one => {
            "poly6 density, spiky gradient: not variational with summation density, whatever \
             the form"
                .into()
        }
        (DensityFormulation::Summation, PressureForm::DensityWeighted) => {
            format!("one kernel for density and gradient: integrator error only, {order}")
        }
        (DensityFormulation::Summation, PressureForm::MeanPressure) => {
            "about half the pressure force: conserves ~ KE + U/2, so E drifts by ~U/2".into()
        }
        (DensityFormulation::Summation, PressureForm::PressureSum) => {
            "not variational with summation density (it is with the continuity equation)".into()
        }
        (DensityFormulation::Continuity, PressureForm::DensityWeighted) => {
            format!("with the mass-weighted continuity equation: integrator error only, {order}")
        }
        (DensityFormulation::Continuity, PressureForm::PressureSum) => {
            format!("with the volume-weighted continuity equation: integrator error only, {order}")
        }
        (DensityFormulation::Continuity, PressureForm::MeanPressure) => {
            "given the volume-weighted rate, half the force of its partner pressure-sum".into()
        }
    }
}

/// The energy lost to artificial viscosity, per integrator: the final (E - E0) / KE0 of the
/// symmetric forms, its largest over the kernel sets of one kernel (where it falls) and its
/// smallest over `muller` (where it rises), with the range in the note.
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
        let (t_end, _) = end_time(&runs);
        for one in [true, false] {
            let group: Vec<&DriftRun> = runs
                .iter()
                .copied()
                .filter(|r| one_kernel(r.kernel_set) == one)
                .collect();
            if group.is_empty() {
                continue;
            }
            let finals = || group.iter().map(|r| r.final_energy_drift());
            let (lo, hi) = (min_nan(finals()), max_nan(finals()));
            let (statistic, value, why) = if one {
                ("largest", hi, "the viscosity only dissipates, so E falls")
            } else {
                (
                    "smallest",
                    lo,
                    "E rises: the pressure force (not variational) adds more than the viscosity \
                     removes",
                )
            };
            rows.push(SummaryRow::finding(
                SECTION,
                format!(
                    "energy with artificial viscosity (alpha = {ARTIFICIAL_ALPHA}, beta = 0), {}: \
                     {statistic} final E - E0 after {t_end:.3} s, symmetric forms, {}",
                    integrator.as_str(),
                    set_names(&group)
                ),
                value,
                "KE0",
                format!("range {lo:+.2} to {hi:+.2} KE0; {why}"),
            ));
        }
    }
    rows
}

/// Per form and integrator: the ratio of the max energy drift at dt to that at dt/2 (same
/// start, same end time), with both maxima and final drifts in the note.
fn refinement_rows(check: &DriftCheck) -> Vec<SummaryRow> {
    let mut rows = Vec::new();
    for form in PressureForm::ALL {
        let pairs = check
            .runs
            .iter()
            .filter(|r| r.refinement > 1 && r.form == form)
            .filter_map(|fine| check.base_of(fine).map(|base| (base, fine)));
        for (base, fine) in pairs {
            let (coarse, finer) = (base.max_energy_drift(), fine.max_energy_drift());
            let mut note = format!(
                "{coarse:.1e} -> {finer:.1e} KE0 (final {:+.1e} -> {:+.1e})",
                base.final_energy_drift(),
                fine.final_energy_drift()
            );
            if !(base.completed() && fine.completed()) {
                note.push_str(", a run stopped early");
            }
            note.push_str(
                "; an integrator's error gives ~2 (symplectic Euler) or ~4 (leapfrog), a form's ~1",
            );
            rows.push(SummaryRow::finding(
                SECTION,
                format!(
                    "energy, {form}, {}D {}, {}: ratio of max abs(E - E0) at dt = {:.2e} s to that \
                     at dt/{}",
                    base.dim,
                    base.kernel_set,
                    base.integrator.as_str(),
                    base.dt,
                    fine.refinement
                ),
                coarse / finer,
                "",
                note,
            ));
        }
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

/// The ratios max abs(E - E0) at dt over at dt/2 of the refinement runs of one density
/// formulation and form, as (base, fine, ratio); NaN if either run stopped early.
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

/// The pairing findings: with continuity density, per form and integrator, the smallest
/// ratio of the max energy error at dt to that at dt/2 over the kernel sets of the
/// refinement runs, with how many are at the integrator's order ([`order_ratio`]) and how
/// many shrink ([`SHRINK_RATIO`]); then, per form, with which density formulation its error
/// shrinks.
fn pairing_rows(check: &DriftCheck) -> Vec<SummaryRow> {
    let mut rows = Vec::new();
    for form in PressureForm::ALL {
        let pairs = refinement_ratios(check, DensityFormulation::Continuity, form);
        for integrator in Integrator::ALL {
            let of: Vec<_> = pairs
                .iter()
                .filter(|(base, _, _)| base.integrator == integrator)
                .collect();
            let Some(&&(first, fine, _)) = of.first() else {
                continue;
            };
            let at_order = of
                .iter()
                .filter(|(_, _, ratio)| *ratio >= order_ratio(integrator))
                .count();
            let shrinking = of
                .iter()
                .filter(|(_, _, ratio)| *ratio >= SHRINK_RATIO)
                .count();
            let weakest = of
                .iter()
                .min_by(|a, b| a.2.total_cmp(&b.2))
                .map_or("", |(base, _, _)| base.kernel_set.as_str());
            rows.push(SummaryRow::finding(
                SECTION,
                format!(
                    "pairing, {form} with continuity density ({}), {}: min over kernel sets of \
                     the ratio of max abs(E - E0) at dt to that at dt/{}, {}D, no viscosity",
                    continuity_equation(form),
                    integrator.as_str(),
                    fine.refinement,
                    first.dim
                ),
                min_nan(of.iter().map(|(_, _, ratio)| *ratio)),
                "",
                format!(
                    "weakest: {weakest}; at the integrator's order (>= {}) for {at_order} of {n}, \
                     shrinking (>= {SHRINK_RATIO}) for {shrinking} of {n} kernel sets; expected: \
                     {}",
                    order_ratio(integrator),
                    pairing_expectation(form),
                    n = of.len()
                ),
            ));
        }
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
            "variational for every kernel set"
        }
        PressureForm::MeanPressure => "not variational (half the force)",
        PressureForm::NonConservative => "not variational",
    }
}

/// Per symmetric form with refinement runs of both formulations: with which density
/// formulation its energy error shrinks with dt (every ratio >= [`SHRINK_RATIO`]), on the
/// kernel sets both refined. One row per formulation, its smallest ratio as the figure; the
/// answer in the note.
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
        // The smallest ratio on the kernel sets both refined (NaN if any is): the error
        // shrinks with the formulation if every ratio, so the smallest, is >= SHRINK_RATIO.
        let smallest = |pairs: &[(&DriftRun, &DriftRun, f64)]| {
            min_nan(
                pairs
                    .iter()
                    .filter(|(b, _, _)| both.contains(&b.kernel_set))
                    .map(|(_, _, ratio)| *ratio),
            )
        };
        let (with_summation, with_continuity) = (smallest(&summation), smallest(&continuity));
        let pairs_with = match (
            with_summation >= SHRINK_RATIO,
            with_continuity >= SHRINK_RATIO,
        ) {
            (true, true) => "both",
            (true, false) => "summation only",
            (false, true) => "continuity only",
            (false, false) => "neither",
        };
        let expected = match form {
            PressureForm::DensityWeighted => "both",
            PressureForm::PressureSum => "continuity only",
            _ => "neither",
        };
        let sets: Vec<&str> = both.iter().map(|s| s.as_str()).collect();
        for (density, ratio) in [
            (DensityFormulation::Summation, with_summation),
            (DensityFormulation::Continuity, with_continuity),
        ] {
            let reading = if ratio >= SHRINK_RATIO {
                format!("shrinks with dt (every ratio >= {SHRINK_RATIO})")
            } else if ratio.is_nan() {
                "not measured (a run stopped early)".to_owned()
            } else {
                format!("does not shrink with dt (a ratio below {SHRINK_RATIO})")
            };
            rows.push(SummaryRow::finding(
                SECTION,
                format!(
                    "pairing, {form}, {} density: min ratio of max abs(E - E0) at dt to that \
                     at dt/2 (2D {}, every integrator)",
                    match density {
                        DensityFormulation::Summation => "summation",
                        DensityFormulation::Continuity => "continuity",
                    },
                    sets.join(", ")
                ),
                ratio,
                "",
                format!(
                    "{reading}; so its error shrinks with: {pairs_with}; expected from the \
                     derivation: {expected}"
                ),
            ));
        }
    }
    rows
}
