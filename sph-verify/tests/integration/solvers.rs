//! The solvers check: its dam break is the dam-break check's (same scene, same front), its
//! compression tally measures what it says, the implicit solvers take far fewer steps and
//! leave far less compression than WCSPH at a low sound speed, and its column's compression
//! follows the sound speed as the exact column does; each with a control that must fail.

use sph_core::glam::DVec2;
use sph_core::{Kind, PressureForm, PressureSolver, Scene, SolveReport};
use sph_verify::checks::Size;
use sph_verify::checks::dynamics::dam_break::run_scene;
use sph_verify::checks::solvers::column::{self, ColumnSetting};
use sph_verify::checks::solvers::contender::{Contender, SoundSpeed};
use sph_verify::checks::solvers::dam_break::{self, Tally};
use sph_verify::checks::solvers::{SolversCheck, SolversConfig, run, write_solvers_report};
use sph_verify::progress::Progress;
use sph_verify::report::Report;

fn contender(solver: PressureSolver, sound_speed: SoundSpeed) -> Contender {
    Contender {
        solver,
        form: PressureForm::DensityWeighted,
        sound_speed,
    }
}

/// The baseline (WCSPH at the scene's c) on the check's dam break records the very samples
/// the dam-break check records on the example scene: the same scene (the contender changes
/// nothing) and the same front definition, to the bit. Control: DFSPH on the same case
/// records a different front.
#[test]
fn the_baseline_dam_break_is_the_dam_break_checks() {
    let case = dam_break::case(2, 10);
    let end = 0.15;
    let baseline = contender(PressureSolver::Wcsph, SoundSpeed::Scene);
    let ours = dam_break::run(&case, &baseline, end);
    let scene = sph_verify::checks::dynamics::configuration::dam_break_scene(
        10,
        2,
        &case.configuration,
        end,
    );
    let theirs = run_scene::<DVec2>(&case, &scene, 0);
    assert!(
        ours.run.samples.len() > 20,
        "{} samples",
        ours.run.samples.len()
    );
    assert_eq!(ours.run.samples, theirs.samples, "the front samples differ");
    assert_eq!(ours.run.steps, theirs.steps);

    let dfsph = dam_break::run(
        &case,
        &contender(PressureSolver::Dfsph, SoundSpeed::Scene),
        end,
    );
    assert_ne!(
        dfsph.run.samples, theirs.samples,
        "control: DFSPH's run must differ from WCSPH's"
    );
}

/// The tally's compression is `mean max(0, rho/rho0 - 1)` over the fluid and its largest
/// value, walls left out: on four fluid particles at 1.02, 0.90, 1.00 and 1.06 rho0 (and a
/// wall at 2 rho0) the mean is 0.08/4 = 0.02 and the largest 0.06, exact to round-off
/// (1e-15). The solve report's figures are summed as given. Control: the signed mean
/// (-0.005) is not what it reports.
#[test]
fn the_tally_measures_the_compression_of_the_fluid() {
    let scene =
        Scene::from_toml_str(sph_verify::checks::dynamics::configuration::DAM_BREAK_SCENE).unwrap();
    let mut particles = scene.build::<DVec2>().unwrap();
    let rho0 = scene.params.rho0;
    let fluid: Vec<usize> = (0..particles.len())
        .filter(|&i| particles.kind[i] == Kind::Fluid)
        .take(4)
        .collect();
    let wall = (0..particles.len())
        .find(|&i| particles.kind[i] == Kind::Wall)
        .unwrap();
    particles.kind.iter_mut().enumerate().for_each(|(i, k)| {
        if !fluid.contains(&i) && i != wall {
            *k = Kind::Wall;
        }
    });
    particles.density.fill(rho0);
    for (&i, ratio) in fluid.iter().zip([1.02, 0.90, 1.00, 1.06]) {
        particles.density[i] = ratio * rho0;
    }
    particles.density[wall] = 2.0 * rho0;
    let mut tally = Tally::default();
    let solve = SolveReport {
        iterations: 7,
        density_error: 8e-4,
        divergence_iterations: 2,
        divergence_error: 1e-4,
        converged: false,
    };
    tally.add(&particles, rho0, Some(solve));
    let (mean, largest) = (tally.per_step(tally.compression), tally.max_compression);
    assert!(
        (mean - 0.02).abs() < 1e-15 && (largest - 0.06).abs() < 1e-15,
        "mean {mean:e}, largest {largest:e}"
    );
    assert!(
        (mean - (-0.005_f64)).abs() > 1e-3,
        "control: not the signed mean"
    );
    assert_eq!(
        (
            tally.iterations,
            tally.divergence_iterations,
            tally.unconverged
        ),
        (7, 2, 1)
    );
}

/// The check's claim at a small size (a/dx = 10, to 0.3 s): IISPH and DFSPH take at most a
/// fifth of the steps of WCSPH at the scene's c = 40 m/s (their step is bounded by the flow
/// speed, 0.2 h / v_max up to 5 ms, against WCSPH's sound-speed bound; measured about a
/// tenth), every step's solve within the tolerance 1e-3, and their summed densities' mean
/// compression at most a third of WCSPH's at the low c = 3 sqrt(2 g H) (measured 1.3e-3
/// against 1.5e-2 at a/dx = 20: the low c compresses the water by about (v/c)^2 / 10).
/// Controls: WCSPH at the low c saves fewer steps than that (its step is still the sound
/// speed's: measured 2.7x at a/dx = 40), and WCSPH at the notes' 1 m/s compresses more than
/// the low c, so it misses the compression bound.
#[test]
fn implicit_solvers_take_fewer_steps_and_compress_less_than_a_low_sound_speed() {
    let case = dam_break::case(2, 10);
    let end = 0.3;
    let baseline = dam_break::run(
        &case,
        &contender(PressureSolver::Wcsph, SoundSpeed::Scene),
        end,
    );
    let low = dam_break::run(
        &case,
        &contender(PressureSolver::Wcsph, SoundSpeed::Low),
        end,
    );
    let low_compression = low.tally.per_step(low.tally.compression);
    for solver in [PressureSolver::Iisph, PressureSolver::Dfsph] {
        let r = dam_break::run(&case, &contender(solver, SoundSpeed::Scene), end);
        let t = &r.tally;
        let compression = t.per_step(t.compression);
        eprintln!(
            "{solver}: {} steps against {}; compression {compression:.3e} against {low_compression:.3e}; solves left at most {:.3e}",
            r.run.steps, baseline.run.steps, t.max_solve_error
        );
        assert!(r.is_sound() && baseline.is_sound(), "{:?}", r.run.failure);
        assert!(
            5 * r.run.steps <= baseline.run.steps,
            "{solver}: {} steps against WCSPH's {}",
            r.run.steps,
            baseline.run.steps
        );
        assert!(
            t.unconverged == 0 && t.max_solve_error <= 1e-3,
            "{solver}: {} unconverged steps, largest error {:.3e}",
            t.unconverged,
            t.max_solve_error
        );
        assert!(
            3.0 * compression <= low_compression,
            "{solver}: compression {compression:.3e} against the low c's {low_compression:.3e}"
        );
    }
    assert!(
        5 * low.run.steps > baseline.run.steps,
        "control: WCSPH at the low c took {} steps, a fifth of {}",
        low.run.steps,
        baseline.run.steps
    );
    let notes = dam_break::run(
        &case,
        &contender(PressureSolver::Wcsph, SoundSpeed::Notes),
        end,
    );
    let notes_compression = notes.tally.per_step(notes.tally.compression);
    assert!(
        3.0 * notes_compression > low_compression,
        "control: at 1 m/s the compression {notes_compression:.3e} passed the bound"
    );
}

/// The column's compression measure follows the sound speed as the exact column's does:
/// WCSPH at c = 10 sqrt(g H) drops its centre of mass by `g H / (3 c^2)` = 3.3e-3 H (within
/// a factor 2: Check 3 measured 0.93 to 1.23 of the exact drop), and at the low
/// c = 3 sqrt(2 g H) by (31.3/13.3)^2 = 5.5 times more (asked: more than 3 times; measured
/// 5.4e-3 and 2.8e-2 at H/dx = 20). A measure off by more than a factor 2 fails the first,
/// one blind to the compression (a constant, or the summation deficit of the surface) the
/// second. (Not a compression measure for the implicit solvers: DFSPH's column, its density
/// held to 1e-3, drops by 1.2e-2 H, its first layer settling to 0.2 dx above the floor
/// instead of 0.5 dx; the report says so.)
#[test]
fn the_columns_compression_follows_the_sound_speed() {
    let setting = ColumnSetting {
        dim: 2,
        resolution: 20,
    };
    let progress = Progress::hidden();
    let drop = |solver, sound_speed| {
        let c = column::run(&contender(solver, sound_speed), setting, &progress);
        c.centre_drop().expect("the column reaches its window")
    };
    let scene_c = drop(PressureSolver::Wcsph, SoundSpeed::Scene);
    let low_c = drop(PressureSolver::Wcsph, SoundSpeed::Low);
    let exact = 9.81 * 1.0 / (3.0 * 100.0 * 9.81);
    eprintln!(
        "centre drop: {scene_c:.3e} H at c = 10 sqrt(gH) (exact {exact:.3e}), {low_c:.3e} H at \
         the low c"
    );
    assert!(
        (0.5 * exact..=2.0 * exact).contains(&scene_c),
        "drop {scene_c:.3e} against the exact {exact:.3e}"
    );
    assert!(
        low_c > 3.0 * scene_c,
        "low c: {low_c:.3e} against {scene_c:.3e}"
    );
}

/// The report writes its tables, plots and summary rows, one tolerance row per dimension
/// with a verdict, at a tiny size (WCSPH and DFSPH, a/dx = 6 in 2D, to 0.05 s, a column at
/// H/dx = 10).
#[test]
fn the_report_writes_its_files() {
    let mut config = SolversConfig::new(Size::Quick);
    config.contenders = vec![
        contender(PressureSolver::Wcsph, SoundSpeed::Scene),
        contender(PressureSolver::Dfsph, SoundSpeed::Scene),
    ];
    config.dam_breaks = vec![(2, 6)];
    config.end_time = 0.05;
    config.columns = vec![ColumnSetting {
        dim: 2,
        resolution: 10,
    }];
    let check: SolversCheck = run(&config, &Progress::hidden());
    let out = tempfile::tempdir().unwrap();
    let report = Report::new(out.path()).unwrap();
    let files = write_solvers_report(&report, &check).unwrap();
    for name in [
        "solvers_runs.csv",
        "solvers_front.csv",
        "solvers_column.csv",
    ] {
        let text = std::fs::read_to_string(report.results().join(name)).unwrap();
        assert!(text.lines().count() > 2, "{name} has no rows");
    }
    for stem in ["solvers_front", "solvers_cost", "solvers_column"] {
        assert!(
            report.plots().join(format!("{stem}.png")).exists(),
            "{stem}.png"
        );
    }
    let summary = std::fs::read_to_string(report.results().join("summary.md")).unwrap();
    assert!(summary.contains("the implicit solves hold their tolerance"));
    assert!(files.len() >= 10, "{} files", files.len());
}
