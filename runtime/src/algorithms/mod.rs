//! Numeric rigid-body algorithms on a [`Robot`], one module per algorithm.
//!
//! Every algorithm takes the immutable model, a [`Data`] of preallocated buffers (so no call
//! allocates) and slices of length `n = robot.dof()`. Dimensions are checked once at entry and a
//! mismatch is returned as a [`DimensionError`]. Results are written into `data` and returned by
//! reference (the Pinocchio model/data split).
//!
//! These recursive, spatial-algebra algorithms are the *reference derivation* of resgen: the code
//! generator derives the same quantities symbolically by another route and is checked against them.

pub mod closed_loop;
pub mod coriolis;
pub mod crba;
pub mod elastic;
pub mod energy;
pub mod external_wrench;
pub mod fk;
pub mod jacobian;
pub mod rnea;

use nalgebra::{DMatrix, DVector, Matrix6};

use crate::Robot;
use crate::spatial::{Force, Inertia, Motion, Real, Transform};

/// The interface's dimension error, re-exported from [`crate::dynamics`] (its home): generated crates
/// import it by this path, `resgen_runtime::algorithms::DimensionError`.
pub use crate::dynamics::DimensionError;

/// Preallocated work buffers and results for the algorithms of one robot.
#[derive(Clone, Debug)]
pub struct Data {
    /// `parent_x_body(q_i)` per body.
    pub parent_x_body: Vec<Transform>,
    /// `world_x_body` per body (after [`fk::forward_kinematics`]).
    pub world_x_body: Vec<Transform>,
    /// Body spatial velocities in body coordinates.
    pub v: Vec<Motion>,
    /// Body spatial accelerations in body coordinates.
    pub a: Vec<Motion>,
    /// Body forces in body coordinates.
    pub f: Vec<Force>,
    /// Composite rigid-body inertias in body coordinates (CRBA).
    pub ic: Vec<Inertia>,
    /// Joint torques (RNEA result), length `n`.
    pub tau: DVector<Real>,
    /// Joint-space inertia matrix, `n × n`.
    pub mass_matrix: DMatrix<Real>,
    /// Christoffel-form Coriolis matrix, `n × n`.
    pub coriolis: DMatrix<Real>,
    /// Gravity torque, length `n`.
    pub gravity: DVector<Real>,
    /// Joint torque of the links' external wrenches ([`external_wrench::external_wrench_torque`]),
    /// length `n`.
    pub wrench_torque: DVector<Real>,
    /// Geometric Jacobian, `6 × n`, rows `[v; ω]` in world axes.
    pub jacobian: DMatrix<Real>,
    /// World-frame joint motion axes `S_i` (Coriolis algorithm).
    pub(crate) s_world: Vec<Motion>,
    /// World-frame axis derivatives `Ṡ_i = v_i × S_i`.
    pub(crate) sdot_world: Vec<Motion>,
    /// World-frame composite inertias (6×6).
    pub(crate) ic_world: Vec<Matrix6<Real>>,
    /// World-frame composite Coriolis factors `B` (6×6).
    pub(crate) bc_world: Vec<Matrix6<Real>>,
    /// Joint-space scratch vector, length `n`.
    pub(crate) scratch: DVector<Real>,
}

impl Data {
    /// Buffers sized for `robot`.
    pub fn new(robot: &Robot) -> Self {
        let n = robot.dof();
        Data {
            parent_x_body: vec![Transform::identity(); n],
            world_x_body: vec![Transform::identity(); n],
            v: vec![Motion::zero(); n],
            a: vec![Motion::zero(); n],
            f: vec![Force::zero(); n],
            ic: vec![Inertia::zero(); n],
            tau: DVector::zeros(n),
            mass_matrix: DMatrix::zeros(n, n),
            coriolis: DMatrix::zeros(n, n),
            gravity: DVector::zeros(n),
            wrench_torque: DVector::zeros(n),
            jacobian: DMatrix::zeros(6, n),
            s_world: vec![Motion::zero(); n],
            sdot_world: vec![Motion::zero(); n],
            ic_world: vec![Matrix6::zeros(); n],
            bc_world: vec![Matrix6::zeros(); n],
            scratch: DVector::zeros(n),
        }
    }
}

/// Motion subspace of joint `i` in its body frame: `[axis; 0]` (rotational) or `[0; axis]`
/// (prismatic), RBDA Table 4.1.
#[inline]
pub(crate) fn motion_subspace(robot: &Robot, i: usize) -> Motion {
    let j = &robot.joints()[i];
    if j.kind.is_rotational() {
        Motion::new(j.axis, nalgebra::Vector3::zeros())
    } else {
        Motion::new(nalgebra::Vector3::zeros(), j.axis)
    }
}
