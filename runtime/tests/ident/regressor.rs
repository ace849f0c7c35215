//! The regressors `Y`, `Y_p`, `Y_β` against the runtime's dynamics (`rnea`, `RuntimeDynamics`),
//! against the unit-parameter route (column `k` = the quantity on a robot whose `π` is `e_k`), and
//! against the momentum balance `d/dt (Y_p π) = Y π − Y_β π` along a motion.

use nalgebra::{DMatrix, DVector};
use resgen_runtime::algorithms::{Data, rnea};
use resgen_runtime::dynamics::DimensionError;
use resgen_runtime::ident::regressor::{self, sign};
use resgen_runtime::ident::{ParameterLayout, RegressorData, robot_with_parameters, standard_parameters};
use resgen_runtime::rng::SplitMix64;
use resgen_runtime::sample_models::{TreeOptions, random_state, random_tree};
use resgen_runtime::spatial::Real;
use resgen_runtime::{Dynamics, Robot, RuntimeDynamics};

use super::{all_robots, rel_err, with_perturbed_inertia, with_random_drives};

/// Random states, the last ones with some joints at rest (`q̇_i = 0`: `sign(0) = 0`).
fn states(robot: &Robot, seed: u64, count: usize) -> Vec<(Vec<Real>, Vec<Real>, Vec<Real>)> {
    let mut rng = SplitMix64::new(seed);
    (0..count)
        .map(|s| {
            let (q, mut qd, qdd) = random_state(robot, &mut rng);
            if s + 3 >= count {
                for (i, v) in qd.iter_mut().enumerate() {
                    if (i + s) % 2 == 0 {
                        *v = 0.0;
                    }
                }
            }
            (q, qd, qdd)
        })
        .collect()
}

/// `RNEA + FV q̇ + FS sign(q̇)` (RNEA includes the rotor inertias, `IA q̈`): the torque the
/// regressor must reproduce.
fn torque(robot: &Robot, data: &mut Data, q: &[Real], qd: &[Real], qdd: &[Real]) -> DVector<Real> {
    let mut tau = rnea::rnea(robot, data, q, qd, qdd).unwrap().clone();
    for (i, j) in robot.joints().iter().enumerate() {
        let d = &j.drive;
        tau[i] += d.viscous_friction * qd[i] + d.coulomb_friction * sign(qd[i]);
    }
    tau
}

#[test]
fn y_times_pi_is_the_inverse_dynamics() {
    let mut worst: Vec<(String, Real)> = Vec::new();
    for (name, robot) in all_robots() {
        let robot = with_random_drives(&robot, 3);
        let pi = standard_parameters(&robot);
        let mut reg = RegressorData::new(&robot);
        let mut data = Data::new(&robot);
        let mut max = 0.0_f64;
        for (q, qd, qdd) in states(&robot, 17, 25) {
            let y = regressor::regressor(&robot, &mut reg, &q, &qd, &qdd).unwrap();
            let want = torque(&robot, &mut data, &q, &qd, &qdd);
            let e = rel_err(&(y * &pi), &want);
            assert!(e <= 1e-10, "{name}: Y π − τ = {e:e} (relative) at q = {q:?}");
            max = max.max(e);
        }
        worst.push((name, max));
    }
    eprintln!("largest relative |Y π − τ| per robot: {worst:?}");
}

#[test]
fn residual_regressors_give_momentum_and_beta() {
    for (name, robot) in all_robots() {
        let robot = with_random_drives(&robot, 5);
        let pi = standard_parameters(&robot);
        let n = robot.dof();
        let mut reg = RegressorData::new(&robot);
        let mut dynamics = RuntimeDynamics::new(robot.clone());
        let (mut m, mut beta) = (DMatrix::zeros(n, n), DVector::zeros(n));
        for (q, qd, _) in states(&robot, 23, 15) {
            let (y_p, y_beta) = regressor::residual_regressors(&robot, &mut reg, &q, &qd).unwrap();
            let (p, b) = (y_p * &pi, y_beta * &pi);
            dynamics.mass_matrix(&q, &mut m).unwrap();
            dynamics.beta(&q, &qd, &mut beta).unwrap();
            let qdv = DVector::from_column_slice(&qd);
            let want_p = &m * &qdv;
            let want_b = beta.clone();
            // M includes diag(IA); β has no friction.
            assert!(rel_err(&p, &want_p) <= 1e-10, "{name}: Y_p π vs (M + diag IA) q̇: {:e}", rel_err(&p, &want_p));
            assert!(rel_err(&b, &want_b) <= 1e-10, "{name}: Y_β π vs β: {:e}", rel_err(&b, &want_b));
            // The single-purpose entry points give the same matrices.
            let (y_p, y_beta) = (y_p.clone(), y_beta.clone());
            assert_eq!(regressor::momentum_regressor(&robot, &mut reg, &q, &qd).unwrap(), &y_p);
            assert_eq!(regressor::beta_regressor(&robot, &mut reg, &q, &qd).unwrap(), &y_beta);
        }
    }
}

/// Column `k` of each regressor is the quantity computed by the runtime's recursive algorithms
/// (RNEA, CRBA, the Christoffel-form Coriolis matrix) on a robot whose only parameter is
/// `π_k = 1`: the linearity route, independent of the single pass.
#[test]
fn inertial_columns_match_the_unit_parameter_route() {
    let robots: Vec<(String, Robot)> = all_robots()
        .into_iter()
        .filter(|(n, _)| ["ur5", "puma560", "tree.par", "random_tree(8, 4)", "yumi_left.par"].contains(&n.as_str()))
        .collect();
    assert_eq!(robots.len(), 5);
    for (name, robot) in robots {
        let layout = ParameterLayout::new(&robot);
        let n = robot.dof();
        let mut reg = RegressorData::new(&robot);
        let mut rng = SplitMix64::new(31);
        let (q, qd, qdd) = random_state(&robot, &mut rng);
        let y = regressor::regressor(&robot, &mut reg, &q, &qd, &qdd).unwrap().clone();
        let (y_p, y_beta) = regressor::residual_regressors(&robot, &mut reg, &q, &qd).unwrap();
        let (y_p, y_beta) = (y_p.clone(), y_beta.clone());
        let scale = y.amax().max(1.0);
        let (mut m, mut beta) = (DMatrix::zeros(n, n), DVector::zeros(n));
        for k in layout.inertial_range() {
            let mut pi = DVector::zeros(layout.len());
            pi[k] = 1.0;
            let unit = robot_with_parameters(&robot, pi.as_slice()).unwrap();
            let mut data = Data::new(&unit);
            let tau = rnea::rnea(&unit, &mut data, &q, &qd, &qdd).unwrap();
            let e = (y.column(k) - tau).amax() / scale;
            assert!(e < 1e-12, "{name}: column {} of Y vs RNEA on e_k: {e:e}", layout.name(k));
            let mut dynamics = RuntimeDynamics::new(unit);
            dynamics.mass_matrix(&q, &mut m).unwrap();
            dynamics.beta(&q, &qd, &mut beta).unwrap();
            let p = &m * DVector::from_column_slice(&qd);
            assert!((y_p.column(k) - p).amax() < 1e-12 * scale, "{name}: column {} of Y_p", layout.name(k));
            assert!((y_beta.column(k) - &beta).amax() < 1e-12 * scale, "{name}: column {} of Y_β", layout.name(k));
        }
        // The drive columns are the definitions.
        for i in 0..n {
            for (col, want, what) in [
                (y.column(layout.rotor_inertia(i)), qdd[i], "Y's IA"),
                (y.column(layout.viscous(i)), qd[i], "Y's FV"),
                (y.column(layout.coulomb(i)), sign(qd[i]), "Y's FS"),
                (y_p.column(layout.rotor_inertia(i)), qd[i], "Y_p's IA"),
            ] {
                let mut e = DVector::zeros(n);
                e[i] = want;
                assert_eq!(col.into_owned(), e, "{name}: {what} column of joint {}", i + 1);
            }
            for c in [layout.viscous(i), layout.coulomb(i)] {
                assert!(y_p.column(c).iter().all(|v| *v == 0.0), "{name}: Y_p has no friction");
            }
            for c in [layout.rotor_inertia(i), layout.viscous(i), layout.coulomb(i)] {
                assert!(y_beta.column(c).iter().all(|v| *v == 0.0), "{name}: Y_β has no drive columns");
            }
        }
    }
}

/// Along `q(t) = q₀ + q̇₀ t + ½ q̈₀ t²` the momentum balance `ṗ = τ − β − τ_f` holds, i.e.
/// `d/dt (Y_p π) = Y π − Y_β π − τ_f` (central differences), for a parameter set unrelated to the
/// file's: a check of `Y_β` that does not go through the Coriolis matrix.
#[test]
fn momentum_balance_holds_along_a_motion() {
    for (name, robot) in all_robots() {
        let (robot, _) = with_perturbed_inertia(&with_random_drives(&robot, 7), 11, 0.3);
        let pi = standard_parameters(&robot);
        let n = robot.dof();
        let mut reg = RegressorData::new(&robot);
        let mut rng = SplitMix64::new(41);
        for _ in 0..5 {
            let (q0, mut qd0, qdd) = random_state(&robot, &mut rng);
            for v in &mut qd0 {
                // Keep every joint moving through the difference interval (sign(q̇) constant).
                if v.abs() < 0.1 {
                    *v = 0.1_f64.copysign(*v);
                }
            }
            let at = |t: Real| -> (Vec<Real>, Vec<Real>) {
                let q = (0..n).map(|i| q0[i] + qd0[i] * t + 0.5 * qdd[i] * t * t).collect();
                let qd = (0..n).map(|i| qd0[i] + qdd[i] * t).collect();
                (q, qd)
            };
            let h = 1e-5;
            let mut p_at = |t: Real| {
                let (q, qd) = at(t);
                regressor::momentum_regressor(&robot, &mut reg, &q, &qd).unwrap() * &pi
            };
            let p_dot = (p_at(h) - p_at(-h)) / (2.0 * h);
            let tau = regressor::regressor(&robot, &mut reg, &q0, &qd0, &qdd).unwrap() * &pi;
            let mut model = regressor::beta_regressor(&robot, &mut reg, &q0, &qd0).unwrap() * &pi;
            for (i, j) in robot.joints().iter().enumerate() {
                model[i] += j.drive.viscous_friction * qd0[i] + j.drive.coulomb_friction * sign(qd0[i]);
            }
            let e = rel_err(&p_dot, &(&tau - &model));
            assert!(e < 1e-6, "{name}: d/dt(Y_p π) vs Y π − Y_β π − τ_f: {e:e}");
        }
    }
}

#[test]
fn sizes_are_checked_and_calls_do_not_allocate() {
    let robot = random_tree(7, 2, TreeOptions::default()).unwrap();
    let other = random_tree(6, 2, TreeOptions::default()).unwrap();
    let mut reg = RegressorData::new(&robot);
    let (q, qd, qdd) = random_state(&robot, &mut SplitMix64::new(1));
    let e = regressor::regressor(&robot, &mut reg, &q[..6], &qd, &qdd).unwrap_err();
    assert_eq!(e, DimensionError { input: "q", expected: 7, got: 6 });
    let e = regressor::residual_regressors(&robot, &mut reg, &q, &qd[1..]).unwrap_err();
    assert_eq!(e.input, "qd");
    let e = regressor::regressor(&other, &mut reg, &q[..6], &qd[..6], &qdd[..6]).unwrap_err();
    assert!(e.input.starts_with("data"), "{e:?}");
    let info = allocation_counter::measure(|| {
        for _ in 0..3 {
            regressor::regressor(&robot, &mut reg, &q, &qd, &qdd).unwrap();
            regressor::residual_regressors(&robot, &mut reg, &q, &qd).unwrap();
        }
    });
    assert_eq!(info.count_total, 0, "the regressors allocated");
}
