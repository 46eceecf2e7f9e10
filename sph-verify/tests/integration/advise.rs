//! `sph-verify advise`: the compiled binary prints the parameter table, writes a scene that
//! loads back equal to the API's and that `simulate` runs unchanged, whose first step keeps
//! within the advised bounds (with a control scene that does not); one calibrated case; bad
//! arguments exit non-zero naming the option.

use sph_core::glam::DVec2;
use sph_core::survival::advice::{Advice, AdviceRequest, Shape, advise};
use sph_core::{Mass, MassRule, Scene, Solver, StepReport};
use std::path::Path;
use std::process::{Command, Output};

fn sph_verify(args: &[&std::ffi::OsStr]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_sph-verify"))
        .args(args)
        .output()
        .expect("the sph-verify binary runs")
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

fn run(args: &[&str]) -> Output {
    let args: Vec<&std::ffi::OsStr> = args.iter().map(std::ffi::OsStr::new).collect();
    sph_verify(&args)
}

fn assert_success(output: &Output) {
    assert!(
        output.status.success(),
        "exit {:?}\nstdout: {}\nstderr: {}",
        output.status,
        text(&output.stdout),
        text(&output.stderr)
    );
}

/// `advise ARGS --write PATH`, which must succeed; its stdout.
fn advise_and_write(args: &[&str], path: &Path) -> String {
    let path = path.to_str().expect("a UTF-8 temporary path");
    let mut all = vec!["advise"];
    all.extend_from_slice(args);
    all.extend_from_slice(&["--write", path]);
    let output = run(&all);
    assert_success(&output);
    text(&output.stdout)
}

/// The API's advice for the same request, uncalibrated.
fn api_advice(particles: usize, shape: Shape) -> Advice {
    let request = AdviceRequest {
        shape,
        calibration: None,
        ..AdviceRequest::new(1.0, particles)
    };
    advise(&request, |_| {}).unwrap()
}

/// The first step of `scene`'s run.
fn first_step(scene: &Scene) -> StepReport {
    let mut particles = scene.build::<DVec2>().unwrap();
    let params = scene.run_params();
    Solver::<DVec2>::new(&params)
        .unwrap()
        .step(&mut particles, &params)
        .unwrap()
}

/// Whether `dt` lies within the advised bounds: at least the smallest bound at the free-fall
/// speed, at most the smallest at rest (the step's cap), to round-off (1e-12 relative: the
/// bounds are a few products and quotients).
fn within_bounds(dt: f64, advice: &Advice) -> bool {
    let (at_rest, _) = advice.steps.at_rest.smallest();
    dt >= advice.steps.dt * (1.0 - 1e-12) && dt <= at_rest * (1.0 + 1e-12)
}

#[test]
fn advise_writes_a_scene_that_loads_back_runs_and_keeps_its_first_step_within_the_bounds() {
    let dir = tempfile::tempdir().unwrap();
    for (shape, name) in [(Shape::Column, "column"), (Shape::DamBreak, "dam-break")] {
        let path = dir.path().join(format!("{name}.toml"));
        let stdout = advise_and_write(
            &[
                "--volume",
                "1",
                "--particles",
                "200",
                "--shape",
                name,
                "--no-calibrate",
            ],
            &path,
        );
        for row in [
            "spacing dx",
            "support radius h",
            "neighbours",
            "lattice",
            "0.8 rho0 dx^D",
        ] {
            assert!(
                stdout.contains(row),
                "{name}: the table has {row:?}:\n{stdout}"
            );
        }
        for row in [
            "density variation",
            "CFL 0.2 h/(c + v)",
            "viscous",
            "force",
            "run time",
        ] {
            assert!(
                stdout.contains(row),
                "{name}: the table has {row:?}:\n{stdout}"
            );
        }
        assert!(stdout.contains("not run (--no-calibrate)"), "{stdout}");
        let scene = Scene::from_file(&path).unwrap();
        let advice = api_advice(200, shape);
        assert_eq!(
            &scene,
            advice.scene(),
            "{name}: the file is the API's scene"
        );

        // Its bounds hold at the first step, which `advise` also printed.
        let first = first_step(&scene);
        assert!(
            within_bounds(first.dt, &advice),
            "{name}: first dt {:e} outside [{:e}, {:e}]",
            first.dt,
            advice.steps.dt,
            advice.steps.at_rest.smallest().0
        );
        let (engine_bound, _) = first.bounds.smallest();
        assert!(first.dt <= engine_bound, "{name}: the engine's own bound");
        assert!(stdout.contains("(measured)"), "{stdout}");

        // `simulate` runs the file unchanged (N = 200: about 1,000 steps for the column and
        // 2,500 for the dam break, well under a second each).
        let out = dir.path().join(format!("{name}-run"));
        let output = run(&[
            "simulate",
            path.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        assert_success(&output);
        assert!(out.join("summary.csv").is_file() && out.join("final.csv").is_file());
        assert_eq!(out.join("probes.csv").is_file(), shape == Shape::DamBreak);
    }
}

#[test]
fn a_first_step_outside_the_advised_bounds_is_detected() {
    // Control: a scene at half the advised sound speed takes a first step twice the advised
    // bound at rest, which `within_bounds` must reject.
    let advice = api_advice(200, Shape::Column);
    let slow = advise(
        &AdviceRequest {
            sound_speed: Some(advice.sound_speed / 2.0),
            ..advice.request
        },
        |_| {},
    )
    .unwrap();
    let first = first_step(slow.scene());
    assert!(!within_bounds(first.dt, &advice), "dt {:e}", first.dt);
    assert!(within_bounds(first.dt, &slow));
}

#[test]
fn a_calibrated_advice_writes_the_apis_calibrated_scene() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("calibrated.toml");
    // One calibration of a 10 x 20 column at c = 10 sqrt(2 g H): settling runs of about 650
    // steps, 0.1 s each. (The lattice mass settles to rho/rho0 = 1.0026 there, inside the
    // 0.5 % tolerance at the first run.)
    let stdout = advise_and_write(&["--volume", "1", "--particles", "200"], &path);
    for row in ["calibration", "calibrated", "rho/rho0", "escaped"] {
        assert!(stdout.contains(row), "the table has {row:?}:\n{stdout}");
    }
    let scene = Scene::from_file(&path).unwrap();
    let request = AdviceRequest::new(1.0, 200);
    let api = advise(&request, |_| {}).unwrap();
    // The calibration is deterministic (bit-identical for any thread count): the file holds
    // exactly the API's calibrated scene.
    assert_eq!(&scene, api.scene());
    let calibration = api.calibration.as_ref().unwrap();
    assert_eq!(scene.mass, Mass::Value(calibration.mass()));
    assert_eq!(scene.wall_mass, Some(Mass::Named(MassRule::Lattice)));
    let error = calibration.calibrated().density_error();
    assert!(
        error.abs() <= request.calibration.unwrap().tolerance,
        "{error:e}"
    );
    assert!(
        text(&std::fs::read(&path).unwrap()).starts_with("# Written by `sph-verify advise"),
        "the file says where it came from"
    );
}

#[test]
fn a_calibration_that_fails_exits_non_zero_after_showing_its_runs() {
    // At c = 5.6 m/s (near the lowest c advise accepts, a 10 % density variation) a settled
    // column's mean density is about rho0 (1 + g H / (2 c^2)) = 1.025 rho0 whatever the
    // mass (see sph_core::survival::calibration): a lighter fluid mostly stands lower. The
    // secant asks for half the mass, which packs the fluid through the walls (measured: the
    // third run, at 0.49 of the lattice mass, lets 2.0 % of the fluid escape, above the 1 %
    // the calibration allows; under a second in all). At 8 m/s the same run let 1 % through
    // and the calibration then went on to converge.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("never.toml");
    let output = run(&[
        "advise",
        "--volume",
        "1",
        "--particles",
        "200",
        "--sound-speed",
        "5.6",
        "--write",
        path.to_str().unwrap(),
    ]);
    let (stdout, stderr) = (text(&output.stdout), text(&output.stderr));
    assert!(!output.status.success(), "{stdout}");
    assert!(
        stdout.contains("settling runs of the calibration"),
        "{stdout}"
    );
    assert!(stderr.contains("--no-calibrate"), "{stderr}");
    assert!(
        !path.exists(),
        "no scene is written for a failed calibration"
    );
}

#[test]
fn bad_arguments_exit_non_zero_naming_the_option() {
    for (args, option) in [
        (vec!["--volume", "-1", "--particles", "200"], "--volume"),
        (vec!["--volume", "0", "--particles", "200"], "--volume"),
        (vec!["--volume", "NaN", "--particles", "200"], "--volume"),
        (vec!["--volume", "lots", "--particles", "200"], "--volume"),
        (vec!["--volume", "1", "--particles", "20"], "--particles"),
        (vec!["--volume", "1", "--particles", "-5"], "--particles"),
        (vec!["--volume", "1"], "--particles"),
        (
            vec!["--volume", "1", "--particles", "200", "--dim", "4"],
            "--dim",
        ),
        (
            vec!["--volume", "1", "--particles", "200", "--sound-speed", "1"],
            "--sound-speed",
        ),
        (
            vec!["--volume", "1", "--particles", "200", "--sound-speed", "-2"],
            "--sound-speed",
        ),
        (
            vec!["--volume", "1", "--particles", "200", "--h-over-dx", "0.5"],
            "--h-over-dx",
        ),
        (
            vec![
                "--volume",
                "1",
                "--particles",
                "200",
                "--density-variation",
                "0.5",
            ],
            "--density-variation",
        ),
        (
            vec!["--volume", "1", "--particles", "200", "--shape", "cube"],
            "--shape",
        ),
        (
            vec![
                "--volume",
                "1",
                "--particles",
                "200",
                "--kernel-set",
                "gauss",
            ],
            "--kernel-set",
        ),
    ] {
        let mut all = vec!["advise", "--no-calibrate"];
        all.extend_from_slice(&args);
        let output = run(&all);
        let stderr = text(&output.stderr);
        assert!(!output.status.success(), "{args:?} must fail");
        assert!(
            stderr.contains(option),
            "{args:?}: stderr names {option}: {stderr}"
        );
    }
}

/// The options do what they say: `--shape dam-break --kernel-set wendland-c2 --dim 3` writes
/// a 3D dam-break scene with that kernel set (the control: the defaults write a 2D column
/// with the default set); `--overwrite` without `--write` is a usage error (exit 2). (This
/// replaces a test that only read `--help`, which clap writes from the options anyway.)
#[test]
fn the_shape_kernel_set_and_dimension_options_reach_the_scene() {
    let dir = tempfile::tempdir().unwrap();
    let scene_of = |name: &str, extra: &[&str]| {
        let path = dir.path().join(name);
        let mut all = vec![
            "advise",
            "--volume",
            "1",
            "--particles",
            "500",
            "--no-calibrate",
        ];
        all.extend_from_slice(extra);
        all.extend_from_slice(&["--write", path.to_str().unwrap()]);
        assert_success(&run(&all));
        sph_core::Scene::from_file(&path).unwrap()
    };
    let chosen = scene_of(
        "chosen.toml",
        &[
            "--shape",
            "dam-break",
            "--kernel-set",
            "wendland-c2",
            "--dim",
            "3",
        ],
    );
    assert_eq!(chosen.dim, 3);
    assert!(matches!(chosen.geometry, sph_core::Geometry::DamBreak(_)));
    assert_eq!(
        chosen.params.kernel_set,
        sph_core::kernels::KernelSetName::WendlandC2
    );
    let default = scene_of("default.toml", &[]);
    assert_eq!(default.dim, sph_core::survival::advice::DEFAULT_DIM);
    assert!(matches!(default.geometry, sph_core::Geometry::Column(_)));
    assert_eq!(
        default.params.kernel_set,
        sph_core::survival::advice::DEFAULT_KERNEL_SET
    );
    let usage = run(&[
        "advise",
        "--volume",
        "1",
        "--particles",
        "500",
        "--overwrite",
    ]);
    assert_eq!(usage.status.code(), Some(2), "{}", text(&usage.stderr));
}
