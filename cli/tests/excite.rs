//! `resgen excite`: the excitation trajectory, its coefficients and report, the friction runs, and
//! `resgen simulate` tracking the trajectory through a scenario's `[reference] trajectory`.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use nalgebra::DMatrix;
use resgen_runtime::ident::excitation::FourierTrajectory;
use resgen_runtime::io::log::Log;
use resgen_runtime::io::trajectory;
use resgen_runtime::spatial::Real;
use serde_json::Value;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// Runs resgen from the workspace root, killed (and the test failed) after a minute.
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

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).to_string()
}

fn path(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// A JSON array of numbers.
fn numbers(v: &Value) -> Vec<Real> {
    v.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect()
}

#[test]
fn excite_writes_a_trajectory_its_coefficients_and_simulate_tracks_it() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("e.csv");
    let o = resgen(&[
        "excite",
        "robots/double_pendulum.urdf",
        "--out",
        path(&out),
        "--period",
        "4",
        "--harmonics",
        "3",
        "--evaluations",
        "200",
        "--duration",
        "7",
        "--dt",
        "0.002",
    ]);
    let (stdout, stderr) = (text(&o.stdout), text(&o.stderr));
    assert!(o.status.success(), "{stderr}");
    assert!(stderr.contains("rounded up to 2 periods (8 s)"), "{stderr}");
    let first = stdout.lines().next().unwrap();
    let printed: Real = first.strip_prefix("condition number: ").expect(first).parse().unwrap();
    // The coefficients file (beside --out): the series, the report.
    let json: Value = serde_json::from_str(&std::fs::read_to_string(dir.path().join("e.json")).unwrap()).unwrap();
    assert_eq!((json["period"].as_f64(), json["harmonics"].as_u64()), (Some(4.0), Some(3)));
    let (initial, optimized) =
        (json["initial"]["condition"].as_f64().unwrap(), json["optimized"]["condition"].as_f64().unwrap());
    assert!(optimized < initial && optimized.is_finite(), "{initial} -> {optimized}");
    assert!((printed - optimized).abs() <= 1e-3 * optimized, "{printed} vs {optimized}");
    let rows = |key: &str| json[key].as_array().unwrap().iter().flat_map(numbers).collect::<Vec<_>>();
    let series = FourierTrajectory::new(
        4.0,
        numbers(&json["q0"]),
        DMatrix::from_row_slice(2, 3, &rows("a")),
        DMatrix::from_row_slice(2, 3, &rows("b")),
    )
    .unwrap();
    // The trajectory file is the series at every sample, at rest at both ends, within the limits.
    let tr = trajectory::read(&out, 2).unwrap();
    assert_eq!((tr.start_time(), tr.end_time(), tr.len()), (0.0, 8.0, 4001));
    for (k, &t) in tr.time().iter().enumerate() {
        let (q, qd, qdd) = series.state(t);
        for i in 0..2 {
            assert!((tr.q()[(k, i)] - q[i]).abs() < 1e-12 && (tr.qd()[(k, i)] - qd[i]).abs() < 1e-12);
            assert!((tr.qdd()[(k, i)] - qdd[i]).abs() < 1e-12, "sample {k}");
            // No limits in the file (a placeholder 0..0): ±π; no velocity either: 1 rad/s.
            assert!(q[i].abs() <= std::f64::consts::PI && qd[i].abs() <= 1.0 && qdd[i].abs() <= 5.0);
        }
    }
    for k in [0, tr.len() - 1] {
        assert!((0..2).all(|i| tr.qd()[(k, i)].abs() < 1e-12 && tr.qdd()[(k, i)].abs() < 1e-12), "sample {k}");
    }
    // A scenario next to it tracks it from its start.
    let scenario = dir.path().join("s.toml");
    std::fs::write(&scenario, "duration = 8.0\n[reference]\ntrajectory = \"e.csv\"\n").unwrap();
    let log = dir.path().join("log.csv");
    let o = resgen(&["simulate", "robots/double_pendulum.urdf", "--scenario", path(&scenario), "--out", path(&log)]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let log = Log::read(&log, 2).unwrap();
    assert_eq!(log.len(), 8001);
    let worst = log
        .t
        .iter()
        .zip(&log.q)
        .flat_map(|(&t, q)| {
            let (want, _, _) = series.state(t);
            (0..2).map(move |i| (q[i] - want[i]).abs())
        })
        .fold(0.0, Real::max);
    assert!(worst < 1e-3, "tracking error {worst}");
    // The trajectory file is an input of the simulation: never its output.
    let before = std::fs::read(&out).unwrap();
    let o = resgen(&["simulate", "robots/double_pendulum.urdf", "--scenario", path(&scenario), "--out", path(&out)]);
    assert_eq!(o.status.code(), Some(1));
    assert!(text(&o.stderr).contains("is the same file as the scenario's reference.trajectory"), "{}", text(&o.stderr));
    assert_eq!(std::fs::read(&out).unwrap(), before);
}

#[test]
fn friction_runs_are_written_without_coefficients() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("f.csv");
    let o = resgen(&[
        "excite",
        "robots/puma560.toml",
        "--friction-runs",
        "--out",
        path(&out),
        "--speeds",
        "2",
        "--plateau",
        "1",
        "--dt",
        "0.005",
        "--velocity-limit",
        "0.5",
    ]);
    let stdout = text(&o.stdout);
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert!(stdout.starts_with("friction runs: "), "{stdout}");
    assert!(stdout.contains("±0.25, ±0.5"), "{stdout}");
    let tr = trajectory::read(&out, 6).unwrap();
    assert!(tr.qd().iter().all(|v| v.abs() <= 0.5 + 1e-12), "the velocity limit");
    assert!(!dir.path().join("f.json").exists());
}

#[test]
fn bad_limits_options_and_outputs_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("e.csv");
    let run = |extra: &[&str]| {
        let mut a = vec!["excite", "robots/puma560.toml", "--out", path(&out)];
        a.extend(extra);
        resgen(&a)
    };
    let o = run(&["--margin", "2"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(text(&o.stderr).contains("error: joint 5 \"q5\": its limits"), "{}", text(&o.stderr));
    assert!(!out.exists());
    for extra in [
        &["--friction-runs", "--harmonics", "3"][..],
        &["--speeds", "3"],
        &["--harmonics", "1"],
        &["--period", "nan"],
        &["--evaluations", "0"],
    ] {
        let o = run(extra);
        assert_eq!(o.status.code(), Some(2), "{extra:?}: {}", text(&o.stderr));
    }
    // The outputs are checked against the robot file and each other before any work.
    let robot = dir.path().join("puma.toml");
    std::fs::copy(root().join("robots/puma560.toml"), &robot).unwrap();
    let o = resgen(&["excite", path(&robot), "--out", path(&robot)]);
    assert_eq!(o.status.code(), Some(1));
    assert!(text(&o.stderr).contains("is the same file as the robot file"), "{}", text(&o.stderr));
    let o = run(&["--coefficients", path(&out)]);
    assert_eq!(o.status.code(), Some(1));
    assert!(text(&o.stderr).contains("give each output its own path"), "{}", text(&o.stderr));
    assert_eq!(std::fs::read(&robot).unwrap(), std::fs::read(root().join("robots/puma560.toml")).unwrap());
}
