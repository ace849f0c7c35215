//! The options and results of the estimators.

use nalgebra::{DMatrix, DVector};

use crate::ident::friction::FrictionParameters;
use crate::spatial::Real;

/// How the rows are weighted in eq. (18).
#[derive(Clone, Debug, PartialEq)]
pub enum Weighting {
    /// `Σ = diag(σ_j²)` with `σ_j` estimated from the OLS residuals (steps 2–4 of the [module
    /// docs](super)); the default.
    Estimated,
    /// `Σ = diag(σ_j²)` with the given per-joint noise standard deviations (length `n`, positive).
    Known(Vec<Real>),
    /// `Σ = I`: the result is the ordinary least squares, with `C = σ² (FᵀF)⁻¹`.
    Unweighted,
}

/// Options of [`least_squares`], [`identify_two_step`] and [`identify_one_step`].
///
/// [`least_squares`]: super::least_squares
/// [`identify_two_step`]: super::identify_two_step
/// [`identify_one_step`]: super::identify_one_step
#[derive(Clone, Debug, PartialEq)]
pub struct LeastSquaresOptions {
    /// The weighting of eq. (18); default [`Weighting::Estimated`].
    pub weighting: Weighting,
    /// Largest condition number of the column-scaled stack (unweighted and weighted) before the
    /// stack counts as not exciting its parameters; default `1e8`. Must exceed 1.
    pub max_condition: Real,
    /// For [`Weighting::Estimated`]: how many times the `σ_j` are re-estimated from the residuals
    /// of the last WLS estimate and the WLS solved again (step 4 of the [module docs](super));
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
///
/// [`least_squares`]: super::least_squares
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
    /// The ordinary least-squares estimate (step 2 of the [module docs](super)), length `p`.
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
///
/// [`identify_two_step`]: super::identify_two_step
/// [`identify_one_step`]: super::identify_one_step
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
