//! The defects an outside test found in `simulate` and `advise` as a new and as a hostile user
//! (issue "Reliability II"): each test is the reproducer, failing before its fix, with the
//! control that shows the rule is not simply "refuse everything".

use super::simulate::{
    COLUMN, assert_refused, assert_success, names, pvd_entries, simulate, sph_verify,
    summary_field, text, with_probes, write_scene,
};
use std::os::unix::fs::symlink;
use std::path::Path;

/// D1: `DIR/frames` as a link to a user's folder made simulate delete `frame_00007.vtk`
/// there and overwrite `frame.pvd` (`is_dir()` follows the link). Now the link collides
/// with the run's `frames/` and the run is refused, with or without `--overwrite`.
#[test]
fn a_frames_link_is_refused_and_its_target_untouched() {
    let dir = tempfile::tempdir().unwrap();
    let scene = write_scene(dir.path(), "column.toml", COLUMN);
    let user = dir.path().join("userframes");
    std::fs::create_dir(&user).unwrap();
    std::fs::write(user.join("frame_00007.vtk"), "U").unwrap();
    std::fs::write(user.join("frame.pvd"), "U").unwrap();
    let out = dir.path().join("o");
    std::fs::create_dir(&out).unwrap();
    symlink(&user, out.join("frames")).unwrap();
    for args in [&[][..], &["--overwrite"][..]] {
        let output = simulate(&scene, &out, args);
        let stderr = text(&output.stderr);
        assert_eq!(output.status.code(), Some(1), "{args:?}: {stderr}");
        assert!(
            stderr.contains("\"frames\"") && stderr.contains("would write but did not write"),
            "{args:?}: {stderr}"
        );
        assert_eq!(names(&user), ["frame.pvd", "frame_00007.vtk"]);
        for name in ["frame.pvd", "frame_00007.vtk"] {
            assert_eq!(std::fs::read_to_string(user.join(name)).unwrap(), "U");
        }
    }
    // The control: the same folder with a real frames/ of the command's own is run into.
    std::fs::remove_file(out.join("frames")).unwrap();
    assert_success(&simulate(&scene, &out, &["--frames", "1"]));
    assert_success(&simulate(&scene, &out, &["--frames", "1"]));
}

/// D1, the race: a `frames/` the command created and a later run finds replaced by a link
/// (after the check, before the writes) is refused too: the manifest says `frames` is ours
/// only while it is a folder.
#[test]
fn a_listed_frames_folder_replaced_by_a_link_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let scene = write_scene(dir.path(), "column.toml", COLUMN);
    let out = dir.path().join("o");
    assert_success(&simulate(&scene, &out, &["--frames", "1"]));
    let user = dir.path().join("userframes");
    std::fs::create_dir(&user).unwrap();
    std::fs::write(user.join("frame_00000.vtk"), "U").unwrap();
    std::fs::remove_dir_all(out.join("frames")).unwrap();
    symlink(&user, out.join("frames")).unwrap();
    let output = simulate(&scene, &out, &["--frames", "1", "--overwrite"]);
    assert_eq!(output.status.code(), Some(1), "{}", text(&output.stderr));
    assert_eq!(
        std::fs::read_to_string(user.join("frame_00000.vtk")).unwrap(),
        "U"
    );
}

/// D2: a user's `summary.csv` and `probes.csv.tmp` were deleted by a run into a folder that
/// held no earlier run (files judged by name). Now a file with a name the run writes that
/// no manifest lists is a collision: refused, named, kept.
#[test]
fn a_users_files_named_like_outputs_are_refused_and_kept() {
    let dir = tempfile::tempdir().unwrap();
    let scene = write_scene(dir.path(), "column.toml", COLUMN);
    let out = dir.path().join("o9");
    std::fs::create_dir(&out).unwrap();
    std::fs::write(out.join("summary.csv"), "mine").unwrap();
    std::fs::write(out.join("probes.csv.tmp"), "thesis").unwrap();
    let output = simulate(&scene, &out, &[]);
    let stderr = text(&output.stderr);
    assert_eq!(output.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("\"summary.csv\""), "{stderr}");
    assert_eq!(names(&out), ["probes.csv.tmp", "summary.csv"]);
    assert_eq!(
        std::fs::read_to_string(out.join("summary.csv")).unwrap(),
        "mine"
    );
    // A foreign file that collides with nothing: --overwrite writes beside it.
    std::fs::remove_file(out.join("summary.csv")).unwrap();
    assert_refused(&simulate(&scene, &out, &[]), &out, "probes.csv.tmp");
    assert_success(&simulate(&scene, &out, &["--overwrite"]));
    assert_eq!(
        std::fs::read_to_string(out.join("probes.csv.tmp")).unwrap(),
        "thesis"
    );
}

/// D2: `--overwrite` replaced a user's `final.csv` beside their `report.txt`. It keeps
/// others' files and refuses to replace a colliding one.
#[test]
fn overwrite_never_replaces_a_file_the_command_did_not_write() {
    let dir = tempfile::tempdir().unwrap();
    let scene = write_scene(dir.path(), "column.toml", COLUMN);
    let out = dir.path().join("o10");
    std::fs::create_dir(&out).unwrap();
    std::fs::write(out.join("report.txt"), "x").unwrap();
    std::fs::write(out.join("final.csv"), "mine").unwrap();
    let output = simulate(&scene, &out, &["--overwrite"]);
    let stderr = text(&output.stderr);
    assert_eq!(output.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("\"final.csv\""), "{stderr}");
    assert_eq!(
        std::fs::read_to_string(out.join("final.csv")).unwrap(),
        "mine"
    );
    assert_eq!(names(&out), ["final.csv", "report.txt"], "nothing written");
}

/// D2: a rerun replaces exactly what the manifest lists: a user's file dropped into the
/// run's own folder later is foreign (and kept with --overwrite), and the run's own files
/// are replaced without --overwrite.
#[test]
fn a_rerun_replaces_what_its_manifest_lists_and_nothing_else() {
    let dir = tempfile::tempdir().unwrap();
    let scene = write_scene(dir.path(), "column.toml", &with_probes());
    let out = dir.path().join("run");
    assert_success(&simulate(&scene, &out, &["--frames", "2"]));
    let manifest = std::fs::read_to_string(out.join("sph-run.manifest")).unwrap();
    for entry in [
        "folder frames",
        "file summary.csv",
        "file final.csv",
        "file probes.csv",
        "file frames/frame.pvd",
        "file frames/frame_00000.vtk",
        "file frames/frame_00002.vtk",
    ] {
        assert!(manifest.lines().any(|l| l == entry), "{entry}: {manifest}");
    }
    assert!(
        !manifest.contains("frame_00003.vtk"),
        "only the frames the run may write: {manifest}"
    );
    assert_success(&simulate(&scene, &out, &["--frames", "2"]));
    std::fs::write(out.join("notes.md"), "mine").unwrap();
    assert_refused(
        &simulate(&scene, &out, &["--frames", "2"]),
        &out,
        "notes.md",
    );
    assert_success(&simulate(&scene, &out, &["--frames", "2", "--overwrite"]));
    assert_eq!(
        std::fs::read_to_string(out.join("notes.md")).unwrap(),
        "mine"
    );
}

/// A manifest that lists paths outside the folder is not obeyed: the run stops, naming it,
/// and the file outside is kept.
#[test]
fn a_forged_manifest_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let scene = write_scene(dir.path(), "column.toml", COLUMN);
    let out = dir.path().join("run");
    assert_success(&simulate(&scene, &out, &["--frames", "1"]));
    let outside = dir.path().join("thesis.tex");
    std::fs::write(&outside, "text").unwrap();
    let manifest = out.join("sph-run.manifest");
    let mut text_of = std::fs::read_to_string(&manifest).unwrap();
    text_of.push_str("file ../thesis.tex\n");
    std::fs::write(&manifest, text_of).unwrap();
    let output = simulate(&scene, &out, &["--frames", "1"]);
    let stderr = text(&output.stderr);
    assert_eq!(output.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("sph-run.manifest") && stderr.contains("not a manifest"),
        "{stderr}"
    );
    assert_eq!(std::fs::read_to_string(&outside).unwrap(), "text");
}

/// The smaller one: a dangling link as DIR said "cannot create o6/frames: File exists".
#[test]
fn a_dangling_link_as_the_output_folder_is_named_as_such() {
    let dir = tempfile::tempdir().unwrap();
    let scene = write_scene(dir.path(), "column.toml", COLUMN);
    let out = dir.path().join("o6");
    symlink(dir.path().join("gone"), &out).unwrap();
    let output = simulate(&scene, &out, &[]);
    let stderr = text(&output.stderr);
    assert_eq!(output.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("is a link to") && stderr.contains("which does not exist"),
        "{stderr}"
    );
    // The control: a link to an existing folder is the folder (the user named it).
    std::fs::create_dir(dir.path().join("gone")).unwrap();
    assert_success(&simulate(&scene, &out, &["--frames", "1"]));
}

/// D3: `advise --write FILE` replaced an existing FILE silently, consumed a user's
/// `FILE.tmp`, and wrote through a `FILE.tmp` link onto its target.
#[test]
fn advise_write_refuses_an_existing_file_and_never_writes_through_a_link() {
    let dir = tempfile::tempdir().unwrap();
    let advise = |file: &Path, extra: &[&str]| {
        let mut args = vec![
            "advise".as_ref(),
            "--volume".as_ref(),
            "1".as_ref(),
            "--particles".as_ref(),
            "2000".as_ref(),
            "--no-calibrate".as_ref(),
            "--write".as_ref(),
            file.as_os_str(),
        ];
        args.extend(extra.iter().map(std::ffi::OsStr::new));
        sph_verify(&args)
    };
    let precious = dir.path().join("t");
    std::fs::write(&precious, "precious").unwrap();
    let scene = dir.path().join("s3.toml");
    symlink(&precious, dir.path().join("s3.toml.tmp")).unwrap();
    std::fs::write(dir.path().join("s3.toml.tmp.bak"), "mine").unwrap();
    let first = advise(&scene, &[]);
    assert_success(&first);
    assert_eq!(std::fs::read_to_string(&precious).unwrap(), "precious");
    assert!(
        std::fs::symlink_metadata(dir.path().join("s3.toml.tmp"))
            .unwrap()
            .is_symlink(),
        "the user's FILE.tmp is not consumed"
    );
    let written = std::fs::read_to_string(&scene).unwrap();
    assert!(written.contains("dim = 2"), "{written}");

    std::fs::write(&scene, "my edits").unwrap();
    let again = advise(&scene, &[]);
    let stderr = text(&again.stderr);
    assert_eq!(again.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("s3.toml exists") && stderr.contains("--overwrite"),
        "{stderr}"
    );
    assert_eq!(std::fs::read_to_string(&scene).unwrap(), "my edits");
    // The control: --overwrite replaces it.
    assert_success(&advise(&scene, &["--overwrite"]));
    assert_eq!(std::fs::read_to_string(&scene).unwrap(), written);
    assert_eq!(std::fs::read_to_string(&precious).unwrap(), "precious");
}

/// D8: with RUST_BACKTRACE=1 every user error printed a stack backtrace and its cause twice.
#[test]
fn errors_print_once_without_a_backtrace_and_exit_1_or_2() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("nosuch.toml");
    let output = std::process::Command::new(env!("CARGO_BIN_EXE_sph-verify"))
        .args(["simulate".as_ref(), missing.as_os_str()])
        .env("RUST_BACKTRACE", "1")
        .output()
        .unwrap();
    let stderr = text(&output.stderr);
    assert_eq!(output.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.starts_with("error: cannot read scene file"),
        "{stderr}"
    );
    assert!(
        !stderr.contains("backtrace") && !stderr.contains("Backtrace"),
        "{stderr}"
    );
    assert_eq!(
        stderr.matches("No such file or directory").count(),
        1,
        "the cause once: {stderr}"
    );
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    // A usage error is clap's, exit 2; --help exits 0.
    let usage = sph_verify(&["simulate".as_ref(), "--frames".as_ref(), "many".as_ref()]);
    assert_eq!(usage.status.code(), Some(2), "{}", text(&usage.stderr));
    let help = sph_verify(&["simulate".as_ref(), "--help".as_ref()]);
    assert_eq!(help.status.code(), Some(0));
}

/// The smaller ones: a scene file that is not UTF-8 names its line; raw bytes (a NUL) are not
/// echoed; `/dev/zero` is refused after 64 MB instead of reading until memory runs out.
#[test]
fn unreadable_scene_bytes_are_named_not_echoed() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let latin1 = dir.path().join("latin1.toml");
    std::fs::write(&latin1, b"dim = 2\n# caf\xe9\n").unwrap();
    let output = simulate(&latin1, &out, &[]);
    let stderr = text(&output.stderr);
    assert_eq!(output.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("line 2 is not valid UTF-8"), "{stderr}");

    let nul = dir.path().join("nul.toml");
    std::fs::write(&nul, b"dim = \"2\x00\"\n").unwrap();
    let output = simulate(&nul, &out, &[]);
    assert_eq!(output.status.code(), Some(1));
    assert!(
        !output.stderr.contains(&0u8),
        "a NUL reached the terminal: {:?}",
        text(&output.stderr)
    );

    let output = simulate(Path::new("/dev/zero"), &out, &[]);
    let stderr = text(&output.stderr);
    assert_eq!(output.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("longer than 64 MB"), "{stderr}");
}

/// D10: `sound_speed = 3`, below the fall speed 3.43 m/s, ran silently at 19.6 % density
/// error; `spacing = 0.07` silently built a smaller column of 32 particles. Each warning is
/// printed and written to summary.csv; the control scene gets none.
#[test]
fn scenes_known_to_be_wrong_get_a_warning_on_stderr_and_in_the_summary() {
    let dir = tempfile::tempdir().unwrap();
    // COLUMN is 0.1 m high: sqrt(2 g H) = 1.40 m/s; c = 10 m/s is below 10 times that.
    let cases = [
        (
            COLUMN.replace("sound_speed = 10.0", "sound_speed = 1.0"),
            "supersonic",
        ),
        (COLUMN.to_owned(), "below 10 times the flow speed"),
        (
            COLUMN
                .replace("sound_speed = 10.0", "sound_speed = 20.0")
                .replace("width = [0.1]", "width = [0.097]"),
            "its lattice holds only",
        ),
        (
            COLUMN
                .replace("sound_speed = 10.0", "sound_speed = 20.0")
                .replace("height = 0.1", "height = 0.08"),
            "only 8 particles across",
        ),
    ];
    for (k, (scene_text, expected)) in cases.iter().enumerate() {
        let scene = write_scene(dir.path(), &format!("warned{k}.toml"), scene_text);
        let out = dir.path().join(format!("warned{k}"));
        let output = simulate(&scene, &out, &["--frames", "1"]);
        let stderr = text(&output.stderr);
        assert!(
            stderr.contains("warning: ") && stderr.contains(expected),
            "{expected}: {stderr}"
        );
        let warnings = summary_field(&out.join("summary.csv"), "warnings");
        assert!(warnings.contains(expected), "{expected}: {warnings}");
    }
    let control = COLUMN.replace("sound_speed = 10.0", "sound_speed = 20.0");
    let scene = write_scene(dir.path(), "control.toml", &control);
    let out = dir.path().join("control");
    let output = simulate(&scene, &out, &["--frames", "1"]);
    assert_success(&output);
    assert!(
        !text(&output.stderr).contains("warning"),
        "{}",
        text(&output.stderr)
    );
    assert_eq!(summary_field(&out.join("summary.csv"), "warnings"), "");
}

/// The smaller one: `--frames 18446744073709551615` wrote a frame every step. A frame count
/// above the scene's limit is refused naming the limit; one above the steps warns.
#[test]
fn a_huge_frame_count_is_refused_and_one_above_the_steps_warns() {
    let dir = tempfile::tempdir().unwrap();
    let control = COLUMN.replace("sound_speed = 10.0", "sound_speed = 20.0");
    let scene = write_scene(dir.path(), "column.toml", &control);
    let out = dir.path().join("run");
    let output = simulate(&scene, &out, &["--frames", "18446744073709551615"]);
    let stderr = text(&output.stderr);
    assert_eq!(output.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("limits.max_frames"), "{stderr}");
    assert!(!out.exists(), "nothing written");
    // About 50 steps at c = 20 m/s: 500 frames is more, and gets its warning.
    let output = simulate(&scene, &out, &["--frames", "500"]);
    assert_success(&output);
    let stderr = text(&output.stderr);
    assert!(stderr.contains("written at most once per step"), "{stderr}");
    let frames = pvd_entries(&out.join("frames/frame.pvd")).len();
    let steps: usize = summary_field(&out.join("summary.csv"), "steps")
        .parse()
        .unwrap();
    assert_eq!(frames, steps + 1, "a frame per step and the initial one");
}

/// D7: `probes.csv` was rewritten whole after every frame (quadratic in the run's length).
/// It is appended and synced at every frame now, and a kill at any moment still leaves a
/// file of whole rows: every row has every column, its numbers parse, and the sampling times
/// never decrease. Six kills at spread moments of a run of a few seconds (the check is of the
/// file after each, not of any time).
#[test]
fn a_killed_run_leaves_probe_rows_whole() {
    let dir = tempfile::tempdir().unwrap();
    let long = with_probes()
        .replace("end_time = 0.01", "end_time = 2.0")
        .replace("frames = 5", "frames = 400")
        .replace("probe_interval = 0.002", "probe_interval = 0.0005");
    let scene = write_scene(dir.path(), "long.toml", &long);
    let mut rows_seen = Vec::new();
    for (k, delay_ms) in [150u64, 300, 450, 700, 1000, 1500].into_iter().enumerate() {
        let out = dir.path().join(format!("killed{k}"));
        let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_sph-verify"))
            .args([
                "simulate".as_ref(),
                scene.as_os_str(),
                "--out".as_ref(),
                out.as_os_str(),
            ])
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .spawn()
            .unwrap();
        std::thread::sleep(std::time::Duration::from_millis(delay_ms));
        let _ = child.kill(); // SIGKILL; the run may have ended already
        child.wait().unwrap();
        let path = out.join("probes.csv");
        let Ok(text) = std::fs::read_to_string(&path) else {
            continue; // killed before the file was created
        };
        let mut lines = text.lines();
        if let Some(header) = lines.next() {
            assert_eq!(header, "time,probe,x,y,pressure,vx,vy,kernel_sum,wet");
        }
        let mut last = f64::NEG_INFINITY;
        let mut rows = 0;
        for line in lines {
            let fields: Vec<&str> = line.split(',').collect();
            assert_eq!(fields.len(), 9, "a cut row after {delay_ms} ms: {line:?}");
            let time: f64 = fields[0].parse().unwrap();
            assert!(time >= last, "{line:?}");
            last = time;
            for k in [2, 3, 4, 5, 6, 7] {
                fields[k].parse::<f64>().unwrap();
            }
            fields[8].parse::<bool>().unwrap();
            rows += 1;
        }
        assert_eq!(rows % 3, 0, "whole sampling times after {delay_ms} ms");
        assert!(text.ends_with('\n'), "the last row is whole");
        rows_seen.push(rows);
    }
    assert!(
        rows_seen.iter().any(|&r| r > 0),
        "control: some kill came after rows were written: {rows_seen:?}"
    );
}
