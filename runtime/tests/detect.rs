//! Offline detection on simulated logs of two robots: every collision detected within a few
//! samples of its onset on the right link, no false alarm on collision-free runs, faults isolated.

use std::f64::consts::{FRAC_PI_2, PI};

use resgen_runtime::detect::{EventKind, Mode, Options, detect};
use resgen_runtime::io::log::Log;
use resgen_runtime::parse::{LoadOptions, load};
use resgen_runtime::sim::{Contact, Controller, Fault, FaultKind, Reference, Scenario, Sensors, simulate};
use resgen_runtime::spatial::Vec3;
use resgen_runtime::{Robot, RuntimeDynamics};

fn robot(file: &str, locks: &[(&str, f64)]) -> Robot {
    let options = LoadOptions { locks: locks.iter().map(|(n, v)| (n.to_string(), *v)).collect(), params: vec![] };
    load(format!("{}/../robots/{file}", env!("CARGO_MANIFEST_DIR")), &options).unwrap()
}

fn panda() -> Robot {
    robot("panda.urdf", &[("panda_finger_joint1", 0.0), ("panda_finger_joint2", 0.0)])
}

/// Sinusoidal tracking with computed torque around a mid-range configuration.
fn tracking(robot: &Robot, duration: f64, contacts: Vec<Contact>, faults: Vec<Fault>) -> Scenario {
    let n = robot.dof();
    let offset: Vec<f64> = robot
        .joints()
        .iter()
        .map(|j| j.limits.filter(|l| l.lower.is_finite()).map_or(0.3, |l| 0.5 * (l.lower + l.upper)))
        .collect();
    Scenario {
        duration,
        control_dt: 1e-3,
        substeps: 5,
        q0: offset.clone(),
        qd0: (0..n).map(|i| 0.3 * (1.0 + 0.1 * i as f64)).collect(),
        reference: Reference::Sinusoid {
            offset,
            amplitude: vec![0.3; n],
            omega: (0..n).map(|i| 1.0 + 0.1 * i as f64).collect(),
        },
        controller: Controller::ComputedTorque { kp: vec![400.0; n], kd: vec![40.0; n] },
        contacts,
        faults,
        sensors: Sensors::default(),
        friction: false,
    }
}

fn yumi_regulation(contacts: Vec<Contact>) -> Scenario {
    Scenario {
        duration: 2.5,
        control_dt: 1e-3,
        substeps: 5,
        q0: vec![FRAC_PI_2; 7],
        qd0: vec![0.0; 7],
        reference: Reference::Setpoint(vec![0.0, PI, 0.0, -FRAC_PI_2, PI, PI, PI]),
        controller: Controller::ComputedTorque { kp: vec![200.0; 7], kd: vec![200.0; 7] },
        contacts,
        faults: vec![],
        sensors: Sensors::default(),
        friction: false,
    }
}

/// Runs a scenario and offline detection with default options; returns the events.
fn events(robot: &Robot, s: &Scenario, options: &Options) -> Vec<resgen_runtime::detect::Event> {
    let samples = simulate(robot, robot, s).unwrap();
    let log = Log::from_samples(&samples, true);
    let mut d = RuntimeDynamics::new(robot.clone());
    detect(robot, &mut d, &log, options).unwrap().events
}

#[test]
fn collisions_on_several_links_of_two_robots_are_detected_and_isolated() {
    let cases: Vec<(Robot, Scenario, usize)> = {
        let mut v = Vec::new();
        let p = panda();
        for body in [1usize, 3, 5, 6] {
            let com = p.bodies()[body].inertia.com().unwrap_or_else(Vec3::zeros);
            // Off the joint axis (a force through the axis exerts no torque on that joint).
            let c = Contact {
                rise: 0.0,
                body,
                point: com + Vec3::new(0.05, 0.0, 0.03),
                force: Vec3::new(15.0, -10.0, 8.0),
                start: 1.0,
                end: 1.3,
            };
            v.push((p.clone(), tracking(&p, 1.6, vec![c], vec![]), body));
        }
        let y = robot("yumi_left.toml", &[]);
        for body in [2usize, 4, 6] {
            let com = y.bodies()[body].inertia.com().unwrap_or_else(Vec3::zeros);
            let c = Contact {
                rise: 0.0,
                body,
                point: com + Vec3::new(0.04, 0.0, 0.0),
                force: Vec3::new(-8.0, 12.0, 5.0),
                start: 1.5,
                end: 2.0,
            };
            v.push((y.clone(), yumi_regulation(vec![c]), body));
        }
        v
    };
    for (robot, s, body) in cases {
        let ev = events(&robot, &s, &Options::default());
        let collisions: Vec<_> = ev.iter().filter(|e| e.kind == EventKind::Collision).collect();
        assert_eq!(collisions.len(), 1, "{} body {body}: events {ev:?}", robot.name());
        let e = collisions[0];
        let delay = e.t - s.contacts[0].start;
        eprintln!(
            "{} link {}: detected after {:.1} ms, isolated link {} ({})",
            robot.name(),
            body + 1,
            delay * 1e3,
            e.link + 1,
            e.link_name
        );
        assert!((0.0..=0.005).contains(&delay), "{} body {body}: delay {delay}", robot.name());
        assert_eq!(e.link, body, "{} body {body}: isolated {}", robot.name(), e.link);
        let end = ev.iter().find(|e| e.kind == EventKind::End).expect("end event");
        assert!(end.t > s.contacts[0].end && end.t < s.contacts[0].end + 0.1, "end at {}", end.t);
    }
}

#[test]
fn collision_free_runs_raise_no_alarm() {
    for robot in [panda(), robot("yumi_left.toml", &[]), robot("ur5.urdf", &[]), robot("puma560.toml", &[])] {
        let s = tracking(&robot, 3.0, vec![], vec![]);
        let ev = events(&robot, &s, &Options::default());
        assert!(ev.is_empty(), "{}: false alarms {ev:?}", robot.name());
        let ev = events(
            &robot,
            &s,
            &Options { velocity: resgen_runtime::detect::VelocitySource::Difference, ..Options::default() },
        );
        assert!(ev.is_empty(), "{} (differentiated velocity): false alarms {ev:?}", robot.name());
    }
}

#[test]
fn actuator_faults_are_reported_on_their_joint() {
    let p = panda();
    let s = tracking(&p, 1.5, vec![], vec![Fault { joint: 4, kind: FaultKind::LossOfEffectiveness(0.3), start: 0.8 }]);
    let ev = events(&p, &s, &Options { mode: Mode::Fault, ..Options::default() });
    let faults: Vec<_> = ev.iter().filter(|e| e.kind == EventKind::Fault).collect();
    assert!(!faults.is_empty(), "{ev:?}");
    assert_eq!(faults[0].link, 4, "{ev:?}");
    assert!(faults[0].t >= 0.8 && faults[0].t < 0.82, "{ev:?}");
}

#[test]
fn logs_without_velocity_work_with_differences_and_the_velocity_observer() {
    use resgen_runtime::detect::VelocitySource;
    let p = panda();
    let com = p.bodies()[3].inertia.com().unwrap();
    let c = Contact {
        rise: 0.0,
        body: 3,
        point: com + Vec3::new(0.05, 0.0, 0.03),
        force: Vec3::new(15.0, -10.0, 8.0),
        start: 1.0,
        end: 1.3,
    };
    let s = tracking(&p, 1.6, vec![c], vec![]);
    let samples = simulate(&p, &p, &s).unwrap();
    let log = Log::from_samples(&samples, false);
    for (velocity, max_delay) in [(VelocitySource::Difference, 0.003), (VelocitySource::Observer(50.0), 0.01)] {
        let mut d = RuntimeDynamics::new(p.clone());
        let ev = detect(&p, &mut d, &log, &Options { velocity, ..Options::default() }).unwrap().events;
        let col: Vec<_> = ev.iter().filter(|e| e.kind == EventKind::Collision).collect();
        assert_eq!(col.len(), 1, "{velocity:?}: {ev:?}");
        let delay = col[0].t - 1.0;
        eprintln!("{velocity:?}: detected after {:.1} ms on link {}", delay * 1e3, col[0].link + 1);
        assert!((-0.0011..=max_delay).contains(&delay) && col[0].link == 3, "{velocity:?}: {ev:?}");
    }
}

#[test]
fn hard_collisions_and_intentional_pushes_are_told_apart() {
    let y = robot("yumi_left.toml", &[]);
    let com = y.bodies()[4].inertia.com().unwrap() + Vec3::new(0.04, 0.0, 0.0);
    let options = Options { classify: true, ..Options::default() };
    for (rise, want) in [(0.0, EventKind::Collision), (0.6, EventKind::Contact)] {
        let c = Contact { rise, body: 4, point: com, force: Vec3::new(-8.0, 12.0, 5.0), start: 1.5, end: 2.4 };
        let ev = events(&y, &yumi_regulation(vec![c]), &options);
        let first = ev.iter().find(|e| e.kind != EventKind::End).expect("an event");
        eprintln!("rise {rise} s: {:?} on link {} at {:.3} s", first.kind, first.link + 1, first.t);
        assert_eq!(first.kind, want, "{ev:?}");
        assert_eq!(first.link, 4);
    }
}

#[test]
fn isolation_on_a_tree_names_the_branch() {
    // Panda with its fingers free: joints 8 and 9 (the fingers) branch off link 7.
    let p = robot("panda.urdf", &[]);
    assert_eq!(p.dof(), 9);
    let finger = p.joint_index("panda_finger_joint1").unwrap();
    let cases = [
        (finger, Vec3::new(0.0, 0.01, 0.03), Vec3::new(0.0, -6.0, 0.0)),
        (6, Vec3::new(0.05, 0.0, 0.05), Vec3::new(10.0, -8.0, 6.0)),
    ];
    for (body, point, force) in cases {
        let c = Contact { rise: 0.0, body, point, force, start: 1.0, end: 1.3 };
        let mut s = tracking(&p, 1.5, vec![c], vec![]);
        s.reference = Reference::Setpoint(s.q0.clone());
        s.qd0 = vec![0.0; 9];
        let ev = events(&p, &s, &Options::default());
        let col: Vec<_> = ev.iter().filter(|e| e.kind == EventKind::Collision).collect();
        assert_eq!(col.len(), 1, "{ev:?}");
        eprintln!(
            "tree: contact on body {} ({}) isolated as link {} ({})",
            body + 1,
            p.bodies()[body].name,
            col[0].link + 1,
            col[0].link_name
        );
        assert_eq!(col[0].link, body, "{ev:?}");
    }
}

#[test]
fn friction_model_is_used_only_when_the_log_shows_it() {
    // The double pendulum's URDF has joint damping 0.05 N·m·s/rad.
    let dp = robot("double_pendulum.urdf", &[]);
    for plant_friction in [false, true] {
        let mut s = tracking(&dp, 2.0, vec![], vec![]);
        s.friction = plant_friction;
        let samples = simulate(&dp, &dp, &s).unwrap();
        let log = Log::from_samples(&samples, true);
        let mut d = RuntimeDynamics::new(dp.clone());
        let det = detect(&dp, &mut d, &log, &Options::default()).unwrap();
        assert_eq!(det.friction, plant_friction);
        assert!(det.events.is_empty(), "{:?}", det.events);
    }
}

#[test]
fn torque_timing_is_read_from_the_log() {
    // A 1 kHz log of a controller running at 10 kHz: within each logged interval the torque
    // varies, so interpolating between samples fits better than holding.
    let p = panda();
    let mut s = tracking(&p, 1.5, vec![], vec![]);
    s.control_dt = 1e-4;
    s.substeps = 1;
    let fine = simulate(&p, &p, &s).unwrap();
    let coarse: Vec<_> = fine.iter().step_by(10).cloned().collect();
    for (samples, hold) in [(coarse, false), (simulate(&p, &p, &tracking(&p, 1.5, vec![], vec![])).unwrap(), true)] {
        let log = Log::from_samples(&samples, true);
        let mut d = RuntimeDynamics::new(p.clone());
        let det = detect(&p, &mut d, &log, &Options::default()).unwrap();
        assert_eq!(det.torque_hold, hold);
        assert!(det.events.is_empty(), "{:?}", det.events);
    }
}

#[test]
fn simultaneous_contacts_on_two_branches_are_two_events() {
    // Panda with free fingers: a push on the left finger, and 100 ms later one on the right finger.
    let p = robot("panda.urdf", &[]);
    let (l, r) = (p.joint_index("panda_finger_joint1").unwrap(), p.joint_index("panda_finger_joint2").unwrap());
    let contacts = vec![
        Contact {
            rise: 0.0,
            body: l,
            point: Vec3::new(0.0, 0.01, 0.03),
            force: Vec3::new(0.0, -6.0, 0.0),
            start: 1.0,
            end: 1.4,
        },
        Contact {
            rise: 0.0,
            body: r,
            point: Vec3::new(0.0, -0.01, 0.03),
            force: Vec3::new(0.0, 6.0, 0.0),
            start: 1.1,
            end: 1.3,
        },
    ];
    let mut s = tracking(&p, 1.6, contacts, vec![]);
    s.reference = Reference::Setpoint(s.q0.clone());
    s.qd0 = vec![0.0; 9];
    let ev = events(&p, &s, &Options::default());
    let col: Vec<_> = ev.iter().filter(|e| e.kind == EventKind::Collision).collect();
    assert_eq!(col.len(), 2, "{ev:?}");
    for (e, (body, start)) in col.iter().zip([(l, 1.0), (r, 1.1)]) {
        eprintln!("two branches: {:?} on link {} ({}) at {:.3} s", e.kind, e.link + 1, e.link_name, e.t);
        assert_eq!(e.link, body, "{ev:?}");
        assert!(e.t >= start && e.t < start + 0.005, "{ev:?}");
    }
}
