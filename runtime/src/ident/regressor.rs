//! The numeric regressors: `τ = Y(q, q̇, q̈) π`, `p = Y_p(q, q̇) π` and `β = Y_β(q, q̇) π`,
//! each `n × P` ([`ParameterLayout`]), by one Newton–Euler pass on preallocated
//! [`RegressorData`].
//!
//! # The route: Newton–Euler is linear in each body's parameters
//!
//! Sources: Atkeson, An & Hollerbach, "Estimation of inertial parameters of manipulator loads and
//! links", IJRR 5(3), 1986, eq. (5)–(9); Khalil & Dombre, *Modeling, Identification and Control of
//! Robots*, 2002, ch. 12 (the identification model from the Newton–Euler equations); Featherstone,
//! *Rigid Body Dynamics Algorithms*, 2008, §2.13 and Table 5.1 (the recursion and the spatial
//! notation used here).
//!
//! The RNEA's forward pass ([`crate::algorithms::rnea`]) gives body `j`'s spatial velocity
//! `v_j = [ω; v]` and acceleration `a_j = [α; a]` (gravity as the base acceleration `−g`) in its
//! own frame. Its net wrench `f_j = I_j a_j + v_j ×* I_j v_j` is linear in its parameters
//! `π_j = [XX XY XZ YY YZ ZZ MX MY MZ M]`: `f_j = A(v_j, a_j) π_j` with, for `a_c = a + ω × v` (the
//! classical acceleration of the frame origin) and `L(x)` the 3×6 matrix with `L(x) ι = I x`,
//!
//! ```text
//!            ┌ L(α) + [ω]× L(ω)    −[a_c]×           0   ┐   moment about the origin
//! A(v, a) =  │                                           │
//!            └ 0                    [α]× + [ω]×[ω]×   a_c ┘   force
//! ```
//!
//! The backward pass `τ_i = S_iᵀ f_i`, `f_λ(i) += λ(i)X*_i f_i` is linear too, so the block of body
//! `j` in row `i` is `Y_{i,j} = S_iᵀ iX*_j A(v_j, a_j)` for every ancestor-or-self `i` of `j` (zero
//! elsewhere): the 10 columns of `A` are carried down the tree as forces. The drive block adds
//! `q̈_i` (`IA_i`), `q̇_i` (`FV_i`) and `sign(q̇_i)` (`FS_i`, `sign(0) = 0`) in row `i`. Cost
//! `O(n · depth)` 6×10 blocks.
//!
//! # The observer's terms
//!
//! The momentum residual ([`crate::observers::momentum`]) needs `p = M q̇` and `β = g − Sᵀ q̇` with
//! `Sᵀ q̇ = ∂T/∂q` (`S` in Christoffel form, Ṁ = S + Sᵀ). Both are linear in `π` and get a direct
//! pass of the same shape:
//!
//! * `p_i = S_iᵀ H_i` with `H_i = Σ_{j ⪰ i} iX*_j I_j v_j` the spatial momentum of the subtree of
//!   `i`, and `I_j v_j = B(v_j) π_j`, `B = [[L(ω), −[v]×, 0], [0, [ω]×, v]]`.
//! * `g_i = S_iᵀ Σ_{j ⪰ i} iX*_j I_j a^g_j` with `a^g_j = [0; −g]` in body `j`'s frame (the RNEA at
//!   `q̇ = q̈ = 0`).
//! * `∂T/∂q_i = (v_i × S_i)ᵀ H_i`: with `T = ½ Σ_j v_jᵀ I_j v_j` in body coordinates and the
//!   body velocities' derivative `∂v_j/∂q_i = jX_0 (v_λ(i) × S_i)` (world-frame axes, `j ⪰ i`;
//!   Carpentier & Mansard, "Analytical derivatives of rigid body dynamics algorithms", RSS 2018,
//!   §III), `∂T/∂q_i = (v_λ(i) × S_i)ᵀ H_i`, and `v_λ(i) × S_i = v_i × S_i` since `S_i × S_i = 0`.
//!
//! so `Y_β`'s block `S_iᵀ iX*_j G(a^g_j) − (v_i × S_i)ᵀ iX*_j B(v_j)`.
//!
//! **Drive columns (a choice).** `Y_p`'s `IA` columns are `q̇_i` (the rotor's momentum: `M` holds `diag IA`, so
//! `Y_p π = M q̇`, consistent with `IA q̈` in `τ`), its friction columns zero. `Y_β`'s drive
//! columns are zero, so `Y_β π = β` (as the generated `beta_regressor`); the friction is the
//! separate term `τ_f = FV q̇ + FS sign(q̇)` (`Y`'s friction columns). Along any motion
//! `d/dt (Y_p π) = Y π − Y_β π − τ_f`, and the momentum residual
//! `r = K (Y_p π − ∫ (τ_m − Y_β π − τ_f + r))` is linear in `π` (so base parameters suffice to
//! run it). The observer's smoothed Coulomb model (`tanh(q̇/ε)`) is not the regressor's `sign`.
//!
//! # Example
//!
//! ```
//! use resgen_runtime::algorithms::{Data, rnea};
//! use resgen_runtime::ident::{RegressorData, regressor, standard_parameters};
//! use resgen_runtime::sample_models::{TreeOptions, random_tree};
//!
//! let robot = random_tree(4, 2, TreeOptions::default()).unwrap();
//! let mut reg = RegressorData::new(&robot);
//! let (q, qd, qdd) = ([0.1, -0.4, 0.7, 0.2], [0.3, 0.0, -1.0, 0.5], [1.0, 2.0, -0.5, 0.0]);
//! let y = regressor::regressor(&robot, &mut reg, &q, &qd, &qdd).unwrap();
//! let tau = y * standard_parameters(&robot);
//!
//! let mut data = Data::new(&robot);
//! // RNEA includes the rotor inertias (IA q̈); the friction is added here.
//! let rigid = rnea::rnea(&robot, &mut data, &q, &qd, &qdd).unwrap().clone();
//! for (i, j) in robot.joints().iter().enumerate() {
//!     let d = &j.drive;
//!     let sign = if qd[i] > 0.0 { 1.0 } else if qd[i] < 0.0 { -1.0 } else { 0.0 };
//!     let want = rigid[i] + d.viscous_friction * qd[i] + d.coulomb_friction * sign;
//!     assert!((tau[i] - want).abs() < 1e-10 * (1.0 + want.abs()));
//! }
//! ```

use nalgebra::{DMatrix, SMatrix, Vector6};

use super::params::{PER_BODY, ParameterLayout};
use crate::Robot;
use crate::algorithms::rnea::{Gravity, forward_pass};
use crate::algorithms::{Data, motion_subspace};
use crate::dynamics::{DimensionError, check_len};
use crate::spatial::{Motion, Real, Transform, Vec3, skew};

/// A body's 6×10 block: the 10 columns are spatial forces `[n; f]` (moment about the frame origin,
/// then force), one per inertial parameter.
pub type Block = SMatrix<Real, 6, PER_BODY>;

/// Preallocated buffers and results of the regressors of one robot (no call allocates).
#[derive(Clone, Debug)]
pub struct RegressorData {
    data: Data,
    layout: ParameterLayout,
    zeros: Vec<Real>,
    /// `Y(q, q̇, q̈)`, `n × P`, after [`regressor`].
    pub y: DMatrix<Real>,
    /// `Y_p(q, q̇)`, `n × P`, after [`momentum_regressor`] or [`residual_regressors`].
    pub y_p: DMatrix<Real>,
    /// `Y_β(q, q̇)`, `n × P`, after [`beta_regressor`] or [`residual_regressors`].
    pub y_beta: DMatrix<Real>,
}

impl RegressorData {
    /// Buffers sized for `robot`.
    pub fn new(robot: &Robot) -> Self {
        let layout = ParameterLayout::new(robot);
        let (n, p) = (robot.dof(), layout.len());
        RegressorData {
            data: Data::new(robot),
            layout,
            zeros: vec![0.0; n],
            y: DMatrix::zeros(n, p),
            y_p: DMatrix::zeros(n, p),
            y_beta: DMatrix::zeros(n, p),
        }
    }

    /// The parameter layout the buffers are sized for.
    pub fn layout(&self) -> &ParameterLayout {
        &self.layout
    }

    /// Checks that the buffers fit `robot`.
    fn check(&self, robot: &Robot) -> Result<(), DimensionError> {
        check_len("data (regressor buffers: joints)", robot.dof(), self.layout.dof())?;
        check_len("data (regressor buffers: bodies)", robot.bodies().len(), self.layout.bodies())
    }
}

/// `sign(x)` with `sign(0) = 0` (the Coulomb friction column).
#[inline]
pub fn sign(x: Real) -> Real {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}

/// The 3×6 matrix `L(x)` with `L(x) [XX XY XZ YY YZ ZZ]ᵀ = I x`.
#[inline]
fn l_matrix(x: &Vec3) -> SMatrix<Real, 3, 6> {
    SMatrix::<Real, 3, 6>::new(x.x, x.y, x.z, 0.0, 0.0, 0.0, 0.0, x.x, 0.0, x.y, x.z, 0.0, 0.0, 0.0, x.x, 0.0, x.y, x.z)
}

/// `A(v, a)`: the body's net wrench `I a + v ×* I v = A π_j` (see the [module docs](self)).
pub fn wrench_block(v: &Motion, a: &Motion) -> Block {
    let (w, alpha) = (&v.ang, &a.ang);
    let ac = a.lin + w.cross(&v.lin);
    let sw = skew(w);
    let mut b = Block::zeros();
    b.fixed_view_mut::<3, 6>(0, 0).copy_from(&(l_matrix(alpha) + sw * l_matrix(w)));
    b.fixed_view_mut::<3, 3>(0, 6).copy_from(&(-skew(&ac)));
    b.fixed_view_mut::<3, 3>(3, 6).copy_from(&(skew(alpha) + sw * sw));
    b.fixed_view_mut::<3, 1>(3, 9).copy_from(&ac);
    b
}

/// `B(v)`: the body's spatial momentum `I v = B π_j`.
pub fn momentum_block(v: &Motion) -> Block {
    let mut b = Block::zeros();
    b.fixed_view_mut::<3, 6>(0, 0).copy_from(&l_matrix(&v.ang));
    b.fixed_view_mut::<3, 3>(0, 6).copy_from(&(-skew(&v.lin)));
    b.fixed_view_mut::<3, 3>(3, 6).copy_from(&skew(&v.ang));
    b.fixed_view_mut::<3, 1>(3, 9).copy_from(&v.lin);
    b
}

/// The wrench `I [0; a_g]` of a body under the pure linear acceleration `a_g` (gravity's `−g`).
fn gravity_block(ag: &Vec3) -> Block {
    let mut b = Block::zeros();
    b.fixed_view_mut::<3, 3>(0, 6).copy_from(&(-skew(ag)));
    b.fixed_view_mut::<3, 1>(3, 9).copy_from(ag);
    b
}

/// Every column as a force carried by `a_x_b` from frame `b` to frame `a` (`aX*_b`, RBDA eq. 2.25).
#[inline]
fn transform_block(x: &Transform, b: &Block) -> Block {
    let lin = x.rot * b.fixed_view::<3, PER_BODY>(3, 0);
    let ang = x.rot * b.fixed_view::<3, PER_BODY>(0, 0) + skew(&x.trans) * lin;
    let mut out = Block::zeros();
    out.fixed_view_mut::<3, PER_BODY>(0, 0).copy_from(&ang);
    out.fixed_view_mut::<3, PER_BODY>(3, 0).copy_from(&lin);
    out
}

/// Row `i`, columns of body `j`, of `m`: `sᵀ b` for the joint axis `s`.
#[inline]
fn put_row(m: &mut DMatrix<Real>, i: usize, j: usize, s: &Vector6<Real>, b: &Block) {
    let row = s.transpose() * b;
    m.view_mut((i, PER_BODY * j), (1, PER_BODY)).copy_from(&row);
}

/// Checks the buffers and the state's lengths.
fn check_state(robot: &Robot, data: &RegressorData, slices: &[(&'static str, &[Real])]) -> Result<(), DimensionError> {
    data.check(robot)?;
    for (name, s) in slices {
        check_len(name, s.len(), robot.dof())?;
    }
    Ok(())
}

/// The regressor `Y(q, q̇, q̈)` (`n × P`) with `Y π = τ = RNEA(q, q̇, q̈) + FV q̇ + FS sign(q̇)`
/// (see the [module docs](self)), for `q`, `q̇`, `q̈` of length `n`, into `data.y`.
///
/// # Errors
/// When a slice does not have length `n` or `data` was sized for another robot.
pub fn regressor<'d>(
    robot: &Robot,
    data: &'d mut RegressorData,
    q: &[Real],
    qd: &[Real],
    qdd: &[Real],
) -> Result<&'d DMatrix<Real>, DimensionError> {
    check_state(robot, data, &[("q", q), ("qd", qd), ("qdd", qdd)])?;
    forward_pass(robot, &mut data.data, q, qd, qdd, Gravity::On);
    let d = &data.data;
    let y = &mut data.y;
    y.fill(0.0);
    for j in 0..robot.dof() {
        let mut block = wrench_block(&d.v[j], &d.a[j]);
        let mut i = j;
        loop {
            put_row(y, i, j, &motion_subspace(robot, i).to_vector(), &block);
            let Some(p) = robot.joints()[i].parent else { break };
            block = transform_block(&d.parent_x_body[i], &block);
            i = p;
        }
    }
    let layout = data.layout;
    for i in 0..robot.dof() {
        y[(i, layout.rotor_inertia(i))] = qdd[i];
        y[(i, layout.viscous(i))] = qd[i];
        y[(i, layout.coulomb(i))] = sign(qd[i]);
    }
    Ok(&data.y)
}

/// Both residual regressors in one pass: `Y_p(q, q̇)` into `data.y_p` and `Y_β(q, q̇)` into
/// `data.y_beta` (each `n × P`), for `q`, `q̇` of length `n`: `Y_p π = M q̇` and
/// `Y_β π = g − Sᵀ q̇ + FV q̇ + FS sign(q̇)` (see the [module docs](self)).
///
/// # Errors
/// When a slice does not have length `n` or `data` was sized for another robot.
pub fn residual_regressors<'d>(
    robot: &Robot,
    data: &'d mut RegressorData,
    q: &[Real],
    qd: &[Real],
) -> Result<(&'d DMatrix<Real>, &'d DMatrix<Real>), DimensionError> {
    check_state(robot, data, &[("q", q), ("qd", qd)])?;
    forward_pass(robot, &mut data.data, q, qd, &data.zeros, Gravity::Off);
    let d = &data.data;
    let (y_p, y_beta) = (&mut data.y_p, &mut data.y_beta);
    y_p.fill(0.0);
    y_beta.fill(0.0);
    let g = robot.gravity();
    for j in 0..robot.dof() {
        let mut momentum = momentum_block(&d.v[j]);
        let mut weight = gravity_block(&(d.world_x_body[j].rot.transpose() * (-g)));
        let mut i = j;
        loop {
            let s = motion_subspace(robot, i);
            let s_dot = d.v[i].cross_motion(&s).to_vector();
            let s = s.to_vector();
            put_row(y_p, i, j, &s, &momentum);
            let row = s.transpose() * weight - s_dot.transpose() * momentum;
            y_beta.view_mut((i, PER_BODY * j), (1, PER_BODY)).copy_from(&row);
            let Some(p) = robot.joints()[i].parent else { break };
            momentum = transform_block(&d.parent_x_body[i], &momentum);
            weight = transform_block(&d.parent_x_body[i], &weight);
            i = p;
        }
    }
    let layout = data.layout;
    for i in 0..robot.dof() {
        y_p[(i, layout.rotor_inertia(i))] = qd[i];
    }
    Ok((&data.y_p, &data.y_beta))
}

/// The momentum regressor `Y_p(q, q̇)` (`n × P`), `Y_p π = M(q) q̇`, into `data.y_p`
/// (computed with [`residual_regressors`], which fills `data.y_beta` too).
///
/// # Errors
/// As [`residual_regressors`].
pub fn momentum_regressor<'d>(
    robot: &Robot,
    data: &'d mut RegressorData,
    q: &[Real],
    qd: &[Real],
) -> Result<&'d DMatrix<Real>, DimensionError> {
    residual_regressors(robot, data, q, qd)?;
    Ok(&data.y_p)
}

/// The regressor `Y_β(q, q̇)` (`n × P`) of the momentum observer's model term,
/// `Y_β π = β = g(q) − Sᵀ(q, q̇) q̇`, into `data.y_beta` (computed with
/// [`residual_regressors`], which fills `data.y_p` too). Its inertial columns alone give `β`.
///
/// # Errors
/// As [`residual_regressors`].
pub fn beta_regressor<'d>(
    robot: &Robot,
    data: &'d mut RegressorData,
    q: &[Real],
    qd: &[Real],
) -> Result<&'d DMatrix<Real>, DimensionError> {
    residual_regressors(robot, data, q, qd)?;
    Ok(&data.y_beta)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `A(v, a) π_j` is the body's net wrench `I a + v ×* I v`, `B(v) π_j` its momentum `I v`.
    #[test]
    fn blocks_reproduce_the_body_equations() {
        let mut rng = crate::rng::SplitMix64::new(5);
        for _ in 0..20 {
            let inertia = crate::sample_models::random_inertia(&mut rng);
            let pi = nalgebra::SVector::<Real, PER_BODY>::from(super::super::params::inertia_parameters(&inertia));
            let v = Motion::new(rng.vec3(-2.0, 2.0), rng.vec3(-2.0, 2.0));
            let a = Motion::new(rng.vec3(-5.0, 5.0), rng.vec3(-5.0, 5.0));
            let want = (inertia.mul_motion(&a) + v.cross_force(&inertia.mul_motion(&v))).to_vector();
            assert!((wrench_block(&v, &a) * pi - want).norm() < 1e-12 * (1.0 + want.norm()));
            let want = inertia.mul_motion(&v).to_vector();
            assert!((momentum_block(&v) * pi - want).norm() < 1e-12 * (1.0 + want.norm()));
            let ag = rng.vec3(-10.0, 10.0);
            let want = inertia.mul_motion(&Motion::new(Vec3::zeros(), ag)).to_vector();
            assert!((gravity_block(&ag) * pi - want).norm() < 1e-12 * (1.0 + want.norm()));
            // Carrying the columns as forces is the force transform of the wrench.
            let x = crate::sample_models::random_transform(&mut rng);
            let f = crate::spatial::Force::from_vector(&(wrench_block(&v, &a) * pi));
            let moved = transform_block(&x, &wrench_block(&v, &a)) * pi;
            assert!((moved - x.act_force(&f).to_vector()).norm() < 1e-12 * (1.0 + moved.norm()));
        }
    }
}
