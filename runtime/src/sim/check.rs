//! The checks of a scenario before it runs: sizes against the robot, and every value against what
//! the simulator accepts, with the limits of one run.
//!
//! Limits of one run, and why:
//! - `control_dt` in `[1e-6, 1e6]` s and `duration` in `[0, 1e6]` s: time stamps are rounded to
//!   the nanosecond, and `t · 10⁹` stays below 2⁵³, so they keep that resolution;
//! - at most [`max_samples`] samples (`duration / control_dt + 1`): the samples, the log built from
//!   them and its CSV text are held in memory, about [`bytes_per_sample`] bytes each, within
//!   [`SAMPLE_MEMORY`] (2 GiB): 1.3 million samples, 22 minutes at 1 kHz, for a 7-joint robot;
//! - at most [`MAX_STEPS`] integration steps (samples × substeps): about 22 µs each for a 7-joint
//!   robot, 40 minutes in all;
//! - `|q0|`, `|q̇0|` ≤ 10⁶, the bound beyond which a run counts as diverged.

use super::error::{InvalidValue, Problem, ScenarioError};
use super::{Controller, FaultKind, Reference, Scenario};
use crate::Robot;
use crate::spatial::Real;

/// Shortest control period (s): time stamps are rounded to the nanosecond.
pub const MIN_CONTROL_DT: Real = 1e-6;
/// Longest run and control period (s): `t · 10⁹` stays below 2⁵³, so nanosecond time stamps are
/// exact.
pub const MAX_DURATION: Real = 1e6;
/// Largest `|q0|` and `|q̇0|`: beyond it the state counts as diverged.
pub const STATE_BOUND: Real = 1e6;
/// Memory the samples of one run may take, with the log and its CSV text (bytes): 2 GiB.
pub const SAMPLE_MEMORY: usize = 2 << 30;
/// Most integration steps (samples × substeps) of one run.
pub const MAX_STEPS: usize = 100_000_000;

/// Estimated memory of one sample of a run of a robot with `dof` joints, as `resgen simulate` holds
/// it (bytes): the [`Sample`](super::Sample) (six vectors: 24-byte headers, allocations, 8 bytes a
/// value), its copy in the log (`q`, `q̇`, `τ`) and the CSV text of the log and the ground truth
/// (about 20 bytes a value): 256 + 32 · (1 + 6 · dof), 1.6 kB for 7 joints (1.3 kB measured).
pub fn bytes_per_sample(dof: usize) -> usize {
    256 + 32 * (1 + 6 * dof)
}

/// The most samples one run of a robot with `dof` joints may have: [`SAMPLE_MEMORY`] /
/// [`bytes_per_sample`] (1 315 860 for 7 joints).
pub fn max_samples(dof: usize) -> usize {
    SAMPLE_MEMORY / bytes_per_sample(dof)
}

/// Checks that the sizes of `scenario` fit `plant` and `controller_model`; returns the
/// controller's gains.
pub(super) fn sizes<'s>(
    plant: &Robot,
    controller_model: &Robot,
    scenario: &'s Scenario,
) -> Result<(&'s [Real], &'s [Real]), ScenarioError> {
    sizes_of(plant.dof(), plant.dof(), controller_model.dof(), scenario)
}

/// [`sizes`] for a plant of `n` coordinates and `bodies` bodies, and a controller's model of
/// `model_n` coordinates.
pub(super) fn sizes_of(
    n: usize,
    bodies: usize,
    model_n: usize,
    scenario: &Scenario,
) -> Result<(&[Real], &[Real]), ScenarioError> {
    if model_n != n {
        return Err(ScenarioError::ControllerModel { model: model_n, plant: n });
    }
    if scenario.q0.len() != n || scenario.qd0.len() != n {
        return Err(ScenarioError::InitialState { n });
    }
    let reference_fits = match &scenario.reference {
        Reference::Setpoint(q) => q.len() == n,
        Reference::Sinusoid { offset, amplitude, omega } => [offset, amplitude, omega].iter().all(|v| v.len() == n),
        Reference::Trajectory(tr) => tr.dof() == n,
    };
    if !reference_fits {
        return Err(ScenarioError::Reference { n });
    }
    if let Some(c) = scenario.contacts.iter().find(|c| c.body >= bodies) {
        return Err(ScenarioError::ContactBody { body: c.body, n: bodies });
    }
    if let Some(f) = scenario.faults.iter().find(|f| f.joint >= n) {
        return Err(ScenarioError::FaultJoint { joint: f.joint, n });
    }
    let (kp, kd) = match &scenario.controller {
        Controller::PdGravity { kp, kd } | Controller::ComputedTorque { kp, kd } => (kp, kd),
    };
    if kp.len() != n || kd.len() != n {
        return Err(ScenarioError::Gains { n });
    }
    Ok((kp, kd))
}

fn invalid(key: impl Into<String>, value: Real, problem: Problem) -> InvalidValue {
    InvalidValue { key: key.into(), value, problem }
}

/// `value` must be finite.
fn finite(key: &str, value: Real) -> Result<(), InvalidValue> {
    if value.is_finite() { Ok(()) } else { Err(invalid(key, value, Problem::NotFinite)) }
}

/// `value` must be finite and ≥ 0.
fn non_negative(key: &str, value: Real) -> Result<(), InvalidValue> {
    finite(key, value)?;
    if value < 0.0 { Err(invalid(key, value, Problem::Negative)) } else { Ok(()) }
}

/// Every value of the per-joint vector `key` must be finite (and ≥ 0 when `sign`, at most
/// `bound` in magnitude when given).
fn per_joint(
    names: &[String],
    key: &str,
    values: &[Real],
    sign: bool,
    bound: Option<(Real, &'static str)>,
) -> Result<(), InvalidValue> {
    for (i, &v) in values.iter().enumerate() {
        let name = names.get(i).map_or("?", String::as_str);
        let key = format!("{key} (joint {} \"{name}\")", i + 1);
        if sign {
            non_negative(&key, v)?
        } else {
            finite(&key, v)?
        }
        if let Some((b, why)) = bound
            && v.abs() > b
        {
            return Err(invalid(key, v, Problem::OutOfRange { range: format!("[-{b}, {b}]"), why }));
        }
    }
    Ok(())
}

/// The time of the last sample of a run (as the run computes it).
pub(super) fn last_sample_time(s: &Scenario) -> Real {
    let steps = (s.duration / s.control_dt).round();
    (steps * s.control_dt * 1e9).round() / 1e9
}

/// Duration, control period, substeps and the limits of one run, with `bytes` of memory a sample.
fn timing(dof: usize, bytes: usize, s: &Scenario) -> Result<(), InvalidValue> {
    non_negative("duration", s.duration)?;
    finite("control_dt", s.control_dt)?;
    if !(MIN_CONTROL_DT..=MAX_DURATION).contains(&s.control_dt) {
        let why = "time stamps are rounded to the nanosecond";
        let range = format!("[{MIN_CONTROL_DT:e}, {MAX_DURATION:e}] s");
        return Err(invalid("control_dt", s.control_dt, Problem::OutOfRange { range, why }));
    }
    let samples = (s.duration / s.control_dt).round() + 1.0;
    let max = SAMPLE_MEMORY / bytes;
    if samples > max as Real {
        let problem = Problem::TooManySamples { control_dt: s.control_dt, samples, max, dof, bytes };
        return Err(invalid("duration", s.duration, problem));
    }
    if s.duration > MAX_DURATION {
        let why = "time stamps keep their nanosecond resolution up to there; split the run";
        let range = format!("[0, {MAX_DURATION:e}] s");
        return Err(invalid("duration", s.duration, Problem::OutOfRange { range, why }));
    }
    if s.substeps == 0 {
        let hint = "give at least 1 integration step per control period";
        return Err(invalid("substeps", 0.0, Problem::NotPositive { hint }));
    }
    let steps = (samples - 1.0) * s.substeps as Real;
    if steps > MAX_STEPS as Real {
        return Err(invalid("substeps", s.substeps as Real, Problem::TooManySteps { steps }));
    }
    Ok(())
}

/// Contacts: finite start, force and point; an end after the start and after t = 0 (or ∞); a
/// start not after the last sample; a ramp time ≥ 0.
fn contacts(s: &Scenario, last: Real) -> Result<(), InvalidValue> {
    for (k, c) in s.contacts.iter().enumerate() {
        let key = |field: &str| format!("[[contact]] {}: {field}", k + 1);
        finite(&key("start"), c.start)?;
        if c.end.is_nan() {
            return Err(invalid(key("end"), c.end, Problem::NotFinite));
        }
        if c.end <= c.start {
            return Err(invalid(key("end"), c.end, Problem::EndNotAfterStart { start: c.start }));
        }
        if c.end <= 0.0 {
            return Err(invalid(key("end"), c.end, Problem::EndsBeforeRun));
        }
        if c.start > last {
            return Err(invalid(key("start"), c.start, Problem::AfterLastSample { last, what: "contact" }));
        }
        non_negative(&key("rise"), c.rise)?;
        for v in c.force.iter() {
            finite(&key("force"), *v)?;
        }
        for v in c.point.iter() {
            finite(&key("point"), *v)?;
        }
    }
    Ok(())
}

/// Faults: a finite start not after the last sample, a finite bias, an effectiveness in `[0, 1]`.
fn faults(s: &Scenario, last: Real) -> Result<(), InvalidValue> {
    for (k, f) in s.faults.iter().enumerate() {
        let key = |field: &str| format!("[[fault]] {}: {field}", k + 1);
        finite(&key("start"), f.start)?;
        if f.start > last {
            return Err(invalid(key("start"), f.start, Problem::AfterLastSample { last, what: "fault" }));
        }
        match f.kind {
            FaultKind::Bias(b) => finite(&key("bias"), b)?,
            FaultKind::LossOfEffectiveness(e) => {
                finite(&key("effectiveness"), e)?;
                if !(0.0..=1.0).contains(&e) {
                    let why = "the fraction of the commanded torque the motor delivers";
                    let range = "[0, 1]".to_string();
                    return Err(invalid(key("effectiveness"), e, Problem::OutOfRange { range, why }));
                }
            }
            FaultKind::TotalLoss => {}
        }
    }
    Ok(())
}

/// Checks every value of `s` (sizes checked first, by [`sizes`]): see [`InvalidValue`] and the
/// limits of this module.
pub(crate) fn values(robot: &Robot, s: &Scenario) -> Result<(), InvalidValue> {
    values_with_memory(robot, s, bytes_per_sample(robot.dof()))
}

/// [`values`] for a robot whose coordinates are the joints `names` (a closed-loop robot's active
/// joints).
pub(crate) fn values_named(names: &[String], s: &Scenario) -> Result<(), InvalidValue> {
    values_of(names, s, bytes_per_sample(names.len()))
}

/// [`values`] with `bytes` of memory a sample (an elastic robot's samples also hold its motor
/// side: they count as those of a robot with twice the joints).
pub(super) fn values_with_memory(robot: &Robot, s: &Scenario, bytes: usize) -> Result<(), InvalidValue> {
    let names: Vec<String> = robot.joints().iter().map(|j| j.name.clone()).collect();
    values_of(&names, s, bytes)
}

/// [`values_with_memory`] with the joints' names in q order.
fn values_of(names: &[String], s: &Scenario, bytes: usize) -> Result<(), InvalidValue> {
    let robot = names;
    timing(names.len(), bytes, s)?;
    let range = Some((STATE_BOUND, "the physical range of the simulator: beyond it a run counts as diverged"));
    per_joint(robot, "q0", &s.q0, false, range)?;
    per_joint(robot, "qd0", &s.qd0, false, range)?;
    match &s.reference {
        Reference::Setpoint(q) => per_joint(robot, "reference.setpoint", q, false, None)?,
        Reference::Sinusoid { offset, amplitude, omega } => {
            per_joint(robot, "reference.sinusoid.offset", offset, false, None)?;
            per_joint(robot, "reference.sinusoid.amplitude", amplitude, false, None)?;
            per_joint(robot, "reference.sinusoid.omega", omega, false, None)?;
        }
        // Finite by construction (`Trajectory::new`).
        Reference::Trajectory(_) => {}
    }
    let (Controller::PdGravity { kp, kd } | Controller::ComputedTorque { kp, kd }) = &s.controller;
    per_joint(robot, "controller.kp", kp, true, None)?;
    per_joint(robot, "controller.kd", kd, true, None)?;
    let last = last_sample_time(s);
    contacts(s, last)?;
    faults(s, last)?;
    let n = &s.sensors;
    non_negative("sensors.q_noise", n.q_noise)?;
    non_negative("sensors.qd_noise", n.qd_noise)?;
    non_negative("sensors.tau_noise", n.tau_noise)?;
    non_negative("sensors.encoder_step", n.encoder_step)
}

/// The bounds of a model error: `0 ≤ min ≤ max < 1`.
pub(crate) fn model_error(min: Real, max: Real) -> Result<(), InvalidValue> {
    let why = "a relative error of mass, CoM and inertia; 1 or more makes them zero or negative";
    for (key, v) in [("model_error.min", min), ("model_error.max", max)] {
        finite(key, v)?;
        if !(0.0..1.0).contains(&v) {
            return Err(invalid(key, v, Problem::OutOfRange { range: "[0, 1)".into(), why }));
        }
    }
    if max < min {
        return Err(invalid("model_error.max", max, Problem::Below { other: "model_error.min", bound: min }));
    }
    Ok(())
}
