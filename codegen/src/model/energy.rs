//! The energies of the Lagrangian and their gradients: `T` from symbolic body velocities, `U` from
//! the centres of mass, and by reverse-mode differentiation `p = ∂T/∂q̇`, `Sᵀq̇ = ∂T/∂q`,
//! `g = ∂U/∂q`, `β = g − Sᵀq̇` (ARCHITECTURE.md principle 2: the fused residual kernel).

use resgen_runtime::Robot;

use super::sym::{self, SInertia, SMotion, STransform};
use crate::ir::{ExprId, Graph, VarId};
use crate::passes::diff::gradient;

/// The kinetic energy `T = ½ Σ_i v_iᵀ I_i v_i + ½ Σ_i IA_i q̇_i²` (Siciliano et al. 2009, ch. 7,
/// in spatial form, and the rotor inertias reflected on the joints, openSYMORO's `IA`) with the
/// symbolic body velocities `v_i = ^iX_p v_p + S_i q̇_i` built outward from the base.
pub(super) fn kinetic_energy(
    g: &mut Graph,
    robot: &Robot,
    parent_x_body: &[STransform],
    inertias: &[SInertia],
    subspaces: &[SMotion],
    qd_e: &[ExprId],
) -> ExprId {
    let n = robot.dof();
    let mut v: Vec<SMotion> = Vec::with_capacity(n);
    let mut t_terms = Vec::with_capacity(n);
    for i in 0..n {
        let sq = SMotion {
            ang: sym::scale3(g, qd_e[i], &subspaces[i].ang),
            lin: sym::scale3(g, qd_e[i], &subspaces[i].lin),
        };
        let vi = match robot.joints()[i].parent {
            Some(p) => {
                let vp = sym::inv_act_motion(g, &parent_x_body[i], &v[p]);
                SMotion { ang: sym::add3(g, &vp.ang, &sq.ang), lin: sym::add3(g, &vp.lin, &sq.lin) }
            }
            None => sq,
        };
        let iv = sym::inertia_mul(g, &inertias[i], &vi);
        t_terms.push(sym::motion_dot(g, &vi, &iv));
        v.push(vi);
        let ia = robot.joints()[i].drive.rotor_inertia;
        if ia != 0.0 {
            let (c, sq) = (g.constant(ia), g.mul(qd_e[i], qd_e[i]));
            t_terms.push(g.mul(c, sq));
        }
    }
    let twice_t = g.sum(t_terms);
    let half = g.constant(0.5);
    g.mul(half, twice_t)
}

/// The potential energy `U = −Σ_i m_i gᵀ p_{c,i}` (Siciliano et al. 2009, eq. 7.26) with the
/// world centre of mass `m_i p_{c,i} = R_i h_i + m_i t_i` of each body (`h_i = m_i c_i`, the first
/// moment of mass in body coordinates).
pub(super) fn potential_energy(
    g: &mut Graph,
    robot: &Robot,
    body_poses: &[STransform],
    inertias: &[SInertia],
) -> ExprId {
    let grav = sym::cvec(g, &robot.gravity());
    let mut u_terms = Vec::with_capacity(body_poses.len());
    for (i, x) in body_poses.iter().enumerate() {
        // m p_c = R h + m t
        let rh = sym::matvec(g, &x.rot, &inertias[i].h);
        let mt = sym::scale3(g, inertias[i].mass, &x.trans);
        let mp = sym::add3(g, &rh, &mt);
        u_terms.push(sym::dot3(g, &grav, &mp));
    }
    let minus_u = g.sum(u_terms);
    g.neg(minus_u)
}

/// The gradients of the energies that the momentum residual needs.
pub(super) struct Gradients {
    /// Generalized momentum `p = ∂T/∂q̇ = M q̇`.
    pub momentum: Vec<ExprId>,
    /// `Sᵀ q̇ = ∂T/∂q` (`(Sᵀq̇)_i = ½ q̇ᵀ ∂M/∂q_i q̇`).
    pub coriolis_transpose_qd: Vec<ExprId>,
    /// `g = ∂U/∂q`.
    pub gravity: Vec<ExprId>,
    /// `β = g − Sᵀ q̇ = ∂(U − T)/∂q`.
    pub beta: Vec<ExprId>,
}

/// `p = ∂T/∂q̇` and `Sᵀq̇ = ∂T/∂q` in one reverse sweep over `T`, `g = ∂U/∂q` in another, and
/// `β = g − Sᵀq̇` (ARCHITECTURE.md principle 2; Griewank & Walther 2008, §3.2 for the reverse mode).
pub(super) fn gradients(g: &mut Graph, t: ExprId, u: ExprId, q: &[VarId], qd: &[VarId]) -> Gradients {
    let n = q.len();
    let dt = gradient(g, t, &[qd.to_vec(), q.to_vec()].concat());
    let momentum = dt[..n].to_vec();
    let coriolis_transpose_qd = dt[n..].to_vec();
    let gravity = gradient(g, u, q);
    let beta: Vec<ExprId> = gravity.iter().zip(&coriolis_transpose_qd).map(|(&a, &b)| g.sub(a, b)).collect();
    Gradients { momentum, coriolis_transpose_qd, gravity, beta }
}
