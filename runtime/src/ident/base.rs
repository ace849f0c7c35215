//! Base parameters: the identifiable linear combinations of the standard parameters, by Gautier's
//! numeric method.
//!
//! Sources: Gautier, "Numerical calculation of the base inertial parameters of robots", J.
//! Robotic Systems 8(4), 1991, 485–506 (and ICRA 1990); Khalil & Dombre, *Modeling,
//! Identification and Control of Robots*, 2002, ch. 12 and the numerical determination of the base
//! parameters by QR decomposition in its appendix; Gautier & Khalil, "Direct calculation of
//! minimum set of inertial parameters of serial robots", IEEE T-RA 6(3), 1990 (the symbolic
//! regrouping rules whose results the numeric method reproduces, and the `R` suffix of
//! regrouped parameters, e.g. `ZZR1`).
//!
//! # Method
//!
//! 1. Stack the regressor's columns of the analysed set ([`ParameterSet`]: the inertial block
//!    alone, or the whole `π`) at `S` random states (seeded [`SplitMix64`], positions within the
//!    joint limits, [`random_state`]): `W` is `(n S) × c`, `S = max(⌈5c/n⌉, 50)` unless given.
//! 2. Walk the columns in the standard order (the order of `π`) and keep a column when its
//!    distance from the span of the columns kept so far, `|R_kk|` of the QR decomposition of `W`
//!    restricted to the kept columns (classical Gram–Schmidt, reorthogonalized), exceeds the
//!    tolerance `τ = max(rows, c) · ε · |R_11|`, where `|R_11|` is the largest column norm (the
//!    first pivot of a column-pivoted QR) and `ε` the machine epsilon. Keeping the earliest
//!    independent columns is Gautier's choice: a parameter of a later body is regrouped onto
//!    earlier ones, as in the symbolic rules (e.g. `YY2` and `M2` regroup onto `ZZ1`, `MX1`).
//! 3. Check the count against the rank from the singular values of `W` with the same tolerance
//!    (an error when they disagree: the rank decision is not clear-cut).
//! 4. With `W = [W_1 W_2]` (kept, dropped), solve `W_1 K = W_2` (least squares by the SVD;
//!    exact up to rounding since `W_2` lies in the span of `W_1`), set the entries that contribute
//!    less than `10⁻¹⁰` of a dropped column's norm (`|K_ab| ‖w_a‖ < 10⁻¹⁰ ‖w_b‖`) to zero, and
//!    regroup: `π_b = π_1 + K π_2`, so `Y π = Y_1 π_1 + Y_2 π_2 = Y_1 π_b` for every state.
//!
//! The report gives `τ`, the smallest kept `|R_kk|` and the largest dropped one (all relative to
//! `|R_11|`): their ratio is the gap behind the decision.
//!
//! # Example
//!
//! ```
//! use resgen_runtime::ident::{BaseOptions, ParameterSet, base_parameters};
//! use resgen_runtime::parse::dh;
//!
//! // A planar two-link arm whose plane is horizontal (gravity along the joint axes).
//! let robot = dh::from_str(r#"
//! name = "planar2r"
//! convention = "modified"
//! gravity = [0.0, 0.0, -9.81]
//! [[link]]
//! joint = "revolute"
//! a = 0.0
//! alpha = 0.0
//! d = 0.0
//! mass = 1.0
//! com = [0.2, 0.0, 0.0]
//! [[link]]
//! joint = "revolute"
//! a = 0.5
//! alpha = 0.0
//! d = 0.0
//! mass = 1.0
//! com = [0.2, 0.0, 0.0]
//! "#, "planar2r.toml").unwrap();
//! let base = base_parameters(&robot, ParameterSet::Inertial, &BaseOptions::default()).unwrap();
//! assert_eq!(base.count(), 4);
//! assert_eq!(base.names(), ["ZZR1", "ZZ2", "MX2", "MY2"]);
//! assert_eq!(base.expressions()[0], "ZZ1 + 0.25*M2");
//! ```

use nalgebra::{DMatrix, DVector};

use super::IdentError;
use super::params::{ParameterLayout, robot_with_parameters, standard_parameters};
use super::regressor::{RegressorData, regressor};
use crate::Robot;
use crate::dynamics::{DimensionError, check_len, check_matrix};
use crate::rng::SplitMix64;
use crate::sample_models::random_state;
use crate::spatial::Real;

/// Which entries of `π` are analysed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ParameterSet {
    /// The rigid-body inertial parameters alone (`10 n_b` entries, `0..10 n_b`).
    Inertial,
    /// The whole `π`: inertial, then `IA`, `FV`, `FS`.
    All,
}

/// Options of [`base_parameters`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BaseOptions {
    /// Seed of the random states.
    pub seed: u64,
    /// Number of random states (`None`: `max(⌈5c/n⌉, 50)` for `c` analysed columns); `n` times it
    /// must be at least `c`.
    pub states: Option<usize>,
}

impl Default for BaseOptions {
    fn default() -> Self {
        BaseOptions { seed: 0x0005_EED0_BA5E, states: None }
    }
}

/// Relative size below which an entry of `K` is set to zero (see the [module docs](self)).
pub const REGROUPING_CUTOFF: Real = 1e-10;

/// The base parameters of a robot (see the [module docs](self)).
#[derive(Clone, Debug, PartialEq)]
pub struct BaseParameters {
    layout: ParameterLayout,
    set: ParameterSet,
    independent: Vec<usize>,
    dependent: Vec<usize>,
    k: DMatrix<Real>,
    names: Vec<String>,
    expressions: Vec<String>,
    tolerance: Real,
    smallest_kept: Real,
    largest_dropped: Real,
    residual: Real,
    states: usize,
    rows: usize,
}

impl BaseParameters {
    /// Number of base parameters `b`.
    pub fn count(&self) -> usize {
        self.independent.len()
    }

    /// The layout of the robot's `π`.
    pub fn layout(&self) -> &ParameterLayout {
        &self.layout
    }

    /// The analysed set.
    pub fn set(&self) -> ParameterSet {
        self.set
    }

    /// The analysed entries of `π`, in order.
    pub fn columns(&self) -> std::ops::Range<usize> {
        match self.set {
            ParameterSet::Inertial => self.layout.inertial_range(),
            ParameterSet::All => 0..self.layout.len(),
        }
    }

    /// The independent columns (indices into `π`, ascending): base parameter `a` is standard
    /// parameter `independent()[a]` plus its regrouped ones.
    pub fn independent(&self) -> &[usize] {
        &self.independent
    }

    /// The dependent (regrouped or ineffective) columns of the analysed set, ascending.
    pub fn dependent(&self) -> &[usize] {
        &self.dependent
    }

    /// `K` (`b × d`, `d = dependent().len()`): `π_b = π_1 + K π_2`, and column `k` of the
    /// regressor of `dependent()[k]` is `Y_1 K[:, k]`. A zero column is a parameter with no
    /// effect on the torques.
    pub fn k(&self) -> &DMatrix<Real> {
        &self.k
    }

    /// Where the dependent standard parameter `c` (an index into `π`) went: each base parameter
    /// (index into [`names`](Self::names)) that contains it, with its coefficient. Empty for a
    /// parameter with no effect on the torques, `None` when `c` is not a dependent column.
    pub fn regrouped_onto(&self, c: usize) -> Option<Vec<(usize, Real)>> {
        let j = self.dependent.iter().position(|&d| d == c)?;
        Some((0..self.count()).filter(|&a| self.k[(a, j)] != 0.0).map(|a| (a, self.k[(a, j)])).collect())
    }

    /// `coefficient·NAME` as a term of an expression: `NAME`, `0.25*NAME`; the sign is the caller's.
    pub fn term(&self, c: usize, coefficient_value: Real) -> String {
        term(&self.layout, c, coefficient_value)
    }

    /// Names of the base parameters: the independent parameter's name, with `R` before the joint
    /// number when others are regrouped onto it (`ZZR1`), as in Gautier & Khalil 1990.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// Each base parameter as a combination of standard parameters, e.g. `ZZ1 + YY2 +
    /// 0.18645124*M3` (coefficients rounded to 12 significant digits, printed shortest).
    pub fn expressions(&self) -> &[String] {
        &self.expressions
    }

    /// The rank tolerance `τ` relative to `|R_11|`: `max(rows, c) · ε`.
    pub fn tolerance(&self) -> Real {
        self.tolerance
    }

    /// The smallest `|R_kk|` of a kept column, relative to `|R_11|`.
    pub fn smallest_kept(&self) -> Real {
        self.smallest_kept
    }

    /// The largest `|R_kk|` of a dropped column, relative to `|R_11|` (0 when none is dropped).
    pub fn largest_dropped(&self) -> Real {
        self.largest_dropped
    }

    /// The gap `smallest_kept / largest_dropped` (infinite when none is dropped or the dropped
    /// ones are exactly zero).
    pub fn rank_gap(&self) -> Real {
        if self.largest_dropped > 0.0 { self.smallest_kept / self.largest_dropped } else { Real::INFINITY }
    }

    /// `‖W_1 K − W_2‖_F / ‖W_2‖_F` on the stacked regressor (0 when nothing is dropped): how exactly
    /// the dropped columns are combinations of the kept ones.
    pub fn regrouping_residual(&self) -> Real {
        self.residual
    }

    /// Number of random states stacked.
    pub fn states(&self) -> usize {
        self.states
    }

    /// Number of rows of the stacked regressor (`n ·` states).
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// The base parameters `π_b = π_1 + K π_2` (length `b`) of the standard parameters `pi`
    /// (length `P`).
    ///
    /// # Errors
    /// When `pi` does not have `P` entries.
    pub fn base_values(&self, pi: &[Real]) -> Result<DVector<Real>, DimensionError> {
        self.layout.check(pi)?;
        let mut out = DVector::from_iterator(self.count(), self.independent.iter().map(|&c| pi[c]));
        let pi2 = DVector::from_iterator(self.dependent.len(), self.dependent.iter().map(|&c| pi[c]));
        out.gemv(1.0, &self.k, &pi2, 1.0);
        Ok(out)
    }

    /// The base regressor `Y_b = Y[:, independent()]` (`n × b`) of a regressor `y` (`n × P`), into
    /// `out`; then `Y_b π_b = Y π` for the analysed set's part (the whole `τ` for
    /// [`ParameterSet::All`], the rigid-body part for [`ParameterSet::Inertial`]).
    ///
    /// # Errors
    /// When `y` is not `n × P` or `out` not `n × b`.
    pub fn base_regressor(&self, y: &DMatrix<Real>, out: &mut DMatrix<Real>) -> Result<(), DimensionError> {
        let n = self.layout.dof();
        check_matrix("y", y, n, self.layout.len())?;
        check_matrix("out", out, n, self.count())?;
        for (a, &c) in self.independent.iter().enumerate() {
            out.set_column(a, &y.column(c));
        }
        Ok(())
    }

    /// Writes the equivalent standard parameters of the base parameters `pi_b` into `pi` (length
    /// `P`): `π_1 = π_b`, `π_2 = 0`, the entries outside the analysed set left as they are. A
    /// robot with these parameters has the dynamics of the base parameters: its `τ(q, q̇, q̈)` is
    /// that of every standard set with these base parameters, and so are `M`, `S`, `g`, `p`, `β`,
    /// which `τ` determines. The set is usually not physically consistent.
    ///
    /// # Errors
    /// When `pi_b` does not have `b` entries or `pi` not `P`.
    pub fn fill_standard(&self, pi_b: &[Real], pi: &mut [Real]) -> Result<(), DimensionError> {
        check_len("pi_b", pi_b.len(), self.count())?;
        self.layout.check(pi)?;
        for (a, &c) in self.independent.iter().enumerate() {
            pi[c] = pi_b[a];
        }
        for &c in &self.dependent {
            pi[c] = 0.0;
        }
        Ok(())
    }

    /// `robot` with the equivalent standard parameters of `pi_b` ([`fill_standard`](Self::fill_standard);
    /// entries outside the analysed set, e.g. the drives for [`ParameterSet::Inertial`], are
    /// `robot`'s own).
    ///
    /// # Errors
    /// When `pi_b` does not have `b` entries, `robot` is not the analysed robot's shape, or a value
    /// is not finite.
    pub fn equivalent_robot(&self, robot: &Robot, pi_b: &[Real]) -> Result<Robot, IdentError> {
        if ParameterLayout::new(robot) != self.layout {
            return Err(DimensionError {
                input: "robot: not the robot the base parameters were computed for (its parameter layout differs)",
                expected: self.layout.len(),
                got: ParameterLayout::new(robot).len(),
            }
            .into());
        }
        let mut pi = standard_parameters(robot);
        self.fill_standard(pi_b, pi.as_mut_slice())?;
        robot_with_parameters(robot, pi.as_slice())
    }
}

/// Orthonormal basis of the kept columns, grown one column at a time (classical Gram–Schmidt
/// with one reorthogonalization, "twice is enough": Giraud, Langou & Rozložník 2005).
struct Basis {
    q: Vec<DVector<Real>>,
}

impl Basis {
    /// The part of `w` orthogonal to the basis.
    fn residual(&self, w: &DVector<Real>) -> DVector<Real> {
        let mut r = w.clone();
        for _ in 0..2 {
            for q in &self.q {
                let c = q.dot(&r);
                r.axpy(-c, q, 1.0);
            }
        }
        r
    }
}

/// The base parameters of `robot`'s parameter set `set` (see the [module docs](self)).
///
/// # Errors
/// When the robot has no joint, too few states are asked for ([`IdentError::TooFewStates`]), the
/// regressor is not finite at a sampled state, or the rank decision is ambiguous
/// ([`IdentError::AmbiguousRank`]).
pub fn base_parameters(robot: &Robot, set: ParameterSet, options: &BaseOptions) -> Result<BaseParameters, IdentError> {
    let n = robot.dof();
    if n == 0 {
        return Err(IdentError::NoJoints { robot: robot.name().to_string() });
    }
    let layout = ParameterLayout::new(robot);
    let columns = match set {
        ParameterSet::Inertial => layout.inertial_range(),
        ParameterSet::All => 0..layout.len(),
    };
    let c = columns.len();
    let states = options.states.unwrap_or_else(|| (5 * c).div_ceil(n).max(50));
    let rows = n * states;
    if rows < c {
        return Err(IdentError::TooFewStates { robot: robot.name().to_string(), states, rows, columns: c });
    }
    let w = stacked_regressor(robot, columns.clone(), states, options.seed)?;

    let norms: Vec<Real> = (0..c).map(|k| w.column(k).norm()).collect();
    let r11 = norms.iter().fold(0.0_f64, |m, &v| m.max(v));
    let tolerance = rows.max(c) as Real * Real::EPSILON;
    let tol = tolerance * r11;

    // Column selection in the standard order.
    let mut basis = Basis { q: Vec::new() };
    let (mut independent, mut dependent) = (Vec::new(), Vec::new());
    let (mut smallest_kept, mut largest_dropped) = (Real::INFINITY, 0.0_f64);
    for k in 0..c {
        let col = w.column(k).into_owned();
        let r = basis.residual(&col);
        let rkk = r.norm();
        if rkk > tol {
            basis.q.push(r / rkk);
            independent.push(k);
            smallest_kept = smallest_kept.min(rkk);
        } else {
            dependent.push(k);
            largest_dropped = largest_dropped.max(rkk);
        }
    }
    let rank = w.clone().svd(false, false).rank(tol);
    if rank != independent.len() {
        return Err(IdentError::AmbiguousRank {
            robot: robot.name().to_string(),
            selected: independent.len(),
            rank,
            tolerance,
        });
    }

    // Regrouping: W_1 K = W_2.
    let (b, d) = (independent.len(), dependent.len());
    let w1 = w.select_columns(&independent);
    let w2 = w.select_columns(&dependent);
    let mut k = if b > 0 && d > 0 {
        w1.clone()
            .svd(true, true)
            .solve(&w2, 0.0)
            .map_err(|_| IdentError::NonFiniteRegressor { robot: robot.name().to_string() })?
    } else {
        DMatrix::zeros(b, d)
    };
    for (jd, &col) in dependent.iter().enumerate() {
        for (ia, &kept) in independent.iter().enumerate() {
            if k[(ia, jd)].abs() * norms[kept] < REGROUPING_CUTOFF * norms[col] || norms[col] <= tol {
                k[(ia, jd)] = 0.0;
            }
        }
    }
    let residual = if d > 0 && w2.norm() > 0.0 { (&w1 * &k - &w2).norm() / w2.norm() } else { 0.0 };

    let first = columns.start;
    let independent: Vec<usize> = independent.iter().map(|&j| first + j).collect();
    let dependent: Vec<usize> = dependent.iter().map(|&j| first + j).collect();
    let (names, expressions) = describe(&layout, &independent, &dependent, &k);
    let rel = |v: Real| if r11 > 0.0 { v / r11 } else { 0.0 };
    Ok(BaseParameters {
        layout,
        set,
        independent,
        dependent,
        k,
        names,
        expressions,
        tolerance,
        smallest_kept: if b > 0 { rel(smallest_kept) } else { 0.0 },
        largest_dropped: rel(largest_dropped),
        residual,
        states,
        rows,
    })
}

/// The regressor's columns `columns` stacked over `states` random states drawn with `seed`.
///
/// # Errors
/// When an entry is not finite.
pub fn stacked_regressor(
    robot: &Robot,
    columns: std::ops::Range<usize>,
    states: usize,
    seed: u64,
) -> Result<DMatrix<Real>, IdentError> {
    let n = robot.dof();
    let mut data = RegressorData::new(robot);
    let mut rng = SplitMix64::new(seed);
    let mut w = DMatrix::zeros(n * states, columns.len());
    for s in 0..states {
        let (q, qd, qdd) = random_state(robot, &mut rng);
        let y = regressor(robot, &mut data, &q, &qd, &qdd)?;
        w.view_mut((n * s, 0), (n, columns.len())).copy_from(&y.columns(columns.start, columns.len()));
    }
    if !w.iter().all(|v| v.is_finite()) {
        return Err(IdentError::NonFiniteRegressor { robot: robot.name().to_string() });
    }
    Ok(w)
}

/// Names and expressions of the base parameters.
fn describe(
    layout: &ParameterLayout,
    independent: &[usize],
    dependent: &[usize],
    k: &DMatrix<Real>,
) -> (Vec<String>, Vec<String>) {
    let mut names = Vec::with_capacity(independent.len());
    let mut expressions = Vec::with_capacity(independent.len());
    for (a, &c) in independent.iter().enumerate() {
        let regrouped = (0..dependent.len()).any(|j| k[(a, j)] != 0.0);
        let (letters, number) = layout.name_parts(c);
        names.push(if regrouped { format!("{letters}R{number}") } else { layout.name(c) });
        let mut e = layout.name(c);
        for (j, &dc) in dependent.iter().enumerate() {
            let v = k[(a, j)];
            if v == 0.0 {
                continue;
            }
            e.push_str(if v < 0.0 { " - " } else { " + " });
            e.push_str(&term(layout, dc, v));
        }
        expressions.push(e);
    }
    (names, expressions)
}

/// `|v|·NAME` of parameter `c`: `NAME` when `|v|` prints as 1, else `0.25*NAME`.
fn term(layout: &ParameterLayout, c: usize, v: Real) -> String {
    let mag = coefficient(v.abs());
    if mag == "1" { layout.name(c) } else { format!("{mag}*{}", layout.name(c)) }
}

/// A coefficient rounded to 12 significant digits and printed in the shortest form that reads
/// back as the rounded value (`0.25`, `0.18645124`, `1.5e-5`).
pub fn coefficient(v: Real) -> String {
    let rounded: Real = format!("{v:.11e}").parse().unwrap_or(v);
    let a = rounded.abs();
    if a != 0.0 && !(1e-4..1e6).contains(&a) { format!("{rounded:e}") } else { format!("{rounded}") }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn coefficients_print_shortest() {
        assert_eq!(coefficient(0.25000000000000006), "0.25");
        assert_eq!(coefficient(0.4318 * 0.4318), "0.18645124");
        assert_eq!(coefficient(1.0 - 1e-15), "1");
        assert_eq!(coefficient(1.5e-5), "1.5e-5");
        assert_eq!(coefficient(2.0 / 3.0), "0.666666666667");
        assert_eq!(coefficient(12345678.9), "1.23456789e7");
    }
}
