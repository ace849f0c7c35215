//! The dynamics functions of a generated crate: `M`, `S`, `S q̇`, `Sᵀ q̇`, `g`, `β`, the inverse
//! dynamics, the energies, and the fused residual kernel `residual_terms`.

use proc_macro2::TokenStream;
use quote::quote;

use super::emitter::{Ctx, matrix_expr, vector_expr};
use crate::ir::ExprId;

/// The public dynamics functions and the `ResidualTerms` type, in this order (which is also the
/// order of their operation counts).
pub(super) fn functions(ctx: &mut Ctx) -> TokenStream {
    let d = ctx.d;
    let n = d.n;
    let m = ctx.body("mass_matrix", &d.mass_matrix, &["q"]);
    let (m_st, m_ex) = (m.statements, matrix_expr(n, n, &m.outputs));
    let s = ctx.body("coriolis_matrix", &d.coriolis_matrix, &["q", "qd"]);
    let (s_st, s_ex) = (s.statements, matrix_expr(n, n, &s.outputs));
    let cv = ctx.body("coriolis_vector", &d.coriolis_vector, &["q", "qd"]);
    let (cv_st, cv_ex) = (cv.statements, vector_expr(&cv.outputs));
    let ct = ctx.body("coriolis_transpose_qd", &d.coriolis_transpose_qd, &["q", "qd"]);
    let (ct_st, ct_ex) = (ct.statements, vector_expr(&ct.outputs));
    let gr = ctx.body("gravity", &d.gravity, &["q"]);
    let (g_st, g_ex) = (gr.statements, vector_expr(&gr.outputs));
    let be = ctx.body("beta", &d.beta, &["q", "qd"]);
    let (b_st, b_ex) = (be.statements, vector_expr(&be.outputs));
    let id = ctx.body("inverse_dynamics", &d.inverse_dynamics, &["q", "qd", "qdd"]);
    let (id_st, id_ex) = (id.statements, vector_expr(&id.outputs));
    let ke = ctx.body("kinetic_energy", &[d.kinetic_energy], &["q", "qd"]);
    let (ke_st, ke_ex) = (ke.statements, ke.outputs[0].clone());
    let pe = ctx.body("potential_energy", &[d.potential_energy], &["q"]);
    let (pe_st, pe_ex) = (pe.statements, pe.outputs[0].clone());
    let residual_terms = residual_terms(ctx);
    quote! {
        /// Joint-space inertia matrix `M(q) = Σᵢ Jᵢᵀ Iᵢ Jᵢ` (body-frame spatial Jacobians).
        pub fn mass_matrix(q: &[f64; DOF]) -> SMatrix<f64, DOF, DOF> { #m_st #m_ex }

        /// Christoffel-form Coriolis matrix `S_ij = Σ_k c_ijk q̇_k`, `c_ijk = ½(∂M_ij/∂q_k + ∂M_ik/∂q_j − ∂M_jk/∂q_i)`.
        pub fn coriolis_matrix(q: &[f64; DOF], qd: &[f64; DOF]) -> SMatrix<f64, DOF, DOF> { #s_st #s_ex }

        /// Coriolis and centrifugal torques `S(q, q̇) q̇`.
        pub fn coriolis_vector(q: &[f64; DOF], qd: &[f64; DOF]) -> SVector<f64, DOF> { #cv_st #cv_ex }

        /// `Sᵀ(q, q̇) q̇ = ∂T/∂q` (`(Sᵀq̇)_i = ½ q̇ᵀ ∂M/∂q_i q̇`).
        pub fn coriolis_transpose_qd(q: &[f64; DOF], qd: &[f64; DOF]) -> SVector<f64, DOF> { #ct_st #ct_ex }

        /// Gravity torque `g(q) = ∂U/∂q`.
        pub fn gravity(q: &[f64; DOF]) -> SVector<f64, DOF> { #g_st #g_ex }

        /// `β(q, q̇) = g(q) − Sᵀ(q, q̇) q̇`, the nonlinear term of the momentum residual.
        pub fn beta(q: &[f64; DOF], qd: &[f64; DOF]) -> SVector<f64, DOF> { #b_st #b_ex }

        /// Inverse dynamics `τ = M q̈ + S q̇ + g` (Lagrange's equations).
        pub fn inverse_dynamics(q: &[f64; DOF], qd: &[f64; DOF], qdd: &[f64; DOF]) -> SVector<f64, DOF> { #id_st #id_ex }

        /// Kinetic energy `T = ½ Σᵢ vᵢᵀ Iᵢ vᵢ = ½ q̇ᵀ M q̇`.
        pub fn kinetic_energy(q: &[f64; DOF], qd: &[f64; DOF]) -> f64 { #ke_st #ke_ex }

        /// Potential energy `U = −Σᵢ mᵢ gᵀ p_cᵢ`.
        pub fn potential_energy(q: &[f64; DOF]) -> f64 { #pe_st #pe_ex }

        #residual_terms
    }
}

/// The fused residual kernel `residual_terms` (`p`, `β` and `T` in one body sharing every common
/// subexpression; DESIGN principle 2) and its result type.
fn residual_terms(ctx: &mut Ctx) -> TokenStream {
    let d = ctx.d;
    let n = d.n;
    let fused: Vec<ExprId> = d.momentum.iter().chain(&d.beta).copied().chain([d.kinetic_energy]).collect();
    let fu = ctx.body("residual_terms", &fused, &["q", "qd"]);
    let fu_st = fu.statements;
    let fu_p = vector_expr(&fu.outputs[..n]);
    let fu_b = vector_expr(&fu.outputs[n..2 * n]);
    let fu_t = fu.outputs[2 * n].clone();
    quote! {
        /// Result of [`residual_terms`].
        #[derive(Clone, Copy, Debug, PartialEq)]
        pub struct ResidualTerms {
            /// Generalized momentum `p = M q̇`.
            pub p: SVector<f64, DOF>,
            /// `β = g − Sᵀ q̇`.
            pub beta: SVector<f64, DOF>,
            /// Kinetic energy `T`.
            pub kinetic_energy: f64,
        }

        /// The fused residual kernel: `p = ∂T/∂q̇`, `β = ∂(U − T)/∂q` and `T` in one pass sharing every
        /// common subexpression (the hot path of the momentum and energy observers).
        pub fn residual_terms(q: &[f64; DOF], qd: &[f64; DOF]) -> ResidualTerms {
            #fu_st
            ResidualTerms { p: #fu_p, beta: #fu_b, kinetic_energy: #fu_t }
        }
    }
}
