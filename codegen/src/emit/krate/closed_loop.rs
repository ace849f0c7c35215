//! The closed-loop part of a generated crate: the loop constants (cut joints, active and passive
//! joints), the closed-form loop-closure functions of [`LoopDerivation`] (`closure_error`,
//! `constraint_jacobian`, `constraint_bias`) with the log map of the closure error's rotation, and
//! behind the runtime: `Loops`, which implements
//! `resgen_runtime::dynamics::closed_loop::LoopKinematics`, and `closed_loop_dynamics`, the
//! dynamics in the active joints over this crate's `Model` and `Loops`.

use proc_macro2::TokenStream;
use quote::quote;
use resgen_runtime::model::closed_loop::ClosedLoopRobot;

use super::Mode;
use super::emitter::{Ctx, ident, matrix_expr, vector_expr};
use super::runtime_impl::runtime_cfg;
use crate::CodegenError;
use crate::emit::rust::usize_lit;
use crate::ir::{ExprId, VarId};
use crate::model::closed_loop::LoopDerivation;

/// The constants of the loops.
pub(super) fn constants(robot: &ClosedLoopRobot) -> TokenStream {
    let cuts = robot.loops().len();
    let (b, rows, cols) = (usize_lit(cuts), usize_lit(6 * cuts), usize_lit(robot.tree().dof() + cuts));
    let names: Vec<String> = robot.loops().iter().map(|c| c.name.clone()).collect();
    let kinds: Vec<String> = robot.loops().iter().map(|c| c.kind.name().to_string()).collect();
    let indices = |v: &[usize]| {
        let v = v.iter().map(|&i| usize_lit(i));
        quote!([#(#v),*])
    };
    let (na, np) = (usize_lit(robot.active().len()), usize_lit(robot.passive().len()));
    let (active, passive) = (indices(robot.active()), indices(robot.passive()));
    quote! {
        /// Number of cut joints `B` (one per loop): the tree (`DOF` joints) is closed by them.
        pub const CUT_JOINTS: usize = #b;
        /// Rows of the loop constraints, `6 B`: per loop `[linear; angular]` in world axes.
        pub const LOOP_ROWS: usize = #rows;
        /// Columns of the constraint Jacobian, `DOF + B`: the tree's joints, then the cut joints.
        pub const LOOP_COLUMNS: usize = #cols;
        /// Cut joint names, in loop order (the `q_cut` order).
        pub const CUT_JOINT_NAMES: [&str; CUT_JOINTS] = [#(#names),*];
        /// Cut joint kinds (`revolute`, `prismatic`).
        pub const CUT_JOINT_KINDS: [&str; CUT_JOINTS] = [#(#kinds),*];
        /// Number of active (actuated) joints: the closed-loop robot's degrees of freedom.
        pub const ACTIVE_DOF: usize = #na;
        /// The active joints (indices into `q`), the coordinates of the closed-loop dynamics.
        pub const ACTIVE_JOINTS: [usize; ACTIVE_DOF] = #active;
        /// Number of passive tree joints.
        pub const PASSIVE_DOF: usize = #np;
        /// The passive tree joints (indices into `q`), solved from the loop closure.
        pub const PASSIVE_JOINTS: [usize; PASSIVE_DOF] = #passive;
    }
}

/// The per-loop position error and relative rotation outputs of `closure_error`: per loop the
/// three entries of `p_B − p_A`, then the nine of `R_B R_Aᵀ` (row-major).
fn closure_outputs(ld: &LoopDerivation) -> Vec<ExprId> {
    (0..ld.cuts)
        .flat_map(|l| {
            ld.position_error[3 * l..3 * l + 3].iter().chain(&ld.relative_rotation[9 * l..9 * l + 9]).copied()
        })
        .collect()
}

/// `closure_error`'s result: per loop the position error, then the log map of the relative
/// rotation.
fn closure_result(cuts: usize, o: &[TokenStream]) -> TokenStream {
    let logs = (0..cuts).map(|l| {
        let w = ident(&format!("log{l}"));
        let r = &o[12 * l + 3..12 * l + 12];
        let (r0, r1, r2) = (&r[0..3], &r[3..6], &r[6..9]);
        quote!(let #w = rotation_log(&[[#(#r0),*], [#(#r1),*], [#(#r2),*]]);)
    });
    let entries: Vec<TokenStream> = (0..cuts)
        .flat_map(|l| {
            let w = ident(&format!("log{l}"));
            let p = &o[12 * l..12 * l + 3];
            [p[0].clone(), p[1].clone(), p[2].clone(), quote!(#w[0]), quote!(#w[1]), quote!(#w[2])]
        })
        .collect();
    let vector = vector_expr(&entries);
    quote!({
        #(#logs)*
        #vector
    })
}

/// Writes the rotation log map and the loop functions, in this order (their operation counts:
/// `closure_error`, `constraint_jacobian`, `constraint_bias`).
///
/// # Errors
/// [`CodegenError::Emit`] when the emitted tokens do not parse (a bug in the emitter).
pub(super) fn functions(ctx: &mut Ctx, ld: &LoopDerivation) -> Result<(), CodegenError> {
    ctx.w.items(rotation_log())?;
    let input = |name: &str, vars: &[VarId]| (ident(name), vars.to_vec());
    let positions = [input("q", &ld.q), input("q_cut", &ld.q_cut)];
    let states = [input("q", &ld.q), input("q_cut", &ld.q_cut), input("qd", &ld.qd), input("qd_cut", &ld.qd_cut)];
    let (g, cuts) = (&ld.graph, ld.cuts);
    let (rows, cols) = (6 * cuts, ld.n + cuts);
    ctx.function_of(
        g,
        &positions,
        "closure_error",
        quote! {
            /// Loop-closure error `e(q, q_cut)` (`LOOP_ROWS`): per loop `[p_B − p_A; log(R_B R_Aᵀ)]` in world
            /// axes, `A` the cut joint's frame moved by `q_cut`, `B` the closing frame; zero when every loop is
            /// closed.
            pub fn closure_error(q: &[f64; DOF], q_cut: &[f64; CUT_JOINTS]) -> SVector<f64, LOOP_ROWS>
        },
        &closure_outputs(ld),
        |o| closure_result(cuts, o),
    )?;
    ctx.function_of(
        g,
        &positions,
        "constraint_jacobian",
        quote! {
            /// Constraint Jacobian `W(q, q_cut)` (`LOOP_ROWS × LOOP_COLUMNS`): per loop, `W ẋ` is the velocity of
            /// `B`'s origin relative to `A`'s and the angular velocity of `B` relative to `A` (world axes),
            /// `ẋ = (q̇, q̇_cut)`; the tree columns are the geometric Jacobians `J_b(p_B) − J_a(p_A)`.
            pub fn constraint_jacobian(q: &[f64; DOF], q_cut: &[f64; CUT_JOINTS]) -> SMatrix<f64, LOOP_ROWS, LOOP_COLUMNS>
        },
        &ld.constraint_jacobian,
        move |o| matrix_expr(rows, cols, o),
    )?;
    ctx.function_of(
        g,
        &states,
        "constraint_bias",
        quote! {
            /// Velocity-product term `d/dt(W) ẋ` (`LOOP_ROWS`), the time derivative of `W ẋ` at `ẍ = 0`: the loops
            /// stay closed at second order when `W ẍ + bias = 0`.
            pub fn constraint_bias(
                q: &[f64; DOF], q_cut: &[f64; CUT_JOINTS], qd: &[f64; DOF], qd_cut: &[f64; CUT_JOINTS],
            ) -> SVector<f64, LOOP_ROWS>
        },
        &ld.constraint_bias,
        vector_expr,
    )
}

/// The log map of SO(3), `rotation_log`: allocation-free, panic-free straight-line code (the
/// square root and `atan2` through nalgebra's `ComplexField` and `RealField`, so that `libm` serves
/// them without `std`).
fn rotation_log() -> TokenStream {
    quote! {
        /// The rotation vector (unit axis × angle, the angle in `[0, π]`) of the rotation matrix `r` (rows):
        /// `log(r)`. From the skew part `w = (r₃₂ − r₂₃, r₁₃ − r₃₁, r₂₁ − r₁₂) = 2 sin θ u` and
        /// `cos θ = (tr r − 1)/2`; near the identity to second order in `θ`; near `θ = π` the axis is the
        /// column of `r + I ≈ 2 u uᵀ` with the largest diagonal entry (the last of equal ones), normalized.
        pub fn rotation_log(r: &[[f64; 3]; 3]) -> [f64; 3] {
            let w = [r[2][1] - r[1][2], r[0][2] - r[2][0], r[1][0] - r[0][1]];
            let s = 0.5 * ComplexField::sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
            let c = 0.5 * (r[0][0] + r[1][1] + r[2][2] - 1.0);
            let angle = nalgebra::RealField::atan2(s, c);
            if s < 1e-9 && c > 0.0 {
                let k = 0.5 * (1.0 + angle * angle / 6.0);
                return [k * w[0], k * w[1], k * w[2]];
            }
            if s < 1e-9 {
                let d = [r[0][0] + 1.0, r[1][1] + 1.0, r[2][2] + 1.0];
                let col = if d[2] >= d[1] && d[2] >= d[0] {
                    [r[0][2], r[1][2], d[2]]
                } else if d[1] >= d[0] {
                    [r[0][1], d[1], r[2][1]]
                } else {
                    [d[0], r[1][0], r[2][0]]
                };
                let k = angle / ComplexField::sqrt(col[0] * col[0] + col[1] * col[1] + col[2] * col[2]);
                return [k * col[0], k * col[1], k * col[2]];
            }
            let k = angle / (2.0 * s);
            [k * w[0], k * w[1], k * w[2]]
        }
    }
}

/// The `LoopKinematics` implementation `Loops` and the constructor `closed_loop_dynamics`, behind
/// the runtime.
pub(super) fn runtime_tokens(mode: &Mode) -> TokenStream {
    let cfg = runtime_cfg(mode);
    quote! {
        #cfg
        mod closed_loop_impl {
            use super::*;
            use nalgebra::{DMatrix, DVector};
            use resgen_runtime::algorithms::DimensionError;
            use resgen_runtime::dynamics::closed_loop::{ClosedLoopDynamics, LoopKinematics};
            use resgen_runtime::dynamics::{check_matrix, check_vector};
            use resgen_runtime::model::closed_loop::ClosedLoopRobot;

            /// This robot's generated loop-closure functions as a
            /// [`LoopKinematics`](resgen_runtime::dynamics::closed_loop::LoopKinematics).
            #[derive(Clone, Copy, Debug, Default)]
            pub struct Loops;

            fn tree<'a>(input: &'static str, x: &'a [f64]) -> Result<&'a [f64; DOF], DimensionError> {
                x.try_into().map_err(|_| DimensionError { input, expected: DOF, got: x.len() })
            }

            fn cut<'a>(input: &'static str, x: &'a [f64]) -> Result<&'a [f64; CUT_JOINTS], DimensionError> {
                x.try_into().map_err(|_| DimensionError { input, expected: CUT_JOINTS, got: x.len() })
            }

            impl LoopKinematics for Loops {
                fn tree_dof(&self) -> usize { DOF }
                fn cut_joints(&self) -> usize { CUT_JOINTS }
                fn closure_error(&mut self, q_t: &[f64], q_c: &[f64], e: &mut DVector<f64>) -> Result<(), DimensionError> {
                    let (q_t, q_c) = (tree("q_tree", q_t)?, cut("q_cut", q_c)?);
                    check_vector("e", e, LOOP_ROWS)?;
                    e.copy_from(&closure_error(q_t, q_c));
                    Ok(())
                }
                fn constraint_jacobian(&mut self, q_t: &[f64], q_c: &[f64], w: &mut DMatrix<f64>) -> Result<(), DimensionError> {
                    let (q_t, q_c) = (tree("q_tree", q_t)?, cut("q_cut", q_c)?);
                    check_matrix("w", w, LOOP_ROWS, LOOP_COLUMNS)?;
                    w.copy_from(&constraint_jacobian(q_t, q_c));
                    Ok(())
                }
                fn constraint_bias(
                    &mut self, q_t: &[f64], q_c: &[f64], qd_t: &[f64], qd_c: &[f64], bias: &mut DVector<f64>,
                ) -> Result<(), DimensionError> {
                    let (q_t, q_c) = (tree("q_tree", q_t)?, cut("q_cut", q_c)?);
                    let (qd_t, qd_c) = (tree("qd_tree", qd_t)?, cut("qd_cut", qd_c)?);
                    check_vector("bias", bias, LOOP_ROWS)?;
                    bias.copy_from(&constraint_bias(q_t, q_c, qd_t, qd_c));
                    Ok(())
                }
            }

            /// Why [`closed_loop_dynamics`] refused a robot: it is not the robot this crate was generated from.
            #[derive(Clone, Debug, PartialEq, Eq)]
            pub struct OtherRobot {
                /// What differs (the number of tree or cut joints, a joint name, the active joints).
                pub what: &'static str,
            }

            impl core::fmt::Display for OtherRobot {
                fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
                    write!(f, "the closed-loop robot is not robot `{}` of this generated crate: its {} differ; load the robot file the crate was generated from", NAME, self.what)
                }
            }

            impl core::error::Error for OtherRobot {}

            /// The closed-loop dynamics in the active joints ([`ACTIVE_JOINTS`]) over this crate's [`Model`]
            /// (the tree) and [`Loops`]: `robot` is the robot this crate was generated from (it gives the
            /// passive-joint solution its unknowns; load it from the robot file named in the header).
            ///
            /// # Errors
            /// [`OtherRobot`] when `robot`'s tree joints, cut joints or active joints are not this crate's.
            pub fn closed_loop_dynamics(robot: &ClosedLoopRobot) -> Result<ClosedLoopDynamics<Model, Loops>, OtherRobot> {
                let other = |what| Err(OtherRobot { what });
                if robot.tree().dof() != DOF || robot.tree().joints().iter().zip(JOINT_NAMES).any(|(j, n)| j.name != n) {
                    return other("tree joints");
                }
                if robot.loops().len() != CUT_JOINTS || robot.loops().iter().zip(CUT_JOINT_NAMES).any(|(c, n)| c.name != n) {
                    return other("cut joints");
                }
                if robot.active() != &ACTIVE_JOINTS[..] {
                    return other("active joints");
                }
                ClosedLoopDynamics::new(robot, Model, Loops).map_err(|_| OtherRobot { what: "sizes" })
            }
        }
        #cfg
        pub use closed_loop_impl::{Loops, OtherRobot, closed_loop_dynamics};
    }
}
