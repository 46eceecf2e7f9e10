//! An output folder opened once: every file the program writes in it is created, replaced and
//! removed relative to that one handle, and no link inside it is ever followed.
//!
//! Checking a path (`is_dir()`) and then writing to it leaves a race, and a path that names a
//! link (`DIR/frames -> /home/user/thesis`) sends every write to the link's target. An
//! [`OutputFolder`] holds an open handle of the folder instead (`openat` on Unix, through
//! cap-std, which gives the same guarantees on Windows):
//!
//! - a new file is created with `create_new` (`O_CREAT | O_EXCL`), which fails on any existing
//!   entry of that name, a link included, rather than writing through it;
//! - a file is replaced by renaming a temporary of its own over it: the rename replaces a link
//!   of that name and leaves the link's target as it was;
//! - a subfolder is opened without following a link ([`OutputFolder::subfolder`]), so that a
//!   `frames` that is a link is refused, never written into;
//! - removal unlinks the entry itself (a link, never its target).
//!
//! Temporaries are named `NAME.TAG.tmp`, with a tag unique to the handle (the process id and
//! the time it was opened): no reader takes one for a result (it does not end in `.csv` or
//! `.vtk`), no two runs share one, and the tag lets the program that owns the folder's
//! manifest recognise the temporaries a killed run left (see `sph-verify`'s run folder).

use super::OutputError;
use cap_fs_ext::{DirExt, FollowSymlinks, OpenOptionsFollowExt};
use cap_std::ambient_authority;
use cap_std::fs::{Dir, File, OpenOptions};
use std::ffi::OsString;
use std::io::{self, BufWriter, Read, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// What a folder entry is, as listed: a link is reported as a link, not as what it points to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EntryKind {
    /// A regular file.
    File,
    /// A folder.
    Folder,
    /// A symbolic link (to anything, or dangling).
    Link,
    /// Anything else (a socket, a device, a pipe).
    Other,
}

/// One entry of a folder listing.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Entry {
    /// The entry's name.
    pub name: OsString,
    /// What it is (links not followed).
    pub kind: EntryKind,
}

/// An open output folder; see the [module documentation](self).
///
/// ```
/// use sph_core::io::OutputFolder;
/// # let dir = tempfile::tempdir().unwrap();
/// let run = OutputFolder::create(&dir.path().join("run"))?;
/// let summary = run.write_atomically("summary.csv", |w| w.write_all(b"steps\n12\n"))?;
/// assert_eq!(std::fs::read_to_string(summary)?, "steps\n12\n");
/// // A subfolder that is a link is refused, not written through.
/// std::os::unix::fs::symlink(dir.path(), run.path().join("frames"))?;
/// assert!(run.subfolder("frames").is_err());
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug)]
pub struct OutputFolder {
    dir: Dir,
    path: PathBuf,
    tag: String,
}

impl OutputFolder {
    /// Creates `path` (and its parents) if needed and opens it. `path` itself may be a link
    /// (the user named it); nothing inside it will be followed.
    pub fn create(path: &Path) -> Result<Self, OutputError> {
        if let Ok(target) = std::fs::read_link(path)
            && std::fs::metadata(path).is_err()
        {
            let path = path.to_owned();
            return Err(OutputError::DanglingLink { path, target });
        }
        std::fs::create_dir_all(path).map_err(|source| create_error(path, source))?;
        Self::open(path)
    }

    /// Opens the existing folder `path`.
    pub fn open(path: &Path) -> Result<Self, OutputError> {
        let dir = Dir::open_ambient_dir(path, ambient_authority())
            .map_err(|source| create_error(path, source))?;
        Ok(Self {
            dir,
            path: path.to_owned(),
            tag: unique_tag(),
        })
    }

    /// The subfolder `name`, created if it does not exist. An entry `name` that is a link
    /// (even to a folder) or not a folder is an error ([`OutputError::NotAFolder`]).
    pub fn subfolder(&self, name: &str) -> Result<Self, OutputError> {
        let path = self.join(name);
        match self.dir.create_dir(name) {
            Err(e) if e.kind() != io::ErrorKind::AlreadyExists => {
                return Err(create_error(&path, e));
            }
            _ => {}
        }
        match self.kind(name) {
            Ok(Some(EntryKind::Folder)) => {}
            Ok(found) => return Err(OutputError::NotAFolder { path, found }),
            Err(source) => return Err(create_error(&path, source)),
        }
        let dir = self
            .dir
            .open_dir_nofollow(name)
            .map_err(|source| create_error(&path, source))?;
        Ok(Self {
            dir,
            path,
            tag: self.tag.clone(),
        })
    }

    /// The folder's path, as it was opened.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The path of the entry `name` (for messages; the folder is written through its handle).
    pub fn join(&self, name: &str) -> PathBuf {
        self.path.join(name)
    }

    /// The tag of this handle's temporaries (`NAME.TAG.tmp`).
    pub fn tag(&self) -> &str {
        &self.tag
    }

    /// The temporary name under which `name` is written: `NAME.TAG.tmp`.
    pub fn temporary_name(&self, name: &str) -> String {
        temporary_name(name, &self.tag)
    }

    /// What the entry `name` is, without following a link; `None` if there is none.
    pub fn kind(&self, name: &str) -> io::Result<Option<EntryKind>> {
        match self.dir.symlink_metadata(name) {
            Ok(metadata) => Ok(Some(entry_kind(metadata.file_type()))),
            Err(e) if e.kind() == io::ErrorKind::NotFound => Ok(None),
            Err(e) => Err(e),
        }
    }

    /// The entries of the folder, in name order (links not followed).
    pub fn entries(&self) -> io::Result<Vec<Entry>> {
        let mut entries = Vec::new();
        for entry in self.dir.entries()? {
            let entry = entry?;
            let kind = entry_kind(entry.file_type()?);
            entries.push(Entry {
                name: entry.file_name(),
                kind,
            });
        }
        entries.sort_by(|a, b| a.name.cmp(&b.name));
        Ok(entries)
    }

    /// Writes `name` atomically: `write` fills the new file `NAME.TAG.tmp` (created with
    /// `create_new`, so never through a link), which is flushed, synced and renamed over
    /// `name`. On any error the temporary is removed and `name` is left as it was. Returns
    /// the file's path.
    pub fn write_atomically(
        &self,
        name: &str,
        write: impl FnOnce(&mut dyn Write) -> io::Result<()>,
    ) -> Result<PathBuf, OutputError> {
        self.write_through_temporary(name, write, |dir, temporary| {
            dir.rename(temporary, dir, name)
        })
    }

    /// Like [`write_atomically`](Self::write_atomically), but never replaces an existing
    /// entry: the temporary is linked to `name` (which fails if `name` exists, whatever it
    /// is) and then removed. An existing `name` is [`OutputError::Exists`].
    pub fn write_new_atomically(
        &self,
        name: &str,
        write: impl FnOnce(&mut dyn Write) -> io::Result<()>,
    ) -> Result<PathBuf, OutputError> {
        let result = self.write_through_temporary(name, write, |dir, temporary| {
            let linked = dir.hard_link(temporary, dir, name);
            // The temporary goes in any case; `name` keeps the file if the link was made.
            let removed = dir.remove_file(temporary);
            linked.and(removed)
        });
        match result {
            Err(OutputError::Write { path, source })
                if source.kind() == io::ErrorKind::AlreadyExists =>
            {
                Err(OutputError::Exists { path })
            }
            other => other,
        }
    }

    fn write_through_temporary(
        &self,
        name: &str,
        write: impl FnOnce(&mut dyn Write) -> io::Result<()>,
        place: impl FnOnce(&Dir, &str) -> io::Result<()>,
    ) -> Result<PathBuf, OutputError> {
        let temporary = self.temporary_name(name);
        let result = (|| {
            let mut out = BufWriter::new(self.create_file(&temporary)?);
            write(&mut out)?;
            out.into_inner().map_err(|e| e.into_error())?.sync_all()?;
            place(&self.dir, &temporary)
        })();
        if result.is_err() {
            // Best effort: the temporary may not even exist.
            let _ = self.dir.remove_file(&temporary);
        }
        result.map_err(|source| OutputError::Write {
            path: self.join(name),
            source,
        })?;
        Ok(self.join(name))
    }

    /// Creates the new file `name` for writing (`create_new`: an existing entry of that name,
    /// a link included, is an error, never opened).
    pub fn create_file(&self, name: &str) -> io::Result<File> {
        self.dir
            .open_with(name, OpenOptions::new().write(true).create_new(true))
    }

    /// Removes the entry `name` if it is a file or a link (the link itself, never its
    /// target); one that is not there is fine. A folder of that name is an error.
    pub fn remove_file(&self, name: &str) -> io::Result<()> {
        match self.dir.remove_file_or_symlink(name) {
            Err(e) if e.kind() == io::ErrorKind::NotFound => Ok(()),
            other => other,
        }
    }

    /// The contents of the regular file `name`, if there is one, of at most `limit` bytes; a
    /// link of that name is not followed (an error), and a longer file is
    /// [`io::ErrorKind::InvalidData`].
    pub fn read_file(&self, name: &str, limit: u64) -> io::Result<Option<Vec<u8>>> {
        let file = match self.dir.open_with(
            name,
            OpenOptions::new().read(true).follow(FollowSymlinks::No),
        ) {
            Ok(file) => file,
            Err(e) if e.kind() == io::ErrorKind::NotFound => return Ok(None),
            Err(e) => return Err(e),
        };
        let mut bytes = Vec::new();
        file.take(limit + 1).read_to_end(&mut bytes)?;
        if bytes.len() as u64 > limit {
            return Err(io::Error::new(
                io::ErrorKind::InvalidData,
                format!("longer than {limit} bytes"),
            ));
        }
        Ok(Some(bytes))
    }

    /// Checks that files can be created in the folder, by creating and removing a temporary.
    pub fn check_writable(&self) -> Result<(), OutputError> {
        let probe = self.temporary_name(".write-probe");
        let result = self
            .create_file(&probe)
            .and_then(|_| self.dir.remove_file(&probe));
        result.map_err(|source| create_error(&self.path, source))
    }
}

/// `NAME.TAG.tmp`.
fn temporary_name(name: &str, tag: &str) -> String {
    format!("{name}.{tag}.tmp")
}

fn entry_kind(file_type: cap_std::fs::FileType) -> EntryKind {
    if file_type.is_symlink() {
        EntryKind::Link
    } else if file_type.is_dir() {
        EntryKind::Folder
    } else if file_type.is_file() {
        EntryKind::File
    } else {
        EntryKind::Other
    }
}

fn create_error(path: &Path, source: io::Error) -> OutputError {
    OutputError::CreateFolder {
        path: path.to_owned(),
        source,
    }
}

/// A tag no other handle of this or another process has: the process id, the time in
/// nanoseconds and a counter of the handles this process opened, in hexadecimal.
fn unique_tag() -> String {
    static HANDLES: AtomicU64 = AtomicU64::new(0);
    let count = HANDLES.fetch_add(1, Ordering::Relaxed);
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos() as u64);
    format!("{:x}-{:x}-{count:x}", std::process::id(), nanos)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_failed_write_leaves_the_old_file_and_no_temporary() {
        let dir = tempfile::tempdir().unwrap();
        let folder = OutputFolder::open(dir.path()).unwrap();
        folder
            .write_atomically("result.csv", |w| w.write_all(b"old"))
            .unwrap();
        let err = folder
            .write_atomically("result.csv", |w| {
                w.write_all(b"half")?;
                Err(io::Error::other("interrupted"))
            })
            .unwrap_err();
        assert!(err.to_string().contains("result.csv"), "{err}");
        let path = dir.path().join("result.csv");
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "old");
        assert_eq!(folder.entries().unwrap().len(), 1, "temporary left behind");
    }

    /// `File::create` on a fixed temporary name wrote through a link of that name onto the
    /// link's target (the `advise --write` defect); `create_new` refuses the link instead.
    #[test]
    fn a_link_named_like_the_temporary_is_never_written_through() {
        let dir = tempfile::tempdir().unwrap();
        let precious = dir.path().join("precious");
        std::fs::write(&precious, "thesis").unwrap();
        let folder = OutputFolder::open(dir.path()).unwrap();
        let temporary = folder.temporary_name("scene.toml");
        std::os::unix::fs::symlink(&precious, dir.path().join(&temporary)).unwrap();
        assert!(
            folder
                .write_atomically("scene.toml", |w| w.write_all(b"x"))
                .is_err()
        );
        assert_eq!(std::fs::read_to_string(&precious).unwrap(), "thesis");
        // The control: a fresh handle has another tag, so its temporary is free.
        let other = OutputFolder::open(dir.path()).unwrap();
        assert_ne!(other.tag(), folder.tag());
        other
            .write_atomically("scene.toml", |w| w.write_all(b"x"))
            .unwrap();
        assert_eq!(std::fs::read_to_string(&precious).unwrap(), "thesis");
    }

    #[test]
    fn write_new_refuses_an_existing_file_and_a_link() {
        let dir = tempfile::tempdir().unwrap();
        let folder = OutputFolder::open(dir.path()).unwrap();
        folder
            .write_new_atomically("a.toml", |w| w.write_all(b"first"))
            .unwrap();
        let err = folder
            .write_new_atomically("a.toml", |w| w.write_all(b"second"))
            .unwrap_err();
        assert!(matches!(err, OutputError::Exists { .. }), "{err:?}");
        assert_eq!(
            std::fs::read_to_string(dir.path().join("a.toml")).unwrap(),
            "first"
        );
        std::os::unix::fs::symlink("nowhere", dir.path().join("b.toml")).unwrap();
        let err = folder
            .write_new_atomically("b.toml", |w| w.write_all(b"x"))
            .unwrap_err();
        assert!(matches!(err, OutputError::Exists { .. }), "{err:?}");
        let names: Vec<_> = folder
            .entries()
            .unwrap()
            .into_iter()
            .map(|e| e.name)
            .collect();
        assert_eq!(names, ["a.toml", "b.toml"], "no temporary left");
    }

    #[test]
    fn removal_takes_the_link_not_its_target() {
        let dir = tempfile::tempdir().unwrap();
        let target = dir.path().join("target.txt");
        std::fs::write(&target, "kept").unwrap();
        std::os::unix::fs::symlink(&target, dir.path().join("final.csv")).unwrap();
        let folder = OutputFolder::open(dir.path()).unwrap();
        assert_eq!(folder.kind("final.csv").unwrap(), Some(EntryKind::Link));
        folder.remove_file("final.csv").unwrap();
        assert_eq!(folder.kind("final.csv").unwrap(), None);
        assert_eq!(std::fs::read_to_string(&target).unwrap(), "kept");
        folder.remove_file("final.csv").unwrap(); // already gone: fine
    }

    #[test]
    fn an_unwritable_folder_is_a_clear_error() {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("not-a-folder");
        std::fs::write(&file, "x").unwrap();
        let err = OutputFolder::create(&file.join("out")).unwrap_err();
        assert!(matches!(err, OutputError::CreateFolder { .. }));
        assert!(err.to_string().contains("--out"), "{err}");
    }
}
