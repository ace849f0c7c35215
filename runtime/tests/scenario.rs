//! Scenario files: the documented example parses into the expected scenario; errors name the key.

use resgen_runtime::io::scenario::parse;
use resgen_runtime::parse::{LoadOptions, load};
use resgen_runtime::sim::{Controller, FaultKind, Reference};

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
}
