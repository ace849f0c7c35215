//! A simulated collision on a closed-loop robot, detected by the momentum residual on the active
//! joints and isolated to its loop or sub-chain.

use resgen_runtime::dynamics::closed_loop;
use resgen_runtime::observers::isolation::isolate_closed_loop;
use resgen_runtime::observers::momentum::{MomentumConfig, MomentumObserver};
use resgen_runtime::sim::{Contact, Controller, Reference, Scenario, Sensors, simulate_closed_loop};
use resgen_runtime::spatial::{Real, Vec3};

use super::robot;

const ONSET: Real = 0.3;

/// SR400 held by PD + gravity compensation at `q0`, a 20 N push on `link` from 0.3 s; returns the
/// residual trace, the detection time (first sample with `|r|∞ > 0.5 N·m`) and the isolation at it.
fn run(
    link: &str,
    point: Vec3,
    force: Vec3,
) -> (Vec<Vec<Real>>, Option<Real>, Option<(usize, Vec<usize>, Vec<usize>)>, usize) {
    let r = robot("sr400.par");
    let body = r.tree().frames()[r.tree().frame_index(link).unwrap()].body.unwrap();
    let q0 = vec![0.2, -0.1, 0.3, 0.1, -0.2, 0.1];
    let scenario = Scenario {
        duration: 0.5,
        control_dt: 1e-3,
        substeps: 2,
        q0: q0.clone(),
        qd0: vec![0.0; 6],
        reference: Reference::Setpoint(q0),
        controller: Controller::PdGravity { kp: vec![400.0; 6], kd: vec![40.0; 6] },
        contacts: vec![Contact { body, point, force, start: ONSET, end: Real::INFINITY, rise: 0.0 }],
        faults: vec![],
        sensors: Sensors::default(),
        friction: false,
    };
    let log = simulate_closed_loop(&r, &r, &scenario).expect("simulates");
    let mut d = closed_loop::runtime(&r);
    let mut obs = MomentumObserver::new(MomentumConfig::new(6, 100.0, 1e-3)).unwrap();
    let mut trace = Vec::new();
    let mut detected = None;
    let mut isolated = None;
    for s in &log {
        let res = obs.step(&mut d, &s.q, &s.qd, &s.tau, &[]).unwrap().as_slice().to_vec();
        let over = res.iter().fold(0.0, |m: Real, x| m.max(x.abs())) > 0.5;
        if over && detected.is_none() {
            detected = Some(s.t);
        }
        // Isolate once the residual has settled on the contact (5 time constants after onset).
        if s.t >= ONSET + 0.05 && isolated.is_none() {
            let iso = isolate_closed_loop(&r, &mut d, &s.q, &res, 0.02).unwrap().expect("a residual");
            isolated = Some((iso.body, iso.candidates, iso.loops));
        }
        trace.push(res);
    }
    (trace, detected, isolated, body)
}

#[test]
fn a_push_on_a_parallelogram_link_is_detected_and_isolated_to_its_loop() {
    let (trace, detected, isolated, body) = run("link8", Vec3::new(0.5, 0.0, 0.0), Vec3::new(0.0, 20.0, 5.0));
    let before = trace[..(ONSET * 1e3) as usize].iter().flatten().fold(0.0, |m: Real, x| m.max(x.abs()));
    assert!(before < 1e-3, "residual {before:e} N·m before the contact");
    let t = detected.expect("detected");
    assert!((ONSET..=ONSET + 0.005).contains(&t), "detected at {t} s (contact at {ONSET} s)");
    let (best, candidates, loops) = isolated.unwrap();
    eprintln!("link8 push: detected at {t} s; isolated body {best}, candidates {candidates:?}, loops {loops:?}");
    assert!(candidates.contains(&body), "the pushed body {body} is a candidate: {candidates:?}");
    assert_eq!(loops, vec![0], "isolated to the parallelogram: body {best}, candidates {candidates:?}");
}

#[test]
fn a_push_on_the_wrist_is_isolated_to_the_open_sub_chain() {
    let (_, detected, isolated, body) = run("link5", Vec3::new(0.0, 0.0, 0.1), Vec3::new(15.0, 0.0, 10.0));
    let t = detected.expect("detected");
    assert!((ONSET..=ONSET + 0.005).contains(&t), "detected at {t} s");
    let (best, candidates, loops) = isolated.unwrap();
    eprintln!("link5 push: detected at {t} s; isolated body {best}, candidates {candidates:?}, loops {loops:?}");
    assert!(candidates.contains(&body), "{candidates:?}");
    assert!(loops.is_empty(), "body {best} is on the wrist, not in the loop");
    assert!(best >= 3, "isolated to the wrist (body {best}), candidates {candidates:?}");
}
