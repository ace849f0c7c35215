//! Composite-rigid-body algorithm: the joint-space inertia matrix `M(q)`.
//!
//! Source: Featherstone, RBDA (2008) §6.2, Table 6.2. Composite inertias
//! `I^c_i = I_i + Σ_{children c} iX*_c I^c_c cX_i` are accumulated inward; then
//! `M_ii = S_iᵀ I^c_i S_i` and, walking from `i` to the root, `M_ij = M_ji = S_jᵀ (jX*_i I^c_i S_i)`.
//! The rotor inertia reflected on each joint ([`Drive::rotor_inertia`](crate::model::Drive),
//! openSYMORO's `IA`) adds to the diagonal, `M_ii += IA_i` (Khalil & Dombre 2002, ch. 9: the
//! rotor's kinetic energy `½ IA_i q̇_i²`, its gyroscopic coupling neglected).

use nalgebra::DMatrix;

use super::{Data, fk, motion_subspace};
use crate::Robot;
use crate::dynamics::{DimensionError, check_len};
use crate::spatial::Real;

/// Joint-space inertia matrix `M(q)` (`n × n`, symmetric positive definite for a well-posed
/// robot; rotor inertias `IA` on the diagonal) for joint positions `q` (length `n`).
///
/// # Errors
/// When `q` does not have length `n`.
pub fn mass_matrix<'d>(robot: &Robot, data: &'d mut Data, q: &[Real]) -> Result<&'d DMatrix<Real>, DimensionError> {
    check_len("q", q.len(), robot.dof())?;
    fk::forward_kinematics(robot, data, q)?;
    let n = robot.dof();
    for i in 0..n {
        data.ic[i] = robot.bodies()[i].inertia;
    }
    for i in (0..n).rev() {
        if let Some(p) = robot.joints()[i].parent {
            let t = data.ic[i].transformed(&data.parent_x_body[i]);
            data.ic[p] += t;
        }
    }
    // Entries of bodies on different branches stay zero.
    data.mass_matrix.fill(0.0);
    for i in 0..n {
        let mut f = data.ic[i].mul_motion(&motion_subspace(robot, i));
        data.mass_matrix[(i, i)] = motion_subspace(robot, i).dot(&f) + robot.joints()[i].drive.rotor_inertia;
        let mut j = i;
        while let Some(p) = robot.joints()[j].parent {
            f = data.parent_x_body[j].act_force(&f);
            j = p;
            let m = motion_subspace(robot, j).dot(&f);
            data.mass_matrix[(i, j)] = m;
            data.mass_matrix[(j, i)] = m;
        }
    }
    Ok(&data.mass_matrix)
}
