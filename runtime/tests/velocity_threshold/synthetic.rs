//! Calibration on synthetic data with a known `γ` and a known piecewise-linear friction error,
//! and `ĥ` against a second observer.

use super::*;

/// A friction error with a Coulomb jump at 0, a viscous part and kinks at ±0.5 rad/s.
pub(super) fn known_fme(v: f64) -> f64 {
    -0.5 * v.signum() - 0.3 * v + 0.4 * (v.abs() - 0.5).max(0.0)
}

pub(super) const SYN_GAIN: f64 = 40.0;
pub(super) const SYN_GAMMA: [f64; 2] = [0.012, -0.03];

pub(super) fn syn_config(discretization: Discretization) -> MomentumConfig {
    let mut cfg = MomentumConfig::new(2, SYN_GAIN, DT);
    cfg.discretization = discretization;
    cfg
}

/// Per sample `(q̇, r, ĥ)` with `r = γ ĥ + K/(s+K) τ_fme(q̇)`, the filter discretized as the
/// module documents for a model term.
pub(super) fn synthetic(discretization: Discretization, seconds: f64) -> Vec<([f64; 2], [f64; 2], [f64; 2])> {
    let (alpha, kt) = ((-SYN_GAIN * DT).exp(), SYN_GAIN * DT);
    let (mut f, mut x_prev) = ([0.0; 2], [0.0; 2]);
    let steps = (seconds / DT) as usize;
    (0..=steps)
        .map(|k| {
            let t = k as f64 * DT;
            let qd =
                [1.1 * (1.3 * t).sin() + 0.15 * (5.1 * t).sin(), 0.9 * (0.9 * t + 0.4).cos() - 0.2 * (3.7 * t).sin()];
            let h = [3.0 * (0.7 * t).sin() + (2.3 * t).cos(), 2.0 * (1.1 * t).cos() - 0.5];
            let mut r = [0.0; 2];
            for i in 0..2 {
                let x = known_fme(qd[i]);
                if k > 0 {
                    f[i] = match discretization {
                        Discretization::Exact => alpha * f[i] + (1.0 - alpha) * 0.5 * (x_prev[i] + x),
                        Discretization::Euler => (1.0 - kt) * f[i] + kt * x_prev[i],
                    };
                }
                x_prev[i] = x;
                r[i] = SYN_GAMMA[i] * h[i] + f[i];
            }
            (qd, r, h)
        })
        .collect()
}

pub(super) fn to_data(discretization: Discretization, samples: &[([f64; 2], [f64; 2], [f64; 2])]) -> CalibrationData {
    let mut data = CalibrationData::new(&syn_config(discretization)).unwrap();
    for (qd, r, h) in samples {
        data.push(qd, r, h).unwrap();
    }
    data
}

pub(super) fn synthetic_thresholds() -> VelocityThresholds {
    let data = to_data(Discretization::Exact, &synthetic(Discretization::Exact, 30.0));
    VelocityThresholds::calibrate(&data, &CalibrationOptions { resolution: 0.1, margin: 1e-3, ..Default::default() })
        .unwrap()
}

#[test]
fn calibration_recovers_a_known_piecewise_linear_friction_error_and_gamma() {
    for disc in [Discretization::Exact, Discretization::Euler] {
        let data = to_data(disc, &synthetic(disc, 60.0));
        assert_eq!((data.dof(), data.len()), (2, 60_001));
        let opts = CalibrationOptions { resolution: 0.1, ..Default::default() };
        let th = VelocityThresholds::calibrate(&data, &opts).unwrap();
        assert_eq!((th.dof(), th.dt(), th.discretization()), (2, DT, disc));
        for (i, j) in th.joints().iter().enumerate() {
            assert_eq!((j.gain(), j.bin_width()), (SYN_GAIN, 0.1));
            assert!((j.gamma() - SYN_GAMMA[i]).abs() < 1e-7, "{disc:?} joint {i}: γ = {}", j.gamma());
            let edges = j.edges();
            assert_eq!(edges.len(), j.bins().len() + 1);
            // q̇ = 0 is an edge: the Coulomb jump is recovered on both sides of it.
            assert!(edges.contains(&0.0));
            assert!((j.fme(1e-9) + 0.5).abs() < 1e-6 && (j.fme(-1e-9) - 0.5).abs() < 1e-6);
            let (lo, hi) = (edges[0], edges[edges.len() - 1]);
            let worst = (0..400)
                .map(|m| lo + (hi - lo) * (m as f64 + 0.37) / 400.0)
                .map(|v| (j.fme(v) - known_fme(v)).abs())
                .fold(0.0, f64::max);
            assert!(worst < 1e-6, "{disc:?} joint {i}: |τ̂_fme − τ_fme| up to {worst:e}");
            // An exact model leaves (almost) nothing to the bounds of eq. (28).
            let (l, u) = j.envelope();
            assert!(l <= 0.0 && u >= 0.0 && u - l < 1e-6, "{disc:?} joint {i}: band [{l:e}, {u:e}]");
            assert!(j.bins().iter().all(|b| b.lower <= b.upper));
            assert_eq!(j.bins().iter().map(|b| b.samples).sum::<usize>(), data.len());
            // Outside the calibrated range: the outermost affine piece and the envelope.
            assert!((j.fme(hi + 0.05) - known_fme(hi + 0.05)).abs() < 1e-6);
            assert_eq!(j.band(hi + 1.0), j.envelope());
            assert_eq!(j.bin_index(hi + 1.0), None);
        }
        // The paper's quantized (piecewise-constant) function: within half a bin of slope.
        let flat = VelocityThresholds::calibrate(&data, &CalibrationOptions { slopes: false, ..opts }).unwrap();
        for j in flat.joints() {
            assert!(j.bins().iter().all(|b| b.slope == 0.0));
            for m in 0..200 {
                let v = -0.8 + 1.6 * (m as f64 + 0.5) / 200.0;
                assert!((j.fme(v) - known_fme(v)).abs() < 0.05, "flat τ̂_fme({v}) = {}", j.fme(v));
            }
        }
        // Without γ the model term is left to the bounds.
        let no_gamma = VelocityThresholds::calibrate(&data, &CalibrationOptions { fit_gamma: false, ..opts }).unwrap();
        assert!(no_gamma.joints().iter().all(|j| j.gamma() == 0.0));
        assert!(no_gamma.joint(0).unwrap().envelope().1 > 0.01);
    }
}

#[test]
fn sparse_bins_continue_the_nearest_piece_with_envelope_bounds() {
    // Joint 0 mostly within ±0.6 rad/s, with a 5-sample excursion to 1.23 rad/s.
    let cfg = MomentumConfig::new(1, SYN_GAIN, DT);
    let mut data = CalibrationData::new(&cfg).unwrap();
    for k in 0..20_000 {
        let t = k as f64 * DT;
        let v = if (10_000..10_005).contains(&k) { 1.23 } else { 0.6 * (1.7 * t).sin() };
        // A residual bounded by ±0.01 that does not depend on velocity.
        data.push(&[v], &[0.01 * (37.0 * t).sin()], &[0.0]).unwrap();
    }
    let th =
        VelocityThresholds::calibrate(&data, &CalibrationOptions { resolution: 0.1, ..Default::default() }).unwrap();
    let j = th.joint(0).unwrap();
    let b = j.bin_index(1.23).unwrap();
    assert_eq!(j.bins()[b].samples, 5);
    assert!(j.bins()[b - 1].samples == 0 && j.bins()[b - 7].samples >= 20);
    let (l, u) = j.band(1.23);
    assert!(l <= j.envelope().0 && u >= j.envelope().1);
    // The sparse bin continues the affine piece of the last well-sampled bin.
    let last = j.bins().iter().rposition(|b| b.samples >= 20).unwrap();
    let piece = |v: f64| j.bins()[last].fme + j.bins()[last].slope * (v - j.center(last));
    assert!((j.fme(1.23) - piece(1.23)).abs() < 1e-12);
    // No γ column without ĥ.
    assert_eq!(j.gamma(), 0.0);
    // The envelope covers the residual.
    assert!(j.envelope().0 < -0.009 && j.envelope().1 > 0.009);
}

#[test]
fn detector_replays_the_calibration_log_without_alarm_and_catches_a_small_torque() {
    let samples = synthetic(Discretization::Exact, 30.0);
    let th = synthetic_thresholds();
    let mut det = th.detector();
    assert_eq!(det.dof(), 2);
    for (qd, r, h) in &samples {
        assert!(!det.step(r, qd, h).unwrap().iter().any(|&e| e));
        // (31)–(32) from the pure function agree with the detector's state.
        for i in 0..2 {
            let (l, u) = th.bounds(i, qd[i], h[i], det.filtered_fme()[i]);
            let (dl, du) = det.bounds(i);
            assert!((l - dl).abs() < 1e-12 && (u - du).abs() < 1e-12);
            assert!(dl <= r[i] && r[i] <= du);
            assert!((det.compensated()[i]).abs() < 2e-3);
        }
    }
    assert_eq!(th.bounds(5, 0.0, 0.0, 0.0), (f64::NEG_INFINITY, f64::INFINITY));
    // A 5 mN·m external torque on joint 1 from t = 10 s, through the observer's filter.
    det.reset();
    let alpha = (-SYN_GAIN * DT).exp();
    let mut bump = 0.0;
    let mut first = None;
    for (k, (qd, r, h)) in samples.iter().enumerate() {
        let t = k as f64 * DT;
        if k > 0 {
            bump = alpha * bump + (1.0 - alpha) * if t > 10.0 + 1e-9 { 5e-3 } else { 0.0 };
        }
        let r = [r[0], r[1] + bump];
        let e = det.step(&r, qd, h).unwrap();
        assert!(!e[0]);
        if e[1] && first.is_none() {
            first = Some(t);
        }
        if t < 10.0 {
            assert!(!det.any_exceeded());
        }
    }
    let t = first.expect("detected");
    eprintln!("5 mN·m step on a 1 mN·m-margin band: detected after {:.0} ms", (t - 10.0) * 1e3);
    assert!(t > 10.0 && t < 10.03, "detected at {t}");
}

// ---------------------------------------------------------------------------------------------
// ĥ of eq. (22)
// ---------------------------------------------------------------------------------------------

#[test]
fn model_torque_equals_a_second_observer_without_torque_and_friction() {
    let desc = description();
    let plant = desc.build().unwrap();
    let contact = Contact {
        rise: 0.0,
        body: 3,
        point: plant.bodies()[3].inertia.com().unwrap(),
        force: resgen_runtime::spatial::Vec3::new(3.0, -2.0, 1.0),
        start: 0.2,
        end: 0.35,
    };
    let log = simulate(&plant, &plant, &scenario(0.5, validation_reference(), vec![contact])).unwrap();
    for (disc, hold) in [(Discretization::Exact, true), (Discretization::Exact, false), (Discretization::Euler, true)] {
        let mut cfg = observer_config();
        cfg.discretization = disc;
        cfg.torque_hold = hold;
        cfg.actuated[6] = false;
        let mut bare = cfg.clone();
        bare.friction = vec![Friction::NONE; 7];
        let mut obs = MomentumObserver::new(cfg.clone()).unwrap();
        let mut reference = MomentumObserver::new(bare).unwrap();
        let mut hh = ModelTorque::new(&cfg).unwrap();
        assert_eq!(hh.dof(), 7);
        let mut d = RuntimeDynamics::new(plant.clone());
        let known = [0.1, -0.2, 0.05, 0.0, 0.3, 0.0, 0.1];
        let mut worst = 0.0f64;
        let mut peak = 0.0f64;
        for x in &log {
            let r = obs.step(&mut d, &x.q, &x.qd, &x.tau, &known).unwrap().clone();
            let h = hh.step(r.as_slice(), &x.qd, &x.tau, &known).unwrap();
            let want = reference.step(&mut d, &x.q, &x.qd, &[0.0; 7], &[]).unwrap();
            for i in 0..7 {
                worst = worst.max((h[i] - want[i]).abs());
                peak = peak.max(want[i].abs());
            }
        }
        assert!(peak > 1.0 && worst < 1e-9 * peak, "{disc:?}, hold {hold}: |ĥ − ĥ_ref| = {worst:e} (peak {peak})");
        hh.reset();
        assert!(hh.value().iter().all(|&v| v == 0.0));
    }
}
