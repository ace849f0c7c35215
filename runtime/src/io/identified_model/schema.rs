//! The model file's records, as serialized, and the files and options an identification was made from.

use serde::{Deserialize, Serialize};

use crate::spatial::Real;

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
    ///
    /// [`FILE_FORMAT`]: super::FILE_FORMAT
    pub format: String,
    /// [`FILE_VERSION`].
    ///
    /// [`FILE_VERSION`]: super::FILE_VERSION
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
