//! The identification pipeline from logged joint data to identified base parameters and friction:
//! the engine behind `resgen identify`.
//!
//! Sources: Mronga et al., "Atlas hydraulic arms", IROS 2016, §II-D (`shared/seeds/002_*.txt`):
//! the two-step method (friction from constant-velocity runs, eq. (15), then the base parameters by
//! weighted least squares on the friction-corrected torques, eqs. (16)–(18)) and the one-step
//! variant (friction and base parameters together, eq. (14)); Gautier, "Numerical calculation of
//! the base inertial parameters of robots", J. Robotic Systems 8(4), 1991 (the base parameters,
//! [`super::base`]); Gautier, "Dynamic identification of robots with power model", ICRA 1997, and
//! Khalil & Dombre, *Modeling, Identification and Control of Robots*, 2002, §12.5 (the filtering
//! and decimation of the data before the stack).
//!
//! # The steps
//!
//! 1. **Base parameters** of the robot's rigid-body inertial parameters ([`ParameterSet::Inertial`],
//!    [`base_parameters`] with [`IdentifyOptions::base`]): the structure (kinematics) comes from
//!    the robot, the values are what is identified. Rotor inertias (`IA`) are taken from the robot
//!    file as known (their torque `IA q̈` is subtracted from the logged torques, and the identified
//!    model keeps them); friction is identified (eq. (15)).
//! 2. **Velocities and accelerations.** A record's `q̇` is used as logged, else it is the local
//!    least-squares slope of `q` ([`local_slope`]: the first-degree Savitzky–Golay derivative over
//!    a centred window of [`IdentifyOptions::derivative_window`] seconds, which is also the
//!    low-pass filter: a window of `2h + 1` samples averages the noise of as many values); `q̈` is
//!    used as logged (the optional `qdd` columns of a log), else it is the same local slope of
//!    `q̇`. A derivative computed near the ends of the record has a clipped window, so the first and
//!    last `h` samples (`2h` when both derivatives are computed) are left out of the stack. So are
//!    the samples whose window reaches a velocity reversal of any joint (a change of sign of its
//!    `q̇`): the Coulomb torque, and the acceleration with it, jump there, and the local slope
//!    would smooth the jump over the window, biasing the friction estimates (Khalil & Dombre
//!    2002, §12.5, leave the low-velocity samples out for the same reason).
//!    The torques and positions are not filtered: the window is short against the motion (its
//!    relative error on a sine of angular frequency `ω` is about `(ω h Δt)² / 10`, 4·10⁻⁴ for 1 Hz
//!    and the default 20 ms window) and long against the sample time. The window trades this
//!    smoothing error (which fast transients, e.g. a controller settling, make larger) against
//!    the noise of the derivative (a local slope over `m = 2h + 1` samples multiplies white noise
//!    of standard deviation `σ` by `√(12 / (m (m² − 1))) / Δt`: 36 σ for 1 kHz and 20 ms).
//!    **Torque timing** ([`IdentifyOptions::torque_timing`]): a torque *sampled* at `t_k` (a
//!    sensor's) is matched with the state at `t_k`. A torque *held* from `t_k` to `t_{k+1}` (a
//!    controller's output, `resgen simulate`'s logs) acts at every instant of the hold, and is
//!    matched with the state in its middle, `t_k + Δt/2`: the means of samples `k` and `k + 1`'s
//!    `q`, `q̇`, `q̈` (their local slopes are centred there too). Matching a held torque with the
//!    state at `t_k` would bias the estimate by half a sample (a configuration-dependent
//!    `(Δt/2) ∂g/∂q q̇`, which looks like viscous friction). The torques themselves are never
//!    averaged, so both timings see the same torque noise. By default both are identified and the
//!    one whose residuals are smaller (the product of the per-joint mean squares) is kept, as
//!    `resgen detect` chooses its torque timing.
//! 3. **Decimation** ([`IdentifyOptions::decimate`]): every `k`-th of the remaining samples is
//!    stacked (`k = 1`: all, the seed's choice). Samples closer than the derivative window share
//!    their velocity noise, so their residuals are correlated and the standard deviations
//!    optimistic; decimating by `h` makes them nearly independent at the cost of averaging less
//!    torque noise.
//! 4. **Stack** `F = [Y_b(q_k, q̇_k, q̈_k)]` (`N n × b`, sample-major, [`regressor`] restricted to
//!    the independent columns, so `Y_b π_b` is the rigid-body torque) and `b = [τ_k]`.
//! 5. **Friction and base parameters.**
//!    * Two steps ([`Method::TwoStep`]): friction per joint from the friction record ([`identify_friction`]),
//!      its rigid-body torque removed with the robot's own (prior) model `Y_b π_b,0`, then the
//!      base parameters by [`identify_two_step`]. The friction record's rigid-body torque is then
//!      recomputed with the identified `π̂_b` and both steps repeated, until no friction
//!      parameter moves by more than 10⁻³ of its standard deviation (or 10⁻¹⁰ of its value), at
//!      most [`IdentifyOptions::friction_passes`] times: the seed removes the rigid-body torque
//!      with a prior model; alternating removes the prior model's error from the friction.
//!    * One step ([`Method::OneStep`]): [`identify_one_step`].
//! 6. **Fit** on the identification record (the estimator's) and on a validation record (the
//!    same processing, [`estimate::fit`](super::estimate::fit) of the whole model
//!    `Y_b π̂_b + FV q̇ + FS sgn q̇`).
//!
//! # Example
//!
//! A two-joint arm moved along known sines, its torques computed exactly; the base parameters and
//! the friction come back:
//!
//! ```
//! use resgen_runtime::algorithms::{Data, rnea};
//! use resgen_runtime::ident::identify::{IdentifyOptions, JointRecord, identify};
//! use resgen_runtime::ident::{BaseOptions, ParameterSet, base_parameters, standard_parameters};
//! use resgen_runtime::sample_models::{TreeOptions, random_tree};
//!
//! let robot = random_tree(2, 4, TreeOptions { chain: 1.0, ..TreeOptions::default() }).unwrap();
//! let (fv, fs) = ([0.3, 0.1], [0.5, 0.2]);
//! let mut data = Data::new(&robot);
//! let (mut t, mut q, mut qd, mut qdd, mut tau) = (vec![], vec![], vec![], vec![], vec![]);
//! for k in 0..3000 {
//!     let s = k as f64 * 1e-3;
//!     let (w1, w2) = (2.1, 3.7);
//!     let qk = vec![0.8 * (w1 * s).sin() + 0.3 * (2.9 * s).cos(), 1.1 * (w2 * s).sin()];
//!     let qdk = vec![0.8 * w1 * (w1 * s).cos() - 0.87 * (2.9 * s).sin(), 1.1 * w2 * (w2 * s).cos()];
//!     let qddk = vec![-0.8 * w1 * w1 * (w1 * s).sin() - 2.523 * (2.9 * s).cos(), -1.1 * w2 * w2 * (w2 * s).sin()];
//!     let mut tk = rnea::rnea(&robot, &mut data, &qk, &qdk, &qddk).unwrap().as_slice().to_vec();
//!     for i in 0..2 {
//!         tk[i] += fv[i] * qdk[i] + fs[i] * qdk[i].signum();
//!     }
//!     t.push(s);
//!     q.push(qk);
//!     qd.push(qdk);
//!     qdd.push(qddk);
//!     tau.push(tk);
//! }
//! let record = JointRecord { t: &t, q: &q, qd: Some(&qd), qdd: Some(&qdd), tau: &tau };
//! let result = identify(&robot, &record, None, None, &IdentifyOptions::default())?;
//! let base = base_parameters(&robot, ParameterSet::Inertial, &BaseOptions::default())?;
//! let truth = base.base_values(standard_parameters(&robot).as_slice())?;
//! assert!((result.base_values() - &truth).amax() < 1e-8 * truth.amax());
//! assert!((result.friction()[1].coulomb - 0.2).abs() < 1e-8);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use std::fmt;

use nalgebra::{DMatrix, DVector};

use super::IdentError;
use super::base::{BaseOptions, BaseParameters, ParameterSet, base_parameters};
use super::estimate::{
    EstimateError, Fit, Identification, LeastSquaresOptions, Method, fit, friction_corrected_torque, identify_one_step,
    identify_two_step,
};
use super::friction::{
    FrictionError, FrictionLog, FrictionOptions, FrictionParameters, JointFriction, JointMotion, identify_friction,
    local_slope,
};
use super::params::standard_parameters;
use super::regressor::{RegressorData, regressor};
use crate::Robot;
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

/// When a logged torque acts (see the [module docs](self), step 2).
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
    /// `b`, length `N_used n`: the measured torques, sample-major.
    pub torque: DVector<Real>,
    /// `q̇` at the stacked samples, `N_used × n`.
    pub qd: DMatrix<Real>,
    /// How the derivatives were obtained.
    pub processing: Processing,
}

/// The result of [`identify`].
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

/// What is wrong with a record's shape or values.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum RecordProblem {
    /// A row does not have one value per joint, or a list does not have one row per time.
    #[error("{what} has {got} {unit}, expected {expected}")]
    Shape {
        /// Which list (`q`, `q[12]`, …).
        what: String,
        /// What is counted.
        unit: &'static str,
        /// Expected count.
        expected: usize,
        /// Count found.
        got: usize,
    },
    /// A value is NaN or infinite.
    #[error("{what} at sample {sample} is not finite")]
    NonFinite {
        /// Which list.
        what: &'static str,
        /// The sample (0-based).
        sample: usize,
    },
    /// The times do not increase.
    #[error("time does not increase at sample {sample}")]
    Time {
        /// The sample (0-based).
        sample: usize,
    },
    /// Too few samples for the derivative window (after the ends are left out, none remains).
    #[error(
        "{samples} samples, but the derivatives' windows leave out {trimmed} at each end; record a longer log or \
         give a shorter derivative window"
    )]
    TooShort {
        /// Samples in the record.
        samples: usize,
        /// Samples left out at each end.
        trimmed: usize,
    },
}

/// Why [`identify`] failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum IdentifyError {
    /// The base parameters cannot be computed (a robot without joints, an ambiguous rank).
    #[error(transparent)]
    Ident(#[from] IdentError),
    /// A record has the wrong shape, a non-finite value, decreasing times or too few samples.
    #[error("{role}: {problem}")]
    Record {
        /// The record.
        role: RecordRole,
        /// What is wrong.
        problem: RecordProblem,
    },
    /// An option is out of range.
    #[error("identification option `{option}`: {problem}")]
    InvalidOption {
        /// The option.
        option: &'static str,
        /// What is wrong.
        problem: &'static str,
    },
    /// The two-step method needs a friction record.
    #[error(
        "the two-step method needs a log of constant-velocity runs (friction); give one, or use the one-step method"
    )]
    NoFrictionRecord,
    /// The identification record does not determine the parameters (the stack is rank-deficient
    /// or too badly conditioned).
    ///
    /// Occurs with a trajectory that leaves joints still, moves them too little or too slowly, or
    /// is too short. Record a longer or richer excitation.
    #[error(
        "{role} does not excite the parameters {} (each a combination of {}): the column-scaled condition number \
         of the stacked regressor is {scaled_condition:.3e}, above the limit {max_condition:.1e}; record a longer, \
         richer excitation that moves every joint through its range at varied speeds and accelerations (e.g. a \
         multi-sine or Fourier-series trajectory), or check that every joint moves in the log",
        parameters.join(", "),
        involved.join(", ")
    )]
    NotExcited {
        /// The record.
        role: RecordRole,
        /// One parameter per undetermined combination (base parameter names, `FVj`, `FSj`).
        parameters: Vec<String>,
        /// Every parameter taking part in an undetermined combination.
        involved: Vec<String>,
        /// Condition number of the column-scaled stack.
        scaled_condition: Real,
        /// The limit.
        max_condition: Real,
    },
    /// The least squares failed otherwise (too few samples for the parameters, an overflow).
    #[error("{role}: {source}")]
    Estimate {
        /// The record.
        role: RecordRole,
        /// The estimator's error.
        #[source]
        source: EstimateError,
    },
    /// The friction cannot be identified from the friction record.
    #[error("the friction log: {0}")]
    Friction(#[source] FrictionError),
}

impl IdentifyError {
    /// The record the error is about, if any.
    pub fn role(&self) -> Option<RecordRole> {
        match self {
            IdentifyError::Record { role, .. }
            | IdentifyError::NotExcited { role, .. }
            | IdentifyError::Estimate { role, .. } => Some(*role),
            IdentifyError::Friction(_) => Some(RecordRole::Friction),
            _ => None,
        }
    }
}

/// Identifies `robot`'s base parameters and friction from `excitation` (and `friction` for the
/// two-step method), with the fit on `validation` (see the [module docs](self) for the steps).
///
/// Arguments: `robot` gives the structure (and, for the two-step method, the prior model of the
/// first pass); the records have `robot.dof()` values per row.
///
/// # Errors
/// [`IdentifyError::Ident`] when the base parameters cannot be computed, [`IdentifyError::Record`]
/// for a malformed or too short record, [`IdentifyError::InvalidOption`],
/// [`IdentifyError::NoFrictionRecord`] for the two-step method without a friction record,
/// [`IdentifyError::NotExcited`] naming the parameters a record does not determine,
/// [`IdentifyError::Friction`] when the friction record has no usable constant-velocity
/// intervals, [`IdentifyError::Estimate`] for the estimator's other errors.
pub fn identify(
    robot: &Robot,
    excitation: &JointRecord<'_>,
    friction: Option<&JointRecord<'_>>,
    validation: Option<&JointRecord<'_>>,
    options: &IdentifyOptions,
) -> Result<Identified, IdentifyError> {
    check_options(options)?;
    if options.method == Method::TwoStep && friction.is_none() {
        return Err(IdentifyError::NoFrictionRecord);
    }
    let base = base_parameters(robot, ParameterSet::Inertial, &options.base)?;
    let n = robot.dof();
    for (role, record) in [
        (RecordRole::Identification, Some(excitation)),
        (RecordRole::Friction, friction),
        (RecordRole::Validation, validation),
    ] {
        if let Some(r) = record {
            check_record(r, n, role)?;
        }
    }
    let run = |timing: TorqueTiming| -> Result<Identified, IdentifyError> {
        identify_timed(robot, base.clone(), excitation, friction, validation, options, timing)
    };
    match options.torque_timing {
        Some(timing) => run(timing),
        None => {
            let sampled = run(TorqueTiming::Sampled)?;
            let held = run(TorqueTiming::Held)?;
            let score = |x: &Identified| x.identification.estimate.fit.mse.iter().map(|m| m.ln()).sum::<Real>();
            let mut best = if score(&held) < score(&sampled) { held } else { sampled };
            best.timing_chosen = true;
            Ok(best)
        }
    }
}

/// [`identify`] with the torque timing `timing`.
fn identify_timed(
    robot: &Robot,
    base: BaseParameters,
    excitation: &JointRecord<'_>,
    friction: Option<&JointRecord<'_>>,
    validation: Option<&JointRecord<'_>>,
    options: &IdentifyOptions,
    timing: TorqueTiming,
) -> Result<Identified, IdentifyError> {
    let n = robot.dof();
    let p = base.count();
    let excited = stack_timed(robot, &base, excitation, RecordRole::Identification, options, timing)?;
    let base_ref = &base;
    let fail = |role: RecordRole| move |e: EstimateError| estimate_error(role, e, base_ref, n);

    let (identification, friction_fits, passes, friction_processing) = match (options.method, friction) {
        (Method::TwoStep, Some(record)) => {
            let fs = stack_all(robot, &base, record, RecordRole::Friction, options, timing)?;
            let samples = fs.samples.len();
            let time = fs.times.clone();
            let tau = DMatrix::from_fn(samples, n, |k, j| record.tau[fs.samples[k]][j]);
            // The prior model's base parameters, then the identified ones.
            let mut beta = base.base_values(standard_parameters(robot).as_slice()).map_err(IdentError::from)?;
            let mut previous: Option<Vec<FrictionParameters>> = None;
            let mut passes = 0;
            loop {
                let rigid = &fs.regressor * &beta;
                let rigid = DMatrix::from_fn(samples, n, |k, j| rigid[k * n + j]);
                let log = FrictionLog {
                    time: &time,
                    motion: JointMotion::Velocities(&fs.qd),
                    tau: &tau,
                    rigid_body_torque: Some(&rigid),
                };
                let fits = identify_friction(&log, &options.friction).map_err(IdentifyError::Friction)?;
                let params: Vec<FrictionParameters> = fits.iter().map(|f| f.parameters).collect();
                let ident = identify_two_step(
                    &excited.regressor,
                    &excited.torque,
                    &excited.qd,
                    &params,
                    &options.least_squares,
                )
                .map_err(fail(RecordRole::Identification))?;
                passes += 1;
                beta = ident.base();
                let converged = previous.as_ref().is_some_and(|prev| friction_converged(prev, &params));
                previous = Some(params);
                if converged || passes >= options.friction_passes {
                    break (ident, Some(fits), passes, Some(fs.processing));
                }
            }
        }
        _ => {
            let ident = identify_one_step(&excited.regressor, &excited.torque, &excited.qd, &options.least_squares)
                .map_err(fail(RecordRole::Identification))?;
            (ident, None, 1, None)
        }
    };

    let validation = match validation {
        Some(record) => {
            let vs = stack_timed(robot, &base, record, RecordRole::Validation, options, timing)?;
            let corrected = friction_corrected_torque(&vs.torque, &vs.qd, &identification.friction)
                .map_err(fail(RecordRole::Validation))?;
            let beta = identification.base();
            let f = fit(&vs.regressor, &corrected, n, &beta).map_err(fail(RecordRole::Validation))?;
            Some((f, vs.processing))
        }
        None => None,
    };
    debug_assert_eq!(identification.base_parameters, p);
    Ok(Identified {
        base,
        identification,
        friction_fits,
        passes,
        processing: excited.processing,
        friction_processing,
        validation,
        torque_timing: timing,
        timing_chosen: false,
    })
}

/// Whether no friction parameter moved by more than 10⁻³ of its standard deviation or 10⁻¹⁰ of its
/// value between two passes.
fn friction_converged(previous: &[FrictionParameters], current: &[FrictionParameters]) -> bool {
    previous.iter().zip(current).all(|(a, b)| {
        let close = |x: Real, y: Real, std: Real| (x - y).abs() <= (1e-3 * std).max(1e-10 * y.abs()).max(1e-300);
        close(a.viscous, b.viscous, b.viscous_std) && close(a.coulomb, b.coulomb, b.coulomb_std)
    })
}

/// The estimator's error with a record's role; [`EstimateError::NotExcited`] names the parameters.
fn estimate_error(role: RecordRole, e: EstimateError, base: &BaseParameters, n: usize) -> IdentifyError {
    match e {
        EstimateError::NotExcited { columns, involved, scaled_condition, max_condition } => {
            let p = base.count();
            let name = |c: usize| {
                if c < p {
                    base.names()[c].clone()
                } else if c < p + n {
                    format!("FV{}", c - p + 1)
                } else {
                    format!("FS{}", c - p - n + 1)
                }
            };
            IdentifyError::NotExcited {
                role,
                parameters: columns.into_iter().map(name).collect(),
                involved: involved.into_iter().map(name).collect(),
                scaled_condition,
                max_condition,
            }
        }
        source => IdentifyError::Estimate { role, source },
    }
}

fn check_options(o: &IdentifyOptions) -> Result<(), IdentifyError> {
    let bad = |option, problem| Err(IdentifyError::InvalidOption { option, problem });
    if !(o.derivative_window.is_finite() && o.derivative_window > 0.0) {
        return bad("derivative_window", "must be positive and finite");
    }
    if o.decimate == 0 {
        return bad("decimate", "must be at least 1");
    }
    if o.friction_passes == 0 {
        return bad("friction_passes", "must be at least 1");
    }
    Ok(())
}

/// The half-width in samples of a centred window of `window` seconds: `round(window / (2 Δt))`
/// with `Δt` the median sample time, at least 1.
pub fn half_width(t: &[Real], window: Real) -> usize {
    let mut dts: Vec<Real> = t.windows(2).map(|w| w[1] - w[0]).collect();
    if dts.is_empty() {
        return 1;
    }
    let mid = dts.len() / 2;
    let (_, median, _) = dts.select_nth_unstable_by(mid, |a, b| a.total_cmp(b));
    let h = (window / (2.0 * *median)).round();
    if h.is_finite() && h >= 1.0 { (h as usize).min(t.len()) } else { 1 }
}

/// Checks a record's shape and values for `n` joints.
fn check_record(record: &JointRecord<'_>, n: usize, role: RecordRole) -> Result<(), IdentifyError> {
    let fail = |problem| Err(IdentifyError::Record { role, problem });
    let samples = record.t.len();
    if samples == 0 {
        return fail(RecordProblem::Shape { what: "the log".into(), unit: "samples", expected: 1, got: 0 });
    }
    let mut lists: Vec<(&'static str, &[Vec<Real>])> = vec![("q", record.q), ("tau", record.tau)];
    if let Some(qd) = record.qd {
        lists.push(("qd", qd));
    }
    if let Some(qdd) = record.qdd {
        lists.push(("qdd", qdd));
    }
    for (what, list) in &lists {
        if list.len() != samples {
            return fail(RecordProblem::Shape {
                what: (*what).into(),
                unit: "rows",
                expected: samples,
                got: list.len(),
            });
        }
        for (k, row) in list.iter().enumerate() {
            if row.len() != n {
                return fail(RecordProblem::Shape {
                    what: format!("{what}[{k}]"),
                    unit: "values",
                    expected: n,
                    got: row.len(),
                });
            }
            if row.iter().any(|v| !v.is_finite()) {
                return fail(RecordProblem::NonFinite { what, sample: k });
            }
        }
    }
    for (k, &t) in record.t.iter().enumerate() {
        if !t.is_finite() {
            return fail(RecordProblem::NonFinite { what: "t", sample: k });
        }
        if k > 0 && t <= record.t[k - 1] {
            return fail(RecordProblem::Time { sample: k });
        }
    }
    Ok(())
}

/// Velocities and accelerations of every sample (rows), with how they were obtained.
struct Motion {
    qd: Vec<Vec<Real>>,
    qdd: Vec<Vec<Real>>,
    processing: Processing,
}

/// The local slope of every joint's column of `rows` against `t`.
fn slope_rows(t: &[Real], rows: &[Vec<Real>], n: usize, h: usize) -> Vec<Vec<Real>> {
    let mut out = vec![vec![0.0; n]; rows.len()];
    for j in 0..n {
        let column: Vec<Real> = rows.iter().map(|r| r[j]).collect();
        for (k, v) in local_slope(t, &column, h).into_iter().enumerate() {
            out[k][j] = v;
        }
    }
    out
}

fn motion(record: &JointRecord<'_>, n: usize, window: Real) -> Motion {
    let h = half_width(record.t, window);
    let qd_differentiated = record.qd.is_none();
    let qd = match record.qd {
        Some(qd) => qd.to_vec(),
        None => slope_rows(record.t, record.q, n, h),
    };
    let qdd_differentiated = record.qdd.is_none();
    let qdd = match record.qdd {
        Some(qdd) => qdd.to_vec(),
        None => slope_rows(record.t, &qd, n, h),
    };
    let trimmed = h * (usize::from(qd_differentiated) + usize::from(qdd_differentiated));
    let samples = record.t.len();
    Motion {
        qd,
        qdd,
        processing: Processing {
            qd_differentiated,
            qdd_differentiated,
            half_width: h,
            trimmed,
            samples,
            used: 0,
            reversals: 0,
        },
    }
}

/// Stacks the samples `samples` of the record (whose derivatives are `m`): with
/// [`TorqueTiming::Held`] the state of sample `k` is the mean of samples `k` and `k + 1` (every
/// index in `samples` must have a successor).
fn stack_samples(
    robot: &Robot,
    base: &BaseParameters,
    record: &JointRecord<'_>,
    m: Motion,
    samples: Vec<usize>,
    timing: TorqueTiming,
) -> Result<Stack, IdentifyError> {
    let n = robot.dof();
    let b = base.count();
    let independent = base.independent();
    let rows = samples.len() * n;
    let mut w = DMatrix::zeros(rows, b);
    let mut torque = DVector::zeros(rows);
    let mut qd = DMatrix::zeros(samples.len(), n);
    let mut times = Vec::with_capacity(samples.len());
    let mut data = RegressorData::new(robot);
    let (mut qs, mut qds, mut qdds) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    for (s, &k) in samples.iter().enumerate() {
        match timing {
            TorqueTiming::Sampled => {
                qs.copy_from_slice(&record.q[k]);
                qds.copy_from_slice(&m.qd[k]);
                qdds.copy_from_slice(&m.qdd[k]);
                times.push(record.t[k]);
            }
            TorqueTiming::Held => {
                for i in 0..n {
                    qs[i] = 0.5 * (record.q[k][i] + record.q[k + 1][i]);
                    qds[i] = 0.5 * (m.qd[k][i] + m.qd[k + 1][i]);
                    qdds[i] = 0.5 * (m.qdd[k][i] + m.qdd[k + 1][i]);
                }
                times.push(0.5 * (record.t[k] + record.t[k + 1]));
            }
        }
        let y = regressor(robot, &mut data, &qs, &qds, &qdds).map_err(IdentError::from)?;
        for i in 0..n {
            for (a, &c) in independent.iter().enumerate() {
                w[(s * n + i, a)] = y[(i, c)];
            }
            // The robot file's rotor inertias are known: their torque is not the links'.
            torque[s * n + i] = record.tau[k][i] - robot.joints()[i].drive.rotor_inertia * qdds[i];
            qd[(s, i)] = qds[i];
        }
    }
    if w.iter().any(|v| !v.is_finite()) {
        return Err(IdentError::NonFiniteRegressor { robot: robot.name().to_string() }.into());
    }
    let mut processing = m.processing;
    processing.used = samples.len();
    Ok(Stack { samples, times, regressor: w, torque, qd, processing })
}

/// Prepares `record` for the estimators (steps 2–4 of the [module docs](self)): derivatives,
/// the ends left out, decimation, the stacked base regressor `Y_b` of `base` (the independent
/// columns of [`ParameterSet::Inertial`]), the torques and the velocities, with the torque timing
/// of `options` ([`TorqueTiming::Sampled`] when it is `None`).
///
/// # Errors
/// [`IdentifyError::Record`] for a malformed record or one too short for its derivative window,
/// [`IdentifyError::InvalidOption`], [`IdentifyError::Ident`] for a non-finite regressor.
pub fn stack(
    robot: &Robot,
    base: &BaseParameters,
    record: &JointRecord<'_>,
    role: RecordRole,
    options: &IdentifyOptions,
) -> Result<Stack, IdentifyError> {
    check_options(options)?;
    stack_timed(robot, base, record, role, options, options.torque_timing.unwrap_or(TorqueTiming::Sampled))
}

/// [`stack`] with the torque timing `timing`.
fn stack_timed(
    robot: &Robot,
    base: &BaseParameters,
    record: &JointRecord<'_>,
    role: RecordRole,
    options: &IdentifyOptions,
    timing: TorqueTiming,
) -> Result<Stack, IdentifyError> {
    let n = robot.dof();
    check_record(record, n, role)?;
    let m = motion(record, n, options.derivative_window);
    let (samples, trimmed) = (record.t.len(), m.processing.trimmed);
    // A held torque's state is the mean with the next sample's: the last sample has none.
    let end = samples.saturating_sub(trimmed + usize::from(timing == TorqueTiming::Held));
    if end <= trimmed {
        return Err(IdentifyError::Record { role, problem: RecordProblem::TooShort { samples, trimmed } });
    }
    let near = near_reversal(&m.qd, trimmed + usize::from(timing == TorqueTiming::Held));
    let candidates: Vec<usize> = (trimmed..end).step_by(options.decimate).collect();
    let used: Vec<usize> = candidates.iter().copied().filter(|&k| !near[k]).collect();
    let reversals = candidates.len() - used.len();
    let mut stack = stack_samples(robot, base, record, m, used, timing)?;
    stack.processing.reversals = reversals;
    Ok(stack)
}

/// Per sample, whether some joint's velocity changes sign within `reach` samples of it (none when
/// `reach` is 0: logged accelerations need no window). The Coulomb torque jumps at a reversal and
/// the joint's acceleration with it; a local slope across the jump smooths it over the window,
/// which would bias the friction estimates.
fn near_reversal(qd: &[Vec<Real>], reach: usize) -> Vec<bool> {
    let samples = qd.len();
    let mut near = vec![false; samples];
    if reach == 0 || samples == 0 {
        return near;
    }
    let sign = |v: Real| {
        if v > 0.0 {
            1
        } else if v < 0.0 {
            -1
        } else {
            0
        }
    };
    for j in 0..qd[0].len() {
        for k in 1..samples {
            if sign(qd[k][j]) != sign(qd[k - 1][j]) {
                // The window of sample i reaches the jump between k − 1 and k when i − reach < k and
                // i + reach ≥ k.
                let (lo, hi) = (k.saturating_sub(reach), (k + reach).min(samples));
                near[lo..hi].iter_mut().for_each(|x| *x = true);
            }
        }
    }
    near
}

/// As [`stack_timed`], with every sample (no decimation, the ends kept): the friction record,
/// whose constant-velocity intervals are found and trimmed by [`identify_friction`].
fn stack_all(
    robot: &Robot,
    base: &BaseParameters,
    record: &JointRecord<'_>,
    role: RecordRole,
    options: &IdentifyOptions,
    timing: TorqueTiming,
) -> Result<Stack, IdentifyError> {
    let n = robot.dof();
    check_record(record, n, role)?;
    let m = motion(record, n, options.derivative_window);
    let end = record.t.len() - usize::from(timing == TorqueTiming::Held);
    if end < 2 {
        let problem = RecordProblem::TooShort { samples: record.t.len(), trimmed: 0 };
        return Err(IdentifyError::Record { role, problem });
    }
    let used: Vec<usize> = (0..end).collect();
    stack_samples(robot, base, record, m, used, timing)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn half_width_uses_the_median_step() {
        let t: Vec<Real> = (0..1001).map(|k| k as Real * 1e-3).collect();
        assert_eq!(half_width(&t, 0.05), 25);
        assert_eq!(half_width(&t, 1e-6), 1);
        assert_eq!(half_width(&[0.0], 1.0), 1);
    }

    #[test]
    fn convergence_allows_a_thousandth_of_a_deviation() {
        let a = FrictionParameters { viscous: 1.0, coulomb: 2.0, viscous_std: 0.1, coulomb_std: 0.1 };
        let mut b = a;
        b.viscous += 0.5e-4;
        assert!(friction_converged(&[a], &[b]));
        b.viscous += 1e-4;
        assert!(!friction_converged(&[a], &[b]));
    }
}
