//! The output folder of `simulate` and its manifest: a file is the command's own only if the
//! manifest of its runs there lists it, and only such files are ever replaced or removed.
//!
//! The default folder (`data/runs/SCENE-NAME/`) is the same for every run of a scene, so a
//! rerun must clear the previous run; but `--out` may name any folder, and a name says
//! nothing about who wrote a file (a user's own `summary.csv` is not ours). So:
//!
//! - Every run writes [`MANIFEST`] first, listing every entry it may write: `frames/`, the
//!   frames `frames/frame_00000.vtk` ... (one per frame it may write, listed before any is
//!   written), `frames/frame.pvd`, `probes.csv` (with probes), `final.csv`, `summary.csv`,
//!   and the tag of its temporaries (`NAME.TAG.tmp`, see [`OutputFolder`]). The manifest is
//!   written atomically, so a kill at any point leaves a manifest that covers every entry of
//!   the run on disk.
//! - A folder that holds an entry with a name this run would write, and that no manifest
//!   lists, is refused, naming the entries (a *collision*), with or without `--overwrite`:
//!   nothing is replaced that the command did not write.
//! - Any other entry that no manifest lists is *foreign*: the folder is refused unless
//!   `--overwrite`, which writes beside it and leaves it alone.
//! - The previous run's listed files are removed (and its temporaries), in the order that
//!   never leaves a listing file describing files that are gone (see [`RunFolder::prepare`]).
//! - The folder is opened once; `frames/` is opened without following a link, and every
//!   create, remove and rename is relative to those handles ([`OutputFolder`]).

use sph_core::Vector;
use sph_core::io::{EntryKind, FrameSeries, OutputError, OutputFolder, ProbeFile};
use sph_core::probes::Probe;
use std::collections::BTreeSet;
use std::io::{self, Write};
use std::path::PathBuf;

/// The manifest: the entries of this command's runs in the folder.
pub const MANIFEST: &str = "sph-run.manifest";
/// The subfolder of the frames and their series file.
const FRAMES: &str = "frames";
/// The series' stem: `frames/frame_NNNNN.vtk` and `frames/frame.pvd`.
const STEM: &str = "frame";
/// The final particle state.
const FINAL: &str = "final.csv";
/// The probe time series (written only by a scene with probes).
const PROBES: &str = "probes.csv";
/// The run summary, written last (also by a run that failed, with its error).
const SUMMARY: &str = "summary.csv";
/// The largest manifest read (a manifest of 10^5 frames is about 3 MB).
const MANIFEST_LIMIT: u64 = 64 << 20;
/// The manifest's first line.
pub const MANIFEST_HEADER: &str = "# sph-verify simulate: the entries its runs wrote in this folder; a later run replaces or removes these and no others";
/// How many names an error lists before it says how many more there are.
const LISTED_NAMES: usize = 8;

/// An output folder that cannot be used, with the path and what to change.
#[derive(Debug, thiserror::Error)]
pub enum RunFolderError {
    /// The folder holds entries with names this command would write, which it did not write.
    #[error(
        "output folder {folder} holds {}, which simulate would write but did not write (no {MANIFEST} of its runs lists them): move them away, or choose another folder with --out (--overwrite never replaces a file simulate did not write)",
        names(entries)
    )]
    Collision {
        /// The output folder.
        folder: PathBuf,
        /// The colliding entries, relative to the folder, in name order.
        entries: Vec<String>,
    },
    /// The folder holds entries this command did not write.
    #[error(
        "output folder {folder} holds {}, which simulate did not write: choose an empty or new folder with --out, or pass --overwrite to write into it anyway (simulate then replaces only its own files, those its {MANIFEST} lists)",
        names(entries)
    )]
    Foreign {
        /// The output folder.
        folder: PathBuf,
        /// The foreign entries, relative to the folder, in name order.
        entries: Vec<String>,
    },
    /// The folder exists but cannot be listed.
    #[error("cannot list output folder {folder}: {source} (choose another folder with --out)")]
    List {
        /// The folder.
        folder: PathBuf,
        /// Why.
        source: io::Error,
    },
    /// The manifest cannot be read or is not one this command wrote.
    #[error(
        "{path}: {problem}; it is not a manifest of sph-verify simulate: move it away, or choose another folder with --out"
    )]
    Manifest {
        /// The manifest.
        path: PathBuf,
        /// What is wrong, with the line.
        problem: String,
    },
    /// A file of the previous run cannot be removed.
    #[error(
        "cannot remove {path} of the previous run: {source} (remove it by hand, or choose another folder with --out)"
    )]
    Remove {
        /// The file.
        path: PathBuf,
        /// Why.
        source: io::Error,
    },
    /// The folder or a file in it cannot be written.
    #[error(transparent)]
    Output(#[from] OutputError),
}

/// The names of `entries`, quoted, at most [`LISTED_NAMES`] of them.
fn names(entries: &[String]) -> String {
    let mut text = entries
        .iter()
        .take(LISTED_NAMES)
        .map(|name| format!("{name:?}"))
        .collect::<Vec<_>>()
        .join(", ");
    if entries.len() > LISTED_NAMES {
        text.push_str(&format!(" and {} more", entries.len() - LISTED_NAMES));
    }
    text
}

/// What a run writes, known before it starts.
#[derive(Debug, Clone, Copy)]
pub struct RunPlan {
    /// Frames after the initial one (the run writes at most `frames + 1`).
    pub frames: usize,
    /// Whether the scene has probes (`probes.csv`).
    pub probes: bool,
}

impl RunPlan {
    /// Every entry the run may write, relative to the folder: the root's files, then the
    /// frames folder's.
    fn entries(&self) -> (Vec<String>, Vec<String>) {
        let mut root = vec![SUMMARY.to_owned(), FINAL.to_owned()];
        if self.probes {
            root.push(PROBES.to_owned());
        }
        let mut frames = vec![FrameSeries::pvd_name(STEM)];
        frames.extend((0..=self.frames).map(|k| FrameSeries::frame_name(STEM, k)));
        (root, frames)
    }
}

/// The entries a manifest lists: files of the root and of `frames/`, whether `frames/` is
/// the command's own, and the tags of temporaries.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Manifest {
    /// Files of the folder's root.
    pub root: BTreeSet<String>,
    /// Files of `frames/`.
    pub frames: BTreeSet<String>,
    /// Whether `frames/` is the command's own.
    pub frames_folder: bool,
    /// The tags of the temporaries its writes leave while they run.
    pub tags: BTreeSet<String>,
}

impl Manifest {
    /// The manifest in `folder`, if any.
    fn read(folder: &OutputFolder) -> Result<Option<Self>, RunFolderError> {
        let path = folder.join(MANIFEST);
        let problem = |problem: String| RunFolderError::Manifest {
            path: path.clone(),
            problem,
        };
        let bytes = match folder.read_file(MANIFEST, MANIFEST_LIMIT) {
            Ok(Some(bytes)) => bytes,
            Ok(None) => return Ok(None),
            Err(e) => return Err(problem(format!("cannot be read ({e})"))),
        };
        let text = String::from_utf8(bytes).map_err(|_| problem("not UTF-8 text".into()))?;
        Self::parse(&text).map(Some).map_err(problem)
    }

    /// The manifest in `text`: its header line, then `file NAME`, `file frames/NAME`,
    /// `folder frames` and `tag TAG` lines; a line that names anything else, or a path that
    /// would reach outside the folder, is an error that says which.
    pub fn parse(text: &str) -> Result<Self, String> {
        let mut lines = text.lines();
        if lines.next() != Some(MANIFEST_HEADER) {
            return Err("line 1 is not the manifest's header".into());
        }
        let mut manifest = Manifest::default();
        for (k, line) in lines.enumerate() {
            let bad = || format!("line {} is not an entry: {:?}", k + 2, cut(line));
            let (kind, name) = line.split_once(' ').ok_or_else(bad)?;
            match kind {
                "folder" if name == FRAMES => manifest.frames_folder = true,
                "tag" if is_tag(name) => {
                    manifest.tags.insert(name.to_owned());
                }
                "file" => match name.split_once('/') {
                    None if is_plain_name(name) => {
                        manifest.root.insert(name.to_owned());
                    }
                    Some((FRAMES, file)) if is_plain_name(file) => {
                        manifest.frames.insert(file.to_owned());
                    }
                    _ => return Err(bad()),
                },
                _ => return Err(bad()),
            }
        }
        Ok(manifest)
    }

    /// Writes the manifest as [`Manifest::parse`] reads it.
    pub fn write(&self, w: &mut dyn Write) -> io::Result<()> {
        writeln!(w, "{MANIFEST_HEADER}")?;
        if self.frames_folder {
            writeln!(w, "folder {FRAMES}")?;
        }
        for name in &self.root {
            writeln!(w, "file {name}")?;
        }
        for name in &self.frames {
            writeln!(w, "file {FRAMES}/{name}")?;
        }
        for tag in &self.tags {
            writeln!(w, "tag {tag}")?;
        }
        Ok(())
    }

    /// Whether `name` is a temporary of one of the manifest's tags (`NAME.TAG.tmp`).
    pub fn is_temporary(&self, name: &str) -> bool {
        name.strip_suffix(".tmp")
            .and_then(|rest| rest.rsplit_once('.'))
            .is_some_and(|(_, tag)| self.tags.contains(tag))
    }
}

/// A name of one path component, not `.` or `..`.
fn is_plain_name(name: &str) -> bool {
    !name.is_empty() && name != "." && name != ".." && !name.contains(['/', '\\', '\0'])
}

/// A tag as [`OutputFolder`] makes them: hexadecimal digits and dashes.
fn is_tag(tag: &str) -> bool {
    !tag.is_empty() && tag.bytes().all(|b| b.is_ascii_hexdigit() || b == b'-')
}

/// The first 80 characters of `line`.
fn cut(line: &str) -> String {
    line.chars().take(80).collect()
}

/// The output folder of one run: `frames/` (the VTK frames and `frame.pvd`), `probes.csv`
/// (if the scene has probes), `final.csv`, `summary.csv` and the manifest.
#[derive(Debug)]
pub struct RunFolder {
    root: OutputFolder,
}

impl RunFolder {
    /// Makes `path` ready for the run `plan`: refuses it if it holds an entry with a name the
    /// run writes that no manifest lists ([`RunFolderError::Collision`]), or any other
    /// unlisted entry unless `overwrite` ([`RunFolderError::Foreign`]); then writes the new
    /// manifest (the old one's entries plus the run's), removes the previous run's listed
    /// files and temporaries, and writes the manifest of the run alone. A folder that does
    /// not exist is created.
    ///
    /// Nothing is removed or written before every check passed. The removal order makes a
    /// rerun never leave a mixed folder, even if killed at any point: `summary.csv` first,
    /// then `final.csv`, then `probes.csv`, then `frame.pvd`, and only then the frames and
    /// temporaries. That is the reverse of the order a run writes them, so at no moment does
    /// a listing file (`summary.csv`, `probes.csv`, `frame.pvd`) describe frames that are gone
    /// or a run that is not the current one. A file is removed with `remove_file`, which
    /// never removes a folder, so a folder put in the place of a listed file stops the
    /// clean-up with an error naming it instead of losing what it holds.
    pub fn prepare(
        path: impl Into<PathBuf>,
        plan: RunPlan,
        overwrite: bool,
    ) -> Result<Self, RunFolderError> {
        let root = OutputFolder::create(&path.into())?;
        let old = Manifest::read(&root)?.unwrap_or_default();
        let (root_files, frame_files) = plan.entries();
        let mut sorter = Sorter::default();
        let frames_kind = kind(&root, FRAMES)?;
        for entry in list(&root)? {
            let Some(name) = entry.name.to_str().map(str::to_owned) else {
                sorter
                    .foreign
                    .push(entry.name.to_string_lossy().into_owned());
                continue;
            };
            if name == MANIFEST {
                continue;
            }
            let ours = if name == FRAMES {
                old.frames_folder && entry.kind == EntryKind::Folder
            } else {
                old.root.contains(&name) || old.is_temporary(&name)
            };
            let planned = name == FRAMES || root_files.contains(&name);
            sorter.sort(name, ours, planned);
        }
        let frames_ours = old.frames_folder && frames_kind == Some(EntryKind::Folder);
        if frames_ours {
            let frames = root.subfolder(FRAMES)?;
            for entry in list(&frames)? {
                let name = entry.name.to_string_lossy().into_owned();
                let ours = old.frames.contains(&name) || old.is_temporary(&name);
                let planned = frame_files.contains(&name);
                sorter.sort(format!("{FRAMES}/{name}"), ours, planned);
            }
        }
        sorter.check(root.path(), overwrite)?;

        let mut manifest = Manifest {
            root: root_files.into_iter().collect(),
            frames: frame_files.into_iter().collect(),
            frames_folder: true,
            tags: BTreeSet::from([root.tag().to_owned()]),
        };
        let both = Manifest {
            root: manifest.root.union(&old.root).cloned().collect(),
            frames: manifest.frames.union(&old.frames).cloned().collect(),
            frames_folder: true,
            tags: manifest.tags.union(&old.tags).cloned().collect(),
        };
        root.write_atomically(MANIFEST, |w| both.write(w))?;
        let frames = root.subfolder(FRAMES)?;
        remove_previous(&root, &frames, &sorter.own)?;
        manifest.tags = BTreeSet::from([root.tag().to_owned()]);
        root.write_atomically(MANIFEST, |w| manifest.write(w))?;
        Ok(Self { root })
    }

    /// A new, empty frame series in `frames/`.
    pub fn frame_series(&self) -> Result<FrameSeries, OutputError> {
        Ok(FrameSeries::in_folder(self.root.subfolder(FRAMES)?, STEM))
    }

    /// `probes.csv`, created new for `probes`.
    pub fn probe_file<V: Vector>(&self, probes: &[Probe]) -> Result<ProbeFile<V>, OutputError> {
        ProbeFile::create(&self.root, PROBES, probes)
    }

    /// Writes `final.csv` atomically.
    pub fn write_final(
        &self,
        write: impl FnOnce(&mut dyn Write) -> io::Result<()>,
    ) -> Result<PathBuf, OutputError> {
        self.root.write_atomically(FINAL, write)
    }

    /// Writes `summary.csv` atomically.
    pub fn write_summary(
        &self,
        write: impl FnOnce(&mut dyn Write) -> io::Result<()>,
    ) -> Result<PathBuf, OutputError> {
        self.root.write_atomically(SUMMARY, write)
    }
}

/// The entries of a folder sorted into the run's own, collisions and foreign ones.
#[derive(Debug, Default)]
struct Sorter {
    /// Listed entries (relative paths).
    own: Vec<String>,
    collisions: Vec<String>,
    foreign: Vec<String>,
}

impl Sorter {
    fn sort(&mut self, name: String, ours: bool, planned: bool) {
        match (ours, planned) {
            (true, _) => self.own.push(name),
            (false, true) => self.collisions.push(name),
            (false, false) => self.foreign.push(name),
        }
    }

    fn check(&self, folder: &std::path::Path, overwrite: bool) -> Result<(), RunFolderError> {
        let folder = folder.to_owned();
        if !self.collisions.is_empty() {
            let entries = self.collisions.clone();
            return Err(RunFolderError::Collision { folder, entries });
        }
        if !self.foreign.is_empty() && !overwrite {
            let entries = self.foreign.clone();
            return Err(RunFolderError::Foreign { folder, entries });
        }
        Ok(())
    }
}

/// Removes the previous run's entries `own` (relative paths the old manifest lists, `frames`
/// itself excepted) in listing order: summary, final state, probes, series file, then the
/// rest (frames and temporaries) in name order.
fn remove_previous(
    root: &OutputFolder,
    frames: &OutputFolder,
    own: &[String],
) -> Result<(), RunFolderError> {
    let pvd = format!("{FRAMES}/{}", FrameSeries::pvd_name(STEM));
    let listings = [SUMMARY, FINAL, PROBES, pvd.as_str()];
    let mut order: Vec<&String> = own.iter().filter(|name| *name != FRAMES).collect();
    let rank = |name: &String| listings.iter().position(|l| l == name);
    order.sort_by_key(|name| rank(name).map_or(listings.len(), |k| k));
    for name in order {
        let (folder, file) = match name.split_once('/') {
            Some((_, file)) => (frames, file),
            None => (root, name.as_str()),
        };
        folder
            .remove_file(file)
            .map_err(|source| RunFolderError::Remove {
                path: folder.join(file),
                source,
            })?;
    }
    Ok(())
}

/// The entries of `folder`.
fn list(folder: &OutputFolder) -> Result<Vec<sph_core::io::Entry>, RunFolderError> {
    folder.entries().map_err(|source| RunFolderError::List {
        folder: folder.path().to_owned(),
        source,
    })
}

/// What `name` in `folder` is.
fn kind(folder: &OutputFolder, name: &str) -> Result<Option<EntryKind>, RunFolderError> {
    folder.kind(name).map_err(|source| RunFolderError::List {
        folder: folder.path().to_owned(),
        source,
    })
}
