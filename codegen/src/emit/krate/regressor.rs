//! The identification part of a generated crate ([`crate::model::regressor`]): the standard
//! parameters' count, names and values; the regressors `Y` (`τ = Y π`), `Y_p` (`p = Y_p π`) and
//! `Y_β` (`β = Y_β π`); and, given the independent columns of the base parameters, the same three
//! restricted to those columns (only the kept columns' expressions are scheduled, so the others'
//! code is never emitted).

use proc_macro2::TokenStream;
use quote::quote;
use resgen_runtime::Robot;

use super::emitter::{Ctx, ident, matrix_expr};
use crate::CodegenError;
use crate::emit::rust::{float_lit, usize_lit};
use crate::ir::VarId;
use crate::model::regressor::{RegressorDerivation, parameter_names, standard_parameters};

/// The constants: `PARAMS`, `PARAM_NAMES`, `STANDARD_PARAMETERS`, and with `base` the base
/// parameters' `BASE_PARAMS`, `BASE_COLUMNS`, `BASE_PARAM_NAMES`.
pub(super) fn constants(robot: &Robot, base: Option<&[usize]>, base_values: Option<&[f64]>) -> TokenStream {
    let names = parameter_names(robot);
    let values: Vec<TokenStream> = standard_parameters(robot).into_iter().map(float_lit).collect();
    let p = usize_lit(names.len());
    let mut out = quote! {
        /// Number of standard parameters `PARAMS = 10·DOF + 3·DOF`: per body `XX XY XZ YY YZ ZZ MX MY MZ M`
        /// (inertia about the body frame origin, first moment `m·c`, mass, in the body frame), then `IA`
        /// (rotor inertia), `FV` (viscous friction), `FS` (Coulomb friction) per joint.
        pub const PARAMS: usize = #p;
        /// Names of the standard parameters (openSYMORO's, with the 1-based body or joint number).
        pub const PARAM_NAMES: [&str; PARAMS] = [#(#names),*];
        /// The robot's standard parameters `π` (`τ = regressor(q, q̇, q̈) · π`).
        pub const STANDARD_PARAMETERS: [f64; PARAMS] = [#(#values),*];
    };
    if let Some(cols) = base {
        let b = usize_lit(cols.len());
        let idx = cols.iter().map(|&c| usize_lit(c));
        let base_names = cols.iter().map(|&c| &names[c]);
        out.extend(quote! {
            /// Number of base parameters: the columns of the regressor kept in [`base_regressor`].
            pub const BASE_PARAMS: usize = #b;
            /// The columns of the independent standard parameters (indices into [`PARAM_NAMES`]), increasing:
            /// `base_regressor = regressor` restricted to these columns. Each base parameter is its column's
            /// standard parameter plus a linear combination of the dependent ones.
            pub const BASE_COLUMNS: [usize; BASE_PARAMS] = [#(#idx),*];
            /// Names of the base parameters: the standard parameter of each column in [`BASE_COLUMNS`].
            pub const BASE_PARAM_NAMES: [&str; BASE_PARAMS] = [#(#base_names),*];
        });
        if let Some(values) = base_values {
            let v = values.iter().map(|&x| float_lit(x));
            out.extend(quote! {
                /// The robot's base parameters `π_b` (each independent standard parameter plus its
                /// regrouped dependent ones): `τ = base_regressor(q, q̇, q̈) · π_b`.
                pub const BASE_PARAMETERS: [f64; BASE_PARAMS] = [#(#v),*];
            });
        }
    }
    out
}

/// One regressor function: its name, its documentation and signature, the row-major outputs (`DOF`
/// rows), the number of columns, and the input arrays.
struct Function {
    name: &'static str,
    head: TokenStream,
    outputs: Vec<crate::ir::ExprId>,
    columns: usize,
    inputs: &'static [&'static str],
}

fn vars(r: &RegressorDerivation, name: &str) -> Vec<VarId> {
    match name {
        "q" => r.q.clone(),
        "qd" => r.qd.clone(),
        "qdd" => r.qdd.clone(),
        _ => r.qd_sign.clone(),
    }
}

/// The functions of the full regressors (`PARAMS` columns) or of the base ones (`BASE_PARAMS`
/// columns of `base`).
fn list(r: &RegressorDerivation, base: Option<&[usize]>) -> Vec<Function> {
    let (cols, [y, yp, yb]) = match base {
        Some(b) => {
            (b.len(), [r.select(&r.regressor, b), r.select(&r.momentum_regressor, b), r.select(&r.beta_regressor, b)])
        }
        None => (r.params, [r.regressor.clone(), r.momentum_regressor.clone(), r.beta_regressor.clone()]),
    };
    if base.is_some() {
        vec![
            Function {
                name: "base_regressor",
                head: quote! {
                    /// The base regressor `Y_b(q, q̇, q̈)`: the columns [`BASE_COLUMNS`] of [`regressor_with_signs`], so
                    /// `τ = Y_b π_b` for the base parameters `π_b` (`sqd`: the Coulomb columns, as there).
                    pub fn base_regressor_with_signs(q: &[f64; DOF], qd: &[f64; DOF], qdd: &[f64; DOF], sqd: &[f64; DOF]) -> SMatrix<f64, DOF, BASE_PARAMS>
                },
                outputs: y,
                columns: cols,
                inputs: &["q", "qd", "qdd", "sqd"],
            },
            Function {
                name: "base_momentum_regressor",
                head: quote! {
                    /// The columns [`BASE_COLUMNS`] of [`momentum_regressor`]: `p = M q̇ = Y_p,b π_b` (the
                    /// regrouping that makes the columns of `Y` dependent leaves the energies unchanged, so it holds
                    /// for `p` and `β` too).
                    pub fn base_momentum_regressor(q: &[f64; DOF], qd: &[f64; DOF]) -> SMatrix<f64, DOF, BASE_PARAMS>
                },
                outputs: yp,
                columns: cols,
                inputs: &["q", "qd"],
            },
            Function {
                name: "base_beta_regressor",
                head: quote! {
                    /// The columns [`BASE_COLUMNS`] of [`beta_regressor`]: `β = g − Sᵀ q̇ = Y_β,b π_b`.
                    pub fn base_beta_regressor(q: &[f64; DOF], qd: &[f64; DOF]) -> SMatrix<f64, DOF, BASE_PARAMS>
                },
                outputs: yb,
                columns: cols,
                inputs: &["q", "qd"],
            },
        ]
    } else {
        vec![
            Function {
                name: "regressor",
                head: quote! {
                    /// The regressor `Y(q, q̇, q̈)` with the Coulomb columns `sqd` given (`sign(q̇)` in [`regressor`], or a
                    /// smoothed sign): `τ = M q̈ + S q̇ + g + FV q̇ + FS sqd = Y π` with the standard parameters
                    /// `π` ([`PARAM_NAMES`]).
                    pub fn regressor_with_signs(q: &[f64; DOF], qd: &[f64; DOF], qdd: &[f64; DOF], sqd: &[f64; DOF]) -> SMatrix<f64, DOF, PARAMS>
                },
                outputs: y,
                columns: cols,
                inputs: &["q", "qd", "qdd", "sqd"],
            },
            Function {
                name: "momentum_regressor",
                head: quote! {
                    /// The momentum regressor `Y_p(q, q̇)`: `p = M q̇ = Y_p π` (the reflected rotor inertias are
                    /// part of the momentum whose rate the model's `τ` is; the friction columns are zero).
                    pub fn momentum_regressor(q: &[f64; DOF], qd: &[f64; DOF]) -> SMatrix<f64, DOF, PARAMS>
                },
                outputs: yp,
                columns: cols,
                inputs: &["q", "qd"],
            },
            Function {
                name: "beta_regressor",
                head: quote! {
                    /// The regressor of `β = g − Sᵀ q̇ = ∂(U − T)/∂q`: `β = Y_β(q, q̇) π` (the drive columns are zero), so
                    /// the momentum observer runs on identified parameters.
                    pub fn beta_regressor(q: &[f64; DOF], qd: &[f64; DOF]) -> SMatrix<f64, DOF, PARAMS>
                },
                outputs: yb,
                columns: cols,
                inputs: &["q", "qd"],
            },
        ]
    }
}

/// Writes the regressor functions (and with `base`, the base regressor functions): each function's
/// op count is recorded under its name in the derivation's terms (`regressor`, `base_regressor`, …).
///
/// # Errors
/// [`CodegenError::Emit`] when the emitted tokens do not parse (a bug in the emitter).
pub(super) fn functions(ctx: &mut Ctx, r: &RegressorDerivation, base: Option<&[usize]>) -> Result<(), CodegenError> {
    ctx.w.items(quote! {
        /// `sign(q̇_i)` per joint, 0 at rest: the Coulomb columns of [`regressor`].
        pub fn coulomb_signs(qd: &[f64; DOF]) -> [f64; DOF] {
            qd.map(|v| if v > 0.0 { 1.0 } else if v < 0.0 { -1.0 } else { 0.0 })
        }

        /// The regressor `Y(q, q̇, q̈)`: `τ = M q̈ + S q̇ + g + FV q̇ + FS sign(q̇) = Y π` with the standard
        /// parameters `π` ([`PARAM_NAMES`], [`STANDARD_PARAMETERS`]); `sign(0) = 0`.
        #[inline]
        pub fn regressor(q: &[f64; DOF], qd: &[f64; DOF], qdd: &[f64; DOF]) -> SMatrix<f64, DOF, PARAMS> {
            regressor_with_signs(q, qd, qdd, &coulomb_signs(qd))
        }
    })?;
    let mut all = list(r, None);
    if let Some(b) = base {
        ctx.w.items(quote! {
            /// The base regressor `Y_b(q, q̇, q̈)`: the columns [`BASE_COLUMNS`] of [`regressor`], `τ = Y_b π_b`.
            #[inline]
            pub fn base_regressor(q: &[f64; DOF], qd: &[f64; DOF], qdd: &[f64; DOF]) -> SMatrix<f64, DOF, BASE_PARAMS> {
                base_regressor_with_signs(q, qd, qdd, &coulomb_signs(qd))
            }
        })?;
        all.extend(list(r, Some(b)));
    }
    let n = r.n;
    for f in all {
        let inputs: Vec<_> = f.inputs.iter().map(|a| (ident(a), vars(r, a))).collect();
        let cols = f.columns;
        ctx.function_of(&r.graph, &inputs, f.name, f.head, &f.outputs, |o| matrix_expr(n, cols, o))?;
    }
    Ok(())
}
