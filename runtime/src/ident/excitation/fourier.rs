//! The finite Fourier series of Swevers et al. 1997, with its derivatives in closed form.

use nalgebra::DMatrix;

use super::{ExcitationError, max_samples, positive};
use crate::dynamics::DimensionError;
use crate::sim::Trajectory;
use crate::spatial::Real;

/// Grid points per harmonic and period on which [`FourierTrajectory::extents`] bounds the motion
/// (`M = GRID_PER_HARMONIC · L`): the bounds exceed the grid's extremes by `π/128 ≈ 2.5 %` at most.
pub const GRID_PER_HARMONIC: usize = 128;

/// One joint's motion as a finite Fourier series of `L` harmonics of `ω_f = 2π/T` (see the
/// [module docs](super)):
///
/// `q_i(t) = q_i0 + Σ_{l=1..L} a_il/(ω_f l) sin(ω_f l t) − b_il/(ω_f l) cos(ω_f l t)`.
///
/// Built by [`FourierTrajectory::new`] (any coefficients) or [`super::optimize_excitation`]
/// (coefficients at rest at `t = 0`, within the limits).
#[derive(Clone, Debug, PartialEq)]
pub struct FourierTrajectory {
    period: Real,
    omega: Real,
    q0: Vec<Real>,
    a: DMatrix<Real>,
    b: DMatrix<Real>,
}

/// Rigorous bounds of one joint's motion over a period (see [`FourierTrajectory::extents`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Extent {
    /// A lower bound of `q_i(t)` over all `t` (rad or m).
    pub q_min: Real,
    /// An upper bound of `q_i(t)`.
    pub q_max: Real,
    /// An upper bound of `|q̇_i(t)|`.
    pub qd_max: Real,
    /// An upper bound of `|q̈_i(t)|`.
    pub qdd_max: Real,
}

impl FourierTrajectory {
    /// A series of period `period` (s, > 0) with offsets `q0` (length `n`) and coefficients `a`,
    /// `b` (each `n × L`, column `l − 1` for harmonic `l`; rad/s or m/s).
    ///
    /// # Errors
    /// [`ExcitationError::InvalidOption`] for a period that is not finite and positive,
    /// [`ExcitationError::Dimension`] for `a` or `b` not `n × L` with `n, L ≥ 1`,
    /// [`ExcitationError::NonFiniteCoefficient`] naming the joint and coefficient.
    pub fn new(period: Real, q0: Vec<Real>, a: DMatrix<Real>, b: DMatrix<Real>) -> Result<Self, ExcitationError> {
        positive("period", period)?;
        let n = q0.len();
        if n == 0 {
            return Err(DimensionError { input: "q0 (Fourier offsets: one per joint)", expected: 1, got: 0 }.into());
        }
        let harmonics = a.ncols();
        for (input, m) in [("a (Fourier coefficients: rows)", &a), ("b (Fourier coefficients: rows)", &b)] {
            if m.nrows() != n {
                return Err(DimensionError { input, expected: n, got: m.nrows() }.into());
            }
        }
        if harmonics == 0 || b.ncols() != harmonics {
            let input = "b (Fourier coefficients: one column per harmonic, as a)";
            return Err(DimensionError { input, expected: harmonics.max(1), got: b.ncols() }.into());
        }
        for i in 0..n {
            if !q0[i].is_finite() {
                return Err(ExcitationError::NonFiniteCoefficient { what: "q0".into(), joint: i, value: q0[i] });
            }
            for l in 0..harmonics {
                for (name, m) in [("a", &a), ("b", &b)] {
                    if !m[(i, l)].is_finite() {
                        let what = format!("{name}[{}]", l + 1);
                        return Err(ExcitationError::NonFiniteCoefficient { what, joint: i, value: m[(i, l)] });
                    }
                }
            }
        }
        Ok(FourierTrajectory { period, omega: 2.0 * std::f64::consts::PI / period, q0, a, b })
    }

    /// A series from parts already checked: `period > 0`, `q0` of length `n`, `a` and `b` both
    /// `n × L`, every value finite.
    pub(super) fn from_parts(period: Real, q0: Vec<Real>, a: DMatrix<Real>, b: DMatrix<Real>) -> Self {
        FourierTrajectory { period, omega: 2.0 * std::f64::consts::PI / period, q0, a, b }
    }

    /// The period `T` (s).
    pub fn period(&self) -> Real {
        self.period
    }

    /// The fundamental `ω_f = 2π/T` (rad/s).
    pub fn omega(&self) -> Real {
        self.omega
    }

    /// Number of harmonics `L`.
    pub fn harmonics(&self) -> usize {
        self.a.ncols()
    }

    /// Number of joints `n`.
    pub fn dof(&self) -> usize {
        self.q0.len()
    }

    /// The offsets `q_i0`, length `n`.
    pub fn q0(&self) -> &[Real] {
        &self.q0
    }

    /// The coefficients `a_il`, `n × L` (column `l − 1` for harmonic `l`).
    pub fn a(&self) -> &DMatrix<Real> {
        &self.a
    }

    /// The coefficients `b_il`, `n × L`.
    pub fn b(&self) -> &DMatrix<Real> {
        &self.b
    }

    /// `(q, q̇, q̈)` at time `t` (s), each of length `n`.
    pub fn state(&self, t: Real) -> (Vec<Real>, Vec<Real>, Vec<Real>) {
        let n = self.dof();
        let (mut q, mut qd, mut qdd) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        self.state_into(t, &mut q, &mut qd, &mut qdd);
        (q, qd, qdd)
    }

    /// [`state`](Self::state) into slices of length `n` (extra entries are left as they are).
    pub fn state_into(&self, t: Real, q: &mut [Real], qd: &mut [Real], qdd: &mut [Real]) {
        let n = self.dof().min(q.len()).min(qd.len()).min(qdd.len());
        // The phase within the period keeps the arguments small for long times.
        let tau = t.rem_euclid(self.period);
        for i in 0..n {
            let (mut p, mut v, mut acc) = (self.q0[i], 0.0, 0.0);
            for l in 0..self.harmonics() {
                let wl = self.omega * (l + 1) as Real;
                let (s, c) = (wl * tau).sin_cos();
                let (a, b) = (self.a[(i, l)], self.b[(i, l)]);
                p += (a * s - b * c) / wl;
                v += a * c + b * s;
                acc += wl * (b * c - a * s);
            }
            q[i] = p;
            qd[i] = v;
            qdd[i] = acc;
        }
    }

    /// Rigorous bounds of each joint's position, speed and acceleration over all times, from a grid
    /// of `M = GRID_PER_HARMONIC · L` points of a period and Bernstein's inequality (see the
    /// [module docs](super)): `|q̇|, |q̈| ≤ grid max / (1 − π L / M)`, and the position within the
    /// grid's extremes widened by `(T / 2M) · bound(|q̇|)`. Length `n`.
    pub fn extents(&self) -> Vec<Extent> {
        let grid = Grid::new(self.harmonics());
        (0..self.dof())
            .map(|i| {
                let a: Vec<Real> = self.a.row(i).iter().copied().collect();
                let b: Vec<Real> = self.b.row(i).iter().copied().collect();
                let (lo, hi, v, acc) = grid.bounds(self.omega, &a, &b);
                Extent { q_min: self.q0[i] + lo, q_max: self.q0[i] + hi, qd_max: v, qdd_max: acc }
            })
            .collect()
    }

    /// The series sampled at `k · duration / K` for `k = 0..=K`, `K = ⌈duration / dt⌉` (so the
    /// sample time is `dt` or a little less and the last sample is at `duration`), as a
    /// [`Trajectory`] (for a trajectory file or a simulator reference).
    ///
    /// # Errors
    /// [`ExcitationError::InvalidOption`] for `dt` or `duration` not finite and positive,
    /// [`ExcitationError::TooManySamples`] beyond [`max_samples`].
    pub fn sample(&self, dt: Real, duration: Real) -> Result<Trajectory, ExcitationError> {
        positive("dt", dt)?;
        positive("duration", duration)?;
        let steps = (duration / dt - 1e-9).ceil().max(1.0);
        let max = max_samples(self.dof());
        if steps + 1.0 > max as Real {
            return Err(ExcitationError::TooManySamples { samples: steps + 1.0, max });
        }
        let steps = steps as usize;
        let n = self.dof();
        let time: Vec<Real> = (0..=steps).map(|k| k as Real * duration / steps as Real).collect();
        let (mut q, mut qd, mut qdd) =
            (DMatrix::zeros(steps + 1, n), DMatrix::zeros(steps + 1, n), DMatrix::zeros(steps + 1, n));
        let (mut x, mut v, mut a) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        for (k, &t) in time.iter().enumerate() {
            self.state_into(t, &mut x, &mut v, &mut a);
            for i in 0..n {
                q[(k, i)] = x[i];
                qd[(k, i)] = v[i];
                qdd[(k, i)] = a[i];
            }
        }
        Ok(Trajectory::new(time, q, qd, qdd)?)
    }
}

/// The grid of [`FourierTrajectory::extents`]: `M` points of a period and the table of
/// `cos(2π j / M)`, `sin(2π j / M)` (the value of harmonic `l` at point `k` is entry `l k mod M`).
pub(super) struct Grid {
    harmonics: usize,
    m: usize,
    cos: Vec<Real>,
    sin: Vec<Real>,
}

impl Grid {
    /// The grid for `harmonics` harmonics.
    pub(super) fn new(harmonics: usize) -> Self {
        let m = GRID_PER_HARMONIC * harmonics.max(1);
        let angle = |j: usize| 2.0 * std::f64::consts::PI * j as Real / m as Real;
        Grid {
            harmonics,
            m,
            cos: (0..m).map(|j| angle(j).cos()).collect(),
            sin: (0..m).map(|j| angle(j).sin()).collect(),
        }
    }

    /// Bounds `(min d, max d, max |ḋ|, max |d̈|)` over all times of the motion
    /// `d(t) = Σ_l a_l/(ω l) sin(ω l t) − b_l/(ω l) cos(ω l t)` (coefficients of length `L`).
    pub(super) fn bounds(&self, omega: Real, a: &[Real], b: &[Real]) -> (Real, Real, Real, Real) {
        let (mut lo, mut hi, mut v, mut acc) = (Real::INFINITY, Real::NEG_INFINITY, 0.0_f64, 0.0_f64);
        for k in 0..self.m {
            let (mut p, mut pd, mut pdd) = (0.0, 0.0, 0.0);
            for l in 0..self.harmonics {
                let j = ((l + 1) * k) % self.m;
                let (s, c) = (self.sin[j], self.cos[j]);
                let wl = omega * (l + 1) as Real;
                p += (a[l] * s - b[l] * c) / wl;
                pd += a[l] * c + b[l] * s;
                pdd += wl * (b[l] * c - a[l] * s);
            }
            lo = lo.min(p);
            hi = hi.max(p);
            v = v.max(pd.abs());
            acc = acc.max(pdd.abs());
        }
        // Bernstein: between grid points a degree-L polynomial moves by at most (πL/M)‖p‖∞.
        let widen = 1.0 / (1.0 - std::f64::consts::PI * self.harmonics as Real / self.m as Real);
        let (v, acc) = (v * widen, acc * widen);
        // Half a grid step, T / (2M) = π / (ω M), at speed at most v.
        let reach = std::f64::consts::PI / (omega * self.m as Real) * v;
        (lo - reach, hi + reach, v, acc)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn series() -> FourierTrajectory {
        let a = DMatrix::from_row_slice(2, 3, &[0.3, -0.2, 0.1, -0.05, 0.4, 0.2]);
        let b = DMatrix::from_row_slice(2, 3, &[0.1, 0.25, -0.3, 0.2, -0.1, 0.05]);
        FourierTrajectory::new(4.0, vec![0.5, -1.0], a, b).unwrap()
    }

    #[test]
    fn derivatives_agree_with_central_differences() {
        let f = series();
        let h = 1e-5;
        for k in 0..50 {
            let t = k as Real * 0.173 - 1.0;
            let (q, qd, qdd) = f.state(t);
            let (qp, qdp, _) = f.state(t + h);
            let (qm, qdm, _) = f.state(t - h);
            for i in 0..2 {
                assert!(((qp[i] - qm[i]) / (2.0 * h) - qd[i]).abs() < 1e-8, "qd {i} at {t}");
                assert!(((qdp[i] - qdm[i]) / (2.0 * h) - qdd[i]).abs() < 1e-8, "qdd {i} at {t}");
            }
            // Periodic.
            let (q2, qd2, qdd2) = f.state(t + 3.0 * f.period());
            for i in 0..2 {
                assert!((q2[i] - q[i]).abs() < 1e-12 && (qd2[i] - qd[i]).abs() < 1e-12);
                assert!((qdd2[i] - qdd[i]).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn extents_bound_a_much_finer_grid_and_are_tight() {
        let f = series();
        let ext = f.extents();
        let fine = 20_000;
        for i in 0..2 {
            let (mut lo, mut hi, mut v, mut a) = (Real::INFINITY, Real::NEG_INFINITY, 0.0_f64, 0.0_f64);
            for k in 0..fine {
                let (q, qd, qdd) = f.state(k as Real * f.period() / fine as Real + 1e-4);
                (lo, hi, v, a) = (lo.min(q[i]), hi.max(q[i]), v.max(qd[i].abs()), a.max(qdd[i].abs()));
            }
            let e = ext[i];
            assert!(e.q_min <= lo && e.q_max >= hi && e.qd_max >= v && e.qdd_max >= a, "{e:?} vs {lo} {hi} {v} {a}");
            // Within the 2.5 % Bernstein allowance.
            assert!(e.qd_max <= v * 1.03 && e.qdd_max <= a * 1.03, "{e:?}");
            assert!(e.q_max - e.q_min <= (hi - lo) * 1.03, "{e:?}");
        }
    }

    #[test]
    fn samples_end_at_the_duration_and_bad_values_are_refused() {
        let f = series();
        let tr = f.sample(0.003, 8.0).unwrap();
        assert_eq!(tr.end_time(), 8.0);
        assert!(tr.time().windows(2).all(|w| w[1] - w[0] <= 0.003 + 1e-12));
        let (q, _, _) = f.state(5.0);
        let (qi, _, _) = tr.at(5.0);
        assert!((q[0] - qi[0]).abs() < 1e-9);
        assert!(matches!(f.sample(0.0, 1.0), Err(ExcitationError::InvalidOption { option: "dt", .. })));
        assert!(matches!(f.sample(1e-9, 1e6), Err(ExcitationError::TooManySamples { .. })));
        let bad = FourierTrajectory::new(1.0, vec![0.0], DMatrix::from_element(1, 2, Real::NAN), DMatrix::zeros(1, 2));
        assert_eq!(
            bad.unwrap_err().to_string(),
            "Fourier coefficient a[1] of joint 1 is NaN; give finite coefficients"
        );
        let bad = FourierTrajectory::new(1.0, vec![0.0], DMatrix::zeros(1, 2), DMatrix::zeros(1, 3));
        assert!(matches!(bad, Err(ExcitationError::Dimension(_))));
        let bad = FourierTrajectory::new(-1.0, vec![0.0], DMatrix::zeros(1, 2), DMatrix::zeros(1, 2));
        assert!(matches!(bad, Err(ExcitationError::InvalidOption { option: "period", .. })));
    }
}
