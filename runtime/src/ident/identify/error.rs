//! Why the pipeline failed: a record's problem, or the estimators' errors with the record they are about.

use super::RecordRole;
use crate::ident::IdentError;
use crate::ident::estimate::EstimateError;
use crate::ident::friction::FrictionError;
use crate::spatial::Real;

/// What is wrong with a record's shape or values.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum RecordProblem {
    /// A row does not have one value per joint, or a list does not have one row per time.
    #[error("{what} has {got} {unit}, expected {expected}")]
    Shape {
        /// Which list (`q`, `q[12]`, …).
        what: String,
        /// What is counted.
        unit: &'static str,
        /// Expected count.
        expected: usize,
        /// Count found.
        got: usize,
    },
    /// A value is NaN or infinite.
    #[error("{what} at sample {sample} is not finite")]
    NonFinite {
        /// Which list.
        what: &'static str,
        /// The sample (0-based).
        sample: usize,
    },
    /// The times do not increase.
    #[error("time does not increase at sample {sample}")]
    Time {
        /// The sample (0-based).
        sample: usize,
    },
    /// Too few samples for the derivative window (after the ends are left out, none remains).
    #[error(
        "{samples} samples, but the derivatives' windows leave out {trimmed} at each end; record a longer log or \
         give a shorter derivative window"
    )]
    TooShort {
        /// Samples in the record.
        samples: usize,
        /// Samples left out at each end.
        trimmed: usize,
    },
}

/// Why [`identify`] failed.
///
/// [`identify`]: super::identify
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum IdentifyError {
    /// The base parameters cannot be computed (a robot without joints, an ambiguous rank).
    #[error(transparent)]
    Ident(#[from] IdentError),
    /// A record has the wrong shape, a non-finite value, decreasing times or too few samples.
    #[error("{role}: {problem}")]
    Record {
        /// The record.
        role: RecordRole,
        /// What is wrong.
        problem: RecordProblem,
    },
    /// An option is out of range.
    #[error("identification option `{option}`: {problem}")]
    InvalidOption {
        /// The option.
        option: &'static str,
        /// What is wrong.
        problem: &'static str,
    },
    /// The two-step method needs a friction record.
    #[error(
        "the two-step method needs a log of constant-velocity runs (friction); give one, or use the one-step method"
    )]
    NoFrictionRecord,
    /// The identification record does not determine the parameters (the stack is rank-deficient
    /// or too badly conditioned).
    ///
    /// Occurs with a trajectory that leaves joints still, moves them too little or too slowly, or
    /// is too short. Record a longer or richer excitation.
    #[error(
        "{role} does not excite the parameters {} (each a combination of {}): the column-scaled condition number \
         of the stacked regressor is {scaled_condition:.3e}, above the limit {max_condition:.1e}; record a longer, \
         richer excitation that moves every joint through its range at varied speeds and accelerations (e.g. a \
         multi-sine or Fourier-series trajectory), or check that every joint moves in the log",
        parameters.join(", "),
        involved.join(", ")
    )]
    NotExcited {
        /// The record.
        role: RecordRole,
        /// One parameter per undetermined combination (base parameter names, `FVj`, `FSj`).
        parameters: Vec<String>,
        /// Every parameter taking part in an undetermined combination.
        involved: Vec<String>,
        /// Condition number of the column-scaled stack.
        scaled_condition: Real,
        /// The limit.
        max_condition: Real,
    },
    /// The least squares failed otherwise (too few samples for the parameters, an overflow).
    #[error("{role}: {source}")]
    Estimate {
        /// The record.
        role: RecordRole,
        /// The estimator's error.
        #[source]
        source: EstimateError,
    },
    /// The friction cannot be identified from the friction record.
    #[error("the friction log: {0}")]
    Friction(#[source] FrictionError),
}

impl IdentifyError {
    /// The record the error is about, if any.
    pub fn role(&self) -> Option<RecordRole> {
        match self {
            IdentifyError::Record { role, .. }
            | IdentifyError::NotExcited { role, .. }
            | IdentifyError::Estimate { role, .. } => Some(*role),
            IdentifyError::Friction(_) => Some(RecordRole::Friction),
            _ => None,
        }
    }
}
