//! The kinematics functions of a generated crate: one private pose and one private Jacobian
//! function per named frame and per body, and the public functions that dispatch to them by index.

use proc_macro2::TokenStream;
use quote::quote;
use resgen_runtime::Robot;

use super::emitter::{Ctx, ident, jacobian_expr, jacobian_outputs, pose_expr, pose_outputs};
use crate::emit::rust::usize_lit;

/// `frame_pose`, `frame_jacobian`, `body_pose` and `point_jacobian`, followed by the private
/// per-frame and per-body functions they dispatch to. Operation counts are recorded per function,
/// e.g. `frame_pose[tool0]`.
pub(super) fn functions(ctx: &mut Ctx, robot: &Robot) -> TokenStream {
    let d = ctx.d;
    let n = d.n;
    let mut private = TokenStream::new();
    let mut frame_pose_arms = Vec::new();
    let mut frame_jac_arms = Vec::new();
    for k in 0..robot.frames().len() {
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
        let name = &robot.bodies()[i].name;
        let b = ctx.body(&format!("body_pose[{name}]"), &pose_outputs(&d.body_poses[i]), &["q"]);
        let (st, ex) = (b.statements, pose_expr(&b.outputs));
        let b = ctx.body(&format!("point_jacobian[{name}]"), &jacobian_outputs(&d.point_jacobians[i]), &["q", "point"]);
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
    quote! {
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
    }
}
