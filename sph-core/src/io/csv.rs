//! Particle states as CSV, one row per particle.
//!
//! Columns: `id, kind, x, y, [z], vx, vy, [vz], density, pressure, mass` (2D files have no z
//! columns). `id` is the particle's stable id ([`Particles::id`], its creation index, the
//! same in every file of a run however often the arrays were re-sorted), `kind` is `fluid`
//! or `wall`, the rest are in SI units as stored in [`Particles`]. Rows are in storage order
//! (grid-cell order after a re-sort): sort by `id` to compare two states. Numbers are written
//! in Rust's shortest form that reads back to the same f64, so a file round-trips
//! bit-exactly.

use super::fields::{kind_name, scalar_fields};
use super::{OutputError, write_atomically};
use crate::{Particles, Vector};
use std::io::{self, Write};
use std::path::Path;

const AXES: [&str; 3] = ["x", "y", "z"];

/// Writes every particle of `particles` to the CSV file `path` (atomically: the old file stays
/// if anything fails).
///
/// ```
/// use sph_core::{Kind, Particles, glam::DVec2, io::write_csv};
/// # let dir = tempfile::tempdir().unwrap();
/// let mut particles = Particles::<DVec2>::new();
/// particles.push(Kind::Fluid, DVec2::new(0.5, 1.0), DVec2::ZERO, 0.01, 1000.0);
/// let path = dir.path().join("state.csv");
/// write_csv(&path, &particles).unwrap();
/// let text = std::fs::read_to_string(&path).unwrap();
/// assert_eq!(text, "id,kind,x,y,vx,vy,density,pressure,mass\n0,fluid,0.5,1,0,0,1000,0,0.01\n");
/// ```
pub fn write_csv<V: Vector>(path: &Path, particles: &Particles<V>) -> Result<(), OutputError> {
    write_atomically(path, |w| write_csv_rows(w, particles))
}

/// Writes the CSV of `particles` ([`write_csv`]'s header and rows) to `w`, for a file written
/// through an [`OutputFolder`](super::OutputFolder).
pub fn write_csv_rows<V: Vector>(w: &mut dyn Write, particles: &Particles<V>) -> io::Result<()> {
    let mut out = csv::Writer::from_writer(w);
    out.write_record(header::<V>(particles))?;
    for i in 0..particles.len() {
        out.write_record(row(particles, i))?;
    }
    out.flush()
}

fn header<V: Vector>(particles: &Particles<V>) -> Vec<String> {
    let axes = &AXES[..V::DIM];
    let names = ["id", "kind"].iter().chain(axes).map(|&a| a.to_owned());
    let velocities = axes.iter().map(|a| format!("v{a}"));
    let scalars = scalar_fields(particles).map(|(name, _)| name.to_owned());
    names.chain(velocities).chain(scalars).collect()
}

fn row<V: Vector>(particles: &Particles<V>, i: usize) -> Vec<String> {
    let mut row = vec![
        particles.id[i].to_string(),
        kind_name(particles.kind[i]).to_owned(),
    ];
    for vector in [particles.position[i], particles.velocity[i]] {
        row.extend((0..V::DIM).map(|axis| vector.component(axis).to_string()));
    }
    row.extend(scalar_fields(particles).map(|(_, values)| values[i].to_string()));
    row
}
