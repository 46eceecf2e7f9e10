//! Integration tests of sph-core, one binary with a module per concept.

mod integration {
    mod io;
    mod neighbours;
}
