//! URDF parser: the ROS Unified Robot Description Format, <http://wiki.ros.org/urdf/XML>
//! (elements [`<link>`](http://wiki.ros.org/urdf/XML/link) and
//! [`<joint>`](http://wiki.ros.org/urdf/XML/joint)).
//!
//! The text is read twice:
//!
//! 1. a [`roxmltree`] pass (module `outline`, with the element readers of `xml`) checks that the
//!    file is well-formed XML with a `<robot>` root, nested at most [`MAX_DEPTH`] levels deep
//!    (roxmltree parses without recursion; `urdf-rs` does not), checks the structure of every `<link>` and
//!    `<joint>` and every number resgen reads (with the line of the element at fault), and records
//!    what `urdf-rs` hides: whether `<inertial>`, `<axis>` and `<limit>` are present and which
//!    `<limit>` attributes are given;
//! 2. [`urdf_rs::read_from_string`] gives the data, which module `convert` maps as below.
//!
//! Mapping into a [`RobotBuilder`]:
//!
//! * a link's `<inertial><origin xyz rpy>` places the centre of mass and the axes of `<inertia>`
//!   (a tensor about the centre of mass); the link's inertia is
//!   `Inertia::from_com(mass, xyz, R·I·Rᵀ)` with `R = Rz(yaw)·Ry(pitch)·Rx(roll)`;
//!   a link without `<inertial>` is massless, as the spec says; that, and a link with zero mass and
//!   inertia, gives a warning (not for root links, whose mass never enters the dynamics);
//! * `<collision>` elements become [`Collision`]s (box, cylinder, capsule, sphere, mesh, whose
//!   file is not read) placed by their `<origin>` in the link frame; `<visual>` elements are
//!   checked but not kept; `<transmission>`, `<gazebo>` and other top-level elements are ignored;
//! * a joint's `<origin>` is the joint frame (= child link frame at `q = 0`) in the parent link
//!   frame; `<axis xyz>` is in the joint frame, `(1, 0, 0)` when absent (the spec's default, with a
//!   warning); `revolute`, `continuous`, `prismatic` joints move, `fixed` joints are merged by the
//!   builder; `floating`, `planar` and `spherical` joints are rejected (resgen models fixed-base
//!   robots with 1-DoF joints);
//! * `revolute` and `prismatic` joints must have a `<limit>` (as urdfdom requires): its `lower` and
//!   `upper` become [`Limits`], `effort` and `velocity` (≥ 0) when given and finite; continuous joints
//!   have no limits; `<dynamics damping friction>` become [`Drive::viscous_friction`] and
//!   [`Drive::coulomb_friction`]; `<mimic>` is ignored with a warning (the joint stays an
//!   independent degree of freedom);
//! * joints are numbered depth-first from the root, children by joint name
//!   ([`ChildOrder::DepthFirstByName`], the order of urdfdom and Pinocchio).
//!
//! URDF 1.1 `quat_xyzw` origins and URDF 1.2 limit defaults are handled by `urdf-rs`. Names are
//! kept verbatim. The tree itself (duplicate names, missing links, loops, roots, inertia validity)
//! is checked by [`RobotBuilder::build`].
//!
//! [`Collision`]: crate::model::Collision
//! [`Limits`]: crate::model::Limits
//! [`Drive::viscous_friction`]: crate::model::Drive::viscous_friction
//! [`Drive::coulomb_friction`]: crate::model::Drive::coulomb_friction

mod convert;
mod outline;
mod xml;

pub use outline::MAX_DEPTH;

use crate::model::{ChildOrder, RobotBuilder};
use crate::parse::common::default_name;
use crate::{ModelError, Robot};

/// Parses URDF text into a description (not yet validated as a tree: see [`RobotBuilder::build`]).
///
/// `file` is used in error messages and as the description's source.
///
/// # Errors
/// [`ModelError::Syntax`] for an empty file, XML that is not well-formed (with line and column) and
/// data `urdf-rs` rejects; [`ModelError::Invalid`] for elements nested deeper than [`MAX_DEPTH`], a
/// negative `effort` or `velocity` limit, a root element other than `<robot>`, an
/// unexpanded xacro file, a missing or malformed required element or attribute, a number that is
/// malformed or not finite, a revolute or prismatic joint without `<limit>`, and `floating`,
/// `planar`, `spherical` or unknown joint types. Each names the element and its line.
pub fn description_from_str(text: &str, file: &str) -> Result<RobotBuilder, ModelError> {
    let text = crate::input::strip_bom(text);
    let outline = outline::Outline::read(text, file)?;
    let urdf = urdf_rs::read_from_string(text)
        .map_err(|e| ModelError::Syntax { file: file.into(), message: format!("not a valid URDF: {e}") })?;
    if urdf.links.len() != outline.links.len() || urdf.joints.len() != outline.joints.len() {
        return Err(ModelError::Syntax {
            file: file.into(),
            message: format!(
                "the XML reader found {} links and {} joints but urdf-rs read {} and {}; check that every <link> and <joint> is a direct child of <robot>",
                outline.links.len(),
                outline.joints.len(),
                urdf.links.len(),
                urdf.joints.len()
            ),
        });
    }
    let name = if urdf.name.trim().is_empty() { default_name(file) } else { urdf.name.clone() };
    let mut b = RobotBuilder::new(name, file);
    b.order = ChildOrder::DepthFirstByName;
    convert::links(&urdf, &outline, &mut b);
    convert::joints(&urdf, &outline, file, &mut b)?;
    Ok(b)
}

/// Parses and builds a URDF robot.
///
/// # Errors
/// As [`description_from_str`] and [`RobotBuilder::build`].
pub fn from_str(text: &str, file: &str) -> Result<Robot, ModelError> {
    description_from_str(text, file)?.build()
}
