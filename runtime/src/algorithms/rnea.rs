//! Recursive Newton–Euler inverse dynamics, with optional external wrenches.
//!
//! Source: Featherstone, RBDA (2008) §5.3, Table 5.1. Forward pass, in body coordinates:
//! `v_i = iXp v_p + S_i q̇_i`, `a_i = iXp a_p + S_i q̈_i + v_i × S_i q̇_i`,
//! `f_i = I_i a_i + v_i ×* I_i v_i − f_i^ext`; backward pass: `τ_i = S_iᵀ f_i`,
//! `f_p += pX*_i f_i`. Gravity enters as a fictitious base acceleration `a_0 = −g`.
//! The rotor inertia reflected on each joint (`IA`, [`Drive::rotor_inertia`](crate::model::Drive))
//! adds `IA_i q̈_i` (Khalil & Dombre 2002, ch. 9, as openSYMORO's inverse dynamic model).
//! The result is `τ = M(q) q̈ + C(q, q̇) q̇ + g(q) − Σ_i J_iᵀ f_i^ext` with `M` including `diag(IA)`.

use nalgebra::DVector;

use super::{Data, fk, motion_subspace};
use crate::Robot;
use crate::dynamics::{DimensionError, check_len};
use crate::spatial::{Force, Motion, Real, Vec3};

/// How gravity enters a recursion.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Gravity {
    On,
    Off,
}

/// Forward pass shared by RNEA and the kinetic energy: body velocities, accelerations and the
/// net body forces `I a + v ×* I v` (no external forces), in body coordinates.
pub(crate) fn forward_pass(robot: &Robot, data: &mut Data, q: &[Real], qd: &[Real], qdd: &[Real], gravity: Gravity) {
    let _ = fk::forward_kinematics(robot, data, q);
    let g_root = robot.world_x_root().rot.transpose() * robot.gravity();
    let a_root = match gravity {
        Gravity::On => Motion::new(Vec3::zeros(), -g_root),
        Gravity::Off => Motion::zero(),
    };
    for (i, joint) in robot.joints().iter().enumerate() {
        let x = &data.parent_x_body[i];
        let s = motion_subspace(robot, i);
        let (vp, ap) = match joint.parent {
            Some(p) => (x.inv_act_motion(&data.v[p]), x.inv_act_motion(&data.a[p])),
            None => (Motion::zero(), x.inv_act_motion(&a_root)),
        };
        let v = vp + s.scale(qd[i]);
        let a = ap + s.scale(qdd[i]) + v.cross_motion(&s.scale(qd[i]));
        let inertia = &robot.bodies()[i].inertia;
        data.f[i] = inertia.mul_motion(&a) + v.cross_force(&inertia.mul_motion(&v));
        data.v[i] = v;
        data.a[i] = a;
    }
}

/// Backward pass: `τ_i = S_iᵀ f_i`, accumulating forces into parents.
pub(crate) fn backward_pass(robot: &Robot, data: &mut Data, out: &mut DVector<Real>) {
    for i in (0..robot.dof()).rev() {
        out[i] = motion_subspace(robot, i).dot(&data.f[i]);
        if let Some(p) = robot.joints()[i].parent {
            let fp = data.parent_x_body[i].act_force(&data.f[i]);
            data.f[p] += fp;
        }
    }
}

/// Inverse dynamics `τ = M q̈ + C q̇ + g` (length `n`) for `q`, `q̇`, `q̈` (each length `n`).
///
/// # Errors
/// When a slice does not have length `n`.
pub fn rnea<'d>(
    robot: &Robot,
    data: &'d mut Data,
    q: &[Real],
    qd: &[Real],
    qdd: &[Real],
) -> Result<&'d DVector<Real>, DimensionError> {
    rnea_with_external(robot, data, q, qd, qdd, &[])
}

/// Inverse dynamics with external wrenches: `τ = M q̈ + C q̇ + g − Σ_i J_iᵀ f_i^ext`.
///
/// `f_ext` is empty (no external wrench) or has one spatial force per body (length `n`), each
/// acting on that body and expressed in **world** coordinates with the moment about the world
/// origin (use [`Force::at_point`] for a force at a world point).
///
/// # Errors
/// When a slice has the wrong length.
pub fn rnea_with_external<'d>(
    robot: &Robot,
    data: &'d mut Data,
    q: &[Real],
    qd: &[Real],
    qdd: &[Real],
    f_ext: &[Force],
) -> Result<&'d DVector<Real>, DimensionError> {
    let n = robot.dof();
    check_len("q", q.len(), n)?;
    check_len("qd", qd.len(), n)?;
    check_len("qdd", qdd.len(), n)?;
    if !f_ext.is_empty() {
        check_len("f_ext", f_ext.len(), n)?;
    }
    forward_pass(robot, data, q, qd, qdd, Gravity::On);
    for (i, fe) in f_ext.iter().enumerate() {
        let fb = data.world_x_body[i].inv_act_force(fe);
        data.f[i] -= fb;
    }
    let mut tau = std::mem::replace(&mut data.tau, DVector::zeros(0));
    backward_pass(robot, data, &mut tau);
    for (i, joint) in robot.joints().iter().enumerate() {
        tau[i] += joint.drive.rotor_inertia * qdd[i];
    }
    data.tau = tau;
    Ok(&data.tau)
}

/// Nonlinear effects `C(q, q̇) q̇ + g(q)` = RNEA with `q̈ = 0`.
///
/// # Errors
/// When a slice does not have length `n`.
pub fn nonlinear_effects<'d>(
    robot: &Robot,
    data: &'d mut Data,
    q: &[Real],
    qd: &[Real],
) -> Result<&'d DVector<Real>, DimensionError> {
    let n = robot.dof();
    check_len("qd", qd.len(), n)?;
    let mut zero = std::mem::replace(&mut data.scratch, DVector::zeros(0));
    zero.fill(0.0);
    let r = rnea_with_external(robot, data, q, qd, zero.as_slice(), &[]).map(|_| ());
    data.scratch = zero;
    r.map(|_| &data.tau)
}

/// The velocity product `C(q, q̇) q̇` (length `n`): RNEA with `q̈ = 0` and no gravity.
///
/// # Errors
/// When a slice does not have length `n`.
pub fn velocity_product<'d>(
    robot: &Robot,
    data: &'d mut Data,
    q: &[Real],
    qd: &[Real],
) -> Result<&'d DVector<Real>, DimensionError> {
    let n = robot.dof();
    check_len("q", q.len(), n)?;
    check_len("qd", qd.len(), n)?;
    let mut zero = std::mem::replace(&mut data.scratch, DVector::zeros(0));
    zero.fill(0.0);
    forward_pass(robot, data, q, qd, zero.as_slice(), Gravity::Off);
    data.scratch = zero;
    let mut tau = std::mem::replace(&mut data.tau, DVector::zeros(0));
    backward_pass(robot, data, &mut tau);
    data.tau = tau;
    Ok(&data.tau)
}

/// Gravity torque `g(q)` (length `n`): the torque that holds the robot still, `g = ∂U/∂q`.
/// Computed by the RNEA recursion with `q̇ = q̈ = 0` (RBDA §5.3).
///
/// # Errors
/// When `q` does not have length `n`.
pub fn gravity<'d>(robot: &Robot, data: &'d mut Data, q: &[Real]) -> Result<&'d DVector<Real>, DimensionError> {
    check_len("q", q.len(), robot.dof())?;
    let mut zero = std::mem::replace(&mut data.scratch, DVector::zeros(0));
    zero.fill(0.0);
    forward_pass(robot, data, q, zero.as_slice(), zero.as_slice(), Gravity::On);
    data.scratch = zero;
    let mut g = std::mem::replace(&mut data.gravity, DVector::zeros(0));
    backward_pass(robot, data, &mut g);
    data.gravity = g;
    Ok(&data.gravity)
}

/// A pure force `f` (world coordinates, N) applied at the world point `p` (m), as a spatial force
/// about the world origin, for [`rnea_with_external`].
pub fn force_at_world_point(f: &Vec3, p: &Vec3) -> Force {
    Force::at_point(f, p)
}
