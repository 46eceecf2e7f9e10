//! The checks: each a folder with its configuration, its run (a library function returning a
//! result struct, used by the report binary and by the tests) and its report writer.

pub mod hydrostatic;
pub mod kernels;
pub mod momentum;
