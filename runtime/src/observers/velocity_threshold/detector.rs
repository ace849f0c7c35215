//! The detector of seed 004: runs calibrated [`VelocityThresholds`] on a residual sample by sample,
//! the rule (30) with the thresholds `LT`, `UT` of eqs. (31)–(32).

use super::{Lowpass, VelocityThresholds, compensate};
use crate::dynamics::check_finite;
use crate::dynamics::check_len;
use crate::observers::{ObserverError, check_result};
use crate::spatial::Real;

impl VelocityThresholds {
    /// A detector starting at the observer's first step.
    pub fn detector(&self) -> VelocityDetector {
        let n = self.dof();
        VelocityDetector {
            filters: self.joints.iter().map(|j| Lowpass::new(j.gain(), self.dt, self.discretization)).collect(),
            thresholds: self.clone(),
            started: false,
            x_prev: vec![0.0; n],
            filtered: vec![0.0; n],
            compensated: vec![0.0; n],
            lower: vec![Real::NEG_INFINITY; n],
            upper: vec![Real::INFINITY; n],
            exceeded: vec![false; n],
            next: std::array::from_fn(|_| vec![0.0; n]),
            exceeded_next: vec![false; n],
        }
    }
}

/// Runs [`VelocityThresholds`] on a residual, sample by sample: keeps the convolution
/// `K_I (e^{−K_I t} * τ̂_fme(q̇))` of eqs. (31)–(32) as a first-order filter state. Start it with
/// the observer (or [`reset`](Self::reset) it with the observer). Allocation-free, `O(n)`.
#[derive(Clone, Debug)]
pub struct VelocityDetector {
    thresholds: VelocityThresholds,
    filters: Vec<Lowpass>,
    started: bool,
    x_prev: Vec<Real>,
    filtered: Vec<Real>,
    compensated: Vec<Real>,
    lower: Vec<Real>,
    upper: Vec<Real>,
    exceeded: Vec<bool>,
    // Scratch (no state): x_prev, filtered, compensated, lower, upper and exceeded of the step
    // being taken, committed once all are finite.
    next: [Vec<Real>; 5],
    exceeded_next: Vec<bool>,
}

impl VelocityDetector {
    /// The thresholds it runs.
    pub fn thresholds(&self) -> &VelocityThresholds {
        &self.thresholds
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.exceeded.len()
    }

    /// Restarts with the observer.
    pub fn reset(&mut self) {
        self.started = false;
        self.filtered.fill(0.0);
        self.compensated.fill(0.0);
        self.lower.fill(Real::NEG_INFINITY);
        self.upper.fill(Real::INFINITY);
        self.exceeded.fill(false);
    }

    /// One sample: residual `r` of the observer, velocities `qd`, `ĥ` `h` ([`ModelTorque`](super::ModelTorque)).
    /// Returns per joint whether `r` left `[LT, UT]` (eq. (30)).
    ///
    /// # Errors
    /// A length mismatch, a non-finite input, or finite inputs so large that the compensated
    /// residual or the thresholds overflow; the state is then unchanged.
    pub fn step(&mut self, r: &[Real], qd: &[Real], h: &[Real]) -> Result<&[bool], ObserverError> {
        let n = self.dof();
        check_len("r", r.len(), n)?;
        check_len("qd", qd.len(), n)?;
        check_len("h", h.len(), n)?;
        check_finite("r", r)?;
        check_finite("qd", qd)?;
        check_finite("h", h)?;
        let [x_prev, filtered, compensated, lower, upper] = &mut self.next;
        for (i, j) in self.thresholds.joints.iter().enumerate() {
            let x = j.fme(qd[i]);
            let lp = &self.filters[i];
            filtered[i] = if self.started { lp.step(self.filtered[i], lp.model_input(self.x_prev[i], x)) } else { 0.0 };
            x_prev[i] = x;
            let c = compensate(r[i], j.gamma(), h[i], filtered[i]);
            let (l, u) = j.band(qd[i]);
            let base = r[i] - c;
            compensated[i] = c;
            lower[i] = l + base;
            upper[i] = u + base;
            self.exceeded_next[i] = c < l || c > u;
        }
        let checked = check_result("friction error fme(qd) (qd too large)", x_prev)
            .and_then(|()| check_result("filtered friction error (inputs too large)", filtered))
            .and_then(|()| check_result("compensated residual (inputs too large)", compensated))
            .and_then(|()| check_result("threshold LT (inputs too large)", lower))
            .and_then(|()| check_result("threshold UT (inputs too large)", upper));
        if let Err(e) = checked {
            self.next.iter_mut().for_each(|v| v.fill(0.0));
            return Err(e);
        }
        let [x_prev, filtered, compensated, lower, upper] = &mut self.next;
        std::mem::swap(&mut self.x_prev, x_prev);
        std::mem::swap(&mut self.filtered, filtered);
        std::mem::swap(&mut self.compensated, compensated);
        std::mem::swap(&mut self.lower, lower);
        std::mem::swap(&mut self.upper, upper);
        std::mem::swap(&mut self.exceeded, &mut self.exceeded_next);
        self.started = true;
        Ok(&self.exceeded)
    }

    /// Per joint, whether the last step exceeded.
    pub fn exceeded(&self) -> &[bool] {
        &self.exceeded
    }

    /// Whether any joint exceeded at the last step.
    pub fn any_exceeded(&self) -> bool {
        self.exceeded.iter().any(|&e| e)
    }

    /// `LT(t)` of eq. (32) at the last step.
    pub fn lower(&self) -> &[Real] {
        &self.lower
    }

    /// `UT(t)` of eq. (31) at the last step.
    pub fn upper(&self) -> &[Real] {
        &self.upper
    }

    /// `(LT, UT)` of joint `joint` at the last step (`(−∞, +∞)` for a missing joint or before the
    /// first step).
    pub fn bounds(&self, joint: usize) -> (Real, Real) {
        match (self.lower.get(joint), self.upper.get(joint)) {
            (Some(&l), Some(&u)) => (l, u),
            _ => (Real::NEG_INFINITY, Real::INFINITY),
        }
    }

    /// The compensated residual `r̂_c` of eq. (26) at the last step.
    pub fn compensated(&self) -> &[Real] {
        &self.compensated
    }

    /// `K_I (e^{−K_I t} * τ̂_fme(q̇))` at the last step.
    pub fn filtered_fme(&self) -> &[Real] {
        &self.filtered
    }
}
