//! Loop-closure kinematics of a closed-loop robot in closed form: the closure error, the
//! constraint Jacobian `W` and its velocity-product (bias) term, on a graph of their own.
//!
//! Sources: Khalil & Dombre, *Modeling, identification and control of robots* (2002), §7.3 (a
//! loop is closed when the cut joint's frame, reached along the two branches of the tree,
//! coincides with the closing frame: `⁰T_a · ᵃT_k(q_k) = ⁰T_b · ᵇT_{k+B}`); Siciliano et al.
//! (2009), eq. 3.30 (geometric Jacobians of points carried by a body); Featherstone, RBDA (2008),
//! §8.1–8.3 (loop constraints `W ẍ + d/dt(W) ẋ = 0`).
//!
//! Coordinates `x = [q_t; q_c]`: the tree's joints (the variables `q0 …` of the tree derivation)
//! then the cut joints (`qc0 …`); velocities `qd0 …`, `qdc0 …`. For loop `l` with cut joint `k`
//! on body `a` (placed at `A₀ = ⁰T_a · ᵃX_k`, moved by `q_k` about or along the unit axis `u`) and
//! the closing frame `B = ⁰T_b · ᵇX_f` on body `b`, with `A = A₀ · motion(q_k)`, in world axes and
//! rows `[linear; angular]`:
//!
//! * position error `p_B − p_A` and relative rotation `R_B R_Aᵀ` (the closure error's angular rows
//!   are its rotation vector, taken by the emitted log map, which the graph cannot express);
//! * `W_l ẋ = [v_b(p_B) − v_a(p_A) − σ_k z q̇_k; ω_b − ω_a − (1 − σ_k) z q̇_k]` with `z = R_{A₀} u`
//!   the cut joint's world axis, `σ_k = 1` for a prismatic cut joint: the tree columns are the
//!   geometric Jacobians of the two frame origins, `J_b(p_B) − J_a(p_A)` (eq. 3.30), each point
//!   carried by its own body;
//! * bias `d/dt(W) ẋ`: the time derivative of the expressions `W ẋ` along `ẋ` at `ẍ = 0`, one
//!   directional (forward-mode) derivative with tangents `q̇_t`, `q̇_c` of `q_t`, `q_c`
//!   ([`Derivative::directional`]), so that `W ẍ + bias` is the second time derivative of the
//!   closure along any motion.
//!
//! Nothing here calls the runtime's recursive algorithms (ARCHITECTURE.md principle 1): only the
//! model's geometry is read.

use resgen_runtime::model::JointKind;
use resgen_runtime::model::closed_loop::ClosedLoopRobot;

use super::kinematics;
use super::sym::{self, SMat3, STransform};
use crate::ir::{ExprId, Graph, VarId};
use crate::passes::diff::Derivative;

/// The loop-closure kinematics of one closed-loop robot, as outputs of one graph (see the
/// [module docs](self)).
#[derive(Clone, Debug)]
pub struct LoopDerivation {
    /// The expression graph.
    pub graph: Graph,
    /// Tree joints `n_t`.
    pub n: usize,
    /// Cut joints `B`.
    pub cuts: usize,
    /// Tree joint positions `q0 …` (the names of the tree derivation's variables).
    pub q: Vec<VarId>,
    /// Cut joint positions `qc0 …`.
    pub q_cut: Vec<VarId>,
    /// Tree joint velocities `qd0 …`.
    pub qd: Vec<VarId>,
    /// Cut joint velocities `qdc0 …`.
    pub qd_cut: Vec<VarId>,
    /// `p_B − p_A` per loop (`3B`, world axes).
    pub position_error: Vec<ExprId>,
    /// `R_B R_Aᵀ` per loop, row-major (`9B`).
    pub relative_rotation: Vec<ExprId>,
    /// `W`, row-major `6B × (n_t + B)`, columns the tree joints then the cut joints.
    pub constraint_jacobian: Vec<ExprId>,
    /// `W ẋ` (`6B`): the relative velocity of the two frames of every loop.
    pub constraint_velocity: Vec<ExprId>,
    /// `d/dt(W) ẋ` (`6B`).
    pub constraint_bias: Vec<ExprId>,
}

fn vars(g: &mut Graph, prefix: &str, n: usize) -> (Vec<VarId>, Vec<ExprId>) {
    let v: Vec<VarId> = (0..n).map(|i| g.new_var(format!("{prefix}{i}")).0).collect();
    let e = v.iter().map(|&x| g.var_node(x)).collect();
    (v, e)
}

/// `a bᵀ`.
fn matmul_t(g: &mut Graph, a: &SMat3, b: &SMat3) -> SMat3 {
    let mut out = [[g.zero(); 3]; 3];
    for (r, row) in out.iter_mut().enumerate() {
        for (c, e) in row.iter_mut().enumerate() {
            *e = g.dot(&a[r], &b[c]);
        }
    }
    out
}

/// Derives the loop-closure kinematics of `robot` (see the [module docs](self)).
pub fn derive_loops(robot: &ClosedLoopRobot) -> LoopDerivation {
    let tree = robot.tree();
    let (n, cuts) = (tree.dof(), robot.loops().len());
    let cols = n + cuts;
    let mut g = Graph::new();
    let (q, q_e) = vars(&mut g, "q", n);
    let (q_cut, q_cut_e) = vars(&mut g, "qc", cuts);
    let (qd, qd_e) = vars(&mut g, "qd", n);
    let (qd_cut, qd_cut_e) = vars(&mut g, "qdc", cuts);
    let poses = kinematics::body_poses(&mut g, tree, &q, &q_e);
    let zero = g.zero();
    let mut position_error = Vec::with_capacity(3 * cuts);
    let mut relative_rotation = Vec::with_capacity(9 * cuts);
    let mut constraint_jacobian = vec![zero; 6 * cuts * cols];
    for (l, c) in robot.loops().iter().enumerate() {
        let base = |b: Option<usize>| b.map_or(poses.world_root, |i| poses.body_poses[i]);
        let placement = sym::ctransform(&mut g, &c.a_x_joint);
        let joint = sym::compose(&mut g, &base(c.body_a), &placement);
        let motion = match c.kind {
            JointKind::Prismatic => {
                let u = sym::cvec(&mut g, &c.axis);
                let (one, trans) = (g.one(), sym::scale3(&mut g, q_cut_e[l], &u));
                STransform { rot: [[one, zero, zero], [zero, one, zero], [zero, zero, one]], trans }
            }
            JointKind::Revolute | JointKind::Continuous => {
                STransform { rot: sym::axis_rotation(&mut g, &c.axis, q_cut[l]), trans: sym::zero3(&mut g) }
            }
        };
        let a = sym::compose(&mut g, &joint, &motion);
        let closing = sym::ctransform(&mut g, &c.b_x_frame);
        let b = sym::compose(&mut g, &base(c.body_b), &closing);
        position_error.extend(sym::sub3(&mut g, &b.trans, &a.trans));
        relative_rotation.extend(matmul_t(&mut g, &b.rot, &a.rot).into_iter().flatten());
        // Tree columns: J_b(p_B) − J_a(p_A); the cut joint's column: −z in the linear (prismatic)
        // or angular (revolute) rows.
        let jb = kinematics::geometric_jacobian(&mut g, tree, &poses.body_poses, c.body_b, &b.trans);
        let ja = kinematics::geometric_jacobian(&mut g, tree, &poses.body_poses, c.body_a, &a.trans);
        for j in 0..n {
            for r in 0..6 {
                constraint_jacobian[(6 * l + r) * cols + j] = g.sub(jb[j][r], ja[j][r]);
            }
        }
        let u = sym::cvec(&mut g, &c.axis);
        let z = sym::matvec(&mut g, &joint.rot, &u);
        let row = if c.kind == JointKind::Prismatic { 0 } else { 3 };
        for (r, &zr) in z.iter().enumerate() {
            constraint_jacobian[(6 * l + row + r) * cols + n + l] = g.neg(zr);
        }
    }
    let xd: Vec<ExprId> = qd_e.iter().chain(&qd_cut_e).copied().collect();
    let constraint_velocity: Vec<ExprId> =
        (0..6 * cuts).map(|r| g.dot(&constraint_jacobian[r * cols..(r + 1) * cols], &xd)).collect();
    let along: Vec<(VarId, ExprId)> = q.iter().chain(&q_cut).copied().zip(xd.iter().copied()).collect();
    let mut tangent = Derivative::directional(&along);
    let constraint_bias: Vec<ExprId> = constraint_velocity.iter().map(|&v| tangent.of(&mut g, v)).collect();
    g.release_memo();
    LoopDerivation {
        graph: g,
        n,
        cuts,
        q,
        q_cut,
        qd,
        qd_cut,
        position_error,
        relative_rotation,
        constraint_jacobian,
        constraint_velocity,
        constraint_bias,
    }
}
