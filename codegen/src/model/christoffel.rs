//! The Coriolis matrix in Christoffel form, `S_ij = Σ_k c_ijk q̇_k` with `c_ijk = ½ (∂M_ij/∂q_k +
//! ∂M_ik/∂q_j − ∂M_jk/∂q_i)` (Siciliano et al. 2009, eq. 7.45), so that `Ṁ = S + Sᵀ` holds exactly
//! (ARCHITECTURE.md principle 2).

use crate::ir::{ExprId, Graph, VarId};
use crate::passes::diff::Derivative;

/// `S(q, q̇)`, row-major `n × n`, evaluated as `S = ½ (Ṁ + ∂p/∂q − (∂p/∂q)ᵀ)`: with `p = M q̇`,
/// `Σ_k ∂M_ik/∂q_j q̇_k = ∂p_i/∂q_j`, so the Christoffel sum is
/// `S_ij = ½ Σ_k (∂M_ij/∂q_k + ∂M_ik/∂q_j − ∂M_jk/∂q_i) q̇_k = ½ (Ṁ_ij + ∂p_i/∂q_j − ∂p_j/∂q_i)`,
/// with `Ṁ` the tangent derivative of `M` along `q̇` (`tangent`): O(n²) derivative work instead of
/// n³.
pub(super) fn coriolis_matrix(
    g: &mut Graph,
    tangent: &mut Derivative,
    mass_matrix: &[ExprId],
    momentum: &[ExprId],
    q: &[VarId],
) -> Vec<ExprId> {
    let n = q.len();
    let dp: Vec<Vec<ExprId>> = q
        .iter()
        .map(|&qj| {
            let mut d = Derivative::new(qj);
            momentum.iter().map(|&p| d.of(g, p)).collect()
        })
        .collect(); // dp[j][i] = ∂p_i/∂q_j
    let half = g.constant(0.5);
    let mut s = vec![g.zero(); n * n];
    for i in 0..n {
        for j in 0..n {
            let mdot = tangent.of(g, mass_matrix[i * n + j]);
            let a = g.add(mdot, dp[j][i]);
            let b = g.sub(a, dp[i][j]);
            s[i * n + j] = g.mul(half, b);
        }
    }
    s
}
