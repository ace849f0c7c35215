//! The hand-written tree (`tests/urdf/tree.urdf`): joint order and kinds, oblique axes, limits
//! and friction, rotated inertials, fixed-joint merging, collision shapes, untrusted names.

use super::*;

/// `Rz(y) Ry(p) Rx(r)` written out element by element (independent of `spatial`).
pub(super) fn rpy(r: Real, p: Real, y: Real) -> Mat3 {
    let (sr, cr) = r.sin_cos();
    let (sp, cp) = p.sin_cos();
    let (sy, cy) = y.sin_cos();
    Mat3::new(
        cy * cp,
        cy * sp * sr - sy * cr,
        cy * sp * cr + sy * sr,
        sy * cp,
        sy * sp * sr + cy * cr,
        sy * sp * cr - cy * sr,
        -sp,
        cp * sr,
        cp * cr,
    )
}

fn tensor(ixx: Real, ixy: Real, ixz: Real, iyy: Real, iyz: Real, izz: Real) -> Mat3 {
    Mat3::new(ixx, ixy, ixz, ixy, iyy, iyz, ixz, iyz, izz)
}

#[test]
fn tree_order_kinds_axes_limits_and_friction() {
    let r = from_str(TREE, "tree.urdf").unwrap();
    assert_eq!(r.name(), "tree");
    assert_eq!(joint_names(&r), ["a_slide", "b_aux", "c_spin", "d_elbow", "z_side"]);
    let kinds: Vec<JointKind> = r.joints().iter().map(|j| j.kind).collect();
    use JointKind::*;
    assert_eq!(kinds, [Prismatic, Revolute, Continuous, Revolute, Revolute]);
    let parents: Vec<Option<usize>> = r.joints().iter().map(|j| j.parent).collect();
    assert_eq!(parents, [None, Some(0), Some(0), Some(2), None]);

    // Oblique axis, normalized; default axis with a warning.
    let s = 0.5f64.sqrt();
    assert!((r.joints()[2].axis - Vec3::new(s, s, 0.0)).norm() < 1e-15);
    assert_eq!(r.joints()[4].axis, Vec3::x());
    assert!(has_warning(&r, &["joint \"z_side\" (line 16)", "no <axis>", "(1, 0, 0)"]), "{:?}", warnings(&r));
    assert!(!has_warning(&r, &["joint \"c_spin\"", "axis"]));

    // Continuous: no limits; prismatic: limits and friction; missing effort stays None.
    assert_eq!(r.joints()[2].limits, None);
    let a = &r.joints()[0];
    let l = a.limits.unwrap();
    assert_eq!((l.lower, l.upper, l.velocity, l.effort), (0.0, 0.5, Some(0.3), Some(100.0)));
    assert_eq!((a.drive.viscous_friction, a.drive.coulomb_friction), (4.5, 1.25));
    assert_eq!(r.joints()[1].limits.unwrap().effort, None);
    assert_eq!(r.joints()[3].drive.viscous_friction, 0.1);
    assert_eq!(r.joints()[3].drive.coulomb_friction, 0.0);

    // The fixed joint mid-chain moves c_spin's placement: b_fixed origin · c_spin origin.
    let b_fixed =
        resgen_runtime::spatial::Transform::new(rpy(0.1, 0.2, std::f64::consts::FRAC_PI_2), Vec3::new(0.2, 0.0, 0.05));
    let p = &r.joints()[2].placement;
    assert!(close(&p.rot, &b_fixed.rot, 1e-15));
    assert!((p.trans - (b_fixed.trans + b_fixed.rot * Vec3::new(0.1, 0.0, 0.0))).norm() < 1e-15);

    // Mimic ignored with a warning; tool is a massless frame on the forearm body.
    assert!(has_warning(&r, &["joint \"b_aux\"", "<mimic joint=\"d_elbow\">", "--lock"]), "{:?}", warnings(&r));
    assert!(has_warning(&r, &["link \"tool\"", "no <inertial>: massless, as the URDF spec says"]));
    assert_eq!(r.body_of_link("tool"), Some(Some(3)));
    assert_eq!(r.body_of_link("bracket"), Some(Some(0)));
    let f = &r.frames()[r.frame_index("bracket").unwrap()];
    assert!(close(&f.body_x_frame.rot, &b_fixed.rot, 1e-15));
    assert_eq!(r.warnings().len(), 3, "{:?}", warnings(&r));
}

#[test]
fn tree_rotated_inertial_is_r_i_rt() {
    let r = from_str(TREE, "tree.urdf").unwrap();
    // arm: yaw 30°, diag(0.1, 0.2, 0.3) in the inertial frame.
    // In the link frame: Ixx = 0.1 cos² + 0.2 sin² = 0.125, Iyy = 0.175, Ixy = (0.1 − 0.2) sin cos.
    let arm = &r.bodies()[2].inertia;
    assert_eq!(r.bodies()[2].name, "arm");
    let ixy = -0.1 * 0.5 * 0.75f64.sqrt();
    let want = Mat3::new(0.125, ixy, 0.0, ixy, 0.175, 0.0, 0.0, 0.0, 0.3);
    assert!(close(&arm.i_com(), &want, 1e-15), "{}", arm.i_com());
    assert!((arm.com().unwrap() - Vec3::new(0.15, 0.0, 0.0)).norm() < 1e-15);
}

#[test]
fn tree_fixed_joint_merges_rotated_inertials_exactly() {
    let r = from_str(TREE, "tree.urdf").unwrap();
    // Body of a_slide = carriage + bracket (through b_fixed), computed by hand with the parallel-axis
    // theorem about the combined centre of mass.
    let (m1, c1) = (2.0, Vec3::new(0.01, 0.02, 0.03));
    let i1 = rpy(0.3, -0.2, 0.5);
    let i1 = i1 * tensor(0.02, 0.001, -0.002, 0.03, 0.0015, 0.04) * i1.transpose();
    let rf = rpy(0.1, 0.2, std::f64::consts::FRAC_PI_2);
    let pf = Vec3::new(0.2, 0.0, 0.05);
    let m2 = 0.5;
    let c2 = pf + rf * Vec3::new(0.05, -0.01, 0.02);
    let r2 = rf * rpy(-0.4, 0.25, 0.1);
    let i2 = r2 * tensor(0.004, -0.0003, 0.0002, 0.005, 0.0001, 0.006) * r2.transpose();
    let m = m1 + m2;
    let c = (c1 * m1 + c2 * m2) / m;
    let shift = |d: Vec3, mass: Real| (Mat3::identity() * d.dot(&d) - d * d.transpose()) * mass;
    let ic = i1 + shift(c1 - c, m1) + i2 + shift(c2 - c, m2);

    let body = &r.bodies()[0];
    assert_eq!(body.name, "carriage");
    assert!((body.inertia.mass - m).abs() < 1e-15);
    assert!((body.inertia.com().unwrap() - c).norm() < 1e-15);
    assert!(close(&body.inertia.i_com(), &ic, 1e-15), "{}\n{}", body.inertia.i_com(), ic);
}

#[test]
fn tree_collision_shapes_and_placements() {
    let r = from_str(TREE, "tree.urdf").unwrap();
    let carriage = &r.bodies()[0].collisions;
    assert_eq!(carriage.len(), 2);
    assert_eq!(carriage[0].link, "carriage");
    assert_eq!(carriage[0].shape, Shape::Cylinder { radius: 0.05, length: 0.2 });
    assert!((carriage[0].body_x_shape.trans - Vec3::new(0.0, 0.0, 0.02)).norm() < 1e-15);
    assert!(close(&carriage[0].body_x_shape.rot, &rpy(0.0, std::f64::consts::FRAC_PI_2, 0.0), 1e-15));
    // The bracket's sphere, seen from the carriage body: b_fixed · (0.1, 0, 0).
    assert_eq!(carriage[1].link, "bracket");
    assert_eq!(carriage[1].shape, Shape::Sphere { radius: 0.03 });
    let rf = rpy(0.1, 0.2, std::f64::consts::FRAC_PI_2);
    let want = Vec3::new(0.2, 0.0, 0.05) + rf * Vec3::new(0.1, 0.0, 0.0);
    assert!((carriage[1].body_x_shape.trans - want).norm() < 1e-15);
    assert_eq!(r.bodies()[2].collisions[0].shape, Shape::Capsule { radius: 0.02, length: 0.3 });
    assert_eq!(
        r.bodies()[3].collisions[0].shape,
        Shape::Mesh { filename: "package://tree/forearm.stl".into(), scale: Vec3::repeat(0.001) }
    );
}

#[test]
fn untrusted_names_are_kept_verbatim() {
    let r = from_str(NAMES, "names.urdf").unwrap();
    assert_eq!(r.name(), "names \"r\"");
    assert_eq!(joint_names(&r), ["fn", "j \"two\" <&>", "関節 三"]);
    assert_eq!(frame_names(&r), ["base \"0\"", "it's a link", "crate::self::fn", "Ünïcödé_リンク"]);
    assert_eq!(r.root_name(), "base \"0\"");
    assert_eq!(r.bodies()[2].name, "Ünïcödé_リンク");
    assert_eq!(r.joint_index("関節 三"), Some(2));
    assert!(r.lock("j \"two\" <&>", 0.5).is_ok());
}

#[test]
fn robot_without_name_takes_the_file_stem() {
    let r = from_str(r#"<robot><link name="a"/></robot>"#, "dir/my_arm.urdf").unwrap();
    assert_eq!(r.name(), "my_arm");
    assert_eq!(r.dof(), 0);
}

#[test]
fn load_description_reads_urdf_files() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/urdf/tree.urdf");
    let options = resgen_runtime::parse::LoadOptions { locks: vec![("b_aux".into(), 0.1)], params: vec![] };
    let r = resgen_runtime::parse::load(path, &options).unwrap();
    assert_eq!(r.dof(), 4);
}
