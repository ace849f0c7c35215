//! RK4 integration of a closed-loop robot's reduced dynamics (test helper).

use nalgebra::{DMatrix, DVector};
use resgen_runtime::Dynamics;
use resgen_runtime::spatial::Real;

/// `q̈ = M⁻¹(τ − S q̇ − g)` at `(q, q̇)` with `tau`.
pub fn acceleration<D: Dynamics>(d: &mut D, q: &[Real], qd: &[Real], tau: &DVector<Real>) -> DVector<Real> {
    let n = d.dof();
    let mut m = DMatrix::zeros(n, n);
    let mut c = DVector::zeros(n);
    let mut g = DVector::zeros(n);
    d.mass_matrix(q, &mut m).unwrap();
    d.coriolis_vector(q, qd, &mut c).unwrap();
    d.gravity(q, &mut g).unwrap();
    m.cholesky().expect("M positive definite").solve(&(tau - c - g))
}

/// A torque law `τ(dynamics, q, q̇)`.
pub type TorqueLaw<'a, D> = dyn FnMut(&mut D, &[Real], &[Real]) -> DVector<Real> + 'a;

/// One RK4 step of `(q, q̇)` under torque `tau(q, q̇)`.
pub fn rk4<D: Dynamics>(
    d: &mut D,
    q: &[Real],
    qd: &[Real],
    dt: Real,
    tau: &mut TorqueLaw<'_, D>,
) -> (Vec<Real>, Vec<Real>) {
    let n = q.len();
    let q0 = DVector::from_column_slice(q);
    let v0 = DVector::from_column_slice(qd);
    let mut f = |d: &mut D, q: &DVector<Real>, v: &DVector<Real>| {
        let t = tau(d, q.as_slice(), v.as_slice());
        acceleration(d, q.as_slice(), v.as_slice(), &t)
    };
    let a1 = f(d, &q0, &v0);
    let (q2, v2) = (&q0 + &v0 * (0.5 * dt), &v0 + &a1 * (0.5 * dt));
    let a2 = f(d, &q2, &v2);
    let (q3, v3) = (&q0 + &v2 * (0.5 * dt), &v0 + &a2 * (0.5 * dt));
    let a3 = f(d, &q3, &v3);
    let (q4, v4) = (&q0 + &v3 * dt, &v0 + &a3 * dt);
    let a4 = f(d, &q4, &v4);
    let q1 = &q0 + (&v0 + 2.0 * &v2 + 2.0 * &v3 + &v4) * (dt / 6.0);
    let v1 = &v0 + (&a1 + 2.0 * &a2 + 2.0 * &a3 + &a4) * (dt / 6.0);
    debug_assert_eq!(q1.len(), n);
    (q1.as_slice().to_vec(), v1.as_slice().to_vec())
}

/// `steps` RK4 steps of the torque-free motion from `(q, q̇)`.
pub fn free_motion<D: Dynamics>(d: &mut D, q: &[Real], qd: &[Real], dt: Real, steps: usize) -> (Vec<Real>, Vec<Real>) {
    let (mut q, mut qd) = (q.to_vec(), qd.to_vec());
    let n = q.len();
    for _ in 0..steps {
        (q, qd) = rk4(d, &q, &qd, dt, &mut |_, _, _| DVector::zeros(n));
    }
    (q, qd)
}
