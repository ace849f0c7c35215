//! DH and modified-DH tables in TOML (format in README.md, "Supported inputs").
//!
//! Standard convention (Denavit & Hartenberg 1955; Spong, Hutchinson, Vidyasagar 2006, §3.2):
//! `F_i = F_{i−1} · Rz(θ_i) · Tz(d_i) · Tx(a_i) · Rx(α_i)`, joint `i` moves about `z_{i−1}`, link `i`'s
//! CoM and inertia are given in frame `i` (at the distal end).
//! Modified convention (Khalil & Kleinfinger 1986; Craig 2005, §3.4; openSYMORO):
//! `F_i = F_{i−1} · Rx(α_{i−1}) · Tx(a_{i−1}) · Rz(θ_i) · Tz(d_i)`, where row `i` of the table holds
//! `α_{i−1}` and `a_{i−1}` in its `alpha` and `a` fields, and joint `i` moves about `z_i`.
//! Revolute: `θ_i = theta + offset + q_i`; prismatic: `d_i = d + offset + q_i`, `θ_i = theta`.
//!
//! Row `i` (1-based) becomes a moving joint `q<i>` and an addressable frame `name` (default
//! `link<i>`) at DH frame `i`; the base frame is the root link `base`, and an optional `tool`
//! transform adds a frame `tool` on the last link. Beyond the keys of README.md, a row may say
//! `actuated = false` for a passive joint.

use serde::Deserialize;

use crate::error::Warning;
use crate::model::elastic::{ElasticJoint, RotorPlacement};
use crate::model::{ChildOrder, Drive, JointKind, JointSpec, JointSpecKind, Limits, LinkSpec, RobotBuilder};
use crate::parse::common::{default_name, homogeneous};
use crate::spatial::{Inertia, Mat3, Real, Transform, Vec3, rot_x, rot_z};
use crate::{ModelError, Robot};

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Table {
    name: Option<String>,
    convention: Convention,
    gravity: Option<[Real; 3]>,
    base: Option<[[Real; 4]; 4]>,
    tool: Option<[[Real; 4]; 4]>,
    #[serde(default)]
    link: Vec<Row>,
    #[serde(default)]
    cut: Vec<Cut>,
}

/// A cut joint closing a loop (modified convention, Khalil–Kleinfinger as in openSYMORO): on link
/// `parent`, placed by `Rz(γ)·Tz(b)·Rx(α)·Tx(a)·Rz(θ)·Tz(d)` and moved by its variable; its closing
/// frame is fixed on link `closes_on` at `closing`'s parameters; the loop is closed when the two
/// frames coincide.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Cut {
    name: Option<String>,
    joint: RowJoint,
    parent: String,
    #[serde(default)]
    gamma: Real,
    #[serde(default)]
    b: Real,
    alpha: Real,
    a: Real,
    #[serde(default)]
    theta: Real,
    d: Real,
    #[serde(default)]
    offset: Real,
    closes_on: String,
    closing: Closing,
    actuated: Option<bool>,
}

/// The closing frame of a cut joint, in its link's frame: `Rz(γ)·Tz(b)·Rx(α)·Tx(a)·Rz(θ)·Tz(d)`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Closing {
    #[serde(default)]
    gamma: Real,
    #[serde(default)]
    b: Real,
    #[serde(default)]
    alpha: Real,
    #[serde(default)]
    a: Real,
    #[serde(default)]
    theta: Real,
    #[serde(default)]
    d: Real,
}

/// `Rz(γ)·Tz(b)·Rx(α)·Tx(a)·Rz(θ)·Tz(d)` (Khalil & Kleinfinger 1986).
fn kk(gamma: Real, b: Real, alpha: Real, a: Real, theta: Real, d: Real) -> Transform {
    let tz = |v: Real| Transform::from_translation(Vec3::new(0.0, 0.0, v));
    let tx = |v: Real| Transform::from_translation(Vec3::new(v, 0.0, 0.0));
    Transform::from_rotation(rot_z(gamma))
        .compose(&tz(b))
        .compose(&Transform::from_rotation(rot_x(alpha)))
        .compose(&tx(a))
        .compose(&Transform::from_rotation(rot_z(theta)))
        .compose(&tz(d))
}

#[derive(Deserialize, Clone, Copy, PartialEq)]
#[serde(rename_all = "lowercase")]
enum Convention {
    Standard,
    Modified,
}

#[derive(Deserialize, Clone, Copy, PartialEq)]
#[serde(rename_all = "lowercase")]
enum RowJoint {
    Revolute,
    Prismatic,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Row {
    name: Option<String>,
    joint: RowJoint,
    parent: Option<String>,
    #[serde(default)]
    gamma: Real,
    #[serde(default)]
    b: Real,
    a: Real,
    alpha: Real,
    d: Real,
    #[serde(default)]
    theta: Real,
    #[serde(default)]
    offset: Real,
    mass: Option<Real>,
    #[serde(default)]
    com: [Real; 3],
    #[serde(default)]
    inertia: [Real; 6],
    rotor_inertia: Option<Real>,
    gear_ratio: Option<Real>,
    viscous_friction: Option<Real>,
    coulomb_friction: Option<Real>,
    limits: Option<[Real; 2]>,
    actuated: Option<bool>,
    stiffness: Option<Real>,
    damping: Option<Real>,
    rotor_transverse_inertia: Option<Real>,
    rotor_mass: Option<Real>,
    motor_viscous_friction: Option<Real>,
    motor_coulomb_friction: Option<Real>,
    rotor_xyz: Option<[Real; 3]>,
    rotor_rpy: Option<[Real; 3]>,
    rotor_axis: Option<[Real; 3]>,
}

impl Row {
    /// Every number of the row is finite.
    fn is_finite(&self) -> bool {
        let nums = [self.a, self.alpha, self.d, self.theta, self.offset, self.gamma, self.b];
        nums.iter().chain(self.com.iter()).chain(self.inertia.iter()).all(|v| v.is_finite())
            && self.mass.is_none_or(|m| m.is_finite())
    }

    /// `(pre, post)`: the previous DH frame → the joint (body) frame, and the body frame → DH frame
    /// `i` (the identity in the modified convention, whose body frame is the DH frame).
    fn transforms(&self, convention: Convention, kind: JointKind) -> (Transform, Transform) {
        let (th, dd) = match kind {
            JointKind::Prismatic => (self.theta, self.d + self.offset),
            _ => (self.theta + self.offset, self.d),
        };
        let tz = |d: Real| Transform::from_translation(Vec3::new(0.0, 0.0, d));
        let tx = |a: Real| Transform::from_translation(Vec3::new(a, 0.0, 0.0));
        let rz = |t: Real| Transform::from_rotation(rot_z(t));
        let rx = |t: Real| Transform::from_rotation(rot_x(t));
        match convention {
            Convention::Standard => match kind {
                JointKind::Prismatic => (rz(th).compose(&tz(dd)), tx(self.a).compose(&rx(self.alpha))),
                _ => (rz(th), tz(dd).compose(&tx(self.a)).compose(&rx(self.alpha))),
            },
            Convention::Modified => (kk(self.gamma, self.b, self.alpha, self.a, th, dd), Transform::identity()),
        }
    }

    /// The drive; defaults: no friction, no rotor inertia, gear ratio 1, actuated. The rotor
    /// inertia is given rotor-side and reflected on the joint, `IA = rotor_inertia · gear_ratio²`;
    /// an elastic row's rotor belongs to the elastic model (behind the spring), so its `IA` is 0.
    fn drive(&self) -> Drive {
        let n = self.gear_ratio.unwrap_or(1.0);
        let reflected = if self.stiffness.is_some() { 0.0 } else { self.rotor_inertia.unwrap_or(0.0) * n * n };
        Drive {
            viscous_friction: self.viscous_friction.unwrap_or(0.0),
            coulomb_friction: self.coulomb_friction.unwrap_or(0.0),
            rotor_inertia: reflected,
            gear_ratio: self.gear_ratio.unwrap_or(1.0),
            actuated: self.actuated.unwrap_or(true),
        }
    }
}

impl Row {
    /// The names of the elastic-joint fields the row gives (they need `stiffness`).
    fn elastic_fields(&self) -> Vec<&'static str> {
        let opt = [
            ("damping", self.damping.is_some()),
            ("rotor_transverse_inertia", self.rotor_transverse_inertia.is_some()),
            ("rotor_mass", self.rotor_mass.is_some()),
            ("motor_viscous_friction", self.motor_viscous_friction.is_some()),
            ("motor_coulomb_friction", self.motor_coulomb_friction.is_some()),
            ("rotor_xyz", self.rotor_xyz.is_some()),
            ("rotor_rpy", self.rotor_rpy.is_some()),
            ("rotor_axis", self.rotor_axis.is_some()),
        ];
        opt.iter().filter(|(_, given)| *given).map(|(name, _)| *name).collect()
    }

    /// The elastic joint of the row (when it gives `stiffness`): `rotor_inertia` is the rotor's
    /// spin inertia (rotor side) and `gear_ratio` its ratio, as in the sidecar file; a placement
    /// is in the previous link's frame, the axis defaulting to the joint's (`z` of the joint frame).
    fn elastic(&self, pre: &Transform) -> Option<ElasticJoint> {
        let mut p = ElasticJoint::new(self.stiffness?);
        p.damping = self.damping.unwrap_or(0.0);
        p.gear_ratio = self.gear_ratio.unwrap_or(1.0);
        p.rotor_inertia = self.rotor_inertia.unwrap_or(0.0);
        p.rotor_transverse_inertia = self.rotor_transverse_inertia.unwrap_or(0.0);
        p.rotor_mass = self.rotor_mass.unwrap_or(0.0);
        p.motor_viscous_friction = self.motor_viscous_friction.unwrap_or(0.0);
        p.motor_coulomb_friction = self.motor_coulomb_friction.unwrap_or(0.0);
        if self.rotor_xyz.is_some() || self.rotor_rpy.is_some() || self.rotor_axis.is_some() {
            let link_x_rotor = Transform::from_xyz_rpy(
                &Vec3::from(self.rotor_xyz.unwrap_or_default()),
                &Vec3::from(self.rotor_rpy.unwrap_or_default()),
            );
            let axis = match self.rotor_axis {
                Some(a) => Vec3::from(a),
                None => link_x_rotor.rot.transpose() * (pre.rot * Vec3::z()),
            };
            p.rotor = Some(RotorPlacement { link_x_rotor, axis });
        }
        Some(p)
    }
}

/// Reads the rows' elastic-joint fields into `b.elastic`: every row gives `stiffness` or none does.
fn elastic_rows(b: &mut RobotBuilder, table: &Table, pre: &[Transform], file: &str) -> Result<(), ModelError> {
    let elastic = table.link.iter().filter(|r| r.stiffness.is_some()).count();
    for (i, row) in table.link.iter().enumerate() {
        let element = format!("[[link]] {}", i + 1);
        let extra = row.elastic_fields();
        if row.stiffness.is_none() && (elastic > 0 || !extra.is_empty()) {
            let why = if elastic > 0 {
                format!("{elastic} other row(s) give a stiffness (elastic joints), this one does not")
            } else {
                format!("{} describe(s) an elastic joint, which needs a stiffness", extra.join(", "))
            };
            return Err(ModelError::invalid(
                file,
                element,
                why,
                "give every row a stiffness (N·m/rad or N/m), or none",
            ));
        }
        if let Some(p) = row.elastic(&pre[i]) {
            p.check(file, &element)?;
            b.elastic.push((format!("q{}", i + 1), p));
        }
    }
    Ok(())
}

/// The `[[cut]]` tables as the description's loops (modified convention only).
fn cuts(b: &mut RobotBuilder, table: &Table, links: &[String], file: &str) -> Result<(), ModelError> {
    for (k, c) in table.cut.iter().enumerate() {
        let name = c.name.clone().unwrap_or_else(|| format!("cut{}", k + 1));
        let element = format!("[[cut]] {} (\"{name}\")", k + 1);
        if table.convention != Convention::Modified {
            return Err(ModelError::invalid(
                file,
                element,
                "closed loops are described in the modified convention (Khalil–Kleinfinger, as openSYMORO)",
                "use convention = \"modified\" for a robot with cut joints",
            ));
        }
        for link in [&c.parent, &c.closes_on] {
            if link != BASE_LINK && !links.contains(link) {
                return Err(ModelError::invalid(
                    file,
                    element,
                    format!("\"{link}\" is not the base or a link of the table"),
                    "name links of the [[link]] rows (or the base)",
                ));
            }
        }
        let g = &c.closing;
        let nums = [c.gamma, c.b, c.alpha, c.a, c.theta, c.d, c.offset, g.gamma, g.b, g.alpha, g.a, g.theta, g.d];
        if nums.iter().any(|v| !v.is_finite()) {
            return Err(ModelError::invalid(file, element, "a number is not finite", "give finite values"));
        }
        let kind = match c.joint {
            RowJoint::Revolute => JointKind::Revolute,
            RowJoint::Prismatic => JointKind::Prismatic,
        };
        let (th, dd) = if kind == JointKind::Prismatic { (c.theta, c.d + c.offset) } else { (c.theta + c.offset, c.d) };
        b.loops.push(crate::model::closed_loop::LoopSpec {
            name,
            kind,
            link_a: c.parent.clone(),
            a_x_joint: kk(c.gamma, c.b, c.alpha, c.a, th, dd),
            axis: Vec3::z(),
            link_b: c.closes_on.clone(),
            b_x_frame: kk(g.gamma, g.b, g.alpha, g.a, g.theta, g.d),
            actuated: c.actuated.unwrap_or(false),
        });
    }
    Ok(())
}

/// Name of the root link of a DH robot.
pub const BASE_LINK: &str = "base";

/// Parses a DH/MDH TOML table into a description.
///
/// # Errors
/// TOML syntax errors and unknown or missing keys (with line and column), and the model errors of
/// [`RobotBuilder::build`] when built. A leading byte-order mark is skipped.
pub fn description_from_str(text: &str, file: &str) -> Result<RobotBuilder, ModelError> {
    let table: Table = toml::from_str(crate::input::strip_bom(text))
        .map_err(|e| ModelError::Syntax { file: file.into(), message: e.to_string() })?;
    if table.link.is_empty() {
        return Err(ModelError::invalid(
            file,
            "[[link]]",
            "the table has no links",
            "add one [[link]] section per joint",
        ));
    }
    let mut b = RobotBuilder::new(table.name.clone().unwrap_or_else(|| default_name(file)), file);
    b.order = ChildOrder::Declaration;
    match table.gravity {
        Some(g) => b.gravity = Vec3::from(g),
        None => b.warnings.push(Warning {
            element: "gravity".into(),
            message: "not given; using [0, 0, -9.81] m/s² (world z up)".into(),
        }),
    }
    if let Some(m) = &table.base {
        b.world_x_root = homogeneous(file, "base", m)?;
    }
    b.link(LinkSpec::new(BASE_LINK, Inertia::zero()));
    let mut previous = BASE_LINK.to_string();
    let mut names: Vec<String> = Vec::with_capacity(table.link.len());
    // Constant transform from the previous body frame to the previous DH frame (standard DH).
    let mut post_prev = Transform::identity();
    let mut origins = Vec::with_capacity(table.link.len());
    for (i, row) in table.link.iter().enumerate() {
        let element = format!("[[link]] {}", i + 1);
        let name = row.name.clone().unwrap_or_else(|| format!("link{}", i + 1));
        if !row.is_finite() {
            return Err(ModelError::invalid(
                file,
                format!("{element} (\"{name}\")"),
                "a number is not finite",
                "give finite values",
            ));
        }
        let kind = match row.joint {
            RowJoint::Revolute => JointKind::Revolute,
            RowJoint::Prismatic => JointKind::Prismatic,
        };
        if table.convention == Convention::Standard && (row.gamma != 0.0 || row.b != 0.0) {
            return Err(ModelError::invalid(
                file,
                format!("{element} (\"{name}\")"),
                "gamma and b are parameters of the modified convention (Khalil–Kleinfinger)",
                "use convention = \"modified\", or drop gamma and b",
            ));
        }
        // The antecedent: the previous row unless `parent` names an earlier link (a tree).
        let parent = match &row.parent {
            None => previous.clone(),
            Some(p) if p == BASE_LINK || names.contains(p) => p.clone(),
            Some(p) => {
                return Err(ModelError::invalid(
                    file,
                    format!("{element} (\"{name}\")"),
                    format!("parent \"{p}\" is not the base or a link of an earlier row"),
                    format!("name \"{BASE_LINK}\" or a link declared before this row"),
                ));
            }
        };
        let (pre, post) = row.transforms(table.convention, kind);
        let com = Vec3::from(row.com);
        let [ixx, iyy, izz, ixy, ixz, iyz] = row.inertia;
        let i_com = Mat3::new(ixx, ixy, ixz, ixy, iyy, iyz, ixz, iyz, izz);
        let mass = row.mass.unwrap_or_else(|| {
            b.warnings.push(Warning {
                element: format!("{element} (\"{name}\")"),
                message: "no mass given: the link is massless".into(),
            });
            0.0
        });
        let limits = row.limits.map(|[lower, upper]| Limits { lower, upper, velocity: None, effort: None });
        let moving_child =
            if table.convention == Convention::Standard { format!("{name}__joint_frame") } else { name.clone() };
        let mut j =
            JointSpec::new(format!("q{}", i + 1), JointSpecKind::Moving(kind), parent.clone(), moving_child.clone());
        j.origin = post_prev.compose(&pre);
        origins.push(j.origin);
        j.limits = limits;
        j.drive = row.drive();
        b.joint(j);
        let link = LinkSpec::new(name.clone(), Inertia::from_com(mass, &com, &i_com));
        if table.convention == Convention::Standard {
            let mut hidden = LinkSpec::new(moving_child.clone(), Inertia::zero());
            hidden.addressable = false;
            b.link(hidden);
            b.link(link);
            let mut f = JointSpec::new(format!("{name}__dh_frame"), JointSpecKind::Fixed, moving_child, name.clone());
            f.origin = post;
            b.joint(f);
        } else {
            b.link(link);
        }
        post_prev = Transform::identity();
        names.push(name.clone());
        previous = name;
    }
    elastic_rows(&mut b, &table, &origins, file)?;
    cuts(&mut b, &table, &names, file)?;
    if let Some(m) = &table.tool {
        let mut t = JointSpec::new("tool__fixed", JointSpecKind::Fixed, previous, "tool");
        t.origin = homogeneous(file, "tool", m)?;
        b.link(LinkSpec::new("tool", Inertia::zero()));
        b.joint(t);
    }
    Ok(b)
}

/// Parses and builds a DH/MDH table.
///
/// # Errors
/// As [`description_from_str`] and [`RobotBuilder::build`].
pub fn from_str(text: &str, file: &str) -> Result<Robot, ModelError> {
    description_from_str(text, file)?.build()
}
