//! A run folder's manifest: what it wrote reads back, and a line that would reach outside the
//! folder is refused.

use sph_verify::run_folder::*;
use std::collections::BTreeSet;

#[test]
fn a_manifest_reads_back_what_it_wrote() {
    let manifest = Manifest {
        root: BTreeSet::from(["summary.csv".to_owned()]),
        frames: BTreeSet::from(["frame_00000.vtk".to_owned()]),
        frames_folder: true,
        tags: BTreeSet::from(["1a-2b-0".to_owned()]),
    };
    let mut text = Vec::new();
    manifest.write(&mut text).unwrap();
    let parsed = Manifest::parse(&String::from_utf8(text).unwrap()).unwrap();
    assert_eq!(parsed, manifest);
    assert!(parsed.is_temporary("summary.csv.1a-2b-0.tmp"));
    assert!(!parsed.is_temporary("summary.csv.tmp"), "another tag's");
    assert!(
        !parsed.is_temporary("summary.csv.1a-2b-1.tmp"),
        "another tag's"
    );
}

/// A manifest is data from disk: a line that would reach outside the folder, or that is
/// not an entry, makes it invalid rather than obeyed.
#[test]
fn a_manifest_that_names_a_path_outside_is_refused() {
    for line in [
        "file ../thesis.tex",
        "file frames/../../x",
        "file /etc/passwd",
        "file other/x.vtk",
        "folder data",
        "tag ../x",
        "file",
        "delete everything",
    ] {
        let text = format!("{MANIFEST_HEADER}\n{line}\n");
        assert!(Manifest::parse(&text).is_err(), "{line:?} was accepted");
    }
    assert!(Manifest::parse("file summary.csv\n").is_err(), "no header");
    let control = format!("{MANIFEST_HEADER}\nfile summary.csv\nfile frames/frame.pvd\n");
    assert!(Manifest::parse(&control).is_ok());
}
