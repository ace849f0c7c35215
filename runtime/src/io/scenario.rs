//! Scenario files for `resgen simulate` (TOML or JSON), turned into a [`Scenario`].
//!
//! ```toml
//! duration = 3.0            # s
//! control_dt = 0.001        # s (control and log rate)
//! substeps = 5              # RK4 steps per control period
//! q0 = [0.0, 0.5, 0.0, -1.5, 0.0, 1.8, 0.0]   # default: mid-range of the limits
//! friction = true           # the plant has the joints' friction
//! [reference]
//! setpoint = [0.0, 0.3, 0.0, -1.8, 0.0, 2.0, 0.0]
//! # or: sinusoid = { offset = [..], amplitude = [..] or a number, omega = [..] or a number }
//! # or: trajectory = "excite.csv"   # a trajectory file (`resgen excite`), see below
//! [controller]
//! kind = "computed_torque"  # or "pd_gravity"
//! kp = 400.0                # a number or one per joint
//! kd = 40.0
//! [[contact]]
//! link = 4                  # 1-based body (link moved by joint 4), or link_name = "panda_link4"
//! point = [0.05, 0.0, 0.0]  # in the frame of that link (also for a link merged by fixed joints), m
//! force = [10.0, 0.0, -5.0] # world frame, N
//! start = 1.5
//! end = 1.8                 # default: until the end
//! rise = 0.0                # ramp time of the force (0: a step, a hard collision)
//! [[fault]]
//! joint = 3                 # 1-based, or joint_name = ".."
//! bias = 2.0                # or effectiveness = 0.3, or total_loss = true
//! start = 2.0
//! [sensors]
//! q_noise = 1e-5
//! encoder_step = 3.8e-4
//! seed = 7
//! [model_error]             # the controller's model of the robot (seed 001's uncertain model)
//! min = 0.1
//! max = 0.15
//! seed = 3
//! ```
//!
//! **Trajectory references.** `trajectory = "FILE.csv"` names a trajectory file
//! ([`crate::io::trajectory`]: CSV `t,q1..qn,qd1..qdn,qdd1..qddn`, e.g. written by `resgen excite`),
//! its path relative to the scenario file's directory (or absolute). It is read with the checks of
//! every input file (a regular file, at most [`Kind::Trajectory`](crate::input::Kind::Trajectory)'s
//! size) and must have the robot's number of joints; the controller tracks its cubic Hermite
//! interpolant ([`Trajectory`]: before its first sample and after its last one the end positions
//! are held). Without `q0` and `qd0` the run starts on the trajectory: at its state at `t = 0`.
//! An error in the trajectory file names the scenario file, the key and the trajectory file's
//! line (`s.toml: reference.trajectory: excite.csv:12: column `q3`: …`).
//!
//! Every value is checked when the file is read, and an error names the file and the key
//! (`[[contact]] 2: end` is the second `[[contact]]`): numbers must be finite; noise, gains and
//! `rise` ≥ 0; `encoder_step` > 0 when given; `effectiveness` in `[0, 1]`; `model_error` bounds
//! `0 ≤ min ≤ max < 1`; `q0` and `qd0` within ±10⁶; a contact's `end` after its `start` and
//! after 0, and contacts and faults starting no later than the last sample (else they would never
//! act). One run is limited (`crate::sim`'s limits): `control_dt` in `[1e-6, 1e6]` s (time stamps
//! are rounded to the nanosecond), `duration` in `[0, 1e6]` s, at most
//! [`max_samples`](crate::sim::max_samples) samples (`duration / control_dt + 1`: the run is held
//! in memory, about [`bytes_per_sample`](crate::sim::bytes_per_sample) bytes each, 2 GiB in all:
//! 1.3 million samples, 22 minutes at 1 kHz, for a 7-joint robot) and
//! [`MAX_STEPS`](crate::sim::MAX_STEPS) integration steps (samples × substeps); split longer runs.

use std::path::Path;

use serde::Deserialize;

use crate::Robot;
use crate::io::trajectory::TrajectoryFileError;
use crate::sim::{
    Contact, Controller, Fault, FaultKind, InvalidValue, Problem, Reference, Scenario, Sensors, Trajectory,
};
use crate::spatial::{Real, Vec3};

/// A number or one value per joint.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(untagged)]
pub enum PerJoint {
    /// The same value for every joint.
    All(Real),
    /// One per joint.
    Each(Vec<Real>),
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct File {
    duration: Real,
    #[serde(default = "default_dt")]
    control_dt: Real,
    #[serde(default = "default_substeps")]
    substeps: usize,
    q0: Option<Vec<Real>>,
    qd0: Option<Vec<Real>>,
    #[serde(default)]
    friction: bool,
    reference: Option<ReferenceFile>,
    controller: Option<ControllerFile>,
    #[serde(default)]
    contact: Vec<ContactFile>,
    #[serde(default)]
    fault: Vec<FaultFile>,
    #[serde(default)]
    sensors: SensorsFile,
    model_error: Option<ModelErrorFile>,
}

fn default_dt() -> Real {
    1e-3
}
fn default_substeps() -> usize {
    5
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ReferenceFile {
    setpoint: Option<Vec<Real>>,
    sinusoid: Option<SinusoidFile>,
    trajectory: Option<String>,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SinusoidFile {
    offset: Option<Vec<Real>>,
    amplitude: PerJoint,
    omega: PerJoint,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ControllerFile {
    kind: String,
    kp: PerJoint,
    kd: PerJoint,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ContactFile {
    link: Option<usize>,
    link_name: Option<String>,
    #[serde(default)]
    point: [Real; 3],
    force: [Real; 3],
    start: Real,
    end: Option<Real>,
    #[serde(default)]
    rise: Real,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct FaultFile {
    joint: Option<usize>,
    joint_name: Option<String>,
    bias: Option<Real>,
    effectiveness: Option<Real>,
    #[serde(default)]
    total_loss: bool,
    start: Real,
}

#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct SensorsFile {
    #[serde(default)]
    q_noise: Real,
    #[serde(default)]
    qd_noise: Real,
    #[serde(default)]
    tau_noise: Real,
    encoder_step: Option<Real>,
    seed: Option<u64>,
}

/// Multiplicative model error of the controller's robot model.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ModelErrorFile {
    /// Smallest relative error.
    pub min: Real,
    /// Largest relative error.
    pub max: Real,
    /// Seed.
    #[serde(default)]
    pub seed: u64,
}

/// A scenario read from a file, with the controller's model error if any.
#[derive(Clone, Debug, PartialEq)]
pub struct ScenarioFile {
    /// The scenario.
    pub scenario: Scenario,
    /// Model error of the controller's model.
    pub model_error: Option<ModelErrorFile>,
    /// The trajectory file the reference was read from (`reference.trajectory`, joined to the
    /// scenario's directory), so that a caller can keep its outputs off it.
    pub trajectory_file: Option<std::path::PathBuf>,
}

/// Why a scenario file could not be turned into a [`Scenario`] for a robot.
///
/// Every variant names the file; its message says what to change.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ScenarioFileError {
    /// The file could not be read.
    ///
    /// Occurs when the path does not exist or is not readable, is not a regular file (a FIFO, a
    /// device) or is over the size limit of a scenario file. Check the path.
    #[error("{file}: {source}")]
    Io {
        /// The file.
        file: String,
        /// The underlying I/O error.
        #[source]
        source: std::io::Error,
    },
    /// The TOML is malformed, has an unknown key or a value of the wrong type.
    ///
    /// The message carries the parser's position and the key; correct the file there.
    #[error("{file}: {source}")]
    Toml {
        /// The file.
        file: String,
        /// What the TOML reader reported.
        #[source]
        source: toml::de::Error,
    },
    /// The JSON is malformed, has an unknown key or a value of the wrong type.
    ///
    /// The message carries the parser's line and column; correct the file there.
    #[error("{file}: {source}")]
    Json {
        /// The file.
        file: String,
        /// What the JSON reader reported.
        #[source]
        source: serde_json::Error,
    },
    /// A per-joint vector does not have one value per joint.
    ///
    /// Occurs with a scenario written for another robot (or other `--lock`s). Give `expected`
    /// values (or a single number where the key allows it).
    #[error("{file}: {key} has {got} values, the robot has {expected} joints")]
    Length {
        /// The file.
        file: String,
        /// The key, e.g. `q0` or `controller.kp`.
        key: &'static str,
        /// Number of values given.
        got: usize,
        /// The robot's number of joints.
        expected: usize,
    },
    /// `[reference]` has several or none of `setpoint`, `sinusoid` and `trajectory`.
    #[error("{file}: [reference] needs exactly one of setpoint, sinusoid or trajectory")]
    Reference {
        /// The file.
        file: String,
    },
    /// The trajectory file of `reference.trajectory` could not be read or does not fit the robot.
    ///
    /// `source` names the trajectory file and its line; correct the file, or the path (relative to
    /// the scenario file's directory).
    #[error("{file}: {key}: {source}")]
    Trajectory {
        /// The scenario file.
        file: String,
        /// The key, `reference.trajectory`.
        key: &'static str,
        /// What the trajectory reader reported.
        #[source]
        source: TrajectoryFileError,
    },
    /// A scenario with `reference.trajectory` was given as text without the directory its path is
    /// relative to ([`parse`] reads no file); read it with [`read`] or [`parse_in`].
    #[error("{file}: {key} names a file, which is read relative to the scenario file; read the scenario from its file")]
    TrajectoryWithoutDirectory {
        /// The scenario file.
        file: String,
        /// The key, `reference.trajectory`.
        key: &'static str,
    },
    /// `controller.kind` is not a known controller.
    #[error("{file}: controller.kind = \"{kind}\" is unknown; use \"computed_torque\" or \"pd_gravity\"")]
    ControllerKind {
        /// The file.
        file: String,
        /// The kind given.
        kind: String,
    },
    /// A 1-based link or joint number is outside `1..=n`.
    #[error("{file}: {key} = {index} is out of range 1..={n}")]
    OutOfRange {
        /// The file.
        file: String,
        /// `contact.link` or `fault.joint`.
        key: &'static str,
        /// The number given.
        index: usize,
        /// The robot's number of joints (and moving links).
        n: usize,
    },
    /// A contact's `link_name` is not a link moved by a joint (or merged into one).
    ///
    /// Contacts on the fixed base are not observable; name one of the robot's moving links.
    #[error("{file}: contact link_name \"{name}\" is not a moving link of the robot")]
    UnknownLink {
        /// The file.
        file: String,
        /// The name given.
        name: String,
    },
    /// A fault's `joint_name` is not a moving joint of the robot.
    #[error("{file}: fault joint_name \"{name}\" is not a joint")]
    UnknownJoint {
        /// The file.
        file: String,
        /// The name given.
        name: String,
    },
    /// A contact or fault gives both or neither of the 1-based number and the name.
    #[error("{file}: give exactly one of {key} (1-based) or its name")]
    IndexOrName {
        /// The file.
        file: String,
        /// `contact.link` or `fault.joint`.
        key: &'static str,
    },
    /// A `[[fault]]` gives none or several of its kinds.
    #[error("{file}: a [[fault]] needs exactly one of bias, effectiveness, total_loss = true")]
    FaultKind {
        /// The file.
        file: String,
    },
    /// A value the simulator does not accept: NaN or infinite, negative where it cannot be, out of
    /// its range, an element that would never act, or a run beyond the limits of one run.
    ///
    /// `source` names the key and says what to change.
    #[error("{file}: {source}")]
    Invalid {
        /// The file.
        file: String,
        /// The key, its value and what is wrong.
        #[source]
        source: InvalidValue,
    },
}

/// The robot-dependent context of a scenario being read: the file name for errors and the robot.
struct Context<'a> {
    file: &'a str,
    robot: &'a Robot,
    /// A closed-loop robot's active joints (indices into `robot`, its tree): the coordinates.
    active: Option<&'a [usize]>,
}

impl Context<'_> {
    /// Number of coordinates.
    fn n(&self) -> usize {
        self.active.map_or(self.robot.dof(), <[usize]>::len)
    }

    /// The coordinate of joint `name`.
    fn joint(&self, name: &str) -> Option<usize> {
        let j = self.robot.joint_index(name)?;
        match self.active {
            Some(active) => active.iter().position(|&a| a == j),
            None => Some(j),
        }
    }

    fn invalid(&self, source: InvalidValue) -> ScenarioFileError {
        ScenarioFileError::Invalid { file: self.file.into(), source }
    }

    /// Checks that `v` has one value per joint.
    fn len(&self, v: &[Real], key: &'static str) -> Result<(), ScenarioFileError> {
        if v.len() == self.n() {
            Ok(())
        } else {
            Err(ScenarioFileError::Length { file: self.file.into(), key, got: v.len(), expected: self.n() })
        }
    }

    /// One value per joint from a number or a vector.
    fn expand(&self, v: &PerJoint, key: &'static str) -> Result<Vec<Real>, ScenarioFileError> {
        match v {
            PerJoint::All(x) => Ok(vec![*x; self.n()]),
            PerJoint::Each(x) => self.len(x, key).map(|()| x.clone()),
        }
    }

    /// The 0-based index from a 1-based `index` or a `name` (exactly one of them), with `by_name`
    /// looking the name up.
    fn index_or_name(
        &self,
        index: Option<usize>,
        name: &Option<String>,
        key: &'static str,
        by_name: impl FnOnce(&str) -> Result<usize, ScenarioFileError>,
    ) -> Result<usize, ScenarioFileError> {
        // Links are the tree's bodies; joints the coordinates.
        let n = if key == "contact.link" { self.robot.dof() } else { self.n() };
        match (index, name) {
            (Some(i), None) if (1..=n).contains(&i) => Ok(i - 1),
            (Some(index), None) => Err(ScenarioFileError::OutOfRange { file: self.file.into(), key, index, n }),
            (None, Some(name)) => by_name(name),
            _ => Err(ScenarioFileError::IndexOrName { file: self.file.into(), key }),
        }
    }

    /// The reference; `trajectory` is the file of `reference.trajectory`, already read.
    fn reference(
        &self,
        r: &Option<ReferenceFile>,
        q0: &[Real],
        trajectory: Option<Trajectory>,
    ) -> Result<Reference, ScenarioFileError> {
        Ok(match (r, trajectory) {
            (None, _) => Reference::Setpoint(q0.to_vec()),
            (Some(ReferenceFile { setpoint: Some(s), sinusoid: None, trajectory: None }), _) => {
                self.len(s, "reference.setpoint")?;
                Reference::Setpoint(s.clone())
            }
            (Some(ReferenceFile { setpoint: None, sinusoid: Some(s), trajectory: None }), _) => {
                let offset = s.offset.clone().unwrap_or_else(|| q0.to_vec());
                self.len(&offset, "reference.sinusoid.offset")?;
                Reference::Sinusoid {
                    offset,
                    amplitude: self.expand(&s.amplitude, "reference.sinusoid.amplitude")?,
                    omega: self.expand(&s.omega, "reference.sinusoid.omega")?,
                }
            }
            (Some(ReferenceFile { setpoint: None, sinusoid: None, trajectory: Some(_) }), Some(tr)) => {
                Reference::Trajectory(tr)
            }
            (Some(_), _) => return Err(ScenarioFileError::Reference { file: self.file.into() }),
        })
    }

    /// The trajectory file `path` of `reference.trajectory`, relative to `dir`.
    fn trajectory(&self, path: &str, dir: Option<&Path>) -> Result<Trajectory, ScenarioFileError> {
        const KEY: &str = "reference.trajectory";
        let Some(dir) = dir else {
            return Err(ScenarioFileError::TrajectoryWithoutDirectory { file: self.file.into(), key: KEY });
        };
        let full = dir.join(path);
        crate::io::trajectory::read(&full, self.n()).map_err(|source| ScenarioFileError::Trajectory {
            file: self.file.into(),
            key: KEY,
            source,
        })
    }

    fn controller(&self, c: &Option<ControllerFile>) -> Result<Controller, ScenarioFileError> {
        let n = self.n();
        let Some(c) = c else {
            return Ok(Controller::ComputedTorque { kp: vec![400.0; n], kd: vec![40.0; n] });
        };
        let (kp, kd) = (self.expand(&c.kp, "controller.kp")?, self.expand(&c.kd, "controller.kd")?);
        match c.kind.as_str() {
            "computed_torque" => Ok(Controller::ComputedTorque { kp, kd }),
            "pd_gravity" => Ok(Controller::PdGravity { kp, kd }),
            other => Err(ScenarioFileError::ControllerKind { file: self.file.into(), kind: other.into() }),
        }
    }

    /// The `k`-th (0-based) contact.
    fn contact(&self, k: usize, c: &ContactFile) -> Result<Contact, ScenarioFileError> {
        let body = self.index_or_name(c.link, &c.link_name, "contact.link", |name| {
            self.robot
                .body_of_link(name)
                .flatten()
                .ok_or_else(|| ScenarioFileError::UnknownLink { file: self.file.into(), name: name.into() })
        })?;
        // Checked as written, before it is moved into the body's frame.
        if let Some(&value) = c.point.iter().find(|v| !v.is_finite()) {
            let source =
                InvalidValue { key: format!("[[contact]] {}: point", k + 1), value, problem: Problem::NotFinite };
            return Err(self.invalid(source));
        }
        // A point on a link merged into its body by fixed joints is given in that link's frame.
        let point = match &c.link_name {
            Some(name) => match self.robot.frames().iter().find(|fr| &fr.name == name) {
                Some(fr) => fr.body_x_frame.transform_point(&Vec3::from(c.point)),
                None => Vec3::from(c.point),
            },
            None => Vec3::from(c.point),
        };
        Ok(Contact {
            rise: c.rise,
            body,
            point,
            force: Vec3::from(c.force),
            start: c.start,
            end: c.end.unwrap_or(Real::INFINITY),
        })
    }

    fn fault(&self, x: &FaultFile) -> Result<Fault, ScenarioFileError> {
        let joint = self.index_or_name(x.joint, &x.joint_name, "fault.joint", |name| {
            self.joint(name)
                .ok_or_else(|| ScenarioFileError::UnknownJoint { file: self.file.into(), name: name.into() })
        })?;
        let kind = match (x.bias, x.effectiveness, x.total_loss) {
            (Some(b), None, false) => FaultKind::Bias(b),
            (None, Some(e), false) => FaultKind::LossOfEffectiveness(e),
            (None, None, true) => FaultKind::TotalLoss,
            _ => return Err(ScenarioFileError::FaultKind { file: self.file.into() }),
        };
        Ok(Fault { joint, kind, start: x.start })
    }
}

fn mid_range(robot: &Robot, active: Option<&[usize]>) -> Vec<Real> {
    let all: Vec<usize> = (0..robot.dof()).collect();
    active
        .unwrap_or(&all)
        .iter()
        .map(|&i| &robot.joints()[i])
        .map(|j| {
            j.limits.filter(|l| l.lower.is_finite() && l.upper.is_finite()).map_or(0.0, |l| 0.5 * (l.lower + l.upper))
        })
        .collect()
}

/// Parses a scenario (TOML, or JSON when `json`) for `robot`, reading no file: a scenario whose
/// reference is a trajectory file is refused ([`ScenarioFileError::TrajectoryWithoutDirectory`];
/// use [`read`] or [`parse_in`]).
///
/// # Errors
/// Syntax errors (with position), unknown keys, vectors whose length is not the robot's DoF,
/// links or joints that do not exist, a fault with no or several kinds, a value the simulator does
/// not accept or a run beyond its limits ([`ScenarioFileError::Invalid`], naming the key).
pub fn parse(text: &str, file: &str, json: bool, robot: &Robot) -> Result<ScenarioFile, ScenarioFileError> {
    parse_in(text, file, json, robot, None)
}

/// Parses a scenario as [`parse`] does, reading the trajectory file of `reference.trajectory`
/// (if any) relative to `dir` (the scenario file's directory).
///
/// # Errors
/// As [`parse`], and [`ScenarioFileError::Trajectory`] when the trajectory file cannot be read or
/// does not fit the robot; [`ScenarioFileError::TrajectoryWithoutDirectory`] for a trajectory
/// reference with `dir = None`.
pub fn parse_in(
    text: &str,
    file: &str,
    json: bool,
    robot: &Robot,
    dir: Option<&Path>,
) -> Result<ScenarioFile, ScenarioFileError> {
    parse_for(text, file, json, robot, None, dir)
}

/// Reads a scenario file as [`read`] does for a closed-loop robot: every per-joint vector has one
/// value per active joint (in [`ClosedLoopRobot::active`] order), faults name active joints,
/// contacts name links of the tree.
///
/// # Errors
/// As [`read`].
pub fn read_closed_loop(
    path: impl AsRef<Path>,
    robot: &crate::model::closed_loop::ClosedLoopRobot,
) -> Result<ScenarioFile, ScenarioFileError> {
    read_for(path.as_ref(), robot.tree(), Some(robot.active()))
}

/// [`parse_in`], for the coordinates `active` of a closed-loop robot's tree when given.
fn parse_for(
    text: &str,
    file: &str,
    json: bool,
    robot: &Robot,
    active: Option<&[usize]>,
    dir: Option<&Path>,
) -> Result<ScenarioFile, ScenarioFileError> {
    let text = crate::input::strip_bom(text);
    let f: File = if json {
        serde_json::from_str(text).map_err(|source| ScenarioFileError::Json { file: file.into(), source })?
    } else {
        toml::from_str(text).map_err(|source| ScenarioFileError::Toml { file: file.into(), source })?
    };
    let cx = Context { file, robot, active };
    let n = cx.n();
    let (trajectory, trajectory_file) = match &f.reference {
        Some(ReferenceFile { setpoint: None, sinusoid: None, trajectory: Some(path) }) => {
            (Some(cx.trajectory(path, dir)?), dir.map(|d| d.join(path)))
        }
        _ => (None, None),
    };
    // A run on a trajectory starts on it unless told otherwise.
    let start = trajectory.as_ref().map(|tr| tr.at(0.0));
    let q0 = f.q0.clone().unwrap_or_else(|| start.as_ref().map_or_else(|| mid_range(robot, active), |s| s.0.clone()));
    cx.len(&q0, "q0")?;
    let qd0 = f.qd0.clone().unwrap_or_else(|| start.as_ref().map_or_else(|| vec![0.0; n], |s| s.1.clone()));
    cx.len(&qd0, "qd0")?;
    let reference = cx.reference(&f.reference, &q0, trajectory)?;
    let controller = cx.controller(&f.controller)?;
    let contacts = f.contact.iter().enumerate().map(|(k, c)| cx.contact(k, c)).collect::<Result<Vec<_>, _>>()?;
    let faults = f.fault.iter().map(|x| cx.fault(x)).collect::<Result<Vec<_>, _>>()?;
    let s = &f.sensors;
    if let Some(value) = s.encoder_step.filter(|&v| v == 0.0) {
        let hint = "give the quantization step, or leave encoder_step out for none";
        let source = InvalidValue { key: "sensors.encoder_step".into(), value, problem: Problem::NotPositive { hint } };
        return Err(cx.invalid(source));
    }
    let sensors = Sensors {
        q_noise: s.q_noise,
        qd_noise: s.qd_noise,
        tau_noise: s.tau_noise,
        encoder_step: s.encoder_step.unwrap_or(0.0),
        seed: s.seed.unwrap_or(1),
    };
    let scenario = Scenario {
        duration: f.duration,
        control_dt: f.control_dt,
        substeps: f.substeps,
        q0,
        qd0,
        reference,
        controller,
        contacts,
        faults,
        sensors,
        friction: f.friction,
    };
    match active {
        Some(active) => {
            let names: Vec<String> = active.iter().map(|&j| robot.joints()[j].name.clone()).collect();
            crate::sim::check_values_named(&names, &scenario)
        }
        None => crate::sim::check_values(robot, &scenario),
    }
    .map_err(|source| cx.invalid(source))?;
    if let Some(m) = &f.model_error {
        crate::sim::check_model_error(m.min, m.max).map_err(|source| cx.invalid(source))?;
    }
    Ok(ScenarioFile { scenario, model_error: f.model_error, trajectory_file })
}

/// Reads a scenario file (`.json` is JSON, anything else TOML), and the trajectory file it names
/// relative to its directory, through
/// [`input::read_text`](crate::input::read_text): a path that is not a regular file, or a file over
/// [`Kind::Scenario`](crate::input::Kind::Scenario)'s limit, is refused before it is read.
///
/// # Errors
/// As [`parse`], or an unreadable file ([`ScenarioFileError::Io`]).
pub fn read(path: impl AsRef<Path>, robot: &Robot) -> Result<ScenarioFile, ScenarioFileError> {
    read_for(path.as_ref(), robot, None)
}

/// [`read`], for the coordinates `active` of a closed-loop robot's tree when given.
fn read_for(p: &Path, robot: &Robot, active: Option<&[usize]>) -> Result<ScenarioFile, ScenarioFileError> {
    let file = p.display().to_string();
    let text = crate::input::read_text(p, crate::input::Kind::Scenario)
        .map_err(|source| ScenarioFileError::Io { file: file.clone(), source })?;
    let json = p.extension().is_some_and(|e| e.eq_ignore_ascii_case("json"));
    let dir = match p.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    parse_for(&text, &file, json, robot, active, Some(dir))
}
