//! The contact particle filter's loop (seed 003, Algorithm 1): initialization on the link surface,
//! then per update the motion model, the residual likelihood, the estimate and systematic
//! resampling (see the [module docs](super)).

use nalgebra::DMatrix;

use super::fit::fit;
use super::{CpfConfig, CpfEstimate, EstimateMode, ForceConstraint, MAX_CONE_EDGES, Particle};
use crate::dynamics::{Dynamics, check_body, check_finite, check_len};
use crate::model::Collision;
use crate::observers::ObserverError;
use crate::observers::contact::{
    ContactError, Localization, MAX_EXTENT, NormalEquations, bounding_radius, check_collisions, is_supported,
    normal_equations_from, project_to_surface,
};
use crate::rng::SplitMix64;
use crate::spatial::{Real, Vec3};

/// [`fit`], refusing a force or cost that overflowed (a residual too large for the shapes).
fn checked_fit(
    ne: &NormalEquations,
    point: &Vec3,
    normal: &Vec3,
    cfg: &CpfConfig,
) -> Result<(Vec3, Real), ContactError> {
    let (f, cost) = fit(ne, point, normal, cfg)?;
    match f.iter().chain([&cost]).position(|v| !v.is_finite()) {
        Some(index) => Err(ObserverError::NonFinite { input: "particle force fit (r too large)", index }.into()),
        None => Ok((f, cost)),
    }
}

/// Refuses a particle whose point or normal overflowed.
fn check_particle(input: &'static str, p: &Particle) -> Result<(), ContactError> {
    match p.point.iter().chain(p.normal.iter()).position(|v| !v.is_finite()) {
        Some(index) => Err(ObserverError::NonFinite { input, index }.into()),
        None => Ok(()),
    }
}

/// Contact particle filter on one body (see the [module docs](super)).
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
    /// [`ContactError::NoGeometry`] when no shape is supported; [`ContactError::InvalidShape`] for
    /// a shape with a bad size or frame; [`ContactError::Config`] for an out-of-range setting
    /// (the pseudo-inverse's included); a wrong `measurement_std` length or a body out of range.
    pub fn new(n: usize, body: usize, collisions: &[Collision], cfg: CpfConfig) -> Result<Self, ContactError> {
        check_body(body, n)?;
        check_len("measurement_std", cfg.measurement_std.len(), n)?;
        if let Some(index) =
            cfg.measurement_std.iter().position(|&s| !(s.is_finite() && s > 0.0 && (1.0 / (s * s)).is_finite()))
        {
            let input = "measurement_std (must be > 0, with 1/σ² finite)";
            return Err(ObserverError::NonFinite { input, index }.into());
        }
        if cfg.particles == 0 {
            return Err(ContactError::Config("at least one particle"));
        }
        let nonneg = |v: Real| v.is_finite() && v >= 0.0;
        if !((0.0..=MAX_EXTENT).contains(&cfg.motion_std) && (0.0..=MAX_EXTENT).contains(&cfg.init_std)) {
            return Err(ContactError::Config("motion_std and init_std must be in [0, 1e6] m"));
        }
        if !(0.0..=1.0).contains(&cfg.resample_threshold) {
            return Err(ContactError::Config("resample_threshold must be in [0, 1]"));
        }
        let bad_cone = |mu: Real, edges: usize| !(nonneg(mu) && (3..=MAX_CONE_EDGES).contains(&edges));
        if matches!(cfg.constraint, ForceConstraint::FrictionCone { mu, edges } if bad_cone(mu, edges)) {
            return Err(ContactError::Config("friction cone: μ ≥ 0 and 3 ≤ edges ≤ 8"));
        }
        cfg.inverse.check()?;
        check_collisions(collisions)?;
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
    /// A non-finite `center`, or one so far from the shapes (or `σ_init` so large) that the
    /// projection overflows; the filter is then unchanged.
    pub fn initialize(&mut self, center_body: &Vec3) -> Result<(), ContactError> {
        check_finite("center_body", center_body.as_slice())?;
        let w = 1.0 / self.particles.len() as Real;
        let mut rng = self.rng.clone();
        for (p, old) in self.scratch.iter_mut().zip(&self.particles) {
            let x = center_body + Self::gaussian(&mut rng, self.cfg.init_std);
            let mut np = Particle { weight: w, force: Vec3::zeros(), cost: 0.0, ..*old };
            Self::project(&self.collisions, &x, &mut np);
            check_particle("center_body (too far from the shapes)", &np)?;
            *p = np;
        }
        std::mem::swap(&mut self.particles, &mut self.scratch);
        self.rng = rng;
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
    /// [`ContactError::Config`] if not initialized; wrong lengths, non-finite input, `q` or `r` so
    /// large that a fit overflows, or a failed decomposition. On error the particles, the counts
    /// and the generator are unchanged.
    pub fn update<D: Dynamics + ?Sized>(
        &mut self,
        dynamics: &mut D,
        q: &[Real],
        r: &[Real],
    ) -> Result<CpfEstimate, ContactError> {
        let result = self.try_update(dynamics, q, r);
        if result.is_err() {
            // No overflowed Jacobian entry stays behind.
            self.jac.fill(0.0);
        }
        result
    }

    /// [`update`](Self::update), leaving the Jacobian buffer as it is on error.
    fn try_update<D: Dynamics + ?Sized>(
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
        ne.check()?;

        // Motion and measurement, on a copy of the particles and the generator until all succeed.
        let mut rng = self.rng.clone();
        self.scratch.copy_from_slice(&self.particles);
        let mut max_ll = Real::NEG_INFINITY;
        for p in self.scratch.iter_mut() {
            let x = p.point + Self::gaussian(&mut rng, self.cfg.motion_std);
            let mut np = *p;
            Self::project(&self.collisions, &x, &mut np);
            check_particle("particle (moved out of the range of f64)", &np)?;
            *p = np;
            let (f, cost) = checked_fit(&ne, &p.point, &p.normal, &self.cfg)?;
            p.force = f;
            p.cost = cost;
            // Keep log-weights in `weight` until normalization.
            let ll = p.weight.max(Real::MIN_POSITIVE).ln() - 0.5 * cost;
            p.weight = ll;
            max_ll = max_ll.max(ll);
        }
        let mut sum = 0.0;
        for p in self.scratch.iter_mut() {
            p.weight = (p.weight - max_ll).exp();
            sum += p.weight;
        }
        let count = self.scratch.len() as Real;
        let mut sum_sq = 0.0;
        for p in self.scratch.iter_mut() {
            p.weight = if sum > 0.0 && sum.is_finite() { p.weight / sum } else { 1.0 / count };
            sum_sq += p.weight * p.weight;
        }
        let ess = if sum_sq > 0.0 { 1.0 / sum_sq } else { count };

        // Estimate.
        let particles = &self.scratch;
        let (point, normal) = match self.cfg.estimate {
            EstimateMode::Best => {
                let best = particles.iter().fold(&particles[0], |b, p| if p.weight > b.weight { p } else { b });
                (best.point, best.normal)
            }
            EstimateMode::WeightedMean => {
                let mean = particles.iter().fold(Vec3::zeros(), |acc, p| acc + p.point * p.weight);
                project_to_surface(&self.collisions, &mean).map(|(_, p, n)| (p, n)).unwrap_or((mean, Vec3::zeros()))
            }
        };
        let (force, cost) = checked_fit(&ne, &point, &normal, &self.cfg)?;
        let spread = particles.iter().map(|p| p.weight * (p.point - point).norm_squared()).sum::<Real>().sqrt();
        let point_world = ne.world_x_body.transform_point(&point);
        if let Some(index) = point_world.iter().chain([&spread]).position(|v| !v.is_finite()) {
            return Err(ObserverError::NonFinite { input: "particle estimate (shapes too large)", index }.into());
        }

        // Commit, then resample.
        std::mem::swap(&mut self.particles, &mut self.scratch);
        self.rng = rng;
        let resampled = ess < self.cfg.resample_threshold * count;
        if resampled {
            self.systematic_resample();
            self.resamples += 1;
        }
        self.updates += 1;
        Ok(CpfEstimate { point_body: point, point_world, normal_body: normal, force, cost, ess, spread, resampled })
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
