//! Scenario files: the documented example parses into the expected scenario; errors name the file
//! and the key, for every value the simulator does not accept and for runs beyond its limits.

use resgen_runtime::io::scenario::{ScenarioFileError, parse};
use resgen_runtime::parse::{LoadOptions, load};
use resgen_runtime::sim::{Controller, FaultKind, Problem, Reference, max_samples};

fn panda() -> resgen_runtime::Robot {
    let locks = vec![("panda_finger_joint1".to_string(), 0.0), ("panda_finger_joint2".to_string(), 0.0)];
    load(concat!(env!("CARGO_MANIFEST_DIR"), "/../robots/panda.urdf"), &LoadOptions { locks, params: vec![] }).unwrap()
}

const EXAMPLE: &str = r#"
duration = 3.0
control_dt = 0.001
substeps = 5
q0 = [0.0, 0.5, 0.0, -1.5, 0.0, 1.8, 0.0]
friction = true
[reference]
sinusoid = { amplitude = 0.3, omega = [1.0, 1.1, 1.2, 1.3, 1.4, 1.5, 1.6] }
[controller]
kind = "pd_gravity"
kp = 400.0
kd = 40.0
[[contact]]
link_name = "panda_hand"
point = [0.05, 0.0, 0.0]
force = [10.0, 0.0, -5.0]
start = 1.5
end = 1.8
[[fault]]
joint = 3
bias = 2.0
start = 2.0
[sensors]
q_noise = 1e-5
encoder_step = 3.8e-4
seed = 7
[model_error]
min = 0.1
max = 0.15
seed = 3
"#;

#[test]
fn documented_example_parses() {
    let robot = panda();
    let s = parse(EXAMPLE, "s.toml", false, &robot).unwrap();
    let sc = &s.scenario;
    assert_eq!(sc.q0[3], -1.5);
    assert!(matches!(&sc.reference, Reference::Sinusoid { amplitude, .. } if amplitude == &vec![0.3; 7]));
    assert!(matches!(&sc.controller, Controller::PdGravity { kp, .. } if kp[0] == 400.0));
    // panda_hand is merged into body 7 (index 6); the point is given in panda_hand's frame.
    assert_eq!(sc.contacts[0].body, 6);
    let hand = robot.frames().iter().find(|f| f.name == "panda_hand").unwrap();
    let want = hand.body_x_frame.transform_point(&resgen_runtime::spatial::Vec3::new(0.05, 0.0, 0.0));
    assert!((sc.contacts[0].point - want).norm() < 1e-15 && hand.body_x_frame.trans.norm() > 0.1);
    assert_eq!(sc.faults[0].joint, 2);
    assert_eq!(sc.faults[0].kind, FaultKind::Bias(2.0));
    assert_eq!(sc.sensors.seed, 7);
    assert_eq!(s.model_error.unwrap().max, 0.15);
}

#[test]
fn errors_name_the_culprit() {
    let robot = panda();
    let e = parse("duration = 1.0\nq0 = [0.0]\n", "s.toml", false, &robot).unwrap_err().to_string();
    assert!(e.contains("s.toml") && e.contains("q0") && e.contains("7 joints"), "{e}");
    let e =
        parse("duration = 1.0\n[[contact]]\nlink = 9\nforce = [1.0, 0.0, 0.0]\nstart = 0.0\n", "s.toml", false, &robot)
            .unwrap_err()
            .to_string();
    assert!(e.contains("contact.link = 9"), "{e}");
    let e = parse("duration = 1.0\n[controller]\nkind = \"magic\"\nkp = 1.0\nkd = 1.0\n", "s.toml", false, &robot)
        .unwrap_err()
        .to_string();
    assert!(e.contains("magic"), "{e}");
    let e = parse("duration = 1.0\ndurtion = 2.0\n", "s.toml", false, &robot).unwrap_err().to_string();
    assert!(e.contains("durtion"), "{e}");
    let e = parse("{\"duration\": 1.0, \"fault\": [{\"joint\": 1, \"start\": 0.0}]}", "s.json", true, &robot)
        .unwrap_err()
        .to_string();
    assert!(e.contains("exactly one of bias"), "{e}");
}

#[test]
fn a_diverging_simulation_is_an_error() {
    let robot = panda();
    let text = "duration = 1.0\n[reference]\nsetpoint = [0.5, 0.5, 0.5, -1.0, 0.5, 1.0, 0.5]\n[controller]\nkind = \"pd_gravity\"\nkp = 1e9\nkd = 1e7\n";
    let s = parse(text, "s.toml", false, &robot).unwrap();
    let e = match resgen_runtime::sim::simulate(&robot, &robot, &s.scenario) {
        Ok(_) => panic!("the simulation should diverge"),
        Err(e) => e.to_string(),
    };
    assert!(e.contains("diverged") && e.contains("gains"), "{e}");
    // The time and the quantity.
    assert!(e.contains("at t = 0.0") && e.contains("(\"panda_joint") && e.contains("left the physical range"), "{e}");
}

/// The error of `text` (a scenario for the Panda), which must not parse.
fn error(text: &str) -> String {
    match parse(text, "s.toml", false, &panda()) {
        Ok(s) => panic!("{text}: accepted as {s:?}"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn durations_and_periods_are_checked_before_the_run() {
    let max = max_samples(7);
    for (text, want) in [
        // Capacity overflow, a 152 TB allocation, a loop that never ends, NaN time stamps.
        ("duration = 1e15\n", "s.toml: duration = 1e15 with control_dt = 0.001 makes 1.000e18 samples".to_string()),
        ("duration = 1.0\ncontrol_dt = 1e-12\n", "s.toml: control_dt = 1e-12 is outside [1e-6, 1e6] s".into()),
        ("duration = inf\n", "s.toml: duration = inf is not a finite number".into()),
        ("duration = 1.0\ncontrol_dt = inf\n", "s.toml: control_dt = inf is not a finite number".into()),
        ("duration = nan\n", "s.toml: duration = NaN is not a finite number".into()),
        ("duration = -1.0\n", "s.toml: duration = -1 is negative".into()),
        ("duration = 1.0\ncontrol_dt = 0.0\n", "s.toml: control_dt = 0 is outside".into()),
        ("duration = 2e6\ncontrol_dt = 10.0\n", "s.toml: duration = 2000000 is outside [0, 1e6] s".into()),
        ("duration = 1.0\nsubsteps = 0\n", "s.toml: substeps = 0 is not positive".into()),
        ("duration = 1.0\nsubsteps = 1000000\n", "s.toml: substeps = 1000000 makes 1.000e9 integration steps".into()),
    ] {
        let e = error(text);
        assert!(e.starts_with(&want), "{text}: {e}");
    }
    let e = error("duration = 1e15\n");
    assert!(e.contains(&format!("at most {max} samples for a 7-joint robot")) && e.contains("split the run"), "{e}");
    // The limit itself: max samples are accepted, one more is not.
    let at = |samples: usize| format!("duration = {}\ncontrol_dt = 0.5\nsubsteps = 1\n", (samples - 1) as f64 * 0.5);
    assert!(parse(&at(max), "s.toml", false, &panda()).is_ok());
    match parse(&at(max + 1), "s.toml", false, &panda()) {
        Err(ScenarioFileError::Invalid { source, .. }) => {
            assert!(matches!(source.problem, Problem::TooManySamples { max: m, .. } if m == max), "{source}");
        }
        other => panic!("expected too many samples, got {other:?}"),
    }
}

#[test]
fn contacts_and_faults_that_would_never_act_are_errors() {
    let contact = |extra: &str| {
        format!(
            "duration = 3.0\n[[contact]]\nlink = 1\nforce = [1.0, 0.0, 0.0]\nstart = 0.0\n[[contact]]\nlink = 4\nforce = [1.0, 0.0, 0.0]\n{extra}"
        )
    };
    let fault = |extra: &str| format!("duration = 3.0\n[[fault]]\njoint = 2\ntotal_loss = true\n{extra}");
    for (text, want) in [
        (
            contact("start = 1.8\nend = 1.5\n"),
            "s.toml: [[contact]] 2: end = 1.5 is not after start = 1.8: the contact would never act",
        ),
        (contact("start = 1.5\nend = 1.5\n"), "s.toml: [[contact]] 2: end = 1.5 is not after start = 1.5"),
        (contact("start = nan\n"), "s.toml: [[contact]] 2: start = NaN is not a finite number"),
        (contact("start = 1.0\nend = nan\n"), "s.toml: [[contact]] 2: end = NaN is not a finite number"),
        (contact("start = -2.0\nend = -1.0\n"), "s.toml: [[contact]] 2: end = -1 is not after the run's start"),
        (
            contact("start = 3.5\n"),
            "s.toml: [[contact]] 2: start = 3.5 is after the last sample (t = 3 s): the contact would never act",
        ),
        (fault("start = nan\n"), "s.toml: [[fault]] 1: start = NaN is not a finite number"),
        (
            fault("start = 4.0\n"),
            "s.toml: [[fault]] 1: start = 4 is after the last sample (t = 3 s): the fault would never act",
        ),
    ] {
        let e = error(&text);
        assert!(e.starts_with(want), "{text}: {e}");
    }
    // A contact from before the run into it, and one until the end, are fine.
    assert!(parse(&contact("start = -1.0\nend = 0.5\n"), "s.toml", false, &panda()).is_ok());
    assert!(parse(&fault("start = 3.0\n"), "s.toml", false, &panda()).is_ok());
}

#[test]
fn every_value_is_checked_with_its_key() {
    let d = "duration = 1.0\n";
    let ctl = |kp: &str, kd: &str| format!("{d}[controller]\nkind = \"pd_gravity\"\nkp = {kp}\nkd = {kd}\n");
    let contact =
        |k: &str| format!("{d}[[contact]]\nlink_name = \"panda_hand\"\nforce = [1.0, 0.0, 0.0]\nstart = 0.5\n{k}\n");
    let fault = |k: &str| format!("{d}[[fault]]\njoint = 3\nstart = 0.5\n{k}\n");
    let sensors = |k: &str| format!("{d}[sensors]\n{k}\n");
    let model = |k: &str| format!("{d}[model_error]\n{k}\n");
    for (text, want) in [
        // NaN inputs were reported as "gains too high".
        (
            format!("{d}q0 = [0.0, nan, 0.0, -1.5, 0.0, 1.8, 0.0]\n"),
            "q0 (joint 2 \"panda_joint2\") = NaN is not a finite number",
        ),
        (
            format!("{d}qd0 = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1e308]\n"),
            "qd0 (joint 7 \"panda_joint7\") = 1e308 is outside [-1000000, 1000000]",
        ),
        (
            format!("{d}[reference]\nsetpoint = [0.0, 0.0, inf, 0.0, 0.0, 0.0, 0.0]\n"),
            "reference.setpoint (joint 3 \"panda_joint3\") = inf",
        ),
        (
            format!("{d}[reference]\nsinusoid = {{ amplitude = nan, omega = 1.0 }}\n"),
            "reference.sinusoid.amplitude (joint 1",
        ),
        (
            format!("{d}[reference]\nsinusoid = {{ amplitude = 0.1, omega = inf }}\n"),
            "reference.sinusoid.omega (joint 1",
        ),
        (ctl("-1.0", "1.0"), "controller.kp (joint 1 \"panda_joint1\") = -1 is negative"),
        (ctl("1.0", "nan"), "controller.kd (joint 1 \"panda_joint1\") = NaN is not a finite number"),
        (contact("rise = -0.1"), "[[contact]] 1: rise = -0.1 is negative"),
        (contact("point = [0.0, nan, 0.0]"), "[[contact]] 1: point = NaN is not a finite number"),
        (contact("point = [0.0, inf, 0.0]"), "[[contact]] 1: point = inf is not a finite number"),
        (
            format!("{d}[[contact]]\nlink = 2\nforce = [1.0, inf, 0.0]\nstart = 0.5\n"),
            "[[contact]] 1: force = inf is not a finite number",
        ),
        (fault("bias = nan"), "[[fault]] 1: bias = NaN is not a finite number"),
        (fault("effectiveness = 1.5"), "[[fault]] 1: effectiveness = 1.5 is outside [0, 1]"),
        (fault("effectiveness = -0.5"), "[[fault]] 1: effectiveness = -0.5 is outside [0, 1]"),
        (sensors("q_noise = -1e-5"), "sensors.q_noise = -1e-5 is negative"),
        (sensors("qd_noise = nan"), "sensors.qd_noise = NaN is not a finite number"),
        (sensors("tau_noise = inf"), "sensors.tau_noise = inf is not a finite number"),
        (
            sensors("encoder_step = 0.0"),
            "sensors.encoder_step = 0 is not positive: give the quantization step, or leave encoder_step out for none",
        ),
        (sensors("encoder_step = -3.8e-4"), "sensors.encoder_step = -0.00038 is negative"),
        // model_error min = 2 was blamed on the URDF.
        (model("min = 2.0\nmax = 3.0"), "model_error.min = 2 is outside [0, 1)"),
        (model("min = 0.1\nmax = 1.0"), "model_error.max = 1 is outside [0, 1)"),
        (model("min = 0.2\nmax = 0.1"), "model_error.max = 0.1 is below model_error.min = 0.2"),
        (model("min = nan\nmax = 0.1"), "model_error.min = NaN is not a finite number"),
    ] {
        let e = error(&text);
        assert!(e.starts_with(&format!("s.toml: {want}")), "{text}: {e}");
        assert!(!e.contains("gains"), "{e}");
    }
}
