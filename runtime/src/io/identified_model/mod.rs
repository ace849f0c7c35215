//! Identified models (`MODEL.json`, written by `resgen identify`, read by every command's
//! `--params`): the base parameters and friction of [`crate::ident::identify`] with their standard
//! deviations, the fit, and the robot structure they belong to. The format is
//! `docs/formats/model_json.md`.
//!
//! A model applies to a robot only when the robot is the one it was identified on
//! ([`ModelFile::apply`]): the same name, joints (names, kinds, parents, placements, axes), gravity
//! and bodies, and so the same base parameters (count, independent columns, expressions). The
//! robot then gets the equivalent standard parameters of the identified base parameters
//! ([`BaseParameters::equivalent_robot`]) and the identified friction in its drives: its `τ`, `M`,
//! `S` (`C`), `g`, the kinetic energy, `p`, `β` and friction torque are those of the identified
//! model, its potential energy that model's up to a constant, and its per-body masses, centres of
//! mass and inertias mean nothing (they are one set among the many with these base parameters,
//! usually not physically consistent).

use std::fmt;
use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::Robot;
use crate::ident::base::{BaseOptions, BaseParameters, ParameterSet, base_parameters};
use crate::ident::estimate::Method;
use crate::ident::identify::{Identified, Processing};
use crate::ident::params::{ParameterLayout, robot_with_parameters, standard_parameters};
use crate::ident::{IdentError, regressor};
use crate::spatial::Real;

/// The `format` field of a model file.
pub const FILE_FORMAT: &str = "resgen-identified-model";
/// The `version` field this build writes and reads.
pub const FILE_VERSION: u64 = 1;

/// Relative tolerance of the structure comparison (placements, axes, gravity, the coefficients of
/// the base parameters' expressions): numbers written with 12 significant digits or read from a
/// file that rounds compare equal.
pub const STRUCTURE_TOLERANCE: Real = 1e-8;

/// A `NAME=VALUE` option the robot was loaded with (`--lock`, `--param`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Assignment {
    /// The joint or parameter name.
    pub name: String,
    /// Its value.
    pub value: Real,
}

/// One joint of the robot structure.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct JointStructure {
    /// The joint's name.
    pub name: String,
    /// `revolute`, `continuous` or `prismatic`.
    pub kind: String,
    /// The parent body's joint name (`null`: the root).
    pub parent: Option<String>,
    /// Position of the joint frame in the parent body's frame at `q = 0` (m).
    pub xyz: [Real; 3],
    /// Rotation of the joint frame in the parent body's frame, rows.
    pub rotation: [[Real; 3]; 3],
    /// Unit axis in the joint frame.
    pub axis: [Real; 3],
}

/// What identifies the robot a model belongs to.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RobotStructure {
    /// The robot's name.
    pub name: String,
    /// The robot file as given to `resgen identify` (for information: it is not compared).
    pub source: String,
    /// The `--lock` options it was loaded with.
    pub locks: Vec<Assignment>,
    /// The `--param` options it was loaded with.
    pub params: Vec<Assignment>,
    /// Number of moving joints `n`.
    pub dof: usize,
    /// Number of moving bodies.
    pub bodies: usize,
    /// Gravity in the world frame (m/s²).
    pub gravity: [Real; 3],
    /// The moving joints in q order.
    pub joints: Vec<JointStructure>,
    /// The analysed parameters: `inertial` (the 10 rigid-body parameters per body).
    pub parameter_set: String,
    /// Number of base parameters `b`.
    pub base_parameter_count: usize,
    /// The independent columns (0-based indices into the standard parameters `π`, ascending).
    pub independent_columns: Vec<usize>,
    /// The rank tolerance of the base-parameter computation, relative to the largest column norm.
    pub rank_tolerance: Real,
}

/// One identified base parameter.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BaseParameterEntry {
    /// Its name (`ZZR1`, `MX2`, …).
    pub name: String,
    /// The estimate.
    pub value: Real,
    /// Its standard deviation.
    pub std: Real,
    /// `100 std / |value|` in %; `null` when the estimate is exactly 0 (infinite).
    pub relative_std: Option<Real>,
    /// The combination of standard parameters it stands for.
    pub expression: String,
}

/// The identified friction of one joint.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FrictionEntry {
    /// The joint's name.
    pub joint: String,
    /// Viscous coefficient `FV` (N·m·s/rad or N·s/m).
    pub viscous: Real,
    /// Its standard deviation.
    pub viscous_std: Real,
    /// Coulomb torque `FS` (N·m or N).
    pub coulomb: Real,
    /// Its standard deviation.
    pub coulomb_std: Real,
    /// Two-step: the constant-velocity intervals of the fit.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub intervals: Option<usize>,
    /// Two-step: the RMS of the interval residuals (N·m or N).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub residual_rms: Option<Real>,
}

/// The fit of measured vs predicted torques on one log.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LogFit {
    /// The log file.
    pub log: String,
    /// Samples compared.
    pub samples: usize,
    /// Per joint RMS of measured minus predicted torque (N·m or N).
    pub rms: Vec<Real>,
    /// Per joint mean square ((N·m)² or N²).
    pub mse: Vec<Real>,
}

/// The fits on the logs used.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FitReport {
    /// On the identification log (the stacked samples).
    pub identification: LogFit,
    /// On the validation log, when one was given.
    pub validation: Option<LogFit>,
}

/// How one log was processed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LogProcessing {
    /// The log file.
    pub log: String,
    /// Samples in the log.
    pub samples: usize,
    /// Samples used.
    pub used: usize,
    /// Samples left out because a joint reverses within their derivative window.
    pub reversals: usize,
    /// `logged` or `differentiated`.
    pub qd: String,
    /// `logged` or `differentiated`.
    pub qdd: String,
}

/// How the logs were processed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ProcessingReport {
    /// Width of the centred local-slope window of the derivatives (s).
    pub derivative_window: Real,
    /// Every `k`-th sample of the identification log was stacked.
    pub decimate: usize,
    /// Passes of the two-step alternation (1 for one-step).
    pub passes: usize,
    /// The torque timing used: `sampled` (at the sample's time) or `held` (until the next).
    pub torque_timing: String,
    /// Whether it was chosen by the fit (not given).
    pub torque_timing_chosen: bool,
    /// The identification log.
    pub identification: LogProcessing,
    /// The friction log (two-step).
    pub friction: Option<LogProcessing>,
    /// The validation log.
    pub validation: Option<LogProcessing>,
}

/// A model file (the format of `docs/formats/model_json.md`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ModelFile {
    /// [`FILE_FORMAT`].
    pub format: String,
    /// [`FILE_VERSION`].
    pub version: u64,
    /// `two-step` or `one-step`.
    pub method: String,
    /// The robot the model belongs to.
    pub robot: RobotStructure,
    /// The identified base parameters, in the order of the independent columns.
    pub base_parameters: Vec<BaseParameterEntry>,
    /// The identified friction, one per joint in q order.
    pub friction: Vec<FrictionEntry>,
    /// Per-joint torque noise standard deviation estimated from the residuals (N·m or N).
    pub noise_std: Vec<Real>,
    /// Condition number of the (weighted) stacked regressor.
    pub condition_number: Real,
    /// Its condition number with unit-norm columns.
    pub scaled_condition_number: Real,
    /// The limit on the scaled condition number above which a log counts as not exciting.
    pub max_condition: Real,
    /// The fits.
    pub fit: FitReport,
    /// How the logs were processed.
    pub processing: ProcessingReport,
}

/// The files and options an identification came from.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Sources {
    /// The robot file as given.
    pub robot: String,
    /// `--lock` options.
    pub locks: Vec<(String, Real)>,
    /// `--param` options.
    pub params: Vec<(String, Real)>,
    /// The identification log.
    pub identification: String,
    /// The friction log.
    pub friction: Option<String>,
    /// The validation log.
    pub validation: Option<String>,
    /// The derivative window used (s).
    pub derivative_window: Real,
    /// The decimation used.
    pub decimate: usize,
    /// The excitation limit used.
    pub max_condition: Real,
}

/// How a robot differs from the one a model was identified on.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum RobotMismatch {
    /// Another robot name.
    Name {
        /// In the model.
        model: String,
        /// Of the robot.
        robot: String,
    },
    /// Other moving joints (names in q order).
    Joints {
        /// In the model.
        model: Vec<String>,
        /// Of the robot.
        robot: Vec<String>,
    },
    /// A joint's kind, parent, placement or axis differs.
    Joint {
        /// The joint's name.
        joint: String,
        /// `kind`, `parent`, `placement` or `axis`.
        what: &'static str,
    },
    /// Another gravity vector.
    Gravity {
        /// In the model.
        model: [Real; 3],
        /// Of the robot.
        robot: [Real; 3],
    },
    /// Another number of moving bodies.
    Bodies {
        /// In the model.
        model: usize,
        /// Of the robot.
        robot: usize,
    },
    /// Other base parameters (count, independent columns or expressions).
    BaseParameters {
        /// What differs.
        detail: String,
    },
}

impl fmt::Display for RobotMismatch {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            RobotMismatch::Name { model, robot } => write!(f, "the model is of robot \"{model}\", this is \"{robot}\""),
            RobotMismatch::Joints { model, robot } => write!(
                f,
                "the model's moving joints are [{}], this robot's [{}] (another robot, or other --lock options)",
                model.join(", "),
                robot.join(", ")
            ),
            RobotMismatch::Joint { joint, what } => {
                write!(f, "joint \"{joint}\" has another {what} than in the model (the kinematics differ)")
            }
            RobotMismatch::Gravity { model, robot } => write!(
                f,
                "gravity is ({}, {}, {}) in the model, ({}, {}, {}) for this robot",
                model[0], model[1], model[2], robot[0], robot[1], robot[2]
            ),
            RobotMismatch::Bodies { model, robot } => {
                write!(f, "the model has {model} moving bodies, this robot {robot}")
            }
            RobotMismatch::BaseParameters { detail } => write!(f, "the base parameters differ: {detail}"),
        }
    }
}

/// Why a model file could not be read, written or applied.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ModelFileError {
    /// The file could not be read.
    ///
    /// Occurs for a missing file, a permission problem, a path that is not a regular file or a
    /// file over the size limit ([`crate::input`]).
    #[error("{file}: {source}")]
    Io {
        /// The file.
        file: String,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// The file is not JSON of the model format (the message has the line and column, or the
    /// field).
    ///
    /// Occurs for a truncated or hand-edited file; write it again with `resgen identify`.
    #[error("{file}: {message}; write it again with `resgen identify`")]
    Json {
        /// The file.
        file: String,
        /// The parser's message.
        message: String,
    },
    /// The file is of another format or version.
    #[error(
        "{file}: not a model file of this resgen (format \"{format}\", version {version}; expected \"{FILE_FORMAT}\", \
         version {FILE_VERSION}); give the MODEL.json that `resgen identify` wrote"
    )]
    Format {
        /// The file.
        file: String,
        /// The `format` found.
        format: String,
        /// The `version` found.
        version: String,
    },
    /// A field is inconsistent with another or out of range.
    ///
    /// Occurs for a hand-edited file; the message names the field.
    #[error("{file}: field `{field}`: {problem}; write the file again with `resgen identify`")]
    Field {
        /// The file.
        file: String,
        /// The field, e.g. `base_parameters[3].value`.
        field: String,
        /// What is wrong.
        problem: String,
    },
    /// The model belongs to another robot.
    ///
    /// Occurs when the robot file, its `--lock` options or its kinematics differ from those the
    /// model was identified on; give those, or identify this robot.
    #[error(
        "{file} was identified on robot \"{robot}\" ({source_file}{options}), not on this one: {mismatch}; give that \
         robot file and options, or identify this robot with `resgen identify`"
    )]
    OtherRobot {
        /// The file.
        file: String,
        /// The model's robot name.
        robot: String,
        /// The model's robot file.
        source_file: String,
        /// The model's `--lock`/`--param` options, formatted.
        options: String,
        /// What differs.
        mismatch: Box<RobotMismatch>,
    },
    /// The robot's base parameters cannot be computed, or the parameters not applied.
    #[error("{file}: {source}")]
    Ident {
        /// The file.
        file: String,
        /// The identification error.
        #[source]
        source: IdentError,
    },
}

/// A remark on applying a model that leaves it usable.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum ModelWarning {
    /// An identified friction coefficient is negative (friction would feed energy in): the robot
    /// gets 0 instead.
    NegativeFriction {
        /// The joint's name.
        joint: String,
        /// `FV` or `FS`.
        parameter: &'static str,
        /// The identified value.
        value: Real,
        /// Its standard deviation.
        std: Real,
    },
}

impl fmt::Display for ModelWarning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ModelWarning::NegativeFriction { joint, parameter, value, std } => write!(
                f,
                "joint \"{joint}\": the identified {parameter} = {value:.4e} (std {std:.2e}) is negative; the model uses 0 \
                 (friction dissipates)"
            ),
        }
    }
}

/// A robot with a model's parameters ([`ModelFile::apply`]).
#[derive(Clone, Debug)]
pub struct AppliedModel {
    /// The robot with the equivalent standard parameters and the identified friction.
    pub robot: Robot,
    /// Remarks (negative friction set to 0).
    pub warnings: Vec<ModelWarning>,
}

fn method_name(m: Method) -> &'static str {
    match m {
        Method::TwoStep => "two-step",
        Method::OneStep => "one-step",
    }
}

fn assignments(list: &[(String, Real)]) -> Vec<Assignment> {
    list.iter().map(|(name, value)| Assignment { name: name.clone(), value: *value }).collect()
}

fn rows3(m: &crate::spatial::Mat3) -> [[Real; 3]; 3] {
    std::array::from_fn(|i| std::array::from_fn(|j| m[(i, j)]))
}

/// The structure of `robot` as a model file records it, with its base parameters `base`.
pub fn robot_structure(robot: &Robot, base: &BaseParameters, sources: &Sources) -> RobotStructure {
    let joints = robot
        .joints()
        .iter()
        .map(|j| JointStructure {
            name: j.name.clone(),
            kind: j.kind.name().to_string(),
            parent: j.parent.map(|p| robot.joints()[p].name.clone()),
            xyz: j.placement.trans.into(),
            rotation: rows3(&j.placement.rot),
            axis: j.axis.into(),
        })
        .collect();
    RobotStructure {
        name: robot.name().to_string(),
        source: sources.robot.clone(),
        locks: assignments(&sources.locks),
        params: assignments(&sources.params),
        dof: robot.dof(),
        bodies: robot.bodies().len(),
        gravity: robot.gravity().into(),
        joints,
        parameter_set: "inertial".to_string(),
        base_parameter_count: base.count(),
        independent_columns: base.independent().to_vec(),
        rank_tolerance: base.tolerance(),
    }
}

fn log_processing(log: &str, p: &Processing) -> LogProcessing {
    let how = |d: bool| if d { "differentiated" } else { "logged" }.to_string();
    LogProcessing {
        log: log.to_string(),
        samples: p.samples,
        used: p.used,
        reversals: p.reversals,
        qd: how(p.qd_differentiated),
        qdd: how(p.qdd_differentiated),
    }
}

impl ModelFile {
    /// The model file of an identification of `robot` from the files and options `sources`.
    pub fn new(robot: &Robot, identified: &Identified, sources: &Sources) -> ModelFile {
        let base = &identified.base;
        let est = &identified.identification.estimate;
        let values = identified.base_values();
        let std = identified.base_std();
        let p = base.count();
        let base_parameters = (0..p)
            .map(|a| BaseParameterEntry {
                name: base.names()[a].clone(),
                value: values[a],
                std: std[a],
                relative_std: est.relative_std[a].is_finite().then_some(est.relative_std[a]),
                expression: base.expressions()[a].clone(),
            })
            .collect();
        let friction = robot
            .joints()
            .iter()
            .enumerate()
            .map(|(i, j)| {
                let f = identified.friction()[i];
                let fit = identified.friction_fits.as_ref().and_then(|fits| fits.get(i));
                FrictionEntry {
                    joint: j.name.clone(),
                    viscous: f.viscous,
                    viscous_std: f.viscous_std,
                    coulomb: f.coulomb,
                    coulomb_std: f.coulomb_std,
                    intervals: fit.map(|x| x.intervals.len()),
                    residual_rms: fit.map(|x| x.residual_rms),
                }
            })
            .collect();
        let ident_fit = &est.fit;
        let fit = FitReport {
            identification: LogFit {
                log: sources.identification.clone(),
                samples: ident_fit.samples,
                rms: ident_fit.rms.clone(),
                mse: ident_fit.mse.clone(),
            },
            validation: identified.validation.as_ref().map(|(f, _)| LogFit {
                log: sources.validation.clone().unwrap_or_default(),
                samples: f.samples,
                rms: f.rms.clone(),
                mse: f.mse.clone(),
            }),
        };
        let processing = ProcessingReport {
            derivative_window: sources.derivative_window,
            decimate: sources.decimate,
            passes: identified.passes,
            torque_timing: identified.torque_timing.name().to_string(),
            torque_timing_chosen: identified.timing_chosen,
            identification: log_processing(&sources.identification, &identified.processing),
            friction: identified
                .friction_processing
                .as_ref()
                .map(|p| log_processing(sources.friction.as_deref().unwrap_or_default(), p)),
            validation: identified
                .validation
                .as_ref()
                .map(|(_, p)| log_processing(sources.validation.as_deref().unwrap_or_default(), p)),
        };
        ModelFile {
            format: FILE_FORMAT.to_string(),
            version: FILE_VERSION,
            method: method_name(identified.identification.method).to_string(),
            robot: robot_structure(robot, base, sources),
            base_parameters,
            friction,
            noise_std: est.noise_std.clone(),
            condition_number: est.conditioning.condition,
            scaled_condition_number: est.conditioning.scaled_condition,
            max_condition: sources.max_condition,
            fit,
            processing,
        }
    }

    /// The model as pretty-printed JSON text, with a final newline.
    ///
    /// # Errors
    /// [`ModelFileError::Field`] naming a non-finite number (JSON cannot hold it; `file` names
    /// the output in the message).
    pub fn to_json_string(&self, file: &str) -> Result<String, ModelFileError> {
        self.check_numbers(file)?;
        let mut text = serde_json::to_string_pretty(self)
            .map_err(|e| ModelFileError::Json { file: file.to_string(), message: e.to_string() })?;
        text.push('\n');
        Ok(text)
    }

    /// Parses a model file's JSON text (`file` names it in errors; a leading byte-order mark is
    /// skipped) and checks it ([`ModelFile::check`]).
    ///
    /// # Errors
    /// [`ModelFileError::Json`], [`ModelFileError::Format`] or [`ModelFileError::Field`].
    pub fn parse(text: &str, file: &str) -> Result<ModelFile, ModelFileError> {
        let text = crate::input::strip_bom(text);
        let json = |e: serde_json::Error| ModelFileError::Json { file: file.to_string(), message: e.to_string() };
        let value: serde_json::Value = serde_json::from_str(text).map_err(json)?;
        let shown = |v: &serde_json::Value| match v {
            serde_json::Value::String(s) => s.clone(),
            serde_json::Value::Null => "missing".to_string(),
            other => other.to_string(),
        };
        if value.get("format").and_then(|v| v.as_str()) != Some(FILE_FORMAT)
            || value.get("version").and_then(|v| v.as_u64()) != Some(FILE_VERSION)
        {
            return Err(ModelFileError::Format {
                file: file.to_string(),
                format: shown(value.get("format").unwrap_or(&serde_json::Value::Null)),
                version: shown(value.get("version").unwrap_or(&serde_json::Value::Null)),
            });
        }
        let model: ModelFile = serde_json::from_str(text).map_err(json)?;
        model.check(file)?;
        Ok(model)
    }

    /// Reads a model file.
    ///
    /// # Errors
    /// [`ModelFileError::Io`] when it cannot be read (also when it is not a regular file or over
    /// [`Kind::Model`](crate::input::Kind::Model)'s limit), else as [`ModelFile::parse`].
    pub fn read(path: impl AsRef<Path>) -> Result<ModelFile, ModelFileError> {
        let file = path.as_ref().display().to_string();
        let text = crate::input::read_text(path.as_ref(), crate::input::Kind::Model)
            .map_err(|source| ModelFileError::Io { file: file.clone(), source })?;
        ModelFile::parse(&text, &file)
    }

    fn check_numbers(&self, file: &str) -> Result<(), ModelFileError> {
        let field = |field: String| ModelFileError::Field {
            file: file.to_string(),
            field,
            problem: "is not a finite number".to_string(),
        };
        for (k, b) in self.base_parameters.iter().enumerate() {
            for (name, v) in [("value", b.value), ("std", b.std)] {
                if !v.is_finite() {
                    return Err(field(format!("base_parameters[{k}].{name}")));
                }
            }
        }
        for (k, f) in self.friction.iter().enumerate() {
            for (name, v) in [
                ("viscous", f.viscous),
                ("viscous_std", f.viscous_std),
                ("coulomb", f.coulomb),
                ("coulomb_std", f.coulomb_std),
            ] {
                if !v.is_finite() {
                    return Err(field(format!("friction[{k}].{name}")));
                }
            }
        }
        if let Some(k) = self.noise_std.iter().position(|v| !v.is_finite()) {
            return Err(field(format!("noise_std[{k}]")));
        }
        for (name, v) in [
            ("condition_number", self.condition_number),
            ("scaled_condition_number", self.scaled_condition_number),
            ("max_condition", self.max_condition),
        ] {
            if !v.is_finite() {
                return Err(field(name.to_string()));
            }
        }
        let fits = std::iter::once(("identification", &self.fit.identification))
            .chain(self.fit.validation.as_ref().map(|v| ("validation", v)));
        for (which, fit) in fits {
            for (name, list) in [("rms", &fit.rms), ("mse", &fit.mse)] {
                if let Some(k) = list.iter().position(|v| !v.is_finite()) {
                    return Err(field(format!("fit.{which}.{name}[{k}]")));
                }
            }
        }
        Ok(())
    }

    /// Checks the file's fields against each other: one friction entry and noise level per joint,
    /// one base parameter per independent column, finite numbers, parseable expressions.
    ///
    /// # Errors
    /// [`ModelFileError::Field`] naming the field.
    pub fn check(&self, file: &str) -> Result<(), ModelFileError> {
        self.check_numbers(file)?;
        let bad = |field: &str, problem: String| {
            Err(ModelFileError::Field { file: file.to_string(), field: field.to_string(), problem })
        };
        let r = &self.robot;
        if self.method != "two-step" && self.method != "one-step" {
            return bad("method", format!("is \"{}\", expected \"two-step\" or \"one-step\"", self.method));
        }
        if r.parameter_set != "inertial" {
            return bad("robot.parameter_set", format!("is \"{}\", expected \"inertial\"", r.parameter_set));
        }
        if r.joints.len() != r.dof {
            return bad("robot.joints", format!("has {} entries for {} joints (robot.dof)", r.joints.len(), r.dof));
        }
        if self.friction.len() != r.dof {
            return bad("friction", format!("has {} entries for {} joints", self.friction.len(), r.dof));
        }
        if self.noise_std.len() != r.dof {
            return bad("noise_std", format!("has {} entries for {} joints", self.noise_std.len(), r.dof));
        }
        for (k, (f, j)) in self.friction.iter().zip(&r.joints).enumerate() {
            if f.joint != j.name {
                return bad(&format!("friction[{k}].joint"), format!("is \"{}\", expected \"{}\"", f.joint, j.name));
            }
        }
        let b = self.base_parameters.len();
        if b != r.base_parameter_count || r.independent_columns.len() != b {
            return bad(
                "base_parameters",
                format!(
                    "has {b} entries, robot.base_parameter_count {} and robot.independent_columns {}",
                    r.base_parameter_count,
                    r.independent_columns.len()
                ),
            );
        }
        let p = 10 * r.bodies;
        if let Some(k) = r.independent_columns.iter().position(|&c| c >= p) {
            return bad(&format!("robot.independent_columns[{k}]"), format!("is not below 10 × {} bodies", r.bodies));
        }
        if r.independent_columns.windows(2).any(|w| w[0] >= w[1]) {
            return bad("robot.independent_columns", "is not strictly increasing".to_string());
        }
        let layout = Layout { bodies: r.bodies };
        for (k, e) in self.base_parameters.iter().enumerate() {
            if let Err(problem) = parse_expression(&e.expression, &layout) {
                return bad(&format!("base_parameters[{k}].expression"), problem.to_string());
            }
        }
        Ok(())
    }

    /// `robot` with this model's parameters: the equivalent standard parameters of the identified
    /// base parameters ([`BaseParameters::fill_standard`]: independent parameters set, the
    /// regrouped ones zero), the identified friction in the drives (a negative coefficient set
    /// to 0 with a [`ModelWarning`]), every other entry (rotor inertias, kinematics) the
    /// robot's own. See the [module docs](self) for what the result determines.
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
fn close(a: &[Real], b: &[Real]) -> bool {
    a.len() == b.len()
        && a.iter().zip(b).all(|(x, y)| (x - y).abs() <= STRUCTURE_TOLERANCE * x.abs().max(y.abs()).max(1.0))
}

/// The inertial parameter names of a robot with `bodies` moving bodies (to read expressions).
struct Layout {
    bodies: usize,
}

impl Layout {
    fn index_of(&self, name: &str) -> Option<usize> {
        // Inertial names only: XX1..M<bodies>.
        let split = name.find(|c: char| c.is_ascii_digit())?;
        let (letters, digits) = name.split_at(split);
        let number: usize = digits.parse().ok().filter(|&v| v >= 1 && v <= self.bodies)?;
        let c = crate::ident::params::INERTIAL_NAMES.iter().position(|&l| l == letters)?;
        Some(10 * (number - 1) + c)
    }
}

/// Why a base parameter's expression does not read.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
enum ExpressionProblem {
    #[error("is empty")]
    Empty,
    #[error("`{name}` is not an inertial parameter name in \"{text}\"")]
    Name { name: String, text: String },
    #[error("expected + or - before `{token}` in \"{text}\"")]
    Operator { token: String, text: String },
    #[error("ends after `{token}` in \"{text}\"")]
    Ends { token: String, text: String },
    #[error("`{value}` is not a finite number in \"{text}\"")]
    Number { value: String, text: String },
}

/// An expression `NAME [± c*NAME | ± NAME]…` as `(column, coefficient)` terms, as
/// [`BaseParameters::expressions`] writes them.
fn parse_expression(text: &str, layout: &Layout) -> Result<Vec<(usize, Real)>, ExpressionProblem> {
    let mut tokens = text.split_whitespace();
    let name = |s: &str| {
        layout.index_of(s).ok_or_else(|| ExpressionProblem::Name { name: s.to_string(), text: text.to_string() })
    };
    let first = tokens.next().ok_or(ExpressionProblem::Empty)?;
    let mut terms = vec![(name(first)?, 1.0)];
    while let Some(op) = tokens.next() {
        let sign = match op {
            "+" => 1.0,
            "-" => -1.0,
            _ => return Err(ExpressionProblem::Operator { token: op.to_string(), text: text.to_string() }),
        };
        let term =
            tokens.next().ok_or_else(|| ExpressionProblem::Ends { token: op.to_string(), text: text.to_string() })?;
        let (coefficient, parameter) = match term.split_once('*') {
            Some((c, p)) => {
                let number = || ExpressionProblem::Number { value: c.to_string(), text: text.to_string() };
                let c: Real = c.parse().map_err(|_| number())?;
                if !c.is_finite() {
                    return Err(number());
                }
                (c, p)
            }
            None => (1.0, term),
        };
        terms.push((name(parameter)?, sign * coefficient));
    }
    Ok(terms)
}

/// Whether two expressions have the same terms, coefficients within [`STRUCTURE_TOLERANCE`].
fn same_terms(a: &[(usize, Real)], b: &[(usize, Real)]) -> bool {
    let sorted = |v: &[(usize, Real)]| {
        let mut v = v.to_vec();
        v.sort_by_key(|t| t.0);
        v
    };
    let (a, b) = (sorted(a), sorted(b));
    a.len() == b.len() && a.iter().zip(&b).all(|(x, y)| x.0 == y.0 && close(&[x.1], &[y.1]))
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
