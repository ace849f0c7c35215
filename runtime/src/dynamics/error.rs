//! The errors of the [`Dynamics`](super::Dynamics) interface's argument checks.

/// An argument of the wrong length (or a body index out of range).
///
/// # When this error occurs
/// A slice, vector or matrix passed to a [`Dynamics`](super::Dynamics) method, an algorithm of
/// [`algorithms`](crate::algorithms) or an observer does not have the robot's size: `n` for
/// joint-space vectors, `n × n` for matrices, `6 × n` for Jacobians; or a body index is not below
/// `n`.
///
/// # How to fix it
/// Size the buffers from [`Dynamics::dof`](super::Dynamics::dof) (or `Robot::dof`); `input` names the
/// argument.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error(
    "argument `{input}` has length {got}, expected {expected} (the robot's number of degrees of freedom or bodies)"
)]
pub struct DimensionError {
    /// The argument.
    pub input: &'static str,
    /// Required length.
    pub expected: usize,
    /// Given length.
    pub got: usize,
}

/// An input with a NaN or infinite entry.
///
/// # When this error occurs
/// A sample holds a non-finite value (a sensor dropout, a diverged estimate, a model evaluated far
/// outside its range). The observers report it as
/// [`ObserverError::NonFinite`](crate::observers::ObserverError::NonFinite) and leave their state as
/// it was.
///
/// # How to fix it
/// Skip the sample or reset the consumer; `input` names the argument and `index` its first
/// offending entry.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("input `{input}` has a non-finite value at index {index}")]
pub struct NonFinite {
    /// The argument.
    pub input: &'static str,
    /// First offending index.
    pub index: usize,
}
