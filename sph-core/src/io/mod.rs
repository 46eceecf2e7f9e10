//! Output: atomic file writes (and particle states as CSV and VTK).

mod atomic;

pub use atomic::{OutputError, ensure_folder, temporary_path, write_atomically};
