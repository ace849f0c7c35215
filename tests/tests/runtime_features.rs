//! A generated crate with its default features (`std`, `runtime`) costs resgen-runtime's core only:
//! nalgebra and the `Dynamics` interface, not the robot-file parsers or the file formats
//! (`cargo tree -p resgen-panda -e normal`, offline).

use std::collections::BTreeSet;
use std::process::Command;

#[test]
fn a_generated_crate_does_not_depend_on_the_parsers() {
    let manifest = concat!(env!("CARGO_MANIFEST_DIR"), "/../Cargo.toml");
    let out = Command::new(env!("CARGO"))
        .args(["tree", "--offline", "--manifest-path", manifest, "-p", "resgen-panda", "-e", "normal"])
        .args(["--prefix", "none", "--format", "{p}"])
        .output()
        .expect("cargo tree runs");
    assert!(out.status.success(), "cargo tree failed: {}", String::from_utf8_lossy(&out.stderr));
    let tree = String::from_utf8_lossy(&out.stdout);
    let packages: BTreeSet<&str> = tree.lines().filter_map(|l| l.split_whitespace().next()).collect();
    assert!(packages.contains("resgen-runtime") && packages.contains("nalgebra"), "{tree}");
    for dependency in ["urdf-rs", "roxmltree", "toml", "serde_json", "serde"] {
        assert!(
            !packages.contains(dependency),
            "resgen-panda with its default features depends on {dependency}; resgen-runtime's default \
             features must stay the core:\n{tree}"
        );
    }
}
