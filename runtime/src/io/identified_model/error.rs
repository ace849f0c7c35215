//! Why a model file does not read or apply, and the remarks of applying one.

use std::fmt;

use super::{FILE_FORMAT, FILE_VERSION};
use crate::ident::IdentError;
use crate::spatial::Real;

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
