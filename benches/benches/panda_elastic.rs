//! Panda (7 DoF) with the elastic joints of `robots/panda.elastic.toml` (complete model, motor–link
//! coupling `N(q)`): the generated `resgen-panda-elastic` crate against the numeric runtime, per
//! call, on one fixed set of 64 seeded random states, in one run so that the ratios are meaningful.
//! The rigid Panda's fused kernel and observer step (`resgen-panda`) run in the same group for
//! comparison.
//!
//! ```sh
//! cargo bench -p resgen-benches --bench panda_elastic -- --measurement-time 3
//! ```
//!
//! After the run a markdown table (generated ns, runtime ns, ratio) is printed from criterion's
//! estimates.

mod common;

use std::time::Duration;

use common::{bench, output_directory};
use criterion::{BenchmarkGroup, Criterion, measurement::WallTime};
use nalgebra::{DMatrix, DVector};
use resgen_benches::{STATE_SEED, panda_elastic_robot, random_states};
use resgen_panda_elastic as gen_el;
use resgen_runtime::algorithms::elastic::{self as rt_el, ElasticData};
use resgen_runtime::dynamics::elastic::{ElasticDynamics, RuntimeElasticDynamics};
use resgen_runtime::model::elastic::ElasticModel;
use resgen_runtime::observers::elastic::momentum::{ElasticMomentumConfig, ElasticMomentumObserver};
use resgen_runtime::observers::elastic::{ElasticSample, TorqueSource};

/// Number of states in the fixed set (a power of two: the index is `i & (STATES - 1)`).
const STATES: usize = 64;

/// Criterion group name (and directory under the criterion output directory).
const GROUP: &str = "panda_elastic";

/// One sample of the elastic robot as the generated functions take it.
#[derive(Clone, Copy)]
struct State {
    q: [f64; 7],
    qd: [f64; 7],
    theta: [f64; 7],
    thetad: [f64; 7],
    tau_m: [f64; 7],
    tau_j: [f64; 7],
}

/// Rows of the summary table: label, generated benchmark, runtime benchmark.
const ROWS: [(&str, &str, &str); 7] = [
    ("full inertia 𝓜 (2n × 2n)", "elastic_mass_matrix", "elastic::mass_matrix"),
    ("extended Christoffel matrix 𝓢", "elastic_coriolis_matrix", "elastic::coriolis_matrix"),
    (
        "fused elastic kernel (p_q, p_θ, β_q, T)",
        "elastic_residual_terms",
        "RuntimeElasticDynamics::elastic_residual_terms",
    ),
    ("observer step, τ_J source", "ElasticResidualObserver::step tauj", "ElasticMomentumObserver::step tauj"),
    (
        "observer step, stiffness source",
        "ElasticResidualObserver::step stiffness",
        "ElasticMomentumObserver::step stiffness",
    ),
    ("observer step, total source", "ElasticResidualObserver::step total", "ElasticMomentumObserver::step total"),
    ("rigid Panda observer step (r and σ), for comparison", "rigid ResidualObserver::step", "rigid observers::step"),
];

fn states() -> Vec<State> {
    let robot = resgen_benches::panda_robot();
    let mut k = 0.0;
    random_states(&robot, STATES, STATE_SEED)
        .into_iter()
        .map(|(q, qd, qdd)| {
            k += 1.0;
            let arr = |v: &[f64]| -> [f64; 7] { v.try_into().expect("7 joints") };
            let (q, qd, qdd) = (arr(&q), arr(&qd), arr(&qdd));
            // Motor side: a deflection of a few mrad and a motor velocity near the link's.
            let theta = std::array::from_fn(|i| q[i] + 1e-3 * (qdd[i] + 0.1 * k).sin());
            let thetad = std::array::from_fn(|i| qd[i] + 0.05 * qdd[i]);
            let tau_m = std::array::from_fn(|i| 5.0 * qdd[i]);
            let tau_j = std::array::from_fn(|i| 4.0 * qdd[i] + 0.1 * qd[i]);
            State { q, qd, theta, thetad, tau_m, tau_j }
        })
        .collect()
}

fn sample(s: &State) -> ElasticSample<'_> {
    ElasticSample { q: &s.q, qd: &s.qd, theta: &s.theta, thetad: &s.thetad, tau_m: &s.tau_m, tau_j: &s.tau_j }
}

const SOURCES: [(TorqueSource, gen_el::ElasticTorqueSource); 3] = [
    (TorqueSource::JointTorque, gen_el::ElasticTorqueSource::JointTorque),
    (TorqueSource::Stiffness, gen_el::ElasticTorqueSource::Stiffness),
    (TorqueSource::Total, gen_el::ElasticTorqueSource::Total),
];

fn benches(c: &mut Criterion) {
    let robot = panda_elastic_robot();
    assert_eq!(robot.dof(), gen_el::DOF);
    let states = states();
    check_agreement(&robot, &states);
    let mut data = ElasticData::new(&robot);
    let mut dynamics = RuntimeElasticDynamics::new(robot.clone(), ElasticModel::Complete);
    let (mut p, mut beta) = (DVector::zeros(14), DVector::zeros(7));

    let mut group = c.benchmark_group(GROUP);
    bench(&mut group, "generated", "elastic_mass_matrix", &states, |s| gen_el::elastic_mass_matrix(&s.q));
    bench(&mut group, "generated", "elastic_coriolis_matrix", &states, |s| {
        gen_el::elastic_coriolis_matrix(&s.q, &s.qd, &s.thetad)
    });
    bench(&mut group, "generated", "elastic_residual_terms", &states, |s| {
        gen_el::elastic_residual_terms(&s.q, &s.qd, &s.thetad)
    });
    bench(&mut group, "runtime", "elastic::mass_matrix", &states, |s| {
        rt_el::mass_matrix(&robot, ElasticModel::Complete, &mut data, &s.q).map(|m| m[(0, 0)]).ok()
    });
    bench(&mut group, "runtime", "elastic::coriolis_matrix", &states, |s| {
        rt_el::coriolis_matrix(&robot, ElasticModel::Complete, &mut data, &s.q, &s.qd, &s.thetad)
            .map(|m| m[(0, 0)])
            .ok()
    });
    bench(&mut group, "runtime", "RuntimeElasticDynamics::elastic_residual_terms", &states, |s| {
        dynamics.elastic_residual_terms(&s.q, &s.qd, &s.thetad, &mut p, &mut beta).ok().map(|t| (t, p[0], beta[0]))
    });
    for (rt_source, gen_source) in SOURCES {
        let name = rt_source.name();
        let mut gen_obs = gen_el::ElasticResidualObserver::new([100.0; 7], 1e-3, gen_source).expect("config");
        bench(&mut group, "generated", &format!("ElasticResidualObserver::step {name}"), &states, |s| {
            gen_obs.step(&s.q, &s.qd, &s.theta, &s.thetad, &s.tau_m, &s.tau_j)
        });
        let cfg = ElasticMomentumConfig::from_robot(&robot, 100.0, 1e-3, rt_source, 0.0);
        let mut obs = ElasticMomentumObserver::new(cfg).expect("config");
        bench(&mut group, "runtime", &format!("ElasticMomentumObserver::step {name}"), &states, |s| {
            obs.step(&mut dynamics, &sample(s)).map(|r| r[0]).ok()
        });
    }
    rigid(&mut group, &states);
    group.finish();
}

/// The rigid Panda's observer step on the same link states (generated fixed-size observer vs the
/// runtime's generic momentum and energy observers).
fn rigid(group: &mut BenchmarkGroup<'_, WallTime>, states: &[State]) {
    use resgen_runtime::dynamics::RuntimeDynamics;
    use resgen_runtime::observers::energy::EnergyObserver;
    use resgen_runtime::observers::momentum::{MomentumConfig, MomentumObserver};
    let robot = resgen_benches::panda_robot();
    let mut gen_obs = resgen_panda::ResidualObserver::new([100.0; 7], 50.0, 1e-3, true).expect("config");
    bench(group, "generated", "rigid ResidualObserver::step", states, |s| gen_obs.step(&s.q, &s.qd, &s.tau_m));
    let mut dynamics = RuntimeDynamics::new(robot.clone());
    let cfg = MomentumConfig::from_robot(&robot, 100.0, 1e-3, 0.0);
    let mut energy = EnergyObserver::new(50.0, 1e-3, cfg.discretization, cfg.friction.clone(), cfg.actuated.clone())
        .expect("config");
    let mut momentum = MomentumObserver::new(cfg).expect("config");
    bench(group, "runtime", "rigid observers::step", states, |s| {
        let r0 = momentum.step(&mut dynamics, &s.q, &s.qd, &s.tau_m, &[]).map(|r| r[0]).ok();
        let t = momentum.kinetic_energy();
        (r0, energy.step(&mut dynamics, &s.q, &s.qd, &s.tau_m, &[], Some(t)).ok())
    });
}

/// The generated functions and observers agree with the runtime on every benchmark state (so
/// neither side is timed computing something else).
fn check_agreement(robot: &resgen_runtime::model::elastic::ElasticRobot, states: &[State]) {
    let mut data = ElasticData::new(robot);
    let close = |a: &[f64], b: &[f64], what: &str| {
        let scale = b.iter().fold(1.0_f64, |m, v| m.max(v.abs()));
        for (x, y) in a.iter().zip(b) {
            assert!((x - y).abs() <= 1e-9 * scale, "{what}: generated {x} vs runtime {y}");
        }
    };
    let mut dynamics = RuntimeElasticDynamics::new(robot.clone(), ElasticModel::Complete);
    let (mut p, mut beta) = (DVector::zeros(14), DVector::zeros(7));
    for s in states {
        let m = gen_el::elastic_mass_matrix(&s.q);
        let want: DMatrix<f64> = rt_el::mass_matrix(robot, ElasticModel::Complete, &mut data, &s.q).expect("M").clone();
        close(m.as_slice(), want.as_slice(), "M_full");
        let k = gen_el::elastic_residual_terms(&s.q, &s.qd, &s.thetad);
        dynamics.elastic_residual_terms(&s.q, &s.qd, &s.thetad, &mut p, &mut beta).expect("terms");
        close(k.p.as_slice(), p.as_slice(), "p");
        close(k.beta.as_slice(), beta.as_slice(), "β");
    }
    for (rt_source, gen_source) in SOURCES {
        let mut gen_obs = gen_el::ElasticResidualObserver::new([100.0; 7], 1e-3, gen_source).expect("config");
        let cfg = ElasticMomentumConfig::from_robot(robot, 100.0, 1e-3, rt_source, 0.0);
        let mut obs = ElasticMomentumObserver::new(cfg).expect("config");
        for s in states {
            assert!(gen_obs.step(&s.q, &s.qd, &s.theta, &s.thetad, &s.tau_m, &s.tau_j));
            let r = obs.step(&mut dynamics, &sample(s)).expect("step");
            close(gen_obs.residual(), r.as_slice(), rt_source.name());
        }
    }
}

fn main() {
    let dir = output_directory();
    let mut c = Criterion::default()
        .output_directory(&dir)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(3))
        .configure_from_args();
    benches(&mut c);
    c.final_summary();
    common::print_summary(&dir, GROUP, &ROWS);
}
