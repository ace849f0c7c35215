//! Detection thresholds and rules.
//!
//! * [`Threshold::Constant`] — a band `|r_i| > ε_i` per joint (seed 002);
//! * [`Threshold::Exponential`] — a transient that decays to a floor, `ε_i(t) = a_i e^{b − c t} + ε_∞,i`
//!   (seed 001: `ε_nom = [0.05 …]·e^{1−30t}`), covering the observer's start-up transient;
//! * [`combined`] — seed 003's rule: a collision only when the energy residual *and* at least one
//!   momentum component exceed their thresholds at the same time.
//!
//! The rules are fail-safe: a NaN residual, threshold or time counts as exceeded, so a corrupted
//! value never hides a collision. [`Threshold::check`] tells a usable threshold from a malformed
//! one (wrong length, negative or non-finite values, a peak that overflows).

use std::cmp::Ordering;

use super::ObserverError;
use crate::dynamics::check_len;
use crate::spatial::Real;

/// A per-joint threshold that may vary with time since the observer started.
#[derive(Clone, Debug, PartialEq)]
pub enum Threshold {
    /// `ε_i`.
    Constant(Vec<Real>),
    /// `ε_i(t) = a_i e^{b − c t} + floor_i`.
    Exponential {
        /// Amplitudes `a_i`.
        amplitude: Vec<Real>,
        /// Exponent offset `b`.
        b: Real,
        /// Decay rate `c` (1/s).
        c: Real,
        /// Steady-state values.
        floor: Vec<Real>,
    },
}

impl Threshold {
    /// Checks the threshold for `n` components: every value finite, `ε_i`, `a_i`, `floor_i` and
    /// `c` at least 0, `b` finite, and the peak `a_i e^b + floor_i` finite.
    ///
    /// # Errors
    /// [`ObserverError::Dimension`] for a length other than `n`; [`ObserverError::NonFinite`]
    /// naming the first bad value (the message says the valid range) otherwise.
    pub fn check(&self, n: usize) -> Result<(), ObserverError> {
        let bad = |input: &'static str, index: usize| Err(ObserverError::NonFinite { input, index });
        let nonneg = |v: Real| v.is_finite() && v >= 0.0;
        match self {
            Threshold::Constant(e) => {
                check_len("threshold", e.len(), n)?;
                match e.iter().position(|&v| !nonneg(v)) {
                    Some(i) => bad("threshold (must be finite and ≥ 0)", i),
                    None => Ok(()),
                }
            }
            Threshold::Exponential { amplitude, b, c, floor } => {
                check_len("amplitude", amplitude.len(), n)?;
                check_len("floor", floor.len(), n)?;
                if !b.is_finite() {
                    return bad("b (must be finite)", 0);
                }
                if !nonneg(*c) {
                    return bad("c (must be finite and ≥ 0)", 0);
                }
                if let Some(i) = amplitude.iter().position(|&v| !nonneg(v)) {
                    return bad("amplitude (must be finite and ≥ 0)", i);
                }
                if let Some(i) = floor.iter().position(|&v| !nonneg(v)) {
                    return bad("floor (must be finite and ≥ 0)", i);
                }
                match (0..n).position(|i| !(amplitude[i] * b.exp() + floor[i]).is_finite()) {
                    Some(i) => bad("amplitude (a e^b overflows)", i),
                    None => Ok(()),
                }
            }
        }
    }

    /// Threshold of component `i` at time `t` (s) after start.
    pub fn at(&self, i: usize, t: Real) -> Real {
        match self {
            Threshold::Constant(e) => e.get(i).copied().unwrap_or(Real::INFINITY),
            Threshold::Exponential { amplitude, b, c, floor } => {
                let a = amplitude.get(i).copied().unwrap_or(0.0);
                let f = floor.get(i).copied().unwrap_or(0.0);
                a * (b - c * t).exp() + f
            }
        }
    }

    /// Number of components it defines.
    pub fn len(&self) -> usize {
        match self {
            Threshold::Constant(e) => e.len(),
            Threshold::Exponential { amplitude, .. } => amplitude.len(),
        }
    }

    /// Whether it defines no component.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Whether component `i` of `r` exceeds the threshold at time `t`: `¬(|r_i| ≤ ε_i(t))`, so a
    /// NaN residual, threshold or time counts as exceeded. `false` for `i` out of range.
    pub fn exceeded(&self, r: &[Real], i: usize, t: Real) -> bool {
        r.get(i).is_some_and(|v| exceeds(v.abs(), self.at(i, t)))
    }

    /// Whether any component exceeds.
    pub fn any_exceeded(&self, r: &[Real], t: Real) -> bool {
        (0..r.len()).any(|i| self.exceeded(r, i, t))
    }
}

/// Seed 003's combined rule: `|σ| > ε_σ` and at least one `|r_i| > ε_i(t)` (a NaN counts as
/// exceeded, as in [`Threshold::exceeded`]).
pub fn combined(r: &[Real], momentum: &Threshold, sigma: Real, sigma_threshold: Real, t: Real) -> bool {
    exceeds(sigma.abs(), sigma_threshold) && momentum.any_exceeded(r, t)
}

/// `¬(v ≤ threshold)`: `v > threshold`, or either is NaN (fail-safe).
#[inline]
pub fn exceeds(v: Real, threshold: Real) -> bool {
    !matches!(v.partial_cmp(&threshold), Some(Ordering::Less | Ordering::Equal))
}
