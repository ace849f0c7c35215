//! The constants of a generated crate: the robot's name, sizes, joint, body and frame names and
//! kinds, limits, tree structure and gravity, and the index modules `joints`, `frames`, `bodies`
//! (sanitized, de-duplicated identifiers: DESIGN principle 5).

use proc_macro2::TokenStream;
use quote::quote;
use resgen_runtime::Robot;

use super::emitter::ident;
use crate::emit::ident::screaming_idents;
use crate::emit::rust::{float_lit, usize_lit};

fn str_array(items: &[String]) -> TokenStream {
    quote!([#(#items),*])
}

fn option_lit(v: Option<usize>) -> TokenStream {
    match v.map(usize_lit) {
        Some(p) => quote!(Some(#p)),
        None => quote!(None),
    }
}

/// `pub const NAME: usize = i;` per name, documented by `doc(i, name)`.
fn index_consts(names: &[String], doc: impl Fn(usize, &str) -> String) -> Vec<TokenStream> {
    screaming_idents(names.iter().map(String::as_str))
        .into_iter()
        .enumerate()
        .map(|(i, c)| {
            let (c, il) = (ident(&c), usize_lit(i));
            let doc = doc(i, &names[i].escape_default().to_string());
            quote!(#[doc = #doc] pub const #c: usize = #il;)
        })
        .collect()
}

/// The constants and the index modules, in the order of the generated file.
pub(super) fn items(robot: &Robot) -> TokenStream {
    let joint_names: Vec<String> = robot.joints().iter().map(|j| j.name.clone()).collect();
    let body_names: Vec<String> = robot.bodies().iter().map(|b| b.name.clone()).collect();
    let frame_names: Vec<String> = robot.frames().iter().map(|f| f.name.clone()).collect();
    let joint_kinds: Vec<String> = robot.joints().iter().map(|j| j.kind.name().to_string()).collect();
    let lower: Vec<TokenStream> =
        robot.joints().iter().map(|j| float_lit(j.limits.map_or(f64::NEG_INFINITY, |l| l.lower))).collect();
    let upper: Vec<TokenStream> =
        robot.joints().iter().map(|j| float_lit(j.limits.map_or(f64::INFINITY, |l| l.upper))).collect();
    let parents: Vec<TokenStream> = robot.joints().iter().map(|j| option_lit(j.parent)).collect();
    let frame_bodies: Vec<TokenStream> = robot.frames().iter().map(|f| option_lit(f.body)).collect();
    let gravity: Vec<TokenStream> = robot.gravity().iter().map(|&v| float_lit(v)).collect();
    let joint_consts = index_consts(&joint_names, |_, name| format!(" Index of joint `{name}`."));
    let frame_consts = index_consts(&frame_names, |_, name| format!(" Index of frame `{name}`."));
    let body_consts =
        index_consts(&body_names, |i, name| format!(" Index of body `{name}` (moved by joint {}).", i + 1));
    let robot_name = robot.name().to_string();
    let (n_lit, nf_lit) = (usize_lit(robot.dof()), usize_lit(robot.frames().len()));
    let (jn, jk, bn, fnm) =
        (str_array(&joint_names), str_array(&joint_kinds), str_array(&body_names), str_array(&frame_names));
    quote! {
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
        /// Frame indices by name (for [`frame_pose`] and [`frame_jacobian`]).
        pub mod frames { #(#frame_consts)* }
        /// Body indices by name (for [`body_pose`] and [`point_jacobian`]).
        pub mod bodies { #(#body_consts)* }
    }
}
