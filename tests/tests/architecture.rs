//! The dependency rules of `ARCHITECTURE.md`, checked on the source tree:
//!
//! 1. the runtime never depends on the code generator;
//! 2. the expression graph and its passes know no robots (nothing of `resgen_runtime`);
//! 3. the symbolic derivation never calls the numeric algorithms (it reads the model only);
//! 4. the model, the spatial algebra, the algorithms and the dynamics interface know no file
//!    format (no parser, no I/O, no serde);
//! 5. observers and the simulator take dynamics and samples, never files (no `std::fs`, paths,
//!    serde, `io` or `parse`);
//! 6. no cycle between `io` and `sim`: `io` reads into the simulator's types, never the reverse.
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
        &["resgen_runtime::algorithms", "resgen_runtime::dynamics", "RuntimeDynamics", "resgen_runtime::Data"],
    );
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
