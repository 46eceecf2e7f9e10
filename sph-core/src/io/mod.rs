//! Output: atomic file writes through open folders, particle states as CSV, VTK and VTK frame
//! series, and probe time series as CSV.

mod atomic;
mod csv;
mod fields;
mod folder;
mod probes;
mod series;
mod vtk;

pub use self::csv::{write_csv, write_csv_rows};
pub use atomic::{OutputError, ensure_folder, write_atomically, write_new_atomically};
pub use folder::{Entry, EntryKind, OutputFolder};
pub use probes::ProbeFile;
pub use series::FrameSeries;
pub use vtk::write_vtk;
