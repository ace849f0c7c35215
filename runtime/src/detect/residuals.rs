//! Detection stage: the residual traces of one model configuration (friction model subtracted or
//! not, logged torque held or interpolated) over every sample of a log.

use super::{DetectError, Options, Thresholds, Trace, VelocitySource};
use crate::Robot;
use crate::algorithms::Data;
use crate::dynamics::Dynamics;
use crate::io::log::Log;
use crate::observers::energy::EnergyObserver;
use crate::observers::momentum::{MomentumConfig, MomentumObserver, link_wrench_torque};
use crate::observers::velocity::{VelocityEstimator, VelocityObserver, VelocityObserverConfig};
use crate::observers::velocity_threshold::{ModelTorque, VelocityDetector};
use crate::spatial::Real;

/// The known external joint torque of the robot's links' constant wrenches at each sample
/// (`−τ_e(q)`, [`link_wrench_torque`]), the observers' `tau_known`; empty for a robot without them.
pub(super) struct KnownTorque {
    buffers: Option<(Data, Vec<Real>)>,
}

impl KnownTorque {
    /// The known torque of `robot`'s links.
    pub(super) fn new(robot: &Robot) -> Self {
        KnownTorque { buffers: robot.has_external_wrenches().then(|| (Data::new(robot), vec![0.0; robot.dof()])) }
    }

    /// `τ_known` at sample `k` (positions `q`, time `t`): an empty slice when the links exert no wrench.
    ///
    /// # Errors
    /// A torque that overflows, as an observer's refusal of the sample.
    pub(super) fn at(&mut self, robot: &Robot, q: &[Real], k: usize, t: Real) -> Result<&[Real], DetectError> {
        match &mut self.buffers {
            None => Ok(&[]),
            Some((data, out)) => {
                link_wrench_torque(robot, data, q, out).map_err(DetectError::at(k, t))?;
                Ok(out)
            }
        }
    }
}

/// The model choices a log can settle: what the residual assumes about the plant.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) struct ModelChoice {
    /// Whether the robot's friction model is subtracted.
    pub friction: bool,
    /// Whether the torque of a sample is held until the next one (else interpolated).
    pub torque_hold: bool,
}

/// Output of the residual stage.
#[derive(Clone, Debug)]
pub(super) struct Residuals {
    /// Momentum (and energy) residual per sample.
    pub trace: Trace,
    /// With [`Options::classify`]: the momentum residual at a tenth of the gain, sample-major
    /// (`n` values per sample).
    pub low_gain: Option<Vec<Real>>,
    /// With [`Thresholds::Calibrated`]: the velocity-based detector's exceedance flags,
    /// sample-major (`n` flags per sample).
    pub exceeded: Option<Vec<bool>>,
}

/// Runs the residuals of `options` under `choice` over every sample of `log` (sample time `dt`).
/// The inputs are checked beforehand (joint counts, velocity source, calibration).
///
/// # Errors
/// An observer that refuses its configuration or a sample.
pub(super) fn residuals<D: Dynamics + ?Sized>(
    robot: &Robot,
    dynamics: &mut D,
    log: &Log,
    dt: Real,
    options: &Options,
    choice: ModelChoice,
) -> Result<Residuals, DetectError> {
    let n = robot.dof();
    let mut observers = Observers::new(robot, dt, options, choice)?;
    let mut velocity = Velocity::new(robot, log, dt, options.velocity, 0)?;
    let mut known = KnownTorque::new(robot);
    let mut qd = vec![0.0; n];
    let len = log.len();
    let mut out = Residuals {
        trace: Trace {
            t: Vec::with_capacity(len),
            r: Vec::with_capacity(len),
            sigma: Vec::with_capacity(if options.energy.is_some() { len } else { 0 }),
        },
        low_gain: observers.low_gain.as_ref().map(|_| Vec::with_capacity(len * n)),
        exceeded: observers.calibrated.as_ref().map(|_| Vec::with_capacity(len * n)),
    };
    for k in 0..len {
        velocity.at(dynamics, log, k, &mut qd)?;
        let tau_known = known.at(robot, &log.q[k], k, log.t[k])?;
        observers.step(dynamics, log, k, &qd, tau_known, &mut out)?;
    }
    Ok(out)
}

/// The magnitudes `|r_i|` of the momentum residual alone under `choice` over the samples
/// `range` of `log`, the observer started afresh at `range.start`, appended per joint to
/// `magnitudes` after the first `skip` samples (the residual's rise from zero). What the model
/// choice compares on long logs.
///
/// # Errors
/// An observer that refuses its configuration or a sample.
#[allow(clippy::too_many_arguments)]
pub(super) fn momentum_magnitudes<D: Dynamics + ?Sized>(
    robot: &Robot,
    dynamics: &mut D,
    log: &Log,
    dt: Real,
    options: &Options,
    choice: ModelChoice,
    range: std::ops::Range<usize>,
    skip: usize,
    magnitudes: &mut [Vec<Real>],
) -> Result<(), DetectError> {
    let cfg = momentum_config(robot, dt, options, choice);
    let mut momentum = MomentumObserver::new(cfg).map_err(DetectError::setup("momentum observer"))?;
    let mut velocity = Velocity::new(robot, log, dt, options.velocity, range.start)?;
    let mut known = KnownTorque::new(robot);
    let mut qd = vec![0.0; robot.dof()];
    let start = range.start;
    for k in range {
        velocity.at(dynamics, log, k, &mut qd)?;
        let (t, q, tau) = (log.t[k], &log.q[k], &log.tau[k]);
        let tau_known = known.at(robot, q, k, t)?;
        let r = momentum.step(dynamics, q, &qd, tau, tau_known).map_err(DetectError::at(k, t))?;
        if k - start >= skip {
            for (m, v) in magnitudes.iter_mut().zip(r.iter()) {
                m.push(v.abs());
            }
        }
    }
    Ok(())
}

/// The smallest momentum gain of `options` under `choice` (1/s): the residual rises from zero
/// within a few `1/gain`.
pub(super) fn slowest_gain(robot: &Robot, dt: Real, options: &Options, choice: ModelChoice) -> Real {
    momentum_config(robot, dt, options, choice).gains.iter().copied().fold(Real::INFINITY, Real::min)
}

/// The momentum residual's configuration for `options` under `choice`: gain `K_o` on every joint
/// (or the calibration's gains and discretization), the robot's friction model or none.
fn momentum_config(robot: &Robot, dt: Real, options: &Options, choice: ModelChoice) -> MomentumConfig {
    let mut cfg = if choice.friction {
        MomentumConfig::from_robot(robot, options.gain, dt, 0.0)
    } else {
        let mut c = MomentumConfig::new(robot.dof(), options.gain, dt);
        for (a, j) in c.actuated.iter_mut().zip(robot.joints()) {
            *a = j.drive.actuated;
        }
        c
    };
    cfg.discretization = options.discretization;
    cfg.torque_hold = choice.torque_hold;
    if let Thresholds::Calibrated(th) = &options.thresholds {
        cfg.discretization = th.discretization();
        for (k, j) in cfg.gains.iter_mut().zip(th.joints()) {
            *k = j.gain();
        }
    }
    cfg
}

/// The observers of one run.
struct Observers {
    momentum: MomentumObserver,
    /// [`Options::classify`]'s low-bandwidth residual.
    low_gain: Option<MomentumObserver>,
    energy: Option<EnergyObserver>,
    /// Seed 004's model-torque filter `ĥ` and velocity-based detector.
    calibrated: Option<(ModelTorque, VelocityDetector)>,
}

impl Observers {
    fn new(robot: &Robot, dt: Real, options: &Options, choice: ModelChoice) -> Result<Self, DetectError> {
        let cfg = momentum_config(robot, dt, options, choice);
        let calibrated = match &options.thresholds {
            Thresholds::Calibrated(th) => {
                Some((ModelTorque::new(&cfg).map_err(DetectError::setup("model torque filter"))?, th.detector()))
            }
            _ => None,
        };
        let low_gain = if options.classify {
            let mut c = cfg.clone();
            c.gains.iter_mut().for_each(|k| *k /= 10.0);
            Some(MomentumObserver::new(c).map_err(DetectError::setup("low-bandwidth momentum observer"))?)
        } else {
            None
        };
        let (friction, actuated) = (cfg.friction.clone(), cfg.actuated.clone());
        let momentum = MomentumObserver::new(cfg).map_err(DetectError::setup("momentum observer"))?;
        let energy = match options.energy {
            Some((k, _)) => Some(
                EnergyObserver::new(k, dt, options.discretization, friction, actuated)
                    .map_err(DetectError::setup("energy observer"))?,
            ),
            None => None,
        };
        Ok(Observers { momentum, low_gain, energy, calibrated })
    }

    /// Steps every observer on sample `k` with velocity `qd` and the known external torque
    /// `tau_known` (empty: none); appends the results to `out`.
    fn step<D: Dynamics + ?Sized>(
        &mut self,
        dynamics: &mut D,
        log: &Log,
        k: usize,
        qd: &[Real],
        tau_known: &[Real],
        out: &mut Residuals,
    ) -> Result<(), DetectError> {
        let (t, q, tau) = (log.t[k], &log.q[k], &log.tau[k]);
        let r = self.momentum.step(dynamics, q, qd, tau, tau_known).map_err(DetectError::at(k, t))?.as_slice().to_vec();
        if let (Some(lo), Some(trace)) = (&mut self.low_gain, &mut out.low_gain) {
            let rl = lo.step(dynamics, q, qd, tau, tau_known).map_err(DetectError::at(k, t))?;
            trace.extend_from_slice(rl.as_slice());
        }
        if let (Some((mt, det)), Some(flags)) = (&mut self.calibrated, &mut out.exceeded) {
            let h = mt.step(&r, qd, tau, tau_known).map_err(DetectError::at(k, t))?;
            flags.extend_from_slice(det.step(&r, qd, h).map_err(DetectError::at(k, t))?);
        }
        out.trace.r.push(r);
        if let Some(e) = &mut self.energy {
            let kinetic = self.momentum.kinetic_energy();
            out.trace
                .sigma
                .push(e.step(dynamics, q, qd, tau, tau_known, Some(kinetic)).map_err(DetectError::at(k, t))?);
        }
        out.trace.t.push(t);
        Ok(())
    }
}

/// Where the joint velocity of each sample comes from (see [`VelocitySource`]).
enum Velocity<'a> {
    Measured(&'a [Vec<Real>]),
    Difference,
    Observer(Box<VelocityObserver>),
}

impl<'a> Velocity<'a> {
    /// The source `source` for samples from `start` on (the velocity observer starts there).
    fn new(robot: &Robot, log: &'a Log, dt: Real, source: VelocitySource, start: usize) -> Result<Self, DetectError> {
        Ok(match source {
            VelocitySource::Measured => Velocity::Measured(log.qd.as_deref().ok_or(DetectError::NoVelocity)?),
            VelocitySource::Difference => Velocity::Difference,
            VelocitySource::Observer(k0) => {
                let setup = || DetectError::setup("velocity observer");
                let mut o =
                    VelocityObserver::new(VelocityObserverConfig::from_robot(robot, k0, dt, 0.0)).map_err(setup())?;
                let mut qd0 = vec![0.0; robot.dof()];
                difference(log, start, &mut qd0);
                o.reset_to(&qd0).map_err(setup())?;
                Velocity::Observer(Box::new(o))
            }
        })
    }

    /// The velocity of sample `k`, into `qd`.
    fn at<D: Dynamics + ?Sized>(
        &mut self,
        dynamics: &mut D,
        log: &Log,
        k: usize,
        qd: &mut [Real],
    ) -> Result<(), DetectError> {
        match self {
            Velocity::Measured(v) => qd.copy_from_slice(&v[k]),
            Velocity::Difference => difference(log, k, qd),
            Velocity::Observer(o) => {
                let v = o.step(dynamics, &log.q[k], &log.tau[k]).map_err(DetectError::at(k, log.t[k]))?;
                qd.copy_from_slice(v.as_slice());
            }
        }
        Ok(())
    }
}

/// Velocity at sample `k` by central differences, second-order one-sided ones at the ends
/// (`(−3q₀ + 4q₁ − q₂)/(2T)`), so the first samples are as accurate as the rest.
pub(super) fn difference(log: &Log, k: usize, qd: &mut [Real]) {
    let len = log.len();
    let n = qd.len();
    if len < 3 {
        let (a, b) = (0, len - 1);
        for i in 0..n {
            qd[i] = (log.q[b][i] - log.q[a][i]) / (log.t[b] - log.t[a]);
        }
        return;
    }
    let (a, m, b) = if k == 0 {
        (0, 1, 2)
    } else if k == len - 1 {
        (len - 1, len - 2, len - 3)
    } else {
        for i in 0..n {
            qd[i] = (log.q[k + 1][i] - log.q[k - 1][i]) / (log.t[k + 1] - log.t[k - 1]);
        }
        return;
    };
    // Signed step: positive at the start, negative at the end.
    let h = (log.t[b] - log.t[a]) / 2.0;
    for i in 0..n {
        qd[i] = (-3.0 * log.q[a][i] + 4.0 * log.q[m][i] - log.q[b][i]) / (2.0 * h);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn differences_are_exact_for_quadratics() {
        let t: Vec<Real> = (0..6).map(|k| k as Real * 0.01).collect();
        let f = |t: Real| 3.0 * t * t - 2.0 * t + 1.0;
        let log = Log {
            t: t.clone(),
            q: t.iter().map(|&x| vec![f(x)]).collect(),
            qd: None,
            tau: vec![vec![0.0]; 6],
            ..Log::default()
        };
        let mut qd = [0.0];
        for k in 0..6 {
            difference(&log, k, &mut qd);
            assert!((qd[0] - (6.0 * t[k] - 2.0)).abs() < 1e-9, "k = {k}: {}", qd[0]);
        }
    }
}
