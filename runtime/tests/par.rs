//! The openSYMORO `.par` importer: syntax, geometry, inertia conventions, symbolic parameters,
//! error reporting, and the YuMi table against its DH twin.

use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI};

use nalgebra::Matrix4;
use proptest::prelude::*;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use resgen_runtime::algorithms::{Data, coriolis, crba, fk, jacobian, rnea};
use resgen_runtime::model::{ChildOrder, Drive, JointKind, JointSpec, JointSpecKind, LinkSpec, RobotBuilder};
use resgen_runtime::parse::{LoadOptions, load, par};
use resgen_runtime::spatial::{Inertia, Mat3, Real, Transform, Vec3, rot_x, rot_z};
use resgen_runtime::{ModelError, Robot};

fn fixture(name: &str) -> String {
    let path = format!("{}/tests/par/{name}", env!("CARGO_MANIFEST_DIR"));
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

fn robot_path(name: &str) -> String {
    format!("{}/../robots/{name}", env!("CARGO_MANIFEST_DIR"))
}

fn parse(text: &str) -> Result<Robot, ModelError> {
    par::from_str(text, "test.par", &[])
}

fn params(p: &[(&str, Real)]) -> Vec<(String, Real)> {
    p.iter().map(|(n, v)| (n.to_string(), *v)).collect()
}

fn err(text: &str) -> String {
    match parse(text) {
        Ok(_) => panic!("expected an error for:\n{text}"),
        Err(e) => e.to_string(),
    }
}

fn max_abs(a: &nalgebra::DMatrix<Real>, b: &nalgebra::DMatrix<Real>) -> Real {
    assert_eq!(a.shape(), b.shape());
    (a - b).abs().max()
}

fn transform_error(a: &Transform, b: &Transform) -> Real {
    (a.rot - b.rot).abs().max().max((a.trans - b.trans).abs().max())
}

/// Compares M, C, g, and the pose and Jacobian of every frame the two robots have in common, on
/// `samples` random states; returns the number of common frames.
fn assert_same_dynamics(a: &Robot, b: &Robot, samples: usize, seed: u64, tol: Real) -> usize {
    assert_eq!(a.dof(), b.dof());
    let n = a.dof();
    let (mut da, mut db) = (Data::new(a), Data::new(b));
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let common: Vec<(usize, usize)> =
        a.frames().iter().enumerate().filter_map(|(i, f)| b.frame_index(&f.name).map(|k| (i, k))).collect();
    let mut worst: Real = 0.0;
    for s in 0..samples {
        let q: Vec<Real> = (0..n).map(|_| rng.random_range(-PI..PI)).collect();
        let qd: Vec<Real> = (0..n).map(|_| rng.random_range(-2.0..2.0)).collect();
        let ma = crba::mass_matrix(a, &mut da, &q).unwrap().clone();
        let mb = crba::mass_matrix(b, &mut db, &q).unwrap().clone();
        let ca = coriolis::coriolis_matrix(a, &mut da, &q, &qd).unwrap().clone();
        let cb = coriolis::coriolis_matrix(b, &mut db, &q, &qd).unwrap().clone();
        let ga = rnea::gravity(a, &mut da, &q).unwrap().clone();
        let gb = rnea::gravity(b, &mut db, &q).unwrap().clone();
        let e = [max_abs(&ma, &mb), max_abs(&ca, &cb), (ga - gb).abs().max()];
        assert!(e.iter().all(|e| *e <= tol), "sample {s}: M, C, g errors {e:?}");
        fk::forward_kinematics(a, &mut da, &q).unwrap();
        fk::forward_kinematics(b, &mut db, &q).unwrap();
        for &(i, k) in &common {
            let name = &a.frames()[i].name;
            let pe = transform_error(&fk::frame_pose(a, &da, i), &fk::frame_pose(b, &db, k));
            let ja = jacobian::frame_jacobian(a, &mut da, i).clone();
            let jb = jacobian::frame_jacobian(b, &mut db, k).clone();
            let je = max_abs(&ja, &jb);
            assert!(pe <= tol && je <= tol, "sample {s}, frame {name}: pose error {pe:e}, Jacobian error {je:e}");
            worst = worst.max(pe).max(je);
        }
        worst = e.iter().fold(worst, |w, e| w.max(*e));
    }
    eprintln!("{} vs {}: worst error {worst:e} over {samples} states", a.name(), b.name());
    common.len()
}

// ---------------------------------------------------------------------------------------------

#[test]
fn yumi_par_and_toml_give_identical_dynamics() {
    let par = load(robot_path("yumi_left.par"), &LoadOptions::default()).unwrap();
    let toml = load(robot_path("yumi_left.toml"), &LoadOptions::default()).unwrap();
    assert_eq!(par.name(), "yumi_left");
    assert!(par.warnings().is_empty(), "{:?}", par.warnings());
    let names: Vec<&str> = par.joints().iter().map(|j| j.name.as_str()).collect();
    assert_eq!(names, ["th1", "th2", "th3", "th4", "th5", "th6", "th7"]);
    let common = assert_same_dynamics(&par, &toml, 64, 20_240_601, 1e-12);
    // base and link1..link7
    assert_eq!(common, 8);
}

#[test]
fn planar_2r_matches_the_closed_form() {
    let robot = par::from_str(&fixture("planar2r.par"), "planar2r.par", &[]).unwrap();
    assert_eq!(robot.name(), "planar2r");
    assert!(robot.warnings().is_empty(), "{:?}", robot.warnings());
    assert_eq!(robot.joint_index("th1"), Some(0));
    assert_eq!(robot.joint_index("th2"), Some(1));
    for f in ["base", "link1", "link2"] {
        assert!(robot.frame_index(f).is_some(), "{f}");
    }
    // Link parameters about the frame origins (par.md 2R, see the fixture's comment).
    let (l1, m2, mx1, mx2, zz1, zz2, g0) = (0.5, 1.0, 0.5, 0.25, 0.225, 0.1125, 9.81);
    let mut data = Data::new(&robot);
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    for _ in 0..50 {
        let q = [rng.random_range(-PI..PI), rng.random_range(-PI..PI)];
        let qd = [rng.random_range(-3.0..3.0), rng.random_range(-3.0..3.0)];
        let (c2, s2) = (q[1].cos(), q[1].sin());
        // M11 = ZZ1 + ZZ2 + m2 l1² + 2 l1 MX2 cos q2, M12 = ZZ2 + l1 MX2 cos q2, M22 = ZZ2.
        let m11 = zz1 + zz2 + m2 * l1 * l1 + 2.0 * l1 * mx2 * c2;
        let m12 = zz2 + l1 * mx2 * c2;
        let m = crba::mass_matrix(&robot, &mut data, &q).unwrap();
        assert!((m[(0, 0)] - m11).abs() < 1e-13 && (m[(0, 1)] - m12).abs() < 1e-13, "{m}");
        assert!((m[(1, 0)] - m12).abs() < 1e-13 && (m[(1, 1)] - zz2).abs() < 1e-13, "{m}");
        // Gravity along −y: U = g0 ((MX1 + m2 l1) sin q1 + MX2 sin(q1 + q2)).
        let g1 = g0 * ((mx1 + m2 * l1) * q[0].cos() + mx2 * (q[0] + q[1]).cos());
        let g2 = g0 * mx2 * (q[0] + q[1]).cos();
        let g = rnea::gravity(&robot, &mut data, &q).unwrap();
        assert!((g[0] - g1).abs() < 1e-12 && (g[1] - g2).abs() < 1e-12, "{g}");
        // Christoffel form with h = −l1 MX2 sin q2.
        let h = -l1 * mx2 * s2;
        let want = [[h * qd[1], h * (qd[0] + qd[1])], [-h * qd[0], 0.0]];
        let c = coriolis::coriolis_matrix(&robot, &mut data, &q, &qd).unwrap();
        for (i, row) in want.iter().enumerate() {
            for (j, w) in row.iter().enumerate() {
                assert!((c[(i, j)] - w).abs() < 1e-12, "C[{i},{j}] = {} vs {w}", c[(i, j)]);
            }
        }
    }
}

#[test]
fn an_inertia_about_the_origin_below_m_c2_is_rejected_not_a_panic() {
    // ZZ about the frame origin below m·c² is a negative inertia about the CoM: the builder's
    // physical-consistency check names the link.
    let text = fixture("planar2r.par")
        .replace("YY = {0.225,0.1125}", "YY = {0,0}")
        .replace("ZZ = {0.225,0.1125}", "ZZ = {0.1,0.05}");
    let e = err(&text);
    assert!(e.contains("link1") && e.contains("positive semi-definite"), "{e}");
}

/// Khalil–Kleinfinger transform written out with 4×4 homogeneous matrices.
fn kk(gamma: Real, b: Real, alpha: Real, d: Real, theta: Real, r: Real) -> Transform {
    let rz = |t: Real| {
        let (s, c) = t.sin_cos();
        Matrix4::new(c, -s, 0., 0., s, c, 0., 0., 0., 0., 1., 0., 0., 0., 0., 1.)
    };
    let rx = |t: Real| {
        let (s, c) = t.sin_cos();
        Matrix4::new(1., 0., 0., 0., 0., c, -s, 0., 0., s, c, 0., 0., 0., 0., 1.)
    };
    let tz = |v: Real| Matrix4::new(1., 0., 0., 0., 0., 1., 0., 0., 0., 0., 1., v, 0., 0., 0., 1.);
    let tx = |v: Real| Matrix4::new(1., 0., 0., v, 0., 1., 0., 0., 0., 0., 1., 0., 0., 0., 0., 1.);
    let m = rz(gamma) * tz(b) * rx(alpha) * tx(d) * rz(theta) * tz(r);
    Transform::new(m.fixed_view::<3, 3>(0, 0).into_owned(), Vec3::new(m[(0, 3)], m[(1, 3)], m[(2, 3)]))
}

fn tree_z() -> Transform {
    Transform::new(Mat3::new(1., 0., 0., 0., 0., -1., 0., 1., 0.), Vec3::new(0.1, 0.2, 0.3))
}

/// The tree fixture built directly: inertias from mass, CoM and inertia about the CoM (the values
/// the fixture's about-origin numbers were computed from), placements from [`kk`] at q = 0.
fn tree_reference() -> Robot {
    let links: [(Real, [Real; 3], [Real; 6]); 6] = [
        (3.0, [0.01, -0.02, 0.15], [0.05, 0.04, 0.02, 0.001, -0.002, 0.0015]),
        (2.0, [0.2, 0.01, -0.03], [0.01, 0.03, 0.03, 0.002, 0.0, -0.001]),
        (1.5, [0.0, 0.05, 0.1], [0.02, 0.02, 0.005, 0.0, 0.001, 0.0]),
        (0.5, [0.03, 0.0, 0.02], [0.001, 0.002, 0.002, 0.0, 0.0, 0.0]),
        (0.8, [0.05, 0.02, 0.0], [0.003, 0.004, 0.005, 0.0005, 0.0, 0.0]),
        (0.4, [0.06, -0.01, 0.02], [0.001, 0.0012, 0.0015, 0.0, 0.0001, 0.0]),
    ];
    let mut b = RobotBuilder::new("tree_reference", "<test>");
    b.order = ChildOrder::Declaration;
    b.world_x_root = tree_z();
    b.gravity = Vec3::new(0.0, 0.0, -9.81);
    b.link(LinkSpec::new("base", Inertia::zero()));
    for (i, (m, c, [xx, yy, zz, xy, xz, yz])) in links.iter().enumerate() {
        let ic = Mat3::new(*xx, *xy, *xz, *xy, *yy, *yz, *xz, *yz, *zz);
        b.link(LinkSpec::new(format!("link{}", i + 1), Inertia::from_com(*m, &Vec3::from(*c), &ic)));
    }
    let rev = JointSpecKind::Moving(JointKind::Revolute);
    let pri = JointSpecKind::Moving(JointKind::Prismatic);
    let joints = [
        ("th1", rev, "base", "link1", kk(0., 0., 0., 0., 0., 0.3), 1.0, (0.01, 0.1, 1.0)),
        ("th2", rev, "link1", "link2", kk(0., 0., -FRAC_PI_2, 0.1, FRAC_PI_2, 0.), 1.0, (0.02, 0.2, 2.0)),
        ("r3", pri, "link1", "link3", kk(PI / 3., 0.05, FRAC_PI_2, 0.05, PI / 6., 0.2), 1.0, (0.03, 0.3, 3.0)),
        ("j4", JointSpecKind::Fixed, "link2", "link4", kk(FRAC_PI_4, 0.1, 0.3, 0.2, -0.4, 0.05), 1.0, (0., 0., 0.)),
        ("th5", rev, "link3", "link5", kk(-0.2, 0.02, -FRAC_PI_4, 0.15, 0.3, 0.07), 1.0, (0.05, 0.5, 5.0)),
        ("th6", rev, "link2", "link6", kk(0., 0., FRAC_PI_2, 0.12, -0.1, 0.), -1.0, (0.06, 0.6, 6.0)),
    ];
    for (name, kind, parent, child, origin, sign, (ia, fv, fs)) in joints {
        let mut j = JointSpec::new(name, kind, parent, child);
        j.origin = origin;
        j.axis = Vec3::z() * sign;
        j.drive = Drive {
            viscous_friction: fv,
            coulomb_friction: fs,
            rotor_inertia: ia,
            gear_ratio: 1.0,
            ..Drive::default()
        };
        b.joint(j);
    }
    b.build().unwrap()
}

#[test]
fn tree_with_fixed_and_prismatic_frames_matches_a_direct_model() {
    let robot = par::from_str(&fixture("tree.par"), "tree.par", &[]).unwrap();
    assert_eq!(robot.name(), "tree6");
    let names: Vec<&str> = robot.joints().iter().map(|j| j.name.as_str()).collect();
    assert_eq!(names, ["th1", "th2", "r3", "th5", "th6"]);
    assert_eq!(robot.joints()[2].kind, JointKind::Prismatic);
    let parents: Vec<Option<usize>> = (0..robot.dof()).map(|i| robot.parent(i)).collect();
    assert_eq!(parents, [None, Some(0), Some(0), Some(2), Some(1)]);
    // The fixed frame 4 is merged into the body of link2 and stays addressable.
    assert_eq!(robot.body_of_link("link4"), Some(Some(1)));
    assert!((robot.gravity() - Vec3::new(0.0, 0.0, -9.81)).norm() < 1e-15, "{}", robot.gravity());
    let d = robot.joints()[3].drive;
    assert_eq!((d.rotor_inertia, d.viscous_friction, d.coulomb_friction, d.gear_ratio), (0.05, 0.5, 5.0, 1.0));
    // Only warning: the passive joint.
    let w: Vec<String> = robot.warnings().iter().map(|w| w.to_string()).collect();
    assert_eq!(w.len(), 1, "{w:?}");
    assert!(w[0].contains("\"th2\"") && w[0].contains("passive"), "{w:?}");

    let reference = tree_reference();
    let common = assert_same_dynamics(&robot, &reference, 50, 99, 1e-12);
    assert_eq!(common, 7);

    // Geometry from the Khalil–Kleinfinger formula with the joint values substituted.
    let mut data = Data::new(&robot);
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for _ in 0..50 {
        let q: Vec<Real> = (0..5).map(|_| rng.random_range(-PI..PI)).collect();
        fk::forward_kinematics(&robot, &mut data, &q).unwrap();
        let t1 = tree_z().compose(&kk(0., 0., 0., 0., q[0], 0.3));
        let t2 = t1.compose(&kk(0., 0., -FRAC_PI_2, 0.1, q[1] + FRAC_PI_2, 0.));
        let t3 = t1.compose(&kk(PI / 3., 0.05, FRAC_PI_2, 0.05, PI / 6., q[2] + 0.2));
        let t4 = t2.compose(&kk(FRAC_PI_4, 0.1, 0.3, 0.2, -0.4, 0.05));
        let t5 = t3.compose(&kk(-0.2, 0.02, -FRAC_PI_4, 0.15, 0.3 + q[3], 0.07));
        let t6 = t2.compose(&kk(0., 0., FRAC_PI_2, 0.12, -q[4] - 0.1, 0.));
        for (name, want) in [("link1", t1), ("link2", t2), ("link3", t3), ("link4", t4), ("link5", t5), ("link6", t6)] {
            let i = robot.frame_index(name).unwrap();
            let e = transform_error(&fk::frame_pose(&robot, &data, i), &want);
            assert!(e < 1e-12, "{name}: {e:e}");
        }
    }
}

#[test]
fn missing_parameters_are_named_and_can_be_supplied() {
    let text = fixture("symbolic.par");
    let e = par::from_str(&text, "sym.par", &[]).unwrap_err().to_string();
    assert!(e.contains("key d, index 3") && e.contains("`D3`") && e.contains("--param D3=VALUE"), "{e}");
    assert!(e.contains("G3") && e.contains("--param G3=VALUE"), "{e}");
    assert!(!e.contains("FX3"), "external wrench symbols need no value: {e}");

    let e = par::from_str(&text, "sym.par", &params(&[("D3", 0.45)])).unwrap_err().to_string();
    assert!(e.contains("key G, index 3") && e.contains("`G3`") && e.contains("--param G3=VALUE"), "{e}");
    assert!(!e.contains("D3"), "{e}");

    let robot = par::from_str(&text, "sym.par", &params(&[("D3", 0.45), ("G3", -9.81)])).unwrap();
    let numeric = text.replace("D3}", "0.45}").replace("G3}", "-9.81}");
    let reference = par::from_str(&numeric, "num.par", &[]).unwrap();
    assert_same_dynamics(&robot, &reference, 10, 5, 0.0);
    // The external wrench symbols without a value are reported (and taken as 0).
    assert!(robot.warnings().iter().any(|w| w.to_string().contains("FX = FX3")), "{:?}", robot.warnings());

    // Through the loader, as `--param` does.
    let options = LoadOptions { locks: vec![], params: params(&[("D3", 0.45), ("G3", -9.81), ("unused", 1.0)]) };
    let dir = std::env::temp_dir().join(format!("resgen_par_test_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("sym.par");
    std::fs::write(&path, &text).unwrap();
    let loaded = load(&path, &options).unwrap();
    std::fs::remove_dir_all(&dir).ok();
    assert!(loaded.warnings().iter().any(|w| w.to_string().contains("--param unused")), "{:?}", loaded.warnings());
    assert_eq!(loaded.joints()[2].placement, robot.joints()[2].placement);
}

#[test]
fn symbols_in_joint_slots() {
    let base = fixture("planar2r.par");
    // A constant in a revolute joint's theta fixes the frame at that angle (as SYMORO+ reads it):
    // the robot is the one with a moving `th2 + 0.3` locked at th2 = 0, and a warning says how to
    // write that moving joint.
    let warned = |r: &Robot, element: &str, says: &[&str]| {
        r.warnings().iter().any(|w| w.element == element && says.iter().all(|s| w.message.contains(s)))
    };
    let fixed = parse(&base.replace("theta = {th1,th2}", "theta = {th1,0.3}")).unwrap();
    let moving = parse(&base.replace("theta = {th1,th2}", "theta = {th1,th2 + 0.3}")).unwrap();
    assert_eq!((fixed.dof(), moving.dof(), moving.joints()[1].name.as_str()), (1, 2, "th2"));
    assert_same_dynamics(&fixed, &moving.lock("th2", 0.0).unwrap(), 10, 7, 1e-14);
    assert!(
        warned(&fixed, "key theta, index 2", &["`0.3` is a constant", "frame 2 is fixed at θ = 0.3", "`th2 + 0.3`"]),
        "{:?}",
        fixed.warnings()
    );
    assert!(!warned(&moving, "key theta, index 2", &["fixed"]), "{:?}", moving.warnings());
    // A negative constant, a constant from --param, and a prismatic joint's constant r.
    let r = parse(&base.replace("theta = {th1,th2}", "theta = {th1,-pi/4}")).unwrap();
    assert!(warned(&r, "key theta, index 2", &["`th2 - pi/4`"]), "{:?}", r.warnings());
    let r = par::from_str(&base.replace("theta = {th1,th2}", "theta = {th1,A}"), "t.par", &params(&[("A", 0.25)]));
    let r = r.unwrap();
    assert_eq!(r.dof(), 1);
    assert!(warned(&r, "key theta, index 2", &["(--param A)", "θ = 0.25", "`th2 + A`"]), "{:?}", r.warnings());
    let prismatic = base.replace("sigma = {0,0}", "sigma = {0,1}").replace("theta = {th1,th2}", "theta = {th1,0}");
    let r = parse(&prismatic.replace("r = {0,0}", "r = {0,0.1}")).unwrap();
    assert_eq!(r.dof(), 1);
    assert!(warned(&r, "key r, index 2", &["fixed at r = 0.1", "`r2 + 0.1`"]), "{:?}", r.warnings());
    // A joint slot left out (no theta key) is a moving joint, as openSYMORO's default `th<j>`.
    let r = parse(&base.replace("theta = {th1,th2}\n", "")).unwrap();
    assert_eq!(r.dof(), 2);
    // Offsets, reversed variables.
    let r = parse(&base.replace("theta = {th1,th2}", "theta = {th1 - pi/2, -q2 + 2*pi/3}")).unwrap();
    assert_eq!((r.joints()[0].name.as_str(), r.joints()[1].name.as_str()), ("th1", "q2"));
    assert!((r.joints()[0].placement.rot - rot_z(-FRAC_PI_2)).abs().max() < 1e-15);
    assert!((r.joints()[1].placement.rot - rot_z(2.0 * PI / 3.0)).abs().max() < 1e-15);
    assert_eq!(r.joints()[1].axis, -Vec3::z());
    // A parameter in the joint slot alongside the variable.
    let text = base.replace("theta = {th1,th2}", "theta = {th1,th2 + OFF}");
    let e = err(&text);
    assert!(e.contains("key theta, index 2") && e.contains("OFF"), "{e}");
    let r = par::from_str(&text, "t.par", &params(&[("OFF", 0.25)])).unwrap();
    assert!((r.joints()[1].placement.rot - rot_z(0.25)).abs().max() < 1e-15);
    // Unsupported uses of joint variables.
    let e = err(&base.replace("theta = {th1,th2}", "theta = {th1,2*th2}"));
    assert!(e.contains("key theta, index 2") && e.contains("coefficient 2"), "{e}");
    let e = err(&base.replace("theta = {th1,th2}", "theta = {th1,th1}"));
    assert!(e.contains("frame 2") && e.contains("th1"), "{e}");
    let e = err(&base.replace("d = {0,0.5}", "d = {0,th1}"));
    assert!(e.contains("key d, index 2") && e.contains("joint variable of frame 1"), "{e}");
    let e = err(&base.replace("d = {0,0.5}", "d = {0,L*L}"));
    assert!(e.contains("key d, index 2") && e.contains("`L`"), "{e}");
    // A prismatic joint's variable is r; a symbol in its theta is a parameter.
    let e = err(&base.replace("sigma = {0,0}", "sigma = {0,1}"));
    assert!(e.contains("key theta, index 2") && e.contains("--param th2=VALUE"), "{e}");
    let r = parse(
        &base
            .replace("sigma = {0,0}", "sigma = {0,1}")
            .replace("theta = {th1,th2}", "theta = {th1,0}")
            .replace("r = {0,0}", "r = {0,r2}"),
    )
    .unwrap();
    assert_eq!((r.joints()[1].name.as_str(), r.joints()[1].kind), ("r2", JointKind::Prismatic));
}

#[test]
fn expressions_comments_and_old_spellings() {
    let base = fixture("planar2r.par");
    let values = [
        ("pi", PI),
        ("Pi/4", FRAC_PI_4),
        ("-pi/2", -FRAC_PI_2),
        ("2*pi/3", 2.0 * PI / 3.0),
        ("-(pi/2 - 0.5) * 2", -(FRAC_PI_2 - 0.5) * 2.0),
        ("1.5e-1 + 2^-1", 0.65),
        ("atan2(1, 1)", FRAC_PI_4),
        ("sqrt(2)/2", 2f64.sqrt() / 2.0),
        ("+.25", 0.25),
        // openSYMORO writes Python's power operator.
        ("0.5**2 + 2**-1", 0.75),
        ("-2**2 / 8", -0.5),
    ];
    for (text, want) in values {
        let r = parse(&base.replace("alpha = {0,0}", &format!("alpha = {{0, {text}}}"))).unwrap();
        let got = r.joints()[1].placement.rot;
        assert!((got - rot_x(want)).abs().max() < 1e-15, "{text}: {got}");
    }
    let reference = parse(&base).unwrap();
    let old = base
        .replace("ant =", "Ant =")
        .replace("sigma =", "Sigma =")
        .replace("mu =", "Mu =")
        .replace("b =", "B =")
        .replace("alpha =", "Alpha =")
        .replace("theta =", "Theta =")
        .replace("\nr =", "\nR =")
        .replace("d = {0,0.5}", "d = {0, (* nested (* comment *) *) 0.5\n}")
        .replace("NF = 2", "NF = 2 (* trailing comment *)");
    let r = parse(&old).unwrap();
    assert!(r.warnings().is_empty(), "{:?}", r.warnings());
    assert_same_dynamics(&r, &reference, 5, 1, 0.0);
    // The same key in two spellings.
    let e = err(&base.replace("alpha = {0,0}", "alpha = {0,0}\nAlpha = {0,0}"));
    assert!(e.contains("given twice"), "{e}");
    // Unknown keys and passive joints are warnings.
    let r = parse(&base.replace("mu = {1,1}", "mu = {1,0}\nfoo = {0,0}")).unwrap();
    let w: Vec<String> = r.warnings().iter().map(|w| w.to_string()).collect();
    assert!(w.iter().any(|w| w.contains("key foo") && w.contains("unknown")), "{w:?}");
    assert!(w.iter().any(|w| w.contains("\"th2\"") && w.contains("passive")), "{w:?}");
    // Missing optional keys default with a warning.
    let r = parse(&base.replace("gamma = {0,0}\n", "").replace("IA = {0,0}\n", "")).unwrap();
    assert!(r.warnings().iter().any(|w| w.message.contains("gamma, IA")), "{:?}", r.warnings());
}

#[test]
fn malformed_or_unsupported_files_are_errors() {
    let base = fixture("planar2r.par");
    let cases: Vec<(String, &[&str])> = vec![
        (base.replace("ant = {0,1}", "ant = {0,1"), &["line 9", "expected `,` or `}` in the list of `ant`"]),
        (base.replace("G = {0,-9.81,0}\nZ = {1,0,0,0,0,1,0,0,0,0,1,0,0,0,0,1}", "G = {0,-9.81,0"), &["not closed"]),
        (base.replace("ant = {0,1}", "ant = 0,1}"), &["unexpected `,` after the value of `ant`"]),
        (base.replace("ant = {0,1}", "ant = {0,1}}"), &["without an opening `{`"]),
        (base.replace("ant = {0,1}", "ant = {0,{1}}"), &["nested lists"]),
        (format!("{base}(* not closed"), &["unterminated comment"]),
        (base.replace("Type = 0", "Type = 0 *)"), &["never opened"]),
        (base.replace("d = {0,0.5}", "d = {0,0.5.1}"), &["malformed number `0.5.1`"]),
        (base.replace("d = {0,0.5}", "d = {0,0.5x}"), &["malformed number `0.5x`"]),
        (base.replace("d = {0,0.5}", "d = {0,1e}"), &["malformed number `1e`"]),
        (base.replace("d = {0,0.5}", "d = {0,1e999}"), &["key d, index 2", "not a finite number"]),
        (base.replace("d = {0,0.5}", "d = {0,1/0}"), &["division by zero"]),
        (base.replace("d = {0,0.5}", "d = {0,#}"), &["unexpected character `#`"]),
        (base.replace("d = {0,0.5}", "d = {0,}"), &["expected a value"]),
        (base.replace("d = {0,0.5}", "d = {0,foo(1)}"), &["unknown function `foo`"]),
        (base.replace("d = {0,0.5}", &format!("d = {{0,{}0.5{}}}", "(".repeat(500), ")".repeat(500))), &["too deeply"]),
        (base.replace("NL = 2\n", ""), &["key NL", "missing"]),
        (base.replace("NJ = 2\n", ""), &["key NJ", "missing"]),
        (base.replace("NL = 2", "NL = two"), &["key NL", "not an integer"]),
        (base.replace("NL = 2", "NL = {2}"), &["key NL", "single value"]),
        (base.replace("NL = 2", "NL = 0"), &["key NL", "out of range"]),
        (base.replace("XX = {0,0}", "XX = {0,0,0}"), &["key XX", "3 value(s)", "NL = 2"]),
        (base.replace("theta = {th1,th2}", "theta = {th1}"), &["key theta", "1 value(s)", "NF = 2"]),
        (base.replace("NF = 2", "NF = 3"), &["key NF"]),
        (base.replace("Type = 0", "Type = 2"), &["key Type", "closed loop", "no cut joint"]),
        (base.replace("NJ = 2", "NJ = 3"), &["key NJ", "cut joint", "Type is not 2"]),
        (base.replace("Type = 0", "Type = 0\nis_floating = True"), &["key is_floating", "fixed-base"]),
        (base.replace("Type = 0", "Type = 0\nis_mobile = 1"), &["key is_mobile", "fixed-base"]),
        (format!("{base}W0 = {{0,0,0}}\nVP0 = {{0,0,1}}\n"), &["key VP0", "fixed"]),
        (base.replace("Z = {1,0,0,0,", "Z = {2,0,0,0,"), &["key Z", "rigid"]),
        (base.replace("Z = {1,0,0,0,", "Z = {1,0,0,"), &["key Z", "15 value(s)"]),
        (base.replace("sigma = {0,0}", "sigma = {0,3}"), &["key sigma, index 2", "joint type"]),
        (base.replace("sigma = {0,0}", "sigma = {0,0.5}"), &["key sigma, index 2", "not an integer"]),
        (base.replace("mu = {1,1}", "mu = {1,2}"), &["key mu, index 2"]),
        (base.replace("ant = {0,1}", "ant = {0,2}"), &["key ant, index 2", "antecedent"]),
        (base.replace("ant = {0,1}", "ant = {1,0}"), &["key ant, index 1", "antecedent"]),
        (base.replace("M = {2.0,1.0}", "M = {2.0,-1.0}"), &["link2", "negative"]),
        (base.replace("M = {2.0,1.0}", "M = {0,1.0}"), &["link 1", "mass M is zero"]),
        (base.replace("FV = {0,0}", "FV = {0,-1}"), &["th2", "negative"]),
    ];
    for (text, needles) in cases {
        let e = match parse(&text) {
            Ok(_) => panic!("no error for needles {needles:?}"),
            Err(e) => e.to_string(),
        };
        for n in needles {
            assert!(e.contains(n), "`{n}` not in: {e}");
        }
        assert!(e.starts_with("test.par: "), "{e}");
    }
}

const MUTATION_CHARS: &[char] =
    &['{', '}', '(', ')', '*', ',', '=', '-', '+', '/', '^', '.', '0', '1', '9', 'e', 'x', 'p', 'i', ' ', '\n'];
const MUTATION_SNIPPETS: &[&str] = &[
    "(*",
    "*)",
    "{",
    "}",
    "th1",
    "D3",
    "1e999",
    "-",
    "pi/0",
    "()",
    "2^2000",
    "sqrt(-1)",
    "NL = 99999999999\n",
    "NL = 5\n",
    "ant = {0,0}\n",
    "sigma = {2,2}\n",
    "M = {0,0}\n",
    "Type = 2\n",
    "Z = {0}\n",
    "atan2(1)",
    "é",
];

fn mutate(base: &str, ops: &[(usize, u8, usize)]) -> String {
    let mut s: Vec<char> = base.chars().collect();
    for &(pos, op, k) in ops {
        let p = pos % (s.len() + 1);
        match op {
            0 if p < s.len() => {
                s.remove(p);
            }
            1 => s.insert(p, MUTATION_CHARS[k % MUTATION_CHARS.len()]),
            2 if p < s.len() => s[p] = MUTATION_CHARS[k % MUTATION_CHARS.len()],
            3 => {
                let snippet = MUTATION_SNIPPETS[k % MUTATION_SNIPPETS.len()];
                for (i, c) in snippet.chars().enumerate() {
                    s.insert(p + i, c);
                }
            }
            _ => {
                // Delete a whole line.
                let start = s[..p].iter().rposition(|c| *c == '\n').map_or(0, |i| i + 1);
                let end = s[p..].iter().position(|c| *c == '\n').map_or(s.len(), |i| p + i + 1);
                s.drain(start..end);
            }
        }
    }
    s.into_iter().collect()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(600))]

    #[test]
    fn mutated_files_never_panic(ops in prop::collection::vec((0usize..4000, 0u8..5, 0usize..64), 1..10)) {
        let text = mutate(&fixture("tree.par"), &ops);
        let _ = par::from_str(&text, "mutated.par", &params(&[("D3", 0.1)]));
        let text = mutate(&fixture("planar2r.par"), &ops);
        let _ = par::from_str(&text, "mutated.par", &[]);
    }

    #[test]
    fn arbitrary_text_never_panics(text in "[ -~\n]{0,300}") {
        let _ = par::from_str(&text, "garbage.par", &[]);
    }
}

#[test]
fn latin1_files_are_read_with_a_warning() {
    // SYMORO+ files are Latin-1: an accented comment (é = 0xE9) is not valid UTF-8.
    let utf8 = fixture("planar2r.par");
    let mut bytes = b"(* mod\xe8le plan \xe0 deux articulations *)\n".to_vec();
    bytes.extend_from_slice(utf8.as_bytes());
    assert!(String::from_utf8(bytes.clone()).is_err());
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("planar2r.par");
    std::fs::write(&path, &bytes).unwrap();
    let r = load(&path, &LoadOptions::default()).unwrap();
    let w: Vec<String> = r.warnings().iter().map(|w| w.to_string()).collect();
    assert!(w.iter().any(|w| w.contains("Latin-1") && w.contains("planar2r.par")), "{w:?}");
    assert_same_dynamics(&r, &parse(&utf8).unwrap(), 5, 2, 0.0);
    // A UTF-8 file gets no such warning.
    std::fs::write(&path, utf8.as_bytes()).unwrap();
    let r = load(&path, &LoadOptions::default()).unwrap();
    assert!(r.warnings().iter().all(|w| !w.message.contains("Latin-1")));
}

#[test]
fn flexible_joints_become_elastic_joints() {
    use resgen_runtime::model::elastic::ElasticRobot;
    let base = fixture("planar2r.par");
    let flexible = base
        .replace("IA = {0,0}", "IA = {0.05,0.02}")
        .replace("FV = {0,0}", "FV = {0.3,0.1}")
        .replace("mu = {1,1}", "mu = {1,1}\neta = {1,1}\nk = {500,300}");
    let r = parse(&flexible).unwrap();
    assert!(r.warnings().is_empty(), "{:?}", r.warnings());
    // The motor is behind the spring: no rotor inertia or friction on the link side.
    assert!(r.joints().iter().all(|j| j.drive.rotor_inertia == 0.0 && j.drive.viscous_friction == 0.0));
    let params = r.elastic_params();
    assert_eq!(params.len(), 2);
    assert_eq!((params[0].0.as_str(), params[0].1.stiffness), ("th1", 500.0));
    assert_eq!(
        (params[1].1.stiffness, params[1].1.rotor_inertia, params[1].1.motor_viscous_friction),
        (300.0, 0.02, 0.1)
    );
    let elastic = ElasticRobot::from_robot(&r).unwrap().expect("elastic");
    assert_eq!((elastic.motor_inertia(0), elastic.motor_inertia(1)), (0.05, 0.02));
    // The link side is the rigid 2R with the same inertial parameters.
    assert_same_dynamics(elastic.robot(), &parse(&base).unwrap(), 5, 3, 1e-15);
    // eta = 0 everywhere is the rigid robot, with its IA on the joints.
    let rigid = parse(
        &base.replace("IA = {0,0}", "IA = {0.05,0.02}").replace("mu = {1,1}", "mu = {1,1}\neta = {0,0}\nk = {0,0}"),
    )
    .unwrap();
    assert!(rigid.elastic_params().is_empty());
    assert_eq!(rigid.joints()[0].drive.rotor_inertia, 0.05);
    // Errors name the key and index.
    for (edit, says) in [
        ("eta = {1,1}", "no key k"),
        ("eta = {1,1}\nk = {500,0}", "key k, index 2"),
        ("eta = {2,0}\nk = {1,1}", "key eta, index 1"),
        ("eta = {1,0}\nk = {500,0}", "every moving joint elastic"),
        ("eta = {1}\nk = {1}", "NJ = 2"),
    ] {
        let e = err(&base.replace("mu = {1,1}", &format!("mu = {{1,1}}\n{edit}")));
        assert!(e.contains(says), "{edit}: {e}");
    }
}

#[test]
fn a_joint_slot_with_a_parameter_names_the_parameter_not_the_joint_variable() {
    let base = fixture("planar2r.par");
    let e = err(&base.replace("theta = {th1,th2}", "theta = {th1,-a + th2}"));
    assert!(e.contains("key theta, index 2") && e.contains("`th2` is the joint variable"), "{e}");
    assert!(e.contains("--param a=VALUE") && !e.contains("--param th2"), "{e}");
    // Without a symbol named after the frame, the hint does not guess.
    let e = err(&base.replace("theta = {th1,th2}", "theta = {th1,-a + b}"));
    assert!(e.contains("keep the joint variable symbolic") && !e.contains("is the joint variable"), "{e}");
    // And with a value for the parameter the slot is the joint variable plus an offset.
    let r =
        par::from_str(&base.replace("theta = {th1,th2}", "theta = {th1,-a + th2}"), "t.par", &params(&[("a", 0.25)]))
            .unwrap();
    assert_eq!(r.joint_index("th2"), Some(1));
}

#[test]
fn the_floating_base_hint_leads_to_a_file_that_loads() {
    let base = fixture("planar2r.par");
    // openSYMORO's floating-base form: every per-link list starts with the base (link 0).
    let keys = ["XX", "XY", "XZ", "YY", "YZ", "ZZ", "MX", "MY", "MZ", "M", "IA", "FV", "FS"];
    let mut floating = base.replace("Type = 0", "Type = 0\nis_floating = 1");
    for k in keys {
        floating = floating.replace(&format!("\n{k} = {{"), &format!("\n{k} = {{0.5,"));
    }
    let e = err(&floating);
    assert!(e.contains("is_floating = 0") && e.contains("delete the first value of every per-link list"), "{e}");
    // Doing what it says gives the fixed-base robot.
    let mut fixed = floating.replace("is_floating = 1", "is_floating = 0");
    for k in keys {
        fixed = fixed.replace(&format!("\n{k} = {{0.5,"), &format!("\n{k} = {{"));
    }
    assert_same_dynamics(&parse(&fixed).unwrap(), &parse(&base).unwrap(), 3, 4, 0.0);
}

#[test]
fn many_missing_symbols_are_named_once_and_point_to_a_parameter_file() {
    let base = fixture("planar2r.par");
    let text = base.replace("d = {0,0.5}", "d = {P1,P2}").replace("b = {0,0}", "b = {P3,P4}");
    let e = parse(&text).unwrap_err().to_string();
    for p in ["P1", "P2", "P3", "P4"] {
        assert_eq!(e.matches(p).count(), 1, "{p} in {e}");
    }
    assert!(e.contains("--param-file FILE") && e.contains("4 symbols"), "{e}");
}

#[test]
fn parameter_files_are_read_and_bad_lines_named() {
    let dir = tempfile::tempdir().unwrap();
    let write = |text: &str| {
        let p = dir.path().join("p.params");
        std::fs::write(&p, text).unwrap();
        p
    };
    let p = write("\u{feff}# lengths\nD3 = 0.45\n\nG3=-9.81 # gravity\n");
    let params = resgen_runtime::parse::read_param_file(&p).unwrap();
    assert_eq!(params, vec![("D3".to_string(), 0.45), ("G3".to_string(), -9.81)]);
    // The values load the symbolic file as --param does.
    let robot = par::from_str(&fixture("symbolic.par"), "sym.par", &params).unwrap();
    let flags =
        par::from_str(&fixture("symbolic.par"), "sym.par", &self::params(&[("D3", 0.45), ("G3", -9.81)])).unwrap();
    assert_same_dynamics(&robot, &flags, 3, 6, 0.0);
    for (text, says) in [
        ("D3 0.45\n", "line 1"),
        ("D3 = 0.45\n3x = 1\n", "line 2"),
        ("D3 = nan\n", "line 1: D3"),
        ("D3 = 1\nD3 = 2\n", "given twice"),
        ("D3 = 0.4 5\n", "not a finite number"),
    ] {
        let e = resgen_runtime::parse::read_param_file(write(text)).unwrap_err().to_string();
        assert!(e.contains("p.params") && e.contains(says), "{text:?}: {e}");
    }
}

#[test]
fn closed_loop_structure_errors_name_the_frame_at_fault() {
    // A closed loop over the 2R arm: cut joint 3 on link 2, closing frame 4 on the base.
    let base = fixture("planar2r.par")
        .replace("Type = 0", "Type = 2")
        .replace("NJ = 2", "NJ = 3")
        .replace("NF = 2", "NF = 4")
        .replace("ant = {0,1}", "ant = {0,1,2,0}")
        .replace("sigma = {0,0}", "sigma = {0,0,0,2}")
        .replace("mu = {1,1}", "mu = {1,0,0,0}")
        .replace("gamma = {0,0}", "gamma = {0,0,0,0}")
        .replace("b = {0,0}", "b = {0,0,0,0}")
        .replace("alpha = {0,0}", "alpha = {0,0,0,0}")
        .replace("d = {0,0.5}", "d = {0,0.5,0.5,0.6}")
        .replace("theta = {th1,th2}", "theta = {th1,th2,th3,0}")
        .replace("r = {0,0}", "r = {0,0,0,0}");
    let closed = |text: &str| par::from_str_closed_loop(text, "test.par", &[]).map(|_| ()).map_err(|e| e.to_string());
    assert_eq!(closed(&base), Ok(()));
    for (text, needles) in [
        (
            base.replace("sigma = {0,0,0,2}", "sigma = {0,0,2,2}")
                .replace("theta = {th1,th2,th3,0}", "theta = {th1,th2,0,0}"),
            &["sigma, index 3", "cut joint"][..],
        ),
        (
            base.replace("sigma = {0,0,0,2}", "sigma = {0,0,0,0}")
                .replace("theta = {th1,th2,th3,0}", "theta = {th1,th2,th3,th4}"),
            &["sigma, index 4", "must be fixed"],
        ),
        (base.replace("mu = {1,0,0,0}", "mu = {1,0,1,0}"), &["cut joint \"th3\"", "actuated"]),
        (base.replace("mu = {1,0,0,0}", "mu = {0,0,0,0}"), &["no joint is active"]),
        (base.replace("NF = 4", "NF = 3"), &["key NF", "NF = 2·NJ − NL = 4"]),
        (base.replace("NJ = 3", "NJ = 5"), &["key NJ", "NL ≤ NJ ≤ 2·NL"]),
    ] {
        let e = closed(&text).unwrap_err();
        for n in needles {
            assert!(e.contains(n), "`{n}` not in: {e}");
        }
    }
    // The open-tree reader refuses it for what it is, naming the cut joint.
    let e = parse(&base).unwrap_err().to_string();
    assert!(e.contains("closed-loop structure") && e.contains("th3"), "{e}");
}
