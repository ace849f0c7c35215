//! Closed-loop dynamics in the active-joint coordinates: the tree's dynamics reduced by the
//! loop-closure constraints.
//!
//! Source: Khalil & Dombre, *Modeling, identification and control of robots* (2002), §10.5
//! ("Dynamic model of closed-loop robots", as openSYMORO computes it): the dynamics of the
//! equivalent tree, `Γ_a = Gᵀ Γ_tree` with `G = ∂q_tree/∂q_a`; Featherstone, RBDA (2008) §8.2
//! (the same reduction by a loop-constraint matrix `G` with `q̇ = G ẏ`, `q̈ = G ÿ + g`).
//!
//! With `x = [q_t; q_c]` (the tree's joints and the cut joints), the closure `e(x) = 0` and its
//! Jacobian `W = [W_a W_x]` split into the active columns and the rest (passive tree joints and
//! cut joints), the passive velocities are `ẋ_x = −(W_xᵀW_x)⁻¹W_xᵀ W_a q̇_a`, so `q̇_t = G q̇_a`;
//! the accelerations `q̈_t = G q̈_a + γ(q̇_a)` with `γ` from the bias `d/dt(W) ẋ`. Then, with the
//! tree's `M_t`, `S_t` (Christoffel form), `g_t`:
//!
//! * `M_a = Gᵀ M_t G` (`n_a × n_a`), `g_a = Gᵀ g_t`, `τ_a = Gᵀ τ_t(q_t, q̇_t, G q̈_a + γ)`;
//! * `S_a = Gᵀ S_t G + Gᵀ M_t Ġ`, where `Ġ(q̇_a) v = B(q̇_a, v)` is the symmetric bilinear form of
//!   the quadratic `γ`, `B(u, v) = ¼(γ(u + v) − γ(u − v))`. Since `G = ∂φ/∂q_a` for the solved
//!   passive positions `q_t = φ(q_a)`, `B(u, v) = ∂²φ[u, v]` is symmetric, so `S_a` is the
//!   Christoffel form of `M_a` and `Ṁ_a = S_a + S_aᵀ` holds;
//! * `p_a = Gᵀ M_t q̇_t`, `T` and `U` those of the tree at `(q_t, q̇_t)`.
//!
//! Passive positions are solved by Gauss–Newton on `e` (warm-started from the previous solution,
//! then from the initial guess), to a closure residual below [`CLOSURE_TOLERANCE`].

//!
//! Parts: this file (the interface: [`LoopKinematics`], [`ClosedLoopDynamics`], [`LoopError`],
//! [`TreeState`]), `solve.rs` (the passive solution and the reduction's terms `G`, `γ`, `Ġ`),
//! `interface.rs` (the [`Dynamics`](super::Dynamics) implementation).

mod interface;
mod solve;

use nalgebra::{DMatrix, DVector};

use super::DimensionError;
use crate::model::closed_loop::ClosedLoopRobot;
use crate::spatial::Real;

/// Closure residual accepted by the passive-joint solution (m and rad, every entry of `e`).
pub const CLOSURE_TOLERANCE: Real = 1e-12;

/// Largest number of Gauss–Newton iterations of one solution attempt.
pub const MAX_ITERATIONS: usize = 60;

/// Loop-closure kinematics of a closed-loop robot: implemented by the runtime
/// ([`RuntimeLoops`](crate::algorithms::closed_loop::RuntimeLoops)) and by generated crates.
///
/// Sizes: `n_t = tree_dof()`, `B = cut_joints()`; `e` and `bias` have `6B` entries (rows
/// `[linear; angular]` per loop, world axes), `W` is `6B × (n_t + B)`, columns the tree joints then
/// the cut joints. See [`crate::algorithms::closed_loop`] for the definitions.
pub trait LoopKinematics {
    /// Number of tree joints `n_t`.
    fn tree_dof(&self) -> usize;
    /// Number of cut joints `B`.
    fn cut_joints(&self) -> usize;
    /// Closure error `e(q_t, q_c)` into `e` (`6B`).
    fn closure_error(&mut self, q_t: &[Real], q_c: &[Real], e: &mut DVector<Real>) -> Result<(), DimensionError>;
    /// Constraint Jacobian `W(q_t, q_c)` into `w` (`6B × (n_t + B)`).
    fn constraint_jacobian(&mut self, q_t: &[Real], q_c: &[Real], w: &mut DMatrix<Real>) -> Result<(), DimensionError>;
    /// Velocity-product term `d/dt(W) ẋ` into `bias` (`6B`), so that closure holds at second order
    /// when `W ẍ + bias = 0`.
    fn constraint_bias(
        &mut self,
        q_t: &[Real],
        q_c: &[Real],
        qd_t: &[Real],
        qd_c: &[Real],
        bias: &mut DVector<Real>,
    ) -> Result<(), DimensionError>;
}

/// Why the passive joints could not be solved.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum LoopError {
    /// An argument of the wrong size.
    #[error(transparent)]
    Dimension(#[from] DimensionError),
    /// A non-finite active-joint position.
    #[error("active-joint position {index} is not finite")]
    NonFinite {
        /// Index of the active joint.
        index: usize,
    },
    /// The loops cannot close at these active-joint positions (outside the mechanism's workspace,
    /// or on another assembly branch than the initial guess reaches).
    #[error(
        "loop of cut joint \"{cut_joint}\" cannot close at these active-joint positions: closure residual {residual:.3e} \
         after {iterations} iterations (the positions are outside the mechanism's range, or the initial guess is on \
         another assembly branch)"
    )]
    NoAssembly {
        /// The cut joint of the loop with the largest residual.
        cut_joint: String,
        /// Largest closure residual (m or rad).
        residual: Real,
        /// Iterations made.
        iterations: usize,
    },
    /// The passive joints are not determined by the active ones here (a singular configuration, or
    /// too few active joints for the mechanism's mobility).
    #[error(
        "the passive joints are not determined by the active ones at this configuration (the closure constraints \
         restrict fewer directions than there are passive joints: a singular configuration, or too few active joints)"
    )]
    Singular,
}

/// A closed-loop robot's dynamics in its active-joint coordinates (see the [module docs](self)),
/// over the tree's dynamics `D` and the loop kinematics `K` (runtime or generated alike).
///
/// Implements [`Dynamics`](super::Dynamics) with `dof() = n_a`: `q`, `q̇`, `q̈` are the active joints' values; the
/// passive joints are solved on every call. A position at which the loops cannot close is reported
/// as a [`DimensionError`] whose `input` says so (use [`solve`](Self::solve) for the detailed
/// [`LoopError`]). Body indices of [`Dynamics::body_pose`](super::Dynamics::body_pose) and [`Dynamics::point_jacobian`](super::Dynamics::point_jacobian) are the
/// tree's bodies (`0..bodies()`); Jacobians are `6 × n_a`.
#[derive(Clone, Debug)]
pub struct ClosedLoopDynamics<D, K> {
    tree: D,
    loops: K,
    active: Vec<usize>,
    /// Columns of `W` solved for: passive tree joints, then the cut joints.
    unknown: Vec<usize>,
    /// Whether each unknown is an angle.
    rotational: Vec<bool>,
    names: Vec<String>,
    guess: DVector<Real>,
    last: Option<DVector<Real>>,
    // Buffers.
    q_t: Vec<Real>,
    q_c: Vec<Real>,
    qd_t: Vec<Real>,
    qd_c: Vec<Real>,
    e: DVector<Real>,
    w: DMatrix<Real>,
    wx: DMatrix<Real>,
    normal: DMatrix<Real>,
    rhs: DVector<Real>,
    bias: DVector<Real>,
    /// `∂x_x/∂q_a` (passive tree joints and cut joints), `(n_p + B) × n_a`.
    gx: DMatrix<Real>,
    /// `G`, `n_t × n_a`.
    g: DMatrix<Real>,
    gdot: DMatrix<Real>,
    mt: DMatrix<Real>,
    st: DMatrix<Real>,
    vt: DVector<Real>,
    vt2: DVector<Real>,
    va: DVector<Real>,
    va2: DVector<Real>,
    jt: DMatrix<Real>,
}

/// `a` wrapped into (−π, π].
pub(super) fn wrap_angle(a: Real) -> Real {
    let two_pi = 2.0 * std::f64::consts::PI;
    let w = a - two_pi * (a / two_pi).round();
    if w <= -std::f64::consts::PI { w + two_pi } else { w }
}

/// Every joint's motion of a closed-loop robot at one instant (see
/// [`ClosedLoopDynamics::tree_state`]): the tree's joints (length `n_t`) and the cut joints
/// (length `B`).
#[derive(Clone, Debug, PartialEq)]
pub struct TreeState {
    /// Tree joint positions.
    pub q: Vec<Real>,
    /// Tree joint velocities.
    pub qd: Vec<Real>,
    /// Tree joint accelerations.
    pub qdd: Vec<Real>,
    /// Cut joint positions.
    pub q_cut: Vec<Real>,
    /// Cut joint velocities.
    pub qd_cut: Vec<Real>,
    /// Cut joint accelerations.
    pub qdd_cut: Vec<Real>,
}

/// The message of a [`DimensionError`] for positions at which the loops cannot close.
pub(super) const NO_ASSEMBLY: &str = "q: the loops cannot close at these active-joint positions, or the passive joints are undetermined there (a \
     singular configuration); ClosedLoopDynamics::solve says which";

/// A closed-loop robot's dynamics computed entirely by the numeric runtime.
pub type RuntimeClosedLoop = ClosedLoopDynamics<super::RuntimeDynamics, crate::algorithms::closed_loop::RuntimeLoops>;

/// The runtime's closed-loop dynamics of `robot` (tree by [`RuntimeDynamics`](super::RuntimeDynamics),
/// loops by [`RuntimeLoops`](crate::algorithms::closed_loop::RuntimeLoops)).
pub fn runtime(robot: &ClosedLoopRobot) -> RuntimeClosedLoop {
    let tree = super::RuntimeDynamics::new(robot.tree().clone());
    let loops = crate::algorithms::closed_loop::RuntimeLoops::new(robot.clone());
    match ClosedLoopDynamics::new(robot, tree, loops) {
        Ok(d) => d,
        // Both parts are built from `robot`, so their sizes are the robot's.
        Err(e) => unreachable!("sizes of one robot disagree: {e}"),
    }
}
