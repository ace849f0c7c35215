//! Closed-form derivations of a robot's dynamics on the expression graph.
//!
//! These are deliberately *not* the runtime's recursive algorithms (ARCHITECTURE.md principle 1): nothing
//! here calls `resgen_runtime`'s numeric algorithms, only its model types are read. They follow the
//! Lagrangian route of Siciliano, Sciavicco, Villani, Oriolo, *Robotics: Modelling, Planning and
//! Control* (2009), ch. 7. [`derive()`] runs the steps in this order on one graph, each in its own
//! file:
//!
//! 1. `kinematics.rs` — symbolic products of the joint transforms, `world_x_i = world_x_p ·
//!    placement_i · motion_i(q_i)`, and geometric Jacobians `[z_j × (p − o_j); z_j]` (eq. 3.30);
//! 2. `mass.rs` — `M(q) = Σ_i J_iᵀ I_i J_i` with body-frame spatial Jacobians `J_i` (columns
//!    `^iX_j S_j`) and constant body inertias `I_i` (eq. 7.32 in spatial form);
//! 3. `energy.rs` — `T = ½ Σ_i v_iᵀ I_i v_i` from symbolic body velocities `v_i = ^iX_p v_p + S_i q̇_i`,
//!    `U = −Σ_i m_i gᵀ p_{c,i}` (eq. 7.26), and by reverse-mode differentiation `p = ∂T/∂q̇ = M q̇`,
//!    `Sᵀq̇ = ∂T/∂q`, `g = ∂U/∂q`, `β = g − Sᵀq̇` (ARCHITECTURE.md principle 2: the fused residual kernel);
//! 4. `lagrange.rs` — Lagrange's equations `τ = d/dt(∂T/∂q̇) − ∂T/∂q + ∂U/∂q = M q̈ + Ṁ q̇ − Sᵀq̇ + g`,
//!    with `M q̈` and `Ṁ q̇` as tangent derivatives of `p` (so `S q̇ = Ṁ q̇ − Sᵀ q̇`);
//! 5. `christoffel.rs` — `S_ij = Σ_k c_ijk q̇_k` with the Christoffel symbols `c_ijk = ½ (∂M_ij/∂q_k +
//!    ∂M_ik/∂q_j − ∂M_jk/∂q_i)` (eq. 7.45), so `Ṁ = S + Sᵀ` holds exactly; evaluated as
//!    `S = ½ (Ṁ + ∂p/∂q − (∂p/∂q)ᵀ)` with `p = M q̇`.
//!
//! A robot whose links exert known external wrenches also gets their joint torque
//! `τ_e = Σ_b J_bᵀ w_b` from the Jacobians of step 1 (`wrench.rs`).
//!
//! The symbolic vectors, rotations and spatial operations the steps are written in are in [`sym`].
//! [`regressor`] derives, on a graph of its own, the identification regressors `Y`, `Y_p`, `Y_β`
//! (the same Lagrangian, linear in the standard parameters); [`elastic`] the elastic-joint model;
//! [`closed_loop`] the loop-closure kinematics of a closed-loop robot (closure error, constraint
//! Jacobian and bias); [`lagrangian`] the same steps 3–5 for a system given by its energies
//! (a Lagrangian model file).

mod christoffel;
pub mod closed_loop;
pub mod elastic;
mod energy;
mod kinematics;
mod lagrange;
pub mod lagrangian;
mod mass;
pub mod regressor;
pub mod sym;
mod wrench;

use resgen_runtime::Robot;

use crate::ir::{ExprId, Graph, VarId};
use crate::passes::diff::Derivative;
use sym::{SMotion, STransform};

/// Which quantities to derive (the Christoffel matrix is the expensive one).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Selection {
    /// Derive the matrix `S(q, q̇)` (needs `∂M/∂q` along `q̇` and `∂p/∂q`).
    pub coriolis_matrix: bool,
}

impl Default for Selection {
    fn default() -> Self {
        Selection { coriolis_matrix: true }
    }
}

/// A 6×n matrix of expressions, row-major (rows `[v; ω]`).
pub type SJacobian = Vec<[ExprId; 6]>;

/// Every derived quantity of one robot, as outputs of one shared graph.
#[derive(Clone, Debug)]
pub struct Derivation {
    /// The expression graph.
    pub graph: Graph,
    /// Degrees of freedom.
    pub n: usize,
    /// Joint position variables.
    pub q: Vec<VarId>,
    /// Joint velocity variables.
    pub qd: Vec<VarId>,
    /// Joint acceleration variables.
    pub qdd: Vec<VarId>,
    /// Point coordinates (body frame) of the point-Jacobian functions.
    pub point: [VarId; 3],
    /// `world_x_body` per body.
    pub body_poses: Vec<STransform>,
    /// `world_x_frame` per named frame of the robot.
    pub frame_poses: Vec<STransform>,
    /// Geometric Jacobian of each named frame's origin: `jac[col][row]`.
    pub frame_jacobians: Vec<SJacobian>,
    /// Jacobian of the point `(px, py, pz)` (body coordinates) of each body: `jac[col][row]`.
    pub point_jacobians: Vec<SJacobian>,
    /// `M(q)`, row-major `n × n`.
    pub mass_matrix: Vec<ExprId>,
    /// `S(q, q̇)`, row-major `n × n` (empty if not selected).
    pub coriolis_matrix: Vec<ExprId>,
    /// `S q̇ = Ṁ q̇ − Sᵀ q̇`.
    pub coriolis_vector: Vec<ExprId>,
    /// `Sᵀ q̇ = ∂T/∂q`.
    pub coriolis_transpose_qd: Vec<ExprId>,
    /// `g = ∂U/∂q`.
    pub gravity: Vec<ExprId>,
    /// `β = g − Sᵀ q̇`.
    pub beta: Vec<ExprId>,
    /// Generalized momentum `p = ∂T/∂q̇ = M q̇`.
    pub momentum: Vec<ExprId>,
    /// `τ = M q̈ + S q̇ + g`.
    pub inverse_dynamics: Vec<ExprId>,
    /// Kinetic energy `T`.
    pub kinetic_energy: ExprId,
    /// Potential energy `U`.
    pub potential_energy: ExprId,
    /// Joint torque `τ_e = Σ_b J_bᵀ w_b` of the links' known external wrenches, `None` when the
    /// robot has none (`wrench.rs`).
    pub external_wrench_torque: Option<Vec<ExprId>>,
}

/// Derives every quantity of `robot` (see the [module docs](self)), one step after the other on
/// one graph, so that later steps share the earlier ones' subexpressions: the kinematics, the mass
/// matrix, the energies and their gradients, Lagrange's equations, and (if selected) the
/// Christoffel matrix. The graph's hash-consing table is released at the end
/// ([`Graph::release_memo`]), since emission only reads the expressions.
pub fn derive(robot: &Robot, selection: Selection) -> Derivation {
    let n = robot.dof();
    let mut g = Graph::new();
    let q: Vec<VarId> = (0..n).map(|i| g.new_var(format!("q{i}")).0).collect();
    let qd: Vec<VarId> = (0..n).map(|i| g.new_var(format!("qd{i}")).0).collect();
    let qdd: Vec<VarId> = (0..n).map(|i| g.new_var(format!("qdd{i}")).0).collect();
    let point = [g.new_var("px").0, g.new_var("py").0, g.new_var("pz").0];
    let q_e: Vec<ExprId> = q.iter().map(|&v| g.var_node(v)).collect();
    let qd_e: Vec<ExprId> = qd.iter().map(|&v| g.var_node(v)).collect();
    let qdd_e: Vec<ExprId> = qdd.iter().map(|&v| g.var_node(v)).collect();

    let poses = kinematics::body_poses(&mut g, robot, &q, &q_e);
    let frame_poses = kinematics::frame_poses(&mut g, robot, &poses);
    let (frame_jacobians, point_jacobians) =
        kinematics::jacobians(&mut g, robot, &poses.body_poses, &frame_poses, &point);

    let external_wrench_torque = wrench::external_wrench_torque(&mut g, robot, &poses.body_poses);

    let inertias: Vec<sym::SInertia> = robot.bodies().iter().map(|b| sym::cinertia(&mut g, &b.inertia)).collect();
    let subspaces: Vec<SMotion> = robot.joints().iter().map(|j| mass::subspace(&mut g, &j.axis, j.kind)).collect();
    let mass_matrix = mass::mass_matrix(&mut g, robot, &poses.parent_x_body, &inertias, &subspaces);

    let kinetic_energy = energy::kinetic_energy(&mut g, robot, &poses.parent_x_body, &inertias, &subspaces, &qd_e);
    let potential_energy = energy::potential_energy(&mut g, robot, &poses.body_poses, &inertias);
    let grad = energy::gradients(&mut g, kinetic_energy, potential_energy, &q, &qd);

    // The time derivative along q̇, shared by Ṁ q̇ (inverse dynamics) and Ṁ (Christoffel matrix).
    let along_qd: Vec<(VarId, ExprId)> = q.iter().copied().zip(qd_e.iter().copied()).collect();
    let mut tangent = Derivative::directional(&along_qd);
    let id = lagrange::inverse_dynamics(&mut g, &mut tangent, &grad, &qd, &qdd_e);
    let coriolis_matrix = if selection.coriolis_matrix {
        christoffel::coriolis_matrix(&mut g, &mut tangent, &mass_matrix, &grad.momentum, &q)
    } else {
        Vec::new()
    };

    // The expressions are built: emission only reads them.
    g.release_memo();
    Derivation {
        graph: g,
        n,
        q,
        qd,
        qdd,
        point,
        body_poses: poses.body_poses,
        frame_poses,
        frame_jacobians,
        point_jacobians,
        mass_matrix,
        coriolis_matrix,
        coriolis_vector: id.coriolis_vector,
        coriolis_transpose_qd: grad.coriolis_transpose_qd,
        gravity: grad.gravity,
        beta: grad.beta,
        momentum: grad.momentum,
        inverse_dynamics: id.inverse_dynamics,
        kinetic_energy,
        potential_energy,
        external_wrench_torque,
    }
}
