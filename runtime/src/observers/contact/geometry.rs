//! Queries on the primitive collision shapes (box, cylinder, capsule, sphere; URDF conventions,
//! shape frames) that the contact point needs: line intervals, closest surface points, signed
//! distances.

use nalgebra::Vector3;

use super::ContactError;
use crate::model::{Collision, Shape};
use crate::spatial::{Real, Vec3};

/// Largest size and frame offset of a collision shape (m): the shape queries square sizes and
/// offsets, so bounded ones keep every point, normal and distance finite. 1000 km is far beyond
/// any robot; a larger value is a unit error.
pub const MAX_EXTENT: Real = 1e6;

/// Checks that every primitive in `collisions` has sizes in `[0, MAX_EXTENT]` in a frame whose
/// offset is within [`MAX_EXTENT`] and whose rotation has entries in `[−1, 1]` (to rounding).
/// Meshes, which are skipped, are not checked.
///
/// # Errors
/// [`ContactError::InvalidShape`] with the index of the first bad shape.
pub fn check_collisions(collisions: &[Collision]) -> Result<(), ContactError> {
    let size = |v: &Real| (0.0..=MAX_EXTENT).contains(v);
    for (index, c) in collisions.iter().enumerate() {
        let sizes = match &c.shape {
            Shape::Box { size: s } => s.iter().all(size),
            Shape::Cylinder { radius, length } | Shape::Capsule { radius, length } => size(radius) && size(length),
            Shape::Sphere { radius } => size(radius),
            Shape::Mesh { .. } => continue,
        };
        let t = &c.body_x_shape;
        let frame = t.rot.iter().all(|v| v.abs() <= 1.0 + 1e-6) && t.trans.iter().all(|v| v.abs() <= MAX_EXTENT);
        if !(sizes && frame) {
            return Err(ContactError::InvalidShape { index });
        }
    }
    Ok(())
}

/// Whether a shape is one of the supported primitives (not a mesh).
pub fn is_supported(shape: &Shape) -> bool {
    !matches!(shape, Shape::Mesh { .. })
}

/// Radius of a ball about the shape origin containing the shape (`None` for meshes).
pub fn bounding_radius(shape: &Shape) -> Option<Real> {
    match shape {
        Shape::Sphere { radius } => Some(*radius),
        Shape::Box { size } => Some(0.5 * size.norm()),
        Shape::Cylinder { radius, length } => Some(radius.hypot(0.5 * length)),
        Shape::Capsule { radius, length } => Some(radius + 0.5 * length),
        Shape::Mesh { .. } => None,
    }
}

/// Interval `[λ_in, λ_out]` of the line `o + λ d` (shape frame, `d` a unit vector) inside the
/// shape, `None` when the line misses it or for meshes.
pub fn line_interval(shape: &Shape, o: &Vec3, d: &Vec3) -> Option<(Real, Real)> {
    fn slab(o: Real, d: Real, h: Real, lo: &mut Real, hi: &mut Real) -> bool {
        if d.abs() < 1e-15 {
            return o.abs() <= h;
        }
        let (t1, t2) = ((-h - o) / d, (h - o) / d);
        *lo = lo.max(t1.min(t2));
        *hi = hi.min(t1.max(t2));
        *lo <= *hi
    }
    fn sphere(c: &Vec3, r: Real, o: &Vec3, d: &Vec3) -> Option<(Real, Real)> {
        let oc = o - c;
        let b = oc.dot(d);
        let disc = b * b - (oc.norm_squared() - r * r);
        if disc < 0.0 {
            return None;
        }
        let s = disc.sqrt();
        Some((-b - s, -b + s))
    }
    fn cylinder(r: Real, h: Real, o: &Vec3, d: &Vec3) -> Option<(Real, Real)> {
        let (mut lo, mut hi) = (Real::NEG_INFINITY, Real::INFINITY);
        let a = d.x * d.x + d.y * d.y;
        let b = o.x * d.x + o.y * d.y;
        let c = o.x * o.x + o.y * o.y - r * r;
        if a < 1e-15 {
            if c > 0.0 {
                return None;
            }
        } else {
            let disc = b * b - a * c;
            if disc < 0.0 {
                return None;
            }
            let s = disc.sqrt();
            lo = (-b - s) / a;
            hi = (-b + s) / a;
        }
        if !slab(o.z, d.z, h, &mut lo, &mut hi) {
            return None;
        }
        Some((lo, hi))
    }
    match shape {
        Shape::Sphere { radius } => sphere(&Vec3::zeros(), *radius, o, d),
        Shape::Box { size } => {
            let (mut lo, mut hi) = (Real::NEG_INFINITY, Real::INFINITY);
            for k in 0..3 {
                if !slab(o[k], d[k], 0.5 * size[k], &mut lo, &mut hi) {
                    return None;
                }
            }
            Some((lo, hi))
        }
        Shape::Cylinder { radius, length } => cylinder(*radius, 0.5 * length, o, d),
        Shape::Capsule { radius, length } => {
            // Convex: the union of the pieces' intervals is one interval.
            let h = 0.5 * length;
            let pieces = [
                cylinder(*radius, h, o, d),
                sphere(&Vec3::new(0.0, 0.0, h), *radius, o, d),
                sphere(&Vec3::new(0.0, 0.0, -h), *radius, o, d),
            ];
            pieces.iter().flatten().fold(None, |acc: Option<(Real, Real)>, &(a, b)| match acc {
                None => Some((a, b)),
                Some((lo, hi)) => Some((lo.min(a), hi.max(b))),
            })
        }
        Shape::Mesh { .. } => None,
    }
}

/// Closest point of the shape's surface to `x` and the outward unit normal there (shape frame),
/// `None` for meshes. Points inside are pushed out to the nearest face.
pub fn closest_surface_point(shape: &Shape, x: &Vec3) -> Option<(Vec3, Vec3)> {
    fn radial(x: &Vec3) -> (Real, Vector3<Real>) {
        let rho = x.x.hypot(x.y);
        if rho > 1e-12 { (rho, Vec3::new(x.x / rho, x.y / rho, 0.0)) } else { (rho, Vec3::x()) }
    }
    match shape {
        Shape::Sphere { radius } => {
            let n = x.try_normalize(1e-12).unwrap_or_else(Vec3::z);
            Some((n * *radius, n))
        }
        Shape::Box { size } => {
            let h = size * 0.5;
            let outside = (0..3).any(|k| x[k].abs() > h[k]);
            if outside {
                let p = Vec3::new(x.x.clamp(-h.x, h.x), x.y.clamp(-h.y, h.y), x.z.clamp(-h.z, h.z));
                let n = (x - p).try_normalize(1e-15).unwrap_or_else(Vec3::z);
                Some((p, n))
            } else {
                let mut k = 0;
                for j in 1..3 {
                    if h[j] - x[j].abs() < h[k] - x[k].abs() {
                        k = j;
                    }
                }
                let s = if x[k] < 0.0 { -1.0 } else { 1.0 };
                let mut p = *x;
                p[k] = s * h[k];
                let mut n = Vec3::zeros();
                n[k] = s;
                Some((p, n))
            }
        }
        Shape::Cylinder { radius, length } => {
            let (r, h) = (*radius, 0.5 * length);
            let (rho, u) = radial(x);
            if rho > r || x.z.abs() > h {
                let p = u * rho.min(r) + Vec3::new(0.0, 0.0, x.z.clamp(-h, h));
                let n = (x - p).try_normalize(1e-15).unwrap_or(u);
                Some((p, n))
            } else if r - rho <= h - x.z.abs() {
                Some((u * r + Vec3::new(0.0, 0.0, x.z), u))
            } else {
                let s = if x.z < 0.0 { -1.0 } else { 1.0 };
                Some((Vec3::new(x.x, x.y, s * h), Vec3::new(0.0, 0.0, s)))
            }
        }
        Shape::Capsule { radius, length } => {
            let h = 0.5 * length;
            let c = Vec3::new(0.0, 0.0, x.z.clamp(-h, h));
            let n = (x - c).try_normalize(1e-12).unwrap_or_else(|| radial(x).1);
            Some((c + n * *radius, n))
        }
        Shape::Mesh { .. } => None,
    }
}

/// Signed distance of `x` to the shape (negative inside; shape frame), `None` for meshes.
pub fn signed_distance(shape: &Shape, x: &Vec3) -> Option<Real> {
    closest_surface_point(shape, x).map(|(p, n)| (x - p).dot(&n))
}

/// Minimum over the line `o + λ d` of the (convex) signed distance to the shape, by golden-section
/// search on a bracket that provably contains the minimizer: `(λ*, distance)`.
pub(super) fn closest_on_line(shape: &Shape, o: &Vec3, d: &Vec3) -> Option<(Real, Real)> {
    let b = bounding_radius(shape)?;
    let lc = -o.dot(d);
    // The shape contains its origin, so sd(p(λ_c)) ≤ |p(λ_c)|, and sd(p(λ)) ≥ |λ − λ_c| − b.
    let half = (o + d * lc).norm() + b + 1e-9;
    let f = |l: Real| signed_distance(shape, &(o + d * l)).unwrap_or(Real::INFINITY);
    let g = 0.5 * (5.0_f64.sqrt() - 1.0);
    let (mut a, mut c) = (lc - half, lc + half);
    let mut x1 = c - g * (c - a);
    let mut x2 = a + g * (c - a);
    let (mut f1, mut f2) = (f(x1), f(x2));
    for _ in 0..120 {
        if (c - a) < 1e-12 {
            break;
        }
        if f1 < f2 {
            c = x2;
            x2 = x1;
            f2 = f1;
            x1 = c - g * (c - a);
            f1 = f(x1);
        } else {
            a = x1;
            x1 = x2;
            f1 = f2;
            x2 = a + g * (c - a);
            f2 = f(x2);
        }
    }
    let l = 0.5 * (a + c);
    Some((l, f(l)))
}

/// Closest point to `x` (body frame) on the surface of any supported shape in `collisions`:
/// `(index, point, outward normal)` in the body frame, `None` when no shape is supported.
pub fn project_to_surface(collisions: &[Collision], x: &Vec3) -> Option<(usize, Vec3, Vec3)> {
    let mut best: Option<(usize, Vec3, Vec3, Real)> = None;
    for (k, c) in collisions.iter().enumerate() {
        let t = &c.body_x_shape;
        let xs = t.rot.transpose() * (x - t.trans);
        if let Some((p, n)) = closest_surface_point(&c.shape, &xs) {
            let pb = t.transform_point(&p);
            let d = (pb - x).norm_squared();
            if best.is_none_or(|b| d < b.3) {
                best = Some((k, pb, t.rot * n, d));
            }
        }
    }
    best.map(|(k, p, n, _)| (k, p, n))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cylinder_entry_and_projection() {
        let s = Shape::Cylinder { radius: 0.05, length: 0.2 };
        // Line along −x at height z = 0.03: enters at x = +0.05.
        let (a, b) = line_interval(&s, &Vec3::new(0.0, 0.0, 0.03), &Vec3::new(-1.0, 0.0, 0.0)).unwrap();
        assert!((a + 0.05).abs() < 1e-12 && (b - 0.05).abs() < 1e-12);
        let (p, n) = closest_surface_point(&s, &Vec3::new(0.01, 0.0, 0.0)).unwrap();
        assert!((p - Vec3::new(0.05, 0.0, 0.0)).norm() < 1e-12 && (n - Vec3::x()).norm() < 1e-12);
        let (p, n) = closest_surface_point(&s, &Vec3::new(0.0, 0.0, 0.099)).unwrap();
        assert!((p.z - 0.1).abs() < 1e-12 && (n - Vec3::z()).norm() < 1e-12);
        assert!(line_interval(&s, &Vec3::new(0.0, 0.2, 0.0), &Vec3::x()).is_none());
    }
}
