//! The dynamic momentum check: a free 2D blob (112 particles, Wendland C2, 1000 steps per
//! run) with every pressure form and both integrators, plus the dt refinement of forms A
//! and B, computed once and shared by the tests.
//!
//! Tolerances:
//! - momentum and angular momentum of the symmetric forms: [`round_off_tolerance`] =
//!   steps x 100 eps (each step's kicks round every velocity by at most ~(1 + n) eps
//!   relative, n neighbours; the worst case adds them all up), 2.2e-11 at 1000 steps. The
//!   measured drifts are ~1e-15.
//! - the control: [`CONTROL_THRESHOLD`] = 1e-6 (the static momentum check's bound, shared),
//!   four orders above that tolerance and far below the O(0.1) drift its unbalanced pair
//!   forces give (measured 0.1 to 1).
//! - energy: ratios between integrators and between time steps, from the integrators'
//!   orders (see each test).

use sph_core::{Integrator, PressureForm};
use sph_kernels::KernelSetName;
use sph_verify::checks::Size;
use sph_verify::checks::momentum::CONTROL_THRESHOLD;
use sph_verify::checks::momentum::drift::{
    self, DriftCheck, DriftCheckConfig, DriftMaxima, DriftRun, ViscosityCase, round_off_tolerance,
    write_drift_report,
};
use sph_verify::progress::Progress;
use sph_verify::report::{Report, SummaryRow, Verdict};
use std::sync::OnceLock;

const STEPS: u64 = 1000;

/// 2D only, a disc of radius 0.06 m (112 particles), Wendland C2 (a variational kernel
/// set: one kernel for density and gradient), every form, both integrators, no viscous
/// variant, dt refinement of forms A and B (as the notes write it).
fn config() -> DriftCheckConfig {
    DriftCheckConfig {
        radius_2d: Some(0.06),
        radius_3d: None,
        steps: STEPS,
        sample_interval: 50,
        kernel_sets: vec![KernelSetName::WendlandC2],
        viscous_integrators: vec![],
        refinement_forms: vec![PressureForm::DensityWeighted, PressureForm::MeanPressure],
        ..DriftCheckConfig::new(Size::Quick)
    }
}

fn check() -> &'static DriftCheck {
    static CHECK: OnceLock<DriftCheck> = OnceLock::new();
    CHECK.get_or_init(|| drift::run(&config(), &Progress::hidden()))
}

fn describe(r: &DriftRun) -> String {
    format!(
        "{}D {} {} {} {} viscosity, dt/{}",
        r.dim,
        r.kernel_set,
        r.form,
        r.integrator.as_str(),
        r.viscosity,
        r.refinement
    )
}

fn base_run(form: PressureForm, integrator: Integrator) -> &'static DriftRun {
    check()
        .base_runs()
        .find(|r| r.form == form && r.integrator == integrator)
        .unwrap_or_else(|| panic!("no base run of {form} with {integrator:?}"))
}

fn refined_run(form: PressureForm, integrator: Integrator) -> &'static DriftRun {
    check()
        .runs
        .iter()
        .find(|r| r.refinement == 2 && r.form == form && r.integrator == integrator)
        .unwrap_or_else(|| panic!("no refinement run of {form} with {integrator:?}"))
}

/// The assertion both the symmetric forms and the control are held to.
fn conserves_to_round_off(r: &DriftRun) -> Result<(), String> {
    let tolerance = round_off_tolerance(r.steps);
    let (p, l) = (r.max_momentum_drift(), r.max_angular_momentum_drift());
    if p < tolerance && l < tolerance {
        Ok(())
    } else {
        Err(format!(
            "{}: max rel. momentum drift {p:.3e}, angular {l:.3e}, tolerance {tolerance:.1e} \
             ({} steps x 100 eps)",
            describe(r),
            r.steps
        ))
    }
}

/// Every case ran to the end, with its samples.
#[test]
fn every_run_completes_with_its_samples() {
    let check = check();
    // 4 forms x 2 integrators, plus 2 refined forms x 2 integrators.
    assert_eq!(check.runs.len(), 4 * 2 + 2 * 2);
    for r in &check.runs {
        assert!(r.completed(), "{}: {:?}", describe(r), r.failure);
        assert_eq!(r.steps, STEPS * r.refinement, "{}", describe(r));
        // Step 0, every step below the interval (50, times the refinement), then every
        // interval up to the last.
        let interval = 50 * r.refinement;
        let expected = 1 + (interval - 1) + r.steps / interval;
        assert_eq!(r.samples.len() as u64, expected, "{}", describe(r));
        assert!(
            r.particles > 100,
            "{}: {} particles",
            describe(r),
            r.particles
        );
    }
}

/// The three symmetric forms: linear momentum and angular momentum (about the centre of
/// mass) to round-off over 1000 steps with both integrators.
#[test]
fn symmetric_forms_conserve_momentum_and_angular_momentum_to_round_off() {
    let symmetric = check().runs.iter().filter(|r| r.form.conserves_momentum());
    for r in symmetric {
        if let Err(message) = conserves_to_round_off(r) {
            panic!("{message}");
        }
    }
}

/// The control fails the same assertion on the same blob, by far: its momentum drift and
/// its angular momentum drift (about the centre of mass: its pair forces are along r_ij but
/// unequal, so they exert a net torque) each exceed [`CONTROL_THRESHOLD`], four orders above
/// the round-off tolerance. So neither measurement is blind.
#[test]
fn non_conservative_control_fails_the_same_assertion() {
    for r in check().of_form(PressureForm::NonConservative) {
        assert!(
            conserves_to_round_off(r).is_err(),
            "{}: the control passed the round-off assertion",
            describe(r)
        );
        for (what, drift) in [
            ("momentum", r.max_momentum_drift()),
            ("angular momentum", r.max_angular_momentum_drift()),
        ] {
            assert!(
                drift > CONTROL_THRESHOLD,
                "{}: max rel. {what} drift {drift:.3e}, the control must exceed \
                 {CONTROL_THRESHOLD:.0e}",
                describe(r)
            );
        }
    }
}

/// Form A with a variational kernel set conserves E = KE + U up to the integrator's error:
/// first order for symplectic Euler, second for leapfrog. At c dt/h ~ 0.09 the leapfrog error
/// is an order of magnitude smaller (measured ~13x over every step); the bound asks for a
/// factor 2, which equal errors (or swapped integrators) would fail.
#[test]
fn leapfrog_conserves_form_a_energy_better_than_symplectic_euler() {
    let euler = base_run(PressureForm::DensityWeighted, Integrator::SymplecticEuler);
    let leapfrog = base_run(PressureForm::DensityWeighted, Integrator::Leapfrog);
    let (e, l) = (euler.max_energy_drift(), leapfrog.max_energy_drift());
    assert!(
        l < 0.5 * e,
        "max |E - E0|/KE0: leapfrog {l:.3e}, symplectic Euler {e:.3e}; expected leapfrog < half"
    );
}

/// Form A's energy error is the integrator's: halving dt (same start, same end time) divides
/// it by ~2 for symplectic Euler (first order) and ~4 for leapfrog (second order). The
/// bands [1.5, 3] and [3, 6] separate the two orders from each other and from a
/// dt-independent error (ratio 1).
#[test]
fn form_a_energy_error_shrinks_with_the_integrators_order() {
    for (integrator, band) in [
        (Integrator::SymplecticEuler, 1.5..3.0),
        (Integrator::Leapfrog, 3.0..6.0),
    ] {
        let coarse = base_run(PressureForm::DensityWeighted, integrator).max_energy_drift();
        let fine = refined_run(PressureForm::DensityWeighted, integrator).max_energy_drift();
        let ratio = coarse / fine;
        assert!(
            band.contains(&ratio),
            "{integrator:?}: max |E - E0|/KE0 {coarse:.3e} at dt, {fine:.3e} at dt/2, ratio \
             {ratio:.2}, expected in {band:?}"
        );
    }
}

/// Form B as the notes write it (with the 1/2) is not variational: about half the pressure
/// force of form A, so it conserves roughly KE + U/2 and E = KE + U rises by ~U/2, an error
/// of the form, not of the integrator, which halving dt does not shrink (ratio < 1.5, where
/// an integrator-limited error would give >= 2 as form A's does), and which with leapfrog is
/// far above form A's (more than 10 times; measured ~150).
#[test]
fn mean_pressure_energy_error_is_the_forms() {
    for integrator in Integrator::ALL {
        let coarse = base_run(PressureForm::MeanPressure, integrator).max_energy_drift();
        let fine = refined_run(PressureForm::MeanPressure, integrator).max_energy_drift();
        assert!(
            coarse / fine < 1.5,
            "{integrator:?}: form B's max |E - E0|/KE0 {coarse:.3e} at dt, {fine:.3e} at dt/2"
        );
    }
    let form_b = base_run(PressureForm::MeanPressure, Integrator::Leapfrog).max_energy_drift();
    let form_a = base_run(PressureForm::DensityWeighted, Integrator::Leapfrog).max_energy_drift();
    assert!(
        form_b > 10.0 * form_a,
        "leapfrog max |E - E0|/KE0: form B {form_b:.3e}, form A {form_a:.3e}"
    );
}

/// A run that cannot start (here: a disc too small to hold a particle) is a recorded result
/// with the error's message, not a panic.
#[test]
fn a_failed_run_is_recorded_with_its_message() {
    let config = DriftCheckConfig {
        radius_2d: Some(0.001),
        radius_3d: None,
        forms: vec![PressureForm::DensityWeighted],
        kernel_sets: vec![KernelSetName::Cubic],
        integrators: vec![Integrator::Leapfrog],
        viscous_integrators: vec![],
        refinement_forms: vec![],
        ..DriftCheckConfig::new(Size::Quick)
    };
    let check = drift::run(&config, &Progress::hidden());
    assert_eq!(check.runs.len(), 1);
    let r = &check.runs[0];
    let message = r.failure.as_deref().unwrap_or("");
    assert!(message.contains("no fluid particles"), "{message:?}");
    assert!(r.samples.is_empty() && r.steps == 0);
}

/// The report writes both tables (one row per run; one per sample), the plots and the
/// summary rows, all readable.
#[test]
fn the_drift_report_writes_readable_tables_plots_and_a_summary() {
    let dir = tempfile::tempdir().unwrap();
    let report = Report::new(dir.path()).unwrap();
    let check = check();
    write_drift_report(&report, check).unwrap();

    let mut table = csv::Reader::from_path(dir.path().join("results/momentum_drift.csv")).unwrap();
    let header: Vec<String> = table.headers().unwrap().iter().map(str::to_owned).collect();
    for column in [
        "dim",
        "form",
        "kernel_set",
        "integrator",
        "viscosity",
        "particles",
        "steps",
        "dt",
        "max_rel_momentum_drift",
        "max_rel_angular_momentum_drift",
        "max_rel_energy_drift",
        "final_rel_energy_drift",
        "status",
    ] {
        assert!(
            header.iter().any(|h| h == column),
            "missing column {column}: {header:?}"
        );
    }
    let column = |name: &str| header.iter().position(|h| h == name).unwrap();
    let records: Vec<csv::StringRecord> = table.records().map(Result::unwrap).collect();
    assert_eq!(records.len(), check.runs.len());
    for (record, run) in records.iter().zip(&check.runs) {
        assert_eq!(&record[column("form")], run.form.as_str());
        assert_eq!(&record[column("integrator")], run.integrator.as_str());
        assert_eq!(&record[column("status")], "completed");
        let drift: f64 = record[column("max_rel_momentum_drift")].parse().unwrap();
        assert_eq!(drift, run.max_momentum_drift(), "{}", describe(run));
        assert_eq!(
            &record[column("viscosity")],
            ViscosityCase::None.as_str(),
            "{}",
            describe(run)
        );
    }

    let series =
        csv::Reader::from_path(dir.path().join("results/momentum_drift_series.csv")).unwrap();
    let samples: usize = check.runs.iter().map(|r| r.samples.len()).sum();
    assert_eq!(series.into_records().count(), samples);

    for stem in ["momentum_drift", "momentum_drift_energy_2d"] {
        let png = std::fs::read(dir.path().join(format!("plots/{stem}.png"))).unwrap();
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n", "{stem}.png is not a PNG");
        let svg = std::fs::read_to_string(dir.path().join(format!("plots/{stem}.svg"))).unwrap();
        assert!(
            svg.contains("<svg") && svg.contains("density-weighted"),
            "{stem}.svg has no labelled curves"
        );
    }
    assert!(
        !dir.path()
            .join("plots/momentum_drift_energy_3d.png")
            .exists()
    );

    let summary = std::fs::read_to_string(dir.path().join("results/summary.md")).unwrap();
    assert!(
        summary.contains("| momentum-drift | linear momentum: max rel. drift"),
        "{summary}"
    );
    assert!(summary.contains("(the control must fail)"), "{summary}");
    assert!(!summary.contains("FAIL"), "{summary}");
}

/// The drift summary rows written for `check` (through the report, as a user reads them).
fn summary_of(check: &DriftCheck) -> Vec<SummaryRow> {
    let dir = tempfile::tempdir().unwrap();
    let report = Report::new(dir.path()).unwrap();
    write_drift_report(&report, check).unwrap();
    csv::Reader::from_path(dir.path().join("results/summary.csv"))
        .unwrap()
        .deserialize()
        .collect::<Result<_, _>>()
        .unwrap()
}

/// The summary row of the control's linear momentum drift.
fn control_row(rows: &[SummaryRow]) -> &SummaryRow {
    rows.iter()
        .find(|r| {
            r.item
                .starts_with("linear momentum: min rel. drift, non-conservative")
        })
        .unwrap_or_else(|| panic!("no control row in {rows:#?}"))
}

/// The shared check with every control run changed by `change`.
fn with_control(change: impl Fn(&mut DriftRun)) -> DriftCheck {
    let mut check = check().clone();
    for r in &mut check.runs {
        if r.form == PressureForm::NonConservative {
            change(r);
        }
    }
    check
}

/// `r` as if it had blown up in its first step: its start measured, no step taken.
fn stop_at_first_step(r: &mut DriftRun) {
    r.samples.truncate(1);
    r.steps = 0;
    r.maxima = DriftMaxima::default();
    r.maxima.include(&r.samples[0]);
    r.failure = Some("step 1: blow-up".into());
}

/// Regression: the control's minimum dropped NaN (`fold(INFINITY, f64::min)`), so a control
/// whose drifts were all NaN showed `inf` and passed "the control must fail".
#[test]
fn a_nan_control_drift_does_not_pass_the_control_row() {
    let check = with_control(|r| r.maxima.momentum = f64::NAN);
    let rows = summary_of(&check);
    let row = control_row(&rows);
    assert_eq!(row.verdict, Verdict::Fail, "{row:?}");
    assert_eq!(row.measured, "NaN", "{row:?}");
}

/// Regression: a control run that stopped at its first step was filtered out of the control
/// row. It blew up at once, so it failed to conserve: it is counted and named, and supports
/// the verdict.
#[test]
fn a_control_that_stops_at_its_first_step_is_counted_as_failing() {
    let total = check().of_form(PressureForm::NonConservative).count();
    let mut check = check().clone();
    let first = check
        .runs
        .iter_mut()
        .find(|r| r.form == PressureForm::NonConservative)
        .unwrap();
    stop_at_first_step(first);
    let rows = summary_of(&check);
    let row = control_row(&rows);
    assert_eq!(row.verdict, Verdict::Pass, "{row:?}");
    assert!(
        row.item.contains(&format!("(control, {total} runs)")),
        "{row:?}"
    );
    assert!(
        row.measured.contains("1 stopped at the first step"),
        "{row:?}"
    );

    let all_stopped = with_control(stop_at_first_step);
    let rows = summary_of(&all_stopped);
    let row = control_row(&rows);
    assert_eq!(row.verdict, Verdict::Pass, "{row:?}");
    assert!(
        row.measured.starts_with("no run took a step")
            && row
                .measured
                .contains(&format!("{total} stopped at the first step")),
        "{row:?}"
    );
}

/// A control run that could not start measured nothing, so the control is not shown to
/// fail: the row names it and fails.
#[test]
fn a_control_that_does_not_start_fails_the_control_row() {
    let check = with_control(|r| {
        r.samples.clear();
        r.steps = 0;
        r.maxima = DriftMaxima::default();
        r.failure = Some("relaxation: blow-up".into());
    });
    let rows = summary_of(&check);
    let row = control_row(&rows);
    assert_eq!(row.verdict, Verdict::Fail, "{row:?}");
    assert!(row.measured.contains("did not start"), "{row:?}");
}
