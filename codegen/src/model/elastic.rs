//! Closed-form dynamics of elastic-joint robots in the coordinates `x = (q, θ)`, from the total
//! kinetic energy of links and rotors.
//!
//! Source: seed 000, "A more complete dynamic model" (Tomei) and "Robots with elastic joints"
//! (Spong). Rotor `i` (see [`resgen_runtime::model::elastic`]) is mounted on the parent body `p` of
//! joint `i`; its spatial velocity in its own frame is `v_ri = ^rX_p v_p + [n_i θ̇_i a_i; 0]`, so
//!
//! `T = ½ Σ_links v_iᵀ I_i v_i + ½ Σ_rotors v_riᵀ I_ri v_ri`
//!
//! (Spong's model replaces each rotor term by `½ (^rX_p v_p)ᵀ I_ri (^rX_p v_p) + ½ n_i² I_mi θ̇_i²`,
//! which drops the coupling). Then, on one expression graph, by symbolic differentiation:
//!
//! - the momenta `p = ∂T/∂ẋ = (M q̇ + N θ̇, Nᵀ q̇ + M_m θ̇)` and `∂T/∂q` (reverse mode);
//! - `𝓜 = ∂p/∂ẋ` (forward mode, one sweep per velocity), so `N` and `M_m` are its blocks;
//! - the Christoffel matrix `𝓢 = ½ (𝓜̇ + ∂p/∂x − (∂p/∂x)ᵀ)` (as in [`super::christoffel`]; nothing
//!   depends on `θ`, so the `θ` columns of `∂p/∂x` vanish);
//! - `g = ∂U_g/∂q` with `U_g` of the links and the rotor masses, `U_e = ½ (θ − q)ᵀ K (θ − q)`;
//! - `τ_J = K (θ − q) + D (θ̇ − q̇)`, `β = (g − ∂T/∂q, 0)` for the residuals, and Lagrange's
//!   equations `(τ_C, τ) = ṗ − ∂T/∂x + (g, 0) + (−τ_J, τ_J)`.
//!
//! None of this calls the runtime's recursive algorithms, which compute the same quantities with
//! the rotors as extra bodies of a rigid tree.

use resgen_runtime::model::elastic::{ElasticModel, ElasticRobot};

use super::kinematics;
use super::mass::subspace;
use super::sym::{self, SMotion};
use crate::ir::{ExprId, Graph, VarId};
use crate::passes::diff::{Derivative, gradient};

/// Every derived quantity of one elastic robot, as outputs of one graph; vectors over `x = (q, θ)`
/// have `2n` entries, matrices are row-major `2n × 2n`.
#[derive(Clone, Debug)]
pub struct ElasticDerivation {
    /// The expression graph.
    pub graph: Graph,
    /// Joints `n`.
    pub n: usize,
    /// The model derived.
    pub model: ElasticModel,
    /// Joint positions, velocities, accelerations.
    pub q: Vec<VarId>,
    /// `q̇`.
    pub qd: Vec<VarId>,
    /// `q̈`.
    pub qdd: Vec<VarId>,
    /// Motor positions through the gear `θ`.
    pub theta: Vec<VarId>,
    /// `θ̇`.
    pub thetad: Vec<VarId>,
    /// `θ̈`.
    pub thetadd: Vec<VarId>,
    /// `𝓜(q)`.
    pub mass_matrix: Vec<ExprId>,
    /// `𝓢(q, q̇, θ̇)`.
    pub coriolis_matrix: Vec<ExprId>,
    /// `𝓢 ẋ = 𝓜̇ ẋ − ∂T/∂x`.
    pub coriolis_vector: Vec<ExprId>,
    /// `(g(q), 0)`.
    pub gravity: Vec<ExprId>,
    /// `p = ∂T/∂ẋ`.
    pub momentum: Vec<ExprId>,
    /// `β = (g − ∂T/∂q, 0)`: `ṗ = (τ_C + τ_J, τ − τ_J) − β`.
    pub beta: Vec<ExprId>,
    /// `τ_J = K (θ − q) + D (θ̇ − q̇)`, `n` entries.
    pub joint_torque: Vec<ExprId>,
    /// `(τ_C, τ) = 𝓜 ẍ + 𝓢 ẋ + (g, 0) + (−τ_J, τ_J)`.
    pub inverse_dynamics: Vec<ExprId>,
    /// Kinetic energy of links and rotors `T`.
    pub kinetic_energy: ExprId,
    /// The link-side kinetic energy `T_q = ½ q̇ᵀ M q̇` (`T` at `θ̇ = 0`).
    pub link_kinetic_energy: ExprId,
    /// Gravity potential `U_g` (links and rotor masses).
    pub gravity_energy: ExprId,
    /// Spring energy `U_e`.
    pub elastic_energy: ExprId,
    /// Total energy `E = T + U_g + U_e`.
    pub total_energy: ExprId,
}

fn vars(g: &mut Graph, prefix: &str, n: usize) -> (Vec<VarId>, Vec<ExprId>) {
    let v: Vec<VarId> = (0..n).map(|i| g.new_var(format!("{prefix}{i}")).0).collect();
    let e = v.iter().map(|&x| g.var_node(x)).collect();
    (v, e)
}

/// The kinetic energy of links and rotors (see the [module docs](self)).
fn kinetic_energy(
    g: &mut Graph,
    robot: &ElasticRobot,
    model: ElasticModel,
    parent_x_body: &[sym::STransform],
    qd: &[ExprId],
    thetad: &[ExprId],
) -> ExprId {
    let links = robot.robot();
    let mut v: Vec<SMotion> = Vec::with_capacity(links.dof());
    let mut terms = Vec::new();
    for (i, joint) in links.joints().iter().enumerate() {
        let s = subspace(g, &joint.axis, joint.kind);
        let sq = SMotion { ang: sym::scale3(g, qd[i], &s.ang), lin: sym::scale3(g, qd[i], &s.lin) };
        let vi = match joint.parent {
            Some(p) => {
                let vp = sym::inv_act_motion(g, &parent_x_body[i], &v[p]);
                SMotion { ang: sym::add3(g, &vp.ang, &sq.ang), lin: sym::add3(g, &vp.lin, &sq.lin) }
            }
            None => sq,
        };
        let inertia = sym::cinertia(g, &links.bodies()[i].inertia);
        let iv = sym::inertia_mul(g, &inertia, &vi);
        terms.push(sym::motion_dot(g, &vi, &iv));
        v.push(vi);
    }
    for (i, (rotor, p)) in robot.rotors().iter().zip(robot.joints()).enumerate() {
        let inertia = sym::cinertia(g, &rotor.inertia);
        let carried = rotor.parent.map(|b| {
            let x = sym::ctransform(g, &rotor.body_x_rotor);
            sym::inv_act_motion(g, &x, &v[b])
        });
        let axis = sym::cvec(g, &rotor.axis);
        let ratio = g.constant(p.gear_ratio);
        let spin_rate = g.mul(ratio, thetad[i]);
        let spin = SMotion { ang: sym::scale3(g, spin_rate, &axis), lin: sym::zero3(g) };
        let moving = |g: &mut Graph, m: &SMotion| {
            let im = sym::inertia_mul(g, &inertia, m);
            sym::motion_dot(g, m, &im)
        };
        match (model, carried) {
            (ElasticModel::Complete, Some(c)) => {
                let vr = SMotion { ang: sym::add3(g, &c.ang, &spin.ang), lin: c.lin };
                terms.push(moving(g, &vr));
            }
            (ElasticModel::Spong, Some(c)) => {
                terms.push(moving(g, &c));
                terms.push(moving(g, &spin));
            }
            (_, None) => terms.push(moving(g, &spin)),
        }
    }
    let twice = g.sum(terms);
    let half = g.constant(0.5);
    g.mul(half, twice)
}

/// The gravity potential `U_g = −Σ m gᵀ p_c` of the moving links and of the rotors on them (a rotor
/// on the fixed root does not move and is left out, as the root's own mass is).
fn gravity_energy(g: &mut Graph, robot: &ElasticRobot, body_poses: &[sym::STransform]) -> ExprId {
    let links = robot.robot();
    let grav = sym::cvec(g, &links.gravity());
    let mut terms = Vec::new();
    for (i, x) in body_poses.iter().enumerate() {
        let inertia = sym::cinertia(g, &links.bodies()[i].inertia);
        let rh = sym::matvec(g, &x.rot, &inertia.h);
        let mt = sym::scale3(g, inertia.mass, &x.trans);
        let mp = sym::add3(g, &rh, &mt);
        terms.push(sym::dot3(g, &grav, &mp));
    }
    for rotor in robot.rotors() {
        let Some(b) = rotor.parent else { continue };
        let local = rotor.body_x_rotor.transform_point(&rotor.inertia.com().unwrap_or_default());
        let local = sym::cvec(g, &local);
        let world = sym::transform_point(g, &body_poses[b], &local);
        let mass = g.constant(rotor.inertia.mass);
        let mp = sym::scale3(g, mass, &world);
        terms.push(sym::dot3(g, &grav, &mp));
    }
    let minus = g.sum(terms);
    g.neg(minus)
}

/// Derives every quantity of `robot` under `model` (see the [module docs](self)).
pub fn derive_elastic(robot: &ElasticRobot, model: ElasticModel) -> ElasticDerivation {
    let n = robot.dof();
    let mut g = Graph::new();
    let (q, q_e) = vars(&mut g, "q", n);
    let (qd, qd_e) = vars(&mut g, "qd", n);
    let (qdd, qdd_e) = vars(&mut g, "qdd", n);
    let (theta, theta_e) = vars(&mut g, "theta", n);
    let (thetad, thetad_e) = vars(&mut g, "thetad", n);
    let (thetadd, thetadd_e) = vars(&mut g, "thetadd", n);
    let poses = kinematics::body_poses(&mut g, robot.robot(), &q, &q_e);
    let t = kinetic_energy(&mut g, robot, model, &poses.parent_x_body, &qd_e, &thetad_e);
    let u_g = gravity_energy(&mut g, robot, &poses.body_poses);
    let still = vec![g.zero(); n];
    let t_q = kinetic_energy(&mut g, robot, model, &poses.parent_x_body, &qd_e, &still);

    let velocities: Vec<VarId> = qd.iter().chain(&thetad).copied().collect();
    let dt = gradient(&mut g, t, &[velocities.clone(), q.clone()].concat());
    let momentum = dt[..2 * n].to_vec();
    let dt_dq = dt[2 * n..].to_vec();
    let gq = gradient(&mut g, u_g, &q);
    let zero = g.zero();
    let gravity: Vec<ExprId> = gq.iter().copied().chain(std::iter::repeat_n(zero, n)).collect();
    let beta: Vec<ExprId> = (0..2 * n).map(|k| if k < n { g.sub(gq[k], dt_dq[k]) } else { zero }).collect();

    // 𝓜 = ∂p/∂ẋ, column by column.
    let mut mass_matrix = vec![zero; 4 * n * n];
    for (c, &w) in velocities.iter().enumerate() {
        let mut d = Derivative::new(w);
        for (r, &p) in momentum.iter().enumerate() {
            mass_matrix[r * 2 * n + c] = d.of(&mut g, p);
        }
    }
    // 𝓢 = ½ (𝓜̇ + ∂p/∂x − (∂p/∂x)ᵀ), ∂p/∂θ = 0.
    let along_qd: Vec<(VarId, ExprId)> = q.iter().copied().zip(qd_e.iter().copied()).collect();
    let mut tangent = Derivative::directional(&along_qd);
    let dp_dq: Vec<Vec<ExprId>> = q
        .iter()
        .map(|&qj| {
            let mut d = Derivative::new(qj);
            momentum.iter().map(|&p| d.of(&mut g, p)).collect()
        })
        .collect(); // dp_dq[j][a] = ∂p_a/∂q_j
    let dp = |a: usize, b: usize| if b < n { dp_dq[b][a] } else { zero };
    let half = g.constant(0.5);
    let mut coriolis_matrix = vec![zero; 4 * n * n];
    for a in 0..2 * n {
        for b in 0..2 * n {
            let mdot = tangent.of(&mut g, mass_matrix[a * 2 * n + b]);
            let s = g.add(mdot, dp(a, b));
            let s = g.sub(s, dp(b, a));
            coriolis_matrix[a * 2 * n + b] = g.mul(half, s);
        }
    }
    // Lagrange: ṗ along (q̇, q̈, θ̈), 𝓢 ẋ = 𝓜̇ ẋ − ∂T/∂x.
    let pdot_q: Vec<ExprId> = momentum.iter().map(|&p| tangent.of(&mut g, p)).collect();
    let along_acc: Vec<(VarId, ExprId)> =
        velocities.iter().copied().zip(qdd_e.iter().chain(&thetadd_e).copied()).collect();
    let mut accel = Derivative::directional(&along_acc);
    let m_xdd: Vec<ExprId> = momentum.iter().map(|&p| accel.of(&mut g, p)).collect();
    let coriolis_vector: Vec<ExprId> =
        (0..2 * n).map(|k| if k < n { g.sub(pdot_q[k], dt_dq[k]) } else { pdot_q[k] }).collect();
    let joint_torque: Vec<ExprId> = robot
        .joints()
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let k = g.constant(p.stiffness);
            let stretch = g.sub(theta_e[i], q_e[i]);
            let spring = g.mul(k, stretch);
            let d = g.constant(p.damping);
            let rate = g.sub(thetad_e[i], qd_e[i]);
            let damper = g.mul(d, rate);
            g.add(spring, damper)
        })
        .collect();
    let inverse_dynamics: Vec<ExprId> = (0..2 * n)
        .map(|k| {
            let a = g.add(m_xdd[k], coriolis_vector[k]);
            let a = g.add(a, gravity[k]);
            if k < n { g.sub(a, joint_torque[k]) } else { g.add(a, joint_torque[k - n]) }
        })
        .collect();
    let springs: Vec<ExprId> = robot
        .joints()
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let stretch = g.sub(theta_e[i], q_e[i]);
            let sq = g.mul(stretch, stretch);
            let k = g.constant(0.5 * p.stiffness);
            g.mul(k, sq)
        })
        .collect();
    let u_e = g.sum(springs);
    let total = g.sum([t, u_g, u_e]);
    ElasticDerivation {
        graph: g,
        n,
        model,
        q,
        qd,
        qdd,
        theta,
        thetad,
        thetadd,
        mass_matrix,
        coriolis_matrix,
        coriolis_vector,
        gravity,
        momentum,
        beta,
        joint_torque,
        inverse_dynamics,
        kinetic_energy: t,
        link_kinetic_energy: t_q,
        gravity_energy: u_g,
        elastic_energy: u_e,
        total_energy: total,
    }
}
