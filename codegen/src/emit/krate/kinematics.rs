//! The kinematics functions of a generated crate: one private pose and one private Jacobian
//! function per named frame and per body, and the public functions that dispatch to them by index.

use quote::quote;
use resgen_runtime::Robot;

use super::emitter::{Ctx, ident, jacobian_expr, jacobian_outputs, pose_expr, pose_outputs};
use crate::CodegenError;
use crate::emit::rust::usize_lit;

/// Writes `frame_pose`, `frame_jacobian`, `body_pose` and `point_jacobian`, followed by the
/// private per-frame and per-body functions they dispatch to. Operation counts are recorded per
/// function, e.g. `frame_pose[tool0]`.
///
/// # Errors
/// [`CodegenError::Emit`] when the emitted tokens do not parse (a bug in the emitter).
pub(super) fn functions(ctx: &mut Ctx, robot: &Robot) -> Result<(), CodegenError> {
    let d = ctx.d;
    let n = d.n;
    dispatch(ctx, robot.frames().len(), n)?;
    for k in 0..robot.frames().len() {
        let (fp, fj) = (ident(&format!("frame_pose_{k}")), ident(&format!("frame_jacobian_{k}")));
        let name = &robot.frames()[k].name;
        ctx.function(
            &format!("frame_pose[{name}]"),
            quote!(#[inline] fn #fp(q: &[f64; DOF]) -> Matrix4<f64>),
            &pose_outputs(&d.frame_poses[k]),
            &["q"],
            pose_expr,
        )?;
        ctx.function(
            &format!("frame_jacobian[{name}]"),
            quote!(#[inline] fn #fj(q: &[f64; DOF]) -> SMatrix<f64, 6, DOF>),
            &jacobian_outputs(&d.frame_jacobians[k]),
            &["q"],
            |o| jacobian_expr(n, o),
        )?;
    }
    for i in 0..n {
        let (bp, pj) = (ident(&format!("body_pose_{i}")), ident(&format!("point_jacobian_{i}")));
        let name = &robot.bodies()[i].name;
        ctx.function(
            &format!("body_pose[{name}]"),
            quote!(#[inline] fn #bp(q: &[f64; DOF]) -> Matrix4<f64>),
            &pose_outputs(&d.body_poses[i]),
            &["q"],
            pose_expr,
        )?;
        ctx.function(
            &format!("point_jacobian[{name}]"),
            quote!(#[inline] fn #pj(q: &[f64; DOF], point: &[f64; 3]) -> SMatrix<f64, 6, DOF>),
            &jacobian_outputs(&d.point_jacobians[i]),
            &["q", "point"],
            |o| jacobian_expr(n, o),
        )?;
    }
    Ok(())
}

/// The public functions that dispatch by index to the private per-frame (`frames` of them) and
/// per-body (`n`) functions.
fn dispatch(ctx: &mut Ctx, frames: usize, n: usize) -> Result<(), CodegenError> {
    let arms = |count: usize, f: &dyn Fn(usize) -> proc_macro2::TokenStream| {
        (0..count)
            .map(|k| {
                let (kl, call) = (usize_lit(k), f(k));
                quote!(#kl => Some(#call))
            })
            .collect::<Vec<_>>()
    };
    let frame_pose_arms = arms(frames, &|k| {
        let f = ident(&format!("frame_pose_{k}"));
        quote!(#f(q))
    });
    let frame_jac_arms = arms(frames, &|k| {
        let f = ident(&format!("frame_jacobian_{k}"));
        quote!(#f(q))
    });
    let body_pose_arms = arms(n, &|i| {
        let f = ident(&format!("body_pose_{i}"));
        quote!(#f(q))
    });
    let point_jac_arms = arms(n, &|i| {
        let f = ident(&format!("point_jacobian_{i}"));
        quote!(#f(q, point))
    });
    ctx.w.items(quote! {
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
    })
}
