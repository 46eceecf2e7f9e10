//! `sph-verify simulate SCENE.toml`: the compiled binary on tiny scenes (frames, final state,
//! summary, exit codes and messages), and `run_scene` called directly.

use sph_core::{DensityFormulation, Scene, StepError, TimeStep};
use sph_verify::progress::Progress;
use sph_verify::run_folder::RunFolderError;
use sph_verify::simulate::{RunOutput, SimulateError, run_scene};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// A 2D column of 10 x 10 particles, 0.01 s (about 25 adaptive steps).
pub(super) const COLUMN: &str = r#"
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

pub(super) const END_TIME: f64 = 0.01;

/// Time between the probe samples of [`with_probes`].
const PROBE_INTERVAL: f64 = 0.002;

/// `COLUMN` with continuity density (which starts hydrostatic, so that the probes read water
/// at rest from the first sample) and three probes: in the water, on the left wall's face, and
/// in the air above the water (0.125 m is the tank's top, 0.03 m above the top particle row,
/// more than h).
pub(super) fn with_probes() -> String {
    COLUMN
        .replace(
            "frames = 5\n",
            &format!("frames = 5\nprobe_interval = {PROBE_INTERVAL}\n"),
        )
        .replace(
            "kernel_set = \"muller\"\n",
            "kernel_set = \"muller\"\ndensity = \"continuity\"\n",
        )
        + r#"
[[probes]]
name = "water"
position = [0.05, 0.05]
[[probes]]
name = "wall"
position = [0.0, 0.05]
[[probes]]
name = "air"
position = [0.05, 0.125]
"#
}

/// The rows of `probes.csv`, checking its header: (time, probe, pressure, kernel_sum, wet).
pub(super) fn probe_rows(path: &Path) -> Vec<(f64, String, f64, f64, bool)> {
    let mut reader =
        csv::Reader::from_path(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert_eq!(
        reader.headers().unwrap().iter().collect::<Vec<_>>(),
        [
            "time",
            "probe",
            "x",
            "y",
            "pressure",
            "vx",
            "vy",
            "kernel_sum",
            "wet"
        ],
        "probes.csv columns"
    );
    reader
        .records()
        .map(|record| {
            let r = record.unwrap();
            let number = |k: usize| -> f64 { r[k].parse().unwrap() };
            for k in [0, 2, 3, 4, 5, 6, 7] {
                assert!(number(k).is_finite(), "column {k} of {r:?}");
            }
            (
                number(0),
                r[1].to_owned(),
                number(4),
                number(7),
                r[8].parse().unwrap(),
            )
        })
        .collect()
}

pub(super) fn sph_verify(args: &[&std::ffi::OsStr]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_sph-verify"))
        .args(args)
        .output()
        .expect("the sph-verify binary runs")
}

pub(super) fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

/// `sph-verify simulate SCENE --out OUT ARGS...`.
pub(super) fn simulate(scene: &Path, out: &Path, args: &[&str]) -> Output {
    let mut all = vec![
        "simulate".as_ref(),
        scene.as_os_str(),
        "--out".as_ref(),
        out.as_os_str(),
    ];
    all.extend(args.iter().map(std::ffi::OsStr::new));
    sph_verify(&all)
}

pub(super) fn assert_success(output: &Output) {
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
pub(super) fn assert_refused(output: &Output, folder: &Path, entry: &str) {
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
pub(super) fn names(folder: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(folder)
        .unwrap_or_else(|e| panic!("{}: {e}", folder.display()))
        .map(|entry| entry.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

pub(super) fn write_scene(dir: &Path, name: &str, contents: &str) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, contents).unwrap();
    path
}

/// The (time, file) entries of a .pvd collection.
pub(super) fn pvd_entries(pvd: &Path) -> Vec<(f64, String)> {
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

/// The value of column `name` in the single data row of the summary.csv `path`.
pub(super) fn summary_field(path: &Path, name: &str) -> String {
    let mut reader =
        csv::Reader::from_path(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let headers = reader.headers().unwrap().clone();
    let rows: Vec<csv::StringRecord> = reader.records().map(|r| r.unwrap()).collect();
    assert_eq!(rows.len(), 1, "rows of {}", path.display());
    let k = headers
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no column {name} in {headers:?}"));
    rows[0][k].to_owned()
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

/// A run into `dir/run` with the scene's frames, into a fresh folder.
fn default_output(dir: &Path) -> RunOutput {
    RunOutput {
        folder: dir.join("run"),
        frames: None,
        overwrite: false,
    }
}

#[test]
fn run_scene_returns_the_summary_it_writes() {
    let dir = tempfile::tempdir().unwrap();
    let scene = Scene::from_toml_str(COLUMN).unwrap();
    let output = default_output(dir.path());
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
    let summary_csv = output.folder.join("summary.csv");
    assert_eq!(summary_field(&summary_csv, "outcome"), "failed");
    assert_eq!(summary_field(&summary_csv, "error"), message);
    assert!(
        !output.folder.join("final.csv").exists(),
        "final.csv written after a blow-up"
    );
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
    assert!(
        !output.folder.join("final.csv").exists(),
        "final.csv of the earlier run is still there after the failed run"
    );
    let summary_csv = output.folder.join("summary.csv");
    assert_eq!(
        summary_field(&summary_csv, "outcome"),
        "failed",
        "summary.csv is the failed run's, not the earlier one's"
    );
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
    assert_refused(&refused, &out, "frames/notes.txt");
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
    let output = simulate(&scene, &out, &[]);
    assert_refused(&output, &out, "thesis.tex");
    assert_eq!(names(&out), ["thesis.tex"], "nothing written or removed");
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
    assert_eq!(
        names(&out),
        ["final.csv", "frames", "sph-run.manifest", "summary.csv"]
    );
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
fn clean_up_blocked_at(scene: &str, blocked: &str, gone: &[&str], kept: &[&str]) {
    let dir = tempfile::tempdir().unwrap();
    let scene = Scene::from_toml_str(scene).unwrap();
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
        COLUMN,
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
        COLUMN,
        "final.csv",
        &["summary.csv"],
        &["frames/frame.pvd", "frames/frame_00000.vtk"],
    );
}

/// Temporaries were named `.frame_00017.vtk.22063.tmp.vtk`, which readers take for frames;
/// now `NAME.TAG.tmp`. A killed run's temporaries carry its manifest's tag, so the next run
/// removes them; files that merely end in `.tmp` are not ours (the control: they are foreign,
/// refused, and kept).
#[test]
fn a_killed_runs_temporaries_are_removed_and_a_run_leaves_none() {
    let dir = tempfile::tempdir().unwrap();
    let scene = write_scene(dir.path(), "column.toml", COLUMN);
    let out = dir.path().join("run");
    assert_success(&simulate(&scene, &out, &["--frames", "2"]));
    let manifest = std::fs::read_to_string(out.join("sph-run.manifest")).unwrap();
    let tag = manifest
        .lines()
        .find_map(|line| line.strip_prefix("tag "))
        .expect("the manifest names its temporaries' tag");
    // What a kill in the middle of writes would leave.
    let stale = [
        format!("frames/frame_00001.vtk.{tag}.tmp"),
        format!("frames/frame.pvd.{tag}.tmp"),
        format!("summary.csv.{tag}.tmp"),
        format!(".write-probe.{tag}.tmp"),
    ];
    for name in &stale {
        std::fs::write(out.join(name), "").unwrap();
    }
    assert_success(&simulate(&scene, &out, &["--frames", "2"]));
    assert_eq!(
        names(&out),
        ["final.csv", "frames", "sph-run.manifest", "summary.csv"]
    );
    assert_eq!(
        names(&out.join("frames")),
        [
            "frame.pvd",
            "frame_00000.vtk",
            "frame_00001.vtk",
            "frame_00002.vtk"
        ]
    );
    // The control: a user's `summary.csv.tmp` is no temporary of ours.
    std::fs::write(out.join("summary.csv.tmp"), "mine").unwrap();
    let refused = simulate(&scene, &out, &["--frames", "2"]);
    assert_refused(&refused, &out, "summary.csv.tmp");
    assert_success(&simulate(&scene, &out, &["--frames", "2", "--overwrite"]));
    assert_eq!(
        std::fs::read_to_string(out.join("summary.csv.tmp")).unwrap(),
        "mine"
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

/// probes.csv: every probe at t = 0 and at the first step at or after each multiple of the
/// interval, complete rows, the water probe wet, the air probe dry; the summary counts the
/// probes; final.csv carries the stable ids, in cell order after the run's re-sorts.
#[test]
fn simulate_writes_the_probe_time_series_and_stable_ids() {
    let dir = tempfile::tempdir().unwrap();
    let scene = write_scene(dir.path(), "column.toml", &with_probes());
    let out = dir.path().join("run");
    assert_success(&simulate(&scene, &out, &[]));
    let rows = probe_rows(&out.join("probes.csv"));
    let names = ["water", "wall", "air"];
    // 0, 0.002, ..., 0.01: the adaptive step (at most 1e-3) never skips a multiple.
    let times = (END_TIME / PROBE_INTERVAL).round() as usize + 1;
    assert_eq!(rows.len(), times * names.len(), "rows: {rows:?}");
    let max_dt = 1e-3;
    for (k, chunk) in rows.chunks(names.len()).enumerate() {
        let due = k as f64 * PROBE_INTERVAL;
        let time = chunk[0].0;
        assert!(
            time >= due * (1.0 - 1e-12) && time < due + max_dt,
            "sample {k} at {time} s, due at {due} s (steps of at most {max_dt} s)"
        );
        let (water, wall, air) = (&chunk[0], &chunk[1], &chunk[2]);
        assert!(chunk.iter().all(|row| row.0 == time), "{chunk:?}");
        assert_eq!(
            chunk.iter().map(|row| row.1.as_str()).collect::<Vec<_>>(),
            names
        );
        // rho0 g (H - y) = 490.5 Pa at y = 0.05 m. A Shepard probe is a weighted mean of the
        // particles within h, so within rho0 g h = 196 Pa of it while the particles keep their
        // hydrostatic start (sph-core's probe tests bound this precisely).
        for probe in [water, wall] {
            assert!(
                probe.4 && (probe.2 - 490.5).abs() < 196.2,
                "{probe:?} at sample {k}"
            );
        }
        assert_eq!((air.2, air.4), (0.0, false), "dry: {air:?}");
        assert!(
            (0.3..0.7).contains(&wall.3),
            "half the wall probe's support is wall: {wall:?}"
        );
    }
    let row = summary(&out.join("summary.csv"));
    let mut reader = csv::Reader::from_path(out.join("summary.csv")).unwrap();
    let headers = reader.headers().unwrap().clone();
    let record = reader.records().next().unwrap().unwrap();
    let probes = headers
        .iter()
        .position(|h| h == "probes")
        .expect("a probes column");
    assert_eq!(&record[probes], "3", "summary: {row:?}");

    let mut reader = csv::Reader::from_path(out.join("final.csv")).unwrap();
    let ids: Vec<usize> = reader
        .records()
        .map(|r| r.unwrap()[0].parse().unwrap())
        .collect();
    let mut sorted = ids.clone();
    sorted.sort_unstable();
    assert_eq!(
        sorted,
        (0..ids.len()).collect::<Vec<_>>(),
        "ids: a permutation"
    );
    assert_ne!(
        ids, sorted,
        "control: the rows are in cell order, not creation order"
    );
}

/// A run that blows up leaves a probes.csv of complete rows, up to its last frame.
#[test]
fn a_blow_up_leaves_complete_probe_rows_up_to_the_last_frame() {
    let dir = tempfile::tempdir().unwrap();
    let mut scene = Scene::from_toml_str(&with_probes()).unwrap();
    // Summation density at 3 x the CFL bound 0.2 h/c: some 70 steps, then a blow-up.
    scene.params.density = DensityFormulation::Summation;
    let dt = 3.0 * 0.2 * 0.02 / 10.0;
    scene.params.time_step = TimeStep::Fixed {
        dt,
        allow_unstable: true,
    };
    scene.end_time = 100.0 * dt;
    scene.probe_interval = Some(dt);
    let output = RunOutput {
        folder: dir.path().join("run"),
        frames: Some(100),
        overwrite: false,
    };
    let error = run_scene(&scene, &output, &Progress::hidden()).unwrap_err();
    assert!(
        matches!(error, SimulateError::Step(StepError::BlowUp { .. })),
        "{error:?}"
    );
    let frames = pvd_entries(&output.folder.join("frames/frame.pvd"));
    let last_frame = frames.last().unwrap().0;
    let rows = probe_rows(&output.folder.join("probes.csv"));
    assert_eq!(rows.len() % 3, 0, "whole sampling times only");
    let last_sample = rows.last().unwrap().0;
    assert_eq!(
        last_sample,
        last_frame,
        "samples up to the last frame ({} frames)",
        frames.len()
    );
    assert!(
        frames.len() > 1,
        "control: the run wrote frames before it blew up"
    );
}

/// probes.csv is the command's own: a rerun of a scene without probes removes it, and a clean-up
/// stopped at it has removed the summary and the final state but kept the frame listing.
#[test]
fn probes_csv_is_removed_by_a_rerun_and_in_listing_order() {
    let dir = tempfile::tempdir().unwrap();
    let with = write_scene(dir.path(), "with.toml", &with_probes());
    let without = write_scene(dir.path(), "without.toml", COLUMN);
    let out = dir.path().join("run");
    assert_success(&simulate(&with, &out, &["--frames", "1"]));
    assert_eq!(
        names(&out),
        [
            "final.csv",
            "frames",
            "probes.csv",
            "sph-run.manifest",
            "summary.csv"
        ]
    );
    assert_success(&simulate(&without, &out, &["--frames", "1"]));
    assert_eq!(
        names(&out),
        ["final.csv", "frames", "sph-run.manifest", "summary.csv"]
    );

    clean_up_blocked_at(
        &with_probes(),
        "probes.csv",
        &["summary.csv", "final.csv"],
        &["frames/frame.pvd", "frames/frame_00000.vtk"],
    );
}

#[test]
fn a_relax_table_runs_before_t_zero_and_is_reported() {
    let dir = tempfile::tempdir().unwrap();
    let run = |text: &str, name: &str| {
        let scene = Scene::from_toml_str(text).unwrap();
        let output = RunOutput {
            folder: dir.path().join(name),
            frames: None,
            overwrite: false,
        };
        let s = run_scene(&scene, &output, &Progress::hidden()).unwrap();
        let header = std::fs::read_to_string(output.folder.join("summary.csv")).unwrap();
        assert!(
            header.starts_with("dim,") && header.contains("relax_steps"),
            "{header}"
        );
        (s, pvd_entries(&output.folder.join("frames/frame.pvd")))
    };
    // 0.05 s of relaxation (five times the run), then the run proper from t = 0 to 0.01 s.
    let (relaxed, frames) = run(&format!("{COLUMN}\n[relax]\ntime = 0.05\n"), "relaxed");
    assert!(
        relaxed.relax_steps > 0 && relaxed.relax_time >= 0.05,
        "{relaxed:?}"
    );
    assert!(relaxed.relax_kinetic_ratio > 0.0 && relaxed.relax_kinetic_ratio < 1.0);
    assert!(relaxed.sim_time >= END_TIME && relaxed.sim_time < END_TIME + 1e-3);
    assert_eq!(frames.first().map(|f| f.0), Some(0.0));
    // Control: without the table nothing is relaxed, and the run proper takes as many steps.
    let (plain, _) = run(COLUMN, "plain");
    assert_eq!((plain.relax_steps, plain.relax_time), (0, 0.0));
    assert!(
        plain.steps.abs_diff(relaxed.steps) <= 2,
        "{} {}",
        plain.steps,
        relaxed.steps
    );
}

/// The progress line of a run shows its simulated time against the end time, the last dt and
/// the step, and the bar ends full. (The line used to show the estimated size and step count
/// only, which fails the first assertion.)
#[test]
fn the_progress_line_shows_the_simulated_time_dt_and_step() {
    let dir = tempfile::tempdir().unwrap();
    let scene = Scene::from_toml_str(COLUMN).unwrap();
    let output = default_output(dir.path());
    let progress = Progress::bar("test");
    let s = run_scene(&scene, &output, &progress).unwrap();
    let (line, position, length) = progress.state().unwrap();
    let end = format!("t = {:.4} of {:.4} s", s.sim_time, scene.end_time);
    assert!(line.starts_with(&end), "{line:?} should start with {end:?}");
    assert!(
        line.contains(" dt ") && line.contains(&format!("step {}", s.steps)),
        "{line:?}"
    );
    assert_eq!(position, length, "the bar ends full");
}
