use super::half_width;
use super::pipeline::friction_converged;
use crate::ident::friction::FrictionParameters;
use crate::spatial::Real;

#[test]
fn half_width_uses_the_median_step() {
    let t: Vec<Real> = (0..1001).map(|k| k as Real * 1e-3).collect();
    assert_eq!(half_width(&t, 0.05), 25);
    assert_eq!(half_width(&t, 1e-6), 1);
    assert_eq!(half_width(&[0.0], 1.0), 1);
}

#[test]
fn convergence_allows_a_thousandth_of_a_deviation() {
    let a = FrictionParameters { viscous: 1.0, coulomb: 2.0, viscous_std: 0.1, coulomb_std: 0.1 };
    let mut b = a;
    b.viscous += 0.5e-4;
    assert!(friction_converged(&[a], &[b]));
    b.viscous += 1e-4;
    assert!(!friction_converged(&[a], &[b]));
}
