//! Output: atomic file writes, and particle states as CSV, VTK and VTK frame series.

mod atomic;
mod csv;
mod fields;
mod series;
mod vtk;

pub use self::csv::write_csv;
pub use atomic::{OutputError, WRITE_PROBE, ensure_folder, temporary_path, write_atomically};
pub use series::FrameSeries;
pub use vtk::write_vtk;
