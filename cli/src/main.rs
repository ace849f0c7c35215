//! `resgen`: the command-line tool of the resgen workspace.
//!
//! * `resgen eval ROBOT_FILE --samples FILE.json` evaluates every dynamics quantity (M, C, c, g,
//!   τ, energies, frame poses and Jacobians) at the given states and prints one JSON object in the
//!   format of `tests/reference/README.md` (see [`eval`]).
//!   With `--backend generated` the values come from the robot's generated code, built on demand
//!   (see [`ondemand`]).
//! * `resgen info ROBOT_FILE [--ops]` prints what was understood of a robot file: joints, bodies,
//!   frames and warnings, as aligned tables (see [`info`]), and with `--ops` the operation counts of
//!   the generated functions (see [`ops`]).
//! * `resgen generate ROBOT_FILE --out DIR` writes the robot's crate (see [`generate`]).
//! * `resgen compare ROBOT_FILE` checks the generated code against the runtime on random states
//!   and, with `--reference`, both against a reference file (see [`compare`]).
//! * `resgen simulate ROBOT_FILE --scenario S.toml --out LOG.csv` simulates a run (see [`simulate`]).
//! * `resgen detect ROBOT_FILE --log LOG.csv` detects and isolates collisions or actuator faults in
//!   a logged run and prints JSON-lines events (see [`detect`]).
//!
//! The work is done by `resgen-runtime` and `resgen-codegen`; this binary only parses arguments,
//! reads and checks the inputs, and formats the outputs. Errors go to stderr with exit code 1; usage
//! errors (unknown option, malformed `--lock`) exit with code 2, as clap does.

mod compare;
mod detect;
mod eval;
mod generate;
mod info;
mod ondemand;
mod ops;
mod simulate;

use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Args, Parser, Subcommand, ValueEnum};
use resgen_runtime::Robot;
use resgen_runtime::parse::{LoadOptions, load};
use resgen_runtime::spatial::Real;

/// Turns robot descriptions into dynamics for model-based collision and fault detection.
#[derive(Debug, Parser)]
#[command(name = "resgen", version, propagate_version = true)]
struct Cli {
    /// What to do.
    #[command(subcommand)]
    command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
enum Command {
    /// Evaluate M, C, c, g, tau, energies, frame poses and Jacobians at given states; prints JSON.
    Eval(EvalArgs),
    /// Print what was understood of a robot file: joints, bodies, frames, warnings.
    Info(InfoArgs),
    /// Write the robot's generated crate (Cargo.toml, src/lib.rs) into a directory.
    Generate(GenerateArgs),
    /// Compare the generated code with the runtime (random states) and a reference file.
    Compare(CompareArgs),
    /// Simulate a scenario (controller, contacts, faults, noise) and write the log and ground truth.
    Simulate(SimulateArgs),
    /// Detect and isolate collisions (or actuator faults) in a log; prints JSON-lines events.
    Detect(DetectArgs),
    /// Calibrate velocity-based thresholds (Sotoudehnejad et al.) on a collision-free log.
    Calibrate(CalibrateArgs),
}

/// Arguments of `resgen calibrate`.
#[derive(Debug, Args)]
struct CalibrateArgs {
    /// The robot.
    #[command(flatten)]
    robot: RobotArgs,
    /// A collision-free log (CSV `t,q1..qn[,qd1..qdn],tau1..taun`).
    #[arg(long, value_name = "FREE.csv")]
    log: PathBuf,
    /// Where to write the thresholds (JSON), for `resgen detect --calibration`.
    #[arg(long, value_name = "THRESHOLDS.json")]
    out: PathBuf,
    /// Observer gain K_o (1/s); detection then uses the same.
    #[arg(long, value_name = "K", default_value_t = 100.0)]
    gain: Real,
    /// Velocity bin width (rad/s or m/s); 0.06 in the paper's KUKA study.
    #[arg(long, value_name = "W", default_value_t = 0.06)]
    resolution: Real,
    /// Widen each bin's bounds to the extremes of the bins within this many bins (0: the paper's rule).
    #[arg(long, value_name = "BINS", default_value_t = 2)]
    spread: usize,
    /// Added to every bound (N·m or N; 0: the paper's rule).
    #[arg(long, value_name = "T", default_value_t = 0.002)]
    margin: Real,
    /// Added to every bound as a fraction of the joint's band half-width (0: the paper's rule).
    #[arg(long, value_name = "F", default_value_t = 0.5)]
    relative_margin: Real,
    /// Do not subtract the robot file's friction model.
    #[arg(long)]
    no_friction: bool,
}

/// Arguments of `resgen simulate`.
#[derive(Debug, Args)]
struct SimulateArgs {
    /// The robot.
    #[command(flatten)]
    robot: RobotArgs,
    /// Scenario file (TOML, or JSON by extension); format in `resgen_runtime::io::scenario`.
    #[arg(long, value_name = "SCENARIO")]
    scenario: PathBuf,
    /// Output log (CSV `t,q1..qn,qd1..qdn,tau1..taun`).
    #[arg(long, value_name = "LOG.csv")]
    out: PathBuf,
    /// Also write the ground truth (CSV `t,tau_ext1..n,tau_fault1..n,contact`).
    #[arg(long, value_name = "TRUTH.csv")]
    truth: Option<PathBuf>,
    /// Leave the qd columns out of the log (positions and torques only).
    #[arg(long)]
    no_velocity: bool,
}

/// Velocity source of `resgen detect`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum VelocityArg {
    /// The log's qd columns.
    Measured,
    /// Central differences of the logged positions.
    Difference,
    /// The reduced-order velocity observer (Cristofaro & De Luca 2023), from positions and torques.
    Observer,
}

/// Timing of the logged torques (`resgen detect --torque-timing`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum TorqueTiming {
    /// The torque of a sample acts until the next one.
    Held,
    /// The torque varies linearly between samples.
    Interpolated,
}

/// Arguments of `resgen detect`.
#[derive(Debug, Args)]
struct DetectArgs {
    /// The robot.
    #[command(flatten)]
    robot: RobotArgs,
    /// The log (CSV `t,q1..qn[,qd1..qdn],tau1..taun`).
    #[arg(long, value_name = "LOG.csv")]
    log: PathBuf,
    /// Observer gain K_o (1/s) on every joint.
    #[arg(long, value_name = "K", default_value_t = 100.0)]
    gain: Real,
    /// One threshold for every joint (N·m or N). Default: derived from the log's residuals.
    #[arg(long, value_name = "T", conflicts_with = "thresholds")]
    threshold: Option<Real>,
    /// One threshold per joint, comma-separated.
    #[arg(long, value_name = "t1,..,tn", value_delimiter = ',', conflicts_with = "calibration")]
    thresholds: Option<Vec<Real>>,
    /// Velocity-based thresholds from `resgen calibrate` (their gain is used).
    #[arg(long, value_name = "THRESHOLDS.json", conflicts_with = "threshold")]
    calibration: Option<PathBuf>,
    /// Also run the energy residual with this threshold (W) and require it for a collision (the
    /// combined rule of Haddadin et al.: energy and at least one momentum component together).
    #[arg(long, value_name = "W")]
    energy: Option<Real>,
    /// Gain of the energy residual (1/s).
    #[arg(long, value_name = "K", default_value_t = 50.0)]
    energy_gain: Real,
    /// Velocity source (default: measured if the log has qd columns, else difference).
    #[arg(long, value_enum)]
    velocity: Option<VelocityArg>,
    /// Gain k₀ of the velocity observer (1/s), with `--velocity observer`.
    #[arg(long, value_name = "K0", default_value_t = 50.0)]
    velocity_gain: Real,
    /// Report actuator faults (one-to-one isolation) instead of link collisions.
    #[arg(long)]
    faults: bool,
    /// Subtract the robot file's friction model: true or false (default: whichever makes the
    /// log's residuals smaller).
    #[arg(long, value_name = "BOOL", conflicts_with = "no_friction")]
    friction: Option<bool>,
    /// Timing of the logged torques: held until the next sample (a controller's output) or
    /// interpolated between samples (default: whichever gives the log the smaller residuals).
    #[arg(long, value_enum)]
    torque_timing: Option<TorqueTiming>,
    /// Tell hard collisions from intentional contacts (low- and high-bandwidth residuals): slow,
    /// pushing contacts are reported as "contact".
    #[arg(long)]
    classify: bool,
    /// Do not subtract the robot file's friction model.
    #[arg(long)]
    no_friction: bool,
    /// Write the residual traces (CSV `t,r1..rn[,sigma],eps1..epsn`).
    #[arg(long, value_name = "OUT.csv")]
    residuals: Option<PathBuf>,
    /// Plot the residuals with their thresholds and the events (SVG).
    #[arg(long, value_name = "OUT.svg")]
    plot: Option<PathBuf>,
}

/// Options shared by every subcommand that loads a robot.
#[derive(Debug, Args)]
struct RobotArgs {
    /// Robot file: URDF (.urdf or .xml), DH/MDH table (.toml) or openSYMORO (.par).
    #[arg(value_name = "ROBOT_FILE")]
    robot: PathBuf,
    /// Lock a joint at a value (rad or m): it becomes fixed and its body merges into its parent.
    /// Repeatable; applied in order.
    #[arg(long = "lock", value_name = "NAME=VALUE", value_parser = parse_assignment)]
    locks: Vec<(String, Real)>,
    /// Value of a symbolic parameter of an openSYMORO .par file. Repeatable.
    #[arg(long = "param", value_name = "NAME=VALUE", value_parser = parse_assignment)]
    params: Vec<(String, Real)>,
}

impl RobotArgs {
    /// The locks and parameters.
    fn options(&self) -> LoadOptions {
        LoadOptions { locks: self.locks.clone(), params: self.params.clone() }
    }

    /// Loads the robot with the locks and parameters applied.
    fn load(&self) -> Result<Robot, String> {
        load(&self.robot, &self.options()).map_err(|e| e.to_string())
    }
}

/// Arguments of `resgen eval`.
#[derive(Debug, Args)]
struct EvalArgs {
    /// The robot.
    #[command(flatten)]
    robot: RobotArgs,
    /// States to evaluate: `{"samples":[{"q":[..],"qd":[..],"qdd":[..]}, ..]}`.
    #[arg(long, value_name = "FILE.json")]
    samples: PathBuf,
    /// Which implementation computes the values.
    #[arg(long, value_enum, default_value_t = Backend::Runtime)]
    backend: Backend,
}

/// Implementation that computes the values of `resgen eval`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum Backend {
    /// The numeric runtime (recursive spatial-algebra algorithms).
    Runtime,
    /// The robot's generated closed-form code, built on demand under the resgen workspace's
    /// target/resgen-eval/ (needs cargo; the first build takes about a minute).
    Generated,
}

/// Arguments of `resgen info`.
#[derive(Debug, Args)]
struct InfoArgs {
    /// The robot.
    #[command(flatten)]
    robot: RobotArgs,
    /// Also print the operation counts of the generated functions (derived in memory; nothing is written).
    #[arg(long)]
    ops: bool,
}

/// Arguments of `resgen generate`.
#[derive(Debug, Args)]
struct GenerateArgs {
    /// The robot.
    #[command(flatten)]
    robot: RobotArgs,
    /// Output directory of the crate (created if needed; files are rewritten only when they change).
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    /// Package name (default: resgen-<DIR's name with '_' as '-'>).
    #[arg(long, value_name = "PACKAGE")]
    name: Option<String>,
}

/// Arguments of `resgen compare`.
#[derive(Debug, Args)]
struct CompareArgs {
    /// The robot.
    #[command(flatten)]
    robot: RobotArgs,
    /// Also compare both backends with the samples of this reference file (format of
    /// tests/reference/README.md); its model.locked_joints are locked unless --lock is given.
    #[arg(long, value_name = "FILE.json")]
    reference: Option<PathBuf>,
    /// Number of random states (fixed seed).
    #[arg(long, value_name = "N", default_value_t = 200)]
    samples: usize,
    /// Tolerance (default: 1e-10 relative for generated vs runtime, 1e-9 absolute + relative against
    /// the reference).
    #[arg(long, value_name = "REL", value_parser = parse_tolerance)]
    tolerance: Option<Real>,
}

/// Parses `NAME=VALUE` with a finite number as value (the value of `--lock` and `--param`).
fn parse_assignment(s: &str) -> Result<(String, Real), String> {
    let Some((name, value)) = s.split_once('=') else {
        return Err(format!("expected NAME=VALUE (e.g. {s}=0), found no '=' in \"{s}\""));
    };
    let name = name.trim();
    if name.is_empty() {
        return Err(format!("expected NAME=VALUE, the name before '=' is empty in \"{s}\""));
    }
    let value = value.trim();
    let number: Real =
        value.parse().map_err(|_| format!("the value \"{value}\" of \"{name}\" is not a number (rad or m)"))?;
    if !number.is_finite() {
        return Err(format!("the value \"{value}\" of \"{name}\" is not finite"));
    }
    Ok((name.to_string(), number))
}

/// Parses a `--tolerance`: a finite number ≥ 0.
fn parse_tolerance(s: &str) -> Result<Real, String> {
    match s.trim().parse::<Real>() {
        Ok(x) if x.is_finite() && x >= 0.0 => Ok(x),
        _ => Err(format!("\"{s}\" is not a tolerance: expected a finite number >= 0, e.g. 1e-10")),
    }
}

/// Writes `text` to stdout; a closed pipe (`resgen info … | head`) is not an error.
fn print_stdout(text: &str) -> Result<(), String> {
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
        Err(e) => Err(format!("cannot write to stdout: {e}")),
    }
}

/// Runs one subcommand.
fn run(cli: Cli) -> Result<(), String> {
    match cli.command {
        Command::Eval(args) => {
            let robot = args.robot.load()?;
            for w in robot.warnings() {
                eprintln!("warning: {w}");
            }
            let json = match args.backend {
                Backend::Runtime => eval::run(&robot, &args.samples)?,
                Backend::Generated => eval_generated(&args, &robot)?,
            };
            print_stdout(&json)
        }
        Command::Info(args) => {
            let robot = args.robot.load()?;
            let mut text = info::render(&robot);
            if args.ops {
                text.push_str(&ops::section(&robot)?);
            }
            print_stdout(&text)
        }
        Command::Generate(args) => {
            let robot = args.robot.load()?;
            for w in robot.warnings() {
                eprintln!("warning: {w}");
            }
            let summary = generate::run(&robot, &args.robot.robot, &args.robot.locks, &args.out, args.name.as_deref())?;
            eprint!("{summary}");
            Ok(())
        }
        Command::Compare(mut args) => {
            let reference = args.reference.as_deref().map(compare::Reference::read).transpose()?;
            if let Some(r) = &reference
                && args.robot.locks.is_empty()
            {
                args.robot.locks = r.locks()?;
            }
            let robot = args.robot.load()?;
            for w in robot.warnings() {
                eprintln!("warning: {w}");
            }
            let options = args.robot.options();
            let outcome =
                compare::run(&robot, &args.robot.robot, &options, reference.as_ref(), args.samples, args.tolerance)?;
            print_stdout(&outcome.text)?;
            if outcome.failed.is_empty() {
                Ok(())
            } else {
                Err(format!("{} beyond the tolerance (see the table)", outcome.failed.join(" and ")))
            }
        }
        Command::Simulate(args) => run_simulate(&args),
        Command::Calibrate(args) => run_calibrate(&args),
        Command::Detect(args) => run_detect(&args),
    }
}

/// `resgen detect`.
fn run_detect(args: &DetectArgs) -> Result<(), String> {
    use resgen_runtime::detect::{Mode, Options, Thresholds, VelocitySource};
    let robot = args.robot.load()?;
    for w in robot.warnings() {
        eprintln!("warning: {w}");
    }
    let has_qd = std::fs::read_to_string(&args.log)
        .map_err(|e| format!("{}: {e}", args.log.display()))?
        .lines()
        .next()
        .is_some_and(|h| h.split(',').any(|c| c.trim().eq_ignore_ascii_case("qd1")));
    let velocity = match args.velocity {
        Some(VelocityArg::Measured) => VelocitySource::Measured,
        Some(VelocityArg::Difference) => VelocitySource::Difference,
        Some(VelocityArg::Observer) => VelocitySource::Observer(args.velocity_gain),
        None if has_qd => VelocitySource::Measured,
        None => VelocitySource::Difference,
    };
    let thresholds = match (&args.threshold, &args.thresholds, &args.calibration) {
        (Some(t), _, _) => Thresholds::Uniform(*t),
        (None, Some(v), _) => Thresholds::PerJoint(v.clone()),
        (None, None, Some(path)) => {
            Thresholds::Calibrated(Box::new(resgen_runtime::io::calibration::read(path).map_err(|e| e.to_string())?))
        }
        (None, None, None) => Thresholds::Auto,
    };
    let options = Options {
        gain: args.gain,
        velocity,
        thresholds,
        energy: args.energy.map(|e| (args.energy_gain, e)),
        friction: if args.no_friction { Some(false) } else { args.friction },
        mode: if args.faults { Mode::Fault } else { Mode::Collision },
        classify: args.classify,
        torque_hold: args.torque_timing.map(|t| t == TorqueTiming::Held),
        ..Options::default()
    };
    let (events, det) = detect::run(&robot, &args.log, &options)?;
    let eps: Vec<String> = det.thresholds.iter().map(|e| format!("{e:.4}")).collect();
    eprintln!(
        "resgen detect: {} samples, K_o = {}, thresholds [{}]{}, friction model {}",
        det.trace.t.len(),
        args.gain,
        eps.join(", "),
        match options.thresholds {
            Thresholds::Auto => " (derived from the log)",
            Thresholds::Calibrated(_) =>
                " (widest velocity-based bands of the calibration; the bands used vary with q̇)",
            _ => "",
        },
        if det.friction { "subtracted" } else { "not subtracted" },
    );
    eprintln!(
        "resgen detect: logged torques taken as {}",
        if det.torque_hold { "held between samples" } else { "interpolated between samples" }
    );
    if let Some(path) = &args.residuals {
        std::fs::write(path, detect::residuals_csv(&det)).map_err(|e| format!("{}: {e}", path.display()))?;
    }
    if let Some(path) = &args.plot {
        detect::plot(&det, &robot, path)?;
    }
    print_stdout(&events)
}

/// `resgen calibrate`.
fn run_calibrate(args: &CalibrateArgs) -> Result<(), String> {
    use resgen_runtime::observers::velocity_threshold::{CalibrationOptions, VelocityThresholds};
    let robot = args.robot.load()?;
    for w in robot.warnings() {
        eprintln!("warning: {w}");
    }
    let log = resgen_runtime::io::log::Log::read(&args.log, robot.dof()).map_err(|e| e.to_string())?;
    let mut dynamics = resgen_runtime::RuntimeDynamics::new(robot.clone());
    let data = resgen_runtime::detect::calibration_data(&robot, &mut dynamics, &log, args.gain, !args.no_friction)
        .map_err(|e| format!("{}: {e}", args.log.display()))?;
    let options = CalibrationOptions {
        resolution: args.resolution,
        spread: args.spread,
        margin: args.margin,
        relative_margin: args.relative_margin,
        ..CalibrationOptions::default()
    };
    let th = VelocityThresholds::calibrate(&data, &options).map_err(|e| e.to_string())?;
    resgen_runtime::io::calibration::write(&th, &args.out).map_err(|e| e.to_string())?;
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

/// `resgen simulate`.
fn run_simulate(args: &SimulateArgs) -> Result<(), String> {
    let description =
        resgen_runtime::parse::load_description(&args.robot.robot, &args.robot.options()).map_err(|e| e.to_string())?;
    let robot = description.build().map_err(|e| e.to_string())?;
    for w in robot.warnings() {
        eprintln!("warning: {w}");
    }
    let (log, truth) = simulate::run(&robot, &description, &args.scenario, !args.no_velocity)?;
    std::fs::write(&args.out, log).map_err(|e| format!("{}: {e}", args.out.display()))?;
    if let Some(path) = &args.truth {
        std::fs::write(path, truth).map_err(|e| format!("{}: {e}", path.display()))?;
    }
    eprintln!("resgen simulate: wrote {}", args.out.display());
    Ok(())
}

/// `resgen eval --backend generated`: checks the samples, builds the generated code on demand, runs
/// it and returns its report (checked like the runtime's).
fn eval_generated(args: &EvalArgs, robot: &Robot) -> Result<String, String> {
    let samples = eval::read_samples(robot, &args.samples)?;
    let program = ondemand::build(robot, &args.robot.robot, &args.robot.options())?;
    let json = program.run(&samples)?;
    eval::check_generated(&json, robot, samples.samples.len(), &args.samples.display().to_string())?;
    Ok(json)
}

fn main() -> ExitCode {
    match run(Cli::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(message) => {
            eprintln!("error: {message}");
            ExitCode::FAILURE
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn assignments_parse_and_fail_clearly() {
        assert_eq!(parse_assignment("q1=0.5"), Ok(("q1".to_string(), 0.5)));
        assert_eq!(parse_assignment(" q1 = -1e-3 "), Ok(("q1".to_string(), -1e-3)));
        assert!(parse_assignment("q1").is_err_and(|e| e.contains("no '='")));
        assert!(parse_assignment("=1").is_err_and(|e| e.contains("empty")));
        assert!(parse_assignment("q1=abc").is_err_and(|e| e.contains("\"abc\"") && e.contains("not a number")));
        assert!(parse_assignment("q1=inf").is_err_and(|e| e.contains("not finite")));
        assert!(parse_assignment("q1=NaN").is_err_and(|e| e.contains("not finite")));
    }

    #[test]
    fn cli_definition_is_consistent() {
        use clap::CommandFactory;
        Cli::command().debug_assert();
    }
}
