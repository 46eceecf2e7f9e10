//! `sph-verify simulate SCENE.toml`: the compiled binary on tiny scenes (frames, final state,
//! summary, exit codes and messages), and `run_scene` called directly.

use sph_core::{Scene, StepError, TimeStep};
use sph_verify::progress::Progress;
use sph_verify::simulate::{RunOutput, SimulateError, run_scene};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// A 2D column of 10 x 10 particles, 0.01 s (about 25 adaptive steps).
const COLUMN: &str = r#"
dim = 2
spacing = 0.01
end_time = 0.01
frames = 5
[geometry]
kind = "column"
width = [0.1]
height = 0.1
[params]
h = 0.02
rho0 = 1000.0
sound_speed = 10.0
kernel_set = "muller"
gravity = 9.81
time_step = { kind = "adaptive", max_dt = 1e-3 }
"#;

const END_TIME: f64 = 0.01;

fn sph_verify(args: &[&std::ffi::OsStr]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_sph-verify"))
        .args(args)
        .output()
        .expect("the sph-verify binary runs")
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

fn write_scene(dir: &Path, name: &str, contents: &str) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, contents).unwrap();
    path
}

/// The (time, file) entries of a .pvd collection.
fn pvd_entries(pvd: &Path) -> Vec<(f64, String)> {
    let xml = std::fs::read_to_string(pvd).unwrap_or_else(|e| panic!("{}: {e}", pvd.display()));
    let attribute = |line: &str, name: &str| -> String {
        let start = line
            .find(&format!("{name}=\""))
            .unwrap_or_else(|| panic!("no {name} in {line:?}"))
            + name.len()
            + 2;
        let length = line[start..].find('"').unwrap();
        line[start..start + length].to_owned()
    };
    xml.lines()
        .filter(|line| line.contains("<DataSet"))
        .map(|line| {
            let time = attribute(line, "timestep").parse().unwrap();
            (time, attribute(line, "file"))
        })
        .collect()
}

/// The single data row of summary.csv, by column name.
fn summary(path: &Path) -> csv::StringRecord {
    let mut reader =
        csv::Reader::from_path(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let headers = reader.headers().unwrap().clone();
    let rows: Vec<csv::StringRecord> = reader.records().map(|r| r.unwrap()).collect();
    assert_eq!(rows.len(), 1, "rows of {}", path.display());
    let mut row = csv::StringRecord::new();
    for name in [
        "dim",
        "fluid_particles",
        "wall_particles",
        "steps",
        "sim_time",
        "frames",
    ] {
        let k = headers
            .iter()
            .position(|h| h == name)
            .unwrap_or_else(|| panic!("no column {name} in {headers:?}"));
        row.push_field(&rows[0][k]);
    }
    row
}

#[test]
fn simulate_writes_frames_final_state_and_summary() {
    let dir = tempfile::tempdir().unwrap();
    let scene = write_scene(dir.path(), "column.toml", COLUMN);
    let out = dir.path().join("run");
    let output = sph_verify(&[
        "simulate".as_ref(),
        scene.as_os_str(),
        "--out".as_ref(),
        out.as_os_str(),
        "--frames".as_ref(),
        "3".as_ref(),
    ]);
    assert!(
        output.status.success(),
        "exit {:?}\nstdout: {}\nstderr: {}",
        output.status,
        text(&output.stdout),
        text(&output.stderr)
    );
    assert!(
        text(&output.stdout).contains("100 fluid"),
        "{}",
        text(&output.stdout)
    );

    // frame 0 + 3 frames, every one on disk, times increasing from 0 to the end
    let frames = out.join("frames");
    let entries = pvd_entries(&frames.join("frame.pvd"));
    assert_eq!(entries.len(), 4, "frames listed: {entries:?}");
    for (time, file) in &entries {
        assert!(frames.join(file).is_file(), "{file} (t = {time}) missing");
    }
    assert_eq!(entries[0].0, 0.0, "first frame time");
    assert!(
        entries.windows(2).all(|w| w[1].0 > w[0].0),
        "times must increase: {entries:?}"
    );
    let last = entries[3].0;
    assert!(
        last >= END_TIME * (1.0 - 1e-9),
        "last frame at {last}, end time {END_TIME}"
    );

    // summary.csv
    let row = summary(&out.join("summary.csv"));
    let number = |k: usize| -> f64 { row[k].parse().unwrap() };
    assert_eq!(
        (number(0), number(1), number(5)),
        (2.0, 100.0, 4.0),
        "dim, fluid particles, frames: {row:?}"
    );
    let (walls, steps, sim_time) = (number(2), number(3), number(4));
    assert!(walls > 0.0, "wall particles {walls}");
    assert!(steps > 0.0, "steps {steps}");
    assert!(
        sim_time >= END_TIME,
        "sim_time {sim_time} < end_time {END_TIME}"
    );

    // final.csv: one row per particle, the fluid ones all finite
    let mut reader = csv::Reader::from_path(out.join("final.csv")).unwrap();
    let headers = reader.headers().unwrap().clone();
    assert_eq!(
        headers.iter().collect::<Vec<_>>(),
        [
            "id", "kind", "x", "y", "vx", "vy", "density", "pressure", "mass"
        ],
        "final.csv columns"
    );
    let rows: Vec<csv::StringRecord> = reader.records().map(|r| r.unwrap()).collect();
    assert_eq!(rows.len() as f64, 100.0 + walls, "final.csv rows");
    let fluid = rows.iter().filter(|r| &r[1] == "fluid").count();
    assert_eq!(fluid, 100, "fluid rows");
    for r in &rows {
        for k in 2..9 {
            let v: f64 = r[k].parse().unwrap();
            assert!(v.is_finite(), "column {} of {r:?}", &headers[k]);
        }
    }
}

#[test]
fn a_bad_scene_file_exits_non_zero_and_names_the_field() {
    let dir = tempfile::tempdir().unwrap();
    let scene = write_scene(
        dir.path(),
        "bad.toml",
        &COLUMN.replace("h = 0.02", "h = -1"),
    );
    let out = dir.path().join("run");
    let output = sph_verify(&[
        "simulate".as_ref(),
        scene.as_os_str(),
        "--out".as_ref(),
        out.as_os_str(),
    ]);
    let stderr = text(&output.stderr);
    assert!(!output.status.success(), "exit {:?}", output.status);
    assert!(
        stderr.contains("h = -1") && stderr.contains("must be positive"),
        "stderr should name h and what to change: {stderr:?}"
    );
    assert!(
        !out.join("summary.csv").exists(),
        "no output for a bad scene"
    );
}

#[test]
fn a_missing_scene_file_exits_non_zero_with_its_path() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("no_such_scene.toml");
    let output = sph_verify(&[
        "simulate".as_ref(),
        missing.as_os_str(),
        "--out".as_ref(),
        dir.path().join("run").as_os_str(),
    ]);
    let stderr = text(&output.stderr);
    assert!(!output.status.success(), "exit {:?}", output.status);
    assert!(
        stderr.contains("cannot read scene file") && stderr.contains("no_such_scene.toml"),
        "stderr should say which file could not be read: {stderr:?}"
    );
}

#[test]
fn help_exits_zero_and_lists_simulate() {
    let output = sph_verify(&["--help".as_ref()]);
    assert!(output.status.success(), "exit {:?}", output.status);
    let stdout = text(&output.stdout);
    assert!(stdout.contains("simulate"), "{stdout}");
    let output = sph_verify(&["simulate".as_ref(), "--help".as_ref()]);
    assert!(output.status.success(), "exit {:?}", output.status);
    let stdout = text(&output.stdout);
    assert!(
        stdout.contains("--frames") && stdout.contains("--out"),
        "{stdout}"
    );
}

#[test]
fn run_scene_returns_the_summary_it_writes() {
    let dir = tempfile::tempdir().unwrap();
    let scene = Scene::from_toml_str(COLUMN).unwrap();
    let output = RunOutput {
        folder: dir.path().join("run"),
        frames: None,
    };
    let s = run_scene(&scene, &output, &Progress::hidden()).unwrap();
    assert_eq!((s.dim, s.fluid_particles), (2, 100), "{s:?}");
    assert_eq!(s.frames, 6, "the scene's 5 frames + frame 0: {s:?}");
    assert!(s.steps > 0 && s.sim_time >= END_TIME, "{s:?}");
    let limit = scene.params.speed_limit();
    assert!(
        s.max_speed.is_finite() && s.max_speed > 0.0 && s.max_speed < limit,
        "max speed {} (blow-up limit {limit})",
        s.max_speed
    );
    let row = summary(&output.folder.join("summary.csv"));
    let written: Vec<f64> = row.iter().map(|v| v.parse().unwrap()).collect();
    let returned = [
        s.dim as f64,
        s.fluid_particles as f64,
        s.wall_particles as f64,
        s.steps as f64,
        s.sim_time,
        s.frames as f64,
    ];
    assert_eq!(
        written, returned,
        "summary.csv (dim, fluid, walls, steps, sim_time, frames) against the returned summary"
    );
    assert_eq!(
        pvd_entries(&output.folder.join("frames/frame.pvd")).len(),
        s.frames
    );
}

#[test]
fn a_blow_up_is_an_error_and_writes_no_final_state() {
    let dir = tempfile::tempdir().unwrap();
    let mut scene = Scene::from_toml_str(COLUMN).unwrap();
    // 50 x the CFL bound 0.2 h/c
    let dt = 50.0 * 0.2 * 0.02 / 10.0;
    scene.params.time_step = TimeStep::Fixed {
        dt,
        allow_unstable: true,
    };
    scene.end_time = 100.0 * dt;
    scene.validate().unwrap();
    let output = RunOutput {
        folder: dir.path().join("run"),
        frames: Some(2),
    };
    let error = run_scene(&scene, &output, &Progress::hidden()).unwrap_err();
    assert!(
        matches!(error, SimulateError::Step(StepError::BlowUp { .. })),
        "{error:?}"
    );
    let message = error.to_string();
    assert!(
        message.contains("blow-up at step") && message.contains("particle"),
        "{message}"
    );
    for file in ["final.csv", "summary.csv"] {
        assert!(
            !output.folder.join(file).exists(),
            "{file} written after a blow-up"
        );
    }
}

/// The default output folder is the same for every run of a scene (data/runs/NAME), so a run
/// that fails after a successful one leaves the old run's final.csv and summary.csv beside its
/// own new frames, as if they described it.
#[test]
fn a_failed_run_leaves_no_stale_results_of_an_earlier_run() {
    let dir = tempfile::tempdir().unwrap();
    let output = RunOutput {
        folder: dir.path().join("run"),
        frames: Some(2),
    };
    let mut scene = Scene::from_toml_str(COLUMN).unwrap();
    run_scene(&scene, &output, &Progress::hidden()).unwrap();
    assert!(
        output.folder.join("summary.csv").exists(),
        "control: the first run wrote it"
    );
    let dt = 50.0 * 0.2 * 0.02 / 10.0;
    scene.params.time_step = TimeStep::Fixed {
        dt,
        allow_unstable: true,
    };
    scene.end_time = 100.0 * dt;
    run_scene(&scene, &output, &Progress::hidden()).unwrap_err();
    for file in ["final.csv", "summary.csv"] {
        assert!(
            !output.folder.join(file).exists(),
            "{file} of the earlier run is still there after the failed run"
        );
    }
}
