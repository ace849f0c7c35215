//! Building a [`Robot`] from links and joints: validation, topological ordering, merging of fixed
//! joints, locking.
//!
//! Every parser fills a [`RobotBuilder`] (links with inertia in their own frame, joints with
//! parent/child link names) and calls [`RobotBuilder::build`]. The builder is the only place where
//! the tree is checked, so each format gets the same guarantees and the same error messages.

mod tree;
mod validate;

use crate::error::{ModelError, Warning};
use crate::model::closed_loop::{ClosedLoopRobot, LoopSpec};
use crate::model::elastic::ElasticJoint;
use crate::model::{Collision, Drive, Joint, JointKind, Limits, Robot};
use crate::spatial::{Force, Inertia, Real, Transform, Vec3};
use tree::{Bodies, Lumped};
use validate::normalized_axis;

/// Kind of a joint in a description (before fixed joints are merged).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum JointSpecKind {
    /// Rigid connection: merged into the parent body.
    Fixed,
    /// A moving joint.
    Moving(JointKind),
}

/// A link as declared in a description.
#[derive(Clone, Debug, PartialEq)]
pub struct LinkSpec {
    /// Name.
    pub name: String,
    /// Inertia in the link frame.
    pub inertia: Inertia,
    /// Collision shapes (placements in the link frame).
    pub collisions: Vec<Collision>,
    /// Whether the link is reported as a named frame (internal helper links of DH tables are not).
    pub addressable: bool,
    /// A known, constant wrench that the link **exerts on its environment** (openSYMORO's `FX FY FZ`
    /// and `CX CY CZ`), in the link frame with the moment about the link frame origin; zero for
    /// none. Its joint torque is `τ_e = Jᵀ w` (see [`crate::algorithms::external_wrench`]): the
    /// motors must supply it on top of the rigid-body torque.
    pub external_wrench: Force,
}

impl LinkSpec {
    /// A link with the given inertia, no geometry and no external wrench.
    pub fn new(name: impl Into<String>, inertia: Inertia) -> Self {
        LinkSpec {
            name: name.into(),
            inertia,
            collisions: Vec::new(),
            addressable: true,
            external_wrench: Force::zero(),
        }
    }
}

/// A joint as declared in a description.
#[derive(Clone, Debug, PartialEq)]
pub struct JointSpec {
    /// Name.
    pub name: String,
    /// Kind.
    pub kind: JointSpecKind,
    /// Parent link name.
    pub parent: String,
    /// Child link name.
    pub child: String,
    /// Joint frame in the parent link frame.
    pub origin: Transform,
    /// Axis in the joint frame (normalized by the builder; ignored for fixed joints).
    pub axis: Vec3,
    /// Limits.
    pub limits: Option<Limits>,
    /// Friction and actuator parameters.
    pub drive: Drive,
}

impl JointSpec {
    /// A joint with identity origin, z axis, no limits and default drive parameters.
    pub fn new(
        name: impl Into<String>,
        kind: JointSpecKind,
        parent: impl Into<String>,
        child: impl Into<String>,
    ) -> Self {
        JointSpec {
            name: name.into(),
            kind,
            parent: parent.into(),
            child: child.into(),
            origin: Transform::identity(),
            axis: Vec3::z(),
            limits: None,
            drive: Drive::default(),
        }
    }
}

/// Order in which the children of a link are numbered.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ChildOrder {
    /// Depth-first from the root, children sorted by joint name (the order of urdfdom and
    /// Pinocchio's URDF parser, so q vectors line up with theirs).
    DepthFirstByName,
    /// Declaration order; every joint's parent must be declared before it (DH tables, `.par`).
    Declaration,
}

/// A robot description: links and joints by name, turned into a [`Robot`] by [`build`](Self::build).
#[derive(Clone, Debug, PartialEq)]
pub struct RobotBuilder {
    /// Robot name.
    pub name: String,
    /// File the description came from, used in error messages.
    pub source: String,
    /// Gravity in the world frame (m/s²).
    pub gravity: Vec3,
    /// Root link placement in the world.
    pub world_x_root: Transform,
    /// Links.
    pub links: Vec<LinkSpec>,
    /// Joints.
    pub joints: Vec<JointSpec>,
    /// Numbering of the joints.
    pub order: ChildOrder,
    /// Warnings gathered by the parser (carried into the robot).
    pub warnings: Vec<Warning>,
    /// Locked joints, in the order they were locked.
    pub locked: Vec<(String, Real)>,
    /// Elastic-joint parameters by joint name, when the description gives them (DH tables); see
    /// [`crate::model::elastic`]. Carried into the robot, not used by the rigid model.
    pub elastic: Vec<(String, ElasticJoint)>,
    /// Cut joints closing loops (openSYMORO `Type = 2`); a description with loops is built by
    /// [`build_closed_loop`](Self::build_closed_loop).
    pub loops: Vec<LoopSpec>,
}

impl RobotBuilder {
    /// An empty description with gravity `[0, 0, −9.81]`.
    pub fn new(name: impl Into<String>, source: impl Into<String>) -> Self {
        RobotBuilder {
            name: name.into(),
            source: source.into(),
            gravity: Vec3::new(0.0, 0.0, -9.81),
            world_x_root: Transform::identity(),
            links: Vec::new(),
            joints: Vec::new(),
            order: ChildOrder::DepthFirstByName,
            warnings: Vec::new(),
            locked: Vec::new(),
            elastic: Vec::new(),
            loops: Vec::new(),
        }
    }

    /// Adds a link.
    pub fn link(&mut self, link: LinkSpec) -> &mut Self {
        self.links.push(link);
        self
    }

    /// Adds a joint.
    pub fn joint(&mut self, joint: JointSpec) -> &mut Self {
        self.joints.push(joint);
        self
    }

    /// Locks the moving joint `name` at `value`: it becomes a fixed joint whose origin includes the
    /// joint motion at that value (rad for rotational joints, m for prismatic ones).
    ///
    /// # Errors
    /// When there is no moving joint of that name or `value` is not finite.
    pub fn lock(&mut self, name: &str, value: Real) -> Result<&mut Self, ModelError> {
        let element = format!("--lock {name}={value}");
        if !value.is_finite() {
            return Err(ModelError::invalid(&self.source, element, "the value is not finite", "give a finite number"));
        }
        let Some(j) = self.joints.iter_mut().find(|j| j.name == name) else {
            let moving: Vec<&str> =
                self.joints.iter().filter(|j| j.kind != JointSpecKind::Fixed).map(|j| j.name.as_str()).collect();
            return Err(ModelError::invalid(
                &self.source,
                element,
                format!("there is no joint named \"{name}\""),
                format!("lock one of the moving joints: {}", moving.join(", ")),
            ));
        };
        let JointSpecKind::Moving(kind) = j.kind else {
            return Err(ModelError::invalid(
                &self.source,
                element,
                format!("joint \"{name}\" is already fixed"),
                "lock only moving joints",
            ));
        };
        let axis = normalized_axis(&self.source, j)?;
        if let Some(l) = j.limits.filter(|l| kind != JointKind::Continuous && (value < l.lower || value > l.upper)) {
            self.warnings.push(Warning {
                element: format!("joint \"{name}\""),
                message: format!("locked at {value}, outside its limits [{}, {}]", l.lower, l.upper),
            });
        }
        let motion = Joint {
            name: String::new(),
            kind,
            parent: None,
            placement: Transform::identity(),
            axis,
            limits: None,
            drive: Drive::default(),
        }
        .motion(value);
        j.origin = j.origin.compose(&motion);
        j.kind = JointSpecKind::Fixed;
        // Warnings about the joint as a degree of freedom (e.g. an ignored <mimic>) no longer apply.
        let prefix = format!("joint \"{name}\"");
        self.warnings.retain(|w| !(w.element.starts_with(&prefix) && w.message.contains("mimic")));
        self.locked.push((name.to_string(), value));
        Ok(self)
    }

    fn err(&self, element: impl Into<String>, problem: impl Into<String>, fix: impl Into<String>) -> ModelError {
        ModelError::invalid(&self.source, element, problem, fix)
    }

    /// Validates the description and builds the robot.
    ///
    /// It runs in passes (`tree.rs`), each stopping at the first element at fault: global values
    /// (gravity, base placement), link names and inertias, joints and the single root link, joint
    /// numbering ([`ChildOrder`]), bodies from the moving joints with fixed joints merged, the links'
    /// inertias, geometry and named frames lumped into their bodies, and the children of each body
    /// with a warning for a joint that moves no mass.
    ///
    /// # Errors
    /// Duplicate or empty names, a joint naming a missing link, a link with two parents (closed
    /// loop), several roots or none, non-finite numbers, a zero joint axis, an inertia tensor that is
    /// not positive semi-definite or a negative mass. Each error names the element and the fix.
    pub fn build(&self) -> Result<Robot, ModelError> {
        if !self.loops.is_empty() {
            let names: Vec<&str> = self.loops.iter().map(|l| l.name.as_str()).collect();
            return Err(ModelError::invalid(
                &self.source,
                "robot",
                format!(
                    "a closed-loop structure ({} cut joint(s): {}) where an open tree is needed",
                    names.len(),
                    names.join(", ")
                ),
                "use a command that models closed loops (resgen info, eval, simulate, detect, generate); see README \"Closed \
                 loops\"",
            ));
        }
        self.build_tree()
    }

    /// Builds a closed-loop robot: the spanning tree (as [`build`](Self::build) without the loops)
    /// and the cut joints resolved onto its bodies ([`ClosedLoopRobot::new`]).
    ///
    /// # Errors
    /// As [`build`](Self::build) for the tree, as [`ClosedLoopRobot::new`] for the cut joints, and
    /// [`ModelError::Invalid`] when the description has no loop.
    pub fn build_closed_loop(&self) -> Result<ClosedLoopRobot, ModelError> {
        if self.loops.is_empty() {
            return Err(ModelError::invalid(
                &self.source,
                "robot",
                "not a closed-loop structure: it has no cut joint",
                "load it as an open tree",
            ));
        }
        let tree = self.build_tree()?;
        ClosedLoopRobot::new(tree, &self.loops)
    }

    /// The tree of the description (its loops left aside).
    fn build_tree(&self) -> Result<Robot, ModelError> {
        let mut warnings = self.warnings.clone();
        self.check_globals()?;
        let link_index = self.index_links(&mut warnings)?;
        let mut topology = self.connect(link_index)?;
        let order = self.joint_order(&mut topology)?;
        let mut bodies = self.attach_bodies(&topology, &order)?;
        let Lumped { root_inertia, root_collisions, frames, root_wrench_links } =
            self.lump_links(&topology, &order, &mut bodies);
        if !root_wrench_links.is_empty() {
            warnings.push(Warning {
                element: format!("links {}", root_wrench_links.join(", ")),
                message: "rigidly attached to the fixed base: their external wrench is carried by the base and \
                          needs no joint torque"
                    .into(),
            });
        }
        let Bodies { joints, bodies, .. } = bodies;
        let children = tree::children_and_massless_warnings(&joints, &bodies, &mut warnings);
        Ok(Robot {
            name: self.name.clone(),
            source: self.source.clone(),
            gravity: self.gravity,
            world_x_root: self.world_x_root,
            root_name: self.links[topology.root].name.clone(),
            root_inertia,
            root_collisions,
            joints,
            bodies,
            frames,
            children,
            warnings,
            elastic: self.elastic.clone(),
            description: RobotBuilder { loops: Vec::new(), ..self.clone() },
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spatial::Mat3;

    fn two_link() -> RobotBuilder {
        let mut b = RobotBuilder::new("t", "t.urdf");
        b.link(LinkSpec::new("base", Inertia::zero()));
        b.link(LinkSpec::new("a", Inertia::from_com(1.0, &Vec3::new(0.1, 0.0, 0.0), &(Mat3::identity() * 0.01))));
        b.link(LinkSpec::new("b", Inertia::from_com(2.0, &Vec3::new(0.0, 0.2, 0.0), &(Mat3::identity() * 0.02))));
        b.joint(JointSpec::new("j1", JointSpecKind::Moving(JointKind::Revolute), "base", "a"));
        let mut j2 = JointSpec::new("j2", JointSpecKind::Moving(JointKind::Revolute), "a", "b");
        j2.origin = Transform::from_translation(Vec3::new(0.5, 0.0, 0.0));
        j2.axis = Vec3::new(0.0, 2.0, 0.0);
        b.joint(j2);
        b
    }

    #[test]
    fn builds_a_chain_and_normalizes_axes() {
        let r = two_link().build().unwrap();
        assert_eq!(r.dof(), 2);
        assert_eq!(r.joints()[1].parent, Some(0));
        assert!((r.joints()[1].axis - Vec3::y()).norm() < 1e-15);
        assert_eq!(r.frames().len(), 3);
    }

    #[test]
    fn locking_merges_the_body_exactly() {
        let r = two_link().build().unwrap();
        let locked = r.lock("j2", 0.3).unwrap();
        assert_eq!(locked.dof(), 1);
        let b = &locked.bodies()[0].inertia;
        assert!((b.mass - 3.0).abs() < 1e-15);
        // Merged CoM: link b's CoM is at (0.5,0,0) + Ry(0.3)·(0,0.2,0) = (0.5, 0.2, 0).
        let com = b.com().unwrap();
        let expected = (Vec3::new(0.1, 0.0, 0.0) * 1.0 + Vec3::new(0.5, 0.2, 0.0) * 2.0) / 3.0;
        assert!((com - expected).norm() < 1e-14);
        assert!(locked.frame_index("b").is_some());
        assert!(r.lock("nope", 0.0).unwrap_err().to_string().contains("\"nope\""));
    }

    #[test]
    fn rejects_bad_trees_with_named_culprits() {
        let mut b = two_link();
        b.joint(JointSpec::new("j3", JointSpecKind::Fixed, "b", "a"));
        let e = b.build().unwrap_err().to_string();
        assert!(e.contains("j3") && e.contains("closed loop"), "{e}");

        let mut b = two_link();
        b.link(LinkSpec::new("loose", Inertia::zero()));
        let e = b.build().unwrap_err().to_string();
        assert!(e.contains("root") && e.contains("loose"), "{e}");

        let mut b = two_link();
        b.joints[1].parent = "ghost".into();
        let e = b.build().unwrap_err().to_string();
        assert!(e.contains("j2") && e.contains("ghost"), "{e}");

        let mut b = two_link();
        b.joints[1].axis = Vec3::zeros();
        let e = b.build().unwrap_err().to_string();
        assert!(e.contains("j2") && e.contains("zero"), "{e}");

        let mut b = two_link();
        b.links[2].inertia.i_o[(0, 0)] = -1.0;
        let e = b.build().unwrap_err().to_string();
        assert!(e.contains("\"b\"") && e.contains("positive semi-definite"), "{e}");
    }
}
