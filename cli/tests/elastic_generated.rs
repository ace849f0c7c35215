//! `resgen eval --elastic --backend generated`: the generated closed-form elastic-joint model (built
//! on demand) against the numeric runtime (rotors as extra bodies) to 1e-10 on every quantity, for
//! a URDF arm with a sidecar file (UR5, Panda), a DH table with elastic rows (PUMA 560) and Spong's
//! model, and against Pinocchio's reference values to 1e-9.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use resgen_tests::{max_scaled_error, robot_path, workspace_root};
use serde_json::Value;

fn resgen(args: &[String]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_resgen")).args(args).output().expect("the resgen binary runs")
}

const KEYS: [&str; 9] =
    ["M_full", "S_full", "c_full", "g_full", "N", "kinetic_energy_full", "potential_energy_full", "tau_full", "M"];

fn eval(robot: &Path, extra: &[&str], samples: &Path, backend: &str) -> Value {
    let mut args = vec!["eval".to_string(), robot.display().to_string()];
    args.extend(["--samples".into(), samples.display().to_string(), "--backend".into(), backend.into()]);
    args.extend(extra.iter().map(|s| s.to_string()));
    let out = resgen(&args);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "resgen {} failed: {stderr}", args.join(" "));
    serde_json::from_slice(&out.stdout).expect("stdout is one JSON report")
}

/// Normwise relative error per sample and quantity (max |Δ| / max(1, max |want|)), the worst.
fn relative(got: &Value, want: &Value) -> f64 {
    let (gs, ws) = (got["samples"].as_array().unwrap(), want["samples"].as_array().unwrap());
    assert_eq!(gs.len(), ws.len());
    let mut worst = 0.0f64;
    for (g, w) in gs.iter().zip(ws) {
        for key in KEYS {
            let flat = |v: &Value| -> Vec<f64> {
                match v {
                    Value::Number(x) => vec![x.as_f64().unwrap()],
                    Value::Array(a) => a
                        .iter()
                        .flat_map(|x| match x {
                            Value::Array(r) => r.iter().map(|y| y.as_f64().unwrap()).collect::<Vec<_>>(),
                            y => vec![y.as_f64().unwrap()],
                        })
                        .collect(),
                    _ => panic!("{key}: {v}"),
                }
            };
            let (a, b) = (flat(&g[key]), flat(&w[key]));
            assert_eq!(a.len(), b.len(), "{key}");
            let scale = b.iter().fold(1.0f64, |m, x| m.max(x.abs()));
            let err = a.iter().zip(&b).fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
            worst = worst.max(err / scale);
        }
    }
    worst
}

fn reference(name: &str) -> PathBuf {
    workspace_root().join("tests/reference/elastic").join(format!("{name}.json"))
}

#[test]
fn generated_elastic_models_match_the_runtime_and_pinocchio() {
    let panda_locks = ["--lock", "panda_finger_joint1=0", "--lock", "panda_finger_joint2=0"];
    for (name, locks) in [("ur5", &[][..]), ("panda", &panda_locks[..])] {
        let sidecar = robot_path(&format!("{name}.elastic.toml")).display().to_string();
        let mut extra = vec!["--elastic", sidecar.as_str()];
        extra.extend(locks);
        let robot = robot_path(&format!("{name}.urdf"));
        let generated = eval(&robot, &extra, &reference(name), "generated");
        let runtime = eval(&robot, &extra, &reference(name), "runtime");
        assert_eq!(generated["elastic_model"], "complete");
        let e = relative(&generated, &runtime);
        assert!(e <= 1e-10, "{name}: generated vs runtime {e:e}");
        let want: Value = serde_json::from_str(&std::fs::read_to_string(reference(name)).unwrap()).unwrap();
        for (k, (g, w)) in
            generated["samples"].as_array().unwrap().iter().zip(want["expected"].as_array().unwrap()).enumerate()
        {
            for key in ["M_full", "S_full", "c_full", "g_full", "N", "kinetic_energy_full", "tau_full"] {
                let (e, abs) = max_scaled_error(&g[key], &w[key], 1e-9, 1e-9).unwrap();
                assert!(e <= 1.0, "{name} sample {k} {key}: {abs:e} from Pinocchio");
            }
        }
    }
}

#[test]
fn a_dh_table_with_elastic_rows_and_spong_s_model() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(robot_path("puma560.toml")).unwrap();
    let mut elastic = String::new();
    for (i, part) in text.split("[[link]]").enumerate() {
        if i > 0 {
            elastic.push_str("[[link]]");
            elastic.push_str(&format!(
                "\nstiffness = {}\ndamping = 3\ngear_ratio = {}\nrotor_inertia = 2e-4\nrotor_mass = 0.5\nrotor_transverse_inertia = 1e-4",
                4000 + 500 * i,
                40 + 10 * i
            ));
        }
        elastic.push_str(part);
    }
    let robot = dir.path().join("puma560_elastic.toml");
    std::fs::write(&robot, elastic).unwrap();
    // The UR5 reference's states have six joints, as the PUMA 560.
    let samples = reference("ur5");
    for model in ["complete", "spong"] {
        let generated = eval(&robot, &["--elastic-model", model], &samples, "generated");
        let runtime = eval(&robot, &["--elastic-model", model], &samples, "runtime");
        assert_eq!(generated["elastic_model"], model);
        let e = relative(&generated, &runtime);
        assert!(e <= 1e-10, "puma560 {model}: generated vs runtime {e:e}");
        let coupled = generated["samples"][0]["N"]
            .as_array()
            .unwrap()
            .iter()
            .flat_map(|r| r.as_array().unwrap())
            .any(|x| x.as_f64() != Some(0.0));
        assert_eq!(coupled, model == "complete", "{model}: N");
    }
}
