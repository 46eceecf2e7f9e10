//! Integration tests of sph-core, one binary with a module per concept.

mod integration {
    mod determinism;
    mod io;
    mod neighbours;
    mod physics;
    mod scene;
}
