//! Contact wrench identification, line of action and contact point from the momentum residual.
//!
//! Sources: seed 001 ("Contact point isolation", "Contact wrench identification"); Haddadin,
//! De Luca, Albu-Schäffer, "Robot collisions: a survey on detection, isolation, and
//! identification", IEEE T-RO 33(6), 2017, §VI; Magrini, Flacco, De Luca, "Estimation of contact
//! forces using a virtual force sensor", ICRA 2014 (the line of action and its intersection with
//! the link surface); seed 003 §III-A (the "pushing" intersection on a cylindrical link).
//!
//! With the residual `r ≈ τ_ext` (`n`, N·m) after a contact isolated on body `i` (see
//! [`isolation`](super::isolation)):
//!
//! 1. **Wrench at the body origin** — `F̂_i = (J_iᵀ)^# r` with `J_i` the `6 × n` Jacobian of body
//!    `i`'s origin (rows `[v; ω]`, world axes), so `F̂_i = [f̂; m̂]` is the force (N) and the moment
//!    about the body origin (N·m), world axes. Solved as the (weighted, damped) normal equations
//!    `(J_i W J_iᵀ + λ² I₆) F̂ = J_i W r` through the eigen-decomposition of the `6 × 6` matrix
//!    `J_i W J_iᵀ = V Σ² Vᵀ`: components with `σ_k ≤ tol · σ_max` are dropped (the rank used), the
//!    others are scaled by `1 / (σ_k² + λ²)`; `λ` is fixed or adaptive (Nakamura & Hanafusa 1986;
//!    Chiaverini 1997: `λ² = (1 − (σ_min/ε)²) λ_max²` when the smallest retained singular value
//!    `σ_min < ε`, else 0). Each kept component is `σ_k (u_kᵀ W^{1/2} r) / (σ_k² + λ²)`, at most
//!    `|u_kᵀ W^{1/2} r| / (2λ)`, so with `λ > 0` the estimate stays bounded (`‖F̂‖ ≤ ‖W^{1/2} r‖ / 2λ`)
//!    however small `σ_k` gets. A link `i < 6` has `rank J_i ≤ i`: the minimum-norm solution is returned and
//!    the rank says how much of the wrench is observable (seed 001: "ρ(J) = 4" on YuMi's link 4).
//! 2. **Line of action** — a point force `f` at `⁰r_{i,c}` (offset from the body origin, world axes)
//!    gives `m = ⁰r_{i,c} × f = Sᵀ(f) ⁰r_{i,c}`; `Sᵀ(f)` has rank 2, so the solutions form the line
//!    `⁰r_{i,c} = ⁰r_{i,d} + λ f/‖f‖` with `⁰r_{i,d} = (Sᵀ(f̂))^# m̂ = f̂ × m̂ / ‖f̂‖²`, its point
//!    closest to the body origin (seed 001 eq. for `⁰r_{i,d}`; seed 003 eqs. (11)–(12)). The part
//!    `m̂ · f̂ / ‖f̂‖` of the moment along the force cannot come from a point force and is reported.
//! 3. **Contact point** — the line, expressed in the body frame, is intersected with the body's
//!    collision shapes (box, cylinder, capsule, sphere, in [`Collision::body_x_shape`](crate::model::Collision::body_x_shape) frames).
//!    Moving along `f̂`, the line enters the (convex) shape at `λ_in` and leaves at `λ_out`; at the
//!    entry the force points into the body, so `λ_in` is the pushing solution (seed 003: "choose
//!    the pushing solution"); over several shapes the smallest `λ_in` (the first surface met) is
//!    taken. When the line misses every shape the surface point closest to the line is returned,
//!    flagged [`PointKind::ClosestToLine`]; meshes are not supported and, with no other shape, the
//!    line's foot is returned flagged [`PointKind::Unsupported`].
//! 4. **Force at a known point** — `f̂ = (J_cᵀ)^# r` with `J_c` the `3 × n` linear rows of the
//!    point's Jacobian (force without moment, seed 001 "Contact wrench identification"), solved as
//!    in 1 with a `3 × 3` system; the fit error `‖r − J_cᵀ f̂‖²_W` is returned too.
//!
//! # Layout
//!
//! * `solve.rs` — the damped, truncated pseudo-inverses ([`InverseConfig`]) and the normal
//!   equations of a body Jacobian ([`NormalEquations`]), step 1 and 4;
//! * `line.rs` — the line of action ([`LineOfAction`]) and its contact point ([`intersect`]),
//!   steps 2 and 3;
//! * `geometry.rs` — the queries on the primitive shapes they use ([`line_interval`],
//!   [`closest_surface_point`], …);
//! * `estimator.rs` — [`ContactEstimator`], the preallocated workspace that runs the chain.
//!
//! Every call is allocation-free given a [`ContactEstimator`] built once for `n` joints: the
//! `n`-dependent Jacobian lives in a preallocated `DMatrix`, the rest is fixed-size `nalgebra`.
//! Nothing panics on bad input: lengths and finiteness are checked and reported as
//! [`ContactError`]. Finite inputs so large that the normal equations or an estimate overflow
//! (a residual of `1e200` N·m, a point `1e300` m away) are refused the same way, so every
//! estimate returned is finite (but for `InverseInfo::condition`, `∞` at rank 0).

mod estimator;
mod geometry;
mod line;
mod solve;

pub use estimator::{ContactEstimator, ForceEstimate, Localization, WrenchEstimate};
pub use geometry::{
    MAX_EXTENT, bounding_radius, check_collisions, closest_surface_point, is_supported, line_interval,
    project_to_surface, signed_distance,
};
pub use line::{ContactPoint, LineOfAction, PointKind, intersect};
pub use solve::{Damping, InverseConfig, InverseInfo, NormalEquations};
pub(crate) use solve::{normal_equations_from, solve3};

use super::ObserverError;
use crate::algorithms::DimensionError;
use crate::spatial::Real;

/// Why an estimate could not be computed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ContactError {
    /// A wrong length or a non-finite input.
    #[error(transparent)]
    Input(#[from] ObserverError),
    /// The symmetric eigen-decomposition of the normal matrix did not converge.
    #[error("the eigen-decomposition of the normal matrix did not converge")]
    Decomposition,
    /// The estimated force is (numerically) zero: there is no line of action.
    #[error("the estimated force {norm:.3e} N is below the minimum {min:.3e} N: no line of action")]
    NoForce {
        /// `‖f̂‖` (N).
        norm: Real,
        /// The configured minimum (N).
        min: Real,
    },
    /// The body has no box, cylinder, capsule or sphere (meshes are not supported).
    #[error("no supported collision shape (box, cylinder, capsule, sphere)")]
    NoGeometry,
    /// A collision shape has a size outside `[0, MAX_EXTENT]`, an offset beyond [`MAX_EXTENT`] or
    /// a rotation entry outside `[−1, 1]` (NaN and ∞ included).
    ///
    /// Occurs with a hand-built [`Collision`](crate::model::Collision) or a robot file whose
    /// geometry has such a value; correct the shape at `index` of the list passed.
    #[error(
        "collision shape {index}: a size outside [0, 1e6] m, an offset beyond 1e6 m or a rotation entry \
         outside [-1, 1] (or not finite)"
    )]
    InvalidShape {
        /// Index of the shape in the list passed.
        index: usize,
    },
    /// A configuration value is out of range.
    #[error("invalid configuration: {0}")]
    Config(&'static str),
}

impl From<DimensionError> for ContactError {
    fn from(e: DimensionError) -> Self {
        ContactError::Input(ObserverError::Dimension(e))
    }
}

impl From<crate::dynamics::NonFinite> for ContactError {
    fn from(e: crate::dynamics::NonFinite) -> Self {
        ContactError::Input(e.into())
    }
}
