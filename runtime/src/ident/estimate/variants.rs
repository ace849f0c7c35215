//! The friction regressor of eq. (15), the friction-corrected torques of eq. (16), and the seed's
//! two variants: sequential (two-step) and combined (one-step).

use nalgebra::{DMatrix, DVector};

use super::solver::solve;
use super::stack::Stack;
use super::{EstimateError, Identification, LeastSquaresOptions, Method};
use crate::ident::friction::FrictionParameters;
use crate::ident::regressor::sign;
use crate::spatial::Real;

/// The stacked friction regressor of eq. (15): row `k n + j` holds `q̇_j(t_k)` in column `j` and
/// `sgn q̇_j(t_k)` in column `n + j` (`sgn 0 = 0`).
///
/// Arguments: `qd`, `N × n` (one row per sample). Returns `N n × 2n`.
pub fn friction_regressor(qd: &DMatrix<Real>) -> DMatrix<Real> {
    let (samples, n) = qd.shape();
    let mut out = DMatrix::zeros(samples * n, 2 * n);
    for k in 0..samples {
        for j in 0..n {
            out[(k * n + j, j)] = qd[(k, j)];
            out[(k * n + j, n + j)] = sign(qd[(k, j)]);
        }
    }
    out
}

/// The friction-corrected torques of eq. (16), `τ_m,f = τ_m − Φ_f(q̇) (d_v, μ_c)`.
///
/// Arguments: `torque` `τ_m`, length `N n`, sample-major; `qd`, `N × n`; `friction`, length `n`.
///
/// # Errors
/// [`EstimateError::Dimension`] for mismatched lengths; [`EstimateError::NonFinite`] for a
/// non-finite torque, velocity or friction parameter.
pub fn friction_corrected_torque(
    torque: &DVector<Real>,
    qd: &DMatrix<Real>,
    friction: &[FrictionParameters],
) -> Result<DVector<Real>, EstimateError> {
    let (samples, n) = qd.shape();
    check_velocities(qd, torque.len(), n)?;
    check_friction(friction, n)?;
    if let Some(r) = torque.iter().position(|v| !v.is_finite()) {
        return Err(EstimateError::NonFinite { input: "torque", sample: r / n, joint: r % n, column: None });
    }
    let mut out = torque.clone();
    for k in 0..samples {
        for j in 0..n {
            out[k * n + j] -= friction[j].torque(qd[(k, j)]);
        }
    }
    Ok(out)
}

/// The seed's sequential identification: friction known from step 1 ([`super::friction`]),
/// subtracted from the torques (eq. (16)), then the base parameters by [`least_squares`] on eq.
/// (17) `τ_m,f = Φ_b β_b`.
///
/// Arguments: `regressor` `Φ_b` stacked, `N n × p`, sample-major; `torque` `τ_m`, length `N n`;
/// `qd` the velocities at the samples, `N × n`; `friction` per joint, length `n`; `options`.
/// The fit in the result is that of the whole model `Φ_b β̂_b + Φ_f (d_v, μ_c)` to `τ_m`.
///
/// # Errors
/// As [`least_squares`] and [`friction_corrected_torque`].
///
/// [`super::friction`]: crate::ident::friction
/// [`least_squares`]: super::least_squares
pub fn identify_two_step(
    regressor: &DMatrix<Real>,
    torque: &DVector<Real>,
    qd: &DMatrix<Real>,
    friction: &[FrictionParameters],
    options: &LeastSquaresOptions,
) -> Result<Identification, EstimateError> {
    let stack = Stack::new(regressor, None, qd.ncols())?;
    stack.check_torque("torque", torque)?;
    let corrected = friction_corrected_torque(torque, qd, friction)?;
    let estimate = solve(&stack, &corrected, options)?;
    Ok(Identification { method: Method::TwoStep, estimate, base_parameters: stack.cols, friction: friction.to_vec() })
}

/// The seed's combined identification (`β̂_I`): the columns of eq. (15) appended to `Φ_b`
/// (eq. (14)) and `(β_b, d_v, μ_c)` estimated together by [`least_squares`].
///
/// Arguments: `regressor` `Φ_b` stacked, `N n × p`, sample-major; `torque` `τ_m`, length `N n`;
/// `qd` the velocities at the samples, `N × n`; `options`. The estimate has `p + 2n` entries; the
/// friction is also returned per joint with its standard deviations.
///
/// # Errors
/// As [`least_squares`]; the columns of [`EstimateError::NotExcited`] count the friction columns
/// after the `p` base ones (`p + j` for `d_v` of joint `j`, `p + n + j` for `μ_c`).
///
/// [`least_squares`]: super::least_squares
pub fn identify_one_step(
    regressor: &DMatrix<Real>,
    torque: &DVector<Real>,
    qd: &DMatrix<Real>,
    options: &LeastSquaresOptions,
) -> Result<Identification, EstimateError> {
    let n = qd.ncols();
    let stack = Stack::new(regressor, Some(qd), n)?;
    stack.check_torque("torque", torque)?;
    let estimate = solve(&stack, torque, options)?;
    let p = regressor.ncols();
    let friction = (0..n)
        .map(|j| FrictionParameters {
            viscous: estimate.parameters[p + j],
            coulomb: estimate.parameters[p + n + j],
            viscous_std: estimate.std[p + j],
            coulomb_std: estimate.std[p + n + j],
        })
        .collect();
    Ok(Identification { method: Method::OneStep, estimate, base_parameters: p, friction })
}

pub(super) fn check_velocities(qd: &DMatrix<Real>, rows: usize, n: usize) -> Result<(), EstimateError> {
    if n == 0 {
        return Err(EstimateError::Empty("the velocities have no joints"));
    }
    if qd.nrows() * n != rows {
        return Err(EstimateError::Dimension {
            input: "qd",
            what: "rows (samples)",
            expected: rows / n,
            got: qd.nrows(),
        });
    }
    for j in 0..n {
        if let Some(k) = qd.column(j).iter().position(|v| !v.is_finite()) {
            return Err(EstimateError::NonFinite { input: "qd", sample: k, joint: j, column: None });
        }
    }
    Ok(())
}

fn check_friction(friction: &[FrictionParameters], n: usize) -> Result<(), EstimateError> {
    if friction.len() != n {
        return Err(EstimateError::Dimension { input: "friction", what: "joints", expected: n, got: friction.len() });
    }
    if let Some(j) = friction.iter().position(|f| !(f.viscous.is_finite() && f.coulomb.is_finite())) {
        return Err(EstimateError::NonFinite { input: "friction", sample: 0, joint: j, column: None });
    }
    Ok(())
}
