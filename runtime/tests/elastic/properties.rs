//! Structural properties of the elastic models (seed 000): `𝓜̇ = 𝓢 + 𝓢ᵀ` against a finite difference,
//! the coupling `N(q)` (ancestors only; constant and `I_m2 n_2` for a planar 2R arm), Spong = complete
//! with `N = 0`, and the RNEA route against the matrices, on random trees with prismatic joints,
//! fixed joints mid-chain and oblique axes.

use nalgebra::{DMatrix, DVector};
use resgen_runtime::Robot;
use resgen_runtime::algorithms::elastic::{self, ElasticData};
use resgen_runtime::model::elastic::{ElasticJoint, ElasticModel, ElasticRobot, RotorPlacement};
use resgen_runtime::model::{ChildOrder, JointKind, JointSpec, JointSpecKind, LinkSpec, RobotBuilder};
use resgen_runtime::rng::SplitMix64;
use resgen_runtime::sample_models::{TreeOptions, random_inertia, random_tree};
use resgen_runtime::spatial::{Transform, Vec3};

use super::elastic_robot;

/// Random parameters for every joint of `robot`; every third rotor placed off its joint.
pub fn random_elastic(robot: Robot, rng: &mut SplitMix64) -> ElasticRobot {
    let params: Vec<(String, ElasticJoint)> = robot
        .joints()
        .iter()
        .enumerate()
        .map(|(i, j)| {
            let mut p = ElasticJoint::new(rng.uniform(100.0, 5000.0));
            p.damping = rng.uniform(0.0, 5.0);
            p.gear_ratio = rng.uniform(-120.0, 120.0);
            p.rotor_inertia = rng.uniform(1e-5, 1e-3);
            p.rotor_transverse_inertia = rng.uniform(1e-5, 1e-3);
            p.rotor_mass = rng.uniform(0.0, 1.0);
            if i % 3 == 2 {
                p.rotor = Some(RotorPlacement {
                    link_x_rotor: Transform::new(
                        resgen_runtime::spatial::rot_axis(&rng.unit_vec3(), rng.uniform(-2.0, 2.0)),
                        rng.vec3(-0.1, 0.1),
                    ),
                    axis: rng.unit_vec3(),
                });
            }
            (j.name.clone(), p)
        })
        .collect();
    ElasticRobot::new(robot, &params, "<test>").expect("elastic robot")
}

fn state(n: usize, rng: &mut SplitMix64) -> [Vec<f64>; 6] {
    std::array::from_fn(|_| rng.vector(n, -1.5, 1.5))
}

fn max_abs(m: &DMatrix<f64>) -> f64 {
    m.iter().fold(0.0, |a, x| a.max(x.abs()))
}

fn robots() -> Vec<ElasticRobot> {
    let mut rng = SplitMix64::new(7);
    let mut out = vec![elastic_robot("panda"), elastic_robot("ur5")];
    for seed in 0..6 {
        let robot = random_tree(7, seed, TreeOptions::default()).expect("random tree");
        out.push(random_elastic(robot, &mut rng));
    }
    out
}

#[test]
fn mass_matrix_rate_is_s_plus_s_transpose() {
    let mut rng = SplitMix64::new(11);
    for robot in robots() {
        let n = robot.dof();
        let mut d = ElasticData::new(&robot);
        for model in [ElasticModel::Complete, ElasticModel::Spong] {
            for _ in 0..3 {
                let [q, qd, _, _, thd, _] = state(n, &mut rng);
                let h = 1e-6;
                let at = |s: f64, d: &mut ElasticData| {
                    let qs: Vec<f64> = q.iter().zip(&qd).map(|(a, b)| a + s * b).collect();
                    elastic::mass_matrix(&robot, model, d, &qs).unwrap().clone()
                };
                let mdot = (at(h, &mut d) - at(-h, &mut d)) / (2.0 * h);
                let s = elastic::coriolis_matrix(&robot, model, &mut d, &q, &qd, &thd).unwrap().clone();
                let err = max_abs(&(&mdot - (&s + s.transpose())));
                assert!(
                    err < 1e-6 * (1.0 + max_abs(&mdot)),
                    "{} {model:?}: Ṁ − (S + Sᵀ) = {err}",
                    robot.robot().name()
                );
            }
        }
    }
}

#[test]
fn coupling_is_on_ancestors_only_and_spong_is_complete_without_it() {
    let mut rng = SplitMix64::new(12);
    for robot in robots() {
        let n = robot.dof();
        let r = robot.robot();
        let mut d = ElasticData::new(&robot);
        let [q, qd, _, _, thd, _] = state(n, &mut rng);
        let full = elastic::mass_matrix(&robot, ElasticModel::Complete, &mut d, &q).unwrap().clone();
        let mut nonzero = 0;
        for j in 0..n {
            for i in 0..n {
                let x = full[(j, n + i)];
                // N_ji couples q_j and θ_i: only through the parent of joint i's angular velocity.
                let ancestor = r.parent(i).is_some_and(|p| r.is_ancestor_or_self(j, p));
                if !ancestor || !r.joints()[j].kind.is_rotational() {
                    assert_eq!(x, 0.0, "{}: N[{j}][{i}] = {x}", r.name());
                } else if x.abs() > 0.0 {
                    nonzero += 1;
                }
                if i != j {
                    assert_eq!(full[(n + i, n + j)], 0.0, "{}: M_m is diagonal", r.name());
                }
            }
        }
        assert!(nonzero > 0, "{}: no coupling at all", r.name());
        let spong = elastic::mass_matrix(&robot, ElasticModel::Spong, &mut d, &q).unwrap().clone();
        let mut without = full.clone();
        without.view_mut((0, n), (n, n)).fill(0.0);
        without.view_mut((n, 0), (n, n)).fill(0.0);
        assert!(max_abs(&(&spong - &without)) < 1e-12 * (1.0 + max_abs(&full)), "{}: Spong M", r.name());
        // S_qq of the complete model at θ̇ = 0 is the Christoffel matrix of M(q) alone.
        let zero = vec![0.0; n];
        let s_full = elastic::coriolis_matrix(&robot, ElasticModel::Complete, &mut d, &q, &qd, &zero).unwrap().clone();
        let s_spong = elastic::coriolis_matrix(&robot, ElasticModel::Spong, &mut d, &q, &qd, &thd).unwrap().clone();
        let qq = s_full.view((0, 0), (n, n)).clone_owned() - s_spong.view((0, 0), (n, n));
        assert!(max_abs(&qq) < 1e-11 * (1.0 + max_abs(&s_full)), "{}: S_qq", r.name());
        let rest = s_spong.columns(n, n).clone_owned();
        assert_eq!(max_abs(&rest) + max_abs(&s_spong.rows(n, n).clone_owned()), 0.0, "{}: Spong S", r.name());
    }
}

#[test]
fn inverse_dynamics_and_energy_agree_with_the_matrices() {
    let mut rng = SplitMix64::new(13);
    for robot in robots() {
        let n = robot.dof();
        let mut d = ElasticData::new(&robot);
        for model in [ElasticModel::Complete, ElasticModel::Spong] {
            let [q, qd, qdd, th, thd, thdd] = state(n, &mut rng);
            let m = elastic::mass_matrix(&robot, model, &mut d, &q).unwrap().clone();
            let s = elastic::coriolis_matrix(&robot, model, &mut d, &q, &qd, &thd).unwrap().clone();
            let g = elastic::gravity(&robot, &mut d, &q).unwrap().clone();
            let xd = DVector::from_iterator(2 * n, qd.iter().chain(&thd).copied());
            let xdd = DVector::from_iterator(2 * n, qdd.iter().chain(&thdd).copied());
            let mut want = &m * &xdd + &s * &xd + g;
            for i in 0..n {
                let p = &robot.joints()[i];
                let tau_j = p.stiffness * (th[i] - q[i]) + p.damping * (thd[i] - qd[i]);
                want[i] -= tau_j;
                want[n + i] += tau_j;
            }
            let tau = elastic::inverse_dynamics(&robot, model, &mut d, &q, &qd, &qdd, &th, &thd, &thdd).unwrap();
            let err = (tau - &want).amax();
            assert!(err < 1e-9 * (1.0 + want.amax()), "{} {model:?}: τ error {err}", robot.robot().name());
            let t = elastic::kinetic_energy(&robot, model, &mut d, &q, &qd, &thd).unwrap();
            let want_t = 0.5 * xd.dot(&(&m * &xd));
            assert!(
                (t - want_t).abs() < 1e-10 * (1.0 + want_t),
                "{} {model:?}: T {t} vs {want_t}",
                robot.robot().name()
            );
        }
    }
}

/// A planar arm of `n` revolute joints about z (seed 000's 2R example for `n = 2`).
fn planar(n: usize) -> ElasticRobot {
    let mut rng = SplitMix64::new(5);
    let mut b = RobotBuilder::new("planar", "<test>");
    b.order = ChildOrder::Declaration;
    b.link(LinkSpec::new("base", random_inertia(&mut rng)));
    let mut params = Vec::new();
    for i in 0..n {
        b.link(LinkSpec::new(format!("l{i}"), random_inertia(&mut rng)));
        let parent = if i == 0 { "base".to_string() } else { format!("l{}", i - 1) };
        let mut j =
            JointSpec::new(format!("j{i}"), JointSpecKind::Moving(JointKind::Revolute), parent, format!("l{i}"));
        j.origin = Transform::from_translation(Vec3::new(if i == 0 { 0.0 } else { 0.4 }, 0.0, 0.0));
        b.joint(j);
        let mut p = ElasticJoint::new(1000.0);
        p.gear_ratio = 100.0 + 10.0 * i as f64;
        p.rotor_inertia = 1e-4 * (i + 1) as f64;
        p.rotor_transverse_inertia = 3e-5;
        p.rotor_mass = 0.5;
        params.push((format!("j{i}"), p));
    }
    ElasticRobot::new(b.build().unwrap(), &params, "<test>").unwrap()
}

#[test]
fn planar_coupling_is_constant_and_is_the_seeds() {
    let mut rng = SplitMix64::new(14);
    for n in [2, 3] {
        let robot = planar(n);
        let mut d = ElasticData::new(&robot);
        for _ in 0..5 {
            let q = rng.vector(n, -3.0, 3.0);
            let m = elastic::mass_matrix(&robot, ElasticModel::Complete, &mut d, &q).unwrap();
            for j in 0..n {
                for i in 0..n {
                    let p = &robot.joints()[i];
                    // ω_ri = (q̇_0 + … + q̇_{i−1} + n_i θ̇_i) z: N_ji = n_i I_mi for every j < i.
                    let want = if j < i { p.gear_ratio * p.rotor_inertia } else { 0.0 };
                    assert!((m[(j, n + i)] - want).abs() < 1e-15, "n = {n}: N[{j}][{i}] = {} vs {want}", m[(j, n + i)]);
                }
                let mm = robot.motor_inertia(j);
                assert!((m[(n + j, n + j)] - mm).abs() < 1e-15 * mm, "M_m");
            }
        }
    }
}

#[test]
fn explicit_default_placement_is_the_default_through_a_fixed_joint() {
    // Joint j1's parent link "mid" is fixed to l0 at an offset: the placement is in mid's frame.
    let mut rng = SplitMix64::new(15);
    let mut b = RobotBuilder::new("fixed_mid", "<test>");
    b.order = ChildOrder::Declaration;
    for name in ["base", "l0", "mid", "l1"] {
        b.link(LinkSpec::new(name, random_inertia(&mut rng)));
    }
    let mut j0 = JointSpec::new("j0", JointSpecKind::Moving(JointKind::Revolute), "base", "l0");
    j0.axis = Vec3::new(0.0, 1.0, 0.0);
    let mut fixed = JointSpec::new("f", JointSpecKind::Fixed, "l0", "mid");
    fixed.origin = Transform::new(
        resgen_runtime::spatial::rot_axis(&Vec3::new(1.0, 2.0, 3.0).normalize(), 0.7),
        Vec3::new(0.1, 0.2, 0.3),
    );
    let mut j1 = JointSpec::new("j1", JointSpecKind::Moving(JointKind::Prismatic), "mid", "l1");
    j1.origin = Transform::new(resgen_runtime::spatial::rot_axis(&Vec3::x(), 0.4), Vec3::new(0.0, 0.5, 0.0));
    j1.axis = Vec3::new(1.0, 1.0, 0.0).normalize();
    let origin = j1.origin;
    let axis = j1.axis;
    b.joint(j0);
    b.joint(fixed);
    b.joint(j1);
    let robot = b.build().unwrap();
    let mut p = ElasticJoint::new(500.0);
    p.gear_ratio = 30.0;
    p.rotor_inertia = 2e-4;
    p.rotor_transverse_inertia = 1e-4;
    p.rotor_mass = 0.7;
    let default = ElasticRobot::new(robot.clone(), &[("j0".into(), p), ("j1".into(), p)], "<test>").unwrap();
    let mut placed = p;
    placed.rotor = Some(RotorPlacement { link_x_rotor: origin, axis });
    let explicit = ElasticRobot::new(robot, &[("j0".into(), p), ("j1".into(), placed)], "<test>").unwrap();
    let (mut d1, mut d2) = (ElasticData::new(&default), ElasticData::new(&explicit));
    let q = [0.3, -0.2];
    let a = elastic::mass_matrix(&default, ElasticModel::Complete, &mut d1, &q).unwrap();
    let b = elastic::mass_matrix(&explicit, ElasticModel::Complete, &mut d2, &q).unwrap();
    assert!(max_abs(&(a - b)) < 1e-14, "{a}\n{b}");
    // The prismatic joint's rotor spins about its direction of motion: coupling with j0 only
    // through the angular velocity of j1's parent.
    assert!(a[(0, 3)].abs() > 0.0);
}

#[test]
fn the_coriolis_vector_is_s_times_the_velocities() {
    let mut rng = SplitMix64::new(16);
    for robot in robots() {
        let n = robot.dof();
        let mut d = ElasticData::new(&robot);
        for model in [ElasticModel::Complete, ElasticModel::Spong] {
            let [q, qd, _, _, thd, _] = state(n, &mut rng);
            let s = elastic::coriolis_matrix(&robot, model, &mut d, &q, &qd, &thd).unwrap().clone();
            let xd = DVector::from_iterator(2 * n, qd.iter().chain(&thd).copied());
            let want = &s * &xd;
            let c = elastic::coriolis_vector(&robot, model, &mut d, &q, &qd, &thd).unwrap();
            let err = (c - &want).amax();
            assert!(err < 1e-9 * (1.0 + want.amax()), "{} {model:?}: |c − S ẋ| = {err}", robot.robot().name());
        }
    }
}
