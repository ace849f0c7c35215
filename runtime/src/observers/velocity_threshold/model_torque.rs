//! `ĥ(t)` of seed 004, eq. (22): the observer's filter applied to the model torque alone, from the
//! residual and the observer's inputs.

use super::{Lowpass, positive};
use crate::dynamics::{check_finite, check_len};
use crate::observers::momentum::MomentumConfig;
use crate::observers::{Friction, ObserverError, check_friction, check_result};
use crate::spatial::Real;

/// `ĥ(t)` of seed 004, eq. (22): the observer's low-pass filter applied to the model torque
/// `d/dt(M̂ q̇) − Ĉᵀ q̇ + ĝ` alone (no motor torque, no friction).
///
/// Computed from the residual through `ĥ = r̂ + K/(s+K) [B τ_m + τ_known − τ̂_f(q̇)]`, discretized
/// exactly as the observer configured by the same [`MomentumConfig`] discretizes those terms, so it
/// costs `O(n)` and no dynamics call. Feed it every sample the observer gets, right after the
/// observer's step, with the same inputs; [`reset`](Self::reset) it with the observer.
#[derive(Clone, Debug)]
pub struct ModelTorque {
    filters: Vec<Lowpass>,
    friction: Vec<Friction>,
    actuated: Vec<bool>,
    hold: bool,
    started: bool,
    d: Vec<Real>,
    tau_prev: Vec<Real>,
    f_prev: Vec<Real>,
    h: Vec<Real>,
    // Scratch (no state): the same four of the step being taken, committed once all are finite.
    next: [Vec<Real>; 4],
}

impl ModelTorque {
    /// For an observer configured by `cfg`.
    ///
    /// # Errors
    /// As [`MomentumObserver::new`](crate::observers::momentum::MomentumObserver::new): vectors of different
    /// lengths, a gain or the sample time not positive, a friction coefficient negative or not
    /// finite.
    pub fn new(cfg: &MomentumConfig) -> Result<Self, ObserverError> {
        let n = cfg.gains.len();
        check_len("friction", cfg.friction.len(), n)?;
        check_len("actuated", cfg.actuated.len(), n)?;
        check_friction(&cfg.friction)?;
        for (i, &k) in cfg.gains.iter().enumerate() {
            positive("gains (must be > 0)", k, i)?;
        }
        positive("dt (must be > 0)", cfg.dt, 0)?;
        Ok(ModelTorque {
            filters: cfg.gains.iter().map(|&k| Lowpass::new(k, cfg.dt, cfg.discretization)).collect(),
            friction: cfg.friction.clone(),
            actuated: cfg.actuated.clone(),
            hold: cfg.torque_hold,
            started: false,
            d: vec![0.0; n],
            tau_prev: vec![0.0; n],
            f_prev: vec![0.0; n],
            h: vec![0.0; n],
            next: [vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]],
        })
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.h.len()
    }

    /// Restarts with the observer.
    pub fn reset(&mut self) {
        self.started = false;
        self.d.fill(0.0);
        self.h.fill(0.0);
    }

    /// `ĥ` of the last step.
    pub fn value(&self) -> &[Real] {
        &self.h
    }

    /// One sample: the observer's residual `r` of this sample and the inputs it was given
    /// (`tau_known` empty: none). Returns `ĥ`. Allocation-free, `O(n)`.
    ///
    /// # Errors
    /// A length mismatch, a non-finite input, or finite inputs so large that `ĥ` overflows; the
    /// state is then unchanged.
    pub fn step(
        &mut self,
        r: &[Real],
        qd: &[Real],
        tau_m: &[Real],
        tau_known: &[Real],
    ) -> Result<&[Real], ObserverError> {
        let n = self.dof();
        check_len("r", r.len(), n)?;
        check_len("qd", qd.len(), n)?;
        check_len("tau_m", tau_m.len(), n)?;
        if !tau_known.is_empty() {
            check_len("tau_known", tau_known.len(), n)?;
        }
        check_finite("r", r)?;
        check_finite("qd", qd)?;
        check_finite("tau_m", tau_m)?;
        check_finite("tau_known", tau_known)?;
        let [d, tau_next, f_next, h] = &mut self.next;
        for i in 0..n {
            let tm = if self.actuated[i] { tau_m[i] } else { 0.0 };
            let tau = tm + tau_known.get(i).copied().unwrap_or(0.0);
            let f = self.friction[i].torque(qd[i]);
            d[i] = if self.started {
                let lp = &self.filters[i];
                let u = lp.torque_input(self.tau_prev[i], tau, self.hold) - lp.model_input(self.f_prev[i], f);
                lp.step(self.d[i], u)
            } else {
                0.0
            };
            tau_next[i] = tau;
            f_next[i] = f;
            h[i] = r[i] + d[i];
        }
        let checked = check_result("torque tau_m + tau_known (too large)", tau_next)
            .and_then(|()| check_result("friction (qd too large)", f_next))
            .and_then(|()| check_result("model torque h (inputs too large for the sample time)", d))
            .and_then(|()| check_result("model torque h (inputs too large for the sample time)", h));
        if let Err(e) = checked {
            self.next.iter_mut().for_each(|v| v.fill(0.0));
            return Err(e);
        }
        let [d, tau_next, f_next, h] = &mut self.next;
        std::mem::swap(&mut self.d, d);
        std::mem::swap(&mut self.tau_prev, tau_next);
        std::mem::swap(&mut self.f_prev, f_next);
        std::mem::swap(&mut self.h, h);
        self.started = true;
        Ok(&self.h)
    }
}
