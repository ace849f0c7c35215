//! Steps 2 and 3 of the contact chain: the line of action of an estimated wrench (seed 001; seed 003
//! eqs. (11)–(12); Magrini, Flacco & De Luca, ICRA 2014) and its pushing entry point into the
//! body's collision shapes (seed 003 §III-A).

use super::ContactError;
use super::geometry::{closest_on_line, closest_surface_point, line_interval};
use super::solve::too_large;
use crate::model::Collision;
use crate::spatial::{Real, Transform, Vec3};

/// The line of action of an estimated point force (see the [module docs](super), step 2).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LineOfAction {
    /// `⁰r_{i,d} = f̂ × m̂ / ‖f̂‖²` (m): the point of the line closest to the body origin, as an
    /// offset from that origin in world axes (seed 001's "estimated point").
    pub foot_world: Vec3,
    /// The same point in the body frame (m).
    pub foot_body: Vec3,
    /// Unit direction `f̂/‖f̂‖`, world axes.
    pub direction_world: Vec3,
    /// Unit direction in body axes.
    pub direction_body: Vec3,
    /// Body origin in world coordinates: the foot's world position is `origin_world + foot_world`.
    pub origin_world: Vec3,
    /// `‖f̂‖` (N).
    pub force_norm: Real,
    /// `m̂ · f̂ / ‖f̂‖` (N·m): the moment along the force, which no point force explains (0 for an
    /// exact point contact).
    pub moment_along_force: Real,
}

impl LineOfAction {
    /// Line through `f̂ × m̂ / ‖f̂‖²` along `f̂`, from a wrench at the origin of the body at
    /// `world_x_body`.
    ///
    /// # Errors
    /// [`ContactError::NoForce`] when `‖f̂‖ < min_force` (or a value is not finite);
    /// [`ContactError::Input`] when the wrench is so large that the line overflows.
    pub fn from_wrench(
        force: &Vec3,
        moment: &Vec3,
        world_x_body: &Transform,
        min_force: Real,
    ) -> Result<LineOfAction, ContactError> {
        // ‖f̂‖ scaled by the largest component, so that a huge force does not overflow it.
        let scale = force.amax();
        let norm = if scale > 0.0 && scale.is_finite() { scale * (force / scale).norm() } else { scale };
        if !(norm.is_finite() && norm > 0.0 && norm >= min_force) || moment.iter().any(|v| !v.is_finite()) {
            return Err(ContactError::NoForce { norm, min: min_force });
        }
        let dir = force / norm;
        let foot_world = dir.cross(moment) / norm;
        let rt = world_x_body.rot.transpose();
        let line = LineOfAction {
            foot_world,
            foot_body: rt * foot_world,
            direction_world: dir,
            direction_body: rt * dir,
            origin_world: world_x_body.trans,
            force_norm: norm,
            moment_along_force: moment.dot(&dir),
        };
        let vectors = [line.foot_world, line.foot_body, line.direction_world, line.direction_body, line.origin_world];
        let scalars = [line.force_norm, line.moment_along_force];
        match vectors.iter().flat_map(|v| v.iter()).chain(&scalars).position(|v| !v.is_finite()) {
            Some(index) => Err(too_large("line of action (wrench too large)", index)),
            None => Ok(line),
        }
    }

    /// World point `origin + foot + λ · direction`.
    pub fn point_world(&self, lambda: Real) -> Vec3 {
        self.origin_world + self.foot_world + self.direction_world * lambda
    }

    /// Body-frame point `foot + λ · direction`.
    pub fn point_body(&self, lambda: Real) -> Vec3 {
        self.foot_body + self.direction_body * lambda
    }
}

/// How a contact point was obtained.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PointKind {
    /// Entry point of the line of action into a shape: the force pushes into the surface there.
    Entry,
    /// The line misses every shape: the surface point closest to the line.
    ClosestToLine,
    /// No supported shape (only meshes, or none): the line's foot `⁰r_{i,d}`.
    Unsupported,
}

/// A contact point on a body's collision geometry.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactPoint {
    /// How it was found.
    pub kind: PointKind,
    /// Point in the body frame (m).
    pub point_body: Vec3,
    /// Outward unit surface normal in the body frame (zero for [`PointKind::Unsupported`]).
    pub normal_body: Vec3,
    /// Index in the collision list of the shape the point is on (`None` for `Unsupported`).
    pub shape: Option<usize>,
    /// Line parameter `λ` (m) of the point (of the line point closest to it for `ClosestToLine`).
    pub lambda: Real,
    /// Distance from the point to the line of action (m; 0 for `Entry` and `Unsupported`).
    pub distance_to_line: Real,
}

/// Contact point of the line of action on the body's collision geometry (see the
/// [module docs](super), step 3). Never fails: with no supported shape the foot is returned,
/// flagged [`PointKind::Unsupported`].
pub fn intersect(line: &LineOfAction, collisions: &[Collision]) -> ContactPoint {
    let (o, d) = (line.foot_body, line.direction_body);
    // Entry points.
    let mut entry: Option<(usize, Real)> = None;
    for (k, c) in collisions.iter().enumerate() {
        let t = &c.body_x_shape;
        let rt = t.rot.transpose();
        let (os, ds) = (rt * (o - t.trans), rt * d);
        let hit = line_interval(&c.shape, &os, &ds).map(|(lin, _)| lin);
        if let Some(lin) = hit.filter(|&lin| entry.is_none_or(|(_, l)| lin < l)) {
            entry = Some((k, lin));
        }
    }
    if let Some((k, l)) = entry {
        let p = line.point_body(l);
        let t = &collisions[k].body_x_shape;
        let ps = t.rot.transpose() * (p - t.trans);
        let n = closest_surface_point(&collisions[k].shape, &ps).map(|(_, n)| t.rot * n).unwrap_or_else(Vec3::zeros);
        return ContactPoint {
            kind: PointKind::Entry,
            point_body: p,
            normal_body: n,
            shape: Some(k),
            lambda: l,
            distance_to_line: 0.0,
        };
    }
    // Missed: the surface point closest to the line.
    let mut best: Option<(usize, Real, Real)> = None;
    for (k, c) in collisions.iter().enumerate() {
        let t = &c.body_x_shape;
        let rt = t.rot.transpose();
        let near = closest_on_line(&c.shape, &(rt * (o - t.trans)), &(rt * d));
        if let Some((l, dist)) = near.filter(|&(_, dist)| best.is_none_or(|b| dist < b.2)) {
            best = Some((k, l, dist));
        }
    }
    match best {
        Some((k, l, dist)) => {
            let c = &collisions[k];
            let t = &c.body_x_shape;
            let xs = t.rot.transpose() * (line.point_body(l) - t.trans);
            match closest_surface_point(&c.shape, &xs) {
                Some((p, n)) => ContactPoint {
                    kind: PointKind::ClosestToLine,
                    point_body: t.transform_point(&p),
                    normal_body: t.rot * n,
                    shape: Some(k),
                    lambda: l,
                    distance_to_line: dist.max(0.0),
                },
                None => unsupported(line),
            }
        }
        None => unsupported(line),
    }
}

fn unsupported(line: &LineOfAction) -> ContactPoint {
    ContactPoint {
        kind: PointKind::Unsupported,
        point_body: line.foot_body,
        normal_body: Vec3::zeros(),
        shape: None,
        lambda: 0.0,
        distance_to_line: 0.0,
    }
}
