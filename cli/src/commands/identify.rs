//! `resgen identify`: identifies a robot's base parameters and friction from logged runs
//! ([`resgen_runtime::ident::identify`]) and writes them as a model file (`MODEL.json`,
//! [`resgen_runtime::io::identified_model`], `docs/formats/model_json.md`) for the other
//! commands' `--params`. A short fit report goes to stderr.
//!
//! The method is the two-step one of seed 002 (friction from the constant-velocity runs of
//! `--friction-log`, then the base parameters) when a friction log is given, else the one-step one
//! (friction and base parameters together from `--log`); `--method` chooses explicitly.

use std::path::PathBuf;
use std::time::Instant;

use clap::{Args, ValueEnum};
use resgen_runtime::Robot;
use resgen_runtime::ident::estimate::{LeastSquaresOptions, Method};
use resgen_runtime::ident::identify::{
    Identified, IdentifyError, IdentifyOptions, JointRecord, RecordRole, TorqueTiming, identify,
};
use resgen_runtime::io::identified_model::{ModelFile, Sources};
use resgen_runtime::io::log::Log;
use resgen_runtime::spatial::Real;

use crate::error::Error;
use crate::output::{Align, number, table};
use crate::robot::RobotArgs;
use crate::values::{condition_limit, decimate, positive};

/// Arguments of `resgen identify`.
#[derive(Debug, Args)]
pub struct IdentifyArgs {
    /// The robot: its kinematics give the structure of the model; for the two-step method its
    /// dynamic parameters are the prior model whose rigid-body torque the first friction fit
    /// removes.
    #[command(flatten)]
    pub robot: RobotArgs,
    /// The excitation log (CSV `t,q1..qn[,qd1..qdn][,qdd1..qddn],tau1..taun`): the robot moving
    /// every joint through its range at varied speeds and accelerations. Missing qd and qdd
    /// columns are differentiated (see --derivative-window).
    #[arg(long, value_name = "EXCITE.csv")]
    pub log: PathBuf,
    /// Constant-velocity runs of every joint in both directions at several speeds (same format):
    /// the friction of the two-step method.
    #[arg(long, value_name = "FRICTION.csv")]
    pub friction_log: Option<PathBuf>,
    /// Another log (same format) on which the identified model's torque fit is reported too.
    #[arg(long, value_name = "VALID.csv")]
    pub validate: Option<PathBuf>,
    /// `two-step` (friction from --friction-log, then the base parameters; the default with a
    /// friction log) or `one-step` (friction and base parameters together; the default without).
    #[arg(long, value_enum)]
    pub method: Option<MethodArg>,
    /// Where to write the model (JSON, docs/formats/model_json.md), for --params of eval, detect,
    /// calibrate, simulate and generate.
    #[arg(long, value_name = "MODEL.json")]
    pub out: PathBuf,
    /// Width of the centred window (s, > 0) of the local least-squares slopes that give q̇ and q̈
    /// when the log has no qd or qdd columns; it also low-pass filters them. The ends of the log
    /// (half a window per differentiation) are left out.
    #[arg(long, value_name = "S", default_value_t = 0.02, value_parser = positive("s"))]
    pub derivative_window: Real,
    /// Use every K-th sample of the excitation log (1: all).
    #[arg(long, value_name = "K", default_value_t = 1, value_parser = decimate)]
    pub decimate: usize,
    /// Timing of the logged torques: `held` until the next sample (a controller's output, resgen
    /// simulate's logs) or `sampled` at the sample's time (a sensor). Default: whichever fits the
    /// log better.
    #[arg(long, value_enum)]
    pub torque_timing: Option<TimingArg>,
    /// Largest condition number of the column-scaled stacked regressor (> 1) before the log counts
    /// as not exciting the parameters.
    #[arg(long, value_name = "C", default_value_t = 1e8, value_parser = condition_limit)]
    pub max_condition: Real,
}

/// The values of `--method`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum MethodArg {
    /// Friction from constant-velocity runs, then the base parameters (seed 002, eqs. 15–18).
    TwoStep,
    /// Friction and base parameters together (seed 002, eq. 14).
    OneStep,
}

/// The values of `--torque-timing`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum TimingArg {
    /// Held from the sample's time to the next one.
    Held,
    /// Measured at the sample's time.
    Sampled,
}

/// The method: `--method`, else two-step with a friction log and one-step without.
///
/// # Errors
/// [`Error::IdentifyMethod`] for two-step without a friction log or one-step with one.
fn method(args: &IdentifyArgs) -> Result<Method, Error> {
    match (args.method, args.friction_log.is_some()) {
        (Some(MethodArg::TwoStep), false) => Err(Error::IdentifyMethod(
            "--method two-step needs --friction-log FRICTION.csv: constant-velocity runs of every joint in both \
             directions at two speeds or more (or use --method one-step)",
        )),
        (Some(MethodArg::OneStep), true) => Err(Error::IdentifyMethod(
            "--method one-step estimates the friction from --log together with the base parameters and does not \
             read --friction-log; drop --friction-log or use --method two-step",
        )),
        (Some(MethodArg::TwoStep), true) | (None, true) => Ok(Method::TwoStep),
        (Some(MethodArg::OneStep), false) | (None, false) => Ok(Method::OneStep),
    }
}

/// The record of a log.
fn record(log: &Log) -> JointRecord<'_> {
    JointRecord { t: &log.t, q: &log.q, qd: log.qd.as_deref(), qdd: log.qdd.as_deref(), tau: &log.tau }
}

/// `resgen identify`: checks the output path, loads the robot (warnings on stderr) and the logs,
/// identifies, writes the model and prints the fit report on stderr.
///
/// # Errors
/// When the output path cannot be used or is an input, the method does not fit the logs given,
/// the robot or a log cannot be read, the identification fails (a log that does not excite the
/// parameters, a friction log without constant-velocity runs), or the model cannot be written.
pub fn run(args: &IdentifyArgs) -> Result<(), Error> {
    crate::output::check_outputs(
        &[
            ("the robot file", Some(&args.robot.robot)),
            ("--log", Some(&args.log)),
            ("--friction-log", args.friction_log.as_deref()),
            ("--validate", args.validate.as_deref()),
        ],
        &[("--out", Some(&args.out))],
    )?;
    let method = method(args)?;
    let robot = args.robot.load_rigid("identify")?;
    match method {
        Method::TwoStep => eprintln!(
            "resgen identify: two-step method (seed 002): friction from the constant-velocity runs of {}, then the \
             base parameters from {}",
            args.friction_log.as_deref().map(|p| p.display().to_string()).unwrap_or_default(),
            args.log.display()
        ),
        Method::OneStep => eprintln!(
            "resgen identify: one-step method: friction and base parameters together from {} (give --friction-log \
             for the two-step method)",
            args.log.display()
        ),
    }
    let n = robot.dof();
    let excite = Log::read(&args.log, n)?;
    let friction = args.friction_log.as_ref().map(|p| Log::read(p, n)).transpose()?;
    let validation = args.validate.as_ref().map(|p| Log::read(p, n)).transpose()?;
    let options = IdentifyOptions {
        method,
        derivative_window: args.derivative_window,
        decimate: args.decimate,
        torque_timing: args.torque_timing.map(|t| match t {
            TimingArg::Held => TorqueTiming::Held,
            TimingArg::Sampled => TorqueTiming::Sampled,
        }),
        least_squares: LeastSquaresOptions { max_condition: args.max_condition, ..LeastSquaresOptions::default() },
        ..IdentifyOptions::default()
    };
    let start = Instant::now();
    let friction_record = friction.as_ref().map(record);
    let validation_record = validation.as_ref().map(record);
    let identified = identify(&robot, &record(&excite), friction_record.as_ref(), validation_record.as_ref(), &options)
        .map_err(|e| identify_error(args, e))?;
    let seconds = start.elapsed().as_secs_f64();
    let display = |p: &std::path::Path| p.display().to_string();
    let sources = Sources {
        robot: display(&args.robot.robot),
        locks: args.robot.locks.clone(),
        params: args.robot.params.clone(),
        identification: display(&args.log),
        friction: args.friction_log.as_deref().map(display),
        validation: args.validate.as_deref().map(display),
        derivative_window: args.derivative_window,
        decimate: args.decimate,
        max_condition: args.max_condition,
    };
    let model = ModelFile::new(&robot, &identified, &sources);
    let text = model.to_json_string(&display(&args.out))?;
    crate::output::write_output(&args.out, text.as_bytes())?;
    eprint!("{}", report(&robot, &identified, &model, args, seconds));
    eprintln!("resgen identify: wrote {}", args.out.display());
    Ok(())
}

/// The identification error with the log it is about.
fn identify_error(args: &IdentifyArgs, source: IdentifyError) -> Error {
    let file = match source.role() {
        Some(RecordRole::Identification) => Some(args.log.clone()),
        Some(RecordRole::Friction) => args.friction_log.clone(),
        Some(RecordRole::Validation) => args.validate.clone(),
        _ => None,
    };
    Error::Identify { file, source }
}

/// The fit report: the stack, the conditioning, the time, then one row per joint.
fn report(robot: &Robot, identified: &Identified, model: &ModelFile, args: &IdentifyArgs, seconds: f64) -> String {
    let p = &identified.processing;
    let how = |differentiated: bool| if differentiated { "differentiated" } else { "logged" };
    let mut out = format!(
        "resgen identify: {} base parameters of {} from {} of {} samples of {} (q̇ {}, q̈ {}{}{}, torques {}{}); \
         condition number {} (column-scaled {}){}; {:.2} s\n",
        identified.base.count(),
        robot.name(),
        p.used,
        p.samples,
        args.log.display(),
        how(p.qd_differentiated),
        how(p.qdd_differentiated),
        if p.trimmed > 0 {
            format!(", window {} s, {} samples left out at each end", number(args.derivative_window), p.trimmed)
        } else {
            String::new()
        },
        if args.decimate > 1 { format!(", every {}th", args.decimate) } else { String::new() }
            + &if p.reversals > 0 {
                format!(", {} near velocity reversals left out", p.reversals)
            } else {
                String::new()
            },
        identified.torque_timing.name(),
        if identified.timing_chosen { ", the better fit" } else { "" },
        number(model.condition_number),
        number(model.scaled_condition_number),
        if identified.passes > 1 {
            format!(", {} passes of friction and base parameters", identified.passes)
        } else {
            String::new()
        },
        seconds
    );
    let worst = model
        .base_parameters
        .iter()
        .filter_map(|b| b.relative_std.map(|r| (r, &b.name)))
        .max_by(|a, b| a.0.total_cmp(&b.0));
    if let Some((r, name)) = worst {
        out.push_str(&format!(
            "resgen identify: the least determined base parameter is {name} (relative std {} %)\n",
            number(r)
        ));
    }
    let mut header = vec!["joint", "name", "noise std", "RMS ident"];
    if model.fit.validation.is_some() {
        header.push("RMS valid");
    }
    header.extend(["FV", "std", "FS", "std"]);
    let mut rows = vec![header.iter().map(|s| s.to_string()).collect::<Vec<_>>()];
    for (i, j) in robot.joints().iter().enumerate() {
        let f = &model.friction[i];
        let mut row = vec![
            (i + 1).to_string(),
            j.name.clone(),
            number(model.noise_std[i]),
            number(model.fit.identification.rms[i]),
        ];
        if let Some(v) = &model.fit.validation {
            row.push(number(v.rms[i]));
        }
        row.extend([number(f.viscous), number(f.viscous_std), number(f.coulomb), number(f.coulomb_std)]);
        rows.push(row);
    }
    let mut align = vec![Align::Right, Align::Left];
    align.extend(std::iter::repeat_n(Align::Right, header.len() - 2));
    table(&mut out, Some(1), &align, &rows);
    out
}
