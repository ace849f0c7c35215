//! Argument checks of the dynamics interface: lengths, matrix shapes, body indices and finiteness.
//!
//! The numeric algorithms, [`RuntimeDynamics`](super::RuntimeDynamics), the generated crates and the
//! observers all check their arguments with these functions, so a mismatch is reported the same way
//! wherever it happens.

use nalgebra::{DMatrix, DVector};

use super::error::{DimensionError, NonFinite};
use crate::spatial::Real;

/// Checks that the argument `input` has length `got == expected`.
///
/// # Errors
/// A [`DimensionError`] naming `input` when the lengths differ.
#[inline]
pub fn check_len(input: &'static str, got: usize, expected: usize) -> Result<(), DimensionError> {
    if got == expected { Ok(()) } else { Err(DimensionError { input, expected, got }) }
}

/// Checks that `body < n`.
///
/// # Errors
/// A [`DimensionError`] for the input `body` otherwise.
#[inline]
pub fn check_body(body: usize, n: usize) -> Result<(), DimensionError> {
    if body < n { Ok(()) } else { Err(DimensionError { input: "body", expected: n, got: body }) }
}

/// Checks that a matrix argument is `rows × cols`.
///
/// # Errors
/// A [`DimensionError`] naming `input` for the first dimension that differs.
#[inline]
pub fn check_matrix(input: &'static str, m: &DMatrix<Real>, rows: usize, cols: usize) -> Result<(), DimensionError> {
    check_len(input, m.nrows(), rows)?;
    check_len(input, m.ncols(), cols)
}

/// Checks that a vector argument has length `n`.
///
/// # Errors
/// A [`DimensionError`] naming `input` otherwise.
#[inline]
pub fn check_vector(input: &'static str, v: &DVector<Real>, n: usize) -> Result<(), DimensionError> {
    check_len(input, v.len(), n)
}

/// Checks that every entry of the argument `input` is finite.
///
/// # Errors
/// A [`NonFinite`] with the first NaN or infinite entry.
#[inline]
pub fn check_finite(input: &'static str, x: &[Real]) -> Result<(), NonFinite> {
    match x.iter().position(|v| !v.is_finite()) {
        Some(index) => Err(NonFinite { input, index }),
        None => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn checks_name_the_argument() {
        assert_eq!(check_len("q", 3, 3), Ok(()));
        assert_eq!(check_len("q", 2, 3), Err(DimensionError { input: "q", expected: 3, got: 2 }));
        assert_eq!(check_body(3, 3), Err(DimensionError { input: "body", expected: 3, got: 3 }));
        assert_eq!(check_matrix("m", &DMatrix::zeros(2, 3), 2, 2).unwrap_err().got, 3);
        assert_eq!(check_vector("g", &DVector::zeros(2), 2), Ok(()));
        assert_eq!(check_finite("qd", &[0.0, Real::NAN]), Err(NonFinite { input: "qd", index: 1 }));
        assert_eq!(check_finite("qd", &[0.0, 1.0]), Ok(()));
    }
}
