//! The contact chain on a robot: [`ContactEstimator`], a workspace preallocated for `n` joints that
//! evaluates a body Jacobian once and runs steps 1–4 (wrench, line of action, contact point, force
//! at the point; seed 001 "Contact wrench identification"; Haddadin, De Luca & Albu-Schäffer,
//! T-RO 2017, §VI).

use nalgebra::Vector6;

use super::geometry::check_collisions;
use super::line::{LineOfAction, intersect};
use super::solve::{
    InverseConfig, InverseInfo, NormalEquations, damped_solve3, damped_solve6, normal_equations_from, too_large,
};
use super::{ContactError, ContactPoint};
use crate::dynamics::{Dynamics, check_body, check_finite, check_len};
use crate::model::Collision;
use crate::observers::ObserverError;
use crate::spatial::{Real, Transform, Vec3};

/// The contact wrench at a body's origin, `F̂_i = (J_iᵀ)^# r` (world axes).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WrenchEstimate {
    /// Body index.
    pub body: usize,
    /// Force `f̂` (N, world axes).
    pub force: Vec3,
    /// Moment `m̂` about the body origin (N·m, world axes).
    pub moment: Vec3,
    /// Pose of the body at the `q` used.
    pub world_x_body: Transform,
    /// Rank and conditioning of `J_i`.
    pub info: InverseInfo,
    /// Fit error `‖r − J_iᵀ F̂‖_W` (N·m with unit weights): what no wrench on the body explains.
    pub fit_error: Real,
}

impl WrenchEstimate {
    /// `F̂_i = [f̂; m̂]`.
    pub fn to_vector(&self) -> Vector6<Real> {
        Vector6::new(self.force.x, self.force.y, self.force.z, self.moment.x, self.moment.y, self.moment.z)
    }
}

/// A contact force at a known point, `f̂ = (J_cᵀ)^# r` (see the [module docs](super), step 4).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ForceEstimate {
    /// Force (N, world axes).
    pub force: Vec3,
    /// Contact point in world coordinates (m).
    pub point_world: Vec3,
    /// Rank and conditioning of `J_c`.
    pub info: InverseInfo,
    /// `‖r − J_cᵀ f̂‖²_W` (N²·m² with unit weights).
    pub cost: Real,
}

/// The whole isolation chain of one call: wrench, line of action, contact point and the force
/// re-identified at that point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Localization {
    /// Wrench at the body origin.
    pub wrench: WrenchEstimate,
    /// Its line of action.
    pub line: LineOfAction,
    /// Contact point on the geometry.
    pub point: ContactPoint,
    /// Force identified with the point's Jacobian.
    pub force: ForceEstimate,
}

/// Preallocated workspace for the contact estimates of one robot with `n` joints.
#[derive(Clone, Debug)]
pub struct ContactEstimator {
    n: usize,
    jac: nalgebra::DMatrix<Real>,
    weights: Vec<Real>,
    /// Pseudo-inverse settings for the `6 × n` body Jacobian.
    pub wrench_inverse: InverseConfig,
    /// Pseudo-inverse settings for the `3 × n` point Jacobian.
    pub point_inverse: InverseConfig,
    /// Minimum `‖f̂‖` (N) for a line of action.
    pub min_force: Real,
}

impl ContactEstimator {
    /// Workspace for `n` joints, unit weights, [`InverseConfig::default`] for both inverses, and a
    /// minimum force of 1e-6 N.
    pub fn new(n: usize) -> Self {
        ContactEstimator {
            n,
            jac: nalgebra::DMatrix::zeros(6, n),
            weights: vec![1.0; n],
            wrench_inverse: InverseConfig::default(),
            point_inverse: InverseConfig::default(),
            min_force: 1e-6,
        }
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.n
    }

    /// Per-joint weights `W = diag(w)` of the least-squares fits (e.g. `1/σ_i²` of the residual
    /// noise; weighted pseudo-inverse of seed 003 eq. (17)).
    ///
    /// # Errors
    /// Wrong length, or a weight that is not finite and positive.
    pub fn set_weights(&mut self, w: &[Real]) -> Result<(), ContactError> {
        check_len("weights", w.len(), self.n)?;
        if let Some(index) = w.iter().position(|v| !(v.is_finite() && *v > 0.0)) {
            return Err(ObserverError::NonFinite { input: "weights (must be > 0)", index }.into());
        }
        self.weights.copy_from_slice(w);
        Ok(())
    }

    /// The weights.
    pub fn weights(&self) -> &[Real] {
        &self.weights
    }

    fn check(&self, q: &[Real], r: &[Real], body: usize, bodies: usize) -> Result<(), ContactError> {
        check_len("q", q.len(), self.n)?;
        check_len("r", r.len(), self.n)?;
        check_body(body, bodies)?;
        check_finite("q", q)?;
        check_finite("r", r)?;
        Ok(())
    }

    /// `G = J_o W J_oᵀ`, `h = J_o W r`, `rᵀWr` for the origin Jacobian `J_o` of `body`.
    ///
    /// # Errors
    /// Wrong lengths, a body out of range, non-finite input, a dynamics length mismatch, or `q`,
    /// `r` so large that the normal equations overflow.
    pub fn normal_equations<D: Dynamics + ?Sized>(
        &mut self,
        dynamics: &mut D,
        body: usize,
        q: &[Real],
        r: &[Real],
    ) -> Result<NormalEquations, ContactError> {
        self.check(q, r, body, dynamics.bodies())?;
        check_len("dynamics dof", dynamics.dof(), self.n)?;
        let world_x_body = dynamics.body_pose(body, q)?;
        dynamics.point_jacobian(body, &Vec3::zeros(), q, &mut self.jac)?;
        let ne = normal_equations_from(&self.jac, &self.weights, r, world_x_body);
        if let Err(e) = ne.check() {
            // No overflowed Jacobian entry stays behind.
            self.jac.fill(0.0);
            return Err(e);
        }
        Ok(ne)
    }

    /// Wrench at the origin of `body`, `F̂_i = (J_iᵀ)^# r`.
    ///
    /// # Errors
    /// As [`normal_equations`](Self::normal_equations); [`ContactError::Decomposition`] if the
    /// eigen-decomposition fails.
    pub fn wrench<D: Dynamics + ?Sized>(
        &mut self,
        dynamics: &mut D,
        body: usize,
        q: &[Real],
        r: &[Real],
    ) -> Result<WrenchEstimate, ContactError> {
        self.wrench_inverse.check()?;
        let ne = self.normal_equations(dynamics, body, q, r)?;
        self.wrench_from(&ne, body)
    }

    /// Wrench at the body origin from its normal equations: `F̂ = (J W Jᵀ + λ² I₆)^# J W r`.
    fn wrench_from(&self, ne: &NormalEquations, body: usize) -> Result<WrenchEstimate, ContactError> {
        let (x, info) = damped_solve6(&ne.g, &ne.h, &self.wrench_inverse)?;
        let fit = ne.rwr - 2.0 * x.dot(&ne.h) + x.dot(&(ne.g * x));
        if !fit.is_finite() {
            return Err(too_large("wrench fit error (r too large)", 0));
        }
        let fit = fit.max(0.0).sqrt();
        Ok(WrenchEstimate {
            body,
            force: Vec3::new(x[0], x[1], x[2]),
            moment: Vec3::new(x[3], x[4], x[5]),
            world_x_body: ne.world_x_body,
            info,
            fit_error: fit,
        })
    }

    /// Line of action of a wrench estimate.
    ///
    /// # Errors
    /// [`ContactError::NoForce`] when `‖f̂‖ < min_force`; [`ContactError::Config`] when
    /// `min_force` is negative or not finite; as [`LineOfAction::from_wrench`].
    pub fn line_of_action(&self, w: &WrenchEstimate) -> Result<LineOfAction, ContactError> {
        if !(self.min_force.is_finite() && self.min_force >= 0.0) {
            return Err(ContactError::Config("min_force must be finite and ≥ 0"));
        }
        LineOfAction::from_wrench(&w.force, &w.moment, &w.world_x_body, self.min_force)
    }

    /// Force at the known point `point_body` (body frame) of `body`, `f̂ = (J_cᵀ)^# r`.
    ///
    /// # Errors
    /// As [`wrench`](Self::wrench).
    pub fn contact_force<D: Dynamics + ?Sized>(
        &mut self,
        dynamics: &mut D,
        body: usize,
        point_body: &Vec3,
        q: &[Real],
        r: &[Real],
    ) -> Result<ForceEstimate, ContactError> {
        self.point_inverse.check()?;
        if point_body.iter().any(|v| !v.is_finite()) {
            return Err(ObserverError::NonFinite { input: "point_body", index: 0 }.into());
        }
        let ne = self.normal_equations(dynamics, body, q, r)?;
        self.force_from(&ne, point_body)
    }

    /// Force at `point_body` from precomputed normal equations (no dynamics call).
    ///
    /// # Errors
    /// [`ContactError::Decomposition`]; a non-finite point or normal equations, or values so
    /// large that the estimate overflows ([`ContactError::Input`]).
    pub fn force_from(&self, ne: &NormalEquations, point_body: &Vec3) -> Result<ForceEstimate, ContactError> {
        check_finite("point_body", point_body.as_slice())?;
        ne.check()?;
        let (a, b) = ne.point_system(point_body);
        let (f, info) = damped_solve3(&a, &b, &self.point_inverse)?;
        let point_world = ne.world_x_body.transform_point(point_body);
        let cost = ne.cost(&a, &b, &f);
        check_finite("contact point (too far from the body)", point_world.as_slice())?;
        if !cost.is_finite() {
            return Err(too_large("force fit cost (r too large)", 0));
        }
        Ok(ForceEstimate { force: f, point_world, info, cost })
    }

    /// The whole chain on `body` with its collision shapes: wrench, line of action, contact point,
    /// force at the point (computed from one Jacobian evaluation).
    ///
    /// # Errors
    /// As [`wrench`](Self::wrench) and [`line_of_action`](Self::line_of_action);
    /// [`ContactError::InvalidShape`] for a shape with a bad size or frame.
    pub fn localize<D: Dynamics + ?Sized>(
        &mut self,
        dynamics: &mut D,
        body: usize,
        collisions: &[Collision],
        q: &[Real],
        r: &[Real],
    ) -> Result<Localization, ContactError> {
        self.wrench_inverse.check()?;
        self.point_inverse.check()?;
        check_collisions(collisions)?;
        let ne = self.normal_equations(dynamics, body, q, r)?;
        let wrench = self.wrench_from(&ne, body)?;
        let line = self.line_of_action(&wrench)?;
        let point = intersect(&line, collisions);
        let scalars = [point.lambda, point.distance_to_line];
        let values = point.point_body.iter().chain(point.normal_body.iter()).chain(&scalars);
        if let Some(index) = values.into_iter().position(|v| !v.is_finite()) {
            return Err(too_large("contact point (line of action too far from the body)", index));
        }
        let force = self.force_from(&ne, &point.point_body)?;
        Ok(Localization { wrench, line, point, force })
    }
}
