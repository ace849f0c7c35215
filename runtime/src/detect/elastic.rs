//! Detection on logs of elastic-joint robots: the elastic momentum residual of one
//! [`TorqueSource`] (seed 000, "Link collisions – alternatives for vector and scalar residuals")
//! and optionally the matching energy residual, then the same thresholds, events, classification
//! and localization stages as the rigid pipeline.

use super::{
    DetectError, Detection, Options, Thresholds, Trace, VelocitySource, classify, events, localize, thresholds,
};
use crate::dynamics::Dynamics;
use crate::dynamics::elastic::ElasticDynamics;
use crate::io::log::Log;
use crate::model::elastic::ElasticRobot;
use crate::observers::Friction;
use crate::observers::elastic::energy::ElasticEnergyObserver;
use crate::observers::elastic::momentum::{ElasticMomentumConfig, ElasticMomentumObserver};
use crate::observers::elastic::{ElasticObserverError, ElasticSample, TorqueSource};
use crate::spatial::Real;

/// The best source the log's columns allow: measured joint torques, else the motor positions
/// with the stiffness.
pub fn best_source(log: &Log) -> Option<TorqueSource> {
    if log.tau_j.is_some() {
        Some(TorqueSource::JointTorque)
    } else if log.theta.is_some() {
        Some(TorqueSource::Stiffness)
    } else {
        None
    }
}

/// A column group `source` needs that `log` lacks (`theta`, `tauJ`), if any.
fn missing(log: &Log, source: TorqueSource) -> Option<&'static str> {
    match source {
        TorqueSource::JointTorque if log.tau_j.is_none() => Some("tauJ"),
        TorqueSource::Stiffness if log.theta.is_none() => Some("theta"),
        TorqueSource::Total if log.theta.is_none() && log.thetad.is_none() => Some("theta"),
        _ => None,
    }
}

/// `f` at sample `k` by central differences (one-sided second-order at the ends).
fn rate(t: &[Real], f: &[Vec<Real>], k: usize, out: &mut [Real]) {
    let len = t.len();
    let (a, b) = if k == 0 {
        (0, 1.min(len - 1))
    } else if k == len - 1 {
        (len - 2, len - 1)
    } else {
        (k - 1, k + 1)
    };
    for (i, o) in out.iter_mut().enumerate() {
        *o = (f[b][i] - f[a][i]) / (t[b] - t[a]);
    }
}

fn wrap(k: usize, t: Real) -> impl FnOnce(ElasticObserverError) -> DetectError {
    move |e| match e {
        ElasticObserverError::Observer(source) => DetectError::Observer { sample: k, t, source },
        other => DetectError::Elastic { message: other.to_string() },
    }
}

/// Runs detection on the log of an elastic robot with `source` (see the [module docs](self)).
/// `elastic` computes the residual terms, `links` the link robot's Jacobians for localization.
/// Velocity-based calibrated thresholds are rigid-model only. θ̇ is differentiated from θ when the
/// log has no `thetad` columns.
///
/// # Errors
/// As [`super::detect`], a source whose columns the log lacks, calibrated thresholds, and an
/// energy residual of a link-side source under the complete model.
pub fn detect_elastic<E: ElasticDynamics + ?Sized, D: Dynamics + ?Sized>(
    robot: &ElasticRobot,
    elastic: &mut E,
    links: &mut D,
    log: &Log,
    options: &Options,
    source: TorqueSource,
) -> Result<Detection, DetectError> {
    let n = robot.dof();
    let dt = super::check(robot.robot(), log, options)?;
    if let Some(column) = missing(log, source) {
        return Err(DetectError::Elastic {
            message: format!("the `{}` residual needs the log's {column}1..{column}{n} columns", source.name()),
        });
    }
    if matches!(options.thresholds, Thresholds::Calibrated(_)) {
        return Err(DetectError::Elastic {
            message: "velocity-based calibrated thresholds are for rigid robots; give --threshold(s) or none".into(),
        });
    }
    let setup = |what: &'static str| {
        move |e: ElasticObserverError| match e {
            ElasticObserverError::Observer(source) => DetectError::Setup { observer: what, source },
            other => DetectError::Elastic { message: other.to_string() },
        }
    };
    let mut cfg = ElasticMomentumConfig::from_robot(robot, options.gain, dt, source, 0.0);
    if options.friction == Some(false) {
        cfg.motor_friction.iter_mut().for_each(|f| *f = Friction::NONE);
    }
    let mut low = if options.classify {
        let mut c = cfg.clone();
        c.gains.iter_mut().for_each(|k| *k /= 10.0);
        Some(ElasticMomentumObserver::new(c).map_err(setup("low-bandwidth elastic momentum observer"))?)
    } else {
        None
    };
    let friction: Vec<Friction> = cfg.motor_friction.clone();
    // Only the motor-side (total-momentum) residual subtracts a friction model: f_m(θ̇).
    let friction_subtracted =
        source == TorqueSource::Total && friction.iter().any(|f| f.viscous != 0.0 || f.coulomb != 0.0);
    let mut momentum = ElasticMomentumObserver::new(cfg).map_err(setup("elastic momentum observer"))?;
    let mut energy = match options.energy {
        Some((k, _)) => {
            Some(ElasticEnergyObserver::new(k, dt, source, friction).map_err(setup("elastic energy observer"))?)
        }
        None => None,
    };
    let len = log.len();
    let mut trace = Trace { t: Vec::with_capacity(len), r: Vec::with_capacity(len), sigma: Vec::new() };
    let mut r_low = low.as_ref().map(|_| Vec::with_capacity(len * n));
    let (mut qd, mut thetad) = (vec![0.0; n], vec![0.0; n]);
    let zeros = vec![0.0; n];
    for k in 0..len {
        let t = log.t[k];
        match (options.velocity, &log.qd) {
            (VelocitySource::Measured, Some(v)) => qd.copy_from_slice(&v[k]),
            _ => super::residuals::difference(log, k, &mut qd),
        }
        let theta: &[Real] = log.theta.as_ref().map_or(&zeros, |th| &th[k]);
        match (&log.thetad, &log.theta) {
            (Some(v), _) => thetad.copy_from_slice(&v[k]),
            (None, Some(th)) => rate(&log.t, th, k, &mut thetad),
            (None, None) => thetad.copy_from_slice(&qd),
        }
        let s = ElasticSample {
            q: &log.q[k],
            qd: &qd,
            theta,
            thetad: &thetad,
            tau_m: &log.tau[k],
            tau_j: log.tau_j.as_ref().map_or(&[][..], |v| &v[k]),
        };
        let r = momentum.step(elastic, &s).map_err(wrap(k, t))?.as_slice().to_vec();
        if let (Some(o), Some(buf)) = (&mut low, &mut r_low) {
            buf.extend_from_slice(o.step(elastic, &s).map_err(wrap(k, t))?.as_slice());
        }
        trace.r.push(r);
        if let Some(e) = &mut energy {
            trace.sigma.push(e.step(elastic, &s).map_err(wrap(k, t))?);
        }
        trace.t.push(t);
    }
    let thresholds = thresholds::momentum(&options.thresholds, &trace, n);
    let flags = thresholds::Flags::new(&trace, &thresholds, None);
    let energy_threshold = options.energy.map(|(_, e)| e);
    let segmentation = events::Segmentation { mode: options.mode, end_hold: options.end_hold, energy_threshold };
    let mut found = segmentation.run(robot.robot(), &trace, &flags);
    if let Some(r_low) = &r_low {
        classify::classify(&mut found, &trace, r_low, options.gain);
    }
    localize::localize(robot.robot().bodies(), robot.robot().dof(), links, log, &trace, &mut found);
    Ok(Detection {
        events: found,
        trace,
        thresholds,
        energy_threshold,
        friction: friction_subtracted,
        torque_hold: true,
    })
}
