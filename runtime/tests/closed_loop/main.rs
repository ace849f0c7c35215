//! Closed-loop robots: the passive-joint solution, the reduced dynamics in the active joints, and
//! their invariants, each checked by finite differences along the constraint manifold (an
//! independent route: only positions are solved there, no velocity or acceleration formula).

mod detection;
mod simulation;

use nalgebra::{DMatrix, DVector};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use resgen_runtime::Dynamics;
use resgen_runtime::algorithms::closed_loop::RuntimeLoops;
use resgen_runtime::dynamics::closed_loop::{self, LoopError, LoopKinematics, RuntimeClosedLoop};
use resgen_runtime::model::closed_loop::ClosedLoopRobot;
use resgen_runtime::parse::{LoadOptions, load_closed_loop};
use resgen_runtime::spatial::Real;

fn robot(name: &str) -> ClosedLoopRobot {
    let path = format!("{}/tests/closed_loop/{name}", env!("CARGO_MANIFEST_DIR"));
    load_closed_loop(&path, &LoadOptions::default()).unwrap_or_else(|e| panic!("{path}: {e}"))
}

/// Seeded states near the file's `q = 0` (positions ±0.25 rad or m, velocities ±0.75, accelerations ±1.25).
fn states(n: usize, seed: u64, count: usize) -> Vec<(Vec<Real>, Vec<Real>, Vec<Real>)> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..count)
        .map(|_| {
            let mut v = |s: Real| (0..n).map(|_| s * rng.random_range(-0.25..0.25)).collect::<Vec<Real>>();
            (v(1.0), v(3.0), v(5.0))
        })
        .collect()
}

fn q_tree(d: &mut RuntimeClosedLoop, q: &[Real]) -> DVector<Real> {
    DVector::from_column_slice(d.solve(q).expect("the loops close").0)
}

fn axpy(q: &[Real], h: Real, v: &[Real]) -> Vec<Real> {
    q.iter().zip(v).map(|(a, b)| a + h * b).collect()
}

fn rel(a: Real, scale: Real) -> Real {
    a / (1.0 + scale)
}

const ROBOTS: [(&str, usize); 3] = [("sr400.par", 6), ("fivebar.par", 2), ("slidercrank.par", 1)];

#[test]
fn the_passive_joints_close_every_loop() {
    for (file, n) in ROBOTS {
        let r = robot(file);
        assert_eq!(r.dof(), n, "{file}");
        let mut d = closed_loop::runtime(&r);
        let mut loops = RuntimeLoops::new(r.clone());
        for (q, _, _) in states(n, 1, 8) {
            let (qt, qc) = d.solve(&q).map(|(a, b)| (a.to_vec(), b.to_vec())).expect("closes");
            for (k, &i) in r.active().iter().enumerate() {
                assert_eq!(qt[i], q[k], "{file}: the active joints are the input");
            }
            let mut e = DVector::zeros(6 * loops.cut_joints());
            loops.closure_error(&qt, &qc, &mut e).unwrap();
            assert!(e.amax() <= 1e-12, "{file}: closure residual {:e}", e.amax());
        }
    }
}

#[test]
fn passive_velocities_and_accelerations_are_the_derivatives_of_the_solution() {
    for (file, n) in ROBOTS {
        let r = robot(file);
        let mut d = closed_loop::runtime(&r);
        for (q, qd, qdd) in states(n, 2, 6) {
            let s = d.tree_state(&q, &qd, &qdd).expect("closes");
            let h = 1e-5;
            let fd1 = (q_tree(&mut d, &axpy(&q, h, &qd)) - q_tree(&mut d, &axpy(&q, -h, &qd))) / (2.0 * h);
            let qd_t = DVector::from_column_slice(&s.qd);
            assert!((&fd1 - &qd_t).amax() <= 1e-7 * (1.0 + qd_t.amax()), "{file}: q̇_t {qd_t} vs {fd1}");
            // q(t) = q + t q̇ + t²/2 q̈: the second central difference is q̈_t (to O(h²)).
            let h = 1e-4;
            let path = |t: Real| -> Vec<Real> {
                q.iter().zip(&qd).zip(&qdd).map(|((a, b), c)| a + t * b + 0.5 * t * t * c).collect()
            };
            let fd2 =
                (q_tree(&mut d, &path(h)) - 2.0 * q_tree(&mut d, &path(0.0)) + q_tree(&mut d, &path(-h))) / (h * h);
            let qdd_t = DVector::from_column_slice(&s.qdd);
            assert!((&fd2 - &qdd_t).amax() <= 1e-5 * (1.0 + qdd_t.amax()), "{file}: q̈_t {qdd_t} vs {fd2}");
        }
    }
}

#[test]
fn reduced_dynamics_are_those_of_the_reduced_lagrangian() {
    for (file, n) in ROBOTS {
        let r = robot(file);
        let mut d = closed_loop::runtime(&r);
        for (q, qd, qdd) in states(n, 3, 6) {
            let mut m = DMatrix::zeros(n, n);
            let mut s = DMatrix::zeros(n, n);
            let mut g = DVector::zeros(n);
            d.mass_matrix(&q, &mut m).unwrap();
            d.coriolis_matrix(&q, &qd, &mut s).unwrap();
            d.gravity(&q, &mut g).unwrap();
            assert!((&m - m.transpose()).amax() <= 1e-14 * m.amax(), "{file}: M_a symmetric");
            assert!(m.clone().cholesky().is_some(), "{file}: M_a positive definite");
            let h = 1e-6;
            let (plus, minus) = (axpy(&q, h, &qd), axpy(&q, -h, &qd));
            let (mut mp, mut mm) = (DMatrix::zeros(n, n), DMatrix::zeros(n, n));
            d.mass_matrix(&plus, &mut mp).unwrap();
            d.mass_matrix(&minus, &mut mm).unwrap();
            let mdot = (mp - mm) / (2.0 * h);
            // Ṁ_a = S_a + S_aᵀ, i.e. Ṁ_a − 2 S_a is skew-symmetric.
            let skew = &mdot - 2.0 * &s;
            let err = (&skew + skew.transpose()).amax();
            assert!(rel(err, mdot.amax()) <= 1e-6, "{file}: Ṁ − 2S not skew by {err:e}");
            let qd_v = DVector::from_column_slice(&qd);
            let mut stqd = DVector::zeros(n);
            d.coriolis_transpose_qd(&q, &qd, &mut stqd).unwrap();
            for i in 0..n {
                let mut e = vec![0.0; n];
                e[i] = 1.0;
                let (qp, qm) = (axpy(&q, h, &e), axpy(&q, -h, &e));
                // (Sᵀq̇)_i = ∂T/∂q_i at fixed q̇_a, and g_i = ∂U/∂q_i.
                let dt = (d.kinetic_energy(&qp, &qd).unwrap() - d.kinetic_energy(&qm, &qd).unwrap()) / (2.0 * h);
                let du = (d.potential_energy(&qp).unwrap() - d.potential_energy(&qm).unwrap()) / (2.0 * h);
                assert!(rel((stqd[i] - dt).abs(), stqd.amax()) <= 1e-6, "{file}: (Sᵀq̇)_{i} {} vs ∂T/∂q {dt}", stqd[i]);
                assert!(rel((g[i] - du).abs(), g.amax()) <= 1e-6, "{file}: g_{i} {} vs ∂U/∂q {du}", g[i]);
            }
            let t = d.kinetic_energy(&q, &qd).unwrap();
            assert!((t - 0.5 * qd_v.dot(&(&m * &qd_v))).abs() <= 1e-12 * (1.0 + t), "{file}: T = ½ q̇ᵀ M q̇");
            // Inverse dynamics by the tree's RNEA at q̈_t = G q̈_a + γ equals M q̈ + S q̇ + g.
            let mut tau = DVector::zeros(n);
            d.inverse_dynamics(&q, &qd, &qdd, &mut tau).unwrap();
            let direct = &m * DVector::from_column_slice(&qdd) + &s * &qd_v + &g;
            assert!(rel((&tau - &direct).amax(), tau.amax()) <= 1e-10, "{file}: τ {tau} vs M q̈ + S q̇ + g {direct}");
            let (mut p, mut beta) = (DVector::zeros(n), DVector::zeros(n));
            let t2 = d.residual_terms(&q, &qd, &mut p, &mut beta).unwrap();
            assert!(rel((&p - &m * &qd_v).amax(), p.amax()) <= 1e-12, "{file}: p = M q̇");
            assert!(rel((&beta - (&g - &stqd)).amax(), beta.amax()) <= 1e-10, "{file}: β = g − Sᵀq̇");
            assert!((t2 - t).abs() <= 1e-12 * (1.0 + t), "{file}: residual_terms' T");
        }
    }
}

#[test]
fn free_motion_conserves_energy() {
    // Integrate M q̈ = −S q̇ − g (no friction, no torque) by RK4 for 0.1 s (the mechanisms stay away
    // from their singular configurations): T + U must stay constant; a wrong Coriolis or gravity
    // term would pump energy in or out.
    for (file, n) in ROBOTS {
        let r = robot(file);
        let mut d = closed_loop::runtime(&r);
        let (q0, qd0, _) = states(n, 4, 1).remove(0);
        let energy = |d: &mut RuntimeClosedLoop, q: &[Real], qd: &[Real]| {
            d.kinetic_energy(q, qd).unwrap() + d.potential_energy(q).unwrap()
        };
        let e0 = energy(&mut d, &q0, &qd0);
        // The drift is RK4's, fourth order in the step: it must fall ≥ 8× when the step halves
        // (a model error would leave a drift that does not converge).
        let mut drift = Vec::new();
        for (dt, steps) in [(2e-3, 50), (1e-3, 100)] {
            let (q, qd) = simulation::free_motion(&mut d, &q0, &qd0, dt, steps);
            assert!(q.iter().zip(&q0).any(|(a, b)| (a - b).abs() > 1e-3), "{file}: the robot moved");
            drift.push((energy(&mut d, &q, &qd) - e0).abs());
        }
        let scale = d.kinetic_energy(&q0, &qd0).unwrap().abs() + 1.0;
        assert!(drift[1] <= 1e-6 * scale, "{file}: energy drift {:e} of {e0}", drift[1]);
        assert!(drift[1] <= drift[0] / 8.0 || drift[1] <= 1e-11 * scale, "{file}: drift {drift:?} does not converge");
    }
}

#[test]
fn a_loop_that_cannot_close_is_an_error_naming_its_cut_joint() {
    // The five-bar with its base joints 0.5 m apart: with the proximal links pointing away from
    // each other the elbows are 1.1 m apart and the 0.4 m distal links cannot meet.
    let path = format!("{}/tests/closed_loop/fivebar.par", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap().replace("d = {0,0.3,0.2,", "d = {0,0.3,0.5,");
    let r = resgen_runtime::parse::par::from_str_closed_loop(&text, "wide.par", &[]).expect("reads");
    let mut d = closed_loop::runtime(&r);
    let away = [std::f64::consts::PI - 1.9, -1.25];
    let e = d.solve(&away).unwrap_err();
    match &e {
        LoopError::NoAssembly { cut_joint, residual, .. } => {
            assert_eq!(cut_joint, "th5");
            assert!(*residual > 1e-3, "{e}");
        }
        other => panic!("expected NoAssembly, got {other}"),
    }
    assert!(e.to_string().contains("th5") && e.to_string().contains("cannot close"), "{e}");
    // The Dynamics interface reports it without a made-up value.
    let mut m = DMatrix::zeros(2, 2);
    let err = d.mass_matrix(&away, &mut m).unwrap_err();
    assert!(err.to_string().contains("cannot close"), "{err}");
    assert!(matches!(d.solve(&[Real::NAN, 0.0]), Err(LoopError::NonFinite { index: 0 })));
    // A reachable position is solved again afterwards.
    assert!(d.solve(&[0.0, 0.0]).is_ok());
}

#[test]
fn loop_membership_follows_the_tree_paths() {
    let r = robot("sr400.par");
    // SR400: the parallelogram is links 2, 3, 7, 8 (frames 2, 3 from link 1; 7, 8 from link 1; the
    // cut joint between links 8 and 3); link 1 is their common ancestor and is in the loop.
    let body = |link: &str| r.tree().frames()[r.tree().frame_index(link).unwrap()].body.unwrap();
    for (link, in_loop) in [
        ("link1", true),
        ("link2", true),
        ("link3", true),
        ("link7", true),
        ("link8", true),
        ("link4", false),
        ("link6", false),
    ] {
        assert_eq!(!r.loops_of_body(body(link)).is_empty(), in_loop, "{link}");
    }
}

#[test]
fn a_modified_dh_table_with_a_cut_joint_is_the_par_files_robot() {
    let (par, dh) = (robot("sr400.par"), robot("sr400.toml"));
    assert_eq!((dh.dof(), dh.active(), dh.passive()), (par.dof(), par.active(), par.passive()));
    let (mut a, mut b) = (closed_loop::runtime(&par), closed_loop::runtime(&dh));
    for (q, qd, qdd) in states(6, 5, 4) {
        let (mut ma, mut mb) = (DMatrix::zeros(6, 6), DMatrix::zeros(6, 6));
        a.mass_matrix(&q, &mut ma).unwrap();
        b.mass_matrix(&q, &mut mb).unwrap();
        assert!((&ma - &mb).amax() <= 1e-12 * ma.amax(), "M_a\n{ma}\nvs {mb}");
        let (mut ta, mut tb) = (DVector::zeros(6), DVector::zeros(6));
        a.inverse_dynamics(&q, &qd, &qdd, &mut ta).unwrap();
        b.inverse_dynamics(&q, &qd, &qdd, &mut tb).unwrap();
        assert!((&ta - &tb).amax() <= 1e-11 * (1.0 + ta.amax()), "τ_a {ta} vs {tb}");
    }
}

#[test]
fn external_link_wrenches_on_a_closed_loop_are_refused_not_dropped() {
    let path = format!("{}/tests/closed_loop/fivebar.par", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap().replace("G = {0,-9.81,0}", "FX = {0,5,0,0}\nG = {0,-9.81,0}");
    let e = resgen_runtime::parse::par::from_str_closed_loop(&text, "w.par", &[]).unwrap_err().to_string();
    assert!(e.contains("link \"link2\"") && e.contains("external wrench"), "{e}");
}

#[test]
fn friction_on_a_passive_joint_is_named_in_a_warning() {
    let path = format!("{}/tests/closed_loop/fivebar.par", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap().replace("FV = {0.1,0,0.1,0}", "FV = {0.1,0.2,0.1,0}");
    let r = resgen_runtime::parse::par::from_str_closed_loop(&text, "f.par", &[]).unwrap();
    let w: Vec<String> = r.tree().warnings().iter().map(|w| w.to_string()).collect();
    assert!(w.iter().any(|w| w.contains("joint \"th2\"") && w.contains("left out")), "{w:?}");
    assert!(!w.iter().any(|w| w.contains("joint \"th4\"")), "{w:?}");
}
