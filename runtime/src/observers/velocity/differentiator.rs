//! The baseline velocity estimate: the backward difference of the measured positions, optionally
//! low-pass filtered (seed 000, "numerical differentiation vs. observer").

use nalgebra::DVector;

use super::VelocityEstimator;
use crate::dynamics::Dynamics;
use crate::dynamics::check_finite;
use crate::dynamics::check_len;
use crate::observers::{ObserverError, check_result};
use crate::spatial::Real;

/// The baseline: numerical differentiation of the measured positions, the backward difference
/// `v_k = (q_k − q_{k−1}) / T`, optionally through a first-order low-pass `ω_c / (s + ω_c)`
/// discretized exactly for a held input, `y_k = β y_{k−1} + (1 − β) v_k`, `β = e^{−ω_c T}`.
///
/// With encoders of step `Δ` it carries a quantization noise of order `Δ / T` (seed 000: "numerical
/// differentiation vs. observer" on the KUKA LWR4); the low-pass trades it for a lag of `1/ω_c`.
/// Its [`VelocityEstimator::step`] ignores the model and the torques (but refuses non-finite ones,
/// as every estimator does).
#[derive(Clone, Debug)]
pub struct NumericalDifferentiator {
    dt: Real,
    cutoff: Option<Real>,
    beta: Real,
    started: bool,
    q_prev: DVector<Real>,
    y: DVector<Real>,
    // Scratch (no state): the estimate of the step being taken.
    y_next: DVector<Real>,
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
            y_next: DVector::zeros(n),
        })
    }

    /// The low-pass cutoff, if any (rad/s).
    pub fn cutoff(&self) -> Option<Real> {
        self.cutoff
    }

    /// One sample of positions `q` (length `n`); the first sample gives `0`.
    ///
    /// # Errors
    /// A length mismatch, a non-finite value, or a position jump so large that the difference
    /// quotient overflows; the state is then unchanged.
    pub fn step_positions(&mut self, q: &[Real]) -> Result<&DVector<Real>, ObserverError> {
        check_len("q", q.len(), self.q_prev.len())?;
        check_finite("q", q)?;
        if self.started {
            for (i, &qi) in q.iter().enumerate() {
                let v = (qi - self.q_prev[i]) / self.dt;
                self.y_next[i] = self.beta * self.y[i] + (1.0 - self.beta) * v;
            }
            if let Err(e) =
                check_result("velocity estimate (position jump too large for the sample time)", self.y_next.as_slice())
            {
                self.y_next.fill(0.0);
                return Err(e);
            }
            self.y.copy_from(&self.y_next);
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
        check_len("q", q.len(), self.dof())?;
        check_len("tau_m", tau_m.len(), self.dof())?;
        check_finite("q", q)?;
        check_finite("tau_m", tau_m)?;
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
