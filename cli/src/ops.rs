//! Operation counts of the generated functions, as a table (`resgen info --ops`, `resgen generate`).
//!
//! The counts are those of the emitted straight-line code, as the code generator's scheduler sees
//! them (`resgen_codegen::passes::count`) and as [`resgen_codegen::GeneratedCrate::ops`] carries
//! them: additions and subtractions, multiplications, divisions, sines and cosines. The dynamics
//! functions get one row each; the per-frame and per-body kinematics functions (their names carry
//! the frame or body in brackets, `frame_pose[tool0]`) one summary row per kind.

use std::fmt::Write;

use resgen_codegen::passes::count::OpCount;
use resgen_codegen::{CrateOptions, OpTable};
use resgen_runtime::Robot;
use resgen_runtime::model::elastic::{ElasticModel, ElasticRobot};

use crate::error::Error;
use crate::output::{Align, table};

/// The dynamics functions of a generated crate, in the order of the table.
pub const MAIN_FUNCTIONS: [&str; 10] = [
    "mass_matrix",
    "coriolis_matrix",
    "coriolis_vector",
    "coriolis_transpose_qd",
    "gravity",
    "beta",
    "inverse_dynamics",
    "kinetic_energy",
    "potential_energy",
    "residual_terms",
];

/// Generates `robot`'s crate in memory (nothing is written) and returns its op counts; with
/// `elastic`, the crate of the elastic-joint robot (rigid functions of the link robot, then the
/// `elastic_*` functions of the model).
///
/// # Errors
/// When the emitted code does not parse (a bug in the code generator; the message names the robot).
pub fn derive_ops(robot: &Robot, elastic: Option<(&ElasticRobot, ElasticModel)>) -> Result<OpTable, Error> {
    // The counts do not depend on the header label, the runtime path or the package name.
    let options =
        CrateOptions { source_label: String::new(), runtime_path: String::new(), package: None, standalone: false };
    let krate = match elastic {
        Some((e, model)) => resgen_codegen::generate_elastic(e, model, &options)?,
        None => resgen_codegen::generate(robot, &options)?,
    };
    Ok(krate.ops)
}

/// Renders the op-count table: one row per dynamics function, then one summary row per kind of
/// kinematics function (`frame_pose[..] ×3`), then their sum.
pub fn render(ops: &OpTable) -> String {
    let mut rows = vec![["function", "add", "mul", "div", "sin/cos", "total"].map(String::from).to_vec()];
    let row = |name: String, c: &OpCount| {
        let mut r = vec![name];
        r.extend([c.additions, c.multiplications, c.divisions, c.trig, c.total()].iter().map(ToString::to_string));
        r
    };
    for name in MAIN_FUNCTIONS {
        if let Some((_, c)) = ops.iter().find(|(n, _)| n == name) {
            rows.push(row(name.to_string(), c));
        }
    }
    // Other unbracketed functions (none today), so a new function is never silently dropped.
    for (name, c) in ops.iter().filter(|(n, _)| !n.contains('[') && !MAIN_FUNCTIONS.contains(&n.as_str())) {
        rows.push(row(name.clone(), c));
    }
    let mut kinds: Vec<(String, usize, OpCount)> = Vec::new();
    for (name, c) in ops.iter().filter(|(n, _)| n.contains('[')) {
        let kind = name.split('[').next().unwrap_or(name);
        match kinds.iter_mut().find(|(k, _, _)| k == kind) {
            Some((_, count, sum)) => {
                *count += 1;
                *sum = *sum + *c;
            }
            None => kinds.push((kind.to_string(), 1, *c)),
        }
    }
    let mut all = OpCount::default();
    let mut functions = 0;
    for (kind, count, sum) in &kinds {
        rows.push(row(format!("{kind}[..] ×{count}"), sum));
        all = all + *sum;
        functions += count;
    }
    if kinds.len() > 1 {
        rows.push(row(format!("kinematics, all {functions}"), &all));
    }
    let mut out = String::new();
    let align = [Align::Left, Align::Right, Align::Right, Align::Right, Align::Right, Align::Right];
    table(&mut out, Some(1), &align, &rows);
    out
}

/// `resgen info --ops`: the op-count section appended to the info text (with the elastic-joint
/// functions when `elastic` is given).
///
/// # Errors
/// As [`derive_ops`].
pub fn section(robot: &Robot, elastic: Option<(&ElasticRobot, ElasticModel)>) -> Result<String, Error> {
    let ops = derive_ops(robot, elastic)?;
    let mut out = String::new();
    let _ = writeln!(
        out,
        "\noperations of the generated functions (kinematics rows: the per-frame and per-body functions summed)"
    );
    out.push_str(&render(&ops));
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn c(a: usize, m: usize, t: usize) -> OpCount {
        OpCount { additions: a, multiplications: m, divisions: 0, trig: t }
    }

    #[test]
    fn table_has_main_rows_and_kinematics_summaries() {
        let ops: OpTable = vec![
            ("mass_matrix".into(), c(10, 20, 2)),
            ("gravity".into(), c(1, 2, 2)),
            ("frame_pose[a]".into(), c(1, 1, 0)),
            ("frame_pose[b]".into(), c(2, 2, 0)),
            ("body_pose[a]".into(), c(3, 3, 0)),
        ];
        let text = render(&ops);
        let lines: Vec<Vec<&str>> = text.lines().map(|l| l.split_whitespace().collect()).collect();
        assert_eq!(lines[0], ["function", "add", "mul", "div", "sin/cos", "total"]);
        assert_eq!(lines[2], ["mass_matrix", "10", "20", "0", "2", "32"]);
        assert_eq!(lines[3], ["gravity", "1", "2", "0", "2", "5"]);
        assert_eq!(lines[4], ["frame_pose[..]", "×2", "3", "3", "0", "0", "6"]);
        assert_eq!(lines[5], ["body_pose[..]", "×1", "3", "3", "0", "0", "6"]);
        assert_eq!(lines[6], ["kinematics,", "all", "3", "6", "6", "0", "0", "12"]);
    }
}
