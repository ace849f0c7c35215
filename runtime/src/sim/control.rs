//! The controller: PD + gravity compensation or computed torque, evaluated at the control rate on
//! the controller's (possibly erroneous) model of the robot.

use nalgebra::{DMatrix, DVector};

use super::Controller;
use super::error::ScenarioError;
use crate::dynamics::{Dynamics, RuntimeDynamics};
use crate::spatial::Real;

/// The controller: its model of the robot and its work buffers.
pub(super) struct ControlLaw<'s, D = RuntimeDynamics> {
    pub(super) law: &'s Controller,
    pub(super) kp: &'s [Real],
    pub(super) kd: &'s [Real],
    pub(super) model: D,
    pub(super) mq: DMatrix<Real>,
    pub(super) buf: DVector<Real>,
}

impl<D: Dynamics> ControlLaw<'_, D> {
    /// The commanded torque at measured `(qm, q̇m)` for the desired `(q_d, q̇_d, q̈_d)` (zero on
    /// unactuated joints).
    ///
    /// # Errors
    /// [`ScenarioError::Dimension`] only (the sizes are checked before the run).
    pub(super) fn torque(
        &mut self,
        actuated: &[bool],
        qm: &[Real],
        qdm: &[Real],
        desired: &(Vec<Real>, Vec<Real>, Vec<Real>),
    ) -> Result<Vec<Real>, ScenarioError> {
        let n = qm.len();
        let (qdes, qddes, qdddes) = desired;
        let (kp, kd) = (self.kp, self.kd);
        let mut tau = vec![0.0; n];
        match self.law {
            Controller::PdGravity { .. } => {
                self.model.gravity(qm, &mut self.buf)?;
                for i in 0..n {
                    tau[i] = kp[i] * (qdes[i] - qm[i]) + kd[i] * (qddes[i] - qdm[i]) + self.buf[i];
                }
            }
            Controller::ComputedTorque { .. } => {
                let a: Vec<Real> =
                    (0..n).map(|i| qdddes[i] + kp[i] * (qdes[i] - qm[i]) + kd[i] * (qddes[i] - qdm[i])).collect();
                self.model.mass_matrix(qm, &mut self.mq)?;
                self.model.inverse_dynamics(qm, qdm, &vec![0.0; n], &mut self.buf)?;
                let ma = &self.mq * DVector::from_column_slice(&a);
                for i in 0..n {
                    tau[i] = ma[i] + self.buf[i];
                }
            }
        }
        for (t, &a) in tau.iter_mut().zip(actuated) {
            if !a {
                *t = 0.0;
            }
        }
        Ok(tau)
    }
}
