//! Theorem 1 of Cristofaro & De Luca (2023), as stated in seed 000: the minimum observer gain
//! `k₀ ≥ (c₀ v_max + η) / λ_min(M)` from model bounds estimated on sampled configurations.

use nalgebra::DMatrix;

use crate::Robot;
use crate::dynamics::{Dynamics, check_finite, check_len};
use crate::observers::ObserverError;
use crate::rng::SplitMix64;
use crate::sample_models::random_state;
use crate::spatial::Real;

/// Workspace bounds of the model entering Theorem 1, estimated from sampled configurations.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ModelBounds {
    /// Smallest eigenvalue of `M(q)` seen (kg·m²).
    pub lambda_min: Real,
    /// Largest eigenvalue of `M(q)` seen (kg·m²).
    pub lambda_max: Real,
    /// Largest `c₀(q)` seen, an upper bound at each sampled `q` of
    /// `sup ‖S(q, x) y‖ / (‖x‖ ‖y‖)`: `c₀(q) = (Σ_k ‖S(q, e_k)‖₂²)^{1/2}` (since
    /// `‖S(q, x) y‖ = ‖Σ_k x_k S(q, e_k) y‖ ≤ ‖x‖ (Σ_k ‖S(q, e_k)‖₂²)^{1/2} ‖y‖`), kg·m².
    pub c0: Real,
    /// Number of configurations sampled.
    pub samples: usize,
}

impl ModelBounds {
    /// Samples `samples` configurations of `robot` with [`random_state`] (positions within the
    /// joint limits, ±π without limits) from the generator seeded with `seed`, evaluating `M` and
    /// `S` on `dynamics` (which must model `robot`). Allocates (not for a control loop).
    ///
    /// # Errors
    /// `samples == 0`, a robot without joints, a dimension mismatch between `robot` and
    /// `dynamics`, or a non-finite model value.
    pub fn sample<D: Dynamics + ?Sized>(
        dynamics: &mut D,
        robot: &Robot,
        samples: usize,
        seed: u64,
    ) -> Result<Self, ObserverError> {
        let n = dynamics.dof();
        check_len("robot dof", robot.dof(), n)?;
        if samples == 0 {
            return Err(ObserverError::NonFinite { input: "samples (must be ≥ 1)", index: 0 });
        }
        if n == 0 {
            return Err(ObserverError::NonFinite { input: "robot dof (must be ≥ 1)", index: 0 });
        }
        let mut rng = SplitMix64::new(seed);
        let mut m = DMatrix::zeros(n, n);
        let mut s = DMatrix::zeros(n, n);
        let mut e = vec![0.0; n];
        let mut b = ModelBounds { lambda_min: Real::INFINITY, lambda_max: 0.0, c0: 0.0, samples };
        for _ in 0..samples {
            let (q, _, _) = random_state(robot, &mut rng);
            dynamics.mass_matrix(&q, &mut m)?;
            check_finite("model M", m.as_slice())?;
            let eig = m.clone().symmetric_eigenvalues();
            b.lambda_min = b.lambda_min.min(eig.min());
            b.lambda_max = b.lambda_max.max(eig.max());
            let mut sum = 0.0;
            for k in 0..n {
                e.fill(0.0);
                e[k] = 1.0;
                dynamics.coriolis_matrix(&q, &e, &mut s)?;
                check_finite("model S", s.as_slice())?;
                let sigma = s.clone().singular_values().max();
                sum += sigma * sigma;
            }
            b.c0 = b.c0.max(sum.sqrt());
        }
        Ok(b)
    }

    /// Radius of initial errors guaranteed to converge under Theorem 1's gain with margin `η`:
    /// `√(λ_min / λ_max) · η / c₀` (rad/s; our reading of `E(η)`, see the [module docs](super));
    /// `∞` when `c₀ = 0` (no Coriolis coupling: every initial error converges), NaN for an `η`
    /// that is not a positive number.
    pub fn attraction_radius(&self, eta: Real) -> Real {
        (self.lambda_min / self.lambda_max).sqrt() * eta / self.c0
    }
}

/// Theorem 1's minimum gain `k₀ = (c₀ v_max + η) / λ_min` (1/s), for the velocity bound
/// `‖q̇‖ ≤ v_max` (rad/s) and the margin `η > 0` (kg·m²/s).
///
/// # Errors
/// `v_max < 0`, `η ≤ 0`, `λ_min ≤ 0`, `c₀ < 0`, a non-finite argument, or a gain that overflows.
pub fn theorem1_gain(bounds: &ModelBounds, v_max: Real, eta: Real) -> Result<Real, ObserverError> {
    let bad = |input| Err(ObserverError::NonFinite { input, index: 0 });
    if !(v_max.is_finite() && v_max >= 0.0) {
        return bad("v_max (must be ≥ 0)");
    }
    if !(eta.is_finite() && eta > 0.0) {
        return bad("eta (must be > 0)");
    }
    if !(bounds.lambda_min.is_finite() && bounds.lambda_min > 0.0) {
        return bad("lambda_min (must be > 0)");
    }
    if !(bounds.c0.is_finite() && bounds.c0 >= 0.0) {
        return bad("c0 (must be ≥ 0)");
    }
    let k = (bounds.c0 * v_max + eta) / bounds.lambda_min;
    if !k.is_finite() {
        return bad("v_max (the gain overflows)");
    }
    Ok(k)
}
