//! Step 1 of the two-step identification: viscous and Coulomb friction per joint from runs at
//! constant velocity (Vorndamme, Schappler, Tödtheide & Haddadin, "Soft robotics for the hydraulic Atlas arms", IROS 2016, §II-D-2 and Fig. 4;
//! `shared/seeds/002_*.txt`).
//!
//! The seed runs each joint at a set of constant velocities in both directions, takes the mean
//! velocity and the mean motor torque over each interval of constant speed, removes the rigid-body
//! dynamics `Φ_b β̂_b` computed with a prior model (Fig. 4: "Dynamics effects from Φ_b were
//! removed"), and fits the friction model of eq. (15),
//!
//! ```text
//! τ_f,i = d_v,i q̇_i + μ_c,i sgn(q̇_i)        (FV_i = d_v,i, FS_i = μ_c,i; sgn(0) = 0)
//! ```
//!
//! to the interval means. [`identify_friction`] does the same on a log:
//!
//! 1. `q̇` is the log's, or the local least-squares slope of `q` over a centred window of
//!    [`FrictionOptions::derivative_window`] seconds (a first-degree Savitzky–Golay derivative,
//!    which is also the filter: the slope of a window of `w` samples averages the noise of `w`
//!    positions); `q̈` is the same local slope of `q̇`.
//! 2. For each joint `j`, an *interval* is a maximal run of samples with `|q̇_j| ≥ min_speed`,
//!    `|q̈_j| ≤ max_acceleration` and one sign of `q̇_j`, shortened by [`FrictionOptions::trim`] at
//!    both ends, kept if it lasts at least [`FrictionOptions::min_duration`]. Only joint `j`'s own
//!    motion decides; the other joints may move (their coupling torques belong in the rigid-body
//!    torque the caller subtracts).
//! 3. Over each interval, the means `v̄_k` of `q̇_j` and `τ̄_k` of `τ_j − τ_rb,j` (the caller's
//!    rigid-body torque: at least `g(q)`; the seed's is `Φ_b β̂_b` from a prior identification).
//! 4. The least squares `τ̄_k = FV v̄_k + FS sgn(v̄_k)` over the intervals (both directions required,
//!    at least [`FrictionOptions::min_intervals`] intervals, two distinct speeds), with the standard
//!    deviations `σ̂² (AᵀA)⁻¹`, `σ̂² = ‖τ̄ − A x̂‖² / (m − 2)` of the usual linear model, `m` the number of
//!    intervals.
//!
//! The seed's friction model is symmetric (one `μ_c` per joint, no offset); so is this fit. A
//! direction-dependent offset shows up as a large [`JointFriction::residual_rms`].
//!
//! # Example
//!
//! A joint held at ±0.2, ±0.5 and ±1 rad/s for a second each, with `FV = 0.8`, `FS = 1.5` and a
//! gravity torque `3 cos q` that the caller knows:
//!
//! ```
//! use nalgebra::DMatrix;
//! use resgen_runtime::ident::friction::{FrictionLog, FrictionOptions, JointMotion, identify_friction};
//!
//! let speeds = [0.2, -0.2, 0.5, -0.5, 1.0, -1.0];
//! let dt = 1e-3;
//! let (mut time, mut q, mut qd) = (Vec::new(), Vec::new(), Vec::new());
//! let mut pos = 0.0;
//! for (i, &v) in speeds.iter().enumerate() {
//!     for k in 0..1000 {
//!         time.push((i * 1000 + k) as f64 * dt);
//!         q.push(pos);
//!         qd.push(v);
//!         pos += v * dt;
//!     }
//! }
//! let n = time.len();
//! let q = DMatrix::from_column_slice(n, 1, &q);
//! let qd = DMatrix::from_column_slice(n, 1, &qd);
//! let gravity = q.map(|x| 3.0 * x.cos());
//! let tau = DMatrix::from_fn(n, 1, |k, _| gravity[k] + 0.8 * qd[k] + 1.5 * qd[k].signum());
//! let log = FrictionLog { time: &time, motion: JointMotion::Velocities(&qd), tau: &tau, rigid_body_torque: Some(&gravity) };
//! let friction = identify_friction(&log, &FrictionOptions::default())?;
//! assert!((friction[0].parameters.viscous - 0.8).abs() < 1e-9);
//! assert!((friction[0].parameters.coulomb - 1.5).abs() < 1e-9);
//! assert_eq!(friction[0].intervals.len(), 6);
//! # Ok::<(), resgen_runtime::ident::friction::FrictionError>(())
//! ```

use nalgebra::{DMatrix, DVector, Matrix2, SVD, Vector2};

use super::regressor::sign;
use crate::spatial::Real;

/// The joint log of the constant-velocity runs: `N` samples of `n` joints, one row per sample.
#[derive(Clone, Copy, Debug)]
pub struct FrictionLog<'a> {
    /// Sample times (s), length `N`, strictly increasing.
    pub time: &'a [Real],
    /// The measured joint motion, `N × n`.
    pub motion: JointMotion<'a>,
    /// Measured joint (motor) torques `τ_m`, `N × n` (N·m or N).
    pub tau: &'a DMatrix<Real>,
    /// The model's rigid-body torque at each sample, `N × n`, subtracted from `tau` before the
    /// fit: at least the gravity torque `g(q)`, or the full `Φ_b(q, q̇, q̈) β̂_b` of a prior model
    /// as the seed does (Fig. 4). `None`: `tau` is already friction alone (e.g. a joint whose axis
    /// is vertical, or torques the caller corrected).
    pub rigid_body_torque: Option<&'a DMatrix<Real>>,
}

/// How the log gives the joint velocities.
#[derive(Clone, Copy, Debug)]
pub enum JointMotion<'a> {
    /// Measured velocities `q̇`, `N × n` (rad/s or m/s).
    Velocities(&'a DMatrix<Real>),
    /// Measured positions `q`, `N × n` (rad or m); `q̇` is their local slope (see the [module
    /// docs](self)).
    Positions(&'a DMatrix<Real>),
}

/// Options of [`identify_friction`]; the defaults suit a log at 100 Hz–1 kHz of runs lasting a
/// second or more at speeds of a few hundredths of a rad/s and up.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrictionOptions {
    /// Least speed `|q̇|` of an interval sample (rad/s or m/s); default 0.02. Keeps the fit off the
    /// stiction region around zero, where eq. (15) does not hold.
    pub min_speed: Real,
    /// Largest `|q̈|` of an interval sample (rad/s² or m/s²); default 0.2. It must exceed the noise
    /// of the `q̈` estimate and stay well below the accelerations of the ramps between plateaus.
    pub max_acceleration: Real,
    /// Least duration of an interval after trimming (s); default 0.5.
    pub min_duration: Real,
    /// Time removed at both ends of every interval (s); default 0.05: the settling after a ramp.
    pub trim: Real,
    /// Width of the centred window of the local-slope derivatives (s); default 0.1. Its half-width
    /// in samples is `round(window / (2 Δt))` (at least 1), `Δt` the median sample time; each
    /// derivative costs that many operations per sample.
    pub derivative_window: Real,
    /// Least number of intervals per joint (both directions together); default 3, at least 3 (two
    /// parameters and a residual for their standard deviations).
    pub min_intervals: usize,
}

impl Default for FrictionOptions {
    fn default() -> Self {
        FrictionOptions {
            min_speed: 0.02,
            max_acceleration: 0.2,
            min_duration: 0.5,
            trim: 0.05,
            derivative_window: 0.1,
            min_intervals: 3,
        }
    }
}

/// Identified friction of one joint (the parameters of eq. (15)).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrictionParameters {
    /// Viscous coefficient `FV = d_v` (N·m·s/rad or N·s/m).
    pub viscous: Real,
    /// Coulomb torque `FS = μ_c` (N·m or N).
    pub coulomb: Real,
    /// Standard deviation of `viscous` (0 when the parameters are given rather than estimated).
    pub viscous_std: Real,
    /// Standard deviation of `coulomb`.
    pub coulomb_std: Real,
}

impl FrictionParameters {
    /// Friction with known values and no uncertainty.
    pub fn known(viscous: Real, coulomb: Real) -> Self {
        FrictionParameters { viscous, coulomb, viscous_std: 0.0, coulomb_std: 0.0 }
    }

    /// The friction torque `FV q̇ + FS sgn(q̇)` of eq. (15) at velocity `qd` (`sgn(0) = 0`).
    pub fn torque(&self, qd: Real) -> Real {
        self.viscous * qd + self.coulomb * sign(qd)
    }
}

/// One interval of constant speed of one joint and its means.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpeedInterval {
    /// First sample (index into the log).
    pub start: usize,
    /// One past the last sample.
    pub end: usize,
    /// Time of the first sample (s).
    pub start_time: Real,
    /// Time of the last sample (s).
    pub end_time: Real,
    /// Mean velocity `v̄` over the interval.
    pub mean_speed: Real,
    /// Mean torque `τ̄` over the interval, the rigid-body torque removed.
    pub mean_torque: Real,
    /// Residual `τ̄ − FV v̄ − FS sgn(v̄)` of the fit.
    pub residual: Real,
}

/// The friction of one joint with the data it comes from.
#[derive(Clone, Debug, PartialEq)]
pub struct JointFriction {
    /// Joint index (0-based).
    pub joint: usize,
    /// The estimated `FV`, `FS` and their standard deviations.
    pub parameters: FrictionParameters,
    /// The intervals of the fit, in time order.
    pub intervals: Vec<SpeedInterval>,
    /// Root mean square of the interval residuals (N·m or N).
    pub residual_rms: Real,
}

/// Direction of motion of a joint.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Direction {
    /// `q̇ > 0`.
    Positive,
    /// `q̇ < 0`.
    Negative,
}

impl std::fmt::Display for Direction {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Direction::Positive => "positive",
            Direction::Negative => "negative",
        })
    }
}

/// Why friction could not be identified.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum FrictionError {
    /// An input has the wrong shape.
    ///
    /// Occurs when `motion`, `tau` or `rigid_body_torque` do not have one row per time sample and
    /// the same number of columns; pass `N × n` matrices, one row per sample.
    #[error("friction log: `{input}` is {got_rows} × {got_cols}, expected {rows} × {cols} (one row per sample)")]
    Dimension {
        /// The input.
        input: &'static str,
        /// Expected rows.
        rows: usize,
        /// Expected columns.
        cols: usize,
        /// Rows given.
        got_rows: usize,
        /// Columns given.
        got_cols: usize,
    },
    /// The log has no samples or no joints, or an index names no joint.
    #[error("friction log: {0}")]
    Empty(&'static str),
    /// A value is NaN or infinite.
    #[error("friction log: `{input}` is not finite at sample {sample}{}", joint.map(|j| format!(" of joint {j}")).unwrap_or_default())]
    NonFinite {
        /// The input.
        input: &'static str,
        /// Joint index (0-based); `None` for `time`.
        joint: Option<usize>,
        /// Sample index.
        sample: usize,
    },
    /// The sample times do not increase.
    #[error("friction log: time does not increase at sample {sample} ({previous} then {time})")]
    Time {
        /// Sample index.
        sample: usize,
        /// Time of the sample before.
        previous: Real,
        /// Time of the sample.
        time: Real,
    },
    /// An option is out of range.
    #[error("friction option `{option}`: {problem}")]
    InvalidOption {
        /// The option.
        option: &'static str,
        /// What is wrong.
        problem: &'static str,
    },
    /// No interval of constant speed was found for the joint.
    ///
    /// Occurs when the joint never holds a speed of at least `min_speed` with `|q̈| ≤
    /// max_acceleration` for `min_duration` (plus twice `trim`); record runs at constant speed,
    /// or relax those options if the velocity estimate is noisy.
    #[error(
        "joint {joint}: no interval of constant speed (|q̇| ≥ {min_speed}, |q̈| ≤ {max_acceleration} for {min_duration} s); \
         record constant-velocity runs of this joint or relax the interval options"
    )]
    NoInterval {
        /// Joint index (0-based).
        joint: usize,
        /// `min_speed` used.
        min_speed: Real,
        /// `max_acceleration` used.
        max_acceleration: Real,
        /// `min_duration` used.
        min_duration: Real,
    },
    /// The joint moved at constant speed in one direction only: `FS` and an offset cannot be told
    /// apart.
    #[error(
        "joint {joint}: constant-speed intervals only in the {found} direction ({intervals} intervals); add runs in the other direction"
    )]
    OneDirection {
        /// Joint index (0-based).
        joint: usize,
        /// The direction of every interval found.
        found: Direction,
        /// Intervals found.
        intervals: usize,
    },
    /// Fewer intervals than `min_intervals`.
    #[error("joint {joint}: {found} constant-speed intervals, at least {required} needed; add runs at other speeds")]
    TooFewIntervals {
        /// Joint index (0-based).
        joint: usize,
        /// Intervals found.
        found: usize,
        /// `min_intervals`.
        required: usize,
    },
    /// Every interval has the same absolute speed, so `FV v̄` and `FS sgn(v̄)` are proportional.
    #[error(
        "joint {joint}: every interval runs at the same speed |q̇| ≈ {speed}; add runs at a second speed to separate FV from FS"
    )]
    SingleSpeed {
        /// Joint index (0-based).
        joint: usize,
        /// The common absolute speed.
        speed: Real,
    },
}

/// Friction of every joint of the log (see the [module docs](self) for the method: seed 002,
/// §II-D-2, eq. (15), Fig. 4).
///
/// Arguments: `log` with `N` samples of `n` joints; `options` for the interval detection. Returns
/// one [`JointFriction`] per joint, in joint order.
///
/// # Errors
/// A shape mismatch, a non-finite value, non-increasing times or an invalid option; for the first
/// joint that cannot be fitted, [`FrictionError::NoInterval`], [`FrictionError::OneDirection`],
/// [`FrictionError::TooFewIntervals`] or [`FrictionError::SingleSpeed`] naming it. Use
/// [`identify_joint_friction`] for the joints that have runs when others do not.
pub fn identify_friction(
    log: &FrictionLog<'_>,
    options: &FrictionOptions,
) -> Result<Vec<JointFriction>, FrictionError> {
    let prepared = Prepared::new(log, options)?;
    (0..prepared.joints).map(|j| prepared.fit(j, options)).collect()
}

/// Friction of joint `joint` (0-based) of the log, as [`identify_friction`] computes it.
///
/// # Errors
/// As [`identify_friction`], and [`FrictionError::Empty`] for a joint index outside the log.
pub fn identify_joint_friction(
    log: &FrictionLog<'_>,
    joint: usize,
    options: &FrictionOptions,
) -> Result<JointFriction, FrictionError> {
    let prepared = Prepared::new(log, options)?;
    if joint >= prepared.joints {
        return Err(FrictionError::Empty("the joint index is not a column of the log"));
    }
    prepared.fit(joint, options)
}

/// The constant-speed intervals of joint `joint` (0-based) of the log, with their means (the
/// `residual` fields are 0: no fit is made). Useful to inspect what [`identify_friction`] sees.
///
/// # Errors
/// As [`identify_joint_friction`] for the log and options; no error for an empty result.
pub fn speed_intervals(
    log: &FrictionLog<'_>,
    joint: usize,
    options: &FrictionOptions,
) -> Result<Vec<SpeedInterval>, FrictionError> {
    let prepared = Prepared::new(log, options)?;
    if joint >= prepared.joints {
        return Err(FrictionError::Empty("the joint index is not a column of the log"));
    }
    Ok(prepared.intervals(joint, options))
}

/// Local least-squares slope of `x` against `t` over the centred window `[k − h, k + h]` (clipped
/// to the log): the first-degree Savitzky–Golay derivative, for non-uniform times too.
///
/// Arguments: `t` strictly increasing, `x` of the same length `N`, `half_width` `h ≥ 1` samples.
/// Returns the `N` slopes (0 for a single sample).
pub fn local_slope(t: &[Real], x: &[Real], half_width: usize) -> Vec<Real> {
    let n = t.len().min(x.len());
    let h = half_width.max(1);
    (0..n)
        .map(|k| {
            let (lo, hi) = (k.saturating_sub(h), (k + h + 1).min(n));
            let m = (hi - lo) as Real;
            let (tm, xm) = (t[lo..hi].iter().sum::<Real>() / m, x[lo..hi].iter().sum::<Real>() / m);
            let (mut stt, mut stx) = (0.0, 0.0);
            for i in lo..hi {
                let dt = t[i] - tm;
                stt += dt * dt;
                stx += dt * (x[i] - xm);
            }
            if stt > 0.0 { stx / stt } else { 0.0 }
        })
        .collect()
}

/// The checked log with every joint's velocity and acceleration estimate.
struct Prepared<'a> {
    time: &'a [Real],
    joints: usize,
    /// `q̇`, one vector per joint.
    qd: Vec<Vec<Real>>,
    /// `q̈`, one vector per joint.
    qdd: Vec<Vec<Real>>,
    /// `τ − τ_rb`, one vector per joint.
    tau: Vec<Vec<Real>>,
}

impl<'a> Prepared<'a> {
    fn new(log: &FrictionLog<'a>, options: &FrictionOptions) -> Result<Self, FrictionError> {
        check_options(options)?;
        let time = log.time;
        let samples = time.len();
        let joints = log.tau.ncols();
        if samples == 0 || joints == 0 {
            return Err(FrictionError::Empty("no samples or no joints; pass the constant-velocity runs"));
        }
        let (motion_name, motion) = match log.motion {
            JointMotion::Velocities(m) => ("qd", m),
            JointMotion::Positions(m) => ("q", m),
        };
        let mut inputs = vec![("tau", log.tau), (motion_name, motion)];
        if let Some(rb) = log.rigid_body_torque {
            inputs.push(("rigid_body_torque", rb));
        }
        for &(input, m) in &inputs {
            if m.nrows() != samples || m.ncols() != joints {
                return Err(FrictionError::Dimension {
                    input,
                    rows: samples,
                    cols: joints,
                    got_rows: m.nrows(),
                    got_cols: m.ncols(),
                });
            }
        }
        for (k, &t) in time.iter().enumerate() {
            if !t.is_finite() {
                return Err(FrictionError::NonFinite { input: "time", joint: None, sample: k });
            }
            if k > 0 && t <= time[k - 1] {
                return Err(FrictionError::Time { sample: k, previous: time[k - 1], time: t });
            }
        }
        for &(input, m) in &inputs {
            for j in 0..joints {
                if let Some(k) = m.column(j).iter().position(|v| !v.is_finite()) {
                    return Err(FrictionError::NonFinite { input, joint: Some(j), sample: k });
                }
            }
        }
        let half_width = half_width(time, options.derivative_window);
        let column = |m: &DMatrix<Real>, j: usize| m.column(j).iter().copied().collect::<Vec<_>>();
        let qd: Vec<Vec<Real>> = (0..joints)
            .map(|j| match log.motion {
                JointMotion::Velocities(m) => column(m, j),
                JointMotion::Positions(m) => local_slope(time, &column(m, j), half_width),
            })
            .collect();
        let qdd = qd.iter().map(|v| local_slope(time, v, half_width)).collect();
        let tau = (0..joints)
            .map(|j| {
                let mut t = column(log.tau, j);
                if let Some(rb) = log.rigid_body_torque {
                    for (x, r) in t.iter_mut().zip(rb.column(j).iter()) {
                        *x -= r;
                    }
                }
                t
            })
            .collect();
        Ok(Prepared { time, joints, qd, qdd, tau })
    }

    /// The constant-speed intervals of joint `j` (step 2 of the module docs), with their means.
    fn intervals(&self, j: usize, options: &FrictionOptions) -> Vec<SpeedInterval> {
        let (t, qd, qdd, tau) = (self.time, &self.qd[j], &self.qdd[j], &self.tau[j]);
        let steady = |k: usize| qd[k].abs() >= options.min_speed && qdd[k].abs() <= options.max_acceleration;
        let mut out = Vec::new();
        let mut k = 0;
        while k < t.len() {
            if !steady(k) {
                k += 1;
                continue;
            }
            let s = sign(qd[k]);
            let start = k;
            while k < t.len() && steady(k) && sign(qd[k]) == s {
                k += 1;
            }
            // [start, k) is a maximal run; trim both ends by `trim` seconds.
            let (t0, t1) = (t[start] + options.trim, t[k - 1] - options.trim);
            let lo = start + t[start..k].partition_point(|&x| x < t0);
            let hi = start + t[start..k].partition_point(|&x| x <= t1);
            if hi > lo && t[hi - 1] - t[lo] >= options.min_duration {
                let m = (hi - lo) as Real;
                out.push(SpeedInterval {
                    start: lo,
                    end: hi,
                    start_time: t[lo],
                    end_time: t[hi - 1],
                    mean_speed: qd[lo..hi].iter().sum::<Real>() / m,
                    mean_torque: tau[lo..hi].iter().sum::<Real>() / m,
                    residual: 0.0,
                });
            }
        }
        out
    }

    /// The fit of eq. (15) for joint `j` (step 4 of the module docs).
    fn fit(&self, j: usize, options: &FrictionOptions) -> Result<JointFriction, FrictionError> {
        let mut intervals = self.intervals(j, options);
        if intervals.is_empty() {
            return Err(FrictionError::NoInterval {
                joint: j,
                min_speed: options.min_speed,
                max_acceleration: options.max_acceleration,
                min_duration: options.min_duration,
            });
        }
        let positive = intervals.iter().filter(|i| i.mean_speed > 0.0).count();
        if positive == 0 || positive == intervals.len() {
            let found = if positive == 0 { Direction::Negative } else { Direction::Positive };
            return Err(FrictionError::OneDirection { joint: j, found, intervals: intervals.len() });
        }
        if intervals.len() < options.min_intervals {
            return Err(FrictionError::TooFewIntervals {
                joint: j,
                found: intervals.len(),
                required: options.min_intervals,
            });
        }
        let m = intervals.len();
        let a = DMatrix::from_fn(m, 2, |k, c| {
            let v = intervals[k].mean_speed;
            if c == 0 { v } else { sign(v) }
        });
        let b = DVector::from_iterator(m, intervals.iter().map(|i| i.mean_torque));
        // Column scaling: the sgn column has norm √m; the speed column's norm is the RMS speed √m.
        let scale = Vector2::new(a.column(0).norm(), a.column(1).norm());
        let a_scaled = DMatrix::from_fn(m, 2, |k, c| a[(k, c)] / scale[c]);
        // Two unit-norm columns: the SVD converges in a few iterations (the limit only guards
        // against values that overflowed in the means).
        let Some(svd) = SVD::try_new(a_scaled, true, true, Real::EPSILON, 1000) else {
            return Err(FrictionError::NonFinite { input: "tau", joint: Some(j), sample: intervals[0].start });
        };
        let (s0, s1) = (svd.singular_values[0], svd.singular_values[1]);
        // The scaled columns are unit vectors: s1 ≈ 0 when they are parallel, i.e. |v̄| constant.
        if s1 <= 1e-9 * s0 {
            let speed = intervals.iter().map(|i| i.mean_speed.abs()).sum::<Real>() / m as Real;
            return Err(FrictionError::SingleSpeed { joint: j, speed });
        }
        let x_scaled = svd.solve(&b, 0.0).unwrap_or_else(|_| DVector::zeros(2));
        let x = Vector2::new(x_scaled[0] / scale[0], x_scaled[1] / scale[1]);
        let residual = &b - &a * DVector::from_column_slice(x.as_slice());
        let rss = residual.norm_squared();
        // (AᵀA)⁻¹ = D⁻¹ (A_sᵀ A_s)⁻¹ D⁻¹ = D⁻¹ V Σ⁻² Vᵀ D⁻¹ with A_s = A D⁻¹ = U Σ Vᵀ.
        let sigma2 = rss / (m - 2) as Real;
        let cov = svd.v_t.as_ref().map_or(Matrix2::from_element(Real::INFINITY), |v_t| {
            Matrix2::from_fn(|r, c| {
                let inner: Real = (0..2).map(|i| v_t[(i, r)] * v_t[(i, c)] / svd.singular_values[i].powi(2)).sum();
                sigma2 * inner / (scale[r] * scale[c])
            })
        });
        for (interval, r) in intervals.iter_mut().zip(residual.iter()) {
            interval.residual = *r;
        }
        Ok(JointFriction {
            joint: j,
            parameters: FrictionParameters {
                viscous: x[0],
                coulomb: x[1],
                viscous_std: cov[(0, 0)].max(0.0).sqrt(),
                coulomb_std: cov[(1, 1)].max(0.0).sqrt(),
            },
            intervals,
            residual_rms: (rss / m as Real).sqrt(),
        })
    }
}

/// The half-width in samples of a centred window of `window` seconds (at least 1).
fn half_width(time: &[Real], window: Real) -> usize {
    let mut dts: Vec<Real> = time.windows(2).map(|w| w[1] - w[0]).collect();
    if dts.is_empty() {
        return 1;
    }
    let mid = dts.len() / 2;
    let (_, median, _) = dts.select_nth_unstable_by(mid, |a, b| a.total_cmp(b));
    let h = (window / (2.0 * *median)).round();
    if h.is_finite() && h >= 1.0 { (h as usize).min(time.len()) } else { 1 }
}

fn check_options(o: &FrictionOptions) -> Result<(), FrictionError> {
    let bad = |option, problem| Err(FrictionError::InvalidOption { option, problem });
    if !(o.min_speed.is_finite() && o.min_speed > 0.0) {
        return bad("min_speed", "must be positive and finite");
    }
    if !(o.max_acceleration.is_finite() && o.max_acceleration > 0.0) {
        return bad("max_acceleration", "must be positive and finite");
    }
    if !(o.min_duration.is_finite() && o.min_duration >= 0.0) {
        return bad("min_duration", "must be non-negative and finite");
    }
    if !(o.trim.is_finite() && o.trim >= 0.0) {
        return bad("trim", "must be non-negative and finite");
    }
    if !(o.derivative_window.is_finite() && o.derivative_window > 0.0) {
        return bad("derivative_window", "must be positive and finite");
    }
    if o.min_intervals < 3 {
        return bad("min_intervals", "must be at least 3 (two parameters and a residual)");
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn local_slope_is_exact_on_a_line_with_uneven_times() {
        let t: Vec<Real> = (0..50).map(|k| k as Real * 0.01 + 0.003 * (k as Real).sin()).collect();
        let x: Vec<Real> = t.iter().map(|t| 2.5 * t - 1.0).collect();
        for h in [1, 3, 10] {
            for s in local_slope(&t, &x, h) {
                assert!((s - 2.5).abs() < 1e-9, "h = {h}: {s}");
            }
        }
    }

    #[test]
    fn half_width_uses_the_median_step() {
        let t: Vec<Real> = (0..1001).map(|k| k as Real * 1e-3).collect();
        assert_eq!(half_width(&t, 0.1), 50);
        assert_eq!(half_width(&t, 1e-6), 1);
    }
}
