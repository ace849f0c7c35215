//! Offline detection on a closed-loop robot: the momentum residual on the active joints of the
//! reduced dynamics ([`crate::dynamics::closed_loop`]), the same thresholds and events as an open
//! robot, and collisions isolated on the tree's bodies by the range of their Jacobians with respect
//! to the active joints ([`isolate_closed_loop`]): the link, its loop or open sub-chain, and every
//! link that explains the residual.

use super::{DetectError, Detection, Event, EventKind, Options, Trace, detect_in};
use crate::Dynamics;
use crate::Robot;
use crate::dynamics::closed_loop;
use crate::io::log::Log;
use crate::model::closed_loop::ClosedLoopRobot;
use crate::model::{ChildOrder, JointSpec, JointSpecKind, LinkSpec, RobotBuilder};
use crate::observers::isolation::isolate_closed_loop;
use crate::spatial::{Inertia, Mat3, Real, Vec3};

/// Relative fit tolerance of the isolation: a link is a candidate when some wrench on it explains
/// the residual to 5 % (model error and noise leave a few per cent).
pub const ISOLATION_FIT: Real = 0.05;

/// Runs detection on `log` (the active joints' positions, velocities and torques) of the
/// closed-loop robot `robot` with the runtime's reduced dynamics.
///
/// # Errors
/// As [`detect`](super::detect).
pub fn detect_closed_loop(robot: &ClosedLoopRobot, log: &Log, options: &Options) -> Result<Detection, DetectError> {
    let coordinates = coordinates(robot);
    let mut dynamics = closed_loop::runtime(robot);
    detect_in(&coordinates, &mut dynamics, log, options, Some(robot))
}

/// The active joints as a chain (their names, kinds and drives): what the stages before isolation
/// read of a robot (its coordinates and friction), and what a report of the residuals needs (one
/// joint per coordinate); its kinematics and inertias are not the robot's.
pub fn coordinates(robot: &ClosedLoopRobot) -> Robot {
    let mut b = RobotBuilder::new(robot.name(), robot.tree().source());
    b.order = ChildOrder::Declaration;
    let unit = Inertia::from_com(1.0, &Vec3::zeros(), &Mat3::identity());
    b.link(LinkSpec::new("coordinates", Inertia::zero()));
    for (k, &j) in robot.active().iter().enumerate() {
        let joint = &robot.tree().joints()[j];
        b.link(LinkSpec::new(format!("coordinate{k}"), unit));
        let parent = if k == 0 { "coordinates".to_string() } else { format!("coordinate{}", k - 1) };
        let mut spec =
            JointSpec::new(joint.name.clone(), JointSpecKind::Moving(joint.kind), parent, format!("coordinate{k}"));
        spec.drive = joint.drive;
        b.joint(spec);
    }
    match b.build() {
        Ok(r) => r,
        // A chain of unit bodies with the tree's (valid) joint names and drives always builds.
        Err(e) => unreachable!("the coordinates of a valid closed-loop robot: {e}"),
    }
}

/// An event's isolation: link, name, loops, candidates.
type Isolated = (usize, String, Option<Vec<String>>, Option<Vec<String>>);

/// Re-isolates every collision and contact of `events` on the tree's bodies at its residual peak.
pub(super) fn isolate<D: Dynamics + ?Sized>(
    robot: &ClosedLoopRobot,
    dynamics: &mut D,
    log: &Log,
    trace: &Trace,
    events: &mut [Event],
) {
    let tree = robot.tree();
    // The isolation of the last collision or contact, which the next end event closes.
    let mut open: Option<Isolated> = None;
    for e in events.iter_mut() {
        match e.kind {
            EventKind::Collision | EventKind::Contact => {
                let k = e.isolation_sample;
                if let Ok(Some(iso)) = isolate_closed_loop(robot, dynamics, &log.q[k], &trace.r[k], ISOLATION_FIT) {
                    e.link = iso.body;
                    e.link_name = tree.bodies()[iso.body].name.clone();
                    e.loops = Some(iso.loops.iter().map(|&l| robot.loops()[l].name.clone()).collect());
                    e.candidates = Some(iso.candidates.iter().map(|&b| tree.bodies()[b].name.clone()).collect());
                }
                open = Some((e.link, e.link_name.clone(), e.loops.clone(), e.candidates.clone()));
            }
            EventKind::End => {
                if let Some((link, name, loops, candidates)) = open.take() {
                    (e.link, e.link_name, e.loops, e.candidates) = (link, name, loops, candidates);
                }
            }
            _ => {}
        }
    }
}
