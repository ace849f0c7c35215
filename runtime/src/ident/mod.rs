//! Dynamic identification: the standard parameter vector `π` of a robot, the regressors that make
//! the dynamics linear in it, and the base (identifiable) parameters.
//!
//! # The standard parameters
//!
//! For a [`Robot`](crate::Robot) with `n = robot.dof()` joints and `n_b = robot.bodies().len()`
//! moving bodies (body `j` is moved by joint `j`; links fixed to it are already merged in), `π` has
//! `P = 10 n_b + 3 n` entries ([`params::ParameterLayout`]):
//!
//! | entries | names | meaning |
//! |---|---|---|
//! | `10 j .. 10 j + 10` | `XXj YYj …`: `XX XY XZ YY YZ ZZ MX MY MZ M` | body `j`'s rotational inertia about its frame origin ([`Inertia::i_o`](crate::spatial::Inertia)), first moment `h = m c`, mass, in body `j`'s frame |
//! | `10 n_b + i` | `IAi` | rotor inertia reflected on joint `i` ([`Drive::rotor_inertia`](crate::model::Drive)): `IA_i q̈_i` |
//! | `10 n_b + n + i` | `FVi` | viscous friction: `FV_i q̇_i` |
//! | `10 n_b + 2n + i` | `FSi` | Coulomb friction: `FS_i sign(q̇_i)`, `sign(0) = 0` |
//!
//! The names are openSYMORO's (Khalil & Creusot, "SYMORO+: a system for the symbolic modelling of
//! robots", Robotica 15(2), 1997; Khalil & Dombre, *Modeling, Identification and Control of
//! Robots*, 2002, ch. 9) with the 1-based joint number, e.g. `XX1 … M1 XX2 … M7 IA1 … FS7`.
//!
//! With them the inverse dynamics is linear (Atkeson, An & Hollerbach, "Estimation of inertial
//! parameters of manipulator loads and links", IJRR 5(3), 1986; Khalil & Dombre 2002, ch. 12):
//!
//! `τ = Y(q, q̇, q̈) π = RNEA(q, q̇, q̈) + FV q̇ + FS sign(q̇)` (RNEA with gravity and with the
//! rotor inertias, `M(q)` holding `diag IA`, [`crate::algorithms::rnea`]),
//!
//! and so are the momentum observer's terms, `p = M(q) q̇ = Y_p(q, q̇) π` and
//! `β = g(q) − Sᵀ(q, q̇) q̇ = Y_β(q, q̇) π` (the friction `FV q̇ + FS sign(q̇)` is `Y`'s own columns) ([`regressor`]).
//! Not every entry of `π` is identifiable from joint torques: [`base`] finds the base parameters,
//! the independent linear combinations (Gautier's numeric method).
//!
//! # Modules
//!
//! | module | what |
//! |---|---|
//! | [`params`] | the layout and names of `π`, `π` of a robot, a robot from `π`, physical consistency |
//! | [`regressor`] | the numeric regressors `Y`, `Y_p`, `Y_β` by the Newton–Euler recursion, on preallocated [`regressor::RegressorData`] |
//! | [`base`] | base parameters: independent columns, regrouping `π_b = π_1 + K π_2`, expressions, the base regressor |
//! | [`friction`] | step 1 of seed 002 (Vorndamme et al., IROS 2016, §II-D): viscous and Coulomb friction per joint from constant-velocity runs |
//! | [`excitation`] | trajectories for identification: optimized finite Fourier series within the joint limits, at rest at `t = 0` (Swevers et al. 1997), and the constant-velocity runs of the friction step |
//! | [`estimate`] | step 2 (seed 002, eqs. (14)–(19)): the base parameters by weighted least squares on the friction-corrected torques, or friction and base parameters together; standard deviations, condition number, fit |
//! | [`identify`] | the pipeline from logged joint data: derivatives, decimation, the stacked base regressor, two-step (alternating with the friction) or one-step, validation fit |
//!
//! The estimators take plain matrices (the stacked regressor, the torques, the velocities),
//! independent of how the regressor was computed.

pub mod base;
pub mod estimate;
pub mod excitation;
pub mod friction;
pub mod identify;
pub mod params;
pub mod regressor;

pub use base::{BaseOptions, BaseParameters, ParameterSet, base_parameters};
pub use params::{
    ParameterKind, ParameterLayout, Violation, physical_consistency, robot_with_parameters, standard_parameters,
};
pub use regressor::RegressorData;

use crate::dynamics::DimensionError;

/// Why an identification computation failed.
///
/// Every variant says what was wrong and what to change.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum IdentError {
    /// A vector or matrix argument has the wrong size (e.g. a `π` that is not `P` long).
    #[error(transparent)]
    Dimension(#[from] DimensionError),
    /// Building a robot from a parameter vector failed.
    #[error(transparent)]
    Model(#[from] crate::ModelError),
    /// An entry of a parameter vector is not finite.
    #[error("parameter {name} (entry {index} of π) is {value}; give finite parameter values")]
    NonFinite {
        /// The parameter's name, e.g. `XX2`.
        name: String,
        /// Its index in `π`.
        index: usize,
        /// The value.
        value: crate::spatial::Real,
    },
    /// The regressor evaluated to a non-finite number (a state or a model with infinities).
    #[error("the regressor has a non-finite entry at a sampled state of {robot}; check the robot's numbers")]
    NonFiniteRegressor {
        /// The robot's name.
        robot: String,
    },
    /// The robot has nothing to identify.
    #[error(
        "{robot} has no moving joint, so it has no dynamic parameters; give a robot with at least one moving joint"
    )]
    NoJoints {
        /// The robot's name.
        robot: String,
    },
    /// The stacked regressor has fewer rows than the analysed columns, so it cannot show their rank.
    #[error(
        "{states} random states of {robot} give {rows} rows for {columns} parameters; the rank needs at least as many \
         rows as parameters: sample more states (or leave their number to the default)"
    )]
    TooFewStates {
        /// The robot's name.
        robot: String,
        /// The states asked for.
        states: usize,
        /// Rows of the stacked regressor (`n ·` states).
        rows: usize,
        /// Columns analysed.
        columns: usize,
    },
    /// The rank decision is not clear-cut: the column-by-column selection and the singular values
    /// of the stacked regressor disagree on the number of independent columns.
    #[error(
        "the number of base parameters of {robot} is ambiguous: the column selection keeps {selected} columns but the \
         singular values give rank {rank} (tolerance {tolerance:e}); sample more states or check for nearly \
         redundant joints"
    )]
    AmbiguousRank {
        /// The robot's name.
        robot: String,
        /// Columns kept by the selection in standard order.
        selected: usize,
        /// Numerical rank from the singular values.
        rank: usize,
        /// The relative tolerance used.
        tolerance: crate::spatial::Real,
    },
}
