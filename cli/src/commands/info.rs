//! `resgen info`: a human-readable summary of a loaded [`Robot`]: header, joints in q order,
//! bodies, named frames and warnings, as aligned tables, and with `--ops` the operation counts of
//! the generated functions ([`crate::ops`]).
//!
//! With `--base-params` it prints the base parameters instead ([`base_params`]), in a format
//! other programs read: the first line is `base parameters: N` (the rigid-body inertial
//! parameters alone, 10 per moving body), then one line `NAME = EXPRESSION` per base parameter, a
//! blank line, and the rotor and friction parameters, the rank tolerance and the gap.
//!
//! Numbers are printed with 6 significant digits; `resgen eval` gives full precision. The model's
//! warnings are part of the summary (its last table), not printed to stderr.

use std::fmt::Write;

use clap::Args;
use resgen_runtime::Robot;
use resgen_runtime::ident::{BaseOptions, ParameterSet, base_parameters};
use resgen_runtime::model::JointKind;
use resgen_runtime::spatial::{Real, Transform, Vec3};

use crate::error::Error;
use crate::output::{Align, print_stdout, table};
use crate::robot::{ElasticArgs, RobotArgs};
use resgen_runtime::model::elastic::ElasticRobot;

/// Arguments of `resgen info`.
#[derive(Debug, Args)]
pub struct InfoArgs {
    /// The robot.
    #[command(flatten)]
    pub robot: RobotArgs,
    /// Also print the operation counts of the generated functions (derived in memory; nothing is written).
    #[arg(long)]
    pub ops: bool,
    /// Elastic joints: their drive trains and rotors are listed too.
    #[command(flatten)]
    pub elastic: ElasticArgs,
    /// Print the base parameters instead of the summary: the identifiable combinations of the
    /// standard inertial parameters (Gautier's numeric method on seeded random states), then which
    /// rotor inertias and frictions are identifiable, the rank tolerance and the gap.
    #[arg(long, conflicts_with_all = ["ops", "elastic"])]
    pub base_params: bool,
}

/// `resgen info`: prints the summary of the robot (and the op counts with `--ops`) on stdout.
///
/// # Errors
/// When the robot cannot be loaded, or the code generator fails (`--ops`).
pub fn run(args: &InfoArgs) -> Result<(), Error> {
    if args.robot.is_closed_loop()? {
        return print_stdout(&closed_loop(args)?);
    }
    if args.base_params {
        // The model's warnings go to stderr: stdout is the report other programs read.
        let robot = args.robot.load()?;
        return print_stdout(&base_params(&robot)?);
    }
    let robot = args.robot.load_quiet()?;
    let mut text = render(&robot);
    let elastic_robot = args.elastic.load(&robot, &args.robot.robot)?;
    if let Some(e) = &elastic_robot {
        elastic(&mut text, e, args.elastic.model());
    }
    if args.ops {
        let model = args.elastic.model();
        text.push_str(&crate::ops::section(&robot, elastic_robot.as_ref().map(|e| (e, model)))?);
    }
    print_stdout(&text)
}

/// `resgen info` of a closed-loop robot: its tree as for an open robot (every tree joint listed,
/// the degrees of freedom being the active ones), then the active, passive and cut joints and the
/// loops.
///
/// # Errors
/// `--ops`, `--elastic` or `--base-params` (not modelled for closed loops), and the loading errors.
fn closed_loop(args: &InfoArgs) -> Result<String, Error> {
    for (given, option) in
        [(args.ops, "--ops"), (args.elastic.elastic.is_some(), "--elastic"), (args.base_params, "--base-params")]
    {
        if given {
            return Err(Error::Unsupported(crate::error::Unsupported::ClosedLoop {
                command: "info",
                option,
                why: "not available for closed-loop robots (info lists the tree, the active, passive and cut joints and \
                      the loops)",
            }));
        }
    }
    let robot = resgen_runtime::parse::load_closed_loop(&args.robot.robot, &args.robot.options()?)?;
    let tree = robot.tree();
    let dof = format!("{} (the active joints; the tree below has {} joints)", robot.dof(), tree.dof());
    let mut text = render_with_dof(tree, &dof);
    let name = |j: usize| tree.joints()[j].name.clone();
    let names = |v: &[usize]| {
        if v.is_empty() { "none".to_string() } else { v.iter().map(|&j| name(j)).collect::<Vec<_>>().join(", ") }
    };
    let _ = writeln!(
        text,
        "
closed loops ({} cut joint(s)): {} degree(s) of freedom, the active joints; the passive joints and the cut \
         joints follow from the loop closure",
        robot.loops().len(),
        robot.dof()
    );
    let _ = writeln!(text, "  active joints (q order): {}", names(robot.active()));
    let _ = writeln!(text, "  passive joints (solved): {}", names(robot.passive()));
    let link = |b: Option<usize>| b.map_or_else(|| tree.root_name().to_string(), |b| tree.bodies()[b].name.clone());
    let mut rows = vec![["cut joint", "type", "on link", "closes on link", "loop's bodies"].map(String::from).to_vec()];
    for (l, c) in robot.loops().iter().enumerate() {
        let bodies: Vec<String> = (0..tree.dof())
            .filter(|&b| robot.loops_of_body(b).contains(&l))
            .map(|b| tree.bodies()[b].name.clone())
            .collect();
        rows.push(vec![c.name.clone(), c.kind.name().to_string(), link(c.body_a), link(c.body_b), bodies.join(", ")]);
    }
    table(&mut text, Some(1), &[Align::Left; 5], &rows);
    Ok(text)
}

/// The elastic joints: stiffness, damping, gear ratio, rotor and motor-side inertia, friction, and
/// where each rotor sits.
fn elastic(out: &mut String, robot: &ElasticRobot, model: resgen_runtime::model::elastic::ElasticModel) {
    let _ = writeln!(
        out,
        "\nelastic joints ({} model; θ: motor position through the gear; motor-side inertia n²·I_m)",
        model.name()
    );
    let _ = writeln!(
        out,
        "  units: K N·m/rad (N/m prismatic), D N·m·s/rad, I kg·m², m_r kg, motor friction F_v,m N·m·s/rad, F_s,m N·m"
    );
    let mut rows = vec![
        ["joint", "K", "D", "n", "I_m", "n²·I_m", "I_t", "m_r", "F_v,m", "F_s,m", "rotor on"]
            .map(String::from)
            .to_vec(),
    ];
    let r = robot.robot();
    for (i, (p, rotor)) in robot.joints().iter().zip(robot.rotors()).enumerate() {
        let parent = rotor.parent.map_or_else(|| r.root_name().to_string(), |b| r.bodies()[b].name.clone());
        let place = if p.rotor.is_some() { format!("{parent} (placed)") } else { format!("{parent} (at the joint)") };
        rows.push(vec![
            r.joints()[i].name.clone(),
            num(p.stiffness),
            num(p.damping),
            num(p.gear_ratio),
            num(p.rotor_inertia),
            num(robot.motor_inertia(i)),
            num(p.rotor_transverse_inertia),
            num(p.rotor_mass),
            num(p.motor_viscous_friction),
            num(p.motor_coulomb_friction),
            place,
        ]);
    }
    let mut align = vec![Align::Left];
    align.extend([Align::Right; 9]);
    align.push(Align::Left);
    table(out, Some(1), &align, &rows);
    for w in robot.warnings() {
        let _ = writeln!(out, "warning: {w}");
    }
}

/// The `--base-params` report (see the [module docs](self)).
///
/// # Errors
/// When the robot has no moving joint or the rank decision is ambiguous.
pub fn base_params(robot: &Robot) -> Result<String, Error> {
    let options = BaseOptions::default();
    let inertial = base_parameters(robot, ParameterSet::Inertial, &options)?;
    let full = base_parameters(robot, ParameterSet::All, &options)?;
    let layout = inertial.layout();
    let mut out = format!("base parameters: {}\n", inertial.count());
    for (name, expression) in inertial.names().iter().zip(inertial.expressions()) {
        let _ = writeln!(out, "{name} = {expression}");
    }
    // The drives: separately identifiable, regrouped onto an inertial base parameter, or without
    // effect. The inertial columns kept are the same in both analyses (they come first in π).
    let drive = layout.drive_range();
    let kept: Vec<String> = full.independent().iter().filter(|c| drive.contains(c)).map(|&c| layout.name(c)).collect();
    let _ = writeln!(
        out,
        "\ndrive parameters: {} (rotor inertia IA, viscous FV and Coulomb FS friction identifiable separately; {} with the inertial ones)",
        if kept.is_empty() { "none".to_string() } else { kept.join(" ") },
        full.count()
    );
    for c in drive.clone().filter(|c| full.dependent().contains(c)) {
        let onto = full.regrouped_onto(c).unwrap_or_default();
        if onto.is_empty() {
            let _ = writeln!(out, "{}: no effect on the torques", layout.name(c));
            continue;
        }
        let parts: Vec<String> = onto
            .iter()
            .map(|&(a, v)| {
                let verb = if v < 0.0 { "subtracts" } else { "adds" };
                format!("{} ({verb} {})", full.names()[a], full.term(c, v))
            })
            .collect();
        let _ = writeln!(out, "{}: not identifiable separately; regrouped onto {}", layout.name(c), parts.join(", "));
    }
    for (what, b) in [("inertial parameters", &inertial), ("with the drives", &full)] {
        let _ = writeln!(
            out,
            "rank tolerance ({what}): {} relative to the largest column norm (max(rows, columns)·ε; {} rows: {} random states × {} joints; {} columns)",
            num(b.tolerance()),
            b.rows(),
            b.states(),
            robot.dof(),
            b.columns().len()
        );
        let _ = writeln!(
            out,
            "rank gap ({what}): smallest kept |R_ii| {}, largest dropped {} (ratio {})",
            num(b.smallest_kept()),
            num(b.largest_dropped()),
            num(b.rank_gap())
        );
    }
    Ok(out)
}

/// Renders the summary of `robot`.
pub fn render(robot: &Robot) -> String {
    render_with_dof(robot, &robot.dof().to_string())
}

/// [`render`] with the `dof` row's text given (a closed-loop robot's tree is not its DoF).
fn render_with_dof(robot: &Robot, dof: &str) -> String {
    let mut out = String::new();
    header(&mut out, robot, dof);
    joints(&mut out, robot);
    bodies(&mut out, robot);
    frames(&mut out, robot);
    warnings(&mut out, robot);
    out
}

/// Robot name, source, DoF, gravity, base placement, root link.
fn header(out: &mut String, robot: &Robot, dof: &str) {
    let root = robot.root_inertia();
    let mut rows = vec![
        vec!["robot".to_string(), robot.name().to_string()],
        vec!["source".to_string(), robot.source().to_string()],
        vec!["dof".to_string(), dof.to_string()],
        vec!["gravity".to_string(), format!("{} m/s² (world frame)", vec3(&robot.gravity()))],
    ];
    let base = robot.world_x_root();
    if *base != Transform::identity() {
        rows.push(vec!["base".to_string(), format!("xyz {} m, rotation {}", vec3(&base.trans), rotation(base))]);
    }
    let root_com = root.com().map(|c| format!(", CoM {} m", vec3(&c))).unwrap_or_default();
    rows.push(vec![
        "root link".to_string(),
        format!("{}: {} kg fixed to it{root_com} (not part of the dynamics)", robot.root_name(), num(root.mass)),
    ]);
    rows.push(vec!["moving mass".to_string(), format!("{} kg", num(robot.moving_mass()))]);
    table(out, None, &[Align::Left, Align::Left], &rows);
}

/// The joints in q order (each with its parent joint, `base` for a joint on the root link), with the
/// limit, friction and drive columns shown only when some joint has them.
fn joints(out: &mut String, robot: &Robot) {
    let js = robot.joints();
    let _ = writeln!(out, "\njoints (q order; limits in rad for rotational joints, m for prismatic)");
    if js.is_empty() {
        let _ = writeln!(out, "  none");
        return;
    }
    let has_vel = js.iter().any(|j| j.limits.is_some_and(|l| l.velocity.is_some()));
    let has_effort = js.iter().any(|j| j.limits.is_some_and(|l| l.effort.is_some()));
    let has_fv = js.iter().any(|j| j.drive.viscous_friction != 0.0);
    let has_fc = js.iter().any(|j| j.drive.coulomb_friction != 0.0);
    let has_rotor = js.iter().any(|j| j.drive.rotor_inertia != 0.0);
    let has_gear = js.iter().any(|j| j.drive.gear_ratio != 1.0);

    let mut head = vec!["#", "name", "type", "parent joint", "axis", "lower", "upper"];
    let mut align = vec![Align::Right, Align::Left, Align::Left, Align::Left, Align::Left, Align::Right, Align::Right];
    for (shown, title) in [
        (has_vel, "max vel"),
        (has_effort, "max effort"),
        (has_fv, "viscous Fv"),
        (has_fc, "Coulomb Fc"),
        (has_rotor, "rotor inertia"),
        (has_gear, "gear ratio"),
    ] {
        if shown {
            head.push(title);
            align.push(Align::Right);
        }
    }
    let mut rows = vec![head.iter().map(|s| s.to_string()).collect::<Vec<_>>()];
    for (i, j) in js.iter().enumerate() {
        let parent = match j.parent {
            Some(p) => js[p].name.clone(),
            None => "base".to_string(),
        };
        let (lower, upper) = match (j.kind, j.limits) {
            (JointKind::Continuous, _) | (_, None) => ("-".to_string(), "-".to_string()),
            (_, Some(l)) => (num(l.lower), num(l.upper)),
        };
        let mut row =
            vec![(i + 1).to_string(), j.name.clone(), j.kind.name().to_string(), parent, vec3(&j.axis), lower, upper];
        let opt = |v: Option<Real>| v.map_or_else(|| "-".to_string(), num);
        let nonzero = |v: Real| if v == 0.0 { "-".to_string() } else { num(v) };
        if has_vel {
            row.push(opt(j.limits.and_then(|l| l.velocity)));
        }
        if has_effort {
            row.push(opt(j.limits.and_then(|l| l.effort)));
        }
        if has_fv {
            row.push(nonzero(j.drive.viscous_friction));
        }
        if has_fc {
            row.push(nonzero(j.drive.coulomb_friction));
        }
        if has_rotor {
            row.push(nonzero(j.drive.rotor_inertia));
        }
        if has_gear {
            row.push(num(j.drive.gear_ratio));
        }
        rows.push(row);
    }
    table(out, Some(1), &align, &rows);
}

/// Mass, CoM and principal moments of each moving body, in its body (joint) frame, and the
/// external wrench it exerts (force, moment about the body origin) when some body has one.
fn bodies(out: &mut String, robot: &Robot) {
    let _ =
        writeln!(out, "\nbodies (body i is moved by joint i; CoM in the body frame, principal moments about the CoM)");
    if robot.bodies().is_empty() {
        let _ = writeln!(out, "  none");
        return;
    }
    let wrenches = robot.has_external_wrenches();
    let mut rows = vec![["#", "name", "mass [kg]", "CoM [m]", "principal moments [kg·m²]"].map(String::from).to_vec()];
    if wrenches {
        rows[0].extend(["external force [N]", "external moment [N·m]"].map(String::from));
    }
    for (i, b) in robot.bodies().iter().enumerate() {
        let inertia = &b.inertia;
        let com = inertia.com().map_or_else(|| "- (massless; moments about the origin)".to_string(), |c| vec3(&c));
        let mut moments: Vec<Real> = inertia.i_com().symmetric_eigenvalues().iter().copied().collect();
        moments.sort_by(Real::total_cmp);
        let mut row = vec![(i + 1).to_string(), b.name.clone(), num(inertia.mass), com, list(&moments)];
        if wrenches {
            row.extend([vec3(&b.external_wrench.lin), vec3(&b.external_wrench.ang)]);
        }
        rows.push(row);
    }
    let mut align = vec![Align::Right, Align::Left, Align::Right, Align::Left, Align::Left];
    if wrenches {
        align.extend([Align::Left, Align::Left]);
    }
    table(out, Some(1), &align, &rows);
}

/// Every named frame with the body it is attached to and its origin in that body's frame.
fn frames(out: &mut String, robot: &Robot) {
    let _ =
        writeln!(out, "\nframes (fk and jacobian of `resgen eval`; origin in the frame of the body it is attached to)");
    if robot.frames().is_empty() {
        let _ = writeln!(out, "  none");
        return;
    }
    let mut rows = vec![["name", "attached to", "origin [m]"].map(String::from).to_vec()];
    for f in robot.frames() {
        let body = match f.body {
            Some(b) => format!("body {} {}", b + 1, robot.bodies()[b].name),
            None => format!("root {}", robot.root_name()),
        };
        rows.push(vec![f.name.clone(), body, vec3(&f.body_x_frame.trans)]);
    }
    table(out, Some(1), &[Align::Left, Align::Left, Align::Left], &rows);
}

/// The model's warnings.
fn warnings(out: &mut String, robot: &Robot) {
    let _ = writeln!(out, "\nwarnings ({})", robot.warnings().len());
    if robot.warnings().is_empty() {
        let _ = writeln!(out, "  none");
    }
    for w in robot.warnings() {
        let _ = writeln!(out, "  {w}");
    }
}

/// A number with 6 significant digits, trailing zeros removed (`0.5`, `-2.79253`, `1.2e-7`).
fn num(x: Real) -> String {
    if x == 0.0 {
        return "0".to_string();
    }
    if !x.is_finite() {
        return x.to_string();
    }
    let mag = x.abs();
    if (1e-4..1e7).contains(&mag) {
        let decimals = (5 - mag.log10().floor() as i32).max(0) as usize;
        let s = format!("{x:.decimals$}");
        let s = if s.contains('.') { s.trim_end_matches('0').trim_end_matches('.') } else { &s };
        if s == "-0" { "0".to_string() } else { s.to_string() }
    } else {
        let s = format!("{x:.5e}");
        match s.split_once('e') {
            Some((m, e)) => {
                let m = if m.contains('.') { m.trim_end_matches('0').trim_end_matches('.') } else { m };
                format!("{m}e{e}")
            }
            None => s,
        }
    }
}

/// `[a, b, c]` with [`num`]; entries below 1e-12 of the largest magnitude are rounding noise of the
/// lumping and eigen decomposition and print as `0`.
fn list(v: &[Real]) -> String {
    let scale = v.iter().fold(0.0, |m: Real, x| m.max(x.abs()));
    let cells: Vec<String> = v.iter().map(|&x| if x.abs() <= 1e-12 * scale { num(0.0) } else { num(x) }).collect();
    format!("[{}]", cells.join(", "))
}

/// `[x, y, z]` with [`num`].
fn vec3(v: &Vec3) -> String {
    list(v.as_slice())
}

/// A rotation matrix as `[r00, r01, r02; r10, …]` (rows).
fn rotation(t: &Transform) -> String {
    let rows: Vec<String> = (0..3).map(|i| (0..3).map(|k| num(t.rot[(i, k)])).collect::<Vec<_>>().join(", ")).collect();
    format!("[{}]", rows.join("; "))
}

#[cfg(test)]
mod tests {
    use super::num;

    #[test]
    fn numbers_have_six_significant_digits() {
        assert_eq!(num(0.0), "0");
        assert_eq!(num(-0.0), "0");
        assert_eq!(num(std::f64::consts::FRAC_PI_2), "1.5708");
        assert_eq!(num(-2.792526803190927), "-2.79253");
        assert_eq!(num(9.81), "9.81");
        assert_eq!(num(17.4), "17.4");
        assert_eq!(num(123456.7), "123457");
        assert_eq!(num(9.9999996), "10");
        assert_eq!(num(1.2e-7), "1.2e-7");
        assert_eq!(num(3.0e9), "3e9");
    }

    #[test]
    fn lists_drop_rounding_noise() {
        assert_eq!(super::list(&[1.16e-18, 0.4508, -2.0e-3]), "[0, 0.4508, -0.002]");
        assert_eq!(super::list(&[1e-20, 0.0]), "[1e-20, 0]");
    }
}
