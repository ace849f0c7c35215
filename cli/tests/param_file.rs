//! `--param-file FILE`: the symbolic parameters of a `.par` file from a file of `NAME = VALUE`
//! lines, with `--param` beside it; a name in both, or a bad line, is an error naming it.

use std::path::PathBuf;
use std::process::{Command, Output};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn resgen(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_resgen")).current_dir(root()).args(args).output().expect("run resgen")
}

const SYMBOLIC: &str = "runtime/tests/par/symbolic.par";

#[test]
fn a_parameter_file_gives_the_symbols_values() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("sym.params");
    std::fs::write(&file, "# the 3R arm's last link and gravity\nD3 = 0.45\nG3 = -9.81\n").unwrap();
    let file = file.to_str().unwrap();
    let with_file = resgen(&["info", SYMBOLIC, "--param-file", file]);
    assert!(with_file.status.success(), "{}", String::from_utf8_lossy(&with_file.stderr));
    let with_flags = resgen(&["info", SYMBOLIC, "--param", "D3=0.45", "--param", "G3=-9.81"]);
    assert_eq!(with_file.stdout, with_flags.stdout);
    // Half in the file, half on the command line.
    let half = dir.path().join("half.params");
    std::fs::write(&half, "D3 = 0.45\n").unwrap();
    let mixed = resgen(&["info", SYMBOLIC, "--param-file", half.to_str().unwrap(), "--param", "G3=-9.81"]);
    assert_eq!(mixed.stdout, with_flags.stdout);
    // A name in both is an error naming it; so is a bad line.
    let both = resgen(&["info", SYMBOLIC, "--param-file", file, "--param", "D3=0.5"]);
    assert_eq!(both.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&both.stderr);
    assert!(stderr.contains("--param D3") && stderr.contains("given by the parameter file"), "{stderr}");
    std::fs::write(dir.path().join("bad.params"), "D3 = 0.45\nG3 minus 9.81\n").unwrap();
    let bad = resgen(&["info", SYMBOLIC, "--param-file", dir.path().join("bad.params").to_str().unwrap()]);
    assert_eq!(bad.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&bad.stderr);
    assert!(stderr.contains("bad.params") && stderr.contains("line 2"), "{stderr}");
}
