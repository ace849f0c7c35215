//! Property tests of every checked-in generated crate under random finite and non-finite input
//! (ordinary values, huge and tiny ones, zeros, NaN, ±∞): its `ResidualObserver` never panics, a
//! refused step (`false`) leaves the observer exactly as it was and an accepted one leaves it
//! finite; its closed-form functions never panic and answer `None` for an index out of range;
//! and the runtime's momentum observer on its `Model` keeps a finite state.
//!
//! The case counts are moderate; `PROPTEST_CASES=<n>` sets them all for a long run, e.g.
//! `PROPTEST_CASES=20000 cargo test --release -p resgen-tests --test generated_props`.

use proptest::prelude::*;
use proptest::test_runner::Config;
use resgen_runtime::observers::Friction;
use resgen_runtime::observers::momentum::{Discretization, MomentumConfig, MomentumObserver};

/// Proptest configuration with `default` cases, or `PROPTEST_CASES` when set.
fn config(default: u32) -> Config {
    let cases = std::env::var("PROPTEST_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(default);
    Config { cases, ..Config::default() }
}

/// Any value a corrupted sample may hold: ordinary, huge, tiny, zero, NaN, ±∞, arbitrary bits.
fn hostile() -> impl Strategy<Value = f64> {
    prop_oneof![
        6 => -3.0..3.0f64,
        1 => prop_oneof![Just(0.0), Just(-0.0), Just(1e-300), Just(f64::MIN_POSITIVE)],
        2 => prop_oneof![
            Just(1e150),
            Just(-1e200),
            Just(1e300),
            Just(f64::MAX),
            Just(f64::MIN),
            (-300.0..300.0f64).prop_map(|e| 10f64.powf(e)),
        ],
        2 => prop_oneof![Just(f64::NAN), Just(f64::INFINITY), Just(f64::NEG_INFINITY)],
        1 => any::<f64>(),
    ]
}

/// An array of `N` values: all ordinary half of the time, else each [`hostile`].
fn sample<const N: usize>() -> impl Strategy<Value = [f64; N]> {
    let ordinary = prop::collection::vec(-3.0..3.0f64, N);
    let any = prop::collection::vec(hostile(), N);
    prop_oneof![ordinary, any].prop_map(|v| v.try_into().expect("length N"))
}

/// A positive setting in `lo..hi`, or now and then a hostile one.
fn setting(lo: f64, hi: f64) -> impl Strategy<Value = f64> {
    prop_oneof![9 => lo..hi, 1 => hostile()]
}

fn positive(v: f64) -> bool {
    v.is_finite() && v > 0.0
}

/// The observer's whole state, bit for bit (its `Debug` form: signed zeros told apart).
fn state<T: std::fmt::Debug>(o: &T) -> String {
    format!("{o:?}")
}

fn finite_state<T: std::fmt::Debug>(o: &T) -> bool {
    let s = state(o);
    !(s.contains("NaN") || s.contains("inf"))
}

macro_rules! generated_props {
    ($name:ident, $krate:ident) => {
        mod $name {
            use super::*;
            use $krate::{DOF, FRAMES, ResidualObserver};

            proptest! {
                #![proptest_config(config(64))]

                #[test]
                fn residual_observer_refuses_bad_samples_and_keeps_its_state(
                    gains in sample::<DOF>(),
                    energy_gain in setting(0.1, 500.0),
                    dt in setting(1e-4, 0.05),
                    friction in any::<bool>(),
                    steps in prop::collection::vec((sample::<DOF>(), sample::<DOF>(), sample::<DOF>()), 1..30),
                ) {
                    let gains = gains.map(|k| if k.abs() < 3.0 { 1.0 + 100.0 * k.abs() } else { k });
                    let made = ResidualObserver::new(gains, energy_gain, dt, friction);
                    let ok = positive(energy_gain) && positive(dt) && gains.iter().all(|&k| positive(k));
                    prop_assert_eq!(made.is_some(), ok);
                    let Some(mut obs) = made else { return Ok(()) };
                    for (q, qd, tau) in &steps {
                        let before = state(&obs);
                        let finite_input = q.iter().chain(qd).chain(tau).all(|v| v.is_finite());
                        if obs.step(q, qd, tau) {
                            prop_assert!(finite_input);
                            prop_assert!(obs.residual().iter().all(|v| v.is_finite()));
                            prop_assert!(obs.energy_residual().is_finite());
                            prop_assert!(finite_state(&obs), "{:?}", obs);
                        } else {
                            prop_assert_eq!(state(&obs), before);
                        }
                    }
                }

                #[test]
                fn closed_form_functions_never_panic(q in sample::<DOF>(), qd in sample::<DOF>(), qdd in sample::<DOF>(), point in sample::<3>(), index in 0..FRAMES.max(DOF) + 3) {
                    let _ = $krate::mass_matrix(&q);
                    let _ = $krate::coriolis_matrix(&q, &qd);
                    let _ = $krate::coriolis_vector(&q, &qd);
                    let _ = $krate::coriolis_transpose_qd(&q, &qd);
                    let _ = $krate::gravity(&q);
                    let _ = $krate::beta(&q, &qd);
                    let _ = $krate::inverse_dynamics(&q, &qd, &qdd);
                    let _ = $krate::kinetic_energy(&q, &qd);
                    let _ = $krate::potential_energy(&q);
                    let _ = $krate::residual_terms(&q, &qd);
                    prop_assert_eq!($krate::frame_pose(index, &q).is_some(), index < FRAMES);
                    prop_assert_eq!($krate::frame_jacobian(index, &q).is_some(), index < FRAMES);
                    prop_assert_eq!($krate::body_pose(index, &q).is_some(), index < DOF);
                    prop_assert_eq!($krate::point_jacobian(index, &point, &q).is_some(), index < DOF);
                }

                #[test]
                fn momentum_observer_on_the_generated_model_keeps_a_finite_state(
                    steps in prop::collection::vec((sample::<DOF>(), sample::<DOF>(), sample::<DOF>()), 1..20),
                ) {
                    let cfg = MomentumConfig {
                        gains: vec![100.0; DOF],
                        dt: 1e-3,
                        discretization: Discretization::Exact,
                        friction: vec![Friction { viscous: 0.5, coulomb: 0.2, smoothing: 0.0 }; DOF],
                        actuated: vec![true; DOF],
                        torque_hold: true,
                    };
                    let mut obs = MomentumObserver::new(cfg).expect("valid configuration");
                    let mut model = $krate::Model;
                    let observed = |o: &MomentumObserver| format!("{:?} {:?} {:?}", o.residual(), o.momentum(), o.kinetic_energy());
                    for (q, qd, tau) in &steps {
                        let before = observed(&obs);
                        match obs.step(&mut model, q, qd, tau, &[]) {
                            Ok(r) => prop_assert!(r.iter().all(|v| v.is_finite())),
                            Err(_) => prop_assert_eq!(observed(&obs), before),
                        }
                        prop_assert!(!state(&obs).contains("NaN"), "{:?}", obs);
                    }
                }
            }
        }
    };
}

generated_props!(double_pendulum, resgen_double_pendulum);
generated_props!(panda, resgen_panda);
generated_props!(puma560, resgen_puma560);
generated_props!(ur5, resgen_ur5);
generated_props!(yumi_left, resgen_yumi_left);

/// A motor torque of 1e308 held over a sample with `q̇ = 3`: the motor power overflows, so the
/// generated observer refuses the step instead of taking `σ = ∞`.
#[test]
fn generated_observer_refuses_an_energy_residual_that_overflows() {
    use resgen_double_pendulum::{DOF, ResidualObserver};
    let mut obs = ResidualObserver::new([100.0; DOF], 50.0, 1e-3, false).expect("valid");
    assert!(obs.step(&[0.1; DOF], &[3.0; DOF], &[1e308; DOF]));
    let before = obs;
    assert!(!obs.step(&[0.1; DOF], &[3.0; DOF], &[0.0; DOF]));
    assert_eq!(obs, before);
    assert!(obs.energy_residual().is_finite());
}

/// The smallest normal sample time: a momentum change divided by it overflows the momentum
/// residual, so the step is refused and the residual stays finite.
#[test]
fn generated_observer_refuses_a_momentum_residual_that_overflows() {
    use resgen_panda::{DOF, ResidualObserver};
    let mut obs = ResidualObserver::new([100.0; DOF], 50.0, f64::MIN_POSITIVE, true).expect("valid");
    assert!(obs.step(&[0.1; DOF], &[0.5; DOF], &[1.0; DOF]));
    let before = obs;
    assert!(!obs.step(&[0.1; DOF], &[50.0; DOF], &[1.0; DOF]));
    assert_eq!(obs, before);
    assert!(obs.residual().iter().all(|v| v.is_finite()));
}
