//! The static momentum check: every conservative force at round-off on jittered clouds with
//! random pressures and velocities, with the non-conservative pressure form as the control
//! that must fail on the same clouds.
//!
//! Tolerance: a conservative force's pair forces are equal and opposite bit for bit, so the
//! relative sums `|sum m a| / sum |m a|` are only the summation's round-off, ~N eps (N = 144
//! in 2D, 343 in 3D: ~4e-14 at most); [`CONSERVATION_TOLERANCE`] = 1e-12 leaves a margin of
//! 25 over that bound (the measured values are ~1e-16).

use super::table::row_starting;
use sph_core::PressureForm;
use sph_verify::checks::momentum::{
    self, CONSERVATION_TOLERANCE, CONTROL_THRESHOLD, ForceKind, MomentumCheck, MomentumCheckConfig,
    MomentumFigures, write_momentum_report,
};
use sph_verify::checks::sections;
use sph_verify::progress::Progress;
use sph_verify::report::{Criterion, Report, SummaryRow, Verdict};

fn check() -> MomentumCheck {
    momentum::run(&MomentumCheckConfig::default(), &Progress::hidden())
}

fn describe(f: &MomentumFigures) -> String {
    let form = f.form.map_or("-", PressureForm::as_str);
    format!("{}D {} {} {form}", f.dim, f.kernel_set, f.force)
}

fn assert_below(value: f64, what: &str, f: &MomentumFigures) {
    assert!(
        value < CONSERVATION_TOLERANCE,
        "{}: {what} = {value:.3e}, tolerance {CONSERVATION_TOLERANCE:.0e} \
         (round-off of a sum of N equal-and-opposite pair forces, ~N eps)",
        describe(f)
    );
}

/// Every case the check runs: 2 dimensions x 4 kernel sets x (4 forms + 2 viscosities).
#[test]
fn momentum_check_covers_every_form_kernel_set_and_viscosity() {
    let check = check();
    assert_eq!(check.figures.len(), 2 * 4 * 6);
    assert!(check.figures.iter().all(|f| f.rel_force_sum.is_finite()));
}

/// The three symmetric pressure forms: linear and angular momentum to round-off (each pair
/// force is along gradW_ij, hence along r_ij, so the pair torques cancel too).
#[test]
fn conservative_pressure_forms_conserve_linear_and_angular_momentum() {
    let check = check();
    for form in PressureForm::ALL
        .into_iter()
        .filter(|f| f.conserves_momentum())
    {
        for f in check.of(ForceKind::Pressure, Some(form)) {
            assert_below(f.rel_force_sum, "rel. force sum", f);
            assert_below(f.rel_torque_sum, "rel. torque sum", f);
        }
    }
}

/// Monaghan's artificial viscosity: Pi_ij is symmetric and the pair force is along gradW_ij
/// (along r_ij), so both linear and angular momentum are conserved to round-off.
#[test]
fn artificial_viscosity_conserves_linear_and_angular_momentum() {
    for f in check().of(ForceKind::ArtificialViscosity, None) {
        assert_below(f.rel_force_sum, "rel. force sum", f);
        assert_below(f.rel_torque_sum, "rel. torque sum", f);
    }
}

/// Müller's viscosity: the pair force `-mu m_i m_j lapW (v_i - v_j)/(rho_i rho_j)` is equal
/// and opposite, so linear momentum is conserved to round-off; it is along v_j - v_i, not
/// r_ij, so angular momentum is NOT conserved and the torque sum is not asserted here (the
/// report records it as a finding; see the next test).
#[test]
fn muller_viscosity_conserves_linear_momentum() {
    for f in check().of(ForceKind::MullerViscosity, None) {
        assert_below(f.rel_force_sum, "rel. force sum", f);
    }
}

/// The finding, pinned: with random velocities Müller's viscosity exerts a net torque far
/// above round-off (measured ~3e-3 to 2e-2 relative) on every cloud.
#[test]
fn muller_viscosity_does_not_conserve_angular_momentum() {
    for f in check().of(ForceKind::MullerViscosity, None) {
        assert!(
            f.rel_torque_sum > CONTROL_THRESHOLD,
            "{}: rel. torque sum = {:.3e}, expected > {CONTROL_THRESHOLD:.0e} \
             (pair force along v_ij, not r_ij)",
            describe(f),
            f.rel_torque_sum
        );
    }
}

/// The control: `p_j/(rho_i rho_j)` is not symmetric in i and j, so on the same clouds its
/// force sum is far above round-off (measured ~2e-2).
#[test]
fn non_conservative_control_fails_the_force_sum() {
    for f in check().of(ForceKind::Pressure, Some(PressureForm::NonConservative)) {
        assert!(
            f.rel_force_sum > CONTROL_THRESHOLD,
            "{}: rel. force sum = {:.3e}, the control must exceed {CONTROL_THRESHOLD:.0e}",
            describe(f),
            f.rel_force_sum
        );
    }
}

/// The momentum summary rows written for `check`.
fn summary_of(check: &MomentumCheck) -> Vec<SummaryRow> {
    let dir = tempfile::tempdir().unwrap();
    let report = Report::new(dir.path(), sections()).unwrap();
    write_momentum_report(&report, check).unwrap();
    report.summary_rows().unwrap()
}

/// The item of Müller's torque row.
const MULLER_TORQUE: &str = "max rel. torque sum abs(sum r x m a) / sum abs(r) abs(m a), Müller";

/// The rows' figures and criteria, as numbers: every conservative force's force and torque
/// sums judged against [`CONSERVATION_TOLERANCE`] (`<`), Müller's torque a finding, and the
/// control's smallest force sum judged against [`CONTROL_THRESHOLD`] (`>`), each row's value
/// the extreme of its figures.
#[test]
fn summary_rows_judge_the_figures_against_the_tolerances() {
    let check = check();
    let rows = summary_of(&check);
    assert_eq!(rows.len(), 11, "{rows:#?}");
    let form_a = Some(PressureForm::DensityWeighted);
    let max_force = check
        .of(ForceKind::Pressure, form_a)
        .map(|f| f.rel_force_sum)
        .fold(0.0, f64::max);
    let r = row_starting(
        &rows,
        "max rel. force sum abs(sum m a) / sum abs(m a), pressure, density-weighted",
    );
    assert_eq!(r.value, max_force, "{r:?}");
    assert_eq!(
        r.criterion(),
        Some(Criterion::below(CONSERVATION_TOLERANCE))
    );
    assert_eq!((r.unit.as_str(), r.verdict), ("", Verdict::Pass), "{r:?}");
    for r in rows.iter().filter(|r| !r.item.starts_with(MULLER_TORQUE)) {
        if r.item.contains("(control") {
            assert_eq!(
                r.criterion(),
                Some(Criterion::above(CONTROL_THRESHOLD)),
                "{r:?}"
            );
            let min = check
                .of(ForceKind::Pressure, Some(PressureForm::NonConservative))
                .map(|f| f.rel_force_sum)
                .fold(f64::INFINITY, f64::min);
            assert_eq!(r.value, min, "{r:?}");
        } else {
            assert_eq!(r.bound, Some(CONSERVATION_TOLERANCE), "{r:?}");
        }
        assert_eq!(r.verdict, Verdict::Pass, "{r:?}");
    }
    let muller = row_starting(
        &rows,
        "max rel. torque sum abs(sum r x m a) / sum abs(r) abs(m a), Müller",
    );
    assert_eq!(muller.verdict, Verdict::Finding, "{muller:?}");
    assert_eq!(muller.criterion(), None, "{muller:?}");
    assert!(muller.value > CONTROL_THRESHOLD, "{muller:?}");
    assert!(
        rows.iter()
            .all(|r| !r.item.contains('|') && !r.text.contains('|'))
    );
}

/// Müller's torque is a finding only when it is above round-off: at round-off it is judged
/// (and passes) like every other torque sum.
#[test]
fn a_muller_torque_at_round_off_is_judged() {
    let mut check = check();
    for f in &mut check.figures {
        if f.force == ForceKind::MullerViscosity {
            f.rel_torque_sum = 1e-16;
        }
    }
    let rows = summary_of(&check);
    let muller = row_starting(
        &rows,
        "max rel. torque sum abs(sum r x m a) / sum abs(r) abs(m a), Müller",
    );
    assert_eq!(muller.verdict, Verdict::Pass, "{muller:?}");
    assert_eq!(muller.bound, Some(CONSERVATION_TOLERANCE), "{muller:?}");
}

/// Regression: the control's minimum and the conservative forces' maxima dropped NaN
/// (`fold(INFINITY, f64::min)`, `fold(0.0, f64::max)`), so an all-NaN control showed `inf`
/// and passed "the control must fail", and a NaN force sum passed as 0.
#[test]
fn nan_figures_do_not_pass_the_summary_rows() {
    let mut check = check();
    for f in &mut check.figures {
        if f.form == Some(PressureForm::NonConservative)
            || f.form == Some(PressureForm::DensityWeighted)
            || f.force == ForceKind::MullerViscosity
        {
            f.rel_force_sum = f64::NAN;
            f.rel_torque_sum = f64::NAN;
        }
    }
    let rows = summary_of(&check);
    for item in [
        "min rel. force sum abs(sum m a) / sum abs(m a), pressure, non-conservative (control",
        "max rel. force sum abs(sum m a) / sum abs(m a), pressure, density-weighted",
        "max rel. torque sum abs(sum r x m a) / sum abs(r) abs(m a), pressure, density-weighted",
        "max rel. force sum abs(sum m a) / sum abs(m a), Müller viscosity",
        // Müller's torque is a finding when measured, but a NaN measures nothing.
        "max rel. torque sum abs(sum r x m a) / sum abs(r) abs(m a), Müller viscosity",
    ] {
        let r = row_starting(&rows, item);
        assert_eq!(r.verdict, Verdict::Fail, "{r:?}");
        assert!(r.value.is_nan(), "{r:?}");
        assert!(r.criterion().is_some(), "{r:?}");
    }
    let untouched = row_starting(
        &rows,
        "max rel. force sum abs(sum m a) / sum abs(m a), pressure, mean-pressure",
    );
    assert_eq!(untouched.verdict, Verdict::Pass, "{untouched:?}");
}
