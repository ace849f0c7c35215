//! The records, options and results of the pipeline.

use std::fmt;

use nalgebra::{DMatrix, DVector};

use crate::ident::base::{BaseOptions, BaseParameters};
use crate::ident::estimate::{Fit, Identification, LeastSquaresOptions, Method};
use crate::ident::friction::{FrictionOptions, FrictionParameters, JointFriction};
use crate::spatial::Real;

/// Logged joint data: `N` samples of `n` joints, one row (a `Vec` of `n` values) per sample, in
/// SI units (rad or m, s, N·m or N).
#[derive(Clone, Copy, Debug)]
pub struct JointRecord<'a> {
    /// Sample times (s), length `N`, strictly increasing.
    pub t: &'a [Real],
    /// Joint positions, `N` rows.
    pub q: &'a [Vec<Real>],
    /// Joint velocities, `N` rows, when logged (else differentiated from `q`).
    pub qd: Option<&'a [Vec<Real>]>,
    /// Joint accelerations, `N` rows, when logged or known (else differentiated from `q̇`).
    pub qdd: Option<&'a [Vec<Real>]>,
    /// Motor torques `τ_m`, `N` rows.
    pub tau: &'a [Vec<Real>],
}

/// Which record an error is about.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RecordRole {
    /// The excitation record the base parameters are identified from.
    Identification,
    /// The constant-velocity record of the two-step method.
    Friction,
    /// The validation record.
    Validation,
}

impl fmt::Display for RecordRole {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            RecordRole::Identification => "the identification log",
            RecordRole::Friction => "the friction log",
            RecordRole::Validation => "the validation log",
        })
    }
}

/// When a logged torque acts (see the [module docs](super), step 2).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TorqueTiming {
    /// Measured at the sample's time.
    Sampled,
    /// Held from the sample's time to the next one.
    Held,
}

impl TorqueTiming {
    /// `sampled` or `held`.
    pub fn name(self) -> &'static str {
        match self {
            TorqueTiming::Sampled => "sampled",
            TorqueTiming::Held => "held",
        }
    }
}

/// Options of [`identify`].
///
/// [`identify`]: super::identify
#[derive(Clone, Debug, PartialEq)]
pub struct IdentifyOptions {
    /// Two-step (needs a friction record) or one-step; default [`Method::OneStep`].
    pub method: Method,
    /// Width of the centred window of the local-slope derivatives (s); default 0.02. Its
    /// half-width in samples is `h = round(window / (2 Δt))` (at least 1), `Δt` the median sample
    /// time.
    pub derivative_window: Real,
    /// Stack every `k`-th sample (`k ≥ 1`); default 1.
    pub decimate: usize,
    /// The logs' torque timing; `None` (the default): whichever fits the identification log
    /// better.
    pub torque_timing: Option<TorqueTiming>,
    /// The weighted least squares (weighting, excitation limit); default
    /// [`LeastSquaresOptions::default`].
    pub least_squares: LeastSquaresOptions,
    /// The constant-velocity interval detection of the two-step method.
    pub friction: FrictionOptions,
    /// The base-parameter computation (seed and number of random states).
    pub base: BaseOptions,
    /// Most passes of the two-step alternation (friction, then base parameters); default 10, at
    /// least 1 (1: the seed's single pass with the prior model).
    pub friction_passes: usize,
}

impl Default for IdentifyOptions {
    fn default() -> Self {
        IdentifyOptions {
            method: Method::OneStep,
            derivative_window: 0.02,
            decimate: 1,
            torque_timing: None,
            least_squares: LeastSquaresOptions::default(),
            friction: FrictionOptions::default(),
            base: BaseOptions::default(),
            friction_passes: 10,
        }
    }
}

/// How a record's velocities and accelerations were obtained, and which samples were stacked.
#[derive(Clone, Debug, PartialEq)]
pub struct Processing {
    /// `q̇` was differentiated from `q` (not logged).
    pub qd_differentiated: bool,
    /// `q̈` was differentiated from `q̇` (not logged).
    pub qdd_differentiated: bool,
    /// Half-width `h` of the derivative window in samples.
    pub half_width: usize,
    /// Samples left out at each end (0, `h` or `2h`).
    pub trimmed: usize,
    /// Number of samples `N` in the record.
    pub samples: usize,
    /// Number of samples stacked.
    pub used: usize,
    /// Samples left out because a joint reverses within their derivative window.
    pub reversals: usize,
}

/// A record prepared for the estimators: the stacked base regressor, torques and velocities.
#[derive(Clone, Debug)]
pub struct Stack {
    /// Indices (into the record) of the stacked samples (for held torques, sample `k` stands for
    /// the middle of its hold).
    pub samples: Vec<usize>,
    /// The times the stacked rows stand for (`t_k`, or `t_k + Δt/2` for held torques).
    pub times: Vec<Real>,
    /// `F`, `N_used n × b`, sample-major: `Y_b` at each stacked sample.
    pub regressor: DMatrix<Real>,
    /// `b`, length `N_used n`: the measured torques less their known parts (the robot file's rotor
    /// inertias `IA q̈` and the links' external wrenches `τ_e`), sample-major.
    pub torque: DVector<Real>,
    /// `q̇` at the stacked samples, `N_used × n`.
    pub qd: DMatrix<Real>,
    /// How the derivatives were obtained.
    pub processing: Processing,
}

/// The result of [`identify`].
///
/// [`identify`]: super::identify
#[derive(Clone, Debug)]
pub struct Identified {
    /// The robot's base parameters (structure: independent columns, `K`, names, expressions).
    pub base: BaseParameters,
    /// The estimate of the last pass (its `estimate.fit` is the fit on the identification record).
    pub identification: Identification,
    /// Two-step: the friction fits of the last pass (intervals, residuals), one per joint.
    pub friction_fits: Option<Vec<JointFriction>>,
    /// Passes made (1 for one-step).
    pub passes: usize,
    /// Processing of the identification record.
    pub processing: Processing,
    /// Processing of the friction record, when given.
    pub friction_processing: Option<Processing>,
    /// Fit on the validation record and its processing, when given.
    pub validation: Option<(Fit, Processing)>,
    /// The torque timing used.
    pub torque_timing: TorqueTiming,
    /// Whether it was chosen by the fit ([`IdentifyOptions::torque_timing`] `None`).
    pub timing_chosen: bool,
}

impl Identified {
    /// The identified base parameters `π̂_b`, length `b` (in the order of `base.names()`).
    pub fn base_values(&self) -> DVector<Real> {
        self.identification.base()
    }

    /// Their standard deviations, length `b`.
    pub fn base_std(&self) -> DVector<Real> {
        self.identification.base_std()
    }

    /// The friction per joint (estimated with the base parameters for one-step, from the friction
    /// record for two-step), with standard deviations.
    pub fn friction(&self) -> &[FrictionParameters] {
        &self.identification.friction
    }
}
