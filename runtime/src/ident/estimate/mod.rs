//! Step 2 of the two-step identification: the base parameters by weighted least squares on the
//! stacked regressor (Vorndamme, Schappler, Tödtheide & Haddadin, "Soft robotics for the hydraulic Atlas arms", IROS 2016, §II-D-1, eqs. (14)–(19);
//! `shared/seeds/002_*.txt`), and the one-step variant that estimates friction with them.
//!
//! # The model
//!
//! Eq. (14) writes the motor torques as `τ_m = Φ β` with `Φ = (Φ_b Φ_f)`, `β = (β_b d_v μ_c)`,
//! and the friction regressor of eq. (15) `Φ_f(q̇) = (diag q̇  diag sgn q̇)`. Sampling the
//! trajectory at `t_1 … t_N` stacks eq. (19):
//!
//! ```text
//! F = [Φ_b(t_1); Φ_b(t_2); …; Φ_b(t_N)]   (N n × p),   b = [τ_m,f(t_1); …; τ_m,f(t_N)]   (N n)
//! ```
//!
//! so row `k n + j` of a stack is joint `j` (0-based) at sample `k`: every function here takes
//! that **sample-major** layout, with `n = joints`.
//!
//! * **Two-step** ([`identify_two_step`], the seed's sequential method): friction from
//!   constant-velocity runs first ([`super::friction`]), subtracted from the torques, eq. (16),
//!   `τ_m,f = τ_m − Φ_f(q̇) (d_v, μ_c)`, which leaves eq. (17) `τ_m,f = Φ_b β_b`, then eq. (18).
//! * **One-step** ([`identify_one_step`], the seed's combined `β̂_I`, the comparison of Table I):
//!   the `2n` columns of eq. (15) appended to `Φ_b`, everything estimated together.
//! * Both go through [`least_squares`], eq. (18):
//!   `β̂ = (Fᵀ Σ⁻¹ F)⁻¹ Fᵀ Σ⁻¹ b`, with `Σ` diagonal, "composed of actuator noise variances".
//!
//! # The estimator (what [`least_squares`] computes)
//!
//! The noise variances are not known in advance; as in Gautier's practice ("Dynamic
//! identification of robots with power model", ICRA 1997; Gautier & Poignet 2001) they are
//! estimated from an ordinary least-squares fit:
//!
//! 1. **Excitation check.** The columns of `F` are scaled to unit norm; the singular values of the
//!    scaled stack give its *scaled* condition number. Above [`LeastSquaresOptions::max_condition`]
//!    (or with a zero column) the stack does not determine the parameters and
//!    [`EstimateError::NotExcited`] names the columns: the right singular vectors of the `k`
//!    small singular values span the combinations of parameters the data leave free, and every
//!    column with a component ≥ 0.01 in that basis is listed as involved; the `k` columns named
//!    are those closest to the span of the columns before them (the smallest `|R_ii|` of the
//!    unpivoted QR of the scaled stack, Gautier's numeric rule for base parameters), so in a
//!    regrouping the later column is named.
//! 2. **OLS**, `β̂_OLS = argmin ‖b − F β‖` (the Moore–Penrose solution of eq. (18) with `Σ = I`).
//! 3. **Noise variances** per joint from the OLS residual `ρ_j` of joint `j`'s `r_j = N` rows:
//!    `σ_j² = ‖ρ_j‖² / (r_j − p)` (Gautier's estimate; `p` the number of columns; it errs on the
//!    high side by at most a factor `√(r_j / (r_j − p))`, negligible on identification logs).
//! 4. **WLS**: every row of joint `j` divided by `σ_j`, i.e. eq. (18) with `Σ = diag(σ_j²)`.
//!    The OLS residuals of a quiet joint carry the OLS error the noisy joints cause, so the `σ_j`
//!    are estimated again from the WLS residuals and the WLS solved again
//!    ([`LeastSquaresOptions::refinements`] times, default once: a feasible generalized least
//!    squares). The reported `σ_j` are those of the final residuals.
//! 5. **Covariance** of the estimate in the weighted problem, `C = σ_w² (F_wᵀ F_w)⁻¹` with
//!    `σ_w² = ‖ρ_w‖² / (N n − p)` (≈ 1 when the `σ_j` are right; with a known `Σ` this is eq.
//!    (18)'s `(Fᵀ Σ⁻¹ F)⁻¹` up to that factor); standard deviations `√C_ii` and relative ones
//!    `100 √C_ii / |β̂_i|` %.
//! 6. **Fit**: per joint, the RMS and the mean square error (the seed's Table I) of the measured
//!    minus the predicted torque `b − F β̂`.
//!
//! Every solve is by Householder QR: the stack is reduced block by block to its `p × p` triangular
//! factor `R` (so a long log is never copied whole), `β̂` comes from back substitution in
//! `R β = Qᵀ b`, and `(FᵀF)⁻¹ = R⁻¹ R⁻ᵀ`; the normal equations are never formed. The condition
//! numbers are those of `R`, i.e. of the stack.
//!
//! The estimator assumes independent noise between samples. The seed filters nothing and
//! decimates nothing; a log sampled much faster than the torque noise's bandwidth gives
//! correlated residuals and optimistic standard deviations, so subsample its rows first (take
//! every k-th sample) if that is the case.
//!
//! # Example
//!
//! Two joints, three parameters, exact data:
//!
//! ```
//! use nalgebra::{DMatrix, DVector};
//! use resgen_runtime::ident::estimate::{LeastSquaresOptions, least_squares};
//!
//! let (samples, joints) = (20, 2);
//! let w = DMatrix::from_fn(samples * joints, 3, |r, c| ((r * 7 + c * 3) as f64 * 0.37).sin() + (c == r % 3) as u8 as f64);
//! let beta = DVector::from_column_slice(&[1.5, -0.3, 2.0]);
//! let tau = &w * &beta;
//! let estimate = least_squares(&w, &tau, joints, &LeastSquaresOptions::default())?;
//! assert!((&estimate.parameters - &beta).amax() < 1e-12);
//! assert!(estimate.fit.rms.iter().all(|&r| r < 1e-12));
//! # Ok::<(), resgen_runtime::ident::estimate::EstimateError>(())
//! ```

use nalgebra::{DMatrix, DVector, QR, SVD};

use super::friction::FrictionParameters;
use super::regressor::sign;
use crate::spatial::Real;

/// How the rows are weighted in eq. (18).
#[derive(Clone, Debug, PartialEq)]
pub enum Weighting {
    /// `Σ = diag(σ_j²)` with `σ_j` estimated from the OLS residuals (steps 2–4 of the [module
    /// docs](self)); the default.
    Estimated,
    /// `Σ = diag(σ_j²)` with the given per-joint noise standard deviations (length `n`, positive).
    Known(Vec<Real>),
    /// `Σ = I`: the result is the ordinary least squares, with `C = σ² (FᵀF)⁻¹`.
    Unweighted,
}

/// Options of [`least_squares`], [`identify_two_step`] and [`identify_one_step`].
#[derive(Clone, Debug, PartialEq)]
pub struct LeastSquaresOptions {
    /// The weighting of eq. (18); default [`Weighting::Estimated`].
    pub weighting: Weighting,
    /// Largest condition number of the column-scaled stack (unweighted and weighted) before the
    /// stack counts as not exciting its parameters; default `1e8`. Must exceed 1.
    pub max_condition: Real,
    /// For [`Weighting::Estimated`]: how many times the `σ_j` are re-estimated from the residuals
    /// of the last WLS estimate and the WLS solved again (step 4 of the [module docs](self));
    /// default 1. 0 is Gautier's single weighting from the OLS residuals, whose `σ_j` of a quiet
    /// joint absorb the OLS error that the noisy joints cause (a factor 2 on 150 samples with
    /// noise levels 30 apart).
    pub refinements: usize,
}

impl Default for LeastSquaresOptions {
    fn default() -> Self {
        LeastSquaresOptions { weighting: Weighting::Estimated, max_condition: 1e8, refinements: 1 }
    }
}

/// Per-joint agreement of measured and predicted torques.
#[derive(Clone, Debug, PartialEq)]
pub struct Fit {
    /// Root mean square of `τ_measured − τ_predicted` per joint (N·m or N), length `n`.
    pub rms: Vec<Real>,
    /// Mean square of `τ_measured − τ_predicted` per joint ((N·m)² or N², the seed's Table I).
    pub mse: Vec<Real>,
    /// Number of samples `N` per joint.
    pub samples: usize,
}

/// The condition of a stacked regressor.
#[derive(Clone, Debug, PartialEq)]
pub struct Conditioning {
    /// `σ_max / σ_min` of the stack as given (∞ when rank-deficient).
    pub condition: Real,
    /// `σ_max / σ_min` of the stack with unit-norm columns (independent of the parameters' units).
    pub scaled_condition: Real,
    /// Singular values of the stack as given, in decreasing order, length `p`.
    pub singular_values: DVector<Real>,
}

/// The result of [`least_squares`].
#[derive(Clone, Debug, PartialEq)]
pub struct Estimate {
    /// The weighted estimate `β̂` of eq. (18), length `p`.
    pub parameters: DVector<Real>,
    /// Standard deviations `√C_ii`, length `p`.
    pub std: DVector<Real>,
    /// Relative standard deviations `100 √C_ii / |β̂_i|` (%; ∞ for `β̂_i = 0`), length `p`.
    pub relative_std: DVector<Real>,
    /// Covariance `C = σ_w² (F_wᵀ F_w)⁻¹`, `p × p`.
    pub covariance: DMatrix<Real>,
    /// The ordinary least-squares estimate (step 2 of the [module docs](self)), length `p`.
    pub ordinary: DVector<Real>,
    /// Per-joint noise standard deviations `σ_j = ‖ρ_j‖ / √(r_j − p)` from the residuals `ρ_j` of
    /// the final estimate, length `n`.
    pub noise_std: Vec<Real>,
    /// The `σ_j` the rows were divided by, length `n` (for [`Weighting::Estimated`] those of the
    /// previous estimate's residuals, floored at `ε max |b|` so that exact data stay finite; the
    /// given ones for [`Weighting::Known`]; ones for [`Weighting::Unweighted`]).
    pub weights_std: Vec<Real>,
    /// Residual variance `σ_w²` of the weighted problem.
    pub weighted_residual_variance: Real,
    /// Condition of the weighted stack `F_w`.
    pub conditioning: Conditioning,
    /// Fit of `F β̂` to `b` on the identification data.
    pub fit: Fit,
}

/// How the two variants of the seed estimate friction.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Method {
    /// Friction from constant-velocity runs, then the base parameters (eqs. (16)–(18)).
    TwoStep,
    /// Friction columns appended to the base regressor (eqs. (14), (15), (18)).
    OneStep,
}

/// The result of [`identify_two_step`] or [`identify_one_step`].
#[derive(Clone, Debug, PartialEq)]
pub struct Identification {
    /// Which variant produced it.
    pub method: Method,
    /// The least-squares result. Its first `base_parameters` entries are the base parameters
    /// `β_b`; for [`Method::OneStep`] they are followed by `d_v` (joints 0..n) and `μ_c`.
    pub estimate: Estimate,
    /// Number of base parameters `p` (columns of `Φ_b`).
    pub base_parameters: usize,
    /// Friction per joint: as given for [`Method::TwoStep`], estimated for [`Method::OneStep`].
    pub friction: Vec<FrictionParameters>,
}

impl Identification {
    /// The base-parameter estimate `β̂_b`, length `p`.
    pub fn base(&self) -> DVector<Real> {
        self.estimate.parameters.rows(0, self.base_parameters).into_owned()
    }

    /// The standard deviations of [`base`](Self::base), length `p`. For [`Method::TwoStep`] they do
    /// not include the uncertainty of the friction subtracted in eq. (16).
    pub fn base_std(&self) -> DVector<Real> {
        self.estimate.std.rows(0, self.base_parameters).into_owned()
    }
}

/// Why an estimate could not be made.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum EstimateError {
    /// An input has the wrong length.
    ///
    /// Occurs for a torque vector whose length is not the regressor's number of rows, a velocity
    /// matrix that does not have one row per sample and one column per joint, or a friction or
    /// noise list that does not have one entry per joint.
    #[error("`{input}` has {got} {what}, expected {expected}")]
    Dimension {
        /// The input.
        input: &'static str,
        /// What is counted.
        what: &'static str,
        /// Expected count.
        expected: usize,
        /// Given count.
        got: usize,
    },
    /// No rows, no columns or no joints.
    #[error("the stack is empty: {0}")]
    Empty(&'static str),
    /// The number of rows is not a multiple of the number of joints (rows are sample-major).
    #[error("the stack has {rows} rows, not a multiple of its {joints} joints (one row per joint and sample)")]
    RowsNotMultiple {
        /// Rows of the stack.
        rows: usize,
        /// Number of joints.
        joints: usize,
    },
    /// A value is NaN or infinite.
    #[error(
        "`{input}` is not finite at sample {sample}, joint {joint}{}",
        column.map(|c| format!(", column {c}")).unwrap_or_default()
    )]
    NonFinite {
        /// The input.
        input: &'static str,
        /// Sample index (row / n).
        sample: usize,
        /// Joint index (row mod n).
        joint: usize,
        /// Column, for a matrix.
        column: Option<usize>,
    },
    /// An option is out of range.
    #[error("least-squares option `{option}`: {problem}")]
    InvalidOption {
        /// The option.
        option: &'static str,
        /// What is wrong.
        problem: &'static str,
    },
    /// Too few rows for the number of parameters (no residual left to estimate the noise).
    #[error(
        "{} {rows} rows for {parameters} parameters; record a longer log (more samples than parameters)",
        joint.map(|j| format!("joint {j} has")).unwrap_or_else(|| "each joint has".to_string())
    )]
    TooFewRows {
        /// The joint, or `None` when every joint has too few (all have one row per sample).
        joint: Option<usize>,
        /// Rows available.
        rows: usize,
        /// Parameters (columns).
        parameters: usize,
    },
    /// The stack is rank-deficient or too badly conditioned: the data do not determine the
    /// parameters of `columns` (0-based column indices).
    ///
    /// Occurs when the trajectory does not excite those parameters (a zero column, or columns that
    /// are linear combinations of others, e.g. a regressor of standard rather than base
    /// parameters); use the base parameters, or an exciting trajectory.
    #[error(
        "the data do not excite the parameters of columns {columns:?} (each a combination of the columns {involved:?}); \
         the column-scaled condition number is {scaled_condition:.3e} (limit {max_condition:.1e}): use base parameters \
         or a trajectory that excites them"
    )]
    NotExcited {
        /// One column per undetermined combination (removing them leaves a full-rank stack).
        columns: Vec<usize>,
        /// Every column taking part in an undetermined combination.
        involved: Vec<usize>,
        /// Condition number of the column-scaled stack.
        scaled_condition: Real,
        /// The limit ([`LeastSquaresOptions::max_condition`]).
        max_condition: Real,
    },
    /// The solution or its covariance overflowed.
    #[error("the least-squares solution is not finite; check the units and magnitudes of the regressor and torques")]
    NonFiniteSolution,
}

/// Weighted least-squares estimate of `β` in `b = F β` (seed 002, eq. (18); the steps are in the
/// [module docs](self)).
///
/// Arguments: `regressor` `F`, `N n × p`, sample-major (row `k n + j` is joint `j` at sample
/// `k`); `torque` `b`, length `N n`; `joints` `n`; `options`.
///
/// # Errors
/// [`EstimateError::Empty`], [`EstimateError::RowsNotMultiple`], [`EstimateError::Dimension`],
/// [`EstimateError::NonFinite`] (naming the sample, joint and column),
/// [`EstimateError::InvalidOption`], [`EstimateError::TooFewRows`] when a joint has no more
/// samples than there are parameters, [`EstimateError::NotExcited`] naming the columns the data
/// leave undetermined, [`EstimateError::NonFiniteSolution`].
pub fn least_squares(
    regressor: &DMatrix<Real>,
    torque: &DVector<Real>,
    joints: usize,
    options: &LeastSquaresOptions,
) -> Result<Estimate, EstimateError> {
    let stack = Stack::new(regressor, None, joints)?;
    stack.check_torque("torque", torque)?;
    solve(&stack, torque, options)
}

/// Condition numbers of a stacked regressor (unweighted), e.g. to compare excitation
/// trajectories.
///
/// Arguments: `regressor`, `N n × p`, sample-major; `joints` `n`.
///
/// # Errors
/// As [`least_squares`] for the shape and values ([`EstimateError::NonFiniteSolution`] if the
/// factor overflows); a rank-deficient stack is not an error here (its condition numbers are ∞).
pub fn conditioning(regressor: &DMatrix<Real>, joints: usize) -> Result<Conditioning, EstimateError> {
    let stack = Stack::new(regressor, None, joints)?;
    let zeros = DVector::zeros(stack.rows);
    let tri = triangularize(&stack, &zeros, &vec![1.0; joints]);
    Ok(analyse(&tri)?.conditioning)
}

/// Fit of `F β` to measured torques `b` per joint (e.g. on a validation log, as the seed's Table
/// I uses another trajectory than the identification's).
///
/// Arguments: `regressor` `F`, `N n × p`, sample-major; `torque` `b`, length `N n`; `joints` `n`;
/// `parameters` `β`, length `p`.
///
/// # Errors
/// As [`least_squares`] for the shapes and values; [`EstimateError::Dimension`] for `parameters`.
pub fn fit(
    regressor: &DMatrix<Real>,
    torque: &DVector<Real>,
    joints: usize,
    parameters: &DVector<Real>,
) -> Result<Fit, EstimateError> {
    let stack = Stack::new(regressor, None, joints)?;
    stack.check_torque("torque", torque)?;
    if parameters.len() != stack.cols {
        return Err(EstimateError::Dimension {
            input: "parameters",
            what: "entries",
            expected: stack.cols,
            got: parameters.len(),
        });
    }
    if let Some(c) = parameters.iter().position(|v| !v.is_finite()) {
        return Err(EstimateError::NonFinite { input: "parameters", sample: 0, joint: 0, column: Some(c) });
    }
    let rss = stack.joint_rss(torque, parameters, None);
    Ok(stack.fit(&rss))
}

/// The stacked friction regressor of eq. (15): row `k n + j` holds `q̇_j(t_k)` in column `j` and
/// `sgn q̇_j(t_k)` in column `n + j` (`sgn 0 = 0`).
///
/// Arguments: `qd`, `N × n` (one row per sample). Returns `N n × 2n`.
pub fn friction_regressor(qd: &DMatrix<Real>) -> DMatrix<Real> {
    let (samples, n) = qd.shape();
    let mut out = DMatrix::zeros(samples * n, 2 * n);
    for k in 0..samples {
        for j in 0..n {
            out[(k * n + j, j)] = qd[(k, j)];
            out[(k * n + j, n + j)] = sign(qd[(k, j)]);
        }
    }
    out
}

/// The friction-corrected torques of eq. (16), `τ_m,f = τ_m − Φ_f(q̇) (d_v, μ_c)`.
///
/// Arguments: `torque` `τ_m`, length `N n`, sample-major; `qd`, `N × n`; `friction`, length `n`.
///
/// # Errors
/// [`EstimateError::Dimension`] for mismatched lengths; [`EstimateError::NonFinite`] for a
/// non-finite torque, velocity or friction parameter.
pub fn friction_corrected_torque(
    torque: &DVector<Real>,
    qd: &DMatrix<Real>,
    friction: &[FrictionParameters],
) -> Result<DVector<Real>, EstimateError> {
    let (samples, n) = qd.shape();
    check_velocities(qd, torque.len(), n)?;
    check_friction(friction, n)?;
    if let Some(r) = torque.iter().position(|v| !v.is_finite()) {
        return Err(EstimateError::NonFinite { input: "torque", sample: r / n, joint: r % n, column: None });
    }
    let mut out = torque.clone();
    for k in 0..samples {
        for j in 0..n {
            out[k * n + j] -= friction[j].torque(qd[(k, j)]);
        }
    }
    Ok(out)
}

/// The seed's sequential identification: friction known from step 1 ([`super::friction`]),
/// subtracted from the torques (eq. (16)), then the base parameters by [`least_squares`] on eq.
/// (17) `τ_m,f = Φ_b β_b`.
///
/// Arguments: `regressor` `Φ_b` stacked, `N n × p`, sample-major; `torque` `τ_m`, length `N n`;
/// `qd` the velocities at the samples, `N × n`; `friction` per joint, length `n`; `options`.
/// The fit in the result is that of the whole model `Φ_b β̂_b + Φ_f (d_v, μ_c)` to `τ_m`.
///
/// # Errors
/// As [`least_squares`] and [`friction_corrected_torque`].
pub fn identify_two_step(
    regressor: &DMatrix<Real>,
    torque: &DVector<Real>,
    qd: &DMatrix<Real>,
    friction: &[FrictionParameters],
    options: &LeastSquaresOptions,
) -> Result<Identification, EstimateError> {
    let stack = Stack::new(regressor, None, qd.ncols())?;
    stack.check_torque("torque", torque)?;
    let corrected = friction_corrected_torque(torque, qd, friction)?;
    let estimate = solve(&stack, &corrected, options)?;
    Ok(Identification { method: Method::TwoStep, estimate, base_parameters: stack.cols, friction: friction.to_vec() })
}

/// The seed's combined identification (`β̂_I`): the columns of eq. (15) appended to `Φ_b`
/// (eq. (14)) and `(β_b, d_v, μ_c)` estimated together by [`least_squares`].
///
/// Arguments: `regressor` `Φ_b` stacked, `N n × p`, sample-major; `torque` `τ_m`, length `N n`;
/// `qd` the velocities at the samples, `N × n`; `options`. The estimate has `p + 2n` entries; the
/// friction is also returned per joint with its standard deviations.
///
/// # Errors
/// As [`least_squares`]; the columns of [`EstimateError::NotExcited`] count the friction columns
/// after the `p` base ones (`p + j` for `d_v` of joint `j`, `p + n + j` for `μ_c`).
pub fn identify_one_step(
    regressor: &DMatrix<Real>,
    torque: &DVector<Real>,
    qd: &DMatrix<Real>,
    options: &LeastSquaresOptions,
) -> Result<Identification, EstimateError> {
    let n = qd.ncols();
    let stack = Stack::new(regressor, Some(qd), n)?;
    stack.check_torque("torque", torque)?;
    let estimate = solve(&stack, torque, options)?;
    let p = regressor.ncols();
    let friction = (0..n)
        .map(|j| FrictionParameters {
            viscous: estimate.parameters[p + j],
            coulomb: estimate.parameters[p + n + j],
            viscous_std: estimate.std[p + j],
            coulomb_std: estimate.std[p + n + j],
        })
        .collect();
    Ok(Identification { method: Method::OneStep, estimate, base_parameters: p, friction })
}

fn check_velocities(qd: &DMatrix<Real>, rows: usize, n: usize) -> Result<(), EstimateError> {
    if n == 0 {
        return Err(EstimateError::Empty("the velocities have no joints"));
    }
    if qd.nrows() * n != rows {
        return Err(EstimateError::Dimension {
            input: "qd",
            what: "rows (samples)",
            expected: rows / n,
            got: qd.nrows(),
        });
    }
    for j in 0..n {
        if let Some(k) = qd.column(j).iter().position(|v| !v.is_finite()) {
            return Err(EstimateError::NonFinite { input: "qd", sample: k, joint: j, column: None });
        }
    }
    Ok(())
}

fn check_friction(friction: &[FrictionParameters], n: usize) -> Result<(), EstimateError> {
    if friction.len() != n {
        return Err(EstimateError::Dimension { input: "friction", what: "joints", expected: n, got: friction.len() });
    }
    if let Some(j) = friction.iter().position(|f| !(f.viscous.is_finite() && f.coulomb.is_finite())) {
        return Err(EstimateError::NonFinite { input: "friction", sample: 0, joint: j, column: None });
    }
    Ok(())
}

/// A checked stack: `w` (`N n × p`), optionally followed by the `2n` friction columns of eq.
/// (15) computed from `qd` on the fly.
struct Stack<'a> {
    w: &'a DMatrix<Real>,
    qd: Option<&'a DMatrix<Real>>,
    joints: usize,
    rows: usize,
    cols: usize,
}

impl<'a> Stack<'a> {
    fn new(w: &'a DMatrix<Real>, qd: Option<&'a DMatrix<Real>>, joints: usize) -> Result<Self, EstimateError> {
        if joints == 0 {
            return Err(EstimateError::Empty("no joints"));
        }
        let rows = w.nrows();
        if rows == 0 {
            return Err(EstimateError::Empty("the regressor has no rows"));
        }
        if w.ncols() == 0 && qd.is_none() {
            return Err(EstimateError::Empty("the regressor has no columns (no parameters)"));
        }
        if !rows.is_multiple_of(joints) {
            return Err(EstimateError::RowsNotMultiple { rows, joints });
        }
        for c in 0..w.ncols() {
            if let Some(r) = w.column(c).iter().position(|v| !v.is_finite()) {
                return Err(EstimateError::NonFinite {
                    input: "regressor",
                    sample: r / joints,
                    joint: r % joints,
                    column: Some(c),
                });
            }
        }
        if let Some(qd) = qd {
            check_velocities(qd, rows, joints)?;
        }
        let cols = w.ncols() + if qd.is_some() { 2 * joints } else { 0 };
        Ok(Stack { w, qd, joints, rows, cols })
    }

    fn check_torque(&self, input: &'static str, torque: &DVector<Real>) -> Result<(), EstimateError> {
        if torque.len() != self.rows {
            return Err(EstimateError::Dimension { input, what: "entries", expected: self.rows, got: torque.len() });
        }
        if let Some(r) = torque.iter().position(|v| !v.is_finite()) {
            return Err(EstimateError::NonFinite {
                input,
                sample: r / self.joints,
                joint: r % self.joints,
                column: None,
            });
        }
        Ok(())
    }

    /// Row `r` of the stack into `out` (length `cols`), multiplied by `scale`.
    fn row(&self, r: usize, scale: Real, out: &mut [Real]) {
        let p = self.w.ncols();
        for c in 0..p {
            out[c] = scale * self.w[(r, c)];
        }
        if let Some(qd) = self.qd {
            let (n, k, j) = (self.joints, r / self.joints, r % self.joints);
            out[p..].fill(0.0);
            out[p + j] = scale * qd[(k, j)];
            out[p + n + j] = scale * sign(qd[(k, j)]);
        }
    }

    /// Per-joint residual sums of squares of `b − F x`, the rows of joint `j` divided by
    /// `sigma[j]` when `sigma` is given.
    fn joint_rss(&self, b: &DVector<Real>, x: &DVector<Real>, sigma: Option<&[Real]>) -> Vec<Real> {
        let mut rss = vec![0.0; self.joints];
        let mut row = vec![0.0; self.cols];
        for r in 0..self.rows {
            self.row(r, 1.0, &mut row);
            let j = r % self.joints;
            let predicted: Real = row.iter().zip(x.iter()).map(|(a, b)| a * b).sum();
            let e = (b[r] - predicted) / sigma.map_or(1.0, |s| s[j]);
            rss[j] += e * e;
        }
        rss
    }

    fn fit(&self, rss: &[Real]) -> Fit {
        let samples = self.rows / self.joints;
        let mse: Vec<Real> = rss.iter().map(|s| s / samples as Real).collect();
        Fit { rms: mse.iter().map(|m| m.sqrt()).collect(), mse, samples }
    }
}

/// The triangular factor of a (row-weighted) stack: `F_w = Q R`, `z = Qᵀ b_w` (first `p` rows).
struct Triangular {
    /// `R`, `p × p` upper triangular (zero rows appended when the stack has fewer than `p` rows).
    r: DMatrix<Real>,
    /// `Qᵀ b_w`, length `p`.
    z: DVector<Real>,
}

/// Householder QR of the stack with the rows of joint `j` divided by `sigma[j]`, block by block:
/// each block of rows is stacked under the current `R` and reduced again (the result is the `R`
/// of the whole stack, up to the signs of its rows).
fn triangularize(stack: &Stack<'_>, b: &DVector<Real>, sigma: &[Real]) -> Triangular {
    let p = stack.cols;
    let block = (8 * p).max(256);
    let mut r = DMatrix::<Real>::zeros(0, p);
    let mut z = DVector::<Real>::zeros(0);
    let mut row = vec![0.0; p];
    let mut start = 0;
    while start < stack.rows {
        let end = (start + block).min(stack.rows);
        let top = r.nrows();
        let mut m = DMatrix::<Real>::zeros(top + end - start, p);
        let mut rhs = DVector::<Real>::zeros(top + end - start);
        m.rows_mut(0, top).copy_from(&r);
        rhs.rows_mut(0, top).copy_from(&z);
        for (i, rr) in (start..end).enumerate() {
            let s = 1.0 / sigma[rr % stack.joints];
            stack.row(rr, s, &mut row);
            for c in 0..p {
                m[(top + i, c)] = row[c];
            }
            rhs[top + i] = s * b[rr];
        }
        let qr = QR::new(m);
        qr.q_tr_mul(&mut rhs);
        r = qr.r();
        let k = r.nrows();
        z = rhs.rows(0, k).into_owned();
        start = end;
    }
    if r.nrows() < p {
        let k = r.nrows();
        let mut padded = DMatrix::zeros(p, p);
        padded.rows_mut(0, k).copy_from(&r);
        let mut zp = DVector::zeros(p);
        zp.rows_mut(0, k).copy_from(&z);
        r = padded;
        z = zp;
    }
    Triangular { r, z }
}

/// The column-scaled factor and the condition numbers of a stack.
struct Analysis {
    /// `R D⁻¹` with `D` the column norms (a zero column keeps scale 1).
    r_scaled: DMatrix<Real>,
    /// The column norms `D`.
    scale: DVector<Real>,
    conditioning: Conditioning,
    /// SVD of `r_scaled` (singular values decreasing, `Vᵀ` computed).
    svd: SVD<Real, nalgebra::Dyn, nalgebra::Dyn>,
}

fn ratio(a: Real, b: Real) -> Real {
    if b > 0.0 { a / b } else { Real::INFINITY }
}

/// SVD with an iteration limit (a stack whose factor overflowed does not converge).
fn svd(m: DMatrix<Real>, compute_v: bool) -> Result<SVD<Real, nalgebra::Dyn, nalgebra::Dyn>, EstimateError> {
    if m.iter().any(|v| !v.is_finite()) {
        return Err(EstimateError::NonFiniteSolution);
    }
    SVD::try_new(m, false, compute_v, Real::EPSILON, SVD_ITERATIONS).ok_or(EstimateError::NonFiniteSolution)
}

/// Iteration limit of [`svd`] (nalgebra's implicit-shift SVD takes a few per singular value).
const SVD_ITERATIONS: usize = 10_000;

fn analyse(tri: &Triangular) -> Result<Analysis, EstimateError> {
    let p = tri.r.ncols();
    let scale = DVector::from_fn(p, |c, _| {
        let s = tri.r.column(c).norm();
        if s > 0.0 { s } else { 1.0 }
    });
    let r_scaled = DMatrix::from_fn(p, p, |i, c| tri.r[(i, c)] / scale[c]);
    let raw = svd(tri.r.clone(), false)?.singular_values;
    let svd = svd(r_scaled.clone(), true)?;
    let s = &svd.singular_values;
    let conditioning = Conditioning {
        condition: ratio(raw[0], raw[p - 1]),
        scaled_condition: ratio(s[0], s[p - 1]),
        singular_values: raw,
    };
    Ok(Analysis { r_scaled, scale, conditioning, svd })
}

/// [`EstimateError::NotExcited`] when the scaled condition number exceeds `max_condition`.
fn check_excitation(a: &Analysis, max_condition: Real) -> Result<(), EstimateError> {
    let s = &a.svd.singular_values;
    let p = s.len();
    let limit = s[0] / max_condition;
    if s[0] > 0.0 && s[p - 1] > limit {
        return Ok(());
    }
    // Basis of the (numerical) null space: the right singular vectors of the small values.
    let Some(v_t) = a.svd.v_t.as_ref() else { return Err(EstimateError::NonFiniteSolution) };
    let free: Vec<usize> = (0..p).filter(|&i| s[i] <= limit || s[0] == 0.0).collect();
    let basis = DMatrix::from_fn(free.len(), p, |i, c| v_t[(free[i], c)]);
    let involved: Vec<usize> = (0..p).filter(|&c| (0..free.len()).any(|i| basis[(i, c)].abs() >= INVOLVED)).collect();
    // One column per free combination: the ones closest to the span of the columns before them,
    // i.e. the smallest diagonal entries of the unpivoted factor (Gautier's numeric QR rule).
    let mut order: Vec<usize> = (0..p).collect();
    order.sort_by(|&a_, &b_| a.r_scaled[(a_, a_)].abs().total_cmp(&a.r_scaled[(b_, b_)].abs()).then(b_.cmp(&a_)));
    let mut columns: Vec<usize> = order.into_iter().take(free.len()).collect();
    columns.sort_unstable();
    Err(EstimateError::NotExcited {
        columns,
        involved,
        scaled_condition: a.conditioning.scaled_condition,
        max_condition,
    })
}

/// A column takes part in an undetermined combination when its component in the null-space basis
/// reaches this magnitude.
const INVOLVED: Real = 0.01;

/// `β̂` and `(F_wᵀ F_w)⁻¹` from the factor of a full-rank stack.
fn solve_triangular(tri: &Triangular, a: &Analysis) -> Result<(DVector<Real>, DMatrix<Real>), EstimateError> {
    let p = tri.r.ncols();
    let x_scaled = a.r_scaled.solve_upper_triangular(&tri.z).ok_or(EstimateError::NonFiniteSolution)?;
    let r_inv = a.r_scaled.solve_upper_triangular(&DMatrix::identity(p, p)).ok_or(EstimateError::NonFiniteSolution)?;
    let inner = &r_inv * r_inv.transpose();
    let x = x_scaled.component_div(&a.scale);
    let inverse = DMatrix::from_fn(p, p, |i, c| inner[(i, c)] / (a.scale[i] * a.scale[c]));
    Ok((x, inverse))
}

fn solve(stack: &Stack<'_>, b: &DVector<Real>, options: &LeastSquaresOptions) -> Result<Estimate, EstimateError> {
    if !(options.max_condition.is_finite() && options.max_condition > 1.0) {
        return Err(EstimateError::InvalidOption { option: "max_condition", problem: "must be finite and above 1" });
    }
    let (n, p) = (stack.joints, stack.cols);
    if let Weighting::Known(sigma) = &options.weighting {
        if sigma.len() != n {
            return Err(EstimateError::Dimension { input: "weighting", what: "joints", expected: n, got: sigma.len() });
        }
        if sigma.iter().any(|s| !(s.is_finite() && *s > 0.0)) {
            return Err(EstimateError::InvalidOption {
                option: "weighting",
                problem: "every known noise standard deviation must be positive and finite",
            });
        }
    }
    let samples = stack.rows / n;
    if samples <= p {
        // Every joint has `samples` rows; the noise estimate needs more than `p` of them.
        return Err(EstimateError::TooFewRows { joint: None, rows: samples, parameters: p });
    }

    // Steps 1–2: excitation check and OLS.
    let ones = vec![1.0; n];
    let tri = triangularize(stack, b, &ones);
    let analysis = analyse(&tri)?;
    check_excitation(&analysis, options.max_condition)?;
    let (ordinary, ols_inverse) = solve_triangular(&tri, &analysis)?;

    // Steps 3–4: per-joint noise from the residuals, WLS; refined for `Weighting::Estimated`.
    let noise = |x: &DVector<Real>| -> Vec<Real> {
        stack.joint_rss(b, x, None).iter().map(|s| (s / (samples - p) as Real).sqrt()).collect()
    };
    let b_max = b.amax();
    let floor = Real::EPSILON * if b_max > 0.0 { b_max } else { 1.0 };
    let weighted = |sigma: &[Real]| -> Result<(Analysis, DVector<Real>, DMatrix<Real>), EstimateError> {
        let tri = triangularize(stack, b, sigma);
        let analysis = analyse(&tri)?;
        check_excitation(&analysis, options.max_condition)?;
        let (x, inverse) = solve_triangular(&tri, &analysis)?;
        Ok((analysis, x, inverse))
    };
    let (weights_std, analysis, x, inverse) = match &options.weighting {
        Weighting::Unweighted => (ones, analysis, ordinary.clone(), ols_inverse),
        Weighting::Known(sigma) => {
            let (analysis, x, inverse) = weighted(sigma)?;
            (sigma.clone(), analysis, x, inverse)
        }
        Weighting::Estimated => {
            let mut sigma: Vec<Real> = noise(&ordinary).iter().map(|s| s.max(floor)).collect();
            let (mut analysis, mut x, mut inverse) = weighted(&sigma)?;
            for _ in 0..options.refinements {
                sigma = noise(&x).iter().map(|s| s.max(floor)).collect();
                (analysis, x, inverse) = weighted(&sigma)?;
            }
            (sigma, analysis, x, inverse)
        }
    };
    let noise_std = noise(&x);

    // Step 5: covariance in the weighted problem.
    let weighted_rss: Real = stack.joint_rss(b, &x, Some(&weights_std)).iter().sum();
    let weighted_residual_variance = weighted_rss / (stack.rows - p) as Real;
    let covariance = inverse * weighted_residual_variance;
    let std = DVector::from_fn(p, |i, _| covariance[(i, i)].max(0.0).sqrt());
    let relative_std = DVector::from_fn(p, |i, _| 100.0 * ratio(std[i], x[i].abs()));

    // Step 6: fit.
    let fit = stack.fit(&stack.joint_rss(b, &x, None));

    if x.iter().chain(covariance.iter()).chain(ordinary.iter()).any(|v| !v.is_finite()) {
        return Err(EstimateError::NonFiniteSolution);
    }
    Ok(Estimate {
        parameters: x,
        std,
        relative_std,
        covariance,
        ordinary,
        noise_std,
        weights_std,
        weighted_residual_variance,
        conditioning: analysis.conditioning,
        fit,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn blocked_factor_matches_one_qr() {
        // More rows than one block, so the blocks are merged.
        let (samples, n, p) = (400, 2, 5);
        let w = DMatrix::from_fn(samples * n, p, |r, c| ((r * 13 + c * 7) as Real * 0.173).sin() + 0.1 * c as Real);
        let b = DVector::from_fn(samples * n, |r, _| (r as Real * 0.05).cos());
        let stack = Stack::new(&w, None, n).unwrap();
        let tri = triangularize(&stack, &b, &[1.0, 1.0]);
        // RᵀR = WᵀW and Rᵀz = Wᵀb determine the factor up to row signs.
        let gram = w.transpose() * &w;
        assert!((tri.r.transpose() * &tri.r - &gram).amax() < 1e-9 * gram.amax());
        let wb = w.transpose() * &b;
        assert!((tri.r.transpose() * &tri.z - &wb).amax() < 1e-9 * wb.amax());
        for i in 0..p {
            for c in 0..i {
                assert_eq!(tri.r[(i, c)], 0.0);
            }
        }
    }

    #[test]
    fn friction_columns_are_appended_on_the_fly() {
        let qd = DMatrix::from_row_slice(2, 2, &[0.5, -1.0, 0.0, 2.0]);
        let w = DMatrix::from_element(4, 1, 3.0);
        let stack = Stack::new(&w, Some(&qd), 2).unwrap();
        let full = friction_regressor(&qd);
        let mut row = vec![0.0; 5];
        for r in 0..4 {
            stack.row(r, 2.0, &mut row);
            assert_eq!(row[0], 6.0);
            for c in 0..4 {
                assert_eq!(row[1 + c], 2.0 * full[(r, c)]);
            }
        }
        assert_eq!(full[(2, 2)], 0.0, "sgn(0) = 0");
    }
}
