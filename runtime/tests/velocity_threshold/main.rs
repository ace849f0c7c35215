//! Seed 004's velocity-based variable thresholds: calibration on synthetic data, files, the
//! allocation-free detector, and the paper's claim on a simulated YuMi arm with friction.
//!
//! This file holds the simulated robot the tests share; [`synthetic`] calibrates on synthetic
//! data with a known answer, [`files`] reads and writes thresholds files, [`inputs`] checks bad
//! inputs and allocation, [`yumi`] reproduces the paper's comparison.

mod files;
mod inputs;
mod synthetic;
mod yumi;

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
