//! Trajectories for identification: optimized excitation by finite Fourier series, and the
//! constant-velocity runs of the friction step.
//!
//! # Excitation: finite Fourier series
//!
//! Each joint follows a finite Fourier series of `L` harmonics of the fundamental `ω_f = 2π/T`
//! (Swevers, Ganseman, Tükel, De Schutter & Van Brussel, "Optimal robot excitation and
//! identification", IEEE T-RA 13(5), 1997, their trajectory parametrization):
//!
//! ```text
//! q_i(t) = q_i0 + Σ_{l=1..L} a_il/(ω_f l) sin(ω_f l t) − b_il/(ω_f l) cos(ω_f l t)
//! q̇_i(t) = Σ_l a_il cos(ω_f l t) + b_il sin(ω_f l t)
//! q̈_i(t) = Σ_l −a_il ω_f l sin(ω_f l t) + b_il ω_f l cos(ω_f l t)
//! ```
//!
//! periodic with period `T`, so a log of several periods can be averaged and its derivatives are
//! known in closed form ([`FourierTrajectory`]). The optimizer ([`optimize_excitation`]) chooses
//! `q_i0`, `a_il`, `b_il` under these constraints:
//!
//! * **At rest at `t = 0`** (and so at every `t = kT`): `q̇_i(0) = Σ_l a_il = 0` and
//!   `q̈_i(0) = ω_f Σ_l l b_il = 0`, by eliminating the first harmonic, `a_i1 = −Σ_{l≥2} a_il`,
//!   `b_i1 = −Σ_{l≥2} l b_il`. The free coefficients are `a_il`, `b_il` for `l = 2..L` (so
//!   `L ≥ 2`), and the trajectory starts and ends at `q(0)` with zero velocity and acceleration: a
//!   robot brought to `q(0)` runs it from standstill.
//! * **Within the joint limits** ([`joint_windows`]): positions within the robot's limits less a
//!   margin, `|q̇_i|` within the velocity limit (the robot file's, e.g. URDF `<limit velocity>`,
//!   or a smaller user value), `|q̈_i|` within an acceleration limit (a user value, default
//!   [`DEFAULT_ACCELERATION_LIMIT`]). They hold at every time, not only at samples
//!   ([`FourierTrajectory::extents`]): a trigonometric polynomial `p` of degree `L` sampled at `M`
//!   equally spaced points of its period satisfies Bernstein's inequality `‖p'‖∞ ≤ L ω_f ‖p‖∞`
//!   (for trigonometric polynomials; Zygmund, *Trigonometric Series*, 3rd ed. 2002), so between two grid
//!   points it moves by at most `(π L / M) ‖p‖∞` and `‖p‖∞ ≤ max_k |p(t_k)| / (1 − π L / M)`; with
//!   `M = 128 L` the bounds exceed the sampled extremes by 2.5 % at most.
//! * **Feasibility by scaling**: the motion of joint `i` about its offset is linear in its
//!   coefficients, so a candidate whose bounds exceed a limit is scaled down (all of joint `i`'s
//!   coefficients by one factor, the largest that meets its position range, velocity and
//!   acceleration limits), and the offset `q_i0` is placed within what the range leaves (a free
//!   variable `c_i`: `q_i0 = lo' + (hi' − lo') (1 − cos c_i)/2` over the admissible interval
//!   `[lo', hi']`). Every candidate the optimizer sees is thus feasible.
//!
//! **Criterion** ([`Criterion`]): the condition number of the stacked base regressor
//! `W = [Y_b(t_1); …; Y_b(t_N)]` at `N` equally spaced samples of one period (Gautier & Khalil,
//! "Exciting trajectories for the identification of base inertial parameters of robots", IJRR
//! 11(4), 1992: cond(W); Swevers et al. 1997, §IV), with `Y_b` the numeric regressor
//! ([`super::regressor`]) restricted to the independent columns of [`super::base`] — of the
//! inertial parameters alone, or of all of `π` (rotor inertia and friction columns included,
//! [`ParameterSet::All`](super::ParameterSet)). Also offered: the condition number with
//! unit-norm columns (independent of the parameters' units) and Swevers' d-optimality,
//! `−log det(WᵀW) / 2 = −Σ log σ_k`.
//!
//! **Optimizer** (derivative-free, seeded, deterministic): [`ExcitationOptions::starts`] random
//! starting points (coefficients drawn uniformly, scaled to the limits), each followed by the
//! Nelder–Mead simplex method with the dimension-adapted coefficients of Gao & Han
//! ("Implementing the Nelder–Mead simplex algorithm with adaptive parameters", Comput. Optim.
//! Appl. 51, 2012: reflection 1, expansion `1 + 2/d`, contraction `0.75 − 1/(2d)`, shrink
//! `1 − 1/d` in `d` dimensions), restarted from its best point when the simplex collapses, within
//! an equal share of [`ExcitationOptions::max_evaluations`]. The result reports the criterion of
//! the first random start and of the optimum, the evaluations and the time.
//!
//! # Friction: constant-velocity runs
//!
//! [`friction_runs`] writes the runs of step 1 of the two-step identification (seed 002:
//! Vorndamme, Schappler, Tödtheide & Haddadin, IROS 2016, §II-D-2; [`super::friction`]): one joint moves at a time while the others hold a
//! configuration; each moving joint sweeps its range at several speeds in both directions, each
//! sweep a trapezoidal velocity profile (a ramp at the acceleration limit, a plateau of
//! [`FrictionRunOptions::plateau`] seconds, a ramp down) with rests between sweeps. The plateaus
//! are long and steady enough for [`identify_friction`](super::friction::identify_friction) with
//! its default [`FrictionOptions`](super::friction::FrictionOptions).
//!
//! # Example
//!
//! ```
//! use resgen_runtime::ident::excitation::{ExcitationOptions, optimize_excitation};
//! use resgen_runtime::parse::dh;
//!
//! let robot = dh::from_str(r#"
//! name = "planar2r"
//! convention = "modified"
//! gravity = [0.0, -9.81, 0.0]
//! [[link]]
//! joint = "revolute"
//! a = 0.0
//! alpha = 0.0
//! d = 0.0
//! mass = 1.0
//! com = [0.2, 0.0, 0.0]
//! limits = [-2.0, 2.0]
//! [[link]]
//! joint = "revolute"
//! a = 0.5
//! alpha = 0.0
//! d = 0.0
//! mass = 1.0
//! com = [0.2, 0.0, 0.0]
//! limits = [-2.0, 2.0]
//! "#, "planar2r.toml")?;
//! let options = ExcitationOptions { harmonics: 3, max_evaluations: 200, ..ExcitationOptions::default() };
//! let excitation = optimize_excitation(&robot, &options)?;
//! assert!(excitation.optimized.condition < excitation.initial.condition);
//! let (_, qd, qdd) = excitation.trajectory.state(0.0);
//! assert!(qd.iter().chain(&qdd).all(|v| v.abs() < 1e-12));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod fourier;
mod optimize;
mod runs;

pub use fourier::{Extent, FourierTrajectory, GRID_PER_HARMONIC};
pub use optimize::{
    Criterion, Excitation, ExcitationOptions, MAX_HARMONICS, Score, optimize_excitation, score, stacked_base_regressor,
};
pub use runs::{FrictionRunOptions, FrictionRuns, JointRun, Plateau, friction_runs};

use super::IdentError;
use super::estimate::EstimateError;
use crate::Robot;
use crate::dynamics::DimensionError;
use crate::model::JointKind;
use crate::sim::TrajectoryError;
use crate::spatial::Real;

/// Velocity limit of a joint whose robot file gives none (and with no user value): 1 rad/s for a
/// rotational joint; prismatic joints take a fifth of it, in m/s.
pub const DEFAULT_VELOCITY_LIMIT: Real = 1.0;
/// Acceleration limit when the user gives none: 5 rad/s² for a rotational joint; prismatic joints
/// take a fifth of it, in m/s².
pub const DEFAULT_ACCELERATION_LIMIT: Real = 5.0;
/// Half-width of the position range of a joint whose robot file gives no limits (a continuous
/// joint, or a URDF's placeholder `lower = upper`): ±π rad about 0 (prismatic: ±0.2 π m), as the
/// base parameters' random states ([`crate::sample_models::random_state`]).
pub const DEFAULT_HALF_RANGE: Real = std::f64::consts::PI;

/// The most samples of a trajectory of `dof` joints: its CSV (about 24 bytes a value, `1 + 3 dof`
/// values a row) stays within the size limit of a trajectory file
/// ([`Kind::Trajectory`](crate::input::Kind::Trajectory), 256 MiB), so it can be read back.
pub fn max_samples(dof: usize) -> usize {
    (crate::input::Kind::Trajectory.limit() as usize) / (24 * (1 + 3 * dof))
}

/// The effective limits of one joint for a generated trajectory.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointWindow {
    /// Lowest position (rad or m): the robot's lower limit plus the margin.
    pub lower: Real,
    /// Highest position: the upper limit less the margin.
    pub upper: Real,
    /// Largest `|q̇|` (rad/s or m/s).
    pub velocity: Real,
    /// Largest `|q̈|` (rad/s² or m/s²).
    pub acceleration: Real,
    /// Whether the position range comes from the robot file (`false`: [`DEFAULT_HALF_RANGE`]).
    pub limited: bool,
}

impl JointWindow {
    /// The middle of the position range.
    pub fn center(&self) -> Real {
        0.5 * (self.lower + self.upper)
    }

    /// The width of the position range.
    pub fn width(&self) -> Real {
        self.upper - self.lower
    }
}

/// Why a trajectory could not be generated.
///
/// Every variant says what was wrong and what to change.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ExcitationError {
    /// The robot has no moving joint.
    #[error("{robot} has no moving joint, so there is nothing to excite; give a robot with at least one moving joint")]
    NoJoints {
        /// The robot's name.
        robot: String,
    },
    /// An option is not finite or out of its range.
    #[error("excitation option `{option}` = {value} {problem}")]
    InvalidOption {
        /// The option.
        option: &'static str,
        /// The value given.
        value: Real,
        /// What is wrong and what is accepted.
        problem: &'static str,
    },
    /// A joint's position range is empty once the margin is taken from both limits.
    #[error(
        "joint {} \"{name}\": its limits [{lower}, {upper}] leave no range inside a margin of {margin}; give a smaller \
         margin or wider limits",
        joint + 1
    )]
    InfeasibleLimits {
        /// Joint index (0-based; shown 1-based).
        joint: usize,
        /// The joint's name.
        name: String,
        /// Its lower limit.
        lower: Real,
        /// Its upper limit.
        upper: Real,
        /// The margin.
        margin: Real,
    },
    /// A joint's range or velocity limit does not allow two distinct plateau speeds of at least
    /// the least speed.
    #[error(
        "joint {} \"{name}\": the fastest plateau that fits its range ({room} wide) and velocity limit is {top_speed} \
         (rad/s or m/s), not above the least speed {min_speed}; give a shorter plateau, a smaller margin, a higher \
         velocity or acceleration limit, or a lower least speed",
        joint + 1
    )]
    RangeTooSmall {
        /// Joint index (0-based; shown 1-based).
        joint: usize,
        /// The joint's name.
        name: String,
        /// The room the joint has about its hold position (rad or m).
        room: Real,
        /// The fastest plateau speed that fits.
        top_speed: Real,
        /// [`FrictionRunOptions::min_speed`].
        min_speed: Real,
    },
    /// A hold position is outside its joint's range.
    #[error("joint {} \"{name}\": hold position {value} is outside [{lower}, {upper}]; give a position within the limits less the margin", joint + 1)]
    HoldOutOfRange {
        /// Joint index (0-based; shown 1-based).
        joint: usize,
        /// The joint's name.
        name: String,
        /// The hold position given.
        value: Real,
        /// The range's lower end.
        lower: Real,
        /// The range's upper end.
        upper: Real,
    },
    /// A coefficient or offset of a Fourier series is not finite.
    #[error("Fourier coefficient {what} of joint {} is {value}; give finite coefficients", joint + 1)]
    NonFiniteCoefficient {
        /// `q0`, `a` or `b` with its harmonic, e.g. `a[3]`.
        what: String,
        /// Joint index (0-based; shown 1-based).
        joint: usize,
        /// The value.
        value: Real,
    },
    /// The sampled trajectory would have more samples than a trajectory file holds.
    #[error(
        "the trajectory would have {samples} samples, more than {max} (the size limit of a trajectory file); give a \
         longer sample time or a shorter duration"
    )]
    TooManySamples {
        /// Samples asked for.
        samples: Real,
        /// [`max_samples`].
        max: usize,
    },
    /// A size does not fit (a hold configuration or a series of another robot).
    #[error(transparent)]
    Dimension(#[from] DimensionError),
    /// The base parameters or the regressor failed.
    #[error(transparent)]
    Ident(#[from] IdentError),
    /// The condition of the stacked regressor could not be computed.
    #[error(transparent)]
    Estimate(#[from] EstimateError),
    /// The samples do not form a trajectory (cannot occur for checked options).
    #[error(transparent)]
    Trajectory(#[from] TrajectoryError),
}

/// Checks that `value` is finite and positive.
pub(super) fn positive(option: &'static str, value: Real) -> Result<Real, ExcitationError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(ExcitationError::InvalidOption { option, value, problem: "must be a finite number > 0" })
    }
}

/// Checks that `value` is finite and not negative.
pub(super) fn non_negative(option: &'static str, value: Real) -> Result<Real, ExcitationError> {
    if value.is_finite() && value >= 0.0 {
        Ok(value)
    } else {
        Err(ExcitationError::InvalidOption { option, value, problem: "must be a finite number >= 0" })
    }
}

/// The effective limits of every joint of `robot` (see the [module docs](self)):
///
/// * positions: the robot's limits less `margin` at both ends, when the robot gives finite limits
///   with `lower < upper`; otherwise `±DEFAULT_HALF_RANGE` (prismatic: `±0.2 DEFAULT_HALF_RANGE`)
///   about 0, without margin;
/// * velocity: the smaller of the robot's limit (when positive; a URDF's 0 is its exporters'
///   "not given") and `velocity_limit`; with neither, [`DEFAULT_VELOCITY_LIMIT`] (prismatic: a
///   fifth);
/// * acceleration: `acceleration_limit`, or [`DEFAULT_ACCELERATION_LIMIT`] (prismatic: a fifth).
///
/// User values apply to every joint in its own unit (rad or m).
///
/// # Errors
/// [`ExcitationError::NoJoints`], [`ExcitationError::InvalidOption`] for a negative or non-finite
/// margin or a limit that is not positive and finite, [`ExcitationError::InfeasibleLimits`] naming
/// the first joint whose range the margin closes.
pub fn joint_windows(
    robot: &Robot,
    margin: Real,
    velocity_limit: Option<Real>,
    acceleration_limit: Option<Real>,
) -> Result<Vec<JointWindow>, ExcitationError> {
    if robot.dof() == 0 {
        return Err(ExcitationError::NoJoints { robot: robot.name().to_string() });
    }
    non_negative("margin", margin)?;
    let velocity_limit = velocity_limit.map(|v| positive("velocity_limit", v)).transpose()?;
    let acceleration_limit = acceleration_limit.map(|v| positive("acceleration_limit", v)).transpose()?;
    let mut out = Vec::with_capacity(robot.dof());
    for (i, j) in robot.joints().iter().enumerate() {
        let unit = if j.kind == JointKind::Prismatic { 0.2 } else { 1.0 };
        let limits = j.limits.filter(|l| l.lower.is_finite() && l.upper.is_finite() && l.lower < l.upper);
        let (lower, upper, limited) = match limits {
            Some(l) => {
                let (lower, upper) = (l.lower + margin, l.upper - margin);
                if lower >= upper {
                    return Err(ExcitationError::InfeasibleLimits {
                        joint: i,
                        name: j.name.clone(),
                        lower: l.lower,
                        upper: l.upper,
                        margin,
                    });
                }
                (lower, upper, true)
            }
            None => (-DEFAULT_HALF_RANGE * unit, DEFAULT_HALF_RANGE * unit, false),
        };
        let file_velocity = j.limits.and_then(|l| l.velocity).filter(|v| v.is_finite() && *v > 0.0);
        let velocity = match (file_velocity, velocity_limit) {
            (Some(a), Some(b)) => a.min(b),
            (Some(a), None) | (None, Some(a)) => a,
            (None, None) => DEFAULT_VELOCITY_LIMIT * unit,
        };
        let acceleration = acceleration_limit.unwrap_or(DEFAULT_ACCELERATION_LIMIT * unit);
        out.push(JointWindow { lower, upper, velocity, acceleration, limited });
    }
    Ok(out)
}
