//! `resgen compare`: the generated code (built on demand, [`crate::ondemand`]) against the numeric
//! runtime on random states and, optionally, both against a reference file's samples.
//!
//! Both sides are `resgen eval` reports, compared quantity by quantity (M, C, c, g, tau, energies,
//! fk and jacobian of every frame). For each quantity the table gives the largest absolute error of
//! an entry and the largest relative error, taken normwise per sample (and per frame):
//! `max|a − b| / max|b|` over the entries of the quantity (0 when both are exactly equal). Criteria:
//! generated vs runtime passes when every relative error is at most the tolerance (default 1e-10);
//! against a reference file every entry must satisfy `|a − b| ≤ tol + tol·|b|` (default 1e-9), as in
//! the reference tests.

use std::path::{Path, PathBuf};

use clap::Args;
use resgen_runtime::eval::{Report, Samples, State, report};
use resgen_runtime::parse::LoadOptions;
use resgen_runtime::rng::SplitMix64;
use resgen_runtime::sample_models::random_state;
use resgen_runtime::spatial::Real;
use resgen_runtime::{Robot, input};
use serde_json::Value;

use crate::error::{Error, Mismatch};
use crate::output::{Align, print_stdout, table};
use crate::robot::RobotArgs;

/// Arguments of `resgen compare`.
#[derive(Debug, Args)]
pub struct CompareArgs {
    /// The robot.
    #[command(flatten)]
    pub robot: RobotArgs,
    /// Also compare both backends with the samples of this reference file (format of
    /// tests/reference/README.md); its model.locked_joints are locked unless --lock is given.
    #[arg(long, value_name = "FILE.json")]
    pub reference: Option<PathBuf>,
    /// Number of random states (fixed seed; at most 1000000).
    #[arg(long, value_name = "N", default_value_t = 200, value_parser = crate::values::samples)]
    pub samples: usize,
    /// Tolerance (default: 1e-10 relative for generated vs runtime, 1e-9 absolute + relative against
    /// the reference).
    #[arg(long, value_name = "REL", value_parser = parse_tolerance)]
    pub tolerance: Option<Real>,
}

/// Parses a `--tolerance`: a finite number ≥ 0 (the error is clap's usage error, exit code 2).
fn parse_tolerance(s: &str) -> Result<Real, String> {
    match s.trim().parse::<Real>() {
        Ok(x) if x.is_finite() && x >= 0.0 => Ok(x),
        _ => Err(format!("\"{s}\" is not a tolerance: expected a finite number >= 0, e.g. 1e-10")),
    }
}

/// `resgen compare`: reads the reference (whose locked joints apply unless `--lock` is given),
/// loads the robot (warnings on stderr), prints the comparison tables on stdout.
///
/// # Errors
/// As [`Reference::read`] and [`compare_backends`], and [`Error::Tolerance`] when a comparison
/// fails (after the tables are printed).
pub fn run(mut args: CompareArgs) -> Result<(), Error> {
    let reference = args.reference.as_deref().map(Reference::read).transpose()?;
    if let Some(r) = &reference
        && args.robot.locks.is_empty()
    {
        args.robot.locks = r.locks()?;
    }
    let robot = args.robot.load_rigid("compare")?;
    let options = args.robot.options()?;
    let outcome =
        compare_backends(&robot, &args.robot.robot, &options, reference.as_ref(), args.samples, args.tolerance)?;
    print_stdout(&outcome.text)?;
    if outcome.failed.is_empty() { Ok(()) } else { Err(Error::Tolerance { failed: outcome.failed }) }
}

/// Seed of the random states.
pub const SEED: u64 = 0x5EED_2024;

/// Default tolerance of generated vs runtime (relative).
pub const DEFAULT_REL: Real = 1e-10;

/// Default tolerance against a reference file (absolute + relative).
pub const DEFAULT_REFERENCE: Real = 1e-9;

/// Scalar and per-frame quantities of a report, in table order.
const QUANTITIES: [&str; 9] = ["M", "C", "c", "g", "tau", "kinetic_energy", "potential_energy", "fk", "jacobian"];

/// A reference file (`tests/reference/*.json` format).
#[derive(Debug)]
pub struct Reference {
    /// The file, for messages.
    pub file: String,
    /// Its contents.
    pub value: Value,
}

impl Reference {
    /// Reads a reference file.
    ///
    /// # Errors
    /// When it cannot be read (also when it is not a regular file or is over the size limit of
    /// [`resgen_runtime::input`]) or is not JSON with a `samples` array (a leading byte-order mark
    /// is skipped).
    pub fn read(path: &Path) -> Result<Reference, Error> {
        let file = path.display().to_string();
        let text = input::read_text(path, input::Kind::Reference).map_err(|source| Error::Read {
            path: path.to_path_buf(),
            what: "reference file",
            source,
        })?;
        let value: Value = serde_json::from_str(input::strip_bom(&text)).map_err(|source| Error::Json {
            path: path.to_path_buf(),
            what: "reference file",
            source,
        })?;
        if !value["samples"].is_array() {
            return Err(Error::NotReference { file });
        }
        Ok(Reference { file, value })
    }

    /// The locked joints of the reference model (`model.locked_joints`), in the file's order.
    ///
    /// # Errors
    /// When a value is not a number.
    pub fn locks(&self) -> Result<Vec<(String, Real)>, Error> {
        let mut out = Vec::new();
        for (name, v) in self.value["model"]["locked_joints"].as_object().into_iter().flatten() {
            let x = v.as_f64().ok_or_else(|| Error::ReferenceLock { file: self.file.clone(), joint: name.clone() })?;
            out.push((name.clone(), x));
        }
        Ok(out)
    }

    /// The states of the reference samples, checked against `robot`'s joints.
    fn states(&self, robot: &Robot) -> Result<Vec<State>, Error> {
        let names: Vec<String> = robot.joints().iter().map(|j| j.name.clone()).collect();
        if let Some(want) = self.value["joint_names"].as_array() {
            let want: Vec<String> = want.iter().filter_map(Value::as_str).map(String::from).collect();
            if want != names {
                return Err(Error::ReferenceJoints { file: self.file.clone(), reference: want, robot: names });
            }
        }
        let samples: Samples = serde_json::from_value(self.value.clone())
            .map_err(|source| Error::ReferenceSamples { file: self.file.clone(), source })?;
        Ok(samples.samples)
    }

    /// The frames the reference gives `fk` and `jacobian` for.
    fn frames(&self) -> Vec<String> {
        self.value["frames"].as_array().into_iter().flatten().filter_map(|f| f.as_str().map(String::from)).collect()
    }
}

/// How a comparison passes.
#[derive(Clone, Copy, Debug)]
enum Criterion {
    /// Normwise relative error at most `tol`.
    Relative(Real),
    /// Every entry within `tol + tol·|want|`.
    AbsRel(Real),
}

/// Errors of one quantity, accumulated over samples.
#[derive(Clone, Copy, Debug, Default)]
struct Stat {
    abs: Real,
    rel: Real,
    fail: bool,
}

/// Numbers of `v` (nested arrays flattened); `None` for anything else.
fn numbers(v: &Value, out: &mut Vec<Real>) -> Option<()> {
    match v {
        Value::Number(n) => out.push(n.as_f64()?),
        Value::Array(a) => {
            for x in a {
                numbers(x, out)?;
            }
        }
        _ => return None,
    }
    Some(())
}

impl Stat {
    /// Adds the comparison of `got` with `want` (`what` names it for shape errors).
    fn add(&mut self, got: &Value, want: &Value, criterion: Criterion, what: &str) -> Result<(), Mismatch> {
        let (mut a, mut b) = (Vec::new(), Vec::new());
        if numbers(got, &mut a).is_none() || numbers(want, &mut b).is_none() || a.len() != b.len() {
            return Err(Mismatch::Shape { what: what.to_string(), got: got.clone(), want: want.clone() });
        }
        let scale = b.iter().fold(0.0, |m: Real, x| m.max(x.abs()));
        let mut abs: Real = 0.0;
        for (x, y) in a.iter().zip(&b) {
            let e = (x - y).abs();
            abs = abs.max(e);
            if let Criterion::AbsRel(tol) = criterion
                && (e.is_nan() || e > tol + tol * y.abs())
            {
                self.fail = true;
            }
        }
        let rel = if abs == 0.0 { 0.0 } else { abs / scale };
        if let Criterion::Relative(tol) = criterion
            && (rel.is_nan() || rel > tol)
        {
            self.fail = true;
        }
        self.abs = self.abs.max(abs);
        self.rel = if rel.is_nan() || self.rel.is_nan() { Real::NAN } else { self.rel.max(rel) };
        Ok(())
    }
}

/// Compares the samples of two reports (as JSON values) on `frames`; returns one row per quantity.
fn compare(got: &[Value], want: &[Value], frames: &[String], criterion: Criterion) -> Result<Vec<Stat>, Mismatch> {
    let mut stats = vec![Stat::default(); QUANTITIES.len()];
    for (k, (g, w)) in got.iter().zip(want).enumerate() {
        for (stat, q) in stats.iter_mut().zip(QUANTITIES) {
            if q == "fk" || q == "jacobian" {
                for f in frames {
                    if w[q].get(f).is_none() || g[q].get(f).is_none() {
                        return Err(Mismatch::MissingFrame { sample: k, quantity: q, frame: f.clone() });
                    }
                    stat.add(&g[q][f], &w[q][f], criterion, &format!("samples[{k}].{q}[\"{f}\"]"))?;
                }
            } else {
                stat.add(&g[q], &w[q], criterion, &format!("samples[{k}].{q}"))?;
            }
        }
    }
    Ok(stats)
}

/// An error for the table: `0` or 2 significant digits.
fn err(x: Real) -> String {
    if x == 0.0 { "0".to_string() } else { format!("{x:.1e}") }
}

/// A tolerance for a title: `1e-10`, `0`.
fn tol_text(x: Real) -> String {
    if x == 0.0 { "0".to_string() } else { format!("{x:e}") }
}

/// Renders one comparison as a titled table; returns whether it passed.
fn render(out: &mut String, title: &str, stats: &[Stat]) -> bool {
    out.push_str(title);
    out.push('\n');
    let mut rows = vec![["quantity", "max abs error", "max rel error", "status"].map(String::from).to_vec()];
    for (q, s) in QUANTITIES.iter().zip(stats) {
        rows.push(vec![q.to_string(), err(s.abs), err(s.rel), if s.fail { "FAIL" } else { "ok" }.to_string()]);
    }
    table(out, Some(1), &[Align::Left, Align::Right, Align::Right, Align::Left], &rows);
    !stats.iter().any(|s| s.fail)
}

/// The samples of a report as JSON values.
fn sample_values(r: &Report) -> Result<Vec<Value>, Error> {
    let serialize = |source| Error::Serialize { what: "serialize a sample", source };
    r.samples.iter().map(|s| serde_json::to_value(s).map_err(serialize)).collect()
}

/// What `resgen compare` found.
#[derive(Debug)]
pub struct Outcome {
    /// The tables, for stdout.
    pub text: String,
    /// Titles of the comparisons that failed.
    pub failed: Vec<String>,
}

/// Runs the comparison: `samples` random states (seed [`SEED`]) plus the reference's states, each
/// evaluated by the generated code and by the runtime.
///
/// # Errors
/// When the generated code cannot be built or run, the reference does not describe this robot, or
/// nothing would be compared.
pub fn compare_backends(
    robot: &Robot,
    robot_file: &Path,
    options: &LoadOptions,
    reference: Option<&Reference>,
    samples: usize,
    tolerance: Option<Real>,
) -> Result<Outcome, Error> {
    if samples == 0 && reference.is_none() {
        return Err(Error::NothingToCompare);
    }
    let mut rng = SplitMix64::new(SEED);
    let mut states: Vec<State> = (0..samples)
        .map(|_| {
            let (q, qd, qdd) = random_state(robot, &mut rng);
            State { q, qd, qdd }
        })
        .collect();
    let reference_states = match reference {
        Some(r) => r.states(robot)?,
        None => Vec::new(),
    };
    let n_ref = reference_states.len();
    states.extend(reference_states);
    let all = Samples { samples: states };
    crate::commands::eval::check(robot, &all).map_err(|source| match reference {
        Some(r) => Error::ReferenceStates { file: r.file.clone(), random: samples, source },
        None => Error::RandomStates(source),
    })?;

    let runtime = report(robot, &all).map_err(Error::Runtime)?;
    let program = crate::ondemand::build(robot, robot_file, options, None, None)?;
    let json = program.run(&all)?;
    crate::commands::eval::check_generated(&json, robot, all.samples.len(), "compare")?;
    let generated: Report = serde_json::from_str(&json).map_err(Error::GeneratedReport)?;
    if generated.frames != runtime.frames {
        return Err(Error::GeneratedFrames { generated: generated.frames, runtime: runtime.frames });
    }
    let (gen_v, run_v) = (sample_values(&generated)?, sample_values(&runtime)?);

    let mut text = String::new();
    let mut failed = Vec::new();
    let tol = tolerance.unwrap_or(DEFAULT_REL);
    if samples > 0 {
        let stats = compare(&gen_v[..samples], &run_v[..samples], &runtime.frames, Criterion::Relative(tol))
            .map_err(Error::Mismatch)?;
        let title = format!(
            "generated vs runtime: {samples} random states (seed {SEED:#x}), {} frames; pass: relative error \
             max|Δ|/max|runtime| ≤ {}",
            runtime.frames.len(),
            tol_text(tol)
        );
        if !render(&mut text, &title, &stats) {
            failed.push("generated vs runtime".to_string());
        }
    }
    if let Some(r) = reference {
        let tol = tolerance.unwrap_or(DEFAULT_REFERENCE);
        let want: Vec<Value> = r.value["samples"].as_array().cloned().unwrap_or_default();
        let frames = r.frames();
        for f in &frames {
            if !runtime.frames.contains(f) {
                return Err(Error::ReferenceFrame { file: r.file.clone(), frame: f.clone() });
            }
        }
        for (name, values) in [("generated", &gen_v), ("runtime", &run_v)] {
            let stats = compare(&values[samples..], &want, &frames, Criterion::AbsRel(tol))
                .map_err(|source| Error::ReferenceMismatch { file: r.file.clone(), source })?;
            let title = format!(
                "\n{name} vs reference {}: {n_ref} samples, {} frames; pass: |Δ| ≤ {t} + {t}·|reference| per entry",
                r.file,
                frames.len(),
                t = tol_text(tol)
            );
            if !render(&mut text, &title, &stats) {
                failed.push(format!("{name} vs reference"));
            }
        }
    }
    text.push_str(&format!(
        "\ngenerated code: {} (generated in {:.2} s, cargo build {:.1} s)\n",
        program.dir.display(),
        program.generate_seconds,
        program.build_seconds
    ));
    Ok(Outcome { text, failed })
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn relative_error_is_normwise_and_zero_for_exact_matches() {
        let mut s = Stat::default();
        s.add(&json!([[1.0, 0.0], [0.0, 2.0]]), &json!([[1.0, 1e-20], [0.0, 2.0]]), Criterion::Relative(1e-10), "M")
            .expect("same shape");
        assert_eq!(s.abs, 1e-20);
        assert_eq!(s.rel, 0.5e-20);
        assert!(!s.fail);
        s.add(&json!([0.0, 0.0]), &json!([0.0, 0.0]), Criterion::Relative(0.0), "g").expect("same shape");
        assert!(!s.fail, "exactly equal passes even with tolerance 0");
        s.add(&json!(1.0), &json!(1.0 + 1e-9), Criterion::Relative(1e-10), "T").expect("scalars");
        assert!(s.fail);
        assert!(s.add(&json!([1.0]), &json!([1.0, 2.0]), Criterion::Relative(1.0), "x").is_err());
        assert!(s.add(&json!(null), &json!(1.0), Criterion::Relative(1.0), "x").is_err());
    }

    #[test]
    fn abs_rel_criterion_is_per_entry() {
        let mut s = Stat::default();
        s.add(&json!([1e-10, 100.0]), &json!([0.0, 100.0 + 5e-8]), Criterion::AbsRel(1e-9), "x").expect("shape");
        assert!(!s.fail);
        s.add(&json!([2e-9]), &json!([0.0]), Criterion::AbsRel(1e-9), "x").expect("shape");
        assert!(s.fail);
    }
}
