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
