//! Step 1 and 4 of the contact chain: damped, rank-truncated pseudo-inverses of (weighted) body
//! Jacobians by the eigen-decomposition of their `6 × 6` or `3 × 3` normal matrices (Nakamura &
//! Hanafusa 1986; Chiaverini 1997), and the normal equations of a body origin's Jacobian.

use nalgebra::{Matrix3, Matrix3x6, Matrix6, SymmetricEigen, Vector3, Vector6};

use super::ContactError;
use crate::observers::ObserverError;
use crate::spatial::{Real, Transform, Vec3, skew};

/// Regularization of the pseudo-inverses (see the [module docs](super), step 1).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Damping {
    /// Moore–Penrose pseudo-inverse with rank truncation only.
    None,
    /// Damped least squares with a constant `λ` (units of the singular values: m for force rows of
    /// `J`, 1 for moment rows).
    Constant(Real),
    /// `λ² = (1 − (σ_min/ε)²) λ_max²` when the smallest retained singular value `σ_min < ε`, else
    /// no damping (Nakamura & Hanafusa 1986; Chiaverini 1997).
    Adaptive {
        /// Singular-value threshold `ε` below which damping starts.
        epsilon: Real,
        /// Damping reached at `σ_min = 0`.
        lambda_max: Real,
    },
}

/// How the pseudo-inverses are computed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InverseConfig {
    /// Regularization.
    pub damping: Damping,
    /// Singular values `σ_k ≤ rank_tolerance · σ_max` are dropped (the numerical rank). The
    /// decomposition of `J W Jᵀ` resolves `σ` to about `1e-8 σ_max`, so keep this above that.
    pub rank_tolerance: Real,
}

impl Default for InverseConfig {
    /// Adaptive damping with `ε = 1e-3`, `λ_max = 1e-2`, rank tolerance `1e-6`.
    ///
    /// The singular values of a body Jacobian are lever arms (m) for the force directions: a few
    /// tenths of a metre when well conditioned. `ε` must stay below the smallest one met in
    /// normal operation, or the damping removes real force components: on YuMi at seed 001's
    /// `q_d` the link-6 Jacobian has `σ_min = 2e-3` (condition 865) and the seed's force lies
    /// along that direction, so `ε = 0.02` would return 0.7 N of a 10 N force.
    fn default() -> Self {
        InverseConfig { damping: Damping::Adaptive { epsilon: 1e-3, lambda_max: 1e-2 }, rank_tolerance: 1e-6 }
    }
}

impl InverseConfig {
    pub(crate) fn check(&self) -> Result<(), ContactError> {
        let ok = |v: Real| v.is_finite() && v >= 0.0;
        if !ok(self.rank_tolerance) {
            return Err(ContactError::Config("rank_tolerance must be finite and ≥ 0"));
        }
        match self.damping {
            Damping::None => Ok(()),
            Damping::Constant(l) if ok(l) => Ok(()),
            Damping::Adaptive { epsilon, lambda_max } if ok(epsilon) && ok(lambda_max) => Ok(()),
            _ => Err(ContactError::Config("damping values must be finite and ≥ 0")),
        }
    }
}

/// What a pseudo-inverse used: the numerical rank and conditioning of the (weighted) Jacobian.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InverseInfo {
    /// Number of singular values kept.
    pub rank: usize,
    /// Largest singular value `σ_max`.
    pub sigma_max: Real,
    /// Smallest kept singular value (0 when the rank is 0).
    pub sigma_min: Real,
    /// Smallest singular value of all (0 for a structurally rank-deficient Jacobian).
    pub sigma_min_all: Real,
    /// Condition number of the kept part, `σ_max / σ_min` (∞ when the rank is 0).
    pub condition: Real,
    /// Damping `λ` applied.
    pub lambda: Real,
}

/// The error for a quantity that overflowed.
pub(super) fn too_large(input: &'static str, index: usize) -> ContactError {
    ContactError::Input(ObserverError::NonFinite { input, index })
}

/// Damping `λ` for the smallest kept singular value `σ_min`.
fn damping_for(cfg: &InverseConfig, sigma_min: Real) -> Real {
    match cfg.damping {
        Damping::None => 0.0,
        Damping::Constant(l) => l,
        Damping::Adaptive { epsilon, lambda_max } => {
            if sigma_min < epsilon && epsilon > 0.0 {
                let x = sigma_min / epsilon;
                lambda_max * (1.0 - x * x).max(0.0).sqrt()
            } else {
                0.0
            }
        }
    }
}

/// Solves `(A + λ² I) x = b` on the range of the symmetric positive semi-definite `A = J W Jᵀ`
/// (its eigenvalues are the squared singular values of `W^{1/2} Jᵀ`), truncating and damping as
/// configured: `x = Σ_{σ_k > tol} v_k (v_kᵀ b) / (σ_k² + λ²)`. A system or a solution that is not
/// finite (values too large) is refused.
macro_rules! damped_solver {
    ($name:ident, $dim:literal, $mat:ty, $vec:ty) => {
        pub(super) fn $name(a: &$mat, b: &$vec, cfg: &InverseConfig) -> Result<($vec, InverseInfo), ContactError> {
            if let Some(index) = a.iter().chain(b.iter()).position(|v| !v.is_finite()) {
                return Err(too_large("normal equations (q, r or the point too large)", index));
            }
            let eig = SymmetricEigen::try_new(*a, Real::EPSILON, 10_000).ok_or(ContactError::Decomposition)?;
            let mut sigma = [0.0; $dim];
            for k in 0..$dim {
                sigma[k] = eig.eigenvalues[k].max(0.0).sqrt();
            }
            let sigma_max = sigma.iter().fold(0.0, |m: Real, &v| m.max(v));
            let sigma_min_all = sigma.iter().fold(Real::INFINITY, |m: Real, &v| m.min(v));
            let tol = cfg.rank_tolerance * sigma_max;
            let kept = |s: Real| s > tol && s > 0.0;
            let rank = sigma.iter().filter(|&&s| kept(s)).count();
            let sigma_min =
                if rank == 0 { 0.0 } else { sigma.iter().filter(|&&s| kept(s)).fold(Real::INFINITY, |m, &v| m.min(v)) };
            let lambda = damping_for(cfg, sigma_min);
            let mut x = <$vec>::zeros();
            for k in 0..$dim {
                if kept(sigma[k]) {
                    let v = eig.eigenvectors.column(k);
                    x += v * (v.dot(b) / (sigma[k] * sigma[k] + lambda * lambda));
                }
            }
            if let Some(index) = x.iter().position(|v| !v.is_finite()) {
                return Err(too_large("pseudo-inverse solution (r too large for the damping)", index));
            }
            let info = InverseInfo {
                rank,
                sigma_max,
                sigma_min,
                sigma_min_all,
                condition: if rank == 0 { Real::INFINITY } else { sigma_max / sigma_min },
                lambda,
            };
            Ok((x, info))
        }
    };
}

damped_solver!(damped_solve6, 6, Matrix6<Real>, Vector6<Real>);
damped_solver!(damped_solve3, 3, Matrix3<Real>, Vector3<Real>);

/// Normal matrix and right-hand side of a body origin's Jacobian, `G = J W Jᵀ` (`6 × 6`) and
/// `h = J W r` (6), plus `rᵀ W r`: everything the point-force fits need, in `O(1)` per point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NormalEquations {
    /// `J W Jᵀ`.
    pub g: Matrix6<Real>,
    /// `J W r`.
    pub h: Vector6<Real>,
    /// `rᵀ W r`.
    pub rwr: Real,
    /// Pose of the body.
    pub world_x_body: Transform,
}

impl NormalEquations {
    /// `T(ρ) = [I₃, −S(ρ)]` maps the origin Jacobian to the linear rows of the Jacobian of the
    /// point at world offset `ρ` from the body origin: `J_c = T(ρ) J_o` (`v_c = v_o + ω × ρ`).
    fn point_map(rho: &Vec3) -> Matrix3x6<Real> {
        let mut t = Matrix3x6::zeros();
        t.fixed_view_mut::<3, 3>(0, 0).copy_from(&Matrix3::identity());
        t.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-skew(rho)));
        t
    }

    /// `(J_c W J_cᵀ, J_c W r)` of the point `point_body` (body frame).
    pub fn point_system(&self, point_body: &Vec3) -> (Matrix3<Real>, Vector3<Real>) {
        let rho = self.world_x_body.rot * point_body;
        let t = Self::point_map(&rho);
        (t * self.g * t.transpose(), t * self.h)
    }

    /// Checks that every value is finite.
    ///
    /// # Errors
    /// [`ContactError::Input`] naming the normal equations when `q` or `r` were so large that
    /// they overflowed.
    pub fn check(&self) -> Result<(), ContactError> {
        let x = &self.world_x_body;
        let values = self.g.iter().chain(self.h.iter()).chain([&self.rwr]).chain(x.rot.iter()).chain(x.trans.iter());
        match values.enumerate().find(|(_, v)| !v.is_finite()) {
            Some((index, _)) => Err(too_large("normal equations (q or r too large)", index)),
            None => Ok(()),
        }
    }

    /// `‖r − J_cᵀ f‖²_W = rᵀWr − 2 fᵀ b + fᵀ A f` for the system `(A, b)` of a point (NaN or `∞`
    /// when it overflows; `0` at least otherwise).
    pub fn cost(&self, a: &Matrix3<Real>, b: &Vector3<Real>, f: &Vector3<Real>) -> Real {
        let c = self.rwr - 2.0 * f.dot(b) + f.dot(&(a * f));
        if c.is_nan() { c } else { c.max(0.0) }
    }
}

/// `G = J W Jᵀ`, `h = J W r`, `rᵀWr` from a `6 × n` Jacobian (columns looped, no allocation).
pub(crate) fn normal_equations_from(
    jac: &nalgebra::DMatrix<Real>,
    w: &[Real],
    r: &[Real],
    world_x_body: Transform,
) -> NormalEquations {
    let mut g = Matrix6::zeros();
    let mut h = Vector6::zeros();
    let mut rwr = 0.0;
    for j in 0..jac.ncols().min(w.len()).min(r.len()) {
        let c: Vector6<Real> = jac.fixed_view::<6, 1>(0, j).into_owned();
        g += c * c.transpose() * w[j];
        h += c * (w[j] * r[j]);
        rwr += w[j] * r[j] * r[j];
    }
    NormalEquations { g, h, rwr, world_x_body }
}

/// Solves the (damped, truncated) `3 × 3` point system; shared with the particle filter.
pub(crate) fn solve3(
    a: &Matrix3<Real>,
    b: &Vector3<Real>,
    cfg: &InverseConfig,
) -> Result<(Vector3<Real>, InverseInfo), ContactError> {
    damped_solve3(a, b, cfg)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pseudo_inverse_of_rank_deficient_system_is_minimum_norm() {
        let a = Matrix3::from_diagonal(&Vector3::new(4.0, 1.0, 0.0));
        let b = Vector3::new(2.0, 1.0, 0.0);
        let cfg = InverseConfig { damping: Damping::None, rank_tolerance: 1e-9 };
        let (x, info) = damped_solve3(&a, &b, &cfg).unwrap();
        assert_eq!(info.rank, 2);
        assert!((x - Vector3::new(0.5, 1.0, 0.0)).norm() < 1e-12);
    }
}
