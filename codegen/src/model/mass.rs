//! The joint-space inertia matrix `M(q) = Σ_i J_iᵀ I_i J_i + diag(IA)` from body-frame spatial
//! Jacobians (Siciliano et al. 2009, eq. 7.32 in spatial form) and the rotor inertias reflected on
//! the joints (openSYMORO's `IA`; Khalil & Dombre 2002, ch. 9).

use resgen_runtime::Robot;
use resgen_runtime::model::JointKind;
use resgen_runtime::spatial::Vec3;

use super::sym::{self, SInertia, SMotion, STransform};
use crate::ir::{ExprId, Graph};

/// Motion subspace `S_i` of a joint in its body frame, as constants: `[a; 0]` for a rotational
/// joint about the unit axis `a`, `[0; a]` for a prismatic one.
pub(super) fn subspace(g: &mut Graph, axis: &Vec3, kind: JointKind) -> SMotion {
    let a = sym::cvec(g, axis);
    let z = sym::zero3(g);
    if kind.is_rotational() { SMotion { ang: a, lin: z } } else { SMotion { ang: z, lin: a } }
}

/// The body-frame spatial Jacobian of every body: the nonzero columns `(j, ^iX_j S_j)` for the
/// joints `j` on the path from body `i` to the base, built outward as `J_i = [^iX_p J_p, S_i]`.
fn body_jacobians(
    g: &mut Graph,
    robot: &Robot,
    parent_x_body: &[STransform],
    subspaces: &[SMotion],
) -> Vec<Vec<(usize, SMotion)>> {
    let n = robot.dof();
    let mut body_jac: Vec<Vec<(usize, SMotion)>> = Vec::with_capacity(n);
    for i in 0..n {
        let mut cols: Vec<(usize, SMotion)> = match robot.joints()[i].parent {
            Some(p) => body_jac[p].iter().map(|(j, m)| (*j, sym::inv_act_motion(g, &parent_x_body[i], m))).collect(),
            None => Vec::new(),
        };
        cols.push((i, subspaces[i]));
        body_jac.push(cols);
    }
    body_jac
}

/// `M(q) = Σ_i J_iᵀ I_i J_i` (row-major `n × n`, symmetric by construction) with the body-frame
/// spatial Jacobians `J_i` (columns `^iX_j S_j`) and the constant spatial inertias `I_i` of the
/// bodies: entry `M_ab` sums `(^iX_a S_a) · I_i (^iX_b S_b)` over the bodies `i` that both joints
/// `a` and `b` move.
pub(super) fn mass_matrix(
    g: &mut Graph,
    robot: &Robot,
    parent_x_body: &[STransform],
    inertias: &[SInertia],
    subspaces: &[SMotion],
) -> Vec<ExprId> {
    let n = robot.dof();
    let body_jac = body_jacobians(g, robot, parent_x_body, subspaces);
    let mut m_terms: Vec<Vec<ExprId>> = vec![Vec::new(); n * n];
    for (i, joint) in robot.joints().iter().enumerate() {
        if joint.drive.rotor_inertia != 0.0 {
            let ia = g.constant(joint.drive.rotor_inertia);
            m_terms[i * n + i].push(ia);
        }
    }
    for i in 0..n {
        let forces: Vec<SMotion> = body_jac[i].iter().map(|(_, s)| sym::inertia_mul(g, &inertias[i], s)).collect();
        for (a, (ja, sa)) in body_jac[i].iter().enumerate() {
            for (jb, fb) in body_jac[i].iter().map(|x| x.0).zip(&forces).take(a + 1) {
                let t = sym::motion_dot(g, sa, fb);
                m_terms[ja * n + jb].push(t);
            }
        }
    }
    let mut mass_matrix = vec![g.zero(); n * n];
    for r in 0..n {
        for c in 0..=r {
            let terms = std::mem::take(&mut m_terms[r * n + c]);
            let e = g.sum(terms);
            mass_matrix[r * n + c] = e;
            mass_matrix[c * n + r] = e;
        }
    }
    mass_matrix
}
