//! The optimization of the Fourier coefficients (see the [module docs](super)): the feasible
//! parametrization, the criterion on the stacked base regressor, and the Nelder–Mead search.

use std::time::{Duration, Instant};

use nalgebra::DMatrix;

use super::fourier::{FourierTrajectory, Grid};
use super::{ExcitationError, JointWindow, joint_windows, positive};
use crate::Robot;
use crate::dynamics::DimensionError;
use crate::ident::base::{BaseOptions, BaseParameters, ParameterSet, base_parameters};
use crate::ident::estimate::{Conditioning, conditioning};
use crate::ident::regressor::{RegressorData, regressor};
use crate::rng::SplitMix64;
use crate::spatial::Real;

/// What the optimizer minimizes, on the stacked base regressor `W` of one period.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Criterion {
    /// `cond(W) = σ_max / σ_min` (Gautier & Khalil 1992); the default.
    Condition,
    /// `cond(W D⁻¹)` with `D` the column norms: the condition number independent of the
    /// parameters' units.
    ScaledCondition,
    /// Swevers et al. 1997's d-optimality: `−log det(WᵀW) / 2 = −Σ_k log σ_k`.
    LogDeterminant,
}

impl Criterion {
    /// The criterion's name (`condition`, `scaled-condition`, `log-determinant`).
    pub fn name(self) -> &'static str {
        match self {
            Criterion::Condition => "condition",
            Criterion::ScaledCondition => "scaled-condition",
            Criterion::LogDeterminant => "log-determinant",
        }
    }
}

/// Options of [`optimize_excitation`].
#[derive(Clone, Debug, PartialEq)]
pub struct ExcitationOptions {
    /// Period `T = 2π/ω_f` (s); default 10 (Swevers et al.'s 0.1 Hz fundamental).
    pub period: Real,
    /// Harmonics `L`, 2 to 50; default 5. The first is fixed by the rest conditions.
    pub harmonics: usize,
    /// Distance kept from each position limit (rad or m, ≥ 0); default 0.05.
    pub margin: Real,
    /// Velocity limit of every joint (rad/s or m/s), capped by the robot file's; `None`: the
    /// robot file's, else [`DEFAULT_VELOCITY_LIMIT`](super::DEFAULT_VELOCITY_LIMIT).
    pub velocity_limit: Option<Real>,
    /// Acceleration limit of every joint (rad/s² or m/s²); `None`:
    /// [`DEFAULT_ACCELERATION_LIMIT`](super::DEFAULT_ACCELERATION_LIMIT).
    pub acceleration_limit: Option<Real>,
    /// The parameters whose base regressor is conditioned: the inertial ones (the default) or all
    /// of `π` (rotor inertia and friction columns too).
    pub parameters: ParameterSet,
    /// The criterion; default [`Criterion::Condition`].
    pub criterion: Criterion,
    /// Samples of one period stacked into `W` (`None`: `max(20 L, 50)`; at least `2L + 1`).
    pub samples: Option<usize>,
    /// Seed of the random starting points.
    pub seed: u64,
    /// Random starting points, each optimized by Nelder–Mead; default 4, at least 1.
    pub starts: usize,
    /// Criterion evaluations in all (shared equally by the starts); default 4000, at least 1.
    pub max_evaluations: usize,
    /// Options of the base parameters' column selection.
    pub base: BaseOptions,
}

impl Default for ExcitationOptions {
    fn default() -> Self {
        ExcitationOptions {
            period: 10.0,
            harmonics: 5,
            margin: 0.05,
            velocity_limit: None,
            acceleration_limit: None,
            parameters: ParameterSet::Inertial,
            criterion: Criterion::Condition,
            samples: None,
            seed: 1,
            starts: 4,
            max_evaluations: 4000,
            base: BaseOptions::default(),
        }
    }
}

/// The most harmonics [`ExcitationOptions::harmonics`] accepts.
pub const MAX_HARMONICS: usize = 50;

/// The conditioning of a trajectory's stacked base regressor.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Score {
    /// The criterion's value (what the optimizer minimizes).
    pub value: Real,
    /// `cond(W)` (∞ when rank-deficient).
    pub condition: Real,
    /// `cond(W D⁻¹)`, unit-norm columns.
    pub scaled_condition: Real,
    /// `−Σ_k log σ_k(W)` (∞ when rank-deficient).
    pub log_determinant: Real,
}

/// The result of [`optimize_excitation`].
#[derive(Clone, Debug, PartialEq)]
pub struct Excitation {
    /// The optimized series: at rest at `t = 0`, within `windows` at every time.
    pub trajectory: FourierTrajectory,
    /// The base parameters whose regressor was conditioned.
    pub base: BaseParameters,
    /// The effective limits of each joint.
    pub windows: Vec<JointWindow>,
    /// The criterion minimized.
    pub criterion: Criterion,
    /// Samples of the period stacked into `W` (`W` has `samples · n` rows).
    pub samples: usize,
    /// The score of the first random starting point (the initial random guess).
    pub initial: Score,
    /// The score of the optimized series.
    pub optimized: Score,
    /// Criterion evaluations made.
    pub evaluations: usize,
    /// Time taken, the base parameters included.
    pub elapsed: Duration,
}

/// The stacked base regressor `W` (`N n × b`, sample-major: row `k n + j` is joint `j` at sample
/// `k`) of `trajectory` at the `N = samples` times `t_k = k T / N`, `k = 0..N`, of one period:
/// the numeric regressor ([`regressor`]) restricted to `base`'s independent columns.
///
/// # Errors
/// [`ExcitationError::Dimension`] when the trajectory or `base` is not of `robot`'s size or
/// `samples` is 0, [`ExcitationError::Ident`] when the regressor is not finite.
pub fn stacked_base_regressor(
    robot: &Robot,
    base: &BaseParameters,
    trajectory: &FourierTrajectory,
    samples: usize,
) -> Result<DMatrix<Real>, ExcitationError> {
    let n = robot.dof();
    check_sizes(robot, base, trajectory, samples)?;
    let mut data = RegressorData::new(robot);
    let mut w = DMatrix::zeros(samples * n, base.count());
    let (mut q, mut qd, mut qdd) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    for k in 0..samples {
        trajectory.state_into(k as Real * trajectory.period() / samples as Real, &mut q, &mut qd, &mut qdd);
        let y = regressor(robot, &mut data, &q, &qd, &qdd).map_err(crate::ident::IdentError::from)?;
        for (col, &c) in base.independent().iter().enumerate() {
            for j in 0..n {
                w[(k * n + j, col)] = y[(j, c)];
            }
        }
    }
    if !w.iter().all(|v| v.is_finite()) {
        return Err(crate::ident::IdentError::NonFiniteRegressor { robot: robot.name().to_string() }.into());
    }
    Ok(w)
}

/// The [`Score`] of `trajectory` for `criterion`: the conditioning of its
/// [`stacked_base_regressor`] over `samples` samples of a period.
///
/// # Errors
/// As [`stacked_base_regressor`], and [`ExcitationError::Estimate`] when the condition cannot be
/// computed.
pub fn score(
    robot: &Robot,
    base: &BaseParameters,
    trajectory: &FourierTrajectory,
    samples: usize,
    criterion: Criterion,
) -> Result<Score, ExcitationError> {
    let w = stacked_base_regressor(robot, base, trajectory, samples)?;
    Ok(score_of(&conditioning(&w, robot.dof())?, criterion))
}

fn check_sizes(
    robot: &Robot,
    base: &BaseParameters,
    trajectory: &FourierTrajectory,
    samples: usize,
) -> Result<(), ExcitationError> {
    let n = robot.dof();
    let dim = |input, expected, got| Err(DimensionError { input, expected, got }.into());
    if trajectory.dof() != n {
        return dim("trajectory (joints)", n, trajectory.dof());
    }
    if base.layout().dof() != n {
        return dim("base parameters (joints)", n, base.layout().dof());
    }
    if samples == 0 {
        return dim("samples", 1, 0);
    }
    Ok(())
}

fn score_of(c: &Conditioning, criterion: Criterion) -> Score {
    let log_determinant = if c.singular_values.iter().all(|&s| s > 0.0) {
        -c.singular_values.iter().map(|s| s.ln()).sum::<Real>()
    } else {
        Real::INFINITY
    };
    let value = match criterion {
        Criterion::Condition => c.condition,
        Criterion::ScaledCondition => c.scaled_condition,
        Criterion::LogDeterminant => log_determinant,
    };
    let finite_or_inf = |v: Real| if v.is_nan() { Real::INFINITY } else { v };
    Score {
        value: finite_or_inf(value),
        condition: finite_or_inf(c.condition),
        scaled_condition: finite_or_inf(c.scaled_condition),
        log_determinant: finite_or_inf(log_determinant),
    }
}

/// The optimization problem: the map from the free variables to a feasible series, and the
/// criterion with its buffers.
struct Problem<'r> {
    robot: &'r Robot,
    base: &'r BaseParameters,
    windows: &'r [JointWindow],
    harmonics: usize,
    period: Real,
    omega: Real,
    samples: usize,
    criterion: Criterion,
    grid: Grid,
    /// `cos`, `sin` of `2π j / N` for the samples.
    cos: Vec<Real>,
    sin: Vec<Real>,
    data: RegressorData,
    w: DMatrix<Real>,
    evaluations: usize,
}

/// Free variables per joint: `a_il`, `b_il` for `l = 2..L`, and the offset's `c_i`.
fn per_joint(harmonics: usize) -> usize {
    2 * harmonics - 1
}

impl Problem<'_> {
    /// Joint `i`'s full coefficients (`a`, `b` of length `L`, at rest at `t = 0`) from its free
    /// variables `u` and scale `kappa`: `a_il = κ u_l / l`, `b_il = κ u'_l / l` for `l ≥ 2`, then
    /// `a_i1 = −Σ a_il`, `b_i1 = −Σ l b_il`.
    fn coefficients(&self, u: &[Real], kappa: Real) -> (Vec<Real>, Vec<Real>) {
        let h = self.harmonics;
        let (mut a, mut b) = (vec![0.0; h], vec![0.0; h]);
        for l in 1..h {
            a[l] = kappa * u[l - 1] / (l + 1) as Real;
            b[l] = kappa * u[h - 1 + l - 1] / (l + 1) as Real;
        }
        a[0] = -a[1..].iter().sum::<Real>();
        b[0] = -(1..h).map(|l| (l + 1) as Real * b[l]).sum::<Real>();
        (a, b)
    }

    /// The largest factor by which joint `i`'s motion `(a, b)` can be scaled within its window
    /// (∞ for no motion).
    fn max_scale(&self, i: usize, a: &[Real], b: &[Real]) -> Real {
        let (lo, hi, v, acc) = self.grid.bounds(self.omega, a, b);
        let w = &self.windows[i];
        let ratio = |limit: Real, x: Real| if x > 0.0 { limit / x } else { Real::INFINITY };
        ratio(w.width(), hi - lo).min(ratio(w.velocity, v)).min(ratio(w.acceleration, acc))
    }

    /// The feasible series of the variables `x` (`n (2L − 1)`) with the joints' scales `kappa`:
    /// each joint's motion scaled down into its window when it exceeds it, its offset placed by
    /// `c_i` within what its range leaves.
    fn decode(&self, x: &[Real], kappa: &[Real]) -> FourierTrajectory {
        let (n, h, m) = (self.robot.dof(), self.harmonics, per_joint(self.harmonics));
        let (mut am, mut bm, mut q0) = (DMatrix::zeros(n, h), DMatrix::zeros(n, h), vec![0.0; n]);
        for i in 0..n {
            let u = &x[i * m..(i + 1) * m];
            let (mut a, mut b) = self.coefficients(u, kappa[i]);
            let s = self.max_scale(i, &a, &b).min(1.0);
            a.iter_mut().chain(b.iter_mut()).for_each(|c| *c *= s);
            let (lo, hi, _, _) = self.grid.bounds(self.omega, &a, &b);
            let w = &self.windows[i];
            // q0 + [lo, hi] ⊂ [lower, upper] (lo ≤ 0 ≤ hi: the motion has zero mean).
            let (from, to) = (w.lower - lo, (w.upper - hi).max(w.lower - lo));
            q0[i] = from + (to - from) * 0.5 * (1.0 - u[m - 1].cos());
            for l in 0..h {
                am[(i, l)] = a[l];
                bm[(i, l)] = b[l];
            }
        }
        if q0.iter().chain(am.iter()).chain(bm.iter()).all(|v| v.is_finite()) {
            FourierTrajectory::from_parts(self.period, q0, am, bm)
        } else {
            self.rest()
        }
    }

    /// No motion at the windows' centres (the decoding of non-finite variables).
    fn rest(&self) -> FourierTrajectory {
        let n = self.robot.dof();
        let q0 = self.windows.iter().map(JointWindow::center).collect();
        FourierTrajectory::from_parts(
            self.period,
            q0,
            DMatrix::zeros(n, self.harmonics),
            DMatrix::zeros(n, self.harmonics),
        )
    }

    /// The score of the series (the stacked base regressor over the samples of a period).
    fn evaluate(&mut self, f: &FourierTrajectory) -> Result<Score, ExcitationError> {
        self.evaluations += 1;
        let (n, h, nn) = (self.robot.dof(), self.harmonics, self.samples);
        let (mut q, mut qd, mut qdd) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        for k in 0..nn {
            for i in 0..n {
                let (mut p, mut v, mut acc) = (f.q0()[i], 0.0, 0.0);
                for l in 0..h {
                    let j = ((l + 1) * k) % nn;
                    let (s, c) = (self.sin[j], self.cos[j]);
                    let wl = self.omega * (l + 1) as Real;
                    let (a, b) = (f.a()[(i, l)], f.b()[(i, l)]);
                    p += (a * s - b * c) / wl;
                    v += a * c + b * s;
                    acc += wl * (b * c - a * s);
                }
                (q[i], qd[i], qdd[i]) = (p, v, acc);
            }
            let y = regressor(self.robot, &mut self.data, &q, &qd, &qdd).map_err(crate::ident::IdentError::from)?;
            for (col, &c) in self.base.independent().iter().enumerate() {
                for j in 0..n {
                    self.w[(k * n + j, col)] = y[(j, c)];
                }
            }
        }
        if !self.w.iter().all(|v| v.is_finite()) {
            return Err(crate::ident::IdentError::NonFiniteRegressor { robot: self.robot.name().to_string() }.into());
        }
        Ok(score_of(&conditioning(&self.w, n)?, self.criterion))
    }

    /// A random starting point: variables uniform in `[−1, 1]` (the offsets' `c_i` in `[0, 2π)`)
    /// and each joint's scale `κ_i` set so that its motion reaches its window's boundary.
    fn random_start(&self, rng: &mut SplitMix64) -> (Vec<Real>, Vec<Real>) {
        let (n, m) = (self.robot.dof(), per_joint(self.harmonics));
        let mut x = Vec::with_capacity(n * m);
        let mut kappa = Vec::with_capacity(n);
        for i in 0..n {
            let mut u: Vec<Real> = (0..m - 1).map(|_| rng.uniform(-1.0, 1.0)).collect();
            u.push(rng.uniform(0.0, 2.0 * std::f64::consts::PI));
            let (a, b) = self.coefficients(&u, 1.0);
            let s = self.max_scale(i, &a, &b);
            kappa.push(if s.is_finite() { s } else { 1.0 });
            x.extend(u);
        }
        (x, kappa)
    }
}

/// An optimized excitation trajectory for `robot` (see the [module docs](super)): the base
/// parameters of `options.parameters`, then `options.starts` random starts each refined by
/// Nelder–Mead on the criterion, the best kept.
///
/// # Errors
/// [`ExcitationError::NoJoints`]; [`ExcitationError::InvalidOption`] for a period, margin or limit
/// that is not finite and positive (margin: ≥ 0), fewer than 2 or more than [`MAX_HARMONICS`]
/// harmonics, fewer samples than `2L + 1`, no start or no evaluation;
/// [`ExcitationError::InfeasibleLimits`] naming a joint whose range the margin closes; the base
/// parameters' errors ([`ExcitationError::Ident`]).
pub fn optimize_excitation(robot: &Robot, options: &ExcitationOptions) -> Result<Excitation, ExcitationError> {
    let started = Instant::now();
    let n = robot.dof();
    if n == 0 {
        return Err(ExcitationError::NoJoints { robot: robot.name().to_string() });
    }
    let period = positive("period", options.period)?;
    let harmonics = options.harmonics;
    let count =
        |option, value: usize, problem| ExcitationError::InvalidOption { option, value: value as Real, problem };
    if !(2..=MAX_HARMONICS).contains(&harmonics) {
        return Err(count(
            "harmonics",
            harmonics,
            "must be from 2 to 50 (the first harmonic is fixed by the rest conditions)",
        ));
    }
    let samples = options.samples.unwrap_or((20 * harmonics).max(50));
    if samples < 2 * harmonics + 1 {
        return Err(count("samples", samples, "must be at least 2L + 1 (L harmonics)"));
    }
    if options.starts == 0 {
        return Err(count("starts", 0, "must be at least 1"));
    }
    if options.max_evaluations == 0 {
        return Err(count("max_evaluations", 0, "must be at least 1"));
    }
    let windows = joint_windows(robot, options.margin, options.velocity_limit, options.acceleration_limit)?;
    let base = base_parameters(robot, options.parameters, &options.base)?;
    let angle = |j: usize| 2.0 * std::f64::consts::PI * j as Real / samples as Real;
    let mut problem = Problem {
        robot,
        base: &base,
        windows: &windows,
        harmonics,
        period,
        omega: 2.0 * std::f64::consts::PI / period,
        samples,
        criterion: options.criterion,
        grid: Grid::new(harmonics),
        cos: (0..samples).map(|j| angle(j).cos()).collect(),
        sin: (0..samples).map(|j| angle(j).sin()).collect(),
        data: RegressorData::new(robot),
        w: DMatrix::zeros(samples * n, base.count()),
        evaluations: 0,
    };
    let mut rng = SplitMix64::new(options.seed);
    let budget = (options.max_evaluations / options.starts).max(1);
    let m = per_joint(harmonics);
    // Simplex steps: a quarter of the coefficients' range, a quarter turn of the offsets' c_i.
    let steps: Vec<Real> = (0..n * m).map(|k| if k % m == m - 1 { 0.5 } else { 0.25 }).collect();
    let mut initial = None;
    let mut best: Option<(FourierTrajectory, Score)> = None;
    for _ in 0..options.starts {
        let (x0, kappa) = problem.random_start(&mut rng);
        let mut f = |x: &[Real]| -> Result<(Real, FourierTrajectory, Score), ExcitationError> {
            let series = problem.decode(x, &kappa);
            let s = problem.evaluate(&series)?;
            Ok((s.value, series, s))
        };
        let ((_, series, s), start) = nelder_mead(&mut f, x0, &steps, budget)?;
        initial.get_or_insert(start);
        if best.as_ref().is_none_or(|(_, b)| s.value < b.value) {
            best = Some((series, s));
        }
    }
    let (Some((trajectory, optimized)), Some(initial)) = (best, initial) else {
        return Err(count("starts", 0, "must be at least 1"));
    };
    let evaluations = problem.evaluations;
    drop(problem);
    Ok(Excitation {
        trajectory,
        windows,
        criterion: options.criterion,
        samples,
        initial,
        optimized,
        evaluations,
        elapsed: started.elapsed(),
        base,
    })
}

/// The Nelder–Mead simplex method with Gao & Han's adaptive coefficients, from `x0` with initial
/// steps `steps`, within `budget` evaluations of `f`, restarted about its best point when the
/// simplex collapses. `f` returns the value (NaN counts as ∞) and what goes with it. Returns the
/// best point's value and companions, and the score of `x0`.
fn nelder_mead<T: Clone>(
    f: &mut impl FnMut(&[Real]) -> Result<(Real, T, Score), ExcitationError>,
    x0: Vec<Real>,
    steps: &[Real],
    budget: usize,
) -> Result<((Real, T, Score), Score), ExcitationError> {
    let d = x0.len();
    let dim = d.max(2) as Real;
    let (alpha, beta, gamma, delta) = (1.0, 1.0 + 2.0 / dim, 0.75 - 0.5 / dim, 1.0 - 1.0 / dim);
    let mut used = 0;
    // An evaluation within the budget (`None` once it is spent).
    let mut eval = |x: &[Real], used: &mut usize| -> Result<Option<(Real, T, Score)>, ExcitationError> {
        if *used >= budget {
            return Ok(None);
        }
        *used += 1;
        let (v, t, s) = f(x)?;
        Ok(Some((if v.is_nan() { Real::INFINITY } else { v }, t, s)))
    };
    let Some(start) = eval(&x0, &mut used)? else {
        return Err(ExcitationError::InvalidOption {
            option: "max_evaluations",
            value: 0.0,
            problem: "must be at least 1",
        });
    };
    let first = start.2;
    let mut best = (x0.clone(), start.clone());
    // Vertices with their values and companions.
    let mut simplex: Vec<(Vec<Real>, (Real, T, Score))> = vec![(x0, start)];
    'search: loop {
        if simplex.len() < d + 1 {
            // (Re)build the simplex about the best point.
            simplex.truncate(1);
            while simplex.len() < d + 1 {
                let k = simplex.len() - 1;
                let mut x = simplex[0].0.clone();
                x[k] += steps[k];
                let Some(v) = eval(&x, &mut used)? else { break 'search };
                simplex.push((x, v));
            }
        }
        simplex.sort_by(|p, q| p.1.0.total_cmp(&q.1.0));
        if simplex[0].1.0 < best.1.0 {
            best = simplex[0].clone();
        }
        let (fb, fw) = (simplex[0].1.0, simplex[d].1.0);
        let spread = (0..d)
            .map(|k| simplex.iter().map(|p| (p.0[k] - simplex[0].0[k]).abs()).fold(0.0, Real::max))
            .fold(0.0, Real::max);
        if (fw - fb).abs() <= 1e-10 * fb.abs().max(1e-300) || spread <= 1e-9 {
            // Collapsed: restart about the best point.
            simplex = vec![best.clone()];
            continue;
        }
        let mut centroid = vec![0.0; d];
        for p in &simplex[..d] {
            for k in 0..d {
                centroid[k] += p.0[k] / d as Real;
            }
        }
        let along = |t: Real, worst: &[Real]| -> Vec<Real> {
            (0..d).map(|k| centroid[k] + t * (centroid[k] - worst[k])).collect()
        };
        let worst = simplex[d].0.clone();
        let xr = along(alpha, &worst);
        let Some(fr) = eval(&xr, &mut used)? else { break };
        if fr.0 < fb {
            let xe = along(alpha * beta, &worst);
            let Some(fe) = eval(&xe, &mut used)? else {
                simplex[d] = (xr, fr);
                break;
            };
            simplex[d] = if fe.0 < fr.0 { (xe, fe) } else { (xr, fr) };
            continue;
        }
        if fr.0 < simplex[d - 1].1.0 {
            simplex[d] = (xr, fr);
            continue;
        }
        // Outside contraction when the reflection improved on the worst point, inside otherwise.
        let xc = if fr.0 < fw { along(alpha * gamma, &worst) } else { along(-gamma, &worst) };
        let Some(fc) = eval(&xc, &mut used)? else { break };
        if fc.0 < fr.0.min(fw) {
            simplex[d] = (xc, fc);
            continue;
        }
        // Shrink towards the best vertex.
        let xb = simplex[0].0.clone();
        for p in simplex.iter_mut().skip(1) {
            let x: Vec<Real> = (0..d).map(|k| xb[k] + delta * (p.0[k] - xb[k])).collect();
            let Some(v) = eval(&x, &mut used)? else { break 'search };
            *p = (x, v);
        }
    }
    for p in &simplex {
        if p.1.0 < best.1.0 {
            best = p.clone();
        }
    }
    Ok((best.1, first))
}
