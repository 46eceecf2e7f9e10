//! Atomic file output: write a temporary file beside the target, then rename it into place,
//! so that an interrupted run never leaves a half-written result.

use super::folder::{EntryKind, OutputFolder};
use std::io::{self, Write};
use std::path::{Path, PathBuf};

/// A file or folder that could not be written, with the path and what to change.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// The output folder does not exist and cannot be created.
    #[error(
        "cannot create output folder {path}: {source} (choose a writable folder, e.g. with --out)"
    )]
    CreateFolder {
        /// The folder.
        path: PathBuf,
        /// Why.
        source: io::Error,
    },
    /// A file in the output folder cannot be written.
    #[error(
        "cannot write {path}: {source} (check that the folder is writable and the disk not full)"
    )]
    Write {
        /// The file.
        path: PathBuf,
        /// Why.
        source: io::Error,
    },
    /// An entry the program writes into (a subfolder) is a link, a file or missing.
    #[error(
        "{path} is {}, not a folder: remove or rename it, or choose another output folder with --out",
        match found { Some(EntryKind::Link) => "a link", Some(EntryKind::File) => "a file", Some(_) => "not a folder", None => "missing" }
    )]
    NotAFolder {
        /// The entry.
        path: PathBuf,
        /// What it is (`None`: gone).
        found: Option<EntryKind>,
    },
    /// The output folder is a link whose target does not exist.
    #[error(
        "output folder {path} is a link to {target}, which does not exist: create the folder it points to, remove the link, or choose another folder with --out"
    )]
    DanglingLink {
        /// The link.
        path: PathBuf,
        /// What it points to.
        target: PathBuf,
    },
    /// A file that must not be replaced exists.
    #[error("{path} exists: choose another name, or remove it first (or pass --overwrite)")]
    Exists {
        /// The file.
        path: PathBuf,
    },
    /// A frame of a series was given a time that is not finite or not after the last frame's.
    #[error(
        "frame time {time} s for {series} is not finite or not after the previous frame's {previous} s (pass the simulation time, increasing from frame to frame)"
    )]
    FrameTime {
        /// The series file (.pvd).
        series: PathBuf,
        /// The rejected time (s).
        time: f64,
        /// The time of the previous frame (s), minus infinity for the first frame.
        previous: f64,
    },
}

/// An observer that cannot fail combined with one that writes output
/// ([`crate::simulation::Observer`]).
impl From<std::convert::Infallible> for OutputError {
    fn from(never: std::convert::Infallible) -> Self {
        match never {}
    }
}

/// Creates `folder` (and its parents) if needed, and checks that files can be created in it.
pub fn ensure_folder(folder: &Path) -> Result<(), OutputError> {
    OutputFolder::create(folder)?.check_writable()
}

/// Writes `path` atomically: `write` fills a new temporary file in the same folder
/// (`NAME.TAG.tmp`, created with `create_new`, so never through a link), which is flushed,
/// synced and then renamed over `path`. On any error the temporary file is removed and
/// `path` is left as it was. A link named `path` is replaced, its target left alone. See
/// [`OutputFolder`] for a folder written many times.
///
/// ```
/// # let dir = tempfile::tempdir().unwrap();
/// let path = dir.path().join("hello.txt");
/// sph_core::io::write_atomically(&path, |w| w.write_all(b"hello")).unwrap();
/// assert_eq!(std::fs::read_to_string(&path).unwrap(), "hello");
/// ```
pub fn write_atomically(
    path: &Path,
    write: impl FnOnce(&mut dyn Write) -> io::Result<()>,
) -> Result<(), OutputError> {
    let (folder, name) = parent_folder(path)?;
    folder.write_atomically(&name, write).map(|_| ())
}

/// Like [`write_atomically`], but an existing `path` (a file, a folder or a link) is never
/// replaced: that is [`OutputError::Exists`], and nothing is written.
///
/// ```
/// # let dir = tempfile::tempdir().unwrap();
/// use sph_core::io::{OutputError, write_new_atomically};
/// let path = dir.path().join("scene.toml");
/// write_new_atomically(&path, |w| w.write_all(b"dim = 2")).unwrap();
/// let again = write_new_atomically(&path, |w| w.write_all(b"dim = 3"));
/// assert!(matches!(again, Err(OutputError::Exists { .. })));
/// assert_eq!(std::fs::read_to_string(&path).unwrap(), "dim = 2");
/// ```
pub fn write_new_atomically(
    path: &Path,
    write: impl FnOnce(&mut dyn Write) -> io::Result<()>,
) -> Result<(), OutputError> {
    let (folder, name) = parent_folder(path)?;
    folder.write_new_atomically(&name, write).map(|_| ())
}

/// The open folder of `path` and `path`'s file name.
fn parent_folder(path: &Path) -> Result<(OutputFolder, String), OutputError> {
    let write_error = |message: &str| OutputError::Write {
        path: path.to_owned(),
        source: io::Error::new(io::ErrorKind::InvalidInput, message.to_owned()),
    };
    let name = path
        .file_name()
        .ok_or_else(|| write_error("the path names no file"))?
        .to_str()
        .ok_or_else(|| write_error("the file name is not valid UTF-8"))?
        .to_owned();
    let parent = match path.parent() {
        Some(parent) if !parent.as_os_str().is_empty() => parent,
        _ => Path::new("."),
    };
    let folder = OutputFolder::open(parent).map_err(|e| match e {
        OutputError::CreateFolder { source, .. } => OutputError::Write {
            path: path.to_owned(),
            source,
        },
        other => other,
    })?;
    Ok((folder, name))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_missing_folder_is_an_error_naming_the_file() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("no-such-folder/result.csv");
        let err = write_atomically(&path, |w| w.write_all(b"x")).unwrap_err();
        assert!(matches!(err, OutputError::Write { .. }), "{err:?}");
        assert!(err.to_string().contains("result.csv"), "{err}");
    }

    /// A link named like the result is replaced by the result; its target is kept.
    #[test]
    fn a_link_named_like_the_result_is_replaced_not_followed() {
        let dir = tempfile::tempdir().unwrap();
        let target = dir.path().join("target.txt");
        std::fs::write(&target, "kept").unwrap();
        let path = dir.path().join("result.csv");
        std::os::unix::fs::symlink(&target, &path).unwrap();
        write_atomically(&path, |w| w.write_all(b"new")).unwrap();
        assert_eq!(std::fs::read_to_string(&target).unwrap(), "kept");
        assert!(!std::fs::symlink_metadata(&path).unwrap().is_symlink());
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "new");
    }
}
