//! Velocity-based variable thresholds for the momentum residual.
//!
//! Source: seed `004`, "Velocity-Based Variable Thresholds for Improving Collision Detection in
//! Manipulators" (KUKA-LWR case study). Equation numbers below are the paper's.
//!
//! # What the paper does
//!
//! Without contact the residual `r̂` of eq. (4) is not zero: by eq. (12) it carries the dynamic
//! modelling error `h̃(t)` (14) and the low-pass filtered friction/motor-torque error
//! `τ_fme = τ̃_fr − τ̃_m` (13). The paper models them as
//!
//! * `h̃(t) ≈ γ ĥ(t)` (21), one constant `γ_i` per joint, with `ĥ` (22) the observer's filter applied
//!   to the *model* torque alone: `ĥ = K_I/(s + K_I) [ d/dt(M̂ q̇) − Ĉᵀq̇ + ĝ ]`;
//! * `τ̂_fme(q̇)` (19)–(20), a function of the joint velocity only, measured per velocity bin (the
//!   KUKA study quantizes `q̇` at 0.06 rad/s, §V-B).
//!
//! The compensated residual `r̂_c = r̂ − γ ĥ − K_I (e^{−K_I t} * τ̂_fme(q̇))` (26) stays in a velocity-
//! dependent band `L(q̇) < r̂_c < U(q̇)` (28), hence the thresholds (30)–(32):
//!
//! `UT(t) = U(q̇) + γ ĥ(t) + K_I (e^{−K_I t} * τ̂_fme(q̇))`, `LT(t) = L(q̇) + γ ĥ(t) + K_I (e^{−K_I t} * τ̂_fme(q̇))`.
//!
//! `γ` and `τ̂_fme(q̇)` come from the least-squares problem (41) on a collision-free log,
//! `min Σ_t (γ ĥ(t) + K_I (e^{−K_I t} * τ̂_fme(q̇))(t) − r̂(t))²`, and `L`, `U` are "the maximum
//! error for each velocity in the least-squares solution" (§V-B).
//!
//! # How it is implemented here (choices where the paper is silent)
//!
//! * **Sign conventions.** This crate's residual is `r̂ = K/(s+K) [ṗ + β̂ + τ̂_f − τ_m]` with
//!   `β = g − Sᵀq̇` ([`super::momentum`]), which is the paper's (4) with `C = S`. In a collision-free
//!   run `r̂ = h̃ + K/(s+K) (τ̂_f − τ_f)`, i.e. `τ_fme = τ̂_f − τ_f` enters with a `+` exactly as in
//!   (26). For the torque-sensor residual (9), (27), (34)–(35) the same code applies to `r̂_s`, `ĥ_s`;
//!   the sign of `τ̂_se` is absorbed by the fitted function.
//! * **`ĥ` (22)** is computed by [`ModelTorque`] from `r̂` and the observer inputs through the exact
//!   identity `ĥ = r̂ + K/(s+K) [B τ_m + τ_known − τ̂_f(q̇)]`, discretized like the observer, so it
//!   needs no second evaluation of the dynamics (it equals, to rounding, a second
//!   [`MomentumObserver`](super::momentum::MomentumObserver) run with no friction and `τ_m = 0`).
//! * **The convolution** `K_I (e^{−K_I t} * x)` of (26), (31), (32), (41) is the observer's own
//!   discretized filter for a model term (exact: `y_k = α y_{k−1} + (1 − α)(x_k + x_{k−1})/2`,
//!   `α = e^{−K T}`; Euler: `y_k = (1 − K T) y_{k−1} + K T x_{k−1}`), started at 0 with the
//!   observer, so the fit and the thresholds see the very filter that shaped `r̂`.
//! * **`τ̂_fme(q̇)`** is piecewise affine on uniform bins of width `w` whose edges are the integer
//!   multiples of `w`, so that `q̇ = 0` is always an edge and a Coulomb jump is represented
//!   exactly; bin `b` covers `[(k₀ + b) w, (k₀ + b + 1) w)`. Each bin has a value at its centre
//!   and a slope ([`CalibrationOptions::slopes`]; without slopes it is the paper's quantized,
//!   piecewise-constant function). Viscous errors are then exact, not staircases.
//! * **The least squares (41)** are solved per joint (each residual component is a decoupled
//!   filter, eq. (3)), jointly for `γ_i` and all bin parameters (§V-B: "can be done
//!   simultaneously"): the regressors are `ĥ_i` and the filtered bin basis functions, solved by the
//!   normal equations with a tiny ridge (relative `1e-10`) and Cholesky.
//! * **Sparse bins.** A bin with fewer than [`CalibrationOptions::min_samples`] samples has no
//!   parameters of its own: it continues the affine piece of the nearest well-sampled bin. Its
//!   bounds are the envelope (the lowest `L` and highest `U` of the well-sampled bins, widened to
//!   cover its own samples). Velocities outside the calibrated range use the outermost bin's
//!   affine piece (linear extrapolation of the friction error) and the envelope bounds.
//! * **`L`, `U` (28)** are the per-bin minimum and maximum of the compensated residual `r̂_c` (26)
//!   over the calibration log, computed with the same arithmetic as [`VelocityDetector::step`], so a
//!   detector replaying the calibration log never fires. Two widenings the paper does not have are
//!   available and off by default: [`CalibrationOptions::spread`] (extremes over neighbouring bins,
//!   because the filtered error of (26) lags the velocity by about `1/K_I`) and a margin (absolute,
//!   [`CalibrationOptions::margin`], and relative to the joint's residual level,
//!   [`CalibrationOptions::relative_margin`]). Without them a new trajectory can exceed the
//!   calibration's per-bin extremes by the noise and by the lag: on the simulated YuMi arm of
//!   `runtime/tests/velocity_threshold/yumi.rs` the unwidened rule fires on 17.8 % of the samples of a second
//!   collision-free trajectory, the widened one (`spread` 2, `relative_margin` 0.5, `margin`
//!   2 mN·m) on none.
//! * **Detection** is `r̂_c ∉ [L(q̇), U(q̇)]`, which is (30) rearranged; [`VelocityDetector`] also
//!   reports `LT`, `UT` of (31)–(32) for plotting.
//!
//! # Layout
//!
//! * `model_torque.rs` — [`ModelTorque`], `ĥ` of eq. (22);
//! * `thresholds.rs` — [`VelocityThresholds`], the calibrated bands per joint and velocity bin;
//! * `calibrate.rs` — [`VelocityThresholds::calibrate`]: the least squares (41) and the bounds (28)
//!   on a collision-free [`CalibrationData`] log;
//! * `detector.rs` — [`VelocityDetector`], the sample-by-sample rule (30)–(32).
//!
//! Thresholds files (a versioned JSON format) are read and written by
//! [`crate::io::calibration`]; nothing here touches files.
//!
//! # Use
//!
//! ```text
//! // Calibration, on a collision-free run:
//! let mut data = CalibrationData::new(&cfg)?;             // cfg: the observer's MomentumConfig
//! for each sample { let r = obs.step(..)?; let h = hhat.step(r, qd, tau_m, tau_known)?; data.push(qd, r, h)?; }
//! let th = VelocityThresholds::calibrate(&data, &CalibrationOptions::default())?;
//! io::calibration::write(&th, "thresholds.json")?;
//! // Detection:
//! let mut det = io::calibration::read("thresholds.json")?.detector();
//! for each sample { let r = obs.step(..)?; let h = hhat.step(r, ..)?; let exceeded = det.step(r, qd, h)?; }
//! ```

mod calibrate;
mod detector;
mod model_torque;
mod thresholds;

pub use calibrate::{CalibrationData, CalibrationOptions};
pub use detector::VelocityDetector;
pub use model_torque::ModelTorque;
pub use thresholds::{InvalidThresholds, JointThresholds, MAX_BIN_INDEX, MAX_BINS, VelocityBin, VelocityThresholds};

use super::ObserverError;
use super::momentum::Discretization;
use crate::spatial::Real;

/// Why a calibration failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum VelocityThresholdError {
    /// A wrong length or a non-finite value in the inputs.
    ///
    /// Occurs when [`CalibrationData`] was built for another observer; record the log with the
    /// observer's own configuration.
    #[error(transparent)]
    Observer(#[from] ObserverError),
    /// A calibration option is out of range.
    ///
    /// Occurs for a non-positive `resolution`, `min_samples` 0 or a negative margin; the message
    /// says the valid range.
    #[error("calibration option `{option}`: {problem}")]
    InvalidOption {
        /// The option.
        option: &'static str,
        /// What is wrong.
        problem: String,
    },
    /// The calibration log cannot determine the thresholds of a joint.
    ///
    /// Occurs with an empty or too short log, velocities spanning too many bins, or a log that
    /// does not excite the joint; the message says what to change.
    #[error("calibration of joint {joint}: {problem}")]
    Calibration {
        /// Joint index (0-based).
        joint: usize,
        /// What is wrong, and what to change.
        problem: CalibrationProblem,
    },
}

/// Why the log cannot determine one joint's thresholds (inside
/// [`VelocityThresholdError::Calibration`]); each message says what to change.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum CalibrationProblem {
    /// The log is empty or has no joints.
    #[error("the log has no samples (or no joints); record a collision-free run")]
    EmptyLog,
    /// The joint's velocities span more bins of the chosen width than a calibration holds.
    #[error("velocities span [{lo}, {hi}], more than {max_bins} bins of {width}; increase `resolution`")]
    TooManyBins {
        /// Lowest velocity in the log.
        lo: Real,
        /// Highest velocity in the log.
        hi: Real,
        /// Bin width (`resolution`).
        width: Real,
        /// Most bins per joint.
        max_bins: usize,
    },
    /// No velocity bin has enough samples to fit its piece.
    #[error(
        "no velocity bin of {width} has {min_samples} samples ({samples} samples in all); record a longer run \
         or increase `resolution`"
    )]
    SparseBins {
        /// Bin width (`resolution`).
        width: Real,
        /// Samples a bin needs (`min_samples`).
        min_samples: usize,
        /// Samples in the log.
        samples: usize,
    },
    /// The normal equations of eq. (41) are singular: the log does not excite the joint enough.
    #[error(
        "the least-squares system of eq. (41) is singular; record a run that excites the joint at varied velocities"
    )]
    Singular,
    /// The least-squares solution has a non-finite entry.
    #[error("the least-squares solution of eq. (41) is not finite")]
    NonFinite,
    /// The fitted table is not valid (a value overflowed: the log's residuals or velocities are huge).
    #[error("{reason}; the log's values are too large for a calibration (check its units)")]
    Overflow {
        /// What the table check found.
        reason: String,
    },
}

/// `Ok` for a positive finite `v`; otherwise the error an observer gives for a bad setting.
fn positive(input: &'static str, v: Real, index: usize) -> Result<(), ObserverError> {
    if v.is_finite() && v > 0.0 { Ok(()) } else { Err(ObserverError::NonFinite { input, index }) }
}

/// The observer's discretized first-order filter `K/(s + K)` for one joint.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Lowpass {
    decay: Real,
    gain: Real,
    exact: bool,
}

impl Lowpass {
    fn new(k: Real, dt: Real, discretization: Discretization) -> Self {
        match discretization {
            Discretization::Exact => {
                let a = (-k * dt).exp();
                Lowpass { decay: a, gain: 1.0 - a, exact: true }
            }
            Discretization::Euler => Lowpass { decay: 1.0 - k * dt, gain: k * dt, exact: false },
        }
    }

    /// Input of a model term (`β`, `τ_f`, `τ̂_fme`): trapezoidal for the exact form, the previous
    /// sample for Euler.
    #[inline]
    fn model_input(&self, prev: Real, cur: Real) -> Real {
        if self.exact { 0.5 * (prev + cur) } else { prev }
    }

    /// Input of a torque term: held (previous sample) or, for the exact form without hold,
    /// trapezoidal.
    #[inline]
    fn torque_input(&self, prev: Real, cur: Real, hold: bool) -> Real {
        if self.exact && !hold { 0.5 * (prev + cur) } else { prev }
    }

    #[inline]
    fn step(&self, y: Real, u: Real) -> Real {
        self.decay * y + self.gain * u
    }
}

/// `r̂_c = r̂ − γ ĥ − K_I (e^{−K_I t} * τ̂_fme)` (26); one expression for calibration and detection.
#[inline]
fn compensate(r: Real, gamma: Real, h: Real, f: Real) -> Real {
    r - gamma * h - f
}
