//! The robot of every subcommand: [`RobotArgs`] (the robot file with its `--lock`s and `--param`s)
//! and loading it, with the model's warnings printed to stderr once; [`ParamsArgs`] (`--params
//! MODEL.json`), the identified model that replaces the robot's dynamic parameters.

use std::path::{Path, PathBuf};

use clap::{Args, ValueEnum};
use resgen_runtime::Robot;
use resgen_runtime::model::RobotBuilder;
use resgen_runtime::model::elastic::{ElasticModel, ElasticRobot};
use resgen_runtime::parse::{LoadOptions, load, load_description};
use resgen_runtime::spatial::Real;

use crate::error::Error;

/// Options shared by every subcommand that loads a robot.
#[derive(Debug, Args)]
pub struct RobotArgs {
    /// Robot file: URDF (.urdf or .xml), DH/MDH table (.toml) or openSYMORO (.par).
    #[arg(value_name = "ROBOT_FILE")]
    pub robot: PathBuf,
    /// Lock a joint at a value (rad or m): it becomes fixed and its body merges into its parent.
    /// Repeatable; applied in order.
    #[arg(long = "lock", value_name = "NAME=VALUE", value_parser = parse_assignment)]
    pub locks: Vec<(String, Real)>,
    /// Value of a symbolic parameter of an openSYMORO .par file (a length, a mass of the
    /// description). Repeatable. (Identified dynamic parameters are --params MODEL.json, on the
    /// commands that take it.)
    #[arg(long = "param", value_name = "NAME=VALUE", value_parser = parse_assignment)]
    pub params: Vec<(String, Real)>,
    /// A file of symbolic parameter values for a .par file: one `NAME = VALUE` line each (`#`
    /// comments allowed), as many as the file needs; --param adds to it (a name in both is an
    /// error).
    #[arg(long = "param-file", value_name = "FILE")]
    pub param_file: Option<PathBuf>,
    /// Closed-loop robots: the starting value of a passive or cut joint for solving the loops (rad
    /// or m), which picks the mechanism's assembly (e.g. a parallelogram rather than its crossed
    /// twin); repeatable; the others start at 0.
    #[arg(long = "assembly", value_name = "NAME=VALUE", value_parser = parse_assignment)]
    pub assembly: Vec<(String, Real)>,
}

impl RobotArgs {
    /// Checks that no joint is locked twice and no parameter given twice (the second value would
    /// silently win or fail late).
    ///
    /// # Errors
    /// The message for clap's usage error, naming the option, the name and both values.
    pub fn check_repeats(&self) -> Result<(), String> {
        for (option, what, list) in [
            ("--lock", "lock each joint once", &self.locks),
            ("--param", "give each parameter once", &self.params),
            ("--assembly", "give each joint's starting value once", &self.assembly),
        ] {
            for (k, (name, value)) in list.iter().enumerate() {
                if let Some((_, first)) = list[..k].iter().find(|(n, _)| n == name) {
                    return Err(format!(
                        "{option} {name} is given twice ({name}={first}, then {name}={value}); {what}"
                    ));
                }
            }
        }
        Ok(())
    }

    /// The locks and parameters (those of `--param-file` first, then `--param`).
    ///
    /// # Errors
    /// When the parameter file cannot be read or parsed, or names a parameter a `--param` gives too.
    pub fn options(&self) -> Result<LoadOptions, Error> {
        let mut params = match &self.param_file {
            Some(path) => resgen_runtime::parse::read_param_file(path)?,
            None => Vec::new(),
        };
        for (name, value) in &self.params {
            if let Some((_, first)) = params.iter().find(|(n, _)| n == name) {
                let file = self.param_file.as_deref().map(|p| p.display().to_string()).unwrap_or_default();
                return Err(resgen_runtime::ModelError::invalid(
                    file,
                    format!("--param {name}"),
                    format!("{name} is given by the parameter file ({first}) and by --param ({value})"),
                    "give each parameter once: drop the --param or the file's line",
                )
                .into());
            }
            params.push((name.clone(), *value));
        }
        Ok(LoadOptions { locks: self.locks.clone(), params })
    }

    /// Loads the robot with the locks and parameters applied and prints its warnings to stderr
    /// (`warning: <w>`, one a line).
    ///
    /// # Errors
    /// When the file cannot be read, parsed or built, or a lock or parameter does not apply.
    pub fn load(&self) -> Result<Robot, Error> {
        self.refuse_assembly()?;
        let robot = self.load_quiet()?;
        print_warnings(&robot);
        Ok(robot)
    }

    /// Loads the robot as [`RobotArgs::load`] does, for a subcommand (`command`) that models the
    /// joints as rigid: a robot file that gives elastic joints (a DH table's `stiffness` rows) gets
    /// a warning saying they are not used.
    ///
    /// # Errors
    /// As [`RobotArgs::load`].
    pub fn load_rigid(&self, command: &str) -> Result<Robot, Error> {
        let robot = self.load()?;
        if !robot.elastic_params().is_empty() {
            eprintln!(
                "warning: {} gives elastic joints; `resgen {command}` models them as rigid (no springs, no rotors)",
                self.robot.display()
            );
        }
        Ok(robot)
    }

    /// `--assembly` on a robot without loops is an error (nothing would use it).
    ///
    /// # Errors
    /// [`resgen_runtime::ModelError::Invalid`] naming the first `--assembly`.
    fn refuse_assembly(&self) -> Result<(), Error> {
        match self.assembly.first() {
            Some((name, value)) => Err(resgen_runtime::ModelError::invalid(
                self.robot.display().to_string(),
                format!("--assembly {name}={value}"),
                "the robot has no closed loop, so no passive joint to solve",
                "drop --assembly (it applies to closed-loop robots)",
            )
            .into()),
            None => Ok(()),
        }
    }

    /// Whether the robot file describes a closed-loop robot (cut joints, openSYMORO `Type = 2`).
    ///
    /// # Errors
    /// When the file cannot be read or parsed.
    pub fn is_closed_loop(&self) -> Result<bool, Error> {
        Ok(resgen_runtime::parse::is_closed_loop(&self.robot, &self.options()?)?)
    }

    /// Loads a closed-loop robot (its tree's warnings printed to stderr as by [`RobotArgs::load`]).
    ///
    /// # Errors
    /// When the file cannot be read, parsed or built, or has no loop.
    pub fn load_closed_loop(&self) -> Result<resgen_runtime::model::closed_loop::ClosedLoopRobot, Error> {
        let robot =
            resgen_runtime::parse::load_closed_loop(&self.robot, &self.options()?)?.with_assembly(&self.assembly)?;
        print_warnings(robot.tree());
        Ok(robot)
    }

    /// Loads the robot as [`RobotArgs::load`] does, without printing its warnings (for `resgen
    /// info`, which lists them).
    ///
    /// # Errors
    /// As [`RobotArgs::load`].
    pub fn load_quiet(&self) -> Result<Robot, Error> {
        self.refuse_assembly()?;
        Ok(load(&self.robot, &self.options()?)?)
    }

    /// The robot's description (which `resgen simulate` perturbs into the controller's model) and
    /// the robot built from it, whose warnings are printed to stderr as by [`RobotArgs::load`].
    ///
    /// # Errors
    /// As [`RobotArgs::load`].
    pub fn load_with_description(&self) -> Result<(RobotBuilder, Robot), Error> {
        self.refuse_assembly()?;
        let description = load_description(&self.robot, &self.options()?)?;
        let robot = description.build()?;
        print_warnings(&robot);
        Ok((description, robot))
    }
}

/// `--params MODEL.json`: the dynamic model identified by `resgen identify`, shared by the
/// subcommands that compute dynamics.
#[derive(Debug, Args)]
pub struct ParamsArgs {
    /// Use the dynamic model identified by `resgen identify` (MODEL.json): its base parameters and
    /// friction replace the robot file's masses, inertias and friction (the kinematics stay the
    /// robot file's, which must be the robot the model was identified on). Not --param, which sets
    /// a symbolic parameter of a .par file.
    #[arg(id = "model", long = "params", value_name = "MODEL.json")]
    pub model: Option<PathBuf>,
}

impl ParamsArgs {
    /// The model file, if given.
    pub fn path(&self) -> Option<&Path> {
        self.model.as_deref()
    }

    /// `robot` with the identified model of `--params` when given
    /// ([`ModelFile::apply`](resgen_runtime::io::identified_model::ModelFile::apply)), else `robot`
    /// itself. The model's warnings (a negative friction estimate used as 0) go to stderr.
    ///
    /// # Errors
    /// When the model file cannot be read or parsed, or belongs to another robot.
    pub fn apply(&self, robot: Robot) -> Result<Robot, Error> {
        let Some(path) = &self.model else { return Ok(robot) };
        let model = resgen_runtime::io::identified_model::ModelFile::read(path)?;
        let applied = model.apply(&robot, &path.display().to_string())?;
        for w in &applied.warnings {
            eprintln!("warning: {}: {w}", path.display());
        }
        Ok(applied.robot)
    }

    /// Refuses `--params` for what it does not model (`why` says what and what to do instead).
    ///
    /// # Errors
    /// [`Unsupported::Params`](crate::error::Unsupported::Params) when `--params` is given.
    pub fn refuse(&self, command: &'static str, why: &'static str) -> Result<(), Error> {
        match &self.model {
            Some(path) => {
                Err(Error::Unsupported(crate::error::Unsupported::Params { command, model: path.clone(), why }))
            }
            None => Ok(()),
        }
    }
}

/// The elastic-joint options of the subcommands that model elastic joints.
#[derive(Debug, Args)]
pub struct ElasticArgs {
    /// Elastic-joint sidecar file: one [joint.NAME] table per moving joint with its stiffness,
    /// damping, gear ratio and rotor (docs/formats/elastic.md). The joints become elastic, each
    /// driven through its spring by a rotor on the parent link. (A DH table gives these fields in
    /// its rows instead.)
    #[arg(long, value_name = "FILE.toml")]
    pub elastic: Option<PathBuf>,
    /// The elastic-joint model: `complete` (Tomei: the rotors' coupling with the links, N(q); the
    /// default) or `spong` (N = 0).
    #[arg(long, value_enum, value_name = "MODEL")]
    pub elastic_model: Option<ElasticModelArg>,
}

/// The values of `--elastic-model`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum ElasticModelArg {
    /// Links and rotors coupled through N(q) (seed 000, "A more complete dynamic model").
    Complete,
    /// Spong's reduced model, N = 0 (seed 000, "Robots with elastic joints").
    Spong,
}

impl ElasticArgs {
    /// The model chosen (complete by default).
    pub fn model(&self) -> ElasticModel {
        match self.elastic_model {
            Some(ElasticModelArg::Complete) | None => ElasticModel::Complete,
            Some(ElasticModelArg::Spong) => ElasticModel::Spong,
        }
    }

    /// The elastic robot on `robot`: from `--elastic` when given, else from the elastic fields of
    /// the robot file (a DH table's `stiffness`), else `None`. Its warnings go to stderr.
    ///
    /// # Errors
    /// When the sidecar file cannot be read or does not fit the robot (the message names the file,
    /// the table and the field), when both the sidecar and the robot file give elastic parameters,
    /// and when `--elastic-model` is given for a rigid robot.
    pub fn load(&self, robot: &Robot, robot_file: &Path) -> Result<Option<ElasticRobot>, Error> {
        let elastic = match &self.elastic {
            Some(path) if !robot.elastic_params().is_empty() => {
                return Err(Error::ElasticTwice { robot: robot_file.to_path_buf(), sidecar: path.clone() });
            }
            Some(path) => Some(resgen_runtime::parse::elastic::load(path, robot.clone())?),
            None => ElasticRobot::from_robot(robot)?,
        };
        match &elastic {
            Some(e) => {
                for w in e.warnings() {
                    eprintln!("warning: {w}");
                }
            }
            None if self.elastic_model.is_some() => {
                return Err(Error::ElasticModelOfRigid { robot: robot_file.to_path_buf() });
            }
            None => {}
        }
        Ok(elastic)
    }
}

/// Prints the model's warnings to stderr, one a line.
fn print_warnings(robot: &Robot) {
    for w in robot.warnings() {
        eprintln!("warning: {w}");
    }
}

/// Parses `NAME=VALUE` with a finite number as value (the value of `--lock` and `--param`); the
/// error is clap's usage error (exit code 2).
pub fn parse_assignment(s: &str) -> Result<(String, Real), String> {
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
}
