//! Scenarios whose reference is a trajectory file (`[reference] trajectory = "…"`): the file is read
//! relative to the scenario, the run starts on it and the controller tracks it; every problem is an
//! error naming the scenario file, the key and the trajectory file's line.

use std::path::{Path, PathBuf};

use nalgebra::DMatrix;
use resgen_runtime::Robot;
use resgen_runtime::ident::excitation::FourierTrajectory;
use resgen_runtime::io::scenario::{self, ScenarioFileError};
use resgen_runtime::io::trajectory;
use resgen_runtime::parse::urdf;
use resgen_runtime::sim::{Reference, simulate};
use resgen_runtime::spatial::Real;

fn pendulum() -> Robot {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../robots/double_pendulum.urdf");
    urdf::from_str(&std::fs::read_to_string(path).unwrap(), "double_pendulum.urdf").unwrap()
}

/// A scratch directory of this test.
fn scratch(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("resgen-trajref-{}-{tag}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(dir.join("sub")).unwrap();
    dir
}

/// A two-joint series at rest at t = 0, period 2 s.
fn series() -> FourierTrajectory {
    let a = DMatrix::from_row_slice(2, 2, &[0.4, -0.4, -0.3, 0.3]);
    let b = DMatrix::from_row_slice(2, 2, &[-0.2, 0.1, 0.4, -0.2]);
    FourierTrajectory::new(2.0, vec![0.3, -0.5], a, b).unwrap()
}

#[test]
fn a_scenario_tracks_its_trajectory_file_from_its_start() {
    let dir = scratch("track");
    let f = series();
    let tr = f.sample(0.005, 4.0).unwrap();
    std::fs::write(dir.join("sub/excite.csv"), trajectory::to_csv(&tr)).unwrap();
    // The path is relative to the scenario file, wherever the current directory is.
    let text = "duration = 4.0\ncontrol_dt = 0.001\n[reference]\ntrajectory = \"sub/excite.csv\"\n\
                [controller]\nkind = \"computed_torque\"\nkp = 900.0\nkd = 60.0\n";
    std::fs::write(dir.join("s.toml"), text).unwrap();
    let robot = pendulum();
    let sf = scenario::read(dir.join("s.toml"), &robot).unwrap();
    let Reference::Trajectory(read) = &sf.scenario.reference else { panic!("{:?}", sf.scenario.reference) };
    assert_eq!(sf.trajectory_file, Some(dir.join("sub/excite.csv")));
    assert_eq!(read, &trajectory::parse(&trajectory::to_csv(&tr), "x", 2).unwrap());
    // The run starts on the trajectory: q0 = q(0), at rest.
    let (q0, _, _) = f.state(0.0);
    assert!(sf.scenario.q0.iter().zip(&q0).all(|(a, b)| (a - b).abs() < 1e-15), "{:?}", sf.scenario.q0);
    assert!(sf.scenario.qd0.iter().all(|v| v.abs() < 1e-12), "{:?}", sf.scenario.qd0);
    // The same as JSON.
    let json = r#"{"duration": 4.0, "reference": {"trajectory": "sub/excite.csv"}}"#;
    std::fs::write(dir.join("s.json"), json).unwrap();
    let sj = scenario::read(dir.join("s.json"), &robot).unwrap();
    assert_eq!(sj.scenario.reference, sf.scenario.reference);
    // The reference the controller sees is the series (sampled at 5 ms, interpolated): O(h⁴) in
    // q, O(h²) in q̈.
    for k in 0..=4000 {
        let t = k as Real * 1e-3;
        let ((q, qd, qdd), (qf, qdf, qddf)) = (sf.scenario.reference.at(t, 2), f.state(t));
        for i in 0..2 {
            assert!((q[i] - qf[i]).abs() < 1e-8 && (qd[i] - qdf[i]).abs() < 1e-5, "at {t}: {q:?} {qd:?}");
            assert!((qdd[i] - qddf[i]).abs() < 1e-3, "at {t}: {qdd:?} vs {qddf:?}");
        }
    }
    // Computed torque on the exact model tracks it, to the error of its zero-order hold at 1 kHz
    // (1.5e-4 rad; 10 times less at 10 kHz).
    let samples = simulate(&robot, &robot, &sf.scenario).unwrap();
    let mut worst: Real = 0.0;
    for s in &samples {
        let (q, _, _) = f.state(s.t);
        for (a, b) in s.q_true.iter().zip(&q) {
            worst = worst.max((a - b).abs());
        }
    }
    assert!(worst < 5e-4, "tracking error {worst}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// The error of reading `scenario` (TOML) from a scratch directory holding `trajectory` as
/// `t.csv`.
fn error(tag: &str, scenario: &str, trajectory: Option<&str>) -> String {
    let dir = scratch(tag);
    if let Some(t) = trajectory {
        std::fs::write(dir.join("t.csv"), t).unwrap();
    }
    std::fs::write(dir.join("s.toml"), scenario).unwrap();
    let e = scenario::read(dir.join("s.toml"), &pendulum()).unwrap_err().to_string();
    let _ = std::fs::remove_dir_all(&dir);
    e
}

#[test]
fn trajectory_problems_name_the_scenario_the_key_and_the_line() {
    let base = "duration = 1.0\n[reference]\ntrajectory = \"t.csv\"\n";
    let e = error("missing", base, None);
    assert!(e.contains("s.toml: reference.trajectory: ") && e.contains("t.csv"), "{e}");
    let e = error("joints", base, Some("t,q1,qd1,qdd1\n0,0,0,0\n"));
    assert!(e.contains("s.toml: reference.trajectory: ") && e.contains("t.csv:1: "), "{e}");
    assert!(e.contains("robot's 2 joints (it has the columns of 1 joints)"), "{e}");
    let e = error("value", base, Some("t,q1,q2,qd1,qd2,qdd1,qdd2\n0,0,0,0,0,0,0\n0.1,0,nan,0,0,0,0\n"));
    assert!(e.contains("t.csv:3: column `q2`: `nan` is not a finite number"), "{e}");
    let e = error("time", base, Some("t,q1,q2,qd1,qd2,qdd1,qdd2\n0,0,0,0,0,0,0\n0,0,0,0,0,0,0\n"));
    assert!(e.contains("t.csv:3: time 0 does not increase"), "{e}");
    let e = error("dir", "duration = 1.0\n[reference]\ntrajectory = \".\"\n", None);
    assert!(e.contains("reference.trajectory") && e.contains("not a regular file but a directory"), "{e}");
    let both = "duration = 1.0\n[reference]\nsetpoint = [0.0, 0.0]\ntrajectory = \"t.csv\"\n";
    let e = error("both", both, Some("t,q1,q2,qd1,qd2,qdd1,qdd2\n0,0,0,0,0,0,0\n"));
    assert!(e.contains("s.toml: [reference] needs exactly one of setpoint, sinusoid or trajectory"), "{e}");
    let e = error("type", "duration = 1.0\n[reference]\ntrajectory = 3\n", None);
    assert!(e.contains("s.toml") && e.contains("trajectory"), "{e}");
    // Text without a directory reads no file.
    let e = scenario::parse(base, "s.toml", false, &pendulum()).unwrap_err();
    assert!(matches!(e, ScenarioFileError::TrajectoryWithoutDirectory { .. }), "{e:?}");
    assert!(e.to_string().starts_with("s.toml: reference.trajectory names a file"), "{e}");
}
