//! `resgen simulate --elastic`: UR5 and Panda with their sidecar files and a DH table with elastic
//! rows write logs with the `theta`, `thetad` and `tauJ` columns and the contact's τ_C in the truth;
//! the rigid log keeps its columns; a bad sidecar, computed torque and `--elastic-model` of a rigid
//! robot end with exit code 1 and an error naming the file and what to change, writing no file.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn resgen(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_resgen")).current_dir(root()).args(args).output().expect("run resgen")
}

const PANDA: [&str; 5] = ["robots/panda.urdf", "--lock", "panda_finger_joint1=0", "--lock", "panda_finger_joint2=0"];

/// A PD + gravity scenario of 0.4 s from `q0` with a 20 N push on `link` from 0.2 s.
fn scenario(q0: &[f64], link: usize, kind: &str) -> String {
    let q0: Vec<String> = q0.iter().map(|v| v.to_string()).collect();
    format!(
        "duration = 0.4\ncontrol_dt = 0.001\nsubsteps = 1\nq0 = [{q}]\n[reference]\nsetpoint = [{q}]\n\
         [controller]\nkind = \"{kind}\"\nkp = 300.0\nkd = 30.0\n[[contact]]\nlink = {link}\npoint = [0.05, 0.0, 0.0]\n\
         force = [12.0, -10.0, 12.0]\nstart = 0.2\n",
        q = q0.join(", ")
    )
}

/// Runs `simulate` on `robot` (with `extra` options): the output, and the log and truth paths.
fn simulate(dir: &Path, robot: &[&str], scenario: &str, extra: &[&str]) -> (Output, PathBuf, PathBuf) {
    let file = dir.join("s.toml");
    std::fs::write(&file, scenario).unwrap();
    let (log, truth) = (dir.join("log.csv"), dir.join("truth.csv"));
    let mut a = vec!["simulate"];
    a.extend(robot);
    a.extend(["--scenario", file.to_str().unwrap(), "--out", log.to_str().unwrap()]);
    a.extend(["--truth", truth.to_str().unwrap()]);
    a.extend(extra);
    (resgen(&a), log, truth)
}

fn header(n: usize, groups: &[&str]) -> String {
    let mut h = String::from("t");
    for g in groups {
        for i in 1..=n {
            h.push_str(&format!(",{g}{i}"));
        }
    }
    h
}

fn rows(path: &Path) -> (String, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let head = lines.next().unwrap().to_string();
    (head, lines.map(|l| l.split(',').map(|x| x.parse().unwrap()).collect()).collect())
}

/// Checks an elastic run of `n` joints with a contact on `link`: the columns, θ near q (springs),
/// τ_C in the truth on joints 1..link only, from 0.2 s.
fn check_elastic_run(o: &Output, log: &Path, truth: &Path, n: usize, link: usize) {
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("integration steps per control period"), "{err}");
    let (head, data) = rows(log);
    assert_eq!(head, header(n, &["q", "qd", "tau", "theta", "thetad", "tauJ"]));
    assert_eq!(data.len(), 401);
    for r in &data {
        assert!(r.iter().all(|v| v.is_finite()));
        for i in 0..n {
            let (q, theta) = (r[1 + i], r[1 + 3 * n + i]);
            assert!((theta - q).abs() < 0.05, "θ{} − q{} = {} at t = {}", i + 1, i + 1, theta - q, r[0]);
        }
    }
    let (head, data) = rows(truth);
    assert!(head.starts_with(&header(n, &["tau_ext"])), "{head}");
    let before = &data[150];
    let during = &data[300];
    assert!(before[1..=n].iter().all(|v| *v == 0.0), "{before:?}");
    assert!(during[1..=link].iter().any(|v| v.abs() > 0.5), "{during:?}");
    assert!(during[link + 1..=n].iter().all(|v| v.abs() < 1e-12), "{during:?}");
}

#[test]
fn ur5_and_panda_elastic_runs_write_the_motor_columns() {
    let dir = tempfile::tempdir().unwrap();
    let ur5 = ["robots/ur5.urdf", "--elastic", "robots/ur5.elastic.toml"];
    let s = scenario(&[0.3, -1.2, 1.4, -1.5, -1.6, 0.2], 3, "pd_gravity");
    let (o, log, truth) = simulate(dir.path(), &ur5, &s, &[]);
    check_elastic_run(&o, &log, &truth, 6, 3);
    let s = scenario(&[0.0, 0.3, 0.0, -1.8, 0.0, 2.0, 0.8], 4, "pd_gravity");
    for model in ["complete", "spong"] {
        let (o, log, truth) =
            simulate(dir.path(), &PANDA, &s, &["--elastic", "robots/panda.elastic.toml", "--elastic-model", model]);
        check_elastic_run(&o, &log, &truth, 7, 4);
        assert!(String::from_utf8_lossy(&o.stderr).contains(&format!("({model} model)")));
    }
    // --no-velocity leaves out qd and thetad.
    let (o, log, _) =
        simulate(dir.path(), &ur5, &scenario(&[0.3, -1.2, 1.4, -1.5, -1.6, 0.2], 3, "pd_gravity"), &["--no-velocity"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(rows(&log).0, header(6, &["q", "tau", "theta", "tauJ"]));
}

#[test]
fn the_rigid_log_keeps_its_columns() {
    let dir = tempfile::tempdir().unwrap();
    let s = scenario(&[0.3, -1.2, 1.4, -1.5, -1.6, 0.2], 3, "computed_torque");
    let (o, log, truth) = simulate(dir.path(), &["robots/ur5.urdf"], &s, &[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(rows(&log).0, header(6, &["q", "qd", "tau"]));
    assert_eq!(rows(&truth).0, format!("{},contact", header(6, &["tau_ext", "tau_fault"])));
    assert!(!String::from_utf8_lossy(&o.stderr).contains("integration steps"));
}

#[test]
fn a_dh_table_with_elastic_rows_is_simulated_as_elastic() {
    let dir = tempfile::tempdir().unwrap();
    let mut table = String::from("convention = \"standard\"\ngravity = [0, -9.81, 0]\n");
    for (i, k) in [800.0, 500.0].iter().enumerate() {
        table.push_str(&format!(
            "[[link]]\njoint = \"revolute\"\na = 0.5\nalpha = 0\nd = 0\nmass = {}\ncom = [-0.2, 0, 0]\n\
             inertia = [0.01, 0.02, 0.03, 0, 0, 0]\nstiffness = {k}\ndamping = 2\ngear_ratio = 50\n\
             rotor_inertia = 3e-5\nrotor_mass = 0.3\n",
            1.0 + i as f64
        ));
    }
    let robot = dir.path().join("2r.toml");
    std::fs::write(&robot, table).unwrap();
    let (o, log, truth) =
        simulate(dir.path(), &[robot.to_str().unwrap()], &scenario(&[0.3, -0.5], 2, "pd_gravity"), &[]);
    check_elastic_run(&o, &log, &truth, 2, 2);
}

/// Asserts exit code 1, an `error:` line containing every one of `want`, and no output file.
fn fails(robot: &[&str], scenario: &str, extra: &[&str], want: &[&str]) {
    let dir = tempfile::tempdir().unwrap();
    let (o, log, truth) = simulate(dir.path(), robot, scenario, extra);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    let line = err.lines().find(|l| l.starts_with("error: ")).unwrap_or_else(|| panic!("no error line: {err}"));
    for w in want {
        assert!(line.contains(w), "no {w:?} in {line}");
    }
    assert!(!log.exists() && !truth.exists(), "an output file was written");
}

#[test]
fn bad_sidecars_and_controllers_are_errors_naming_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let s = scenario(&[0.3, -1.2, 1.4, -1.5, -1.6, 0.2], 3, "pd_gravity");
    let good = std::fs::read_to_string(root().join("robots/ur5.elastic.toml")).unwrap();
    let bad = dir.path().join("bad.elastic.toml");
    std::fs::write(&bad, good.replacen("damping", "dampening", 1)).unwrap();
    let bad = bad.to_str().unwrap();
    fails(
        &["robots/ur5.urdf"],
        &s,
        &["--elastic", bad],
        &["bad.elastic.toml", "joint.shoulder_pan_joint", "dampening"],
    );
    let negative = dir.path().join("negative.elastic.toml");
    std::fs::write(&negative, good.replacen("stiffness = 7628.700118490699", "stiffness = -1", 1)).unwrap();
    let negative = negative.to_str().unwrap();
    fails(
        &["robots/ur5.urdf"],
        &s,
        &["--elastic", negative],
        &["negative.elastic.toml", "[joint.shoulder_pan_joint]", "stiffness"],
    );
    let ct = scenario(&[0.3, -1.2, 1.4, -1.5, -1.6, 0.2], 3, "computed_torque");
    fails(
        &["robots/ur5.urdf"],
        &ct,
        &["--elastic", "robots/ur5.elastic.toml"],
        &["s.toml", "computed_torque", "pd_gravity"],
    );
    fails(&["robots/ur5.urdf"], &s, &["--elastic-model", "spong"], &["--elastic-model needs elastic joints"]);
    fails(&["robots/ur5.urdf"], &s, &["--elastic", "robots/missing.elastic.toml"], &["missing.elastic.toml"]);
}
