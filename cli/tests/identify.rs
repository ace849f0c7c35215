//! `resgen identify` and `--params` end to end: identification of a robot whose true parameters
//! differ from its URDF (noise-free logs with exact accelerations recover the base parameters and
//! the friction; the two-step method with constant-velocity runs), `eval --params` reproduces the
//! identified model, `generate --params` emits its numbers, a log that does not excite the
//! parameters and a model of another robot are refused, and the closing of the loop: on a
//! simulated robot 20 % off its URDF, `detect --params` has far smaller residuals than the
//! nominal model and detects at least as many small collisions without false alarms.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use resgen_runtime::algorithms::{Data, rnea};
use resgen_runtime::ident::{BaseOptions, ParameterSet, base_parameters, standard_parameters};
use resgen_runtime::io::identified_model::{ModelFile, base_torque};
use resgen_runtime::io::log::Log;
use resgen_runtime::parse::{LoadOptions, load};
use resgen_runtime::rng::SplitMix64;
use resgen_runtime::spatial::Real;
use resgen_runtime::{Dynamics, Robot, RuntimeDynamics};
use serde_json::Value;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn resgen<S: AsRef<std::ffi::OsStr>>(args: &[S]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_resgen")).current_dir(root()).args(args).output().expect("run resgen")
}

/// Asserts success without a panic and returns stderr.
fn ok(out: &Output) -> String {
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "failed ({}): {stderr}", out.status);
    assert!(!stderr.contains("panicked"), "{stderr}");
    stderr
}

/// Asserts exit code 1 without a panic and every needle in stderr; returns stderr.
fn fails(out: &Output, needles: &[&str]) -> String {
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(out.status.code(), Some(1), "exit code; stderr: {stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    for n in needles {
        assert!(stderr.contains(n), "stderr lacks {n:?}: {stderr}");
    }
    stderr
}

fn s(path: &Path) -> &str {
    path.to_str().expect("UTF-8 temp path")
}

const UR5: &str = "robots/ur5.urdf";
const FV: [Real; 6] = [0.6, 0.6, 0.4, 0.2, 0.15, 0.1];
const FS: [Real; 6] = [1.2, 1.2, 0.8, 0.4, 0.3, 0.2];

/// The value of attribute `name` in `tag` (`name="…"`), with its byte range in `tag`.
fn attribute(tag: &str, name: &str) -> Option<(std::ops::Range<usize>, String)> {
    let key = format!(" {name}=\"");
    let start = tag.find(&key)? + key.len();
    let end = start + tag[start..].find('"')?;
    Some((start..end, tag[start..end].to_string()))
}

/// `text` with attribute `name` of the first element `<element` in it mapped by `f`.
fn map_attribute(text: &str, element: &str, name: &str, f: impl Fn(&str) -> String) -> String {
    let Some(at) = text.find(&format!("<{element}")) else { return text.to_string() };
    let end = at + text[at..].find('>').expect("a closed tag");
    let tag = &text[at..end];
    let Some((range, value)) = attribute(tag, name) else { return text.to_string() };
    format!("{}{}{}", &text[..at + range.start], f(&value), &text[at + range.end..])
}

fn scale_list(value: &str, factor: Real) -> String {
    value
        .split_whitespace()
        .map(|v| format!("{:?}", v.parse::<Real>().expect("a number") * factor))
        .collect::<Vec<_>>()
        .join(" ")
}

/// The "true" robot of a URDF: every link's mass, centre of mass and inertia scaled by seeded
/// factors in `[1 − spread, 1 + spread]` (a consistent body again), and the moving joints' friction
/// set to `fv`, `fs` (in the order of their `<dynamics>` elements).
fn perturbed_urdf(text: &str, seed: u64, spread: Real, fv: &[Real], fs: &[Real]) -> String {
    let mut rng = SplitMix64::new(seed);
    let mut out = String::new();
    let mut rest = text;
    while let Some(start) = rest.find("<inertial>") {
        let end = start + rest[start..].find("</inertial>").expect("closed inertial");
        out.push_str(&rest[..start]);
        let mut block = rest[start..end].to_string();
        let (fm, fc, fi) = (
            rng.uniform(1.0 - spread, 1.0 + spread),
            rng.uniform(1.0 - spread, 1.0 + spread),
            rng.uniform(1.0 - spread, 1.0 + spread),
        );
        block = map_attribute(&block, "mass", "value", |v| scale_list(v, fm));
        block = map_attribute(&block, "origin", "xyz", |v| scale_list(v, fc));
        for name in ["ixx", "ixy", "ixz", "iyy", "iyz", "izz"] {
            block = map_attribute(&block, "inertia", name, |v| scale_list(v, fi));
        }
        out.push_str(&block);
        rest = &rest[end..];
    }
    out.push_str(rest);
    let mut joint = 0;
    let mut result = String::new();
    let mut rest = out.as_str();
    while let Some(at) = rest.find("<dynamics ") {
        let end = at + rest[at..].find("/>").expect("closed dynamics");
        result.push_str(&rest[..at]);
        result.push_str(&format!("<dynamics damping=\"{}\" friction=\"{}\"", fv[joint], fs[joint]));
        joint += 1;
        rest = &rest[end..];
    }
    result.push_str(rest);
    assert_eq!(joint, fv.len(), "one <dynamics> per moving joint");
    result
}

fn load_robot(path: &Path) -> Robot {
    load(path, &LoadOptions::default()).expect("the robot loads")
}

/// A log with exact `q, q̇, q̈` (the optional qdd columns) of a multi-sine per joint, its torques
/// `RNEA + FV q̇ + FS sgn q̇` of `truth` (plus `noise` on τ), or with `still` joints held.
fn exact_log(truth: &Robot, duration: Real, dt: Real, seed: u64, still: &[usize]) -> Log {
    let n = truth.dof();
    let mut rng = SplitMix64::new(seed);
    let mid = [0.0, -1.2, 1.2, -1.5, -1.5, 0.0];
    let waves: Vec<Vec<(Real, Real, Real)>> = (0..n)
        .map(|i| {
            (0..3)
                .map(|k| {
                    (
                        0.35,
                        2.0 * std::f64::consts::PI * (0.1 + 0.2 * k as Real + 0.07 * i as Real),
                        rng.uniform(0.0, std::f64::consts::TAU),
                    )
                })
                .collect()
        })
        .collect();
    let mut data = Data::new(truth);
    let mut log = Log { qd: Some(vec![]), qdd: Some(vec![]), ..Log::default() };
    for k in 0..=(duration / dt).round() as usize {
        let t = k as Real * dt;
        let (mut q, mut qd, mut qdd) = (mid[..n].to_vec(), vec![0.0; n], vec![0.0; n]);
        for i in (0..n).filter(|i| !still.contains(i)) {
            for &(a, w, p) in &waves[i] {
                q[i] += a * (w * t + p).sin();
                qd[i] += a * w * (w * t + p).cos();
                qdd[i] -= a * w * w * (w * t + p).sin();
            }
        }
        let mut tau = rnea::rnea(truth, &mut data, &q, &qd, &qdd).expect("rnea").as_slice().to_vec();
        for (i, j) in truth.joints().iter().enumerate() {
            tau[i] += j.drive.viscous_friction * qd[i]
                + j.drive.coulomb_friction * qd[i].signum() * (qd[i] != 0.0) as u8 as Real;
        }
        log.t.push(t);
        log.q.push(q);
        log.qd.as_mut().unwrap().push(qd);
        log.qdd.as_mut().unwrap().push(qdd);
        log.tau.push(tau);
    }
    log
}

/// Constant-velocity runs of each joint in turn (±0.2, ±0.5, ±0.9 rad/s, 0.8 s each), the others
/// held, with exact accelerations.
fn friction_log(truth: &Robot, dt: Real) -> Log {
    let n = truth.dof();
    let mid = [0.0, -1.2, 1.2, -1.5, -1.5, 0.0];
    let (accel, hold) = (3.0, 0.8);
    let mut data = Data::new(truth);
    let mut log = Log { qd: Some(vec![]), qdd: Some(vec![]), ..Log::default() };
    let mut t = 0.0;
    for j in 0..n {
        let mut segments = vec![(0.2, 0.0)];
        for v in [0.2, 0.5, 0.9] {
            segments.extend([
                (v / accel, accel),
                (hold, 0.0),
                (2.0 * v / accel, -accel),
                (hold, 0.0),
                (v / accel, accel),
            ]);
        }
        let (mut pos, mut vel): (Real, Real) = (mid[j] - 0.4, 0.0);
        for (duration, a) in segments {
            for _ in 0..(duration / dt).round() as usize {
                let (mut q, mut qd, mut qdd) = (mid[..n].to_vec(), vec![0.0; n], vec![0.0; n]);
                q[j] = pos;
                qd[j] = if vel.abs() < 1e-12 { 0.0 } else { vel };
                qdd[j] = a;
                let mut tau = rnea::rnea(truth, &mut data, &q, &qd, &qdd).expect("rnea").as_slice().to_vec();
                let d = &truth.joints()[j].drive;
                tau[j] +=
                    d.viscous_friction * qd[j] + d.coulomb_friction * qd[j].signum() * (qd[j] != 0.0) as u8 as Real;
                log.t.push(t);
                log.q.push(q);
                log.qd.as_mut().unwrap().push(qd);
                log.qdd.as_mut().unwrap().push(qdd);
                log.tau.push(tau);
                pos += vel * dt + 0.5 * a * dt * dt;
                vel += a * dt;
                t += dt;
            }
        }
    }
    log
}

/// A temporary directory with the true UR5 (`true.urdf`) and its robot.
struct Setup {
    dir: tempfile::TempDir,
    nominal: Robot,
    truth: Robot,
    true_urdf: PathBuf,
}

impl Setup {
    fn new(seed: u64) -> Setup {
        let dir = tempfile::tempdir().expect("temp dir");
        let text = std::fs::read_to_string(root().join(UR5)).expect("read the UR5");
        let true_urdf = dir.path().join("true.urdf");
        std::fs::write(&true_urdf, perturbed_urdf(&text, seed, 0.2, &FV, &FS)).expect("write the true robot");
        Setup { nominal: load_robot(&root().join(UR5)), truth: load_robot(&true_urdf), dir, true_urdf }
    }

    fn path(&self, name: &str) -> PathBuf {
        self.dir.path().join(name)
    }

    fn write_log(&self, name: &str, log: &Log) -> PathBuf {
        let path = self.path(name);
        std::fs::write(&path, log.to_csv()).expect("write a log");
        path
    }

    /// The true base parameters (of the nominal robot's structure).
    fn true_base(&self) -> Vec<Real> {
        let base = base_parameters(&self.nominal, ParameterSet::Inertial, &BaseOptions::default()).unwrap();
        base.base_values(standard_parameters(&self.truth).as_slice()).unwrap().iter().copied().collect()
    }
}

fn read_json(path: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(path).expect("read JSON")).expect("JSON")
}

fn numbers(v: &Value) -> Vec<Real> {
    v.as_array().expect("an array").iter().map(|x| x.as_f64().expect("a number")).collect()
}

#[test]
fn noise_free_identification_recovers_the_model_and_eval_reproduces_it() {
    let setup = Setup::new(5);
    let excite = setup.write_log("excite.csv", &exact_log(&setup.truth, 10.0, 2e-3, 1, &[]));
    let valid = setup.write_log("valid.csv", &exact_log(&setup.truth, 4.0, 2e-3, 2, &[]));
    let model = setup.path("model.json");
    let stderr = ok(&resgen(&["identify", UR5, "--log", s(&excite), "--validate", s(&valid), "--out", s(&model)]));
    assert!(stderr.contains("one-step method") && stderr.contains("q̈ logged"), "{stderr}");
    assert!(stderr.contains("RMS valid") && stderr.contains("wrote"), "{stderr}");

    // The contract's fields.
    let m = read_json(&model);
    let want = setup.true_base();
    let entries = m["base_parameters"].as_array().expect("base_parameters");
    assert_eq!(entries.len(), want.len());
    let scale = want.iter().fold(0.0, |a: Real, b| a.max(b.abs()));
    let mut worst: Real = 0.0;
    for (e, w) in entries.iter().zip(&want) {
        for key in ["name", "value", "std", "expression"] {
            assert!(!e[key].is_null(), "{key} in {e}");
        }
        worst = worst.max((e["value"].as_f64().unwrap() - w).abs() / scale);
    }
    println!("CLI noise-free recovery: {} base parameters, max error {worst:.2e} of max |π_b|", want.len());
    assert!(worst < 1e-6, "{worst:e}");
    for (j, f) in m["friction"].as_array().unwrap().iter().enumerate() {
        assert!((f["viscous"].as_f64().unwrap() - FV[j]).abs() < 1e-6, "{f}");
        assert!((f["coulomb"].as_f64().unwrap() - FS[j]).abs() < 1e-6, "{f}");
        assert!(f["viscous_std"].is_number() && f["coulomb_std"].is_number());
    }
    for log in ["identification", "validation"] {
        let rms = numbers(&m["fit"][log]["rms"]);
        assert_eq!(rms.len(), 6);
        assert!(rms.iter().all(|&r| r < 1e-6), "{log}: {rms:?}");
        assert_eq!(numbers(&m["fit"][log]["mse"]).len(), 6);
    }
    assert_eq!(m["method"], "one-step");
    assert_eq!(m["robot"]["name"], "ur5");
    assert_eq!(m["robot"]["base_parameter_count"], want.len());
    assert_eq!(m["robot"]["independent_columns"].as_array().unwrap().len(), want.len());
    assert!(m["condition_number"].as_f64().unwrap() > 1.0 && m["robot"]["rank_tolerance"].as_f64().unwrap() > 0.0);
    assert_eq!(numbers(&m["noise_std"]).len(), 6);
    assert_eq!(m["processing"]["torque_timing"], "sampled");

    // eval --params: the identified model's τ, g, M, C and kinetic energy are the true robot's,
    // τ is Y_b π̂_b by the regressor, the potential energy agrees up to a constant.
    let mut rng = SplitMix64::new(9);
    let states: Vec<(Vec<Real>, Vec<Real>, Vec<Real>)> =
        (0..6).map(|_| resgen_runtime::sample_models::random_state(&setup.nominal, &mut rng)).collect();
    let samples = serde_json::json!({"samples": states.iter().map(|(q, qd, qdd)| serde_json::json!({"q": q, "qd": qd, "qdd": qdd})).collect::<Vec<_>>()});
    let samples_path = setup.path("samples.json");
    std::fs::write(&samples_path, samples.to_string()).unwrap();
    let out = resgen(&["eval", UR5, "--params", s(&model), "--samples", s(&samples_path)]);
    let stderr = ok(&out);
    assert!(stderr.contains("potential energy only up to a constant"), "{stderr}");
    let report: Value = serde_json::from_slice(&out.stdout).expect("eval prints JSON");
    let file = ModelFile::read(&model).unwrap();
    let mut truth = RuntimeDynamics::new(setup.truth.clone());
    let n = 6;
    let mut potential = Vec::new();
    for (k, (q, qd, qdd)) in states.iter().enumerate() {
        let e = &report["samples"][k];
        let tau = numbers(&e["tau"]);
        let mut want = nalgebra::DVector::zeros(n);
        truth.inverse_dynamics(q, qd, qdd, &mut want).unwrap();
        let scale = want.amax();
        let yb = base_torque(&file, &setup.nominal, "model.json", q, qd, qdd).unwrap();
        for i in 0..n {
            assert!((tau[i] - want[i]).abs() < 1e-6 * scale, "sample {k}: tau {tau:?} vs {want}");
            assert!((tau[i] - yb[i]).abs() < 1e-9 * scale, "sample {k}: tau {tau:?} vs Y_b π_b {yb:?}");
        }
        let mut g = nalgebra::DVector::zeros(n);
        truth.gravity(q, &mut g).unwrap();
        let eg = numbers(&e["g"]);
        assert!((0..n).all(|i| (eg[i] - g[i]).abs() < 1e-6 * g.amax()), "g {eg:?} vs {g}");
        let mut mm = nalgebra::DMatrix::zeros(n, n);
        truth.mass_matrix(q, &mut mm).unwrap();
        for (i, row) in e["M"].as_array().unwrap().iter().enumerate() {
            let row = numbers(row);
            assert!((0..n).all(|c| (row[c] - mm[(i, c)]).abs() < 1e-6 * mm.amax()), "M row {i}");
        }
        let kinetic = truth.kinetic_energy(q, qd).unwrap();
        assert!((e["kinetic_energy"].as_f64().unwrap() - kinetic).abs() < 1e-6 * kinetic.abs());
        potential.push((e["potential_energy"].as_f64().unwrap(), truth.potential_energy(q).unwrap()));
    }
    let (u0, v0) = potential[0];
    for &(u, v) in &potential[1..] {
        assert!(((u - u0) - (v - v0)).abs() < 1e-6 * (v - v0).abs().max(1.0), "ΔU {} vs {}", u - u0, v - v0);
    }

    // generate --params: the header names the model, the friction constants are its numbers.
    let crate_dir = setup.path("ur5_identified");
    ok(&resgen(&["generate", UR5, "--params", s(&model), "--out", s(&crate_dir)]));
    let lib = std::fs::read_to_string(crate_dir.join("src/lib.rs")).unwrap();
    let header = lib.lines().next().unwrap();
    assert!(header.contains("--params ") && header.contains("model.json"), "{header}");
    let constants = |name: &str| -> Vec<Real> {
        let at = lib.find(&format!("pub const {name}:")).expect("the constant");
        let start = at + lib[at..].find("= [").unwrap() + 3;
        let end = start + lib[start..].find("];").unwrap();
        lib[start..end].split(',').map(str::trim).filter(|v| !v.is_empty()).map(|v| v.parse().unwrap()).collect()
    };
    let fv = constants("FRICTION_VISCOUS");
    for (j, f) in file.friction.iter().enumerate() {
        assert_eq!(fv[j], f.viscous.max(0.0), "FV{}", j + 1);
    }
}

#[test]
fn two_step_identification_with_a_friction_log() {
    let setup = Setup::new(8);
    let excite = setup.write_log("excite.csv", &exact_log(&setup.truth, 8.0, 2e-3, 3, &[]));
    let runs = setup.write_log("friction.csv", &friction_log(&setup.truth, 2e-3));
    let model = setup.path("model.json");
    let stderr = ok(&resgen(&[
        "identify",
        UR5,
        "--log",
        s(&excite),
        "--friction-log",
        s(&runs),
        "--torque-timing",
        "sampled",
        "--out",
        s(&model),
    ]));
    assert!(
        stderr.contains("two-step method") && stderr.contains("passes of friction and base parameters"),
        "{stderr}"
    );
    let m = read_json(&model);
    assert_eq!(m["method"], "two-step");
    assert_eq!(m["processing"]["friction"]["log"], s(&runs));
    for (j, f) in m["friction"].as_array().unwrap().iter().enumerate() {
        assert!((f["viscous"].as_f64().unwrap() - FV[j]).abs() < 1e-6 * FV[j], "{f}");
        assert!((f["coulomb"].as_f64().unwrap() - FS[j]).abs() < 1e-6 * FS[j], "{f}");
        assert_eq!(f["intervals"], 6, "{f}");
    }
    let want = setup.true_base();
    let scale = want.iter().fold(0.0, |a: Real, b| a.max(b.abs()));
    let got: Vec<Real> =
        m["base_parameters"].as_array().unwrap().iter().map(|e| e["value"].as_f64().unwrap()).collect();
    let worst = got.iter().zip(&want).map(|(a, b)| (a - b).abs() / scale).fold(0.0, Real::max);
    println!("CLI two-step recovery: max error {worst:.2e} of max |π_b|");
    assert!(worst < 1e-6, "{worst:e}");

    // The method must fit the logs given.
    let out = setup.path("other.json");
    fails(
        &resgen(&["identify", UR5, "--log", s(&excite), "--method", "two-step", "--out", s(&out)]),
        &["--friction-log"],
    );
    fails(
        &resgen(&[
            "identify",
            UR5,
            "--log",
            s(&excite),
            "--friction-log",
            s(&runs),
            "--method",
            "one-step",
            "--out",
            s(&out),
        ]),
        &["does not read --friction-log"],
    );
    assert!(!out.exists());
}

#[test]
fn a_log_that_does_not_excite_the_parameters_is_refused() {
    let setup = Setup::new(2);
    let still = setup.write_log("still.csv", &exact_log(&setup.truth, 4.0, 2e-3, 4, &[5]));
    let model = setup.path("model.json");
    let stderr = fails(
        &resgen(&["identify", UR5, "--log", s(&still), "--out", s(&model)]),
        &[s(&still), "does not excite the parameters", "richer excitation", "FV6"],
    );
    assert!(!model.exists(), "nothing written: {stderr}");
    // A log too short for the derivative window.
    let mut short = exact_log(&setup.truth, 0.02, 2e-3, 4, &[]);
    (short.qd, short.qdd) = (None, None);
    let short = setup.write_log("short.csv", &short);
    fails(&resgen(&["identify", UR5, "--log", s(&short), "--out", s(&model)]), &[s(&short), "record a longer log"]);
}

#[test]
fn a_model_is_refused_for_another_robot_and_where_it_does_not_apply() {
    let setup = Setup::new(3);
    let excite = setup.write_log("excite.csv", &exact_log(&setup.truth, 6.0, 2e-3, 5, &[]));
    let model = setup.path("model.json");
    ok(&resgen(&["identify", UR5, "--log", s(&excite), "--out", s(&model)]));
    let samples = "robots/samples/yumi_left.json";
    fails(
        &resgen(&["eval", "robots/yumi_left.toml", "--params", s(&model), "--samples", samples]),
        &["was identified on robot \"ur5\"", "robots/ur5.urdf", "yumi_left"],
    );
    let samples_path = setup.path("samples.json");
    std::fs::write(&samples_path, r#"{"samples":[{"q":[0,0,0,0,0],"qd":[0,0,0,0,0],"qdd":[0,0,0,0,0]}]}"#).unwrap();
    fails(
        &resgen(&["eval", UR5, "--lock", "wrist_3_joint=0", "--params", s(&model), "--samples", s(&samples_path)]),
        &["was identified on robot \"ur5\"", "moving joints"],
    );
    // Where the model does not apply: elastic joints, a perturbed controller model.
    fails(
        &resgen(&[
            "eval",
            UR5,
            "--params",
            s(&model),
            "--elastic",
            "robots/ur5.elastic.toml",
            "--samples",
            s(&samples_path),
        ]),
        &["--params", "rigid joints"],
    );
    // The generated backend builds the identified model's crate and agrees with the runtime.
    let six = setup.path("six.json");
    std::fs::write(
        &six,
        r#"{"samples":[{"q":[0.1,-1.0,1.2,-0.4,0.3,0.2],"qd":[0.5,-0.2,0.3,0.1,-0.4,0.6],"qdd":[1,-2,0.5,3,-1,2]}]}"#,
    )
    .unwrap();
    let report = |backend: &str| -> serde_json::Value {
        let out = resgen(&["eval", UR5, "--params", s(&model), "--backend", backend, "--samples", s(&six)]);
        ok(&out);
        serde_json::from_slice(&out.stdout).unwrap()
    };
    let (runtime, generated) = (report("runtime"), report("generated"));
    for key in ["tau", "g", "M"] {
        let flat = |v: &serde_json::Value| -> Vec<f64> {
            let x = &v["samples"][0][key];
            match x.as_array().and_then(|a| a.first()).and_then(|f| f.as_array()) {
                Some(_) => x
                    .as_array()
                    .unwrap()
                    .iter()
                    .flat_map(|r| r.as_array().unwrap().iter())
                    .map(|v| v.as_f64().unwrap())
                    .collect(),
                None => x.as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect(),
            }
        };
        let (a, b) = (flat(&runtime), flat(&generated));
        assert_eq!(a.len(), b.len(), "{key}");
        assert!(!a.is_empty(), "{key}");
        for (x, y) in a.iter().zip(&b) {
            assert!((x - y).abs() <= 1e-9 * (1.0 + y.abs()), "{key}: runtime {x} vs generated {y}");
        }
    }
    let scenario = setup.path("scenario.toml");
    std::fs::write(&scenario, "duration = 0.2\n[model_error]\nmin = 0.1\nmax = 0.2\nseed = 1\n").unwrap();
    let log = setup.path("sim.csv");
    fails(
        &resgen(&["simulate", UR5, "--params", s(&model), "--scenario", s(&scenario), "--out", s(&log)]),
        &["[model_error]", "do not determine"],
    );
    // simulate and calibrate run on it.
    std::fs::write(&scenario, "duration = 0.5\nfriction = true\nq0 = [0.0, -1.2, 1.2, -1.5, -1.5, 0.0]\n").unwrap();
    ok(&resgen(&["simulate", UR5, "--params", s(&model), "--scenario", s(&scenario), "--out", s(&log)]));
    let thresholds = setup.path("thresholds.json");
    ok(&resgen(&["calibrate", UR5, "--params", s(&model), "--log", s(&log), "--out", s(&thresholds)]));
    // A model file is an input: no output may overwrite it.
    let before = std::fs::read(&model).unwrap();
    fails(
        &resgen(&["detect", UR5, "--params", s(&model), "--log", s(&log), "--residuals", s(&model)]),
        &["--residuals", "--params"],
    );
    fails(&resgen(&["identify", UR5, "--log", s(&excite), "--out", s(&excite)]), &["--out", "--log"]);
    assert_eq!(std::fs::read(&model).unwrap(), before);
    // A file that is not a model.
    fails(
        &resgen(&["eval", UR5, "--params", s(&thresholds), "--samples", s(&samples_path)]),
        &["not a model file", "resgen-velocity-thresholds"],
    );
}

/// Reads a CSV of numbers with a header.
fn read_csv(path: &Path) -> Vec<Vec<Real>> {
    std::fs::read_to_string(path)
        .expect("read CSV")
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse().expect("a number")).collect())
        .collect()
}

/// The collision-detection run's motion (without contacts): a multi-sine unlike the excitation's.
const MOTION: &str = "duration = 10.0
q0 = [0.3, -1.0, 1.0, -1.3, -1.6, 0.2]
friction = true
[reference]
sinusoid = { offset = [0.3, -1.0, 1.0, -1.3, -1.6, 0.2], amplitude = [0.8, 0.4, 0.6, 0.7, 0.6, 0.8], omega = [1.1, 0.7, 1.5, 1.9, 2.5, 3.1] }
[controller]
kind = \"computed_torque\"
kp = 400.0
kd = 40.0
[sensors]
tau_noise = 0.02
q_noise = 1e-6
seed = 4
";

/// Closing the loop (the key test of identification): a UR5 whose true masses, centres of mass and
/// inertias differ from its URDF by ±20 % and which has friction is identified from a simulated
/// multi-sine excitation with the URDF's structure; on a separate simulated run with eight small
/// collisions, `detect --params` has residuals at least 3× smaller outside the contacts than with
/// the nominal URDF, and detects at least as many collisions without false alarms. Each model's
/// thresholds are the smallest without false alarms on the same motion without contacts (its
/// largest residual per joint, plus 20 %).
#[test]
fn the_identified_model_closes_the_loop_to_collision_detection() {
    let setup = Setup::new(5);
    let truth_urdf = s(&setup.true_urdf).to_string();
    let excite_toml = setup.path("excite.toml");
    std::fs::write(
        &excite_toml,
        "duration = 15.0\nq0 = [0.0, -1.2, 1.2, -1.5, -1.5, 0.0]\nfriction = true\n[reference]\nsinusoid = { offset = \
         [0.0, -1.2, 1.2, -1.5, -1.5, 0.0], amplitude = [1.2, 0.6, 0.9, 1.0, 1.0, 1.2], omega = [0.9, 1.3, 1.7, 2.3, \
         2.9, 3.7] }\n[controller]\nkind = \"computed_torque\"\nkp = 400.0\nkd = 40.0\n[sensors]\ntau_noise = \
         0.02\nq_noise = 1e-6\nseed = 3\n",
    )
    .unwrap();
    let free_toml = setup.path("free.toml");
    std::fs::write(&free_toml, MOTION).unwrap();
    // Eight collisions of 0.3 s, 4 N to 20 N, on links 2 to 6.
    let mut hits = MOTION.to_string();
    let contacts: Vec<(usize, Real, Real)> =
        [(3, 4.0), (2, 6.0), (4, 8.0), (3, 10.0), (5, 12.0), (2, 14.0), (6, 16.0), (4, 20.0)]
            .iter()
            .enumerate()
            .map(|(i, &(link, force))| (link, force, 1.0 + 1.1 * i as Real))
            .collect();
    for &(link, force, start) in &contacts {
        hits.push_str(&format!(
            "[[contact]]\nlink = {link}\npoint = [0.0, 0.0, 0.05]\nforce = [{}, 0.0, {}]\nstart = {start}\nend = {}\nrise = 0.02\n",
            0.8 * force,
            -0.6 * force,
            start + 0.3
        ));
    }
    let hit_toml = setup.path("hit.toml");
    std::fs::write(&hit_toml, hits).unwrap();
    let (excite, free, hit, truth) =
        (setup.path("excite.csv"), setup.path("free.csv"), setup.path("hit.csv"), setup.path("truth.csv"));
    ok(&resgen(&["simulate", &truth_urdf, "--scenario", s(&excite_toml), "--out", s(&excite)]));
    ok(&resgen(&["simulate", &truth_urdf, "--scenario", s(&free_toml), "--out", s(&free)]));
    ok(&resgen(&["simulate", &truth_urdf, "--scenario", s(&hit_toml), "--out", s(&hit), "--truth", s(&truth)]));

    let model = setup.path("model.json");
    let stderr = ok(&resgen(&["identify", UR5, "--log", s(&excite), "--validate", s(&free), "--out", s(&model)]));
    print!("{}", stderr.lines().filter(|l| !l.starts_with("warning")).map(|l| format!("{l}\n")).collect::<String>());
    let m = read_json(&model);
    assert_eq!(m["processing"]["torque_timing"], "held", "resgen simulate holds its torques");

    let contact_flag: Vec<Real> = read_csv(&truth).iter().map(|r| *r.last().unwrap()).collect();
    let mut figures = Vec::new();
    for (name, params) in [("nominal URDF", None), ("identified", Some(s(&model)))] {
        let detect = |log: &Path, residuals: &Path, thresholds: Option<&str>| {
            let mut args = vec![
                "detect",
                UR5,
                "--log",
                s(log),
                "--residuals",
                s(residuals),
                "--torque-timing",
                "held",
                "--friction",
                "true",
            ];
            if let Some(p) = params {
                args.extend(["--params", p]);
            }
            if let Some(t) = thresholds {
                args.extend(["--thresholds", t]);
            }
            let out = resgen(&args);
            ok(&out);
            String::from_utf8_lossy(&out.stdout)
                .lines()
                .map(|l| serde_json::from_str::<Value>(l).unwrap())
                .collect::<Vec<_>>()
        };
        // The smallest thresholds without false alarms on the contact-free run, plus 20 %.
        let r_free = setup.path("r_free.csv");
        detect(&free, &r_free, None);
        let free_rows = read_csv(&r_free);
        let thresholds: Vec<String> =
            (1..=6).map(|i| format!("{}", 1.2 * free_rows.iter().map(|r| r[i].abs()).fold(0.0, Real::max))).collect();
        let r_hit = setup.path("r_hit.csv");
        let events = detect(&hit, &r_hit, Some(&thresholds.join(",")));
        // RMS of the residual outside the contacts (and 0.2 s after each, while it decays).
        let rows = read_csv(&r_hit);
        let (mut sum, mut count, mut last) = (0.0, 0usize, Real::NEG_INFINITY);
        for (k, r) in rows.iter().enumerate() {
            if contact_flag[k] > 0.0 {
                last = r[0];
                continue;
            }
            if r[0] - last > 0.2 {
                sum += r[1..7].iter().map(|v| v * v).sum::<Real>();
                count += 6;
            }
        }
        let rms = (sum / count as Real).sqrt();
        let onsets: Vec<Real> = events.iter().map(|e| e["t"].as_f64().unwrap()).collect();
        let detected = contacts.iter().filter(|&&(_, _, t0)| onsets.iter().any(|&t| t >= t0 && t <= t0 + 0.4)).count();
        let false_alarms =
            onsets.iter().filter(|&&t| !contacts.iter().any(|&(_, _, t0)| t >= t0 && t <= t0 + 0.6)).count();
        println!(
            "closing the loop, {name}: residual RMS outside contacts {rms:.4} N·m, thresholds [{}], {detected}/{} \
             collisions detected, {false_alarms} false alarms",
            thresholds.iter().map(|t| format!("{:.3}", t.parse::<Real>().unwrap())).collect::<Vec<_>>().join(", "),
            contacts.len()
        );
        figures.push((rms, detected, false_alarms));
    }
    let ((rms_nominal, det_nominal, fa_nominal), (rms_ident, det_ident, fa_ident)) = (figures[0], figures[1]);
    println!("closing the loop: residual ratio nominal / identified = {:.1}", rms_nominal / rms_ident);
    assert!(rms_nominal >= 3.0 * rms_ident, "residual RMS {rms_nominal} (nominal) vs {rms_ident} (identified)");
    assert!(det_ident >= det_nominal, "detections {det_ident} (identified) vs {det_nominal} (nominal)");
    assert_eq!((fa_nominal, fa_ident), (0, 0), "false alarms");
    assert!(det_ident > det_nominal, "the identified model detects more of the small collisions");
}
