//! Step 2 of the contact particle filter: the force that best explains the residual at a particle,
//! `argmin ‖r − J_cᵀ f‖²_W` free (seed 003 eq. (17)), pushing (`f · n ≤ 0`), or in a polyhedral
//! friction cone (Manuelli & Tedrake 2016, eq. (9)).

use nalgebra::{Matrix2, Matrix3, Vector2, Vector3};

use super::{CpfConfig, ForceConstraint, MAX_CONE_EDGES};
use crate::observers::contact::{ContactError, NormalEquations, solve3};
use crate::spatial::{Real, Vec3};

/// An orthonormal pair spanning the plane orthogonal to the unit vector `n`.
fn tangents(n: &Vec3) -> (Vec3, Vec3) {
    let a = if n.x.abs() < 0.9 { Vec3::x() } else { Vec3::y() };
    let t1 = (a - n * n.dot(&a)).try_normalize(1e-12).unwrap_or_else(Vec3::z);
    (t1, n.cross(&t1))
}

/// Force at `point` (body frame, outward normal `normal_body`) minimizing `‖r − J_cᵀ f‖²_W` under
/// the configured constraint, and its cost.
pub(super) fn fit(
    ne: &NormalEquations,
    point: &Vec3,
    normal_body: &Vec3,
    cfg: &CpfConfig,
) -> Result<(Vec3, Real), ContactError> {
    let (a, b) = ne.point_system(point);
    let n = ne.world_x_body.rot * normal_body;
    let (free, _) = solve3(&a, &b, &cfg.inverse)?;
    let f = match cfg.constraint {
        ForceConstraint::Free => free,
        _ if n.norm_squared() < 0.5 => free,
        ForceConstraint::Push => {
            if free.dot(&n) <= 0.0 {
                free
            } else {
                // Active constraint n·f = 0: minimize over the tangent plane, f = T y.
                let (t1, t2) = tangents(&n);
                let at1 = a * t1;
                let at2 = a * t2;
                let mut m = Matrix2::new(t1.dot(&at1), t1.dot(&at2), t2.dot(&at1), t2.dot(&at2));
                let ridge = 1e-12 * (m[(0, 0)] + m[(1, 1)]).max(Real::MIN_POSITIVE);
                m[(0, 0)] += ridge;
                m[(1, 1)] += ridge;
                let rhs = Vector2::new(t1.dot(&b), t2.dot(&b));
                match m.try_inverse() {
                    Some(mi) => {
                        let y = mi * rhs;
                        t1 * y[0] + t2 * y[1]
                    }
                    None => Vec3::zeros(),
                }
            }
        }
        ForceConstraint::FrictionCone { mu, edges } => cone_fit(&a, &b, &n, mu, edges.min(MAX_CONE_EDGES)),
    };
    Ok((f, ne.cost(&a, &b, &f)))
}

/// Non-negative least squares over the generators `d_k = −n + μ (cos θ_k t₁ + sin θ_k t₂)`:
/// minimize `αᵀ H α − 2 cᵀ α`, `α ≥ 0`, with `H = Dᵀ A D`, `c = Dᵀ b`, by projected Gauss–Seidel
/// (converges for this convex problem; 200 sweeps, stopped early once no coefficient moves).
fn cone_fit(a: &Matrix3<Real>, b: &Vector3<Real>, n: &Vec3, mu: Real, edges: usize) -> Vec3 {
    let (t1, t2) = tangents(n);
    let mut d = [Vec3::zeros(); MAX_CONE_EDGES];
    for (k, dk) in d.iter_mut().enumerate().take(edges) {
        let th = 2.0 * std::f64::consts::PI * k as Real / edges as Real;
        *dk = -n + (t1 * th.cos() + t2 * th.sin()) * mu;
    }
    let mut h = [[0.0; MAX_CONE_EDGES]; MAX_CONE_EDGES];
    let mut c = [0.0; MAX_CONE_EDGES];
    let mut trace = 0.0;
    for i in 0..edges {
        let adi = a * d[i];
        c[i] = d[i].dot(b);
        for j in 0..edges {
            h[j][i] = d[j].dot(&adi);
        }
        trace += h[i][i];
    }
    let ridge = 1e-12 * trace.max(Real::MIN_POSITIVE);
    let mut alpha = [0.0; MAX_CONE_EDGES];
    for _ in 0..200 {
        let mut moved: Real = 0.0;
        for i in 0..edges {
            let hii = h[i][i] + ridge;
            let grad = c[i] - (0..edges).map(|j| h[i][j] * alpha[j]).sum::<Real>();
            let new = (alpha[i] + grad / hii).max(0.0);
            moved = moved.max((new - alpha[i]).abs() * hii.sqrt());
            alpha[i] = new;
        }
        if moved < 1e-12 {
            break;
        }
    }
    (0..edges).fold(Vec3::zeros(), |f, k| f + d[k] * alpha[k])
}
