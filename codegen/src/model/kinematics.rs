//! Symbolic kinematics: the world pose of every body and named frame, and the geometric Jacobians
//! of frame origins and body points (Siciliano et al. 2009, ch. 2 and eq. 3.30).

use resgen_runtime::Robot;
use resgen_runtime::model::JointKind;
use resgen_runtime::spatial::Vec3;

use super::SJacobian;
use super::sym::{self, SMat3, STransform, SVec3};
use crate::ir::{ExprId, Graph, VarId};

/// The symbolic poses of a robot's bodies.
pub(super) struct Poses {
    /// `world_x_root`, the constant base placement.
    pub world_root: STransform,
    /// `parent_x_body(q_i) = placement_i · motion_i(q_i)` per body.
    pub parent_x_body: Vec<STransform>,
    /// `world_x_body = world_x_parent · parent_x_body` per body.
    pub body_poses: Vec<STransform>,
}

/// A chain of parallel rotational joints: the last joint's axis (its body frame), the summed
/// angle, and the rotation before it.
type Chain = (Vec3, VarId, SMat3);

/// Forward kinematics `world_x_i = world_x_p · placement_i · motion_i(q_i)` (the product of the
/// joint transforms: direct kinematics, Siciliano et al. 2009, ch. 2), in joint order (parents first).
///
/// World rotations of consecutive rotational joints with parallel axes are built on the summed
/// angle (openSYMORO's `C23 = cos(q2 + q3)`): with `R_world_p = B_p · Rot(a_p, θ_p)` and the
/// placement rotation `P_i` mapping `a_i` onto `a_p`, `R_world_i = B_p · P_i · Rot(a_i, θ_p + q_i)`.
pub(super) fn body_poses(g: &mut Graph, robot: &Robot, q: &[VarId], q_e: &[ExprId]) -> Poses {
    let n = robot.dof();
    let world_root = sym::ctransform(g, robot.world_x_root());
    let mut parent_x_body = Vec::with_capacity(n);
    let mut body_poses: Vec<STransform> = Vec::with_capacity(n);
    // Per body: the rotation before its accumulated joint angle, and that angle (rotational joints).
    let mut chains: Vec<Option<Chain>> = Vec::with_capacity(n);
    for (i, joint) in robot.joints().iter().enumerate() {
        let placement = sym::ctransform(g, &joint.placement);
        let motion = match joint.kind {
            JointKind::Prismatic => {
                let a = sym::cvec(g, &joint.axis);
                let trans = sym::scale3(g, q_e[i], &a);
                let one = g.one();
                let zero = g.zero();
                STransform { rot: [[one, zero, zero], [zero, one, zero], [zero, zero, one]], trans }
            }
            _ => {
                let zero = sym::zero3(g);
                STransform { rot: sym::axis_rotation(g, &joint.axis, q[i]), trans: zero }
            }
        };
        let x = sym::compose(g, &placement, &motion);
        let parent = match joint.parent {
            Some(p) => body_poses[p],
            None => world_root,
        };
        let mut pose = sym::compose(g, &parent, &x);
        let mut chain = None;
        if joint.kind.is_rotational() {
            // The rotation before this joint's own angle, as a constant-times-symbolic product.
            let parallel = joint.parent.and_then(|p| chains[p]).filter(|(axis_p, _, _)| {
                let mapped = joint.placement.rot * joint.axis;
                (mapped - axis_p).norm() < 1e-12
            });
            let (base, angle) = match parallel {
                Some((_, angle_p, base_p)) => {
                    let pl = sym::cmat(g, &joint.placement.rot);
                    (sym::matmul(g, &base_p, &pl), g.sum_var(angle_p, q[i]))
                }
                None => {
                    let pl = sym::cmat(g, &joint.placement.rot);
                    (sym::matmul(g, &parent.rot, &pl), q[i])
                }
            };
            let r = sym::axis_rotation(g, &joint.axis, angle);
            pose.rot = sym::matmul(g, &base, &r);
            chain = Some((joint.axis, angle, base));
        }
        chains.push(chain);
        body_poses.push(pose);
        parent_x_body.push(x);
    }
    Poses { world_root, parent_x_body, body_poses }
}

/// `world_x_frame = world_x_body · body_x_frame` for every named frame of the robot (frames on
/// the base use `world_x_root`).
pub(super) fn frame_poses(g: &mut Graph, robot: &Robot, poses: &Poses) -> Vec<STransform> {
    robot
        .frames()
        .iter()
        .map(|f| {
            let off = sym::ctransform(g, &f.body_x_frame);
            let base = match f.body {
                Some(b) => poses.body_poses[b],
                None => poses.world_root,
            };
            sym::compose(g, &base, &off)
        })
        .collect()
}

/// Geometric Jacobian in world axes of the world point `p` carried by `body`: column `j` is
/// `[z_j × (p − o_j); z_j]` for a rotational joint `j` on the path to the base and `[z_j; 0]` for a
/// prismatic one, zero off the path (Siciliano et al. 2009, eq. 3.30).
pub(super) fn geometric_jacobian(
    g: &mut Graph,
    robot: &Robot,
    body_poses: &[STransform],
    body: Option<usize>,
    p: &SVec3,
) -> SJacobian {
    let zero = g.zero();
    let mut cols = vec![[zero; 6]; robot.dof()];
    let mut k = body;
    while let Some(j) = k {
        let joint = &robot.joints()[j];
        let axis = sym::cvec(g, &joint.axis);
        let z = sym::matvec(g, &body_poses[j].rot, &axis);
        if joint.kind.is_rotational() {
            let r = sym::sub3(g, p, &body_poses[j].trans);
            let v = sym::cross(g, &z, &r);
            cols[j] = [v[0], v[1], v[2], z[0], z[1], z[2]];
        } else {
            cols[j] = [z[0], z[1], z[2], zero, zero, zero];
        }
        k = joint.parent;
    }
    cols
}

/// The Jacobians of the named frames' origins, and of the symbolic point `point` (body
/// coordinates) of every body, by [`geometric_jacobian`].
pub(super) fn jacobians(
    g: &mut Graph,
    robot: &Robot,
    body_poses: &[STransform],
    frame_poses: &[STransform],
    point: &[VarId; 3],
) -> (Vec<SJacobian>, Vec<SJacobian>) {
    let frame_jacobians: Vec<SJacobian> = robot
        .frames()
        .iter()
        .zip(frame_poses)
        .map(|(f, x)| geometric_jacobian(g, robot, body_poses, f.body, &x.trans))
        .collect();
    let pvars: SVec3 = [g.var_node(point[0]), g.var_node(point[1]), g.var_node(point[2])];
    let point_jacobians: Vec<SJacobian> = (0..robot.dof())
        .map(|b| {
            let pw = sym::transform_point(g, &body_poses[b], &pvars);
            geometric_jacobian(g, robot, body_poses, Some(b), &pw)
        })
        .collect();
    (frame_jacobians, point_jacobians)
}
