//! `resgen calibrate`: velocity-based thresholds (Sotoudehnejad et al.) calibrated on a
//! collision-free log, written for `resgen detect --calibration`.

use std::path::PathBuf;

use clap::Args;
use resgen_runtime::RuntimeDynamics;
use resgen_runtime::detect::calibration_data;
use resgen_runtime::io::calibration;
use resgen_runtime::io::log::Log;
use resgen_runtime::observers::velocity_threshold::{CalibrationOptions, VelocityThresholds};
use resgen_runtime::spatial::Real;

use crate::error::Error;
use crate::robot::RobotArgs;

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
    /// Observer gain K_o (1/s); detection then uses the same.
    #[arg(long, value_name = "K", default_value_t = 100.0)]
    pub gain: Real,
    /// Velocity bin width (rad/s or m/s); 0.06 in the paper's KUKA study.
    #[arg(long, value_name = "W", default_value_t = 0.06)]
    pub resolution: Real,
    /// Widen each bin's bounds to the extremes of the bins within this many bins (0: the paper's rule).
    #[arg(long, value_name = "BINS", default_value_t = 2)]
    pub spread: usize,
    /// Added to every bound (N·m or N; 0: the paper's rule).
    #[arg(long, value_name = "T", default_value_t = 0.002)]
    pub margin: Real,
    /// Added to every bound as a fraction of the joint's band half-width (0: the paper's rule).
    #[arg(long, value_name = "F", default_value_t = 0.5)]
    pub relative_margin: Real,
    /// Do not subtract the robot file's friction model.
    #[arg(long)]
    pub no_friction: bool,
}

/// `resgen calibrate`: loads the robot (warnings on stderr) and the log, calibrates, writes the
/// thresholds and prints each joint's band on stderr.
///
/// # Errors
/// When the robot or the log cannot be read, the calibration data cannot be computed on the log,
/// the calibration fails, or the thresholds file cannot be written.
pub fn run(args: &CalibrateArgs) -> Result<(), Error> {
    let robot = args.robot.load()?;
    let log = Log::read(&args.log, robot.dof())?;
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
    let th = VelocityThresholds::calibrate(&data, &options)?;
    crate::output::prepare_output(&args.out)?;
    calibration::write(&th, &args.out)?;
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
