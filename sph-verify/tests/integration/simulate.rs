//! `sph-verify simulate SCENE.toml`: the compiled binary on tiny scenes (frames, final state,
//! summary, exit codes and messages), and `run_scene` called directly.

use sph_core::{Scene, StepError, TimeStep};
use sph_verify::progress::Progress;
use sph_verify::run_folder::RunFolderError;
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

/// `sph-verify simulate SCENE --out OUT ARGS...`.
fn simulate(scene: &Path, out: &Path, args: &[&str]) -> Output {
    let mut all = vec![
        "simulate".as_ref(),
        scene.as_os_str(),
        "--out".as_ref(),
        out.as_os_str(),
    ];
    all.extend(args.iter().map(std::ffi::OsStr::new));
    sph_verify(&all)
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

/// A run refused for the foreign `entry` in `folder`: non-zero exit, and a message that names
/// both and says how to go on.
fn assert_refused(output: &Output, folder: &Path, entry: &str) {
    let stderr = text(&output.stderr);
    assert!(!output.status.success(), "exit {:?}", output.status);
    assert!(
        stderr.contains(&format!("output folder {}", folder.display()))
            && stderr.contains(entry)
            && stderr.contains("pass --overwrite to write into it anyway"),
        "stderr should name the folder, the entry and --overwrite: {stderr:?}"
    );
}

/// The sorted entry names of `folder`.
fn names(folder: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(folder)
        .unwrap_or_else(|e| panic!("{}: {e}", folder.display()))
        .map(|entry| entry.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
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
        overwrite: false,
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
        overwrite: false,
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
        overwrite: false,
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

/// `--out DIR` deleted `DIR/frames/` recursively: a user's `frames/notes.txt` was lost.
#[test]
fn a_users_file_in_frames_makes_a_rerun_refuse_and_survives_overwrite() {
    let dir = tempfile::tempdir().unwrap();
    let scene = write_scene(dir.path(), "column.toml", COLUMN);
    let out = dir.path().join("run");
    assert_success(&simulate(&scene, &out, &["--frames", "2"]));
    let notes = out.join("frames/notes.txt");
    std::fs::write(&notes, "my notes").unwrap();

    let refused = simulate(&scene, &out, &["--frames", "2"]);
    assert_refused(&refused, &out.join("frames"), "notes.txt");
    assert!(
        out.join("summary.csv").is_file(),
        "a refused run removes nothing of the previous one"
    );

    assert_success(&simulate(&scene, &out, &["--frames", "1", "--overwrite"]));
    assert_eq!(
        std::fs::read_to_string(&notes).unwrap(),
        "my notes",
        "--overwrite keeps the user's file"
    );
    assert_eq!(
        names(&out.join("frames")),
        [
            "frame.pvd",
            "frame_00000.vtk",
            "frame_00001.vtk",
            "notes.txt"
        ],
        "the old run's frame_00002.vtk is replaced, the user's file kept"
    );
}

/// `--out /` wrote `/frames`, `/final.csv` and `/summary.csv`: a folder that holds anything
/// else is refused before anything is written into it. (Tested on a folder of its own, not
/// on `/`.)
#[test]
fn an_output_folder_with_foreign_files_is_refused_and_left_untouched() {
    let dir = tempfile::tempdir().unwrap();
    let scene = write_scene(dir.path(), "column.toml", COLUMN);
    let out = dir.path().join("home");
    std::fs::create_dir(&out).unwrap();
    std::fs::write(out.join("thesis.tex"), "text").unwrap();
    std::fs::write(out.join("final.csv"), "not mine to keep").unwrap();
    let output = simulate(&scene, &out, &[]);
    assert_refused(&output, &out, "thesis.tex");
    assert_eq!(
        names(&out),
        ["final.csv", "thesis.tex"],
        "nothing written or removed"
    );
}

/// The control of the two above: the command's own previous output is not foreign, and a
/// rerun with fewer frames leaves none of the old ones.
#[test]
fn a_rerun_into_its_own_output_needs_no_overwrite_and_leaves_no_old_frame() {
    let dir = tempfile::tempdir().unwrap();
    let scene = write_scene(dir.path(), "column.toml", COLUMN);
    let out = dir.path().join("run");
    assert_success(&simulate(&scene, &out, &["--frames", "3"]));
    assert_eq!(
        names(&out.join("frames")).len(),
        5,
        "control: 4 frames + .pvd"
    );
    assert_success(&simulate(&scene, &out, &["--frames", "1"]));
    assert_eq!(names(&out), ["final.csv", "frames", "summary.csv"]);
    assert_eq!(
        names(&out.join("frames")),
        ["frame.pvd", "frame_00000.vtk", "frame_00001.vtk"]
    );
    assert_eq!(pvd_entries(&out.join("frames/frame.pvd")).len(), 2);
}

/// Runs the column into a folder, makes `blocked` (a path in it) impossible to remove by
/// replacing it with a non-empty folder of that name (tests run as root, so permissions stop
/// nothing), reruns, and checks that the clean-up stopped there with an error naming it,
/// after removing `gone` and before touching `kept`.
fn clean_up_blocked_at(blocked: &str, gone: &[&str], kept: &[&str]) {
    let dir = tempfile::tempdir().unwrap();
    let scene = Scene::from_toml_str(COLUMN).unwrap();
    let output = RunOutput {
        folder: dir.path().join("run"),
        frames: Some(3),
        overwrite: false,
    };
    run_scene(&scene, &output, &Progress::hidden()).unwrap();
    for name in gone.iter().chain(kept) {
        let path = output.folder.join(name);
        assert!(path.is_file(), "control: the first run wrote {path:?}");
    }
    let blocker = output.folder.join(blocked);
    std::fs::remove_file(&blocker).unwrap();
    std::fs::create_dir(&blocker).unwrap();
    std::fs::write(blocker.join("keep.txt"), "x").unwrap();

    let error = run_scene(&scene, &output, &Progress::hidden()).unwrap_err();
    assert!(
        matches!(&error, SimulateError::Folder(RunFolderError::Remove { path, .. }) if path == &blocker),
        "{error:?}"
    );
    assert!(
        error.to_string().contains(&blocker.display().to_string()),
        "the error names the path: {error}"
    );
    for name in gone {
        let path = output.folder.join(name);
        assert!(
            !path.exists(),
            "{path:?} of the old run survived the clean-up"
        );
    }
    for name in kept {
        let path = output.folder.join(name);
        assert!(path.is_file(), "{path:?} removed before {blocked}");
    }
    assert!(
        blocker.join("keep.txt").is_file(),
        "a folder is never removed"
    );
}

/// A kill during a rerun's clean-up left a frame.pvd that listed deleted frames, and the
/// previous run's final.csv and summary.csv: every listing goes before the first frame.
#[test]
fn a_clean_up_stopped_at_a_frame_leaves_no_listing_of_the_old_run() {
    clean_up_blocked_at(
        "frames/frame_00001.vtk",
        &[
            "summary.csv",
            "final.csv",
            "frames/frame.pvd",
            "frames/frame_00000.vtk",
        ],
        &["frames/frame_00002.vtk", "frames/frame_00003.vtk"],
    );
}

/// summary.csv, which says a run completed, goes before final.csv (name order would put it
/// after), and the frames stay listed until final.csv is gone.
#[test]
fn a_clean_up_stopped_at_the_final_state_leaves_no_summary() {
    clean_up_blocked_at(
        "final.csv",
        &["summary.csv"],
        &["frames/frame.pvd", "frames/frame_00000.vtk"],
    );
}

/// Temporaries were named `.frame_00017.vtk.22063.tmp.vtk`, which readers take for frames;
/// now `NAME.tmp`, and a killed run's are removed by the next run (they are not foreign).
#[test]
fn stale_temporaries_are_removed_and_a_run_leaves_none() {
    let dir = tempfile::tempdir().unwrap();
    let scene = write_scene(dir.path(), "column.toml", COLUMN);
    let out = dir.path().join("run");
    std::fs::create_dir_all(out.join("frames")).unwrap();
    let stale = [
        "frames/frame_00007.vtk.tmp",
        "frames/frame.pvd.tmp",
        "final.csv.tmp",
        "summary.csv.tmp",
        // the writability probe, left by a kill in the instant between its create and remove
        ".write-probe.tmp",
        "frames/.write-probe.tmp",
    ];
    for name in stale {
        std::fs::write(out.join(name), "").unwrap();
    }
    assert_success(&simulate(&scene, &out, &["--frames", "2"]));
    assert_eq!(names(&out), ["final.csv", "frames", "summary.csv"]);
    assert_eq!(
        names(&out.join("frames")),
        [
            "frame.pvd",
            "frame_00000.vtk",
            "frame_00001.vtk",
            "frame_00002.vtk"
        ]
    );
}

/// `--frames 0` silently became 1.
#[test]
fn frames_zero_exits_non_zero_and_says_what_to_use() {
    let dir = tempfile::tempdir().unwrap();
    let scene = write_scene(dir.path(), "column.toml", COLUMN);
    let out = dir.path().join("run");
    let output = simulate(&scene, &out, &["--frames", "0"]);
    let stderr = text(&output.stderr);
    assert!(!output.status.success(), "exit {:?}", output.status);
    assert!(
        stderr.contains("--frames") && stderr.contains("at least 1"),
        "stderr should name --frames and what to use: {stderr:?}"
    );
    assert!(!out.exists(), "nothing written");
    // The control: 1 is the smallest count and is accepted.
    assert_success(&simulate(&scene, &out, &["--frames", "1"]));
    assert_eq!(pvd_entries(&out.join("frames/frame.pvd")).len(), 2);
}
