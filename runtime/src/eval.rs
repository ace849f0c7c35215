//! Evaluation of every dynamics quantity at given states, in the JSON format of the reference files
//! (`tests/reference/README.md`): the engine behind `resgen eval`.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::Robot;
use crate::algorithms::{Data, coriolis, crba, energy, fk, jacobian, rnea};
use crate::dynamics::DimensionError;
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
    /// Inverse dynamics `M q̈ + C q̇ + g`.
    pub tau: Vec<Real>,
    /// Kinetic energy.
    pub kinetic_energy: Real,
    /// Potential energy.
    pub potential_energy: Real,
    /// Pose of every named frame, 4×4 rows.
    pub fk: BTreeMap<String, [[Real; 4]; 4]>,
    /// Jacobian of every named frame's origin, 6 rows `[v; ω]` × n.
    pub jacobian: BTreeMap<String, Vec<Vec<Real>>>,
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
}

fn rows(m: &nalgebra::DMatrix<Real>) -> Vec<Vec<Real>> {
    (0..m.nrows()).map(|i| m.row(i).iter().copied().collect()).collect()
}

/// Evaluates every quantity at one state with the numeric runtime.
///
/// # Errors
/// When a vector of the state does not have length `n`.
pub fn evaluate(robot: &Robot, data: &mut Data, s: &State) -> Result<Evaluation, DimensionError> {
    let m = rows(crba::mass_matrix(robot, data, &s.q)?);
    let cm = coriolis::coriolis_matrix(robot, data, &s.q, &s.qd)?.clone();
    let c: Vec<Real> = (&cm * nalgebra::DVector::from_column_slice(&s.qd)).iter().copied().collect();
    let g: Vec<Real> = rnea::gravity(robot, data, &s.q)?.iter().copied().collect();
    let tau: Vec<Real> = rnea::rnea(robot, data, &s.q, &s.qd, &s.qdd)?.iter().copied().collect();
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
        kinetic_energy,
        potential_energy,
        fk: fks,
        jacobian: jacs,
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
        samples: out,
    })
}
