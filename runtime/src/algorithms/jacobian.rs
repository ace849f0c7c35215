//! Geometric Jacobians of frame origins and of points on bodies.
//!
//! Source: Siciliano, Sciavicco, Villani, Oriolo, *Robotics: Modelling, Planning and Control*
//! (2009), eq. (3.30): column `j` of the Jacobian of point `p` on body `b` is
//! `[z_j × (p − o_j); z_j]` for a rotational joint `j` that is an ancestor of (or is) `b`, `[z_j; 0]`
//! for a prismatic one and zero otherwise, with `z_j` the world joint axis and `o_j` the joint-frame
//! origin. Rows are `[v; ω]` in world axes, i.e. Pinocchio's `LOCAL_WORLD_ALIGNED` frame Jacobian.

use nalgebra::DMatrix;

use super::{Data, fk};
use crate::Robot;
use crate::dynamics::{DimensionError, check_len};
use crate::spatial::{Real, Vec3};

/// Writes into `out` (`6 × n`) the Jacobian of the world point `p_world` rigidly attached to
/// `body` (`None`: the root, giving zeros). Needs [`fk::forward_kinematics`] first.
///
/// # Errors
/// When `out` is not `6 × n`.
pub fn point_jacobian_world(
    robot: &Robot,
    data: &Data,
    body: Option<usize>,
    p_world: &Vec3,
    out: &mut DMatrix<Real>,
) -> Result<(), DimensionError> {
    check_len("out rows", out.nrows(), 6)?;
    check_len("out columns", out.ncols(), robot.dof())?;
    out.fill(0.0);
    let mut k = body;
    while let Some(j) = k {
        let x = &data.world_x_body[j];
        let joint = &robot.joints()[j];
        let z = x.rot * joint.axis;
        if joint.kind.is_rotational() {
            let v = z.cross(&(p_world - x.trans));
            out.fixed_view_mut::<3, 1>(0, j).copy_from(&v);
            out.fixed_view_mut::<3, 1>(3, j).copy_from(&z);
        } else {
            out.fixed_view_mut::<3, 1>(0, j).copy_from(&z);
        }
        k = joint.parent;
    }
    Ok(())
}

/// Jacobian of the point `p_body` (body-frame coordinates) of `body`, into `out` (`6 × n`).
/// Needs [`fk::forward_kinematics`] first.
///
/// # Errors
/// When `out` is not `6 × n`.
pub fn point_jacobian(
    robot: &Robot,
    data: &Data,
    body: Option<usize>,
    p_body: &Vec3,
    out: &mut DMatrix<Real>,
) -> Result<(), DimensionError> {
    let p = fk::world_x_body(robot, data, body).transform_point(p_body);
    point_jacobian_world(robot, data, body, &p, out)
}

/// Jacobian of the origin of named frame `frame` into `data.jacobian` (`6 × n`), rows `[v; ω]`,
/// world axes. Needs [`fk::forward_kinematics`] first.
pub fn frame_jacobian<'d>(robot: &Robot, data: &'d mut Data, frame: usize) -> &'d DMatrix<Real> {
    let p = fk::frame_pose(robot, data, frame).trans;
    let body = robot.frames()[frame].body;
    let mut out = std::mem::replace(&mut data.jacobian, DMatrix::zeros(0, 0));
    // `out` has the right shape by construction of `Data`.
    let _ = point_jacobian_world(robot, data, body, &p, &mut out);
    data.jacobian = out;
    &data.jacobian
}
