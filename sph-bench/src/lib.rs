//! Shared inputs for the sph-lab benchmarks.
