//! Uniform-grid neighbour search (in progress).
