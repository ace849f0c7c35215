//! The interface of elastic-joint dynamics the elastic observers are written against, implemented by
//! the numeric runtime ([`RuntimeElasticDynamics`]) and by generated crates.
//!
//! Conventions (seed 000, "Robots with elastic joints" and "A more complete dynamic model"):
//! coordinates `x = (q, θ)`, `n = dof()` joints; momenta `p = (p_q, p_θ) = 𝓜(q) ẋ` with
//! `p_q = M q̇ + N θ̇`, `p_θ = Nᵀ q̇ + M_m θ̇` (`N = 0` in Spong's model); link equation
//! `ṗ_q = τ_C + τ_J − β_q` with `β_q = g(q) − ∂T/∂q`; motor equation `ṗ_θ = τ − f_m − τ_J`;
//! `τ_J = K (θ − q) + D (θ̇ − q̇)`.

use nalgebra::DVector;

use super::check::check_vector;
use super::{DimensionError, check_len};
use crate::algorithms::elastic::{self, ElasticData};
use crate::model::elastic::{ElasticModel, ElasticRobot};
use crate::spatial::Real;

/// Elastic-joint dynamics of one robot (see the [module docs](self)).
///
/// Every method checks the lengths of its arguments and returns a [`DimensionError`] on a mismatch.
pub trait ElasticDynamics {
    /// Number of joints `n` (the model has `2n` coordinates).
    fn dof(&self) -> usize;

    /// The model (complete or Spong's).
    fn model(&self) -> ElasticModel;

    /// The elastic residuals' hot path in one call: the momenta `p = (p_q, p_θ)` into `p`
    /// (length `2n`) and `β_q = g − ∂T/∂q` into `beta` (length `n`) at `q`, `q̇`, `θ̇` (length `n`);
    /// returns the kinetic energy `T` of links and rotors.
    fn elastic_residual_terms(
        &mut self,
        q: &[Real],
        qd: &[Real],
        thetad: &[Real],
        p: &mut DVector<Real>,
        beta: &mut DVector<Real>,
    ) -> Result<Real, DimensionError>;

    /// The joint torque `τ_J = K (θ − q) + D (θ̇ − q̇)` into `out` (length `n`).
    fn joint_torque(
        &mut self,
        q: &[Real],
        qd: &[Real],
        theta: &[Real],
        thetad: &[Real],
        out: &mut DVector<Real>,
    ) -> Result<(), DimensionError>;

    /// The joint damping `D_i` per joint (length `n`).
    fn joint_damping(&self) -> &[Real];

    /// The link-side kinetic energy `T_q = ½ q̇ᵀ M(q) q̇` (rotor masses and transverse inertias on the
    /// links; Spong's `T_q`).
    fn link_kinetic_energy(&mut self, q: &[Real], qd: &[Real]) -> Result<Real, DimensionError>;

    /// The gravity potential `U_g(q)` of links and rotors.
    fn gravity_energy(&mut self, q: &[Real]) -> Result<Real, DimensionError>;

    /// The spring energy `U_e = ½ (θ − q)ᵀ K (θ − q)`.
    fn elastic_energy(&mut self, q: &[Real], theta: &[Real]) -> Result<Real, DimensionError>;
}

/// [`ElasticDynamics`] computed by the numeric runtime ([`crate::algorithms::elastic`]).
#[derive(Clone, Debug)]
pub struct RuntimeElasticDynamics {
    robot: ElasticRobot,
    model: ElasticModel,
    data: ElasticData,
    damping: Vec<Real>,
    xd: DVector<Real>,
    sxd: DVector<Real>,
}

impl RuntimeElasticDynamics {
    /// Dynamics of `robot` under `model`, with buffers allocated once.
    pub fn new(robot: ElasticRobot, model: ElasticModel) -> Self {
        let n = robot.dof();
        let data = ElasticData::new(&robot);
        let damping = robot.joints().iter().map(|p| p.damping).collect();
        RuntimeElasticDynamics { robot, model, data, damping, xd: DVector::zeros(2 * n), sxd: DVector::zeros(2 * n) }
    }

    /// The robot.
    pub fn robot(&self) -> &ElasticRobot {
        &self.robot
    }
}

impl ElasticDynamics for RuntimeElasticDynamics {
    fn dof(&self) -> usize {
        self.robot.dof()
    }

    fn model(&self) -> ElasticModel {
        self.model
    }

    fn elastic_residual_terms(
        &mut self,
        q: &[Real],
        qd: &[Real],
        thetad: &[Real],
        p: &mut DVector<Real>,
        beta: &mut DVector<Real>,
    ) -> Result<Real, DimensionError> {
        let n = self.robot.dof();
        check_vector("p", p, 2 * n)?;
        check_vector("beta", beta, n)?;
        check_len("qd", qd.len(), n)?;
        check_len("thetad", thetad.len(), n)?;
        self.xd.rows_mut(0, n).copy_from_slice(qd);
        self.xd.rows_mut(n, n).copy_from_slice(thetad);
        let m = elastic::mass_matrix(&self.robot, self.model, &mut self.data, q)?;
        m.mul_to(&self.xd, p);
        let t = 0.5 * self.xd.dot(p);
        let s = elastic::coriolis_matrix(&self.robot, self.model, &mut self.data, q, qd, thetad)?;
        // ∂T/∂x = 𝓢ᵀ ẋ (Christoffel form).
        s.tr_mul_to(&self.xd, &mut self.sxd);
        let g = elastic::gravity(&self.robot, &mut self.data, q)?;
        for i in 0..n {
            beta[i] = g[i] - self.sxd[i];
        }
        Ok(t)
    }

    fn joint_torque(
        &mut self,
        q: &[Real],
        qd: &[Real],
        theta: &[Real],
        thetad: &[Real],
        out: &mut DVector<Real>,
    ) -> Result<(), DimensionError> {
        let n = self.robot.dof();
        for (name, s) in [("q", q), ("qd", qd), ("theta", theta), ("thetad", thetad)] {
            check_len(name, s.len(), n)?;
        }
        check_vector("out", out, n)?;
        self.robot.joint_torque_into(q, qd, theta, thetad, out.as_mut_slice());
        Ok(())
    }

    fn joint_damping(&self) -> &[Real] {
        &self.damping
    }

    fn link_kinetic_energy(&mut self, q: &[Real], qd: &[Real]) -> Result<Real, DimensionError> {
        let n = self.robot.dof();
        check_len("qd", qd.len(), n)?;
        crate::algorithms::energy::kinetic_energy(self.robot.rotors_fixed(), self.data.fixed_data(), q, qd)
    }

    fn gravity_energy(&mut self, q: &[Real]) -> Result<Real, DimensionError> {
        crate::algorithms::energy::potential_energy(self.robot.rotors_fixed(), self.data.fixed_data(), q)
    }

    fn elastic_energy(&mut self, q: &[Real], theta: &[Real]) -> Result<Real, DimensionError> {
        let n = self.robot.dof();
        check_len("q", q.len(), n)?;
        check_len("theta", theta.len(), n)?;
        Ok(self.robot.elastic_energy(q, theta))
    }
}
