//! The stacked base regressor, torques and velocities of a record, at the chosen torque timing
//! (steps 3 and 4 of the module docs).

use nalgebra::{DMatrix, DVector};

use super::pipeline::check_options;
use super::record::{Motion, check_record, motion, near_reversal};
use super::{IdentifyError, IdentifyOptions, JointRecord, RecordProblem, RecordRole, Stack, TorqueTiming};
use crate::Robot;
use crate::algorithms::Data;
use crate::algorithms::external_wrench::external_wrench_torque;
use crate::ident::IdentError;
use crate::ident::base::BaseParameters;
use crate::ident::regressor::{RegressorData, regressor};

/// Stacks the samples `samples` of the record (whose derivatives are `m`): with
/// [`TorqueTiming::Held`] the state of sample `k` is the mean of samples `k` and `k + 1` (every
/// index in `samples` must have a successor).
fn stack_samples(
    robot: &Robot,
    base: &BaseParameters,
    record: &JointRecord<'_>,
    m: Motion,
    samples: Vec<usize>,
    timing: TorqueTiming,
) -> Result<Stack, IdentifyError> {
    let n = robot.dof();
    let b = base.count();
    let independent = base.independent();
    let rows = samples.len() * n;
    let mut w = DMatrix::zeros(rows, b);
    let mut torque = DVector::zeros(rows);
    let mut qd = DMatrix::zeros(samples.len(), n);
    let mut times = Vec::with_capacity(samples.len());
    let mut data = RegressorData::new(robot);
    let mut wrench_data = robot.has_external_wrenches().then(|| Data::new(robot));
    let (mut qs, mut qds, mut qdds) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    for (s, &k) in samples.iter().enumerate() {
        match timing {
            TorqueTiming::Sampled => {
                qs.copy_from_slice(&record.q[k]);
                qds.copy_from_slice(&m.qd[k]);
                qdds.copy_from_slice(&m.qdd[k]);
                times.push(record.t[k]);
            }
            TorqueTiming::Held => {
                for i in 0..n {
                    qs[i] = 0.5 * (record.q[k][i] + record.q[k + 1][i]);
                    qds[i] = 0.5 * (m.qd[k][i] + m.qd[k + 1][i]);
                    qdds[i] = 0.5 * (m.qdd[k][i] + m.qdd[k + 1][i]);
                }
                times.push(0.5 * (record.t[k] + record.t[k + 1]));
            }
        }
        let y = regressor(robot, &mut data, &qs, &qds, &qdds).map_err(IdentError::from)?;
        // The links' known external wrenches hold part of the torque: τ_e is not the links' inertia.
        let tau_e = match &mut wrench_data {
            Some(d) => Some(external_wrench_torque(robot, d, &qs).map_err(IdentError::from)?),
            None => None,
        };
        for i in 0..n {
            for (a, &c) in independent.iter().enumerate() {
                w[(s * n + i, a)] = y[(i, c)];
            }
            // The robot file's rotor inertias are known: their torque is not the links'.
            let known = robot.joints()[i].drive.rotor_inertia * qdds[i] + tau_e.map_or(0.0, |t| t[i]);
            torque[s * n + i] = record.tau[k][i] - known;
            qd[(s, i)] = qds[i];
        }
    }
    if w.iter().any(|v| !v.is_finite()) {
        return Err(IdentError::NonFiniteRegressor { robot: robot.name().to_string() }.into());
    }
    let mut processing = m.processing;
    processing.used = samples.len();
    Ok(Stack { samples, times, regressor: w, torque, qd, processing })
}

/// Prepares `record` for the estimators (steps 2–4 of the [module docs](super)): derivatives,
/// the ends left out, decimation, the stacked base regressor `Y_b` of `base` (the independent
/// columns of [`ParameterSet::Inertial`]), the torques and the velocities, with the torque timing
/// of `options` ([`TorqueTiming::Sampled`] when it is `None`).
///
/// # Errors
/// [`IdentifyError::Record`] for a malformed record or one too short for its derivative window,
/// [`IdentifyError::InvalidOption`], [`IdentifyError::Ident`] for a non-finite regressor.
///
/// [`ParameterSet::Inertial`]: crate::ident::base::ParameterSet::Inertial
pub fn stack(
    robot: &Robot,
    base: &BaseParameters,
    record: &JointRecord<'_>,
    role: RecordRole,
    options: &IdentifyOptions,
) -> Result<Stack, IdentifyError> {
    check_options(options)?;
    stack_timed(robot, base, record, role, options, options.torque_timing.unwrap_or(TorqueTiming::Sampled))
}

/// [`stack`] with the torque timing `timing`.
pub(super) fn stack_timed(
    robot: &Robot,
    base: &BaseParameters,
    record: &JointRecord<'_>,
    role: RecordRole,
    options: &IdentifyOptions,
    timing: TorqueTiming,
) -> Result<Stack, IdentifyError> {
    let n = robot.dof();
    check_record(record, n, role)?;
    let m = motion(record, n, options.derivative_window);
    let (samples, trimmed) = (record.t.len(), m.processing.trimmed);
    // A held torque's state is the mean with the next sample's: the last sample has none.
    let end = samples.saturating_sub(trimmed + usize::from(timing == TorqueTiming::Held));
    if end <= trimmed {
        return Err(IdentifyError::Record { role, problem: RecordProblem::TooShort { samples, trimmed } });
    }
    let near = near_reversal(&m.qd, trimmed + usize::from(timing == TorqueTiming::Held));
    let candidates: Vec<usize> = (trimmed..end).step_by(options.decimate).collect();
    let used: Vec<usize> = candidates.iter().copied().filter(|&k| !near[k]).collect();
    let reversals = candidates.len() - used.len();
    let mut stack = stack_samples(robot, base, record, m, used, timing)?;
    stack.processing.reversals = reversals;
    Ok(stack)
}

/// As [`stack_timed`], with every sample (no decimation, the ends kept): the friction record,
/// whose constant-velocity intervals are found and trimmed by [`identify_friction`].
///
/// [`identify_friction`]: crate::ident::friction::identify_friction
pub(super) fn stack_all(
    robot: &Robot,
    base: &BaseParameters,
    record: &JointRecord<'_>,
    role: RecordRole,
    options: &IdentifyOptions,
    timing: TorqueTiming,
) -> Result<Stack, IdentifyError> {
    let n = robot.dof();
    check_record(record, n, role)?;
    let m = motion(record, n, options.derivative_window);
    let end = record.t.len() - usize::from(timing == TorqueTiming::Held);
    if end < 2 {
        let problem = RecordProblem::TooShort { samples: record.t.len(), trimmed: 0 };
        return Err(IdentifyError::Record { role, problem });
    }
    let used: Vec<usize> = (0..end).collect();
    stack_samples(robot, base, record, m, used, timing)
}
