//! The pipeline: the torque timing chosen by the fit, the two-step alternation or the one-step
//! estimate, the validation fit (steps 1, 5 and 6 of the module docs).

use nalgebra::DMatrix;

use super::prepare::{stack_all, stack_timed};
use super::record::check_record;
use super::{Identified, IdentifyError, IdentifyOptions, JointRecord, RecordRole, TorqueTiming};
use crate::Robot;
use crate::ident::IdentError;
use crate::ident::base::{BaseParameters, ParameterSet, base_parameters};
use crate::ident::estimate::{
    EstimateError, Method, fit, friction_corrected_torque, identify_one_step, identify_two_step,
};
use crate::ident::friction::{FrictionLog, FrictionParameters, JointMotion, identify_friction};
use crate::ident::params::standard_parameters;
use crate::spatial::Real;

/// Identifies `robot`'s base parameters and friction from `excitation` (and `friction` for the
/// two-step method), with the fit on `validation` (see the [module docs](super) for the steps).
///
/// Arguments: `robot` gives the structure (and, for the two-step method, the prior model of the
/// first pass); the records have `robot.dof()` values per row.
///
/// # Errors
/// [`IdentifyError::Ident`] when the base parameters cannot be computed, [`IdentifyError::Record`]
/// for a malformed or too short record, [`IdentifyError::InvalidOption`],
/// [`IdentifyError::NoFrictionRecord`] for the two-step method without a friction record,
/// [`IdentifyError::NotExcited`] naming the parameters a record does not determine,
/// [`IdentifyError::Friction`] when the friction record has no usable constant-velocity
/// intervals, [`IdentifyError::Estimate`] for the estimator's other errors.
pub fn identify(
    robot: &Robot,
    excitation: &JointRecord<'_>,
    friction: Option<&JointRecord<'_>>,
    validation: Option<&JointRecord<'_>>,
    options: &IdentifyOptions,
) -> Result<Identified, IdentifyError> {
    check_options(options)?;
    if options.method == Method::TwoStep && friction.is_none() {
        return Err(IdentifyError::NoFrictionRecord);
    }
    let base = base_parameters(robot, ParameterSet::Inertial, &options.base)?;
    let n = robot.dof();
    for (role, record) in [
        (RecordRole::Identification, Some(excitation)),
        (RecordRole::Friction, friction),
        (RecordRole::Validation, validation),
    ] {
        if let Some(r) = record {
            check_record(r, n, role)?;
        }
    }
    let run = |timing: TorqueTiming| -> Result<Identified, IdentifyError> {
        identify_timed(robot, base.clone(), excitation, friction, validation, options, timing)
    };
    match options.torque_timing {
        Some(timing) => run(timing),
        None => {
            let sampled = run(TorqueTiming::Sampled)?;
            let held = run(TorqueTiming::Held)?;
            let score = |x: &Identified| x.identification.estimate.fit.mse.iter().map(|m| m.ln()).sum::<Real>();
            let mut best = if score(&held) < score(&sampled) { held } else { sampled };
            best.timing_chosen = true;
            Ok(best)
        }
    }
}

/// [`identify`] with the torque timing `timing`.
fn identify_timed(
    robot: &Robot,
    base: BaseParameters,
    excitation: &JointRecord<'_>,
    friction: Option<&JointRecord<'_>>,
    validation: Option<&JointRecord<'_>>,
    options: &IdentifyOptions,
    timing: TorqueTiming,
) -> Result<Identified, IdentifyError> {
    let n = robot.dof();
    let p = base.count();
    let excited = stack_timed(robot, &base, excitation, RecordRole::Identification, options, timing)?;
    let base_ref = &base;
    let fail = |role: RecordRole| move |e: EstimateError| estimate_error(role, e, base_ref, n);

    let (identification, friction_fits, passes, friction_processing) = match (options.method, friction) {
        (Method::TwoStep, Some(record)) => {
            let fs = stack_all(robot, &base, record, RecordRole::Friction, options, timing)?;
            let samples = fs.samples.len();
            let time = fs.times.clone();
            // The logged torques less their known parts (rotor inertias, the links' external wrenches).
            let tau = DMatrix::from_fn(samples, n, |k, j| fs.torque[k * n + j]);
            // The prior model's base parameters, then the identified ones.
            let mut beta = base.base_values(standard_parameters(robot).as_slice()).map_err(IdentError::from)?;
            let mut previous: Option<Vec<FrictionParameters>> = None;
            let mut passes = 0;
            loop {
                let rigid = &fs.regressor * &beta;
                let rigid = DMatrix::from_fn(samples, n, |k, j| rigid[k * n + j]);
                let log = FrictionLog {
                    time: &time,
                    motion: JointMotion::Velocities(&fs.qd),
                    tau: &tau,
                    rigid_body_torque: Some(&rigid),
                };
                let fits = identify_friction(&log, &options.friction).map_err(IdentifyError::Friction)?;
                let params: Vec<FrictionParameters> = fits.iter().map(|f| f.parameters).collect();
                let ident = identify_two_step(
                    &excited.regressor,
                    &excited.torque,
                    &excited.qd,
                    &params,
                    &options.least_squares,
                )
                .map_err(fail(RecordRole::Identification))?;
                passes += 1;
                beta = ident.base();
                let converged = previous.as_ref().is_some_and(|prev| friction_converged(prev, &params));
                previous = Some(params);
                if converged || passes >= options.friction_passes {
                    break (ident, Some(fits), passes, Some(fs.processing));
                }
            }
        }
        _ => {
            let ident = identify_one_step(&excited.regressor, &excited.torque, &excited.qd, &options.least_squares)
                .map_err(fail(RecordRole::Identification))?;
            (ident, None, 1, None)
        }
    };

    let validation = match validation {
        Some(record) => {
            let vs = stack_timed(robot, &base, record, RecordRole::Validation, options, timing)?;
            let corrected = friction_corrected_torque(&vs.torque, &vs.qd, &identification.friction)
                .map_err(fail(RecordRole::Validation))?;
            let beta = identification.base();
            let f = fit(&vs.regressor, &corrected, n, &beta).map_err(fail(RecordRole::Validation))?;
            Some((f, vs.processing))
        }
        None => None,
    };
    debug_assert_eq!(identification.base_parameters, p);
    Ok(Identified {
        base,
        identification,
        friction_fits,
        passes,
        processing: excited.processing,
        friction_processing,
        validation,
        torque_timing: timing,
        timing_chosen: false,
    })
}

/// Whether no friction parameter moved by more than 10⁻³ of its standard deviation or 10⁻¹⁰ of its
/// value between two passes.
pub(super) fn friction_converged(previous: &[FrictionParameters], current: &[FrictionParameters]) -> bool {
    previous.iter().zip(current).all(|(a, b)| {
        let close = |x: Real, y: Real, std: Real| (x - y).abs() <= (1e-3 * std).max(1e-10 * y.abs()).max(1e-300);
        close(a.viscous, b.viscous, b.viscous_std) && close(a.coulomb, b.coulomb, b.coulomb_std)
    })
}

/// The estimator's error with a record's role; [`EstimateError::NotExcited`] names the parameters.
fn estimate_error(role: RecordRole, e: EstimateError, base: &BaseParameters, n: usize) -> IdentifyError {
    match e {
        EstimateError::NotExcited { columns, involved, scaled_condition, max_condition } => {
            let p = base.count();
            let name = |c: usize| {
                if c < p {
                    base.names()[c].clone()
                } else if c < p + n {
                    format!("FV{}", c - p + 1)
                } else {
                    format!("FS{}", c - p - n + 1)
                }
            };
            IdentifyError::NotExcited {
                role,
                parameters: columns.into_iter().map(name).collect(),
                involved: involved.into_iter().map(name).collect(),
                scaled_condition,
                max_condition,
            }
        }
        source => IdentifyError::Estimate { role, source },
    }
}

pub(super) fn check_options(o: &IdentifyOptions) -> Result<(), IdentifyError> {
    let bad = |option, problem| Err(IdentifyError::InvalidOption { option, problem });
    if !(o.derivative_window.is_finite() && o.derivative_window > 0.0) {
        return bad("derivative_window", "must be positive and finite");
    }
    if o.decimate == 0 {
        return bad("decimate", "must be at least 1");
    }
    if o.friction_passes == 0 {
        return bad("friction_passes", "must be at least 1");
    }
    Ok(())
}
