//! The per-robot crate: `src/lib.rs` (every generated function, constants, the runtime trait
//! implementation) and `Cargo.toml`, emitted through quote → syn → prettyplease.

use proc_macro2::{Ident, Span, TokenStream};
use quote::quote;
use resgen_runtime::Robot;

use super::ident::screaming_idents;
use super::rust::{Body, body, float_lit, usize_lit};
use crate::CodegenError;
use crate::ir::{ExprId, VarId};
use crate::model::sym::STransform;
use crate::model::{Derivation, SJacobian};
use crate::passes::count::OpCount;

/// What the emitted file is.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Mode {
    /// `src/lib.rs` of a crate (crate-level attributes; the runtime trait behind the `runtime` feature).
    Crate,
    /// A file for `include!` in a build script's user: one `pub mod <robot>`; `runtime` says whether
    /// the `resgen_runtime::Dynamics` implementation is included (the including crate then depends on
    /// `resgen-runtime`).
    Module {
        /// Module name.
        module: String,
        /// Include the trait implementation.
        runtime: bool,
    },
}

/// Operation counts of every generated function, in emission order.
pub type OpTable = Vec<(String, OpCount)>;

/// The emitted source of one robot crate.
#[derive(Clone, Debug)]
pub struct CrateSource {
    /// `src/lib.rs`.
    pub lib_rs: String,
    /// Operation counts per generated function.
    pub ops: OpTable,
}

fn ident(s: &str) -> Ident {
    Ident::new(s, Span::call_site())
}

struct Ctx<'a> {
    d: &'a Derivation,
    ops: OpTable,
}

impl Ctx<'_> {
    fn inputs(&self, arrays: &[&str]) -> Vec<(Ident, Vec<VarId>)> {
        arrays
            .iter()
            .map(|a| {
                let vars = match *a {
                    "q" => self.d.q.clone(),
                    "qd" => self.d.qd.clone(),
                    "qdd" => self.d.qdd.clone(),
                    _ => self.d.point.to_vec(),
                };
                (ident(a), vars)
            })
            .collect()
    }

    fn body(&mut self, name: &str, outputs: &[ExprId], arrays: &[&str]) -> Body {
        let b = body(&self.d.graph, outputs, &self.inputs(arrays));
        self.ops.push((name.to_string(), b.ops));
        b
    }
}

/// `SMatrix` literal from row-major entries.
fn matrix_expr(rows: usize, cols: usize, entries: &[TokenStream]) -> TokenStream {
    let columns = (0..cols).map(|c| {
        let col = (0..rows).map(|r| &entries[r * cols + c]);
        quote!([#(#col),*])
    });
    quote!(SMatrix::from_array_storage(ArrayStorage([#(#columns),*])))
}

fn vector_expr(entries: &[TokenStream]) -> TokenStream {
    quote!(SVector::from_array_storage(ArrayStorage([[#(#entries),*]])))
}

fn pose_outputs(x: &STransform) -> Vec<ExprId> {
    x.rot.iter().flatten().chain(x.trans.iter()).copied().collect()
}

/// Matrix4 from 12 outputs (rotation row-major, then translation).
fn pose_expr(o: &[TokenStream]) -> TokenStream {
    let (z, one) = (float_lit(0.0), float_lit(1.0));
    let rows = [
        [o[0].clone(), o[1].clone(), o[2].clone(), o[9].clone()],
        [o[3].clone(), o[4].clone(), o[5].clone(), o[10].clone()],
        [o[6].clone(), o[7].clone(), o[8].clone(), o[11].clone()],
        [z.clone(), z.clone(), z, one],
    ];
    let flat: Vec<TokenStream> = rows.into_iter().flatten().collect();
    matrix_expr(4, 4, &flat)
}

fn jacobian_outputs(j: &SJacobian) -> Vec<ExprId> {
    j.iter().flatten().copied().collect()
}

/// Jacobian `SMatrix<6, N>` from column-major outputs.
fn jacobian_expr(n: usize, o: &[TokenStream]) -> TokenStream {
    let columns = (0..n).map(|c| {
        let col = &o[c * 6..c * 6 + 6];
        quote!([#(#col),*])
    });
    quote!(SMatrix::from_array_storage(ArrayStorage([#(#columns),*])))
}

fn str_array(items: &[String]) -> TokenStream {
    quote!([#(#items),*])
}

/// Emits `src/lib.rs` for `robot` from its derivation. `source` names the input file in the header.
///
/// # Errors
/// When the emitted tokens do not parse as a Rust file (a bug in the emitter).
pub fn lib_rs(robot: &Robot, d: &Derivation, source: &str, mode: Mode) -> Result<CrateSource, CodegenError> {
    let n = d.n;
    let mut ctx = Ctx { d, ops: Vec::new() };
    let nf = robot.frames().len();

    // Dynamics functions.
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
    let fused: Vec<ExprId> = d.momentum.iter().chain(&d.beta).copied().chain([d.kinetic_energy]).collect();
    let fu = ctx.body("residual_terms", &fused, &["q", "qd"]);
    let fu_st = fu.statements;
    let fu_p = vector_expr(&fu.outputs[..n]);
    let fu_b = vector_expr(&fu.outputs[n..2 * n]);
    let fu_t = fu.outputs[2 * n].clone();

    // Per-frame and per-body kinematics as private functions, dispatched by index.
    let mut private = TokenStream::new();
    let mut frame_pose_arms = Vec::new();
    let mut frame_jac_arms = Vec::new();
    for k in 0..nf {
        let fp = ident(&format!("frame_pose_{k}"));
        let fj = ident(&format!("frame_jacobian_{k}"));
        let name = &robot.frames()[k].name;
        let b = ctx.body(&format!("frame_pose[{name}]"), &pose_outputs(&d.frame_poses[k]), &["q"]);
        let (st, ex) = (b.statements, pose_expr(&b.outputs));
        let b = ctx.body(&format!("frame_jacobian[{name}]"), &jacobian_outputs(&d.frame_jacobians[k]), &["q"]);
        let (jst, jex) = (b.statements, jacobian_expr(n, &b.outputs));
        private.extend(quote! {
            #[inline]
            fn #fp(q: &[f64; DOF]) -> Matrix4<f64> { #st #ex }
            #[inline]
            fn #fj(q: &[f64; DOF]) -> SMatrix<f64, 6, DOF> { #jst #jex }
        });
        let kl = usize_lit(k);
        frame_pose_arms.push(quote!(#kl => Some(#fp(q))));
        frame_jac_arms.push(quote!(#kl => Some(#fj(q))));
    }
    let mut body_pose_arms = Vec::new();
    let mut point_jac_arms = Vec::new();
    for i in 0..n {
        let bp = ident(&format!("body_pose_{i}"));
        let pj = ident(&format!("point_jacobian_{i}"));
        let b = ctx.body(&format!("body_pose[{}]", robot.bodies()[i].name), &pose_outputs(&d.body_poses[i]), &["q"]);
        let (st, ex) = (b.statements, pose_expr(&b.outputs));
        let b = ctx.body(
            &format!("point_jacobian[{}]", robot.bodies()[i].name),
            &jacobian_outputs(&d.point_jacobians[i]),
            &["q", "point"],
        );
        let (jst, jex) = (b.statements, jacobian_expr(n, &b.outputs));
        private.extend(quote! {
            #[inline]
            fn #bp(q: &[f64; DOF]) -> Matrix4<f64> { #st #ex }
            #[inline]
            fn #pj(q: &[f64; DOF], point: &[f64; 3]) -> SMatrix<f64, 6, DOF> { #jst #jex }
        });
        let il = usize_lit(i);
        body_pose_arms.push(quote!(#il => Some(#bp(q))));
        point_jac_arms.push(quote!(#il => Some(#pj(q, point))));
    }

    // Constants.
    let joint_names: Vec<String> = robot.joints().iter().map(|j| j.name.clone()).collect();
    let body_names: Vec<String> = robot.bodies().iter().map(|b| b.name.clone()).collect();
    let frame_names: Vec<String> = robot.frames().iter().map(|f| f.name.clone()).collect();
    let joint_kinds: Vec<String> = robot.joints().iter().map(|j| j.kind.name().to_string()).collect();
    let lower: Vec<TokenStream> =
        robot.joints().iter().map(|j| float_lit(j.limits.map_or(f64::NEG_INFINITY, |l| l.lower))).collect();
    let upper: Vec<TokenStream> =
        robot.joints().iter().map(|j| float_lit(j.limits.map_or(f64::INFINITY, |l| l.upper))).collect();
    let parents: Vec<TokenStream> = robot
        .joints()
        .iter()
        .map(|j| match j.parent.map(usize_lit) {
            Some(p) => quote!(Some(#p)),
            None => quote!(None),
        })
        .collect();
    let frame_bodies: Vec<TokenStream> = robot
        .frames()
        .iter()
        .map(|f| match f.body.map(usize_lit) {
            Some(p) => quote!(Some(#p)),
            None => quote!(None),
        })
        .collect();
    let gravity: Vec<TokenStream> = robot.gravity().iter().map(|&v| float_lit(v)).collect();
    let joint_consts =
        screaming_idents(joint_names.iter().map(String::as_str)).into_iter().enumerate().map(|(i, c)| {
            let (c, il) = (ident(&c), usize_lit(i));
            let doc = format!(" Index of joint `{}`.", joint_names[i].escape_default());
            quote!(#[doc = #doc] pub const #c: usize = #il;)
        });
    let frame_consts =
        screaming_idents(frame_names.iter().map(String::as_str)).into_iter().enumerate().map(|(i, c)| {
            let (c, il) = (ident(&c), usize_lit(i));
            let doc = format!(" Index of frame `{}`.", frame_names[i].escape_default());
            quote!(#[doc = #doc] pub const #c: usize = #il;)
        });
    let body_consts = screaming_idents(body_names.iter().map(String::as_str)).into_iter().enumerate().map(|(i, c)| {
        let (c, il) = (ident(&c), usize_lit(i));
        let doc = format!(" Index of body `{}` (moved by joint {}).", body_names[i].escape_default(), i + 1);
        quote!(#[doc = #doc] pub const #c: usize = #il;)
    });
    let robot_name = robot.name().to_string();
    let (n_lit, nf_lit) = (usize_lit(n), usize_lit(nf));
    let (jn, jk, bn, fnm) =
        (str_array(&joint_names), str_array(&joint_kinds), str_array(&body_names), str_array(&frame_names));
    let crate_doc = format!(
        " Closed-form dynamics of robot `{}` ({} degrees of freedom), generated by resgen from `{}`.\n\n \
         Conventions: `M(q) q̈ + S(q, q̇) q̇ + g(q) = τ` with `S` in Christoffel form (`Ṁ = S + Sᵀ`); \
         `β = g − Sᵀ q̇`; Jacobians are `6 × n` with rows `[v; ω]` in world axes. Every function is \
         straight-line code: no allocation, no panic. With the default `runtime` feature, [`Model`] \
         implements `resgen_runtime::Dynamics`. Without `std`, enable `libm` for the trigonometric functions.",
        robot_name.escape_default(),
        n,
        source.escape_default()
    );

    let observer = super::observer::tokens(robot);
    let runtime_cfg = match &mode {
        Mode::Crate => quote!(#[cfg(feature = "runtime")]),
        Mode::Module { runtime: true, .. } => quote!(),
        Mode::Module { runtime: false, .. } => quote!(#[cfg(any())]),
    };
    let items = quote! {
        use nalgebra::{ArrayStorage, ComplexField, Matrix4, SMatrix, SVector};

        /// Robot name.
        pub const NAME: &str = #robot_name;
        /// Number of degrees of freedom.
        pub const DOF: usize = #n_lit;
        /// Joint names in q order.
        pub const JOINT_NAMES: [&str; DOF] = #jn;
        /// Joint kinds in q order (`revolute`, `continuous`, `prismatic`).
        pub const JOINT_KINDS: [&str; DOF] = #jk;
        /// Lower position limits (`-inf` when unlimited).
        pub const JOINT_LOWER: [f64; DOF] = [#(#lower),*];
        /// Upper position limits (`inf` when unlimited).
        pub const JOINT_UPPER: [f64; DOF] = [#(#upper),*];
        /// Parent body of each body (`None`: the base).
        pub const PARENTS: [Option<usize>; DOF] = [#(#parents),*];
        /// Body names (the link moved by each joint).
        pub const BODY_NAMES: [&str; DOF] = #bn;
        /// Number of named frames.
        pub const FRAMES: usize = #nf_lit;
        /// Named frames (links, including those merged by fixed joints).
        pub const FRAME_NAMES: [&str; FRAMES] = #fnm;
        /// Body each named frame is attached to (`None`: the base).
        pub const FRAME_BODIES: [Option<usize>; FRAMES] = [#(#frame_bodies),*];
        /// Gravity in the world frame (m/s²).
        pub const GRAVITY: [f64; 3] = [#(#gravity),*];

        /// Joint indices by name.
        pub mod joints { #(#joint_consts)* }
        /// Frame indices by name (for [`frame_pose`](super::frame_pose) and [`frame_jacobian`](super::frame_jacobian)).
        pub mod frames { #(#frame_consts)* }
        /// Body indices by name (for [`body_pose`](super::body_pose) and [`point_jacobian`](super::point_jacobian)).
        pub mod bodies { #(#body_consts)* }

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

        /// World pose (4×4 homogeneous) of named frame `frame` (see [`frames`]); `None` if out of range.
        pub fn frame_pose(frame: usize, q: &[f64; DOF]) -> Option<Matrix4<f64>> {
            match frame { #(#frame_pose_arms,)* _ => None }
        }

        /// Geometric Jacobian (`6 × n`, rows `[v; ω]`, world axes) of named frame `frame`'s origin.
        pub fn frame_jacobian(frame: usize, q: &[f64; DOF]) -> Option<SMatrix<f64, 6, DOF>> {
            match frame { #(#frame_jac_arms,)* _ => None }
        }

        /// World pose of body `body` (the link moved by joint `body`, see [`bodies`]).
        pub fn body_pose(body: usize, q: &[f64; DOF]) -> Option<Matrix4<f64>> {
            match body { #(#body_pose_arms,)* _ => None }
        }

        /// Geometric Jacobian of the point `point` (coordinates in body `body`'s frame).
        pub fn point_jacobian(body: usize, point: &[f64; 3], q: &[f64; DOF]) -> Option<SMatrix<f64, 6, DOF>> {
            match body { #(#point_jac_arms,)* _ => None }
        }

        #private

        #observer

        #runtime_cfg
        mod runtime_impl {
            use super::*;
            use nalgebra::{DMatrix, DVector, Matrix3, Vector3};
            use resgen_runtime::algorithms::DimensionError;
            use resgen_runtime::dynamics::{check_body, check_matrix, check_vector};
            use resgen_runtime::spatial::{Transform, Vec3};

            /// This robot's generated functions as a [`resgen_runtime::Dynamics`].
            #[derive(Clone, Copy, Debug, Default)]
            pub struct Model;

            fn arr<'a>(input: &'static str, x: &'a [f64]) -> Result<&'a [f64; DOF], DimensionError> {
                x.try_into().map_err(|_| DimensionError { input, expected: DOF, got: x.len() })
            }

            fn transform(m: &Matrix4<f64>) -> Transform {
                Transform::new(Matrix3::from(m.fixed_view::<3, 3>(0, 0)), Vector3::new(m[(0, 3)], m[(1, 3)], m[(2, 3)]))
            }

            impl resgen_runtime::Dynamics for Model {
                fn dof(&self) -> usize { DOF }
                fn mass_matrix(&mut self, q: &[f64], m: &mut DMatrix<f64>) -> Result<(), DimensionError> {
                    check_matrix("m", m, DOF, DOF)?;
                    m.copy_from(&mass_matrix(arr("q", q)?));
                    Ok(())
                }
                fn coriolis_matrix(&mut self, q: &[f64], qd: &[f64], s: &mut DMatrix<f64>) -> Result<(), DimensionError> {
                    check_matrix("s", s, DOF, DOF)?;
                    s.copy_from(&coriolis_matrix(arr("q", q)?, arr("qd", qd)?));
                    Ok(())
                }
                fn coriolis_vector(&mut self, q: &[f64], qd: &[f64], c: &mut DVector<f64>) -> Result<(), DimensionError> {
                    check_vector("c", c, DOF)?;
                    c.copy_from(&coriolis_vector(arr("q", q)?, arr("qd", qd)?));
                    Ok(())
                }
                fn coriolis_transpose_qd(&mut self, q: &[f64], qd: &[f64], out: &mut DVector<f64>) -> Result<(), DimensionError> {
                    check_vector("out", out, DOF)?;
                    out.copy_from(&coriolis_transpose_qd(arr("q", q)?, arr("qd", qd)?));
                    Ok(())
                }
                fn gravity(&mut self, q: &[f64], g: &mut DVector<f64>) -> Result<(), DimensionError> {
                    check_vector("g", g, DOF)?;
                    g.copy_from(&gravity(arr("q", q)?));
                    Ok(())
                }
                fn beta(&mut self, q: &[f64], qd: &[f64], out: &mut DVector<f64>) -> Result<(), DimensionError> {
                    check_vector("out", out, DOF)?;
                    out.copy_from(&beta(arr("q", q)?, arr("qd", qd)?));
                    Ok(())
                }
                fn inverse_dynamics(&mut self, q: &[f64], qd: &[f64], qdd: &[f64], tau: &mut DVector<f64>) -> Result<(), DimensionError> {
                    check_vector("tau", tau, DOF)?;
                    tau.copy_from(&inverse_dynamics(arr("q", q)?, arr("qd", qd)?, arr("qdd", qdd)?));
                    Ok(())
                }
                fn kinetic_energy(&mut self, q: &[f64], qd: &[f64]) -> Result<f64, DimensionError> {
                    Ok(kinetic_energy(arr("q", q)?, arr("qd", qd)?))
                }
                fn potential_energy(&mut self, q: &[f64]) -> Result<f64, DimensionError> {
                    Ok(potential_energy(arr("q", q)?))
                }
                fn residual_terms(&mut self, q: &[f64], qd: &[f64], p: &mut DVector<f64>, b: &mut DVector<f64>) -> Result<f64, DimensionError> {
                    check_vector("p", p, DOF)?;
                    check_vector("beta", b, DOF)?;
                    let r = residual_terms(arr("q", q)?, arr("qd", qd)?);
                    p.copy_from(&r.p);
                    b.copy_from(&r.beta);
                    Ok(r.kinetic_energy)
                }
                fn body_pose(&mut self, body: usize, q: &[f64]) -> Result<Transform, DimensionError> {
                    check_body(body, DOF)?;
                    let q = arr("q", q)?;
                    body_pose(body, q).map(|m| transform(&m)).ok_or(DimensionError { input: "body", expected: DOF, got: body })
                }
                fn point_jacobian(&mut self, body: usize, point: &Vec3, q: &[f64], jac: &mut DMatrix<f64>) -> Result<(), DimensionError> {
                    check_body(body, DOF)?;
                    check_matrix("jac", jac, 6, DOF)?;
                    let j = point_jacobian(body, &[point.x, point.y, point.z], arr("q", q)?)
                        .ok_or(DimensionError { input: "body", expected: DOF, got: body })?;
                    jac.copy_from(&j);
                    Ok(())
                }
            }
        }
        #runtime_cfg
        pub use runtime_impl::Model;
    };
    let tokens = match mode {
        Mode::Crate => quote! {
            #![doc = #crate_doc]
            #![cfg_attr(not(feature = "std"), no_std)]
            #![cfg_attr(rustfmt, rustfmt::skip)]
            #![allow(unused_parens, clippy::all, clippy::pedantic)]
            #items
        },
        Mode::Module { module, .. } => {
            let m = ident(&module);
            quote! {
                #[doc = #crate_doc]
                #[allow(unused_parens, clippy::all, clippy::pedantic)]
                pub mod #m {
                    #items
                }
            }
        }
    };
    let lib_rs = format_file(tokens, source)?;
    Ok(CrateSource { lib_rs, ops: ctx.ops })
}

/// The `@generated` header line naming the source file.
pub fn header(source: &str) -> String {
    format!("// @generated by resgen {} from {}; do not edit.\n", env!("CARGO_PKG_VERSION"), source.escape_default())
}

/// quote → syn → prettyplease, with the `@generated` header.
fn format_file(tokens: TokenStream, source: &str) -> Result<String, CodegenError> {
    let file = syn::parse2::<syn::File>(tokens).map_err(|e| CodegenError::Emit(e.to_string()))?;
    Ok(header(source) + &prettyplease::unparse(&file))
}
