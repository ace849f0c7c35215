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

/// The upper median of `v` (reordered in place: the element that sorting would put at
/// `len / 2`), 0 when empty.
pub(super) fn median(v: &mut [Real]) -> Real {
    if v.is_empty() {
        return 0.0;
    }
    let mid = v.len() / 2;
    *v.select_nth_unstable_by(mid, |a, b| a.total_cmp(b)).1
}

/// Per-sample, per-component flags the event stage works on, evaluated sample by sample (nothing
/// is stored per sample but the velocity-based detector's own flags).
#[derive(Clone, Debug, PartialEq)]
pub(super) enum Flags<'a> {
    /// `|r_i|` against the thresholds: exceeded beyond `ε_i`, quiet below `ε_i / 2`.
    Thresholds {
        /// The residuals.
        trace: &'a Trace,
        /// `ε_i`.
        thresholds: &'a [Real],
    },
    /// The velocity-based detector's exceedance flags, sample-major (`n` per sample); quiet
    /// means within the band.
    Calibrated {
        /// The flags.
        exceeded: Vec<bool>,
        /// Components per sample.
        n: usize,
    },
}

impl<'a> Flags<'a> {
    /// Flags of `trace` against `thresholds`, or the velocity-based detector's own exceedance
    /// flags (`calibrated`, sample-major) when given.
    pub(super) fn new(trace: &'a Trace, thresholds: &'a [Real], calibrated: Option<Vec<bool>>) -> Flags<'a> {
        match calibrated {
            Some(exceeded) => Flags::Calibrated { exceeded, n: thresholds.len() },
            None => Flags::Thresholds { trace, thresholds },
        }
    }

    /// The flags of sample `k`: `exceeded[i]` (component `i` beyond its threshold) and `quiet[i]`
    /// (below half its threshold; with velocity-based thresholds: within its band).
    pub(super) fn at(&self, k: usize, exceeded: &mut [bool], quiet: &mut [bool]) {
        match self {
            Flags::Thresholds { trace, thresholds } => {
                for (i, (&v, &e)) in trace.r[k].iter().zip(thresholds.iter()).enumerate() {
                    exceeded[i] = v.abs() > e;
                    quiet[i] = v.abs() < 0.5 * e;
                }
            }
            Flags::Calibrated { exceeded: flags, n } => {
                for (i, &b) in flags[k * n..(k + 1) * n].iter().enumerate() {
                    exceeded[i] = b;
                    quiet[i] = !b;
                }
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
        let at = |f: &Flags, k| {
            let (mut e, mut q) = ([false; 2], [false; 2]);
            f.at(k, &mut e, &mut q);
            (e, q)
        };
        assert_eq!(at(&f, 0), ([true, false], [false, true]));
        assert_eq!(at(&f, 1), ([false, true], [true, false]));
        let c = Flags::new(&trace, &[0.2, 0.1], Some(vec![false, true, true, true]));
        assert_eq!(at(&c, 0), ([false, true], [true, false]));
        assert_eq!(at(&c, 1), ([true, true], [false, false]));
    }

    #[test]
    fn the_median_is_the_upper_middle_of_the_sorted_values() {
        let cases: [Vec<Real>; 3] = [vec![3.0, -1.0, 2.0, 0.5], vec![5.0, 1.0, 4.0], vec![2.0, 2.0, -0.0, 0.0, 1.0]];
        for v in cases {
            let mut sorted = v.clone();
            sorted.sort_by(|a, b| a.total_cmp(b));
            let mut w = v.clone();
            assert_eq!(median(&mut w).to_bits(), sorted[v.len() / 2].to_bits(), "{v:?}");
        }
        assert_eq!(median(&mut []), 0.0);
    }
}
