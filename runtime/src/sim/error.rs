//! Why a scenario cannot run or a run fails: [`ScenarioError`]; and [`InvalidValue`], one value of
//! a scenario outside what the simulator accepts (the scenario files' reader reports it with the
//! file's name).

use std::fmt;

use crate::ModelError;
use crate::dynamics::DimensionError;
use crate::spatial::Real;

/// What is wrong with a scenario value (the second half of an [`InvalidValue`]'s message).
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum Problem {
    /// NaN or infinite.
    NotFinite,
    /// Below zero where only values ≥ 0 make sense (noise, gains, a ramp time).
    Negative,
    /// Zero or below where only values > 0 make sense; `hint` says what to give.
    NotPositive {
        /// What to give instead.
        hint: &'static str,
    },
    /// Outside the accepted `range` (written as in mathematics, e.g. `[0, 1)`), for the reason
    /// `why`.
    OutOfRange {
        /// The accepted range.
        range: String,
        /// Why the range is limited.
        why: &'static str,
    },
    /// Smaller than another value that it must not be below.
    Below {
        /// The other key.
        other: &'static str,
        /// Its value.
        bound: Real,
    },
    /// A contact's `end` is not after its `start`: the contact would never act.
    EndNotAfterStart {
        /// The contact's start (s).
        start: Real,
    },
    /// A contact's `end` is not after the run's start (t = 0): the contact would never act.
    EndsBeforeRun,
    /// A contact or fault starts after the last sample: it would never act.
    AfterLastSample {
        /// Time of the last sample (s).
        last: Real,
        /// `contact` or `fault`.
        what: &'static str,
    },
    /// `duration / control_dt` makes more samples than one run may hold in memory
    /// ([`max_samples`](super::max_samples)).
    TooManySamples {
        /// The control period (s).
        control_dt: Real,
        /// Samples the run would have (`duration / control_dt + 1`).
        samples: Real,
        /// The most one run may have for this robot.
        max: usize,
        /// The robot's joints.
        dof: usize,
        /// Estimated memory of one sample (bytes, [`bytes_per_sample`](super::bytes_per_sample)).
        bytes: usize,
    },
    /// Samples × substeps is more integration steps than one run may take
    /// ([`MAX_STEPS`](super::MAX_STEPS)).
    TooManySteps {
        /// Integration steps the run would take.
        steps: Real,
    },
    /// The stiffest mode of an elastic-joint robot needs more integration steps than one run may
    /// take: its rate `rate` (rad/s or 1/s) asks for `substeps` steps per control period
    /// (`rate · h ≤ 0.5`, [`STEP_RATE`](super::STEP_RATE)).
    StiffJoints {
        /// The fastest rate of the joints' springs and dampers at `q0`.
        rate: Real,
        /// Integration steps the run would take.
        steps: Real,
    },
}

/// A large count as an integer, or in scientific notation beyond 10⁹.
fn count(x: Real) -> String {
    if x < 1e9 { format!("{x}") } else { format!("{x:.3e}") }
}

/// A value as written in a message: in scientific notation when very large or very small
/// (`4.7e136`, not 137 digits).
pub(super) struct Num(pub(super) Real);

impl fmt::Display for Num {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let a = self.0.abs();
        if a.is_finite() && a != 0.0 && !(1e-4..1e9).contains(&a) {
            write!(f, "{:e}", self.0)
        } else {
            write!(f, "{}", self.0)
        }
    }
}

impl fmt::Display for Problem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Problem::NotFinite => write!(f, "is not a finite number"),
            Problem::Negative => write!(f, "is negative; give a value ≥ 0"),
            Problem::NotPositive { hint } => write!(f, "is not positive: {hint}"),
            Problem::OutOfRange { range, why } => write!(f, "is outside {range} ({why})"),
            Problem::Below { other, bound } => write!(f, "is below {other} = {}", Num(*bound)),
            Problem::EndNotAfterStart { start } => write!(
                f,
                "is not after start = {}: the contact would never act; give end > start, or leave end out for a \
                 contact until the end of the run",
                Num(*start)
            ),
            Problem::EndsBeforeRun => {
                write!(f, "is not after the run's start (t = 0): the contact would never act")
            }
            Problem::AfterLastSample { last, what } => write!(
                f,
                "is after the last sample (t = {last} s): the {what} would never act; give a start within the run \
                 or a longer duration"
            ),
            Problem::TooManySamples { control_dt, samples, max, dof, bytes } => write!(
                f,
                "with control_dt = {} makes {} samples (duration / control_dt + 1); one run holds at most \
                 {max} samples for a {dof}-joint robot (about {bytes} bytes each with the log text, {} GiB in all): \
                 shorten the duration, lengthen control_dt or split the run",
                Num(*control_dt),
                count(*samples),
                super::SAMPLE_MEMORY >> 30,
            ),
            Problem::TooManySteps { steps } => write!(
                f,
                "makes {} integration steps (samples × substeps); one run takes at most {} (about 40 minutes for a \
                 7-joint robot): use fewer substeps or split the run",
                count(*steps),
                count(super::MAX_STEPS as Real),
            ),
            Problem::StiffJoints { rate, steps } => write!(
                f,
                "is too few for the stiffest elastic joint (its mode at q0 has the rate {} 1/s and needs an \
                 integration step h ≤ {} / rate), and the {} integration steps that needs are more than one run \
                 takes ({}): shorten the duration or split the run, or lower the stiffness or damping",
                Num(*rate),
                super::STEP_RATE,
                count(*steps),
                count(super::MAX_STEPS as Real),
            ),
        }
    }
}

/// A scenario value the simulator does not accept.
///
/// # When this error occurs
/// A duration, period, state, gain, noise, contact or fault value is NaN or infinite, negative
/// where it cannot be, out of its range, or makes an element that would never act (a contact whose
/// `end` is not after its `start`, a fault that starts after the last sample); or the run is
/// longer than one run may be ([`max_samples`](super::max_samples), [`MAX_STEPS`](super::MAX_STEPS)).
///
/// # How to fix it
/// Change the value `key` names. Keys are spelled as in the scenario file format
/// (`io::scenario`): `duration`, `q0 (joint 3 "name")`, `controller.kp (joint 2 "name")`,
/// `[[contact]] 2: end` (the second contact, `Scenario::contacts[1]`), `[[fault]] 1: start`,
/// `sensors.tau_noise`.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{key} = {} {problem}", Num(*.value))]
pub struct InvalidValue {
    /// The key, spelled as in a scenario file.
    pub key: String,
    /// The value given.
    pub value: Real,
    /// What is wrong with it.
    pub problem: Problem,
}

/// Why the inertia matrix is singular (see [`ScenarioError::SingularInertia`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum Singularity {
    /// The bodies the joint moves have no inertia about its axis (massless, inertia-free links, or
    /// point masses on the axis).
    NoInertia,
    /// The joint moves no inertia that the joints before it do not move too (e.g. a massless link
    /// between two coaxial joints).
    Dependent,
    /// The joint is a rotor (an elastic joint's motor side) without inertia about its spin axis
    /// (`rotor_inertia = 0`): its acceleration is undetermined.
    NoRotorInertia,
}

impl fmt::Display for Singularity {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Singularity::NoInertia => write!(
                f,
                "the bodies it moves have no inertia about its axis (massless and inertia-free?); give them a mass \
                 and inertia, or lock the joint"
            ),
            Singularity::Dependent => write!(
                f,
                "it moves no inertia that the joints before it do not move too (a massless link between coaxial \
                 joints?); give the links between them a mass and inertia, or lock the joint"
            ),
            Singularity::NoRotorInertia => write!(
                f,
                "the rotor has no inertia about its spin axis, so the motor acceleration is undetermined; give the \
                 joint's rotor_inertia a value > 0"
            ),
        }
    }
}

/// Why a scenario cannot run, or why its run failed.
///
/// Every message starts with `scenario:`; the messages of a failed run give the time and the
/// quantity. The simulator never replaces a failed computation by a made-up value.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ScenarioError {
    /// The controller's model and the plant have different numbers of joints.
    ///
    /// Occurs when the controller's model was built with other `--lock`s; build both from the same
    /// description.
    #[error("scenario: the controller model has {model} joints, the plant {plant}")]
    ControllerModel {
        /// Joints of the controller's model.
        model: usize,
        /// Joints of the plant.
        plant: usize,
    },
    /// `q0` or `qd0` does not have one value per joint.
    #[error("scenario: q0 and qd0 must have {n} values")]
    InitialState {
        /// The robot's number of joints.
        n: usize,
    },
    /// A contact is on a body the robot does not have.
    #[error("scenario: contact on body {body} but the robot has {n} bodies")]
    ContactBody {
        /// The contact's body (0-based).
        body: usize,
        /// The robot's number of bodies.
        n: usize,
    },
    /// A fault is on a joint the robot does not have.
    #[error("scenario: fault on joint {joint} but the robot has {n} joints")]
    FaultJoint {
        /// The fault's joint (0-based).
        joint: usize,
        /// The robot's number of joints.
        n: usize,
    },
    /// `kp` or `kd` does not have one value per joint.
    #[error("scenario: controller gains must have {n} values")]
    Gains {
        /// The robot's number of joints.
        n: usize,
    },
    /// The reference's setpoint, offsets, amplitudes or frequencies do not have one value per
    /// joint, or its trajectory not one column per joint.
    #[error(
        "scenario: the reference's setpoint, offset, amplitude and omega (or trajectory columns) must have {n} values"
    )]
    Reference {
        /// The robot's number of joints.
        n: usize,
    },
    /// A value is NaN, out of its range, makes an element that would never act, or makes the run
    /// too long ([`InvalidValue`] says which and what to change).
    #[error("scenario: {0}")]
    Invalid(#[from] InvalidValue),
    /// The controller's model with the model error cannot be built (cannot occur with a valid
    /// robot and `0 ≤ min ≤ max < 1`).
    #[error("scenario: the controller's model with the model error cannot be built: {0}")]
    PerturbedModel(#[source] ModelError),
    /// The plant's inertia matrix is singular at time `t` (`t = 0`: at the initial state, found
    /// before the run), so the joint accelerations are undetermined.
    ///
    /// `cause` says why and what to change; `joint` is the first joint (1-based) whose column
    /// makes `M` singular.
    #[error("scenario: t = {t} s: the inertia matrix M(q) is singular at joint {joint} (\"{name}\"): {cause}")]
    SingularInertia {
        /// Time (s).
        t: Real,
        /// The joint (1-based).
        joint: usize,
        /// Its name.
        name: String,
        /// Why.
        cause: Singularity,
    },
    /// A quantity of the run is NaN or infinite (an overflow of f64): `hint` says which inputs
    /// are too large.
    #[error("scenario: t = {t} s: {quantity} = {value} is not finite ({hint})")]
    NonFinite {
        /// Time (s).
        t: Real,
        /// The quantity, with its joint (`measured torque τ3 ("panda_joint3")`).
        quantity: String,
        /// Its value.
        value: Real,
        /// Which inputs to check.
        hint: &'static str,
    },
    /// The state left the physical range (a position or velocity beyond ±10⁶, or not finite).
    ///
    /// The controller is unstable at this sampling, or a force or torque is far too large: lower
    /// the gains, shorten `control_dt`, add substeps, or check the contacts and faults.
    #[error(
        "scenario: the simulation diverged at t = {t} s: {quantity} = {} left the physical range ±1e6: the \
         controller gains are too high for the control period or the robot's inertia (try lower kp/kd, a shorter \
         control_dt or more substeps), or a contact force or fault torque is too large",
        Num(*.value)
    )]
    Diverged {
        /// Time of the first diverged sample (s).
        t: Real,
        /// The first quantity out of range (`joint velocity q̇4 ("panda_joint4")`).
        quantity: String,
        /// Its value.
        value: Real,
    },
    /// A closed-loop robot's loops could not close at time `t` (the motion left the mechanism's
    /// range or passed a singular configuration, where the passive joints are undetermined).
    ///
    /// Lower the gains or the contact forces, or move the reference away from the mechanism's
    /// singular configurations.
    #[error("scenario: t = {t} s: the closed loops: {message}")]
    LoopClosure {
        /// Time (s).
        t: Real,
        /// What failed ([`LoopError`](crate::dynamics::closed_loop::LoopError)'s message).
        message: String,
    },
    /// Computed torque was asked of an elastic-joint robot.
    ///
    /// The computed-torque law linearizes the rigid model; an elastic robot needs its own
    /// (e.g. a fourth-order feedback linearization). Use `kind = "pd_gravity"` (motor-side PD with
    /// gravity compensation), or simulate the robot as rigid (in `resgen simulate`: without
    /// `--elastic`).
    #[error(
        "scenario: controller.kind = \"computed_torque\" needs the rigid model and does not apply to elastic joints; \
         use kind = \"pd_gravity\" (motor-side PD + gravity compensation), or simulate the robot as rigid"
    )]
    ElasticComputedTorque,
    /// An algorithm was called with buffers of the wrong size (cannot occur: the scenario's sizes
    /// are checked first; a bug in resgen).
    #[error("scenario: internal error (a bug in resgen): {0}")]
    Dimension(#[from] DimensionError),
}
