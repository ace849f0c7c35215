//! URDF parser tests: the real robots in `robots/`, a hand-written tree with every joint kind, untrusted
//! names, every error case with its message, and a mutation property test (no input panics).
//!
//! This file holds the shared fixtures and the real robots; [`tree`] the hand-written tree,
//! [`errors`] every error and warning, [`mutation`] the property test.

mod errors;
mod mutation;
mod robustness;
mod tree;

use proptest::prelude::*;
use resgen_runtime::Robot;
use resgen_runtime::model::{JointKind, Shape};
use resgen_runtime::parse::urdf::{description_from_str, from_str};
use resgen_runtime::spatial::{Mat3, Real, Vec3};

const PANDA: &str = include_str!(concat!(env!("CARGO_MANIFEST_DIR"), "/../robots/panda.urdf"));
const UR5: &str = include_str!(concat!(env!("CARGO_MANIFEST_DIR"), "/../robots/ur5.urdf"));
const PENDULUM: &str = include_str!(concat!(env!("CARGO_MANIFEST_DIR"), "/../robots/double_pendulum.urdf"));
const TREE: &str = include_str!(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/urdf/tree.urdf"));
const NAMES: &str = include_str!(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/urdf/names.urdf"));

fn joint_names(r: &Robot) -> Vec<&str> {
    r.joints().iter().map(|j| j.name.as_str()).collect()
}

fn frame_names(r: &Robot) -> Vec<&str> {
    r.frames().iter().map(|f| f.name.as_str()).collect()
}

fn warnings(r: &Robot) -> Vec<String> {
    r.warnings().iter().map(ToString::to_string).collect()
}

fn has_warning(r: &Robot, parts: &[&str]) -> bool {
    warnings(r).iter().any(|w| parts.iter().all(|p| w.contains(p)))
}

fn close(a: &Mat3, b: &Mat3, tol: Real) -> bool {
    (a - b).abs().max() <= tol
}

// ---------------------------------------------------------------- real robots

#[test]
fn panda_dof_joint_order_frames_and_warnings() {
    let r = from_str(PANDA, "panda.urdf").unwrap();
    assert_eq!(r.dof(), 9);
    let mut expected: Vec<String> = (1..=7).map(|i| format!("panda_joint{i}")).collect();
    expected.push("panda_finger_joint1".into());
    expected.push("panda_finger_joint2".into());
    assert_eq!(joint_names(&r), expected);
    assert_eq!(r.root_name(), "panda_link0");
    assert_eq!(r.joints()[7].kind, JointKind::Prismatic);
    let frames = frame_names(&r);
    for f in ["panda_link0", "panda_link7", "panda_link8", "panda_hand", "panda_hand_tcp", "panda_leftfinger"] {
        assert!(frames.contains(&f), "{f} missing from {frames:?}");
    }
    // Merged links hang from the body of panda_joint7.
    assert_eq!(r.body_of_link("panda_hand_tcp"), Some(Some(6)));
    assert_eq!(r.body_of_link("panda_link0"), Some(None));
    for l in ["panda_link8", "panda_hand_tcp"] {
        assert!(has_warning(&r, &[&format!("link \"{l}\""), "massless"]), "{:?}", warnings(&r));
    }
    assert!(has_warning(&r, &["joint \"panda_finger_joint2\"", "mimic", "independent"]), "{:?}", warnings(&r));
    // Limits, friction.
    let j1 = &r.joints()[0];
    let l = j1.limits.unwrap();
    assert_eq!((l.lower, l.upper, l.velocity, l.effort), (-2.8973, 2.8973, Some(2.175), Some(87.0)));
    assert_eq!(j1.drive.viscous_friction, 0.003);
    assert_eq!(r.joints()[7].drive.viscous_friction, 0.3);
    // Collision meshes are kept, merged links' shapes included.
    let hand = &r.bodies()[6];
    assert!(hand.collisions.iter().any(|c| c.link == "panda_hand" && matches!(c.shape, Shape::Mesh { .. })));
}

#[test]
fn panda_with_locked_fingers_has_seven_dof() {
    let mut d = description_from_str(PANDA, "panda.urdf").unwrap();
    d.lock("panda_finger_joint1", 0.0).unwrap();
    d.lock("panda_finger_joint2", 0.0).unwrap();
    let r = d.build().unwrap();
    assert_eq!(r.dof(), 7);
    assert_eq!(joint_names(&r), (1..=7).map(|i| format!("panda_joint{i}")).collect::<Vec<_>>());
    assert_eq!(r.body_of_link("panda_leftfinger"), Some(Some(6)));
    // 7 moving links + hand + two fingers.
    let full = from_str(PANDA, "panda.urdf").unwrap();
    assert!((r.moving_mass() - full.moving_mass()).abs() < 1e-12);
}

#[test]
fn ur5_dof_joint_order_and_frames() {
    let r = from_str(UR5, "ur5.urdf").unwrap();
    assert_eq!(r.dof(), 6);
    assert_eq!(
        joint_names(&r),
        ["shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint", "wrist_2_joint", "wrist_3_joint"]
    );
    assert_eq!(r.root_name(), "world");
    let frames = frame_names(&r);
    for f in ["world", "base_link", "base", "ee_link", "tool0", "wrist_3_link"] {
        assert!(frames.contains(&f), "{f} missing from {frames:?}");
    }
    assert_eq!(r.body_of_link("tool0"), Some(Some(5)));
    assert_eq!(r.body_of_link("base"), Some(None));
    // Root "world" has no <inertial>: no warning for the root; ee_link and tool0 are massless frames.
    assert!(!warnings(&r).iter().any(|w| w.contains("link \"world\"")), "{:?}", warnings(&r));
    assert!(has_warning(&r, &["link \"tool0\"", "massless"]));
    assert!(has_warning(&r, &["link \"ee_link\"", "massless"]));
    // The 4 kg base_link is fixed to the root.
    assert!((r.root_inertia().mass - 4.0).abs() < 1e-15);
}

#[test]
fn double_pendulum() {
    let r = from_str(PENDULUM, "double_pendulum.urdf").unwrap();
    assert_eq!(r.dof(), 2);
    assert_eq!(joint_names(&r), ["joint1", "joint2"]);
    assert_eq!(r.name(), "2dof_planar");
    assert_eq!(r.joints()[1].parent, Some(0));
    assert_eq!(r.joints()[0].axis, Vec3::x());
    assert_eq!(r.joints()[0].drive.viscous_friction, 0.05);
    let l = r.joints()[0].limits.unwrap();
    assert_eq!((l.lower, l.upper), (0.0, 0.0));
    assert!(r.warnings().is_empty(), "{:?}", warnings(&r));
}
