//! Elastic-joint robots: a rigid [`Robot`] whose joints are driven through springs by rotors.
//!
//! Source: seed 000, slides "Robots with elastic joints" (Spong's reduced model) and "A more
//! complete dynamic model" (Tomei; motor–link coupling `N(q)`). Joint `i` of the link chain has
//! stiffness `K_i` and damping `D_i`; its motor's rotor, of spin inertia `I_mi` (rotor side) and
//! gear ratio `n_i`, is a balanced axisymmetric body mounted on the parent link of joint `i`. `θ_i`
//! is the motor position reflected through the gear (the rotor turns by `n_i θ_i` relative to its
//! parent), so the joint torque is `τ_J = K (θ − q) + D (θ̇ − q̇)`.
//!
//! By default rotor `i` sits at joint `i`'s origin and spins about joint `i`'s axis; a
//! [`RotorPlacement`] puts it anywhere on the parent link. The rotor's angular velocity is
//! `ω_ri = ω_parent + n_i θ̇_i a_i` (`a_i` its spin axis), which is what couples links and motors
//! in the complete model.
//!
//! Coordinates are `(q, θ)`, `2n` in all, `q` in the rigid robot's order and `θ_i` for joint `i`.

use crate::error::{ModelError, Warning};
use crate::model::{Body, Drive, Frame, Joint, JointKind, Robot};
use crate::spatial::{Inertia, Mat3, Real, Transform, Vec3};

/// Which elastic-joint model.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum ElasticModel {
    /// Tomei's complete model: the rotors' kinetic energy includes the parent links' angular
    /// velocity, which gives the coupling inertia `N(q)` (seed 000, "A more complete dynamic model").
    #[default]
    Complete,
    /// Spong's reduced model: the rotors' spin energy depends on `θ̇` only (`N ≡ 0`); their mass and
    /// transverse inertia still move with the links (seed 000, "Robots with elastic joints").
    Spong,
}

impl ElasticModel {
    /// Lower-case name (`complete`, `spong`).
    pub fn name(self) -> &'static str {
        match self {
            ElasticModel::Complete => "complete",
            ElasticModel::Spong => "spong",
        }
    }
}

/// Where a rotor sits, when not at its joint's origin: in the frame of the joint's parent link
/// (the link named in the description, which may be merged into a moving body).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RotorPlacement {
    /// Rotor frame in the parent link's frame.
    pub link_x_rotor: Transform,
    /// Spin axis in the rotor frame (any non-zero length; normalized when the model is built).
    pub axis: Vec3,
}

/// Drive-train parameters of one elastic joint (SI units; rad or m on the link side).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ElasticJoint {
    /// Joint stiffness `K_i` (N·m/rad, or N/m for a prismatic joint), > 0.
    pub stiffness: Real,
    /// Joint damping `D_i` (N·m·s/rad or N·s/m), ≥ 0.
    pub damping: Real,
    /// Gear ratio `n_i` (rotor angle per unit of joint motion), non-zero; a negative ratio turns
    /// the rotor the other way.
    pub gear_ratio: Real,
    /// Rotor inertia about its spin axis `I_mi` (kg·m², rotor side: the motor-side inertia is
    /// `n_i² I_mi`), ≥ 0.
    pub rotor_inertia: Real,
    /// Rotor inertia about any axis through its centre normal to the spin axis (kg·m²), ≥ 0.
    pub rotor_transverse_inertia: Real,
    /// Rotor mass (kg), on the spin axis at the rotor frame's origin, ≥ 0.
    pub rotor_mass: Real,
    /// Motor-side viscous friction `F_v` (N·m·s/rad, in `θ` units): `τ_f = F_v θ̇`, ≥ 0.
    pub motor_viscous_friction: Real,
    /// Motor-side Coulomb friction `F_s` (N·m, in `θ` units): `τ_f = F_s sign(θ̇)`, ≥ 0.
    pub motor_coulomb_friction: Real,
    /// Rotor placement; `None`: at the joint's origin, spinning about the joint axis.
    pub rotor: Option<RotorPlacement>,
}

impl ElasticJoint {
    /// A joint of stiffness `stiffness` with gear ratio 1, no damping, no rotor inertia or mass and
    /// no motor friction.
    pub fn new(stiffness: Real) -> Self {
        ElasticJoint {
            stiffness,
            damping: 0.0,
            gear_ratio: 1.0,
            rotor_inertia: 0.0,
            rotor_transverse_inertia: 0.0,
            rotor_mass: 0.0,
            motor_viscous_friction: 0.0,
            motor_coulomb_friction: 0.0,
            rotor: None,
        }
    }

    /// The rotor's inertia in its own frame (spin axis `axis`, unit): mass on the axis at the
    /// origin, `I_m` about the axis and `I_t` about every normal to it.
    fn rotor_body(&self, axis: &Vec3) -> Inertia {
        let aat = axis * axis.transpose();
        let i = aat * self.rotor_inertia + (Mat3::identity() - aat) * self.rotor_transverse_inertia;
        Inertia::from_com(self.rotor_mass, &Vec3::zeros(), &i)
    }

    /// Checks the numbers; `element` names the joint's table in messages.
    pub(crate) fn check(&self, file: &str, element: &str) -> Result<(), ModelError> {
        let fields = [
            ("stiffness", self.stiffness, "> 0", self.stiffness > 0.0),
            ("damping", self.damping, "≥ 0", self.damping >= 0.0),
            ("gear_ratio", self.gear_ratio, "non-zero", self.gear_ratio != 0.0),
            ("rotor_inertia", self.rotor_inertia, "≥ 0", self.rotor_inertia >= 0.0),
            ("rotor_transverse_inertia", self.rotor_transverse_inertia, "≥ 0", self.rotor_transverse_inertia >= 0.0),
            ("rotor_mass", self.rotor_mass, "≥ 0", self.rotor_mass >= 0.0),
            ("motor_viscous_friction", self.motor_viscous_friction, "≥ 0", self.motor_viscous_friction >= 0.0),
            ("motor_coulomb_friction", self.motor_coulomb_friction, "≥ 0", self.motor_coulomb_friction >= 0.0),
        ];
        for (field, value, want, ok) in fields {
            if !value.is_finite() || !ok {
                return Err(ModelError::invalid(
                    file,
                    format!("{element}: {field}"),
                    format!("{value} is not a finite number {want}"),
                    format!("give {field} a finite value {want}"),
                ));
            }
        }
        if let Some(p) = &self.rotor {
            let finite = p.link_x_rotor.rot.iter().chain(p.link_x_rotor.trans.iter()).all(|x| x.is_finite());
            if !finite {
                return Err(ModelError::invalid(
                    file,
                    format!("{element}: rotor_xyz/rotor_rpy"),
                    "the rotor placement is not finite",
                    "give finite numbers",
                ));
            }
            let norm = p.axis.norm();
            if !norm.is_finite() || norm < 1e-12 {
                return Err(ModelError::invalid(
                    file,
                    format!("{element}: rotor_axis"),
                    format!("the axis [{}, {}, {}] has no direction", p.axis.x, p.axis.y, p.axis.z),
                    "give a non-zero finite axis",
                ));
            }
        }
        Ok(())
    }
}

/// A rotor resolved on the rigid robot's bodies.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rotor {
    /// The moving body it is mounted on (`None`: the fixed root).
    pub parent: Option<usize>,
    /// Rotor frame in that body's frame (or the root frame).
    pub body_x_rotor: Transform,
    /// Unit spin axis in the rotor frame.
    pub axis: Vec3,
    /// Inertia in the rotor frame (balanced: centre of mass on the axis, axisymmetric).
    pub inertia: Inertia,
}

/// A robot with elastic joints (see the [module docs](self)): the rigid link robot, one
/// [`ElasticJoint`] per moving joint (in `q` order) and the rotors placed on its bodies.
///
/// It also holds two rigid robots the numeric algorithms run on: the link robot with each rotor
/// as an extra revolute body (`2n` joints: the links' in `q` order, then rotor `i` at index `n + i`,
/// turning by `n_i θ_i`), and the link robot with each rotor rigidly attached to its parent (the
/// link-side inertia of both models).
#[derive(Clone, Debug)]
pub struct ElasticRobot {
    robot: Robot,
    joints: Vec<ElasticJoint>,
    rotors: Vec<Rotor>,
    with_rotors: Robot,
    rotors_fixed: Robot,
    warnings: Vec<Warning>,
}

impl ElasticRobot {
    /// Builds the elastic robot from the rigid `robot` and the parameters of each joint by name;
    /// `file` names their source in messages (e.g. the sidecar file).
    ///
    /// Every moving joint needs parameters. Parameters of a joint that was locked (and so is no
    /// longer moving) are not used, and say so in a warning.
    ///
    /// # Errors
    /// A joint named twice or not a joint of the robot, a moving joint without parameters, or a
    /// value out of range (the error names `file`, the joint's `[joint.NAME]` table and the field).
    pub fn new(robot: Robot, params: &[(String, ElasticJoint)], file: &str) -> Result<ElasticRobot, ModelError> {
        let n = robot.dof();
        let mut joints: Vec<Option<ElasticJoint>> = vec![None; n];
        let mut warnings = Vec::new();
        for (name, p) in params {
            let element = format!("[joint.{name}]");
            p.check(file, &element)?;
            match robot.joint_index(name) {
                Some(i) if joints[i].is_some() => {
                    return Err(ModelError::invalid(file, element, "the joint is given twice", "keep one table"));
                }
                Some(i) => joints[i] = Some(*p),
                None if robot.description().locked.iter().any(|(l, _)| l == name) => warnings.push(Warning {
                    element: format!("{file}: {element}"),
                    message: "the joint is locked, so its elastic parameters and rotor are not used".to_string(),
                }),
                None => {
                    let names: Vec<&str> = robot.joints().iter().map(|j| j.name.as_str()).collect();
                    return Err(ModelError::invalid(
                        file,
                        element,
                        format!("\"{name}\" is not a moving joint of {}", robot.name()),
                        format!("name one of its moving joints: {}", names.join(", ")),
                    ));
                }
            }
        }
        let missing: Vec<&str> =
            robot.joints().iter().zip(&joints).filter(|(_, p)| p.is_none()).map(|(j, _)| j.name.as_str()).collect();
        if !missing.is_empty() {
            return Err(ModelError::invalid(
                file,
                format!("joint \"{}\"", missing[0]),
                format!("{} moving joint(s) have no elastic parameters: {}", missing.len(), missing.join(", ")),
                "give every moving joint a [joint.NAME] table (a stiff joint: a large stiffness)",
            ));
        }
        // The rotor of an elastic joint is a body of this model, behind its spring: a rotor inertia
        // reflected on the joint in the robot file (`IA`) would count it twice, so the link robot
        // gets none, with a warning naming what was given.
        let robot = if robot.joints().iter().any(|j| j.drive.rotor_inertia != 0.0) {
            for j in robot.joints().iter().filter(|j| j.drive.rotor_inertia != 0.0) {
                warnings.push(Warning {
                    element: format!("{}: joint \"{}\"", robot.source(), j.name),
                    message: format!(
                        "its rotor inertia reflected on the joint (IA = {}) is not used: {file} makes the joint \
                         elastic, and its rotor is the elastic table's (rotor_inertia, rotor side)",
                        j.drive.rotor_inertia
                    ),
                });
            }
            let inertias: Vec<Inertia> = robot.bodies().iter().map(|b| b.inertia).collect();
            let drives: Vec<Drive> = robot.joints().iter().map(|j| Drive { rotor_inertia: 0.0, ..j.drive }).collect();
            robot.with_dynamic_parameters(&inertias, &drives)?
        } else {
            robot
        };
        if robot.has_external_wrenches() {
            warnings.push(Warning {
                element: robot.source().to_string(),
                message: "the links' external wrenches (FX … CZ) are not part of the elastic-joint model: its \
                          quantities, simulation and residuals leave them out"
                    .to_string(),
            });
        }
        let joints: Vec<ElasticJoint> = joints.into_iter().flatten().collect();
        let rotors =
            joints.iter().enumerate().map(|(i, p)| place_rotor(&robot, i, p, file)).collect::<Result<Vec<_>, _>>()?;
        let with_rotors = rotors_as_bodies(&robot, &joints, &rotors);
        let rotors_fixed = rotors_attached(&robot, &rotors);
        Ok(ElasticRobot { robot, joints, rotors, with_rotors, rotors_fixed, warnings })
    }

    /// The elastic robot of the parameters `robot`'s file gives ([`Robot::elastic_params`]), if
    /// it gives any.
    ///
    /// # Errors
    /// As [`ElasticRobot::new`], naming the robot file.
    pub fn from_robot(robot: &Robot) -> Result<Option<ElasticRobot>, ModelError> {
        if robot.elastic_params().is_empty() {
            return Ok(None);
        }
        let params = robot.elastic_params().to_vec();
        ElasticRobot::new(robot.clone(), &params, robot.source()).map(Some)
    }

    /// The rigid link robot (without rotors).
    pub fn robot(&self) -> &Robot {
        &self.robot
    }
    /// Number of joints `n` (the model has `2n` coordinates).
    pub fn dof(&self) -> usize {
        self.robot.dof()
    }
    /// Drive-train parameters per joint, in `q` order.
    pub fn joints(&self) -> &[ElasticJoint] {
        &self.joints
    }
    /// Rotors per joint, in `q` order.
    pub fn rotors(&self) -> &[Rotor] {
        &self.rotors
    }
    /// Warnings about parameters that are not used.
    pub fn warnings(&self) -> &[Warning] {
        &self.warnings
    }
    /// The link robot with each rotor as an extra revolute body: joint `n + i` is rotor `i`.
    pub fn with_rotors(&self) -> &Robot {
        &self.with_rotors
    }
    /// The link robot with each rotor rigidly attached to its parent body.
    pub fn rotors_fixed(&self) -> &Robot {
        &self.rotors_fixed
    }
    /// The elastic joint torque `τ_J = K (θ − q) + D (θ̇ − q̇)` (every slice of length `n`), written
    /// into `out` (length `n`).
    pub fn joint_torque_into(&self, q: &[Real], qd: &[Real], theta: &[Real], thetad: &[Real], out: &mut [Real]) {
        for (i, p) in self.joints.iter().enumerate() {
            out[i] = p.stiffness * (theta[i] - q[i]) + p.damping * (thetad[i] - qd[i]);
        }
    }
    /// The elastic potential energy `U_e = ½ (θ − q)ᵀ K (θ − q)` (J).
    pub fn elastic_energy(&self, q: &[Real], theta: &[Real]) -> Real {
        self.joints.iter().enumerate().map(|(i, p)| 0.5 * p.stiffness * (theta[i] - q[i]).powi(2)).sum()
    }
    /// The motor-side inertia `M_m = diag(n_i² I_mi)` (kg·m², `θ` units), entry `i`.
    pub fn motor_inertia(&self, i: usize) -> Real {
        let p = &self.joints[i];
        p.gear_ratio * p.gear_ratio * p.rotor_inertia
    }
}

/// Resolves the rotor of joint `i` on the robot's bodies.
fn place_rotor(robot: &Robot, i: usize, p: &ElasticJoint, file: &str) -> Result<Rotor, ModelError> {
    let joint = &robot.joints()[i];
    let (parent, body_x_rotor, axis) = match &p.rotor {
        None => (joint.parent, joint.placement, joint.axis),
        Some(place) => {
            let link = robot
                .description()
                .joints
                .iter()
                .find(|j| j.name == joint.name)
                .map(|j| j.parent.clone())
                .unwrap_or_else(|| robot.root_name().to_string());
            let Some(frame) = robot.frames().iter().find(|f| f.name == link) else {
                return Err(ModelError::invalid(
                    file,
                    format!("[joint.{}]: rotor_xyz/rotor_rpy", joint.name),
                    format!("the parent link \"{link}\" of the joint is not a named frame of the robot"),
                    "leave the rotor at the joint's origin (remove rotor_xyz, rotor_rpy and rotor_axis)",
                ));
            };
            (frame.body, frame.body_x_frame.compose(&place.link_x_rotor), place.axis.normalize())
        }
    };
    Ok(Rotor { parent, body_x_rotor, axis, inertia: p.rotor_body(&axis) })
}

/// The link robot with rotor `i` as revolute body `n + i` on its parent, turning about its axis.
fn rotors_as_bodies(robot: &Robot, params: &[ElasticJoint], rotors: &[Rotor]) -> Robot {
    let mut r = robot.clone();
    let n = robot.dof();
    r.children.extend(std::iter::repeat_n(Vec::new(), n));
    for (i, (rotor, p)) in rotors.iter().zip(params).enumerate() {
        let name = format!("{}::rotor", robot.joints()[i].name);
        r.joints.push(Joint {
            name: name.clone(),
            kind: JointKind::Continuous,
            parent: rotor.parent,
            placement: rotor.body_x_rotor,
            axis: rotor.axis,
            limits: None,
            drive: crate::model::Drive { gear_ratio: p.gear_ratio, ..crate::model::Drive::default() },
        });
        r.bodies.push(Body {
            name: name.clone(),
            inertia: rotor.inertia,
            collisions: Vec::new(),
            external_wrench: crate::spatial::Force::zero(),
        });
        r.frames.push(Frame { name, body: Some(n + i), body_x_frame: Transform::identity() });
        if let Some(b) = rotor.parent {
            r.children[b].push(n + i);
        }
    }
    r
}

/// The link robot with each rotor's inertia added to its parent body (or to the root).
fn rotors_attached(robot: &Robot, rotors: &[Rotor]) -> Robot {
    let mut r = robot.clone();
    for rotor in rotors {
        let inertia = rotor.inertia.transformed(&rotor.body_x_rotor);
        match rotor.parent {
            Some(b) => r.bodies[b].inertia += inertia,
            None => r.root_inertia += inertia,
        }
    }
    r
}
