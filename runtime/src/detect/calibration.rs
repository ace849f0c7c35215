//! Collision-free calibration data for seed 004's velocity-based thresholds, from a log (the
//! engine behind `resgen calibrate`).

use super::DetectError;
use super::residuals::{KnownTorque, difference};
use crate::Robot;
use crate::dynamics::Dynamics;
use crate::io::log::Log;
use crate::observers::Friction;
use crate::observers::momentum::{MomentumConfig, MomentumObserver};
use crate::observers::velocity_threshold::{CalibrationData, ModelTorque};
use crate::spatial::Real;

/// Collision-free calibration data for seed 004's velocity-based thresholds from a log: the
/// momentum residual (gain `gain`, exact discretization, the robot's friction model unless
/// `friction` is false) and `ĥ` at every sample, with the log's velocities (or central differences);
/// the links' known external wrenches are the observers' known torque.
///
/// # Errors
/// A log whose joint count differs from the robot's, fewer than two samples, a gain the observer
/// refuses, or a sample it refuses.
pub fn calibration_data<D: Dynamics + ?Sized>(
    robot: &Robot,
    dynamics: &mut D,
    log: &Log,
    gain: Real,
    friction: bool,
) -> Result<CalibrationData, DetectError> {
    let n = robot.dof();
    if log.dof() != n {
        return Err(DetectError::JointCount { log: log.dof(), robot: n });
    }
    let dt = log.sample_time().ok_or(DetectError::TooFewSamples { samples: log.len() })?;
    let mut cfg = MomentumConfig::from_robot(robot, gain, dt, 0.0);
    if !friction {
        cfg.friction.iter_mut().for_each(|f| *f = Friction::NONE);
    }
    let mut obs = MomentumObserver::new(cfg.clone()).map_err(DetectError::setup("momentum observer"))?;
    let mut mt = ModelTorque::new(&cfg).map_err(DetectError::setup("model torque filter"))?;
    let mut data = CalibrationData::new(&cfg).map_err(DetectError::setup("calibration data"))?;
    let mut known = KnownTorque::new(robot);
    let mut qd = vec![0.0; n];
    for k in 0..log.len() {
        match &log.qd {
            Some(v) => qd.copy_from_slice(&v[k]),
            None => difference(log, k, &mut qd),
        }
        let (t, q, tau) = (log.t[k], &log.q[k], &log.tau[k]);
        let tau_known = known.at(robot, q, k, t)?;
        let r = obs.step(dynamics, q, &qd, tau, tau_known).map_err(DetectError::at(k, t))?.as_slice().to_vec();
        let h = mt.step(&r, &qd, tau, tau_known).map_err(DetectError::at(k, t))?;
        data.push(&qd, &r, h).map_err(DetectError::at(k, t))?;
    }
    Ok(data)
}
