//! `resgen excite`: a trajectory for dynamic identification, written as a trajectory file
//! (`docs/formats/trajectory.md`) that `resgen simulate` tracks (`[reference] trajectory = ...`) and
//! a robot can run from standstill:
//!
//! * by default an excitation trajectory: finite Fourier series optimized for the condition
//!   number of the stacked base regressor within the joint limits, at rest at its start and end
//!   ([`resgen_runtime::ident::excitation::optimize_excitation`]); its coefficients and the
//!   optimization report go to a JSON file (`--coefficients`, by default `--out` with the
//!   extension `.json`) and the condition numbers to stdout;
//! * with `--friction-runs`, the constant-velocity runs of the friction step, one joint at a time
//!   ([`resgen_runtime::ident::excitation::friction_runs`]); the plateaus go to stdout.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use clap::{Args, ValueEnum};
use resgen_runtime::Robot;
use resgen_runtime::ident::ParameterSet;
use resgen_runtime::ident::excitation::{
    Criterion, Excitation, ExcitationOptions, FrictionRunOptions, FrictionRuns, JointWindow, Score, friction_runs,
    optimize_excitation,
};
use resgen_runtime::io::trajectory;
use resgen_runtime::model::JointKind;
use resgen_runtime::spatial::Real;
use serde_json::json;

use crate::error::Error;
use crate::output::{Align, number, print_stdout, table};
use crate::robot::RobotArgs;
use crate::values::{count, non_negative, positive};

/// Arguments of `resgen excite`.
#[derive(Debug, Args)]
pub struct ExciteArgs {
    /// The robot.
    #[command(flatten)]
    pub robot: RobotArgs,
    /// Output trajectory (CSV `t,q1..qn,qd1..qdn,qdd1..qddn`; docs/formats/trajectory.md).
    #[arg(long, value_name = "TRAJ.csv")]
    pub out: PathBuf,
    /// Where to write the Fourier coefficients and the optimization report (JSON); default: --out
    /// with the extension .json.
    #[arg(long, value_name = "COEFFS.json", conflicts_with = "friction_runs")]
    pub coefficients: Option<PathBuf>,
    /// Period T of the Fourier series (s).
    #[arg(long, value_name = "T", default_value_t = 10.0, value_parser = positive("s"), conflicts_with = "friction_runs")]
    pub period: Real,
    /// Harmonics L of the Fourier series (2 to 50).
    #[arg(long, value_name = "L", default_value_t = 5, value_parser = count(2, 50, "harmonics"), conflicts_with = "friction_runs")]
    pub harmonics: usize,
    /// Duration of the written excitation (s), rounded up to whole periods (the series is at rest
    /// only there); default: one period.
    #[arg(long, value_name = "D", value_parser = positive("s"), conflicts_with = "friction_runs")]
    pub duration: Option<Real>,
    /// Sample time of the written trajectory (s).
    #[arg(long, value_name = "DT", default_value_t = 0.001, value_parser = positive("s"))]
    pub dt: Real,
    /// Velocity limit of every joint (rad/s or m/s), capped by the robot file's; default: the robot
    /// file's, else 1 rad/s (0.2 m/s).
    #[arg(long, value_name = "V", value_parser = positive("rad/s or m/s"))]
    pub velocity_limit: Option<Real>,
    /// Acceleration limit of every joint (rad/s² or m/s²); default 5 rad/s² (1 m/s²).
    #[arg(long, value_name = "A", value_parser = positive("rad/s² or m/s²"))]
    pub acceleration_limit: Option<Real>,
    /// Distance kept from every position limit (rad or m).
    #[arg(long, value_name = "M", default_value_t = 0.05, value_parser = non_negative("rad or m"))]
    pub margin: Real,
    /// Seed of the optimizer's random starting points.
    #[arg(long, value_name = "S", default_value_t = 1, conflicts_with = "friction_runs")]
    pub seed: u64,
    /// Criterion evaluations of the optimizer in all.
    #[arg(long, value_name = "N", default_value_t = 4000, value_parser = count(1, 10_000_000, "evaluations"), conflicts_with = "friction_runs")]
    pub evaluations: usize,
    /// Random starting points of the optimizer.
    #[arg(long, value_name = "K", default_value_t = 4, value_parser = count(1, 1000, "starts"), conflicts_with = "friction_runs")]
    pub starts: usize,
    /// What the optimizer minimizes on the stacked base regressor.
    #[arg(long, value_enum, default_value = "condition", conflicts_with = "friction_runs")]
    pub criterion: CriterionArg,
    /// Condition the regressor of every parameter (rotor inertia, viscous and Coulomb friction
    /// included), not of the inertial ones alone.
    #[arg(long, conflicts_with = "friction_runs")]
    pub with_friction: bool,
    /// Write the constant-velocity runs of the friction identification instead of an excitation.
    #[arg(long)]
    pub friction_runs: bool,
    /// Plateau speeds per joint and direction (--friction-runs; 2 to 100).
    #[arg(long, value_name = "K", default_value_t = 4, value_parser = count(2, 100, "speeds"), requires = "friction_runs")]
    pub speeds: usize,
    /// Duration of each plateau (s; --friction-runs).
    #[arg(long, value_name = "S", default_value_t = 1.5, value_parser = positive("s"), requires = "friction_runs")]
    pub plateau: Real,
}

/// The values of `--criterion`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum CriterionArg {
    /// The condition number of the stacked base regressor.
    Condition,
    /// Its condition number with unit-norm columns.
    ScaledCondition,
    /// Swevers' d-optimality, −log det(WᵀW)/2.
    LogDeterminant,
}

impl CriterionArg {
    fn criterion(self) -> Criterion {
        match self {
            CriterionArg::Condition => Criterion::Condition,
            CriterionArg::ScaledCondition => Criterion::ScaledCondition,
            CriterionArg::LogDeterminant => Criterion::LogDeterminant,
        }
    }
}

/// `resgen excite`: checks the outputs, loads the robot (warnings on stderr), generates the
/// trajectory, writes it (and the coefficients), prints the report on stdout.
///
/// # Errors
/// When an output path cannot be used or is the robot file (checked first), the robot cannot be
/// loaded, the limits are infeasible or an option is out of range for the robot
/// ([`Error::Excitation`]), or an output cannot be written.
pub fn run(args: &ExciteArgs) -> Result<(), Error> {
    let coefficients =
        (!args.friction_runs).then(|| args.coefficients.clone().unwrap_or_else(|| args.out.with_extension("json")));
    crate::output::check_outputs(
        &[("the robot file", Some(&args.robot.robot))],
        &[("--out", Some(&args.out)), ("--coefficients", coefficients.as_deref())],
    )?;
    let robot = args.robot.load_rigid("excite")?;
    if args.friction_runs {
        let options = FrictionRunOptions {
            speeds: args.speeds,
            plateau: args.plateau,
            margin: args.margin,
            velocity_limit: args.velocity_limit,
            acceleration_limit: args.acceleration_limit,
            dt: args.dt,
            ..FrictionRunOptions::default()
        };
        let runs = friction_runs(&robot, &options)?;
        crate::output::write_output(&args.out, trajectory::to_csv(&runs.trajectory).as_bytes())?;
        print_stdout(&runs_report(&robot, &runs))?;
        eprintln!("resgen excite: wrote {}", args.out.display());
        return Ok(());
    }
    let options = ExcitationOptions {
        period: args.period,
        harmonics: args.harmonics,
        margin: args.margin,
        velocity_limit: args.velocity_limit,
        acceleration_limit: args.acceleration_limit,
        parameters: if args.with_friction { ParameterSet::All } else { ParameterSet::Inertial },
        criterion: args.criterion.criterion(),
        seed: args.seed,
        starts: args.starts,
        max_evaluations: args.evaluations,
        ..ExcitationOptions::default()
    };
    let excitation = optimize_excitation(&robot, &options)?;
    let periods = args.duration.map_or(1.0, |d| (d / args.period - 1e-9).ceil().max(1.0));
    let duration = periods * args.period;
    if let Some(d) = args.duration.filter(|&d| (d - duration).abs() > 1e-9 * duration) {
        eprintln!(
            "resgen excite: --duration {} rounded up to {} periods ({} s): the trajectory is at rest only at whole periods",
            number(d),
            periods,
            number(duration)
        );
    }
    let samples = excitation.trajectory.sample(args.dt, duration)?;
    let json = coefficients_json(&robot, &excitation, duration, args.dt, &args.out);
    let mut text = serde_json::to_string_pretty(&json)
        .map_err(|source| Error::Serialize { what: "serialize the coefficients", source })?;
    text.push('\n');
    crate::output::write_output(&args.out, trajectory::to_csv(&samples).as_bytes())?;
    if let Some(path) = &coefficients {
        crate::output::write_output(path, text.as_bytes())?;
    }
    print_stdout(&excitation_report(&robot, &excitation, duration))?;
    eprintln!(
        "resgen excite: wrote {}{}",
        args.out.display(),
        coefficients.as_ref().map(|p| format!(" and {}", p.display())).unwrap_or_default()
    );
    Ok(())
}

/// The limits and extents table of a trajectory: one row per joint.
fn limits_table(robot: &Robot, windows: &[JointWindow], extents: &[(Real, Real, Real, Real)]) -> String {
    let mut rows = vec![
        ["joint", "name", "range used", "limits less margin", "max |qd|", "limit", "max |qdd|", "limit"]
            .map(String::from)
            .to_vec(),
    ];
    for (i, (w, e)) in windows.iter().zip(extents).enumerate() {
        let j = &robot.joints()[i];
        let unit = if j.kind == JointKind::Prismatic { " m" } else { "" };
        let range = if w.limited {
            format!("[{}, {}]{unit}", number(w.lower), number(w.upper))
        } else {
            format!("[{}, {}]{unit} (none given)", number(w.lower), number(w.upper))
        };
        rows.push(vec![
            (i + 1).to_string(),
            j.name.clone(),
            format!("[{}, {}]", number(e.0), number(e.1)),
            range,
            number(e.2),
            number(w.velocity),
            number(e.3),
            number(w.acceleration),
        ]);
    }
    let mut out = String::new();
    let align =
        [Align::Right, Align::Left, Align::Left, Align::Left, Align::Right, Align::Right, Align::Right, Align::Right];
    table(&mut out, Some(1), &align, &rows);
    out
}

/// The report of an excitation: condition numbers, evaluations, time, the joints' extents.
fn excitation_report(robot: &Robot, e: &Excitation, duration: Real) -> String {
    let mut out = String::new();
    let f = &e.trajectory;
    let set = match e.base.set() {
        ParameterSet::Inertial => "inertial parameters",
        ParameterSet::All => "all parameters, friction and rotor inertia included",
    };
    let _ = writeln!(out, "condition number: {}", number(e.optimized.condition));
    let _ = writeln!(
        out,
        "  initial random guess {} -> optimized {} (column-scaled {} -> {}; -log det {} -> {})",
        number(e.initial.condition),
        number(e.optimized.condition),
        number(e.initial.scaled_condition),
        number(e.optimized.scaled_condition),
        number(e.initial.log_determinant),
        number(e.optimized.log_determinant)
    );
    let _ = writeln!(
        out,
        "  criterion {}, {} base parameters ({set}), {} samples of a period",
        e.criterion.name(),
        e.base.count(),
        e.samples
    );
    let _ = writeln!(out, "  {} evaluations in {:.2} s", e.evaluations, e.elapsed.as_secs_f64());
    let _ = writeln!(
        out,
        "trajectory: {} harmonics of period {} s, {} s, at rest at t = 0 and at every period",
        f.harmonics(),
        number(f.period()),
        number(duration)
    );
    let extents: Vec<_> = f.extents().iter().map(|x| (x.q_min, x.q_max, x.qd_max, x.qdd_max)).collect();
    out.push_str(&limits_table(robot, &e.windows, &extents));
    let (q0, _, _) = f.state(0.0);
    let _ = writeln!(out, "start (rest) q = [{}]", q0.iter().map(|v| number(*v)).collect::<Vec<_>>().join(", "));
    out
}

/// The report of the friction runs: duration, each joint's plateau speeds and times.
fn runs_report(robot: &Robot, runs: &FrictionRuns) -> String {
    let mut out = String::new();
    let tr = &runs.trajectory;
    let _ = writeln!(
        out,
        "friction runs: {} s, {} samples, one joint at a time, the others held at [{}]",
        number(tr.end_time()),
        tr.len(),
        runs.hold.iter().map(|v| number(*v)).collect::<Vec<_>>().join(", ")
    );
    let mut rows = vec![["joint", "name", "from", "to", "plateau speeds"].map(String::from).to_vec()];
    for r in &runs.joints {
        let mut speeds: Vec<Real> = r.plateaus.iter().map(|p| p.speed.abs()).collect();
        speeds.dedup_by(|a, b| (*a - *b).abs() <= 1e-12 * b.abs());
        rows.push(vec![
            (r.joint + 1).to_string(),
            robot.joints()[r.joint].name.clone(),
            format!("{} s", number(r.start)),
            format!("{} s", number(r.end)),
            format!("±{}", speeds.iter().map(|v| number(*v)).collect::<Vec<_>>().join(", ±")),
        ]);
    }
    table(&mut out, Some(1), &[Align::Right, Align::Left, Align::Right, Align::Right, Align::Left], &rows);
    let extents: Vec<_> = (0..tr.dof())
        .map(|i| {
            let (q, qd, qdd): (Vec<Real>, Vec<Real>, Vec<Real>) = (
                tr.q().column(i).iter().copied().collect(),
                tr.qd().column(i).iter().copied().collect(),
                tr.qdd().column(i).iter().copied().collect(),
            );
            let fold = |v: &[Real], f: fn(Real, Real) -> Real, init| v.iter().copied().fold(init, f);
            let abs = |v: &[Real]| v.iter().map(|x| x.abs()).fold(0.0, Real::max);
            (fold(&q, Real::min, Real::INFINITY), fold(&q, Real::max, Real::NEG_INFINITY), abs(&qd), abs(&qdd))
        })
        .collect();
    out.push_str(&limits_table(robot, &runs.windows, &extents));
    out
}

/// A score as JSON (∞ as `null`).
fn score_json(s: &Score) -> serde_json::Value {
    json!({
        "condition": s.condition,
        "scaled_condition": s.scaled_condition,
        "log_determinant": s.log_determinant,
    })
}

/// The coefficients file: the series (enough to evaluate it), the limits, the report.
fn coefficients_json(robot: &Robot, e: &Excitation, duration: Real, dt: Real, out: &Path) -> serde_json::Value {
    let f = &e.trajectory;
    let a: Vec<Vec<Real>> = f.a().row_iter().map(|r| r.iter().copied().collect()).collect();
    let b: Vec<Vec<Real>> = f.b().row_iter().map(|r| r.iter().copied().collect()).collect();
    json!({
        "robot": robot.name(),
        "joints": robot.joints().iter().map(|j| j.name.clone()).collect::<Vec<_>>(),
        "series": "q_i(t) = q0_i + sum_l a_il/(omega l) sin(omega l t) - b_il/(omega l) cos(omega l t)",
        "period": f.period(),
        "omega": f.omega(),
        "harmonics": f.harmonics(),
        "q0": f.q0(),
        "a": a,
        "b": b,
        "limits": e.windows.iter().map(|w| json!({
            "lower": w.lower, "upper": w.upper, "velocity": w.velocity, "acceleration": w.acceleration,
        })).collect::<Vec<_>>(),
        "criterion": e.criterion.name(),
        "parameters": match e.base.set() { ParameterSet::Inertial => "inertial", ParameterSet::All => "all" },
        "base_parameters": e.base.names(),
        "samples": e.samples,
        "initial": score_json(&e.initial),
        "optimized": score_json(&e.optimized),
        "evaluations": e.evaluations,
        "seconds": e.elapsed.as_secs_f64(),
        "trajectory": { "file": out.display().to_string(), "duration": duration, "dt": dt },
    })
}
