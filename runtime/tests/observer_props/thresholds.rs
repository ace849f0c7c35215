//! Constant and exponential thresholds, the combined rule, isolation, and seed 004's model torque
//! `ĥ`, velocity detector and calibration under hostile values.

use proptest::prelude::*;
use resgen_runtime::observers::isolation::{colliding_bodies, faulty_actuators};
use resgen_runtime::observers::momentum::{Discretization, MomentumConfig};
use resgen_runtime::observers::threshold::{Threshold, combined};
use resgen_runtime::observers::velocity_threshold::{
    CalibrationData, CalibrationOptions, JointThresholds, ModelTorque, VelocityBin, VelocityDetector,
    VelocityThresholds,
};

use super::*;

fn threshold(n: usize) -> impl Strategy<Value = Threshold> {
    let value = || prop_oneof![8 => 0.0..2.0f64, 1 => hostile()];
    let len = prop_oneof![8 => Just(n), 1 => 0..=n + 1];
    prop_oneof![
        len.clone().prop_flat_map(move |m| prop::collection::vec(value(), m)).prop_map(Threshold::Constant),
        (len, prop_oneof![4 => -2.0..2.0f64, 1 => hostile()], prop_oneof![4 => 0.0..50.0f64, 1 => hostile()])
            .prop_flat_map(move |(m, b, c)| {
                (prop::collection::vec(value(), m), Just(b), Just(c), prop::collection::vec(value(), m))
            })
            .prop_map(|(amplitude, b, c, floor)| Threshold::Exponential { amplitude, b, c, floor }),
    ]
}

fn threshold_ok(th: &Threshold, n: usize) -> bool {
    let nonneg = |v: &f64| v.is_finite() && *v >= 0.0;
    match th {
        Threshold::Constant(e) => e.len() == n && e.iter().all(nonneg),
        Threshold::Exponential { amplitude, b, c, floor } => {
            amplitude.len() == n
                && floor.len() == n
                && b.is_finite()
                && nonneg(c)
                && amplitude.iter().zip(floor).all(|(a, f)| nonneg(a) && nonneg(f) && (a * b.exp() + f).is_finite())
        }
    }
}

proptest! {
    #![proptest_config(config(256))]

    #[test]
    fn thresholds_are_checked_and_fail_safe(
        (n, th) in (0..=5usize).prop_flat_map(|n| (Just(n), threshold(n))),
        r in arg(5),
        t in prop_oneof![3 => 0.0..2.0f64, 1 => hostile()],
        sigma in hostile(),
        sigma_threshold in hostile(),
    ) {
        prop_assert_eq!(th.check(n).is_ok(), threshold_ok(&th, n), "{:?}", th.check(n));
        for i in 0..r.len() + 2 {
            let e = th.exceeded(&r, i, t);
            match r.get(i) {
                // A NaN residual, threshold or time never hides a collision.
                Some(v) => prop_assert_eq!(e, v.abs() > th.at(i, t) || v.is_nan() || th.at(i, t).is_nan()),
                None => prop_assert!(!e),
            }
        }
        let any = (0..r.len()).any(|i| th.exceeded(&r, i, t));
        prop_assert_eq!(th.any_exceeded(&r, t), any);
        prop_assert_eq!(combined(&r, &th, sigma, sigma_threshold, t), (sigma.abs() > sigma_threshold || sigma.is_nan() || sigma_threshold.is_nan()) && any);
        if threshold_ok(&th, n) && t.is_finite() && t >= 0.0 {
            for i in 0..n {
                let eps = th.at(i, t);
                prop_assert!(eps.is_finite() && eps >= 0.0, "ε_{i}({t}) = {eps}");
            }
        }
    }

    #[test]
    fn isolation_never_panics_and_keeps_only_the_deepest(
        (n, seed) in (0..=5usize, 0..6u64),
        exceeded in prop::collection::vec(any::<bool>(), 0..8),
    ) {
        let (robot, _) = robot(n, seed);
        let bodies = colliding_bodies(&robot, &exceeded);
        for &b in &bodies {
            prop_assert!(b < n && exceeded[b]);
            prop_assert!(!(b + 1..n.min(exceeded.len())).any(|d| exceeded[d] && robot.is_ancestor_or_self(b, d)));
        }
        let faulty = faulty_actuators(&exceeded);
        prop_assert_eq!(faulty, (0..exceeded.len()).filter(|&i| exceeded[i]).collect::<Vec<_>>());
    }
}

fn observer_config(n: usize) -> impl Strategy<Value = MomentumConfig> {
    (
        prop::collection::vec(setting(0.1, 2000.0), n),
        setting(1e-4, 0.05),
        prop_oneof![Just(Discretization::Exact), Just(Discretization::Euler)],
        prop::collection::vec(friction(), n),
        prop::collection::vec(any::<bool>(), n),
        any::<bool>(),
    )
        .prop_map(|(gains, dt, discretization, friction, actuated, torque_hold)| MomentumConfig {
            gains,
            dt,
            discretization,
            friction,
            actuated,
            torque_hold,
        })
}

fn model_torque_case() -> impl Strategy<Value = (usize, MomentumConfig, Vec<Vec<Vec<f64>>>)> {
    (0..=4usize).prop_flat_map(|n| {
        let sample = (args(n, 4), any::<bool>()).prop_map(|(mut a, known)| {
            if !known {
                a[3].clear();
            }
            a
        });
        (Just(n), observer_config(n), prop::collection::vec(sample, 1..40))
    })
}

/// Thresholds of `n` joints, mostly valid (some with huge values), now and then malformed.
fn velocity_thresholds(n: usize) -> impl Strategy<Value = Result<VelocityThresholds, String>> {
    let value = || prop_oneof![8 => -1.0..1.0f64, 1 => hostile()];
    let bin = (value(), value(), value(), value(), 0..50usize).prop_map(|(fme, slope, a, b, samples)| VelocityBin {
        fme,
        slope,
        lower: a.min(b),
        upper: a.max(b),
        samples,
    });
    let joint = (setting(0.1, 2000.0), value(), setting(0.01, 1.0), -20..20i64, prop::collection::vec(bin, 1..6))
        .prop_map(|(gain, gamma, w, first, bins)| JointThresholds::new(gain, gamma, w, first, bins));
    (
        setting(1e-4, 0.05),
        prop_oneof![Just(Discretization::Exact), Just(Discretization::Euler)],
        any::<bool>(),
        prop::collection::vec(joint, n),
    )
        .prop_map(|(dt, disc, friction, joints)| {
            let joints = joints.into_iter().collect::<Result<Vec<_>, _>>().map_err(|e| e.to_string())?;
            VelocityThresholds::new(dt, disc, friction, joints).map_err(|e| e.to_string())
        })
}

fn detector_snapshot(d: &VelocityDetector) -> Vec<u64> {
    let mut s = bits(d.filtered_fme().iter().chain(d.compensated()).chain(d.lower()).chain(d.upper()));
    s.extend(d.exceeded().iter().map(|&e| u64::from(e)));
    s
}

proptest! {
    #![proptest_config(config(64))]

    #[test]
    fn model_torque_refuses_bad_samples_and_keeps_its_state((n, cfg, samples) in model_torque_case()) {
        let made = ModelTorque::new(&cfg);
        let ok = cfg.gains.iter().all(|&k| positive(k)) && positive(cfg.dt) && cfg.friction.iter().all(friction_ok);
        prop_assert_eq!(made.is_ok(), ok, "{:?}", made.as_ref().err());
        let Ok(mut hh) = made else { return Ok(()) };
        let mut twin = hh.clone();
        for a in &samples {
            let before = bits(hh.value());
            let known = if a[3].is_empty() { 0 } else { n };
            let want = expect(&[("r", &a[0], n), ("qd", &a[1], n), ("tau_m", &a[2], n), ("tau_known", &a[3], known)]);
            match hh.step(&a[0], &a[1], &a[2], &a[3]) {
                Ok(h) => {
                    prop_assert_eq!(&want, &Expect::Accept);
                    let h = h.to_vec();
                    prop_assert_eq!(twin.step(&a[0], &a[1], &a[2], &a[3]).map(<[f64]>::to_vec), Ok(h.clone()));
                    check_accepted(&hh, &h)?;
                }
                Err(e) => {
                    check_refusal(&e, &want, &["r", "qd", "tau_m", "tau_known"])?;
                    check_clean(&hh)?;
                    prop_assert_eq!(bits(hh.value()), before);
                }
            }
            prop_assert_eq!(bits(hh.value()), bits(twin.value()));
        }
    }

    #[test]
    fn velocity_detector_refuses_bad_samples_and_keeps_its_state(
        (n, th, samples) in (1..=4usize).prop_flat_map(|n| (Just(n), velocity_thresholds(n), prop::collection::vec(args(n, 3), 1..40))),
    ) {
        let Ok(th) = th else { return Ok(()) };
        let mut det = th.detector();
        let mut twin = det.clone();
        for a in &samples {
            let before = detector_snapshot(&det);
            let want = expect(&[("r", &a[0], n), ("qd", &a[1], n), ("h", &a[2], n)]);
            match det.step(&a[0], &a[1], &a[2]) {
                Ok(_) => {
                    prop_assert_eq!(&want, &Expect::Accept);
                    prop_assert!(twin.step(&a[0], &a[1], &a[2]).is_ok());
                    let out: Vec<f64> =
                        det.filtered_fme().iter().chain(det.compensated()).chain(det.lower()).chain(det.upper()).copied().collect();
                    check_accepted(&det, &out)?;
                }
                Err(e) => {
                    check_refusal(&e, &want, &["r", "qd", "h"])?;
                    check_clean(&det)?;
                    prop_assert_eq!(detector_snapshot(&det), before);
                }
            }
            prop_assert_eq!(detector_snapshot(&det), detector_snapshot(&twin));
        }
    }

    #[test]
    fn calibration_gives_valid_thresholds_or_an_error(
        (n, cfg, samples) in (1..=3usize).prop_flat_map(|n| (Just(n), observer_config(n), prop::collection::vec(args(n, 3), 0..80))),
        resolution in setting(0.01, 1.0),
        min_samples in 0..6usize,
        margins in (prop_oneof![3 => 0.0..0.1f64, 1 => hostile()], prop_oneof![3 => 0.0..1.0f64, 1 => hostile()]),
        flags in (any::<bool>(), any::<bool>(), 0..3usize),
    ) {
        let Ok(mut data) = CalibrationData::new(&cfg) else {
            prop_assert!(!(cfg.gains.iter().all(|&k| positive(k)) && positive(cfg.dt)));
            return Ok(());
        };
        for (k, a) in samples.iter().enumerate() {
            let len = data.len();
            let want = expect(&[("qd", &a[0], n), ("r", &a[1], n), ("h", &a[2], n)]);
            match data.push(&a[0], &a[1], &a[2]) {
                Ok(()) => prop_assert_eq!(&want, &Expect::Accept),
                Err(e) => {
                    check_refusal(&e, &want, &["qd", "r", "h"])?;
                    prop_assert_eq!(data.len(), len);
                }
            }
            if k % 17 == 16 {
                data.new_run();
            }
        }
        let options = CalibrationOptions {
            resolution,
            min_samples,
            fit_gamma: flags.0,
            slopes: flags.1,
            spread: flags.2,
            margin: margins.0,
            relative_margin: margins.1,
        };
        if let Ok(th) = VelocityThresholds::calibrate(&data, &options) {
            // Every calibrated table passes the checks of a table read from a file.
            for j in th.joints() {
                let again = JointThresholds::new(j.gain(), j.gamma(), j.bin_width(), j.first_bin(), j.bins().to_vec());
                prop_assert!(again.is_ok(), "{:?}", again);
            }
        }
    }
}
