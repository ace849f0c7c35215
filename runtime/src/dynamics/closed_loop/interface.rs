//! The [`Dynamics`] interface of [`ClosedLoopDynamics`]: every quantity in the active joints.

use nalgebra::{DMatrix, DVector};

use super::{ClosedLoopDynamics, LoopKinematics};
use crate::dynamics::check::{check_len, check_matrix, check_vector};
use crate::dynamics::{DimensionError, Dynamics};
use crate::spatial::{Real, Transform, Vec3};

impl<D: Dynamics, K: LoopKinematics> Dynamics for ClosedLoopDynamics<D, K> {
    fn dof(&self) -> usize {
        self.active.len()
    }

    /// The tree's bodies.
    fn bodies(&self) -> usize {
        self.q_t.len()
    }

    fn mass_matrix(&mut self, q: &[Real], m: &mut DMatrix<Real>) -> Result<(), DimensionError> {
        let n = self.active.len();
        check_matrix("m", m, n, n)?;
        self.state(q, None)?;
        let q_t = self.q_t.clone();
        self.tree.mass_matrix(&q_t, &mut self.mt)?;
        let mg = &self.mt * &self.g;
        m.gemm_tr(1.0, &self.g, &mg, 0.0);
        Ok(())
    }

    fn coriolis_matrix(&mut self, q: &[Real], qd: &[Real], s: &mut DMatrix<Real>) -> Result<(), DimensionError> {
        let n = self.active.len();
        check_matrix("s", s, n, n)?;
        self.reduced_coriolis(q, qd, s)
    }

    fn coriolis_vector(&mut self, q: &[Real], qd: &[Real], c: &mut DVector<Real>) -> Result<(), DimensionError> {
        let n = self.active.len();
        check_vector("c", c, n)?;
        let mut s = DMatrix::zeros(n, n);
        self.reduced_coriolis(q, qd, &mut s)?;
        c.gemv(1.0, &s, &DVector::from_column_slice(qd), 0.0);
        Ok(())
    }

    fn coriolis_transpose_qd(
        &mut self,
        q: &[Real],
        qd: &[Real],
        out: &mut DVector<Real>,
    ) -> Result<(), DimensionError> {
        let n = self.active.len();
        check_vector("out", out, n)?;
        let mut s = DMatrix::zeros(n, n);
        self.reduced_coriolis(q, qd, &mut s)?;
        out.gemv_tr(1.0, &s, &DVector::from_column_slice(qd), 0.0);
        Ok(())
    }

    fn gravity(&mut self, q: &[Real], g: &mut DVector<Real>) -> Result<(), DimensionError> {
        check_vector("g", g, self.active.len())?;
        self.state(q, None)?;
        let q_t = self.q_t.clone();
        self.tree.gravity(&q_t, &mut self.vt)?;
        g.gemv_tr(1.0, &self.g, &self.vt, 0.0);
        Ok(())
    }

    fn beta(&mut self, q: &[Real], qd: &[Real], out: &mut DVector<Real>) -> Result<(), DimensionError> {
        let n = self.active.len();
        check_vector("out", out, n)?;
        let mut st_qd = DVector::zeros(n);
        self.coriolis_transpose_qd(q, qd, &mut st_qd)?;
        self.gravity(q, out)?;
        *out -= st_qd;
        Ok(())
    }

    fn inverse_dynamics(
        &mut self,
        q: &[Real],
        qd: &[Real],
        qdd: &[Real],
        tau: &mut DVector<Real>,
    ) -> Result<(), DimensionError> {
        let n = self.active.len();
        check_len("qdd", qdd.len(), n)?;
        check_vector("tau", tau, n)?;
        self.state(q, Some(qd))?;
        // q̈_t = G q̈_a + γ(q̇_a).
        self.va.copy_from_slice(qd);
        self.gamma_of_va()?;
        self.va2.copy_from_slice(qdd);
        self.vt.gemv(1.0, &self.g, &self.va2, 1.0);
        let (q_t, qd_t, qdd_t) = (self.q_t.clone(), self.qd_t.clone(), self.vt.clone());
        self.tree.inverse_dynamics(&q_t, &qd_t, qdd_t.as_slice(), &mut self.vt2)?;
        tau.gemv_tr(1.0, &self.g, &self.vt2, 0.0);
        Ok(())
    }

    fn kinetic_energy(&mut self, q: &[Real], qd: &[Real]) -> Result<Real, DimensionError> {
        self.state(q, Some(qd))?;
        let (q_t, qd_t) = (self.q_t.clone(), self.qd_t.clone());
        self.tree.kinetic_energy(&q_t, &qd_t)
    }

    fn potential_energy(&mut self, q: &[Real]) -> Result<Real, DimensionError> {
        self.state(q, None)?;
        let q_t = self.q_t.clone();
        self.tree.potential_energy(&q_t)
    }

    fn residual_terms(
        &mut self,
        q: &[Real],
        qd: &[Real],
        p: &mut DVector<Real>,
        beta: &mut DVector<Real>,
    ) -> Result<Real, DimensionError> {
        let n = self.active.len();
        check_vector("p", p, n)?;
        check_vector("beta", beta, n)?;
        let mut s = DMatrix::zeros(n, n);
        self.reduced_coriolis(q, qd, &mut s)?;
        // p_a = Gᵀ M_t q̇_t; β_a = Gᵀ g_t − S_aᵀ q̇_a; T = ½ q̇_tᵀ M_t q̇_t.
        let qd_t = DVector::from_column_slice(&self.qd_t);
        let pt = &self.mt * &qd_t;
        p.gemv_tr(1.0, &self.g, &pt, 0.0);
        let q_t = self.q_t.clone();
        self.tree.gravity(&q_t, &mut self.vt)?;
        beta.gemv_tr(1.0, &self.g, &self.vt, 0.0);
        beta.gemv_tr(-1.0, &s, &DVector::from_column_slice(qd), 1.0);
        Ok(0.5 * qd_t.dot(&pt))
    }

    fn body_pose(&mut self, body: usize, q: &[Real]) -> Result<Transform, DimensionError> {
        crate::dynamics::check_body(body, self.q_t.len())?;
        self.state(q, None)?;
        let q_t = self.q_t.clone();
        self.tree.body_pose(body, &q_t)
    }

    fn point_jacobian(
        &mut self,
        body: usize,
        point: &Vec3,
        q: &[Real],
        jac: &mut DMatrix<Real>,
    ) -> Result<(), DimensionError> {
        crate::dynamics::check_body(body, self.q_t.len())?;
        check_matrix("jac", jac, 6, self.active.len())?;
        self.state(q, None)?;
        let q_t = self.q_t.clone();
        self.tree.point_jacobian(body, point, &q_t, &mut self.jt)?;
        jac.gemm(1.0, &self.jt, &self.g, 0.0);
        Ok(())
    }
}
