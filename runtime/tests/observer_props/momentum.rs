//! The momentum residual (Euler and exact, held or interpolated torque, known external torque),
//! the dual-bandwidth pair, the energy residual and `wrench_torque` under hostile samples.

use nalgebra::DMatrix;
use proptest::prelude::*;
use resgen_runtime::observers::energy::EnergyObserver;
use resgen_runtime::observers::momentum::{
    Discretization, DualBandwidth, MomentumConfig, MomentumObserver, wrench_torque,
};
use resgen_runtime::spatial::Vec3;

use super::*;

fn discretization() -> impl Strategy<Value = Discretization> {
    prop_oneof![Just(Discretization::Exact), Just(Discretization::Euler)]
}

/// A configuration for `n` joints: mostly valid, now and then with a hostile gain, sample time or
/// friction coefficient, or a friction/actuation list of the wrong length.
fn momentum_config(n: usize) -> impl Strategy<Value = MomentumConfig> {
    let len = prop_oneof![9 => Just(n), 1 => 0..=n + 1];
    (
        prop::collection::vec(setting(0.1, 2000.0), n),
        setting(1e-4, 0.05),
        discretization(),
        len.prop_flat_map(|m| prop::collection::vec(friction(), m)),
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

fn config_ok(c: &MomentumConfig) -> bool {
    let n = c.gains.len();
    c.friction.len() == n
        && c.actuated.len() == n
        && c.gains.iter().all(|&k| positive(k))
        && positive(c.dt)
        && c.friction.iter().all(friction_ok)
}

/// A robot, a configuration and samples `[q, qd, tau_m, tau_known]` (`tau_known` often empty).
fn momentum_case() -> impl Strategy<Value = (usize, u64, MomentumConfig, Vec<Vec<Vec<f64>>>)> {
    (0..=4usize, 0..6u64).prop_flat_map(|(n, seed)| {
        let sample = (args(n, 4), any::<bool>()).prop_map(|(mut a, known)| {
            if !known {
                a[3].clear();
            }
            a
        });
        (Just(n), Just(seed), momentum_config(n), prop::collection::vec(sample, 1..40))
    })
}

fn snapshot(o: &MomentumObserver) -> Vec<u64> {
    let mut s = bits(o.residual().iter());
    s.extend(bits(o.momentum().iter()));
    s.push(o.kinetic_energy().to_bits());
    s
}

const NAMES: [&str; 4] = ["q", "qd", "tau_m", "tau_known"];

fn expected(a: &[Vec<f64>], n: usize) -> Expect {
    let known = if a[3].is_empty() { 0 } else { n };
    expect(&[("q", &a[0], n), ("qd", &a[1], n), ("tau_m", &a[2], n), ("tau_known", &a[3], known)])
}

proptest! {
    #![proptest_config(config(48))]

    #[test]
    fn momentum_observer_refuses_bad_samples_and_keeps_its_state((n, seed, cfg, samples) in momentum_case()) {
        let (_, mut d) = robot(n, seed);
        let made = MomentumObserver::new(cfg.clone());
        prop_assert_eq!(made.is_ok(), config_ok(&cfg), "{:?}", made.as_ref().err());
        let Ok(mut obs) = made else { return Ok(()) };
        let mut twin = obs.clone();
        for a in &samples {
            let before = snapshot(&obs);
            let want = expected(a, n);
            match obs.step(&mut d, &a[0], &a[1], &a[2], &a[3]) {
                Ok(_) => {
                    prop_assert_eq!(&want, &Expect::Accept);
                    prop_assert!(twin.step(&mut d, &a[0], &a[1], &a[2], &a[3]).is_ok());
                    let mut out: Vec<f64> = obs.residual().iter().chain(obs.momentum().iter()).copied().collect();
                    out.push(obs.kinetic_energy());
                    check_accepted(&obs, &out)?;
                }
                Err(e) => {
                    check_refusal(&e, &want, &NAMES)?;
                    check_clean(&obs)?;
                    prop_assert_eq!(snapshot(&obs), before);
                }
            }
            prop_assert_eq!(snapshot(&obs), snapshot(&twin));
        }
    }

    #[test]
    fn dual_bandwidth_steps_both_observers_or_neither(
        (n, seed, cfg, samples) in momentum_case(),
        k_low in setting(0.1, 100.0),
        k_high in setting(100.0, 1e6),
    ) {
        let (_, mut d) = robot(n, seed);
        let Ok(mut dual) = DualBandwidth::new(&cfg, k_low, k_high) else {
            prop_assert!(!(config_ok(&cfg) && positive(k_low) && positive(k_high)));
            return Ok(());
        };
        for a in &samples {
            let before = (snapshot(&dual.low), snapshot(&dual.high));
            match dual.step(&mut d, &a[0], &a[1], &a[2], &a[3]) {
                Ok(()) => {
                    prop_assert_eq!(expected(a, n), Expect::Accept);
                    let ratio = dual.transient_ratio(1e-9);
                    prop_assert!(!ratio.is_nan());
                }
                Err(e) => {
                    check_refusal(&e, &expected(a, n), &NAMES)?;
                    check_clean(&dual)?;
                    prop_assert_eq!((snapshot(&dual.low), snapshot(&dual.high)), before);
                }
            }
        }
    }

    #[test]
    fn energy_observer_refuses_bad_samples_and_keeps_its_state(
        (n, seed, cfg, samples) in momentum_case(),
        gain in setting(0.1, 1000.0),
        given in prop::collection::vec(prop_oneof![3 => Just(None), 1 => hostile().prop_map(Some)], 40),
    ) {
        let (_, mut d) = robot(n, seed);
        let made = EnergyObserver::new(gain, cfg.dt, cfg.discretization, cfg.friction.clone(), cfg.actuated.clone());
        let ok = cfg.friction.len() == n && positive(gain) && positive(cfg.dt) && cfg.friction.iter().all(friction_ok);
        prop_assert_eq!(made.is_ok(), ok, "{:?}", made.as_ref().err());
        let Ok(mut obs) = made else { return Ok(()) };
        let mut twin = obs.clone();
        for (a, t) in samples.iter().zip(&given) {
            let before = obs.residual().to_bits();
            let t_arg: Vec<f64> = t.iter().copied().collect();
            let want = expect(&[("q", &a[0], n), ("qd", &a[1], n), ("tau_m", &a[2], n), ("kinetic_energy", &t_arg, t_arg.len())]);
            match obs.step(&mut d, &a[0], &a[1], &a[2], &[], *t) {
                Ok(sigma) => {
                    prop_assert_eq!(&want, &Expect::Accept);
                    prop_assert_eq!(twin.step(&mut d, &a[0], &a[1], &a[2], &[], *t).map(f64::to_bits), Ok(sigma.to_bits()));
                    check_accepted(&obs, &[sigma])?;
                }
                Err(e) => {
                    check_refusal(&e, &want, &["q", "qd", "tau_m", "kinetic_energy"])?;
                    check_clean(&obs)?;
                    prop_assert_eq!(obs.residual().to_bits(), before);
                }
            }
            prop_assert_eq!(obs.residual().to_bits(), twin.residual().to_bits());
        }
    }

    #[test]
    fn wrench_torque_is_finite_or_refused(
        (n, seed) in (1..=4usize, 0..6u64),
        body in 0..6usize,
        q in arg(4),
        v in prop::collection::vec(hostile(), 9),
    ) {
        let (_, mut d) = robot(n, seed);
        let q: Vec<f64> = q.into_iter().take(n).collect();
        let (point, force, moment) = (Vec3::new(v[0], v[1], v[2]), Vec3::new(v[3], v[4], v[5]), Vec3::new(v[6], v[7], v[8]));
        let mut jac = DMatrix::zeros(6, n);
        let mut out = vec![0.0; n];
        match wrench_torque(&mut d, body, &point, &q, &force, &moment, &mut jac, &mut out) {
            Ok(()) => {
                prop_assert!(body < n && q.len() == n);
                prop_assert!(v.iter().chain(&q).all(|x| x.is_finite()));
                prop_assert!(out.iter().all(|x| x.is_finite()), "{out:?}");
            }
            Err(e) => {
                let malformed = body >= n || q.len() != n || v.iter().chain(&q).any(|x| !x.is_finite());
                prop_assert!(malformed || matches!(e, ObserverError::NonFinite { .. }), "{e:?}");
            }
        }
    }
}
