//! Every generated function of every checked-in crate (of the closed-loop SR400, those of its
//! spanning tree) against the numeric runtime on 200 random states per robot (≤ 1e-10 relative),
//! and `Ṁ − 2S` skew-symmetric to round-off.

use nalgebra::{DMatrix, DVector};
use resgen_runtime::algorithms::{Data, fk, jacobian};
use resgen_runtime::parse::{LoadOptions, load, load_closed_loop};
use resgen_runtime::rng::SplitMix64;
use resgen_runtime::sample_models::random_state;
use resgen_runtime::spatial::Vec3;
use resgen_runtime::{Dynamics, Robot, RuntimeDynamics};
use resgen_tests::{GENERATED, robot_path};

const STATES: usize = 200;

/// The robot of a checked-in crate (of a closed-loop robot, its spanning tree).
fn robot(dir: &str) -> Robot {
    let g = GENERATED.iter().find(|g| g.dir == dir).expect("known crate");
    let options = LoadOptions { locks: g.lock_list(), params: vec![] };
    if g.closed_loop {
        return load_closed_loop(robot_path(g.file), &options).expect("robot").tree().clone();
    }
    load(robot_path(g.file), &options).expect("robot")
}

fn close(what: &str, a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len(), "{what}: lengths");
    let scale = b.iter().fold(1.0f64, |m, x| m.max(x.abs()));
    let mut worst = 0.0f64;
    for (x, y) in a.iter().zip(b) {
        let e = (x - y).abs() / scale;
        assert!(e <= 1e-10, "{what}: generated {x} vs runtime {y} (relative error {e:e})");
        worst = worst.max(e);
    }
    worst
}

/// A frame's world pose as a 4×4 array, or `None` for a frame index out of range.
type FramePose = fn(usize, &[f64]) -> Option<[[f64; 4]; 4]>;

/// Per-robot functions the trait does not cover (frames, raw fixed-size API).
struct Extra {
    frame_pose: FramePose,
    frame_jacobian: fn(usize, &[f64]) -> Option<Vec<f64>>,
    coriolis_matrix: fn(&[f64], &[f64]) -> Vec<f64>,
    mass_matrix: fn(&[f64]) -> Vec<f64>,
}

macro_rules! extra {
    ($k:ident) => {
        Extra {
            frame_pose: |f, q| {
                let q: &[f64; $k::DOF] = q.try_into().ok()?;
                $k::frame_pose(f, q).map(|m| {
                    let mut r = [[0.0; 4]; 4];
                    for i in 0..4 {
                        for j in 0..4 {
                            r[i][j] = m[(i, j)];
                        }
                    }
                    r
                })
            },
            frame_jacobian: |f, q| {
                let q: &[f64; $k::DOF] = q.try_into().ok()?;
                $k::frame_jacobian(f, q).map(|m| m.as_slice().to_vec())
            },
            coriolis_matrix: |q, qd| {
                let (q, qd): (&[f64; $k::DOF], &[f64; $k::DOF]) = (q.try_into().unwrap(), qd.try_into().unwrap());
                $k::coriolis_matrix(q, qd).as_slice().to_vec()
            },
            mass_matrix: |q| {
                let q: &[f64; $k::DOF] = q.try_into().unwrap();
                $k::mass_matrix(q).as_slice().to_vec()
            },
        }
    };
}

fn check(dir: &str, generated: &mut dyn Dynamics, extra: Extra) {
    let robot = robot(dir);
    let n = robot.dof();
    assert_eq!(generated.dof(), n);
    let mut rt = RuntimeDynamics::new(robot.clone());
    let mut data = Data::new(&robot);
    let mut rng = SplitMix64::new(0x5EED ^ n as u64);
    let (mut a, mut b) = (DMatrix::zeros(n, n), DMatrix::zeros(n, n));
    let (mut u, mut v, mut w, mut x) = (DVector::zeros(n), DVector::zeros(n), DVector::zeros(n), DVector::zeros(n));
    let (mut ja, mut jb) = (DMatrix::zeros(6, n), DMatrix::zeros(6, n));
    let mut worst = 0.0f64;
    for _ in 0..STATES {
        let (q, qd, qdd) = random_state(&robot, &mut rng);
        generated.mass_matrix(&q, &mut a).unwrap();
        rt.mass_matrix(&q, &mut b).unwrap();
        worst = worst.max(close(&format!("{dir} M"), a.as_slice(), b.as_slice()));
        generated.coriolis_matrix(&q, &qd, &mut a).unwrap();
        rt.coriolis_matrix(&q, &qd, &mut b).unwrap();
        worst = worst.max(close(&format!("{dir} S"), a.as_slice(), b.as_slice()));
        for (name, f) in [
            (
                "S q̇",
                (|d: &mut dyn Dynamics, q: &[f64], qd: &[f64], o: &mut DVector<f64>| d.coriolis_vector(q, qd, o))
                    as fn(&mut dyn Dynamics, &[f64], &[f64], &mut DVector<f64>) -> _,
            ),
            ("Sᵀq̇", |d, q, qd, o| d.coriolis_transpose_qd(q, qd, o)),
            ("β", |d, q, qd, o| d.beta(q, qd, o)),
            ("g", |d, q, _, o| d.gravity(q, o)),
        ] {
            f(generated, &q, &qd, &mut u).unwrap();
            f(&mut rt, &q, &qd, &mut v).unwrap();
            worst = worst.max(close(&format!("{dir} {name}"), u.as_slice(), v.as_slice()));
        }
        generated.inverse_dynamics(&q, &qd, &qdd, &mut u).unwrap();
        rt.inverse_dynamics(&q, &qd, &qdd, &mut v).unwrap();
        worst = worst.max(close(&format!("{dir} τ"), u.as_slice(), v.as_slice()));
        let t1 = generated.residual_terms(&q, &qd, &mut u, &mut w).unwrap();
        let t2 = rt.residual_terms(&q, &qd, &mut v, &mut x).unwrap();
        worst = worst.max(close(&format!("{dir} fused p"), u.as_slice(), v.as_slice()));
        worst = worst.max(close(&format!("{dir} fused β"), w.as_slice(), x.as_slice()));
        worst = worst.max(close(&format!("{dir} fused T"), &[t1], &[t2]));
        let e = [generated.kinetic_energy(&q, &qd).unwrap(), generated.potential_energy(&q).unwrap()];
        let f = [rt.kinetic_energy(&q, &qd).unwrap(), rt.potential_energy(&q).unwrap()];
        worst = worst.max(close(&format!("{dir} energies"), &e, &f));
        let p = Vec3::new(rng.uniform(-0.1, 0.1), rng.uniform(-0.1, 0.1), rng.uniform(-0.1, 0.1));
        for body in 0..n {
            generated.point_jacobian(body, &p, &q, &mut ja).unwrap();
            rt.point_jacobian(body, &p, &q, &mut jb).unwrap();
            worst = worst.max(close(&format!("{dir} point Jacobian {body}"), ja.as_slice(), jb.as_slice()));
            let (x1, x2) = (generated.body_pose(body, &q).unwrap(), rt.body_pose(body, &q).unwrap());
            let (h1, h2) = (x1.to_homogeneous_rows(), x2.to_homogeneous_rows());
            worst = worst.max(close(&format!("{dir} body pose {body}"), h1.as_flattened(), h2.as_flattened()));
        }
        fk::forward_kinematics(&robot, &mut data, &q).unwrap();
        for k in 0..robot.frames().len() {
            let want = fk::frame_pose(&robot, &data, k).to_homogeneous_rows();
            let got = (extra.frame_pose)(k, &q).expect("frame");
            worst = worst.max(close(&format!("{dir} frame pose {k}"), got.as_flattened(), want.as_flattened()));
            let j = jacobian::frame_jacobian(&robot, &mut data, k).clone();
            let got = (extra.frame_jacobian)(k, &q).expect("frame");
            worst = worst.max(close(&format!("{dir} frame Jacobian {k}"), &got, j.as_slice()));
        }
        assert!((extra.frame_pose)(robot.frames().len(), &q).is_none());
        // Ṁ − 2S is skew-symmetric: Ṁ by central differences along q̇.
        let h = 1e-6;
        let qp: Vec<f64> = q.iter().zip(&qd).map(|(a, b)| a + h * b).collect();
        let qm: Vec<f64> = q.iter().zip(&qd).map(|(a, b)| a - h * b).collect();
        let mdot: Vec<f64> =
            (extra.mass_matrix)(&qp).iter().zip((extra.mass_matrix)(&qm)).map(|(a, b)| (a - b) / (2.0 * h)).collect();
        let s = (extra.coriolis_matrix)(&q, &qd);
        let k = DMatrix::from_fn(n, n, |i, j| mdot[i + j * n] - 2.0 * s[i + j * n]);
        let scale = mdot.iter().fold(1.0f64, |m, x| m.max(x.abs()));
        assert!((&k + k.transpose()).amax() < 1e-6 * scale, "{dir}: Ṁ − 2S not skew-symmetric");
    }
    eprintln!("{dir}: max relative error generated vs runtime over {STATES} states: {worst:.2e}");
}

#[test]
fn panda() {
    check("panda", &mut resgen_panda::Model, extra!(resgen_panda));
}

#[test]
fn ur5() {
    check("ur5", &mut resgen_ur5::Model, extra!(resgen_ur5));
}

#[test]
fn double_pendulum() {
    check("double_pendulum", &mut resgen_double_pendulum::Model, extra!(resgen_double_pendulum));
}

#[test]
fn puma560() {
    check("puma560", &mut resgen_puma560::Model, extra!(resgen_puma560));
}

#[test]
fn yumi_left() {
    check("yumi_left", &mut resgen_yumi_left::Model, extra!(resgen_yumi_left));
}

#[test]
fn sr400_tree() {
    check("sr400", &mut resgen_sr400::Model, extra!(resgen_sr400));
}
