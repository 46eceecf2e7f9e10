//! Numbered VTK frames plus a ParaView `.pvd` collection that gives each its simulation time.

use super::atomic::TEMPORARY_SUFFIX;
use super::{OutputError, ensure_folder, write_atomically, write_vtk};
use crate::{Particles, Vector};
use std::io::{self, Write};
use std::path::{Path, PathBuf};

/// An animation on disk: frames `STEM_00000.vtk`, `STEM_00001.vtk`, ... in one folder, listed
/// with their times in `STEM.pvd` (ParaView's collection format: open the .pvd and the time
/// slider shows simulation time).
///
/// The .pvd is rewritten atomically after every frame, so an interrupted run leaves a valid
/// series of the frames written so far. A new series in a folder that holds an old one
/// overwrites its files frame by frame and leaves any later frames of the old one; a program
/// that reuses a folder removes the old series first, recognising its files with
/// [`FrameSeries::is_series_file`].
///
/// ```
/// use sph_core::{Kind, Particles, glam::DVec2, io::FrameSeries};
/// # let dir = tempfile::tempdir().unwrap();
/// let mut particles = Particles::<DVec2>::new();
/// particles.push(Kind::Fluid, DVec2::new(0.5, 1.0), DVec2::ZERO, 0.01, 1000.0);
/// let mut series = FrameSeries::new(dir.path().join("run"), "frame").unwrap();
/// for step in 0..3 {
///     let time = 0.01 * step as f64;
///     let frame = series.write_frame(&particles, time).unwrap();
///     assert!(frame.ends_with(format!("frame_{step:05}.vtk")));
/// }
/// let pvd = std::fs::read_to_string(series.pvd_path()).unwrap();
/// assert!(pvd.contains(r#"<DataSet timestep="0.02" group="" part="0" file="frame_00002.vtk"/>"#));
/// ```
#[derive(Debug, Clone)]
pub struct FrameSeries {
    folder: PathBuf,
    stem: String,
    /// (time in s, file name relative to `folder`) of every frame written.
    frames: Vec<(f64, String)>,
}

impl FrameSeries {
    /// A series of no frames yet, named `stem`, in `folder` (created if needed; an error if it
    /// cannot be created or written to).
    pub fn new(folder: impl Into<PathBuf>, stem: impl Into<String>) -> Result<Self, OutputError> {
        let folder = folder.into();
        ensure_folder(&folder)?;
        Ok(Self {
            folder,
            stem: stem.into(),
            frames: Vec::new(),
        })
    }

    /// Writes `particles` as the next frame at simulation time `time` (s), then rewrites the
    /// .pvd; returns the frame's path. `time` must be finite and later than the previous
    /// frame's ([`OutputError::FrameTime`] otherwise, and nothing is written).
    pub fn write_frame<V: Vector>(
        &mut self,
        particles: &Particles<V>,
        time: f64,
    ) -> Result<PathBuf, OutputError> {
        let previous = self.frames.last().map_or(f64::NEG_INFINITY, |&(t, _)| t);
        if !(time.is_finite() && time > previous) {
            let series = self.pvd_path();
            return Err(OutputError::FrameTime {
                series,
                time,
                previous,
            });
        }
        let name = frame_name(&self.stem, self.frames.len());
        let path = self.folder.join(&name);
        write_vtk(&path, particles)?;
        self.frames.push((time, name));
        write_atomically(&self.pvd_path(), |w| write_pvd(w, &self.frames))?;
        Ok(path)
    }

    /// The collection file, `folder/STEM.pvd`.
    pub fn pvd_path(&self) -> PathBuf {
        self.folder.join(format!("{}.pvd", self.stem))
    }

    /// The folder that holds the frames and the .pvd.
    pub fn folder(&self) -> &Path {
        &self.folder
    }

    /// Number of frames written so far.
    pub fn len(&self) -> usize {
        self.frames.len()
    }

    /// True if no frame has been written yet.
    pub fn is_empty(&self) -> bool {
        self.frames.is_empty()
    }

    /// Whether a file named `name` is one that a series named `stem` writes: its `STEM.pvd`,
    /// a frame `STEM_NNNNN.vtk` (five or more digits), or the temporary of either
    /// ([`temporary_path`](super::temporary_path)). Judged by the name alone, so that a
    /// program can delete its own series from a folder and leave everything else.
    ///
    /// ```
    /// use sph_core::io::FrameSeries;
    /// assert!(FrameSeries::is_series_file("frame", "frame_00017.vtk"));
    /// assert!(FrameSeries::is_series_file("frame", "frame.pvd.tmp"));
    /// assert!(!FrameSeries::is_series_file("frame", "notes.txt"));
    /// ```
    pub fn is_series_file(stem: &str, name: &str) -> bool {
        let name = name.strip_suffix(TEMPORARY_SUFFIX).unwrap_or(name);
        let is_pvd = name.strip_suffix(".pvd") == Some(stem);
        let number = name
            .strip_prefix(stem)
            .and_then(|rest| rest.strip_prefix('_'))
            .and_then(|rest| rest.strip_suffix(".vtk"));
        let is_frame =
            number.is_some_and(|n| n.len() >= 5 && n.bytes().all(|b| b.is_ascii_digit()));
        is_pvd || is_frame
    }
}

/// The file name of frame `index` of the series `stem`; [`FrameSeries::is_series_file`]
/// recognises every name this gives.
fn frame_name(stem: &str, index: usize) -> String {
    format!("{stem}_{index:05}.vtk")
}

fn write_pvd(w: &mut dyn Write, frames: &[(f64, String)]) -> io::Result<()> {
    writeln!(w, r#"<?xml version="1.0"?>"#)?;
    writeln!(w, r#"<VTKFile type="Collection" version="0.1">"#)?;
    writeln!(w, "  <Collection>")?;
    for (time, file) in frames {
        let file = escape_attribute(file);
        writeln!(
            w,
            r#"    <DataSet timestep="{time}" group="" part="0" file="{file}"/>"#
        )?;
    }
    writeln!(w, "  </Collection>\n</VTKFile>")
}

/// `text` with the characters that may not stand in a double-quoted XML attribute escaped.
fn escape_attribute(text: &str) -> String {
    text.chars()
        .map(|c| match c {
            '&' => "&amp;".to_owned(),
            '<' => "&lt;".to_owned(),
            '"' => "&quot;".to_owned(),
            _ => c.to_string(),
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::temporary_path;

    #[test]
    fn a_series_recognises_its_own_files_by_name() {
        let own = [
            frame_name("frame", 0),
            frame_name("frame", 17),
            frame_name("frame", 100_000),
            "frame.pvd".to_owned(),
        ];
        for name in own {
            let temporary = temporary_path(Path::new(&name));
            let temporary = temporary.to_string_lossy();
            assert!(FrameSeries::is_series_file("frame", &name), "{name}");
            assert!(
                FrameSeries::is_series_file("frame", &temporary),
                "{temporary}"
            );
        }
    }

    /// The control: names that resemble the series' but that it never writes.
    #[test]
    fn a_series_claims_no_other_file() {
        for name in [
            "notes.txt",
            "frame_0017.vtk",
            "frame_0001a.vtk",
            "frame_00017.vtk.bak",
            "frame_00017.vtu",
            "other_00017.vtk",
            "frame.pvd.bak",
            "frames.pvd",
            "frame_.vtk",
            ".frame_00017.vtk.22063.tmp.vtk",
            "frame_00017.vtk.tmp.tmp",
        ] {
            assert!(!FrameSeries::is_series_file("frame", name), "{name}");
        }
    }

    #[test]
    fn file_names_are_escaped_in_the_pvd() {
        assert_eq!(
            escape_attribute(r#"a&b<"c".vtk"#),
            "a&amp;b&lt;&quot;c&quot;.vtk"
        );
    }
}
