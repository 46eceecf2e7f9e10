//! Numbered VTK frames plus a ParaView `.pvd` collection that gives each its simulation time.

use super::vtk::write_legacy;
use super::{OutputError, OutputFolder};
use crate::{Particles, Vector};
use std::io::{self, Write};
use std::path::{Path, PathBuf};

/// An animation on disk: frames `STEM_00000.vtk`, `STEM_00001.vtk`, ... in one folder, listed
/// with their times in `STEM.pvd` (ParaView's collection format: open the .pvd and the time
/// slider shows simulation time).
///
/// Every file is written atomically through the folder's handle ([`OutputFolder`]: never
/// through a link), and the .pvd is rewritten after every frame, so an interrupted run leaves
/// a valid series of the frames written so far. A new series in a folder that holds an old
/// one replaces its files frame by frame and leaves any later frames of the old one; a
/// program that reuses a folder removes the old series first (the names are
/// [`FrameSeries::frame_name`] and [`FrameSeries::pvd_name`]).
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
#[derive(Debug)]
pub struct FrameSeries {
    folder: OutputFolder,
    stem: String,
    /// (time in s, file name relative to `folder`) of every frame written.
    frames: Vec<(f64, String)>,
}

impl FrameSeries {
    /// A series of no frames yet, named `stem`, in `folder` (created if needed; an error if it
    /// cannot be created or written to).
    pub fn new(folder: impl Into<PathBuf>, stem: impl Into<String>) -> Result<Self, OutputError> {
        let folder = OutputFolder::create(&folder.into())?;
        folder.check_writable()?;
        Ok(Self::in_folder(folder, stem))
    }

    /// A series of no frames yet, named `stem`, written through the open `folder`.
    pub fn in_folder(folder: OutputFolder, stem: impl Into<String>) -> Self {
        Self {
            folder,
            stem: stem.into(),
            frames: Vec::new(),
        }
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
        let name = Self::frame_name(&self.stem, self.frames.len());
        let path = self
            .folder
            .write_atomically(&name, |w| write_legacy(w, particles))?;
        self.frames.push((time, name));
        let frames = &self.frames;
        self.folder
            .write_atomically(&Self::pvd_name(&self.stem), |w| write_pvd(w, frames))?;
        Ok(path)
    }

    /// The collection file, `folder/STEM.pvd`.
    pub fn pvd_path(&self) -> PathBuf {
        self.folder.join(&Self::pvd_name(&self.stem))
    }

    /// The folder that holds the frames and the .pvd.
    pub fn folder(&self) -> &Path {
        self.folder.path()
    }

    /// The file name of frame `index` of the series `stem`: `STEM_NNNNN.vtk` (five digits,
    /// more past 99999).
    ///
    /// ```
    /// assert_eq!(sph_core::io::FrameSeries::frame_name("frame", 17), "frame_00017.vtk");
    /// ```
    pub fn frame_name(stem: &str, index: usize) -> String {
        format!("{stem}_{index:05}.vtk")
    }

    /// The file name of the series' collection: `STEM.pvd`.
    pub fn pvd_name(stem: &str) -> String {
        format!("{stem}.pvd")
    }

    /// Number of frames written so far.
    pub fn len(&self) -> usize {
        self.frames.len()
    }

    /// True if no frame has been written yet.
    pub fn is_empty(&self) -> bool {
        self.frames.is_empty()
    }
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

    #[test]
    fn file_names_are_escaped_in_the_pvd() {
        assert_eq!(
            escape_attribute(r#"a&b<"c".vtk"#),
            "a&amp;b&lt;&quot;c&quot;.vtk"
        );
    }
}
