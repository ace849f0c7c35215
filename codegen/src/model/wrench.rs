//! The joint torque of the links' known external wrenches, by the transposed geometric Jacobians:
//! `τ_e(q) = Σ_b J_b(q)ᵀ [R_b f_b; R_b m_b]`, with `J_b` the world Jacobian of body `b`'s frame
//! origin (Siciliano et al. 2009, eq. 3.30, rows `[v; ω]`) and `f_b`, `m_b` the force and the moment
//! about that origin that the body exerts on its environment, given in its frame
//! ([`Body::external_wrench`](resgen_runtime::model::Body)) and rotated to world axes by
//! `R_b = world_R_b(q)` — the statics of Siciliano et al. 2009, eq. 3.111 (`τ = Jᵀ γ`), with
//! openSYMORO's sign: the wrench is exerted by the link, so the motors supply `+Jᵀ w`
//! (`compute_joint_wrench` in `pysymoro/nealgos.py` adds `Fex`, `Nex` to the link's own wrench).

use resgen_runtime::Robot;
use resgen_runtime::spatial::Force;

use super::kinematics::geometric_jacobian;
use super::sym::{self, STransform};
use crate::ir::{ExprId, Graph};

/// `τ_e(q)` (length `n`) from the symbolic body poses, or `None` when no body has an external
/// wrench (the crate then has no `external_wrench_torque`).
pub(super) fn external_wrench_torque(g: &mut Graph, robot: &Robot, body_poses: &[STransform]) -> Option<Vec<ExprId>> {
    if !robot.has_external_wrenches() {
        return None;
    }
    let mut terms: Vec<Vec<ExprId>> = vec![Vec::new(); robot.dof()];
    for (b, body) in robot.bodies().iter().enumerate() {
        let w = &body.external_wrench;
        if *w == Force::zero() {
            continue;
        }
        let x = &body_poses[b];
        let (f_body, m_body) = (sym::cvec(g, &w.lin), sym::cvec(g, &w.ang));
        let f = sym::matvec(g, &x.rot, &f_body);
        let m = sym::matvec(g, &x.rot, &m_body);
        let jac = geometric_jacobian(g, robot, body_poses, Some(b), &x.trans);
        for (column, t) in jac.iter().zip(terms.iter_mut()) {
            let (v, omega) = ([column[0], column[1], column[2]], [column[3], column[4], column[5]]);
            t.push(sym::dot3(g, &v, &f));
            t.push(sym::dot3(g, &omega, &m));
        }
    }
    Some(terms.into_iter().map(|t| g.sum(t)).collect())
}
