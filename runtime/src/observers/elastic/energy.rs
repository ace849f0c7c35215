//! The energy (scalar) residuals of elastic-joint robots (see the [family docs](super)):
//! `σ̇ = k_σ (q̇ᵀ τ_C − σ)`, detection only.

use nalgebra::DVector;

use super::{ElasticDynamics, ElasticObserverError, ElasticSample, TorqueSource, check_gain_dt, check_sample};
use crate::dynamics::{check_finite, check_len};
use crate::model::elastic::ElasticModel;
use crate::observers::Friction;
use crate::spatial::Real;

/// An energy residual of an elastic-joint robot (see the [family docs](super)).
#[derive(Clone, Debug)]
pub struct ElasticEnergyObserver {
    gain: Real,
    dt: Real,
    alpha: Real,
    source: TorqueSource,
    motor_friction: Vec<Friction>,
    started: bool,
    e_prev: Real,
    hold_prev: Vec<Real>,
    thetad_prev: Vec<Real>,
    power_prev: Real,
    sigma: Real,
    // Scratch (no state).
    p_full: DVector<Real>,
    beta: DVector<Real>,
    tau_j: DVector<Real>,
}

impl ElasticEnergyObserver {
    /// An observer with gain `k_σ` (1/s) and sample time `dt` for `source`, with the motor friction
    /// per joint (used by [`TorqueSource::Total`]; length `n`).
    ///
    /// # Errors
    /// A gain or sample time that is not a positive finite number.
    pub fn new(
        gain: Real,
        dt: Real,
        source: TorqueSource,
        motor_friction: Vec<Friction>,
    ) -> Result<Self, ElasticObserverError> {
        check_gain_dt(&[gain], dt)?;
        let n = motor_friction.len();
        Ok(ElasticEnergyObserver {
            gain,
            dt,
            alpha: (-gain * dt).exp(),
            source,
            motor_friction,
            started: false,
            e_prev: 0.0,
            hold_prev: vec![0.0; n],
            thetad_prev: vec![0.0; n],
            power_prev: 0.0,
            sigma: 0.0,
            p_full: DVector::zeros(2 * n),
            beta: DVector::zeros(n),
            tau_j: DVector::zeros(n),
        })
    }

    /// The residual of the last step (an estimate of the external power `q̇ᵀ τ_C`, W).
    pub fn residual(&self) -> Real {
        self.sigma
    }

    /// The gain `k_σ`.
    pub fn gain(&self) -> Real {
        self.gain
    }

    /// Restarts the observer (`σ = 0` at the next step).
    pub fn reset(&mut self) {
        self.started = false;
        self.sigma = 0.0;
    }

    /// One sample; returns `σ`.
    ///
    /// # Errors
    /// A link-side source with the complete model, a length mismatch, a missing or non-finite input
    /// or a non-finite model value; the state is then unchanged.
    pub fn step<D: ElasticDynamics + ?Sized>(
        &mut self,
        dynamics: &mut D,
        s: &ElasticSample,
    ) -> Result<Real, ElasticObserverError> {
        let n = self.motor_friction.len();
        check_len("dynamics", dynamics.dof(), n)?;
        if self.source != TorqueSource::Total && dynamics.model() == ElasticModel::Complete {
            return Err(ElasticObserverError::LinkEnergyNeedsSpong { variant: self.source.name() });
        }
        check_sample(s, self.source, n)?;
        let (energy, power) = match self.source {
            TorqueSource::JointTorque | TorqueSource::Stiffness => {
                let e = dynamics.link_kinetic_energy(s.q, s.qd)? + dynamics.gravity_energy(s.q)?;
                let tau_j: &[Real] = if self.source == TorqueSource::JointTorque {
                    s.tau_j
                } else {
                    dynamics.joint_torque(s.q, s.qd, s.theta, s.thetad, &mut self.tau_j)?;
                    self.tau_j.as_slice()
                };
                (e, s.qd.iter().zip(tau_j).map(|(a, b)| a * b).sum::<Real>())
            }
            TorqueSource::Total => {
                let t = dynamics.elastic_residual_terms(s.q, s.qd, s.thetad, &mut self.p_full, &mut self.beta)?;
                let e = t + dynamics.gravity_energy(s.q)? + dynamics.elastic_energy(s.q, s.theta)?;
                // Friction and damping powers (the motor torque's, held over the step, is added below).
                let damping = dynamics.joint_damping();
                let mut p = 0.0;
                for i in 0..n {
                    let slip = s.thetad[i] - s.qd[i];
                    p -= s.thetad[i] * self.motor_friction[i].torque(s.thetad[i]) + damping[i] * slip * slip;
                }
                (e, p)
            }
        };
        check_finite("model energy (state too large?)", &[energy, power])?;
        if self.started {
            let mut input = 0.5 * (self.power_prev + power);
            if self.source == TorqueSource::Total {
                input += (0..n).map(|i| 0.5 * (self.thetad_prev[i] + s.thetad[i]) * self.hold_prev[i]).sum::<Real>();
            }
            let mean = (energy - self.e_prev) / self.dt - input;
            self.sigma = self.alpha * self.sigma + (1.0 - self.alpha) * mean;
        } else {
            self.started = true;
            self.sigma = 0.0;
        }
        self.e_prev = energy;
        self.power_prev = power;
        self.thetad_prev.copy_from_slice(s.thetad);
        if self.source == TorqueSource::Total {
            self.hold_prev.copy_from_slice(s.tau_m);
        }
        Ok(self.sigma)
    }
}
