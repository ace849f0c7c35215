use nalgebra::{DMatrix, DVector};

use super::friction_regressor;
use super::solver::triangularize;
use super::stack::Stack;
use crate::spatial::Real;

#[test]
fn blocked_factor_matches_one_qr() {
    // More rows than one block, so the blocks are merged.
    let (samples, n, p) = (400, 2, 5);
    let w = DMatrix::from_fn(samples * n, p, |r, c| ((r * 13 + c * 7) as Real * 0.173).sin() + 0.1 * c as Real);
    let b = DVector::from_fn(samples * n, |r, _| (r as Real * 0.05).cos());
    let stack = Stack::new(&w, None, n).unwrap();
    let tri = triangularize(&stack, &b, &[1.0, 1.0]);
    // RᵀR = WᵀW and Rᵀz = Wᵀb determine the factor up to row signs.
    let gram = w.transpose() * &w;
    assert!((tri.r.transpose() * &tri.r - &gram).amax() < 1e-9 * gram.amax());
    let wb = w.transpose() * &b;
    assert!((tri.r.transpose() * &tri.z - &wb).amax() < 1e-9 * wb.amax());
    for i in 0..p {
        for c in 0..i {
            assert_eq!(tri.r[(i, c)], 0.0);
        }
    }
}

#[test]
fn friction_columns_are_appended_on_the_fly() {
    let qd = DMatrix::from_row_slice(2, 2, &[0.5, -1.0, 0.0, 2.0]);
    let w = DMatrix::from_element(4, 1, 3.0);
    let stack = Stack::new(&w, Some(&qd), 2).unwrap();
    let full = friction_regressor(&qd);
    let mut row = vec![0.0; 5];
    for r in 0..4 {
        stack.row(r, 2.0, &mut row);
        assert_eq!(row[0], 6.0);
        for c in 0..4 {
            assert_eq!(row[1 + c], 2.0 * full[(r, c)]);
        }
    }
    assert_eq!(full[(2, 2)], 0.0, "sgn(0) = 0");
}
