//! The solver: blocked Householder QR of the weighted stack, the excitation check, OLS, the
//! per-joint noise and the refined WLS, the covariance and the fit (steps 1–6 of the module docs).

use nalgebra::{DMatrix, DVector, QR, SVD};

use super::stack::Stack;
use super::{Conditioning, Estimate, EstimateError, LeastSquaresOptions, Weighting};
use crate::spatial::Real;

/// The triangular factor of a (row-weighted) stack: `F_w = Q R`, `z = Qᵀ b_w` (first `p` rows).
pub(super) struct Triangular {
    /// `R`, `p × p` upper triangular (zero rows appended when the stack has fewer than `p` rows).
    pub(super) r: DMatrix<Real>,
    /// `Qᵀ b_w`, length `p`.
    pub(super) z: DVector<Real>,
}

/// Householder QR of the stack with the rows of joint `j` divided by `sigma[j]`, block by block:
/// each block of rows is stacked under the current `R` and reduced again (the result is the `R`
/// of the whole stack, up to the signs of its rows).
pub(super) fn triangularize(stack: &Stack<'_>, b: &DVector<Real>, sigma: &[Real]) -> Triangular {
    let p = stack.cols;
    let block = (8 * p).max(256);
    let mut r = DMatrix::<Real>::zeros(0, p);
    let mut z = DVector::<Real>::zeros(0);
    let mut row = vec![0.0; p];
    let mut start = 0;
    while start < stack.rows {
        let end = (start + block).min(stack.rows);
        let top = r.nrows();
        let mut m = DMatrix::<Real>::zeros(top + end - start, p);
        let mut rhs = DVector::<Real>::zeros(top + end - start);
        m.rows_mut(0, top).copy_from(&r);
        rhs.rows_mut(0, top).copy_from(&z);
        for (i, rr) in (start..end).enumerate() {
            let s = 1.0 / sigma[rr % stack.joints];
            stack.row(rr, s, &mut row);
            for c in 0..p {
                m[(top + i, c)] = row[c];
            }
            rhs[top + i] = s * b[rr];
        }
        let qr = QR::new(m);
        qr.q_tr_mul(&mut rhs);
        r = qr.r();
        let k = r.nrows();
        z = rhs.rows(0, k).into_owned();
        start = end;
    }
    if r.nrows() < p {
        let k = r.nrows();
        let mut padded = DMatrix::zeros(p, p);
        padded.rows_mut(0, k).copy_from(&r);
        let mut zp = DVector::zeros(p);
        zp.rows_mut(0, k).copy_from(&z);
        r = padded;
        z = zp;
    }
    Triangular { r, z }
}

/// The column-scaled factor and the condition numbers of a stack.
pub(super) struct Analysis {
    /// `R D⁻¹` with `D` the column norms (a zero column keeps scale 1).
    r_scaled: DMatrix<Real>,
    /// The column norms `D`.
    scale: DVector<Real>,
    pub(super) conditioning: Conditioning,
    /// SVD of `r_scaled` (singular values decreasing, `Vᵀ` computed).
    svd: SVD<Real, nalgebra::Dyn, nalgebra::Dyn>,
}

fn ratio(a: Real, b: Real) -> Real {
    if b > 0.0 { a / b } else { Real::INFINITY }
}

/// SVD with an iteration limit (a stack whose factor overflowed does not converge).
fn svd(m: DMatrix<Real>, compute_v: bool) -> Result<SVD<Real, nalgebra::Dyn, nalgebra::Dyn>, EstimateError> {
    if m.iter().any(|v| !v.is_finite()) {
        return Err(EstimateError::NonFiniteSolution);
    }
    SVD::try_new(m, false, compute_v, Real::EPSILON, SVD_ITERATIONS).ok_or(EstimateError::NonFiniteSolution)
}

/// Iteration limit of [`svd`] (nalgebra's implicit-shift SVD takes a few per singular value).
const SVD_ITERATIONS: usize = 10_000;

pub(super) fn analyse(tri: &Triangular) -> Result<Analysis, EstimateError> {
    let p = tri.r.ncols();
    let scale = DVector::from_fn(p, |c, _| {
        let s = tri.r.column(c).norm();
        if s > 0.0 { s } else { 1.0 }
    });
    let r_scaled = DMatrix::from_fn(p, p, |i, c| tri.r[(i, c)] / scale[c]);
    let raw = svd(tri.r.clone(), false)?.singular_values;
    let svd = svd(r_scaled.clone(), true)?;
    let s = &svd.singular_values;
    let conditioning = Conditioning {
        condition: ratio(raw[0], raw[p - 1]),
        scaled_condition: ratio(s[0], s[p - 1]),
        singular_values: raw,
    };
    Ok(Analysis { r_scaled, scale, conditioning, svd })
}

/// [`EstimateError::NotExcited`] when the scaled condition number exceeds `max_condition`.
fn check_excitation(a: &Analysis, max_condition: Real) -> Result<(), EstimateError> {
    let s = &a.svd.singular_values;
    let p = s.len();
    let limit = s[0] / max_condition;
    if s[0] > 0.0 && s[p - 1] > limit {
        return Ok(());
    }
    // Basis of the (numerical) null space: the right singular vectors of the small values.
    let Some(v_t) = a.svd.v_t.as_ref() else { return Err(EstimateError::NonFiniteSolution) };
    let free: Vec<usize> = (0..p).filter(|&i| s[i] <= limit || s[0] == 0.0).collect();
    let basis = DMatrix::from_fn(free.len(), p, |i, c| v_t[(free[i], c)]);
    let involved: Vec<usize> = (0..p).filter(|&c| (0..free.len()).any(|i| basis[(i, c)].abs() >= INVOLVED)).collect();
    // One column per free combination: the ones closest to the span of the columns before them,
    // i.e. the smallest diagonal entries of the unpivoted factor (Gautier's numeric QR rule).
    let mut order: Vec<usize> = (0..p).collect();
    order.sort_by(|&a_, &b_| a.r_scaled[(a_, a_)].abs().total_cmp(&a.r_scaled[(b_, b_)].abs()).then(b_.cmp(&a_)));
    let mut columns: Vec<usize> = order.into_iter().take(free.len()).collect();
    columns.sort_unstable();
    Err(EstimateError::NotExcited {
        columns,
        involved,
        scaled_condition: a.conditioning.scaled_condition,
        max_condition,
    })
}

/// A column takes part in an undetermined combination when its component in the null-space basis
/// reaches this magnitude.
const INVOLVED: Real = 0.01;

/// `β̂` and `(F_wᵀ F_w)⁻¹` from the factor of a full-rank stack.
fn solve_triangular(tri: &Triangular, a: &Analysis) -> Result<(DVector<Real>, DMatrix<Real>), EstimateError> {
    let p = tri.r.ncols();
    let x_scaled = a.r_scaled.solve_upper_triangular(&tri.z).ok_or(EstimateError::NonFiniteSolution)?;
    let r_inv = a.r_scaled.solve_upper_triangular(&DMatrix::identity(p, p)).ok_or(EstimateError::NonFiniteSolution)?;
    let inner = &r_inv * r_inv.transpose();
    let x = x_scaled.component_div(&a.scale);
    let inverse = DMatrix::from_fn(p, p, |i, c| inner[(i, c)] / (a.scale[i] * a.scale[c]));
    Ok((x, inverse))
}

pub(super) fn solve(
    stack: &Stack<'_>,
    b: &DVector<Real>,
    options: &LeastSquaresOptions,
) -> Result<Estimate, EstimateError> {
    if !(options.max_condition.is_finite() && options.max_condition > 1.0) {
        return Err(EstimateError::InvalidOption { option: "max_condition", problem: "must be finite and above 1" });
    }
    let (n, p) = (stack.joints, stack.cols);
    if let Weighting::Known(sigma) = &options.weighting {
        if sigma.len() != n {
            return Err(EstimateError::Dimension { input: "weighting", what: "joints", expected: n, got: sigma.len() });
        }
        if sigma.iter().any(|s| !(s.is_finite() && *s > 0.0)) {
            return Err(EstimateError::InvalidOption {
                option: "weighting",
                problem: "every known noise standard deviation must be positive and finite",
            });
        }
    }
    let samples = stack.rows / n;
    if samples <= p {
        // Every joint has `samples` rows; the noise estimate needs more than `p` of them.
        return Err(EstimateError::TooFewRows { joint: None, rows: samples, parameters: p });
    }

    // Steps 1–2: excitation check and OLS.
    let ones = vec![1.0; n];
    let tri = triangularize(stack, b, &ones);
    let analysis = analyse(&tri)?;
    check_excitation(&analysis, options.max_condition)?;
    let (ordinary, ols_inverse) = solve_triangular(&tri, &analysis)?;

    // Steps 3–4: per-joint noise from the residuals, WLS; refined for `Weighting::Estimated`.
    let noise = |x: &DVector<Real>| -> Vec<Real> {
        stack.joint_rss(b, x, None).iter().map(|s| (s / (samples - p) as Real).sqrt()).collect()
    };
    let b_max = b.amax();
    let floor = Real::EPSILON * if b_max > 0.0 { b_max } else { 1.0 };
    let weighted = |sigma: &[Real]| -> Result<(Analysis, DVector<Real>, DMatrix<Real>), EstimateError> {
        let tri = triangularize(stack, b, sigma);
        let analysis = analyse(&tri)?;
        check_excitation(&analysis, options.max_condition)?;
        let (x, inverse) = solve_triangular(&tri, &analysis)?;
        Ok((analysis, x, inverse))
    };
    let (weights_std, analysis, x, inverse) = match &options.weighting {
        Weighting::Unweighted => (ones, analysis, ordinary.clone(), ols_inverse),
        Weighting::Known(sigma) => {
            let (analysis, x, inverse) = weighted(sigma)?;
            (sigma.clone(), analysis, x, inverse)
        }
        Weighting::Estimated => {
            let mut sigma: Vec<Real> = noise(&ordinary).iter().map(|s| s.max(floor)).collect();
            let (mut analysis, mut x, mut inverse) = weighted(&sigma)?;
            for _ in 0..options.refinements {
                sigma = noise(&x).iter().map(|s| s.max(floor)).collect();
                (analysis, x, inverse) = weighted(&sigma)?;
            }
            (sigma, analysis, x, inverse)
        }
    };
    let noise_std = noise(&x);

    // Step 5: covariance in the weighted problem.
    let weighted_rss: Real = stack.joint_rss(b, &x, Some(&weights_std)).iter().sum();
    let weighted_residual_variance = weighted_rss / (stack.rows - p) as Real;
    let covariance = inverse * weighted_residual_variance;
    let std = DVector::from_fn(p, |i, _| covariance[(i, i)].max(0.0).sqrt());
    let relative_std = DVector::from_fn(p, |i, _| 100.0 * ratio(std[i], x[i].abs()));

    // Step 6: fit.
    let fit = stack.fit(&stack.joint_rss(b, &x, None));

    if x.iter().chain(covariance.iter()).chain(ordinary.iter()).any(|v| !v.is_finite()) {
        return Err(EstimateError::NonFiniteSolution);
    }
    Ok(Estimate {
        parameters: x,
        std,
        relative_std,
        covariance,
        ordinary,
        noise_std,
        weights_std,
        weighted_residual_variance,
        conditioning: analysis.conditioning,
        fit,
    })
}
