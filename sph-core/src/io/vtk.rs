//! Particle states as legacy VTK files for ParaView and splashsurf.
//!
//! The format is legacy VTK, `# vtk DataFile Version 3.0`, `BINARY` (big-endian, as the
//! legacy format prescribes), `DATASET UNSTRUCTURED_GRID` with one `VERTEX` cell per particle.
//! Points are always 3D (z = 0 in 2D); point data: `velocity` (double vector, vz = 0 in 2D),
//! `density`, `pressure`, `mass` (double scalars), `kind` (int scalar, 0 fluid, 1 wall) and
//! `id` (unsigned_int scalar, the stable [`Particles::id`]: point k of two frames is in general
//! not the same particle, the point with the same `id` is; select `id` as the Id array of
//! ParaView's *Temporal Particles To Pathlines* to draw a particle's path).
//!
//! Why legacy binary rather than VTU XML: ParaView reads it, and splashsurf reads it through
//! the vtkio crate, whose VTU reader cannot read raw appended binary data while its legacy
//! reader handles binary files; binary is compact and round-trips f64 bit-exactly; and the
//! format is a few header lines around raw big-endian arrays, written here without a
//! dependency. Version 3.0 (the pre-VTK 9 cell layout) is the one both VTK 9 and vtkio read.

use super::fields::{kind_code, scalar_fields};
use super::{OutputError, write_atomically};
use crate::{Particles, Vector};
use std::io::{self, Write};
use std::path::Path;

/// VTK's cell type code of a single vertex.
const VTK_VERTEX: i32 = 1;

/// Writes every particle of `particles` to the legacy VTK file `path` (atomically: the old
/// file stays if anything fails).
///
/// ```
/// use sph_core::{Kind, Particles, glam::DVec3, io::write_vtk};
/// # let dir = tempfile::tempdir().unwrap();
/// let mut particles = Particles::<DVec3>::new();
/// particles.push(Kind::Wall, DVec3::new(0.0, -0.1, 0.2), DVec3::ZERO, 0.01, 1000.0);
/// let path = dir.path().join("state.vtk");
/// write_vtk(&path, &particles).unwrap();
/// assert!(std::fs::read(&path).unwrap().starts_with(b"# vtk DataFile Version 3.0\n"));
/// ```
pub fn write_vtk<V: Vector>(path: &Path, particles: &Particles<V>) -> Result<(), OutputError> {
    write_atomically(path, |w| write_legacy(w, particles))
}

/// Writes `particles` as one legacy VTK file to `w`.
pub(super) fn write_legacy<V: Vector>(
    w: &mut dyn Write,
    particles: &Particles<V>,
) -> io::Result<()> {
    let n = particles.len();
    let cell_count = i32::try_from(n).map_err(|_| {
        io::Error::new(
            io::ErrorKind::InvalidInput,
            format!("{n} particles exceed the 32-bit indices of legacy VTK (write fewer)"),
        )
    })?;
    write!(w, "# vtk DataFile Version 3.0\nsph-lab particles\nBINARY\n")?;
    writeln!(w, "DATASET UNSTRUCTURED_GRID\nPOINTS {n} double")?;
    write_vectors(w, &particles.position)?;
    writeln!(w, "CELLS {n} {}", 2 * n)?;
    write_ints(w, (0..cell_count).flat_map(|i| [1, i]))?;
    writeln!(w, "CELL_TYPES {n}")?;
    write_ints(w, std::iter::repeat_n(VTK_VERTEX, n))?;
    writeln!(w, "POINT_DATA {n}\nVECTORS velocity double")?;
    write_vectors(w, &particles.velocity)?;
    for (name, values) in scalar_fields(particles) {
        writeln!(w, "SCALARS {name} double 1\nLOOKUP_TABLE default")?;
        write_doubles(w, values.iter().copied())?;
    }
    writeln!(w, "SCALARS kind int 1\nLOOKUP_TABLE default")?;
    write_ints(w, particles.kind.iter().map(|&k| kind_code(k)))?;
    writeln!(w, "SCALARS id unsigned_int 1\nLOOKUP_TABLE default")?;
    write_big_endian(w, particles.id.iter().map(|id| id.to_be_bytes()))
}

/// Vectors as big-endian xyz triples (z = 0 in 2D), then the newline that ends the block.
fn write_vectors<V: Vector>(w: &mut dyn Write, vectors: &[V]) -> io::Result<()> {
    write_doubles(w, vectors.iter().flat_map(|v| v.embed3().to_array()))
}

fn write_doubles(w: &mut dyn Write, values: impl Iterator<Item = f64>) -> io::Result<()> {
    write_big_endian(w, values.map(f64::to_be_bytes))
}

fn write_ints(w: &mut dyn Write, values: impl Iterator<Item = i32>) -> io::Result<()> {
    write_big_endian(w, values.map(i32::to_be_bytes))
}

/// Values already in big-endian bytes, then the newline that ends the block.
fn write_big_endian<const N: usize>(
    w: &mut dyn Write,
    values: impl Iterator<Item = [u8; N]>,
) -> io::Result<()> {
    for bytes in values {
        w.write_all(&bytes)?;
    }
    writeln!(w)
}
