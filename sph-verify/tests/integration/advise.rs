//! `sph-verify advise`: the compiled binary prints the parameter table, writes a scene that
//! loads back equal to the API's and that `simulate` runs unchanged, whose first step keeps
//! within the advised bounds (with a control scene that does not); one calibrated case; bad
//! arguments exit non-zero naming the option; `--fluid` and `--tank` give the block and tank
//! asked for, whose written scene `simulate` runs in about the steps estimated (and not in
//! the steps at rest).

use sph_core::glam::DVec2;
use sph_core::survival::advice::{Advice, AdviceRequest, Shape, Water, advise};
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
        water: Water::Volume {
            volume_litres: 1.0,
            shape,
        },
        calibration: None,
        ..AdviceRequest::new(1.0, particles)
    };
    advise(&request, |_| {}).unwrap()
}

/// The API's advice for a block `fluid` in a tank `tank` (2D), uncalibrated.
fn api_block_advice(fluid: &str, tank: &str, particles: usize) -> Advice {
    let request = AdviceRequest {
        water: Water::Block {
            fluid: fluid.parse().unwrap(),
            tank: tank.parse().unwrap(),
        },
        calibration: None,
        ..AdviceRequest::new(1.0, particles)
    };
    advise(&request, |_| {}).unwrap()
}

/// The value of column `name` in the single data row of the summary.csv `path`.
fn summary_value(path: &Path, name: &str) -> String {
    let mut reader =
        csv::Reader::from_path(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let column = reader
        .headers()
        .unwrap()
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("{}: no column {name}", path.display()));
    let row = reader.records().next().unwrap().unwrap();
    row[column].to_owned()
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
        let scene = Scene::from_file(Path::new(&path)).unwrap();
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
    let scene = Scene::from_file(Path::new(&path)).unwrap();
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

/// `--fluid WxH --tank LxH` writes the API's scene for that block and tank (the sizes asked
/// for, on the lattice), `--fluid` alone a column in a tank of its own width and with
/// `--shape dam-break` one in a tank 4 W long; the table says what the lattice did to the
/// sizes. The control: a scene for another tank is not the same.
#[test]
fn fluid_and_tank_give_the_block_and_the_tank_asked_for() {
    let dir = tempfile::tempdir().unwrap();
    let written = |name: &str, args: &[&str]| {
        let path = dir.path().join(name);
        let mut all = vec!["--no-calibrate"];
        all.extend_from_slice(args);
        if !args.contains(&"--particles") {
            all.extend_from_slice(&["--particles", "200"]);
        }
        let stdout = advise_and_write(&all, &path);
        (Scene::from_file(&path).unwrap(), stdout)
    };
    let (scene, stdout) = written("sizes.toml", &["--fluid", "0.3x0.6", "--tank", "1.2x0.75"]);
    let api = api_block_advice("0.3x0.6", "1.2x0.75", 200);
    assert_eq!(&scene, api.scene());
    let sph_core::Geometry::DamBreak(d) = &scene.geometry else {
        panic!(
            "a block shorter than its tank is a dam break: {:?}",
            scene.geometry
        )
    };
    // 10 x 20 at dx = 3 cm: every size a whole number of spacings.
    assert_eq!(
        (d.fluid.as_slice(), d.tank.as_slice()),
        (&[0.3, 0.6][..], &[1.2, 0.75][..])
    );
    assert_eq!(scene.probes.len(), 4);
    assert!(
        stdout.contains("asked 0.3 x 0.6 m, as asked (whole spacings)")
            && stdout.contains("a 0.3 x 0.6 m block of water as a 2D dam break"),
        "{stdout}"
    );
    let (other, _) = written("other.toml", &["--fluid", "0.3x0.6", "--tank", "1.5x0.75"]);
    assert_ne!(other, scene, "the control: another tank");

    // Sizes off the lattice are rounded, and the table says by how much.
    let (_, stdout) = written("rounded.toml", &["--fluid", "0.33x0.5", "--tank", "1x0.7"]);
    let rounded = api_block_advice("0.33x0.5", "1x0.7", 200);
    let change = 100.0 * rounded.geometry.fluid_change()[0];
    assert!(change.abs() > 0.01, "{change}");
    assert!(
        stdout.contains(&format!("x {change:+.2} %")),
        "{change}: {stdout}"
    );

    // Without a tank: the shape's tank for the block.
    let (column, _) = written("column.toml", &["--fluid", "0.3x0.6"]);
    let sph_core::Geometry::Column(c) = &column.geometry else {
        panic!("{:?}", column.geometry)
    };
    assert_eq!((c.width.as_slice(), c.height), (&[0.3][..], 0.6));
    assert!(close(c.tank_height.unwrap(), 0.75));
    let (dam, _) = written("dam.toml", &["--fluid", "0.3x0.6", "--shape", "dam-break"]);
    assert_eq!(dam.geometry.tank(), Some(vec![1.2, 0.75]));
    // And in 3D: W x H x D in L x H x D.
    let (three, _) = written(
        "three.toml",
        &[
            "--fluid",
            "0.2x0.4x0.2",
            "--tank",
            "0.8x0.5x0.2",
            "--dim",
            "3",
            "--particles",
            "2000",
        ],
    );
    assert_eq!(three.dim, 3);
    assert_eq!(three.geometry.fluid_size(3), [0.2, 0.4, 0.2]);
}

/// Relative round-off of the sizes written (a product of a count and a spacing).
fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * b.abs()
}

/// The largest relative miss of the step estimate against a run's steps (the API's test
/// gives the measurements behind it).
const STEP_BOUND: f64 = 0.08;

/// The scene written for sizes runs with `simulate`, in the steps estimated to within
/// [`STEP_BOUND`]; the steps counted at rest, as the estimate used to, miss by more (the
/// control). The run time is not asserted (timing never is).
#[test]
fn the_scene_written_for_sizes_runs_in_the_steps_estimated() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("sizes.toml");
    let stdout = advise_and_write(
        &[
            "--fluid",
            "0.3x0.6",
            "--tank",
            "1.2x0.75",
            "--particles",
            "800",
            "--no-calibrate",
        ],
        &path,
    );
    let advice = api_block_advice("0.3x0.6", "1.2x0.75", 800);
    let estimate = advice.step_estimate();
    assert!(
        stdout.contains(&format!("about {:.0} (", estimate.total())),
        "the table prints the API's estimate {estimate:?}:\n{stdout}"
    );
    assert!(
        stdout.contains("timed with spray above the tank"),
        "{stdout}"
    );
    // 5,645 steps (measured), 20 x 40 particles: about 5 s.
    let out = dir.path().join("run");
    let output = run(&[
        "simulate",
        path.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_success(&output);
    let steps: f64 = summary_value(&out.join("summary.csv"), "steps")
        .parse()
        .unwrap();
    assert_eq!(
        summary_value(&out.join("summary.csv"), "outcome"),
        "completed"
    );
    assert!(out.join("probes.csv").is_file());
    let miss = |estimate: f64| (estimate / steps - 1.0).abs();
    assert!(
        miss(estimate.total()) <= STEP_BOUND,
        "{estimate:?} against {steps}"
    );
    let (at_rest, _) = advice.steps.at_rest.smallest();
    let counted_at_rest = (advice.scene().end_time / at_rest).ceil();
    assert!(
        miss(counted_at_rest) > STEP_BOUND,
        "{counted_at_rest} against {steps}"
    );
}

/// Bad sizes, a wrong count of them, a block that does not fit, a dam break without room
/// above, and the options that exclude or need each other: each exits non-zero naming the
/// option (the control: the same sizes, valid, succeed).
#[test]
fn bad_sizes_exit_non_zero_naming_the_option() {
    let sizes = |fluid: &'static str, tank: &'static str| {
        vec!["--particles", "200", "--fluid", fluid, "--tank", tank]
    };
    let mut cases: Vec<(Vec<&str>, &[&str])> = vec![
        (
            sizes("0.3x0.6x0.2", "1.2x0.75"),
            &["--fluid", "3 sizes for a 2D scene"],
        ),
        (
            sizes("0.3x-0.6", "1.2x0.75"),
            &["--fluid", "-0.6 is not a size"],
        ),
        (
            sizes("0.3xNaN", "1.2x0.75"),
            &["--fluid", "NaN is not a size"],
        ),
        (sizes("0.3", "1.2x0.75"), &["--fluid", "1 sizes"]),
        (sizes("0.3xwide", "1.2x0.75"), &["--fluid", "not a number"]),
        (
            sizes("0.3x0.6", "0.2x0.75"),
            &["--tank", "at least 0.3 m long"],
        ),
        (sizes("0.3x0.6", "1.2x0.6"), &["--tank", "room above"]),
        (
            sizes("0.3x0.6", "1.2x0.75x0.3"),
            &["--tank", "3 sizes for a 2D scene"],
        ),
        (sizes("0.3x0.6", "0x0.75"), &["--tank", "0 is not a size"]),
        (
            sizes("0.02x0.6", "1.2x0.75"),
            &["--particles", "narrowest side"],
        ),
        (
            vec!["--particles", "200", "--volume", "1", "--fluid", "0.3x0.6"],
            &["--volume", "--fluid"],
        ),
        (vec!["--particles", "200"], &["--volume", "--fluid"]),
        (
            vec!["--particles", "200", "--volume", "1", "--tank", "1.2x0.75"],
            &["--tank", "--volume"],
        ),
        (
            vec!["--particles", "200", "--tank", "1.2x0.75"],
            &["--fluid"],
        ),
    ];
    let mut three = sizes("0.3x0.6", "1.2x0.75");
    three.extend_from_slice(&["--dim", "3"]);
    cases.push((three, &["--fluid", "2 sizes for a 3D scene"]));
    let mut shaped = sizes("0.3x0.6", "1.2x0.75");
    shaped.extend_from_slice(&["--shape", "column"]);
    cases.push((shaped, &["--shape", "--tank"]));
    for (args, says) in cases {
        let mut all = vec!["advise", "--no-calibrate"];
        all.extend_from_slice(&args);
        let output = run(&all);
        let stderr = text(&output.stderr);
        assert!(!output.status.success(), "{args:?} must fail");
        for said in says {
            assert!(
                stderr.contains(said),
                "{args:?}: stderr says {said:?}: {stderr}"
            );
        }
    }
    assert_success(&run(&[
        "advise",
        "--no-calibrate",
        "--particles",
        "200",
        "--fluid",
        "0.3x0.6",
        "--tank",
        "1.2x0.75",
    ]));
}
