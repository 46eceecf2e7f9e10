//! Integration tests of sph-verify: the checks at test sizes, with their negative controls.

mod integration {
    mod kernels;
    mod report;
    mod simulate;
}
