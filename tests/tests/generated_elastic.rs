//! The checked-in elastic-joint crate `resgen-panda-elastic` (Panda, `robots/panda.elastic.toml`,
//! complete model): its fixed-size `ElasticResidualObserver` reproduces the runtime's generic
//! `ElasticMomentumObserver` on the runtime dynamics to round-off, for the three torque sources, on
//! a simulated collision, and so follows the first-order filter of the true contact torque; the
//! generic observer runs on the generated `Model` (its `ElasticDynamics`) too; a non-finite input is
//! refused without changing the state.

use resgen_panda_elastic as gen_el;
use resgen_runtime::dynamics::elastic::RuntimeElasticDynamics;
use resgen_runtime::model::elastic::{ElasticModel, ElasticRobot};
use resgen_runtime::observers::elastic::momentum::{ElasticMomentumConfig, ElasticMomentumObserver};
use resgen_runtime::observers::elastic::{ElasticSample, TorqueSource};
use resgen_runtime::parse::{LoadOptions, load};
use resgen_runtime::sim::{Contact, Controller, Reference, Scenario, Sensors, simulate_elastic};
use resgen_runtime::spatial::Vec3;
use resgen_tests::{GENERATED, robot_path};

const DT: f64 = 1e-3;
const GAIN: f64 = 80.0;

fn panda_elastic() -> ElasticRobot {
    let g = GENERATED.iter().find(|g| g.dir == "panda_elastic").expect("known crate");
    let robot = load(robot_path(g.file), &LoadOptions { locks: g.lock_list(), params: vec![] }).expect("robot");
    resgen_runtime::parse::elastic::load(robot_path(g.elastic.expect("sidecar")), robot).expect("sidecar")
}

fn arr(v: &[f64]) -> [f64; 7] {
    v.try_into().expect("7 joints")
}

#[test]
fn the_generated_observer_matches_the_runtime_on_a_simulated_collision() {
    let robot = panda_elastic();
    assert_eq!(robot.dof(), gen_el::DOF);
    let q0 = vec![0.0, 0.3, 0.0, -1.8, 0.0, 2.0, 0.8];
    let n = q0.len();
    let scenario = Scenario {
        duration: 0.8,
        control_dt: DT,
        substeps: 1,
        q0: q0.clone(),
        qd0: vec![0.0; n],
        reference: Reference::Sinusoid { offset: q0, amplitude: vec![0.2; n], omega: vec![3.0; n] },
        controller: Controller::PdGravity { kp: vec![300.0; n], kd: vec![30.0; n] },
        contacts: vec![Contact {
            body: 3,
            point: Vec3::new(0.05, 0.05, 0.0),
            force: Vec3::new(20.0, -15.0, 25.0),
            start: 0.4,
            end: 0.7,
            rise: 0.0,
        }],
        faults: vec![],
        sensors: Sensors::default(),
        friction: false,
    };
    let run = simulate_elastic(&robot, &robot, ElasticModel::Complete, &scenario).expect("simulation");
    let peak = run.samples.iter().flat_map(|s| s.tau_ext.iter()).fold(0.0f64, |m, v| m.max(v.abs()));
    assert!(peak > 1.0, "contact torque peak {peak}");
    let sources = [
        (TorqueSource::JointTorque, gen_el::ElasticTorqueSource::JointTorque),
        (TorqueSource::Stiffness, gen_el::ElasticTorqueSource::Stiffness),
        (TorqueSource::Total, gen_el::ElasticTorqueSource::Total),
    ];
    for (rt_source, gen_source) in sources {
        let name = rt_source.name();
        let mut runtime = RuntimeElasticDynamics::new(robot.clone(), ElasticModel::Complete);
        let mut on_generated = gen_el::Model;
        let cfg = ElasticMomentumConfig::from_robot(&robot, GAIN, DT, rt_source, 0.0);
        let (mut a, mut b) =
            (ElasticMomentumObserver::new(cfg.clone()).unwrap(), ElasticMomentumObserver::new(cfg).unwrap());
        let mut fixed = gen_el::ElasticResidualObserver::new([GAIN; 7], DT, gen_source).unwrap();
        let (mut worst, mut filter, mut tracking) = (0.0f64, [0.0; 7], 0.0f64);
        let mut previous = vec![0.0; 7];
        let alpha = (-GAIN * DT).exp();
        for (k, s) in run.samples.iter().enumerate() {
            let e = s.elastic.as_ref().expect("elastic sample");
            let sample = ElasticSample {
                q: &s.q,
                qd: &s.qd,
                theta: &e.theta,
                thetad: &e.thetad,
                tau_m: &s.tau,
                tau_j: &e.tau_j,
            };
            let r_rt = a.step(&mut runtime, &sample).unwrap().clone();
            let r_gen_dyn = b.step(&mut on_generated, &sample).unwrap().clone();
            let ok = fixed.step(&arr(&s.q), &arr(&s.qd), &arr(&e.theta), &arr(&e.thetad), &arr(&s.tau), &arr(&e.tau_j));
            assert!(ok, "{name}: step {k} refused");
            for i in 0..7 {
                worst = worst.max((fixed.residual()[i] - r_rt[i]).abs()).max((r_gen_dyn[i] - r_rt[i]).abs());
                if k > 0 {
                    // The filter of the contact torque applied over the last interval (a sample's
                    // τ_C is the one applied from its time on).
                    filter[i] = alpha * filter[i] + (1.0 - alpha) * previous[i];
                }
                tracking = tracking.max((fixed.residual()[i] - filter[i]).abs());
            }
            previous.clone_from(&s.tau_ext);
        }
        assert!(worst <= 1e-9 * peak, "{name}: generated vs runtime residual {worst:e} (peak {peak})");
        // The residual is the first-order filter of τ_C (to 1 % of its peak: the sampled contact
        // edges and the integration of the simulator).
        assert!(tracking <= 0.01 * peak, "{name}: residual vs filtered τ_C {tracking} (peak {peak})");
    }
}

#[test]
fn the_generated_observer_refuses_non_finite_input_and_rejects_bad_gains() {
    let z = [0.0; 7];
    let mut obs =
        gen_el::ElasticResidualObserver::new([50.0; 7], DT, gen_el::ElasticTorqueSource::JointTorque).unwrap();
    let q = [0.1, 0.2, 0.0, -1.5, 0.0, 1.8, 0.7];
    assert!(obs.step(&q, &z, &q, &z, &z, &[1.0; 7]));
    assert!(obs.step(&q, &z, &q, &z, &z, &[1.0; 7]));
    let before = obs;
    let mut bad = [1.0; 7];
    bad[3] = f64::NAN;
    assert!(!obs.step(&q, &z, &q, &z, &z, &bad));
    assert_eq!(obs, before);
    // An input the source does not use is not looked at (τ for the τ_J source).
    assert!(obs.step(&q, &z, &q, &z, &bad, &[1.0; 7]));
    assert!(gen_el::ElasticResidualObserver::new([50.0; 7], 0.0, gen_el::ElasticTorqueSource::Total).is_none());
    let mut gains = [50.0; 7];
    gains[6] = f64::INFINITY;
    assert!(gen_el::ElasticResidualObserver::new(gains, DT, gen_el::ElasticTorqueSource::Stiffness).is_none());
}

#[test]
fn the_elastic_observer_steps_do_not_allocate() {
    use resgen_runtime::observers::elastic::energy::ElasticEnergyObserver;
    let robot = panda_elastic();
    let q = [0.1, 0.3, -0.2, -1.6, 0.1, 1.9, 0.7];
    let qd = [0.2, -0.1, 0.3, 0.1, -0.2, 0.4, 0.1];
    let theta: Vec<f64> = q.iter().map(|v| v + 1e-3).collect();
    let tau = [1.0; 7];
    let sample = ElasticSample { q: &q, qd: &qd, theta: &theta, thetad: &qd, tau_m: &tau, tau_j: &tau };
    let sources = [
        (TorqueSource::JointTorque, gen_el::ElasticTorqueSource::JointTorque),
        (TorqueSource::Stiffness, gen_el::ElasticTorqueSource::Stiffness),
        (TorqueSource::Total, gen_el::ElasticTorqueSource::Total),
    ];
    for (rt_source, gen_source) in sources {
        let mut runtime = RuntimeElasticDynamics::new(robot.clone(), ElasticModel::Spong);
        let mut generated = gen_el::Model;
        let cfg = ElasticMomentumConfig::from_robot(&robot, GAIN, DT, rt_source, 0.0);
        let (mut a, mut b) =
            (ElasticMomentumObserver::new(cfg.clone()).unwrap(), ElasticMomentumObserver::new(cfg).unwrap());
        let mut energy =
            ElasticEnergyObserver::new(GAIN, DT, rt_source, vec![resgen_runtime::observers::Friction::NONE; 7])
                .unwrap();
        let mut fixed = gen_el::ElasticResidualObserver::new([GAIN; 7], DT, gen_source).unwrap();
        let theta_arr = arr(&theta);
        let info = allocation_counter::measure(|| {
            for _ in 0..3 {
                a.step(&mut runtime, &sample).unwrap();
                b.step(&mut generated, &sample).unwrap();
                energy.step(&mut runtime, &sample).unwrap();
                assert!(fixed.step(&q, &qd, &theta_arr, &qd, &tau, &tau));
            }
        });
        assert_eq!(info.count_total, 0, "{}: an elastic observer step allocated", rt_source.name());
    }
    // The counter does see allocations (so the zeros above mean something).
    let seen = allocation_counter::measure(|| drop(std::hint::black_box(robot.clone())));
    assert!(seen.count_total > 0);
}
