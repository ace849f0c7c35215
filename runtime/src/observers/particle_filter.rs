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
//! Randomness comes from a seeded [`SplitMix64`], so a run is reproducible. After construction,
//! [`initialize`](ContactParticleFilter::initialize) and `update` allocate nothing.

use nalgebra::{DMatrix, Matrix2, Matrix3, Vector2, Vector3};

use super::contact::{
    ContactError, InverseConfig, Localization, NormalEquations, bounding_radius, is_supported, normal_equations_from,
    project_to_surface, solve3,
};
use super::{ObserverError, check_finite};
use crate::algorithms::check_len;
use crate::dynamics::{Dynamics, check_body};
use crate::model::Collision;
use crate::rng::SplitMix64;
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

/// Contact particle filter on one body (see the [module docs](self)).
#[derive(Clone, Debug)]
pub struct ContactParticleFilter {
    cfg: CpfConfig,
    n: usize,
    body: usize,
    collisions: Vec<Collision>,
    particles: Vec<Particle>,
    scratch: Vec<Particle>,
    weights: Vec<Real>,
    jac: DMatrix<Real>,
    rng: SplitMix64,
    initialized: bool,
    updates: usize,
    resamples: usize,
}

impl ContactParticleFilter {
    /// A filter with `cfg.particles` particles on the supported shapes (boxes, cylinders,
    /// capsules, spheres) among `collisions` of `body`, for a robot with `n` joints.
    ///
    /// # Errors
    /// [`ContactError::NoGeometry`] when no shape is supported; [`ContactError::Config`] for an
    /// out-of-range setting; a wrong `measurement_std` length or a body out of range.
    pub fn new(n: usize, body: usize, collisions: &[Collision], cfg: CpfConfig) -> Result<Self, ContactError> {
        check_body(body, n)?;
        check_len("measurement_std", cfg.measurement_std.len(), n)?;
        if let Some(index) = cfg.measurement_std.iter().position(|s| !(s.is_finite() && *s > 0.0)) {
            return Err(ObserverError::NonFinite { input: "measurement_std (must be > 0)", index }.into());
        }
        if cfg.particles == 0 {
            return Err(ContactError::Config("at least one particle"));
        }
        let nonneg = |v: Real| v.is_finite() && v >= 0.0;
        if !(nonneg(cfg.motion_std) && nonneg(cfg.init_std)) {
            return Err(ContactError::Config("motion_std and init_std must be finite and ≥ 0"));
        }
        if !(0.0..=1.0).contains(&cfg.resample_threshold) {
            return Err(ContactError::Config("resample_threshold must be in [0, 1]"));
        }
        let bad_cone = |mu: Real, edges: usize| !(nonneg(mu) && (3..=MAX_CONE_EDGES).contains(&edges));
        if matches!(cfg.constraint, ForceConstraint::FrictionCone { mu, edges } if bad_cone(mu, edges)) {
            return Err(ContactError::Config("friction cone: μ ≥ 0 and 3 ≤ edges ≤ 8"));
        }
        let collisions: Vec<Collision> = collisions.iter().filter(|c| is_supported(&c.shape)).cloned().collect();
        if collisions.is_empty() {
            return Err(ContactError::NoGeometry);
        }
        let blank = Particle {
            point: Vec3::zeros(),
            normal: Vec3::z(),
            shape: 0,
            force: Vec3::zeros(),
            cost: 0.0,
            weight: 1.0 / cfg.particles as Real,
        };
        let weights = cfg.measurement_std.iter().map(|s| 1.0 / (s * s)).collect();
        Ok(ContactParticleFilter {
            n,
            body,
            collisions,
            particles: vec![blank; cfg.particles],
            scratch: vec![blank; cfg.particles],
            weights,
            jac: DMatrix::zeros(6, n),
            rng: SplitMix64::new(cfg.seed),
            cfg,
            initialized: false,
            updates: 0,
            resamples: 0,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &CpfConfig {
        &self.cfg
    }

    /// The body the filter runs on.
    pub fn body(&self) -> usize {
        self.body
    }

    /// The supported shapes the particles live on.
    pub fn collisions(&self) -> &[Collision] {
        &self.collisions
    }

    /// The particles.
    pub fn particles(&self) -> &[Particle] {
        &self.particles
    }

    /// Whether [`initialize`](Self::initialize) (or a variant) has been called since the last reset.
    pub fn is_initialized(&self) -> bool {
        self.initialized
    }

    /// Updates since the last initialization, and how many of them resampled.
    pub fn counts(&self) -> (usize, usize) {
        (self.updates, self.resamples)
    }

    /// Forgets the particles (the contact ended); the generator keeps its state.
    pub fn reset(&mut self) {
        self.initialized = false;
        self.updates = 0;
        self.resamples = 0;
    }

    fn project(collisions: &[Collision], x: &Vec3, p: &mut Particle) {
        if let Some((k, point, normal)) = project_to_surface(collisions, x) {
            p.point = point;
            p.normal = normal;
            p.shape = k;
        }
    }

    fn gaussian(rng: &mut SplitMix64, std: Real) -> Vec3 {
        Vec3::new(rng.normal(), rng.normal(), rng.normal()) * std
    }

    /// Seed 003 §III-B.1: particles drawn from `N(center, σ_init² I₃)` (body frame, m) projected
    /// onto the surface, equal weights.
    ///
    /// # Errors
    /// A non-finite `center`.
    pub fn initialize(&mut self, center_body: &Vec3) -> Result<(), ContactError> {
        check_finite("center_body", center_body.as_slice())?;
        let w = 1.0 / self.particles.len() as Real;
        for p in self.particles.iter_mut() {
            let x = center_body + Self::gaussian(&mut self.rng, self.cfg.init_std);
            Self::project(&self.collisions, &x, p);
            p.weight = w;
            p.force = Vec3::zeros();
            p.cost = 0.0;
        }
        self.start();
        Ok(())
    }

    /// Marks the particles as set: the filter starts counting updates and resamplings anew.
    fn start(&mut self) {
        self.initialized = true;
        self.updates = 0;
        self.resamples = 0;
    }

    /// [`initialize`](Self::initialize) around the contact point of a pseudo-inverse localization.
    ///
    /// # Errors
    /// As `initialize`.
    pub fn initialize_from(&mut self, localization: &Localization) -> Result<(), ContactError> {
        self.initialize(&localization.point.point_body)
    }

    /// Particles spread over all shapes without prior (points drawn in each shape's bounding ball
    /// and projected: not area-uniform), equal weights.
    pub fn initialize_spread(&mut self) {
        let w = 1.0 / self.particles.len() as Real;
        let k = self.collisions.len();
        for (m, p) in self.particles.iter_mut().enumerate() {
            let c = &self.collisions[m % k];
            let b = bounding_radius(&c.shape).unwrap_or(0.0);
            let x = c.body_x_shape.transform_point(&(self.rng.unit_vec3() * (b * self.rng.unit())));
            Self::project(&self.collisions, &x, p);
            p.weight = w;
            p.force = Vec3::zeros();
            p.cost = 0.0;
        }
        self.start();
    }

    /// One filter step (motion, measurement, estimate, resampling) with configuration `q` and
    /// residual `r` (length `n`).
    ///
    /// # Errors
    /// [`ContactError::Config`] if not initialized; wrong lengths, non-finite input, or a failed
    /// decomposition. On error the particles are unchanged unless the error came from a fit.
    pub fn update<D: Dynamics + ?Sized>(
        &mut self,
        dynamics: &mut D,
        q: &[Real],
        r: &[Real],
    ) -> Result<CpfEstimate, ContactError> {
        if !self.initialized {
            return Err(ContactError::Config("the particle filter is not initialized"));
        }
        check_len("q", q.len(), self.n)?;
        check_len("r", r.len(), self.n)?;
        check_len("dynamics dof", dynamics.dof(), self.n)?;
        check_finite("q", q)?;
        check_finite("r", r)?;
        let world_x_body = dynamics.body_pose(self.body, q)?;
        dynamics.point_jacobian(self.body, &Vec3::zeros(), q, &mut self.jac)?;
        let ne = normal_equations_from(&self.jac, &self.weights, r, world_x_body);

        // Motion and measurement.
        let mut max_ll = Real::NEG_INFINITY;
        for p in self.particles.iter_mut() {
            let x = p.point + Self::gaussian(&mut self.rng, self.cfg.motion_std);
            Self::project(&self.collisions, &x, p);
            let (f, cost) = fit(&ne, &p.point, &p.normal, &self.cfg)?;
            p.force = f;
            p.cost = cost;
            // Keep log-weights in `weight` until normalization.
            let ll = p.weight.max(Real::MIN_POSITIVE).ln() - 0.5 * cost;
            p.weight = ll;
            max_ll = max_ll.max(ll);
        }
        let mut sum = 0.0;
        for p in self.particles.iter_mut() {
            p.weight = (p.weight - max_ll).exp();
            sum += p.weight;
        }
        let count = self.particles.len() as Real;
        let mut sum_sq = 0.0;
        for p in self.particles.iter_mut() {
            p.weight = if sum > 0.0 && sum.is_finite() { p.weight / sum } else { 1.0 / count };
            sum_sq += p.weight * p.weight;
        }
        let ess = if sum_sq > 0.0 { 1.0 / sum_sq } else { count };

        // Estimate.
        let (point, normal) = match self.cfg.estimate {
            EstimateMode::Best => {
                let best =
                    self.particles.iter().fold(&self.particles[0], |b, p| if p.weight > b.weight { p } else { b });
                (best.point, best.normal)
            }
            EstimateMode::WeightedMean => {
                let mean = self.particles.iter().fold(Vec3::zeros(), |acc, p| acc + p.point * p.weight);
                project_to_surface(&self.collisions, &mean).map(|(_, p, n)| (p, n)).unwrap_or((mean, Vec3::zeros()))
            }
        };
        let (force, cost) = fit(&ne, &point, &normal, &self.cfg)?;
        let spread = self.particles.iter().map(|p| p.weight * (p.point - point).norm_squared()).sum::<Real>().sqrt();

        // Resampling.
        let resampled = ess < self.cfg.resample_threshold * count;
        if resampled {
            self.systematic_resample();
            self.resamples += 1;
        }
        self.updates += 1;
        Ok(CpfEstimate {
            point_body: point,
            point_world: ne.world_x_body.transform_point(&point),
            normal_body: normal,
            force,
            cost,
            ess,
            spread,
            resampled,
        })
    }

    /// Low-variance (systematic) resampling: one uniform draw, `N` equally spaced pointers into the
    /// cumulative weights (Thrun et al. 2005, Table 4.4). Weights become `1/N`.
    fn systematic_resample(&mut self) {
        let n = self.particles.len();
        let step = 1.0 / n as Real;
        let mut u = self.rng.unit() * step;
        let mut i = 0;
        let mut c = self.particles[0].weight;
        for m in 0..n {
            while u > c && i + 1 < n {
                i += 1;
                c += self.particles[i].weight;
            }
            self.scratch[m] = self.particles[i];
            self.scratch[m].weight = step;
            u += step;
        }
        std::mem::swap(&mut self.particles, &mut self.scratch);
    }
}

/// An orthonormal pair spanning the plane orthogonal to the unit vector `n`.
fn tangents(n: &Vec3) -> (Vec3, Vec3) {
    let a = if n.x.abs() < 0.9 { Vec3::x() } else { Vec3::y() };
    let t1 = (a - n * n.dot(&a)).try_normalize(1e-12).unwrap_or_else(Vec3::z);
    (t1, n.cross(&t1))
}

/// Force at `point` (body frame, outward normal `normal_body`) minimizing `‖r − J_cᵀ f‖²_W` under
/// the configured constraint, and its cost.
fn fit(ne: &NormalEquations, point: &Vec3, normal_body: &Vec3, cfg: &CpfConfig) -> Result<(Vec3, Real), ContactError> {
    let (a, b) = ne.point_system(point);
    let n = ne.world_x_body.rot * normal_body;
    let (free, _) = solve3(&a, &b, &cfg.inverse)?;
    let f = match cfg.constraint {
        ForceConstraint::Free => free,
        _ if n.norm_squared() < 0.5 => free,
        ForceConstraint::Push => {
            if free.dot(&n) <= 0.0 {
                free
            } else {
                // Active constraint n·f = 0: minimize over the tangent plane, f = T y.
                let (t1, t2) = tangents(&n);
                let at1 = a * t1;
                let at2 = a * t2;
                let mut m = Matrix2::new(t1.dot(&at1), t1.dot(&at2), t2.dot(&at1), t2.dot(&at2));
                let ridge = 1e-12 * (m[(0, 0)] + m[(1, 1)]).max(Real::MIN_POSITIVE);
                m[(0, 0)] += ridge;
                m[(1, 1)] += ridge;
                let rhs = Vector2::new(t1.dot(&b), t2.dot(&b));
                match m.try_inverse() {
                    Some(mi) => {
                        let y = mi * rhs;
                        t1 * y[0] + t2 * y[1]
                    }
                    None => Vec3::zeros(),
                }
            }
        }
        ForceConstraint::FrictionCone { mu, edges } => cone_fit(&a, &b, &n, mu, edges.min(MAX_CONE_EDGES)),
    };
    Ok((f, ne.cost(&a, &b, &f)))
}

/// Non-negative least squares over the generators `d_k = −n + μ (cos θ_k t₁ + sin θ_k t₂)`:
/// minimize `αᵀ H α − 2 cᵀ α`, `α ≥ 0`, with `H = Dᵀ A D`, `c = Dᵀ b`, by projected Gauss–Seidel
/// (converges for this convex problem; 200 sweeps, stopped early once no coefficient moves).
fn cone_fit(a: &Matrix3<Real>, b: &Vector3<Real>, n: &Vec3, mu: Real, edges: usize) -> Vec3 {
    let (t1, t2) = tangents(n);
    let mut d = [Vec3::zeros(); MAX_CONE_EDGES];
    for (k, dk) in d.iter_mut().enumerate().take(edges) {
        let th = 2.0 * std::f64::consts::PI * k as Real / edges as Real;
        *dk = -n + (t1 * th.cos() + t2 * th.sin()) * mu;
    }
    let mut h = [[0.0; MAX_CONE_EDGES]; MAX_CONE_EDGES];
    let mut c = [0.0; MAX_CONE_EDGES];
    let mut trace = 0.0;
    for i in 0..edges {
        let adi = a * d[i];
        c[i] = d[i].dot(b);
        for j in 0..edges {
            h[j][i] = d[j].dot(&adi);
        }
        trace += h[i][i];
    }
    let ridge = 1e-12 * trace.max(Real::MIN_POSITIVE);
    let mut alpha = [0.0; MAX_CONE_EDGES];
    for _ in 0..200 {
        let mut moved: Real = 0.0;
        for i in 0..edges {
            let hii = h[i][i] + ridge;
            let grad = c[i] - (0..edges).map(|j| h[i][j] * alpha[j]).sum::<Real>();
            let new = (alpha[i] + grad / hii).max(0.0);
            moved = moved.max((new - alpha[i]).abs() * hii.sqrt());
            alpha[i] = new;
        }
        if moved < 1e-12 {
            break;
        }
    }
    (0..edges).fold(Vec3::zeros(), |f, k| f + d[k] * alpha[k])
}
