//! Property tests over every observer: random robots from `sample_models::random_tree` (0 to 4
//! joints, fixed seeds) and random sequences of samples mixing ordinary values, huge and tiny
//! finite ones, zeros, NaN, ±∞ and wrong lengths. After every call: no panic; a malformed input is
//! refused with the error naming it; a refused call leaves the observer as it was (its accessors
//! are bit-for-bit those of a twin that never saw the refused samples, and both keep agreeing on
//! every later sample); no call leaves a NaN anywhere in the observer (scratch buffers included),
//! and an accepted call gives finite outputs.
//!
//! The case counts are moderate; `PROPTEST_CASES=<n>` sets them all for a long run.
//!
//! * [`momentum`] — the momentum residual (both discretizations, dual bandwidth, known torque),
//!   the energy residual and `wrench_torque`;
//! * [`thresholds`] — constant/exponential thresholds, isolation, and seed 004's model torque,
//!   detector and calibration;
//! * [`velocity`] — the velocity observer, the differentiator and Theorem 1's bounds;
//! * [`contact`] — the contact estimator chain and the contact particle filter;
//! * [`regressions`] — one fixed case per fault these properties found.

mod contact;
mod momentum;
mod regressions;
mod thresholds;
mod velocity;

use proptest::prelude::*;
use proptest::test_runner::Config;
use resgen_runtime::observers::{Friction, ObserverError};
use resgen_runtime::sample_models::{TreeOptions, random_tree};
use resgen_runtime::{Robot, RuntimeDynamics};

/// Proptest configuration with `default` cases, or `PROPTEST_CASES` when set.
pub fn config(default: u32) -> Config {
    let cases = std::env::var("PROPTEST_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(default);
    Config { cases, ..Config::default() }
}

/// The random robot `n` joints, seed `seed`, and its numeric dynamics.
pub fn robot(n: usize, seed: u64) -> (Robot, RuntimeDynamics) {
    let robot = random_tree(n, seed, TreeOptions::default()).expect("random trees are valid");
    let dynamics = RuntimeDynamics::new(robot.clone());
    (robot, dynamics)
}

/// An ordinary value (what a sensor gives).
pub fn moderate() -> impl Strategy<Value = f64> {
    -3.0..3.0f64
}

/// Any value a corrupted sample may hold: ordinary, huge, tiny, zero, NaN, ±∞, arbitrary bits.
pub fn hostile() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => moderate(),
        1 => prop_oneof![Just(0.0), Just(-0.0), Just(1e-300), Just(-5e-324), Just(f64::MIN_POSITIVE)],
        2 => prop_oneof![
            Just(1e150),
            Just(-1e150),
            Just(1e300),
            Just(-1e300),
            Just(f64::MAX),
            Just(f64::MIN),
            (-300.0..300.0f64).prop_map(|e| 10f64.powf(e)),
        ],
        2 => prop_oneof![Just(f64::NAN), Just(f64::INFINITY), Just(f64::NEG_INFINITY), Just(-f64::NAN)],
        1 => any::<f64>(),
    ]
}

/// An argument of nominal length `n`: ordinary, hostile, or of a wrong length.
pub fn arg(n: usize) -> impl Strategy<Value = Vec<f64>> {
    prop_oneof![
        5 => prop::collection::vec(moderate(), n),
        4 => prop::collection::vec(hostile(), n),
        1 => prop::collection::vec(hostile(), 0..=n + 2),
    ]
}

/// `k` arguments of length `n`: all ordinary half of the time (the observer runs), else each
/// drawn by [`arg`].
pub fn args(n: usize, k: usize) -> impl Strategy<Value = Vec<Vec<f64>>> {
    prop_oneof![
        1 => prop::collection::vec(prop::collection::vec(moderate(), n), k),
        1 => prop::collection::vec(arg(n), k),
    ]
}

/// A positive setting (gain, sample time) in `lo..hi`, or now and then a hostile one.
pub fn setting(lo: f64, hi: f64) -> impl Strategy<Value = f64> {
    prop_oneof![9 => lo..hi, 1 => hostile()]
}

/// A friction model, now and then with a hostile coefficient.
pub fn friction() -> impl Strategy<Value = Friction> {
    let coef = || prop_oneof![9 => 0.0..1.0f64, 1 => hostile()];
    (coef(), coef(), prop_oneof![Just(0.0), 0.0..0.1f64, hostile()])
        .prop_map(|(viscous, coulomb, smoothing)| Friction { viscous, coulomb, smoothing })
}

/// Whether a friction model is valid: every coefficient finite and ≥ 0.
pub fn friction_ok(f: &Friction) -> bool {
    [f.viscous, f.coulomb, f.smoothing].iter().all(|v| v.is_finite() && *v >= 0.0)
}

/// Whether `v` is a positive finite number.
pub fn positive(v: f64) -> bool {
    v.is_finite() && v > 0.0
}

/// What a step must answer for its arguments `(name, value, expected length)`, checked in order:
/// the first wrong length, else the first non-finite entry, else acceptance (or a refusal by the
/// model, which names no argument).
#[derive(Clone, Debug, PartialEq)]
pub enum Expect {
    /// Well-formed.
    Accept,
    /// A wrong length of the argument.
    Dimension(&'static str),
    /// A non-finite entry of the argument, at the index.
    NonFinite(&'static str, usize),
}

/// The answer due to the arguments (see [`Expect`]).
pub fn expect(args: &[(&'static str, &[f64], usize)]) -> Expect {
    if let Some((name, _, _)) = args.iter().find(|(_, v, n)| v.len() != *n) {
        return Expect::Dimension(name);
    }
    for (name, v, _) in args {
        if let Some(i) = v.iter().position(|x| !x.is_finite()) {
            return Expect::NonFinite(name, i);
        }
    }
    Expect::Accept
}

/// Checks a refusal against what the arguments call for: the named argument for a malformed one;
/// for well-formed arguments, a non-finite model value or result naming no argument.
pub fn check_refusal(e: &ObserverError, expected: &Expect, names: &[&str]) -> Result<(), TestCaseError> {
    match (expected, e) {
        (Expect::Dimension(name), ObserverError::Dimension(d)) => prop_assert_eq!(d.input, *name),
        (Expect::NonFinite(name, i), ObserverError::NonFinite { input, index }) => {
            prop_assert_eq!((*input, *index), (*name, *i));
        }
        (Expect::Accept, ObserverError::NonFinite { input, .. }) => {
            prop_assert!(!names.contains(input), "well-formed argument `{input}` refused");
        }
        _ => prop_assert!(false, "expected {expected:?}, got {e:?}"),
    }
    Ok(())
}

/// Bit patterns of a state's values (NaN-safe, signed zeros told apart).
pub fn bits<'a>(xs: impl IntoIterator<Item = &'a f64>) -> Vec<u64> {
    xs.into_iter().map(|v| v.to_bits()).collect()
}

/// Checks that an accepted step left finite outputs and no NaN anywhere in the observer.
pub fn check_accepted<T: std::fmt::Debug>(observer: &T, outputs: &[f64]) -> Result<(), TestCaseError> {
    prop_assert!(outputs.iter().all(|v| v.is_finite()), "non-finite output after an accepted step: {outputs:?}");
    check_clean(observer)
}

/// Checks that no NaN is left anywhere in the observer, scratch buffers included (after a
/// refused step too).
pub fn check_clean<T: std::fmt::Debug>(observer: &T) -> Result<(), TestCaseError> {
    let dump = format!("{observer:?}");
    prop_assert!(!dump.contains("NaN"), "NaN in the observer: {dump}");
    Ok(())
}
