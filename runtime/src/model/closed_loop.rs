//! Closed-loop robots: a spanning tree ([`Robot`]) plus loop-closing (cut) joints.
//!
//! Notation of Khalil & Kleinfinger ("A new geometric notation for open and closed-loop robots",
//! IEEE ICRA 1986; Khalil & Dombre, *Modeling, identification and control of robots*, 2002,
//! §7.2): a closed-loop structure is described by a tree of `NL` links plus `B` cut joints. Cut
//! joint `k` connects link `a = ant(k)` and link `b = ant(k + B)`: frame `k` is placed on link `a`
//! and moved by the cut joint's variable, the closing frame `k + B` is fixed on link `b`, and the
//! loop is closed when the two coincide,
//!
//! `⁰T_a · ᵃT_k(q_k) = ⁰T_b · ᵇT_{k+B}`.
//!
//! The tree's joints are active (actuated, `mu = 1`) or passive; cut joints are passive. The
//! robot's degrees of freedom are the active joints: the passive joints' positions follow from the
//! loop-closure equations ([`crate::dynamics::closed_loop`]).

use super::{JointKind, Robot};
use crate::ModelError;
use crate::spatial::{Real, Transform, Vec3, rot_axis};

/// A cut joint as a description gives it (link names), carried by a
/// [`RobotBuilder`](super::RobotBuilder) and resolved by [`ClosedLoopRobot::new`].
#[derive(Clone, Debug, PartialEq)]
pub struct LoopSpec {
    /// Name of the cut joint (its variable in the file).
    pub name: String,
    /// Revolute or prismatic.
    pub kind: JointKind,
    /// Link that carries the cut joint (`ant(k)`).
    pub link_a: String,
    /// Cut-joint frame in `link_a`'s frame at `q_k = 0`.
    pub a_x_joint: Transform,
    /// Joint axis in the cut-joint frame (normalized on resolution).
    pub axis: Vec3,
    /// Link that carries the closing frame (`ant(k + B)`).
    pub link_b: String,
    /// Closing frame in `link_b`'s frame.
    pub b_x_frame: Transform,
    /// Whether an actuator drives the cut joint (`mu = 1`); refused: actuate a tree joint instead.
    pub actuated: bool,
}

/// A cut joint resolved onto the tree's bodies (`None`: the fixed root).
#[derive(Clone, Debug, PartialEq)]
pub struct LoopClosure {
    /// Name of the cut joint.
    pub name: String,
    /// Revolute (or continuous) or prismatic.
    pub kind: JointKind,
    /// Body carrying the cut joint.
    pub body_a: Option<usize>,
    /// Cut-joint frame in `body_a`'s frame at `q_k = 0`.
    pub a_x_joint: Transform,
    /// Unit axis in the cut-joint frame.
    pub axis: Vec3,
    /// Body carrying the closing frame.
    pub body_b: Option<usize>,
    /// Closing frame in `body_b`'s frame.
    pub b_x_frame: Transform,
}

impl LoopClosure {
    /// The cut joint's motion: rotation about, or translation along, its axis by `q`.
    pub fn motion(&self, q: Real) -> Transform {
        match self.kind {
            JointKind::Prismatic => Transform::from_translation(self.axis * q),
            JointKind::Revolute | JointKind::Continuous => Transform::from_rotation(rot_axis(&self.axis, q)),
        }
    }
}

/// A closed-loop robot: the spanning tree, its cut joints, and which tree joints are active.
///
/// Coordinates: `q_t` (length `tree.dof()`, the tree's joints in its order), `q_c` (one per cut
/// joint, in loop order); the robot's coordinates are the active entries of `q_t`
/// ([`active`](Self::active)), the passive ones ([`passive`](Self::passive)) and `q_c` are solved.
#[derive(Clone, Debug)]
pub struct ClosedLoopRobot {
    tree: Robot,
    loops: Vec<LoopClosure>,
    active: Vec<usize>,
    passive: Vec<usize>,
    /// Initial guess of the passive solution: passive tree joints, then cut joints.
    guess: Vec<Real>,
}

impl ClosedLoopRobot {
    /// Resolves `specs` onto `tree` (whose joints' [`Drive::actuated`](super::Drive) flags choose the
    /// active joints).
    ///
    /// # Errors
    /// [`ModelError::Invalid`] when a cut joint names a link the tree does not have, has a zero axis
    /// or non-finite placement, is actuated, joins a link to itself, or when no joint is active.
    pub fn new(tree: Robot, specs: &[LoopSpec]) -> Result<Self, ModelError> {
        let file = tree.source().to_string();
        let mut loops = Vec::with_capacity(specs.len());
        for spec in specs {
            let element = format!("cut joint \"{}\"", spec.name);
            let (body_a, x_a) = resolve(&tree, &spec.link_a, &file, &element)?;
            let (body_b, x_b) = resolve(&tree, &spec.link_b, &file, &element)?;
            let norm = spec.axis.norm();
            if !(norm.is_finite() && norm > 0.0) {
                return Err(ModelError::invalid(&file, element, "its axis is zero or not finite", "give a unit axis"));
            }
            let finite = |t: &Transform| t.rot.iter().chain(t.trans.iter()).all(|x| x.is_finite());
            if !finite(&spec.a_x_joint) || !finite(&spec.b_x_frame) {
                return Err(ModelError::invalid(
                    &file,
                    element,
                    "its placement is not finite",
                    "give finite geometric parameters",
                ));
            }
            if spec.actuated {
                return Err(ModelError::invalid(
                    &file,
                    element,
                    "the cut joint of a loop is actuated (mu = 1): resgen models the actuators on the tree's joints",
                    "set mu = 0 for the cut joint and mu = 1 for the tree joint that carries the actuator",
                ));
            }
            if body_a == body_b {
                return Err(ModelError::invalid(
                    &file,
                    element,
                    format!("it joins link {} to a link of the same rigid body ({})", spec.link_a, spec.link_b),
                    "a cut joint must close a loop between two different bodies",
                ));
            }
            loops.push(LoopClosure {
                name: spec.name.clone(),
                kind: spec.kind,
                body_a,
                a_x_joint: x_a.compose(&spec.a_x_joint),
                axis: spec.axis / norm,
                body_b,
                b_x_frame: x_b.compose(&spec.b_x_frame),
            });
        }
        if let Some(b) = tree.bodies().iter().find(|b| b.external_wrench != crate::spatial::Force::zero()) {
            return Err(ModelError::invalid(
                &file,
                format!("link \"{}\"", b.name),
                "an external wrench (FX … CZ) on a link of a closed-loop robot: the reduced model does not apply them",
                "set the link's FX, FY, FZ, CX, CY, CZ to 0 (or model the robot as an open tree)",
            ));
        }
        let active: Vec<usize> = (0..tree.dof()).filter(|&i| tree.joints()[i].drive.actuated).collect();
        let passive: Vec<usize> = (0..tree.dof()).filter(|&i| !tree.joints()[i].drive.actuated).collect();
        if active.is_empty() {
            return Err(ModelError::invalid(
                &file,
                "robot",
                "no joint is active (every mu is 0): a closed-loop robot's coordinates are its active joints",
                "set mu = 1 for the actuated joints",
            ));
        }
        let mut tree = tree;
        for &j in &passive {
            let joint = &tree.joints[j];
            if joint.drive.viscous_friction != 0.0 || joint.drive.coulomb_friction != 0.0 {
                let message =
                    "passive joint of a closed loop with friction (FV, FS): the reduced model and the observers \
                               take friction on the active joints only, so this joint's is left out"
                        .to_string();
                tree.warnings.push(crate::error::Warning { element: format!("joint \"{}\"", joint.name), message });
            }
        }
        let guess = vec![0.0; passive.len() + loops.len()];
        let robot = ClosedLoopRobot { tree, loops, active, passive, guess };
        if let Some(&j) = robot.passive.iter().find(|&&j| robot.loops_of_body(j).is_empty()) {
            return Err(ModelError::invalid(
                &file,
                format!("joint \"{}\"", robot.tree.joints()[j].name),
                "the joint is passive (mu = 0) but on no loop, so nothing determines its motion",
                "make it active (mu = 1), or lock it",
            ));
        }
        Ok(robot)
    }

    /// The initial guess of the passive solution (the assembly branch the solution starts from):
    /// the passive tree joints' values ([`passive`](Self::passive) order), then the cut joints'
    /// (0 for every joint unless set by [`with_assembly`](Self::with_assembly)).
    pub fn initial_guess(&self) -> &[Real] {
        &self.guess
    }

    /// The robot with the initial guess of the passive solution set for the named passive tree
    /// joints and cut joints (`NAME = VALUE` in rad or m; the others keep theirs): which assembly of
    /// the mechanism (e.g. a parallelogram or its crossed twin) the solution starts from.
    ///
    /// # Errors
    /// [`ModelError::Invalid`] for a name that is not a passive or cut joint, or a non-finite value.
    pub fn with_assembly(mut self, values: &[(String, Real)]) -> Result<Self, ModelError> {
        for (name, value) in values {
            let element = format!("--assembly {name}={value}");
            if !value.is_finite() {
                return Err(ModelError::invalid(
                    self.tree.source(),
                    element,
                    "the value is not finite",
                    "give a number",
                ));
            }
            let slot = self
                .passive
                .iter()
                .position(|&j| self.tree.joints()[j].name == *name)
                .or_else(|| self.loops.iter().position(|c| c.name == *name).map(|l| self.passive.len() + l));
            let Some(slot) = slot else {
                let mut names: Vec<&str> = self.passive.iter().map(|&j| self.tree.joints()[j].name.as_str()).collect();
                names.extend(self.loops.iter().map(|c| c.name.as_str()));
                return Err(ModelError::invalid(
                    self.tree.source(),
                    element,
                    format!("`{name}` is not a passive or cut joint"),
                    format!("name one of {}", names.join(", ")),
                ));
            };
            self.guess[slot] = *value;
        }
        Ok(self)
    }

    /// The spanning tree (every tree joint a coordinate; cut joints absent).
    pub fn tree(&self) -> &Robot {
        &self.tree
    }

    /// The cut joints, in loop order.
    pub fn loops(&self) -> &[LoopClosure] {
        &self.loops
    }

    /// Indices (into the tree's joints) of the active joints: the robot's coordinates, in order.
    pub fn active(&self) -> &[usize] {
        &self.active
    }

    /// Indices (into the tree's joints) of the passive tree joints.
    pub fn passive(&self) -> &[usize] {
        &self.passive
    }

    /// Number of degrees of freedom: the active joints.
    pub fn dof(&self) -> usize {
        self.active.len()
    }

    /// Robot name.
    pub fn name(&self) -> &str {
        self.tree.name()
    }

    /// The loops (by index) whose cycle contains tree body `body`: the body lies on the tree path
    /// between the loop's two bodies (their lowest common ancestor included).
    pub fn loops_of_body(&self, body: usize) -> Vec<usize> {
        (0..self.loops.len())
            .filter(|&l| {
                let c = &self.loops[l];
                let on = |b: Option<usize>| b.is_some_and(|b| self.tree.is_ancestor_or_self(body, b));
                match (on(c.body_a), on(c.body_b)) {
                    (true, true) => self.lowest_common_ancestor(c.body_a, c.body_b) == Some(body),
                    (x, y) => x != y,
                }
            })
            .collect()
    }

    /// The lowest body that is an ancestor-or-self of both `a` and `b` (`None`: the root).
    fn lowest_common_ancestor(&self, a: Option<usize>, b: Option<usize>) -> Option<usize> {
        let b = b?;
        let mut k = a;
        while let Some(j) = k {
            if self.tree.is_ancestor_or_self(j, b) {
                return Some(j);
            }
            k = self.tree.parent(j);
        }
        None
    }
}

/// The body carrying link `link` of `tree` and the link's frame in that body's frame.
fn resolve(tree: &Robot, link: &str, file: &str, element: &str) -> Result<(Option<usize>, Transform), ModelError> {
    if link == tree.root_name() {
        return Ok((None, Transform::identity()));
    }
    match tree.frame_index(link) {
        Some(f) => {
            let frame = &tree.frames()[f];
            Ok((frame.body, frame.body_x_frame))
        }
        None => Err(ModelError::invalid(
            file,
            element,
            format!("it names link \"{link}\", which the robot does not have"),
            "name a link of the tree",
        )),
    }
}
