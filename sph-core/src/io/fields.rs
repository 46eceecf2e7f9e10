//! What both particle writers name the same way: the scalar fields and the particle kinds.

use crate::{Kind, Particles};

/// The per-particle scalars written to every output file, in column order.
pub(super) fn scalar_fields<V>(particles: &Particles<V>) -> [(&'static str, &[f64]); 3] {
    [
        ("density", &particles.density),
        ("pressure", &particles.pressure),
        ("mass", &particles.mass),
    ]
}

/// The integer code of a kind in VTK files: 0 fluid, 1 wall.
pub(super) fn kind_code(kind: Kind) -> i32 {
    match kind {
        Kind::Fluid => 0,
        Kind::Wall => 1,
    }
}

/// The name of a kind in CSV files.
pub(super) fn kind_name(kind: Kind) -> &'static str {
    match kind {
        Kind::Fluid => "fluid",
        Kind::Wall => "wall",
    }
}
