//! The robot model: an immutable kinematic tree of moving bodies, one joint each, plus named frames.
//!
//! Bodies are indexed by their joint's degree of freedom: body `i` is the link moved by joint `i`
//! (1-based "link i" in the papers is index `i − 1` here). Parents come before children
//! (`parent(i) < i`), as in Pinocchio's `Model::parents`. Fixed joints do not appear: the links they
//! attach are merged into the moving body they hang from (mass, CoM and inertia lumped exactly) and
//! remain addressable as [`Frame`]s.
//!
//! A body's frame is its joint's frame: `parent_x_body(q) = placement · motion(axis, q)` where
//! `placement` is the joint frame in the parent body's frame at `q = 0` and `motion` is a rotation
//! about (revolute, continuous) or a translation along (prismatic) the unit `axis`, in joint axes.

mod builder;
pub mod closed_loop;
pub mod elastic;
pub mod flexible;

pub use builder::{ChildOrder, JointSpec, JointSpecKind, LinkSpec, RobotBuilder};

use crate::error::Warning;
use crate::spatial::{Force, Inertia, Real, Transform, Vec3, rot_axis};

/// Kind of a moving joint.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JointKind {
    /// Rotation about the axis, with position limits.
    Revolute,
    /// Rotation about the axis without limits; `q` is the angle.
    Continuous,
    /// Translation along the axis.
    Prismatic,
}

impl JointKind {
    /// Lower-case name (`revolute`, `continuous`, `prismatic`).
    pub fn name(self) -> &'static str {
        match self {
            JointKind::Revolute => "revolute",
            JointKind::Continuous => "continuous",
            JointKind::Prismatic => "prismatic",
        }
    }

    /// Whether the joint rotates.
    pub fn is_rotational(self) -> bool {
        !matches!(self, JointKind::Prismatic)
    }
}

/// Position, velocity and effort limits of a joint (SI units; rad or m).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Limits {
    /// Lower position limit.
    pub lower: Real,
    /// Upper position limit.
    pub upper: Real,
    /// Maximum velocity magnitude, if given.
    pub velocity: Option<Real>,
    /// Maximum effort magnitude, if given.
    pub effort: Option<Real>,
}

/// Joint-side actuation and friction parameters. The rotor inertia enters the dynamics (`M`,
/// `τ`, the kinetic energy) as openSYMORO's `IA`; the friction is used by the observers, the
/// simulator and the identification, not by the rigid-body algorithms (`τ` is the torque of the
/// rigid bodies and rotors).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Drive {
    /// Viscous friction coefficient `F_v` (N·m·s/rad or N·s/m): `τ_f = F_v q̇`.
    pub viscous_friction: Real,
    /// Coulomb friction coefficient `F_s`: `τ_f = F_s sign(q̇)`.
    pub coulomb_friction: Real,
    /// Rotor inertia reflected on the joint axis (kg·m² or kg, openSYMORO `IA`): `M_ii += IA_i`,
    /// `τ_i += IA_i q̈_i`. A `.par` file's `IA` is taken as given; a DH table's `rotor_inertia`
    /// is rotor-side and becomes `rotor_inertia · gear_ratio²`. Zero for an elastic joint, whose
    /// rotor is a body of the elastic model behind the spring.
    pub rotor_inertia: Real,
    /// Gear ratio between motor and joint (1 when unknown).
    pub gear_ratio: Real,
    /// Whether a motor drives the joint (`false`: passive, e.g. the Pendubot's second joint or an
    /// openSYMORO `mu = 0` frame); the observers' input matrix uses it.
    pub actuated: bool,
}

impl Default for Drive {
    fn default() -> Self {
        Drive { viscous_friction: 0.0, coulomb_friction: 0.0, rotor_inertia: 0.0, gear_ratio: 1.0, actuated: true }
    }
}

/// A moving joint, which moves the body of the same index.
#[derive(Clone, Debug, PartialEq)]
pub struct Joint {
    /// Name from the input file.
    pub name: String,
    /// Kind.
    pub kind: JointKind,
    /// Parent body index, `None` for the root (fixed base).
    pub parent: Option<usize>,
    /// Joint frame in the parent body's frame (or in the root frame) at `q = 0`.
    pub placement: Transform,
    /// Unit axis in joint-frame coordinates.
    pub axis: Vec3,
    /// Limits, if any (continuous joints have infinite position limits).
    pub limits: Option<Limits>,
    /// Friction and actuator parameters.
    pub drive: Drive,
}

impl Joint {
    /// The joint's motion `joint_x_body(q)`: rotation about or translation along the axis.
    #[inline]
    pub fn motion(&self, q: Real) -> Transform {
        match self.kind {
            JointKind::Prismatic => Transform::from_translation(self.axis * q),
            JointKind::Revolute | JointKind::Continuous => Transform::from_rotation(rot_axis(&self.axis, q)),
        }
    }

    /// `parent_x_body(q) = placement · motion(q)`.
    #[inline]
    pub fn parent_x_body(&self, q: Real) -> Transform {
        self.placement.compose(&self.motion(q))
    }
}

/// Collision geometry primitive, in its own frame (URDF conventions: boxes and cylinders are
/// centred on the origin, cylinders along z).
#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    /// Box with full side lengths.
    Box {
        /// Side lengths along x, y, z.
        size: Vec3,
    },
    /// Cylinder along z.
    Cylinder {
        /// Radius.
        radius: Real,
        /// Full length.
        length: Real,
    },
    /// Capsule along z (cylinder with hemispherical caps).
    Capsule {
        /// Radius.
        radius: Real,
        /// Length of the cylindrical part.
        length: Real,
    },
    /// Sphere.
    Sphere {
        /// Radius.
        radius: Real,
    },
    /// Triangle mesh referenced by file name (not loaded).
    Mesh {
        /// File name as written in the description.
        filename: String,
        /// Scale factors.
        scale: Vec3,
    },
}

/// A collision shape attached to a body.
#[derive(Clone, Debug, PartialEq)]
pub struct Collision {
    /// Link the shape was declared on (may be a merged link).
    pub link: String,
    /// Shape frame in the body frame.
    pub body_x_shape: Transform,
    /// The primitive.
    pub shape: Shape,
}

/// A moving body (a link moved by one joint, with every link fixed to it merged in).
#[derive(Clone, Debug, PartialEq)]
pub struct Body {
    /// Name of the link moved by the joint.
    pub name: String,
    /// Lumped inertia in the body (joint) frame.
    pub inertia: Inertia,
    /// Collision geometry of this body and of the links merged into it.
    pub collisions: Vec<Collision>,
    /// The known constant wrench this body (its link and the links merged into it) exerts on its
    /// environment, in the body frame with the moment about the body frame origin (the sum of the
    /// links' [`LinkSpec::external_wrench`] moved to the body frame); zero for none.
    pub external_wrench: Force,
}

/// A named frame rigidly attached to a body or to the root.
#[derive(Clone, Debug, PartialEq)]
pub struct Frame {
    /// Name (link name from the input file).
    pub name: String,
    /// Body it is attached to, `None` for the fixed root.
    pub body: Option<usize>,
    /// Frame placement in the body frame (or the root frame).
    pub body_x_frame: Transform,
}

/// A fixed-base robot: a kinematic tree of moving bodies (see the [module docs](self)).
#[derive(Clone, Debug)]
pub struct Robot {
    pub(crate) name: String,
    pub(crate) source: String,
    pub(crate) gravity: Vec3,
    pub(crate) world_x_root: Transform,
    pub(crate) root_name: String,
    pub(crate) root_inertia: Inertia,
    pub(crate) root_collisions: Vec<Collision>,
    pub(crate) joints: Vec<Joint>,
    pub(crate) bodies: Vec<Body>,
    pub(crate) frames: Vec<Frame>,
    pub(crate) children: Vec<Vec<usize>>,
    pub(crate) warnings: Vec<Warning>,
    pub(crate) elastic: Vec<(String, elastic::ElasticJoint)>,
    pub(crate) description: RobotBuilder,
}

impl Robot {
    /// Robot name.
    pub fn name(&self) -> &str {
        &self.name
    }
    /// File (or `<builder>`) the robot was read from.
    pub fn source(&self) -> &str {
        &self.source
    }
    /// Number of degrees of freedom `n` (= number of moving joints and of bodies).
    pub fn dof(&self) -> usize {
        self.joints.len()
    }
    /// Gravity vector in the world frame (m/s²).
    pub fn gravity(&self) -> Vec3 {
        self.gravity
    }
    /// Placement of the root link in the world frame.
    pub fn world_x_root(&self) -> &Transform {
        &self.world_x_root
    }
    /// Name of the root link.
    pub fn root_name(&self) -> &str {
        &self.root_name
    }
    /// Inertia of the links rigidly attached to the root (does not move, excluded from dynamics).
    pub fn root_inertia(&self) -> &Inertia {
        &self.root_inertia
    }
    /// Collision geometry of the links rigidly attached to the root (placements in the root frame).
    pub fn root_collisions(&self) -> &[Collision] {
        &self.root_collisions
    }
    /// Moving joints in q order.
    pub fn joints(&self) -> &[Joint] {
        &self.joints
    }
    /// Moving bodies in q order.
    pub fn bodies(&self) -> &[Body] {
        &self.bodies
    }
    /// Every named frame: the root, each moving body, each merged link.
    pub fn frames(&self) -> &[Frame] {
        &self.frames
    }
    /// Parent body of body `i` (`None`: attached to the root).
    pub fn parent(&self, i: usize) -> Option<usize> {
        self.joints[i].parent
    }
    /// Children of body `i`, in q order.
    pub fn children(&self, i: usize) -> &[usize] {
        &self.children[i]
    }
    /// Whether body `a` is `b` or one of its ancestors.
    pub fn is_ancestor_or_self(&self, a: usize, b: usize) -> bool {
        let mut k = Some(b);
        while let Some(i) = k {
            if i == a {
                return true;
            }
            if i < a {
                return false;
            }
            k = self.joints[i].parent;
        }
        false
    }
    /// Problems noticed while building that leave the model usable (massless links, defaults).
    pub fn warnings(&self) -> &[Warning] {
        &self.warnings
    }
    /// Index of the joint called `name`.
    pub fn joint_index(&self, name: &str) -> Option<usize> {
        self.joints.iter().position(|j| j.name == name)
    }
    /// Index of the frame called `name`.
    pub fn frame_index(&self, name: &str) -> Option<usize> {
        self.frames.iter().position(|f| f.name == name)
    }
    /// Body of the link called `name` (its own body or the one it is merged into): `None` when no
    /// link has that name, `Some(None)` for links fixed to the root.
    pub fn body_of_link(&self, name: &str) -> Option<Option<usize>> {
        self.frames.iter().find(|f| f.name == name).map(|f| f.body)
    }
    /// Elastic-joint parameters by joint name given by the robot file itself (a DH table's
    /// `stiffness` fields), empty when it gives none; [`elastic::ElasticRobot::from_robot`] uses them.
    pub fn elastic_params(&self) -> &[(String, elastic::ElasticJoint)] {
        &self.elastic
    }
    /// The description this robot was built from (used to lock joints).
    pub fn description(&self) -> &RobotBuilder {
        &self.description
    }
    /// A copy with joint `name` locked at `value` (rad or m): it becomes a fixed joint and its body
    /// is merged into the parent.
    ///
    /// # Errors
    /// When no moving joint has that name, or the value is not finite.
    pub fn lock(&self, name: &str, value: Real) -> Result<Robot, crate::ModelError> {
        let mut d = self.description.clone();
        d.lock(name, value)?;
        d.build()
    }
    /// A copy with every moving body's lumped inertia and every moving joint's drive replaced,
    /// everything else (kinematics, limits, frames, collision geometry, warnings) kept.
    ///
    /// `inertias[i]` is body `i`'s inertia in its body frame (as [`Body::inertia`]) and `drives[i]`
    /// joint `i`'s drive (as [`Joint::drive`]). Unlike [`RobotBuilder::build`], the values are not
    /// checked for physical consistency: identified parameters may have a negative mass, an inertia
    /// that is not positive semi-definite or a negative friction coefficient, and the recursive
    /// algorithms, linear in the inertias, accept them (`crate::ident::params::physical_consistency`
    /// tells the violations). The copy's [`description`](Self::description) carries the new values
    /// (each body's moving link holds the body's inertia, the links merged into it none), so
    /// [`lock`](Self::lock) keeps them, and fails with the builder's error when they are not
    /// physically consistent.
    ///
    /// # Errors
    /// When a slice does not have one entry per moving joint, or a value is not finite.
    pub fn with_dynamic_parameters(&self, inertias: &[Inertia], drives: &[Drive]) -> Result<Robot, crate::ModelError> {
        let n = self.dof();
        let element = "dynamic parameters";
        for (what, len) in [("inertias", inertias.len()), ("drives", drives.len())] {
            if len != n {
                return Err(crate::ModelError::invalid(
                    &self.source,
                    element,
                    format!("{len} {what} for {n} moving joints"),
                    "give one per moving joint, in q order",
                ));
            }
        }
        for i in 0..n {
            let d = &drives[i];
            let finite = [d.viscous_friction, d.coulomb_friction, d.rotor_inertia, d.gear_ratio];
            if !inertias[i].is_finite() || !finite.iter().all(|v| v.is_finite()) {
                return Err(crate::ModelError::invalid(
                    &self.source,
                    format!("{element} of joint \"{}\"", self.joints[i].name),
                    "a value is not finite (NaN or infinity)",
                    "give finite inertial and drive parameters",
                ));
            }
        }
        let mut robot = self.clone();
        for i in 0..n {
            robot.bodies[i].inertia = inertias[i];
            robot.joints[i].drive = drives[i];
        }
        robot.description = self.description_with(inertias, drives);
        Ok(robot)
    }

    /// The description with body `i`'s inertia on the child link of moving joint `i` (whose frame
    /// is the body frame), no inertia on the links merged into a body, and joint `i`'s drive.
    fn description_with(&self, inertias: &[Inertia], drives: &[Drive]) -> RobotBuilder {
        let mut d = self.description.clone();
        let body_of_joint = |name: &str| self.joints.iter().position(|j| j.name == name);
        let parent_joint = |link: &str| d.joints.iter().position(|j| j.child == link);
        let mut inertia_of_link = Vec::with_capacity(d.links.len());
        for link in &d.links {
            // Walk up through fixed joints to the moving joint that carries the link (or the root).
            let (mut name, mut own) = (link.name.as_str(), true);
            let mut value = Some(link.inertia);
            for _ in 0..=d.joints.len() {
                let Some(k) = parent_joint(name) else { break };
                let js = &d.joints[k];
                if let JointSpecKind::Moving(_) = js.kind {
                    if let Some(b) = body_of_joint(&js.name) {
                        value = Some(if own { inertias[b] } else { Inertia::zero() });
                    }
                    break;
                }
                (name, own) = (js.parent.as_str(), false);
            }
            inertia_of_link.push(value);
        }
        for (link, value) in d.links.iter_mut().zip(inertia_of_link) {
            if let Some(v) = value {
                link.inertia = v;
            }
        }
        for js in &mut d.joints {
            if let Some(b) = body_of_joint(&js.name) {
                js.drive = drives[b];
            }
        }
        d
    }

    /// Whether some body exerts a known external wrench ([`Body::external_wrench`] non-zero).
    pub fn has_external_wrenches(&self) -> bool {
        self.bodies.iter().any(|b| b.external_wrench != Force::zero())
    }

    /// Total mass of the moving bodies (kg).
    pub fn moving_mass(&self) -> Real {
        self.bodies.iter().map(|b| b.inertia.mass).sum()
    }
}
