//! End-to-end tests of `resgen eval --elastic`: the binary against Pinocchio's elastic-joint
//! reference values (`tests/reference/elastic/`, rotors as extra bodies) within 1e-9 absolute +
//! 1e-9 relative, Spong's model, and bad input giving a clear error.

use std::process::{Command, Output};

use resgen_tests::{max_scaled_error, robot_path, workspace_root};
use serde_json::{Value, json};

fn resgen<S: AsRef<std::ffi::OsStr>>(args: &[S]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_resgen")).args(args).output().expect("the resgen binary runs")
}

fn reference_path(name: &str) -> std::path::PathBuf {
    workspace_root().join("tests/reference/elastic").join(format!("{name}.json"))
}

fn eval(name: &str, extra: &[&str]) -> Output {
    let mut args = vec![
        "eval".to_string(),
        robot_path(&format!("{name}.urdf")).display().to_string(),
        "--elastic".into(),
        robot_path(&format!("{name}.elastic.toml")).display().to_string(),
        "--samples".into(),
        reference_path(name).display().to_string(),
    ];
    if name == "panda" {
        args.extend(["--lock", "panda_finger_joint1=0", "--lock", "panda_finger_joint2=0"].map(String::from));
    }
    args.extend(extra.iter().map(|s| s.to_string()));
    resgen(&args)
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn eval_elastic_matches_pinocchio() {
    for name in ["panda", "ur5"] {
        let out = eval(name, &[]);
        assert!(out.status.success(), "{name}: {}", stderr(&out));
        let got: Value = serde_json::from_slice(&out.stdout).expect("JSON");
        let want: Value = serde_json::from_str(&std::fs::read_to_string(reference_path(name)).unwrap()).unwrap();
        assert_eq!(got["elastic_model"], "complete");
        let (gs, ws) = (got["samples"].as_array().unwrap(), want["expected"].as_array().unwrap());
        assert_eq!(gs.len(), ws.len());
        for (k, (g, w)) in gs.iter().zip(ws).enumerate() {
            for key in ["M_full", "S_full", "c_full", "g_full", "N", "kinetic_energy_full", "tau_full"] {
                let (e, abs) = max_scaled_error(&g[key], &w[key], 1e-9, 1e-9).unwrap_or_else(|e| panic!("{key}: {e}"));
                assert!(e <= 1.0, "{name} sample {k} {key}: error {abs:e}");
            }
            // The rigid quantities of the link robot are there too.
            assert_eq!(g["M"].as_array().unwrap().len(), got["dof"].as_u64().unwrap() as usize);
        }
    }
}

#[test]
fn spong_has_no_coupling() {
    let out = eval("ur5", &["--elastic-model", "spong"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let got: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(got["elastic_model"], "spong");
    let s = &got["samples"][0];
    assert!(s["N"].as_array().unwrap().iter().flat_map(|r| r.as_array().unwrap()).all(|x| x.as_f64() == Some(0.0)));
    // The link-side block is the complete model's (same rotor masses and inertias on the links).
    let complete: Value = serde_json::from_slice(&eval("ur5", &[]).stdout).unwrap();
    let (a, b) = (&s["M_full"][0][0], &complete["samples"][0]["M_full"][0][0]);
    assert!((a.as_f64().unwrap() - b.as_f64().unwrap()).abs() < 1e-12, "{a} vs {b}");
}

#[test]
fn bad_elastic_input_is_a_clear_error() {
    let dir = tempfile::tempdir().unwrap();
    let urdf = robot_path("ur5.urdf").display().to_string();
    let (z6, z5) = (vec![0.0; 6], vec![0.0; 5]);
    // A samples file without motor states.
    let rigid = dir.path().join("rigid.json");
    std::fs::write(&rigid, json!({"samples": [{"q": z6, "qd": z6, "qdd": z6}]}).to_string()).unwrap();
    let sidecar = robot_path("ur5.elastic.toml").display().to_string();
    let out = resgen(&["eval", &urdf, "--elastic", &sidecar, "--samples", &rigid.display().to_string()]);
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    assert!(stderr(&out).contains("rigid.json") && stderr(&out).contains("theta"), "{}", stderr(&out));
    // A motor state of the wrong length.
    let short = dir.path().join("short.json");
    let s = json!({"q": z6, "qd": z6, "qdd": z6, "theta": z5, "thetad": z6, "thetadd": z6});
    std::fs::write(&short, json!({ "samples": [s] }).to_string()).unwrap();
    let out = resgen(&["eval", &urdf, "--elastic", &sidecar, "--samples", &short.display().to_string()]);
    assert_eq!(out.status.code(), Some(1));
    assert!(stderr(&out).contains("samples[0].theta has 5 values, expected 6"), "{}", stderr(&out));
    // A sidecar with a misspelt field.
    let bad = dir.path().join("bad.elastic.toml");
    let text = std::fs::read_to_string(robot_path("ur5.elastic.toml")).unwrap().replacen("stiffness", "stifness", 1);
    std::fs::write(&bad, text).unwrap();
    let out =
        resgen(&["eval", &urdf, "--elastic", &bad.display().to_string(), "--samples", &short.display().to_string()]);
    assert_eq!(out.status.code(), Some(1));
    let e = stderr(&out);
    assert!(e.contains("bad.elastic.toml") && e.contains("[joint.shoulder_pan_joint]: stifness"), "{e}");
    // --elastic-model for a rigid robot is an error.
    let out = resgen(&["eval", &urdf, "--elastic-model", "spong", "--samples", &rigid.display().to_string()]);
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    assert!(stderr(&out).contains("--elastic-model needs elastic joints"), "{}", stderr(&out));
}

#[test]
fn info_lists_the_elastic_joints() {
    let urdf = robot_path("ur5.urdf").display().to_string();
    let sidecar = robot_path("ur5.elastic.toml").display().to_string();
    let out = resgen(&["info", &urdf, "--elastic", &sidecar]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = String::from_utf8_lossy(&out.stdout);
    let section = text.split("elastic joints (complete model").nth(1).expect("elastic section");
    let rows: Vec<&str> =
        section.lines().filter(|l| l.trim_start().starts_with("wrist_") || l.contains("_joint ")).collect();
    assert_eq!(rows.len(), 6, "{section}");
    // The elbow: n = 120, I_m = 0.00017298, so n²·I_m = 2.49091.
    let elbow = rows.iter().find(|l| l.trim_start().starts_with("elbow_joint")).unwrap();
    assert!(
        elbow.contains(" 120 ") && elbow.contains("2.49091") && elbow.contains("upper_arm_link (at the joint)"),
        "{elbow}"
    );
    let rigid = resgen(&["info", &urdf]);
    assert!(!String::from_utf8_lossy(&rigid.stdout).contains("elastic joints"));
}

/// Total op count of `function` in the `--ops` table of `text`.
fn ops_total(text: &str, function: &str) -> Option<usize> {
    let line = text
        .lines()
        .skip_while(|l| !l.starts_with("operations"))
        .find(|l| l.split_whitespace().next() == Some(function))?;
    line.split_whitespace().last()?.parse().ok()
}

#[test]
fn info_ops_counts_the_elastic_functions() {
    let urdf = robot_path("ur5.urdf").display().to_string();
    let sidecar = robot_path("ur5.elastic.toml").display().to_string();
    let out = resgen(&["info", &urdf, "--elastic", &sidecar, "--ops"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = String::from_utf8_lossy(&out.stdout);
    let rigid = resgen(&["info", &urdf, "--ops"]);
    let rigid = String::from_utf8_lossy(&rigid.stdout);
    // The rigid functions of the link robot are unchanged; the elastic ones are listed after them.
    assert_eq!(ops_total(&text, "mass_matrix"), ops_total(&rigid, "mass_matrix"));
    let m = ops_total(&text, "mass_matrix").expect("mass_matrix row");
    for f in ["elastic_mass_matrix", "elastic_coriolis_matrix", "elastic_residual_terms", "elastic_inverse_dynamics"] {
        assert!(ops_total(&rigid, f).is_none(), "{f} in the rigid table");
        let count = ops_total(&text, f).unwrap_or_else(|| panic!("no {f} row:\n{text}"));
        assert!(count > 0, "{f}: {count}");
    }
    // 𝓜 holds M plus the rotors' terms: more operations than M.
    assert!(ops_total(&text, "elastic_mass_matrix").unwrap() > m);
    // Spong's model (no coupling N) is counted too.
    let spong = resgen(&["info", &urdf, "--elastic", &sidecar, "--elastic-model", "spong", "--ops"]);
    let spong = String::from_utf8_lossy(&spong.stdout);
    assert!(ops_total(&spong, "elastic_residual_terms").is_some());
}

#[test]
fn rigid_commands_say_they_ignore_elastic_rows() {
    let dir = tempfile::tempdir().unwrap();
    let table = "convention = \"modified\"\ngravity = [0, 0, -9.81]\n[[link]]\njoint = \"revolute\"\na = 0\nalpha = 0\nd = 0\n\
                 mass = 1\ncom = [0.2, 0, 0]\ninertia = [0.01, 0.01, 0.01, 0, 0, 0]\nstiffness = 500\n";
    let robot = dir.path().join("one.toml");
    std::fs::write(&robot, table).unwrap();
    let log = dir.path().join("free.csv");
    let rows: String = (0..400)
        .map(|k| {
            let t = k as f64 * 1e-3;
            format!(
                "{t},{},{},{}\n",
                0.3 * (3.0 * t).sin(),
                0.9 * (3.0 * t).cos(),
                1.96 * (0.3 * (3.0 * t).sin()).cos()
            )
        })
        .collect();
    std::fs::write(&log, format!("t,q1,qd1,tau1\n{rows}")).unwrap();
    let out_file = dir.path().join("th.json");
    let out = resgen(&[
        "calibrate",
        robot.to_str().unwrap(),
        "--log",
        log.to_str().unwrap(),
        "--out",
        out_file.to_str().unwrap(),
    ]);
    assert!(stderr(&out).contains("gives elastic joints; `resgen calibrate` models them as rigid"), "{}", stderr(&out));
}
