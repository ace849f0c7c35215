//! Detection stage: the momentum thresholds (given, calibrated, or derived from the log) and the
//! per-sample exceedance and quiet flags they give.

use super::{DetectError, Thresholds, Trace};
use crate::spatial::Real;

/// Smallest default threshold (N·m, or N for prismatic joints).
pub const MIN_THRESHOLD: Real = 0.1;

/// Checks that `thresholds` fit a robot with `n` joints and a log of sample time `dt`.
///
/// # Errors
/// [`DetectError::ThresholdCount`], [`DetectError::CalibrationJoints`],
/// [`DetectError::CalibrationRate`].
pub(super) fn check(thresholds: &Thresholds, n: usize, dt: Real) -> Result<(), DetectError> {
    match thresholds {
        Thresholds::PerJoint(v) if v.len() != n => Err(DetectError::ThresholdCount { given: v.len(), robot: n }),
        Thresholds::Calibrated(th) if th.dof() != n => {
            Err(DetectError::CalibrationJoints { calibration: th.dof(), robot: n })
        }
        Thresholds::Calibrated(th) if (th.dt() - dt).abs() > 1e-9 * dt.max(1.0) => {
            Err(DetectError::CalibrationRate { calibration: th.dt(), log: dt })
        }
        _ => Ok(()),
    }
}

/// The threshold of each of the `n` joints: as given, the widest band of each joint for
/// velocity-dependent ones, or derived from `trace` (see the [module docs](super)).
pub(super) fn momentum(thresholds: &Thresholds, trace: &Trace, n: usize) -> Vec<Real> {
    match thresholds {
        Thresholds::Calibrated(th) => th.joints().iter().map(|j| j.envelope().1.max(-j.envelope().0)).collect(),
        Thresholds::Uniform(e) => vec![*e; n],
        Thresholds::PerJoint(v) => v.clone(),
        Thresholds::Auto => (0..n).map(|i| robust_band(trace.r.iter().map(|r| r[i]).collect())).collect(),
    }
}

/// `max(ε_min, |median| + 10 · 1.4826 · MAD)` of one residual component's samples.
fn robust_band(mut samples: Vec<Real>) -> Real {
    let med = median(&mut samples);
    let mut dev: Vec<Real> = samples.iter().map(|v| (v - med).abs()).collect();
    let mad = median(&mut dev);
    MIN_THRESHOLD.max(med.abs() + 10.0 * 1.4826 * mad)
}

/// The upper median of `v` (sorted in place), 0 when empty.
pub(super) fn median(v: &mut [Real]) -> Real {
    v.sort_by(|a, b| a.total_cmp(b));
    if v.is_empty() { 0.0 } else { v[v.len() / 2] }
}

/// Per-sample, per-component flags the event stage works on.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct Flags {
    /// `exceeded[k][i]`: component `i` beyond its threshold at sample `k`.
    pub exceeded: Vec<Vec<bool>>,
    /// `quiet[k][i]`: component `i` below half its threshold at sample `k` (with velocity-based
    /// thresholds: within its band).
    pub quiet: Vec<Vec<bool>>,
}

impl Flags {
    /// Flags of `trace` against `thresholds`, or the velocity-based detector's own exceedance
    /// flags (`calibrated`) when given.
    pub(super) fn new(trace: &Trace, thresholds: &[Real], calibrated: Option<Vec<Vec<bool>>>) -> Flags {
        match calibrated {
            Some(exceeded) => {
                let quiet = exceeded.iter().map(|f| f.iter().map(|&b| !b).collect()).collect();
                Flags { exceeded, quiet }
            }
            None => {
                // `test(|r_i|, ε_i)` on every sample and component.
                let compare = |test: fn(Real, Real) -> bool| -> Vec<Vec<bool>> {
                    trace
                        .r
                        .iter()
                        .map(|r| r.iter().zip(thresholds).map(|(&v, &e)| test(v.abs(), e)).collect())
                        .collect()
                };
                Flags { exceeded: compare(|v, e| v > e), quiet: compare(|v, e| v < 0.5 * e) }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_band_follows_the_noise_not_a_minority_of_large_samples() {
        let noise = |k: usize| if k.is_multiple_of(2) { 0.01 } else { -0.01 };
        // ±0.01 noise: median 0.01, MAD 0.02.
        let free = robust_band((0..100).map(noise).collect());
        assert!((free - (0.01 + 10.0 * 1.4826 * 0.02)).abs() < 1e-12, "{free}");
        // The same noise with a 5 N·m contact over 10 % of the samples: the same band.
        let hit = robust_band((0..100).map(|k| if k < 10 { 5.0 } else { noise(k) }).collect());
        assert_eq!(hit, free);
        // A silent residual gets the floor.
        assert_eq!(robust_band(vec![0.0; 10]), MIN_THRESHOLD);
    }

    #[test]
    fn flags_compare_magnitudes_with_the_threshold_and_its_half() {
        let trace = Trace { t: vec![0.0, 1.0], r: vec![vec![0.3, -0.04], vec![-0.07, 0.2]], sigma: vec![] };
        let f = Flags::new(&trace, &[0.2, 0.1], None);
        assert_eq!(f.exceeded, vec![vec![true, false], vec![false, true]]);
        assert_eq!(f.quiet, vec![vec![false, true], vec![true, false]]);
    }
}
