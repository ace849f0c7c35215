//! Offline detection on a logged run: residuals, thresholds, events with isolation — the engine
//! behind `resgen detect`.
//!
//! [`detect`] is a pipeline of stages, each a function of the previous one's output:
//!
//! 1. **Model choice** (`select`): the momentum residual ([`crate::observers::momentum`]) is run
//!    over every sample for each friction × torque-timing combination the options leave open, and
//!    the one with the smaller residuals is kept (`residuals` runs one configuration: velocity
//!    from the log, by central differences of the positions or from the velocity observer;
//!    optionally the energy residual and a low-bandwidth residual). On a log longer than
//!    20 000 samples the candidates are compared on ten stretches of it (20 000 samples in all)
//!    and only the chosen one runs over the whole log.
//! 2. **Thresholds** (`thresholds`): given by the user or, by default, derived from the log
//!    itself; per-sample exceedance and quiet flags.
//! 3. **Events** (`events`): an event starts at the first sample where a residual component
//!    exceeds its threshold (with the energy residual, when it exceeds its own threshold too: seed
//!    003's combined rule). An event owns the components on its body's path and subtree; it
//!    deepens when a component below its body exceeds later (a filter still rising, a contact that
//!    builds up), so the link is the deepest excited body ([`crate::observers::isolation`]); it
//!    ends when its components have stayed below half their thresholds for a hold time.
//!    Components no active event explains (a contact on another branch of a tree, a fault on
//!    another motor) start events of their own, so simultaneous contacts are reported separately.
//! 4. **Classification** (`classify`, optional): hard collisions or intentional contacts.
//! 5. **Localization** (`localize`): contact force and point at the event's residual peak.
//!
//! Default thresholds: per joint `ε_i = max(ε_min, |median(r_i)| + 10 · 1.4826 · MAD(r_i))`, a
//! robust estimate of the residual's collision-free noise band (contacts occupy a minority of the
//! samples, so they barely move the median and the MAD); `ε_min` is 0.1 N·m (0.1 N for
//! prismatic joints).
//!
//! # Limits on long logs
//!
//! The stages need the whole residual (thresholds are medians over the log, events look back to
//! their onset), so the log and one residual trace are held in memory: about 380 bytes per sample
//! for a 7-DoF robot (the log's positions, velocities and torques, and the residual; the flags are
//! evaluated sample by sample, not stored), growing linearly with the DoF. A 10⁶-sample log
//! (1000 s at 1 kHz) of the Panda takes 0.38 GB and 18 s of CPU with the default options
//! (about 18 µs per sample: one residual run, plus the model choice's fixed cost); memory is the
//! limit, at roughly 2.5 million samples per GB. Split longer logs (or logs on small machines)
//! into pieces that overlap by a few seconds. `benches/src/bin/detect_scale.rs` measures each
//! stage.
//!
//! Indices are 0-based throughout (body `i` is moved by joint `i`); only the JSON form of an
//! [`Event`] counts links from 1, as the papers do.

mod calibration;
mod classify;
mod closed_loop;
pub mod elastic;
mod error;
mod events;
mod localize;
mod residuals;
mod select;
mod thresholds;

pub use calibration::calibration_data;
pub use closed_loop::{ISOLATION_FIT, coordinates as closed_loop_coordinates, detect_closed_loop};
pub use error::DetectError;
pub use events::{Event, EventKind};
pub use localize::PointKind;
pub use thresholds::MIN_THRESHOLD;

use crate::Robot;
use crate::dynamics::Dynamics;
use crate::io::log::Log;
use crate::observers::momentum::Discretization;
use crate::observers::velocity_threshold::VelocityThresholds;
use crate::spatial::Real;

/// Where joint velocities come from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum VelocitySource {
    /// The log's `qd` columns.
    Measured,
    /// Central differences of the logged positions (second-order one-sided at the ends): offline,
    /// the next sample is known, so the estimate has no half-sample lag.
    Difference,
    /// The reduced-order velocity observer of Cristofaro & De Luca ([`crate::observers::velocity`])
    /// with gain `k₀` (1/s), fed with positions and torques only; initialized with the central
    /// difference at the first sample.
    Observer(Real),
}

/// Thresholds of the momentum residual.
#[derive(Clone, Debug, PartialEq)]
pub enum Thresholds {
    /// Derived from the log (see the [module docs](self)).
    Auto,
    /// One value for every joint.
    Uniform(Real),
    /// One value per joint.
    PerJoint(Vec<Real>),
    /// Seed 004's velocity-based thresholds calibrated on a collision-free log
    /// ([`crate::observers::velocity_threshold`]); the observer then uses their gain and
    /// discretization.
    Calibrated(Box<VelocityThresholds>),
}

/// What an event reports.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    /// Link collisions (isolation: the deepest excited body).
    Collision,
    /// Actuator faults (isolation: the excited components, one-to-one).
    Fault,
}

/// Options of [`detect`].
#[derive(Clone, Debug, PartialEq)]
pub struct Options {
    /// Observer gain `K_o` (1/s), the same on every joint.
    pub gain: Real,
    /// Discretization of the residual.
    pub discretization: Discretization,
    /// Velocity source.
    pub velocity: VelocitySource,
    /// Momentum thresholds.
    pub thresholds: Thresholds,
    /// Energy residual `(gain, threshold)`; `None`: momentum only.
    pub energy: Option<(Real, Real)>,
    /// Subtract the robot's friction model (`Drive` coefficients): `Some(true)`/`Some(false)`, or
    /// `None` to decide from the log — both are run and the one whose residuals are smaller
    /// (sum over joints of the median `|r_i|`) is kept, since a log may come from a plant with or
    /// without the file's friction (reference rigid-body simulators ignore URDF damping).
    pub friction: Option<bool>,
    /// Whether the logged torque of a sample acts until the next one (`Some(true)`: a controller's
    /// zero-order hold; `Some(false)`: a sampled continuous signal, interpolated), or `None` to
    /// decide from the log as for `friction`.
    pub torque_hold: Option<bool>,
    /// Time every component must stay below half its threshold to end an event (s).
    pub end_hold: Real,
    /// Collisions or actuator faults.
    pub mode: Mode,
    /// Tell hard collisions from intentional contacts (seed 000, "Collision or collaboration?"):
    /// a second residual at a tenth of the gain runs alongside; an event whose high-bandwidth
    /// residual stays close to the low-bandwidth one (`max ‖r_high − r_low‖ < ½ max ‖r_high‖` over
    /// `3 / K_low` after the onset) has little high-frequency content and is reported as `contact`.
    pub classify: bool,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            gain: 100.0,
            discretization: Discretization::Exact,
            velocity: VelocitySource::Measured,
            thresholds: Thresholds::Auto,
            energy: None,
            friction: None,
            torque_hold: None,
            end_hold: 0.05,
            mode: Mode::Collision,
            classify: false,
        }
    }
}

/// Residual traces of a run (for `--residuals` and plots).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Trace {
    /// Sample times.
    pub t: Vec<Real>,
    /// Momentum residual per sample.
    pub r: Vec<Vec<Real>>,
    /// Energy residual per sample (empty without the energy residual).
    pub sigma: Vec<Real>,
}

/// Result of [`detect`].
#[derive(Clone, Debug, PartialEq)]
pub struct Detection {
    /// Events in time order.
    pub events: Vec<Event>,
    /// Residual traces.
    pub trace: Trace,
    /// Thresholds used, per joint.
    pub thresholds: Vec<Real>,
    /// Energy threshold used.
    pub energy_threshold: Option<Real>,
    /// Whether the friction model was subtracted.
    pub friction: bool,
    /// Whether the torque was taken as held between samples.
    pub torque_hold: bool,
}

/// Runs detection on `log` with `dynamics` of `robot` (see the [module docs](self)).
///
/// # Errors
/// A log whose joint count differs from the robot's, a velocity source the log cannot provide,
/// fewer than two samples, thresholds that do not fit the robot or the log
/// ([`DetectError`] says which), or a sample the observer refuses.
pub fn detect<D: Dynamics + ?Sized>(
    robot: &Robot,
    dynamics: &mut D,
    log: &Log,
    options: &Options,
) -> Result<Detection, DetectError> {
    detect_in(robot, dynamics, log, options, None)
}

/// [`detect`] with `robot` standing for the coordinates of the closed-loop robot `closed` when
/// given (its names, drives), whose collisions are then isolated on the tree's bodies.
fn detect_in<D: Dynamics + ?Sized>(
    robot: &Robot,
    dynamics: &mut D,
    log: &Log,
    options: &Options,
    closed: Option<&crate::model::closed_loop::ClosedLoopRobot>,
) -> Result<Detection, DetectError> {
    let dt = check(robot, log, options)?;
    let (choice, run) = select::select(robot, dynamics, log, dt, options)?;
    let thresholds = thresholds::momentum(&options.thresholds, &run.trace, robot.dof());
    let flags = thresholds::Flags::new(&run.trace, &thresholds, run.exceeded);
    let energy_threshold = options.energy.map(|(_, e)| e);
    let segmentation = events::Segmentation { mode: options.mode, end_hold: options.end_hold, energy_threshold };
    let mut events = segmentation.run(robot, &run.trace, &flags);
    if let Some(r_low) = &run.low_gain {
        classify::classify(&mut events, &run.trace, r_low, options.gain);
    }
    match closed {
        None => localize::localize(robot.bodies(), robot.dof(), dynamics, log, &run.trace, &mut events),
        Some(cl) => {
            closed_loop::isolate(cl, dynamics, log, &run.trace, &mut events);
            localize::localize(cl.tree().bodies(), cl.dof(), dynamics, log, &run.trace, &mut events);
        }
    }
    Ok(Detection {
        events,
        trace: run.trace,
        thresholds,
        energy_threshold,
        friction: choice.friction,
        torque_hold: choice.torque_hold,
    })
}

/// Checks that `log` and `options` fit `robot`; returns the log's sample time.
fn check(robot: &Robot, log: &Log, options: &Options) -> Result<Real, DetectError> {
    let n = robot.dof();
    if log.dof() != n {
        return Err(DetectError::JointCount { log: log.dof(), robot: n });
    }
    let dt = log.sample_time().ok_or(DetectError::TooFewSamples { samples: log.len() })?;
    if options.velocity == VelocitySource::Measured && log.qd.is_none() {
        return Err(DetectError::NoVelocity);
    }
    thresholds::check(&options.thresholds, n, dt)?;
    Ok(dt)
}
