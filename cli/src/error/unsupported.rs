//! Options a command does not take for the robot or model at hand: closed-loop robots, identified
//! models where they do not apply.

use std::path::PathBuf;

/// An option the command does not take here, with why and what to do instead.
#[derive(Debug, thiserror::Error)]
pub enum Unsupported {
    /// An option that closed-loop robots do not support.
    #[error("resgen {command} {option}: {why}")]
    ClosedLoop {
        /// The subcommand.
        command: &'static str,
        /// The option.
        option: &'static str,
        /// Why, and what to do instead.
        why: &'static str,
    },
    /// An option of `resgen generate` that models trees only, for a closed-loop robot.
    #[error(
        "resgen generate {option}: {} is a closed-loop robot (cut joints), whose crate has the tree's rigid \
         dynamics and the loop-closure functions only; generate it without {option}",
        robot.display()
    )]
    ClosedLoopGenerate {
        /// The option (`--elastic`, `--elastic-model`, `--regressor`, `--params`).
        option: &'static str,
        /// The robot file.
        robot: PathBuf,
    },
    /// `--params` where the identified model does not apply.
    #[error("resgen {command} --params {}: {why}", model.display())]
    Params {
        /// The subcommand.
        command: &'static str,
        /// The model file.
        model: PathBuf,
        /// Why, and what to do instead.
        why: &'static str,
    },
}
