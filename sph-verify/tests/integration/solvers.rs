//! The solvers check: its dam break is the dam-break check's (same scene, same front), its
//! compression tally measures what it says, the implicit solvers take far fewer steps and
//! leave far less compression than WCSPH at a low sound speed, and its column's compression
//! follows the sound speed as the exact column does; each with a control that must fail.

use super::table::assert_table_safe;
use sph_core::glam::DVec2;
use sph_core::{Kind, PressureForm, PressureSolver, Scene, SolveReport};
use sph_verify::checks::Size;
use sph_verify::checks::dynamics::dam_break::run_scene;
use sph_verify::checks::sections;
use sph_verify::checks::solvers::column::{self, ColumnSetting};
use sph_verify::checks::solvers::contender::{Contender, SoundSpeed};
use sph_verify::checks::solvers::dam_break::{self, Tally};
use sph_verify::checks::solvers::{SolversCheck, SolversConfig, run, write_solvers_report};
use sph_verify::progress::Progress;
use sph_verify::report::{Criterion, Report, SummaryRow, Verdict};

use super::table::{Table, assert_same};

fn contender(solver: PressureSolver, sound_speed: SoundSpeed) -> Contender {
    Contender {
        solver,
        form: PressureForm::DensityWeighted,
        sound_speed,
        walls: sph_core::WallTreatment::Adami,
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
/// the low c, so it misses the compression bound. The factors 5 and 3 are not derived: they
/// are set from these measured runs (a tenth of the steps, a tenth of the compression) with
/// room for a factor 2 either way.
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
/// c = 3 sqrt(2 g H) by `g H / (3 c^2)` = 1/54 = 1.85e-2 H, (31.3/13.3)^2 = 5.5 times more
/// (asked: more than 3 times; measured 5.4e-3 and 2.8e-2 at H/dx = 20). The factor-2 band and
/// the 3 are margins on those measurements, not derived. Controls, run here: the two exact
/// drops are 5.5 apart, more than the band's width 4, so each measured drop must fall outside
/// the other sound speed's band (a measure off by a factor 2.3 or more, or blind to c, fails
/// one of them); and the core's mean density, which counts the free surface's summation
/// deficit, fails the band: the exact column's mean compression is `g H / (2 c^2)` = 5e-3 at
/// c = 10 sqrt(g H), and the core reads -4.5e-3 (an expansion) there, +2.4e-2 at the low c.
/// (An earlier note said such a measure fails the ratio instead; measured, it passes it, its
/// excess being negative at the scene's c. A constant measure fails the ratio by construction,
/// 1 < 3.)
/// (Not a compression measure for the implicit solvers: DFSPH's column, its density held to
/// 1e-3, drops by 1.2e-2 H, its first layer settling to 0.2 dx above the floor instead of
/// 0.5 dx; the report says so.)
#[test]
fn the_columns_compression_follows_the_sound_speed() {
    let setting = ColumnSetting {
        dim: 2,
        resolution: 20,
    };
    let progress = Progress::hidden();
    let run =
        |solver, sound_speed| column::run(&contender(solver, sound_speed), setting, &progress);
    let scene_run = run(PressureSolver::Wcsph, SoundSpeed::Scene);
    let low_run = run(PressureSolver::Wcsph, SoundSpeed::Low);
    let drop = |c: &column::ColumnResult| c.centre_drop().expect("the column reaches its window");
    let (scene_c, low_c) = (drop(&scene_run), drop(&low_run));
    // g H / (3 c^2) with H = 1 m: c^2 = 100 g H and 18 g H.
    let exact = 1.0 / (3.0 * 100.0);
    let exact_low = 1.0 / (3.0 * 18.0);
    let band = |e: f64| 0.5 * e..=2.0 * e;
    eprintln!(
        "centre drop: {scene_c:.3e} H at c = 10 sqrt(gH) (exact {exact:.3e}), {low_c:.3e} H at \
         the low c (exact {exact_low:.3e})"
    );
    assert!(
        band(exact).contains(&scene_c),
        "drop {scene_c:.3e} against the exact {exact:.3e}"
    );
    assert!(
        low_c > 3.0 * scene_c,
        "low c: {low_c:.3e} against {scene_c:.3e}"
    );
    assert!(
        band(exact_low).contains(&low_c),
        "low c: drop {low_c:.3e} against its exact {exact_low:.3e}"
    );
    assert!(
        !band(exact).contains(&low_c) && !band(exact_low).contains(&scene_c),
        "control: each drop must miss the other sound speed's band ({scene_c:.3e}, {low_c:.3e})"
    );
    let excess = |c: &column::ColumnResult| {
        c.run
            .metrics
            .expect("the column reaches its window")
            .mean_density_ratio
            - 1.0
    };
    let (scene_excess, low_excess) = (excess(&scene_run), excess(&low_run));
    eprintln!("core mean density - 1: {scene_excess:.3e} and {low_excess:.3e} at the low c");
    let mean_compression = 1.0 / (2.0 * 100.0);
    assert!(
        !band(mean_compression).contains(&scene_excess),
        "control: the core's mean density excess {scene_excess:.3e} must miss the band about the \
         exact mean compression {mean_compression:.3e}"
    );
}

/// The report writes its tables, plots and summary rows, one tolerance row per dimension
/// with a verdict, at a tiny size (WCSPH and DFSPH, a/dx = 6 in 2D, to 0.05 s, a column at
/// H/dx = 10). The tables are read back and compared with the check's result number by
/// number, so a column written from the wrong field or a row from the wrong run fails.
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
    let report = Report::new(out.path(), sections()).unwrap();
    let files = write_solvers_report(&report, &check).unwrap();
    // The tables hold the check's numbers, row by row in run order (compared to the bit).
    let runs = Table::read(&report.results().join("solvers_runs.csv"));
    assert_eq!(runs.len(), check.dam_breaks.len());
    let of_runs = |f: fn(&dam_break::SolverRun) -> f64| -> Vec<f64> {
        check.dam_breaks.iter().map(f).collect()
    };
    for (column, expected) in [
        ("steps", of_runs(|r| r.run.steps as f64)),
        ("sound_speed", of_runs(|r| r.sound_speed)),
        ("simulated_time", of_runs(|r| r.time)),
        (
            "compression_mean",
            of_runs(|r| r.tally.per_step(r.tally.compression)),
        ),
        ("compression_max", of_runs(|r| r.tally.max_compression)),
        ("wall_seconds", of_runs(|r| r.step_seconds)),
    ] {
        assert_same(column, &runs.numbers(column), &expected);
    }
    assert!(
        runs.numbers("steps").iter().all(|&s| s > 0.0) && runs.numbers("compression_max")[0] > 0.0,
        "the runs stepped and compressed"
    );
    let columns = Table::read(&report.results().join("solvers_column.csv"));
    let drops: Vec<f64> = check
        .columns
        .iter()
        .map(|c| c.centre_drop().unwrap_or(f64::NAN))
        .collect();
    assert_same(
        "centre_drop_over_h",
        &columns.numbers("centre_drop_over_h"),
        &drops,
    );
    let steps: Vec<f64> = check.columns.iter().map(|c| c.run.steps as f64).collect();
    assert_same("steps", &columns.numbers("steps"), &steps);
    let front = Table::read(&report.results().join("solvers_front.csv"));
    let curves: Vec<(f64, f64)> = check
        .dam_breaks
        .iter()
        .flat_map(|r| r.run.front_curve())
        .collect();
    assert!(curves.len() > 2, "{} front points", curves.len());
    let (t, z): (Vec<f64>, Vec<f64>) = curves.into_iter().unzip();
    assert_same("t_scaled", &front.numbers("t_scaled"), &t);
    assert_same("z", &front.numbers("z"), &z);
    for stem in ["solvers_front", "solvers_cost", "solvers_column"] {
        assert!(
            report.plots().join(format!("{stem}.png")).exists(),
            "{stem}.png"
        );
    }
    let summary = std::fs::read_to_string(report.results().join("summary.md")).unwrap();
    assert!(summary.contains("the implicit solves hold their tolerance"));
    assert!(files.len() >= 10, "{} files", files.len());
    // The summary rows hold the check's numbers: a timing row per run (in s, the threads in
    // its item), and the tolerance's three judged rows over the one implicit run, DFSPH.
    let rows: Vec<SummaryRow> = report.summary_rows().unwrap();
    for row in &rows {
        assert_table_safe(row);
    }
    let threads = format!("{} threads", check.threads);
    let timing: Vec<&SummaryRow> = rows
        .iter()
        .filter(|r| r.item.contains("wall time per simulated second"))
        .collect();
    assert_eq!(timing.len(), check.dam_breaks.len(), "{rows:#?}");
    for (row, run) in timing.iter().zip(&check.dam_breaks) {
        assert_eq!((row.unit.as_str(), row.verdict), ("s", Verdict::Finding));
        assert!(row.item.contains(&threads), "{}", row.item);
        assert_same(
            "timing row",
            &[row.value],
            &[run.seconds_per_simulated_second()],
        );
    }
    let tolerance = |words: &str| {
        rows.iter()
            .find(|r| r.item.contains("hold their tolerance") && r.item.contains(words))
            .unwrap_or_else(|| panic!("no tolerance row {words:?}"))
    };
    let dfsph = &check.dam_breaks[1];
    let stopped = tolerance("stopped or lost fluid");
    assert_eq!(stopped.value, f64::from(u8::from(!dfsph.is_sound())));
    assert_eq!(stopped.criterion(), Some(Criterion::at_most(0.0)));
    let left = tolerance("predicted compression");
    assert_same(
        "compression the solves left",
        &[left.value],
        &[dfsph.tally.per_step(dfsph.tally.solve_error)],
    );
    assert_eq!(
        left.criterion(),
        Some(Criterion::at_most(
            sph_core::PressureSolve::default().density_tolerance
        ))
    );
    let missed = tolerance("missed the tolerance");
    assert_eq!(
        missed.value,
        100.0 * dfsph.tally.unconverged as f64 / dfsph.tally.steps as f64
    );
    assert_eq!((missed.unit.as_str(), missed.bound), ("%", Some(1.0)));
    for row in [stopped, left, missed] {
        let passes = row.criterion().unwrap().holds(row.value);
        assert_eq!(row.verdict, Verdict::from_pass(passes), "{row:?}");
    }
}

/// The cost plot marks a failed run in its legend: its cost per simulated second is over the
/// shorter time it reached. The same run, sound, is not marked (the control). Its axis names
/// the pool's thread count.
#[test]
fn the_cost_plot_marks_a_failed_run() {
    let mut config = SolversConfig::new(Size::Quick);
    config.contenders = vec![contender(PressureSolver::Wcsph, SoundSpeed::Scene)];
    config.dam_breaks = vec![(2, 6)];
    config.end_time = 0.02;
    config.columns = Vec::new();
    let check: SolversCheck = run(&config, &Progress::hidden());
    let legend = |check: &SolversCheck| {
        let out = tempfile::tempdir().unwrap();
        let report = Report::new(out.path(), sections()).unwrap();
        write_solvers_report(&report, check).unwrap();
        std::fs::read_to_string(report.plots().join("solvers_cost.svg")).unwrap()
    };
    assert!(check.dam_breaks[0].is_sound());
    assert!(!legend(&check).contains("FAILED"));
    let mut failed = check.clone();
    failed.dam_breaks[0].run.failure = Some("blew up".into());
    let svg = legend(&failed);
    assert!(
        svg.contains(": FAILED at t = "),
        "the failed run is not marked"
    );
    // The axis names the threads the runs were timed on, not a constant.
    let threads = format!("{} threads", rayon::current_num_threads());
    assert!(svg.contains(&threads), "the axis should say {threads:?}");
    let mut seven = check.clone();
    seven.threads = 7;
    assert!(legend(&seven).contains("7 threads"));
}
