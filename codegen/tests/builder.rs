//! Configuration errors of the build-script [`Builder`]: each names what is configured wrong.

use resgen_codegen::{Builder, CodegenError};

fn robot_file() -> std::path::PathBuf {
    std::path::PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../robots/double_pendulum.urdf"))
}

#[test]
fn a_lock_before_any_robot_is_an_error_naming_it() {
    let dir = tempfile::tempdir().expect("tempdir");
    let err = Builder::new()
        .lock("joint1", 0.5)
        .robot(robot_file())
        .out_dir(dir.path())
        .emit_rerun_if_changed(false)
        .generate()
        .expect_err("the lock applies to no robot");
    assert!(matches!(&err, CodegenError::MissingRobot { option: "lock", name } if name == "joint1"), "{err:?}");
    let message = err.to_string();
    assert!(message.contains("lock(\"joint1\"") && message.contains("robot"), "{message}");
    assert!(!dir.path().join("double_pendulum.rs").exists(), "nothing is written");
}

#[test]
fn a_param_before_any_robot_is_an_error() {
    let err = Builder::new().param("L1", 0.3).out_dir("unused").generate().expect_err("no robot");
    assert!(matches!(&err, CodegenError::MissingRobot { option: "param", .. }), "{err:?}");
}

#[test]
fn without_out_dir_outside_a_build_script_the_error_says_so() {
    // Cargo does not set OUT_DIR when running tests.
    if std::env::var_os("OUT_DIR").is_some() {
        return;
    }
    let err = Builder::new().robot(robot_file()).emit_rerun_if_changed(false).generate().expect_err("no OUT_DIR");
    assert!(matches!(err, CodegenError::MissingOutDir), "{err:?}");
    assert!(err.to_string().contains("out_dir(..)"), "{err}");
}

#[test]
fn locks_apply_to_the_robot_added_last() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = Builder::new()
        .robot(robot_file())
        .lock("joint2", 0.25)
        .out_dir(dir.path())
        .emit_rerun_if_changed(false)
        .generate()
        .expect("generate");
    let text = std::fs::read_to_string(&out[0].path).expect("read");
    assert!(text.contains("pub const DOF: usize = 1;"), "joint2 is locked");
}

#[test]
fn the_regressor_option_adds_the_base_regressors() {
    let dir = tempfile::tempdir().expect("tempdir");
    let written =
        Builder::new().robot(robot_file()).regressor(true).out_dir(dir.path()).emit_rerun_if_changed(false).generate();
    let written = written.expect("generated");
    let text = std::fs::read_to_string(&written[0].path).expect("module");
    for item in
        ["pub const PARAMS: usize = 26;", "pub fn regressor(", "pub const BASE_PARAMETERS", "pub fn base_regressor("]
    {
        assert!(text.contains(item), "{item}");
    }
    let plain = tempfile::tempdir().expect("tempdir");
    let written = Builder::new().robot(robot_file()).out_dir(plain.path()).emit_rerun_if_changed(false).generate();
    let text = std::fs::read_to_string(&written.expect("generated")[0].path).expect("module");
    assert!(!text.contains("pub fn regressor("), "the regressor is opt-in");
}

#[test]
fn a_closed_loop_robot_gets_the_loop_functions_and_no_regressor() {
    let sr400 = std::path::PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../robots/sr400.par"));
    let dir = tempfile::tempdir().expect("tempdir");
    let written = Builder::new().robot(&sr400).out_dir(dir.path()).emit_rerun_if_changed(false).generate();
    let written = written.expect("generated");
    assert_eq!((written[0].module.as_str(), written[0].robot.as_str()), ("sr400", "SR400"));
    let text = std::fs::read_to_string(&written[0].path).expect("module");
    for item in [
        "pub mod sr400 {",
        "pub const CUT_JOINTS: usize = 1;",
        "pub fn closure_error(",
        "pub fn constraint_jacobian(",
        "pub fn constraint_bias(",
        "impl LoopKinematics for Loops",
        "pub fn closed_loop_dynamics(",
    ] {
        assert!(text.contains(item), "{item}");
    }
    let other = tempfile::tempdir().expect("tempdir");
    let err = Builder::new()
        .robot(&sr400)
        .regressor(true)
        .out_dir(other.path())
        .emit_rerun_if_changed(false)
        .generate()
        .expect_err("no regressor for loops");
    assert!(matches!(&err, CodegenError::ClosedLoopRegressor { path } if *path == sr400), "{err:?}");
    assert!(err.to_string().contains("closed-loop") && err.to_string().contains("regressor(true)"), "{err}");
    assert!(!other.path().join("sr400.rs").exists(), "nothing is written");
}
