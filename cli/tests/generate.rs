//! End-to-end tests of `resgen generate` and `resgen info --ops`: the command reproduces a checked-in
//! crate byte for byte, points a standalone crate at the runtime, adds the identification regressors
//! with `--regressor`, and fails clearly on bad options.

use std::path::Path;
use std::process::{Command, Output};

use resgen_tests::workspace_root;

/// Runs the binary with `args` from the workspace root (so relative robot paths are as in the
/// checked-in crates' headers).
fn resgen<S: AsRef<std::ffi::OsStr>>(args: &[S]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_resgen"))
        .args(args)
        .current_dir(workspace_root())
        .output()
        .expect("the resgen binary runs")
}

/// Asserts success without a panic and returns stderr.
fn ok(out: &Output) -> String {
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "failed ({}): {stderr}", out.status);
    assert!(!stderr.contains("panicked"), "{stderr}");
    stderr
}

/// Asserts a failure with exit code 1, no panic, and every needle in stderr.
fn fails(out: &Output, needles: &[&str]) {
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "exit code; stderr: {stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    for n in needles {
        assert!(stderr.contains(n), "stderr lacks {n:?}: {stderr}");
    }
}

#[test]
fn generate_reproduces_the_checked_in_panda_crate() {
    let tmp = tempfile::tempdir().expect("temp dir");
    let out_dir = tmp.path().join("panda");
    let args = [
        "generate".as_ref(),
        "robots/panda.urdf".as_ref(),
        "--out".as_ref(),
        out_dir.as_os_str(),
        "--lock".as_ref(),
        "panda_finger_joint1=0".as_ref(),
        "--lock".as_ref(),
        "panda_finger_joint2=0".as_ref(),
    ];
    let stderr = ok(&resgen(&args));
    assert!(stderr.contains("generated panda (7 DoF, package resgen-panda)"), "{stderr}");
    assert!(stderr.contains("src/lib.rs written"), "{stderr}");
    assert!(stderr.lines().any(|l| l.trim_start().starts_with("mass_matrix")), "op table: {stderr}");

    let checked_in = workspace_root().join("generated").join("panda");
    let read = |p: &Path| std::fs::read(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    let lib = read(&out_dir.join("src").join("lib.rs"));
    assert!(lib == read(&checked_in.join("src").join("lib.rs")), "lib.rs differs from generated/panda/src/lib.rs");

    // Outside the workspace: standalone, with a relative path to this workspace's runtime.
    let cargo_toml = String::from_utf8(read(&out_dir.join("Cargo.toml"))).expect("UTF-8");
    assert!(cargo_toml.ends_with("\n[workspace]\n"), "{cargo_toml}");
    let line = cargo_toml.lines().find(|l| l.starts_with("resgen-runtime = ")).expect("runtime dependency");
    let rel = line.split('"').nth(1).expect("quoted path");
    assert!(!Path::new(rel).is_absolute(), "{line}");
    let runtime = std::fs::canonicalize(workspace_root().join("runtime")).expect("runtime dir");
    assert_eq!(std::fs::canonicalize(out_dir.join(rel)).expect("the path resolves"), runtime);
    // Otherwise identical to the checked-in Cargo.toml.
    let normalized = cargo_toml.replace(rel, "../../runtime").replace("\n[workspace]\n", "");
    assert_eq!(normalized, String::from_utf8(read(&checked_in.join("Cargo.toml"))).expect("UTF-8"));

    // A second run writes nothing.
    let stderr = ok(&resgen(&args));
    assert!(stderr.contains("Cargo.toml unchanged, src/lib.rs unchanged"), "{stderr}");
}

#[test]
fn generate_options_and_errors() {
    let tmp = tempfile::tempdir().expect("temp dir");
    let out_dir = tmp.path().join("my_arm");
    let robot = "robots/double_pendulum.urdf";
    let stderr = ok(&resgen(&["generate".as_ref(), robot.as_ref(), "--out".as_ref(), out_dir.as_os_str()]));
    assert!(stderr.contains("package resgen-my-arm"), "{stderr}");
    let named = tmp.path().join("named");
    let args = ["generate".as_ref(), robot.as_ref(), "--out".as_ref(), named.as_os_str(), "--name".as_ref()];
    ok(&resgen(&[&args[..], &["custom_pkg".as_ref()]].concat()));
    let toml = std::fs::read_to_string(named.join("Cargo.toml")).expect("Cargo.toml");
    assert!(toml.contains("name = \"custom_pkg\""), "{toml}");
    fails(&resgen(&[&args[..], &["not a name".as_ref()]].concat()), &["--name", "not a name"]);

    let file = tmp.path().join("a_file");
    std::fs::write(&file, "x").expect("write");
    fails(
        &resgen(&["generate".as_ref(), robot.as_ref(), "--out".as_ref(), file.join("sub").as_os_str()]),
        &["a_file", "cannot create the output directory"],
    );
    fails(&resgen(&["generate", "robots/no_such_robot.urdf", "--out", "/tmp/unused"]), &["no_such_robot.urdf"]);
    let out = resgen(&["generate", robot]);
    assert_eq!(out.status.code(), Some(2), "--out is required");
    assert!(String::from_utf8_lossy(&out.stderr).contains("--out"));
}

#[test]
fn generate_regressor_adds_the_identification_functions() {
    let tmp = tempfile::tempdir().expect("temp dir");
    let (plain, with) = (tmp.path().join("plain"), tmp.path().join("with"));
    let robot = "robots/double_pendulum.urdf";
    ok(&resgen(&["generate".as_ref(), robot.as_ref(), "--out".as_ref(), plain.as_os_str()]));
    let args = ["generate".as_ref(), robot.as_ref(), "--out".as_ref(), with.as_os_str(), "--regressor".as_ref()];
    let stderr = ok(&resgen(&args));
    for f in ["regressor", "momentum_regressor", "beta_regressor"] {
        assert!(stderr.lines().any(|l| l.split_whitespace().next() == Some(f)), "op table lacks {f}: {stderr}");
    }
    let read = |d: &Path| std::fs::read_to_string(d.join("src").join("lib.rs")).expect("lib.rs");
    let (a, b) = (read(&plain), read(&with));
    assert!(
        b.lines().next().is_some_and(|l| l.ends_with("from robots/double_pendulum.urdf --regressor; do not edit."))
    );
    // Two bodies, two joints: 10 · 2 + 3 · 2 standard parameters; the base regressors on the
    // independent columns of the base-parameter computation.
    for item in [
        "pub const PARAMS: usize = 26;",
        "pub const PARAM_NAMES: [&str; PARAMS] = [",
        "pub const STANDARD_PARAMETERS: [f64; PARAMS] = [",
        "pub fn regressor(",
        "pub fn regressor_with_signs(",
        "pub fn coulomb_signs(qd: &[f64; DOF]) -> [f64; DOF]",
        "pub fn momentum_regressor(q: &[f64; DOF], qd: &[f64; DOF]) -> SMatrix<f64, DOF, PARAMS>",
        "pub fn beta_regressor(q: &[f64; DOF], qd: &[f64; DOF]) -> SMatrix<f64, DOF, PARAMS>",
        "pub const BASE_PARAMS: usize = ",
        "pub const BASE_COLUMNS: [usize; BASE_PARAMS] = [",
        "pub const BASE_PARAMETERS: [f64; BASE_PARAMS] = [",
        "pub fn base_regressor(",
        "pub fn base_momentum_regressor(",
        "pub fn base_beta_regressor(",
    ] {
        assert!(b.contains(item) && !a.contains(item), "{item}");
    }
    // Fewer base parameters than standard ones (a planar chain regroups most of them).
    let base: usize = b
        .lines()
        .find_map(|l| l.strip_prefix("pub const BASE_PARAMS: usize = "))
        .and_then(|v| v.trim_end_matches(';').parse().ok())
        .expect("BASE_PARAMS");
    assert!(base > 0 && base < 26, "{base}");
    // Everything of the default crate is still there, unchanged (but the lines naming the source).
    let lines: std::collections::HashSet<&str> = b.lines().collect();
    let missing: Vec<&str> = a.lines().filter(|l| !l.contains(robot) && !lines.contains(l)).collect();
    assert!(missing.is_empty(), "{missing:?}");

    // Of the rigid model only.
    let sidecar = workspace_root().join("robots").join("ur5.elastic.toml");
    let e = tmp.path().join("e");
    let args = ["generate".as_ref(), "robots/ur5.urdf".as_ref(), "--out".as_ref(), e.as_os_str()];
    let out = resgen(&[&args[..], &["--regressor".as_ref(), "--elastic".as_ref(), sidecar.as_os_str()]].concat());
    assert_eq!(out.status.code(), Some(2), "--regressor with --elastic");
    assert!(String::from_utf8_lossy(&out.stderr).contains("--elastic"));
}

#[test]
fn info_ops_lists_every_dynamics_function_and_the_kinematics() {
    let out = resgen(&["info", "robots/ur5.urdf", "--ops"]);
    ok(&out);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("\njoints"), "the usual info comes first:\n{text}");
    let section: Vec<&str> = text.lines().skip_while(|l| !l.starts_with("operations")).collect();
    assert!(!section.is_empty(), "no operations section:\n{text}");
    assert_eq!(
        section[1].split_whitespace().collect::<Vec<_>>(),
        ["function", "add", "mul", "div", "sin/cos", "total"]
    );
    for f in [
        "mass_matrix",
        "coriolis_matrix",
        "coriolis_vector",
        "coriolis_transpose_qd",
        "gravity",
        "beta",
        "inverse_dynamics",
        "kinetic_energy",
        "potential_energy",
        "residual_terms",
        "frame_pose[..]",
        "frame_jacobian[..]",
        "kinematics,",
    ] {
        let row = section.iter().find(|l| l.split_whitespace().next() == Some(f));
        let row = row.unwrap_or_else(|| panic!("no row {f}:\n{text}"));
        let n: Vec<usize> = row.split_whitespace().rev().take(5).filter_map(|c| c.parse().ok()).collect();
        assert_eq!(n.len(), 5, "{row}");
        // Reversed: total, sin/cos, div, mul, add.
        assert_eq!(n[0], n[1] + n[2] + n[3] + n[4], "total of {row}");
        assert!(n[0] > 0, "{row}");
    }
    // Without --ops there is no such section.
    let plain = resgen(&["info", "robots/ur5.urdf"]);
    assert!(!String::from_utf8_lossy(&plain.stdout).contains("operations of the generated functions"));
}

/// A DH table of `n` revolute links with mass (a serial chain of `n` DoF).
fn dh_chain(n: usize) -> String {
    let mut s = format!("name = \"chain{n}\"\nconvention = \"standard\"\ngravity = [0.0, 0.0, -9.81]\n");
    for i in 0..n {
        s.push_str(&format!(
            "\n[[link]]\nname = \"link{i}\"\njoint = \"revolute\"\na = 0.1\nalpha = 0.3\nd = 0.05\ntheta = 0.0\noffset = 0.0\nmass = 1.0\ncom = [0.05, 0.0, 0.0]\ninertia = [0.01, 0.01, 0.01, 0.0, 0.0, 0.0]\n"
        ));
    }
    s
}

#[test]
fn generate_refuses_a_crate_estimated_beyond_the_size_limit_before_deriving() {
    let tmp = tempfile::tempdir().expect("temp dir");
    let robot = tmp.path().join("chain200.toml");
    std::fs::write(&robot, dh_chain(200)).expect("write");
    let out_dir = tmp.path().join("chain200");
    let args = ["generate".as_ref(), robot.as_os_str(), "--out".as_ref(), out_dir.as_os_str()];
    let start = std::time::Instant::now();
    let out = resgen(&args);
    // The guard trips on the tree structure: a derivation of 200 DoF would take minutes.
    assert!(start.elapsed().as_secs() < 20, "took {:?}", start.elapsed());
    fails(
        &out,
        &["chain200", "200 DoF", "estimated at", "beyond the limit of 64 MB", "--max-size", "--lock", "runtime"],
    );
    assert!(!out_dir.exists(), "nothing is written when the guard trips");

    // A lower limit refuses a smaller robot too; the limit is the one given.
    let small = tmp.path().join("chain3.toml");
    std::fs::write(&small, dh_chain(3)).expect("write");
    let small_out = tmp.path().join("chain3");
    let small_args = ["generate".as_ref(), small.as_os_str(), "--out".as_ref(), small_out.as_os_str()];
    ok(&resgen(&small_args));
    fails(&resgen(&[&small_args[..], &["--max-size".as_ref(), "0".as_ref()]].concat()), &["beyond the limit of 0 MB"]);
}

#[test]
fn generate_writes_the_checked_in_closed_loop_crate_and_refuses_the_tree_options() {
    let tmp = tempfile::tempdir().expect("temp dir");
    let out_dir = tmp.path().join("sr400");
    let args = ["generate".as_ref(), "robots/sr400.par".as_ref(), "--out".as_ref(), out_dir.as_os_str()];
    let stderr = ok(&resgen(&args));
    let summary = "generated SR400 (closed loop: 8 tree joints, 1 cut joint, 6 active DoF; package resgen-sr400)";
    assert!(stderr.contains(summary), "{stderr}");
    for function in ["closure_error", "constraint_jacobian", "constraint_bias"] {
        assert!(stderr.lines().any(|l| l.trim_start().starts_with(function)), "op table lacks {function}: {stderr}");
    }
    let read = |p: &Path| std::fs::read(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    let checked_in = workspace_root().join("generated").join("sr400").join("src").join("lib.rs");
    assert!(read(&out_dir.join("src").join("lib.rs")) == read(&checked_in), "lib.rs differs from generated/sr400");
    for (option, value) in
        [("--regressor", None), ("--elastic", Some("robots/panda.elastic.toml")), ("--params", Some("MODEL.json"))]
    {
        let dir = tmp.path().join("refused");
        let mut args = vec!["generate", "robots/sr400.par", "--out", dir.to_str().expect("utf-8 path"), option];
        args.extend(value);
        fails(&resgen(&args), &[&format!("resgen generate {option}"), "robots/sr400.par is a closed-loop robot"]);
        assert!(!dir.exists(), "{option}: nothing is written");
    }
}
