//! The model file of an identification: the robot's structure, the processing of the logs, the
//! estimates.

use super::{
    Assignment, BaseParameterEntry, FILE_FORMAT, FILE_VERSION, FitReport, FrictionEntry, JointStructure, LogFit,
    LogProcessing, ModelFile, ProcessingReport, RobotStructure, Sources,
};
use crate::Robot;
use crate::ident::base::BaseParameters;
use crate::ident::estimate::Method;
use crate::ident::identify::{Identified, Processing};
use crate::spatial::Real;

fn method_name(m: Method) -> &'static str {
    match m {
        Method::TwoStep => "two-step",
        Method::OneStep => "one-step",
    }
}

fn assignments(list: &[(String, Real)]) -> Vec<Assignment> {
    list.iter().map(|(name, value)| Assignment { name: name.clone(), value: *value }).collect()
}

fn rows3(m: &crate::spatial::Mat3) -> [[Real; 3]; 3] {
    std::array::from_fn(|i| std::array::from_fn(|j| m[(i, j)]))
}

/// The structure of `robot` as a model file records it, with its base parameters `base`.
pub fn robot_structure(robot: &Robot, base: &BaseParameters, sources: &Sources) -> RobotStructure {
    let joints = robot
        .joints()
        .iter()
        .map(|j| JointStructure {
            name: j.name.clone(),
            kind: j.kind.name().to_string(),
            parent: j.parent.map(|p| robot.joints()[p].name.clone()),
            xyz: j.placement.trans.into(),
            rotation: rows3(&j.placement.rot),
            axis: j.axis.into(),
        })
        .collect();
    RobotStructure {
        name: robot.name().to_string(),
        source: sources.robot.clone(),
        locks: assignments(&sources.locks),
        params: assignments(&sources.params),
        dof: robot.dof(),
        bodies: robot.bodies().len(),
        gravity: robot.gravity().into(),
        joints,
        parameter_set: "inertial".to_string(),
        base_parameter_count: base.count(),
        independent_columns: base.independent().to_vec(),
        rank_tolerance: base.tolerance(),
    }
}

fn log_processing(log: &str, p: &Processing) -> LogProcessing {
    let how = |d: bool| if d { "differentiated" } else { "logged" }.to_string();
    LogProcessing {
        log: log.to_string(),
        samples: p.samples,
        used: p.used,
        reversals: p.reversals,
        qd: how(p.qd_differentiated),
        qdd: how(p.qdd_differentiated),
    }
}

impl ModelFile {
    /// The model file of an identification of `robot` from the files and options `sources`.
    pub fn new(robot: &Robot, identified: &Identified, sources: &Sources) -> ModelFile {
        let base = &identified.base;
        let est = &identified.identification.estimate;
        let values = identified.base_values();
        let std = identified.base_std();
        let p = base.count();
        let base_parameters = (0..p)
            .map(|a| BaseParameterEntry {
                name: base.names()[a].clone(),
                value: values[a],
                std: std[a],
                relative_std: est.relative_std[a].is_finite().then_some(est.relative_std[a]),
                expression: base.expressions()[a].clone(),
            })
            .collect();
        let friction = robot
            .joints()
            .iter()
            .enumerate()
            .map(|(i, j)| {
                let f = identified.friction()[i];
                let fit = identified.friction_fits.as_ref().and_then(|fits| fits.get(i));
                FrictionEntry {
                    joint: j.name.clone(),
                    viscous: f.viscous,
                    viscous_std: f.viscous_std,
                    coulomb: f.coulomb,
                    coulomb_std: f.coulomb_std,
                    intervals: fit.map(|x| x.intervals.len()),
                    residual_rms: fit.map(|x| x.residual_rms),
                }
            })
            .collect();
        let ident_fit = &est.fit;
        let fit = FitReport {
            identification: LogFit {
                log: sources.identification.clone(),
                samples: ident_fit.samples,
                rms: ident_fit.rms.clone(),
                mse: ident_fit.mse.clone(),
            },
            validation: identified.validation.as_ref().map(|(f, _)| LogFit {
                log: sources.validation.clone().unwrap_or_default(),
                samples: f.samples,
                rms: f.rms.clone(),
                mse: f.mse.clone(),
            }),
        };
        let processing = ProcessingReport {
            derivative_window: sources.derivative_window,
            decimate: sources.decimate,
            passes: identified.passes,
            torque_timing: identified.torque_timing.name().to_string(),
            torque_timing_chosen: identified.timing_chosen,
            identification: log_processing(&sources.identification, &identified.processing),
            friction: identified
                .friction_processing
                .as_ref()
                .map(|p| log_processing(sources.friction.as_deref().unwrap_or_default(), p)),
            validation: identified
                .validation
                .as_ref()
                .map(|(_, p)| log_processing(sources.validation.as_deref().unwrap_or_default(), p)),
        };
        ModelFile {
            format: FILE_FORMAT.to_string(),
            version: FILE_VERSION,
            method: method_name(identified.identification.method).to_string(),
            robot: robot_structure(robot, base, sources),
            base_parameters,
            friction,
            noise_std: est.noise_std.clone(),
            condition_number: est.conditioning.condition,
            scaled_condition_number: est.conditioning.scaled_condition,
            max_condition: sources.max_condition,
            fit,
            processing,
        }
    }
}
