//! Isolation: which link collided, which actuator failed.
//!
//! Collisions (seed 001 "Contact link isolation"; Haddadin et al. T-RO 2017, §V): a contact on
//! body `i` acts through `J_cᵀ F` whose columns vanish for every joint that is not an ancestor of
//! (or equal to) `i`, so it excites only the residual components on the path from the base to `i`.
//! For a chain the colliding link is therefore `max{i : |r_i| > ε_i}`. For a tree, the candidates
//! are the exceeding components none of whose descendants exceed (the deepest on each excited
//! branch); several candidates mean simultaneous contacts on several branches.
//!
//! Actuator faults (De Luca & Mattone 2003, seed 000 "FDI with the momentum residual"): a fault
//! `τ_fault` on motor `j` enters the residual dynamics one-to-one (`ṙ = K(τ_fault − r)` has `e_j`
//! as input direction), so the faulty actuators are exactly the exceeding components.

use nalgebra::{DMatrix, DVector};

use crate::Robot;
use crate::model::closed_loop::ClosedLoopRobot;
use crate::spatial::{Real, Vec3};

/// Bodies (0-based) isolated as colliding: the exceeding components without an exceeding
/// descendant, in increasing index. `exceeded[i]` says whether component `i` is over threshold.
pub fn colliding_bodies(robot: &Robot, exceeded: &[bool]) -> Vec<usize> {
    let n = robot.dof().min(exceeded.len());
    (0..n).filter(|&i| exceeded[i] && !(i + 1..n).any(|d| exceeded[d] && robot.is_ancestor_or_self(i, d))).collect()
}

/// The deepest isolated body (the largest index, for a chain `max{i : |r_i| > ε_i}`), if any.
pub fn colliding_body(robot: &Robot, exceeded: &[bool]) -> Option<usize> {
    colliding_bodies(robot, exceeded).last().copied()
}

/// Faulty actuators: the exceeding components (one-to-one isolation).
pub fn faulty_actuators(exceeded: &[bool]) -> Vec<usize> {
    (0..exceeded.len()).filter(|&i| exceeded[i]).collect()
}

/// Contact isolation on a closed-loop robot (see [`isolate_closed_loop`]).
#[derive(Clone, Debug, PartialEq)]
pub struct LoopIsolation {
    /// The isolated tree body: among the bodies whose wrenches explain the residual, the one whose
    /// wrenches reach the fewest directions of the active joints (the most specific); ties go to
    /// the deepest body.
    pub body: usize,
    /// Every tree body whose wrenches explain the residual (increasing index): a contact anywhere
    /// on them gives a residual of this direction.
    pub candidates: Vec<usize>,
    /// The loops (indices into [`ClosedLoopRobot::loops`]) whose cycle contains `body`; empty for
    /// a body on an open sub-chain.
    pub loops: Vec<usize>,
    /// Relative residual `‖r − A x‖ / ‖r‖` of the best fit on `body`.
    pub fit: Real,
}

/// Which body of a closed-loop robot a residual `r` (length `n_a`, the active joints) points to.
///
/// A wrench `w = [f; m]` on tree body `b` acts on the active joints through `J_a,bᵀ w`, with
/// `J_a,b = J_b G` the body's Jacobian with respect to the active joints (Khalil & Dombre 2002,
/// §10.5: the closed-loop model by virtual work); in a closed loop these columns do not vanish
/// beyond the body's own branch as in a tree ([`colliding_bodies`]), since the passive joints
/// couple the branches. So each body is tested by the range of `J_a,bᵀ`: its candidates are the
/// bodies on which some wrench explains `r` to the relative tolerance `tol`, and the isolated body
/// is the candidate of the smallest range (rank with tolerance 1e-9 relative), the deepest on ties
/// (Haddadin et al., T-RO 2017, §V-B: isolation by the subspace the contact Jacobian spans).
///
/// Returns `None` for a zero residual.
///
/// # Errors
/// A `q` or `r` of the wrong length, or positions at which the loops cannot close (reported by
/// the dynamics).
pub fn isolate_closed_loop<D: crate::Dynamics + ?Sized>(
    robot: &ClosedLoopRobot,
    dynamics: &mut D,
    q: &[Real],
    r: &[Real],
    tol: Real,
) -> Result<Option<LoopIsolation>, crate::dynamics::DimensionError> {
    let n = robot.dof();
    crate::dynamics::check_len("r", r.len(), n)?;
    let rv = DVector::from_column_slice(r);
    let norm = rv.norm();
    if norm == 0.0 || !norm.is_finite() {
        return Ok(None);
    }
    let mut jac = DMatrix::zeros(6, n);
    let mut scored = Vec::new();
    for b in 0..robot.tree().dof() {
        dynamics.point_jacobian(b, &Vec3::zeros(), q, &mut jac)?;
        let a = jac.transpose();
        let svd = a.clone().svd(true, true);
        let smax = svd.singular_values.max();
        let cut = 1e-9 * smax.max(Real::MIN_POSITIVE);
        let rank = svd.singular_values.iter().filter(|&&s| s > cut).count();
        // Projection of r on range(A): U_r U_rᵀ r.
        let fit = match &svd.u {
            Some(u) => {
                let mut proj = DVector::zeros(n);
                for (k, &s) in svd.singular_values.iter().enumerate() {
                    if s > cut {
                        let col = u.column(k);
                        proj += col * col.dot(&rv);
                    }
                }
                (&rv - proj).norm() / norm
            }
            None => 1.0,
        };
        scored.push((b, rank, fit));
    }
    let candidates: Vec<usize> = scored.iter().filter(|s| s.2 <= tol && s.1 > 0).map(|s| s.0).collect();
    let best =
        scored.iter().filter(|s| s.2 <= tol && s.1 > 0).min_by(|x, y| x.1.cmp(&y.1).then(y.0.cmp(&x.0))).copied();
    Ok(best.map(|(body, _, fit)| LoopIsolation { body, candidates, loops: robot.loops_of_body(body), fit }))
}
