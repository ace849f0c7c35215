//! The identification regressor in closed form: `τ = Y(q, q̇, q̈) π`, `p = Y_p(q, q̇) π` and
//! `β = Y_β(q, q̇) π`, with `π` the standard parameters of the robot.
//!
//! Layout of `π` (length `P = 10 n_b + 3 n` for `n_b` moving bodies and `n` joints): for each body
//! `j` in order, `XX XY XZ YY YZ ZZ MX MY MZ M` (openSYMORO's order: the rotational inertia about
//! the body frame origin, the first moment `h = m c`, the mass, in body `j`'s frame); then the rotor
//! inertias `IA` of joints `0..n`, the viscous frictions `FV`, the Coulomb frictions `FS`. Names
//! carry the 1-based body or joint number (`XX1 … M7`, `IA1 …`, `FV1 …`, `FS1 …`).
//!
//! The derivation uses the linearity of the energies in `π` (Gautier & Khalil, "A direct
//! determination of minimum inertial parameters of robots", ICRA 1988, eqs. 5–8; Khalil &
//! Dombre, *Modeling, Identification and Control of Robots*, 2002, §12.3). With the body velocity
//! `v_j = (ω, v)` in body coordinates (built outward from the base, as the kinetic energy of
//! [`super::energy`]) and the world pose `(R_j, t_j)`,
//!
//! `T_j = ½ ωᵀ I_o ω + h · (v × ω) + ½ m |v|²`, `U_j = −(R_jᵀ g) · h − m g · t_j`,
//!
//! so `T_j = Σ_k π_k t_k` and `U_j = Σ_k π_k u_k` with the *energy functions* `t_k`, `u_k`:
//! `½ωx², ωxωy, ωxωz, ½ωy², ωyωz, ½ωz²` for the inertia entries, `(v × ω)_x,y,z` and
//! `−(R_jᵀ g)_x,y,z` for the first moments, `½|v|²` and `−g · t_j` for the mass. Lagrange's equations
//! are linear in the Lagrangian, so parameter `k` contributes the column
//!
//! `Y_p,k = ∂t_k/∂q̇`, `Y_β,k = ∂u_k/∂q − ∂t_k/∂q`, `Y_k = d/dt Y_p,k + Y_β,k`.
//!
//! Each `t_k` is a quadratic form `½ vᵀ A_k v` in the body velocity, so `∂t_k/∂x = (A_k v)ᵀ ∂v/∂x`:
//! the partial derivatives `∂v/∂q̇_i` (the body Jacobian) and `∂v/∂q_i` are taken once per body by
//! forward-mode differentiation, memoized across bodies, and shared by the ten columns; `d/dt` is
//! one directional derivative along `(q̇, q̈)`.
//!
//! The drive columns: `IA_i` contributes `q̈_i` to `τ_i` and `q̇_i` to `p_i` (the reflected rotor's
//! kinetic energy `½ IA_i q̇_i²`, so that `τ = ṗ + β` holds for the whole model); `FV_i` contributes
//! `q̇_i` and `FS_i` contributes `sign(q̇_i)` (sign(0) = 0) to `τ_i` only: friction is neither
//! momentum nor `β`. `sign(q̇_i)` enters the graph as its own input variable `sqd<i>`.
//!
//! Nothing here calls the runtime's recursive algorithms (ARCHITECTURE.md principle 1): only the
//! model's geometry is read, and `π` never enters the graph.

use resgen_runtime::Robot;

use super::kinematics;
use super::mass::subspace;
use super::sym::{self, SMotion, SVec3};
use crate::ir::{ExprId, Graph, VarId};
use crate::passes::diff::Derivative;

/// The ten inertial parameters of one body, in openSYMORO's order.
pub const BODY_PARAMETERS: [&str; 10] = ["XX", "XY", "XZ", "YY", "YZ", "ZZ", "MX", "MY", "MZ", "M"];

/// The three drive parameters of one joint, in the order of their blocks in `π`.
pub const DRIVE_PARAMETERS: [&str; 3] = ["IA", "FV", "FS"];

/// Number of standard parameters `P = 10 n_b + 3 n` of `robot`.
pub fn parameter_count(robot: &Robot) -> usize {
    10 * robot.bodies().len() + 3 * robot.dof()
}

/// The names of the standard parameters, in the layout of the [module docs](self).
pub fn parameter_names(robot: &Robot) -> Vec<String> {
    let mut names = Vec::with_capacity(parameter_count(robot));
    for j in 0..robot.bodies().len() {
        names.extend(BODY_PARAMETERS.iter().map(|p| format!("{p}{}", j + 1)));
    }
    for p in DRIVE_PARAMETERS {
        names.extend((0..robot.dof()).map(|i| format!("{p}{}", i + 1)));
    }
    names
}

/// The standard parameters of `robot` (its body inertias and drives), in the layout of the
/// [module docs](self).
pub fn standard_parameters(robot: &Robot) -> Vec<f64> {
    let mut pi = Vec::with_capacity(parameter_count(robot));
    for b in robot.bodies() {
        let (i, h) = (&b.inertia.i_o, &b.inertia.h);
        pi.extend([i[(0, 0)], i[(0, 1)], i[(0, 2)], i[(1, 1)], i[(1, 2)], i[(2, 2)], h.x, h.y, h.z, b.inertia.mass]);
    }
    let drives = robot.joints().iter().map(|j| j.drive);
    pi.extend(drives.clone().map(|d| d.rotor_inertia));
    pi.extend(drives.clone().map(|d| d.viscous_friction));
    pi.extend(drives.map(|d| d.coulomb_friction));
    pi
}

/// The regressors of one robot, as outputs of one graph. Matrices are row-major `n × P`.
#[derive(Clone, Debug)]
pub struct RegressorDerivation {
    /// The expression graph.
    pub graph: Graph,
    /// Degrees of freedom `n`.
    pub n: usize,
    /// Standard parameters `P`.
    pub params: usize,
    /// Joint positions.
    pub q: Vec<VarId>,
    /// Joint velocities.
    pub qd: Vec<VarId>,
    /// Joint accelerations.
    pub qdd: Vec<VarId>,
    /// `sign(q̇_i)` (an input: the Coulomb columns).
    pub qd_sign: Vec<VarId>,
    /// `Y(q, q̇, q̈, sign q̇)`: `τ = M q̈ + S q̇ + g + FV q̇ + FS sign(q̇) = Y π`.
    pub regressor: Vec<ExprId>,
    /// `Y_p(q, q̇)`: `p = M q̇ = Y_p π`.
    pub momentum_regressor: Vec<ExprId>,
    /// `Y_β(q, q̇)`: `β = g − Sᵀ q̇ = Y_β π` (zero drive columns).
    pub beta_regressor: Vec<ExprId>,
}

impl RegressorDerivation {
    /// The columns `columns` of the row-major `n × P` matrix `m`, as a row-major `n × columns.len()`
    /// matrix (the base regressors: the columns of the independent standard parameters, checked to
    /// be below `P` by the caller).
    pub(crate) fn select(&self, m: &[ExprId], columns: &[usize]) -> Vec<ExprId> {
        (0..self.n).flat_map(|r| columns.iter().map(move |&c| m[r * self.params + c])).collect()
    }
}

fn vars(g: &mut Graph, prefix: &str, n: usize) -> (Vec<VarId>, Vec<ExprId>) {
    let v: Vec<VarId> = (0..n).map(|i| g.new_var(format!("{prefix}{i}")).0).collect();
    let e = v.iter().map(|&x| g.var_node(x)).collect();
    (v, e)
}

/// The gradient `A x` of each kinetic energy function `t = ½ xᵀ A x` of a body with respect to its
/// spatial velocity `x = (ω, v)` (see the [module docs](self)), as `(∂t/∂ω, ∂t/∂v)`, in
/// [`BODY_PARAMETERS`] order.
fn velocity_gradients(g: &mut Graph, v: &SMotion) -> [SMotion; 10] {
    let z = g.zero();
    let [wx, wy, wz] = v.ang;
    let [vx, vy, vz] = v.lin;
    let (nvx, nvy, nvz) = (g.neg(vx), g.neg(vy), g.neg(vz));
    let (nwx, nwy, nwz) = (g.neg(wx), g.neg(wy), g.neg(wz));
    let m = |ang: SVec3, lin: SVec3| SMotion { ang, lin };
    [
        m([wx, z, z], [z; 3]),         // ½ωx²
        m([wy, wx, z], [z; 3]),        // ωxωy
        m([wz, z, wx], [z; 3]),        // ωxωz
        m([z, wy, z], [z; 3]),         // ½ωy²
        m([z, wz, wy], [z; 3]),        // ωyωz
        m([z, z, wz], [z; 3]),         // ½ωz²
        m([z, nvz, vy], [z, wz, nwy]), // (v × ω)_x = vy ωz − vz ωy
        m([vz, z, nvx], [nwz, z, wx]), // (v × ω)_y = vz ωx − vx ωz
        m([nvy, vx, z], [wy, nwx, z]), // (v × ω)_z = vx ωy − vy ωx
        m([z; 3], [vx, vy, vz]),       // ½|v|²
    ]
}

/// The partial derivative of a motion's six components (memoized in `d`).
fn motion_derivative(g: &mut Graph, d: &mut Derivative, v: &SMotion) -> SMotion {
    let f = |g: &mut Graph, d: &mut Derivative, x: &SVec3| [d.of(g, x[0]), d.of(g, x[1]), d.of(g, x[2])];
    SMotion { ang: f(g, d, &v.ang), lin: f(g, d, &v.lin) }
}

/// Derives `Y`, `Y_p` and `Y_β` of `robot` (see the [module docs](self)).
pub fn derive_regressor(robot: &Robot) -> RegressorDerivation {
    let n = robot.dof();
    let nb = robot.bodies().len();
    let params = parameter_count(robot);
    let mut g = Graph::new();
    let (q, q_e) = vars(&mut g, "q", n);
    let (qd, qd_e) = vars(&mut g, "qd", n);
    let (qdd, qdd_e) = vars(&mut g, "qdd", n);
    let (qd_sign, sign_e) = vars(&mut g, "sqd", n);
    let poses = kinematics::body_poses(&mut g, robot, &q, &q_e);
    let gravity = sym::cvec(&mut g, &robot.gravity());

    // Body velocities in body coordinates, outward from the base.
    let mut velocities: Vec<SMotion> = Vec::with_capacity(nb);
    for (i, joint) in robot.joints().iter().enumerate() {
        let s = subspace(&mut g, &joint.axis, joint.kind);
        let sq = SMotion { ang: sym::scale3(&mut g, qd_e[i], &s.ang), lin: sym::scale3(&mut g, qd_e[i], &s.lin) };
        let vi = match joint.parent {
            Some(p) => {
                let vp = sym::inv_act_motion(&mut g, &poses.parent_x_body[i], &velocities[p]);
                SMotion { ang: sym::add3(&mut g, &vp.ang, &sq.ang), lin: sym::add3(&mut g, &vp.lin, &sq.lin) }
            }
            None => sq,
        };
        velocities.push(vi);
    }

    // One memoized forward derivative per variable, shared by every body.
    let mut d_qd: Vec<Derivative> = qd.iter().map(|&v| Derivative::new(v)).collect();
    let mut d_q: Vec<Derivative> = q.iter().map(|&v| Derivative::new(v)).collect();
    let zero = g.zero();
    let mut momentum_regressor = vec![zero; n * params];
    let mut beta_regressor = vec![zero; n * params];
    for (j, v) in velocities.iter().enumerate() {
        let grads = velocity_gradients(&mut g, v);
        let jac: Vec<SMotion> = d_qd.iter_mut().map(|d| motion_derivative(&mut g, d, v)).collect();
        let dv_dq: Vec<SMotion> = d_q.iter_mut().map(|d| motion_derivative(&mut g, d, v)).collect();
        // Potential energy functions: −(Rᵀ g) for the first moments, −g · t for the mass.
        let pose = &poses.body_poses[j];
        let rtg = sym::matvec_t(&mut g, &pose.rot, &gravity);
        let gt = sym::dot3(&mut g, &gravity, &pose.trans);
        let u: [Option<ExprId>; 10] = {
            let (a, b, c, d) = (g.neg(rtg[0]), g.neg(rtg[1]), g.neg(rtg[2]), g.neg(gt));
            [None, None, None, None, None, None, Some(a), Some(b), Some(c), Some(d)]
        };
        for (k, grad) in grads.iter().enumerate() {
            let col = 10 * j + k;
            for i in 0..n {
                let p = sym::motion_dot(&mut g, grad, &jac[i]);
                let dt_dq = sym::motion_dot(&mut g, grad, &dv_dq[i]);
                let du_dq = match u[k] {
                    Some(e) => d_q[i].of(&mut g, e),
                    None => zero,
                };
                momentum_regressor[i * params + col] = p;
                beta_regressor[i * params + col] = g.sub(du_dq, dt_dq);
            }
        }
    }

    // Lagrange: Y = d/dt Y_p + Y_β, the time derivative along (q̇, q̈).
    let along: Vec<(VarId, ExprId)> =
        q.iter().copied().zip(qd_e.iter().copied()).chain(qd.iter().copied().zip(qdd_e.iter().copied())).collect();
    let mut dt = Derivative::directional(&along);
    let mut regressor = vec![zero; n * params];
    for r in 0..n {
        for c in 0..10 * nb {
            let pdot = dt.of(&mut g, momentum_regressor[r * params + c]);
            regressor[r * params + c] = g.add(pdot, beta_regressor[r * params + c]);
        }
    }

    // Drive columns.
    let (ia, fv, fs) = (10 * nb, 10 * nb + n, 10 * nb + 2 * n);
    for i in 0..n {
        regressor[i * params + ia + i] = qdd_e[i];
        regressor[i * params + fv + i] = qd_e[i];
        regressor[i * params + fs + i] = sign_e[i];
        momentum_regressor[i * params + ia + i] = qd_e[i];
    }

    g.release_memo();
    RegressorDerivation { graph: g, n, params, q, qd, qdd, qd_sign, regressor, momentum_regressor, beta_regressor }
}
