//! Integration tests of sph-core, one binary with a module per concept.

mod integration {
    mod advice;
    mod blow_up;
    mod continuity;
    mod determinism;
    mod ids;
    mod incompressible;
    mod io;
    mod layers;
    mod limits;
    mod neighbour_list;
    mod neighbours;
    mod periodic;
    mod periodic_solver;
    mod physics;
    mod probes;
    mod readme;
    mod relaxation;
    mod reliability;
    mod scene;
    mod simulation;
    mod survival;
    mod walls;
}
