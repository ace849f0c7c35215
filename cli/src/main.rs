//! `resgen`: the command-line tool of the resgen workspace.
//!
//! * `resgen eval ROBOT_FILE --samples FILE.json` evaluates every dynamics quantity (M, C, c, g,
//!   τ, energies, frame poses and Jacobians) at the given states and prints one JSON object in the
//!   format of `tests/reference/README.md` (see [`commands::eval`]).
//!   With `--backend generated` the values come from the robot's generated code, built on demand
//!   (see [`ondemand`]).
//! * `resgen info ROBOT_FILE [--ops]` prints what was understood of a robot file: joints, bodies,
//!   frames and warnings, as aligned tables (see [`commands::info`]), and with `--ops` the operation
//!   counts of the generated functions (see [`ops`]); `--base-params` prints the base parameters
//!   instead.
//! * `resgen generate ROBOT_FILE --out DIR` writes the robot's crate (see [`commands::generate`]).
//! * `resgen compare ROBOT_FILE` checks the generated code against the runtime on random states
//!   and, with `--reference`, both against a reference file (see [`commands::compare`]).
//! * `resgen simulate ROBOT_FILE --scenario S.toml --out LOG.csv` simulates a run (see
//!   [`commands::simulate`]).
//! * `resgen detect ROBOT_FILE --log LOG.csv` detects and isolates collisions or actuator faults in
//!   a logged run and prints JSON-lines events (see [`commands::detect`]).
//! * `resgen calibrate ROBOT_FILE --log FREE.csv --out THRESHOLDS.json` calibrates velocity-based
//!   thresholds for `resgen detect --calibration` (see [`commands::calibrate`]).
//! * `resgen excite ROBOT_FILE --out TRAJ.csv` writes an optimized excitation trajectory for
//!   identification, or with `--friction-runs` the constant-velocity runs of the friction step
//!   (see [`commands::excite`]).
//! * `resgen identify ROBOT_FILE --log EXCITE.csv [--friction-log FRICTION.csv] --out MODEL.json`
//!   identifies the base parameters and friction (see [`commands::identify`]); `eval`, `detect`,
//!   `calibrate`, `simulate` and `generate` take `--params MODEL.json` to run on that model
//!   ([`robot::ParamsArgs`]).
//!
//! The work is done by `resgen-runtime` and `resgen-codegen`; this binary only parses arguments,
//! reads and checks the inputs, and formats the outputs. Each subcommand's module owns its
//! arguments and its `run`; the robot is loaded by [`robot::RobotArgs`]. Errors ([`error::Error`])
//! go to stderr as `error: <message>` with exit code 1; usage errors (unknown option, malformed
//! `--lock`, a number outside its option's range ([`values`]), a joint locked twice) exit with
//! code 2, as clap does.

mod commands;
mod error;
mod ondemand;
mod ops;
mod output;
mod robot;
mod values;

use std::process::ExitCode;

use clap::error::ErrorKind;
use clap::{CommandFactory, Parser, Subcommand};

use crate::commands::{calibrate, compare, detect, eval, excite, generate, identify, info, simulate};
use crate::error::Error;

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
    Eval(eval::EvalArgs),
    /// Print what was understood of a robot file: joints, bodies, frames, warnings.
    Info(info::InfoArgs),
    /// Write the robot's generated crate (Cargo.toml, src/lib.rs) into a directory.
    Generate(generate::GenerateArgs),
    /// Compare the generated code with the runtime (random states) and a reference file.
    Compare(compare::CompareArgs),
    /// Simulate a scenario (controller, contacts, faults, noise) and write the log and ground truth.
    Simulate(simulate::SimulateArgs),
    /// Detect and isolate collisions (or actuator faults) in a log; prints JSON-lines events.
    Detect(detect::DetectArgs),
    /// Calibrate velocity-based thresholds (Sotoudehnejad et al.) on a collision-free log.
    Calibrate(calibrate::CalibrateArgs),
    /// Write an excitation trajectory for identification (or the friction runs) and its report.
    Excite(excite::ExciteArgs),
    /// Identify the base parameters and friction from logged runs; writes MODEL.json for --params.
    Identify(identify::IdentifyArgs),
}

impl Command {
    /// The subcommand's name and robot options.
    fn robot(&self) -> (&'static str, &robot::RobotArgs) {
        match self {
            Command::Eval(args) => ("eval", &args.robot),
            Command::Info(args) => ("info", &args.robot),
            Command::Generate(args) => ("generate", &args.robot),
            Command::Compare(args) => ("compare", &args.robot),
            Command::Simulate(args) => ("simulate", &args.robot),
            Command::Detect(args) => ("detect", &args.robot),
            Command::Calibrate(args) => ("calibrate", &args.robot),
            Command::Excite(args) => ("excite", &args.robot),
            Command::Identify(args) => ("identify", &args.robot),
        }
    }
}

/// Checks what clap cannot see option by option (a joint locked twice, a parameter given twice);
/// a problem is a usage error (exit code 2) under the subcommand's usage line.
fn check_command_line(cli: &Cli) {
    let (name, robot) = cli.command.robot();
    if let Err(message) = robot.check_repeats() {
        let mut command = Cli::command();
        command.build();
        if let Some(sub) = command.find_subcommand_mut(name) {
            sub.error(ErrorKind::ArgumentConflict, message).exit();
        }
        Cli::command().error(ErrorKind::ArgumentConflict, message).exit();
    }
}

/// Runs one subcommand.
fn run(cli: Cli) -> Result<(), Error> {
    match cli.command {
        Command::Eval(args) => eval::run(&args),
        Command::Info(args) => info::run(&args),
        Command::Generate(args) => generate::run(&args),
        Command::Compare(args) => compare::run(args),
        Command::Simulate(args) => simulate::run(&args),
        Command::Detect(args) => detect::run(&args),
        Command::Calibrate(args) => calibrate::run(&args),
        Command::Excite(args) => excite::run(&args),
        Command::Identify(args) => identify::run(&args),
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    check_command_line(&cli);
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(error) => {
            eprintln!("error: {error}");
            ExitCode::FAILURE
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cli_definition_is_consistent() {
        Cli::command().debug_assert();
    }
}
