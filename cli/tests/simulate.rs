//! `resgen simulate` on hostile scenarios: every one ends in `error: <file>: <key> …` with exit
//! code 1, within seconds, with no output file; a valid run writes only finite values.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// Runs resgen, killed (and the test failed) if it takes longer than a minute.
fn resgen(args: &[&str]) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_resgen"))
        .current_dir(root())
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("run resgen");
    let start = Instant::now();
    while child.try_wait().expect("wait for resgen").is_none() {
        if start.elapsed() > Duration::from_secs(60) {
            child.kill().expect("kill resgen");
            panic!("resgen {args:?} did not end within a minute");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    child.wait_with_output().expect("resgen's output")
}

const PANDA: [&str; 5] = ["robots/panda.urdf", "--lock", "panda_finger_joint1=0", "--lock", "panda_finger_joint2=0"];

/// Simulates `scenario` (TOML text) on `robot`: the output, and the log and truth paths.
fn simulate(dir: &Path, robot: &[&str], scenario: &str) -> (Output, PathBuf, PathBuf) {
    let file = dir.join("s.toml");
    std::fs::write(&file, scenario).unwrap();
    let (log, truth) = (dir.join("log.csv"), dir.join("truth.csv"));
    let mut a = vec!["simulate"];
    a.extend(robot);
    a.extend([
        "--scenario",
        file.to_str().unwrap(),
        "--out",
        log.to_str().unwrap(),
        "--truth",
        truth.to_str().unwrap(),
    ]);
    (resgen(&a), log, truth)
}

/// Asserts that `scenario` fails with exit code 1, an `error:` line that names the scenario file
/// and contains every one of `want`, and writes no file.
fn fails(robot: &[&str], scenario: &str, want: &[&str]) -> String {
    let dir = tempfile::tempdir().unwrap();
    let (o, log, truth) = simulate(dir.path(), robot, scenario);
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert_eq!(o.status.code(), Some(1), "{scenario}\n{err}");
    let line = err.lines().find(|l| l.starts_with("error: ")).unwrap_or_else(|| panic!("no error line: {err}"));
    assert!(line.contains("s.toml: "), "{line}");
    for w in want {
        assert!(line.contains(w), "{scenario}\nno {w:?} in {line}");
    }
    assert!(!log.exists() && !truth.exists(), "{scenario}: an output file was written");
    line.to_string()
}

#[test]
fn runs_too_long_or_too_fine_are_errors_naming_the_key() {
    // Capacity overflow (exit 101), 152 TB, a loop that never ends, NaN time stamps.
    fails(&PANDA, "duration = 1e15\n", &["duration = 1e15", "at most", "samples", "split the run"]);
    fails(&PANDA, "duration = 10.0\ncontrol_dt = 1e-12\n", &["control_dt = 1e-12 is outside [1e-6, 1e6] s"]);
    fails(&PANDA, "duration = inf\n", &["duration = inf is not a finite number"]);
    fails(&PANDA, "duration = 1.0\ncontrol_dt = inf\n", &["control_dt = inf is not a finite number"]);
    fails(&PANDA, "duration = 1.0\nsubsteps = 0\n", &["substeps = 0 is not positive"]);
    fails(&PANDA, "duration = 1.0\nsubsteps = 1000000000000\n", &["substeps", "integration steps"]);
}

#[test]
fn elements_that_would_never_act_are_errors() {
    let contact = "duration = 1.0\n[[contact]]\nlink = 4\nforce = [1.0, 0.0, 0.0]\nstart = 0.8\nend = 0.5\n";
    fails(&PANDA, contact, &["[[contact]] 1: end = 0.5 is not after start = 0.8", "never act"]);
    let fault = "duration = 1.0\n[[fault]]\njoint = 2\nbias = 1.0\nstart = nan\n";
    fails(&PANDA, fault, &["[[fault]] 1: start = NaN is not a finite number"]);
}

#[test]
fn bad_values_are_blamed_on_the_scenario_and_its_key() {
    // Was "the controller gains are too high".
    let line = fails(&PANDA, "duration = 1.0\nq0 = [nan, 0.0, 0.0, -1.5, 0.0, 1.8, 0.0]\n", &["q0 (joint 1"]);
    assert!(!line.contains("gains"), "{line}");
    // Was blamed on the URDF (a negative mass of panda_link0).
    let line = fails(&PANDA, "duration = 1.0\n[model_error]\nmin = 2.0\nmax = 3.0\n", &["model_error.min = 2"]);
    assert!(!line.contains("panda.urdf") && !line.contains("panda_link0"), "{line}");
}

#[test]
fn huge_values_end_in_an_error_not_in_nan() {
    let line = fails(&PANDA, "duration = 0.05\n[sensors]\ntau_noise = 1e308\n", &["t = 0 s", "measured torque τ"]);
    assert!(line.contains("sensors.tau_noise"), "{line}");
    let contact = "duration = 0.05\n[[contact]]\nlink = 7\nforce = [1e308, 0.0, 0.0]\nstart = 0.0\n";
    fails(&PANDA, contact, &["t = 0"]);
}

#[test]
fn a_massless_tip_is_an_error_naming_its_joint() {
    let dir = tempfile::tempdir().unwrap();
    let urdf = dir.path().join("tip.urdf");
    std::fs::write(
        &urdf,
        r#"<robot name="tip">
  <link name="base"/>
  <link name="arm"><inertial><origin xyz="0.15 0 0"/><mass value="1"/>
    <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
  <link name="tip"/>
  <joint name="shoulder" type="continuous"><parent link="base"/><child link="arm"/><axis xyz="0 0 1"/></joint>
  <joint name="wrist" type="continuous"><parent link="arm"/><child link="tip"/>
    <origin xyz="0.3 0 0"/><axis xyz="0 0 1"/></joint>
</robot>"#,
    )
    .unwrap();
    // Frozen under −50 N·m before: the failed Cholesky factorization gave q̈ = 0.
    let scenario = "duration = 1.0\n[[fault]]\njoint = 2\nbias = -50.0\nstart = 0.0\n";
    fails(
        &[urdf.to_str().unwrap()],
        scenario,
        &["t = 0 s", "singular at joint 2 (\"wrist\")", "no inertia about its axis"],
    );
}

#[test]
fn a_valid_run_writes_only_finite_values() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(root().join("robots/scenarios/panda_collision.toml")).unwrap();
    let text = text.replace("duration = 3.0", "duration = 1.7");
    let (o, log, truth) = simulate(dir.path(), &PANDA, &text);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for file in [log, truth] {
        let csv = std::fs::read_to_string(&file).unwrap();
        let rows: Vec<&str> = csv.lines().skip(1).collect();
        assert_eq!(rows.len(), 1701, "{}", file.display());
        for row in rows {
            for v in row.split(',') {
                assert!(v.parse::<f64>().is_ok_and(f64::is_finite), "{}: {row}", file.display());
            }
        }
    }
}
