//! The momentum residuals of elastic-joint robots (see the [family docs](super)): `ṙ = K_r (τ_C − r)`.

use nalgebra::DVector;

use super::{ElasticDynamics, ElasticObserverError, ElasticSample, TorqueSource, check_gain_dt, check_sample};
use crate::dynamics::{check_finite, check_len};
use crate::model::elastic::ElasticRobot;
use crate::observers::Friction;
use crate::spatial::Real;

/// Configuration of an [`ElasticMomentumObserver`].
#[derive(Clone, Debug, PartialEq)]
pub struct ElasticMomentumConfig {
    /// Per-joint gains `K_r,i` (1/s), length `n`.
    pub gains: Vec<Real>,
    /// Sample time `T` (s).
    pub dt: Real,
    /// The measurements used.
    pub source: TorqueSource,
    /// Motor-side friction `f_m(θ̇)` per joint (used by [`TorqueSource::Total`]), length `n`.
    pub motor_friction: Vec<Friction>,
}

impl ElasticMomentumConfig {
    /// `n` joints, one gain, no motor friction.
    pub fn new(n: usize, gain: Real, dt: Real, source: TorqueSource) -> Self {
        ElasticMomentumConfig { gains: vec![gain; n], dt, source, motor_friction: vec![Friction::NONE; n] }
    }

    /// As [`new`](Self::new) with the robot's motor friction (Coulomb term smoothed over
    /// `smoothing` rad/s, 0 for the sign function).
    pub fn from_robot(robot: &ElasticRobot, gain: Real, dt: Real, source: TorqueSource, smoothing: Real) -> Self {
        let mut c = Self::new(robot.dof(), gain, dt, source);
        c.motor_friction = robot
            .joints()
            .iter()
            .map(|p| Friction { viscous: p.motor_viscous_friction, coulomb: p.motor_coulomb_friction, smoothing })
            .collect();
        c
    }
}

/// A momentum residual of an elastic-joint robot (see the [family docs](super)).
///
/// # Example
///
/// A two-joint arm held at rest against gravity by its springs (`θ − q = K⁻¹ g(q)`): with the
/// stiffness source the residual stays at zero.
///
/// ```
/// use nalgebra::DVector;
/// use resgen_runtime::algorithms::elastic::{self, ElasticData};
/// use resgen_runtime::dynamics::elastic::RuntimeElasticDynamics;
/// use resgen_runtime::model::elastic::{ElasticJoint, ElasticModel, ElasticRobot};
/// use resgen_runtime::observers::elastic::momentum::{ElasticMomentumConfig, ElasticMomentumObserver};
/// use resgen_runtime::observers::elastic::{ElasticSample, TorqueSource};
/// use resgen_runtime::sample_models::{TreeOptions, random_tree};
///
/// let robot = random_tree(2, 4, TreeOptions::default())?;
/// let params: Vec<_> = robot.joints().iter().map(|j| (j.name.clone(), ElasticJoint::new(500.0))).collect();
/// let elastic = ElasticRobot::new(robot, &params, "<example>")?;
/// let q = [0.4, -0.3];
/// let g = elastic::gravity(&elastic, &mut ElasticData::new(&elastic), &q)?.clone();
/// let theta: Vec<f64> = (0..2).map(|i| q[i] + g[i] / 500.0).collect();
/// let mut dynamics = RuntimeElasticDynamics::new(elastic, ElasticModel::Complete);
/// let cfg = ElasticMomentumConfig::new(2, 50.0, 1e-3, TorqueSource::Stiffness);
/// let mut observer = ElasticMomentumObserver::new(cfg)?;
/// let still = [0.0; 2];
/// let s = ElasticSample { q: &q, qd: &still, theta: &theta, thetad: &still, tau_m: &[], tau_j: &[] };
/// for _ in 0..100 {
///     observer.step(&mut dynamics, &s)?;
/// }
/// assert!(observer.residual().norm() < 1e-9);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Clone, Debug)]
pub struct ElasticMomentumObserver {
    cfg: ElasticMomentumConfig,
    alpha: Vec<Real>,
    started: bool,
    p_prev: DVector<Real>,
    hold_prev: DVector<Real>,
    trap_prev: DVector<Real>,
    m_prev: DVector<Real>,
    r: DVector<Real>,
    // Scratch (no state).
    p_full: DVector<Real>,
    beta: DVector<Real>,
    tau_j: DVector<Real>,
    p: DVector<Real>,
    hold: DVector<Real>,
    trap: DVector<Real>,
}

impl ElasticMomentumObserver {
    /// An observer for `n = cfg.gains.len()` joints.
    ///
    /// # Errors
    /// Vectors of different lengths, or a gain or sample time that is not a positive finite number.
    pub fn new(cfg: ElasticMomentumConfig) -> Result<Self, ElasticObserverError> {
        let n = cfg.gains.len();
        check_len("motor_friction", cfg.motor_friction.len(), n)?;
        check_gain_dt(&cfg.gains, cfg.dt)?;
        let alpha = cfg.gains.iter().map(|k| (-k * cfg.dt).exp()).collect();
        let z = DVector::zeros(n);
        Ok(ElasticMomentumObserver {
            cfg,
            alpha,
            started: false,
            p_prev: z.clone(),
            hold_prev: z.clone(),
            trap_prev: z.clone(),
            m_prev: z.clone(),
            r: z.clone(),
            p_full: DVector::zeros(2 * n),
            beta: z.clone(),
            tau_j: z.clone(),
            p: z.clone(),
            hold: z.clone(),
            trap: z,
        })
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.cfg.gains.len()
    }

    /// The configuration.
    pub fn config(&self) -> &ElasticMomentumConfig {
        &self.cfg
    }

    /// The residual of the last step (an estimate of `τ_C`, length `n`).
    pub fn residual(&self) -> &DVector<Real> {
        &self.r
    }

    /// Restarts the observer: the next step is `t = 0` (`r = 0`).
    pub fn reset(&mut self) {
        self.started = false;
        self.r.fill(0.0);
    }

    /// One sample (see [`ElasticSample`] for what each source needs). Returns `r`.
    ///
    /// # Errors
    /// A length mismatch, a missing or non-finite input, or a non-finite model value; the state is
    /// then unchanged.
    pub fn step<D: ElasticDynamics + ?Sized>(
        &mut self,
        dynamics: &mut D,
        s: &ElasticSample,
    ) -> Result<&DVector<Real>, ElasticObserverError> {
        let n = self.dof();
        check_len("dynamics", dynamics.dof(), n)?;
        check_sample(s, self.cfg.source, n)?;
        dynamics.elastic_residual_terms(s.q, s.qd, s.thetad, &mut self.p_full, &mut self.beta)?;
        check_finite("model p (q, qd, thetad too large?)", self.p_full.as_slice())?;
        check_finite("model beta (q, qd, thetad too large?)", self.beta.as_slice())?;
        if self.cfg.source == TorqueSource::Stiffness {
            dynamics.joint_torque(s.q, s.qd, s.theta, s.thetad, &mut self.tau_j)?;
            check_finite("model tau_J (theta − q too large?)", self.tau_j.as_slice())?;
        }
        for i in 0..n {
            let (p, hold, trap) = match self.cfg.source {
                TorqueSource::JointTorque => (self.p_full[i], 0.0, s.tau_j[i]),
                TorqueSource::Stiffness => (self.p_full[i], 0.0, self.tau_j[i]),
                TorqueSource::Total => {
                    (self.p_full[i] + self.p_full[n + i], s.tau_m[i], -self.cfg.motor_friction[i].torque(s.thetad[i]))
                }
            };
            (self.p[i], self.hold[i], self.trap[i]) = (p, hold, trap);
        }
        if self.started {
            let dt = self.cfg.dt;
            for i in 0..n {
                let input = self.hold_prev[i] + 0.5 * (self.trap_prev[i] + self.trap[i]);
                let mean = (self.p[i] - self.p_prev[i]) / dt - input + 0.5 * (self.beta[i] + self.m_prev[i]);
                let a = self.alpha[i];
                self.r[i] = a * self.r[i] + (1.0 - a) * mean;
            }
        } else {
            self.started = true;
            self.r.fill(0.0);
        }
        self.p_prev.copy_from(&self.p);
        self.hold_prev.copy_from(&self.hold);
        self.trap_prev.copy_from(&self.trap);
        self.m_prev.copy_from(&self.beta);
        Ok(&self.r)
    }
}
