//! Seed 004's velocity-based variable thresholds: calibration on synthetic data, files, the
//! allocation-free detector, and the paper's claim on a simulated YuMi arm with friction.

use resgen_runtime::io::calibration::{self, CalibrationFileError};
use resgen_runtime::model::RobotBuilder;
use resgen_runtime::observers::momentum::{Discretization, MomentumConfig, MomentumObserver};
use resgen_runtime::observers::velocity_threshold::{
    CalibrationData, CalibrationOptions, ModelTorque, VelocityThresholdError, VelocityThresholds,
};
use resgen_runtime::observers::{Friction, ObserverError};
use resgen_runtime::parse::{LoadOptions, load_description};
use resgen_runtime::rng::SplitMix64;
use resgen_runtime::sim::{Contact, Controller, Reference, Sample, Scenario, Sensors, simulate, with_model_error};
use resgen_runtime::{Robot, RuntimeDynamics};

// ---------------------------------------------------------------------------------------------
// The simulated robot
// ---------------------------------------------------------------------------------------------

/// Plant friction per joint (viscous N·m·s/rad, Coulomb N·m).
const FV: [f64; 7] = [0.6, 0.6, 0.4, 0.4, 0.1, 0.05, 0.001];
const FC: [f64; 7] = [0.8, 0.8, 0.5, 0.5, 0.15, 0.08, 0.002];
const GAIN: f64 = 50.0;
const DT: f64 = 1e-3;

fn description() -> RobotBuilder {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../robots/yumi_left.toml");
    let mut d = load_description(path, &LoadOptions::default()).unwrap();
    assert_eq!(d.joints.len(), 7);
    for (j, (fv, fc)) in d.joints.iter_mut().zip(FV.iter().zip(FC)) {
        j.drive.viscous_friction = *fv;
        j.drive.coulomb_friction = fc;
    }
    d
}

/// The observer's friction model: 60 % of the viscous coefficient, no Coulomb term.
fn observer_config() -> MomentumConfig {
    let mut cfg = MomentumConfig::new(7, GAIN, DT);
    for (f, fv) in cfg.friction.iter_mut().zip(FV) {
        *f = Friction { viscous: 0.6 * fv, coulomb: 0.0, smoothing: 0.0 };
    }
    cfg
}

fn sinusoid(amplitude: [f64; 7], omega: [f64; 7]) -> (Vec<f64>, Vec<f64>, Reference) {
    let offset = vec![0.0, -0.6, 0.3, -0.9, 0.4, 0.5, 0.0];
    let qd0 = (0..7).map(|i| amplitude[i] * omega[i]).collect();
    (offset.clone(), qd0, Reference::Sinusoid { offset, amplitude: amplitude.to_vec(), omega: omega.to_vec() })
}

fn scenario(duration: f64, reference: (Vec<f64>, Vec<f64>, Reference), contacts: Vec<Contact>) -> Scenario {
    let (q0, qd0, reference) = reference;
    Scenario {
        duration,
        control_dt: DT,
        substeps: 4,
        q0,
        qd0,
        reference,
        controller: Controller::ComputedTorque { kp: vec![2500.0; 7], kd: vec![100.0; 7] },
        contacts,
        faults: vec![],
        sensors: Sensors { q_noise: 0.0, qd_noise: 5e-4, tau_noise: 5e-3, encoder_step: 0.0, seed: 7 },
        friction: true,
    }
}

/// Calibration motion: every joint sweeps ±(1.25…1.36) rad/s.
fn calibration_reference() -> (Vec<f64>, Vec<f64>, Reference) {
    sinusoid([0.8, 0.7, 0.9, 0.8, 1.0, 0.9, 1.0], [1.7, 1.9, 1.5, 1.6, 1.3, 1.45, 1.25])
}

/// A different motion for validation and collisions (±0.77…1.2 rad/s, inside the calibrated range).
fn validation_reference() -> (Vec<f64>, Vec<f64>, Reference) {
    sinusoid([0.6, 0.5, 0.7, 0.6, 0.8, 0.7, 0.8], [1.3, 2.1, 1.1, 1.9, 1.5, 1.2, 1.05])
}

struct Observed {
    log: Vec<Sample>,
    r: Vec<Vec<f64>>,
    h: Vec<Vec<f64>>,
}

fn observe(plant: &Robot, model: &Robot, s: &Scenario) -> Observed {
    let log = simulate(plant, model, s).unwrap();
    let mut obs = MomentumObserver::new(observer_config()).unwrap();
    let mut hh = ModelTorque::new(&observer_config()).unwrap();
    let mut d = RuntimeDynamics::new(model.clone());
    let (mut r, mut h) = (Vec::new(), Vec::new());
    for x in &log {
        let ri = obs.step(&mut d, &x.q, &x.qd, &x.tau, &[]).unwrap().as_slice().to_vec();
        h.push(hh.step(&ri, &x.qd, &x.tau, &[]).unwrap().to_vec());
        r.push(ri);
    }
    Observed { log, r, h }
}

/// Per sample: any joint over the variable thresholds.
fn variable_alarms(th: &VelocityThresholds, o: &Observed) -> Vec<bool> {
    let mut det = th.detector();
    o.log.iter().enumerate().map(|(k, x)| det.step(&o.r[k], &x.qd, &o.h[k]).unwrap().iter().any(|&e| e)).collect()
}

/// Per sample: any joint with `|r_i| > ε_i`.
fn constant_alarms(eps: &[f64], o: &Observed) -> Vec<bool> {
    o.r.iter().map(|r| r.iter().zip(eps).any(|(v, e)| v.abs() > *e)).collect()
}

/// Detection time of each contact (first alarm in `[start, end + grace]`), and the false alarms
/// outside those windows: (alarm samples, alarm episodes).
fn score(alarms: &[bool], log: &[Sample], contacts: &[Contact], grace: f64) -> (Vec<Option<f64>>, usize, usize) {
    let inside = |t: f64| contacts.iter().any(|c| t >= c.start && t <= c.end + grace);
    let det = contacts
        .iter()
        .map(|c| log.iter().zip(alarms).find(|(x, a)| **a && x.t >= c.start && x.t <= c.end + grace).map(|(x, _)| x.t))
        .collect();
    let (mut samples, mut episodes, mut prev) = (0, 0, false);
    for (x, &a) in log.iter().zip(alarms) {
        let fa = a && !inside(x.t);
        samples += usize::from(fa);
        episodes += usize::from(fa && !prev);
        prev = fa;
    }
    (det, samples, episodes)
}

// ---------------------------------------------------------------------------------------------
// Synthetic data: a known γ and a known piecewise-linear friction error
// ---------------------------------------------------------------------------------------------

/// A friction error with a Coulomb jump at 0, a viscous part and kinks at ±0.5 rad/s.
fn known_fme(v: f64) -> f64 {
    -0.5 * v.signum() - 0.3 * v + 0.4 * (v.abs() - 0.5).max(0.0)
}

const SYN_GAIN: f64 = 40.0;
const SYN_GAMMA: [f64; 2] = [0.012, -0.03];

fn syn_config(discretization: Discretization) -> MomentumConfig {
    let mut cfg = MomentumConfig::new(2, SYN_GAIN, DT);
    cfg.discretization = discretization;
    cfg
}

/// Per sample `(q̇, r, ĥ)` with `r = γ ĥ + K/(s+K) τ_fme(q̇)`, the filter discretized as the
/// module documents for a model term.
fn synthetic(discretization: Discretization, seconds: f64) -> Vec<([f64; 2], [f64; 2], [f64; 2])> {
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

fn to_data(discretization: Discretization, samples: &[([f64; 2], [f64; 2], [f64; 2])]) -> CalibrationData {
    let mut data = CalibrationData::new(&syn_config(discretization)).unwrap();
    for (qd, r, h) in samples {
        data.push(qd, r, h).unwrap();
    }
    data
}

fn synthetic_thresholds() -> VelocityThresholds {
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

// ---------------------------------------------------------------------------------------------
// Files
// ---------------------------------------------------------------------------------------------

fn temp_path(tag: &str) -> std::path::PathBuf {
    std::env::temp_dir().join(format!("resgen-velocity-thresholds-{}-{tag}.json", std::process::id()))
}

#[test]
fn save_load_round_trip_is_exact() {
    let th = synthetic_thresholds();
    let path = temp_path("roundtrip");
    calibration::write(&th, &path).unwrap();
    let back = calibration::read(&path).unwrap();
    let _ = std::fs::remove_file(&path);
    assert_eq!(back, th);
    let text = calibration::to_json_string(&th).unwrap();
    assert_eq!(calibration::parse(&text, "mem").unwrap(), th);
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(v["format"], "resgen-velocity-thresholds");
    assert_eq!(v["version"], 1);
    assert_eq!(v["discretization"], "exact");
}

#[test]
fn malformed_files_name_the_file_and_the_field() {
    let th = synthetic_thresholds();
    let good: serde_json::Value = serde_json::from_str(&calibration::to_json_string(&th).unwrap()).unwrap();
    let path = temp_path("malformed");
    let file = path.display().to_string();
    let check = |text: String, field: &str, words: &str| {
        std::fs::write(&path, text).unwrap();
        let e = calibration::read(&path).unwrap_err();
        let msg = e.to_string();
        match &e {
            CalibrationFileError::Field { file: f, field: got, .. } => {
                assert_eq!((f.as_str(), got.as_str()), (file.as_str(), field), "{msg}")
            }
            other => panic!("expected a field error for {field}, got {other:?}"),
        }
        assert!(msg.contains(&file) && msg.contains(field) && msg.contains(words), "{msg}");
    };
    let edit = |f: &dyn Fn(&mut serde_json::Value)| {
        let mut v = good.clone();
        f(&mut v);
        serde_json::to_string_pretty(&v).unwrap()
    };
    check(edit(&|v| drop(v["joints"][1].as_object_mut().unwrap().remove("gamma"))), "joints[1].gamma", "missing");
    check(edit(&|v| v["joints"][0]["bins"][3]["upper"] = "abc".into()), "joints[0].bins[3].upper", "finite number");
    check(edit(&|v| v["joints"][0]["bins"][2]["lower"] = 1e3.into()), "joints[0].bins[2].lower", "exceeds upper");
    check(edit(&|v| v["joints"][1]["bins"][0]["samples"] = (-3).into()), "joints[1].bins[0].samples", "integer");
    check(edit(&|v| v["joints"][1]["bin_width"] = 0.0.into()), "joints[1].bin_width", "> 0");
    check(edit(&|v| v["joints"][0]["gain"] = serde_json::Value::Null), "joints[0].gain", "null");
    check(edit(&|v| v["joints"][0]["bins"] = serde_json::json!([])), "joints[0].bins", "empty");
    check(edit(&|v| v["joints"] = serde_json::json!([])), "joints", "empty");
    check(edit(&|v| v["dt"] = (-1.0).into()), "dt", "> 0");
    check(edit(&|v| v["joints"][0]["gamma_"] = 1.0.into()), "joints[0].gamma_", "unknown field");
    check(edit(&|v| v["version"] = 2.into()), "version", "unsupported version 2");
    check(edit(&|v| v["format"] = "other".into()), "format", "resgen-velocity-thresholds");
    check(edit(&|v| v["discretization"] = "rk4".into()), "discretization", "\"exact\" or \"euler\"");
    check(edit(&|v| drop(v.as_object_mut().unwrap().remove("dt"))), "dt", "missing");
    check("[1, 2]".into(), "", "expected an object");
    // Not JSON: line and column.
    std::fs::write(&path, "{\"format\": \"resgen-velocity-thresholds\",\n  \"version\": 1,,\n}").unwrap();
    let msg = calibration::read(&path).unwrap_err().to_string();
    assert!(msg.contains(&file) && msg.contains("line 2"), "{msg}");
    let _ = std::fs::remove_file(&path);
    // Missing file.
    let msg = calibration::read(&path).unwrap_err().to_string();
    assert!(msg.contains(&file), "{msg}");
}

// ---------------------------------------------------------------------------------------------
// Errors and allocation
// ---------------------------------------------------------------------------------------------

#[test]
fn bad_inputs_are_rejected_and_leave_the_state_unchanged() {
    let th = synthetic_thresholds();
    let mut det = th.detector();
    det.step(&[0.0, 0.0], &[0.3, -0.2], &[1.0, 0.5]).unwrap();
    det.step(&[0.1, 0.0], &[0.35, -0.25], &[1.0, 0.5]).unwrap();
    let before = (det.filtered_fme().to_vec(), det.lower().to_vec(), det.upper().to_vec());
    assert_eq!(
        det.step(&[0.0, 0.0], &[0.3, f64::NAN], &[1.0, 0.5]).unwrap_err(),
        ObserverError::NonFinite { input: "qd", index: 1 }
    );
    assert!(matches!(det.step(&[0.0], &[0.3, 0.1], &[1.0, 0.5]), Err(ObserverError::Dimension(_))));
    assert_eq!(before, (det.filtered_fme().to_vec(), det.lower().to_vec(), det.upper().to_vec()));

    let mut hh = ModelTorque::new(&observer_config()).unwrap();
    assert!(matches!(hh.step(&[0.0; 6], &[0.0; 7], &[0.0; 7], &[]), Err(ObserverError::Dimension(_))));
    assert!(matches!(hh.step(&[0.0; 7], &[0.0; 7], &[f64::INFINITY; 7], &[]), Err(ObserverError::NonFinite { .. })));
    let mut bad = observer_config();
    bad.gains[2] = 0.0;
    assert!(ModelTorque::new(&bad).is_err() && CalibrationData::new(&bad).is_err());

    let mut data = CalibrationData::new(&observer_config()).unwrap();
    assert!(data.is_empty());
    let e = VelocityThresholds::calibrate(&data, &CalibrationOptions::default()).unwrap_err();
    assert!(e.to_string().contains("no samples"), "{e}");
    assert!(data.push(&[0.0; 7], &[0.0; 6], &[0.0; 7]).is_err() && data.is_empty());
    for k in 0..10 {
        data.push(&[0.01 * k as f64; 7], &[0.0; 7], &[0.0; 7]).unwrap();
    }
    let e = VelocityThresholds::calibrate(&data, &CalibrationOptions { resolution: -1.0, ..Default::default() })
        .unwrap_err();
    assert!(e.to_string().contains("`resolution`"), "{e}");
    let e = VelocityThresholds::calibrate(&data, &CalibrationOptions::default()).unwrap_err();
    assert!(matches!(e, VelocityThresholdError::Calibration { joint: 0, .. }), "{e}");
    assert!(e.to_string().contains("samples"), "{e}");
    // Several runs: the filters restart at each.
    data.new_run();
    for k in 0..100 {
        data.push(&[0.001 * k as f64; 7], &[0.0; 7], &[0.0; 7]).unwrap();
    }
    assert_eq!(data.len(), 110);
    assert!(VelocityThresholds::calibrate(&data, &CalibrationOptions { min_samples: 5, ..Default::default() }).is_ok());
}

#[test]
fn detector_and_model_torque_steps_do_not_allocate() {
    let desc = description();
    let robot = desc.build().unwrap();
    let cal = observe(&robot, &robot, &scenario(2.0, calibration_reference(), vec![]));
    let mut data = CalibrationData::new(&observer_config()).unwrap();
    for (k, x) in cal.log.iter().enumerate() {
        data.push(&x.qd, &cal.r[k], &cal.h[k]).unwrap();
    }
    let th = VelocityThresholds::calibrate(&data, &CalibrationOptions::default()).unwrap();
    let mut obs = MomentumObserver::new(observer_config()).unwrap();
    let mut hh = ModelTorque::new(&observer_config()).unwrap();
    let mut det = th.detector();
    let mut d = RuntimeDynamics::new(robot);
    let x = &cal.log[100];
    let r = obs.step(&mut d, &x.q, &x.qd, &x.tau, &[]).unwrap().clone();
    let h = hh.step(r.as_slice(), &x.qd, &x.tau, &[]).unwrap().to_vec();
    det.step(r.as_slice(), &x.qd, &h).unwrap();
    let mut hits = 0;
    let info = allocation_counter::measure(|| {
        for x in &cal.log[101..200] {
            let r = obs.step(&mut d, &x.q, &x.qd, &x.tau, &[]).unwrap();
            let h = hh.step(r.as_slice(), &x.qd, &x.tau, &[]).unwrap();
            hits += det.step(r.as_slice(), &x.qd, h).unwrap().iter().filter(|&&e| e).count();
        }
    });
    assert_eq!(info.count_total, 0);
    std::hint::black_box(hits);
}

// ---------------------------------------------------------------------------------------------
// The paper's claim (seed 004, §V-C, Table II) on a simulated YuMi arm
// ---------------------------------------------------------------------------------------------

/// Options used for the comparison: the paper's rule widened by 2 bins of lag spread, half the
/// joint's residual level and 2 mN·m (see the module docs); the plain rule is reported too.
fn comparison_options() -> CalibrationOptions {
    CalibrationOptions { spread: 2, relative_margin: 0.5, margin: 2e-3, ..Default::default() }
}

/// 16 contacts of 4 N for 0.25 s at the CoM of links 2–5, one per 1.25 s slot; in slots 0–3 and
/// 8–11 at the slowest moment of the slot's first 0.85 s (largest reference speed among the
/// joints the contact loads), in slots 4–7 and 12–15 at the fastest. Returns the contacts and
/// those speeds.
fn contacts(plant: &Robot) -> (Vec<Contact>, Vec<f64>) {
    let mut rng = SplitMix64::new(3);
    let (_, _, reference) = validation_reference();
    let mut out = Vec::new();
    let mut speeds = Vec::new();
    for k in 0..16 {
        let body = 1 + k % 4;
        let slot = 1.0 + 1.25 * k as f64;
        let speed = |t: f64| reference.at(t, 7).1[..=body].iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let times = (0..85).map(|m| slot + 0.01 * m as f64);
        let slow = (k / 4) % 2 == 0;
        let pick = times.fold(slot, |a, t| if (speed(t) < speed(a)) == slow && speed(t) != speed(a) { t } else { a });
        speeds.push(speed(pick));
        let point = plant.bodies()[body].inertia.com().unwrap();
        out.push(Contact { rise: 0.0, body, point, force: rng.unit_vec3() * 4.0, start: pick, end: pick + 0.25 });
    }
    (out, speeds)
}

#[test]
fn velocity_thresholds_detect_what_constant_thresholds_miss() {
    let desc = description();
    let plant = desc.build().unwrap();
    // The observer's (and controller's) model: 1.5–3 % errors on masses, CoMs and inertias, and
    // the friction model of `observer_config` (60 % of the viscous term, no Coulomb term).
    let model = with_model_error(&desc, 0.015, 0.03, 11).unwrap();

    // 1. Calibration on a collision-free sinusoidal run.
    let cal = observe(&plant, &model, &scenario(20.0, calibration_reference(), vec![]));
    let mut data = CalibrationData::new(&observer_config()).unwrap();
    for (k, x) in cal.log.iter().enumerate() {
        data.push(&x.qd, &cal.r[k], &cal.h[k]).unwrap();
    }
    let th = VelocityThresholds::calibrate(&data, &comparison_options()).unwrap();
    let plain = VelocityThresholds::calibrate(&data, &CalibrationOptions::default()).unwrap();
    // Constant thresholds with the same (zero) false-alarm rate on the calibration run.
    let eps: Vec<f64> = (0..7).map(|i| cal.r.iter().map(|r| r[i].abs()).fold(0.0, f64::max)).collect();
    eprintln!("joint   γ         τ̂_fme(−1)  true    τ̂_fme(+0.1)  true    variable band      constant ε");
    for (i, j) in th.joints().iter().enumerate() {
        let truth = |v: f64| (0.6 - 1.0) * FV[i] * v - FC[i] * v.signum();
        let (l, u) = j.envelope();
        eprintln!(
            "{:>5}  {:+.4}   {:+.3}     {:+.3}   {:+.3}       {:+.3}   [{l:+.3}, {u:+.3}]   {:.3}",
            i + 1,
            j.gamma(),
            j.fme(-1.0),
            truth(-1.0),
            j.fme(0.1),
            truth(0.1),
            eps[i]
        );
        if i < 4 {
            for v in [-1.0, -0.3, 0.3, 1.0] {
                assert!((j.fme(v) - truth(v)).abs() < 0.1 * truth(v).abs(), "joint {i}: τ̂_fme({v}) = {}", j.fme(v));
            }
            // Narrower than the constant band: the friction error is compensated.
            assert!(u - l < eps[i], "joint {i}: band [{l}, {u}] vs ε {}", eps[i]);
        }
    }
    for t in [&th, &plain] {
        let (_, fa, _) = score(&variable_alarms(t, &cal), &cal.log, &[], 0.0);
        assert_eq!(fa, 0, "the variable thresholds fire on their own calibration log");
    }

    // 2. A second collision-free run with another motion.
    let val = observe(&plant, &model, &scenario(20.0, validation_reference(), vec![]));
    let n = val.log.len() as f64;
    let (_, fa_v, ep_v) = score(&variable_alarms(&th, &val), &val.log, &[], 0.0);
    let (_, fa_p, ep_p) = score(&variable_alarms(&plain, &val), &val.log, &[], 0.0);
    let (_, fa_c, ep_c) = score(&constant_alarms(&eps, &val), &val.log, &[], 0.0);
    eprintln!(
        "second collision-free run ({n} samples): alarms variable {fa_v} samples / {ep_v} episodes, \
         constant {fa_c} / {ep_c}; the paper's unwidened rule {fa_p} / {ep_p} ({:.1} % of samples)",
        100.0 * fa_p as f64 / n
    );
    assert!(fa_v as f64 <= 1e-3 * n && fa_c as f64 <= 1e-3 * n, "false alarms: variable {fa_v}, constant {fa_c}");

    // 3. Small collisions on the second motion, at slow and fast moments.
    let (contacts, speeds) = contacts(&plant);
    let hit = observe(&plant, &model, &scenario(21.5, validation_reference(), contacts.clone()));
    let grace = 5.0 / GAIN;
    let (dv, fav, epv) = score(&variable_alarms(&th, &hit), &hit.log, &contacts, grace);
    let (dc, fac, epc) = score(&constant_alarms(&eps, &hit), &hit.log, &contacts, grace);
    let (dp, fap, epp) = score(&variable_alarms(&plain, &hit), &hit.log, &contacts, grace);
    eprintln!(
        "contact  start (s)  link  speed (rad/s)  peak |τ_ext| (N·m)  variable delay  constant delay  const − var"
    );
    for (k, c) in contacts.iter().enumerate() {
        let peak = hit
            .log
            .iter()
            .filter(|x| x.t >= c.start && x.t < c.end)
            .flat_map(|x| x.tau_ext.iter().map(|v| v.abs()))
            .fold(0.0, f64::max);
        let delay = |d: Option<f64>| d.map_or("does not detect".to_string(), |t| format!("{:.3} s", t - c.start));
        let rel = match (dv[k], dc[k]) {
            (Some(a), Some(b)) => format!("{:+.3} s", b - a),
            _ => "-".into(),
        };
        eprintln!(
            "{:>7}  {:>9.2}  {:>4}  {:>13.2}  {:>18.3}  {:>14}  {:>15}  {rel}",
            k + 1,
            c.start,
            c.body + 1,
            speeds[k],
            peak,
            delay(dv[k]),
            delay(dc[k])
        );
    }
    let count = |d: &[Option<f64>], slow: bool| {
        d.iter().zip(&speeds).filter(|(x, s)| x.is_some() && (**s < 0.6) == slow).count()
    };
    let slow_total = speeds.iter().filter(|&&s| s < 0.6).count();
    let (nv, nc, np) = (dv.iter().flatten().count(), dc.iter().flatten().count(), dp.iter().flatten().count());
    let mean_delay = |d: &[Option<f64>]| {
        let v: Vec<f64> = d.iter().zip(&contacts).filter_map(|(t, c)| t.map(|t| t - c.start)).collect();
        v.iter().sum::<f64>() / v.len().max(1) as f64
    };
    eprintln!(
        "detected: variable {nv}/16 (slow {}/{slow_total}, fast {}/{}), mean delay {:.0} ms; constant {nc}/16 \
         (slow {}, fast {}), mean delay {:.0} ms; paper's unwidened rule {np}/16",
        count(&dv, true),
        count(&dv, false),
        16 - slow_total,
        1e3 * mean_delay(&dv),
        count(&dc, true),
        count(&dc, false),
        1e3 * mean_delay(&dc)
    );
    eprintln!(
        "false alarms outside the contacts: variable {fav} samples / {epv} episodes, constant {fac} / {epc}, \
         unwidened {fap} / {epp}"
    );
    assert!(nv >= 12, "variable thresholds detect {nv}/16");
    assert!(nc <= 9, "constant thresholds detect {nc}/16");
    assert!(nv >= nc + 5, "variable {nv} vs constant {nc}");
    assert!(count(&dv, true) > count(&dc, true) && count(&dv, false) > count(&dc, false));
    for k in 0..16 {
        assert!(dc[k].is_none() || dv[k].is_some(), "contact {} detected only by the constant thresholds", k + 1);
    }
    let m = hit.log.len() as f64;
    assert!(fav as f64 <= 1e-3 * m && fac as f64 <= 1e-3 * m, "false alarms: variable {fav}, constant {fac}");
}
