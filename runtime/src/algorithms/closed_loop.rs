//! Loop-closure kinematics of a [`ClosedLoopRobot`] by the numeric recursions: the closure error,
//! the constraint Jacobian and the constraint's velocity-product (bias) term.
//!
//! Source: Khalil & Dombre, *Modeling, identification and control of robots* (2002), §7.3 (loop
//! closure: the position and velocity of the cut joint's frame computed along the two branches
//! must agree) and Featherstone, RBDA (2008) §8.1–8.3 (loop constraints `K q̈ = k`, with `k` the
//! velocity-product term of the relative acceleration); classical point accelerations from the
//! spatial ones, RBDA eq. 2.47.
//!
//! For loop `l` with cut joint `k` between bodies `a` (carrying the cut joint) and `b` (carrying
//! the closing frame), in world axes and rows `[linear; angular]`:
//!
//! * error `e_l = [p_b − p_a; log(R_b R_aᵀ)]`, where `(R_a, p_a)` is the cut-joint frame after its
//!   motion `q_k` and `(R_b, p_b)` the closing frame;
//! * Jacobian `W_l ẋ = [v_b(p_b) − v_a(p_a) − σ_k z q̇_k; ω_b − ω_a − (1 − σ_k) z q̇_k]` with
//!   `ẋ = [q̇_t; q̇_c]` (`σ_k = 1` for a prismatic cut joint, `z` its world axis), the derivative of
//!   `e_l` at closure;
//! * bias `d/dt(W) ẋ`, so that the closure holds at second order when `W ẍ + bias = 0`:
//!   `[ā_b(p) − ā_a(p) − 2σ_k (ω_a × z) q̇_k; ᾱ_b − ᾱ_a − (1 − σ_k)(ω_a × z) q̇_k]`, where `ā`, `ᾱ`
//!   are the classical point and angular accelerations at `q̈ = 0`.

use nalgebra::{DMatrix, DVector};

use super::rnea::{Gravity, forward_pass};
use super::{Data, fk, jacobian};
use crate::dynamics::closed_loop::LoopKinematics;
use crate::dynamics::{DimensionError, check_len, check_matrix, check_vector};
use crate::model::JointKind;
use crate::model::closed_loop::{ClosedLoopRobot, LoopClosure};
use crate::spatial::{Mat3, Real, Transform, Vec3};

/// [`LoopKinematics`] of a [`ClosedLoopRobot`] computed by the runtime's recursions, on buffers
/// allocated once.
#[derive(Clone, Debug)]
pub struct RuntimeLoops {
    robot: ClosedLoopRobot,
    data: Data,
    jac: DMatrix<Real>,
    zeros: Vec<Real>,
}

impl RuntimeLoops {
    /// The loop kinematics of `robot`.
    pub fn new(robot: ClosedLoopRobot) -> Self {
        let n = robot.tree().dof();
        RuntimeLoops { data: Data::new(robot.tree()), jac: DMatrix::zeros(6, n), zeros: vec![0.0; n], robot }
    }

    /// The robot.
    pub fn robot(&self) -> &ClosedLoopRobot {
        &self.robot
    }

    /// World poses of loop `c`'s two frames: the cut-joint frame after `q_k` and the closing frame.
    fn frames(&self, c: &LoopClosure, q_k: Real) -> (Transform, Transform) {
        let tree = self.robot.tree();
        let a = fk::world_x_body(tree, &self.data, c.body_a).compose(&c.a_x_joint).compose(&c.motion(q_k));
        let b = fk::world_x_body(tree, &self.data, c.body_b).compose(&c.b_x_frame);
        (a, b)
    }

    fn check(&self, q_t: &[Real], q_c: &[Real]) -> Result<(), DimensionError> {
        check_len("q_tree", q_t.len(), self.robot.tree().dof())?;
        check_len("q_cut", q_c.len(), self.robot.loops().len())
    }
}

/// The rotation vector (axis × angle) of `r`, `log(r)`; accurate near the identity and up to π.
pub fn rotation_log(r: &Mat3) -> Vec3 {
    let w = Vec3::new(r[(2, 1)] - r[(1, 2)], r[(0, 2)] - r[(2, 0)], r[(1, 0)] - r[(0, 1)]);
    let s = 0.5 * w.norm();
    let c = 0.5 * (r.trace() - 1.0);
    let angle = s.atan2(c);
    if s < 1e-9 && c > 0.0 {
        // sin θ/θ → 1: the skew part is the rotation vector to second order.
        return 0.5 * w * (1.0 + angle * angle / 6.0);
    }
    if s < 1e-9 {
        // θ ≈ π: the axis from the symmetric part, R + I ≈ 2 u uᵀ.
        let m = r + Mat3::identity();
        let col = (0..3).max_by(|&i, &j| m[(i, i)].total_cmp(&m[(j, j)])).unwrap_or(0);
        let u = m.column(col).normalize();
        return u * angle;
    }
    w * (angle / (2.0 * s))
}

impl LoopKinematics for RuntimeLoops {
    fn tree_dof(&self) -> usize {
        self.robot.tree().dof()
    }

    fn cut_joints(&self) -> usize {
        self.robot.loops().len()
    }

    fn closure_error(&mut self, q_t: &[Real], q_c: &[Real], e: &mut DVector<Real>) -> Result<(), DimensionError> {
        self.check(q_t, q_c)?;
        check_vector("e", e, 6 * self.robot.loops().len())?;
        fk::forward_kinematics(self.robot.tree(), &mut self.data, q_t)?;
        for (l, c) in self.robot.loops().iter().enumerate() {
            let (a, b) = self.frames(c, q_c[l]);
            e.fixed_rows_mut::<3>(6 * l).copy_from(&(b.trans - a.trans));
            e.fixed_rows_mut::<3>(6 * l + 3).copy_from(&rotation_log(&(b.rot * a.rot.transpose())));
        }
        Ok(())
    }

    fn constraint_jacobian(&mut self, q_t: &[Real], q_c: &[Real], w: &mut DMatrix<Real>) -> Result<(), DimensionError> {
        self.check(q_t, q_c)?;
        let (n, nc) = (self.robot.tree().dof(), self.robot.loops().len());
        check_matrix("w", w, 6 * nc, n + nc)?;
        fk::forward_kinematics(self.robot.tree(), &mut self.data, q_t)?;
        w.fill(0.0);
        let tree = self.robot.tree();
        for (l, c) in self.robot.loops().iter().enumerate() {
            let (a, b) = self.frames(c, q_c[l]);
            jacobian::point_jacobian_world(tree, &self.data, c.body_b, &b.trans, &mut self.jac)?;
            w.view_mut((6 * l, 0), (6, n)).copy_from(&self.jac);
            jacobian::point_jacobian_world(tree, &self.data, c.body_a, &a.trans, &mut self.jac)?;
            let mut block = w.view_mut((6 * l, 0), (6, n));
            block -= &self.jac;
            let z = a.rot * c.axis;
            let row = if c.kind == JointKind::Prismatic { 0 } else { 3 };
            w.view_mut((6 * l + row, n + l), (3, 1)).copy_from(&(-z));
        }
        Ok(())
    }

    fn constraint_bias(
        &mut self,
        q_t: &[Real],
        q_c: &[Real],
        qd_t: &[Real],
        qd_c: &[Real],
        bias: &mut DVector<Real>,
    ) -> Result<(), DimensionError> {
        self.check(q_t, q_c)?;
        let (n, nc) = (self.robot.tree().dof(), self.robot.loops().len());
        check_len("qd_tree", qd_t.len(), n)?;
        check_len("qd_cut", qd_c.len(), nc)?;
        check_vector("bias", bias, 6 * nc)?;
        // Velocities and velocity-product accelerations (q̈ = 0, no gravity) of every body.
        forward_pass(self.robot.tree(), &mut self.data, q_t, qd_t, &self.zeros, Gravity::Off);
        // Classical velocity-product acceleration of the material point `p` (world) of `body`, and
        // the body's angular acceleration and velocity, in world axes (RBDA eq. 2.47).
        let point = |body: Option<usize>, p: &Vec3| -> (Vec3, Vec3, Vec3) {
            let Some(i) = body else { return (Vec3::zeros(), Vec3::zeros(), Vec3::zeros()) };
            let x = &self.data.world_x_body[i];
            let r = x.rot.transpose() * (p - x.trans);
            let (v, a) = (&self.data.v[i], &self.data.a[i]);
            let acc = a.lin + a.ang.cross(&r) + v.ang.cross(&(v.lin + v.ang.cross(&r)));
            (x.rot * acc, x.rot * a.ang, x.rot * v.ang)
        };
        for (l, c) in self.robot.loops().iter().enumerate() {
            let (a, _) = self.frames(c, q_c[l]);
            let p = a.trans;
            let (acc_b, alpha_b, _) = point(c.body_b, &p);
            let (acc_a, alpha_a, omega_a) = point(c.body_a, &p);
            let z = a.rot * c.axis;
            let turn = omega_a.cross(&z) * qd_c[l];
            let (lin, ang) = if c.kind == JointKind::Prismatic {
                (acc_b - acc_a - 2.0 * turn, alpha_b - alpha_a)
            } else {
                (acc_b - acc_a, alpha_b - alpha_a - turn)
            };
            bias.fixed_rows_mut::<3>(6 * l).copy_from(&lin);
            bias.fixed_rows_mut::<3>(6 * l + 3).copy_from(&ang);
        }
        Ok(())
    }
}
