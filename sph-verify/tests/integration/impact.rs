//! The impact check's verdicts on synthetic runs: a run whose sensors read the experiment's
//! own curves passes the impact and peak goals and scores zero against the experiment's
//! 50 ms mean, and sits exactly on the metric's floor against the raw curve; the control, the
//! same run with every pressure doubled, fails the peak and history goals. No simulation:
//! the report's arithmetic only (the runs themselves are the check's, measured by `all`).

use sph_core::probes::ProbeReading;
use sph_verify::checks::impact::reference::{self, GRAVITY, HEIGHT};
use sph_verify::checks::impact::{
    Change, ImpactCheck, Run, SENSORS, Variant, shipped, write_impact_report,
};
use sph_verify::checks::sections;
use sph_verify::report::{Report, SummaryRow, Verdict};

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

fn summary_of(check: &ImpactCheck) -> Vec<SummaryRow> {
    let dir = tempfile::tempdir().unwrap();
    let report = Report::new(dir.path(), sections()).unwrap();
    write_impact_report(&report, check).unwrap();
    csv::Reader::from_path(dir.path().join("results/summary.csv"))
        .unwrap()
        .deserialize()
        .collect::<Result<_, _>>()
        .unwrap()
}

fn verdict(rows: &[SummaryRow], item: &str) -> Verdict {
    rows.iter()
        .find(|r| r.item.contains(item))
        .unwrap_or_else(|| panic!("no row {item:?} in {rows:#?}"))
        .verdict
}

#[test]
fn the_experiment_itself_passes_impact_and_peak_and_doubled_it_fails() {
    let exact = summary_of(&synthetic(1.0));
    assert_eq!(verdict(&exact, "impact time at P1"), Verdict::Pass);
    assert_eq!(verdict(&exact, "P1 peak"), Verdict::Pass);
    assert_eq!(verdict(&exact, "reading p <= 0"), Verdict::Pass);
    // Against its own 50 ms mean the curve scores 0 at every sensor (round-off), and against
    // the raw curve exactly the floor row's figures: the same numbers in both rows.
    let history = exact
        .iter()
        .find(|r| r.item.contains("50 ms mean history"))
        .unwrap();
    assert!(
        history
            .measured
            .contains("50 ms mean: P1 0.000, P3 0.000, P4 0.000"),
        "{}",
        history.measured
    );
    let floor = exact.iter().find(|r| r.item.contains("floor")).unwrap();
    let raw = history.measured.split(" rho0 g H").next().unwrap();
    assert!(
        floor.measured.starts_with(raw),
        "{raw} / {}",
        floor.measured
    );
    // The control.
    let doubled = summary_of(&synthetic(2.0));
    assert_eq!(verdict(&doubled, "P1 peak"), Verdict::Fail);
    assert_eq!(verdict(&doubled, "50 ms mean history"), Verdict::Fail);
    assert_eq!(
        verdict(&doubled, "impact time at P1"),
        Verdict::Pass,
        "the rise is as early"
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
