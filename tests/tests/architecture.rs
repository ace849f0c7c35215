//! The dependency rules of `ARCHITECTURE.md`, checked on the source tree:
//!
//! 1. the runtime never depends on the code generator;
//! 2. the expression graph and its passes know no robots (nothing of `resgen_runtime`);
//! 3. the symbolic derivation never calls the numeric algorithms (it reads the model only, or a
//!    Lagrangian model file's parsed energies);
//! 4. the model, the spatial algebra, the algorithms and the dynamics interface know no file
//!    format (no parser, no I/O, no serde);
//! 5. observers and the simulator take dynamics and samples, never files (no `std::fs`, paths,
//!    serde, `io` or `parse`);
//! 6. no cycle between `io` and `sim`: `io` reads into the simulator's types, never the reverse;
//! 7. one home per interface: the dynamics interface's errors and checks are defined in
//!    `runtime/src/dynamics/` only, the RNG in `runtime/src/rng.rs` only;
//! 8. errors are typed: no `Result<_, String>` in a library crate.
//!
//! Comments are ignored (documentation may mention anything); string literals are not, so an
//! emitted `use` inside a `quote!` would count (none of the checked modules emits code).

use std::path::{Path, PathBuf};

fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// Every `.rs` file under `dir` (or `dir` itself if it is a file), sorted.
fn sources(dir: &str) -> Vec<PathBuf> {
    fn walk(p: &Path, out: &mut Vec<PathBuf>) {
        if p.is_dir() {
            let mut entries: Vec<PathBuf> =
                std::fs::read_dir(p).expect("readable source directory").map(|e| e.expect("entry").path()).collect();
            entries.sort();
            for e in entries {
                walk(&e, out);
            }
        } else if p.extension().is_some_and(|e| e == "rs") {
            out.push(p.to_path_buf());
        }
    }
    let root = workspace().join(dir);
    assert!(root.exists(), "{} does not exist: update this test with the layout", root.display());
    let mut out = Vec::new();
    walk(&root, &mut out);
    out
}

/// The code of a file without its comments: `//` to the end of a line (doc comments included).
fn code(path: &Path) -> Vec<(usize, String)> {
    let text = std::fs::read_to_string(path).expect("readable source file");
    text.lines()
        .enumerate()
        .map(|(i, line)| {
            let code = match line.find("//") {
                Some(k) if !line[..k].contains('"') => &line[..k],
                _ => line,
            };
            (i + 1, code.to_string())
        })
        .filter(|(_, c)| !c.trim().is_empty())
        .collect()
}

/// Asserts that no code line of the files under `dirs` contains any of `forbidden`.
fn forbid(rule: &str, dirs: &[&str], forbidden: &[&str]) {
    let mut hits = Vec::new();
    for dir in dirs {
        for file in sources(dir) {
            for (line, c) in code(&file) {
                for f in forbidden {
                    if c.contains(f) {
                        hits.push(format!("{}:{line}: `{f}` in: {}", file.display(), c.trim()));
                    }
                }
            }
        }
    }
    assert!(hits.is_empty(), "rule broken: {rule}\n{}", hits.join("\n"));
}

#[test]
fn the_runtime_never_depends_on_the_code_generator() {
    let manifest = std::fs::read_to_string(workspace().join("runtime/Cargo.toml")).expect("runtime/Cargo.toml");
    assert!(!manifest.contains("resgen-codegen"), "runtime/Cargo.toml names resgen-codegen");
    forbid("the runtime never depends on the code generator", &["runtime/src"], &["resgen_codegen"]);
}

#[test]
fn the_expression_graph_knows_no_robots() {
    forbid(
        "the expression graph and its passes know no robots",
        &["codegen/src/ir", "codegen/src/passes"],
        &["resgen_runtime", "crate::model", "crate::emit", "Robot"],
    );
}

#[test]
fn the_symbolic_derivation_never_calls_the_numeric_algorithms() {
    forbid(
        "the symbolic derivation never calls the numeric algorithms",
        &["codegen/src/model", "codegen/src/ir", "codegen/src/passes"],
        &["RuntimeDynamics", "algorithms::", "dynamics::"],
    );
    // Of the runtime, the derivation may name the model, the spatial algebra and a Lagrangian
    // model file's parsed energies (the model of a system given by its Lagrangian), nothing else.
    let allowed = [
        "resgen_runtime::Robot",
        "resgen_runtime::model::",
        "resgen_runtime::spatial::",
        "resgen_runtime::parse::lagrangian::",
    ];
    let mut hits = Vec::new();
    for file in sources("codegen/src/model") {
        for (line, c) in code(&file) {
            let mut rest = c.as_str();
            while let Some(k) = rest.find("resgen_runtime::") {
                let tail = &rest[k..];
                if !allowed.iter().any(|a| tail.starts_with(a)) {
                    hits.push(format!("{}:{line}: {}", file.display(), c.trim()));
                }
                rest = &tail["resgen_runtime::".len()..];
            }
        }
    }
    assert!(hits.is_empty(), "the derivation uses more of the runtime than the model:\n{}", hits.join("\n"));
}

#[test]
fn the_model_knows_no_file_format() {
    forbid(
        "the model, spatial algebra, algorithms and dynamics interface know no file format",
        &["runtime/src/model", "runtime/src/spatial.rs", "runtime/src/algorithms", "runtime/src/dynamics"],
        &["crate::parse", "crate::io", "serde", "std::fs", "roxmltree", "urdf_rs", "toml::"],
    );
}

#[test]
fn observers_take_dynamics_never_files() {
    forbid(
        "observers and the simulator take dynamics and samples, never files",
        &["runtime/src/observers", "runtime/src/sim"],
        &["std::fs", "std::path", "Path", "serde", "crate::io", "crate::parse", "File::"],
    );
}

#[test]
fn io_and_sim_form_no_cycle() {
    forbid("sim never imports io", &["runtime/src/sim"], &["crate::io", "io::log", "io::scenario"]);
}

/// Files under `dir` (recursively) that define `item` (`struct X`, `enum X`, `fn x`, `type X`).
fn definitions(dir: &str, item: &str) -> Vec<String> {
    let mut out = Vec::new();
    for file in sources(dir) {
        for (line, c) in code(&file) {
            let t = c.trim_start();
            let t = t.strip_prefix("pub(crate) ").or_else(|| t.strip_prefix("pub ")).unwrap_or(t);
            if t.starts_with(item) && t[item.len()..].starts_with(|ch: char| !ch.is_alphanumeric() && ch != '_') {
                out.push(format!("{}:{line}", file.display()));
            }
        }
    }
    out
}

#[test]
fn one_home_per_interface() {
    let homes = [
        ("struct DimensionError", "runtime/src/dynamics/"),
        ("struct NonFinite", "runtime/src/dynamics/"),
        ("fn check_len", "runtime/src/dynamics/"),
        ("fn check_body", "runtime/src/dynamics/"),
        ("fn check_matrix", "runtime/src/dynamics/"),
        ("fn check_vector", "runtime/src/dynamics/"),
        ("fn check_finite", "runtime/src/dynamics/"),
        ("trait Dynamics", "runtime/src/dynamics/"),
        ("struct SplitMix64", "runtime/src/rng.rs"),
    ];
    for (item, home) in homes {
        let found = definitions("runtime/src", item);
        assert_eq!(found.len(), 1, "`{item}` must be defined once, in {home}: found at {found:?}");
        assert!(found[0].contains(home), "`{item}` is defined at {} instead of in {home}", found[0]);
    }
}

#[test]
fn library_errors_are_typed() {
    let mut hits = Vec::new();
    for dir in ["runtime/src", "codegen/src", "tests/src", "benches/src"] {
        for file in sources(dir) {
            for (line, c) in code(&file) {
                let compact: String = c.chars().filter(|ch| !ch.is_whitespace()).collect();
                if compact.contains("Result<") && (compact.contains(",String>") || compact.contains(",String)>")) {
                    hits.push(format!("{}:{line}: {}", file.display(), c.trim()));
                }
            }
        }
    }
    assert!(hits.is_empty(), "rule broken: errors are typed (no Result<_, String> in a library)\n{}", hits.join("\n"));
}
