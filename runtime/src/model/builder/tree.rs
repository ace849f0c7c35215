//! The passes of [`RobotBuilder::build`], in the order it runs them: check the names and connect the
//! links into a tree ([`Topology`]), number the joints, attach every link to a moving body, and
//! lump the links' inertias and geometry into their bodies.

use std::collections::{BTreeMap, BTreeSet};

use super::validate::{check_joint_numbers, check_link, check_transform, normalized_axis};
use super::{ChildOrder, JointSpecKind, RobotBuilder};
use crate::error::{ModelError, Warning};
use crate::model::{Body, Collision, Frame, Joint, JointKind, Limits};
use crate::spatial::{Force, Inertia, Real, Transform};

/// The links and joints of a description connected by index: the output of the first passes.
pub(super) struct Topology<'a> {
    /// Link index by name.
    pub link_index: BTreeMap<&'a str, usize>,
    /// Joints whose parent is each link (declaration order).
    pub child_joints: Vec<Vec<usize>>,
    /// The root link.
    pub root: usize,
}

/// Where a link sits once fixed joints are merged: on the moving body `body` (`None`: the root) at
/// the constant offset `body_x_link`.
#[derive(Clone, Copy, Debug)]
pub(super) struct Attachment {
    /// The body (index of its joint), or `None` for the root.
    pub body: Option<usize>,
    /// The link frame in the body frame.
    pub body_x_link: Transform,
}

/// The moving joints and their (still empty) bodies in tree order, and each link's attachment.
pub(super) struct Bodies {
    /// The moving joints, numbered as `q`.
    pub joints: Vec<Joint>,
    /// One body per moving joint, named after its child link, without inertia or geometry yet.
    pub bodies: Vec<Body>,
    /// Attachment per link (`None`: not reached from the root).
    pub attach: Vec<Option<Attachment>>,
}

/// The links' contributions lumped into the root and the bodies.
pub(super) struct Lumped {
    /// Inertia of the links merged into the root (which does not move).
    pub root_inertia: Inertia,
    /// Collision shapes of the links merged into the root.
    pub root_collisions: Vec<Collision>,
    /// Named frames, one per addressable link.
    pub frames: Vec<Frame>,
    /// The links with a non-zero external wrench merged into the root (which carries it).
    pub root_wrench_links: Vec<String>,
}

impl RobotBuilder {
    /// Pass 1: gravity and base placement are finite, and there is at least one link.
    pub(super) fn check_globals(&self) -> Result<(), ModelError> {
        if !self.gravity.iter().all(|g| g.is_finite()) {
            return Err(self.err("gravity", "a component is not finite", "give three finite numbers (m/s²)"));
        }
        check_transform(self, "base transform", &self.world_x_root)?;
        if self.links.is_empty() {
            return Err(self.err("robot", "the description has no links", "describe at least one link"));
        }
        Ok(())
    }

    /// Pass 2: every link has a unique, non-empty name and a valid inertia (warnings for inertias
    /// that are usable but unphysical); returns the link indices by name.
    pub(super) fn index_links(&self, warnings: &mut Vec<Warning>) -> Result<BTreeMap<&str, usize>, ModelError> {
        let mut link_index: BTreeMap<&str, usize> = BTreeMap::new();
        for (i, l) in self.links.iter().enumerate() {
            if l.name.is_empty() {
                return Err(self.err(
                    format!("link #{}", i + 1),
                    "the link has no name",
                    "give every link a unique name",
                ));
            }
            if link_index.insert(&l.name, i).is_some() {
                return Err(self.err(
                    format!("link \"{}\"", l.name),
                    "two links have this name",
                    "rename one of them: link names must be unique",
                ));
            }
            check_link(self, l, warnings)?;
        }
        Ok(link_index)
    }

    /// Pass 3: every joint has a unique name, existing and distinct parent and child links, valid
    /// numbers, and no link has two parents; then there is exactly one root link.
    pub(super) fn connect<'a>(&'a self, link_index: BTreeMap<&'a str, usize>) -> Result<Topology<'a>, ModelError> {
        let mut joint_names = BTreeSet::new();
        let mut parent_joint: Vec<Option<usize>> = vec![None; self.links.len()];
        let mut child_joints: Vec<Vec<usize>> = vec![Vec::new(); self.links.len()];
        for (k, j) in self.joints.iter().enumerate() {
            let element = format!("joint \"{}\"", j.name);
            if j.name.is_empty() {
                return Err(self.err(
                    format!("joint #{}", k + 1),
                    "the joint has no name",
                    "give every joint a unique name",
                ));
            }
            if !joint_names.insert(j.name.as_str()) {
                return Err(self.err(
                    element,
                    "two joints have this name",
                    "rename one of them: joint names must be unique",
                ));
            }
            let Some(&p) = link_index.get(j.parent.as_str()) else {
                return Err(self.err(
                    element,
                    format!("its parent link \"{}\" does not exist", j.parent),
                    "declare that link or correct the parent name",
                ));
            };
            let Some(&c) = link_index.get(j.child.as_str()) else {
                return Err(self.err(
                    element,
                    format!("its child link \"{}\" does not exist", j.child),
                    "declare that link or correct the child name",
                ));
            };
            if p == c {
                return Err(self.err(element, "its parent and child are the same link", "connect two different links"));
            }
            if let Some(other) = parent_joint[c] {
                return Err(self.err(
                    element,
                    format!(
                        "link \"{}\" is already the child of joint \"{}\": two parents make a closed loop",
                        j.child, self.joints[other].name
                    ),
                    "closed kinematic loops are not supported; remove one of the joints (cut the loop)",
                ));
            }
            check_transform(self, &element, &j.origin)?;
            if let JointSpecKind::Moving(_) = j.kind {
                normalized_axis(&self.source, j)?;
            }
            check_joint_numbers(self, j)?;
            parent_joint[c] = Some(k);
            child_joints[p].push(k);
        }
        let root = self.single_root(&parent_joint)?;
        Ok(Topology { link_index, child_joints, root })
    }

    /// The one link without a parent joint.
    fn single_root(&self, parent_joint: &[Option<usize>]) -> Result<usize, ModelError> {
        let roots: Vec<usize> = (0..self.links.len()).filter(|&i| parent_joint[i].is_none()).collect();
        if roots.is_empty() {
            return Err(self.err(
                "robot",
                "every link has a parent joint, so the joints form a closed loop",
                "make one link the root (no joint may name it as its child)",
            ));
        }
        if roots.len() > 1 {
            let names: Vec<String> = roots.iter().map(|&i| format!("\"{}\"", self.links[i].name)).collect();
            return Err(self.err(
                "robot",
                format!("the description has {} root links: {}", roots.len(), names.join(", ")),
                "connect every link to one root with joints (e.g. add fixed joints to a common base link)",
            ));
        }
        Ok(roots[0])
    }

    /// Pass 4: the joints in tree order (as [`ChildOrder`] says); an error when some joints are
    /// not reached from the root (a loop of their own).
    pub(super) fn joint_order(&self, topology: &mut Topology<'_>) -> Result<Vec<usize>, ModelError> {
        let order = match self.order {
            ChildOrder::DepthFirstByName => self.depth_first_by_name(topology),
            ChildOrder::Declaration => self.declaration_order(topology)?,
        };
        if order.len() != self.joints.len() {
            // Links never reached from the root lie on a cycle of their own.
            let reached: BTreeSet<usize> = order.iter().copied().collect();
            let lost: Vec<String> = (0..self.joints.len())
                .filter(|k| !reached.contains(k))
                .map(|k| format!("\"{}\"", self.joints[k].name))
                .collect();
            return Err(self.err(
                "robot",
                format!("joints {} form a closed loop not connected to the root", lost.join(", ")),
                "closed kinematic loops are not supported; remove one joint of the loop",
            ));
        }
        Ok(order)
    }

    /// Depth first from the root, the children of each link sorted by joint name.
    fn depth_first_by_name(&self, topology: &mut Topology<'_>) -> Vec<usize> {
        for c in &mut topology.child_joints {
            c.sort_by(|&a, &b| self.joints[a].name.cmp(&self.joints[b].name));
        }
        let mut out = Vec::with_capacity(self.joints.len());
        let mut stack: Vec<usize> = topology.child_joints[topology.root].iter().rev().copied().collect();
        while let Some(k) = stack.pop() {
            out.push(k);
            let c = topology.link_index[self.joints[k].child.as_str()];
            stack.extend(topology.child_joints[c].iter().rev().copied());
        }
        out
    }

    /// Declaration order, after checking that every joint's parent link is reached before it.
    fn declaration_order(&self, topology: &Topology<'_>) -> Result<Vec<usize>, ModelError> {
        let mut seen = vec![false; self.links.len()];
        seen[topology.root] = true;
        for (k, j) in self.joints.iter().enumerate() {
            let p = topology.link_index[j.parent.as_str()];
            if !seen[p] {
                return Err(self.err(
                    format!("joint \"{}\"", j.name),
                    format!("its parent link \"{}\" is declared after it", j.parent),
                    "number joints so that every parent comes before its children",
                ));
            }
            seen[topology.link_index[self.joints[k].child.as_str()]] = true;
        }
        Ok((0..self.joints.len()).collect())
    }

    /// Pass 5: walks the tree in `order`; each moving joint starts a body, each fixed joint attaches
    /// its child link to its parent's body with a constant offset.
    pub(super) fn attach_bodies(&self, topology: &Topology<'_>, order: &[usize]) -> Result<Bodies, ModelError> {
        let mut attach: Vec<Option<Attachment>> = vec![None; self.links.len()];
        attach[topology.root] = Some(Attachment { body: None, body_x_link: Transform::identity() });
        let mut joints = Vec::new();
        let mut bodies: Vec<Body> = Vec::new();
        for &k in order {
            let js = &self.joints[k];
            let p = topology.link_index[js.parent.as_str()];
            let c = topology.link_index[js.child.as_str()];
            let parent = attach[p].ok_or_else(|| {
                self.err(format!("joint \"{}\"", js.name), "its parent is not connected to the root", "connect it")
            })?;
            match js.kind {
                JointSpecKind::Fixed => {
                    attach[c] =
                        Some(Attachment { body: parent.body, body_x_link: parent.body_x_link.compose(&js.origin) });
                }
                JointSpecKind::Moving(kind) => {
                    let axis = normalized_axis(&self.source, js)?;
                    let index = joints.len();
                    joints.push(Joint {
                        name: js.name.clone(),
                        kind,
                        parent: parent.body,
                        placement: parent.body_x_link.compose(&js.origin),
                        axis,
                        // A continuous joint has no position limits but keeps velocity/effort limits.
                        limits: match kind {
                            JointKind::Continuous => {
                                js.limits.map(|l| Limits { lower: Real::NEG_INFINITY, upper: Real::INFINITY, ..l })
                            }
                            _ => js.limits,
                        },
                        drive: js.drive,
                    });
                    bodies.push(Body {
                        name: self.links[c].name.clone(),
                        inertia: Inertia::zero(),
                        collisions: Vec::new(),
                        external_wrench: Force::zero(),
                    });
                    attach[c] = Some(Attachment { body: Some(index), body_x_link: Transform::identity() });
                }
            }
        }
        Ok(Bodies { joints, bodies, attach })
    }

    /// Pass 6: adds every link's inertia, geometry and external wrench (moved to the body frame,
    /// `body_X*_link w`, RBDA eq. 2.25) to its body (or the root), collects the
    /// named frames (root first, then the joints' child links in tree order), and names a body
    /// whose moving link is an internal helper (standard DH) after the first addressable link
    /// merged into it.
    pub(super) fn lump_links(&self, topology: &Topology<'_>, order: &[usize], b: &mut Bodies) -> Lumped {
        let mut root_inertia = Inertia::zero();
        let mut root_collisions = Vec::new();
        let mut frames = Vec::new();
        let mut root_wrench_links = Vec::new();
        let mut link_order: Vec<usize> = vec![topology.root];
        link_order.extend(order.iter().map(|&k| topology.link_index[self.joints[k].child.as_str()]));
        for &l in &link_order {
            let link = &self.links[l];
            let Some(Attachment { body, body_x_link }) = b.attach[l] else { continue };
            let inertia = link.inertia.transformed(&body_x_link);
            let collisions = link.collisions.iter().map(|c| Collision {
                link: c.link.clone(),
                body_x_shape: body_x_link.compose(&c.body_x_shape),
                shape: c.shape.clone(),
            });
            let wrench = body_x_link.act_force(&link.external_wrench);
            match body {
                Some(i) => {
                    b.bodies[i].inertia += inertia;
                    b.bodies[i].collisions.extend(collisions);
                    b.bodies[i].external_wrench += wrench;
                }
                None => {
                    root_inertia += inertia;
                    root_collisions.extend(collisions);
                    if link.external_wrench != Force::zero() {
                        root_wrench_links.push(format!("\"{}\"", link.name));
                    }
                }
            }
            if link.addressable {
                frames.push(Frame { name: link.name.clone(), body, body_x_frame: body_x_link });
            }
        }
        for (i, body) in b.bodies.iter_mut().enumerate() {
            let helper = self.links.iter().any(|l| l.name == body.name && !l.addressable);
            if let Some(f) = frames.iter().find(|f| f.body == Some(i)).filter(|_| helper) {
                body.name = f.name.clone();
            }
        }
        Lumped { root_inertia, root_collisions, frames, root_wrench_links }
    }
}

/// Pass 7: the children of every body, and a warning for each joint that moves only massless
/// links (its column of `M` is zero).
pub(super) fn children_and_massless_warnings(
    joints: &[Joint],
    bodies: &[Body],
    warnings: &mut Vec<Warning>,
) -> Vec<Vec<usize>> {
    let mut children = vec![Vec::new(); joints.len()];
    for (i, j) in joints.iter().enumerate() {
        if let Some(p) = j.parent {
            children[p].push(i);
        }
    }
    for (i, b) in bodies.iter().enumerate() {
        if b.inertia.mass == 0.0 && b.inertia.i_o.iter().all(|v| *v == 0.0) && children[i].is_empty() {
            warnings.push(Warning {
                element: format!("joint \"{}\"", joints[i].name),
                message: format!(
                    "moves only massless links (body \"{}\"): its column of M is zero, so M is singular",
                    b.name
                ),
            });
        }
    }
    children
}
