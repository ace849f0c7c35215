//! [`RuntimeDynamics`]: the [`Dynamics`] interface computed by the numeric runtime's recursive
//! algorithms ([`crate::algorithms`]).

use nalgebra::{DMatrix, DVector};

use super::check::{check_body, check_len, check_matrix, check_vector};
use super::{DimensionError, Dynamics};
use crate::Robot;
use crate::algorithms::{Data, coriolis, crba, energy, fk, jacobian, rnea};
use crate::spatial::{Real, Transform, Vec3};

/// [`Dynamics`] computed by the numeric runtime's recursive algorithms.
///
/// Each method runs the algorithm of [`crate::algorithms`] it names (CRBA for `M`, RNEA for `τ`
/// and `g`, the Christoffel-form Coriolis algorithm for `S`) on buffers allocated once, in
/// [`new`](Self::new).
///
/// # Example
///
/// The gravity torque is the gradient of the potential energy, `g(q) = ∂U/∂q`: checked here by
/// central differences on the UR5.
///
/// ```
/// use nalgebra::DVector;
/// use resgen_runtime::parse::{LoadOptions, load};
/// use resgen_runtime::{Dynamics, RuntimeDynamics};
///
/// let file = concat!(env!("CARGO_MANIFEST_DIR"), "/../robots/ur5.urdf");
/// let mut ur5 = RuntimeDynamics::new(load(file, &LoadOptions::default()).unwrap());
/// let q = [0.3, -1.2, 1.5, -0.4, 0.8, 0.1];
/// let mut g = DVector::zeros(ur5.dof());
/// ur5.gravity(&q, &mut g).unwrap();
/// let h = 1e-6;
/// for i in 0..ur5.dof() {
///     let (mut plus, mut minus) = (q, q);
///     plus[i] += h;
///     minus[i] -= h;
///     let du = (ur5.potential_energy(&plus).unwrap() - ur5.potential_energy(&minus).unwrap()) / (2.0 * h);
///     assert!((g[i] - du).abs() < 1e-6 * (1.0 + g.amax()), "joint {i}: g = {}, ∂U/∂q = {du}", g[i]);
/// }
/// ```
#[derive(Clone, Debug)]
pub struct RuntimeDynamics {
    robot: Robot,
    data: Data,
}

impl RuntimeDynamics {
    /// Dynamics of `robot` with freshly allocated work buffers.
    pub fn new(robot: Robot) -> Self {
        let data = Data::new(&robot);
        RuntimeDynamics { robot, data }
    }

    /// The robot.
    pub fn robot(&self) -> &Robot {
        &self.robot
    }
}

impl Dynamics for RuntimeDynamics {
    fn dof(&self) -> usize {
        self.robot.dof()
    }

    fn mass_matrix(&mut self, q: &[Real], m: &mut DMatrix<Real>) -> Result<(), DimensionError> {
        let n = self.dof();
        check_matrix("m", m, n, n)?;
        m.copy_from(crba::mass_matrix(&self.robot, &mut self.data, q)?);
        Ok(())
    }

    fn coriolis_matrix(&mut self, q: &[Real], qd: &[Real], s: &mut DMatrix<Real>) -> Result<(), DimensionError> {
        let n = self.dof();
        check_matrix("s", s, n, n)?;
        s.copy_from(coriolis::coriolis_matrix(&self.robot, &mut self.data, q, qd)?);
        Ok(())
    }

    fn coriolis_vector(&mut self, q: &[Real], qd: &[Real], c: &mut DVector<Real>) -> Result<(), DimensionError> {
        check_vector("c", c, self.dof())?;
        // RNEA with q̈ = 0 and without gravity is C q̇ (RBDA §5.3).
        rnea::nonlinear_effects(&self.robot, &mut self.data, q, qd)?; // into data.tau
        rnea::gravity(&self.robot, &mut self.data, q)?; // into data.gravity
        c.copy_from(&self.data.tau);
        *c -= &self.data.gravity;
        Ok(())
    }

    fn coriolis_transpose_qd(
        &mut self,
        q: &[Real],
        qd: &[Real],
        out: &mut DVector<Real>,
    ) -> Result<(), DimensionError> {
        check_vector("out", out, self.dof())?;
        let n = self.dof();
        check_len("qd", qd.len(), n)?;
        let s = coriolis::coriolis_matrix(&self.robot, &mut self.data, q, qd)?;
        s.tr_mul_to(&nalgebra::DVectorView::from_slice(qd, n), out);
        Ok(())
    }

    fn gravity(&mut self, q: &[Real], g: &mut DVector<Real>) -> Result<(), DimensionError> {
        check_vector("g", g, self.dof())?;
        g.copy_from(rnea::gravity(&self.robot, &mut self.data, q)?);
        Ok(())
    }

    fn beta(&mut self, q: &[Real], qd: &[Real], out: &mut DVector<Real>) -> Result<(), DimensionError> {
        // β = g − Sᵀq̇
        self.coriolis_transpose_qd(q, qd, out)?;
        out.neg_mut();
        *out += rnea::gravity(&self.robot, &mut self.data, q)?;
        Ok(())
    }

    fn inverse_dynamics(
        &mut self,
        q: &[Real],
        qd: &[Real],
        qdd: &[Real],
        tau: &mut DVector<Real>,
    ) -> Result<(), DimensionError> {
        check_vector("tau", tau, self.dof())?;
        tau.copy_from(rnea::rnea(&self.robot, &mut self.data, q, qd, qdd)?);
        Ok(())
    }

    fn kinetic_energy(&mut self, q: &[Real], qd: &[Real]) -> Result<Real, DimensionError> {
        energy::kinetic_energy(&self.robot, &mut self.data, q, qd)
    }

    fn potential_energy(&mut self, q: &[Real]) -> Result<Real, DimensionError> {
        energy::potential_energy(&self.robot, &mut self.data, q)
    }

    fn residual_terms(
        &mut self,
        q: &[Real],
        qd: &[Real],
        p: &mut DVector<Real>,
        beta: &mut DVector<Real>,
    ) -> Result<Real, DimensionError> {
        // The runtime's equivalent of the fused kernel: CRBA + Coriolis matrix + gravity.
        let n = self.dof();
        check_vector("p", p, n)?;
        check_len("qd", qd.len(), n)?;
        let m = crba::mass_matrix(&self.robot, &mut self.data, q)?;
        let mut t = 0.0;
        for i in 0..n {
            p[i] = (0..n).map(|k| m[(i, k)] * qd[k]).sum();
            t += 0.5 * qd[i] * p[i];
        }
        self.beta(q, qd, beta)?;
        Ok(t)
    }

    fn body_pose(&mut self, body: usize, q: &[Real]) -> Result<Transform, DimensionError> {
        check_body(body, self.dof())?;
        fk::forward_kinematics(&self.robot, &mut self.data, q)?;
        Ok(self.data.world_x_body[body])
    }

    fn point_jacobian(
        &mut self,
        body: usize,
        point: &Vec3,
        q: &[Real],
        jac: &mut DMatrix<Real>,
    ) -> Result<(), DimensionError> {
        check_body(body, self.dof())?;
        fk::forward_kinematics(&self.robot, &mut self.data, q)?;
        jacobian::point_jacobian(&self.robot, &self.data, Some(body), point, jac)
    }
}
