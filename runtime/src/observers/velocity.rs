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
//! `f` the joint friction, here [`Friction`] per joint) the observer is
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
//! [`random_state`]; [`theorem1_gain`] returns the minimum `k₀`. Sampling finds the extrema of the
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
//! # What the residual sees
//!
//! Fed with `q̂̇`, the momentum residual ([`super::momentum`]) estimates
//! `k₀ M ε + (S(q, ε) + Sᵀ(q, ε)) q̂̇`, and `y = M ε` obeys
//! `ẏ = τ_ext − k₀ y + (Sᵀ(q, q̇) − S(q, q̇)) ε + S(q, ε) ε − (f(q̇) − f(q̂̇))`: to first order `r` is
//! `τ_ext` through `K k₀ / ((s + K)(s + k₀))`, so the one-to-one/ancestor structure used for
//! isolation is kept up to the coupling terms, small for `k₀ ≫ c₀ ‖q̇‖ / λ_min`.

use nalgebra::{DMatrix, DVector};

use super::{Friction, ObserverError, check_finite};
use crate::Robot;
use crate::algorithms::check_len;
use crate::dynamics::Dynamics;
use crate::spatial::Real;
use crate::{rng::SplitMix64, sample_models::random_state};

/// Time integration of the observer over one (sub)step (see the [module docs](self)).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Integration {
    /// Exact in the `−k₀` part, model acceleration frozen at the start: one model evaluation per
    /// (sub)step, first order.
    ExponentialEuler,
    /// Exact in the `−k₀` part, model acceleration interpolated between the start and a predicted
    /// end value: one more Coriolis evaluation per (sub)step, second order.
    ExponentialHeun,
}

/// How the measured positions are interpolated between samples (see the [module docs](self)).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PositionInterpolation {
    /// The line through `q_{k−1}`, `q_k`: `q̇ = v̄` on the interval. The estimate lags by about
    /// `T/2` when `k₀ T ≫ 1` (it tends to the backward difference).
    Linear,
    /// The parabola through `q_{k−2}`, `q_{k−1}`, `q_k` (the line on the first interval): second
    /// order at every gain (for `k₀ T ≫ 1` the estimate tends to the second-order backward
    /// difference `(3 q_k − 4 q_{k−1} + q_{k−2}) / 2T`).
    Quadratic,
}

/// Configuration of a [`VelocityObserver`].
#[derive(Clone, Debug, PartialEq)]
pub struct VelocityObserverConfig {
    /// Gain `k₀` (1/s); see [`theorem1_gain`].
    pub gain: Real,
    /// Sample time `T` (s).
    pub dt: Real,
    /// Integration scheme.
    pub integration: Integration,
    /// Interpolation of the positions between samples.
    pub interpolation: PositionInterpolation,
    /// Substeps per sample (≥ 1): positions interpolated, torque held.
    pub substeps: usize,
    /// Friction model per joint, `f(q, q̂̇)` evaluated at the estimate (length `n`). A smooth sign
    /// (`smoothing > 0`) avoids chattering of the Coulomb term around `q̂̇ = 0`.
    pub friction: Vec<Friction>,
    /// Whether each joint has a motor (input matrix `B = diag(actuated)`), length `n`.
    pub actuated: Vec<bool>,
}

impl VelocityObserverConfig {
    /// `n` joints, gain `k₀`, sample time `T`, exponential Heun, quadratic interpolation, one
    /// substep, no friction, all actuated.
    pub fn new(n: usize, gain: Real, dt: Real) -> Self {
        VelocityObserverConfig {
            gain,
            dt,
            integration: Integration::ExponentialHeun,
            interpolation: PositionInterpolation::Quadratic,
            substeps: 1,
            friction: vec![Friction::NONE; n],
            actuated: vec![true; n],
        }
    }

    /// As [`new`](Self::new), with the robot's friction coefficients (`smoothing` for the Coulomb
    /// term, 0 for the sign function) and actuation flags.
    pub fn from_robot(robot: &Robot, gain: Real, dt: Real, smoothing: Real) -> Self {
        let mut c = Self::new(robot.dof(), gain, dt);
        (c.friction, c.actuated) = Friction::of_robot(robot, smoothing);
        c
    }
}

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

/// Factor `a = L Lᵀ` in place (lower triangle of `a`; the strict upper triangle is left as it
/// was). `Err(j)` at the first pivot `j` that is not positive and finite.
fn cholesky_in_place(a: &mut DMatrix<Real>) -> Result<(), usize> {
    let n = a.nrows();
    for j in 0..n {
        let mut d = a[(j, j)];
        for k in 0..j {
            d -= a[(j, k)] * a[(j, k)];
        }
        if !(d > 0.0 && d.is_finite()) {
            return Err(j);
        }
        let d = d.sqrt();
        a[(j, j)] = d;
        for i in j + 1..n {
            let mut s = a[(i, j)];
            for k in 0..j {
                s -= a[(i, k)] * a[(j, k)];
            }
            a[(i, j)] = s / d;
        }
    }
    Ok(())
}

/// Solves `L Lᵀ x = b` in place, `L` the lower triangle of `l` from [`cholesky_in_place`].
fn cholesky_solve_in_place(l: &DMatrix<Real>, b: &mut DVector<Real>) {
    let n = l.nrows();
    for i in 0..n {
        let mut s = b[i];
        for k in 0..i {
            s -= l[(i, k)] * b[k];
        }
        b[i] = s / l[(i, i)];
    }
    for i in (0..n).rev() {
        let mut s = b[i];
        for k in i + 1..n {
            s -= l[(k, i)] * b[k];
        }
        b[i] = s / l[(i, i)];
    }
}

/// Model terms at one configuration: the Cholesky factor of `M(q)` and `g(q)`, plus scratch.
#[derive(Clone, Debug)]
struct Model {
    l: DMatrix<Real>,
    g: DVector<Real>,
    c: DVector<Real>,
}

impl Model {
    fn new(n: usize) -> Self {
        Model { l: DMatrix::zeros(n, n), g: DVector::zeros(n), c: DVector::zeros(n) }
    }

    /// Evaluates `M(q)` (factored) and `g(q)`.
    fn at<D: Dynamics + ?Sized>(&mut self, dynamics: &mut D, q: &[Real]) -> Result<(), ObserverError> {
        dynamics.mass_matrix(q, &mut self.l)?;
        check_finite("model M (q too large?)", self.l.as_slice())?;
        cholesky_in_place(&mut self.l)
            .map_err(|index| ObserverError::NonFinite { input: "model M (not positive definite)", index })?;
        dynamics.gravity(q, &mut self.g)?;
        check_finite("model g (q too large?)", self.g.as_slice())?;
        Ok(())
    }

    /// Model acceleration `a = M⁻¹ (τ − S(q, x) x − g − f(x))` into `out`, with `M`, `g` from the
    /// last [`at`](Self::at) at the same `q`.
    fn acceleration<D: Dynamics + ?Sized>(
        &mut self,
        dynamics: &mut D,
        q: &[Real],
        x: &DVector<Real>,
        tau: &DVector<Real>,
        friction: &[Friction],
        out: &mut DVector<Real>,
    ) -> Result<(), ObserverError> {
        dynamics.coriolis_vector(q, x.as_slice(), &mut self.c)?;
        check_finite("model S q̂̇ (estimate diverged?)", self.c.as_slice())?;
        for i in 0..out.len() {
            out[i] = tau[i] - self.c[i] - self.g[i] - friction[i].torque(x[i]);
        }
        cholesky_solve_in_place(&self.l, out);
        check_finite("model acceleration", out.as_slice())
    }
}

/// The reduced-order velocity observer (see the [module docs](self)).
#[derive(Clone, Debug)]
pub struct VelocityObserver {
    cfg: VelocityObserverConfig,
    // Per-substep weights: α = e^{−k₀h}, (1 − α), (1 − α)/k₀, w₀, w₁.
    alpha: Real,
    one_minus_alpha: Real,
    w_sum: Real,
    w0: Real,
    w1: Real,
    // Samples since the (re)start: 0, 1, or 2 (saturated).
    samples: u8,
    initial: DVector<Real>,
    // State after the last step: q̂̇_k, q_k, q_{k−1}, τ_k (masked), a_k = a(q_k, q̂̇_k, τ_k).
    x: DVector<Real>,
    q_prev: DVector<Real>,
    q_prev2: DVector<Real>,
    tau_prev: DVector<Real>,
    a_prev: DVector<Real>,
    // Scratch (no state).
    model: Model,
    tau: DVector<Real>,
    vbar: DVector<Real>,
    dd: DVector<Real>,
    qs: DVector<Real>,
    xs: DVector<Real>,
    xp: DVector<Real>,
    as_: DVector<Real>,
    ae: DVector<Real>,
}

impl VelocityObserver {
    /// An observer for `n = cfg.friction.len()` joints, starting from the estimate `q̂̇ = 0`.
    ///
    /// # Errors
    /// When the configuration's vectors differ in length, the gain or the sample time is not a
    /// positive finite number, or `substeps` is 0.
    pub fn new(cfg: VelocityObserverConfig) -> Result<Self, ObserverError> {
        let n = cfg.friction.len();
        check_len("actuated", cfg.actuated.len(), n)?;
        if !(cfg.gain.is_finite() && cfg.gain > 0.0) {
            return Err(ObserverError::NonFinite { input: "gain (must be > 0)", index: 0 });
        }
        if !(cfg.dt.is_finite() && cfg.dt > 0.0) {
            return Err(ObserverError::NonFinite { input: "dt (must be > 0)", index: 0 });
        }
        if cfg.substeps == 0 {
            return Err(ObserverError::NonFinite { input: "substeps (must be ≥ 1)", index: 0 });
        }
        let k = cfg.gain;
        let h = cfg.dt / cfg.substeps as Real;
        let kh = k * h;
        let one_minus_alpha = -(-kh).exp_m1();
        let alpha = 1.0 - one_minus_alpha;
        let w_sum = one_minus_alpha / k;
        // w₀ = ∫₀ʰ e^{−k(h−s)} (1 − s/h) ds = h [1 − e^{−kh}(1 + kh)] / (kh)²; series for small kh
        // (the closed form cancels).
        let w0 = if kh < 1e-3 {
            h * (0.5 - kh / 3.0 + kh * kh / 8.0 - kh * kh * kh / 30.0)
        } else {
            h * (one_minus_alpha - alpha * kh) / (kh * kh)
        };
        let w1 = w_sum - w0;
        let z = DVector::zeros(n);
        Ok(VelocityObserver {
            cfg,
            alpha,
            one_minus_alpha,
            w_sum,
            w0,
            w1,
            samples: 0,
            initial: z.clone(),
            x: z.clone(),
            q_prev: z.clone(),
            q_prev2: z.clone(),
            tau_prev: z.clone(),
            a_prev: z.clone(),
            model: Model::new(n),
            tau: z.clone(),
            vbar: z.clone(),
            dd: z.clone(),
            qs: z.clone(),
            xs: z.clone(),
            xp: z.clone(),
            as_: z.clone(),
            ae: z,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &VelocityObserverConfig {
        &self.cfg
    }

    /// Restarts the observer with the initial estimate `q̂̇(0) = qd0` (length `n`) at the next
    /// step ([`VelocityEstimator::reset`] restarts from the last such estimate, `0` by default).
    ///
    /// # Errors
    /// A length mismatch or a non-finite value; nothing is changed then.
    pub fn reset_to(&mut self, qd0: &[Real]) -> Result<(), ObserverError> {
        check_len("qd0", qd0.len(), self.dof())?;
        check_finite("qd0", qd0)?;
        self.initial.copy_from_slice(qd0);
        self.reset();
        Ok(())
    }

    /// The observer's state `z = q̂̇ − k₀ q` of the last step into `out` (length `n`).
    ///
    /// # Errors
    /// A length mismatch.
    pub fn z_into(&self, out: &mut [Real]) -> Result<(), ObserverError> {
        check_len("out", out.len(), self.dof())?;
        for (i, o) in out.iter_mut().enumerate() {
            *o = self.x[i] - self.cfg.gain * self.q_prev[i];
        }
        Ok(())
    }

    /// The model acceleration `M⁻¹ (τ − S(q, q̂̇) q̂̇ − g − f(q̂̇))` at the last sample (with its
    /// torque), length `n`.
    pub fn model_acceleration(&self) -> &DVector<Real> {
        &self.a_prev
    }
}

impl VelocityEstimator for VelocityObserver {
    fn dof(&self) -> usize {
        self.cfg.friction.len()
    }

    fn step<D: Dynamics + ?Sized>(
        &mut self,
        dynamics: &mut D,
        q: &[Real],
        tau_m: &[Real],
    ) -> Result<&DVector<Real>, ObserverError> {
        let n = self.dof();
        check_len("q", q.len(), n)?;
        check_len("tau_m", tau_m.len(), n)?;
        check_finite("q", q)?;
        check_finite("tau_m", tau_m)?;
        for ((t, &tm), &on) in self.tau.iter_mut().zip(tau_m).zip(&self.cfg.actuated) {
            *t = if on { tm } else { 0.0 };
        }
        let friction = self.cfg.friction.as_slice();
        if self.samples == 0 {
            self.model.at(dynamics, q)?;
            self.model.acceleration(dynamics, q, &self.initial, &self.tau, friction, &mut self.as_)?;
            // Commit.
            self.samples = 1;
            self.x.copy_from(&self.initial);
            self.q_prev.copy_from_slice(q);
            self.q_prev2.copy_from_slice(q);
            self.tau_prev.copy_from(&self.tau);
            self.a_prev.copy_from(&self.as_);
            return Ok(&self.x);
        }
        let (dt, k) = (self.cfg.dt, self.cfg.gain);
        let steps = self.cfg.substeps;
        let h = dt / steps as Real;
        let quadratic = self.samples >= 2 && self.cfg.interpolation == PositionInterpolation::Quadratic;
        // On the interval (s ∈ [0, T] from the last sample): q̇(s) = v̄ + D (s − T/2),
        // q(s) = q_{k−1} + v̄ s + D (s² − T s)/2, D = (q_k − 2 q_{k−1} + q_{k−2}) / T².
        for (i, &qi) in q.iter().enumerate() {
            self.vbar[i] = (qi - self.q_prev[i]) / dt;
            self.dd[i] = if quadratic { (qi - 2.0 * self.q_prev[i] + self.q_prev2[i]) / (dt * dt) } else { 0.0 };
        }
        self.xs.copy_from(&self.x);
        self.as_.copy_from(&self.a_prev);
        for j in 1..=steps {
            let (sa, sb) = ((j - 1) as Real * h, j as Real * h);
            if j == steps {
                self.qs.copy_from_slice(q);
            } else {
                for i in 0..n {
                    self.qs[i] = self.q_prev[i] + self.vbar[i] * sb + 0.5 * self.dd[i] * (sb * sb - dt * sb);
                }
            }
            // drift = ∫₀ʰ k e^{−k(h−σ)} q̇(s_a + σ) dσ = (1 − α) q̇(s_a) + k h w₁ D; `xp` is the
            // exponential Euler predictor (the result for `ExponentialEuler`).
            for i in 0..n {
                let drift =
                    self.one_minus_alpha * (self.vbar[i] + self.dd[i] * (sa - 0.5 * dt)) + k * h * self.w1 * self.dd[i];
                self.xp[i] = self.alpha * self.xs[i] + drift + self.w_sum * self.as_[i];
                // Keep the drift for the corrector in `ae` until it is overwritten below.
                self.ae[i] = drift;
            }
            self.model.at(dynamics, self.qs.as_slice())?;
            match self.cfg.integration {
                Integration::ExponentialEuler => self.xs.copy_from(&self.xp),
                Integration::ExponentialHeun => {
                    for i in 0..n {
                        self.xs[i] = self.alpha * self.xs[i] + self.ae[i] + self.w0 * self.as_[i];
                    }
                    // The torque of the previous sample acts over the whole interval.
                    self.model.acceleration(
                        dynamics,
                        self.qs.as_slice(),
                        &self.xp,
                        &self.tau_prev,
                        friction,
                        &mut self.ae,
                    )?;
                    for i in 0..n {
                        self.xs[i] += self.w1 * self.ae[i];
                    }
                }
            }
            check_finite("estimate", self.xs.as_slice())?;
            // Acceleration at the start of the next (sub)step: with the new torque at the sample.
            let tau = if j == steps { &self.tau } else { &self.tau_prev };
            self.model.acceleration(dynamics, self.qs.as_slice(), &self.xs, tau, friction, &mut self.as_)?;
        }
        // Commit.
        self.samples = 2;
        self.x.copy_from(&self.xs);
        self.q_prev2.copy_from(&self.q_prev);
        self.q_prev.copy_from_slice(q);
        self.tau_prev.copy_from(&self.tau);
        self.a_prev.copy_from(&self.as_);
        Ok(&self.x)
    }

    fn estimate(&self) -> &DVector<Real> {
        &self.x
    }

    fn reset(&mut self) {
        self.samples = 0;
        self.x.copy_from(&self.initial);
    }
}

/// The baseline: numerical differentiation of the measured positions, the backward difference
/// `v_k = (q_k − q_{k−1}) / T`, optionally through a first-order low-pass `ω_c / (s + ω_c)`
/// discretized exactly for a held input, `y_k = β y_{k−1} + (1 − β) v_k`, `β = e^{−ω_c T}`.
///
/// With encoders of step `Δ` it carries a quantization noise of order `Δ / T` (seed 000: "numerical
/// differentiation vs. observer" on the KUKA LWR4); the low-pass trades it for a lag of `1/ω_c`.
/// Its [`VelocityEstimator::step`] ignores the model and the torques.
#[derive(Clone, Debug)]
pub struct NumericalDifferentiator {
    dt: Real,
    cutoff: Option<Real>,
    beta: Real,
    started: bool,
    q_prev: DVector<Real>,
    y: DVector<Real>,
}

impl NumericalDifferentiator {
    /// Differentiator for `n` joints at sample time `dt` (s), with an optional low-pass cutoff
    /// `ω_c` (rad/s; `None`: the raw backward difference).
    ///
    /// # Errors
    /// A non-positive or non-finite `dt` or cutoff.
    pub fn new(n: usize, dt: Real, cutoff: Option<Real>) -> Result<Self, ObserverError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(ObserverError::NonFinite { input: "dt (must be > 0)", index: 0 });
        }
        let beta = match cutoff {
            None => 0.0,
            Some(w) if w.is_finite() && w > 0.0 => (-w * dt).exp(),
            Some(_) => return Err(ObserverError::NonFinite { input: "cutoff (must be > 0)", index: 0 }),
        };
        Ok(NumericalDifferentiator {
            dt,
            cutoff,
            beta,
            started: false,
            q_prev: DVector::zeros(n),
            y: DVector::zeros(n),
        })
    }

    /// The low-pass cutoff, if any (rad/s).
    pub fn cutoff(&self) -> Option<Real> {
        self.cutoff
    }

    /// One sample of positions `q` (length `n`); the first sample gives `0`.
    ///
    /// # Errors
    /// A length mismatch or a non-finite value; the state is then unchanged.
    pub fn step_positions(&mut self, q: &[Real]) -> Result<&DVector<Real>, ObserverError> {
        check_len("q", q.len(), self.q_prev.len())?;
        check_finite("q", q)?;
        if self.started {
            for (i, &qi) in q.iter().enumerate() {
                let v = (qi - self.q_prev[i]) / self.dt;
                self.y[i] = self.beta * self.y[i] + (1.0 - self.beta) * v;
            }
        } else {
            self.started = true;
            self.y.fill(0.0);
        }
        self.q_prev.copy_from_slice(q);
        Ok(&self.y)
    }
}

impl VelocityEstimator for NumericalDifferentiator {
    fn dof(&self) -> usize {
        self.q_prev.len()
    }

    fn step<D: Dynamics + ?Sized>(
        &mut self,
        _dynamics: &mut D,
        q: &[Real],
        tau_m: &[Real],
    ) -> Result<&DVector<Real>, ObserverError> {
        check_len("tau_m", tau_m.len(), self.dof())?;
        self.step_positions(q)
    }

    fn estimate(&self) -> &DVector<Real> {
        &self.y
    }

    fn reset(&mut self) {
        self.started = false;
        self.y.fill(0.0);
    }
}

/// Workspace bounds of the model entering Theorem 1, estimated from sampled configurations.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ModelBounds {
    /// Smallest eigenvalue of `M(q)` seen (kg·m²).
    pub lambda_min: Real,
    /// Largest eigenvalue of `M(q)` seen (kg·m²).
    pub lambda_max: Real,
    /// Largest `c₀(q)` seen, an upper bound at each sampled `q` of
    /// `sup ‖S(q, x) y‖ / (‖x‖ ‖y‖)`: `c₀(q) = (Σ_k ‖S(q, e_k)‖₂²)^{1/2}` (since
    /// `‖S(q, x) y‖ = ‖Σ_k x_k S(q, e_k) y‖ ≤ ‖x‖ (Σ_k ‖S(q, e_k)‖₂²)^{1/2} ‖y‖`), kg·m².
    pub c0: Real,
    /// Number of configurations sampled.
    pub samples: usize,
}

impl ModelBounds {
    /// Samples `samples` configurations of `robot` with [`random_state`] (positions within the
    /// joint limits, ±π without limits) from the generator seeded with `seed`, evaluating `M` and
    /// `S` on `dynamics` (which must model `robot`). Allocates (not for a control loop).
    ///
    /// # Errors
    /// `samples == 0`, a dimension mismatch between `robot` and `dynamics`, or a non-finite model
    /// value.
    pub fn sample<D: Dynamics + ?Sized>(
        dynamics: &mut D,
        robot: &Robot,
        samples: usize,
        seed: u64,
    ) -> Result<Self, ObserverError> {
        let n = dynamics.dof();
        check_len("robot dof", robot.dof(), n)?;
        if samples == 0 {
            return Err(ObserverError::NonFinite { input: "samples (must be ≥ 1)", index: 0 });
        }
        let mut rng = SplitMix64::new(seed);
        let mut m = DMatrix::zeros(n, n);
        let mut s = DMatrix::zeros(n, n);
        let mut e = vec![0.0; n];
        let mut b = ModelBounds { lambda_min: Real::INFINITY, lambda_max: 0.0, c0: 0.0, samples };
        for _ in 0..samples {
            let (q, _, _) = random_state(robot, &mut rng);
            dynamics.mass_matrix(&q, &mut m)?;
            check_finite("model M", m.as_slice())?;
            let eig = m.clone().symmetric_eigenvalues();
            b.lambda_min = b.lambda_min.min(eig.min());
            b.lambda_max = b.lambda_max.max(eig.max());
            let mut sum = 0.0;
            for k in 0..n {
                e.fill(0.0);
                e[k] = 1.0;
                dynamics.coriolis_matrix(&q, &e, &mut s)?;
                check_finite("model S", s.as_slice())?;
                let sigma = s.clone().singular_values().max();
                sum += sigma * sigma;
            }
            b.c0 = b.c0.max(sum.sqrt());
        }
        Ok(b)
    }

    /// Radius of initial errors guaranteed to converge under Theorem 1's gain with margin `η`:
    /// `√(λ_min / λ_max) · η / c₀` (rad/s; our reading of `E(η)`, see the [module docs](self)).
    pub fn attraction_radius(&self, eta: Real) -> Real {
        (self.lambda_min / self.lambda_max).sqrt() * eta / self.c0
    }
}

/// Theorem 1's minimum gain `k₀ = (c₀ v_max + η) / λ_min` (1/s), for the velocity bound
/// `‖q̇‖ ≤ v_max` (rad/s) and the margin `η > 0` (kg·m²/s).
///
/// # Errors
/// `v_max < 0`, `η ≤ 0`, `λ_min ≤ 0`, `c₀ < 0`, or a non-finite argument.
pub fn theorem1_gain(bounds: &ModelBounds, v_max: Real, eta: Real) -> Result<Real, ObserverError> {
    let bad = |input| Err(ObserverError::NonFinite { input, index: 0 });
    if !(v_max.is_finite() && v_max >= 0.0) {
        return bad("v_max (must be ≥ 0)");
    }
    if !(eta.is_finite() && eta > 0.0) {
        return bad("eta (must be > 0)");
    }
    if !(bounds.lambda_min.is_finite() && bounds.lambda_min > 0.0) {
        return bad("lambda_min (must be > 0)");
    }
    if !(bounds.c0.is_finite() && bounds.c0 >= 0.0) {
        return bad("c0 (must be ≥ 0)");
    }
    Ok((bounds.c0 * v_max + eta) / bounds.lambda_min)
}
