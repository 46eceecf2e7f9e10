//! sph-core's modules stack in layers without a cycle: the module graph read from `src/`
//! (which top-level module names which) is acyclic, no module names one of a layer above its
//! own and each layer names the one below; a control shows that the cycle finder finds a
//! cycle in a small graph that has one.

use std::collections::{BTreeMap, BTreeSet};
use std::fs;
use std::path::{Path, PathBuf};

/// sph-core's top-level modules by layer, lowest first: a module may name modules of its own
/// layer and of those below, never of one above.
const LAYERS: [&[&str]; 5] = [
    // The foundations: particles, geometry, the neighbour grid, and the physical laws whose
    // options the configuration holds.
    &[
        "domain",
        "eos",
        "geometry",
        "lattice",
        "mls",
        "neighbours",
        "particles",
        "periodic",
        "pressure",
        "viscosity",
    ],
    // The configuration: the parameters, their option types, validation and `ParamError`.
    &["params"],
    // The algorithms.
    &[
        "boundary",
        "continuity",
        "diagnostics",
        "forces",
        "incompressible",
        "neighbour_list",
        "probes",
        "relaxation",
        "solver",
    ],
    // The scene and the run, with its output and warnings.
    &["io", "scene", "simulation", "warnings"],
    // The survival kit.
    &["survival"],
];

/// Which other modules each module names.
type Graph = BTreeMap<String, BTreeSet<String>>;

/// The graph of sph-core's top-level modules (those lib.rs declares): module `a` names
/// module `b` if `a`'s files (`src/a.rs`, everything under `src/a/`) hold a path `crate::b`,
/// a `use crate::{..}` group with an item `b`, or either with a name lib.rs re-exports from
/// `b` (`pub use b::{..}`). Comment lines and the `#[cfg(test)] mod tests` module (the last
/// item of a file: clippy's `items_after_test_module`) are left out.
fn module_graph() -> Graph {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let lib = fs::read_to_string(src.join("lib.rs")).unwrap();
    let modules: BTreeSet<String> = lib
        .lines()
        .filter_map(|line| {
            let line = line.trim().strip_prefix("pub ").unwrap_or(line.trim());
            Some(line.strip_prefix("mod ")?.strip_suffix(';')?.to_owned())
        })
        .collect();
    // The module each name at the root is: a module's own, or the one it is re-exported from
    // (`pub use b::{X, Y as Z}`: X and Z are b's).
    let mut home: BTreeMap<&str, &str> = modules.iter().map(|m| (m.as_str(), m.as_str())).collect();
    for export in lib.split("pub use ").skip(1) {
        let export = export.split(';').next().unwrap();
        if let Some((module, names)) = export.split_once("::")
            && let Some(module) = modules.get(module)
        {
            for name in names.split(|c| "{},".contains(c)) {
                if let Some(name) = name.split_whitespace().last() {
                    home.insert(name, module);
                }
            }
        }
    }
    modules
        .iter()
        .map(|module| {
            let names = rust_files(&src, module)
                .iter()
                .flat_map(|file| crate_names(&code(&fs::read_to_string(file).unwrap())))
                .filter_map(|name| home.get(name.as_str()))
                .filter(|&&other| other != module)
                .map(|other| other.to_string())
                .collect();
            (module.clone(), names)
        })
        .collect()
}

/// Module `module`'s files: `src/module.rs` and every `.rs` file under `src/module/`.
fn rust_files(src: &Path, module: &str) -> Vec<PathBuf> {
    let mut files = vec![src.join(format!("{module}.rs"))];
    let mut folders = vec![src.join(module)];
    while let Some(folder) = folders.pop() {
        for entry in fs::read_dir(&folder).into_iter().flatten() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                folders.push(path);
            } else if path.extension().is_some_and(|e| e == "rs") {
                files.push(path);
            }
        }
    }
    files.retain(|file| file.is_file());
    files
}

/// `text` without its tests module and its comment lines.
fn code(text: &str) -> String {
    let text = text.split("#[cfg(test)]\nmod tests").next().unwrap();
    text.lines()
        .filter(|line| !line.trim_start().starts_with("//"))
        .collect::<Vec<_>>()
        .join("\n")
}

/// The first segment after each `crate::` in `code`: of the path, or of each item of a
/// `crate::{..}` group.
fn crate_names(code: &str) -> Vec<String> {
    let first_segment = |path: &str| {
        let path = path.trim_start();
        let end = path
            .find(|c: char| !(c.is_alphanumeric() || c == '_'))
            .unwrap_or(path.len());
        path[..end].to_owned()
    };
    let mut names = Vec::new();
    for after in code.split("crate::").skip(1) {
        let Some(group) = after.strip_prefix('{') else {
            names.push(first_segment(after));
            continue;
        };
        // The group's items, split at its top-level commas, up to its closing brace.
        let (mut depth, mut start) = (0, 0);
        for (i, c) in group.char_indices() {
            match c {
                '{' => depth += 1,
                '}' if depth > 0 => depth -= 1,
                ',' | '}' if depth == 0 => {
                    names.push(first_segment(&group[start..i]));
                    start = i + 1;
                    if c == '}' {
                        break;
                    }
                }
                _ => {}
            }
        }
    }
    names
}

/// A cycle of `graph` as the modules along it, if it has one: a depth-first search that
/// meets a module still on its path has gone round a cycle.
fn find_cycle(graph: &Graph) -> Option<Vec<String>> {
    fn visit<'a>(
        module: &'a str,
        graph: &'a Graph,
        path: &mut Vec<&'a str>,
        done: &mut BTreeSet<&'a str>,
    ) -> Option<Vec<String>> {
        if let Some(start) = path.iter().position(|&m| m == module) {
            return Some(path[start..].iter().map(|m| m.to_string()).collect());
        }
        if !done.insert(module) {
            return None;
        }
        path.push(module);
        let cycle = graph
            .get(module)
            .into_iter()
            .flatten()
            .find_map(|next| visit(next, graph, path, done));
        path.pop();
        cycle
    }
    let mut done = BTreeSet::new();
    graph
        .keys()
        .find_map(|module| visit(module, graph, &mut Vec::new(), &mut done))
}

/// No module reaches itself through the modules it names; the failure prints the cycle.
#[test]
fn sph_cores_modules_name_each_other_without_a_cycle() {
    let graph = module_graph();
    let cycle = find_cycle(&graph);
    assert!(cycle.is_none(), "a cycle: {cycle:?}; the graph: {graph:#?}");
}

/// Every module has its layer in [`LAYERS`] and names only modules of its own layer and of
/// those below, and each layer names one of the layer below: the foundations, the
/// configuration, the algorithms, the scene and the run, the survival kit.
#[test]
fn each_layer_names_only_its_own_and_the_layers_below_and_names_the_one_below() {
    let graph = module_graph();
    let layer = |module: &str| {
        LAYERS
            .iter()
            .position(|layer| layer.contains(&module))
            .unwrap_or_else(|| panic!("give module {module} its place in LAYERS"))
    };
    for (module, names) in &graph {
        for name in names {
            assert!(
                layer(name) <= layer(module),
                "{module} (layer {}) names {name}, of the layer above it ({})",
                layer(module),
                layer(name)
            );
        }
    }
    for (above, modules) in LAYERS.iter().enumerate().skip(1) {
        assert!(
            modules
                .iter()
                .any(|&m| graph[m].iter().any(|name| layer(name) == above - 1)),
            "layer {above} ({modules:?}) names nothing of the layer below: {graph:#?}"
        );
    }
}

/// The control: the cycle finder finds the cycle of a small graph, and none once it is cut;
/// the parse finds the modules a path or a (nested) `use` group names.
#[test]
fn the_cycle_finder_finds_the_cycle_of_a_graph_that_has_one() {
    let graph = |edges: &[(&str, &str)]| {
        let mut graph = Graph::new();
        for (from, to) in edges {
            graph.entry(to.to_string()).or_default();
            graph
                .entry(from.to_string())
                .or_default()
                .insert(to.to_string());
        }
        graph
    };
    let cyclic = graph(&[("a", "b"), ("b", "c"), ("c", "a"), ("c", "d")]);
    assert_eq!(
        find_cycle(&cyclic),
        Some(vec!["a".into(), "b".into(), "c".into()])
    );
    let cut = graph(&[("a", "b"), ("b", "c"), ("a", "c"), ("c", "d")]);
    assert_eq!(find_cycle(&cut), None);
    let names = crate_names("use crate::{a::X, b::{Y, Z}, C};\nlet x = crate::d::f();");
    assert_eq!(names, ["a", "b", "C", "d"]);
}
