//! Both build-time generated modules agree with the numeric runtime ([`RuntimeDynamics`]) on 200
//! random states through the [`Dynamics`] trait (M, S, S q̇, Sᵀq̇, g, β, τ, the fused residual
//! terms, energies, body poses, point Jacobians), and through their own fixed-size API for frame
//! poses and frame Jacobians, to 1e-10 relative to the largest entry of each quantity.

use std::path::PathBuf;

use nalgebra::{DMatrix, DVector};
use resgen_example_build_rs::{double_pendulum, hostile};
use resgen_runtime::algorithms::{Data, fk, jacobian};
use resgen_runtime::parse::{LoadOptions, load};
use resgen_runtime::rng::SplitMix64;
use resgen_runtime::sample_models::random_state;
use resgen_runtime::spatial::Vec3;
use resgen_runtime::{Dynamics, Robot, RuntimeDynamics};

const STATES: usize = 200;
const TOLERANCE: f64 = 1e-10;

/// Loads a robot file given relative to this package's directory.
fn robot(path: &str) -> Robot {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(path);
    load(&path, &LoadOptions::default()).unwrap_or_else(|e| panic!("{e}"))
}

/// Asserts `a ≈ b` entrywise to [`TOLERANCE`] relative to `max |b|` (floored at 1e-12 so an
/// all-zero quantity is compared absolutely); returns the worst relative error.
fn close(what: &str, a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len(), "{what}: lengths");
    let scale = b.iter().fold(1e-12f64, |m, x| m.max(x.abs()));
    let mut worst = 0.0f64;
    for (i, (x, y)) in a.iter().zip(b).enumerate() {
        assert!(x.is_finite(), "{what}[{i}]: generated value {x} is not finite");
        let e = (x - y).abs() / scale;
        assert!(e <= TOLERANCE, "{what}[{i}]: generated {x} vs runtime {y} (relative error {e:e})");
        worst = worst.max(e);
    }
    worst
}

/// A 4×4 homogeneous transform, row by row.
type Rows = [[f64; 4]; 4];

/// Frame functions of a generated module, which the trait does not cover.
struct Frames {
    pose: fn(usize, &[f64]) -> Option<Rows>,
    jacobian: fn(usize, &[f64]) -> Option<Vec<f64>>,
}

macro_rules! frames {
    ($m:ident) => {
        Frames {
            pose: |f, q| {
                let q: &[f64; $m::DOF] = q.try_into().ok()?;
                $m::frame_pose(f, q).map(|m| std::array::from_fn(|i| std::array::from_fn(|j| m[(i, j)])))
            },
            jacobian: |f, q| {
                let q: &[f64; $m::DOF] = q.try_into().ok()?;
                $m::frame_jacobian(f, q).map(|m| m.as_slice().to_vec())
            },
        }
    };
}

/// Compares `generated` with the runtime on [`STATES`] random states of `robot`.
fn check(name: &str, robot: Robot, generated: &mut dyn Dynamics, frames: Frames) {
    let n = robot.dof();
    assert_eq!(generated.dof(), n, "{name}: dof");
    let mut rt = RuntimeDynamics::new(robot.clone());
    let mut data = Data::new(&robot);
    let mut rng = SplitMix64::new(0xB11D_5EED ^ n as u64);
    let (mut a, mut b) = (DMatrix::zeros(n, n), DMatrix::zeros(n, n));
    let (mut u, mut v, mut w, mut x) = (DVector::zeros(n), DVector::zeros(n), DVector::zeros(n), DVector::zeros(n));
    let (mut ja, mut jb) = (DMatrix::zeros(6, n), DMatrix::zeros(6, n));
    type VectorFn = fn(
        &mut dyn Dynamics,
        &[f64],
        &[f64],
        &mut DVector<f64>,
    ) -> Result<(), resgen_runtime::algorithms::DimensionError>;
    let vector_fns: [(&str, VectorFn); 4] = [
        ("S q̇", |d, q, qd, o| d.coriolis_vector(q, qd, o)),
        ("Sᵀq̇", |d, q, qd, o| d.coriolis_transpose_qd(q, qd, o)),
        ("β", |d, q, qd, o| d.beta(q, qd, o)),
        ("g", |d, q, _, o| d.gravity(q, o)),
    ];
    let mut worst = 0.0f64;
    for _ in 0..STATES {
        let (q, qd, qdd) = random_state(&robot, &mut rng);
        generated.mass_matrix(&q, &mut a).unwrap();
        rt.mass_matrix(&q, &mut b).unwrap();
        worst = worst.max(close(&format!("{name} M"), a.as_slice(), b.as_slice()));
        generated.coriolis_matrix(&q, &qd, &mut a).unwrap();
        rt.coriolis_matrix(&q, &qd, &mut b).unwrap();
        worst = worst.max(close(&format!("{name} S"), a.as_slice(), b.as_slice()));
        for (what, f) in vector_fns {
            f(generated, &q, &qd, &mut u).unwrap();
            f(&mut rt, &q, &qd, &mut v).unwrap();
            worst = worst.max(close(&format!("{name} {what}"), u.as_slice(), v.as_slice()));
        }
        generated.inverse_dynamics(&q, &qd, &qdd, &mut u).unwrap();
        rt.inverse_dynamics(&q, &qd, &qdd, &mut v).unwrap();
        worst = worst.max(close(&format!("{name} τ"), u.as_slice(), v.as_slice()));
        let t1 = generated.residual_terms(&q, &qd, &mut u, &mut w).unwrap();
        let t2 = rt.residual_terms(&q, &qd, &mut v, &mut x).unwrap();
        worst = worst.max(close(&format!("{name} residual_terms p"), u.as_slice(), v.as_slice()));
        worst = worst.max(close(&format!("{name} residual_terms β"), w.as_slice(), x.as_slice()));
        worst = worst.max(close(&format!("{name} residual_terms T"), &[t1], &[t2]));
        let e = [generated.kinetic_energy(&q, &qd).unwrap(), generated.potential_energy(&q).unwrap()];
        let f = [rt.kinetic_energy(&q, &qd).unwrap(), rt.potential_energy(&q).unwrap()];
        worst = worst.max(close(&format!("{name} kinetic energy"), &e[..1], &f[..1]));
        worst = worst.max(close(&format!("{name} potential energy"), &e[1..], &f[1..]));
        let p = Vec3::new(rng.uniform(-0.2, 0.2), rng.uniform(-0.2, 0.2), rng.uniform(-0.2, 0.2));
        for body in 0..n {
            generated.point_jacobian(body, &p, &q, &mut ja).unwrap();
            rt.point_jacobian(body, &p, &q, &mut jb).unwrap();
            worst = worst.max(close(&format!("{name} point Jacobian {body}"), ja.as_slice(), jb.as_slice()));
            let (x1, x2) = (generated.body_pose(body, &q).unwrap(), rt.body_pose(body, &q).unwrap());
            let (h1, h2) = (x1.to_homogeneous_rows(), x2.to_homogeneous_rows());
            worst = worst.max(close(&format!("{name} body pose {body}"), h1.as_flattened(), h2.as_flattened()));
        }
        fk::forward_kinematics(&robot, &mut data, &q).unwrap();
        for k in 0..robot.frames().len() {
            let want = fk::frame_pose(&robot, &data, k).to_homogeneous_rows();
            let got = (frames.pose)(k, &q).expect("frame in range");
            worst = worst.max(close(&format!("{name} frame pose {k}"), got.as_flattened(), want.as_flattened()));
            let want = jacobian::frame_jacobian(&robot, &mut data, k).clone();
            let got = (frames.jacobian)(k, &q).expect("frame in range");
            worst = worst.max(close(&format!("{name} frame Jacobian {k}"), &got, want.as_slice()));
        }
        assert!((frames.pose)(robot.frames().len(), &q).is_none(), "{name}: frame index out of range");
        assert!(generated.body_pose(n, &q).is_err(), "{name}: body index out of range");
    }
    eprintln!("{name}: max relative error generated vs runtime over {STATES} states: {worst:.2e}");
}

#[test]
fn double_pendulum_agrees_with_the_runtime() {
    let robot = robot("../../robots/double_pendulum.urdf");
    check("double_pendulum", robot, &mut double_pendulum::Model, frames!(double_pendulum));
}

#[test]
fn hostile_agrees_with_the_runtime() {
    let robot = robot("robots/hostile.urdf");
    check("hostile", robot, &mut hostile::Model, frames!(hostile));
}

/// The hostile robot exercises what it is meant to: every joint kind, a fixed joint mid-chain
/// (a frame on a body that is not the body's own link), a branch, an oblique axis.
#[test]
fn hostile_robot_has_the_intended_structure() {
    let robot = robot("robots/hostile.urdf");
    assert_eq!(robot.dof(), 5);
    let kinds: Vec<&str> = robot.joints().iter().map(|j| j.kind.name()).collect();
    for kind in ["revolute", "prismatic", "continuous"] {
        assert!(kinds.contains(&kind), "no {kind} joint in {kinds:?}");
    }
    assert_eq!(hostile::JOINT_KINDS.to_vec(), kinds);
    assert!(robot.frames().len() > robot.dof() + 1, "fixed joints merge links into frames");
    let parents: Vec<Option<usize>> = robot.joints().iter().map(|j| j.parent).collect();
    assert_eq!(hostile::PARENTS.to_vec(), parents);
    let mut children = [0usize; 5];
    for p in parents.iter().flatten() {
        children[*p] += 1;
    }
    assert!(children.iter().any(|&c| c > 1), "a branch");
    // `r#type` hangs on body `Self` by a fixed joint, and joint `gen` moves a body below it.
    let merged = hostile::FRAME_BODIES[hostile::frames::R_TYPE].expect("on a body");
    assert_eq!(hostile::BODY_NAMES[merged], "Self");
    assert_eq!(parents[hostile::joints::GEN], Some(merged), "a fixed joint mid-chain");
    let oblique = robot.joints().iter().filter(|j| j.axis.iter().filter(|c| c.abs() > 1e-9).count() > 1).count();
    assert!(oblique >= 2, "oblique axes");
}
