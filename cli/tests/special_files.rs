//! Paths that are not regular files (a FIFO, `/dev/zero`, a directory) given as any input of any
//! subcommand end with a clear error (exit 1, the path and what it is named), quickly, without
//! opening or reading them: reading a FIFO would block until a writer comes, `/dev/zero` never ends.
#![cfg(unix)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// Runs the binary with `args` from the repository root; kills it and fails when it runs for more
/// than 30 s (a hang).
fn resgen(args: &[&str]) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_resgen"))
        .current_dir(root())
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("run resgen");
    let started = Instant::now();
    while child.try_wait().expect("wait for resgen").is_none() {
        if started.elapsed() > Duration::from_secs(30) {
            let _ = child.kill();
            let _ = child.wait();
            panic!("resgen {args:?} hangs (killed after 30 s)");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    child.wait_with_output().expect("resgen's output")
}

/// A FIFO at `dir/name`.
fn fifo(dir: &Path, name: &str) -> String {
    let path = dir.join(name);
    let made = Command::new("mkfifo").arg(&path).status().is_ok_and(|s| s.success());
    assert!(made, "mkfifo {}", path.display());
    path.display().to_string()
}

/// `args` fail with exit 1 and `error: <path>: … not a regular file but <found>; give the path of a
/// <kind> (a regular file)` on stderr.
#[track_caller]
fn assert_refused(args: &[&str], path: &str, found: &str, kind: &str) {
    let out = resgen(args);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{args:?}: {stderr}");
    assert!(stderr.starts_with(&format!("error: {path}")), "{args:?}: {stderr}");
    let want = format!("not a regular file but {found}; give the path of a {kind} (a regular file)");
    assert!(stderr.contains(&want), "{args:?}: {want:?} not in {stderr}");
    assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
}

const PENDULUM: &str = "robots/double_pendulum.urdf";

#[test]
fn info_on_dev_zero_a_fifo_or_a_directory_is_an_error() {
    let dir = tempfile::tempdir().expect("tempdir");
    let pipe = fifo(dir.path(), "robot.urdf");
    assert_refused(&["info", "/dev/zero"], "/dev/zero", "a character device", "robot file");
    assert_refused(&["info", &pipe], &pipe, "a FIFO (named pipe)", "robot file");
    let folder = dir.path().join("robot.urdf.d");
    std::fs::create_dir(&folder).expect("mkdir");
    let folder = folder.display().to_string();
    assert_refused(&["info", &folder], &folder, "a directory", "robot file");
}

#[test]
fn detect_with_a_fifo_or_dev_zero_as_the_log_is_an_error() {
    let dir = tempfile::tempdir().expect("tempdir");
    let pipe = fifo(dir.path(), "log.csv");
    assert_refused(&["detect", PENDULUM, "--log", &pipe], &pipe, "a FIFO (named pipe)", "joint log");
    assert_refused(&["detect", PENDULUM, "--log", "/dev/zero"], "/dev/zero", "a character device", "joint log");
}

#[test]
fn detect_with_a_fifo_as_the_calibration_is_an_error() {
    let dir = tempfile::tempdir().expect("tempdir");
    let log = dir.path().join("log.csv");
    std::fs::write(&log, "t,q1,q2,tau1,tau2\n0,0,0,0,0\n0.001,0,0,0,0\n").expect("write the log");
    let pipe = fifo(dir.path(), "thresholds.json");
    let log = log.display().to_string();
    let args = ["detect", PENDULUM, "--log", &log, "--calibration", &pipe];
    assert_refused(&args, &pipe, "a FIFO (named pipe)", "thresholds file");
}

#[test]
fn simulate_with_a_fifo_or_dev_zero_as_the_scenario_is_an_error() {
    let dir = tempfile::tempdir().expect("tempdir");
    let pipe = fifo(dir.path(), "scenario.toml");
    let out = dir.path().join("log.csv").display().to_string();
    for (scenario, found) in [(pipe.as_str(), "a FIFO (named pipe)"), ("/dev/zero", "a character device")] {
        let args = ["simulate", PENDULUM, "--scenario", scenario, "--out", &out];
        assert_refused(&args, scenario, found, "scenario file");
    }
    assert!(!Path::new(&out).exists(), "no log is written");
}

#[test]
fn calibrate_and_eval_with_a_fifo_input_are_errors() {
    let dir = tempfile::tempdir().expect("tempdir");
    let log = fifo(dir.path(), "free.csv");
    let out = dir.path().join("thresholds.json").display().to_string();
    assert_refused(&["calibrate", PENDULUM, "--log", &log, "--out", &out], &log, "a FIFO (named pipe)", "joint log");
    let samples = fifo(dir.path(), "samples.json");
    assert_refused(&["eval", PENDULUM, "--samples", &samples], &samples, "a FIFO (named pipe)", "samples file");
}
