//! Lagrange's equations `τ = d/dt(∂T/∂q̇) − ∂T/∂q + ∂U/∂q = M q̈ + Ṁ q̇ − Sᵀq̇ + g` (Siciliano et al.
//! 2009, ch. 7), with `M q̈` and `Ṁ q̇` as tangent derivatives of the momentum `p = M q̇`, so that
//! `S q̇ = Ṁ q̇ − Sᵀ q̇` needs neither `M`'s derivatives nor `S`.

use super::energy::Gradients;
use crate::ir::{ExprId, Graph, VarId};
use crate::passes::diff::Derivative;

/// The velocity terms and the inverse dynamics.
pub(super) struct InverseDynamics {
    /// `S q̇ = Ṁ q̇ − Sᵀ q̇`.
    pub coriolis_vector: Vec<ExprId>,
    /// `τ = M q̈ + S q̇ + g`.
    pub inverse_dynamics: Vec<ExprId>,
}

/// `Ṁ q̇ = d p/dt` along `q̇` (`tangent`, the time derivative `Σ_k q̇_k ∂/∂q_k`, whose memo the
/// Christoffel matrix reuses), `M q̈ = ∂p/∂q̇` along `q̈` (`p` is linear in `q̇`), then
/// `S q̇ = Ṁ q̇ − Sᵀ q̇` and `τ = M q̈ + S q̇ + g`.
pub(super) fn inverse_dynamics(
    g: &mut Graph,
    tangent: &mut Derivative,
    grad: &Gradients,
    qd: &[VarId],
    qdd_e: &[ExprId],
) -> InverseDynamics {
    let mdot_qd: Vec<ExprId> = grad.momentum.iter().map(|&p| tangent.of(g, p)).collect();
    let along_qdd: Vec<(VarId, ExprId)> = qd.iter().copied().zip(qdd_e.iter().copied()).collect();
    let mut accel = Derivative::directional(&along_qdd);
    let m_qdd: Vec<ExprId> = grad.momentum.iter().map(|&p| accel.of(g, p)).collect();
    let coriolis_vector: Vec<ExprId> =
        mdot_qd.iter().zip(&grad.coriolis_transpose_qd).map(|(&a, &b)| g.sub(a, b)).collect();
    let inverse_dynamics: Vec<ExprId> = (0..qd.len())
        .map(|i| {
            let a = g.add(m_qdd[i], coriolis_vector[i]);
            g.add(a, grad.gravity[i])
        })
        .collect();
    InverseDynamics { coriolis_vector, inverse_dynamics }
}
