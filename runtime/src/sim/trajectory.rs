//! Sampled reference trajectories: `N` samples `(t_k, q_k, q̇_k, q̈_k)` of `n` joints that the
//! simulator's controller tracks ([`Reference::Trajectory`](super::Reference::Trajectory)), e.g.
//! the excitation and friction runs of [`crate::ident::excitation`].
//!
//! See [`Trajectory`] for the interpolation between the samples.

use nalgebra::DMatrix;

use crate::spatial::Real;

/// A sampled joint trajectory.
///
/// # Interpolation
///
/// Between two samples the reference is the cubic Hermite interpolant of the positions and
/// velocities (de Boor, *A Practical Guide to Splines*, rev. ed. 2001, ch. IV, "piecewise cubic
/// Hermite interpolation"): on `[t_k, t_{k+1}]`, with `h = t_{k+1} − t_k` and `s = (t − t_k)/h`,
///
/// ```text
/// q(t) = h00(s) q_k + h h10(s) q̇_k + h01(s) q_{k+1} + h h11(s) q̇_{k+1}
/// h00 = 2s³ − 3s² + 1,  h10 = s³ − 2s² + s,  h01 = −2s³ + 3s²,  h11 = s³ − s²
/// ```
///
/// and `q̇(t)`, `q̈(t)` are its first and second derivatives. So `q` and `q̇` are continuous and go
/// through every sample, and a motion that is a polynomial of degree at most 3 between consecutive
/// samples is reproduced exactly, its `q̈` included: the constant-acceleration segments of a
/// trapezoidal velocity profile whose switching times are sample times, for one. A smooth motion
/// sampled at `h` is reproduced to `O(h⁴)` in `q` and `O(h²)` in `q̈`. The samples' `q̈` are kept
/// (a robot's controller may use them as feedforward) but the interpolant does not use them: `q̈`
/// is the interpolant's, consistent with `q` and `q̇`.
///
/// Before the first sample the reference holds the first position, after the last one the last
/// position, both with zero velocity and acceleration (a trajectory that starts and ends at rest
/// is continuous there); a trajectory of a single sample holds its position.
///
/// Built by [`Trajectory::new`], which checks its shape and values, so every trajectory has at
/// least one sample, strictly increasing finite times and finite values.
#[derive(Clone, Debug, PartialEq)]
pub struct Trajectory {
    time: Vec<Real>,
    q: DMatrix<Real>,
    qd: DMatrix<Real>,
    qdd: DMatrix<Real>,
}

/// Why [`Trajectory::new`] refused its samples.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum TrajectoryError {
    /// No sample, or no joint.
    #[error("the trajectory has no {0}; give at least one sample of at least one joint")]
    Empty(&'static str),
    /// `q`, `qd` or `qdd` is not `N × n` with `N` the number of times.
    #[error("trajectory `{input}` is {got_rows} × {got_cols}, expected {rows} × {cols} (one row per sample)")]
    Dimension {
        /// `q`, `qd` or `qdd`.
        input: &'static str,
        /// Expected rows (samples).
        rows: usize,
        /// Expected columns (joints).
        cols: usize,
        /// Rows given.
        got_rows: usize,
        /// Columns given.
        got_cols: usize,
    },
    /// A time or a value is NaN or infinite.
    #[error("trajectory `{input}` is not finite at sample {sample}{}", joint.map(|j| format!(", joint {}", j + 1)).unwrap_or_default())]
    NonFinite {
        /// `t`, `q`, `qd` or `qdd`.
        input: &'static str,
        /// Sample index (0-based).
        sample: usize,
        /// Joint index (0-based; shown 1-based), `None` for a time.
        joint: Option<usize>,
    },
    /// The times do not increase strictly.
    #[error(
        "trajectory time does not increase at sample {sample} ({previous} then {time}); give strictly increasing times"
    )]
    Time {
        /// Sample index (0-based).
        sample: usize,
        /// The time before.
        previous: Real,
        /// The time of the sample.
        time: Real,
    },
}

impl Trajectory {
    /// A trajectory from its samples: `time` (s, length `N`, strictly increasing) and the
    /// positions `q`, velocities `qd` and accelerations `qdd`, each `N × n` (one row per sample).
    ///
    /// # Errors
    /// [`TrajectoryError::Empty`] for `N = 0` or `n = 0`, [`TrajectoryError::Dimension`] for a
    /// matrix of another shape, [`TrajectoryError::NonFinite`] naming the sample and joint,
    /// [`TrajectoryError::Time`] for times that do not increase.
    pub fn new(
        time: Vec<Real>,
        q: DMatrix<Real>,
        qd: DMatrix<Real>,
        qdd: DMatrix<Real>,
    ) -> Result<Trajectory, TrajectoryError> {
        if time.is_empty() {
            return Err(TrajectoryError::Empty("sample"));
        }
        let (rows, cols) = (time.len(), q.ncols());
        if cols == 0 {
            return Err(TrajectoryError::Empty("joint"));
        }
        for (input, m) in [("q", &q), ("qd", &qd), ("qdd", &qdd)] {
            if m.nrows() != rows || m.ncols() != cols {
                let (got_rows, got_cols) = m.shape();
                return Err(TrajectoryError::Dimension { input, rows, cols, got_rows, got_cols });
            }
        }
        for (k, &t) in time.iter().enumerate() {
            if !t.is_finite() {
                return Err(TrajectoryError::NonFinite { input: "t", sample: k, joint: None });
            }
            if k > 0 && t <= time[k - 1] {
                return Err(TrajectoryError::Time { sample: k, previous: time[k - 1], time: t });
            }
        }
        for (input, m) in [("q", &q), ("qd", &qd), ("qdd", &qdd)] {
            for k in 0..rows {
                if let Some(j) = (0..cols).find(|&j| !m[(k, j)].is_finite()) {
                    return Err(TrajectoryError::NonFinite { input, sample: k, joint: Some(j) });
                }
            }
        }
        Ok(Trajectory { time, q, qd, qdd })
    }

    /// Number of samples `N`.
    pub fn len(&self) -> usize {
        self.time.len()
    }

    /// Always `false`: a trajectory has at least one sample.
    pub fn is_empty(&self) -> bool {
        self.time.is_empty()
    }

    /// Number of joints `n`.
    pub fn dof(&self) -> usize {
        self.q.ncols()
    }

    /// Sample times (s), length `N`.
    pub fn time(&self) -> &[Real] {
        &self.time
    }

    /// Positions, `N × n`.
    pub fn q(&self) -> &DMatrix<Real> {
        &self.q
    }

    /// Velocities, `N × n`.
    pub fn qd(&self) -> &DMatrix<Real> {
        &self.qd
    }

    /// Accelerations as sampled, `N × n` (not used by the interpolant, see [`Trajectory`]).
    pub fn qdd(&self) -> &DMatrix<Real> {
        &self.qdd
    }

    /// Time of the first sample (s).
    pub fn start_time(&self) -> Real {
        self.time[0]
    }

    /// Time of the last sample (s).
    pub fn end_time(&self) -> Real {
        self.time[self.time.len() - 1]
    }

    /// `(q, q̇, q̈)` at time `t`, each of length `n` (the interpolant of [`Trajectory`]).
    pub fn at(&self, t: Real) -> (Vec<Real>, Vec<Real>, Vec<Real>) {
        let n = self.dof();
        let (mut q, mut qd, mut qdd) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        self.at_into(t, &mut q, &mut qd, &mut qdd);
        (q, qd, qdd)
    }

    /// [`at`](Self::at) into slices of length `n` (extra entries are left as they are).
    pub fn at_into(&self, t: Real, q: &mut [Real], qd: &mut [Real], qdd: &mut [Real]) {
        let n = self.dof().min(q.len()).min(qd.len()).min(qdd.len());
        let last = self.len() - 1;
        let hold = |k: usize, q: &mut [Real], qd: &mut [Real], qdd: &mut [Real]| {
            for i in 0..n {
                q[i] = self.q[(k, i)];
                qd[i] = 0.0;
                qdd[i] = 0.0;
            }
        };
        // NaN holds the first sample; so does a trajectory of a single sample.
        if last == 0 || t.is_nan() || t < self.time[0] {
            hold(0, q, qd, qdd);
            return;
        }
        if t > self.time[last] {
            hold(last, q, qd, qdd);
            return;
        }
        // t_0 ≤ t ≤ t_last: the interval [t_k, t_{k+1}] holding t.
        let k = self.time.partition_point(|&x| x < t).saturating_sub(1).min(last - 1);
        let h = self.time[k + 1] - self.time[k];
        let s = (t - self.time[k]) / h;
        let (s2, s3) = (s * s, s * s * s);
        let (h00, h10, h01, h11) = (2.0 * s3 - 3.0 * s2 + 1.0, s3 - 2.0 * s2 + s, -2.0 * s3 + 3.0 * s2, s3 - s2);
        let (d00, d10, d01, d11) =
            (6.0 * s2 - 6.0 * s, 3.0 * s2 - 4.0 * s + 1.0, -6.0 * s2 + 6.0 * s, 3.0 * s2 - 2.0 * s);
        for i in 0..n {
            let (q0, q1, v0, v1) = (self.q[(k, i)], self.q[(k + 1, i)], self.qd[(k, i)], self.qd[(k + 1, i)]);
            q[i] = h00 * q0 + h * h10 * v0 + h01 * q1 + h * h11 * v1;
            qd[i] = (d00 * q0 + d01 * q1) / h + d10 * v0 + d11 * v1;
            qdd[i] = self.second_derivative(k, s, i);
        }
    }

    /// The interpolant's `q̈_i` on interval `k` at `s ∈ [0, 1]`.
    fn second_derivative(&self, k: usize, s: Real, i: usize) -> Real {
        let h = self.time[k + 1] - self.time[k];
        let (q0, q1, v0, v1) = (self.q[(k, i)], self.q[(k + 1, i)], self.qd[(k, i)], self.qd[(k + 1, i)]);
        ((12.0 * s - 6.0) * q0 + (6.0 - 12.0 * s) * q1) / (h * h) + ((6.0 * s - 4.0) * v0 + (6.0 * s - 2.0) * v1) / h
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A trajectory of `f` (with its derivatives `df`, `ddf`) sampled at `times`.
    fn sampled(times: &[Real], f: impl Fn(Real) -> [Real; 3]) -> Trajectory {
        let n = times.len();
        let rows: Vec<[Real; 3]> = times.iter().map(|&t| f(t)).collect();
        let col = |c: usize| DMatrix::from_fn(n, 1, |k, _| rows[k][c]);
        Trajectory::new(times.to_vec(), col(0), col(1), col(2)).unwrap()
    }

    #[test]
    fn cubics_are_reproduced_exactly_and_samples_are_hit() {
        let times = [0.0, 0.3, 0.35, 1.0, 2.2];
        let f = |t: Real| [1.0 - 2.0 * t + 0.5 * t * t - 0.7 * t * t * t, -2.0 + t - 2.1 * t * t, 1.0 - 4.2 * t];
        let tr = sampled(&times, f);
        for k in 0..=400 {
            let t = k as Real * 2.2 / 400.0;
            let (q, qd, qdd) = tr.at(t);
            let want = f(t);
            assert!((q[0] - want[0]).abs() < 1e-12, "q at {t}");
            assert!((qd[0] - want[1]).abs() < 1e-11, "qd at {t}");
            assert!((qdd[0] - want[2]).abs() < 1e-9, "qdd at {t}: {} vs {}", qdd[0], want[2]);
        }
    }

    #[test]
    fn outside_the_samples_the_ends_are_held_at_rest() {
        let tr = sampled(&[1.0, 2.0], |t| [t, 1.0, 0.0]);
        assert_eq!(tr.at(0.5), (vec![1.0], vec![0.0], vec![0.0]));
        assert_eq!(tr.at(2.5), (vec![2.0], vec![0.0], vec![0.0]));
        assert_eq!(tr.at(Real::NAN), (vec![1.0], vec![0.0], vec![0.0]));
        let one = sampled(&[0.0], |_| [0.3, 0.0, 0.0]);
        assert_eq!(one.at(0.0), (vec![0.3], vec![0.0], vec![0.0]));
        assert_eq!(one.at(4.0), (vec![0.3], vec![0.0], vec![0.0]));
    }

    #[test]
    fn bad_samples_are_refused() {
        let m = |r, c| DMatrix::zeros(r, c);
        assert_eq!(Trajectory::new(vec![], m(0, 1), m(0, 1), m(0, 1)), Err(TrajectoryError::Empty("sample")));
        assert!(matches!(
            Trajectory::new(vec![0.0, 1.0], m(2, 2), m(2, 1), m(2, 2)),
            Err(TrajectoryError::Dimension { input: "qd", got_cols: 1, .. })
        ));
        assert!(matches!(
            Trajectory::new(vec![0.0, 0.0], m(2, 1), m(2, 1), m(2, 1)),
            Err(TrajectoryError::Time { sample: 1, .. })
        ));
        let mut q = m(2, 2);
        q[(1, 1)] = Real::INFINITY;
        let e = Trajectory::new(vec![0.0, 1.0], q, m(2, 2), m(2, 2)).unwrap_err();
        assert_eq!(e.to_string(), "trajectory `q` is not finite at sample 1, joint 2");
    }
}
