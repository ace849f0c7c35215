//! The elastic-joint simulator: energy balance of a free robot, the motor-side PD + gravity
//! regulator's equilibrium `θ − q = K⁻¹ g`, stiff joints integrated stably by the automatic
//! substeps, contacts reproduced by the elastic residuals (momentum: first-order response and
//! isolation, for the three torque sources; energy: detection) on the simulated log read back from
//! CSV, and the errors of a run.

use resgen_runtime::algorithms::elastic::{self, ElasticData};
use resgen_runtime::dynamics::elastic::RuntimeElasticDynamics;
use resgen_runtime::io::log::Log;
use resgen_runtime::model::elastic::{ElasticJoint, ElasticModel, ElasticRobot};
use resgen_runtime::observers::Friction;
use resgen_runtime::observers::elastic::energy::ElasticEnergyObserver;
use resgen_runtime::observers::elastic::momentum::{ElasticMomentumConfig, ElasticMomentumObserver};
use resgen_runtime::observers::elastic::{ElasticSample, TorqueSource};
use resgen_runtime::sim::{
    Contact, Controller, ElasticRun, Problem, Reference, STEP_RATE, Scenario, ScenarioError, Sensors, Singularity,
    simulate_elastic,
};
use resgen_runtime::spatial::Vec3;

use super::elastic_robot;

const DT: f64 = 1e-3;

fn scenario(q0: &[f64], duration: f64) -> Scenario {
    let n = q0.len();
    Scenario {
        duration,
        control_dt: DT,
        substeps: 1,
        q0: q0.to_vec(),
        qd0: vec![0.0; n],
        reference: Reference::Setpoint(q0.to_vec()),
        controller: Controller::PdGravity { kp: vec![300.0; n], kd: vec![30.0; n] },
        contacts: vec![],
        faults: vec![],
        sensors: Sensors::default(),
        friction: false,
    }
}

/// `robot` with its parameters changed by `f` (joint index, parameters).
fn modified(robot: &ElasticRobot, f: impl Fn(usize, &mut ElasticJoint)) -> ElasticRobot {
    let params: Vec<(String, ElasticJoint)> = robot
        .robot()
        .joints()
        .iter()
        .zip(robot.joints())
        .enumerate()
        .map(|(i, (j, p))| {
            let mut p = *p;
            f(i, &mut p);
            (j.name.clone(), p)
        })
        .collect();
    ElasticRobot::new(robot.robot().clone(), &params, "<test>").unwrap()
}

const PANDA_Q: [f64; 7] = [0.0, 0.3, 0.0, -1.8, 0.0, 2.0, 0.8];
const UR5_Q: [f64; 6] = [0.3, -1.2, 1.4, -1.5, -1.6, 0.2];

fn run(robot: &ElasticRobot, model: ElasticModel, s: &Scenario) -> ElasticRun {
    simulate_elastic(robot, robot, model, s).unwrap_or_else(|e| panic!("{e}"))
}

/// `max_k |H_k − H_0|` of `H = T + U_g + U_e − τᵀθ` (constant motor torque τ), and the largest
/// kinetic energy of the run (J).
fn energy_drift(robot: &ElasticRobot, model: ElasticModel, run: &ElasticRun) -> (f64, f64) {
    let mut d = ElasticData::new(robot);
    let (mut h0, mut drift, mut t_max) = (None, 0.0f64, 0.0f64);
    for s in &run.samples {
        let e = s.elastic.as_ref().unwrap();
        let t = elastic::kinetic_energy(robot, model, &mut d, &s.q, &s.qd, &e.thetad).unwrap();
        let u = elastic::potential_energy(robot, &mut d, &s.q, &e.theta).unwrap();
        let work: f64 = s.tau.iter().zip(&e.theta).map(|(a, b)| a * b).sum();
        let h = t + u - work;
        let h0 = *h0.get_or_insert(h);
        drift = drift.max((h - h0).abs());
        t_max = t_max.max(t);
    }
    (drift, t_max)
}

#[test]
fn a_free_elastic_robot_conserves_its_energy_to_integration_accuracy() {
    // No damping, no friction, no feedback (kp = kd = 0: the motors hold the constant torque
    // g(q_d)), so E_EJ − τᵀθ is conserved; the setpoint away from q0 makes the arm swing.
    let robot = modified(&elastic_robot("ur5"), |_, p| p.damping = 0.0);
    let n = robot.dof();
    let mut s = scenario(&UR5_Q, 0.5);
    s.reference = Reference::Setpoint(UR5_Q.iter().map(|q| q + 0.4).collect());
    s.controller = Controller::PdGravity { kp: vec![0.0; n], kd: vec![0.0; n] };
    for model in [ElasticModel::Complete, ElasticModel::Spong] {
        let coarse = run(&robot, model, &s);
        let (drift, t_max) = energy_drift(&robot, model, &coarse);
        assert!(t_max > 1.0, "{model:?}: the arm should swing (T_max = {t_max} J)");
        assert!(coarse.substeps > 1 && coarse.rate * DT / coarse.substeps as f64 <= STEP_RATE, "{coarse:?}");
        assert!(drift < 1e-7 * t_max, "{model:?}: drift {drift} J, T_max {t_max} J");
        // Integration accuracy: four times the substeps, a far smaller drift (RK4).
        let mut fine = s.clone();
        fine.substeps = 4 * coarse.substeps;
        let (fine_drift, _) = energy_drift(&robot, model, &run(&robot, model, &fine));
        assert!(fine_drift < drift / 100.0 || fine_drift < 1e-9 * t_max, "{model:?}: {drift} → {fine_drift}");
    }
}

#[test]
fn pd_gravity_on_the_motors_settles_at_the_setpoint_with_the_springs_holding_gravity() {
    let robot = elastic_robot("panda");
    let n = robot.dof();
    let goal = PANDA_Q;
    let start: Vec<f64> = goal.iter().enumerate().map(|(i, q)| q + 0.1 * if i % 2 == 0 { 1.0 } else { -1.0 }).collect();
    let mut s = scenario(&start, 3.0);
    s.reference = Reference::Setpoint(goal.to_vec());
    for model in [ElasticModel::Complete, ElasticModel::Spong] {
        let out = run(&robot, model, &s);
        let last = out.samples.last().unwrap();
        let e = last.elastic.as_ref().unwrap();
        let g = elastic::gravity(&robot, &mut ElasticData::new(&robot), &goal).unwrap().clone();
        for i in 0..n {
            let k = robot.joints()[i].stiffness;
            assert!((last.q[i] - goal[i]).abs() < 1e-4, "{model:?}: q{} = {} (goal {})", i + 1, last.q[i], goal[i]);
            let (deflection, want) = (e.theta[i] - last.q[i], g[i] / k);
            assert!(
                (deflection - want).abs() < 1e-6 + 1e-3 * want.abs(),
                "{model:?}: θ{0} − q{0} = {deflection}, K⁻¹g = {want}",
                i + 1
            );
            assert!(
                (e.tau_j[i] - g[i]).abs() < 1e-2 + 1e-3 * g[i].abs(),
                "{model:?}: τ_J{} = {}, g = {}",
                i + 1,
                e.tau_j[i],
                g[i]
            );
        }
        // The springs hold the arm against gravity (a visible deflection on the shoulder).
        assert!((g[1] / robot.joints()[1].stiffness).abs() > 1e-3);
    }
}

#[test]
fn a_stiff_wrist_gets_the_substeps_it_needs_and_stays_stable() {
    let robot = modified(&elastic_robot("panda"), |i, p| {
        if i == 6 {
            p.stiffness = 1e5;
        }
    });
    let mut s = scenario(&PANDA_Q, 0.3);
    s.reference = Reference::Setpoint(PANDA_Q.iter().map(|q| q + 0.05).collect());
    let out = run(&robot, ElasticModel::Complete, &s);
    // One step per control period would be far outside RK4's stability region (|λ h| ≤ 2.8).
    assert!(out.rate * DT > 2.83, "rate {}", out.rate);
    assert!(out.substeps as f64 >= out.rate * DT / STEP_RATE, "{} substeps", out.substeps);
    assert!(out.samples.iter().all(|x| x.q.iter().chain(&x.elastic.as_ref().unwrap().tau_j).all(|v| v.abs() < 1e3)));
    // The wrist's spring barely deflects: τ_J / K.
    let last = out.samples.last().unwrap();
    let e = last.elastic.as_ref().unwrap();
    assert!((e.theta[6] - last.q[6]).abs() < 1e-3, "{}", e.theta[6] - last.q[6]);
}

/// The elastic residuals on the simulated log (read back from its CSV text): per source, `r` per
/// sample; and the energy residual of the total source.
fn residuals(robot: &ElasticRobot, model: ElasticModel, log: &Log, gain: f64) -> (Vec<Vec<Vec<f64>>>, Vec<f64>) {
    let n = robot.dof();
    let (theta, thetad, tau_j) =
        (log.theta.as_ref().unwrap(), log.thetad.as_ref().unwrap(), log.tau_j.as_ref().unwrap());
    let qd = log.qd.as_ref().unwrap();
    let mut dynamics = RuntimeElasticDynamics::new(robot.clone(), model);
    let sample = |k: usize| ElasticSample {
        q: &log.q[k],
        qd: &qd[k],
        theta: &theta[k],
        thetad: &thetad[k],
        tau_m: &log.tau[k],
        tau_j: &tau_j[k],
    };
    let mut out = vec![];
    for source in [TorqueSource::JointTorque, TorqueSource::Stiffness, TorqueSource::Total] {
        let mut obs = ElasticMomentumObserver::new(ElasticMomentumConfig::new(n, gain, DT, source)).unwrap();
        out.push((0..log.len()).map(|k| obs.step(&mut dynamics, &sample(k)).unwrap().as_slice().to_vec()).collect());
    }
    let mut energy = ElasticEnergyObserver::new(gain, DT, TorqueSource::Total, vec![Friction::NONE; n]).unwrap();
    let sigma = (0..log.len()).map(|k| energy.step(&mut dynamics, &sample(k)).unwrap()).collect();
    (out, sigma)
}

#[test]
fn contacts_are_reproduced_and_isolated_by_the_elastic_residuals() {
    let gain = 50.0;
    for (name, q0, link, model) in [
        ("ur5", &UR5_Q[..], 3, ElasticModel::Complete),
        ("panda", &PANDA_Q[..], 4, ElasticModel::Complete),
        ("panda", &PANDA_Q[..], 2, ElasticModel::Spong),
    ] {
        let robot = elastic_robot(name);
        let n = robot.dof();
        let mut s = scenario(q0, 1.2);
        s.reference = Reference::Sinusoid { offset: q0.to_vec(), amplitude: vec![0.2; n], omega: vec![1.5; n] };
        let (start, end) = (0.4, 1.0);
        let force = Vec3::new(15.0, -12.0, 10.0);
        s.contacts = vec![Contact { body: link - 1, point: Vec3::new(0.05, 0.05, 0.0), force, start, end, rise: 0.0 }];
        let out = run(&robot, model, &s);
        let text = Log::from_samples(&out.samples, true).to_csv();
        let log = Log::parse(&text, "sim.csv", n).unwrap();
        let (momentum, sigma) = residuals(&robot, model, &log, gain);
        // The truth, and its first-order filter (what an ideal residual is).
        let truth: Vec<&Vec<f64>> = out.samples.iter().map(|x| &x.tau_ext).collect();
        let peak = truth.iter().flat_map(|v| v.iter()).fold(0.0f64, |a, b| a.max(b.abs()));
        assert!(peak > 1.0, "{name}: τ_C peak {peak}");
        let alpha = (-gain * DT).exp();
        let mut ideal = vec![vec![0.0; n]; truth.len()];
        for k in 1..truth.len() {
            for i in 0..n {
                ideal[k][i] = alpha * ideal[k - 1][i] + (1.0 - alpha) * truth[k - 1][i];
            }
        }
        for (source, r) in ["tauj", "stiffness", "total"].iter().zip(&momentum) {
            let err = (0..r.len())
                .flat_map(|k| (0..n).map(move |i| (k, i)))
                .fold(0.0f64, |a, (k, i)| a.max((r[k][i] - ideal[k][i]).abs()));
            assert!(err < 0.01 * peak, "{name} {source}: |r − filtered τ_C| up to {err}, peak {peak}");
            let k_late = ((end - 0.05) / DT) as usize;
            for i in 0..n {
                let e = (r[k_late][i] - truth[k_late][i]).abs();
                assert!(
                    e < 0.01 * peak,
                    "{name} {source}: r{} = {} vs τ_C = {}",
                    i + 1,
                    r[k_late][i],
                    truth[k_late][i]
                );
            }
            // Isolation: nothing beyond the link in contact (a chain).
            let beyond = r.iter().flat_map(|v| v[link..].iter()).fold(0.0f64, |a, b| a.max(b.abs()));
            let on = r.iter().flat_map(|v| v[..link].iter()).fold(0.0f64, |a, b| a.max(b.abs()));
            assert!(beyond < 0.01 * on, "{name} {source}: beyond link {link}: {beyond}, up to it {on}");
            let before = r[..(start / DT) as usize].iter().flatten().fold(0.0f64, |a, b| a.max(b.abs()));
            assert!(before < 0.005 * peak, "{name} {source}: residual {before} before the contact");
        }
        // The energy residual detects it: far above its contact-free level while the contact acts.
        let before = sigma[..(start / DT) as usize].iter().fold(0.0f64, |a, b| a.max(b.abs()));
        let during = sigma[(start / DT) as usize..(end / DT) as usize].iter().fold(0.0f64, |a, b| a.max(b.abs()));
        assert!(during > 100.0 * before && during > 0.1, "{name}: σ {before} before, {during} during");
    }
}

#[test]
fn noise_acts_on_link_and_motor_measurements() {
    let robot = elastic_robot("ur5");
    let mut s = scenario(&UR5_Q, 0.5);
    s.sensors = Sensors { q_noise: 1e-4, qd_noise: 0.0, tau_noise: 0.05, encoder_step: 0.0, seed: 3 };
    let out = run(&robot, ElasticModel::Complete, &s);
    let std = |f: &dyn Fn(&resgen_runtime::sim::Sample) -> Vec<f64>| {
        let v: Vec<f64> = out.samples.iter().flat_map(f).collect();
        (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt()
    };
    let theta = std(&|x| {
        let e = x.elastic.as_ref().unwrap();
        e.theta.iter().zip(&e.theta_true).map(|(a, b)| a - b).collect()
    });
    let tau_j = std(&|x| {
        let e = x.elastic.as_ref().unwrap();
        e.tau_j.iter().zip(&e.tau_j_true).map(|(a, b)| a - b).collect()
    });
    let q = std(&|x| x.q.iter().zip(&x.q_true).map(|(a, b)| a - b).collect());
    for (what, got, want) in [("θ", theta, 1e-4), ("τ_J", tau_j, 0.05), ("q", q, 1e-4)] {
        assert!((got / want - 1.0).abs() < 0.1, "{what}: noise {got}, expected {want}");
    }
}

#[test]
fn runs_that_cannot_be_simulated_are_errors() {
    let robot = elastic_robot("ur5");
    let n = robot.dof();
    let mut s = scenario(&UR5_Q, 0.1);
    s.controller = Controller::ComputedTorque { kp: vec![100.0; n], kd: vec![20.0; n] };
    let e = simulate_elastic(&robot, &robot, ElasticModel::Complete, &s).unwrap_err();
    assert!(matches!(e, ScenarioError::ElasticComputedTorque), "{e}");
    assert!(e.to_string().contains("pd_gravity"), "{e}");
    // A rotor without inertia: the motor side of 𝓜 is singular, found before the run.
    let massless = modified(&robot, |i, p| {
        if i == 2 {
            p.rotor_inertia = 0.0;
        }
    });
    let s = scenario(&UR5_Q, 0.1);
    match simulate_elastic(&massless, &massless, ElasticModel::Spong, &s) {
        Err(e @ ScenarioError::SingularInertia { joint, cause: Singularity::NoRotorInertia, .. }) => {
            assert_eq!(joint, n + 3);
            let m = e.to_string();
            assert!(m.contains("t = 0 s") && m.contains("elbow_joint::rotor") && m.contains("rotor_inertia"), "{m}");
        }
        other => panic!("expected a rotor without inertia, got {other:?}"),
    }
    // A joint so stiff that the run would take more than MAX_STEPS integration steps.
    let stiff = modified(&robot, |_, p| p.stiffness = 1e16);
    let mut s = scenario(&UR5_Q, 100.0);
    s.substeps = 1;
    match simulate_elastic(&stiff, &stiff, ElasticModel::Complete, &s) {
        Err(ScenarioError::Invalid(v)) => {
            assert_eq!(v.key, "substeps");
            assert!(matches!(v.problem, Problem::StiffJoints { .. }), "{v}");
            assert!(v.to_string().contains("stiffest elastic joint"), "{v}");
        }
        other => panic!("expected too many steps, got {other:?}"),
    }
    // Sizes and values are checked as for the rigid simulator.
    let mut s = scenario(&UR5_Q, 0.1);
    s.q0.pop();
    assert!(matches!(
        simulate_elastic(&robot, &robot, ElasticModel::Complete, &s),
        Err(ScenarioError::InitialState { .. })
    ));
    let mut s = scenario(&UR5_Q, 0.1);
    s.control_dt = f64::NAN;
    assert!(matches!(simulate_elastic(&robot, &robot, ElasticModel::Complete, &s), Err(ScenarioError::Invalid(_))));
    // Gains far too high for the control period: the motors diverge, an error with the time.
    let mut s = scenario(&UR5_Q, 1.0);
    s.reference = Reference::Setpoint(UR5_Q.iter().map(|q| q + 0.1).collect());
    s.controller = Controller::PdGravity { kp: vec![1e3; n], kd: vec![1e4; n] };
    match simulate_elastic(&robot, &robot, ElasticModel::Complete, &s) {
        Err(ScenarioError::Diverged { t, quantity, .. }) => assert!(t > 0.0 && !quantity.is_empty(), "{quantity}"),
        other => panic!("expected a divergence, got {other:?}"),
    }
}
