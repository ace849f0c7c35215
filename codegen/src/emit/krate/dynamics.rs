//! The dynamics functions of a generated crate: `M`, `S`, `S q̇`, `Sᵀ q̇`, `g`, `β`, the inverse
//! dynamics, the energies, the joint torque of the links' external wrenches (when they have some),
//! and the fused residual kernel `residual_terms`.

use quote::quote;

use super::emitter::{Ctx, matrix_expr, vector_expr};
use crate::CodegenError;
use crate::ir::ExprId;

/// Writes the public dynamics functions and the `ResidualTerms` type, in this order (which is
/// also the order of their operation counts).
///
/// # Errors
/// [`CodegenError::Emit`] when the emitted tokens do not parse (a bug in the emitter).
pub(super) fn functions(ctx: &mut Ctx) -> Result<(), CodegenError> {
    let d = ctx.d;
    let n = d.n;
    let matrix = |o: &[_]| matrix_expr(n, n, o);
    let vector = |o: &[_]| vector_expr(o);
    let scalar = |o: &[proc_macro2::TokenStream]| o[0].clone();
    ctx.function(
        "mass_matrix",
        quote! {
            /// Joint-space inertia matrix `M(q) = Σᵢ Jᵢᵀ Iᵢ Jᵢ` (body-frame spatial Jacobians).
            pub fn mass_matrix(q: &[f64; DOF]) -> SMatrix<f64, DOF, DOF>
        },
        &d.mass_matrix,
        &["q"],
        matrix,
    )?;
    ctx.function(
        "coriolis_matrix",
        quote! {
            /// Christoffel-form Coriolis matrix `S_ij = Σ_k c_ijk q̇_k`, `c_ijk = ½(∂M_ij/∂q_k + ∂M_ik/∂q_j − ∂M_jk/∂q_i)`.
            pub fn coriolis_matrix(q: &[f64; DOF], qd: &[f64; DOF]) -> SMatrix<f64, DOF, DOF>
        },
        &d.coriolis_matrix,
        &["q", "qd"],
        matrix,
    )?;
    ctx.function(
        "coriolis_vector",
        quote! {
            /// Coriolis and centrifugal torques `S(q, q̇) q̇`.
            pub fn coriolis_vector(q: &[f64; DOF], qd: &[f64; DOF]) -> SVector<f64, DOF>
        },
        &d.coriolis_vector,
        &["q", "qd"],
        vector,
    )?;
    ctx.function(
        "coriolis_transpose_qd",
        quote! {
            /// `Sᵀ(q, q̇) q̇ = ∂T/∂q` (`(Sᵀq̇)_i = ½ q̇ᵀ ∂M/∂q_i q̇`).
            pub fn coriolis_transpose_qd(q: &[f64; DOF], qd: &[f64; DOF]) -> SVector<f64, DOF>
        },
        &d.coriolis_transpose_qd,
        &["q", "qd"],
        vector,
    )?;
    ctx.function(
        "gravity",
        quote! {
            /// Gravity torque `g(q) = ∂U/∂q`.
            pub fn gravity(q: &[f64; DOF]) -> SVector<f64, DOF>
        },
        &d.gravity,
        &["q"],
        vector,
    )?;
    ctx.function(
        "beta",
        quote! {
            /// `β(q, q̇) = g(q) − Sᵀ(q, q̇) q̇`, the nonlinear term of the momentum residual.
            pub fn beta(q: &[f64; DOF], qd: &[f64; DOF]) -> SVector<f64, DOF>
        },
        &d.beta,
        &["q", "qd"],
        vector,
    )?;
    ctx.function(
        "inverse_dynamics",
        quote! {
            /// Inverse dynamics `τ = M q̈ + S q̇ + g` (Lagrange's equations).
            pub fn inverse_dynamics(q: &[f64; DOF], qd: &[f64; DOF], qdd: &[f64; DOF]) -> SVector<f64, DOF>
        },
        &d.inverse_dynamics,
        &["q", "qd", "qdd"],
        vector,
    )?;
    ctx.function(
        "kinetic_energy",
        quote! {
            /// Kinetic energy `T = ½ Σᵢ vᵢᵀ Iᵢ vᵢ = ½ q̇ᵀ M q̇`.
            pub fn kinetic_energy(q: &[f64; DOF], qd: &[f64; DOF]) -> f64
        },
        &[d.kinetic_energy],
        &["q", "qd"],
        scalar,
    )?;
    ctx.function(
        "potential_energy",
        quote! {
            /// Potential energy `U = −Σᵢ mᵢ gᵀ p_cᵢ`.
            pub fn potential_energy(q: &[f64; DOF]) -> f64
        },
        &[d.potential_energy],
        &["q"],
        scalar,
    )?;
    if let Some(tau_e) = &d.external_wrench_torque {
        ctx.function(
            "external_wrench_torque",
            quote! {
                /// Joint torque `τ_e = Σ_b J_bᵀ w_b` of the links' known external wrenches (a `.par` file's
                /// `FX … CZ`: the wrench each link exerts on its environment, in its frame with the moment
                /// about its origin, as openSYMORO's inverse dynamic model takes it). The motors supply
                /// `inverse_dynamics(q, q̇, q̈) + τ_e`; the environment's torque on the joints is `−τ_e`, so a
                /// residual observer is given `τ_m − τ_e` as the torque of the actuated joints.
                pub fn external_wrench_torque(q: &[f64; DOF]) -> SVector<f64, DOF>
            },
            tau_e,
            &["q"],
            vector,
        )?;
    }
    residual_terms(ctx)
}

/// The fused residual kernel `residual_terms` (`p`, `β` and `T` in one body sharing every common
/// subexpression; DESIGN principle 2) and its result type.
fn residual_terms(ctx: &mut Ctx) -> Result<(), CodegenError> {
    let d = ctx.d;
    let n = d.n;
    ctx.w.items(quote! {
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
    })?;
    let fused: Vec<ExprId> = d.momentum.iter().chain(&d.beta).copied().chain([d.kinetic_energy]).collect();
    ctx.function(
        "residual_terms",
        quote! {
            /// The fused residual kernel: `p = ∂T/∂q̇`, `β = ∂(U − T)/∂q` and `T` in one pass sharing every
            /// common subexpression (the hot path of the momentum and energy observers).
            pub fn residual_terms(q: &[f64; DOF], qd: &[f64; DOF]) -> ResidualTerms
        },
        &fused,
        &["q", "qd"],
        |o| {
            let (p, beta, t) = (vector_expr(&o[..n]), vector_expr(&o[n..2 * n]), &o[2 * n]);
            quote!(ResidualTerms { p: #p, beta: #beta, kinetic_energy: #t })
        },
    )
}
