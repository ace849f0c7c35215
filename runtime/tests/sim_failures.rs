//! The simulator never writes a made-up value: a singular inertia matrix, a non-finite quantity,
//! a diverging state and the values and limits of a scenario are errors with the time, the
//! quantity or the key; a valid run's samples are all finite.

use resgen_runtime::Robot;
use resgen_runtime::model::{ChildOrder, JointKind, JointSpec, JointSpecKind, LinkSpec, RobotBuilder};
use resgen_runtime::parse::{LoadOptions, load};
use resgen_runtime::sim::{
    Contact, Controller, Fault, FaultKind, Problem, Reference, Sample, Scenario, ScenarioError, Sensors, Singularity,
    max_samples, simulate, with_model_error,
};
use resgen_runtime::spatial::{Inertia, Mat3, Transform, Vec3};

fn panda() -> Robot {
    let locks = vec![("panda_finger_joint1".to_string(), 0.0), ("panda_finger_joint2".to_string(), 0.0)];
    load(concat!(env!("CARGO_MANIFEST_DIR"), "/../robots/panda.urdf"), &LoadOptions { locks, params: vec![] }).unwrap()
}

/// A two-joint chain: `shoulder` (about z) moves `upper`, `tip` (about `tip_axis`, 0.3 m out along
/// x) moves `lower`; `lower` has `lower_mass` kg spread as a 0.2 m rod, `upper` 1 kg unless
/// `massless_upper`.
fn chain(lower_mass: f64, tip_axis: Vec3, tip_offset: Vec3, massless_upper: bool) -> RobotBuilder {
    let rod = |m: f64| Inertia::from_com(m, &Vec3::new(0.1, 0.0, 0.0), &(Mat3::identity() * (m * 0.2 * 0.2 / 12.0)));
    let mut b = RobotBuilder::new("chain", "<test>");
    b.order = ChildOrder::Declaration;
    b.link(LinkSpec::new("base", Inertia::zero()));
    b.link(LinkSpec::new("upper", if massless_upper { Inertia::zero() } else { rod(1.0) }));
    b.link(LinkSpec::new("lower", rod(lower_mass)));
    b.joint(JointSpec::new("shoulder", JointSpecKind::Moving(JointKind::Continuous), "base", "upper"));
    let mut tip = JointSpec::new("tip", JointSpecKind::Moving(JointKind::Continuous), "upper", "lower");
    tip.origin = Transform::new(Mat3::identity(), tip_offset);
    tip.axis = tip_axis;
    b.joint(tip);
    b
}

fn scenario(n: usize) -> Scenario {
    Scenario {
        duration: 0.2,
        control_dt: 1e-3,
        substeps: 2,
        q0: vec![0.0; n],
        qd0: vec![0.0; n],
        reference: Reference::Setpoint(vec![0.0; n]),
        controller: Controller::PdGravity { kp: vec![10.0; n], kd: vec![1.0; n] },
        contacts: vec![],
        faults: vec![],
        sensors: Sensors::default(),
        friction: false,
    }
}

fn all_finite(samples: &[Sample]) -> bool {
    samples.iter().all(|s| {
        s.t.is_finite()
            && [&s.q, &s.qd, &s.tau, &s.q_true, &s.tau_ext, &s.tau_fault]
                .iter()
                .all(|v| v.iter().all(|x| x.is_finite()))
    })
}

#[test]
fn a_massless_tip_is_diagnosed_before_the_run() {
    let robot = chain(0.0, Vec3::z(), Vec3::new(0.3, 0.0, 0.0), false).build().unwrap();
    let mut s = scenario(2);
    s.faults = vec![Fault { joint: 1, kind: FaultKind::Bias(-50.0), start: 0.0 }];
    match simulate(&robot, &robot, &s) {
        Err(e @ ScenarioError::SingularInertia { t, joint: 2, cause: Singularity::NoInertia, .. }) => {
            assert_eq!(t, 0.0);
            let m = e.to_string();
            assert!(
                m.contains("t = 0 s") && m.contains("joint 2 (\"tip\")") && m.contains("no inertia about its axis"),
                "{m}"
            );
        }
        other => panic!("expected a singular inertia matrix at joint 2, got {other:?}"),
    }
}

#[test]
fn a_joint_that_moves_only_what_the_one_before_it_moves_is_diagnosed() {
    // Coaxial joints with a massless link between them: M = [[I, I], [I, I]].
    let robot = chain(1.0, Vec3::z(), Vec3::zeros(), true).build().unwrap();
    match simulate(&robot, &robot, &scenario(2)) {
        Err(e @ ScenarioError::SingularInertia { joint: 2, .. }) => {
            assert!(e.to_string().contains("t = 0 s"), "{e}");
        }
        other => panic!("expected a singular inertia matrix at joint 2, got {other:?}"),
    }
}

#[test]
fn a_valid_chain_runs_and_every_sample_is_finite() {
    let robot = chain(1.0, Vec3::y(), Vec3::new(0.3, 0.0, 0.0), false).build().unwrap();
    let mut s = scenario(2);
    s.faults = vec![Fault { joint: 1, kind: FaultKind::Bias(-5.0), start: 0.05 }];
    let out = simulate(&robot, &robot, &s).unwrap();
    assert_eq!(out.len(), 201);
    assert!(all_finite(&out));
    // The bias moves the tip (it is not frozen).
    assert!(out.last().unwrap().q_true[1].abs() > 1e-3, "{:?}", out.last().unwrap().q_true);
}

#[test]
fn huge_inputs_end_in_an_error_with_the_time_and_the_quantity_never_in_nan() {
    let robot = panda();
    let base = || {
        let mut s = scenario(7);
        s.q0 = vec![0.0, 0.3, 0.0, -1.8, 0.0, 2.0, 0.8];
        s.reference = Reference::Setpoint(s.q0.clone());
        s.duration = 0.05;
        s
    };
    let contact =
        |force: Vec3| Contact { body: 3, point: Vec3::zeros(), force, start: 0.0, end: f64::INFINITY, rise: 0.0 };
    let mut cases: Vec<(Scenario, &str)> = Vec::new();
    let mut s = base();
    s.sensors.tau_noise = 1e308;
    cases.push((s, "measured torque τ"));
    let mut s = base();
    s.sensors.q_noise = 1e308;
    cases.push((s, "t = 0 s"));
    let mut s = base();
    s.sensors.qd_noise = 1e308;
    cases.push((s, "t = 0 s"));
    let mut s = base();
    s.reference = Reference::Setpoint(vec![1e308; 7]);
    cases.push((s, "commanded torque τ"));
    let mut s = base();
    s.contacts = vec![contact(Vec3::new(1e308, 1e308, 1e308))];
    cases.push((s, "t = "));
    let mut s = base();
    s.faults = vec![Fault { joint: 1, kind: FaultKind::Bias(1e308), start: 0.0 }];
    cases.push((s, "t = "));
    let mut s = base();
    s.faults = vec![Fault { joint: 1, kind: FaultKind::Bias(-1e308), start: 0.0 }];
    s.reference = Reference::Setpoint(vec![1e300; 7]);
    cases.push((s, "t = "));
    for (s, want) in cases {
        match simulate(&robot, &robot, &s) {
            Ok(out) => panic!("{s:?}: no error; finite samples: {}", all_finite(&out)),
            Err(e) => {
                let m = e.to_string();
                assert!(m.contains(want) && m.contains("t = ") && !m.contains("NaN s"), "{m}");
            }
        }
    }
}

#[test]
fn divergence_gives_the_time_and_the_quantity() {
    let robot = panda();
    let mut s = scenario(7);
    s.reference = Reference::Setpoint(vec![0.5, 0.5, 0.5, -1.0, 0.5, 1.0, 0.5]);
    s.controller = Controller::PdGravity { kp: vec![1e9; 7], kd: vec![1e7; 7] };
    match simulate(&robot, &robot, &s) {
        Err(e @ ScenarioError::Diverged { t, .. }) => {
            let m = e.to_string();
            assert!(t > 0.0 && m.contains(&format!("t = {t} s")) && m.contains("(\"panda_joint"), "{m}");
            assert!(m.contains("left the physical range") && m.contains("gains"), "{m}");
        }
        other => panic!("expected a divergence, got {other:?}"),
    }
}

/// The library checks the scenario it is given as the file reader does: no hang, no huge
/// allocation, no NaN time stamps.
#[test]
fn a_scenario_built_in_code_is_checked_before_it_runs() {
    let robot = panda();
    let key = |s: &Scenario| match simulate(&robot, &robot, s) {
        Err(ScenarioError::Invalid(v)) => (v.key, v.problem),
        other => panic!("{s:?}: expected an invalid value, got {other:?}"),
    };
    let mut s = scenario(7);
    s.duration = 1e15;
    assert!(matches!(key(&s), (k, Problem::TooManySamples { max, .. }) if k == "duration" && max == max_samples(7)));
    s.duration = f64::INFINITY;
    assert!(matches!(key(&s), (k, Problem::NotFinite) if k == "duration"));
    let mut s = scenario(7);
    s.control_dt = 1e-12;
    assert_eq!(key(&s).0, "control_dt");
    s.control_dt = f64::INFINITY;
    assert!(matches!(key(&s), (k, Problem::NotFinite) if k == "control_dt"));
    let mut s = scenario(7);
    s.substeps = 1 << 40;
    assert!(matches!(key(&s), (k, Problem::TooManySteps { .. }) if k == "substeps"));
    let mut s = scenario(7);
    s.contacts = vec![Contact { body: 3, point: Vec3::zeros(), force: Vec3::x(), start: 0.1, end: 0.05, rise: 0.0 }];
    assert!(matches!(key(&s), (k, Problem::EndNotAfterStart { .. }) if k == "[[contact]] 1: end"));
    let mut s = scenario(7);
    s.faults = vec![Fault { joint: 2, kind: FaultKind::TotalLoss, start: f64::NAN }];
    assert!(matches!(key(&s), (k, Problem::NotFinite) if k == "[[fault]] 1: start"));
    let mut s = scenario(7);
    s.q0[2] = f64::NAN;
    assert!(matches!(key(&s), (k, Problem::NotFinite) if k == "q0 (joint 3 \"panda_joint3\")"));
}

#[test]
fn a_model_error_beyond_one_is_an_error_of_the_scenario() {
    let desc = resgen_runtime::parse::load_description(
        concat!(env!("CARGO_MANIFEST_DIR"), "/../robots/double_pendulum.urdf"),
        &LoadOptions::default(),
    )
    .unwrap();
    match with_model_error(&desc, 2.0, 3.0, 1) {
        Err(ScenarioError::Invalid(v)) => assert_eq!(v.key, "model_error.min"),
        other => panic!("expected an invalid model_error.min, got {other:?}"),
    }
    match with_model_error(&desc, 0.2, 0.1, 1) {
        Err(ScenarioError::Invalid(v)) => assert!(v.to_string().contains("model_error.max = 0.1 is below"), "{v}"),
        other => panic!("expected an invalid model_error.max, got {other:?}"),
    }
    assert!(with_model_error(&desc, 0.1, 0.15, 1).is_ok());
}
