//! End-to-end tests of `resgen info ROBOT --base-params`: the contract other programs read (first
//! line `base parameters: N`, one `NAME = EXPRESSION` line per base parameter, then the drives,
//! the rank tolerance and the gap), and the printed expressions checked against the runtime's
//! regressor: `Σ_a Y[:, lead_a] expr_a(π) = Y π` at random states, where `lead_a` is the standard
//! parameter each expression starts with.

use std::process::{Command, Output};

use resgen_runtime::Robot;
use resgen_runtime::ident::regressor::regressor;
use resgen_runtime::ident::{ParameterLayout, RegressorData, standard_parameters};
use resgen_runtime::parse::{LoadOptions, load};
use resgen_runtime::rng::SplitMix64;
use resgen_runtime::sample_models::random_state;
use resgen_tests::robot_path;

const PANDA_LOCKS: [&str; 4] = ["--lock", "panda_finger_joint1=0", "--lock", "panda_finger_joint2=0"];

/// Runs the binary with `args`.
fn resgen(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_resgen")).args(args).output().expect("the resgen binary runs")
}

/// `resgen info robots/<file> --base-params <extra>`; asserts success and returns stdout.
fn base_params(file: &str, extra: &[&str]) -> String {
    let robot = robot_path(file).display().to_string();
    let mut args = vec!["info", robot.as_str(), "--base-params"];
    args.extend_from_slice(extra);
    let out = resgen(&args);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "resgen info {file} --base-params failed: {stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// The report's parts: the count of the first line and the `(name, expression)` lines after it.
fn parse(text: &str) -> (usize, Vec<(String, String)>) {
    let mut lines = text.lines();
    let first = lines.next().expect("a first line");
    let count: usize = first
        .strip_prefix("base parameters: ")
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("first line {first:?} is not `base parameters: N`"));
    let params: Vec<(String, String)> = lines
        .take_while(|l| !l.is_empty())
        .map(|l| {
            let (name, expression) = l.split_once(" = ").unwrap_or_else(|| panic!("{l:?} is not NAME = EXPRESSION"));
            (name.to_string(), expression.to_string())
        })
        .collect();
    (count, params)
}

/// The terms `(coefficient, standard parameter)` of an expression such as `ZZ1 + 0.25*M2 - YY2`.
fn terms(expression: &str, layout: &ParameterLayout) -> Vec<(f64, usize)> {
    let mut out = Vec::new();
    let mut sign = 1.0;
    for token in expression.split(' ') {
        match token {
            "+" => sign = 1.0,
            "-" => sign = -1.0,
            t => {
                let (c, name) = t.split_once('*').map_or((1.0, t), |(c, n)| (c.parse().expect("a coefficient"), n));
                let k = layout.index_of(name).unwrap_or_else(|| panic!("{name} in {expression:?} is not a parameter"));
                out.push((sign * c, k));
            }
        }
    }
    out
}

/// Checks the printed expressions against the regressor of the robot (the rigid-body part).
fn check_expressions(robot: &Robot, params: &[(String, String)]) {
    let layout = ParameterLayout::new(robot);
    let pi = standard_parameters(robot);
    let inertial = layout.inertial_range();
    let parsed: Vec<Vec<(f64, usize)>> = params.iter().map(|(_, e)| terms(e, &layout)).collect();
    let mut reg = RegressorData::new(robot);
    let mut rng = SplitMix64::new(2024);
    for _ in 0..10 {
        let (q, qd, qdd) = random_state(robot, &mut rng);
        let y = regressor(robot, &mut reg, &q, &qd, &qdd).unwrap();
        let n = robot.dof();
        let want: Vec<f64> = (0..n).map(|i| inertial.clone().map(|k| y[(i, k)] * pi[k]).sum()).collect();
        let mut got = vec![0.0; n];
        for t in &parsed {
            let value: f64 = t.iter().map(|&(c, k)| c * pi[k]).sum();
            for (i, g) in got.iter_mut().enumerate() {
                *g += y[(i, t[0].1)] * value;
            }
        }
        let scale = want.iter().fold(1.0_f64, |m, v| m.max(v.abs()));
        let e = got.iter().zip(&want).fold(0.0_f64, |m, (g, w)| m.max((g - w).abs())) / scale;
        // The coefficients are printed to 12 significant digits.
        assert!(e < 1e-9, "{}: the printed base parameters do not reproduce τ ({e:e})", robot.name());
    }
}

fn load_robot(file: &str, locks: &[(&str, f64)]) -> Robot {
    let options = LoadOptions { locks: locks.iter().map(|(n, v)| (n.to_string(), *v)).collect(), params: Vec::new() };
    load(robot_path(file), &options).unwrap()
}

#[test]
fn double_pendulum_has_six() {
    let text = base_params("double_pendulum.urdf", &[]);
    assert!(text.starts_with("base parameters: 6\n"), "{text}");
    let (count, params) = parse(&text);
    assert_eq!(params.len(), count);
    check_expressions(&load_robot("double_pendulum.urdf", &[]), &params);
    // The rotor of joint 1 regroups onto the first base parameter; the rest are identifiable.
    let drives = text.lines().find(|l| l.starts_with("drive parameters: ")).expect("a drive line");
    assert!(drives.starts_with("drive parameters: IA2 FV1 FV2 FS1 FS2 "), "{drives}");
    assert!(text.lines().any(|l| l.starts_with("IA1: not identifiable separately; regrouped onto ")), "{text}");
}

#[test]
fn puma560_has_36() {
    let text = base_params("puma560.toml", &[]);
    let (count, params) = parse(&text);
    assert_eq!((count, params.len()), (36, 36), "{text}");
    assert_eq!(params[0].0, "ZZR1");
    check_expressions(&load_robot("puma560.toml", &[]), &params);
    let drives = text.lines().find(|l| l.starts_with("drive parameters: ")).expect("a drive line");
    let listed: Vec<&str> = drives["drive parameters: ".len()..].split(" (").next().unwrap().split(' ').collect();
    let mut want = vec!["IA3", "IA4", "IA5", "IA6"];
    let friction: Vec<String> = ["FV", "FS"].iter().flat_map(|p| (1..=6).map(move |i| format!("{p}{i}"))).collect();
    want.extend(friction.iter().map(String::as_str));
    assert_eq!(listed, want);
    for ia in ["IA1", "IA2"] {
        assert!(text.lines().any(|l| l.starts_with(&format!("{ia}: not identifiable separately"))), "{text}");
    }
    // The rank decision is reported, with a wide gap.
    for what in ["inertial parameters", "with the drives"] {
        let gap = text
            .lines()
            .find(|l| l.starts_with(&format!("rank gap ({what}): ")))
            .unwrap_or_else(|| panic!("no rank gap line for {what}:\n{text}"));
        let ratio: f64 = gap.rsplit("ratio ").next().unwrap().trim_end_matches(')').parse().unwrap();
        assert!(ratio > 1e9, "{gap}");
        assert!(text.lines().any(|l| l.starts_with(&format!("rank tolerance ({what}): "))), "{text}");
    }
}

#[test]
fn panda_with_locked_fingers_has_43() {
    let text = base_params("panda.urdf", &PANDA_LOCKS);
    let (count, params) = parse(&text);
    assert_eq!((count, params.len()), (43, 43));
    let locks = [("panda_finger_joint1", 0.0), ("panda_finger_joint2", 0.0)];
    check_expressions(&load_robot("panda.urdf", &locks), &params);
}

#[test]
fn base_params_is_a_report_of_its_own() {
    let robot = robot_path("puma560.toml").display().to_string();
    let out = resgen(&["info", &robot, "--base-params", "--ops"]);
    assert_eq!(out.status.code(), Some(2), "--base-params with --ops is a usage error");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("--base-params") && stderr.contains("--ops"), "{stderr}");
}
