//! Particle output: CSV and VTK (in progress).
