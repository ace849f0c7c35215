//! The constant-velocity runs of the friction step (see the [module docs](super)).

use nalgebra::DMatrix;

use super::{ExcitationError, JointWindow, joint_windows, max_samples, non_negative, positive};
use crate::Robot;
use crate::dynamics::DimensionError;
use crate::sim::Trajectory;
use crate::spatial::Real;

/// Options of [`friction_runs`].
#[derive(Clone, Debug, PartialEq)]
pub struct FrictionRunOptions {
    /// Plateau speeds per joint and direction, at least 2; default 4. They are equally spaced from
    /// `max(min_speed, v_top / speeds)` to the fastest speed `v_top` whose sweep fits the joint's
    /// range and velocity limit.
    pub speeds: usize,
    /// Duration of each plateau (s, > 0); default 1.5. With
    /// [`FrictionOptions`](crate::ident::friction::FrictionOptions)' defaults (a 0.1 s derivative
    /// window, 0.05 s trimmed at each end, 0.5 s at least) a plateau must last about 0.7 s.
    pub plateau: Real,
    /// Rest between two motions (s, ≥ 0); default 0.5.
    pub dwell: Real,
    /// Distance kept from each position limit (rad or m, ≥ 0); default 0.05.
    pub margin: Real,
    /// Velocity limit (rad/s or m/s), as for the excitation ([`super::joint_windows`]).
    pub velocity_limit: Option<Real>,
    /// Acceleration limit of the ramps (rad/s² or m/s²), as for the excitation.
    pub acceleration_limit: Option<Real>,
    /// Least plateau speed (rad/s or m/s, > 0); default 0.05, above `FrictionOptions::min_speed`
    /// (0.02).
    pub min_speed: Real,
    /// Sample time (s, > 0); default 0.001. Every switching time of the profiles is a sample time.
    pub dt: Real,
    /// The configuration every joint holds while another moves, and about which it sweeps (length
    /// `n`, each within its range); `None`: the middle of each range.
    pub hold: Option<Vec<Real>>,
}

impl Default for FrictionRunOptions {
    fn default() -> Self {
        FrictionRunOptions {
            speeds: 4,
            plateau: 1.5,
            dwell: 0.5,
            margin: 0.05,
            velocity_limit: None,
            acceleration_limit: None,
            min_speed: 0.05,
            dt: 1e-3,
            hold: None,
        }
    }
}

/// One plateau of constant speed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plateau {
    /// Time the plateau starts (s).
    pub start: Real,
    /// Time it ends (s).
    pub end: Real,
    /// Its speed (rad/s or m/s, signed).
    pub speed: Real,
}

/// The runs of one joint.
#[derive(Clone, Debug, PartialEq)]
pub struct JointRun {
    /// Joint index (0-based).
    pub joint: usize,
    /// Time the joint starts moving (s).
    pub start: Real,
    /// Time it is back at its hold position and at rest (s).
    pub end: Real,
    /// The plateaus, in time order: each speed up and down in turn.
    pub plateaus: Vec<Plateau>,
}

/// The result of [`friction_runs`].
#[derive(Clone, Debug, PartialEq)]
pub struct FrictionRuns {
    /// The samples, every joint, at rest at the hold configuration at the first and last sample.
    pub trajectory: Trajectory,
    /// The runs of each joint, in joint order.
    pub joints: Vec<JointRun>,
    /// The effective limits of each joint.
    pub windows: Vec<JointWindow>,
    /// The hold configuration.
    pub hold: Vec<Real>,
}

/// A constant acceleration of one joint for a number of sample periods.
#[derive(Clone, Copy, Debug)]
struct Segment {
    steps: usize,
    acceleration: Real,
}

/// A rest-to-rest motion of one joint: its segments, its end position, and the segment that is the
/// plateau (if any).
struct Motion {
    segments: Vec<Segment>,
    target: Real,
    plateau: Option<(usize, Real)>,
}

/// The rest-to-rest trapezoid (or triangle) over `distance` within `speed` and `acceleration`,
/// with every switch at a multiple of `dt`; exact over `distance`.
fn rest_to_rest(from: Real, distance: Real, speed: Real, acceleration: Real, dt: Real) -> Motion {
    let target = from + distance;
    let d = distance.abs();
    if d == 0.0 {
        return Motion { segments: Vec::new(), target, plateau: None };
    }
    let (ramp, cruise) = if d <= speed * speed / acceleration {
        (((d / acceleration).sqrt() / dt).ceil().max(1.0), 0.0)
    } else {
        let ramp = (speed / (acceleration * dt)).ceil().max(1.0);
        (ramp, (d / (speed * dt) - ramp).ceil().max(0.0))
    };
    let v = distance / ((ramp + cruise) * dt);
    let a = v / (ramp * dt);
    let segments = vec![
        Segment { steps: ramp as usize, acceleration: a },
        Segment { steps: cruise as usize, acceleration: 0.0 },
        Segment { steps: ramp as usize, acceleration: -a },
    ];
    Motion { segments, target, plateau: None }
}

/// The sweep at `speed` (signed) with a plateau of `cruise` steps: a ramp at (at most)
/// `acceleration`, the plateau, a ramp down.
fn sweep(from: Real, speed: Real, cruise: usize, acceleration: Real, dt: Real) -> Motion {
    let ramp = (speed.abs() / (acceleration * dt)).ceil().max(1.0);
    let a = speed / (ramp * dt);
    let r = ramp as usize;
    let segments = vec![
        Segment { steps: r, acceleration: a },
        Segment { steps: cruise, acceleration: 0.0 },
        Segment { steps: r, acceleration: -a },
    ];
    Motion { segments, target: from + speed * (ramp + cruise as Real) * dt, plateau: Some((1, speed)) }
}

/// The travel of a sweep at `speed` with a plateau of `cruise` steps.
fn sweep_travel(speed: Real, cruise: usize, acceleration: Real, dt: Real) -> Real {
    speed * ((speed / (acceleration * dt)).ceil().max(1.0) + cruise as Real) * dt
}

/// The constant-velocity runs of every joint of `robot` (see the [module docs](super)): joint by
/// joint, the others holding `hold`, each joint sweeps about its hold position at
/// `options.speeds` speeds, each up and then down, slowest first, with a rest of
/// `options.dwell` before and after every motion. Positions, velocities and accelerations are
/// exact at every sample (piecewise-constant acceleration switching at sample times), and within
/// the limits of [`super::joint_windows`].
///
/// # Errors
/// [`ExcitationError::NoJoints`]; [`ExcitationError::InvalidOption`] for fewer than 2 speeds or a
/// duration, speed, margin or limit that is not finite and positive (margin and dwell: ≥ 0);
/// [`ExcitationError::InfeasibleLimits`]; [`ExcitationError::Dimension`] for a hold configuration of
/// another length, [`ExcitationError::HoldOutOfRange`] for a hold position outside its range;
/// [`ExcitationError::RangeTooSmall`] naming a joint whose range or velocity limit does not allow
/// plateaus faster than `min_speed`; [`ExcitationError::TooManySamples`] beyond [`max_samples`].
pub fn friction_runs(robot: &Robot, options: &FrictionRunOptions) -> Result<FrictionRuns, ExcitationError> {
    let n = robot.dof();
    if n == 0 {
        return Err(ExcitationError::NoJoints { robot: robot.name().to_string() });
    }
    if options.speeds < 2 {
        return Err(ExcitationError::InvalidOption {
            option: "speeds",
            value: options.speeds as Real,
            problem: "must be at least 2 (two speeds separate viscous from Coulomb friction)",
        });
    }
    let plateau = positive("plateau", options.plateau)?;
    let dwell = non_negative("dwell", options.dwell)?;
    let min_speed = positive("min_speed", options.min_speed)?;
    let dt = positive("dt", options.dt)?;
    let windows = joint_windows(robot, options.margin, options.velocity_limit, options.acceleration_limit)?;
    let hold = match &options.hold {
        Some(h) if h.len() != n => {
            return Err(DimensionError { input: "hold (one position per joint)", expected: n, got: h.len() }.into());
        }
        Some(h) => h.clone(),
        None => windows.iter().map(JointWindow::center).collect(),
    };
    for (i, (&h, w)) in hold.iter().zip(&windows).enumerate() {
        if !(h >= w.lower && h <= w.upper) {
            let name = robot.joints()[i].name.clone();
            return Err(ExcitationError::HoldOutOfRange { joint: i, name, value: h, lower: w.lower, upper: w.upper });
        }
    }
    let cruise = (plateau / dt).round().max(1.0) as usize;
    let rest = Segment { steps: (dwell / dt).round() as usize, acceleration: 0.0 };
    // Each joint's plan: its motions, with rests between them.
    let mut plans: Vec<Vec<Motion>> = Vec::with_capacity(n);
    for (i, w) in windows.iter().enumerate() {
        let (h, alpha) = (hold[i], w.acceleration);
        let room = 2.0 * (h - w.lower).min(w.upper - h);
        let travel = |v: Real| sweep_travel(v, cruise, alpha, dt);
        // The fastest speed whose sweep fits: the continuous bound, then down to the discrete one.
        let t_p = cruise as Real * dt;
        let mut top = w.velocity.min(0.5 * alpha * (-t_p + (t_p * t_p + 4.0 * room / alpha).sqrt()));
        for _ in 0..200 {
            if travel(top) <= room {
                break;
            }
            top *= room / travel(top) * (1.0 - 1e-9);
        }
        if !(top > min_speed && travel(top) <= room) {
            let name = robot.joints()[i].name.clone();
            return Err(ExcitationError::RangeTooSmall { joint: i, name, room, top_speed: top, min_speed });
        }
        let k = options.speeds;
        let low = min_speed.max(top / k as Real);
        let rest_motion = || Motion { segments: vec![rest], target: Real::NAN, plateau: None };
        let mut plan = vec![rest_motion()];
        let mut at = h;
        for s in 0..k {
            let v = low + (top - low) * s as Real / (k - 1) as Real;
            let start = h - 0.5 * travel(v);
            let m = rest_to_rest(at, start - at, w.velocity, alpha, dt);
            at = m.target;
            plan.push(m);
            plan.push(rest_motion());
            for speed in [v, -v] {
                let m = sweep(at, speed, cruise, alpha, dt);
                at = m.target;
                plan.push(m);
                plan.push(rest_motion());
            }
        }
        plan.push(rest_to_rest(at, h - at, w.velocity, alpha, dt));
        plan.push(rest_motion());
        plans.push(plan);
    }
    let steps: usize = plans.iter().flatten().flat_map(|m| &m.segments).map(|s| s.steps).sum();
    let max = max_samples(n);
    if steps + 1 > max {
        return Err(ExcitationError::TooManySamples { samples: (steps + 1) as Real, max });
    }
    // Integrate exactly: piecewise-constant acceleration, samples at the step boundaries.
    let rows = steps + 1;
    let time: Vec<Real> = (0..rows).map(|k| (k as Real * dt * 1e9).round() / 1e9).collect();
    let (mut q, mut qd, mut qdd) = (DMatrix::zeros(rows, n), DMatrix::zeros(rows, n), DMatrix::zeros(rows, n));
    for k in 0..rows {
        for i in 0..n {
            q[(k, i)] = hold[i];
        }
    }
    let mut joints = Vec::with_capacity(n);
    let mut k = 0;
    for (i, plan) in plans.iter().enumerate() {
        let start = time[k];
        let mut plateaus = Vec::new();
        let (mut x, mut v) = (hold[i], 0.0);
        for m in plan {
            for (index, seg) in m.segments.iter().enumerate() {
                if let Some((p, speed)) = m.plateau
                    && p == index
                {
                    plateaus.push(Plateau { start: time[k], end: time[k + seg.steps], speed });
                }
                for _ in 0..seg.steps {
                    (q[(k, i)], qd[(k, i)], qdd[(k, i)]) = (x, v, seg.acceleration);
                    x += v * dt + 0.5 * seg.acceleration * dt * dt;
                    v += seg.acceleration * dt;
                    k += 1;
                }
            }
            // A motion ends at rest at its target (the sums above round by ~1e-15).
            if m.target.is_finite() {
                (x, v) = (m.target, 0.0);
            }
        }
        // The joint holds its final position (its hold position) from here on.
        for r in k..rows {
            q[(r, i)] = x;
        }
        joints.push(JointRun { joint: i, start, end: time[k], plateaus });
    }
    let trajectory = Trajectory::new(time, q, qd, qdd)?;
    Ok(FrictionRuns { trajectory, joints, windows, hold })
}
