//! The checks: each a library function returning a result struct, used by the report binary
//! and by the tests.

pub mod divergence;
pub mod drift;
pub mod hydrostatic;
pub mod kernels;
pub mod momentum;
