//! Evaluation of every dynamics quantity at given states, in the JSON format of the reference files
//! (`tests/reference/README.md`): the engine behind `resgen eval`.

pub mod closed_loop;

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::Robot;
use crate::algorithms::elastic::{self as ealg, ElasticData};
use crate::algorithms::{Data, coriolis, crba, energy, external_wrench, fk, jacobian, rnea};
use crate::dynamics::DimensionError;
use crate::model::elastic::{ElasticModel, ElasticRobot};
use crate::spatial::Real;

/// One input state.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
pub struct State {
    /// Joint positions, length `n`.
    pub q: Vec<Real>,
    /// Joint velocities, length `n`.
    pub qd: Vec<Real>,
    /// Joint accelerations, length `n`.
    pub qdd: Vec<Real>,
}

/// The input file of `resgen eval`: `{"samples": [{"q": [..], "qd": [..], "qdd": [..]}, ..]}`.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
pub struct Samples {
    /// States to evaluate.
    pub samples: Vec<State>,
}

impl Samples {
    /// Parses a samples file's JSON text (other keys are ignored, so a reference file is a samples
    /// file too); a leading byte-order mark is skipped. The lengths and values of the states are
    /// checked against the robot by [`report`].
    ///
    /// # Errors
    /// When the text is not JSON of the shape `{"samples": [{"q": [..], "qd": [..], "qdd": [..]}, ..]}`
    /// (serde_json's message has the line and column).
    pub fn from_json(text: &str) -> Result<Samples, serde_json::Error> {
        serde_json::from_str(crate::input::strip_bom(text))
    }
}

/// Every quantity at one state (field names as in the reference files).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[allow(non_snake_case)]
pub struct Evaluation {
    /// Joint positions.
    pub q: Vec<Real>,
    /// Joint velocities.
    pub qd: Vec<Real>,
    /// Joint accelerations.
    pub qdd: Vec<Real>,
    /// Inertia matrix, rows.
    pub M: Vec<Vec<Real>>,
    /// Christoffel-form Coriolis matrix, rows.
    pub C: Vec<Vec<Real>>,
    /// `C q̇`.
    pub c: Vec<Real>,
    /// Gravity torque.
    pub g: Vec<Real>,
    /// Inverse dynamics `M q̈ + C q̇ + g`, plus `τ_e` when the links exert known external wrenches
    /// (`external_wrench_torque`).
    pub tau: Vec<Real>,
    /// The joint torque `τ_e = Σ Jᵀ w` of the links' known external wrenches (a `.par` file's
    /// `FX … CZ`), included in `tau`; absent for a robot without them.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub external_wrench_torque: Option<Vec<Real>>,
    /// Kinetic energy.
    pub kinetic_energy: Real,
    /// Potential energy.
    pub potential_energy: Real,
    /// Pose of every named frame, 4×4 rows.
    pub fk: BTreeMap<String, [[Real; 4]; 4]>,
    /// Jacobian of every named frame's origin, 6 rows `[v; ω]` × n.
    pub jacobian: BTreeMap<String, Vec<Vec<Real>>>,
    /// The elastic-joint quantities (`resgen eval --elastic`), beside the rigid ones.
    #[serde(flatten, default, skip_serializing_if = "Option::is_none")]
    pub elastic: Option<ElasticEvaluation>,
    /// A closed-loop robot's solved tree and cut joints, beside the reduced quantities.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub closed_loop: Option<closed_loop::ClosedLoopEvaluation>,
}

/// The output of `resgen eval`.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Report {
    /// Robot name.
    pub name: String,
    /// Backend that computed the values (`runtime` or `generated`).
    pub backend: String,
    /// Number of degrees of freedom.
    pub dof: usize,
    /// Joint names in q order.
    pub joint_names: Vec<String>,
    /// Joint kinds in q order.
    pub joint_types: Vec<String>,
    /// Parent joint index per joint (−1: base).
    pub parents: Vec<i64>,
    /// Gravity in the world frame.
    pub gravity: [Real; 3],
    /// Named frames reported in `fk` and `jacobian`.
    pub frames: Vec<String>,
    /// The elastic-joint model of the `*_full` quantities (`complete` or `spong`), if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub elastic_model: Option<String>,
    /// A closed-loop robot's tree, passive and cut joints and loops (its `dof` and `joint_names`
    /// are the active joints').
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub closed_loop: Option<closed_loop::ClosedLoopInfo>,
    /// One evaluation per input state.
    pub samples: Vec<Evaluation>,
}

/// Why [`report`] could not evaluate the samples.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum EvalError {
    /// A state of the samples file has a vector whose length is not the robot's number of degrees
    /// of freedom.
    ///
    /// Occurs with a samples file written for another robot (or another set of `--lock`s). Give
    /// every `q`, `qd` and `qdd` the robot's `n` values; `sample` is the 0-based index of the state.
    #[error("sample {sample}: {source}")]
    Dimension {
        /// The state (0-based).
        sample: usize,
        /// The argument and its lengths.
        #[source]
        source: DimensionError,
    },
    /// The samples file does not give one motor state (`theta`, `thetad`, `thetadd`) per state.
    ///
    /// Occurs with `resgen eval --elastic` on a samples file written for a rigid robot. Give every
    /// sample the three motor vectors.
    #[error("{states} states but {motors} motor states (theta, thetad, thetadd)")]
    MotorStates {
        /// Number of states.
        states: usize,
        /// Number of motor states.
        motors: usize,
    },
    /// A closed-loop robot's loops cannot close at a state's active-joint positions.
    ///
    /// Occurs with positions outside the mechanism's range, or when the solution from the initial
    /// guess falls on another assembly branch. Give positions the mechanism can take.
    #[error("sample {sample}: {message}")]
    Assembly {
        /// The state (0-based).
        sample: usize,
        /// What failed (the loop and its closure residual).
        message: String,
    },
}

pub(crate) fn rows(m: &nalgebra::DMatrix<Real>) -> Vec<Vec<Real>> {
    (0..m.nrows()).map(|i| m.row(i).iter().copied().collect()).collect()
}

/// Evaluates every quantity at one state with the numeric runtime; `tau` includes the joint torque
/// of the links' known external wrenches ([`external_wrench::external_wrench_torque`]), also given
/// apart.
///
/// # Errors
/// When a vector of the state does not have length `n`.
pub fn evaluate(robot: &Robot, data: &mut Data, s: &State) -> Result<Evaluation, DimensionError> {
    let m = rows(crba::mass_matrix(robot, data, &s.q)?);
    let cm = coriolis::coriolis_matrix(robot, data, &s.q, &s.qd)?.clone();
    let c: Vec<Real> = (&cm * nalgebra::DVector::from_column_slice(&s.qd)).iter().copied().collect();
    let g: Vec<Real> = rnea::gravity(robot, data, &s.q)?.iter().copied().collect();
    let mut tau: Vec<Real> = rnea::rnea(robot, data, &s.q, &s.qd, &s.qdd)?.iter().copied().collect();
    let external_wrench_torque = if robot.has_external_wrenches() {
        let tau_e: Vec<Real> = external_wrench::external_wrench_torque(robot, data, &s.q)?.iter().copied().collect();
        tau.iter_mut().zip(&tau_e).for_each(|(t, e)| *t += e);
        Some(tau_e)
    } else {
        None
    };
    let kinetic_energy = energy::kinetic_energy(robot, data, &s.q, &s.qd)?;
    let potential_energy = energy::potential_energy(robot, data, &s.q)?;
    fk::forward_kinematics(robot, data, &s.q)?;
    let mut fks = BTreeMap::new();
    let mut jacs = BTreeMap::new();
    for (k, f) in robot.frames().iter().enumerate() {
        fks.insert(f.name.clone(), fk::frame_pose(robot, data, k).to_homogeneous_rows());
        jacs.insert(f.name.clone(), rows(jacobian::frame_jacobian(robot, data, k)));
    }
    Ok(Evaluation {
        q: s.q.clone(),
        qd: s.qd.clone(),
        qdd: s.qdd.clone(),
        M: m,
        C: rows(&cm),
        c,
        g,
        tau,
        external_wrench_torque,
        kinetic_energy,
        potential_energy,
        fk: fks,
        jacobian: jacs,
        elastic: None,
        closed_loop: None,
    })
}

/// Evaluates all samples with the numeric runtime into a [`Report`].
///
/// # Errors
/// When a state has vectors of the wrong length; the error names the sample (0-based).
pub fn report(robot: &Robot, samples: &Samples) -> Result<Report, EvalError> {
    let mut data = Data::new(robot);
    let mut out = Vec::with_capacity(samples.samples.len());
    for (i, s) in samples.samples.iter().enumerate() {
        out.push(evaluate(robot, &mut data, s).map_err(|source| EvalError::Dimension { sample: i, source })?);
    }
    Ok(Report {
        name: robot.name().to_string(),
        backend: "runtime".into(),
        dof: robot.dof(),
        joint_names: robot.joints().iter().map(|j| j.name.clone()).collect(),
        joint_types: robot.joints().iter().map(|j| j.kind.name().to_string()).collect(),
        parents: robot.joints().iter().map(|j| j.parent.map_or(-1, |p| p as i64)).collect(),
        gravity: robot.gravity().into(),
        frames: robot.frames().iter().map(|f| f.name.clone()).collect(),
        elastic_model: None,
        closed_loop: None,
        samples: out,
    })
}

/// The motor side of one input state of `resgen eval --elastic` (read from the same samples file).
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
pub struct MotorState {
    /// Motor positions through the gear `θ`, length `n`.
    pub theta: Vec<Real>,
    /// Their rates `θ̇`.
    pub thetad: Vec<Real>,
    /// Their accelerations `θ̈`.
    pub thetadd: Vec<Real>,
}

/// The motor sides of the samples file: `{"samples": [{"theta": [..], "thetad": [..], "thetadd": [..]}, ..]}`.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
pub struct MotorSamples {
    /// One per state of the [`Samples`].
    pub samples: Vec<MotorState>,
}

/// The elastic-joint quantities at one state, coordinates `(q, θ)` (`2n`), seed 000 "A more complete
/// dynamic model"; see [`crate::algorithms::elastic`].
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[allow(non_snake_case)]
pub struct ElasticEvaluation {
    /// Motor positions `θ`.
    pub theta: Vec<Real>,
    /// Motor velocities `θ̇`.
    pub thetad: Vec<Real>,
    /// Motor accelerations `θ̈`.
    pub thetadd: Vec<Real>,
    /// `𝓜(q)`, `2n × 2n` rows.
    pub M_full: Vec<Vec<Real>>,
    /// Christoffel matrix `𝓢(q, q̇, θ̇)`, `2n × 2n` rows.
    pub S_full: Vec<Vec<Real>>,
    /// `𝓢 · (q̇, θ̇)` (computed by the RNEA, not by the product).
    pub c_full: Vec<Real>,
    /// `(g(q), 0)`, rotor masses included.
    pub g_full: Vec<Real>,
    /// The coupling `N(q)`: the upper-right `n × n` block of `M_full` (zero for Spong's model).
    pub N: Vec<Vec<Real>>,
    /// `½ ẋᵀ 𝓜 ẋ` of links and rotors.
    pub kinetic_energy_full: Real,
    /// Gravity (rotor masses included) plus spring energy `½ (θ − q)ᵀ K (θ − q)`.
    pub potential_energy_full: Real,
    /// `𝓜 ẍ + c_full + g_full + (−τ_J, τ_J)`: the external joint torque `τ_C` and the motor
    /// torque `τ` that produce the motion (motor friction not included).
    pub tau_full: Vec<Real>,
}

/// Evaluates the elastic quantities at one state with the numeric runtime.
///
/// # Errors
/// When a vector does not have length `n`.
pub fn evaluate_elastic(
    robot: &ElasticRobot,
    model: ElasticModel,
    data: &mut ElasticData,
    s: &State,
    m: &MotorState,
) -> Result<ElasticEvaluation, DimensionError> {
    let n = robot.dof();
    let mm = ealg::mass_matrix(robot, model, data, &s.q)?.clone();
    let sm = ealg::coriolis_matrix(robot, model, data, &s.q, &s.qd, &m.thetad)?.clone();
    let c_full: Vec<Real> =
        ealg::coriolis_vector(robot, model, data, &s.q, &s.qd, &m.thetad)?.iter().copied().collect();
    let g_full: Vec<Real> = ealg::gravity(robot, data, &s.q)?.iter().copied().collect();
    let kinetic_energy_full = ealg::kinetic_energy(robot, model, data, &s.q, &s.qd, &m.thetad)?;
    let potential_energy_full = ealg::potential_energy(robot, data, &s.q, &m.theta)?;
    let tau_full = ealg::inverse_dynamics(robot, model, data, &s.q, &s.qd, &s.qdd, &m.theta, &m.thetad, &m.thetadd)?;
    Ok(ElasticEvaluation {
        theta: m.theta.clone(),
        thetad: m.thetad.clone(),
        thetadd: m.thetadd.clone(),
        N: rows(&mm.view((0, n), (n, n)).clone_owned()),
        M_full: rows(&mm),
        S_full: rows(&sm),
        c_full,
        g_full,
        kinetic_energy_full,
        potential_energy_full,
        tau_full: tau_full.iter().copied().collect(),
    })
}

/// Evaluates all samples with the numeric runtime, rigid quantities of the link robot and elastic
/// ones of `model`, into a [`Report`].
///
/// # Errors
/// When a state has vectors of the wrong length, or the motor states are not one per state; the
/// error names the sample (0-based).
pub fn report_elastic(
    robot: &ElasticRobot,
    model: ElasticModel,
    samples: &Samples,
    motors: &MotorSamples,
) -> Result<Report, EvalError> {
    if motors.samples.len() != samples.samples.len() {
        return Err(EvalError::MotorStates { states: samples.samples.len(), motors: motors.samples.len() });
    }
    let mut out = report(robot.robot(), samples)?;
    let mut data = ElasticData::new(robot);
    for (i, (e, m)) in out.samples.iter_mut().zip(&motors.samples).enumerate() {
        let s = State { q: e.q.clone(), qd: e.qd.clone(), qdd: e.qdd.clone() };
        e.elastic = Some(
            evaluate_elastic(robot, model, &mut data, &s, m)
                .map_err(|source| EvalError::Dimension { sample: i, source })?,
        );
    }
    out.elastic_model = Some(model.name().to_string());
    Ok(out)
}
