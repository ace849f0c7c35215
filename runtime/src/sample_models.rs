//! Random robots and states for tests, benchmarks and sampling-based bounds (the velocity
//! observer's gain, [`crate::observers::velocity`]), after Pinocchio's
//! `buildModels::humanoidRandom` and `randomConfiguration`.
//!
//! Everything is driven by a seeded [`SplitMix64`] generator, so a seed always gives the same robot.

use crate::model::{Drive, JointKind, JointSpec, JointSpecKind, Limits, LinkSpec, RobotBuilder};
use crate::rng::SplitMix64;
use crate::spatial::{Inertia, Mat3, Real, Transform, Vec3, rot_axis};
use crate::{ModelError, Robot};

/// Options of [`random_tree`].
#[derive(Clone, Copy, Debug)]
pub struct TreeOptions {
    /// Probability that a joint is prismatic.
    pub prismatic: Real,
    /// Probability that a joint is continuous (otherwise revolute).
    pub continuous: Real,
    /// Probability that a body has a fixed child link with mass (a fixed joint mid-chain).
    pub fixed: Real,
    /// Probability that a joint's parent is the previous body (a chain); otherwise a random
    /// earlier body or the root (a branch).
    pub chain: Real,
    /// Whether joint axes are random directions (oblique) rather than coordinate axes.
    pub oblique_axes: bool,
}

impl Default for TreeOptions {
    fn default() -> Self {
        TreeOptions { prismatic: 0.25, continuous: 0.15, fixed: 0.3, chain: 0.6, oblique_axes: true }
    }
}

/// A physically consistent random inertia: mass in [0.2, 3] kg, CoM within 0.2 m, principal
/// moments satisfying the triangle inequality, principal axes rotated at random.
pub fn random_inertia(rng: &mut SplitMix64) -> Inertia {
    let mass = rng.uniform(0.2, 3.0);
    // Principal moments from a random box-like mass distribution (always triangle-consistent).
    let (a, b, c) = (rng.uniform(0.02, 0.3), rng.uniform(0.02, 0.3), rng.uniform(0.02, 0.3));
    let d = Mat3::from_diagonal(&Vec3::new(b * b + c * c, a * a + c * c, a * a + b * b)) * (mass / 12.0);
    let r = rot_axis(&rng.unit_vec3(), rng.uniform(0.0, 3.0));
    Inertia::from_com(mass, &rng.vec3(-0.2, 0.2), &(r * d * r.transpose()))
}

/// A random origin: translation within 0.4 m, rotation about a random axis.
pub fn random_transform(rng: &mut SplitMix64) -> Transform {
    Transform::new(rot_axis(&rng.unit_vec3(), rng.uniform(-3.0, 3.0)), rng.vec3(-0.4, 0.4))
}

/// Description of a random kinematic tree with `n` moving joints (see [`TreeOptions`]).
pub fn random_tree_description(n: usize, seed: u64, options: TreeOptions) -> RobotBuilder {
    let mut rng = SplitMix64::new(seed);
    let mut b = RobotBuilder::new(format!("random_tree_{n}_{seed}"), "<sample_models>");
    b.gravity = Vec3::new(rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0), -9.81);
    b.world_x_root = random_transform(&mut rng);
    b.order = crate::model::ChildOrder::Declaration;
    b.link(LinkSpec::new("root", random_inertia(&mut rng)));
    let mut moving: Vec<String> = Vec::new();
    for i in 0..n {
        let parent = if moving.is_empty() || (rng.unit() < options.chain) {
            moving.last().cloned().unwrap_or_else(|| "root".into())
        } else {
            let k = rng.below(moving.len() + 1);
            if k == moving.len() { "root".into() } else { moving[k].clone() }
        };
        // Optionally hang the joint from a fixed link with mass instead of the body itself.
        let parent = if rng.unit() < options.fixed {
            let fixed = format!("fixed{i}");
            b.link(LinkSpec::new(&fixed, random_inertia(&mut rng)));
            let mut f = JointSpec::new(format!("fixed_joint{i}"), JointSpecKind::Fixed, parent, &fixed);
            f.origin = random_transform(&mut rng);
            b.joint(f);
            fixed
        } else {
            parent
        };
        let u = rng.unit();
        let kind = if u < options.prismatic {
            JointKind::Prismatic
        } else if u < options.prismatic + options.continuous {
            JointKind::Continuous
        } else {
            JointKind::Revolute
        };
        let name = format!("body{i}");
        b.link(LinkSpec::new(&name, random_inertia(&mut rng)));
        let mut j = JointSpec::new(format!("joint{i}"), JointSpecKind::Moving(kind), parent, &name);
        j.origin = random_transform(&mut rng);
        j.axis = if options.oblique_axes {
            rng.unit_vec3() * rng.uniform(0.5, 2.0)
        } else {
            let mut a = Vec3::zeros();
            a[rng.below(3)] = if rng.unit() < 0.5 { -1.0 } else { 1.0 };
            a
        };
        j.limits = Some(Limits { lower: -2.5, upper: 2.5, velocity: Some(3.0), effort: Some(100.0) });
        j.drive = Drive {
            viscous_friction: rng.uniform(0.0, 0.5),
            coulomb_friction: rng.uniform(0.0, 0.5),
            rotor_inertia: rng.uniform(0.0, 0.05),
            gear_ratio: rng.uniform(50.0, 150.0),
            actuated: true,
        };
        b.joint(j);
        moving.push(name);
    }
    b
}

/// A random kinematic tree with `n` moving joints.
///
/// # Errors
/// Never for valid options; the `Result` is that of [`RobotBuilder::build`].
pub fn random_tree(n: usize, seed: u64, options: TreeOptions) -> Result<Robot, ModelError> {
    random_tree_description(n, seed, options).build()
}

/// A random state `(q, q̇, q̈)`: positions within the joint limits (or ±π), velocities in ±2,
/// accelerations in ±5 (prismatic joints: ×0.2), as in the reference files' sampling.
pub fn random_state(robot: &Robot, rng: &mut SplitMix64) -> (Vec<Real>, Vec<Real>, Vec<Real>) {
    let mut q = Vec::new();
    let mut qd = Vec::new();
    let mut qdd = Vec::new();
    for j in robot.joints() {
        let s = if j.kind == JointKind::Prismatic { 0.2 } else { 1.0 };
        let (lo, hi) = match j.limits {
            Some(l) if l.lower.is_finite() && l.upper.is_finite() && l.upper > l.lower => (l.lower, l.upper),
            _ => (-std::f64::consts::PI * s, std::f64::consts::PI * s),
        };
        q.push(rng.uniform(lo, hi));
        qd.push(rng.uniform(-2.0, 2.0) * s);
        qdd.push(rng.uniform(-5.0, 5.0) * s);
    }
    (q, qd, qdd)
}
