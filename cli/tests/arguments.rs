//! Argument validation of the CLI: every numeric option refuses NaN, infinities and values outside
//! its range with a usage error (exit code 2) naming the option and the accepted range; a joint
//! locked twice or a parameter given twice is a usage error; `calibrate --resolution` is checked
//! against the log, and calibration errors count joints from 1.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The workspace root (robot paths are relative to it).
fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// Runs the binary with `args` from the workspace root.
fn resgen<S: AsRef<std::ffi::OsStr>>(args: &[S]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_resgen")).current_dir(root()).args(args).output().expect("run resgen")
}

/// Asserts exit code `code` without a panic and every needle in stderr; returns stderr.
fn fails(out: &Output, code: i32, needles: &[&str]) -> String {
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(out.status.code(), Some(code), "exit code; stderr: {stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    for n in needles {
        assert!(stderr.contains(n), "stderr lacks {n:?}: {stderr}");
    }
    stderr
}

/// `path` as a string argument.
fn s(path: &Path) -> &str {
    path.to_str().expect("UTF-8 temp path")
}

const PENDULUM: &str = "robots/double_pendulum.urdf";

#[test]
fn numeric_options_refuse_values_outside_their_range() {
    // Parsed before any file is read: the log need not exist.
    let detect = [
        ("--threshold", "NaN", "> 0"),
        ("--threshold", "-1", "> 0"),
        ("--threshold", "0", "> 0"),
        ("--threshold", "inf", "> 0"),
        ("--thresholds", "0.1,NaN", "> 0"),
        ("--thresholds", "0.1,-2", "> 0"),
        ("--energy", "NaN", "> 0"),
        ("--energy", "-0.5", "> 0"),
        ("--gain", "0", "> 0 (1/s)"),
        ("--gain", "inf", "> 0 (1/s)"),
        ("--energy-gain", "0", "> 0 (1/s)"),
        ("--velocity-gain", "-inf", "> 0 (1/s)"),
    ];
    for (option, value, range) in detect {
        let arg = format!("{option}={value}");
        let out = resgen(&["detect", PENDULUM, "--log", "no_such.csv", &arg]);
        let err = fails(&out, 2, &[option, range]);
        assert!(!err.contains("non-finite"), "{err}");
    }
    let calibrate = [
        ("--gain", "0", "> 0 (1/s)"),
        ("--resolution", "0", "> 0 (rad/s or m/s)"),
        ("--resolution", "NaN", "> 0"),
        ("--resolution", "-0.06", "> 0"),
        ("--margin", "-1", ">= 0"),
        ("--margin", "inf", ">= 0"),
        ("--relative-margin", "NaN", ">= 0"),
        ("--spread", "100001", "from 0 to 100000"),
        ("--spread", "18446744073709551615", "from 0 to 100000"),
    ];
    for (option, value, range) in calibrate {
        let arg = format!("{option}={value}");
        let out = resgen(&["calibrate", PENDULUM, "--log", "no_such.csv", "--out", "unused.json", &arg]);
        fails(&out, 2, &[option, range]);
    }
    let out = resgen(&["compare", PENDULUM, "--samples", "18446744073709551615"]);
    fails(&out, 2, &["--samples", "from 0 to 1000000"]);
}

#[test]
fn repeated_locks_and_parameters_are_usage_errors() {
    let out = resgen(&["info", "robots/yumi_left.par", "--param", "a=1", "--param", "a=2"]);
    fails(&out, 2, &["--param a is given twice", "a=1", "a=2", "Usage: resgen info"]);
    let out = resgen(&["info", PENDULUM, "--lock", "joint1=0", "--lock", "joint1=0.5"]);
    fails(&out, 2, &["--lock joint1 is given twice", "joint1=0", "joint1=0.5"]);
    // Different names are fine.
    let out = resgen(&["info", PENDULUM, "--lock", "joint1=0", "--lock", "joint2=0.5"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
}

/// Simulates the double pendulum into `dir` and returns the log.
fn simulated_log(dir: &Path) -> PathBuf {
    let scenario = dir.join("free.toml");
    std::fs::write(&scenario, "duration = 1.0\n[reference]\nsinusoid = { amplitude = 0.4, omega = 1.5 }\n")
        .expect("write the scenario");
    let log = dir.join("free.csv");
    let out = resgen(&["simulate", PENDULUM, "--scenario", s(&scenario), "--out", s(&log)]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    log
}

#[test]
fn calibrate_checks_the_resolution_against_the_log() {
    let tmp = tempfile::tempdir().expect("temp dir");
    let log = simulated_log(tmp.path());
    let th = tmp.path().join("th.json");
    let calibrate = |resolution: &str| {
        resgen(&["calibrate", PENDULUM, "--log", s(&log), "--out", s(&th), "--resolution", resolution])
    };
    let err = fails(&calibrate("1e-300"), 1, &["--resolution 1e-300", "joint", "rad/s", "100000 bins"]);
    assert!(!err.contains("0000000000"), "{err}");
    assert!(err.len() < 400, "{err}");
    assert!(!th.exists());
    // The suggested resolution fits: the calibration gets past the bin count.
    let least = err.split("use --resolution ").nth(1).and_then(|r| r.split_whitespace().next()).expect("a suggestion");
    let out = calibrate(least);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!err.contains("--resolution") && !err.contains("bins of"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn calibration_errors_count_joints_from_one() {
    let tmp = tempfile::tempdir().expect("temp dir");
    let log = simulated_log(tmp.path());
    let text = std::fs::read_to_string(&log).expect("read the log");
    let short = tmp.path().join("short.csv");
    std::fs::write(&short, text.lines().take(6).map(|l| format!("{l}\n")).collect::<String>()).expect("write");
    let th = tmp.path().join("th.json");
    let out = resgen(&["calibrate", PENDULUM, "--log", s(&short), "--out", s(&th)]);
    let err = fails(&out, 1, &["calibration of joint 1 (joint1)"]);
    assert!(!err.contains("joint 0"), "{err}");
}
