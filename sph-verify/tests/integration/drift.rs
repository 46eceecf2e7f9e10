//! The dynamic momentum check: a free 2D blob (112 particles, Wendland C2, 1000 steps per
//! run) with every pressure form, both integrators and both density formulations
//! (summation, continuity), plus the dt refinement of forms A and B and pressure-sum with
//! summation density and of pressure-sum and form B with continuity density, computed once
//! and shared by the tests.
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

use sph_core::{DensityFormulation, Integrator, PressureForm};
use sph_kernels::KernelSetName;
use sph_verify::checks::Size;
use sph_verify::checks::momentum::CONTROL_THRESHOLD;
use sph_verify::checks::momentum::drift::{
    self, DriftCheck, DriftCheckConfig, DriftMaxima, DriftRun, ViscosityCase, round_off_tolerance,
    write_drift_report,
};
use sph_verify::checks::sections;
use sph_verify::progress::Progress;
use sph_verify::report::{Criterion, Report, SummaryRow, Verdict};
use std::sync::OnceLock;

const STEPS: u64 = 1000;

/// 2D only, a disc of radius 0.06 m (112 particles), Wendland C2 (a variational kernel
/// set: one kernel for density and gradient), every form, both integrators, both density
/// formulations, no viscous variant; dt refinement with summation density of forms A, B (as
/// the notes write it) and pressure-sum, with continuity density of pressure-sum and B.
fn config() -> DriftCheckConfig {
    DriftCheckConfig {
        radius_2d: Some(0.06),
        radius_3d: None,
        steps: STEPS,
        sample_interval: 50,
        kernel_sets: vec![KernelSetName::WendlandC2],
        densities: vec![
            DensityFormulation::Summation,
            DensityFormulation::Continuity,
        ],
        viscous_integrators: vec![],
        refinement_forms: vec![
            PressureForm::DensityWeighted,
            PressureForm::MeanPressure,
            PressureForm::PressureSum,
        ],
        continuity_refinement_forms: vec![PressureForm::PressureSum, PressureForm::MeanPressure],
        continuity_refinement_kernel_sets: vec![KernelSetName::WendlandC2],
        ..DriftCheckConfig::new(Size::Quick)
    }
}

fn check() -> &'static DriftCheck {
    static CHECK: OnceLock<DriftCheck> = OnceLock::new();
    CHECK.get_or_init(|| drift::run(&config(), &Progress::hidden()))
}

fn describe(r: &DriftRun) -> String {
    format!(
        "{}D {:?} density {} {} {} {} viscosity, dt/{}",
        r.dim,
        r.density,
        r.kernel_set,
        r.form,
        r.integrator.as_str(),
        r.viscosity,
        r.refinement
    )
}

const SUMMATION: DensityFormulation = DensityFormulation::Summation;
const CONTINUITY: DensityFormulation = DensityFormulation::Continuity;

fn base_run(
    density: DensityFormulation,
    form: PressureForm,
    integrator: Integrator,
) -> &'static DriftRun {
    check()
        .of_density(density)
        .find(|r| r.form == form && r.integrator == integrator)
        .unwrap_or_else(|| panic!("no {density:?} base run of {form} with {integrator:?}"))
}

fn refined_run(
    density: DensityFormulation,
    form: PressureForm,
    integrator: Integrator,
) -> &'static DriftRun {
    check()
        .runs
        .iter()
        .find(|r| {
            r.refinement == 2
                && r.density == density
                && r.form == form
                && r.integrator == integrator
        })
        .unwrap_or_else(|| panic!("no {density:?} refinement run of {form} with {integrator:?}"))
}

/// max |E - E0|/KE0 at dt over the same at dt/2 (same start, same end time).
fn refinement_ratio(
    density: DensityFormulation,
    form: PressureForm,
    integrator: Integrator,
) -> (f64, f64, f64) {
    let coarse = base_run(density, form, integrator).max_energy_drift();
    let fine = refined_run(density, form, integrator).max_energy_drift();
    (coarse, fine, coarse / fine)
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

/// Every case of a symmetric form ran to the end, with its samples; a control run either
/// did too or stopped when its growing speeds took dt above the CFL bound (the continuity
/// control with leapfrog does, at step ~470), with its samples up to the stop.
#[test]
fn every_run_completes_with_its_samples() {
    let check = check();
    // Per density, 4 forms x 2 integrators; refinement of 3 forms (summation) and 2 forms
    // (continuity) x 2 integrators.
    assert_eq!(check.runs.len(), 2 * 4 * 2 + 3 * 2 + 2 * 2);
    for density in [SUMMATION, CONTINUITY] {
        assert_eq!(check.of_density(density).count(), 4 * 2, "{density:?}");
    }
    for r in &check.runs {
        if r.form.conserves_momentum() || r.completed() {
            assert!(r.completed(), "{}: {:?}", describe(r), r.failure);
            assert_eq!(r.steps, STEPS * r.refinement, "{}", describe(r));
        } else {
            let message = r.failure.as_deref().unwrap_or("");
            assert!(
                message.contains("exceeds the stable bound") && r.steps > 0,
                "{}: stopped after {} steps: {message}",
                describe(r),
                r.steps
            );
            continue;
        }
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
    let euler = base_run(
        SUMMATION,
        PressureForm::DensityWeighted,
        Integrator::SymplecticEuler,
    );
    let leapfrog = base_run(
        SUMMATION,
        PressureForm::DensityWeighted,
        Integrator::Leapfrog,
    );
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
        let (coarse, fine, ratio) =
            refinement_ratio(SUMMATION, PressureForm::DensityWeighted, integrator);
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
        let (coarse, fine, ratio) =
            refinement_ratio(SUMMATION, PressureForm::MeanPressure, integrator);
        assert!(
            ratio < 1.5,
            "{integrator:?}: form B's max |E - E0|/KE0 {coarse:.3e} at dt, {fine:.3e} at dt/2"
        );
    }
    let form_b =
        base_run(SUMMATION, PressureForm::MeanPressure, Integrator::Leapfrog).max_energy_drift();
    let form_a = base_run(
        SUMMATION,
        PressureForm::DensityWeighted,
        Integrator::Leapfrog,
    )
    .max_energy_drift();
    assert!(
        form_b > 10.0 * form_a,
        "leapfrog max |E - E0|/KE0: form B {form_b:.3e}, form A {form_a:.3e}"
    );
}

/// The bound between an error that shrinks with dt and one that does not, on the ratio of
/// the max energy error at dt to that at dt/2: an error of order p gives 2^p (higher-order
/// terms add to it), a dt-independent one (the form's) 1; 1.5 is halfway between 1 and the
/// 2 of the lowest order, first.
const SHRINKS: f64 = 1.5;

/// The pairing argument (`sph_core::continuity`): pressure-sum with the volume-weighted
/// continuity equation is variational, so only the integrator's error is left and halving dt
/// shrinks it at the integrator's order: ratio >= [`SHRINKS`] for symplectic Euler (first
/// order) and in the second-order band [3, 6] for leapfrog, the band of form A's test above.
/// (Before the engine took leapfrog's second density half-step at the new densities, this
/// pairing measured 2.2 to 2.9 with leapfrog: first order; the band catches that.) The
/// control is the existing finding on the same blob: with summation density pressure-sum is
/// not variational, its error is mostly the form's and shrinks by less than [`SHRINKS`]
/// (measured: leapfrog 1.17; symplectic Euler 1.37, above 1 because its integrator part is as
/// large as form A's, ~1e-2).
#[test]
fn continuity_pressure_sum_energy_error_shrinks_with_dt_and_summation_does_not() {
    for integrator in Integrator::ALL {
        let (coarse, fine, ratio) =
            refinement_ratio(CONTINUITY, PressureForm::PressureSum, integrator);
        let order_band = match integrator {
            Integrator::SymplecticEuler => SHRINKS..f64::INFINITY,
            Integrator::Leapfrog => 3.0..6.0,
        };
        assert!(
            order_band.contains(&ratio),
            "continuity density, {integrator:?}: pressure-sum's max |E - E0|/KE0 {coarse:.3e} \
             at dt, {fine:.3e} at dt/2, ratio {ratio:.2}; expected in {order_band:?} (the \
             integrator's order; a form's error gives ~1)"
        );
        let (coarse, fine, ratio) =
            refinement_ratio(SUMMATION, PressureForm::PressureSum, integrator);
        assert!(
            ratio < SHRINKS,
            "summation density (the control), {integrator:?}: pressure-sum's max |E - E0|/KE0 \
             {coarse:.3e} at dt, {fine:.3e} at dt/2, ratio {ratio:.2}; expected < {SHRINKS} \
             (the form's error)"
        );
    }
}

/// The second control, with continuity density itself: form B given the volume-weighted
/// rate has half the force of its partner (pressure-sum), so its error is the form's and
/// does not shrink (ratio < [`SHRINKS`]; measured 1.00), and stays above pressure-sum's at
/// dt/2 by more than 10 times (measured ~570 with leapfrog, ~15 with symplectic Euler). So
/// the ratio above tells the pairing, not continuity density as such.
#[test]
fn continuity_mean_pressure_energy_error_is_the_forms() {
    for integrator in Integrator::ALL {
        let (coarse, fine, ratio) =
            refinement_ratio(CONTINUITY, PressureForm::MeanPressure, integrator);
        assert!(
            ratio < SHRINKS,
            "continuity density, {integrator:?}: form B's max |E - E0|/KE0 {coarse:.3e} at dt, \
             {fine:.3e} at dt/2, ratio {ratio:.2}; expected < {SHRINKS}"
        );
        let pressure_sum =
            refined_run(CONTINUITY, PressureForm::PressureSum, integrator).max_energy_drift();
        assert!(
            fine > 10.0 * pressure_sum,
            "continuity density, {integrator:?}, dt/2: form B {fine:.3e}, pressure-sum \
             {pressure_sum:.3e}"
        );
    }
}

/// A continuity run starts from what its relaxation leaves: the blob at rho0 (no surface
/// deficit), where every pressure is zero, so the relaxation does not move it (residual 0)
/// and the internal energy `sum m e(rho)` of the stored densities is exactly 0 (e(rho0) = 0).
/// The summation runs of the same blob start with a surface short of neighbours: recomputed
/// densities give them a nonzero internal energy, which a continuity run would show too if
/// its energy were taken from summation densities rather than from its state.
#[test]
fn continuity_runs_start_at_rest_density_and_measure_the_state_density() {
    for r in check().runs.iter().filter(|r| r.density == CONTINUITY) {
        assert_eq!(r.relaxation_residual, 0.0, "{}", describe(r));
        assert_eq!(r.scales.internal_energy, 0.0, "{}", describe(r));
    }
    for r in check().runs.iter().filter(|r| r.density == SUMMATION) {
        let ratio = r.scales.internal_energy / r.scales.kinetic_energy;
        assert!(
            ratio.abs() > 1e-6,
            "{}: U(0)/KE(0) = {ratio:.3e}, expected the relaxed surface's nonzero U",
            describe(r)
        );
    }
}

/// A run that cannot start (here: a disc too small to hold a particle) is a recorded result
/// with the error's message, not a panic, with either density formulation.
#[test]
fn a_failed_run_is_recorded_with_its_message() {
    let config = DriftCheckConfig {
        radius_2d: Some(0.001),
        radius_3d: None,
        forms: vec![PressureForm::DensityWeighted],
        kernel_sets: vec![KernelSetName::Cubic],
        integrators: vec![Integrator::Leapfrog],
        densities: vec![SUMMATION, CONTINUITY],
        viscous_integrators: vec![],
        refinement_forms: vec![],
        continuity_refinement_forms: vec![],
        ..DriftCheckConfig::new(Size::Quick)
    };
    let check = drift::run(&config, &Progress::hidden());
    assert_eq!(check.runs.len(), 2);
    for (r, density) in check.runs.iter().zip([SUMMATION, CONTINUITY]) {
        assert_eq!(r.density, density);
        let message = r.failure.as_deref().unwrap_or("");
        assert!(message.contains("no fluid particles"), "{message:?}");
        assert!(r.samples.is_empty() && r.steps == 0);
    }
}

/// The report writes both tables (one row per run; one per sample), the plots and the
/// summary rows, all readable.
#[test]
fn the_drift_report_writes_readable_tables_plots_and_a_summary() {
    let dir = tempfile::tempdir().unwrap();
    let report = Report::new(dir.path(), sections()).unwrap();
    let check = check();
    write_drift_report(&report, check).unwrap();

    let mut table = csv::Reader::from_path(dir.path().join("results/momentum_drift.csv")).unwrap();
    let header: Vec<String> = table.headers().unwrap().iter().map(str::to_owned).collect();
    for column in [
        "dim",
        "density",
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
        let density = match run.density {
            SUMMATION => "summation",
            CONTINUITY => "continuity",
        };
        assert_eq!(&record[column("density")], density);
        let status = if run.completed() {
            "completed"
        } else {
            "failed"
        };
        assert_eq!(&record[column("status")], status, "{}", describe(run));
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

    for stem in [
        "momentum_drift",
        "momentum_drift_energy_2d",
        "momentum_drift_energy_continuity_2d",
    ] {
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
    assert!(!summary.contains("FAIL"), "{summary}");
    let rows: Vec<SummaryRow> = csv::Reader::from_path(dir.path().join("results/summary.csv"))
        .unwrap()
        .deserialize()
        .collect::<Result<_, _>>()
        .unwrap();
    for tag in ["", ", continuity density"] {
        let conservative = row(
            &rows,
            &format!("linear momentum{tag}: max rel. drift over every step"),
        );
        assert_eq!(conservative.unit, "steps x 100 eps", "{conservative:?}");
        assert_eq!(
            conservative.criterion(),
            Some(Criterion::below(1.0)),
            "{conservative:?}"
        );
        assert_eq!(conservative.verdict, Verdict::Pass, "{conservative:?}");
        let control = row(
            &rows,
            &format!("linear momentum{tag}: min rel. drift, non-conservative"),
        );
        assert_eq!(
            control.criterion(),
            Some(Criterion::above(CONTROL_THRESHOLD)),
            "{control:?}"
        );
        assert_eq!(control.verdict, Verdict::Pass, "{control:?}");
    }
    // The summation row's figure: each symmetric run's drift over its own tolerance.
    let worst = check
        .of_density(SUMMATION)
        .chain(
            check
                .runs
                .iter()
                .filter(|r| r.refinement > 1 && r.density == SUMMATION),
        )
        .filter(|r| r.form.conserves_momentum())
        .map(|r| r.max_momentum_drift() / round_off_tolerance(r.steps))
        .fold(0.0, f64::max);
    assert_eq!(
        row(&rows, "linear momentum: max rel. drift over every step").value,
        worst
    );
    // The pairing findings, from the refinement runs of both formulations: pressure-sum's
    // error shrinks with continuity density only, mean-pressure's with neither.
    let pairing = |form: &str, density: &str| {
        row(
            &rows,
            &format!("pairing, {form}, {density} density: min ratio"),
        )
    };
    for (form, summation, continuity, answer) in [
        ("pressure-sum", false, true, "continuity only"),
        ("mean-pressure", false, false, "neither"),
    ] {
        for (density, shrinks) in [("summation", summation), ("continuity", continuity)] {
            let r = pairing(form, density);
            assert_eq!(r.verdict, Verdict::Finding, "{r:?}");
            assert_eq!(r.value >= 1.5, shrinks, "{r:?}");
            assert!(
                r.text
                    .contains(&format!("its error shrinks with: {answer};")),
                "{r:?}"
            );
        }
    }
    let long: Vec<&SummaryRow> = rows
        .iter()
        .filter(|r| r.text.chars().count() > 160 || r.item.contains('|') || r.text.contains('|'))
        .collect();
    assert!(
        long.is_empty(),
        "notes over 160 characters, or a '|': {long:#?}"
    );
}

fn row<'a>(rows: &'a [SummaryRow], item: &str) -> &'a SummaryRow {
    rows.iter()
        .find(|r| r.item.starts_with(item))
        .unwrap_or_else(|| panic!("no row {item:?} in {rows:#?}"))
}

/// Each symmetric run is held to its own tolerance, its steps x 100 eps: a drift of 1.5
/// times the base runs' tolerance passes in a refinement run (2000 steps: 0.75 of its own),
/// and fails in a base run (1000 steps). The control of the row: a drift above its run's
/// tolerance fails it.
#[test]
fn each_symmetric_run_is_held_to_its_own_steps_tolerance() {
    let item = "linear momentum: max rel. drift over every step";
    let drift = 1.5 * round_off_tolerance(STEPS);
    let mut refined = check().clone();
    let fine = refined
        .runs
        .iter_mut()
        .find(|r| r.refinement == 2 && r.density == SUMMATION && r.form.conserves_momentum())
        .unwrap();
    fine.maxima.momentum = drift;
    let rows = summary_of(&refined);
    let r = row(&rows, item);
    assert_eq!(r.verdict, Verdict::Pass, "{r:?}");
    assert!((r.value - 0.75).abs() < 1e-12, "{r:?}");

    let mut base = check().clone();
    let run = base
        .runs
        .iter_mut()
        .find(|r| r.refinement == 1 && r.density == SUMMATION && r.form.conserves_momentum())
        .unwrap();
    run.maxima.momentum = drift;
    let rows = summary_of(&base);
    let r = row(&rows, item);
    assert_eq!(r.verdict, Verdict::Fail, "{r:?}");
    assert!((r.value - 1.5).abs() < 1e-12, "{r:?}");
}

/// The drift summary rows written for `check` (through the report, as a user reads them).
fn summary_of(check: &DriftCheck) -> Vec<SummaryRow> {
    let dir = tempfile::tempdir().unwrap();
    let report = Report::new(dir.path(), sections()).unwrap();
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
    assert!(row.value.is_nan(), "{row:?}");
}

/// Regression: a control run that stopped at its first step was filtered out of the control
/// row. It blew up at once, so it failed to conserve: it is counted and named, and supports
/// the verdict.
#[test]
fn a_control_that_stops_at_its_first_step_is_counted_as_failing() {
    // The (summation) control row counts the summation control runs.
    let total = check()
        .of_density(SUMMATION)
        .filter(|r| r.form == PressureForm::NonConservative)
        .count();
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
    assert!(row.text.contains("1 stopped at the first step"), "{row:?}");
    assert!(
        row.value > CONTROL_THRESHOLD && row.value.is_finite(),
        "{row:?}"
    );

    let all_stopped = with_control(stop_at_first_step);
    let rows = summary_of(&all_stopped);
    let row = control_row(&rows);
    assert_eq!(row.verdict, Verdict::Pass, "{row:?}");
    // Every control run blew up at once: each counts as an infinite drift.
    assert_eq!(row.value, f64::INFINITY, "{row:?}");
    assert!(
        row.text.contains("no run took a step")
            && row
                .text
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
    assert!(row.value.is_nan(), "{row:?}");
    assert!(row.text.contains("did not start"), "{row:?}");
}
