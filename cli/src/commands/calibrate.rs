//! `resgen calibrate`: velocity-based thresholds (Sotoudehnejad et al.) calibrated on a
//! collision-free log, written for `resgen detect --calibration`.

use std::path::PathBuf;

use clap::Args;
use resgen_runtime::Robot;
use resgen_runtime::RuntimeDynamics;
use resgen_runtime::detect::calibration_data;
use resgen_runtime::io::calibration;
use resgen_runtime::io::log::Log;
use resgen_runtime::model::JointKind;
use resgen_runtime::observers::velocity_threshold::{
    self, CalibrationOptions, VelocityThresholdError, VelocityThresholds,
};
use resgen_runtime::spatial::Real;

use crate::error::Error;
use crate::robot::{ParamsArgs, RobotArgs};
use crate::values::{non_negative, positive, spread};

/// The most velocity bins of a joint a calibration holds (the limit of
/// [`VelocityThresholds::calibrate`]).
const MAX_BINS: Real = velocity_threshold::MAX_BINS as Real;
/// Bin indices stay below 2⁵² (the same limit).
const MAX_BIN_INDEX: Real = velocity_threshold::MAX_BIN_INDEX;

/// Arguments of `resgen calibrate`.
#[derive(Debug, Args)]
pub struct CalibrateArgs {
    /// The robot.
    #[command(flatten)]
    pub robot: RobotArgs,
    /// A collision-free log (CSV `t,q1..qn[,qd1..qdn],tau1..taun`).
    #[arg(long, value_name = "FREE.csv")]
    pub log: PathBuf,
    /// Where to write the thresholds (JSON), for `resgen detect --calibration`.
    #[arg(long, value_name = "THRESHOLDS.json")]
    pub out: PathBuf,
    /// Observer gain K_o (1/s, > 0); detection then uses the same.
    #[arg(long, value_name = "K", default_value_t = 100.0, value_parser = positive("1/s"))]
    pub gain: Real,
    /// Velocity bin width (rad/s or m/s, > 0); 0.06 in the paper's KUKA study.
    #[arg(long, value_name = "W", default_value_t = 0.06, value_parser = positive("rad/s or m/s"))]
    pub resolution: Real,
    /// Widen each bin's bounds to the extremes of the bins within this many bins (0: the paper's
    /// rule; at most 100000).
    #[arg(long, value_name = "BINS", default_value_t = 2, value_parser = spread)]
    pub spread: usize,
    /// Added to every bound (N·m or N, ≥ 0; 0: the paper's rule).
    #[arg(long, value_name = "T", default_value_t = 0.002, value_parser = non_negative("N·m or N"))]
    pub margin: Real,
    /// Added to every bound as a fraction of the joint's band half-width (≥ 0; 0: the paper's rule).
    #[arg(long, value_name = "F", default_value_t = 0.5, value_parser = non_negative("a fraction"))]
    pub relative_margin: Real,
    /// Do not subtract the robot file's (or --params model's) friction model.
    #[arg(long)]
    pub no_friction: bool,
    /// The identified model: the residuals of the calibration run on it (detect with the same
    /// --params then).
    #[command(flatten)]
    pub params: ParamsArgs,
}

/// `resgen calibrate`: checks the output path, loads the robot (warnings on stderr) and the log,
/// calibrates, writes the thresholds and prints each joint's band on stderr.
///
/// # Errors
/// When the output path cannot be used or is the log or the robot file, the robot or the log cannot
/// be read, the resolution is too fine for the log, the calibration data cannot be computed on the
/// log, the calibration fails, or the thresholds file cannot be written.
pub fn run(args: &CalibrateArgs) -> Result<(), Error> {
    crate::output::check_outputs(
        &[("the robot file", Some(&args.robot.robot)), ("--log", Some(&args.log)), ("--params", args.params.path())],
        &[("--out", Some(&args.out))],
    )?;
    let robot = args.params.apply(args.robot.load_rigid("calibrate")?)?;
    let log = Log::read(&args.log, robot.dof())?;
    check_resolution(&robot, &log, args.resolution)?;
    let mut dynamics = RuntimeDynamics::new(robot.clone());
    let data = calibration_data(&robot, &mut dynamics, &log, args.gain, !args.no_friction)
        .map_err(|source| Error::Detect { log: args.log.clone(), source })?;
    let options = CalibrationOptions {
        resolution: args.resolution,
        spread: args.spread,
        margin: args.margin,
        relative_margin: args.relative_margin,
        ..CalibrationOptions::default()
    };
    let th = VelocityThresholds::calibrate(&data, &options).map_err(|e| joint_error(&robot, e))?;
    let mut text = calibration::to_json_string(&th)
        .map_err(|source| Error::Serialize { what: "serialize the thresholds", source })?;
    text.push('\n');
    crate::output::write_output(&args.out, text.as_bytes())?;
    for (i, j) in th.joints().iter().enumerate() {
        let (lo, hi) = j.envelope();
        eprintln!(
            "joint {} ({}): gamma = {:.4}, {} velocity bins, band [{lo:.4}, {hi:.4}]",
            i + 1,
            robot.joints()[i].name,
            j.gamma(),
            j.bins().len()
        );
    }
    eprintln!("resgen calibrate: wrote {}", args.out.display());
    Ok(())
}

/// A calibration error with the joint counted from 1 and named, as everywhere else.
fn joint_error(robot: &Robot, e: VelocityThresholdError) -> Error {
    match e {
        VelocityThresholdError::Calibration { joint, problem } => match robot.joints().get(joint) {
            Some(j) => Error::CalibrationJoint { joint: joint + 1, name: j.name.clone(), problem },
            None => Error::Thresholds(VelocityThresholdError::Calibration { joint, problem }),
        },
        other => Error::Thresholds(other),
    }
}

/// Checks `--resolution` against the log's velocities (the measured ones, else central
/// differences, as the calibration takes them): every joint's velocities must span at most
/// [`MAX_BINS`] bins with indices below [`MAX_BIN_INDEX`].
///
/// # Errors
/// [`Error::Resolution`] naming the joint that needs the coarsest resolution and the finest one
/// that fits every joint.
fn check_resolution(robot: &Robot, log: &Log, w: Real) -> Result<(), Error> {
    let mut worst: Option<(usize, Real, Real, Real)> = None;
    for i in 0..log.dof().min(robot.dof()) {
        let (lo, hi) = (0..log.len())
            .map(|k| velocity(log, k, i))
            .filter(|v| v.is_finite())
            .fold((Real::INFINITY, Real::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
        if lo > hi {
            continue;
        }
        let bins = (hi / w).floor() - (lo / w).floor() + 1.0;
        let index = (lo / w).floor().abs().max((hi / w).floor().abs());
        if bins.is_finite() && bins <= MAX_BINS && index < MAX_BIN_INDEX {
            continue;
        }
        let needed = ((hi - lo) / (MAX_BINS - 2.0)).max(lo.abs().max(hi.abs()) / (MAX_BIN_INDEX / 2.0));
        if worst.is_none_or(|(_, _, _, n)| needed > n) {
            worst = Some((i, lo, hi, needed));
        }
    }
    let Some((i, low, high, needed)) = worst else { return Ok(()) };
    let joint = &robot.joints()[i];
    Err(Error::Resolution {
        resolution: w,
        joint: i + 1,
        name: joint.name.clone(),
        low,
        high,
        unit: if joint.kind == JointKind::Prismatic { "m/s" } else { "rad/s" },
        max_bins: MAX_BINS,
        least: round_up(needed),
    })
}

/// Joint `i`'s velocity at sample `k`: logged, else by central differences (second-order
/// one-sided ones at the ends).
fn velocity(log: &Log, k: usize, i: usize) -> Real {
    if let Some(qd) = &log.qd {
        return qd[k][i];
    }
    let (q, t, len) = (&log.q, &log.t, log.len());
    if len < 3 {
        return (q[len - 1][i] - q[0][i]) / (t[len - 1] - t[0]);
    }
    match k {
        0 => (-3.0 * q[0][i] + 4.0 * q[1][i] - q[2][i]) / (t[2] - t[0]),
        k if k == len - 1 => (3.0 * q[k][i] - 4.0 * q[k - 1][i] + q[k - 2][i]) / (t[k] - t[k - 2]),
        k => (q[k + 1][i] - q[k - 1][i]) / (t[k + 1] - t[k - 1]),
    }
}

/// `x > 0` rounded up to two significant digits (a resolution to suggest).
fn round_up(x: Real) -> Real {
    if !(x.is_finite() && x > 0.0) {
        return x;
    }
    let p = 10f64.powf(x.log10().floor() - 1.0);
    (x / p).ceil() * p
}
