//! `resgen eval` on a closed-loop robot: the reduced dynamics in the active joints
//! ([`crate::dynamics::closed_loop`]) and the solved motion of every tree and cut joint.

use std::collections::BTreeMap;

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

use super::{EvalError, Evaluation, Report, Samples, State, rows};
use crate::Dynamics;
use crate::algorithms::closed_loop::RuntimeLoops;
use crate::algorithms::{Data, fk, jacobian};
use crate::dynamics::closed_loop::{self, LoopKinematics, RuntimeClosedLoop};
use crate::model::closed_loop::ClosedLoopRobot;
use crate::spatial::Real;

/// What a closed-loop robot adds to each [`Evaluation`]: the tree's and the cut joints' solved
/// motion and the closure residual.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct ClosedLoopEvaluation {
    /// Every tree joint's position (active ones as given, passive ones solved), tree order.
    pub q_tree: Vec<Real>,
    /// Their velocities `G q̇_a`.
    pub qd_tree: Vec<Real>,
    /// Their accelerations `G q̈_a + γ`.
    pub qdd_tree: Vec<Real>,
    /// Cut joints' positions.
    pub q_cut: Vec<Real>,
    /// Cut joints' velocities.
    pub qd_cut: Vec<Real>,
    /// Cut joints' accelerations.
    pub qdd_cut: Vec<Real>,
    /// Largest closure error at the solution (m or rad).
    pub closure_residual: Real,
}

/// What a closed-loop robot adds to the [`Report`]: the tree's joints, the cut joints and the
/// loops.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct ClosedLoopInfo {
    /// Tree joint names, tree order (the order of `q_tree`).
    pub tree_joints: Vec<String>,
    /// Names of the passive tree joints.
    pub passive_joints: Vec<String>,
    /// Cut joint names (the order of `q_cut`).
    pub cut_joints: Vec<String>,
    /// Per loop: the link carrying the cut joint and the link carrying its closing frame.
    pub loops: Vec<[String; 2]>,
}

/// Evaluates all samples (active-joint states) of a closed-loop robot with the numeric runtime:
/// `M`, `C`, `c`, `g`, `tau` of the reduced model (rotor inertias included, friction not), the
/// energies, the pose of every named frame at the solved configuration and its Jacobian with
/// respect to the active joints (`6 × n_a`), and the solved motion of every joint.
///
/// # Errors
/// A state with vectors of the wrong length; active positions at which the loops cannot close
/// (the message names the sample, the loop and the residual).
pub fn report(robot: &ClosedLoopRobot, samples: &Samples) -> Result<Report, EvalError> {
    let mut dynamics = closed_loop::runtime(robot);
    let mut loops = RuntimeLoops::new(robot.clone());
    let tree = robot.tree();
    let mut data = Data::new(tree);
    let mut out = Vec::with_capacity(samples.samples.len());
    for (i, s) in samples.samples.iter().enumerate() {
        let e = evaluate(robot, &mut dynamics, &mut loops, &mut data, s).map_err(|e| match e {
            Failure::Dimension(source) => EvalError::Dimension { sample: i, source },
            Failure::Loop(message) => EvalError::Assembly { sample: i, message },
        })?;
        out.push(e);
    }
    let name = |j: usize| tree.joints()[j].name.clone();
    let link = |b: Option<usize>| b.map_or_else(|| tree.root_name().to_string(), |b| tree.bodies()[b].name.clone());
    Ok(Report {
        name: robot.name().to_string(),
        backend: "runtime".into(),
        dof: robot.dof(),
        joint_names: robot.active().iter().map(|&j| name(j)).collect(),
        joint_types: robot.active().iter().map(|&j| tree.joints()[j].kind.name().to_string()).collect(),
        parents: vec![-1; robot.dof()],
        gravity: tree.gravity().into(),
        frames: tree.frames().iter().map(|f| f.name.clone()).collect(),
        elastic_model: None,
        closed_loop: Some(ClosedLoopInfo {
            tree_joints: (0..tree.dof()).map(name).collect(),
            passive_joints: robot.passive().iter().map(|&j| name(j)).collect(),
            cut_joints: robot.loops().iter().map(|c| c.name.clone()).collect(),
            loops: robot.loops().iter().map(|c| [link(c.body_a), link(c.body_b)]).collect(),
        }),
        samples: out,
    })
}

enum Failure {
    Dimension(crate::dynamics::DimensionError),
    Loop(String),
}

impl From<crate::dynamics::DimensionError> for Failure {
    fn from(e: crate::dynamics::DimensionError) -> Self {
        Failure::Dimension(e)
    }
}

fn evaluate(
    robot: &ClosedLoopRobot,
    d: &mut RuntimeClosedLoop,
    loops: &mut RuntimeLoops,
    data: &mut Data,
    s: &State,
) -> Result<Evaluation, Failure> {
    let n = robot.dof();
    crate::dynamics::check_len("q", s.q.len(), n)?;
    crate::dynamics::check_len("qd", s.qd.len(), n)?;
    crate::dynamics::check_len("qdd", s.qdd.len(), n)?;
    let ts = d.tree_state(&s.q, &s.qd, &s.qdd).map_err(|e| match e {
        closed_loop::LoopError::Dimension(e) => Failure::Dimension(e),
        other => Failure::Loop(other.to_string()),
    })?;
    let mut e = DVector::zeros(6 * robot.loops().len());
    loops.closure_error(&ts.q, &ts.q_cut, &mut e)?;
    let (mut m, mut cm) = (DMatrix::zeros(n, n), DMatrix::zeros(n, n));
    d.mass_matrix(&s.q, &mut m)?;
    d.coriolis_matrix(&s.q, &s.qd, &mut cm)?;
    let c: Vec<Real> = (&cm * DVector::from_column_slice(&s.qd)).iter().copied().collect();
    let mut g = DVector::zeros(n);
    d.gravity(&s.q, &mut g)?;
    let mut tau = DVector::zeros(n);
    d.inverse_dynamics(&s.q, &s.qd, &s.qdd, &mut tau)?;
    let kinetic_energy = d.kinetic_energy(&s.q, &s.qd)?;
    let potential_energy = d.potential_energy(&s.q)?;
    let tree = robot.tree();
    let map = d.velocity_map(&s.q).map_err(|e| Failure::Loop(e.to_string()))?.clone();
    fk::forward_kinematics(tree, data, &ts.q)?;
    let mut fks = BTreeMap::new();
    let mut jacs = BTreeMap::new();
    for (k, f) in tree.frames().iter().enumerate() {
        fks.insert(f.name.clone(), fk::frame_pose(tree, data, k).to_homogeneous_rows());
        let j = jacobian::frame_jacobian(tree, data, k) * &map;
        jacs.insert(f.name.clone(), rows(&j));
    }
    Ok(Evaluation {
        q: s.q.clone(),
        qd: s.qd.clone(),
        qdd: s.qdd.clone(),
        M: rows(&m),
        C: rows(&cm),
        c,
        g: g.iter().copied().collect(),
        tau: tau.iter().copied().collect(),
        external_wrench_torque: None,
        kinetic_energy,
        potential_energy,
        fk: fks,
        jacobian: jacs,
        elastic: None,
        closed_loop: Some(ClosedLoopEvaluation {
            q_tree: ts.q,
            qd_tree: ts.qd,
            qdd_tree: ts.qdd,
            q_cut: ts.q_cut,
            qd_cut: ts.qd_cut,
            qdd_cut: ts.qdd_cut,
            closure_residual: e.amax(),
        }),
    })
}
