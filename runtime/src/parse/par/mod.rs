//! openSYMORO `.par` robot files (format of `docs/formats/par.md`).
//!
//! openSYMORO (W. Khalil, A. Vijayalingam, B. Khomutenko, I. Mukhanov, P. Lemoine, S. Briot,
//! "OpenSYMORO: an open-source software package for symbolic modelling of robots", IEEE/ASME AIM
//! 2014) describes a robot by the Khalil–Kleinfinger geometric parameters (W. Khalil, J.-F.
//! Kleinfinger, "A new geometric notation for open and closed-loop robots", IEEE ICRA 1986) and the
//! standard inertial parameters of each link, in a Mathematica-like text file.
//!
//! * Frame `j` (1-based) has the antecedent `ant(j) < j` (0 = the base) and
//!   `T(ant(j) → j) = Rot(z,γ)·Trans(z,b)·Rot(x,α)·Trans(x,d)·Rot(z,θ)·Trans(z,r)`; `sigma` 0 is a
//!   revolute joint (variable θ), 1 a prismatic one (variable `r`), 2 a fixed frame.
//! * The joint slot (θ or `r`) holds the joint variable, alone or with a constant offset (`th2`,
//!   `th2 + pi/2`, `-th3`), or a constant: then the frame is fixed at that value, as SYMORO+ reads
//!   it (a warning says to write `th2 + 0.3` for a moving joint with an offset). Every other
//!   symbol is a parameter that needs a value from the user (`--param D3=0.45`).
//! * `XX … ZZ` are the inertia tensor about the link frame origin, link axes; `MX MY MZ` the first
//!   moments `m·c`; `M` the mass. openSYMORO builds the tensor as
//!   `J = [[XX, XY, XZ], [XY, YY, YZ], [XZ, YZ, ZZ]]` (`put_inert_param` in `pysymoro/robot.py` of
//!   github.com/symoro/symoro) and uses it directly in the Newton–Euler moment `N = J·ω̇ + ω × J·ω`
//!   about the frame origin (`compute_dynamic_wrench` in `pysymoro/nealgos.py`): `XY` is the matrix
//!   entry itself (`−∫xy dm`), exactly as [`Inertia::i_o`](crate::spatial::Inertia::i_o), so no
//!   sign changes here.
//! * `G` is the gravity acceleration in frame 0 (openSYMORO's base acceleration is `VP0 − G` in
//!   frame 0, `compute_base_accel` in `pysymoro/nealgos.py`); `Z` is the 4×4 transform world →
//!   frame 0, so the world gravity is `R_Z · G`.
//! * Joints are named after their variable (`th1`, `r3`), or `j<index>` when they have none; links
//!   are `link<j>`, the root link is `base`. Joint order is frame order.
//!
//! Closed loops (`Type = 2`, `NJ > NL`): frames `NL+1..=NJ` are the cut joints, `NJ+1..=NF` their
//! closing frames; the description carries them as [`LoopSpec`](crate::model::closed_loop::LoopSpec)s
//! and builds with [`RobotBuilder::build_closed_loop`]. Floating or mobile bases and non-zero base
//! velocities or accelerations are rejected with an explanation. External wrenches (`FX FY FZ`,
//! `CX CY CZ`) are the constant wrenches the links exert on their environment, in the link's frame
//! with the moment about its origin, as openSYMORO's inverse dynamic model takes them (`Fex`,
//! `Nex`: `put_val` in `pysymoro/robot.py`, `compute_joint_wrench` in `pysymoro/nealgos.py`);
//! entries that keep a symbol without a value are taken as 0, with a warning. The symbol names
//! `QP QDP GAM` are read and ignored. In an open tree, `mu = 0` (passive) joints stay degrees of
//! freedom and are reported by a [`Warning`](crate::error::Warning).
//!
//! The file is read in steps, one module each: `lex` (tokens, comments, the robot's name),
//! `syntax` (statements and lists, values evaluated by `eval`), `read` (entries by key),
//! `table` (sizes, frames, inertia, base, and the check that symbols have values) and `lower`
//! (the [`RobotBuilder`]).

mod eval;
mod lex;
mod lower;
mod read;
mod syntax;
mod table;

use std::collections::BTreeMap;

use crate::model::RobotBuilder;
use crate::parse::common::default_name;
use crate::spatial::Real;
use crate::{ModelError, Robot};

/// Name of the root link (frame 0) of a `.par` robot.
pub const BASE_LINK: &str = "base";

/// Largest `NL` accepted (a guard against absurd sizes in corrupted files).
pub const MAX_LINKS: usize = 1000;

/// Parses an openSYMORO `.par` file into a description; `params` give values to symbolic
/// parameters (`--param NAME=VALUE`; the last value of a name wins).
///
/// # Errors
/// [`ModelError::Syntax`] for malformed text (unbalanced braces, unterminated comments, malformed
/// numbers), with line and column; [`ModelError::Invalid`] naming the key and 1-based index for a
/// symbol without a value, wrong list lengths, unsupported structures (closed loops, floating or
/// mobile bases, moving base) and invalid numbers; and, when built, the errors of
/// [`RobotBuilder::build`]. A leading byte-order mark is skipped.
pub fn description_from_str(text: &str, file: &str, params: &[(String, Real)]) -> Result<RobotBuilder, ModelError> {
    let text = crate::input::strip_bom(text);
    let params = param_values(file, params)?;
    let lexed = lex::lex(text, file)?;
    let statements = syntax::statements(text, file, &lexed.tokens, &params)?;
    let mut reader = read::Reader::new(file, statements)?;
    let table = table::read(&mut reader)?;
    let name = lexed.robot_name.unwrap_or_else(|| default_name(file));
    lower::lower(&mut reader, &table, name, &params)
}

/// The `--param` values by name (the last value of a name wins), each checked to be finite.
fn param_values(file: &str, params: &[(String, Real)]) -> Result<BTreeMap<String, Real>, ModelError> {
    let mut values = BTreeMap::new();
    for (name, value) in params {
        if !value.is_finite() {
            return Err(ModelError::invalid(
                file,
                format!("--param {name}={value}"),
                "the value is not finite",
                "give a finite number",
            ));
        }
        values.insert(name.clone(), *value);
    }
    Ok(values)
}

/// Parses and builds an openSYMORO `.par` robot.
///
/// # Errors
/// As [`description_from_str`] and [`RobotBuilder::build`].
pub fn from_str(text: &str, file: &str, params: &[(String, Real)]) -> Result<Robot, ModelError> {
    description_from_str(text, file, params)?.build()
}

/// Parses and builds a closed-loop openSYMORO `.par` robot (`Type = 2`).
///
/// # Errors
/// As [`description_from_str`] and [`RobotBuilder::build_closed_loop`].
pub fn from_str_closed_loop(
    text: &str,
    file: &str,
    params: &[(String, Real)],
) -> Result<crate::model::closed_loop::ClosedLoopRobot, ModelError> {
    description_from_str(text, file, params)?.build_closed_loop()
}
