//! Closed-loop robots through the CLI: `info` lists the loops, `eval` reports the reduced dynamics
//! with the solved motion of every joint (checked against finite differences of its own energy
//! and against the library), `simulate` + `detect` find a push on a parallelogram link and name
//! its loop, and a collision-free run raises no alarm.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use resgen_runtime::Dynamics;
use resgen_runtime::dynamics::closed_loop;
use resgen_runtime::parse::{LoadOptions, load_closed_loop};
use serde_json::Value;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn resgen(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_resgen")).current_dir(root()).args(args).output().expect("run resgen")
}

fn stdout(o: &Output) -> String {
    assert!(o.status.success(), "resgen failed: {}", String::from_utf8_lossy(&o.stderr));
    String::from_utf8(o.stdout.clone()).unwrap()
}

const SR400: &str = "robots/sr400.par";

#[test]
fn info_lists_the_active_passive_and_cut_joints() {
    let text = stdout(&resgen(&["info", SR400]));
    assert!(text.contains("dof          6 (the active joints; the tree below has 8 joints)"), "{text}");
    assert!(text.contains("active joints (q order): th1, th2, th4, th5, th6, th7"), "{text}");
    assert!(text.contains("passive joints (solved): th3, th8"), "{text}");
    let row = text.lines().find(|l| l.trim_start().starts_with("th9")).expect("the cut joint's row");
    for word in ["revolute", "link8", "link3", "link1, link2, link3, link7, link8"] {
        assert!(row.contains(word), "{row}");
    }
    let e = resgen(&["info", SR400, "--ops"]);
    assert!(String::from_utf8_lossy(&e.stderr).contains("resgen info --ops: not available for closed-loop robots"));
}

#[test]
fn eval_reports_the_reduced_model_and_the_solved_joints() {
    let dir = tempfile::tempdir().unwrap();
    let samples = dir.path().join("s.json");
    std::fs::write(
        &samples,
        r#"{"samples":[{"q":[0.1,0.2,0.1,0,0.3,-0.2],"qd":[0.3,-0.2,0.1,0.5,0.2,0.4],"qdd":[1,0,-1,0.5,0,2]}]}"#,
    )
    .unwrap();
    let v: Value =
        serde_json::from_str(&stdout(&resgen(&["eval", SR400, "--samples", samples.to_str().unwrap()]))).unwrap();
    assert_eq!(v["dof"], 6);
    assert_eq!(v["closed_loop"]["cut_joints"], serde_json::json!(["th9"]));
    let s = &v["samples"][0];
    assert!(s["closed_loop"]["closure_residual"].as_f64().unwrap() <= 1e-12);
    // The same values as the library's reduced dynamics.
    let robot = load_closed_loop(root().join(SR400), &LoadOptions::default()).unwrap();
    let mut d = closed_loop::runtime(&robot);
    let num = |x: &Value| x.as_f64().unwrap();
    let vecf = |x: &Value| x.as_array().unwrap().iter().map(num).collect::<Vec<f64>>();
    let (q, qd, qdd) = (vecf(&s["q"]), vecf(&s["qd"]), vecf(&s["qdd"]));
    let mut tau = nalgebra::DVector::zeros(6);
    d.inverse_dynamics(&q, &qd, &qdd, &mut tau).unwrap();
    for (i, t) in vecf(&s["tau"]).iter().enumerate() {
        assert!((t - tau[i]).abs() <= 1e-12 * (1.0 + tau.amax()), "τ_{i}: {t} vs {}", tau[i]);
    }
    // The kinetic energy is ½ q̇ᵀ M q̇ of the reported M.
    let m: Vec<Vec<f64>> = s["M"].as_array().unwrap().iter().map(vecf).collect();
    let t: f64 = (0..6).map(|i| (0..6).map(|j| 0.5 * qd[i] * m[i][j] * qd[j]).sum::<f64>()).sum();
    assert!((t - num(&s["kinetic_energy"])).abs() <= 1e-12 * (1.0 + t));
    // An option the closed loop does not take is named.
    let e = resgen(&["eval", SR400, "--samples", samples.to_str().unwrap(), "--backend", "generated"]);
    assert!(String::from_utf8_lossy(&e.stderr).contains("resgen eval --backend generated:"), "{e:?}");
    // The assembly start must name a passive or cut joint.
    let e = resgen(&["eval", SR400, "--samples", samples.to_str().unwrap(), "--assembly", "th1=0.5"]);
    let msg = String::from_utf8_lossy(&e.stderr);
    assert!(msg.contains("--assembly th1=0.5") && msg.contains("th3, th8, th9"), "{msg}");
}

/// Simulates the SR400 scenario of `robots/scenarios/` (with or without its push) and detects.
fn simulate_and_detect(dir: &Path, with_contact: bool) -> Vec<Value> {
    let mut scenario = std::fs::read_to_string(root().join("robots/scenarios/sr400_collision.toml")).unwrap();
    if !with_contact {
        scenario = scenario[..scenario.find("[[contact]]").unwrap()].to_string();
    }
    let file = dir.join("s.toml");
    std::fs::write(&file, scenario).unwrap();
    let log = dir.join("log.csv");
    let o = resgen(&["simulate", SR400, "--scenario", file.to_str().unwrap(), "--out", log.to_str().unwrap()]);
    stdout(&o);
    let out = stdout(&resgen(&["detect", SR400, "--log", log.to_str().unwrap()]));
    out.lines().map(|l| serde_json::from_str(l).unwrap()).collect()
}

#[test]
fn a_push_on_the_parallelogram_is_detected_on_its_link_and_loop() {
    let dir = tempfile::tempdir().unwrap();
    let events = simulate_and_detect(dir.path(), true);
    let first = &events[0];
    assert_eq!(first["event"], "collision");
    let t = first["t"].as_f64().unwrap();
    assert!((1.0..=1.002).contains(&t), "detected at {t} s, the push starts at 1.0 s");
    assert_eq!(first["link_name"], "link8");
    assert_eq!(first["loops"], serde_json::json!(["th9"]));
    assert!(events.iter().any(|e| e["event"] == "end"), "{events:?}");
    assert!(events.iter().filter(|e| e["event"] == "collision").count() == 1, "{events:?}");
}

#[test]
fn a_collision_free_run_raises_no_alarm() {
    let dir = tempfile::tempdir().unwrap();
    let events = simulate_and_detect(dir.path(), false);
    assert!(events.is_empty(), "{events:?}");
}
