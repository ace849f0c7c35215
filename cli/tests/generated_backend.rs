//! End-to-end tests of the generated backend, built on demand: `resgen eval --backend generated`
//! reproduces the reference files and the runtime backend, and `resgen compare` passes and fails as
//! it should. The first build compiles nalgebra and resgen-runtime under
//! `target/resgen-eval/target` (about a minute), so the tests are few.

use std::process::{Command, Output};

use resgen_tests::{locked_joints, max_scaled_error, reference, robot_path, workspace_root};
use serde_json::{Value, json};

/// Runs the binary with `args`.
fn resgen(args: &[String]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_resgen")).args(args).output().expect("the resgen binary runs")
}

/// `resgen eval` of a reference's samples with `backend`; the parsed report.
fn eval(name: &str, file: &str, samples: &std::path::Path, backend: &str) -> Value {
    let mut args = vec!["eval".to_string(), robot_path(file).display().to_string()];
    args.extend(["--samples".into(), samples.display().to_string(), "--backend".into(), backend.into()]);
    for (joint, value) in locked_joints(&reference(name)) {
        args.extend(["--lock".to_string(), format!("{joint}={value}")]);
    }
    let out = resgen(&args);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "resgen {} failed: {stderr}", args.join(" "));
    assert!(!stderr.contains("panicked"), "{stderr}");
    serde_json::from_slice(&out.stdout).expect("stdout is one JSON report")
}

/// Largest error of every sample quantity of `got` against `want`, in units of `abs + rel·|want|`,
/// on the frames `frames`.
fn worst(got: &Value, want: &Value, frames: &[Value], abs: f64, rel: f64) -> f64 {
    let (gs, ws) = (got["samples"].as_array().expect("samples"), want["samples"].as_array().expect("samples"));
    assert_eq!(gs.len(), ws.len());
    let mut worst: f64 = 0.0;
    for (k, (g, w)) in gs.iter().zip(ws).enumerate() {
        let mut pairs: Vec<(String, &Value, &Value)> = Vec::new();
        for q in ["M", "C", "c", "g", "tau", "kinetic_energy", "potential_energy"] {
            pairs.push((q.into(), &g[q], &w[q]));
        }
        for f in frames.iter().filter_map(Value::as_str) {
            pairs.push((format!("fk[{f}]"), &g["fk"][f], &w["fk"][f]));
            pairs.push((format!("jacobian[{f}]"), &g["jacobian"][f], &w["jacobian"][f]));
        }
        for (q, a, b) in pairs {
            let (scaled, _) = max_scaled_error(a, b, abs, rel).unwrap_or_else(|e| panic!("sample {k} {q}: {e}"));
            assert!(scaled <= 1.0, "sample {k} {q}: beyond {abs} abs + {rel} rel\n got {a}\nwant {b}");
            worst = worst.max(scaled);
        }
    }
    worst
}

#[test]
fn eval_generated_matches_references_and_runtime() {
    let dir = tempfile::tempdir().expect("temp dir");
    for (name, file) in [("yumi_left", "yumi_left.toml"), ("panda", "panda.urdf")] {
        let want = reference(name);
        let samples: Vec<Value> = want["samples"]
            .as_array()
            .expect("reference samples")
            .iter()
            .map(|s| json!({"q": s["q"], "qd": s["qd"], "qdd": s["qdd"]}))
            .collect();
        let path = dir.path().join(format!("{name}.json"));
        std::fs::write(&path, json!({ "samples": samples }).to_string()).expect("write samples");

        let generated = eval(name, file, &path, "generated");
        assert_eq!(generated["backend"], "generated");
        for key in ["dof", "joint_names", "joint_types", "parents"] {
            assert_eq!(generated[key], want[key], "{name}: {key}");
        }
        let frames = want["frames"].as_array().expect("frames");
        let vs_reference = worst(&generated, &want, frames, 1e-9, 1e-9);

        let runtime = eval(name, file, &path, "runtime");
        for key in ["name", "dof", "joint_names", "joint_types", "parents", "gravity", "frames"] {
            assert_eq!(generated[key], runtime[key], "{name}: {key}");
        }
        let all_frames = runtime["frames"].as_array().expect("frames");
        // Relative 1e-10, with an absolute floor far below any entry's scale (exact zeros of the
        // runtime may come out as rounding noise of the closed forms).
        let vs_runtime = worst(&generated, &runtime, all_frames, 1e-14, 1e-10);
        eprintln!("{name}: vs reference {vs_reference:.2e}, vs runtime {vs_runtime:.2e} (in tolerance units)");
    }
}

#[test]
fn compare_passes_on_the_double_pendulum_and_fails_with_zero_tolerance() {
    let robot = robot_path("double_pendulum.urdf").display().to_string();
    let reference_file = workspace_root().join("tests").join("reference").join("double_pendulum.json");
    let args: Vec<String> =
        vec!["compare".into(), robot.clone(), "--reference".into(), reference_file.display().to_string()];
    let out = resgen(&args);
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "compare failed ({}):\n{stdout}\n{stderr}", out.status);
    for title in ["generated vs runtime: 200 random states", "generated vs reference", "runtime vs reference"] {
        assert!(stdout.contains(title), "no {title:?}:\n{stdout}");
    }
    for q in ["M", "C", "c", "g", "tau", "kinetic_energy", "potential_energy", "fk", "jacobian"] {
        let rows: Vec<&str> = stdout.lines().filter(|l| l.split_whitespace().next() == Some(q)).collect();
        assert_eq!(rows.len(), 3, "{q}: one row per table:\n{stdout}");
        assert!(rows.iter().all(|r| r.ends_with(" ok")), "{q}:\n{stdout}");
    }

    let out = resgen(&["compare".into(), robot, "--samples".into(), "20".into(), "--tolerance".into(), "0".into()]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stdout}\n{stderr}");
    assert!(stdout.contains("FAIL"), "{stdout}");
    assert!(stderr.contains("beyond the tolerance") && !stderr.contains("panicked"), "{stderr}");
}

/// Runs `resgen eval --backend generated` on the double pendulum with `CARGO` set to `cargo`.
fn eval_with_cargo(cargo: &std::path::Path) -> Output {
    let dir = tempfile::tempdir().expect("temp dir");
    let samples = dir.path().join("s.json");
    std::fs::write(&samples, r#"{"samples":[{"q":[0,0],"qd":[0,0],"qdd":[0,0]}]}"#).expect("write");
    Command::new(env!("CARGO_BIN_EXE_resgen"))
        .args(["eval".as_ref(), robot_path("double_pendulum.urdf").as_os_str(), "--samples".as_ref()])
        .args([samples.as_os_str(), "--backend".as_ref(), "generated".as_ref()])
        .env("CARGO", cargo)
        .output()
        .expect("the resgen binary runs")
}

#[test]
fn missing_cargo_is_a_clear_error() {
    let out = eval_with_cargo(std::path::Path::new("/nonexistent/cargo"));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(out.stdout.is_empty() && !stderr.contains("panicked"), "{stderr}");
    assert!(stderr.contains("cannot run cargo") && stderr.contains("/nonexistent/cargo"), "{stderr}");
}

#[cfg(unix)]
#[test]
fn a_failed_build_shows_the_compiler_output() {
    use std::os::unix::fs::PermissionsExt;
    let dir = tempfile::tempdir().expect("temp dir");
    let fake = dir.path().join("cargo");
    std::fs::write(&fake, "#!/bin/sh\necho 'error[E0425]: simulated compiler failure' >&2\nexit 101\n").expect("write");
    std::fs::set_permissions(&fake, std::fs::Permissions::from_mode(0o755)).expect("chmod");
    let out = eval_with_cargo(&fake);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(out.stdout.is_empty() && !stderr.contains("panicked"), "{stderr}");
    assert!(stderr.contains("building the generated code failed"), "{stderr}");
    assert!(stderr.contains("simulated compiler failure"), "{stderr}");
}

/// `resgen eval ROBOT --samples SAMPLES --backend BACKEND`; the parsed report.
fn eval_file(robot: &std::path::Path, samples: &std::path::Path, backend: &str) -> Value {
    let args: Vec<String> = vec![
        "eval".into(),
        robot.display().to_string(),
        "--samples".into(),
        samples.display().to_string(),
        "--backend".into(),
        backend.into(),
    ];
    let out = resgen(&args);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "resgen {} failed: {stderr}", args.join(" "));
    serde_json::from_slice(&out.stdout).expect("stdout is one JSON report")
}

#[test]
fn eval_generated_adds_the_links_external_wrenches_as_the_runtime_does() {
    // The YuMi .par with a force on link 4 and a force and a moment on the flange: the generated
    // `external_wrench_torque` (transposed Jacobians) against the runtime's recursion, both in
    // `tau`, which exceeds the rigid-body torque of the file without the wrenches by exactly it.
    let dir = tempfile::tempdir().expect("temp dir");
    let mut text = std::fs::read_to_string(robot_path("yumi_left.par")).expect("read");
    for (key, list) in
        [("FX", "{0, 0, 0, 6, 0, 0, 0}"), ("FZ", "{0, 0, 0, 0, 0, 0, -15}"), ("CZ", "{0, 0, 0, 0, 0, 0, 0.8}")]
    {
        text = text.replacen(&format!("{key} = {{0, 0, 0, 0, 0, 0, 0}}"), &format!("{key} = {list}"), 1);
    }
    let loaded = dir.path().join("yumi_wrench.par");
    std::fs::write(&loaded, text).expect("write");
    let want = reference("yumi_left");
    let samples: Vec<Value> = want["samples"]
        .as_array()
        .expect("reference samples")
        .iter()
        .map(|s| json!({"q": s["q"], "qd": s["qd"], "qdd": s["qdd"]}))
        .collect();
    let path = dir.path().join("yumi.json");
    std::fs::write(&path, json!({ "samples": samples }).to_string()).expect("write samples");
    let generated = eval_file(&loaded, &path, "generated");
    let runtime = eval_file(&loaded, &path, "runtime");
    let plain = eval_file(&robot_path("yumi_left.par"), &path, "runtime");
    let (gs, rs, ps) = (generated["samples"].as_array(), runtime["samples"].as_array(), plain["samples"].as_array());
    let (gs, rs, ps) = (gs.expect("samples"), rs.expect("samples"), ps.expect("samples"));
    for (k, ((g, r), p)) in gs.iter().zip(rs).zip(ps).enumerate() {
        for q in ["tau", "external_wrench_torque"] {
            let (scaled, _) = max_scaled_error(&g[q], &r[q], 1e-12, 1e-10).unwrap_or_else(|e| panic!("{k} {q}: {e}"));
            assert!(scaled <= 1.0, "sample {k} {q}: generated {} vs runtime {}", g[q], r[q]);
        }
        assert!(p.get("external_wrench_torque").is_none(), "{p}");
        let tau_e: Vec<f64> =
            r["external_wrench_torque"].as_array().expect("τ_e").iter().filter_map(Value::as_f64).collect();
        let added: Vec<f64> = (0..7).map(|i| r["tau"][i].as_f64().unwrap() - p["tau"][i].as_f64().unwrap()).collect();
        let err = added.iter().zip(&tau_e).fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        assert!(err < 1e-9 && tau_e.iter().any(|v| v.abs() > 0.1), "sample {k}: {added:?} vs {tau_e:?}");
    }
}
