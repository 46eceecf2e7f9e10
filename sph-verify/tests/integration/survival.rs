//! The survival check: every study at a tiny size writes a row per configuration; the
//! calibration converges where the column's compression is within the tolerance and the
//! lattice mass at a low sound speed is far from it; a calibration that cannot converge says
//! so; count-kept rescaling agrees to round-off while the control with the sound speed
//! unscaled does not; the self-ratio crossing is the closed form.

use super::table::assert_table_safe;
use sph_core::glam::DVec2;
use sph_core::survival::calibration::{
    CalibrationError, CalibrationOptions, SettlingOptions, settle,
};
use sph_core::survival::rescale::RescaleMode;
use sph_core::survival::smoothing::{smoothing_at, volume_mass_crossing};
use sph_kernels::KernelSetName;
use sph_verify::checks::sections;
use sph_verify::checks::survival::calibration::{CalibrationOutcome, TOLERANCE, calibrate};
use sph_verify::checks::survival::rescaling::{ROUND_OFF, RescaleCase, Variant, run_case};
use sph_verify::checks::survival::{
    LITRE, LitreColumn, SettlingCase, SoundSpeed, SurvivalConfig, run_with,
};
use sph_verify::progress::Progress;
use sph_verify::report::{Criterion, Report, Verdict};
use std::f64::consts::PI;
use std::path::Path;

use super::table::Table;

/// The rows of `results/NAME` (header excluded).
fn csv_rows(root: &Path, name: &str) -> Vec<csv::StringRecord> {
    let path = root.join("results").join(name);
    let mut reader = csv::Reader::from_path(&path).unwrap_or_else(|e| panic!("{name}: {e}"));
    reader.records().map(|r| r.unwrap()).collect()
}

/// The check at H/dx = 12 (the smallest column with an interior: 3 h wide), two masses, a
/// few h/dx, one rescaled set and two calibration runs.
fn tiny_config() -> SurvivalConfig {
    let mut config = SurvivalConfig::new(sph_verify::checks::Size::Quick);
    config.column = LitreColumn::new(LITRE, 12);
    config.mass_factors = vec![0.9, 1.0];
    config.support_ratios = vec![1.0, 1.5, 2.0, 3.0];
    config.rescale_sets = vec![KernelSetName::WendlandC2];
    config.calibration_runs = 2;
    config
}

#[test]
fn every_study_writes_a_row_per_configuration_and_its_summary_rows() {
    let dir = tempfile::tempdir().unwrap();
    let report = Report::new(dir.path(), sections()).unwrap();
    let config = tiny_config();
    run_with(&config, &report).unwrap();
    let sets = KernelSetName::ALL.len();
    let speeds = SoundSpeed::ALL.len();
    let expected = [
        ("survival_too_dense.csv", sets * speeds),
        (
            "survival_mass_curve.csv",
            sets * 2 * config.mass_factors.len(),
        ),
        ("survival_calibration.csv", sets * speeds),
        (
            "survival_self_contribution.csv",
            sets * config.support_ratios.len(),
        ),
        ("survival_bound_runs.csv", sets * 2),
        ("survival_eos.csv", sets * 3),
        ("survival_rescaling.csv", 7),
    ];
    for (name, rows) in expected {
        assert_eq!(csv_rows(dir.path(), name).len(), rows, "{name}");
    }
    // Every kernel set at every sound speed, once (columns 0 and 1 of the table).
    let too_dense = csv_rows(dir.path(), "survival_too_dense.csv");
    for set in KernelSetName::ALL {
        for speed in SoundSpeed::ALL {
            let found = too_dense
                .iter()
                .filter(|r| &r[0] == set.as_str() && &r[1] == speed.as_str())
                .count();
            assert_eq!(found, 1, "{set} at {}", speed.as_str());
        }
    }
    // Each calibration's iterates are in the iterates table.
    let calibrations = csv_rows(dir.path(), "survival_calibration.csv");
    let iterations: usize = calibrations
        .iter()
        .map(|r| r[6].parse::<usize>().unwrap())
        .sum();
    assert_eq!(
        csv_rows(dir.path(), "survival_calibration_iterates.csv").len(),
        iterations
    );
    // The self-contribution curve against the closed forms: `dx^2 W(0) = C/(h/dx)^2` at the
    // volume mass, its crossing `sqrt(C)`, and the lattice-mass ratio of the smoothing
    // advice (1e-12: round-off of a division and a square root).
    let curve = Table::read(&dir.path().join("results/survival_self_contribution.csv"));
    let (sets, ratios) = (curve.texts("kernel_set"), curve.numbers("h_over_dx"));
    let (volume, lattice, crossing) = (
        curve.numbers("self_ratio_volume_mass"),
        curve.numbers("self_ratio_lattice_mass"),
        curve.numbers("volume_mass_crossing"),
    );
    for row in 0..curve.len() {
        let set = KernelSetName::ALL
            .into_iter()
            .find(|s| s.as_str() == sets[row])
            .unwrap();
        let c = closed_form(set).powi(2);
        let ratio = ratios[row];
        let close = |what, got: f64, want: f64| {
            assert!(
                (got - want).abs() < 1e-12 * want,
                "{set} at h/dx = {ratio}: {what} {got} in the table, {want} by the closed form"
            );
        };
        close("volume-mass ratio", volume[row], c / (ratio * ratio));
        close("crossing", crossing[row], c.sqrt());
        close(
            "lattice-mass ratio",
            lattice[row],
            smoothing_at(set, 2, ratio).self_ratio_lattice_mass,
        );
    }
    let summary = std::fs::read_to_string(dir.path().join("results/summary.md")).unwrap();
    for section in [
        "survival-too-dense",
        "survival-mass-curve",
        "survival-calibration",
        "survival-self-contribution",
        "survival-eos",
        "survival-rescaling",
    ] {
        assert!(summary.contains(&format!("| {section} |")), "{section}");
    }
    // The judged rows hold their figures: each density kernel's crossing is the closed form
    // to 1e-12, the lattice mass keeps m W(0) below rho0, count-kept rescaling is judged
    // against the round-off bound; and every verdict is its criterion's on its value.
    let rows = report.summary_rows().unwrap();
    let of = |section: &'static str| rows.iter().filter(move |r| r.check == section);
    let crossings: Vec<_> = of("survival-self-contribution")
        .filter(|r| r.item.contains("closed form"))
        .collect();
    assert_eq!(
        crossings.len(),
        3,
        "poly6 (poly6-only, muller), cubic, wendland-c2"
    );
    for row in crossings {
        assert_eq!(row.criterion(), Some(Criterion::at_most(1e-12)), "{row:?}");
        assert!(
            row.value <= 1e-12 && row.verdict == Verdict::Pass,
            "{row:?}"
        );
    }
    let margin = of("survival-self-contribution")
        .find(|r| r.item.starts_with("1 - largest m W(0)/rho0"))
        .unwrap();
    assert!(
        margin.value > 0.0 && margin.verdict == Verdict::Pass,
        "{margin:?}"
    );
    let kept = of("survival-rescaling")
        .find(|r| r.item.contains("count kept: largest"))
        .unwrap();
    assert_eq!(kept.criterion(), Some(Criterion::at_most(ROUND_OFF)));
    for row in rows.iter().filter(|r| r.check.starts_with("survival")) {
        let expected = row
            .criterion()
            .map_or(Verdict::Finding, |c| Verdict::from_pass(c.holds(row.value)));
        assert_eq!(row.verdict, expected, "{row:?}");
        assert_table_safe(row);
    }
    for plot in [
        "survival_too_dense",
        "survival_mass_curve",
        "survival_calibration",
        "survival_self_contribution",
        "survival_bound_runs",
        "survival_eos",
        "survival_rescaling",
    ] {
        assert!(
            dir.path().join(format!("plots/{plot}.png")).exists(),
            "{plot}"
        );
    }
}

#[test]
fn outside_the_bound_no_density_falls_below_the_self_contribution() {
    use sph_verify::checks::survival::self_contribution::{BoundCase, Side, run_bound};
    let column = LitreColumn::new(LITRE, 12);
    let options = SettlingOptions::default();
    for kernel_set in [KernelSetName::Cubic, KernelSetName::WendlandC2] {
        let outside = run_bound(
            &column,
            &BoundCase {
                kernel_set,
                side: Side::Outside,
            },
            &options,
        );
        // The engine refuses the scene as asked, and the run measures it anyway.
        assert!(outside.refusal.is_some(), "{kernel_set}: {outside:?}");
        let state = outside.result.as_ref().unwrap();
        // rho_i = m W(0) + sum_{j != i} m W_ij >= m W(0): the fluid's mean is at least the
        // self contribution, up to the round-off of the sums. (With the lattice mass the
        // run was built with, the floor would be below 1 and the mean near 1: the masses
        // were set.)
        assert!(
            state.mean_density_ratio >= outside.self_ratio * (1.0 - 1e-12),
            "{kernel_set}: mean rho/rho0 {} below the self contribution {}",
            state.mean_density_ratio,
            outside.self_ratio
        );
        // Control: inside the bound the floor is below rho0, and the column settles below
        // the outside run's floor.
        let inside = run_bound(
            &column,
            &BoundCase {
                kernel_set,
                side: Side::Inside,
            },
            &options,
        );
        assert!(inside.self_ratio < 1.0 && outside.self_ratio > 1.0);
        let inside_state = inside.result.as_ref().unwrap();
        assert!(
            inside_state.mean_density_ratio < outside.self_ratio,
            "{kernel_set}: inside rho/rho0 {} not below the outside floor {}",
            inside_state.mean_density_ratio,
            outside.self_ratio
        );
    }
}

/// The cubic set at `c = 10 sqrt(g H)`, H/dx = 20: the column's compression `g H / (2 c^2)`
/// is 0.5 % by the choice of c, exactly the tolerance, so whether a calibration meets it
/// depends on the discretisation; this set and size meet it (measured: 0.49 % at the lattice
/// mass), and the summary reports every other set and size.
#[test]
fn calibration_converges_while_the_lattice_mass_at_a_low_sound_speed_is_far_off() {
    let column = LitreColumn::new(LITRE, 20);
    let options = CalibrationOptions {
        tolerance: TOLERANCE,
        max_runs: 4,
        ..CalibrationOptions::default()
    };
    let hidden = Progress::hidden();
    let case = SettlingCase::lattice(KernelSetName::Cubic, SoundSpeed::TenRootGh);
    let run = calibrate(&column, &case, &options, &hidden);
    assert_eq!(run.outcome, CalibrationOutcome::Converged, "{run:?}");
    let calibrated = run.calibrated().unwrap();
    assert!(
        calibrated.density_error().abs() <= TOLERANCE,
        "calibrated |rho/rho0 - 1| = {} above the tolerance {TOLERANCE}",
        calibrated.density_error().abs()
    );
    assert_eq!(calibrated.escaped_fraction, 0.0, "{calibrated:?}");
    // (A calibration that cannot converge is tested in sph-core's survival tests.)
    // The notes' claim at a low sound speed. At 1 m/s the two-layer floor does not hold the
    // column (sqrt(2 g H) = 1.76 m/s > c: the fluid runs out and no interior is left at this
    // size), so the lattice mass is measured at 3 m/s, where the walls hold: its error is
    // the column's compression, g H / (2 c^2) = 8.7 %, far above the tolerance.
    let slow = SettlingCase::lattice(KernelSetName::Cubic, SoundSpeed::Three);
    let scene = slow.scene(&column);
    let lattice = settle(
        &scene,
        scene.mass_value::<DVec2>(),
        &SettlingOptions::default(),
    )
    .unwrap();
    assert!(lattice.escaped_fraction == 0.0, "{lattice:?}");
    assert!(
        lattice.density_error() > 10.0 * TOLERANCE,
        "the lattice mass at 3 m/s: |rho/rho0 - 1| = {} not above 10 x the tolerance",
        lattice.density_error()
    );
    let notes = SettlingCase::lattice(KernelSetName::Cubic, SoundSpeed::Notes).scene(&column);
    assert!(matches!(
        settle(
            &notes,
            notes.mass_value::<DVec2>(),
            &SettlingOptions::default()
        ),
        Err(CalibrationError::NoInterior { .. })
    ));
}

/// The base (1 l), count-kept and unscaled-c runs at 10 l of the wendland-c2 column at
/// H/dx = 16.
#[test]
fn count_kept_rescaling_agrees_to_round_off_and_the_unscaled_sound_speed_does_not() {
    let column = LitreColumn::new(LITRE, 16);
    let options = SettlingOptions::default();
    let run = |volume_ratio, variant| {
        let case = RescaleCase {
            kernel_set: KernelSetName::WendlandC2,
            volume_ratio,
            variant,
        };
        run_case(&column, &case, &options).result.unwrap()
    };
    let base = run(1.0, Variant::Base);
    let kept = run(10.0, Variant::Rescaled(RescaleMode::KeepCount));
    let control = run(10.0, Variant::UnscaledSoundSpeed);
    let figures = |s: &sph_core::survival::calibration::Settled| {
        [
            s.density_error(),
            s.pressure_error,
            s.settled_height / s.initial_height,
        ]
    };
    let differences = |a: [f64; 3], b: [f64; 3]| [0, 1, 2].map(|k| (a[k] - b[k]).abs());
    for (k, d) in differences(figures(&kept), figures(&base))
        .iter()
        .enumerate()
    {
        assert!(
            *d <= ROUND_OFF,
            "count kept, figure {k}: |difference| {d:e} above the round-off bound {ROUND_OFF:e}"
        );
    }
    // The control's column compresses s = 10^(1/3) times as much (g H / c^2 is s times the
    // base's): its density excess grows by (s - 1) g H_1 / (2 c_1^2), about 5.8e-3 here.
    let s = 10f64.cbrt();
    let expected = (s - 1.0) * base.density_error();
    let off = control.density_error() - base.density_error();
    assert!(
        off > 0.5 * expected && off > 1e3 * ROUND_OFF,
        "the unscaled-c control's density excess differs by {off:e}, expected about \
         {expected:e} (s - 1 times the base's excess)"
    );
}

/// `sqrt(C)` for each 2D density kernel's `W(0) = C / h^2` (the kernels' documented constants:
/// poly6 4/pi, cubic 40/(7 pi), Wendland C2 7/pi).
fn closed_form(kernel_set: KernelSetName) -> f64 {
    match kernel_set {
        KernelSetName::Poly6Only | KernelSetName::Muller => (4.0 / PI).sqrt(),
        KernelSetName::Cubic => (40.0 / (7.0 * PI)).sqrt(),
        KernelSetName::WendlandC2 => (7.0 / PI).sqrt(),
    }
}

#[test]
fn the_self_ratio_crosses_the_bound_where_w0_dx_squared_is_one() {
    for set in KernelSetName::ALL {
        let crossing = volume_mass_crossing(set, 2);
        // W(0) dx^2 = C (dx/h)^2 = 1 at h/dx = sqrt(C); both sides are a few operations on
        // the same constants: round-off, 1e-12.
        assert!(
            (crossing - closed_form(set)).abs() <= 1e-12,
            "{set}: crossing {crossing} against sqrt(C) = {}",
            closed_form(set)
        );
        let at = |ratio: f64| smoothing_at(set, 2, ratio).self_ratio_volume_mass;
        assert!(
            (at(crossing) - 1.0).abs() <= 1e-12,
            "{set}: {}",
            at(crossing)
        );
        // The (dx/h)^2 law on either side: 5 % above and below the crossing.
        for factor in [0.95, 1.05] {
            let ratio = at(factor * crossing);
            assert!(
                (ratio - factor.powi(-2)).abs() <= 1e-12,
                "{set} at {factor} x the crossing: {ratio}"
            );
        }
        // Controls: a wrong constant fails. The 3D poly6 constant 315/(64 pi) (a 2D scene
        // with the 3D normalisation), and every other kernel's constant.
        let wrong = [(315.0 / (64.0 * PI)).sqrt()].into_iter().chain(
            KernelSetName::ALL
                .into_iter()
                .map(closed_form)
                .filter(|&c| c != closed_form(set)),
        );
        for w in wrong {
            assert!(
                (crossing - w).abs() > 1e-3,
                "{set}: the wrong constant's crossing {w} passes"
            );
        }
    }
}

#[test]
fn the_lattice_mass_never_breaks_the_bound_and_the_shortcut_does_below_its_crossing() {
    for set in KernelSetName::ALL {
        let crossing = volume_mass_crossing(set, 2);
        for step in 1..=200 {
            let ratio = 1.0 + 0.01 * f64::from(step);
            let advice = smoothing_at(set, 2, ratio);
            assert!(
                advice.self_ratio_lattice_mass < 1.0,
                "{set} at h/dx {ratio}"
            );
            assert_eq!(
                advice.self_ratio_volume_mass > 1.0,
                ratio < crossing,
                "{set} at h/dx {ratio}: {}",
                advice.self_ratio_volume_mass
            );
        }
    }
}
