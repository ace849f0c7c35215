//! Kinetic and potential energy.
//!
//! Sources: kinetic energy `T = Σ_i ½ v_iᵀ I_i v_i + Σ_i ½ IA_i q̇_i²` with body spatial velocities
//! from the RNEA outward pass (Featherstone, RBDA (2008) §2.13, eq. 2.66) and the rotor inertias
//! reflected on the joints (Khalil & Dombre 2002, ch. 9); potential energy
//! `U = −Σ_i m_i gᵀ p_{c,i}` over the moving bodies (Siciliano et al. 2009, eq. (7.26)), with
//! `p_{c,i}` the world position of body `i`'s centre of mass; links fixed to the root do not move and
//! are excluded (Pinocchio's `computePotentialEnergy` convention).

use super::rnea::{Gravity, forward_pass};
use super::{Data, fk};
use crate::Robot;
use crate::dynamics::{DimensionError, check_len};
use crate::spatial::Real;

/// Kinetic energy `T(q, q̇) = ½ q̇ᵀ M(q) q̇` (J), computed from body velocities.
///
/// # Errors
/// When a slice does not have length `n`.
pub fn kinetic_energy(robot: &Robot, data: &mut Data, q: &[Real], qd: &[Real]) -> Result<Real, DimensionError> {
    let n = robot.dof();
    check_len("q", q.len(), n)?;
    check_len("qd", qd.len(), n)?;
    // q̈ is irrelevant for velocities; reuse q̇ as a dummy of the right length.
    forward_pass(robot, data, q, qd, qd, Gravity::Off);
    let links: Real = robot.bodies().iter().zip(&data.v).map(|(b, v)| 0.5 * v.dot(&b.inertia.mul_motion(v))).sum();
    let rotors: Real = robot.joints().iter().zip(qd).map(|(j, v)| 0.5 * j.drive.rotor_inertia * v * v).sum();
    Ok(links + rotors)
}

/// Potential energy `U(q) = −Σ_i m_i gᵀ p_{c,i}` (J), zero at the world origin.
///
/// # Errors
/// When `q` does not have length `n`.
pub fn potential_energy(robot: &Robot, data: &mut Data, q: &[Real]) -> Result<Real, DimensionError> {
    fk::forward_kinematics(robot, data, q)?;
    let g = robot.gravity();
    Ok(robot
        .bodies()
        .iter()
        .zip(&data.world_x_body)
        .map(|(b, x)| {
            // m · p_c = R h + m t
            let mp = x.rot * b.inertia.h + x.trans * b.inertia.mass;
            -g.dot(&mp)
        })
        .sum())
}
