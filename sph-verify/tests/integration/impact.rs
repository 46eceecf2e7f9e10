//! The impact check's verdicts on synthetic runs: a run whose sensors read the experiment's
//! own curves passes the impact and peak goals and scores zero against the experiment's
//! 50 ms mean, and sits exactly on the metric's floor against the raw curve; the control, the
//! same run with every pressure doubled, fails the peak and history goals, and ranks behind
//! the shipped run as a variant of one factor. No simulation: the report's arithmetic only
//! (the runs themselves are the check's, measured by `all`).

use super::table::assert_table_safe;
use sph_core::probes::ProbeReading;
use sph_verify::checks::impact::reference::{self, GRAVITY, HEIGHT};
use sph_verify::checks::impact::{
    Change, ImpactCheck, Run, SENSORS, Variant, shipped, write_impact_report,
};
use sph_verify::checks::sections;
use sph_verify::report::{Report, SummaryRow, Verdict};

use super::table::Table;

/// A run at dx = 5 mm whose every probe reads `factor` times the experiment's curve,
/// sampled every 0.1 ms to T = 7.
fn synthetic(factor: f64) -> ImpactCheck {
    let scene = shipped();
    let scale = (GRAVITY / HEIGHT).sqrt();
    let pressure = scene.params.rho0 * scene.params.gravity * HEIGHT;
    let end = 7.0 / scale;
    let times: Vec<f64> = (0..)
        .map(|k| k as f64 * 1e-4)
        .take_while(|&t| t <= end)
        .collect();
    let mut probes = Vec::new();
    let mut pressures = Vec::new();
    for &(sensor, _) in &SENSORS {
        let curve = reference::curve(sensor);
        for reading in ProbeReading::ALL {
            probes.push(format!("{sensor}-{reading}"));
            pressures.push(
                times
                    .iter()
                    .map(|&t| factor * pressure * curve.at(t * scale))
                    .collect(),
            );
        }
    }
    let run = Run {
        variant: Variant {
            spacing: 0.005,
            change: Change::Shipped,
        },
        probes,
        steps: vec![1e-4; times.len() - 1],
        times,
        pressures,
        failure: None,
        seconds: 1.0,
    };
    ImpactCheck {
        runs: vec![run],
        end_time: end,
        scene,
    }
}

/// The summary rows the report writes for `check`, and its `impact_runs.csv`.
fn summary_of(check: &ImpactCheck) -> (Vec<SummaryRow>, Table) {
    let dir = tempfile::tempdir().unwrap();
    let report = Report::new(dir.path(), sections()).unwrap();
    write_impact_report(&report, check).unwrap();
    let rows = csv::Reader::from_path(dir.path().join("results/summary.csv"))
        .unwrap()
        .deserialize()
        .collect::<Result<_, _>>()
        .unwrap();
    (
        rows,
        Table::read(&dir.path().join("results/impact_runs.csv")),
    )
}

/// The one row whose item contains every one of `words`.
fn row<'a>(rows: &'a [SummaryRow], words: &[&str]) -> &'a SummaryRow {
    let found: Vec<&SummaryRow> = rows
        .iter()
        .filter(|r| words.iter().all(|w| r.item.contains(w)))
        .collect();
    assert_eq!(found.len(), 1, "rows {words:?} in {rows:#?}");
    found[0]
}

fn verdict(rows: &[SummaryRow], words: &[&str]) -> Verdict {
    row(rows, words).verdict
}

#[test]
fn the_experiment_itself_passes_impact_and_peak_and_doubled_it_fails() {
    let (exact, runs) = summary_of(&synthetic(1.0));
    for row in &exact {
        assert_table_safe(row);
    }
    assert_eq!(verdict(&exact, &["impact time at P1"]), Verdict::Pass);
    let lower = row(&exact, &["P1 peak", "lower end"]);
    let upper = row(&exact, &["P1 peak", "upper end"]);
    assert_eq!(
        (lower.verdict, upper.verdict),
        (Verdict::Pass, Verdict::Pass)
    );
    assert_eq!((lower.bound, upper.bound), (Some(0.7), Some(1.6)));
    // The 1 ms mean flattens the spike a little: below the raw peak, within the band.
    assert!(
        lower.value <= 1.0 && lower.value == upper.value,
        "{lower:?}"
    );
    for &(sensor, _) in &SENSORS {
        let negative = row(&exact, &["reading p <= 0", &format!("at {sensor}")]);
        assert_eq!(negative.verdict, Verdict::Pass, "{negative:?}");
        assert_eq!((negative.unit.as_str(), negative.bound), ("%", Some(5.0)));
    }
    // Against its own 50 ms mean the curve scores 0 at every sensor (round-off), and against
    // the raw curve exactly the floor rows' figures: the same numbers in both rows.
    let (readings, smoothed) = (runs.texts("reading"), runs.numbers("history_rms_smoothed"));
    let wall: Vec<f64> = readings
        .iter()
        .zip(&smoothed)
        .filter(|(reading, _)| reading.as_str() == "wall-force")
        .map(|(_, &rms)| rms)
        .collect();
    assert_eq!(wall.len(), SENSORS.len());
    assert!(wall.iter().all(|&rms| rms < 1e-9), "{wall:?}");
    for &(sensor, _) in &SENSORS {
        let history = row(&exact, &["50 ms mean history", &format!("RMS at {sensor}")]);
        let floor = row(&exact, &["floor at", sensor]);
        assert_eq!(history.unit, "rho0 g H");
        assert!(
            history.value > 0.0 && (history.value - floor.value).abs() < 1e-6,
            "{sensor}: history {} / floor {}",
            history.value,
            floor.value
        );
    }
    // The control.
    let (doubled, _) = summary_of(&synthetic(2.0));
    assert_eq!(verdict(&doubled, &["P1 peak", "lower end"]), Verdict::Pass);
    let upper = row(&doubled, &["P1 peak", "upper end"]);
    assert_eq!(upper.verdict, Verdict::Fail, "{upper:?}");
    assert!(
        (upper.value - 2.0 * lower.value).abs() < 1e-9,
        "{upper:?}: twice the exact run's {}",
        lower.value
    );
    assert_eq!(
        verdict(&doubled, &["50 ms mean history", "RMS at P1"]),
        Verdict::Fail
    );
    assert_eq!(
        verdict(&doubled, &["impact time at P1"]),
        Verdict::Pass,
        "the rise is as early"
    );
}

/// A variant of one factor is ranked against the shipped scene at its spacing, one row
/// each, by the mean history RMS: the shipped run that reads the experiment's curves is the
/// closest, and the control, a kernel-set variant reading twice the curves, is not (with no
/// ensemble the tie spread is 0, so nothing ties).
#[test]
fn a_variant_is_ranked_against_the_shipped_scene() {
    let mut check = synthetic(1.0);
    let mut variant = synthetic(2.0).runs.remove(0);
    variant.variant.change = Change::KernelSet(sph_kernels::KernelSetName::Cubic);
    check.runs.push(variant);
    let (rows, _) = summary_of(&check);
    let shipped = row(&rows, &["kernel set (dx = 5 mm", "[shipped]"]);
    let cubic = row(&rows, &["kernel set (dx = 5 mm", ": cubic,"]);
    assert_eq!(
        (shipped.verdict, cubic.verdict),
        (Verdict::Finding, Verdict::Finding)
    );
    assert_eq!(shipped.unit, "rho0 g H");
    assert!(shipped.value < cubic.value, "{shipped:?} / {cubic:?}");
    assert!(shipped.text.starts_with("the closest"), "{shipped:?}");
    assert!(
        cubic.text.starts_with(&format!(
            "{:.3} above the closest",
            cubic.value - shipped.value
        )),
        "{cubic:?}"
    );
}

/// The `--full` 3D variant is the experiment's tank: the column and the tank 150 mm deep on
/// the 2D scene's lattice (so exactly `DEPTH / dx` times the 2D fluid particles), every
/// sensor on the far wall's face at mid-depth, read by the wall force there; and it runs:
/// the first steps at dx = 10 mm, every sensor dry (exactly 0) before the front arrives.
#[test]
fn the_3d_variant_is_the_experiments_tank_and_runs() {
    use sph_core::Kind;
    use sph_core::glam::{DVec2, DVec3};
    use sph_verify::checks::impact::{DEPTH, run_one};
    use sph_verify::progress::Progress;
    let (spacing, end_time) = (0.01, 2e-4);
    let flat = Variant {
        spacing,
        change: Change::Shipped,
    };
    let deep = Variant {
        spacing,
        change: Change::ThreeD,
    };
    let fluid = |kinds: &[Kind]| kinds.iter().filter(|&&k| k == Kind::Fluid).count();
    let (flat_scene, deep_scene) = (flat.scene(end_time), deep.scene(end_time));
    let flat_particles = flat_scene.build::<DVec2>().unwrap();
    let deep_particles = deep_scene.build::<DVec3>().unwrap();
    let layers = (DEPTH / spacing).round() as usize;
    assert_eq!(
        fluid(&deep_particles.kind),
        layers * fluid(&flat_particles.kind),
        "the 3D column is {layers} layers of the 2D one"
    );
    let tank = flat_scene.geometry.tank().unwrap()[0];
    for (flat_probe, deep_probe) in flat_scene.probes.iter().zip(&deep_scene.probes) {
        assert_eq!(flat_probe.position.len(), 2, "{}", flat_probe.name);
        assert_eq!(
            deep_probe.position,
            [tank, flat_probe.position[1], DEPTH / 2.0]
        );
    }
    let run = run_one(&deep, end_time, &Progress::hidden());
    assert!(run.failure.is_none(), "{:?}", run.failure);
    assert!(run.times.len() >= 2, "{} samples", run.times.len());
    for (name, series) in run.probes.iter().zip(&run.pressures) {
        assert!(
            series.iter().all(|&p| p == 0.0),
            "{name} reads {series:?} before impact"
        );
    }
}
