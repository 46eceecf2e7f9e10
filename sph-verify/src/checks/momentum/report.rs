//! The momentum check's table and summary rows.

use super::{
    CONSERVATION_TOLERANCE, CONTROL_THRESHOLD, ForceKind, MomentumCheck, MomentumFigures, NAME,
};
use crate::report::{Report, ReportError, SummaryRow, Verdict, max_nan, min_nan};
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

fn summary_rows(check: &MomentumCheck) -> Vec<SummaryRow> {
    let row = |item, measured, criterion, verdict| {
        SummaryRow::new(NAME, item, measured, criterion, verdict)
    };
    // NaN-propagating (and NaN over no figures), so that neither a NaN nor a missing
    // figure passes.
    let max =
        |force, form, value: fn(&MomentumFigures) -> f64| max_nan(check.of(force, form).map(value));
    let criterion = format!("< {CONSERVATION_TOLERANCE:.0e}");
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
        rows.push(row(
            format!("{name}: max rel. force sum (4 kernel sets, 2D and 3D)"),
            format!("{f:.1e}"),
            criterion.clone(),
            Verdict::from_pass(f < CONSERVATION_TOLERANCE),
        ));
        let t = max(force, form, |m| m.rel_torque_sum);
        // Müller's pair force is along v_j - v_i, not r_ij: it need not conserve angular
        // momentum, so a torque above round-off is reported as a finding, not a failure (a
        // NaN torque is still a failure: it measures nothing).
        let (t_criterion, verdict) = if force == ForceKind::MullerViscosity && !t.is_nan() {
            if t < CONSERVATION_TOLERANCE {
                (criterion.clone(), Verdict::Pass)
            } else {
                (
                    "none: pair force along v_ij, not r_ij (angular momentum not conserved)".into(),
                    Verdict::Finding,
                )
            }
        } else {
            (
                criterion.clone(),
                Verdict::from_pass(t < CONSERVATION_TOLERANCE),
            )
        };
        rows.push(row(
            format!("{name}: max rel. torque sum (4 kernel sets, 2D and 3D)"),
            format!("{t:.1e}"),
            t_criterion,
            verdict,
        ));
    }
    let control = PressureForm::NonConservative;
    let min = min_nan(
        check
            .of(ForceKind::Pressure, Some(control))
            .map(|m| m.rel_force_sum),
    );
    rows.push(row(
        format!("pressure, {control} (control): min rel. force sum"),
        format!("{min:.1e}"),
        format!("> {CONTROL_THRESHOLD:.0e} (the control must fail)"),
        Verdict::from_pass(min > CONTROL_THRESHOLD),
    ));
    rows
}
