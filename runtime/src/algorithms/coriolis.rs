//! The Coriolis matrix `C(q, q̇)` in Christoffel form, so that `Ṁ = C + Cᵀ` holds exactly.
//!
//! Source: Echeandia & Wensing, "Numerical methods to compute the Coriolis matrix and Christoffel
//! symbols for rigid-body systems", J. Comput. Nonlinear Dyn. 16(9), 2021, eq. (16)–(18); the same
//! factorization underlies Pinocchio's `computeCoriolisMatrix`. With world-frame spatial quantities,
//! body Jacobian `J_i` (columns `S_j` of the ancestors `j` of `i`), `J̇_i` (columns `Ṡ_j = v_j × S_j`)
//! and the body-level factor
//!
//! `B_i = ½ [ (v_i ×*) I_i − I_i (v_i ×) + (I_i v_i) ×̄* ]`, where `(f ×̄*) v := v ×* f`,
//!
//! the matrix is `C = Σ_i J_iᵀ (I_i J̇_i + B_i J_i)`. Because `B_i + B_iᵀ = İ_i`, `C + Cᵀ = Ṁ`, and
//! because `B_i v_i = v_i ×* I_i v_i`, `C q̇` equals the RNEA bias with `q̈ = 0` and no gravity.
//! The sum is evaluated recursively with composite `I^c_i = Σ_{k ∈ subtree(i)} I_k` and `B^c_i`:
//! for `a` an ancestor of (or equal to) `d`,
//! `C_da = S_dᵀ (I^c_d Ṡ_a + B^c_d S_a)` and `C_ad = S_aᵀ (I^c_d Ṡ_d + B^c_d S_d)`;
//! entries of bodies on different branches are zero. Cost `O(n·depth)`.

use nalgebra::{DMatrix, Matrix6, Vector6};

use super::{Data, fk, motion_subspace};
use crate::Robot;
use crate::dynamics::{DimensionError, check_len};
use crate::spatial::{Motion, Real, skew};

/// The 6×6 matrix of `v ↦ v ×* f` (the operator `f ×̄*`), which is skew-symmetric.
fn cross_bar_star(f: &Vector6<Real>) -> Matrix6<Real> {
    let n = skew(&nalgebra::Vector3::new(f[0], f[1], f[2]));
    let l = skew(&nalgebra::Vector3::new(f[3], f[4], f[5]));
    let mut x = Matrix6::zeros();
    x.fixed_view_mut::<3, 3>(0, 0).copy_from(&(-n));
    x.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-l));
    x.fixed_view_mut::<3, 3>(3, 0).copy_from(&(-l));
    x
}

/// Christoffel-form Coriolis matrix `C(q, q̇)` (`n × n`) for `q`, `q̇` (each length `n`).
///
/// # Errors
/// When a slice does not have length `n`.
pub fn coriolis_matrix<'d>(
    robot: &Robot,
    data: &'d mut Data,
    q: &[Real],
    qd: &[Real],
) -> Result<&'d DMatrix<Real>, DimensionError> {
    let n = robot.dof();
    check_len("q", q.len(), n)?;
    check_len("qd", qd.len(), n)?;
    fk::forward_kinematics(robot, data, q)?;
    // Outward pass: world-frame axes, velocities, axis rates, body inertias and B factors.
    for (i, &qdi) in qd.iter().enumerate() {
        let x = &data.world_x_body[i];
        let s = x.act_motion(&motion_subspace(robot, i));
        let v = match robot.joints()[i].parent {
            Some(p) => data.v[p],
            None => Motion::zero(),
        } + s.scale(qdi);
        // data.v holds world-frame velocities during this algorithm.
        data.v[i] = v;
        data.s_world[i] = s;
        data.sdot_world[i] = v.cross_motion(&s);
        let inertia = robot.bodies()[i].inertia.transformed(x);
        let im = inertia.matrix();
        let vv = v.to_vector();
        let b = (v.cross_force_matrix() * im - im * v.cross_motion_matrix() + cross_bar_star(&(im * vv))) * 0.5;
        data.ic_world[i] = im;
        data.bc_world[i] = b;
    }
    // Inward pass: composite quantities (plain sums in world coordinates).
    for i in (0..n).rev() {
        if let Some(p) = robot.joints()[i].parent {
            let (ic, bc) = (data.ic_world[i], data.bc_world[i]);
            data.ic_world[p] += ic;
            data.bc_world[p] += bc;
        }
    }
    data.coriolis.fill(0.0);
    for d in 0..n {
        let sd = data.s_world[d].to_vector();
        let icd = &data.ic_world[d];
        let bcd = &data.bc_world[d];
        let fd = icd * data.sdot_world[d].to_vector() + bcd * sd;
        let row = icd.transpose() * sd; // (S_dᵀ I^c_d)ᵀ
        let row_b = bcd.transpose() * sd; // (S_dᵀ B^c_d)ᵀ
        let mut k = Some(d);
        while let Some(a) = k {
            let sa = data.s_world[a].to_vector();
            data.coriolis[(d, a)] = row.dot(&data.sdot_world[a].to_vector()) + row_b.dot(&sa);
            if a != d {
                data.coriolis[(a, d)] = sa.dot(&fd);
            }
            k = robot.joints()[a].parent;
        }
    }
    Ok(&data.coriolis)
}
