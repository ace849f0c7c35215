//! Elastic-joint sidecar files (`--elastic FILE.toml`): the drive train of each joint of a robot.
//!
//! ```toml
//! [joint.panda_joint1]
//! stiffness = 6696.5          # K (N·m/rad, N/m for a prismatic joint), required
//! damping = 11.5              # D (N·m·s/rad), default 0
//! gear_ratio = 50.0           # n, default 1
//! rotor_inertia = 1.0e-4      # I_m about the spin axis (kg·m², rotor side), default 0
//! rotor_transverse_inertia = 4.6e-5   # about a normal to the spin axis (kg·m²), default 0
//! rotor_mass = 0.38           # kg, default 0
//! motor_viscous_friction = 0.0        # motor side, θ units (N·m·s/rad), default 0
//! motor_coulomb_friction = 0.0        # motor side, θ units (N·m), default 0
//! # rotor_xyz = [0, 0, 0.05]  # optional rotor placement in the parent link's frame (m)
//! # rotor_rpy = [0, 0, 0]     # (rad, URDF roll-pitch-yaw)
//! # rotor_axis = [0, 0, 1]    # spin axis in the rotor frame
//! ```
//!
//! One `[joint.NAME]` table per moving joint. Without a placement the rotor sits at the joint's
//! origin and spins about the joint's axis; with any of `rotor_xyz`, `rotor_rpy`, `rotor_axis`, the
//! missing ones default to zero and to the joint's axis (expressed in the rotor frame). An unknown
//! key or joint, a missing table or an out-of-range value is an error naming the file, the table and
//! the field. See [`crate::model::elastic`] for the model.

use std::path::Path;

use crate::model::elastic::{ElasticJoint, ElasticRobot, RotorPlacement};
use crate::spatial::{Real, Transform, Vec3};
use crate::{ModelError, Robot};

/// The keys of a `[joint.NAME]` table.
pub const FIELDS: [&str; 11] = [
    "stiffness",
    "damping",
    "gear_ratio",
    "rotor_inertia",
    "rotor_transverse_inertia",
    "rotor_mass",
    "motor_viscous_friction",
    "motor_coulomb_friction",
    "rotor_xyz",
    "rotor_rpy",
    "rotor_axis",
];

fn number(file: &str, element: &str, field: &str, v: &toml::Value) -> Result<Real, ModelError> {
    match v {
        toml::Value::Float(x) => Ok(*x),
        toml::Value::Integer(i) => Ok(*i as Real),
        other => Err(ModelError::invalid(
            file,
            format!("{element}: {field}"),
            format!("expected a number, found a {}", other.type_str()),
            format!("write {field} = <number>"),
        )),
    }
}

fn vector(file: &str, element: &str, field: &str, v: &toml::Value) -> Result<Vec3, ModelError> {
    let wrong = || {
        ModelError::invalid(
            file,
            format!("{element}: {field}"),
            "expected an array of 3 numbers",
            format!("write {field} = [x, y, z]"),
        )
    };
    let toml::Value::Array(a) = v else { return Err(wrong()) };
    if a.len() != 3 {
        return Err(wrong());
    }
    let mut out = Vec3::zeros();
    for (k, x) in a.iter().enumerate() {
        out[k] = number(file, element, field, x)?;
    }
    Ok(out)
}

/// Reads one `[joint.NAME]` table; `axis` is the joint's axis in its parent link's frame, used when a
/// placement is given without `rotor_axis`.
fn joint_table(file: &str, name: &str, table: &toml::Table, axis: Option<Vec3>) -> Result<ElasticJoint, ModelError> {
    let element = format!("[joint.{name}]");
    if let Some(key) = table.keys().find(|k| !FIELDS.contains(&k.as_str())) {
        return Err(ModelError::invalid(
            file,
            format!("{element}: {key}"),
            format!("unknown field \"{key}\""),
            format!("use only {}", FIELDS.join(", ")),
        ));
    }
    let get = |field: &str| table.get(field).map(|v| number(file, &element, field, v)).transpose();
    let Some(stiffness) = get("stiffness")? else {
        return Err(ModelError::invalid(
            file,
            format!("{element}: stiffness"),
            "the joint has no stiffness",
            "add stiffness = <N·m/rad> (a stiff joint: a large value)",
        ));
    };
    let mut p = ElasticJoint::new(stiffness);
    p.damping = get("damping")?.unwrap_or(0.0);
    p.gear_ratio = get("gear_ratio")?.unwrap_or(1.0);
    p.rotor_inertia = get("rotor_inertia")?.unwrap_or(0.0);
    p.rotor_transverse_inertia = get("rotor_transverse_inertia")?.unwrap_or(0.0);
    p.rotor_mass = get("rotor_mass")?.unwrap_or(0.0);
    p.motor_viscous_friction = get("motor_viscous_friction")?.unwrap_or(0.0);
    p.motor_coulomb_friction = get("motor_coulomb_friction")?.unwrap_or(0.0);
    let vec = |field: &str| table.get(field).map(|v| vector(file, &element, field, v)).transpose();
    let (xyz, rpy, rotor_axis) = (vec("rotor_xyz")?, vec("rotor_rpy")?, vec("rotor_axis")?);
    if xyz.is_some() || rpy.is_some() || rotor_axis.is_some() {
        let link_x_rotor = Transform::from_xyz_rpy(&xyz.unwrap_or_default(), &rpy.unwrap_or_default());
        let axis = match (rotor_axis, axis) {
            (Some(a), _) => a,
            (None, Some(a)) => link_x_rotor.rot.transpose() * a,
            (None, None) => Vec3::z(),
        };
        p.rotor = Some(RotorPlacement { link_x_rotor, axis });
    }
    Ok(p)
}

/// Reads the parameters of a sidecar file's text (`file` names it in messages), by joint name, in
/// the order of the joints of `robot` (names that are not joints of `robot` come last).
///
/// # Errors
/// TOML syntax, a key other than `joint`, a `joint.NAME` that is not a table, an unknown field or
/// a value of the wrong type.
pub fn params_from_str(text: &str, file: &str, robot: &Robot) -> Result<Vec<(String, ElasticJoint)>, ModelError> {
    let root: toml::Table =
        toml::from_str(text).map_err(|e| ModelError::Syntax { file: file.into(), message: e.to_string() })?;
    if let Some(key) = root.keys().find(|k| k.as_str() != "joint") {
        return Err(ModelError::invalid(
            file,
            key.as_str(),
            format!("unknown key \"{key}\""),
            "give one [joint.NAME] table per joint, nothing else",
        ));
    }
    let Some(joints) = root.get("joint") else {
        return Ok(Vec::new());
    };
    let toml::Value::Table(joints) = joints else {
        return Err(ModelError::invalid(file, "joint", "expected tables [joint.NAME]", "write [joint.NAME] tables"));
    };
    let mut out = Vec::with_capacity(joints.len());
    for (name, table) in joints {
        let toml::Value::Table(table) = table else {
            return Err(ModelError::invalid(
                file,
                format!("joint.{name}"),
                "expected a table",
                format!("write the joint's fields under [joint.{name}]"),
            ));
        };
        let axis = robot.joint_index(name).map(|i| {
            let j = &robot.joints()[i];
            let link_x_joint = link_x_joint(robot, i);
            link_x_joint.rot * j.axis
        });
        out.push((name.clone(), joint_table(file, name, table, axis)?));
    }
    out.sort_by_key(|(name, _)| robot.joint_index(name).unwrap_or(usize::MAX));
    Ok(out)
}

/// Joint `i`'s frame in its parent link's frame (the joint placement is in the parent body's
/// frame, which differs when the parent link is merged into another body).
fn link_x_joint(robot: &Robot, i: usize) -> Transform {
    let j = &robot.joints()[i];
    let link = robot.description().joints.iter().find(|s| s.name == j.name).map(|s| s.parent.as_str());
    match link.and_then(|l| robot.frames().iter().find(|f| f.name == l)) {
        Some(frame) => frame.body_x_frame.inverse().compose(&j.placement),
        None => j.placement,
    }
}

/// Reads a sidecar file (a regular file of at most [`Kind::Robot`](crate::input::Kind::Robot)'s
/// size; a byte-order mark is skipped) and builds the elastic robot on `robot`.
///
/// # Errors
/// When the file cannot be read or is invalid (see [`params_from_str`] and [`ElasticRobot::new`]).
pub fn load(path: impl AsRef<Path>, robot: Robot) -> Result<ElasticRobot, ModelError> {
    let path = path.as_ref();
    let file = path.display().to_string();
    let text = crate::input::read_text(path, crate::input::Kind::Robot)
        .map_err(|source| ModelError::Io { file: file.clone(), source })?;
    let params = params_from_str(crate::input::strip_bom(&text), &file, &robot)?;
    ElasticRobot::new(robot, &params, &file)
}
