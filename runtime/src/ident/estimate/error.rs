//! Why an estimate could not be made.

use crate::spatial::Real;

/// Why an estimate could not be made.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum EstimateError {
    /// An input has the wrong length.
    ///
    /// Occurs for a torque vector whose length is not the regressor's number of rows, a velocity
    /// matrix that does not have one row per sample and one column per joint, or a friction or
    /// noise list that does not have one entry per joint.
    #[error("`{input}` has {got} {what}, expected {expected}")]
    Dimension {
        /// The input.
        input: &'static str,
        /// What is counted.
        what: &'static str,
        /// Expected count.
        expected: usize,
        /// Given count.
        got: usize,
    },
    /// No rows, no columns or no joints.
    #[error("the stack is empty: {0}")]
    Empty(&'static str),
    /// The number of rows is not a multiple of the number of joints (rows are sample-major).
    #[error("the stack has {rows} rows, not a multiple of its {joints} joints (one row per joint and sample)")]
    RowsNotMultiple {
        /// Rows of the stack.
        rows: usize,
        /// Number of joints.
        joints: usize,
    },
    /// A value is NaN or infinite.
    #[error(
        "`{input}` is not finite at sample {sample}, joint {joint}{}",
        column.map(|c| format!(", column {c}")).unwrap_or_default()
    )]
    NonFinite {
        /// The input.
        input: &'static str,
        /// Sample index (row / n).
        sample: usize,
        /// Joint index (row mod n).
        joint: usize,
        /// Column, for a matrix.
        column: Option<usize>,
    },
    /// An option is out of range.
    #[error("least-squares option `{option}`: {problem}")]
    InvalidOption {
        /// The option.
        option: &'static str,
        /// What is wrong.
        problem: &'static str,
    },
    /// Too few rows for the number of parameters (no residual left to estimate the noise).
    #[error(
        "{} {rows} rows for {parameters} parameters; record a longer log (more samples than parameters)",
        joint.map(|j| format!("joint {j} has")).unwrap_or_else(|| "each joint has".to_string())
    )]
    TooFewRows {
        /// The joint, or `None` when every joint has too few (all have one row per sample).
        joint: Option<usize>,
        /// Rows available.
        rows: usize,
        /// Parameters (columns).
        parameters: usize,
    },
    /// The stack is rank-deficient or too badly conditioned: the data do not determine the
    /// parameters of `columns` (0-based column indices).
    ///
    /// Occurs when the trajectory does not excite those parameters (a zero column, or columns that
    /// are linear combinations of others, e.g. a regressor of standard rather than base
    /// parameters); use the base parameters, or an exciting trajectory.
    #[error(
        "the data do not excite the parameters of columns {columns:?} (each a combination of the columns {involved:?}); \
         the column-scaled condition number is {scaled_condition:.3e} (limit {max_condition:.1e}): use base parameters \
         or a trajectory that excites them"
    )]
    NotExcited {
        /// One column per undetermined combination (removing them leaves a full-rank stack).
        columns: Vec<usize>,
        /// Every column taking part in an undetermined combination.
        involved: Vec<usize>,
        /// Condition number of the column-scaled stack.
        scaled_condition: Real,
        /// The limit ([`LeastSquaresOptions::max_condition`]).
        ///
        /// [`LeastSquaresOptions::max_condition`]: super::LeastSquaresOptions::max_condition
        max_condition: Real,
    },
    /// The solution or its covariance overflowed.
    #[error("the least-squares solution is not finite; check the units and magnitudes of the regressor and torques")]
    NonFiniteSolution,
}
