//! The contact particle filter (CPF): the contact point on the isolated link's surface as the
//! posterior of a particle filter whose measurement is the momentum residual.
//!
//! Sources: Manuelli & Tedrake, "Localizing external contact using proprioceptive sensors: the
//! Contact Particle Filter", IROS 2016 (the CPF; friction-cone constrained force fit); seed 003
//! (Zurlo, Heitmann, Morlock, De Luca), §III-B and Algorithm 1: particles on the surface of the
//! link, initialized around the pseudo-inverse estimate of [`contact`](super::contact), 150
//! particles updated at 20 Hz; Thrun, Burgard & Fox, *Probabilistic Robotics* (2005), §4.3
//! (importance resampling; the low-variance, i.e. systematic, sampler of Table 4.4).
//!
//! State of particle `m`: a point `x^[m]` on the surface of one of the body's collision shapes
//! (body frame, m), with its outward normal. One [`update`](ContactParticleFilter::update) with the
//! configuration `q` and the residual `r ≈ τ_ext` (`n`, N·m):
//!
//! 1. **Motion model** (seed 003 eq. (14)): random walk `x ← x + N(0, σ_motion² I₃)`, then
//!    projection back onto the nearest surface point of the body's shapes.
//! 2. **Measurement model** (seed 003 eqs. (15)–(18); Manuelli & Tedrake eq. (9)): with
//!    `W = Σ_meas⁻¹ = diag(1/σ_i²)`, the force that best explains `r` at the particle,
//!    `f^[m] = argmin ‖r − J_c(q, x^[m])ᵀ f‖²_W`, either unconstrained (the weighted
//!    pseudo-inverse, eq. (17)), constrained to push (`f · n ≤ 0`, exact single-constraint
//!    solution), or constrained to a polyhedral friction cone (`f = Σ α_k d_k`, `α ≥ 0`,
//!    non-negative least squares by projected Gauss–Seidel); the weight is multiplied by the
//!    Gaussian likelihood `exp(−½ cost)`. `J_c = [I₃, −S(ρ)] J_o` is built from the body-origin
//!    Jacobian `J_o` once per update (`ρ` the point's world offset from the body origin), so each
//!    particle costs `O(1)` in `n`.
//! 3. **Estimate**: weighted mean of the particles projected onto the surface, or the particle of
//!    largest weight; the force is re-fitted at the estimated point.
//! 4. **Importance resampling**: systematic resampling when the effective sample size
//!    `1 / Σ w²` falls below `resample_threshold · N`.
//!
//! The configuration and the results are defined here; `filter.rs` holds
//! [`ContactParticleFilter`], `fit.rs` the force fits of step 2 under each [`ForceConstraint`].
//!
//! Randomness comes from a seeded [`SplitMix64`](crate::rng::SplitMix64), so a run is reproducible. After construction,
//! [`initialize`](ContactParticleFilter::initialize) and `update` allocate nothing.

mod filter;
mod fit;

pub use filter::ContactParticleFilter;

use super::contact::InverseConfig;
use crate::spatial::{Real, Vec3};

/// Maximum number of edges of the polyhedral friction cone.
pub const MAX_CONE_EDGES: usize = 8;

/// Constraint on the force fitted at a particle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ForceConstraint {
    /// None: the weighted pseudo-inverse of seed 003 eq. (17).
    Free,
    /// The force pushes into the surface: `f · n ≤ 0` (`n` outward).
    Push,
    /// The force lies in the polyhedral friction cone with `edges` generators
    /// `d_k = −n + μ t_k` (Manuelli & Tedrake 2016); `3 ≤ edges ≤` [`MAX_CONE_EDGES`].
    FrictionCone {
        /// Friction coefficient `μ`.
        mu: Real,
        /// Number of generators.
        edges: usize,
    },
}

/// Which particle statistic is reported as the contact point.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EstimateMode {
    /// Weighted mean of the particles, projected onto the surface.
    WeightedMean,
    /// The particle of largest weight.
    Best,
}

/// Configuration of a [`ContactParticleFilter`].
#[derive(Clone, Debug, PartialEq)]
pub struct CpfConfig {
    /// Number of particles `N` (seed 003: 150).
    pub particles: usize,
    /// Standard deviation of the random walk per update (m).
    pub motion_std: Real,
    /// Standard deviation of the initial cloud around the prior point (m).
    pub init_std: Real,
    /// Residual noise standard deviation per joint `σ_i` (N·m or N), length `n`: the likelihood is
    /// `exp(−½ Σ_i (r_i − (J_cᵀ f)_i)² / σ_i²)`.
    pub measurement_std: Vec<Real>,
    /// Resample when the effective sample size is below this fraction of `N` (`0..=1`).
    pub resample_threshold: Real,
    /// Constraint on the fitted force.
    pub constraint: ForceConstraint,
    /// Pseudo-inverse settings of the unconstrained `3 × 3` fit.
    pub inverse: InverseConfig,
    /// Reported estimate.
    pub estimate: EstimateMode,
    /// Seed of the generator.
    pub seed: u64,
}

impl CpfConfig {
    /// `n` joints with residual noise `sigma` each: 150 particles, 5 mm random walk, 2 cm initial
    /// spread, resampling below `N/2`, pushing forces, weighted-mean estimate, seed 1.
    pub fn new(n: usize, sigma: Real) -> Self {
        CpfConfig {
            particles: 150,
            motion_std: 0.005,
            init_std: 0.02,
            measurement_std: vec![sigma; n],
            resample_threshold: 0.5,
            constraint: ForceConstraint::Push,
            inverse: InverseConfig::default(),
            estimate: EstimateMode::WeightedMean,
            seed: 1,
        }
    }
}

/// One contact hypothesis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Particle {
    /// Point on the surface (body frame, m).
    pub point: Vec3,
    /// Outward unit normal there (body frame).
    pub normal: Vec3,
    /// Index of the shape in the filter's [`collisions`](ContactParticleFilter::collisions).
    pub shape: usize,
    /// Force fitted at the last update (N, world axes).
    pub force: Vec3,
    /// `‖r − J_cᵀ f‖²_W` at the last update.
    pub cost: Real,
    /// Normalized importance weight.
    pub weight: Real,
}

/// The filter's output after an update.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CpfEstimate {
    /// Estimated contact point (body frame, m).
    pub point_body: Vec3,
    /// The same point in world coordinates (m).
    pub point_world: Vec3,
    /// Outward normal at the point (body frame).
    pub normal_body: Vec3,
    /// Force fitted at the point (N, world axes).
    pub force: Vec3,
    /// Fit cost `‖r − J_cᵀ f‖²_W` at the point.
    pub cost: Real,
    /// Effective sample size `1 / Σ w²` before resampling.
    pub ess: Real,
    /// Weighted RMS distance of the particles from the estimate (m): the cloud's spread.
    pub spread: Real,
    /// Whether the particles were resampled in this update.
    pub resampled: bool,
}
