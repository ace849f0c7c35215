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

mod error;
mod solver;
mod stack;
#[cfg(test)]
mod tests;
mod types;
mod variants;
mod wls;

pub use error::EstimateError;
pub use types::{Conditioning, Estimate, Fit, Identification, LeastSquaresOptions, Method, Weighting};
pub use variants::{friction_corrected_torque, friction_regressor, identify_one_step, identify_two_step};
pub use wls::{conditioning, fit, least_squares};
