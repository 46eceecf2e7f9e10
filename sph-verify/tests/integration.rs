//! Integration tests of sph-verify: the checks at test sizes, with their negative controls.

mod integration {
    mod advise;
    mod density;
    mod divergence;
    mod divergence_errors;
    mod divergence_fields;
    mod drift;
    mod dynamics_clustering;
    mod dynamics_dam_break;
    mod dynamics_damping;
    mod dynamics_stability;
    mod hydrostatic;
    mod impact;
    mod impact_metrics;
    mod impact_reference;
    mod kernels;
    mod momentum;
    mod pages;
    mod plot;
    mod quadrature;
    mod registry;
    mod reliability;
    mod report;
    mod run_folder;
    mod simulate;
    mod solvers;
    mod survival;
    mod table;
}
