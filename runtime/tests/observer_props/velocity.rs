//! The reduced-order velocity observer (both integrations and interpolations, substeps, restarts
//! from a given estimate), the numerical differentiator and Theorem 1's model bounds and gain
//! under hostile samples.

use proptest::prelude::*;
use resgen_runtime::observers::velocity::{
    Integration, ModelBounds, NumericalDifferentiator, PositionInterpolation, VelocityEstimator, VelocityObserver,
    VelocityObserverConfig, theorem1_gain,
};

use super::*;

fn velocity_config(n: usize) -> impl Strategy<Value = VelocityObserverConfig> {
    (
        (setting(0.1, 1e4), setting(1e-4, 0.05), 0..4usize),
        prop_oneof![Just(Integration::ExponentialEuler), Just(Integration::ExponentialHeun)],
        prop_oneof![Just(PositionInterpolation::Linear), Just(PositionInterpolation::Quadratic)],
        prop::collection::vec(friction(), n),
        prop_oneof![9 => Just(n), 1 => 0..=n + 1].prop_flat_map(|m| prop::collection::vec(any::<bool>(), m)),
    )
        .prop_map(|((gain, dt, substeps), integration, interpolation, friction, actuated)| {
            VelocityObserverConfig { gain, dt, integration, interpolation, substeps, friction, actuated }
        })
}

fn config_ok(c: &VelocityObserverConfig) -> bool {
    c.actuated.len() == c.friction.len()
        && positive(c.gain)
        && positive(c.dt)
        && c.substeps >= 1
        && (c.gain * (c.dt / c.substeps as f64)).is_finite()
        && c.friction.iter().all(friction_ok)
}

/// A step `[q, tau_m]`, or (a one-element list) a restart from the estimate `qd0`.
fn velocity_case() -> impl Strategy<Value = (usize, u64, VelocityObserverConfig, Vec<Vec<Vec<f64>>>)> {
    (0..=4usize, 0..6u64).prop_flat_map(|(n, seed)| {
        let event = prop_oneof![12 => args(n, 2), 1 => arg(n).prop_map(|v| vec![v])];
        (Just(n), Just(seed), velocity_config(n), prop::collection::vec(event, 1..30))
    })
}

fn snapshot(o: &VelocityObserver) -> Vec<u64> {
    bits(o.estimate().iter().chain(o.model_acceleration().iter()))
}

proptest! {
    #![proptest_config(config(48))]

    #[test]
    fn velocity_observer_refuses_bad_samples_and_keeps_its_state((n, seed, cfg, events) in velocity_case()) {
        let (_, mut d) = robot(n, seed);
        let made = VelocityObserver::new(cfg.clone());
        prop_assert_eq!(made.is_ok(), config_ok(&cfg), "{:?}", made.as_ref().err());
        let Ok(mut obs) = made else { return Ok(()) };
        let mut twin = obs.clone();
        let mut z = vec![0.0; n];
        for a in &events {
            let before = snapshot(&obs);
            if let [qd0] = a.as_slice() {
                let want = expect(&[("qd0", qd0, n)]);
                match obs.reset_to(qd0) {
                    Ok(()) => {
                        prop_assert_eq!(&want, &Expect::Accept);
                        prop_assert!(twin.reset_to(qd0).is_ok());
                    }
                    Err(e) => {
                        check_refusal(&e, &want, &["qd0"])?;
                        prop_assert_eq!(snapshot(&obs), before);
                    }
                }
                continue;
            }
            let want = expect(&[("q", &a[0], n), ("tau_m", &a[1], n)]);
            match obs.step(&mut d, &a[0], &a[1]) {
                Ok(x) => {
                    prop_assert_eq!(&want, &Expect::Accept);
                    let x = x.clone();
                    prop_assert_eq!(twin.step(&mut d, &a[0], &a[1]).map(|v| bits(v.iter())), Ok(bits(x.iter())));
                    let out: Vec<f64> = x.iter().chain(obs.model_acceleration().iter()).copied().collect();
                    check_accepted(&obs, &out)?;
                    if obs.z_into(&mut z).is_ok() {
                        prop_assert!(z.iter().all(|v| v.is_finite()), "z = {z:?}");
                    }
                }
                Err(e) => {
                    check_refusal(&e, &want, &["q", "tau_m"])?;
                    check_clean(&obs)?;
                    prop_assert_eq!(snapshot(&obs), before);
                }
            }
            prop_assert_eq!(snapshot(&obs), snapshot(&twin));
        }
    }

    #[test]
    fn differentiator_refuses_bad_samples_and_keeps_its_state(
        (n, seed, samples) in (0..=4usize, 0..6u64).prop_flat_map(|(n, s)| (Just(n), Just(s), prop::collection::vec(args(n, 2), 1..40))),
        dt in setting(1e-4, 0.05),
        cutoff in prop_oneof![Just(None), setting(1.0, 1e4).prop_map(Some)],
        via_trait in any::<bool>(),
    ) {
        let (_, mut d) = robot(n, seed);
        let made = NumericalDifferentiator::new(n, dt, cutoff);
        prop_assert_eq!(made.is_ok(), positive(dt) && cutoff.is_none_or(positive));
        let Ok(mut diff) = made else { return Ok(()) };
        let mut twin = diff.clone();
        for a in &samples {
            let before = bits(diff.estimate().iter());
            let (result, want, names): (_, _, &[&str]) = if via_trait {
                let want = expect(&[("q", &a[0], n), ("tau_m", &a[1], n)]);
                (diff.step(&mut d, &a[0], &a[1]).map(|v| bits(v.iter())), want, &["q", "tau_m"])
            } else {
                (diff.step_positions(&a[0]).map(|v| bits(v.iter())), expect(&[("q", &a[0], n)]), &["q"])
            };
            match result {
                Ok(y) => {
                    prop_assert_eq!(&want, &Expect::Accept);
                    prop_assert_eq!(twin.step_positions(&a[0]).map(|v| bits(v.iter())), Ok(y));
                    let out: Vec<f64> = diff.estimate().iter().copied().collect();
                    check_accepted(&diff, &out)?;
                }
                Err(e) => {
                    check_refusal(&e, &want, names)?;
                    check_clean(&diff)?;
                    prop_assert_eq!(bits(diff.estimate().iter()), before);
                }
            }
            prop_assert_eq!(bits(diff.estimate().iter()), bits(twin.estimate().iter()));
        }
    }

    #[test]
    fn model_bounds_and_gain_are_finite_or_refused(
        (n, seed) in (0..=4usize, 0..6u64),
        samples in 0..4usize,
        v_max in prop_oneof![3 => 0.0..5.0f64, 1 => hostile()],
        eta in prop_oneof![3 => 0.01..5.0f64, 1 => hostile()],
    ) {
        let (robot, mut d) = robot(n, seed);
        let Ok(b) = ModelBounds::sample(&mut d, &robot, samples, seed) else {
            prop_assert!(samples == 0 || n == 0);
            return Ok(());
        };
        prop_assert!(b.lambda_min.is_finite() && b.lambda_min > 0.0 && b.lambda_max >= b.lambda_min && b.c0.is_finite());
        match theorem1_gain(&b, v_max, eta) {
            Ok(k) => prop_assert!(k.is_finite() && k > 0.0),
            Err(_) => {
                let k = (b.c0 * v_max + eta) / b.lambda_min;
                prop_assert!(!(v_max.is_finite() && v_max >= 0.0 && positive(eta) && k.is_finite()));
            }
        }
        if positive(eta) {
            let radius = b.attraction_radius(eta);
            prop_assert!(radius >= 0.0, "radius {radius} for {b:?}");
        }
    }
}
