//! The second URDF pass: `urdf-rs` data, with what the first pass learned (lines, which optional
//! elements are written), mapped into the [`RobotBuilder`]'s links and joints as the module docs of
//! [`super`] describe.

use std::collections::BTreeSet;

use super::outline::{JointOutline, Outline, unsupported_type};
use crate::ModelError;
use crate::error::Warning;
use crate::model::{Collision, Drive, JointKind, JointSpec, JointSpecKind, Limits, LinkSpec, RobotBuilder, Shape};
use crate::spatial::{Inertia, Mat3, Transform, Vec3, rpy_to_matrix};

/// Adds every link with its inertia and collision shapes; warns about massless links that are
/// not roots.
pub(super) fn links(urdf: &urdf_rs::Robot, outline: &Outline, b: &mut RobotBuilder) {
    let children: BTreeSet<&str> = urdf.joints.iter().map(|j| j.child.link.as_str()).collect();
    for (l, o) in urdf.links.iter().zip(&outline.links) {
        let element = format!("link \"{}\" (line {})", l.name, o.line);
        let inertia = if o.inertial { link_inertia(&l.inertial) } else { Inertia::zero() };
        if children.contains(l.name.as_str()) {
            if !o.inertial {
                b.warnings.push(Warning {
                    element: element.clone(),
                    message: "no <inertial>: massless, as the URDF spec says".into(),
                });
            } else if inertia.mass == 0.0 && inertia.i_o.iter().all(|v| *v == 0.0) {
                b.warnings.push(Warning {
                    element: element.clone(),
                    message: "zero mass and inertia: massless (the link only carries a frame)".into(),
                });
            }
        }
        let mut spec = LinkSpec::new(l.name.clone(), inertia);
        spec.collisions = l
            .collision
            .iter()
            .map(|c| Collision { link: l.name.clone(), body_x_shape: pose(&c.origin), shape: shape(&c.geometry) })
            .collect();
        b.link(spec);
    }
}

/// Adds every joint.
///
/// # Errors
/// [`ModelError::Invalid`] for a revolute or prismatic joint without `<limit>`, and (as a guard,
/// the first pass rejects them) for `floating`, `planar` and `spherical` joints.
pub(super) fn joints(
    urdf: &urdf_rs::Robot,
    outline: &Outline,
    file: &str,
    b: &mut RobotBuilder,
) -> Result<(), ModelError> {
    for (j, o) in urdf.joints.iter().zip(&outline.joints) {
        let spec = joint(j, o, file, b)?;
        b.joint(spec);
    }
    Ok(())
}

/// One joint: kind, origin and axis, limits, dynamics; warns about a missing `<axis>` and an
/// ignored `<mimic>`.
fn joint(j: &urdf_rs::Joint, o: &JointOutline, file: &str, b: &mut RobotBuilder) -> Result<JointSpec, ModelError> {
    let element = format!("joint \"{}\" (line {})", j.name, o.line);
    let kind = match j.joint_type {
        urdf_rs::JointType::Revolute => JointSpecKind::Moving(JointKind::Revolute),
        urdf_rs::JointType::Continuous => JointSpecKind::Moving(JointKind::Continuous),
        urdf_rs::JointType::Prismatic => JointSpecKind::Moving(JointKind::Prismatic),
        urdf_rs::JointType::Fixed => JointSpecKind::Fixed,
        urdf_rs::JointType::Floating | urdf_rs::JointType::Planar | urdf_rs::JointType::Spherical => {
            // Rejected by the first pass; kept as a guard.
            return Err(unsupported_type(file, &element, &format!("{:?}", j.joint_type), &j.child.link));
        }
    };
    let mut spec = JointSpec::new(j.name.clone(), kind, j.parent.link.clone(), j.child.link.clone());
    spec.origin = pose(&j.origin);
    spec.axis = Vec3::from(j.axis.xyz.0);
    if let JointSpecKind::Moving(k) = kind {
        if !o.axis {
            b.warnings.push(Warning {
                element: element.clone(),
                message: "no <axis>: the URDF default axis (1, 0, 0) is used".into(),
            });
        }
        if k != JointKind::Continuous {
            let Some(lo) = &o.limit else {
                return Err(ModelError::invalid(
                    file,
                    &element,
                    format!("a {} joint has no <limit> (the URDF spec requires one)", k.name()),
                    format!(
                        "add <limit lower=\"..\" upper=\"..\" effort=\"..\" velocity=\"..\"/>{}",
                        if k == JointKind::Revolute {
                            ", or make it type=\"continuous\" if it has no position limits"
                        } else {
                            ""
                        }
                    ),
                ));
            };
            let l = &j.limit;
            spec.limits = Some(Limits {
                lower: l.lower,
                upper: l.upper,
                velocity: (lo.velocity && l.velocity.is_finite()).then_some(l.velocity),
                effort: (lo.effort && l.effort.is_finite()).then_some(l.effort),
            });
        }
    }
    if let Some(d) = &j.dynamics {
        spec.drive = Drive { viscous_friction: d.damping, coulomb_friction: d.friction, ..Drive::default() };
    }
    if let Some(m) = &j.mimic {
        b.warnings.push(Warning {
            element: element.clone(),
            message: format!(
                "<mimic joint=\"{}\"> is ignored: the joint is an independent degree of freedom (lock it with --lock {}=VALUE to remove it)",
                m.joint, j.name
            ),
        });
    }
    Ok(spec)
}

/// An `<origin xyz rpy>`.
fn pose(p: &urdf_rs::Pose) -> Transform {
    Transform::from_xyz_rpy(&Vec3::from(p.xyz.0), &Vec3::from(p.rpy.0))
}

/// Inertia in the link frame: `<inertia>` is about the CoM in the inertial frame's axes.
fn link_inertia(i: &urdf_rs::Inertial) -> Inertia {
    let t = &i.inertia;
    let i_frame = Mat3::new(t.ixx, t.ixy, t.ixz, t.ixy, t.iyy, t.iyz, t.ixz, t.iyz, t.izz);
    let r = rpy_to_matrix(&Vec3::from(i.origin.rpy.0));
    Inertia::from_com(i.mass.value, &Vec3::from(i.origin.xyz.0), &(r * i_frame * r.transpose()))
}

/// A collision shape (a mesh keeps its file name; the file is not read).
fn shape(g: &urdf_rs::Geometry) -> Shape {
    match g {
        urdf_rs::Geometry::Box { size } => Shape::Box { size: Vec3::from(size.0) },
        urdf_rs::Geometry::Cylinder { radius, length } => Shape::Cylinder { radius: *radius, length: *length },
        urdf_rs::Geometry::Capsule { radius, length } => Shape::Capsule { radius: *radius, length: *length },
        urdf_rs::Geometry::Sphere { radius } => Shape::Sphere { radius: *radius },
        urdf_rs::Geometry::Mesh { filename, scale } => Shape::Mesh {
            filename: filename.clone(),
            scale: scale.map_or_else(|| Vec3::repeat(1.0), |s| Vec3::from(s.0)),
        },
    }
}
