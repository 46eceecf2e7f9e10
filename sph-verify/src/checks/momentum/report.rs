//! The momentum check's table and summary rows.

use super::{
    CONSERVATION_TOLERANCE, CONTROL_THRESHOLD, ForceKind, MomentumCheck, MomentumFigures, NAME,
};
use crate::report::{Criterion, Report, ReportError, SummaryRow, max_nan, min_nan};
use serde::Serialize;
use sph_core::PressureForm;
use sph_kernels::KernelSetName;
use std::path::PathBuf;

/// One row of `momentum.csv`.
#[derive(Debug, Serialize)]
struct MomentumRow {
    dim: usize,
    /// The pressure form, "-" for the viscosities (which do not read it).
    form: &'static str,
    kernel_set: KernelSetName,
    force: ForceKind,
    particles: usize,
    rel_force_sum: f64,
    rel_torque_sum: f64,
}

impl From<&MomentumFigures> for MomentumRow {
    fn from(f: &MomentumFigures) -> Self {
        Self {
            dim: f.dim,
            form: f.form.map_or("-", PressureForm::as_str),
            kernel_set: f.kernel_set,
            force: f.force,
            particles: f.particles,
            rel_force_sum: f.rel_force_sum,
            rel_torque_sum: f.rel_torque_sum,
        }
    }
}

/// Writes `momentum.csv` and the summary rows.
pub fn write_momentum_report(
    report: &Report,
    check: &MomentumCheck,
) -> Result<Vec<PathBuf>, ReportError> {
    Ok(vec![
        report.write_csv("momentum.csv", check.figures.iter().map(MomentumRow::from))?,
        report.update_summary(NAME, &summary_rows(check))?,
    ])
}

/// The summary rows: per conservative force, the largest relative force sum and torque sum
/// over every kernel set and dimension, judged against [`CONSERVATION_TOLERANCE`] (Müller's
/// torque, which need not vanish, is a finding when measured); then the control's smallest
/// force sum, which must exceed [`CONTROL_THRESHOLD`].
fn summary_rows(check: &MomentumCheck) -> Vec<SummaryRow> {
    // NaN-propagating (and NaN over no figures), so that neither a NaN nor a missing
    // figure passes.
    let max =
        |force, form, value: fn(&MomentumFigures) -> f64| max_nan(check.of(force, form).map(value));
    let criterion = Criterion::below(CONSERVATION_TOLERANCE);
    let mut rows = Vec::new();
    let conserving = PressureForm::ALL
        .into_iter()
        .filter(|form| form.conserves_momentum())
        .map(|form| (ForceKind::Pressure, Some(form), format!("pressure, {form}")))
        .chain([
            (ForceKind::MullerViscosity, None, "Müller viscosity".into()),
            (
                ForceKind::ArtificialViscosity,
                None,
                "artificial viscosity".into(),
            ),
        ]);
    for (force, form, name) in conserving {
        let f = max(force, form, |m| m.rel_force_sum);
        rows.push(SummaryRow::judged(
            NAME,
            format!(
                "max rel. force sum abs(sum m a) / sum abs(m a), {name} (4 kernel sets, 2D and 3D)"
            ),
            f,
            "",
            criterion,
            format!(
                "worst: {}; equal and opposite pair forces leave round-off, ~N eps",
                worst(check, force, form, |m| m.rel_force_sum)
            ),
        ));
        let t = max(force, form, |m| m.rel_torque_sum);
        let item = format!(
            "max rel. torque sum abs(sum r x m a) / sum abs(r) abs(m a), {name} (4 kernel sets, 2D and \
             3D)"
        );
        let at = worst(check, force, form, |m| m.rel_torque_sum);
        // Müller's pair force is along v_j - v_i, not r_ij: it need not conserve angular
        // momentum, so a torque above round-off is reported as a finding, not a failure (a
        // NaN torque is still a failure: it measures nothing).
        rows.push(
            if force == ForceKind::MullerViscosity && !t.is_nan() && !criterion.holds(t) {
                SummaryRow::finding(
                    NAME,
                    item,
                    t,
                    "",
                    format!(
                        "worst: {at}; pair force along v_ij, not r_ij: angular momentum is not \
                         conserved"
                    ),
                )
            } else {
                SummaryRow::judged(
                    NAME,
                    item,
                    t,
                    "",
                    criterion,
                    format!("worst: {at}; pair torques that cancel leave round-off, ~N eps"),
                )
            },
        );
    }
    let control = PressureForm::NonConservative;
    let min = min_nan(
        check
            .of(ForceKind::Pressure, Some(control))
            .map(|m| m.rel_force_sum),
    );
    let weakest = check
        .of(ForceKind::Pressure, Some(control))
        .min_by(|a, b| a.rel_force_sum.total_cmp(&b.rel_force_sum))
        .map_or_else(|| "none measured".to_owned(), describe);
    rows.push(SummaryRow::judged(
        NAME,
        format!("min rel. force sum abs(sum m a) / sum abs(m a), pressure, {control} (control, 4 kernel \
             sets, 2D and 3D)"),
        min,
        "",
        Criterion::above(CONTROL_THRESHOLD),
        format!("the control must fail: p_j/(rho_i rho_j) is not symmetric; weakest: {weakest}"),
    ));
    rows
}

/// The case of `force` and `form` with the largest `value` (a NaN counts as the largest),
/// e.g. "3D cubic".
fn worst(
    check: &MomentumCheck,
    force: ForceKind,
    form: Option<PressureForm>,
    value: fn(&MomentumFigures) -> f64,
) -> String {
    check
        .of(force, form)
        .max_by(|a, b| value(a).total_cmp(&value(b)))
        .map_or_else(|| "none measured".to_owned(), describe)
}

/// "3D cubic": a measurement's dimension and kernel set.
fn describe(f: &MomentumFigures) -> String {
    format!("{}D {}", f.dim, f.kernel_set)
}
