//! The reduced-order velocity observer of Cristofaro & De Luca (2023; seed 000): exponential
//! integration of `M(q) ż = τ − S(q, q̂̇) q̂̇ − g(q) − f(q, q̂̇) − k₀ M(q) q̂̇`, `q̂̇ = z + k₀ q`, with
//! an in-place Cholesky factorization of `M(q)` (see the [module docs](super)).

use nalgebra::{DMatrix, DVector};

use super::VelocityEstimator;
use crate::Robot;
use crate::dynamics::Dynamics;
use crate::dynamics::check_finite;
use crate::dynamics::check_len;
use crate::observers::{Friction, ObserverError, check_friction, check_result};
use crate::spatial::Real;

/// Time integration of the observer over one (sub)step (see the [module docs](super)).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Integration {
    /// Exact in the `−k₀` part, model acceleration frozen at the start: one model evaluation per
    /// (sub)step, first order.
    ExponentialEuler,
    /// Exact in the `−k₀` part, model acceleration interpolated between the start and a predicted
    /// end value: one more Coriolis evaluation per (sub)step, second order.
    ExponentialHeun,
}

/// How the measured positions are interpolated between samples (see the [module docs](super)).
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
    /// Gain `k₀` (1/s); see [`theorem1_gain`](super::theorem1_gain).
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
        Ok(check_finite("model acceleration", out.as_slice())?)
    }
}

/// The reduced-order velocity observer (see the [module docs](super)).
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
    /// positive finite number, `substeps` is 0, `k₀ T` so large that the integration weights
    /// overflow, or a friction coefficient is negative or not finite.
    pub fn new(cfg: VelocityObserverConfig) -> Result<Self, ObserverError> {
        let n = cfg.friction.len();
        check_len("actuated", cfg.actuated.len(), n)?;
        check_friction(&cfg.friction)?;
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
        if ![alpha, one_minus_alpha, w_sum, w0, w1].iter().all(|w| w.is_finite()) {
            return Err(ObserverError::NonFinite { input: "dt (gain × dt / substeps too large)", index: 0 });
        }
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
    /// A length mismatch, or a `z` that overflows (`k₀ q` beyond the range of `f64`; `out` then
    /// holds no meaningful value).
    pub fn z_into(&self, out: &mut [Real]) -> Result<(), ObserverError> {
        check_len("out", out.len(), self.dof())?;
        for (i, o) in out.iter_mut().enumerate() {
            *o = self.x[i] - self.cfg.gain * self.q_prev[i];
        }
        check_result("z = q̂̇ − k₀ q (k₀ q overflows)", out)
    }

    /// The model acceleration `M⁻¹ (τ − S(q, q̂̇) q̂̇ − g − f(q̂̇))` at the last sample (with its
    /// torque), length `n`.
    pub fn model_acceleration(&self) -> &DVector<Real> {
        &self.a_prev
    }
}

impl VelocityObserver {
    /// The step after the argument checks, with `tau` set: the new estimate, committed only when
    /// every model value and the estimate are finite.
    fn advance<D: Dynamics + ?Sized>(&mut self, dynamics: &mut D, q: &[Real]) -> Result<(), ObserverError> {
        let n = self.dof();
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
            return Ok(());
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
        check_finite("position difference (jump too large for the sample time)", self.vbar.as_slice())?;
        check_finite("position second difference (jump too large for the sample time)", self.dd.as_slice())?;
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
        Ok(())
    }

    /// Clears the scratch buffers after a refused step, so that no overflowed value stays behind.
    fn scrub(&mut self) {
        self.model.l.fill(0.0);
        self.model.g.fill(0.0);
        self.model.c.fill(0.0);
        for v in [&mut self.tau, &mut self.vbar, &mut self.dd, &mut self.qs, &mut self.xs, &mut self.xp] {
            v.fill(0.0);
        }
        self.as_.fill(0.0);
        self.ae.fill(0.0);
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
        if let Err(e) = self.advance(dynamics, q) {
            self.scrub();
            return Err(e);
        }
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
