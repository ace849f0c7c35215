//! Forward kinematics: the pose of every body and named frame in the world.
//!
//! Source: Featherstone, RBDA (2008) §4.1, the outward recursion
//! `world_x_i = world_x_parent(i) · parent_x_i(q_i)`, with `parent_x_i(q) = placement_i · motion_i(q)`.

use super::Data;
use crate::Robot;
use crate::dynamics::{DimensionError, check_len};
use crate::spatial::{Real, Transform};

/// Computes `data.parent_x_body` and `data.world_x_body` for joint positions `q` (length `n`).
///
/// # Errors
/// When `q.len() != robot.dof()`.
///
/// # Example
/// ```
/// use resgen_runtime::{algorithms::{Data, fk}, parse};
/// let robot = parse::dh::from_str(r#"
/// name = "r"
/// convention = "modified"
/// [[link]]
/// joint = "revolute"
/// a = 0.0
/// alpha = 0.0
/// d = 0.0
/// [[link]]
/// joint = "revolute"
/// a = 0.5
/// alpha = 0.0
/// d = 0.0
/// "#, "r.toml").unwrap();
/// let mut data = Data::new(&robot);
/// fk::forward_kinematics(&robot, &mut data, &[std::f64::consts::FRAC_PI_2, 0.0]).unwrap();
/// // Link 2's origin sits 0.5 m along link 1's x axis, which points along world y.
/// assert!((data.world_x_body[1].trans.y - 0.5).abs() < 1e-12);
/// ```
pub fn forward_kinematics(robot: &Robot, data: &mut Data, q: &[Real]) -> Result<(), DimensionError> {
    check_len("q", q.len(), robot.dof())?;
    for (i, joint) in robot.joints().iter().enumerate() {
        let x = joint.parent_x_body(q[i]);
        data.parent_x_body[i] = x;
        data.world_x_body[i] = match joint.parent {
            Some(p) => data.world_x_body[p].compose(&x),
            None => robot.world_x_root().compose(&x),
        };
    }
    Ok(())
}

/// World pose of a body's frame or of the root, after [`forward_kinematics`].
#[inline]
pub fn world_x_body(robot: &Robot, data: &Data, body: Option<usize>) -> Transform {
    match body {
        Some(b) => data.world_x_body[b],
        None => *robot.world_x_root(),
    }
}

/// World pose of named frame `frame` (index into [`Robot::frames`]), after [`forward_kinematics`].
pub fn frame_pose(robot: &Robot, data: &Data, frame: usize) -> Transform {
    let f = &robot.frames()[frame];
    world_x_body(robot, data, f.body).compose(&f.body_x_frame)
}
