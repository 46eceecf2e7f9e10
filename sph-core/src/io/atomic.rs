//! Atomic file output: write a temporary file beside the target, then rename it into place,
//! so that an interrupted run never leaves a half-written result.

use std::fs::{self, File};
use std::io::{self, BufWriter, Write};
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

/// The file [`ensure_folder`] creates and removes at once to check that a folder is writable:
/// a fixed name ending in `.tmp`, so that one left by a kill in that instant is known as the
/// program's own.
pub const WRITE_PROBE: &str = ".write-probe.tmp";

/// Creates `folder` (and its parents) if needed, and checks that files can be created in it.
pub fn ensure_folder(folder: &Path) -> Result<(), OutputError> {
    let create_error = |source| OutputError::CreateFolder {
        path: folder.to_owned(),
        source,
    };
    fs::create_dir_all(folder).map_err(create_error)?;
    let probe = folder.join(WRITE_PROBE);
    File::create(&probe).map_err(create_error)?;
    fs::remove_file(&probe).map_err(create_error)
}

/// Writes `path` atomically: `write` fills a temporary file in the same folder, which is
/// flushed and then renamed over `path`. On any error the temporary file is removed and
/// `path` is left as it was.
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
    let temporary = temporary_path(path);
    let result = write_then_rename(path, &temporary, write);
    if result.is_err() {
        // Best effort: the temporary file may not even exist.
        let _ = fs::remove_file(&temporary);
    }
    result.map_err(|source| OutputError::Write {
        path: path.to_owned(),
        source,
    })
}

/// What [`temporary_path`] appends to a file's name.
pub(super) const TEMPORARY_SUFFIX: &str = ".tmp";

/// The temporary name used while `path` is written: `path` with `.tmp` appended
/// (`frame_00017.vtk.tmp`), in the same folder so that the rename stays on one file system.
///
/// The name ends in `.tmp`, not in the real extension, so that no reader or `find -name
/// '*.vtk'` takes a half-written file for a result. It is fixed (no process id), so that a
/// temporary left by a killed run is recognisable as this file's and can be removed by the
/// next run, and a rewrite of the same file simply truncates it. The price: two processes
/// writing the same file at once share the temporary; they would overwrite each other's
/// result anyway, so writing one output folder from two runs at once is not supported.
///
/// ```
/// use std::path::Path;
/// let temporary = sph_core::io::temporary_path(Path::new("run/frames/frame_00017.vtk"));
/// assert_eq!(temporary, Path::new("run/frames/frame_00017.vtk.tmp"));
/// ```
pub fn temporary_path(path: &Path) -> PathBuf {
    let mut name = path.as_os_str().to_owned();
    name.push(TEMPORARY_SUFFIX);
    PathBuf::from(name)
}

fn write_then_rename(
    path: &Path,
    temporary: &Path,
    write: impl FnOnce(&mut dyn Write) -> io::Result<()>,
) -> io::Result<()> {
    let mut out = BufWriter::new(File::create(temporary)?);
    write(&mut out)?;
    out.into_inner().map_err(|e| e.into_error())?.sync_all()?;
    fs::rename(temporary, path)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_failed_write_leaves_the_old_file_and_no_temporary() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("result.csv");
        write_atomically(&path, |w| w.write_all(b"old")).unwrap();
        let err = write_atomically(&path, |w| {
            w.write_all(b"half")?;
            Err(io::Error::other("interrupted"))
        })
        .unwrap_err();
        assert!(err.to_string().contains("result.csv"), "{err}");
        assert_eq!(fs::read_to_string(&path).unwrap(), "old");
        assert_eq!(
            fs::read_dir(dir.path()).unwrap().count(),
            1,
            "temporary file left behind"
        );
    }

    #[test]
    fn an_unwritable_folder_is_a_clear_error() {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("not-a-folder");
        fs::write(&file, "x").unwrap();
        let err = ensure_folder(&file.join("out")).unwrap_err();
        assert!(matches!(err, OutputError::CreateFolder { .. }));
        assert!(err.to_string().contains("--out"), "{err}");
    }
}
