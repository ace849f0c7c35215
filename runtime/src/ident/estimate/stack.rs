//! The checked, sample-major stack the solver reads row by row.

use nalgebra::{DMatrix, DVector};

use super::variants::check_velocities;
use super::{EstimateError, Fit};
use crate::ident::regressor::sign;
use crate::spatial::Real;

/// A checked stack: `w` (`N n × p`), optionally followed by the `2n` friction columns of eq.
/// (15) computed from `qd` on the fly.
pub(super) struct Stack<'a> {
    w: &'a DMatrix<Real>,
    qd: Option<&'a DMatrix<Real>>,
    pub(super) joints: usize,
    pub(super) rows: usize,
    pub(super) cols: usize,
}

impl<'a> Stack<'a> {
    pub(super) fn new(
        w: &'a DMatrix<Real>,
        qd: Option<&'a DMatrix<Real>>,
        joints: usize,
    ) -> Result<Self, EstimateError> {
        if joints == 0 {
            return Err(EstimateError::Empty("no joints"));
        }
        let rows = w.nrows();
        if rows == 0 {
            return Err(EstimateError::Empty("the regressor has no rows"));
        }
        if w.ncols() == 0 && qd.is_none() {
            return Err(EstimateError::Empty("the regressor has no columns (no parameters)"));
        }
        if !rows.is_multiple_of(joints) {
            return Err(EstimateError::RowsNotMultiple { rows, joints });
        }
        for c in 0..w.ncols() {
            if let Some(r) = w.column(c).iter().position(|v| !v.is_finite()) {
                return Err(EstimateError::NonFinite {
                    input: "regressor",
                    sample: r / joints,
                    joint: r % joints,
                    column: Some(c),
                });
            }
        }
        if let Some(qd) = qd {
            check_velocities(qd, rows, joints)?;
        }
        let cols = w.ncols() + if qd.is_some() { 2 * joints } else { 0 };
        Ok(Stack { w, qd, joints, rows, cols })
    }

    pub(super) fn check_torque(&self, input: &'static str, torque: &DVector<Real>) -> Result<(), EstimateError> {
        if torque.len() != self.rows {
            return Err(EstimateError::Dimension { input, what: "entries", expected: self.rows, got: torque.len() });
        }
        if let Some(r) = torque.iter().position(|v| !v.is_finite()) {
            return Err(EstimateError::NonFinite {
                input,
                sample: r / self.joints,
                joint: r % self.joints,
                column: None,
            });
        }
        Ok(())
    }

    /// Row `r` of the stack into `out` (length `cols`), multiplied by `scale`.
    pub(super) fn row(&self, r: usize, scale: Real, out: &mut [Real]) {
        let p = self.w.ncols();
        for c in 0..p {
            out[c] = scale * self.w[(r, c)];
        }
        if let Some(qd) = self.qd {
            let (n, k, j) = (self.joints, r / self.joints, r % self.joints);
            out[p..].fill(0.0);
            out[p + j] = scale * qd[(k, j)];
            out[p + n + j] = scale * sign(qd[(k, j)]);
        }
    }

    /// Per-joint residual sums of squares of `b − F x`, the rows of joint `j` divided by
    /// `sigma[j]` when `sigma` is given.
    pub(super) fn joint_rss(&self, b: &DVector<Real>, x: &DVector<Real>, sigma: Option<&[Real]>) -> Vec<Real> {
        let mut rss = vec![0.0; self.joints];
        let mut row = vec![0.0; self.cols];
        for r in 0..self.rows {
            self.row(r, 1.0, &mut row);
            let j = r % self.joints;
            let predicted: Real = row.iter().zip(x.iter()).map(|(a, b)| a * b).sum();
            let e = (b[r] - predicted) / sigma.map_or(1.0, |s| s[j]);
            rss[j] += e * e;
        }
        rss
    }

    pub(super) fn fit(&self, rss: &[Real]) -> Fit {
        let samples = self.rows / self.joints;
        let mse: Vec<Real> = rss.iter().map(|s| s / samples as Real).collect();
        Fit { rms: mse.iter().map(|m| m.sqrt()).collect(), mse, samples }
    }
}
