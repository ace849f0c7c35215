//! A model applied to the robot it was identified on: the structure compared, the equivalent
//! standard parameters and friction set, and the base torque of the model.

use super::expression::{Layout, parse_expression, same_terms};
use super::{ModelFile, ModelFileError, ModelWarning, RobotMismatch, STRUCTURE_TOLERANCE, Sources, robot_structure};
use crate::Robot;
use crate::ident::base::{BaseOptions, BaseParameters, ParameterSet, base_parameters};
use crate::ident::params::{ParameterLayout, robot_with_parameters, standard_parameters};
use crate::ident::{IdentError, regressor};
use crate::spatial::Real;

/// A robot with a model's parameters ([`ModelFile::apply`]).
#[derive(Clone, Debug)]
pub struct AppliedModel {
    /// The robot with the equivalent standard parameters and the identified friction.
    pub robot: Robot,
    /// Remarks (negative friction set to 0).
    pub warnings: Vec<ModelWarning>,
}

impl ModelFile {
    /// `robot` with this model's parameters: the equivalent standard parameters of the identified
    /// base parameters ([`BaseParameters::fill_standard`]: independent parameters set, the
    /// regrouped ones zero), the identified friction in the drives (a negative coefficient set
    /// to 0 with a [`ModelWarning`]), every other entry (rotor inertias, kinematics) the
    /// robot's own. See the [module docs](super) for what the result determines.
    ///
    /// `file` names the model file in errors.
    ///
    /// # Errors
    /// [`ModelFileError::OtherRobot`] when `robot` is not the robot the model was identified on
    /// (name, joints, placements, axes, gravity, bodies, base parameters);
    /// [`ModelFileError::Ident`] when its base parameters cannot be computed.
    pub fn apply(&self, robot: &Robot, file: &str) -> Result<AppliedModel, ModelFileError> {
        let base = base_parameters(robot, ParameterSet::Inertial, &BaseOptions::default())
            .map_err(|source| ModelFileError::Ident { file: file.to_string(), source })?;
        self.check_robot(robot, &base).map_err(|mismatch| self.other_robot(file, mismatch))?;
        let layout = ParameterLayout::new(robot);
        let mut pi = standard_parameters(robot);
        let values: Vec<Real> = self.base_parameters.iter().map(|b| b.value).collect();
        let ident = |source: IdentError| ModelFileError::Ident { file: file.to_string(), source };
        base.fill_standard(&values, pi.as_mut_slice()).map_err(|e| ident(e.into()))?;
        let mut warnings = Vec::new();
        for (i, f) in self.friction.iter().enumerate() {
            for (parameter, value, std, k) in [
                ("FV", f.viscous, f.viscous_std, layout.viscous(i)),
                ("FS", f.coulomb, f.coulomb_std, layout.coulomb(i)),
            ] {
                pi[k] = if value < 0.0 {
                    warnings.push(ModelWarning::NegativeFriction { joint: f.joint.clone(), parameter, value, std });
                    0.0
                } else {
                    value
                };
            }
        }
        let robot = robot_with_parameters(robot, pi.as_slice()).map_err(ident)?;
        Ok(AppliedModel { robot, warnings })
    }

    fn other_robot(&self, file: &str, mismatch: RobotMismatch) -> ModelFileError {
        let r = &self.robot;
        let options: String = r
            .locks
            .iter()
            .map(|a| format!(" --lock {}={}", a.name, a.value))
            .chain(r.params.iter().map(|a| format!(" --param {}={}", a.name, a.value)))
            .collect();
        ModelFileError::OtherRobot {
            file: file.to_string(),
            robot: r.name.clone(),
            source_file: r.source.clone(),
            options,
            mismatch: Box::new(mismatch),
        }
    }

    /// How `robot` (with base parameters `base`) differs from the model's robot, if it does.
    fn check_robot(&self, robot: &Robot, base: &BaseParameters) -> Result<(), RobotMismatch> {
        let r = &self.robot;
        if r.name != robot.name() {
            return Err(RobotMismatch::Name { model: r.name.clone(), robot: robot.name().to_string() });
        }
        let names: Vec<String> = robot.joints().iter().map(|j| j.name.clone()).collect();
        let model_names: Vec<String> = r.joints.iter().map(|j| j.name.clone()).collect();
        if names != model_names {
            return Err(RobotMismatch::Joints { model: model_names, robot: names });
        }
        let here = robot_structure(robot, base, &Sources::default());
        for (m, h) in r.joints.iter().zip(&here.joints) {
            let what = if m.kind != h.kind {
                Some("kind")
            } else if m.parent != h.parent {
                Some("parent")
            } else if !close(&m.xyz, &h.xyz) || !close(&m.rotation.concat(), &h.rotation.concat()) {
                Some("placement")
            } else if !close(&m.axis, &h.axis) {
                Some("axis")
            } else {
                None
            };
            if let Some(what) = what {
                return Err(RobotMismatch::Joint { joint: m.name.clone(), what });
            }
        }
        if !close(&r.gravity, &here.gravity) {
            return Err(RobotMismatch::Gravity { model: r.gravity, robot: here.gravity });
        }
        if r.bodies != here.bodies {
            return Err(RobotMismatch::Bodies { model: r.bodies, robot: here.bodies });
        }
        let detail = |detail: String| Err(RobotMismatch::BaseParameters { detail });
        if r.base_parameter_count != base.count() {
            return detail(format!("{} in the model, {} for this robot", r.base_parameter_count, base.count()));
        }
        if r.independent_columns != base.independent() {
            return detail("another choice of independent columns".to_string());
        }
        let layout = Layout { bodies: r.bodies };
        for (e, (name, expression)) in self.base_parameters.iter().zip(base.names().iter().zip(base.expressions())) {
            let same = match (parse_expression(&e.expression, &layout), parse_expression(expression, &layout)) {
                (Ok(a), Ok(b)) => same_terms(&a, &b),
                _ => false,
            };
            if e.name != *name || !same {
                return detail(format!(
                    "{} = {} in the model, {name} = {expression} for this robot",
                    e.name, e.expression
                ));
            }
        }
        Ok(())
    }
}

/// Whether two lists of numbers agree within [`STRUCTURE_TOLERANCE`] (relative to the larger
/// magnitude, at least 1).
pub(super) fn close(a: &[Real], b: &[Real]) -> bool {
    a.len() == b.len()
        && a.iter().zip(b).all(|(x, y)| (x - y).abs() <= STRUCTURE_TOLERANCE * x.abs().max(y.abs()).max(1.0))
}

/// The rigid-body torque `Y_b π_b` of a model's base parameters at one state (length `n`), with
/// the robot's own structure: what `τ` of [`ModelFile::apply`]'s robot is without friction.
///
/// # Errors
/// As [`ModelFile::apply`], and a [`ModelFileError::Ident`] for a state of the wrong length.
pub fn base_torque(
    model: &ModelFile,
    robot: &Robot,
    file: &str,
    q: &[Real],
    qd: &[Real],
    qdd: &[Real],
) -> Result<Vec<Real>, ModelFileError> {
    let base = base_parameters(robot, ParameterSet::Inertial, &BaseOptions::default())
        .map_err(|source| ModelFileError::Ident { file: file.to_string(), source })?;
    model.check_robot(robot, &base).map_err(|m| model.other_robot(file, m))?;
    let mut data = regressor::RegressorData::new(robot);
    let y = regressor::regressor(robot, &mut data, q, qd, qdd)
        .map_err(|e| ModelFileError::Ident { file: file.to_string(), source: e.into() })?;
    Ok((0..robot.dof())
        .map(|i| base.independent().iter().zip(&model.base_parameters).map(|(&c, b)| y[(i, c)] * b.value).sum::<Real>())
        .collect())
}
