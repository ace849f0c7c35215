//! The weighted least-squares entry points on a plain stack: the estimate, the condition numbers, the fit.

use nalgebra::{DMatrix, DVector};

use super::solver::{analyse, solve, triangularize};
use super::stack::Stack;
use super::{Conditioning, Estimate, EstimateError, Fit, LeastSquaresOptions};
use crate::spatial::Real;

/// Weighted least-squares estimate of `β` in `b = F β` (seed 002, eq. (18); the steps are in the
/// [module docs](super)).
///
/// Arguments: `regressor` `F`, `N n × p`, sample-major (row `k n + j` is joint `j` at sample
/// `k`); `torque` `b`, length `N n`; `joints` `n`; `options`.
///
/// # Errors
/// [`EstimateError::Empty`], [`EstimateError::RowsNotMultiple`], [`EstimateError::Dimension`],
/// [`EstimateError::NonFinite`] (naming the sample, joint and column),
/// [`EstimateError::InvalidOption`], [`EstimateError::TooFewRows`] when a joint has no more
/// samples than there are parameters, [`EstimateError::NotExcited`] naming the columns the data
/// leave undetermined, [`EstimateError::NonFiniteSolution`].
pub fn least_squares(
    regressor: &DMatrix<Real>,
    torque: &DVector<Real>,
    joints: usize,
    options: &LeastSquaresOptions,
) -> Result<Estimate, EstimateError> {
    let stack = Stack::new(regressor, None, joints)?;
    stack.check_torque("torque", torque)?;
    solve(&stack, torque, options)
}

/// Condition numbers of a stacked regressor (unweighted), e.g. to compare excitation
/// trajectories.
///
/// Arguments: `regressor`, `N n × p`, sample-major; `joints` `n`.
///
/// # Errors
/// As [`least_squares`] for the shape and values ([`EstimateError::NonFiniteSolution`] if the
/// factor overflows); a rank-deficient stack is not an error here (its condition numbers are ∞).
pub fn conditioning(regressor: &DMatrix<Real>, joints: usize) -> Result<Conditioning, EstimateError> {
    let stack = Stack::new(regressor, None, joints)?;
    let zeros = DVector::zeros(stack.rows);
    let tri = triangularize(&stack, &zeros, &vec![1.0; joints]);
    Ok(analyse(&tri)?.conditioning)
}

/// Fit of `F β` to measured torques `b` per joint (e.g. on a validation log, as the seed's Table
/// I uses another trajectory than the identification's).
///
/// Arguments: `regressor` `F`, `N n × p`, sample-major; `torque` `b`, length `N n`; `joints` `n`;
/// `parameters` `β`, length `p`.
///
/// # Errors
/// As [`least_squares`] for the shapes and values; [`EstimateError::Dimension`] for `parameters`.
pub fn fit(
    regressor: &DMatrix<Real>,
    torque: &DVector<Real>,
    joints: usize,
    parameters: &DVector<Real>,
) -> Result<Fit, EstimateError> {
    let stack = Stack::new(regressor, None, joints)?;
    stack.check_torque("torque", torque)?;
    if parameters.len() != stack.cols {
        return Err(EstimateError::Dimension {
            input: "parameters",
            what: "entries",
            expected: stack.cols,
            got: parameters.len(),
        });
    }
    if let Some(c) = parameters.iter().position(|v| !v.is_finite()) {
        return Err(EstimateError::NonFinite { input: "parameters", sample: 0, joint: 0, column: Some(c) });
    }
    let rss = stack.joint_rss(torque, parameters, None);
    Ok(stack.fit(&rss))
}
