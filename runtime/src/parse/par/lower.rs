//! Lowering a `.par` table to a [`RobotBuilder`]: the base placement and gravity, the
//! Khalil–Kleinfinger frame transforms `T(ant(j) → j) = Rot(z,γ)·Trans(z,b)·Rot(x,α)·Trans(x,d)·
//! Rot(z,θ)·Trans(z,r)` as joint origins, openSYMORO's inertial parameters as link inertias, the
//! drive columns as [`Drive`]s, the external wrenches `FX … CZ` as the links' known wrenches
//! ([`LinkSpec::external_wrench`]), and the warnings on what was assumed or ignored.

use std::collections::{BTreeMap, BTreeSet};

use super::BASE_LINK;
use super::read::Reader;
use super::table::{BaseKeys, Table};
use crate::ModelError;
use crate::error::Warning;
use crate::model::closed_loop::LoopSpec;
use crate::model::elastic::ElasticJoint;
use crate::model::{ChildOrder, Drive, JointKind, JointSpec, JointSpecKind, LinkSpec, RobotBuilder};
use crate::parse::common::homogeneous;
use crate::spatial::{Force, Inertia, Mat3, Real, Transform, Vec3, rot_x, rot_z};

/// The description of robot `name` from its table; `params` are the `--param` values.
///
/// # Errors
/// [`ModelError::Invalid`] for a moving base, a `Z` that is not a rigid transform, two joints
/// with one name, and a massless link with first moments.
pub(super) fn lower(
    r: &mut Reader,
    t: &Table,
    name: String,
    params: &BTreeMap<String, Real>,
) -> Result<RobotBuilder, ModelError> {
    let (world_x_root, gravity) = placement(r, &t.base)?;
    let warnings = notes(r, t, params);
    let names = joint_names(r, t)?;
    let mut b = RobotBuilder::new(name, r.file);
    b.order = ChildOrder::Declaration;
    b.gravity = gravity;
    b.world_x_root = world_x_root;
    b.warnings = warnings;
    links(r, t, &mut b)?;
    joints(t, &names, &mut b);
    loops(r, t, &names, &mut b)?;
    let moving = (0..t.sizes.n).filter(|&j| t.frames.sigma[j] != 2).count();
    if !b.elastic.is_empty() && b.elastic.len() != moving {
        let rigid: Vec<&str> = (0..t.sizes.n)
            .filter(|&j| t.frames.sigma[j] != 2 && !b.elastic.iter().any(|(n, _)| *n == names[j]))
            .map(|j| names[j].as_str())
            .collect();
        return Err(r.invalid(
            "key eta",
            format!(
                "{} joint(s) are flexible (eta = 1) and {} rigid ({}): resgen's elastic-joint model makes every moving \
                 joint elastic",
                b.elastic.len(),
                rigid.len(),
                rigid.join(", ")
            ),
            "give the rigid joints eta = 1 with a large stiffness k (a stiff spring), or set every eta to 0",
        ));
    }
    Ok(b)
}

/// The transform world → frame 0 (`Z`) and the world gravity `R_Z · G` (openSYMORO's base
/// acceleration is `VP0 − G` in frame 0, `compute_base_accel` in `pysymoro/nealgos.py`); the base
/// must not move.
fn placement(r: &Reader, base: &BaseKeys) -> Result<(Transform, Vec3), ModelError> {
    for (key, v) in &base.motion {
        if v.iter().any(|x| *x != 0.0) {
            return Err(r.invalid(
                format!("key {key}"),
                format!("is {{{}, {}, {}}}: the base must be fixed (zero velocity and acceleration)", v[0], v[1], v[2]),
                "set W0, WP0, V0 and VP0 to {0, 0, 0}; moving bases are not supported",
            ));
        }
    }
    let world_x_root = match &base.z {
        Some(z) => {
            let m = [
                [z[0], z[1], z[2], z[3]],
                [z[4], z[5], z[6], z[7]],
                [z[8], z[9], z[10], z[11]],
                [z[12], z[13], z[14], z[15]],
            ];
            homogeneous(r.file, "key Z", &m)?
        }
        None => Transform::identity(),
    };
    let g = base.gravity.as_ref().map_or(Vec3::new(0.0, 0.0, -9.81), |g| Vec3::new(g[0], g[1], g[2]));
    Ok((world_x_root, world_x_root.rot * g))
}

/// The warnings of reading, then those on defaults, ignored keys, the declared structure and
/// unused `--param` values.
fn notes(r: &mut Reader, t: &Table, params: &BTreeMap<String, Real>) -> Vec<Warning> {
    let mut warnings = std::mem::take(&mut r.warnings);
    if t.base.gravity.is_none() {
        warnings.push(Warning {
            element: "key G".into(),
            message: "not given; using gravity {0, 0, -9.81} m/s² in frame 0".into(),
        });
    }
    if !r.absent.is_empty() {
        warnings.push(Warning {
            element: "robot".into(),
            message: format!(
                "keys {} not given: ant defaults to a chain (ant(j) = j-1), sigma to 0, mu to 1, every other value to 0",
                r.absent.join(", ")
            ),
        });
    }
    let loaded: Vec<String> =
        (0..t.sizes.n).filter(|&j| t.inertial.wrenches[j] != Force::zero()).map(|j| (j + 1).to_string()).collect();
    if !loaded.is_empty() {
        warnings.push(Warning {
            element: "keys FX FY FZ CX CY CZ".into(),
            message: format!(
                "external wrenches on link(s) {} are applied: constant wrenches the links exert on their environment \
                 (openSYMORO's convention: force and moment in the link's frame, moment about its origin); eval's tau \
                 includes their joint torque Jᵀw, the simulator applies them and the observers take them as known",
                loaded.join(", ")
            ),
        });
    }
    if !t.inertial.unknown_wrenches.is_empty() {
        warnings.push(Warning {
            element: "keys FX FY FZ CX CY CZ".into(),
            message: format!(
                "external forces and moments without a value ({}) are taken as 0; give them values with --param to \
                 apply them as known wrenches",
                t.inertial.unknown_wrenches.join("; ")
            ),
        });
    }
    if t.sizes.structure == Some(0) {
        let mut seen = BTreeSet::new();
        if t.frames.ants.iter().any(|a| !seen.insert(*a)) {
            warnings.push(Warning {
                element: "key Type".into(),
                message: "Type = 0 (simple chain), but ant branches: the robot is read as a tree".into(),
            });
        }
    }
    for name in params.keys() {
        if !r.used_params.contains(name) {
            warnings.push(Warning {
                element: format!("--param {name}"),
                message: "the file has no symbol of this name; the value is ignored".into(),
            });
        }
    }
    warnings
}

/// Joints are named after their variable (`th1`, `r3`), or `j<index>` when they have none.
fn joint_names(r: &Reader, t: &Table) -> Result<Vec<String>, ModelError> {
    let vars = &t.frames.vars;
    let names: Vec<String> = vars
        .iter()
        .enumerate()
        .map(|(j, v)| v.symbol.as_ref().map_or_else(|| format!("j{}", j + 1), |s| s.0.clone()))
        .collect();
    for j in 0..names.len() {
        if let Some(k) = (0..j).find(|&k| names[k] == names[j]) {
            return Err(r.invalid(
                format!("frame {}", j + 1),
                format!("its joint would be named `{}`, as the joint of frame {}", names[j], k + 1),
                "give every joint its own variable symbol",
            ));
        }
    }
    Ok(names)
}

/// The root link `base` and `link<j>` for every frame. openSYMORO's `XX … ZZ` are the tensor
/// `J = [[XX, XY, XZ], [XY, YY, YZ], [XZ, YZ, ZZ]]` about the frame origin (`put_inert_param` in
/// `pysymoro/robot.py`), used as is in `N = J·ω̇ + ω × J·ω` (`compute_dynamic_wrench` in
/// `pysymoro/nealgos.py`): the entries of [`Inertia::i_o`], with no change of sign.
fn links(r: &Reader, t: &Table, b: &mut RobotBuilder) -> Result<(), ModelError> {
    b.link(LinkSpec::new(BASE_LINK, Inertia::zero()));
    let col = |key: &str, j: usize| t.inertial.col(key, j);
    for j in 0..t.sizes.n {
        let m = col("M", j);
        let h = Vec3::new(col("MX", j), col("MY", j), col("MZ", j));
        if m == 0.0 && h != Vec3::zeros() {
            return Err(r.invalid(
                format!("link {}", j + 1),
                "MX, MY, MZ are not zero but the mass M is zero",
                "give the mass, or zero first moments for a massless link",
            ));
        }
        let (xx, xy, xz, yy, yz, zz) =
            (col("XX", j), col("XY", j), col("XZ", j), col("YY", j), col("YZ", j), col("ZZ", j));
        let i_o = Mat3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz);
        let mut link = LinkSpec::new(format!("link{}", j + 1), Inertia { mass: m, h, i_o });
        link.external_wrench = t.inertial.wrenches[j];
        b.link(link);
    }
    Ok(())
}

/// The kind of frame `j` (index) and its transform `T(ant(j) → j)` at joint value 0:
/// `Rot(z,γ)·Trans(z,b)·Rot(x,α)·Trans(x,d)·Rot(z,θ)·Trans(z,r)` with the joint slot at its offset.
/// Rotation about z commutes with translation along z, so the joint motion `Rot(z, q)` or
/// `Trans(z, q)` can be moved to the end of the transform.
fn frame_transform(t: &Table, j: usize) -> (JointSpecKind, Transform) {
    let f = &t.frames;
    let tz = |v: Real| Transform::from_translation(Vec3::new(0.0, 0.0, v));
    let tx = |v: Real| Transform::from_translation(Vec3::new(v, 0.0, 0.0));
    let rz = |v: Real| Transform::from_rotation(rot_z(v));
    let rx = |v: Real| Transform::from_rotation(rot_x(v));
    let (kind, th, rz_) = match f.sigma[j] {
        0 => (JointSpecKind::Moving(JointKind::Revolute), f.vars[j].offset, f.r[j]),
        1 => (JointSpecKind::Moving(JointKind::Prismatic), f.theta[j], f.vars[j].offset),
        _ => (JointSpecKind::Fixed, f.theta[j], f.r[j]),
    };
    let x = rz(f.gamma[j])
        .compose(&tz(f.b[j]))
        .compose(&rx(f.alpha[j]))
        .compose(&tx(f.d[j]))
        .compose(&rz(th))
        .compose(&tz(rz_));
    (kind, x)
}

/// The link name of frame number `a` (0 = the base).
fn link_name(a: usize) -> String {
    if a == 0 { BASE_LINK.to_string() } else { format!("link{a}") }
}

/// The cut joints `NL+1..=NJ` of a closed-loop file, each closed by frame `NJ + l`
/// (Khalil–Kleinfinger: cut joint `k` on link `ant(k)`, its closing frame `k + B` fixed on link
/// `ant(k + B)`, the two coinciding when the loop is closed).
fn loops(r: &Reader, t: &Table, names: &[String], b: &mut RobotBuilder) -> Result<(), ModelError> {
    let f = &t.frames;
    let (nl, nj) = (t.sizes.n, t.sizes.nj);
    for l in 0..t.sizes.loops() {
        let (k, c) = (nl + l, nj + l);
        for (j, what) in [(k, "cut joint"), (c, "closing frame")] {
            if f.ants[j] > nl {
                return Err(r.invalid(
                    format!("key ant, index {}", j + 1),
                    format!(
                        "the {what} of frame {} hangs on frame {}, which is not a link (1..={nl})",
                        j + 1,
                        f.ants[j]
                    ),
                    "cut joints and their closing frames are placed on links of the tree",
                ));
            }
        }
        let (kind, a_x_joint) = frame_transform(t, k);
        let JointSpecKind::Moving(kind) = kind else {
            return Err(r.invalid(
                format!("key sigma, index {}", k + 1),
                format!("frame {} is a cut joint (NL < {} ≤ NJ) but sigma = 2 (fixed)", k + 1, k + 1),
                "give a cut joint sigma 0 (revolute) or 1 (prismatic)",
            ));
        };
        if f.sigma[c] != 2 {
            return Err(r.invalid(
                format!("key sigma, index {}", c + 1),
                format!(
                    "frame {} closes the loop of cut joint {} and must be fixed, but sigma = {}",
                    c + 1,
                    k + 1,
                    f.sigma[c]
                ),
                "set sigma = 2 for the closing frames NJ+1..NF",
            ));
        }
        if t.inertial.flexible.get(k).copied().flatten().is_some() {
            return Err(r.invalid(
                format!("key eta, index {}", k + 1),
                "a cut joint of a loop is flexible (eta = 1); resgen's elastic joints are tree joints",
                "set eta = 0 for the cut joint",
            ));
        }
        let (_, b_x_frame) = frame_transform(t, c);
        b.loops.push(LoopSpec {
            name: names[k].clone(),
            kind,
            link_a: link_name(f.ants[k]),
            a_x_joint,
            axis: Vec3::z() * f.vars[k].symbol.as_ref().map_or(1.0, |s| s.1),
            link_b: link_name(f.ants[c]),
            b_x_frame,
            actuated: f.mu[k] != 0,
        });
    }
    Ok(())
}

/// One joint per tree frame (`1..=NL`), from `link<ant(j)>` (or `base`) to `link<j>`, in frame
/// order.
fn joints(t: &Table, names: &[String], b: &mut RobotBuilder) {
    let f = &t.frames;
    for j in 0..t.sizes.n {
        let (kind, origin) = frame_transform(t, j);
        let mut js = JointSpec::new(names[j].clone(), kind, link_name(f.ants[j]), format!("link{}", j + 1));
        js.origin = origin;
        js.axis = Vec3::z() * f.vars[j].symbol.as_ref().map_or(1.0, |s| s.1);
        let (ia, fv, fs) = (t.inertial.col("IA", j), t.inertial.col("FV", j), t.inertial.col("FS", j));
        let flexible = t.inertial.flexible.get(j).copied().flatten();
        if let (Some(k), JointSpecKind::Moving(_)) = (flexible, kind) {
            // openSYMORO's flexible joint: the motor (inertia IA, friction FV and FS) drives the
            // link through a spring of stiffness k; the elastic-joint model with a gear ratio of 1.
            let mut e = ElasticJoint::new(k);
            e.rotor_inertia = ia;
            e.motor_viscous_friction = fv;
            e.motor_coulomb_friction = fs;
            b.elastic.push((names[j].clone(), e));
            js.drive = Drive { actuated: f.mu[j] != 0, ..Drive::default() };
            b.joint(js);
            continue;
        }
        if flexible.is_some() {
            b.warnings.push(Warning {
                element: format!("link {}", j + 1),
                message: format!(
                    "eta = 1 for a fixed frame ({}): not a joint, so not flexible; ignored",
                    t.frames.fixed_why(j)
                ),
            });
        }
        if kind == JointSpecKind::Fixed {
            if ia != 0.0 || fv != 0.0 || fs != 0.0 {
                b.warnings.push(Warning {
                    element: format!("link {}", j + 1),
                    message: format!("IA, FV or FS given for a fixed frame ({}): ignored", t.frames.fixed_why(j)),
                });
            }
        } else {
            js.drive = Drive {
                viscous_friction: fv,
                coulomb_friction: fs,
                rotor_inertia: ia,
                gear_ratio: 1.0,
                actuated: f.mu[j] != 0,
            };
            // In a closed loop (Type = 2) the passive joints are solved from the loop closure.
            if f.mu[j] == 0 && t.sizes.loops() == 0 {
                b.warnings.push(Warning {
                    element: format!("joint \"{}\"", names[j]),
                    message: format!(
                        "passive (mu = 0, frame {}): no actuator drives it, so the observers and the simulator give it \
                         no motor torque (eval still reports the torque its motion takes)",
                        j + 1
                    ),
                });
            }
        }
        b.joint(js);
    }
}
