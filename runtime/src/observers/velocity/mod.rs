//! The reduced-order velocity observer, and a numerical-differentiation baseline.
//!
//! Source: A. Cristofaro, A. De Luca, "Reduced-order observer design for robot manipulators",
//! IEEE Control Systems Letters, vol. 7, 2023 (online Nov. 2022); seed `000`, slides "Reduced-order
//! velocity observer for rigid robots" and "Use of position-based residual for collisions" (KUKA
//! LWR4: the momentum residual fed with this observer's velocity isolates six link collisions
//! correctly, the one fed with numerically differentiated encoder positions makes two false
//! isolations).
//!
//! # The observer
//!
//! Only the positions `q` (length `n`) and the motor torques `τ` (length `n`, N·m or N) are
//! measured. With the model `M(q) q̈ + S(q, q̇) q̇ + g(q) + f(q, q̇) = τ` (`S` in Christoffel form,
//! `f` the joint friction, here [`Friction`](super::Friction) per joint) the observer is
//!
//! `M(q) ż = τ − S(q, q̂̇) q̂̇ − g(q) − f(q, q̂̇) − k₀ M(q) q̂̇`, `q̂̇ = z + k₀ q`,
//!
//! with one scalar gain `k₀ > 0` (1/s) and state `z` (length `n`, rad/s). Its error `ε = q̇ − q̂̇`
//! obeys `M ε̇ = −2 S(q, q̇) ε + S(q, ε) ε − (f(q̇) − f(q̂̇)) − k₀ M ε (+ τ_ext)`.
//!
//! # Gain rule (Theorem 1 of the paper, as stated in seed 000)
//!
//! *Assume that `‖q̇‖ ≤ v_max` is known. Then, for any fixed `η > 0`, by choosing*
//!
//! `k₀ ≥ (c₀ v_max + η) / λ_min(M(q))`
//!
//! *we obtain local exponential stability of the observation error `ε = q̇ − q̂̇` with a region of
//! attraction `E(η)`.*
//!
//! The seed does not define `c₀`; we take the standard bound of the Christoffel-form Coriolis
//! factor, `‖S(q, x) y‖ ≤ c₀ ‖x‖ ‖y‖` for all `q`, `x`, `y`, under which the theorem follows from
//! `V = ½ εᵀ M ε`: `V̇ = −εᵀ S(q, q̇) ε + εᵀ S(q, ε) ε − εᵀ (f(q̇) − f(q̂̇)) − k₀ εᵀ M ε
//! ≤ −(η − c₀ ‖ε‖) ‖ε‖²` (friction nondecreasing per joint only helps). `λ_min(M(q))` is read as
//! its infimum over the workspace. Hence (our derivation, not a quote) the sublevel set
//! `V < ½ λ_min (η / c₀)²`, inside the ball `‖ε‖ < η / c₀` where `V̇ < 0`, is a region of
//! attraction; it contains every initial error with
//! `‖ε(0)‖ < √(λ_min / λ_max) · η / c₀` ([`ModelBounds::attraction_radius`]). Units: `c₀` and
//! `λ` in kg·m² (rotational joints), `v_max` in rad/s, `η` in kg·m²/s.
//!
//! [`ModelBounds::sample`] estimates `λ_min`, `λ_max` and `c₀` from random configurations drawn with
//! [`random_state`](crate::sample_models::random_state); [`theorem1_gain`] returns the minimum `k₀`. Sampling finds the extrema of the
//! sampled set only (an optimistic `λ_min`, an optimistic `c₀`): add a safety factor.
//!
//! # Discretization (sample time `T`)
//!
//! In the estimate `x = q̂̇` the observer reads `ẋ = −k₀ x + k₀ q̇ + a`, with the model acceleration
//! `a = M⁻¹ (τ − S(q, x) x − g − f(x))`: the stiff part is exactly `−k₀ I` (the mass matrix cancels),
//! so it is integrated exactly (exponential integration) and the scheme is stable for every
//! `k₀ T`, however large the gain Theorem 1 asks for. Between samples the torque of sample `k − 1`
//! is held (zero-order hold, as in [`crate::sim`] and the momentum residual) and `q` is
//! interpolated ([`PositionInterpolation`]): on `s ∈ [0, T]` after sample `k − 1`,
//! `q̇(s) = v̄ + D (s − T/2)` with `v̄ = (q_k − q_{k−1}) / T` and `D = (q_k − 2 q_{k−1} + q_{k−2}) / T²`
//! (quadratic) or `D = 0` (linear). With `α = e^{−k₀ h}` over a (sub)step `h` starting at `s_a`,
//! the measured part integrates exactly to `d = (1 − α) q̇(s_a) + k₀ h w₁ D`, and
//!
//! * [`Integration::ExponentialEuler`] (`a` frozen at the start):
//!   `x_{j+1} = α x_j + d + (1 − α)/k₀ · a_j`;
//! * [`Integration::ExponentialHeun`] (`a` linear between the start and a predicted end value,
//!   second order): `x_{j+1} = α x_j + d + w₀ a_j + w₁ a(x^pred_{j+1})`, with
//!   `w₀ = ∫₀ʰ e^{−k₀(h−σ)} (1 − σ/h) dσ = [1 − α (1 + k₀ h)] / (k₀² h)`, `w₁ = (1 − α)/k₀ − w₀`.
//!
//! The equation in `z` is the same one (`z = x − k₀ q`, [`VelocityObserver::z_into`]); we keep `x`
//! as the state to avoid the cancellation in `z + k₀ q` at large gains. Only the Coriolis and friction
//! terms are explicit; their rate `‖M⁻¹ (2 S(q, q̂̇) + F_v)‖` must stay below about `1/h`:
//! [`VelocityObserverConfig::substeps`] splits the sample interval for fast motions of light links.
//!
//! `M ż = rhs` is solved with a Cholesky factorization written in place into preallocated buffers:
//! a step allocates nothing. A non-finite input or model value, or a mass matrix that is not
//! positive definite, is reported as an [`ObserverError`] and leaves the state unchanged.
//!
//! # Layout
//!
//! * `observer.rs` — [`VelocityObserver`] and its configuration;
//! * `differentiator.rs` — [`NumericalDifferentiator`], the baseline;
//! * `gain.rs` — Theorem 1: [`ModelBounds`] and [`theorem1_gain`].
//!
//! Both estimators implement [`VelocityEstimator`].
//!
//! # What the residual sees
//!
//! Fed with `q̂̇`, the momentum residual ([`super::momentum`]) estimates
//! `k₀ M ε + (S(q, ε) + Sᵀ(q, ε)) q̂̇`, and `y = M ε` obeys
//! `ẏ = τ_ext − k₀ y + (Sᵀ(q, q̇) − S(q, q̇)) ε + S(q, ε) ε − (f(q̇) − f(q̂̇))`: to first order `r` is
//! `τ_ext` through `K k₀ / ((s + K)(s + k₀))`, so the one-to-one/ancestor structure used for
//! isolation is kept up to the coupling terms, small for `k₀ ≫ c₀ ‖q̇‖ / λ_min`.

mod differentiator;
mod gain;
mod observer;

pub use differentiator::NumericalDifferentiator;
pub use gain::{ModelBounds, theorem1_gain};
pub use observer::{Integration, PositionInterpolation, VelocityObserver, VelocityObserverConfig};

use nalgebra::DVector;

use super::ObserverError;
use crate::dynamics::Dynamics;
use crate::spatial::Real;

/// A joint-velocity estimator fed with measured positions and motor torques, one sample at a
/// time: the [`VelocityObserver`] and the [`NumericalDifferentiator`] baseline, so that a user
/// (or a test) can swap one for the other in front of a residual.
pub trait VelocityEstimator {
    /// Number of joints `n`.
    fn dof(&self) -> usize;

    /// One sample: measured positions `q` and motor torques `tau_m` (length `n`; the torque of
    /// sample `k` acts until sample `k + 1`). Returns the velocity estimate at this sample.
    ///
    /// # Errors
    /// A length mismatch, a non-finite input or model value; the state is then unchanged.
    fn step<D: Dynamics + ?Sized>(
        &mut self,
        dynamics: &mut D,
        q: &[Real],
        tau_m: &[Real],
    ) -> Result<&DVector<Real>, ObserverError>;

    /// The estimate of the last step (rad/s or m/s, length `n`).
    fn estimate(&self) -> &DVector<Real>;

    /// Restarts: the next step is taken as the first sample.
    fn reset(&mut self);
}
