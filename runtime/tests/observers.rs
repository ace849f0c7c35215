//! Momentum and energy residuals on simulated runs: silence without contact, first-order response
//! to a contact, detection and isolation (the YuMi study of seed 001), actuator faults.

use std::f64::consts::{FRAC_PI_2, PI};

use resgen_runtime::observers::energy::EnergyObserver;
use resgen_runtime::observers::isolation::{colliding_body, faulty_actuators};
use resgen_runtime::observers::momentum::{Discretization, MomentumConfig, MomentumObserver};
use resgen_runtime::observers::threshold::Threshold;
use resgen_runtime::observers::{Friction, ObserverError};
use resgen_runtime::parse::{LoadOptions, load};
use resgen_runtime::sim::{Contact, Controller, Fault, FaultKind, Reference, Scenario, Sensors, simulate};
use resgen_runtime::spatial::Vec3;
use resgen_runtime::{Robot, RuntimeDynamics};

fn yumi() -> Robot {
    load(concat!(env!("CARGO_MANIFEST_DIR"), "/../robots/yumi_left.toml"), &LoadOptions::default()).unwrap()
}

/// Seed 001, task 1: regulation from q0 = π/2 to q_d with computed torque, K_p = K_d = 200.
fn yumi_regulation(duration: f64, contacts: Vec<Contact>, faults: Vec<Fault>) -> Scenario {
    Scenario {
        duration,
        control_dt: 1e-3,
        substeps: 10,
        q0: vec![FRAC_PI_2; 7],
        qd0: vec![0.0; 7],
        reference: Reference::Setpoint(vec![0.0, PI, 0.0, -FRAC_PI_2, PI, PI, PI]),
        controller: Controller::ComputedTorque { kp: vec![200.0; 7], kd: vec![200.0; 7] },
        contacts,
        faults,
        sensors: Sensors::default(),
        friction: false,
    }
}

fn run(
    robot: &Robot,
    s: &Scenario,
    disc: Discretization,
    gain: f64,
) -> (Vec<resgen_runtime::sim::Sample>, Vec<Vec<f64>>) {
    let log = simulate(robot, robot, s).unwrap();
    let mut cfg = MomentumConfig::new(robot.dof(), gain, s.control_dt);
    cfg.discretization = disc;
    let mut obs = MomentumObserver::new(cfg).unwrap();
    let mut dynamics = RuntimeDynamics::new(robot.clone());
    let r =
        log.iter().map(|x| obs.step(&mut dynamics, &x.q, &x.qd, &x.tau, &[]).unwrap().as_slice().to_vec()).collect();
    (log, r)
}

#[test]
fn residual_is_silent_without_contact() {
    let robot = yumi();
    let s = yumi_regulation(2.0, vec![], vec![]);
    for disc in [Discretization::Exact, Discretization::Euler] {
        let (_, r) = run(&robot, &s, disc, 1000.0);
        let worst = r.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
        // Only the quadrature error of the model term against the continuous plant remains: it
        // shrinks with the sample time (second order for the exact form, first for Euler).
        let mut half = s.clone();
        half.control_dt /= 2.0;
        half.substeps = 5;
        let (_, r2) = run(&robot, &half, disc, 1000.0);
        let worst2 = r2.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
        eprintln!("{disc:?}: max |r| without contact = {worst:.2e} N·m at 1 ms, {worst2:.2e} at 0.5 ms");
        let (bound, order) = if disc == Discretization::Exact { (2e-3, 3.0) } else { (2e-2, 1.7) };
        assert!(worst < bound, "{disc:?}: |r| up to {worst}");
        assert!(worst / worst2 > order, "{disc:?}: error ratio {}", worst / worst2);
    }
}

#[test]
fn residual_follows_the_first_order_response_to_a_contact() {
    let robot = yumi();
    let contact = Contact {
        rise: 0.0,
        body: 3,
        point: Vec3::new(0.02, 0.0, 0.0),
        force: Vec3::new(20.0, -10.0, 5.0),
        start: 0.5,
        end: 1.5,
    };
    let s = yumi_regulation(2.0, vec![contact], vec![]);
    for (disc, gain) in [(Discretization::Exact, 50.0), (Discretization::Euler, 50.0)] {
        let (log, r) = run(&robot, &s, disc, gain);
        // The same first-order filter K/(s+K), discretized exactly, applied to the true τ_ext.
        // The torque logged at sample k − 1 acted until sample k.
        let alpha = (-gain * s.control_dt).exp();
        let mut f = [0.0; 7];
        let mut worst = 0.0f64;
        let mut peak = 0.0f64;
        for (k, x) in log.iter().enumerate().skip(1) {
            for i in 0..7 {
                f[i] = alpha * f[i] + (1.0 - alpha) * log[k - 1].tau_ext[i];
                worst = worst.max((r[k][i] - f[i]).abs());
                peak = peak.max(x.tau_ext[i].abs());
            }
        }
        eprintln!("{disc:?}, K = {gain}: max |r − K/(s+K) τ_ext| = {worst:.3e} (peak τ_ext {peak:.2})");
        let tol = if disc == Discretization::Exact { 0.01 } else { 0.05 };
        assert!(worst < tol * peak, "{disc:?}: deviation {worst} of peak {peak}");
        // Decoupled: joints after the contact body see nothing.
        for (rk, sample) in r.iter().zip(&log) {
            for (i, ri) in rk.iter().enumerate().skip(4) {
                assert!(ri.abs() < 2e-3, "r[{i}] = {ri} at t = {}", sample.t);
            }
        }
    }
}

#[test]
fn yumi_link4_collision_is_detected_at_1501_ms_and_isolated() {
    // Seed 001: K_o = 1000, 1 ms, 100 N on link 4 from t = 1.5 s, ε = 0.05·e^{1−30t}.
    let robot = yumi();
    let dir = Vec3::new(1.0, 1.0, 0.0).normalize();
    // Applied at link 4's centre of mass: a force through frame 4's origin lies on joint 4's axis
    // (modified DH) and would exert no torque on joint 4.
    let com = robot.bodies()[3].inertia.com().unwrap();
    let contact = Contact { rise: 0.0, body: 3, point: com, force: dir * 100.0, start: 1.5, end: f64::INFINITY };
    let s = yumi_regulation(1.6, vec![contact], vec![]);
    let eps = Threshold::Exponential {
        amplitude: vec![0.05, 0.05, 0.03, 0.05, 0.05, 0.05, 0.05],
        b: 1.0,
        c: 30.0,
        floor: vec![0.05, 0.05, 0.03, 0.05, 0.05, 0.05, 0.05],
    };
    for disc in [Discretization::Euler, Discretization::Exact] {
        let (log, r) = run(&robot, &s, disc, 1000.0);
        let hit = log.iter().zip(&r).find(|(x, r)| eps.any_exceeded(r, x.t)).map(|(x, r)| (x.t, r.clone()));
        let (t, rr) = hit.expect("collision detected");
        eprintln!("{disc:?}: detected at t = {t:.3} s");
        assert!((t - 1.501).abs() < 1e-9, "{disc:?}: detected at {t}");
        // Euler with K T = 1 is dead-beat: isolation at the detection sample, as in seed 001. The
        // exact filter reaches 63 % of τ_ext in one sample: isolate 5 ms later.
        let (t_iso, r_iso) = match disc {
            Discretization::Euler => (t, rr),
            Discretization::Exact => {
                let k = log.iter().position(|x| x.t >= 1.505 - 1e-9).unwrap();
                (log[k].t, r[k].clone())
            }
        };
        let exceeded: Vec<bool> = (0..7).map(|i| eps.exceeded(&r_iso, i, t_iso)).collect();
        assert_eq!(colliding_body(&robot, &exceeded), Some(3), "{disc:?}: isolated link at {t_iso}");
    }
}

#[test]
fn energy_residual_estimates_contact_power() {
    let robot = yumi();
    let contact = Contact {
        rise: 0.0,
        body: 5,
        point: Vec3::new(0.0, 0.05, 0.0),
        force: Vec3::new(0.0, 0.0, -15.0),
        start: 0.3,
        end: 0.8,
    };
    let s = yumi_regulation(1.0, vec![contact], vec![]);
    let log = simulate(&robot, &robot, &s).unwrap();
    let gain = 200.0;
    let mut obs =
        EnergyObserver::new(gain, s.control_dt, Discretization::Exact, vec![Friction::NONE; 7], vec![true; 7]).unwrap();
    let mut d = RuntimeDynamics::new(robot.clone());
    let alpha = (-gain * s.control_dt).exp();
    let (mut f, mut worst, mut peak) = (0.0, 0.0f64, 0.0f64);
    for (k, x) in log.iter().enumerate() {
        let sigma = obs.step(&mut d, &x.q, &x.qd, &x.tau, &[], None).unwrap();
        if k == 0 {
            continue;
        }
        // Mean power of the contact over the last interval (trapezoid in q̇, force held).
        let prev = &log[k - 1];
        let power: f64 = (0..7).map(|i| 0.5 * (prev.qd[i] + x.qd[i]) * prev.tau_ext[i]).sum();
        f = alpha * f + (1.0 - alpha) * power;
        worst = worst.max((sigma - f).abs());
        peak = peak.max(power.abs());
    }
    eprintln!("energy residual: max |σ − K/(s+K) q̇ᵀτ_ext| = {worst:.3e} W (peak power {peak:.3} W)");
    assert!(peak > 0.1 && worst < 0.05 * peak);
}

#[test]
fn actuator_faults_are_isolated_one_to_one() {
    let robot = yumi();
    let faults = vec![Fault { joint: 2, kind: FaultKind::Bias(1.5), start: 0.4 }];
    let s = yumi_regulation(0.6, vec![], faults);
    let (log, r) = run(&robot, &s, Discretization::Exact, 200.0);
    let eps = Threshold::Constant(vec![0.3; 7]);
    let k = log.iter().position(|x| x.t >= 0.45).unwrap();
    let exceeded: Vec<bool> = (0..7).map(|i| eps.exceeded(&r[k], i, log[k].t)).collect();
    assert_eq!(faulty_actuators(&exceeded), vec![2]);
    // The bias acts like an external torque of +1.5 N·m on joint 3.
    assert!((r[k][2] - 1.5).abs() < 0.05, "r = {:?}", r[k]);
    // A total loss of joint 5's motor shows up on joint 5 only.
    let faults = vec![Fault { joint: 5, kind: FaultKind::TotalLoss, start: 0.3 }];
    let (log, r) = run(&robot, &yumi_regulation(0.4, vec![], faults), Discretization::Exact, 200.0);
    let last = log.len() - 1;
    let exceeded: Vec<bool> = (0..7).map(|i| r[last][i].abs() > 0.05).collect();
    assert_eq!(faulty_actuators(&exceeded), vec![5], "r = {:?}", r[last]);
}

#[test]
fn non_finite_input_is_rejected_and_state_kept() {
    let robot = yumi();
    let mut obs = MomentumObserver::new(MomentumConfig::new(7, 100.0, 1e-3)).unwrap();
    let mut d = RuntimeDynamics::new(robot);
    let q = vec![0.3; 7];
    let qd = vec![0.1; 7];
    let tau = vec![0.0; 7];
    obs.step(&mut d, &q, &qd, &tau, &[]).unwrap();
    obs.step(&mut d, &q, &qd, &tau, &[]).unwrap();
    let before = obs.residual().clone();
    let mut bad = qd.clone();
    bad[4] = f64::NAN;
    assert_eq!(obs.step(&mut d, &q, &bad, &tau, &[]).unwrap_err(), ObserverError::NonFinite { input: "qd", index: 4 });
    assert_eq!(obs.residual(), &before);
    let again = obs.step(&mut d, &q, &qd, &tau, &[]).unwrap().clone();
    assert!(again.iter().all(|v| v.is_finite()));
    obs.reset();
    assert!(obs.residual().iter().all(|&v| v == 0.0));
}

#[test]
fn observer_steps_do_not_allocate() {
    let robot = yumi();
    let mut obs = MomentumObserver::new(MomentumConfig::new(7, 100.0, 1e-3)).unwrap();
    let mut e = EnergyObserver::new(50.0, 1e-3, Discretization::Euler, vec![Friction::NONE; 7], vec![true; 7]).unwrap();
    let mut d = RuntimeDynamics::new(robot);
    let (q, qd, tau) = (vec![0.3; 7], vec![0.1; 7], vec![0.5; 7]);
    obs.step(&mut d, &q, &qd, &tau, &[]).unwrap();
    let info = allocation_counter::measure(|| {
        for _ in 0..10 {
            obs.step(&mut d, &q, &qd, &tau, &[]).unwrap();
            let t = obs.kinetic_energy();
            e.step(&mut d, &q, &qd, &tau, &[], Some(t)).unwrap();
        }
    });
    assert_eq!(info.count_total, 0);
}

#[test]
fn wrist_force_sensor_compensation_removes_the_sensed_contact() {
    use resgen_runtime::Dynamics;
    use resgen_runtime::observers::momentum::wrench_torque;
    // A sensed interaction at the flange of link 7 and an unexpected contact on link 3.
    let robot = yumi();
    let tip = Vec3::new(0.0, 0.0, 0.05);
    let sensed =
        Contact { rise: 0.0, body: 6, point: tip, force: Vec3::new(2.0, -1.0, 3.0), start: 0.8, end: f64::INFINITY };
    let hit = Contact {
        rise: 0.0,
        body: 2,
        point: Vec3::new(0.03, 0.03, 0.0),
        force: Vec3::new(0.0, 6.0, -4.0),
        start: 1.5,
        end: 1.7,
    };
    let mut s = yumi_regulation(2.0, vec![sensed.clone(), hit], vec![]);
    s.controller = Controller::ComputedTorque { kp: vec![1e4; 7], kd: vec![200.0; 7] };
    let log = simulate(&robot, &robot, &s).unwrap();
    let mut d = RuntimeDynamics::new(robot.clone());
    let mut plain = MomentumObserver::new(MomentumConfig::new(7, 200.0, 1e-3)).unwrap();
    let mut comp = MomentumObserver::new(MomentumConfig::new(7, 200.0, 1e-3)).unwrap();
    let mut jac = nalgebra::DMatrix::zeros(6, 7);
    let mut known = vec![0.0; 7];
    let (mut worst_comp, mut peak_plain, mut hit_comp) = (0.0f64, 0.0f64, 0.0f64);
    for x in &log {
        // The sensor reads the wrench acting now (it is held over the next sample like τ_m).
        let f = sensed.force_at(x.t);
        wrench_torque(&mut d, 6, &tip, &x.q, &f, &Vec3::zeros(), &mut jac, &mut known).unwrap();
        let rp = plain.step(&mut d, &x.q, &x.qd, &x.tau, &[]).unwrap().clone();
        let rc = comp.step(&mut d, &x.q, &x.qd, &x.tau, &known).unwrap().clone();
        if x.t > 0.9 && x.t < 1.45 {
            worst_comp = worst_comp.max(rc.amax());
            peak_plain = peak_plain.max(rp.amax());
        }
        if x.t > 1.55 && x.t < 1.7 {
            hit_comp = hit_comp.max(rc.amax());
        }
    }
    let _ = d.dof();
    eprintln!(
        "F/T compensation: max |r| {peak_plain:.3} N·m without, {worst_comp:.2e} with; unexpected contact still gives {hit_comp:.3}"
    );
    assert!(peak_plain > 0.1 && worst_comp < 0.01 * peak_plain, "{peak_plain} vs {worst_comp}");
    assert!(hit_comp > 0.1, "the unexpected contact must remain visible");
}

#[test]
fn underactuated_pendubot_faults_are_isolated_with_the_input_matrix() {
    // The double pendulum with a motor on joint 1 only (the Pendubot of seed 000).
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../robots/double_pendulum.urdf");
    let mut d = resgen_runtime::parse::load_description(path, &LoadOptions::default()).unwrap();
    let j2 = d.joints.iter().position(|j| j.name == "joint2").unwrap();
    d.joints[j2].drive.actuated = false;
    let robot = d.build().unwrap();
    assert!(!robot.joints()[1].drive.actuated);
    let scenario = |faults: Vec<Fault>| Scenario {
        duration: 2.0,
        control_dt: 1e-3,
        substeps: 10,
        q0: vec![0.3, -0.2],
        qd0: vec![0.0, 0.0],
        reference: Reference::Sinusoid { offset: vec![0.0, 0.0], amplitude: vec![0.5, 0.0], omega: vec![2.0, 1.0] },
        controller: Controller::PdGravity { kp: vec![20.0, 0.0], kd: vec![2.0, 0.0] },
        contacts: vec![],
        faults,
        sensors: Sensors::default(),
        // The URDF's joint damping acts in the plant and the observer subtracts it.
        friction: true,
    };
    let run = |faults: Vec<Fault>| {
        let log = simulate(&robot, &robot, &scenario(faults)).unwrap();
        // The log carries the commanded torque of joint 2 (zero) as a motor torque; with the
        // input matrix the observer ignores it either way.
        let mut obs = MomentumObserver::new(MomentumConfig::from_robot(&robot, 100.0, 1e-3, 0.0)).unwrap();
        let mut dynamics = RuntimeDynamics::new(robot.clone());
        log.iter()
            .map(|x| (x.t, obs.step(&mut dynamics, &x.q, &x.qd, &x.tau, &[]).unwrap().as_slice().to_vec()))
            .collect::<Vec<_>>()
    };
    let free = run(vec![]);
    let quiet = free.iter().flat_map(|(_, r)| r.iter()).fold(0.0f64, |m, v| m.max(v.abs()));
    assert!(quiet < 1e-3, "passive joint: residual {quiet}");
    let faulty = run(vec![Fault { joint: 0, kind: FaultKind::Bias(0.05), start: 1.0 }]);
    let (_, r) = faulty.iter().find(|(t, _)| *t >= 1.1).unwrap();
    let exceeded: Vec<bool> = r.iter().map(|v| v.abs() > 0.01).collect();
    eprintln!("Pendubot: quiet |r| ≤ {quiet:.1e}, with a 0.05 N·m bias on motor 1: r = {r:.4?}");
    assert_eq!(faulty_actuators(&exceeded), vec![0]);
    assert!((r[0] - 0.05).abs() < 0.005);
}
