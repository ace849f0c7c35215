//! The plant: forward dynamics `q̈ = M(q)⁻¹ (τ_applied + Σ J_cᵀ F − C(q, q̇) q̇ − g(q) − τ_e(q) −
//! τ_f(q̇))` (Featherstone RBDA §6.1, via CRBA and RNEA with external forces; `τ_e` the joint torque
//! of the links' known constant wrenches), integrated with the classical fourth-order Runge–Kutta
//! method at a fine step.
//!
//! Every step checks what it computes: a non-finite contact force, bias, friction torque, inertia
//! matrix or acceleration, and a singular inertia matrix, are errors with the time and the
//! quantity, never replaced by a made-up value.

use nalgebra::{DMatrix, DVector};

use super::error::{ScenarioError, Singularity};
use super::{Contact, Scenario};
use crate::Robot;
use crate::algorithms::{Data, crba, external_wrench, fk, jacobian, rnea};
use crate::spatial::{Force, Real};

/// A time rounded to the nanosecond, for messages.
pub(super) fn ns(t: Real) -> Real {
    (t * 1e9).round() / 1e9
}

/// Fails with [`ScenarioError::NonFinite`] at the first non-finite entry of `values` (one per
/// joint): `what` is the quantity's name before its 1-based joint number (`measured torque τ`).
pub(super) fn finite(
    robot: &Robot,
    t: Real,
    values: &[Real],
    what: &str,
    hint: &'static str,
) -> Result<(), ScenarioError> {
    match values.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(i) => {
            let name = robot.joints().get(i).map_or("?", |j| j.name.as_str());
            let quantity = format!("{what}{} (\"{name}\")", i + 1);
            Err(ScenarioError::NonFinite { t: ns(t), quantity, value: values[i], hint })
        }
    }
}

/// Fails with [`ScenarioError::Diverged`] when a position or velocity is not finite or beyond
/// `bound`.
pub(super) fn diverged(robot: &Robot, t: Real, q: &[Real], qd: &[Real], bound: Real) -> Result<(), ScenarioError> {
    let n = q.len();
    match q.iter().chain(qd).position(|v| !v.is_finite() || v.abs() > bound) {
        None => Ok(()),
        Some(i) => {
            let (what, value) = if i < n { ("joint position q", q[i]) } else { ("joint velocity q̇", qd[i - n]) };
            let name = robot.joints().get(i % n).map_or("?", |j| j.name.as_str());
            let quantity = format!("{what}{} (\"{name}\")", i % n + 1);
            Err(ScenarioError::Diverged { t: ns(t), quantity, value })
        }
    }
}

/// Fails with [`ScenarioError::NonFinite`] at the first non-finite entry of the inertia matrix `m`.
fn finite_matrix(t: Real, m: &DMatrix<Real>) -> Result<(), ScenarioError> {
    match m.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(k) => {
            let (r, c) = (k % m.nrows() + 1, k / m.nrows() + 1);
            let (quantity, value) = (format!("the inertia matrix entry M[{r}][{c}]"), m.as_slice()[k]);
            let hint = "a prismatic joint's position is too large";
            Err(ScenarioError::NonFinite { t: ns(t), quantity, value, hint })
        }
    }
}

/// Why `m` (whose Cholesky factorization failed) is singular: the first joint whose column has no
/// inertia (a zero diagonal, relative to the largest), or else the first joint whose leading
/// minor is not positive definite.
pub(super) fn singular(robot: &Robot, t: Real, m: &DMatrix<Real>) -> ScenarioError {
    let n = m.nrows();
    let largest = (0..n).map(|i| m[(i, i)].abs()).fold(0.0, Real::max);
    let (j, cause) = match (0..n).find(|&i| m[(i, i)] <= 1e-12 * largest) {
        Some(i) => (i, Singularity::NoInertia),
        None => {
            let k = (1..=n).find(|&k| m.view((0, 0), (k, k)).clone_owned().cholesky().is_none()).unwrap_or(n);
            (k.saturating_sub(1), Singularity::Dependent)
        }
    };
    let name = robot.joints().get(j).map_or("?", |x| x.name.as_str()).to_string();
    ScenarioError::SingularInertia { t: ns(t), joint: j + 1, name, cause }
}

/// The true robot and the work buffers of its forward dynamics.
pub(super) struct Plant<'a> {
    pub(super) robot: &'a Robot,
    pub(super) data: Data,
    pub(super) jac: DMatrix<Real>,
    pub(super) fext: Vec<Force>,
    pub(super) friction: bool,
}

impl Plant<'_> {
    /// External joint torque of the active contacts at time `t`, and the spatial forces.
    ///
    /// # Errors
    /// A non-finite contact force or joint torque (a force or point too large).
    pub(super) fn contacts(
        &mut self,
        contacts: &[Contact],
        q: &[Real],
        t: Real,
    ) -> Result<DVector<Real>, ScenarioError> {
        let n = self.robot.dof();
        let mut tau = DVector::zeros(n);
        self.fext.iter_mut().for_each(|f| *f = Force::zero());
        if contacts.iter().all(|c| t < c.start || t >= c.end) {
            return Ok(tau);
        }
        fk::forward_kinematics(self.robot, &mut self.data, q)?;
        for c in contacts.iter().filter(|c| t >= c.start && t < c.end && c.body < n) {
            let p = self.data.world_x_body[c.body].transform_point(&c.point);
            let f = c.force_at(t);
            self.fext[c.body] += Force::at_point(&f, &p);
            jacobian::point_jacobian_world(self.robot, &self.data, Some(c.body), &p, &mut self.jac)?;
            let w = DVector::from_column_slice(&[f.x, f.y, f.z, 0.0, 0.0, 0.0]);
            tau += self.jac.transpose() * w;
        }
        let hint = "a contact's force or point is too large";
        finite(self.robot, t, tau.as_slice(), "contact torque τ_ext", hint)?;
        for (b, f) in self.fext.iter().enumerate() {
            if let Some(&value) = f.ang.iter().chain(f.lin.iter()).find(|v| !v.is_finite()) {
                let quantity = format!("the contact wrench on body {}", b + 1);
                return Err(ScenarioError::NonFinite { t: ns(t), quantity, value, hint });
            }
        }
        Ok(tau)
    }

    /// `q̈` at `(q, q̇)` under the joint torque `tau` and the contacts active at `t`.
    ///
    /// # Errors
    /// A non-finite quantity on the way, or a singular inertia matrix; reported as
    /// [`ScenarioError::Diverged`] when the state (a Runge–Kutta stage) has left the physical range.
    fn qdd(
        &mut self,
        q: &[Real],
        qd: &[Real],
        tau: &[Real],
        contacts: &[Contact],
        t: Real,
    ) -> Result<Vec<Real>, ScenarioError> {
        self.accelerations(q, qd, tau, contacts, t)
            .map_err(|e| diverged(self.robot, t, q, qd, super::STATE_BOUND).err().unwrap_or(e))
    }

    /// [`Plant::qdd`], without the divergence diagnosis.
    fn accelerations(
        &mut self,
        q: &[Real],
        qd: &[Real],
        tau: &[Real],
        contacts: &[Contact],
        t: Real,
    ) -> Result<Vec<Real>, ScenarioError> {
        let n = self.robot.dof();
        self.contacts(contacts, q, t)?;
        let zero = vec![0.0; n];
        let bias = rnea::rnea_with_external(self.robot, &mut self.data, q, qd, &zero, &self.fext)?.clone_owned();
        let hint = "the state or the contact forces are too large";
        finite(self.robot, t, bias.as_slice(), "bias torque (Coriolis, gravity, contacts) of joint ", hint)?;
        let mut rhs = DVector::from_column_slice(tau) - bias;
        if self.robot.has_external_wrenches() {
            rhs -= external_wrench::external_wrench_torque(self.robot, &mut self.data, q)?;
            let hint = "the links' external wrenches or the positions are too large";
            finite(self.robot, t, rhs.as_slice(), "torque of the links' external wrenches at joint ", hint)?;
        }
        if self.friction {
            for (i, j) in self.robot.joints().iter().enumerate() {
                let s = if qd[i] > 0.0 {
                    1.0
                } else if qd[i] < 0.0 {
                    -1.0
                } else {
                    0.0
                };
                rhs[i] -= j.drive.viscous_friction * qd[i] + j.drive.coulomb_friction * s;
            }
            let hint = "the robot's friction coefficients or the velocities are too large";
            finite(self.robot, t, rhs.as_slice(), "friction torque of joint ", hint)?;
        }
        let m = crba::mass_matrix(self.robot, &mut self.data, q)?.clone_owned();
        finite_matrix(t, &m)?;
        let Some(ch) = m.cholesky() else {
            let m = crba::mass_matrix(self.robot, &mut self.data, q)?;
            return Err(singular(self.robot, t, m));
        };
        let qdd: Vec<Real> = ch.solve(&rhs).iter().copied().collect();
        let hint = "M(q) is nearly singular or the torques are too large";
        finite(self.robot, t, &qdd, "joint acceleration q̈", hint)?;
        Ok(qdd)
    }

    /// Checks that the inertia matrix at `q` is positive definite (before a run: `t = 0`).
    ///
    /// # Errors
    /// [`ScenarioError::SingularInertia`] naming the joint; a non-finite matrix.
    pub(super) fn check_inertia(&mut self, q: &[Real], t: Real) -> Result<(), ScenarioError> {
        let m = crba::mass_matrix(self.robot, &mut self.data, q)?;
        finite_matrix(t, m)?;
        match m.clone_owned().cholesky() {
            Some(_) => Ok(()),
            None => Err(singular(self.robot, t, m)),
        }
    }

    /// Integrates one control period from `t` with the torque `applied` held: `substeps` steps of
    /// the classical Runge–Kutta method, contacts switched at substep midpoints.
    ///
    /// # Errors
    /// As [`Plant::qdd`], at the substep's midpoint.
    pub(super) fn integrate_period(
        &mut self,
        scenario: &Scenario,
        t: Real,
        applied: &[Real],
        q: &mut [Real],
        qd: &mut [Real],
    ) -> Result<(), ScenarioError> {
        let n = q.len();
        let h = scenario.control_dt / scenario.substeps as Real;
        for sub in 0..scenario.substeps {
            let ts = t + sub as Real * h;
            // Contacts are switched at substep boundaries: evaluated at the substep's midpoint.
            let tc = ts + h / 2.0;
            let add = |x: &[Real], dx: &[Real], s: Real| x.iter().zip(dx).map(|(a, b)| a + s * b).collect::<Vec<_>>();
            let k1v = self.qdd(q, qd, applied, &scenario.contacts, tc)?;
            let k1q = qd.to_vec();
            let (q2, v2) = (add(q, &k1q, h / 2.0), add(qd, &k1v, h / 2.0));
            let k2v = self.qdd(&q2, &v2, applied, &scenario.contacts, tc)?;
            let (q3, v3) = (add(q, &v2, h / 2.0), add(qd, &k2v, h / 2.0));
            let k3v = self.qdd(&q3, &v3, applied, &scenario.contacts, tc)?;
            let (q4, v4) = (add(q, &v3, h), add(qd, &k3v, h));
            let k4v = self.qdd(&q4, &v4, applied, &scenario.contacts, tc)?;
            for i in 0..n {
                q[i] += h / 6.0 * (k1q[i] + 2.0 * v2[i] + 2.0 * v3[i] + v4[i]);
                qd[i] += h / 6.0 * (k1v[i] + 2.0 * k2v[i] + 2.0 * k3v[i] + k4v[i]);
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    //! The plant's failures during a run (the run itself checks `q0` first, so a singular matrix
    //! there is found before this path).
    use super::*;
    use crate::model::{JointKind, JointSpec, JointSpecKind, LinkSpec, RobotBuilder};
    use crate::spatial::{Inertia, Mat3, Transform, Vec3};

    /// Two joints about z; the tip link is massless unless `tip_mass`.
    fn robot(tip_mass: Real) -> Robot {
        let rod = |m: Real| Inertia::from_com(m, &Vec3::new(0.1, 0.0, 0.0), &(Mat3::identity() * (m * 0.01)));
        let mut b = RobotBuilder::new("chain", "<test>");
        b.order = crate::model::ChildOrder::Declaration;
        b.link(LinkSpec::new("base", Inertia::zero()));
        b.link(LinkSpec::new("upper", rod(1.0)));
        b.link(LinkSpec::new("lower", rod(tip_mass)));
        b.joint(JointSpec::new("shoulder", JointSpecKind::Moving(JointKind::Continuous), "base", "upper"));
        let mut tip = JointSpec::new("tip", JointSpecKind::Moving(JointKind::Continuous), "upper", "lower");
        tip.origin = Transform::new(Mat3::identity(), Vec3::new(0.3, 0.0, 0.0));
        b.joint(tip);
        b.build().unwrap()
    }

    fn plant(robot: &Robot) -> Plant<'_> {
        let n = robot.dof();
        Plant {
            robot,
            data: Data::new(robot),
            jac: DMatrix::zeros(6, n),
            fext: vec![Force::zero(); n],
            friction: false,
        }
    }

    #[test]
    fn a_singular_inertia_matrix_is_an_error_not_a_zero_acceleration() {
        let r = robot(0.0);
        match plant(&r).qdd(&[0.2, 0.4], &[0.0, 0.0], &[0.0, -50.0], &[], 0.4125) {
            Err(ScenarioError::SingularInertia { t, joint: 2, cause: Singularity::NoInertia, .. }) => {
                assert_eq!(t, 0.4125);
            }
            other => panic!("expected a singular inertia matrix, got {other:?}"),
        }
        let r = robot(1.0);
        let qdd = plant(&r).qdd(&[0.2, 0.4], &[0.0, 0.0], &[0.0, -50.0], &[], 0.4125).unwrap();
        assert!(qdd[1] < -1.0, "{qdd:?}");
    }

    #[test]
    fn failed_algorithms_and_non_finite_stages_are_errors() {
        let r = robot(1.0);
        let mut p = plant(&r);
        assert!(matches!(p.qdd(&[0.2], &[0.0], &[0.0], &[], 0.1), Err(ScenarioError::Dimension(_))));
        match p.qdd(&[0.2, 0.4], &[Real::NAN, 0.0], &[0.0, 0.0], &[], 0.1) {
            Err(ScenarioError::Diverged { quantity, .. }) => assert!(quantity.contains("q̇1"), "{quantity}"),
            other => panic!("expected a divergence, got {other:?}"),
        }
        match p.qdd(&[0.2, 0.4], &[0.0, 0.0], &[Real::INFINITY, 0.0], &[], 0.1) {
            Err(ScenarioError::NonFinite { quantity, .. }) => assert!(quantity.contains("q̈"), "{quantity}"),
            other => panic!("expected a non-finite acceleration, got {other:?}"),
        }
    }
}
