//! The energy (scalar) residual.
//!
//! Source: De Luca, Albu-Schäffer, Haddadin, Hirzinger, "Collision detection and safe reaction with
//! the DLR-III lightweight manipulator arm", IROS 2006; seed `003` eq. (3)–(4), seed `000`:
//!
//! `σ(t) = k_σ ( E(t) − E(0) − ∫₀ᵗ (q̇ᵀ (τ_m + τ_known − τ_f) + σ) ds )`, `E = T + U`,
//!
//! so that `σ̇ = k_σ (q̇ᵀ τ_ext − σ)`: `σ` estimates the power of the external forces other than the
//! known ones `τ_known` (a wrist force/torque sensor's `Jᵀ F`, the links' constant external
//! wrenches `−τ_e`, as for the momentum residual, [`super::momentum`]). It is one scalar (cheap,
//! no isolation) and blind when the robot stands still.
//! Discretizations as for the momentum residual ([`super::momentum::Discretization`]), with the
//! input torque `τ = τ_m + τ_known` of sample `k` held until sample `k + 1`: the input power over a
//! step is `½ (q̇_{k−1} + q̇_k)ᵀ τ_{k−1}` (exact) or `q̇_{k−1}ᵀ τ_{k−1}` (Euler), minus the friction
//! power.

use super::momentum::Discretization;
use super::{Friction, ObserverError, check_friction, check_result};
use crate::dynamics::Dynamics;
use crate::dynamics::check_finite;
use crate::dynamics::check_len;
use crate::spatial::Real;

/// The energy observer (see the [module docs](self)).
#[derive(Clone, Debug)]
pub struct EnergyObserver {
    gain: Real,
    dt: Real,
    alpha: Real,
    discretization: Discretization,
    friction: Vec<Friction>,
    actuated: Vec<bool>,
    started: bool,
    e0: Real,
    e_prev: Real,
    qd_prev: Vec<Real>,
    tau_prev: Vec<Real>,
    fric_prev: Real,
    integral: Real,
    sigma: Real,
}

impl EnergyObserver {
    /// Observer with gain `k_σ` (1/s) and sample time `dt`, for joints with the given friction and
    /// actuation (both of length `n`).
    ///
    /// # Errors
    /// A non-positive gain or sample time, different lengths, or a friction coefficient that is
    /// negative or not finite.
    pub fn new(
        gain: Real,
        dt: Real,
        discretization: Discretization,
        friction: Vec<Friction>,
        actuated: Vec<bool>,
    ) -> Result<Self, ObserverError> {
        check_len("actuated", actuated.len(), friction.len())?;
        check_friction(&friction)?;
        if !(gain.is_finite() && gain > 0.0) {
            return Err(ObserverError::NonFinite { input: "gain (must be > 0)", index: 0 });
        }
        if !(dt.is_finite() && dt > 0.0) {
            return Err(ObserverError::NonFinite { input: "dt (must be > 0)", index: 0 });
        }
        Ok(EnergyObserver {
            gain,
            dt,
            alpha: (-gain * dt).exp(),
            discretization,
            friction,
            actuated: actuated.clone(),
            started: false,
            e0: 0.0,
            e_prev: 0.0,
            qd_prev: vec![0.0; actuated.len()],
            tau_prev: vec![0.0; actuated.len()],
            fric_prev: 0.0,
            integral: 0.0,
            sigma: 0.0,
        })
    }

    /// Restarts the observer (`σ = 0` at the next step).
    pub fn reset(&mut self) {
        self.started = false;
        self.sigma = 0.0;
        self.integral = 0.0;
    }

    /// The residual of the last step (W).
    pub fn residual(&self) -> Real {
        self.sigma
    }

    /// One sample: joint positions `q`, velocities `qd`, motor torques `tau_m` and an optional known
    /// external joint torque `tau_known` (empty slice: none), each of length `n`. `kinetic_energy`
    /// may pass `T(q, q̇)` already computed this step (e.g.
    /// [`MomentumObserver::kinetic_energy`](super::momentum::MomentumObserver::kinetic_energy)) to
    /// avoid a second evaluation; otherwise it is computed. Returns `σ` (W).
    ///
    /// # Errors
    /// A length mismatch, a non-finite input (`kinetic_energy` included), or finite inputs so large
    /// that the energy, the power or the updated residual overflows; the state is then unchanged.
    pub fn step<D: Dynamics + ?Sized>(
        &mut self,
        dynamics: &mut D,
        q: &[Real],
        qd: &[Real],
        tau_m: &[Real],
        tau_known: &[Real],
        kinetic_energy: Option<Real>,
    ) -> Result<Real, ObserverError> {
        let n = self.friction.len();
        check_len("q", q.len(), n)?;
        check_len("qd", qd.len(), n)?;
        check_len("tau_m", tau_m.len(), n)?;
        if !tau_known.is_empty() {
            check_len("tau_known", tau_known.len(), n)?;
        }
        check_finite("q", q)?;
        check_finite("qd", qd)?;
        check_finite("tau_m", tau_m)?;
        check_finite("tau_known", tau_known)?;
        let input =
            |i: usize| (if self.actuated[i] { tau_m[i] } else { 0.0 }) + tau_known.get(i).copied().unwrap_or(0.0);
        if let Some(i) = (0..n).find(|&i| !input(i).is_finite()) {
            return Err(ObserverError::NonFinite { input: "input torque tau_m + tau_known (too large)", index: i });
        }
        let t = match kinetic_energy {
            Some(t) => {
                check_finite("kinetic_energy", &[t])?;
                t
            }
            None => dynamics.kinetic_energy(q, qd)?,
        };
        let e = t + dynamics.potential_energy(q)?;
        check_result("model energy (q, qd too large?)", &[e])?;
        let fric: Real = (0..n).map(|i| qd[i] * self.friction[i].torque(qd[i])).sum();
        check_result("friction power (qd too large)", &[fric])?;
        let (mut integral, mut sigma) = (0.0, 0.0);
        if self.started {
            let motor: Real = match self.discretization {
                Discretization::Euler => (0..n).map(|i| self.qd_prev[i] * self.tau_prev[i]).sum(),
                Discretization::Exact => (0..n).map(|i| 0.5 * (self.qd_prev[i] + qd[i]) * self.tau_prev[i]).sum(),
            };
            match self.discretization {
                Discretization::Euler => {
                    integral = self.integral + self.dt * (motor - self.fric_prev + self.sigma);
                    sigma = self.gain * (e - self.e0 - integral);
                }
                Discretization::Exact => {
                    let mean = (e - self.e_prev) / self.dt - motor + 0.5 * (fric + self.fric_prev);
                    sigma = self.alpha * self.sigma + (1.0 - self.alpha) * mean;
                }
            }
            check_result("energy residual (inputs too large for the sample time)", &[motor, integral, sigma])?;
        } else {
            self.started = true;
            self.e0 = e;
        }
        self.integral = integral;
        self.sigma = sigma;
        self.e_prev = e;
        self.fric_prev = fric;
        for i in 0..n {
            self.qd_prev[i] = qd[i];
            self.tau_prev[i] = input(i);
        }
        Ok(self.sigma)
    }
}
