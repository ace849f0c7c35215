//! Dynamics of an elastic-joint robot in the coordinates `(q, θ)` (`2n` of them), numerically.
//!
//! Source: seed 000, "A more complete dynamic model" (Tomei): with `x = (q, θ)`,
//!
//! `𝓜(q) ẍ + 𝓢(q, ẋ) ẋ + (g(q), 0) + (−τ_J, τ_J) = (τ_C, τ)`,  `𝓜 = [[M(q), N(q)], [N(q)ᵀ, M_m]]`,
//!
//! where `τ_J = K (θ − q) + D (θ̇ − q̇)` and `𝓢` is the Christoffel matrix of `𝓜` (`𝓜̇ = 𝓢 + 𝓢ᵀ`).
//! Spong's model ("Robots with elastic joints") is the same with `N ≡ 0`, so that `𝓢` reduces to
//! the link robot's Christoffel matrix.
//!
//! Derivation (independent of the code generator's, which differentiates the kinetic energy):
//! every rotor is an extra revolute body of the rigid robot [`ElasticRobot::with_rotors`], turning
//! by `φ_i = n_i θ_i` about its axis relative to its parent. The rigid algorithms of this module
//! family (CRBA, the Christoffel Coriolis matrix, RNEA) give `M_big`, `C_big`, `g_big`, `τ_big` over
//! `(q, φ)`, and the constant change of coordinates `(q̇, φ̇) = T (q̇, θ̇)`, `T = diag(1, n)`, gives
//! `𝓜 = T M_big T`, `𝓢 = T C_big T`, `(g, 0) = T g_big` and the generalized forces `T τ_big`. Rotors
//! are balanced and axisymmetric, so nothing depends on `φ` and it is evaluated at `φ = 0`. Spong's
//! link-side model is the link robot with each rotor rigidly attached to its parent
//! ([`ElasticRobot::rotors_fixed`]), and its motor side `M_m = diag(n_i² I_mi)`.

use nalgebra::{DMatrix, DVector};

use super::{Data, coriolis, crba, energy, rnea};
use crate::dynamics::{DimensionError, check_len};
use crate::model::elastic::{ElasticModel, ElasticRobot};
use crate::spatial::Real;

/// Preallocated buffers and results for the elastic algorithms of one robot (`n` joints).
#[derive(Clone, Debug)]
pub struct ElasticData {
    big: Data,
    fixed: Data,
    x: Vec<Real>,
    v: Vec<Real>,
    a: Vec<Real>,
    t: Vec<Real>,
    /// `𝓜(q)`, `2n × 2n`, coordinates `(q, θ)`.
    pub mass_matrix: DMatrix<Real>,
    /// `𝓢(q, ẋ)`, `2n × 2n`.
    pub coriolis: DMatrix<Real>,
    /// `(g(q), 0)`, length `2n`.
    pub gravity: DVector<Real>,
    /// `(τ_C, τ)`, length `2n` (result of [`inverse_dynamics`]).
    pub tau: DVector<Real>,
    /// `τ_J`, length `n`.
    pub joint_torque: DVector<Real>,
}

impl ElasticData {
    /// Buffers sized for `robot`.
    pub fn new(robot: &ElasticRobot) -> Self {
        let n = robot.dof();
        let mut t = vec![1.0; 2 * n];
        for (i, p) in robot.joints().iter().enumerate() {
            t[n + i] = p.gear_ratio;
        }
        ElasticData {
            big: Data::new(robot.with_rotors()),
            fixed: Data::new(robot.rotors_fixed()),
            x: vec![0.0; 2 * n],
            v: vec![0.0; 2 * n],
            a: vec![0.0; 2 * n],
            t,
            mass_matrix: DMatrix::zeros(2 * n, 2 * n),
            coriolis: DMatrix::zeros(2 * n, 2 * n),
            gravity: DVector::zeros(2 * n),
            tau: DVector::zeros(2 * n),
            joint_torque: DVector::zeros(n),
        }
    }
}

impl ElasticData {
    /// The buffers of the link robot with the rotors fixed to their parents.
    pub(crate) fn fixed_data(&mut self) -> &mut Data {
        &mut self.fixed
    }
}

/// Fills `d.x = (q, 0)`, `d.v = (q̇, n θ̇)` and `d.a = (q̈, n θ̈)` (empty slices leave a part as is).
fn big_state(d: &mut ElasticData, q: &[Real], qd: &[Real], thetad: &[Real], qdd: &[Real], thetadd: &[Real]) {
    let n = q.len();
    d.x[..n].copy_from_slice(q);
    d.x[n..].fill(0.0);
    if !qd.is_empty() {
        d.v[..n].copy_from_slice(qd);
        for i in 0..n {
            d.v[n + i] = d.t[n + i] * thetad[i];
        }
    }
    if !qdd.is_empty() {
        d.a[..n].copy_from_slice(qdd);
        for i in 0..n {
            d.a[n + i] = d.t[n + i] * thetadd[i];
        }
    }
}

/// `out = T m T` for a `2n × 2n` matrix `m` over `(q, φ)`.
fn congruence(t: &[Real], m: &DMatrix<Real>, out: &mut DMatrix<Real>) {
    for ((r, c), x) in out.iter_mut().enumerate().map(|(k, x)| ((k % t.len(), k / t.len()), x)) {
        *x = t[r] * m[(r, c)] * t[c];
    }
}

fn check(robot: &ElasticRobot, slices: &[(&'static str, &[Real])]) -> Result<(), DimensionError> {
    for (name, s) in slices {
        check_len(name, s.len(), robot.dof())?;
    }
    Ok(())
}

/// The inertia matrix `𝓜(q)` (`2n × 2n`, coordinates `(q, θ)`) for `q` (length `n`).
///
/// # Errors
/// When `q` does not have length `n`.
pub fn mass_matrix<'d>(
    robot: &ElasticRobot,
    model: ElasticModel,
    d: &'d mut ElasticData,
    q: &[Real],
) -> Result<&'d DMatrix<Real>, DimensionError> {
    check(robot, &[("q", q)])?;
    let n = robot.dof();
    match model {
        ElasticModel::Complete => {
            big_state(d, q, &[], &[], &[], &[]);
            let m = crba::mass_matrix(robot.with_rotors(), &mut d.big, &d.x)?;
            congruence(&d.t, m, &mut d.mass_matrix);
        }
        ElasticModel::Spong => {
            let m = crba::mass_matrix(robot.rotors_fixed(), &mut d.fixed, q)?;
            d.mass_matrix.fill(0.0);
            d.mass_matrix.view_mut((0, 0), (n, n)).copy_from(m);
            for i in 0..n {
                d.mass_matrix[(n + i, n + i)] = robot.motor_inertia(i);
            }
        }
    }
    Ok(&d.mass_matrix)
}

/// The Christoffel matrix `𝓢(q, q̇, θ̇)` (`2n × 2n`), with `𝓜̇ = 𝓢 + 𝓢ᵀ` and `𝓢 ẋ` the Coriolis and
/// centrifugal terms; `q`, `q̇`, `θ̇` of length `n`.
///
/// # Errors
/// When a slice does not have length `n`.
pub fn coriolis_matrix<'d>(
    robot: &ElasticRobot,
    model: ElasticModel,
    d: &'d mut ElasticData,
    q: &[Real],
    qd: &[Real],
    thetad: &[Real],
) -> Result<&'d DMatrix<Real>, DimensionError> {
    check(robot, &[("q", q), ("qd", qd), ("thetad", thetad)])?;
    let n = robot.dof();
    match model {
        ElasticModel::Complete => {
            big_state(d, q, qd, thetad, &[], &[]);
            let c = coriolis::coriolis_matrix(robot.with_rotors(), &mut d.big, &d.x, &d.v)?;
            congruence(&d.t, c, &mut d.coriolis);
        }
        ElasticModel::Spong => {
            let c = coriolis::coriolis_matrix(robot.rotors_fixed(), &mut d.fixed, q, qd)?;
            d.coriolis.fill(0.0);
            d.coriolis.view_mut((0, 0), (n, n)).copy_from(c);
        }
    }
    Ok(&d.coriolis)
}

/// The Coriolis and centrifugal terms `𝓢(q, q̇, θ̇) ẋ` (length `2n`, into `d.tau`), by the RNEA with
/// zero accelerations and no gravity (not by multiplying out `𝓢`); slices of length `n`.
///
/// # Errors
/// When a slice does not have length `n`.
pub fn coriolis_vector<'d>(
    robot: &ElasticRobot,
    model: ElasticModel,
    d: &'d mut ElasticData,
    q: &[Real],
    qd: &[Real],
    thetad: &[Real],
) -> Result<&'d DVector<Real>, DimensionError> {
    check(robot, &[("q", q), ("qd", qd), ("thetad", thetad)])?;
    let n = robot.dof();
    match model {
        ElasticModel::Complete => {
            big_state(d, q, qd, thetad, &[], &[]);
            let c = rnea::velocity_product(robot.with_rotors(), &mut d.big, &d.x, &d.v)?;
            for k in 0..2 * n {
                d.tau[k] = d.t[k] * c[k];
            }
        }
        ElasticModel::Spong => {
            let c = rnea::velocity_product(robot.rotors_fixed(), &mut d.fixed, q, qd)?;
            d.tau.rows_mut(0, n).copy_from(c);
            d.tau.rows_mut(n, n).fill(0.0);
        }
    }
    Ok(&d.tau)
}

/// The gravity vector `(g(q), 0)` (length `2n`), rotor masses included; `q` of length `n`.
///
/// # Errors
/// When `q` does not have length `n`.
pub fn gravity<'d>(
    robot: &ElasticRobot,
    d: &'d mut ElasticData,
    q: &[Real],
) -> Result<&'d DVector<Real>, DimensionError> {
    check(robot, &[("q", q)])?;
    let n = robot.dof();
    let g = rnea::gravity(robot.rotors_fixed(), &mut d.fixed, q)?;
    d.gravity.rows_mut(0, n).copy_from(g);
    d.gravity.rows_mut(n, n).fill(0.0);
    Ok(&d.gravity)
}

/// The kinetic energy of links and rotors `T = ½ ẋᵀ 𝓜 ẋ` (J); slices of length `n`.
///
/// # Errors
/// When a slice does not have length `n`.
pub fn kinetic_energy(
    robot: &ElasticRobot,
    model: ElasticModel,
    d: &mut ElasticData,
    q: &[Real],
    qd: &[Real],
    thetad: &[Real],
) -> Result<Real, DimensionError> {
    check(robot, &[("q", q), ("qd", qd), ("thetad", thetad)])?;
    match model {
        ElasticModel::Complete => {
            big_state(d, q, qd, thetad, &[], &[]);
            energy::kinetic_energy(robot.with_rotors(), &mut d.big, &d.x, &d.v)
        }
        ElasticModel::Spong => {
            let links = energy::kinetic_energy(robot.rotors_fixed(), &mut d.fixed, q, qd)?;
            let motors: Real = (0..robot.dof()).map(|i| 0.5 * robot.motor_inertia(i) * thetad[i] * thetad[i]).sum();
            Ok(links + motors)
        }
    }
}

/// The potential energy `U_g(q) + U_e(q, θ)` (J): gravity (rotor masses included, zero at the
/// link robot's reference) plus the springs' `½ (θ − q)ᵀ K (θ − q)`; slices of length `n`.
///
/// # Errors
/// When a slice does not have length `n`.
pub fn potential_energy(
    robot: &ElasticRobot,
    d: &mut ElasticData,
    q: &[Real],
    theta: &[Real],
) -> Result<Real, DimensionError> {
    check(robot, &[("q", q), ("theta", theta)])?;
    Ok(energy::potential_energy(robot.rotors_fixed(), &mut d.fixed, q)? + robot.elastic_energy(q, theta))
}

/// Inverse dynamics `(τ_C, τ) = 𝓜 ẍ + 𝓢 ẋ + (g, 0) + (−τ_J, τ_J)` (length `2n`): the external
/// joint torque on the link side and the motor torque that produce the motion `(q, θ)`, `(q̇, θ̇)`,
/// `(q̈, θ̈)` (each slice of length `n`); `d.joint_torque` receives `τ_J`. Motor friction is not
/// included.
///
/// # Errors
/// When a slice does not have length `n`.
#[allow(clippy::too_many_arguments)]
pub fn inverse_dynamics<'d>(
    robot: &ElasticRobot,
    model: ElasticModel,
    d: &'d mut ElasticData,
    q: &[Real],
    qd: &[Real],
    qdd: &[Real],
    theta: &[Real],
    thetad: &[Real],
    thetadd: &[Real],
) -> Result<&'d DVector<Real>, DimensionError> {
    check(robot, &[("q", q), ("qd", qd), ("qdd", qdd), ("theta", theta), ("thetad", thetad), ("thetadd", thetadd)])?;
    let n = robot.dof();
    match model {
        ElasticModel::Complete => {
            big_state(d, q, qd, thetad, qdd, thetadd);
            let tau = rnea::rnea(robot.with_rotors(), &mut d.big, &d.x, &d.v, &d.a)?;
            for k in 0..2 * n {
                d.tau[k] = d.t[k] * tau[k];
            }
        }
        ElasticModel::Spong => {
            let tau = rnea::rnea(robot.rotors_fixed(), &mut d.fixed, q, qd, qdd)?;
            d.tau.rows_mut(0, n).copy_from(tau);
            for i in 0..n {
                d.tau[n + i] = robot.motor_inertia(i) * thetadd[i];
            }
        }
    }
    robot.joint_torque_into(q, qd, theta, thetad, d.joint_torque.as_mut_slice());
    for i in 0..n {
        d.tau[i] -= d.joint_torque[i];
        d.tau[n + i] += d.joint_torque[i];
    }
    Ok(&d.tau)
}
