//! Detection stage: contact force and point of each collision or contact, estimated on its
//! isolated link at its residual peak ([`crate::observers::contact`]).

use serde::Serialize;

use super::Trace;
use super::events::{Event, EventKind};
use crate::dynamics::Dynamics;
use crate::io::log::Log;
use crate::observers::contact::{self, ContactEstimator};

/// How an event's contact point was found (its JSON `point_kind` field).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
#[non_exhaustive]
pub enum PointKind {
    /// Entry of the line of action into one of the link's collision shapes.
    Geometry,
    /// The line misses the shapes: the surface point closest to it.
    Closest,
    /// No primitive shape (only meshes, or none): the line's point nearest the link origin.
    Line,
}

impl From<contact::PointKind> for PointKind {
    fn from(kind: contact::PointKind) -> Self {
        match kind {
            contact::PointKind::Entry => PointKind::Geometry,
            contact::PointKind::ClosestToLine => PointKind::Closest,
            contact::PointKind::Unsupported => PointKind::Line,
        }
    }
}

/// Sets force, point, point kind and wrench rank of every collision and contact in `events`
/// whose estimate succeeds and is finite (at sample `isolation_sample` of `log` and `trace`).
/// `bodies` are the bodies the events' `link` indexes (with their collision geometry), `dof` the
/// dynamics' number of coordinates.
pub(super) fn localize<D: Dynamics + ?Sized>(
    bodies: &[crate::model::Body],
    dof: usize,
    dynamics: &mut D,
    log: &Log,
    trace: &Trace,
    events: &mut [Event],
) {
    let mut estimator = ContactEstimator::new(dof);
    for e in events.iter_mut().filter(|e| matches!(e.kind, EventKind::Collision | EventKind::Contact)) {
        let (b, k) = (e.link, e.isolation_sample);
        let Some(body) = bodies.get(b) else { continue };
        let Ok(loc) = estimator.localize(dynamics, b, &body.collisions, &log.q[k], &trace.r[k]) else {
            continue;
        };
        let (f, p) = (loc.force.force, loc.force.point_world);
        if f.iter().chain(p.iter()).all(|v| v.is_finite()) {
            e.force = Some([f.x, f.y, f.z]);
            e.point = Some([p.x, p.y, p.z]);
            e.wrench_rank = Some(loc.wrench.info.rank);
            e.point_kind = Some(loc.point.kind.into());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn point_kinds_keep_their_json_names() {
        let json = |k: contact::PointKind| serde_json::to_string(&PointKind::from(k)).unwrap();
        assert_eq!(json(contact::PointKind::Entry), r#""geometry""#);
        assert_eq!(json(contact::PointKind::ClosestToLine), r#""closest""#);
        assert_eq!(json(contact::PointKind::Unsupported), r#""line""#);
    }
}
