//! The elastic residuals on prescribed motions: the torques that produce a smooth motion `(q, θ)(t)`
//! come from the inverse dynamics `(τ_C, τ)`, so every residual must follow the first-order filter
//! of the true `τ_C` (the FDI property `ṙ = K_r (τ_C − r)`), and the energy residuals that of
//! `q̇ᵀ τ_C`; on Panda, UR5 and random trees, under both models.

use resgen_runtime::algorithms::elastic::{self, ElasticData};
use resgen_runtime::dynamics::elastic::RuntimeElasticDynamics;
use resgen_runtime::model::elastic::{ElasticModel, ElasticRobot};
use resgen_runtime::observers::Friction;
use resgen_runtime::observers::elastic::energy::ElasticEnergyObserver;
use resgen_runtime::observers::elastic::momentum::{ElasticMomentumConfig, ElasticMomentumObserver};
use resgen_runtime::observers::elastic::{ElasticObserverError, ElasticSample, TorqueSource};
use resgen_runtime::rng::SplitMix64;

use super::elastic_robot;

const DT: f64 = 1e-3;

/// Samples of a smooth motion: `(t, q, q̇, θ, θ̇, τ_C, τ, τ_J)`; `τ` of sample `k` is the mean motor
/// torque over the step to `k + 1` (what a zero-order hold applies).
struct Motion {
    q: Vec<Vec<f64>>,
    qd: Vec<Vec<f64>>,
    theta: Vec<Vec<f64>>,
    thetad: Vec<Vec<f64>>,
    tau_c: Vec<Vec<f64>>,
    tau: Vec<Vec<f64>>,
    tau_j: Vec<Vec<f64>>,
}

fn motion(robot: &ElasticRobot, model: ElasticModel, seed: u64, steps: usize) -> Motion {
    let n = robot.dof();
    let mut rng = SplitMix64::new(seed);
    let (q0, a, w) = (rng.vector(n, -1.0, 1.0), rng.vector(n, 0.1, 0.5), rng.vector(n, 1.0, 4.0));
    let (d0, b, v) = (rng.vector(n, -0.01, 0.01), rng.vector(n, 0.0, 0.01), rng.vector(n, 2.0, 6.0));
    let mut d = ElasticData::new(robot);
    let mut m =
        Motion { q: vec![], qd: vec![], theta: vec![], thetad: vec![], tau_c: vec![], tau: vec![], tau_j: vec![] };
    let mut raw_tau = vec![];
    for k in 0..=steps {
        let t = k as f64 * DT;
        let q: Vec<f64> = (0..n).map(|i| q0[i] + a[i] * (w[i] * t).sin()).collect();
        let qd: Vec<f64> = (0..n).map(|i| a[i] * w[i] * (w[i] * t).cos()).collect();
        let qdd: Vec<f64> = (0..n).map(|i| -a[i] * w[i] * w[i] * (w[i] * t).sin()).collect();
        let th: Vec<f64> = (0..n).map(|i| q[i] + d0[i] + b[i] * (v[i] * t).sin()).collect();
        let thd: Vec<f64> = (0..n).map(|i| qd[i] + b[i] * v[i] * (v[i] * t).cos()).collect();
        let thdd: Vec<f64> = (0..n).map(|i| qdd[i] - b[i] * v[i] * v[i] * (v[i] * t).sin()).collect();
        let out = elastic::inverse_dynamics(robot, model, &mut d, &q, &qd, &qdd, &th, &thd, &thdd).unwrap();
        m.tau_c.push(out.as_slice()[..n].to_vec());
        raw_tau.push(out.as_slice()[n..].to_vec());
        m.tau_j.push(d.joint_torque.as_slice().to_vec());
        m.q.push(q);
        m.qd.push(qd);
        m.theta.push(th);
        m.thetad.push(thd);
    }
    m.tau = (0..=steps)
        .map(|k| {
            let next = &raw_tau[(k + 1).min(steps)];
            raw_tau[k].iter().zip(next).map(|(a, b)| 0.5 * (a + b)).collect()
        })
        .collect();
    m
}

fn sample(m: &Motion, k: usize) -> ElasticSample<'_> {
    ElasticSample {
        q: &m.q[k],
        qd: &m.qd[k],
        theta: &m.theta[k],
        thetad: &m.thetad[k],
        tau_m: &m.tau[k],
        tau_j: &m.tau_j[k],
    }
}

fn robots() -> Vec<ElasticRobot> {
    let mut out = vec![elastic_robot("panda"), elastic_robot("ur5")];
    let mut rng = SplitMix64::new(99);
    for seed in [3, 4] {
        let robot = resgen_runtime::sample_models::random_tree(5, seed, Default::default()).unwrap();
        out.push(super::properties::random_elastic(robot, &mut rng));
    }
    out
}

#[test]
fn momentum_residuals_filter_the_external_torque() {
    let steps = 600;
    let gain = 40.0;
    let alpha = (-gain * DT).exp();
    for robot in robots() {
        for model in [ElasticModel::Complete, ElasticModel::Spong] {
            let m = motion(&robot, model, 5, steps);
            let n = robot.dof();
            let scale = m.tau_c.iter().flatten().fold(1.0f64, |a, x| a.max(x.abs()));
            for source in [TorqueSource::JointTorque, TorqueSource::Stiffness, TorqueSource::Total] {
                let mut dynamics = RuntimeElasticDynamics::new(robot.clone(), model);
                let mut obs = ElasticMomentumObserver::new(ElasticMomentumConfig::new(n, gain, DT, source)).unwrap();
                let mut reference = vec![0.0; n];
                let mut worst = 0.0f64;
                for k in 0..=steps {
                    let r = obs.step(&mut dynamics, &sample(&m, k)).unwrap().clone();
                    if k > 0 {
                        for i in 0..n {
                            let mean = 0.5 * (m.tau_c[k - 1][i] + m.tau_c[k][i]);
                            reference[i] = alpha * reference[i] + (1.0 - alpha) * mean;
                            worst = worst.max((r[i] - reference[i]).abs());
                        }
                    }
                }
                let name = format!("{} {model:?} {source:?}", robot.robot().name());
                assert!(worst < 1e-6 * scale, "{name}: |r − filtered τ_C| = {worst:e} (|τ_C| ≤ {scale:.3})");
                // The residual does follow τ_C (not zero): the test is not vacuous.
                let last = obs.residual();
                assert!((0..n).any(|i| last[i].abs() > 1e-3 * scale), "{name}: r ≈ 0");
            }
        }
    }
}

#[test]
fn energy_residuals_filter_the_external_power() {
    let steps = 600;
    let gain = 40.0;
    let alpha = (-gain * DT).exp();
    for robot in robots() {
        for (model, sources) in [
            (ElasticModel::Spong, vec![TorqueSource::JointTorque, TorqueSource::Stiffness, TorqueSource::Total]),
            (ElasticModel::Complete, vec![TorqueSource::Total]),
        ] {
            let m = motion(&robot, model, 6, steps);
            let n = robot.dof();
            let power: Vec<f64> = (0..=steps).map(|k| (0..n).map(|i| m.qd[k][i] * m.tau_c[k][i]).sum()).collect();
            let scale = power.iter().fold(1.0f64, |a, x| a.max(x.abs()));
            for source in sources {
                let mut dynamics = RuntimeElasticDynamics::new(robot.clone(), model);
                let mut obs = ElasticEnergyObserver::new(gain, DT, source, vec![Friction::NONE; n]).unwrap();
                let (mut reference, mut worst) = (0.0, 0.0f64);
                for k in 0..=steps {
                    let s = obs.step(&mut dynamics, &sample(&m, k)).unwrap();
                    if k > 0 {
                        reference = alpha * reference + (1.0 - alpha) * 0.5 * (power[k - 1] + power[k]);
                        worst = worst.max((s - reference).abs());
                    }
                }
                let name = format!("{} {model:?} {source:?}", robot.robot().name());
                assert!(worst < 1e-5 * scale, "{name}: |σ − filtered q̇ᵀτ_C| = {worst:e} (|q̇ᵀτ_C| ≤ {scale:.3})");
            }
        }
    }
}

#[test]
fn bad_samples_are_refused_and_leave_the_state() {
    let robot = elastic_robot("ur5");
    let m = motion(&robot, ElasticModel::Complete, 7, 20);
    let mut dynamics = RuntimeElasticDynamics::new(robot.clone(), ElasticModel::Complete);
    let mut obs =
        ElasticMomentumObserver::new(ElasticMomentumConfig::new(6, 30.0, DT, TorqueSource::JointTorque)).unwrap();
    for k in 0..10 {
        obs.step(&mut dynamics, &sample(&m, k)).unwrap();
    }
    let before = obs.residual().clone();
    let mut nan = m.theta[10].clone();
    nan[2] = f64::NAN;
    let bad = ElasticSample { theta: &nan, ..sample(&m, 10) };
    assert!(matches!(obs.step(&mut dynamics, &bad), Err(ElasticObserverError::Observer(_))));
    let none = ElasticSample { tau_j: &[], ..sample(&m, 10) };
    assert!(matches!(obs.step(&mut dynamics, &none), Err(ElasticObserverError::MissingInput { input: "tau_j", .. })));
    assert_eq!(obs.residual(), &before);
    // Continuing with the good sample gives the same residual as if the bad ones never came.
    let mut fresh =
        ElasticMomentumObserver::new(ElasticMomentumConfig::new(6, 30.0, DT, TorqueSource::JointTorque)).unwrap();
    for k in 0..=10 {
        fresh.step(&mut dynamics, &sample(&m, k)).unwrap();
    }
    assert_eq!(obs.step(&mut dynamics, &sample(&m, 10)).unwrap(), fresh.residual());
    let mut energy = ElasticEnergyObserver::new(30.0, DT, TorqueSource::Stiffness, vec![Friction::NONE; 6]).unwrap();
    assert!(matches!(
        energy.step(&mut dynamics, &sample(&m, 0)),
        Err(ElasticObserverError::LinkEnergyNeedsSpong { .. })
    ));
}
