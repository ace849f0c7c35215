//! The sidecar file's errors name the file, the table and the field.

use resgen_runtime::parse::{LoadOptions, elastic, load};

fn ur5() -> resgen_runtime::Robot {
    load(concat!(env!("CARGO_MANIFEST_DIR"), "/../robots/ur5.urdf"), &LoadOptions::default()).unwrap()
}

const JOINTS: [&str; 6] =
    ["shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint", "wrist_2_joint", "wrist_3_joint"];

fn every_joint(extra: &str) -> String {
    let mut s = String::new();
    for j in JOINTS {
        s.push_str(&format!("[joint.{j}]\nstiffness = 1000\n"));
        if j == "elbow_joint" {
            s.push_str(extra);
            s.push('\n');
        }
    }
    s
}

fn error(text: &str) -> String {
    let robot = ur5();
    let params = match elastic::params_from_str(text, "e.toml", &robot) {
        Ok(p) => p,
        Err(e) => return e.to_string(),
    };
    match resgen_runtime::model::elastic::ElasticRobot::new(robot, &params, "e.toml") {
        Ok(_) => panic!("accepted:\n{text}"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn a_valid_file_reads_with_defaults() {
    let robot = ur5();
    let p = elastic::params_from_str(&every_joint("gear_ratio = 100\nrotor_inertia = 1e-4"), "e.toml", &robot).unwrap();
    assert_eq!(p.len(), 6);
    assert_eq!(p[2].0, "elbow_joint");
    assert_eq!((p[2].1.gear_ratio, p[2].1.rotor_inertia, p[2].1.damping), (100.0, 1e-4, 0.0));
    assert_eq!(p[0].1.gear_ratio, 1.0);
}

#[test]
fn errors_name_the_file_table_and_field() {
    let cases = [
        (every_joint("stifness = 3"), "[joint.elbow_joint]: stifness"),
        (every_joint("damping = -1"), "[joint.elbow_joint]: damping"),
        (every_joint("gear_ratio = 0"), "[joint.elbow_joint]: gear_ratio"),
        (every_joint("rotor_mass = nan"), "[joint.elbow_joint]: rotor_mass"),
        (every_joint("rotor_axis = [0, 0, 0]"), "[joint.elbow_joint]: rotor_axis"),
        (every_joint("rotor_xyz = [0, 0]"), "[joint.elbow_joint]: rotor_xyz"),
        (every_joint("damping = \"high\""), "[joint.elbow_joint]: damping"),
        (every_joint("") + "[joint.elbow]\nstiffness = 1\n", "[joint.elbow]"),
        ("gravity = 1\n".to_string() + &every_joint(""), "unknown key \"gravity\""),
        ("[joint.shoulder_pan_joint]\nstiffness = 10\n".to_string(), "5 moving joint(s) have no elastic parameters"),
        (
            every_joint("").replace("[joint.wrist_3_joint]\nstiffness = 1000", "[joint.wrist_3_joint]\ndamping = 1"),
            "[joint.wrist_3_joint]: stiffness",
        ),
        ("[joint.shoulder_pan_joint\n".to_string(), "e.toml"),
    ];
    for (text, want) in cases {
        let e = error(&text);
        assert!(e.starts_with("e.toml"), "{e}");
        assert!(e.contains(want), "{want:?} not in: {e}");
    }
}

#[test]
fn a_locked_joint_s_table_is_a_warning() {
    let robot = load(
        concat!(env!("CARGO_MANIFEST_DIR"), "/../robots/ur5.urdf"),
        &LoadOptions { locks: vec![("wrist_3_joint".into(), 0.0)], params: vec![] },
    )
    .unwrap();
    let params = elastic::params_from_str(&every_joint(""), "e.toml", &robot).unwrap();
    let e = resgen_runtime::model::elastic::ElasticRobot::new(robot, &params, "e.toml").unwrap();
    assert_eq!(e.dof(), 5);
    assert_eq!(e.warnings().len(), 1);
    assert!(e.warnings()[0].element.contains("[joint.wrist_3_joint]"), "{:?}", e.warnings());
}
