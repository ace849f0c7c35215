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

use nalgebra::{Cholesky, DMatrix, DVector, Dyn};

use super::check::{check_len, check_matrix, check_vector};
use super::{DimensionError, Dynamics};
use crate::model::closed_loop::ClosedLoopRobot;
use crate::spatial::{Real, Transform, Vec3};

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
/// Implements [`Dynamics`] with `dof() = n_a`: `q`, `q̇`, `q̈` are the active joints' values; the
/// passive joints are solved on every call. A position at which the loops cannot close is reported
/// as a [`DimensionError`] whose `input` says so (use [`solve`](Self::solve) for the detailed
/// [`LoopError`]). Body indices of [`Dynamics::body_pose`] and [`Dynamics::point_jacobian`] are the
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
fn wrap_angle(a: Real) -> Real {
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
const NO_ASSEMBLY: &str =
    "q: the loops cannot close at these active-joint positions (ClosedLoopDynamics::solve says why)";

impl<D: Dynamics, K: LoopKinematics> ClosedLoopDynamics<D, K> {
    /// The reduced dynamics of `robot` from its tree's dynamics and loop kinematics; the initial
    /// guess of the passive solution is `q = 0` for every passive and cut joint.
    ///
    /// # Errors
    /// When `tree` or `loops` do not have `robot`'s tree size or number of cut joints.
    pub fn new(robot: &ClosedLoopRobot, tree: D, loops: K) -> Result<Self, DimensionError> {
        let n = robot.tree().dof();
        let nc = robot.loops().len();
        check_len("tree dynamics dof", tree.dof(), n)?;
        check_len("loop kinematics tree dof", loops.tree_dof(), n)?;
        check_len("loop kinematics cut joints", loops.cut_joints(), nc)?;
        let active = robot.active().to_vec();
        let unknown: Vec<usize> = robot.passive().iter().copied().chain(n..n + nc).collect();
        let names: Vec<String> = robot.loops().iter().map(|c| c.name.clone()).collect();
        let rotational: Vec<bool> = unknown
            .iter()
            .map(|&c| {
                if c < n {
                    robot.tree().joints()[c].kind.is_rotational()
                } else {
                    robot.loops()[c - n].kind.is_rotational()
                }
            })
            .collect();
        let (na, nx) = (active.len(), unknown.len());
        Ok(ClosedLoopDynamics {
            tree,
            loops,
            active,
            unknown,
            rotational,
            names,
            guess: DVector::zeros(nx),
            last: None,
            q_t: vec![0.0; n],
            q_c: vec![0.0; nc],
            qd_t: vec![0.0; n],
            qd_c: vec![0.0; nc],
            e: DVector::zeros(6 * nc),
            w: DMatrix::zeros(6 * nc, n + nc),
            wx: DMatrix::zeros(6 * nc, nx),
            normal: DMatrix::zeros(nx, nx),
            rhs: DVector::zeros(nx),
            bias: DVector::zeros(6 * nc),
            gx: DMatrix::zeros(nx, na),
            g: DMatrix::zeros(n, na),
            gdot: DMatrix::zeros(n, na),
            mt: DMatrix::zeros(n, n),
            st: DMatrix::zeros(n, n),
            vt: DVector::zeros(n),
            vt2: DVector::zeros(n),
            va: DVector::zeros(na),
            va2: DVector::zeros(na),
            jt: DMatrix::zeros(6, n),
        })
    }

    /// Sets the initial guess of the passive solution: values of the passive tree joints (in
    /// [`ClosedLoopRobot::passive`] order) then of the cut joints; forgets the warm start.
    ///
    /// # Errors
    /// When `guess` does not have `n_p + B` entries.
    pub fn set_initial_guess(&mut self, guess: &[Real]) -> Result<(), DimensionError> {
        check_len("guess", guess.len(), self.unknown.len())?;
        self.guess.copy_from_slice(guess);
        self.last = None;
        Ok(())
    }

    /// The tree's dynamics.
    pub fn tree_dynamics(&mut self) -> &mut D {
        &mut self.tree
    }

    /// Number of tree bodies (the body indices of [`Dynamics::body_pose`]).
    pub fn bodies(&self) -> usize {
        self.q_t.len()
    }

    /// Solves the passive tree joints and the cut joints for active-joint positions `q_a`; returns
    /// the tree's joint positions `q_t` (length `n_t`) and the cut joints' `q_c`.
    ///
    /// # Errors
    /// [`LoopError`]: wrong length, non-finite input, no closure, singular configuration.
    pub fn solve(&mut self, q_a: &[Real]) -> Result<(&[Real], &[Real]), LoopError> {
        check_len("q", q_a.len(), self.active.len())?;
        if let Some(index) = q_a.iter().position(|x| !x.is_finite()) {
            return Err(LoopError::NonFinite { index });
        }
        let warm = self.last.take();
        let guess = self.guess.clone();
        let mut result = self.newton(q_a, warm.as_ref().unwrap_or(&guess));
        if result.is_err() && warm.is_some() {
            result = self.newton(q_a, &guess);
        }
        // From a singular start (e.g. every link of a loop aligned) the closure error can be
        // orthogonal to every direction the passive joints move: deterministic restarts from the
        // guess moved by ±0.5 in four sign patterns.
        for pattern in 0..4 {
            if result.is_ok() {
                break;
            }
            let start = DVector::from_fn(guess.len(), |i, _| {
                let alternate = if i % 2 == 0 { 1.0 } else { -1.0 };
                let sign = [1.0, -1.0, alternate, -alternate][pattern];
                guess[i] + 0.5 * sign
            });
            if let Ok(x) = self.newton(q_a, &start) {
                result = Ok(x);
            }
        }
        let mut x = result?;
        // Revolute unknowns in (−π, π]: one value per configuration, whatever the start.
        for k in 0..self.unknown.len() {
            if self.rotational[k] {
                x[k] = wrap_angle(x[k]);
            }
        }
        self.set_unknowns(q_a, &x);
        self.last = Some(x);
        Ok((&self.q_t, &self.q_c))
    }

    /// The whole tree's state for active-joint positions, velocities and accelerations: the passive
    /// positions solved, `q̇_t = G q̇_a`, `q̈_t = G q̈_a + γ(q̇_a)`, and the cut joints' values.
    ///
    /// # Errors
    /// As [`solve`](Self::solve); a wrong length of `qd` or `qdd`.
    pub fn tree_state(&mut self, q: &[Real], qd: &[Real], qdd: &[Real]) -> Result<TreeState, LoopError> {
        check_len("qdd", qdd.len(), self.active.len())?;
        self.solve(q)?;
        self.state(q, Some(qd)).map_err(|_| LoopError::Singular)?;
        let (q_t, q_c, qd_t, qd_c) = (self.q_t.clone(), self.q_c.clone(), self.qd_t.clone(), self.qd_c.clone());
        self.va.copy_from_slice(qd);
        self.gamma_of_va()?;
        let n = self.q_t.len();
        // Cut-joint accelerations: the cut rows of −(W_xᵀW_x)⁻¹W_xᵀ(W_a q̈_a + bias).
        let mut qdd_t = self.vt.clone();
        let mut qdd_c = vec![0.0; q_c.len()];
        let gamma_x = self.rhs.clone();
        self.va2.copy_from_slice(qdd);
        let gx_qdd = &self.gx * &self.va2;
        for (r, &col) in self.unknown.iter().enumerate() {
            if col >= n {
                qdd_c[col - n] = gamma_x[r] + gx_qdd[r];
            }
        }
        qdd_t.gemv(1.0, &self.g, &self.va2, 1.0);
        Ok(TreeState { q: q_t, qd: qd_t, qdd: qdd_t.as_slice().to_vec(), q_cut: q_c, qd_cut: qd_c, qdd_cut: qdd_c })
    }

    /// `G = ∂q_t/∂q_a` (`n_t × n_a`) at active positions `q`.
    ///
    /// # Errors
    /// As [`solve`](Self::solve).
    pub fn velocity_map(&mut self, q: &[Real]) -> Result<&DMatrix<Real>, LoopError> {
        self.solve(q)?;
        self.state(q, None).map_err(|_| LoopError::Singular)?;
        Ok(&self.g)
    }

    /// Writes `q_a` and the unknowns `x` into `q_t`, `q_c`.
    fn set_unknowns(&mut self, q_a: &[Real], x: &DVector<Real>) {
        let n = self.q_t.len();
        for (k, &i) in self.active.iter().enumerate() {
            self.q_t[i] = q_a[k];
        }
        for (k, &col) in self.unknown.iter().enumerate() {
            if col < n {
                self.q_t[col] = x[k];
            } else {
                self.q_c[col - n] = x[k];
            }
        }
    }

    /// Gauss–Newton on the closure error from `start`, with a backtracking line search on `‖e‖₂`
    /// (the rotation error is first-order in the relative angular velocity only near closure):
    /// iterates until the residual reaches round-off or stops decreasing, and accepts the result
    /// if it is within [`CLOSURE_TOLERANCE`].
    fn newton(&mut self, q_a: &[Real], start: &DVector<Real>) -> Result<DVector<Real>, LoopError> {
        let mut x = start.clone();
        let mut norm = self.error_norm(q_a, &x)?;
        let mut iterations = 0;
        let mut lambda: Real = 0.0;
        while iterations < MAX_ITERATIONS && norm.is_finite() && self.e.amax() > 1e-3 * CLOSURE_TOLERANCE {
            iterations += 1;
            self.jacobian_columns()?;
            // Levenberg–Marquardt: Δx = −(W_xᵀW_x + λ I)⁻¹ W_xᵀ e, λ shrinking on success and
            // growing on failure (λ → 0 near a regular solution: Gauss–Newton's convergence).
            let mut accepted = false;
            for _ in 0..30 {
                self.rhs.gemv_tr(-1.0, &self.wx, &self.e, 0.0);
                if self.solve_damped(lambda).is_err() {
                    lambda = (lambda * 10.0).max(1e-12);
                    continue;
                }
                let trial = &x + &self.rhs;
                let n = self.error_norm(q_a, &trial)?;
                if n < norm {
                    x = trial;
                    norm = n;
                    accepted = true;
                    lambda *= 0.1;
                    break;
                }
                // Restore e at x for the next trial.
                self.error_norm(q_a, &x)?;
                lambda = (lambda * 10.0).max(1e-12);
            }
            if !accepted {
                // No decrease along the step: at round-off (or a local minimum of ‖e‖).
                norm = self.error_norm(q_a, &x)?;
                break;
            }
        }
        let residual = self.e.amax();
        if residual <= CLOSURE_TOLERANCE {
            self.jacobian_columns()?;
            return Ok(x);
        }
        let (worst, residual) = (0..self.names.len())
            .map(|l| (l, self.e.rows(6 * l, 6).amax()))
            .max_by(|a, b| a.1.total_cmp(&b.1))
            .unwrap_or((0, residual));
        let _ = norm;
        Err(LoopError::NoAssembly {
            cut_joint: self.names.get(worst).cloned().unwrap_or_default(),
            residual,
            iterations,
        })
    }

    /// `‖e‖₂` at unknowns `x` (and `e`, `q_t`, `q_c` set there).
    fn error_norm(&mut self, q_a: &[Real], x: &DVector<Real>) -> Result<Real, DimensionError> {
        self.set_unknowns(q_a, x);
        self.loops.closure_error(&self.q_t, &self.q_c, &mut self.e)?;
        Ok(self.e.norm())
    }

    /// `W` at the current `q_t`, `q_c`, and its unknown columns `W_x`.
    fn jacobian_columns(&mut self) -> Result<(), DimensionError> {
        self.loops.constraint_jacobian(&self.q_t, &self.q_c, &mut self.w)?;
        for (k, &col) in self.unknown.iter().enumerate() {
            self.wx.set_column(k, &self.w.column(col));
        }
        Ok(())
    }

    /// Solves `(W_xᵀW_x) y = rhs` in place in `rhs` (Cholesky of the normal matrix); refuses a
    /// numerically singular normal matrix.
    fn solve_normal(&mut self) -> Result<(), LoopError> {
        self.solve_damped(0.0)
    }

    /// Solves `(W_xᵀW_x + λ·s·I) y = rhs` in place in `rhs`, `s` the largest diagonal entry of
    /// `W_xᵀW_x`; refuses a numerically singular matrix.
    fn solve_damped(&mut self, lambda: Real) -> Result<(), LoopError> {
        self.normal.gemm_tr(1.0, &self.wx, &self.wx, 0.0);
        let s = (0..self.normal.nrows()).map(|i| self.normal[(i, i)]).fold(0.0, Real::max);
        for i in 0..self.normal.nrows() {
            self.normal[(i, i)] += lambda * s;
        }
        let scale = (0..self.normal.nrows()).map(|i| self.normal[(i, i)]).fold(0.0, Real::max);
        let matrix = std::mem::replace(&mut self.normal, DMatrix::zeros(0, 0));
        let Some(chol) = Cholesky::<Real, Dyn>::new(matrix) else {
            self.normal = DMatrix::zeros(self.unknown.len(), self.unknown.len());
            return Err(LoopError::Singular);
        };
        let pivot = (0..self.unknown.len()).map(|i| chol.l_dirty()[(i, i)]).fold(Real::INFINITY, Real::min);
        chol.solve_mut(&mut self.rhs);
        self.normal = chol.unpack_dirty();
        if pivot * pivot <= 1e-14 * scale.max(Real::MIN_POSITIVE) {
            return Err(LoopError::Singular);
        }
        Ok(())
    }

    /// Solves the positions and forms `G` (and the passive and cut velocities for `qd_a`).
    fn state(&mut self, q_a: &[Real], qd_a: Option<&[Real]>) -> Result<(), DimensionError> {
        match self.solve(q_a) {
            Ok(_) => {}
            Err(LoopError::Dimension(e)) => return Err(e),
            Err(_) => {
                let n = self.active.len();
                return Err(DimensionError { input: NO_ASSEMBLY, expected: n, got: n });
            }
        }
        // G_x = −(W_xᵀW_x)⁻¹ W_xᵀ W_a, column by column.
        let n = self.q_t.len();
        for k in 0..self.active.len() {
            let i = self.active[k];
            self.rhs.gemv_tr(-1.0, &self.wx, &self.w.column(i), 0.0);
            if self.solve_normal().is_err() {
                let m = self.active.len();
                return Err(DimensionError { input: NO_ASSEMBLY, expected: m, got: m });
            }
            self.gx.set_column(k, &self.rhs);
        }
        self.g.fill(0.0);
        for (k, &i) in self.active.iter().enumerate() {
            self.g[(i, k)] = 1.0;
        }
        for (r, &col) in self.unknown.iter().enumerate() {
            if col < n {
                self.g.set_row(col, &self.gx.row(r));
            }
        }
        if let Some(qd_a) = qd_a {
            check_len("qd", qd_a.len(), self.active.len())?;
            self.va.copy_from_slice(qd_a);
            self.velocities_of_va();
        }
        Ok(())
    }

    /// `q̇_t`, `q̇_c` from `va` (= `q̇_a`).
    fn velocities_of_va(&mut self) {
        let n = self.q_t.len();
        self.vt.gemv(1.0, &self.g, &self.va, 0.0);
        self.qd_t.copy_from_slice(self.vt.as_slice());
        for (r, &col) in self.unknown.iter().enumerate() {
            if col >= n {
                self.qd_c[col - n] = self.gx.row(r).transpose().dot(&self.va);
            }
        }
    }

    /// `γ(va)` into `vt` (tree rows of `−(W_xᵀW_x)⁻¹W_xᵀ bias` at velocity `va`).
    fn gamma_of_va(&mut self) -> Result<(), DimensionError> {
        self.velocities_of_va();
        self.loops.constraint_bias(&self.q_t, &self.q_c, &self.qd_t, &self.qd_c, &mut self.bias)?;
        self.rhs.gemv_tr(-1.0, &self.wx, &self.bias, 0.0);
        if self.solve_normal().is_err() {
            let m = self.active.len();
            return Err(DimensionError { input: NO_ASSEMBLY, expected: m, got: m });
        }
        let n = self.q_t.len();
        self.vt.fill(0.0);
        for (r, &col) in self.unknown.iter().enumerate() {
            if col < n {
                self.vt[col] = self.rhs[r];
            }
        }
        Ok(())
    }

    /// `Ġ(q̇_a)` into `gdot`, column `j` = `B(q̇_a, e_j) = ¼(γ(q̇_a + e_j) − γ(q̇_a − e_j))`; leaves
    /// `qd_t`, `qd_c` at `q̇_a`.
    fn gdot(&mut self, qd_a: &[Real]) -> Result<(), DimensionError> {
        for j in 0..self.active.len() {
            self.va.copy_from_slice(qd_a);
            self.va[j] += 1.0;
            self.gamma_of_va()?;
            self.vt2.copy_from(&self.vt);
            self.va[j] -= 2.0;
            self.gamma_of_va()?;
            self.vt2 -= &self.vt;
            self.gdot.set_column(j, &(0.25 * &self.vt2));
        }
        self.va.copy_from_slice(qd_a);
        self.velocities_of_va();
        Ok(())
    }

    /// `S_a` into `s`.
    fn reduced_coriolis(&mut self, q: &[Real], qd: &[Real], s: &mut DMatrix<Real>) -> Result<(), DimensionError> {
        self.state(q, Some(qd))?;
        self.gdot(qd)?;
        let (q_t, qd_t) = (self.q_t.clone(), self.qd_t.clone());
        self.tree.coriolis_matrix(&q_t, &qd_t, &mut self.st)?;
        self.tree.mass_matrix(&q_t, &mut self.mt)?;
        // S_a = Gᵀ (S_t G + M_t Ġ).
        let inner = &self.st * &self.g + &self.mt * &self.gdot;
        s.gemm_tr(1.0, &self.g, &inner, 0.0);
        Ok(())
    }
}

impl<D: Dynamics, K: LoopKinematics> Dynamics for ClosedLoopDynamics<D, K> {
    fn dof(&self) -> usize {
        self.active.len()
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
        super::check_body(body, self.q_t.len())?;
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
        super::check_body(body, self.q_t.len())?;
        check_matrix("jac", jac, 6, self.active.len())?;
        self.state(q, None)?;
        let q_t = self.q_t.clone();
        self.tree.point_jacobian(body, point, &q_t, &mut self.jt)?;
        jac.gemm(1.0, &self.jt, &self.g, 0.0);
        Ok(())
    }
}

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
