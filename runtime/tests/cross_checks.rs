//! Internal consistency of the numeric runtime on random states (fixed seeds), on every robot in
//! `robots/` and on random trees with prismatic and continuous joints, oblique axes and fixed joints
//! mid-chain. Each test checks one algorithm against an independent computation or an identity
//! (after Pinocchio's `unittest/crba.cpp`, `unittest/rnea.cpp`).

use nalgebra::{DMatrix, DVector};
use resgen_runtime::Robot;
use resgen_runtime::algorithms::{Data, coriolis, crba, energy, fk, jacobian, rnea};
use resgen_runtime::parse::{LoadOptions, load};
use resgen_runtime::rng::SplitMix64;
use resgen_runtime::sample_models::{TreeOptions, random_state, random_tree};
use resgen_runtime::spatial::{Force, Vec3};

const STATES: usize = 12;

fn robot_file(name: &str) -> String {
    format!("{}/../robots/{name}", env!("CARGO_MANIFEST_DIR"))
}

/// Every robot shipped in `robots/` that loads, plus random trees.
fn robots() -> Vec<Robot> {
    let mut out = Vec::new();
    let files: [(&str, &[(&str, f64)]); 5] = [
        ("yumi_left.toml", &[]),
        ("puma560.toml", &[]),
        ("panda.urdf", &[("panda_finger_joint1", 0.0), ("panda_finger_joint2", 0.0)]),
        ("ur5.urdf", &[]),
        ("double_pendulum.urdf", &[]),
    ];
    for (file, locks) in files {
        let options = LoadOptions { locks: locks.iter().map(|(n, v)| (n.to_string(), *v)).collect(), params: vec![] };
        out.push(load(robot_file(file), &options).unwrap_or_else(|e| panic!("{file}: {e}")));
    }
    // Unlocked Panda: the fingers are prismatic joints on a branch (a tree).
    out.push(load(robot_file("panda.urdf"), &LoadOptions::default()).expect("panda"));
    for (n, seed) in [(1, 1), (3, 2), (6, 3), (9, 4), (14, 5)] {
        out.push(random_tree(n, seed, TreeOptions::default()).expect("random tree"));
    }
    out.push(
        random_tree(8, 6, TreeOptions { oblique_axes: false, chain: 1.0, ..TreeOptions::default() }).expect("chain"),
    );
    out
}

fn max_abs(m: &DMatrix<f64>) -> f64 {
    m.iter().fold(0.0f64, |a, v| a.max(v.abs()))
}

fn scale_of(m: &DMatrix<f64>) -> f64 {
    max_abs(m).max(1.0)
}

fn for_each_state(mut f: impl FnMut(&Robot, &mut Data, &[f64], &[f64], &[f64])) {
    for robot in robots() {
        let mut data = Data::new(&robot);
        let mut rng = SplitMix64::new(0xC0FFEE ^ robot.dof() as u64);
        for _ in 0..STATES {
            let (q, qd, qdd) = random_state(&robot, &mut rng);
            f(&robot, &mut data, &q, &qd, &qdd);
        }
    }
}

#[test]
fn mass_matrix_is_symmetric_positive_definite() {
    for_each_state(|robot, data, q, _, _| {
        let m = crba::mass_matrix(robot, data, q).unwrap().clone();
        assert!(max_abs(&(&m - m.transpose())) < 1e-12 * scale_of(&m), "{}: M not symmetric", robot.name());
        let eig = m.clone().symmetric_eigenvalues();
        assert!(eig.min() > 0.0, "{}: M not positive definite, eigenvalues {eig}", robot.name());
    });
}

#[test]
fn crba_columns_equal_rnea_with_unit_accelerations() {
    for_each_state(|robot, data, q, _, _| {
        let n = robot.dof();
        let m = crba::mass_matrix(robot, data, q).unwrap().clone();
        let zero = vec![0.0; n];
        let bias = rnea::rnea(robot, data, q, &zero, &zero).unwrap().clone();
        for i in 0..n {
            let mut e = zero.clone();
            e[i] = 1.0;
            let col = rnea::rnea(robot, data, q, &zero, &e).unwrap() - &bias;
            let err = (col - m.column(i)).amax();
            assert!(err < 1e-11 * scale_of(&m), "{}: column {i} differs by {err:e}", robot.name());
        }
    });
}

#[test]
fn coriolis_times_qd_equals_rnea_bias_minus_gravity() {
    for_each_state(|robot, data, q, qd, _| {
        let c = coriolis::coriolis_matrix(robot, data, q, qd).unwrap().clone() * DVector::from_column_slice(qd);
        let g = rnea::gravity(robot, data, q).unwrap().clone();
        let nle = rnea::nonlinear_effects(robot, data, q, qd).unwrap().clone();
        let err = (&c - (nle - g)).amax();
        assert!(err < 1e-10 * c.amax().max(1.0), "{}: C q̇ off by {err:e}", robot.name());
    });
}

#[test]
fn mass_matrix_rate_equals_coriolis_plus_transpose() {
    let h = 1e-6;
    for_each_state(|robot, data, q, qd, _| {
        let plus: Vec<f64> = q.iter().zip(qd).map(|(a, b)| a + h * b).collect();
        let minus: Vec<f64> = q.iter().zip(qd).map(|(a, b)| a - h * b).collect();
        let mp = crba::mass_matrix(robot, data, &plus).unwrap().clone();
        let mm = crba::mass_matrix(robot, data, &minus).unwrap().clone();
        let mdot = (mp - mm) / (2.0 * h);
        let c = coriolis::coriolis_matrix(robot, data, q, qd).unwrap().clone();
        let err = max_abs(&(&mdot - (&c + c.transpose())));
        assert!(err < 1e-6 * scale_of(&mdot), "{}: Ṁ − (C + Cᵀ) = {err:e}", robot.name());
        // Ṁ − 2C is skew-symmetric: xᵀ(Ṁ − 2C)x = 0 for any x.
        let n = robot.dof();
        let x = DVector::from_fn(n, |i, _| (i as f64 * 0.7).sin() + 0.3);
        let s = (x.transpose() * (&mdot - &c * 2.0) * &x)[0];
        assert!(s.abs() < 1e-6 * scale_of(&mdot) * x.norm_squared(), "{}: xᵀ(Ṁ − 2C)x = {s:e}", robot.name());
    });
}

#[test]
fn gravity_is_the_gradient_of_potential_energy() {
    let h = 1e-6;
    for_each_state(|robot, data, q, _, _| {
        let g = rnea::gravity(robot, data, q).unwrap().clone();
        for i in 0..robot.dof() {
            let mut qp = q.to_vec();
            let mut qm = q.to_vec();
            qp[i] += h;
            qm[i] -= h;
            let du = (energy::potential_energy(robot, data, &qp).unwrap()
                - energy::potential_energy(robot, data, &qm).unwrap())
                / (2.0 * h);
            assert!(
                (du - g[i]).abs() < 1e-6 * g.amax().max(1.0),
                "{}: g[{i}] = {} but ∂U/∂q = {du}",
                robot.name(),
                g[i]
            );
        }
    });
}

#[test]
fn kinetic_energy_is_the_mass_matrix_quadratic_form() {
    for_each_state(|robot, data, q, qd, _| {
        let m = crba::mass_matrix(robot, data, q).unwrap().clone();
        let v = DVector::from_column_slice(qd);
        let t = 0.5 * (v.transpose() * m * &v)[0];
        let t2 = energy::kinetic_energy(robot, data, q, qd).unwrap();
        assert!((t - t2).abs() < 1e-11 * t.abs().max(1.0), "{}: T = {t2} vs ½q̇ᵀMq̇ = {t}", robot.name());
    });
}

#[test]
fn jacobian_times_qd_is_the_frame_velocity() {
    let h = 1e-6;
    for_each_state(|robot, data, q, qd, _| {
        let plus: Vec<f64> = q.iter().zip(qd).map(|(a, b)| a + h * b).collect();
        let minus: Vec<f64> = q.iter().zip(qd).map(|(a, b)| a - h * b).collect();
        for k in 0..robot.frames().len() {
            fk::forward_kinematics(robot, data, &plus).unwrap();
            let xp = fk::frame_pose(robot, data, k);
            fk::forward_kinematics(robot, data, &minus).unwrap();
            let xm = fk::frame_pose(robot, data, k);
            let v = (xp.trans - xm.trans) / (2.0 * h);
            let dr = xp.rot * xm.rot.transpose();
            let w = Vec3::new(dr[(2, 1)] - dr[(1, 2)], dr[(0, 2)] - dr[(2, 0)], dr[(1, 0)] - dr[(0, 1)]) / (4.0 * h);
            fk::forward_kinematics(robot, data, q).unwrap();
            let jv = jacobian::frame_jacobian(robot, data, k) * DVector::from_column_slice(qd);
            let err = (Vec3::new(jv[0], jv[1], jv[2]) - v).amax().max((Vec3::new(jv[3], jv[4], jv[5]) - w).amax());
            assert!(
                err < 1e-6 * jv.amax().max(1.0),
                "{} frame {}: J q̇ off by {err:e}",
                robot.name(),
                robot.frames()[k].name
            );
        }
    });
}

#[test]
fn external_wrench_enters_as_minus_point_jacobian_transpose() {
    for_each_state(|robot, data, q, qd, qdd| {
        let n = robot.dof();
        let tau = rnea::rnea(robot, data, q, qd, qdd).unwrap().clone();
        // A force on the last body at an off-origin point, and a pure moment on body 0.
        let b = n - 1;
        fk::forward_kinematics(robot, data, q).unwrap();
        let p = data.world_x_body[b].transform_point(&Vec3::new(0.05, -0.02, 0.1));
        let f = Vec3::new(3.0, -1.0, 2.0);
        let moment = Vec3::new(0.2, 0.1, -0.3);
        let mut jp = DMatrix::zeros(6, n);
        jacobian::point_jacobian_world(robot, data, Some(b), &p, &mut jp).unwrap();
        let mut j0 = DMatrix::zeros(6, n);
        jacobian::point_jacobian_world(robot, data, Some(0), &Vec3::zeros(), &mut j0).unwrap();
        let mut fext = vec![Force::zero(); n];
        fext[b] += rnea::force_at_world_point(&f, &p);
        fext[0] += Force::new(moment, Vec3::zeros());
        let with = rnea::rnea_with_external(robot, data, q, qd, qdd, &fext).unwrap().clone();
        let wrench_b = DVector::from_column_slice(&[f.x, f.y, f.z, 0.0, 0.0, 0.0]);
        let wrench_0 = DVector::from_column_slice(&[0.0, 0.0, 0.0, moment.x, moment.y, moment.z]);
        let expected = &tau - jp.transpose() * wrench_b - j0.transpose() * wrench_0;
        let err = (with - &expected).amax();
        assert!(err < 1e-10 * expected.amax().max(1.0), "{}: τ_ext off by {err:e}", robot.name());
    });
}

/// Forward dynamics by solving `M q̈ = τ − C q̇ − g` (Cholesky), for the energy test.
fn qdd_of(robot: &Robot, data: &mut Data, q: &[f64], qd: &[f64], tau: &DVector<f64>) -> Vec<f64> {
    let m = crba::mass_matrix(robot, data, q).unwrap().clone();
    let nle = rnea::nonlinear_effects(robot, data, q, qd).unwrap().clone();
    let chol = m.cholesky().expect("M positive definite");
    chol.solve(&(tau - nle)).iter().copied().collect()
}

#[test]
fn energy_balance_along_a_simulated_trajectory() {
    // d(T + U)/dt = q̇ᵀτ: integrate the state and the injected work together with RK4.
    for robot in robots() {
        let n = robot.dof();
        let mut data = Data::new(&robot);
        let mut rng = SplitMix64::new(42);
        let (mut q, mut qd, _) = random_state(&robot, &mut rng);
        for v in &mut qd {
            *v *= 0.5;
        }
        // Torques scaled by the joint inertia keep accelerations moderate on light links.
        let m0 = crba::mass_matrix(&robot, &mut data, &q).unwrap().clone();
        let amp: Vec<f64> = (0..n).map(|i| rng.uniform(-2.0, 2.0) * m0[(i, i)]).collect();
        let torque = |t: f64| DVector::from_fn(n, |i, _| amp[i] * (3.0 * t + i as f64).sin());
        let energy = |data: &mut Data, q: &[f64], qd: &[f64]| {
            energy::kinetic_energy(&robot, data, q, qd).unwrap() + energy::potential_energy(&robot, data, q).unwrap()
        };
        let e0 = energy(&mut data, &q, &qd);
        let mut work = 0.0;
        let dt = 5e-4;
        let mut t = 0.0;
        let deriv = |data: &mut Data, t: f64, q: &[f64], qd: &[f64]| {
            let tau = torque(t);
            let qdd = qdd_of(&robot, data, q, qd, &tau);
            let power: f64 = qd.iter().zip(tau.iter()).map(|(a, b)| a * b).sum();
            (qd.to_vec(), qdd, power)
        };
        for _ in 0..600 {
            let add = |x: &[f64], k: &[f64], s: f64| x.iter().zip(k).map(|(a, b)| a + s * b).collect::<Vec<_>>();
            let (k1q, k1v, p1) = deriv(&mut data, t, &q, &qd);
            let (k2q, k2v, p2) = deriv(&mut data, t + dt / 2.0, &add(&q, &k1q, dt / 2.0), &add(&qd, &k1v, dt / 2.0));
            let (k3q, k3v, p3) = deriv(&mut data, t + dt / 2.0, &add(&q, &k2q, dt / 2.0), &add(&qd, &k2v, dt / 2.0));
            let (k4q, k4v, p4) = deriv(&mut data, t + dt, &add(&q, &k3q, dt), &add(&qd, &k3v, dt));
            for i in 0..n {
                q[i] += dt / 6.0 * (k1q[i] + 2.0 * k2q[i] + 2.0 * k3q[i] + k4q[i]);
                qd[i] += dt / 6.0 * (k1v[i] + 2.0 * k2v[i] + 2.0 * k3v[i] + k4v[i]);
            }
            work += dt / 6.0 * (p1 + 2.0 * p2 + 2.0 * p3 + p4);
            t += dt;
        }
        let e1 = energy(&mut data, &q, &qd);
        let err = (e1 - e0 - work).abs();
        eprintln!("{}: ΔE = {:.6} J, work = {:.6} J, err {err:.1e}", robot.name(), e1 - e0, work);
        assert!(
            err < 1e-7 * (e0.abs() + work.abs()).max(1.0),
            "{}: ΔE = {} but work = {work} (err {err:e})",
            robot.name(),
            e1 - e0
        );
    }
}
