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
//!
//! [`BaseParameters::equivalent_robot`]: crate::ident::base::BaseParameters::equivalent_robot

use crate::spatial::Real;

/// The `format` field of a model file.
pub const FILE_FORMAT: &str = "resgen-identified-model";
/// The `version` field this build writes and reads.
pub const FILE_VERSION: u64 = 1;

/// Relative tolerance of the structure comparison (placements, axes, gravity, the coefficients of
/// the base parameters' expressions): numbers written with 12 significant digits or read from a
/// file that rounds compare equal.
pub const STRUCTURE_TOLERANCE: Real = 1e-8;

mod apply;
mod error;
mod expression;
mod from_identification;
mod json;
mod schema;

pub use apply::{AppliedModel, base_torque};
pub use error::{ModelFileError, ModelWarning, RobotMismatch};
pub use from_identification::robot_structure;
pub use schema::{
    Assignment, BaseParameterEntry, FitReport, FrictionEntry, JointStructure, LogFit, LogProcessing, ModelFile,
    ProcessingReport, RobotStructure, Sources,
};
