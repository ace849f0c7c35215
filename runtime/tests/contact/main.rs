//! Contact wrench, line of action, contact point and the contact particle filter on simulated
//! YuMi and Panda runs: seed 001's link-6 off-origin case, identification accuracy at known
//! points, damped inverses near singularities, the contact point on a cylinder link, and seed
//! 003's claim that the CPF beats the pseudo-inverse under sensor noise.
//!
//! This file holds the robots and scenarios the tests share; [`estimation`] tests the
//! pseudo-inverse chain (wrench, line of action, contact point), [`particle_filter`] the CPF.

mod estimation;
mod particle_filter;

use std::f64::consts::{FRAC_PI_2, PI};

use nalgebra::DMatrix;
use resgen_runtime::model::{Collision, RobotBuilder, Shape};
use resgen_runtime::observers::contact::{
    ContactError, ContactEstimator, Damping, InverseConfig, LineOfAction, PointKind, closest_surface_point, intersect,
    line_interval, signed_distance,
};
use resgen_runtime::observers::isolation::colliding_body;
use resgen_runtime::observers::momentum::{Discretization, MomentumConfig, MomentumObserver};
use resgen_runtime::observers::particle_filter::{ContactParticleFilter, CpfConfig, EstimateMode, ForceConstraint};
use resgen_runtime::observers::threshold::Threshold;
use resgen_runtime::parse::{LoadOptions, load_description};
use resgen_runtime::sim::{Contact, Controller, Reference, Sample, Scenario, Sensors, simulate};
use resgen_runtime::spatial::{Mat3, Real, Transform, Vec3};
use resgen_runtime::{Dynamics, Robot, RuntimeDynamics};

const YUMI_QD: [Real; 7] = [0.0, PI, 0.0, -FRAC_PI_2, PI, PI, PI];
/// A well-conditioned YuMi configuration (seed 001's `q_d` has joints 1 and 3 nearly parallel).
const YUMI_Q: [Real; 7] = [0.5, -1.2, 0.8, -1.0, 0.6, 1.1, 0.3];
const PANDA_Q: [Real; 7] = [0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.785];

fn robots_dir() -> String {
    concat!(env!("CARGO_MANIFEST_DIR"), "/../robots").to_string()
}

/// A rotation whose z column is the unit vector `u`.
fn frame_with_z(u: &Vec3) -> Mat3 {
    let a = if u.x.abs() < 0.9 { Vec3::x() } else { Vec3::y() };
    let x = (a - u * u.dot(&a)).normalize();
    let y = u.cross(&x);
    Mat3::from_columns(&[x, y, *u])
}

/// A cylinder of radius `r` whose axis runs from `a` to `b` (body frame).
fn segment_cylinder(a: Vec3, b: Vec3, r: Real) -> (Transform, Shape) {
    let d = b - a;
    (Transform::new(frame_with_z(&d.normalize()), (a + b) * 0.5), Shape::Cylinder { radius: r, length: d.norm() })
}

/// A cylinder of radius `r` along the body z axis (the joint axis) from `z0` to `z1`.
fn z_cylinder(z0: Real, z1: Real, r: Real) -> (Transform, Shape) {
    segment_cylinder(Vec3::new(0.0, 0.0, z0), Vec3::new(0.0, 0.0, z1), r)
}

fn add_collision(d: &mut RobotBuilder, link: &str, (body_x_shape, shape): (Transform, Shape)) {
    let l = d.links.iter_mut().find(|l| l.name == link).expect("link exists");
    l.collisions.push(Collision { link: link.to_string(), body_x_shape, shape });
}

/// YuMi's left arm (seed 001 MDH table) with a cylinder around each link: along the segment to the
/// next frame origin when that is long, else along the joint axis. Link 6's cylinder is coaxial
/// with joint 6, radius 6 cm, `z ∈ [−3, 5]` cm, so seed 001's off-origin contact point
/// `(0, −0.05, −0.03)` (frame 6, at `q_d`) lies on its lower cap.
fn yumi() -> Robot {
    let mut d = load_description(format!("{}/yumi_left.toml", robots_dir()), &LoadOptions::default()).unwrap();
    add_collision(&mut d, "link1", z_cylinder(-0.15, 0.0, 0.06));
    add_collision(&mut d, "link2", segment_cylinder(Vec3::zeros(), Vec3::new(0.03, -0.2515, 0.0), 0.05));
    add_collision(&mut d, "link3", z_cylinder(-0.1, 0.02, 0.05));
    add_collision(&mut d, "link4", segment_cylinder(Vec3::zeros(), Vec3::new(0.0405, 0.265, 0.0), 0.045));
    add_collision(&mut d, "link5", z_cylinder(-0.1, 0.02, 0.045));
    add_collision(&mut d, "link6", z_cylinder(-0.03, 0.05, 0.06));
    add_collision(&mut d, "link7", z_cylinder(-0.03, 0.01, 0.035));
    d.build().unwrap()
}

fn panda_description() -> RobotBuilder {
    let locks = vec![("panda_finger_joint1".to_string(), 0.0), ("panda_finger_joint2".to_string(), 0.0)];
    load_description(format!("{}/panda.urdf", robots_dir()), &LoadOptions { locks, ..Default::default() }).unwrap()
}

/// Panda with fingers locked at 0 and cylinders added next to its mesh collision shapes.
fn panda() -> Robot {
    let mut d = panda_description();
    add_collision(&mut d, "panda_link1", z_cylinder(-0.15, 0.0, 0.06));
    add_collision(&mut d, "panda_link2", segment_cylinder(Vec3::zeros(), Vec3::new(0.0, -0.316, 0.0), 0.06));
    add_collision(&mut d, "panda_link3", z_cylinder(-0.15, 0.0, 0.06));
    add_collision(&mut d, "panda_link4", segment_cylinder(Vec3::zeros(), Vec3::new(-0.0825, 0.384, 0.0), 0.06));
    add_collision(&mut d, "panda_link5", z_cylinder(-0.25, 0.0, 0.05));
    add_collision(&mut d, "panda_link6", segment_cylinder(Vec3::zeros(), Vec3::new(0.088, 0.0, 0.0), 0.05));
    add_collision(&mut d, "panda_link7", z_cylinder(-0.02, 0.15, 0.04));
    d.build().unwrap()
}

/// The supported (cylinder) shapes of body `b`.
fn cylinders(robot: &Robot, b: usize) -> Vec<Collision> {
    robot.bodies()[b].collisions.iter().filter(|c| matches!(c.shape, Shape::Cylinder { .. })).cloned().collect()
}

/// A point on the side of cylinder `c` at angle `theta` and axial fraction `s ∈ (−1, 1)`, with a
/// force of magnitude `mag` pushing in: normal part `cos(tilt)`, tangential part `sin(tilt)` along
/// `tangent_mix` (0: axial, 1: circumferential). Returns (point, outward normal, force), body frame.
fn side_contact(c: &Collision, theta: Real, s: Real, mag: Real, tilt: Real, tangent_mix: Real) -> (Vec3, Vec3, Vec3) {
    let Shape::Cylinder { radius, length } = c.shape else { panic!("cylinder expected") };
    let n = Vec3::new(theta.cos(), theta.sin(), 0.0);
    let circ = Vec3::new(-theta.sin(), theta.cos(), 0.0);
    let t = (Vec3::z() * (1.0 - tangent_mix) + circ * tangent_mix).normalize();
    let p = n * radius + Vec3::z() * (s * 0.5 * length);
    let f = (-n * tilt.cos() + t * tilt.sin()) * mag;
    let r = &c.body_x_shape.rot;
    (c.body_x_shape.transform_point(&p), r * n, r * f)
}

/// Holding `q0` with a stiff computed-torque law (`ω ≈ 316 rad/s`, critically damped), 1 ms. Stiff
/// enough for YuMi's link 7 (`M₇₇ ≈ 1.6e-5 kg·m²`): a world-fixed push on its side is statically
/// unstable about joint 7 with stiffness `R·F`, which `M₇₇ K_p` must exceed.
fn hold(q0: &[Real], duration: Real, contacts: Vec<Contact>, sensors: Sensors) -> Scenario {
    Scenario {
        duration,
        control_dt: 1e-3,
        substeps: 4,
        q0: q0.to_vec(),
        qd0: vec![0.0; q0.len()],
        reference: Reference::Setpoint(q0.to_vec()),
        controller: Controller::ComputedTorque { kp: vec![1e5; q0.len()], kd: vec![632.0; q0.len()] },
        contacts,
        faults: vec![],
        sensors,
        friction: false,
    }
}

/// Simulates and runs the momentum observer over the log: `(log, residuals)`.
fn run(robot: &Robot, s: &Scenario, disc: Discretization, gain: Real) -> (Vec<Sample>, Vec<Vec<Real>>) {
    let log = simulate(robot, robot, s).unwrap();
    let mut cfg = MomentumConfig::new(robot.dof(), gain, s.control_dt);
    cfg.discretization = disc;
    let mut obs = MomentumObserver::new(cfg).unwrap();
    let mut d = RuntimeDynamics::new(robot.clone());
    let r = log.iter().map(|x| obs.step(&mut d, &x.q, &x.qd, &x.tau, &[]).unwrap().as_slice().to_vec()).collect();
    (log, r)
}

fn world_force(robot: &Robot, body: usize, q: &[Real], f_body: &Vec3) -> Vec3 {
    RuntimeDynamics::new(robot.clone()).body_pose(body, q).unwrap().rot * f_body
}

fn fmt(v: &Vec3) -> String {
    format!("({:+.4}, {:+.4}, {:+.4})", v.x, v.y, v.z)
}
