//! The base parameters' expressions as a model file writes them, read back and compared.

use super::apply::close;
use crate::spatial::Real;

/// The inertial parameter names of a robot with `bodies` moving bodies (to read expressions).
pub(super) struct Layout {
    pub(super) bodies: usize,
}

impl Layout {
    fn index_of(&self, name: &str) -> Option<usize> {
        // Inertial names only: XX1..M<bodies>.
        let split = name.find(|c: char| c.is_ascii_digit())?;
        let (letters, digits) = name.split_at(split);
        let number: usize = digits.parse().ok().filter(|&v| v >= 1 && v <= self.bodies)?;
        let c = crate::ident::params::INERTIAL_NAMES.iter().position(|&l| l == letters)?;
        Some(10 * (number - 1) + c)
    }
}

/// Why a base parameter's expression does not read.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub(super) enum ExpressionProblem {
    #[error("is empty")]
    Empty,
    #[error("`{name}` is not an inertial parameter name in \"{text}\"")]
    Name { name: String, text: String },
    #[error("expected + or - before `{token}` in \"{text}\"")]
    Operator { token: String, text: String },
    #[error("ends after `{token}` in \"{text}\"")]
    Ends { token: String, text: String },
    #[error("`{value}` is not a finite number in \"{text}\"")]
    Number { value: String, text: String },
}

/// An expression `NAME [± c*NAME | ± NAME]…` as `(column, coefficient)` terms, as
/// [`BaseParameters::expressions`] writes them.
///
/// [`BaseParameters::expressions`]: crate::ident::base::BaseParameters::expressions
pub(super) fn parse_expression(text: &str, layout: &Layout) -> Result<Vec<(usize, Real)>, ExpressionProblem> {
    let mut tokens = text.split_whitespace();
    let name = |s: &str| {
        layout.index_of(s).ok_or_else(|| ExpressionProblem::Name { name: s.to_string(), text: text.to_string() })
    };
    let first = tokens.next().ok_or(ExpressionProblem::Empty)?;
    let mut terms = vec![(name(first)?, 1.0)];
    while let Some(op) = tokens.next() {
        let sign = match op {
            "+" => 1.0,
            "-" => -1.0,
            _ => return Err(ExpressionProblem::Operator { token: op.to_string(), text: text.to_string() }),
        };
        let term =
            tokens.next().ok_or_else(|| ExpressionProblem::Ends { token: op.to_string(), text: text.to_string() })?;
        let (coefficient, parameter) = match term.split_once('*') {
            Some((c, p)) => {
                let number = || ExpressionProblem::Number { value: c.to_string(), text: text.to_string() };
                let c: Real = c.parse().map_err(|_| number())?;
                if !c.is_finite() {
                    return Err(number());
                }
                (c, p)
            }
            None => (1.0, term),
        };
        terms.push((name(parameter)?, sign * coefficient));
    }
    Ok(terms)
}

/// Whether two expressions have the same terms, coefficients within [`STRUCTURE_TOLERANCE`].
///
/// [`STRUCTURE_TOLERANCE`]: super::STRUCTURE_TOLERANCE
pub(super) fn same_terms(a: &[(usize, Real)], b: &[(usize, Real)]) -> bool {
    let sorted = |v: &[(usize, Real)]| {
        let mut v = v.to_vec();
        v.sort_by_key(|t| t.0);
        v
    };
    let (a, b) = (sorted(a), sorted(b));
    a.len() == b.len() && a.iter().zip(&b).all(|(x, y)| x.0 == y.0 && close(&[x.1], &[y.1]))
}
