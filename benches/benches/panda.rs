//! Panda (7 DoF): the generated closed-form functions of `resgen-panda` against the numeric
//! runtime's recursive algorithms, per call, on one fixed set of 64 seeded random states, all in
//! one run so that the ratios are meaningful.
//!
//! ```sh
//! cargo bench -p resgen-benches --bench panda -- --measurement-time 3
//! ```
//!
//! Each iteration is one call on the next state of the set (cycling), so criterion's figures are
//! per call. After the run a markdown table (generated ns, runtime ns, ratio) is printed from
//! criterion's estimates.

mod common;

use std::time::Duration;

use common::{bench, output_directory};
use criterion::Criterion;
use nalgebra::{DMatrix, DVector};
use resgen_benches::{STATE_SEED, panda_robot, random_states};
use resgen_runtime::Dynamics;
use resgen_runtime::algorithms::{Data, coriolis, crba, rnea};
use resgen_runtime::dynamics::RuntimeDynamics;
use resgen_runtime::observers::energy::EnergyObserver;
use resgen_runtime::observers::momentum::{MomentumConfig, MomentumObserver};

/// Number of states in the fixed set (a power of two: the index is `i & (STATES - 1)`).
const STATES: usize = 64;

/// Criterion group name (and directory under the criterion output directory).
const GROUP: &str = "panda";

/// A state as the generated functions take it.
#[derive(Clone, Copy)]
struct State {
    q: [f64; 7],
    qd: [f64; 7],
    qdd: [f64; 7],
}

/// Rows of the summary table: label, generated benchmark, runtime benchmark.
const ROWS: [(&str, &str, &str); 7] = [
    ("mass matrix M", "mass_matrix", "crba::mass_matrix"),
    ("Coriolis matrix S", "coriolis_matrix", "coriolis::coriolis_matrix"),
    ("gravity g", "gravity", "rnea::gravity"),
    ("β = g − Sᵀq̇", "beta", "RuntimeDynamics::beta"),
    ("inverse dynamics τ", "inverse_dynamics", "rnea::rnea"),
    ("fused kernel (p = M q̇, β, T)", "residual_terms", "RuntimeDynamics::residual_terms"),
    ("observer step, r and σ (one 1 kHz sample)", "ResidualObserver::step", "observers::step"),
];

fn benches(c: &mut Criterion) {
    let robot = panda_robot();
    assert_eq!(robot.dof(), resgen_panda::DOF);
    let states: Vec<State> = random_states(&robot, STATES, STATE_SEED)
        .into_iter()
        .map(|(q, qd, qdd)| State {
            q: q.try_into().expect("7 joints"),
            qd: qd.try_into().expect("7 joints"),
            qdd: qdd.try_into().expect("7 joints"),
        })
        .collect();
    let mut data = Data::new(&robot);
    let mut dynamics = RuntimeDynamics::new(robot.clone());
    let (mut p, mut beta) = (DVector::zeros(7), DVector::zeros(7));
    check_agreement(&robot, &states);

    let mut group = c.benchmark_group(GROUP);
    // Generated closed-form code.
    bench(&mut group, "generated", "mass_matrix", &states, |s| resgen_panda::mass_matrix(&s.q));
    bench(&mut group, "generated", "beta", &states, |s| resgen_panda::beta(&s.q, &s.qd));
    bench(&mut group, "generated", "residual_terms", &states, |s| resgen_panda::residual_terms(&s.q, &s.qd));
    bench(&mut group, "generated", "coriolis_matrix", &states, |s| resgen_panda::coriolis_matrix(&s.q, &s.qd));
    bench(&mut group, "generated", "gravity", &states, |s| resgen_panda::gravity(&s.q));
    bench(&mut group, "generated", "inverse_dynamics", &states, |s| {
        resgen_panda::inverse_dynamics(&s.q, &s.qd, &s.qdd)
    });
    // Numeric runtime (recursive spatial algorithms). Results are returned by reference into
    // `data`; black_box on the first entry keeps the computation alive.
    bench(&mut group, "runtime", "crba::mass_matrix", &states, |s| {
        crba::mass_matrix(&robot, &mut data, &s.q).map(|m| m[(0, 0)]).ok()
    });
    bench(&mut group, "runtime", "coriolis::coriolis_matrix", &states, |s| {
        coriolis::coriolis_matrix(&robot, &mut data, &s.q, &s.qd).map(|m| m[(0, 0)]).ok()
    });
    bench(&mut group, "runtime", "rnea::gravity", &states, |s| {
        rnea::gravity(&robot, &mut data, &s.q).map(|g| g[0]).ok()
    });
    bench(&mut group, "runtime", "rnea::rnea", &states, |s| {
        rnea::rnea(&robot, &mut data, &s.q, &s.qd, &s.qdd).map(|t| t[0]).ok()
    });
    bench(&mut group, "runtime", "RuntimeDynamics::beta", &states, |s| {
        dynamics.beta(&s.q, &s.qd, &mut beta).ok().map(|()| beta[0])
    });
    // CRBA + Coriolis matrix + gravity, then p = M q̇, β = g − Sᵀq̇, T = ½ q̇ᵀp.
    bench(&mut group, "runtime", "RuntimeDynamics::residual_terms", &states, |s| {
        dynamics.residual_terms(&s.q, &s.qd, &mut p, &mut beta).ok().map(|t| (t, p[0], beta[0]))
    });
    // One observer step (momentum and energy residuals) per sample: the generated fixed-size
    // observer on the fused kernel, and the generic observers on the runtime.
    let mut gen_obs = resgen_panda::ResidualObserver::new([100.0; 7], 50.0, 1e-3, true).expect("config");
    let tau = [1.0; 7];
    bench(&mut group, "generated", "ResidualObserver::step", &states, |s| gen_obs.step(&s.q, &s.qd, &tau));
    let cfg = MomentumConfig::from_robot(&robot, 100.0, 1e-3, 0.0);
    let mut energy = EnergyObserver::new(50.0, 1e-3, cfg.discretization, cfg.friction.clone(), cfg.actuated.clone())
        .expect("config");
    let mut momentum = MomentumObserver::new(cfg).expect("config");
    bench(&mut group, "runtime", "observers::step", &states, |s| {
        let r0 = momentum.step(&mut dynamics, &s.q, &s.qd, &tau, &[]).map(|r| r[0]).ok();
        let t = momentum.kinetic_energy();
        (r0, energy.step(&mut dynamics, &s.q, &s.qd, &tau, &[], Some(t)).ok())
    });
    group.finish();
}

/// The generated functions and the runtime agree on every benchmark state (so neither side is
/// timed computing something else).
fn check_agreement(robot: &resgen_runtime::Robot, states: &[State]) {
    let mut rt = RuntimeDynamics::new(robot.clone());
    let mut gen_dyn = resgen_panda::Model;
    let close = |a: &[f64], b: &[f64], what: &str| {
        for (x, y) in a.iter().zip(b) {
            assert!((x - y).abs() <= 1e-9 * (1.0 + y.abs()), "{what}: generated {x} vs runtime {y}");
        }
    };
    let (mut m1, mut m2) = (DMatrix::zeros(7, 7), DMatrix::zeros(7, 7));
    let (mut v1, mut v2, mut w1, mut w2) = (DVector::zeros(7), DVector::zeros(7), DVector::zeros(7), DVector::zeros(7));
    for s in states {
        gen_dyn.mass_matrix(&s.q, &mut m1).expect("dims");
        rt.mass_matrix(&s.q, &mut m2).expect("dims");
        close(m1.as_slice(), m2.as_slice(), "M");
        gen_dyn.coriolis_matrix(&s.q, &s.qd, &mut m1).expect("dims");
        rt.coriolis_matrix(&s.q, &s.qd, &mut m2).expect("dims");
        close(m1.as_slice(), m2.as_slice(), "S");
        gen_dyn.inverse_dynamics(&s.q, &s.qd, &s.qdd, &mut v1).expect("dims");
        rt.inverse_dynamics(&s.q, &s.qd, &s.qdd, &mut v2).expect("dims");
        close(v1.as_slice(), v2.as_slice(), "τ");
        let t1 = gen_dyn.residual_terms(&s.q, &s.qd, &mut v1, &mut w1).expect("dims");
        let t2 = rt.residual_terms(&s.q, &s.qd, &mut v2, &mut w2).expect("dims");
        close(v1.as_slice(), v2.as_slice(), "p");
        close(w1.as_slice(), w2.as_slice(), "β");
        close(&[t1], &[t2], "T");
        let r = resgen_panda::residual_terms(&s.q, &s.qd);
        close(r.p.as_slice(), v2.as_slice(), "p (inherent fn)");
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
