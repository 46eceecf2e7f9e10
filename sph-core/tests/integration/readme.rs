//! The README's library example is `sph-core/examples/dam_break.rs`, which `cargo test`
//! compiles: the copy in the README must be that file's code, line for line.

/// The marker that precedes the README's copy of an example.
const MARKER: &str = "<!-- example: sph-core/examples/dam_break.rs -->";

/// The code of the ```rust block after `marker` in `readme`, if there is one.
fn block_after<'a>(readme: &'a str, marker: &str) -> Option<&'a str> {
    let after = &readme[readme.find(marker)? + marker.len()..];
    let code = after.trim_start().strip_prefix("```rust\n")?;
    Some(&code[..code.find("```")?])
}

/// The example's code without its leading doc comment: from its first `use` on.
fn example_code(example: &str) -> &str {
    &example[example.find("\nuse ").map_or(0, |i| i + 1)..]
}

#[test]
fn the_readmes_library_example_is_the_compiled_example() {
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/..");
    let readme = std::fs::read_to_string(format!("{root}/README.md")).unwrap();
    let example = std::fs::read_to_string(format!("{root}/sph-core/examples/dam_break.rs"));
    let example = example.unwrap();
    let copy = block_after(&readme, MARKER).expect("the README has the example after its marker");
    assert_eq!(copy, example_code(&example));
    // Control: a copy that differs by one character is told apart.
    let edited = readme.replacen("Simulation::new(&scene)", "Simulation::new(&scene )", 1);
    assert_ne!(block_after(&edited, MARKER), Some(example_code(&example)));
}

/// The marker that precedes the README's scene of the recommended settings.
const SCENE_MARKER: &str = "<!-- scene: recommended -->";

/// The ```toml block after `marker` in `readme`, if there is one.
fn toml_after<'a>(readme: &'a str, marker: &str) -> Option<&'a str> {
    let after = &readme[readme.find(marker)? + marker.len()..];
    let code = after.trim_start().strip_prefix("```toml\n")?;
    Some(&code[..code.find("```")?])
}

/// The README's copy-paste scene loads, has the settings its "Recommended settings" list
/// names, and runs: its first steps, with the run's own checks (blow-up limits, the stable
/// step), succeed.
#[test]
fn the_readmes_recommended_scene_loads_with_the_recommended_settings_and_steps() {
    use sph_core::kernels::KernelSetName;
    use sph_core::{
        DensityFormulation, Eos, Integrator, PressureForm, PressureSolver, Scene, Simulation,
        WallTreatment,
    };
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/..");
    let readme = std::fs::read_to_string(format!("{root}/README.md")).unwrap();
    let text = toml_after(&readme, SCENE_MARKER).expect("the README has the recommended scene");
    let scene = Scene::from_toml_str(text).unwrap_or_else(|e| panic!("{e}"));
    let p = &scene.params;
    assert_eq!(p.kernel_set, KernelSetName::WendlandC2);
    assert_eq!(p.pressure_form, PressureForm::DensityWeighted);
    assert_eq!(p.density, DensityFormulation::Continuity);
    assert_eq!(p.eos, Eos::Linear);
    assert_eq!(p.integrator, Integrator::Leapfrog);
    assert_eq!(p.solver, PressureSolver::Wcsph);
    assert_eq!(p.walls, WallTreatment::Adami);
    let mut simulation = Simulation::new(&scene).unwrap();
    for _ in 0..5 {
        simulation.step().unwrap_or_else(|e| panic!("{e}"));
    }
    // Control: the same block with a misspelt kernel set is refused.
    let misspelt = text.replace("\"wendland-c2\"", "\"wendland\"");
    assert!(Scene::from_toml_str(&misspelt).is_err());
}

/// The user guide's annotated scene (docs/scenes.md, after its marker) is a valid scene, so
/// the reference cannot fall behind the parser: a renamed key or value fails here.
#[test]
fn the_user_guides_reference_scene_loads() {
    use sph_core::Scene;
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/..");
    let guide = std::fs::read_to_string(format!("{root}/docs/scenes.md")).unwrap();
    let text = toml_after(&guide, "<!-- scene: reference -->").expect("the guide's scene");
    Scene::from_toml_str(text).unwrap_or_else(|e| panic!("{e}"));
    // Control: an unknown key is refused.
    let unknown = text.replacen("spacing = ", "spaceing = ", 1);
    assert!(Scene::from_toml_str(&unknown).is_err());
}
