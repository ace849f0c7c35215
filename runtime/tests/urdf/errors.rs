//! Every error case with its message, and the warnings.

use super::tree::rpy;
use super::*;

/// A URDF with two links `a`, `b` and one joint `j` made of the given pieces.
fn pair(a_inertial: &str, joint_type: &str, joint_body: &str) -> String {
    format!(
        r#"<?xml version="1.0"?>
<robot name="t">
  <link name="a">{a_inertial}</link>
  <link name="b">
    <inertial><mass value="1"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial>
  </link>
  <joint name="j" type="{joint_type}">
    <parent link="a"/>
    <child link="b"/>
    {joint_body}
  </joint>
</robot>
"#
    )
}

const LIMIT: &str = r#"<limit lower="-1" upper="1" effort="1" velocity="1"/>"#;

fn revolute(extra: &str) -> String {
    pair("", "revolute", &format!("<axis xyz=\"0 0 1\"/>{LIMIT}{extra}"))
}

fn with_inertia(mass: &str, inertia: &str) -> String {
    pair(
        &format!(r#"<inertial><mass value="{mass}"/><inertia {inertia}/></inertial>"#),
        "revolute",
        &format!("<axis xyz=\"0 0 1\"/>{LIMIT}"),
    )
}

/// The error message of `from_str`, which must name the file.
#[track_caller]
fn err(text: &str) -> String {
    let e = from_str(text, "bad.urdf").map(|_| ()).unwrap_err().to_string();
    assert!(e.starts_with("bad.urdf: "), "{e}");
    e
}

#[track_caller]
fn assert_err(text: &str, parts: &[&str]) {
    let e = err(text);
    for p in parts {
        assert!(e.contains(p), "{p:?} not in: {e}");
    }
}

#[test]
fn the_helper_urdf_is_valid() {
    let r = from_str(&revolute(""), "ok.urdf").unwrap();
    assert_eq!(r.dof(), 1);
    assert!(r.warnings().is_empty(), "{:?}", warnings(&r));
}

#[test]
fn duplicate_names() {
    let t = revolute("").replace(r#"<link name="b">"#, r#"<link name="a">"#);
    assert_err(&t, &["link \"a\"", "two links have this name"]);
    let t = TREE.replace(r#"joint name="b_aux""#, r#"joint name="d_elbow""#);
    assert_err(&t, &["joint \"d_elbow\"", "two joints have this name"]);
}

#[test]
fn joint_naming_a_missing_link() {
    assert_err(
        &revolute("").replace(r#"<child link="b"/>"#, r#"<child link="ghost"/>"#),
        &["joint \"j\"", "child link \"ghost\" does not exist"],
    );
    assert_err(
        &revolute("").replace(r#"<parent link="a"/>"#, r#"<parent link="ghost"/>"#),
        &["joint \"j\"", "parent link \"ghost\" does not exist"],
    );
}

#[test]
fn closed_loop_and_roots() {
    // b_aux's child made the bracket: the bracket has two parents.
    let t = TREE.replace(r#"<child link="aux"/>"#, r#"<child link="bracket"/>"#);
    assert_err(&t, &["joint \"", "link \"bracket\" is already the child of joint", "closed loop"]);
    // A link nobody attaches: two roots, both named.
    let t = TREE.replace("<link name=\"tool\"/>", "<link name=\"tool\"/><link name=\"stray\"/>");
    assert_err(&t, &["2 root links", "\"base\"", "\"stray\""]);
    // A cycle of two links and a separate root.
    let t = revolute("")
        .replace("</robot>", r#"<joint name="back" type="fixed"><parent link="b"/><child link="a"/></joint></robot>"#);
    assert_err(&t, &["closed loop"]);
}

#[test]
fn non_finite_numbers() {
    let origin = |o: &str| revolute(&format!("<origin {o}/>"));
    assert_err(&origin(r#"xyz="nan 0 0""#), &["joint \"j\" <origin> (line 10)", "xyz=\"nan 0 0\"", "not finite"]);
    assert_err(&origin(r#"rpy="0 inf 0""#), &["joint \"j\" <origin>", "rpy=\"0 inf 0\"", "not finite"]);
    assert_err(
        &with_inertia("NaN", r#"ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1""#),
        &["link \"a\" <inertial> <mass> (line 3)", "value=\"NaN\"", "not finite"],
    );
    assert_err(
        &with_inertia("1", r#"ixx="inf" ixy="0" ixz="0" iyy="1" iyz="0" izz="1""#),
        &["link \"a\" <inertial> <inertia>", "ixx=\"inf\""],
    );
    let t = pair(
        r#"<inertial><origin xyz="0 -infinity 0"/><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>"#,
        "continuous",
        "",
    );
    assert_err(&t, &["link \"a\" <inertial> <origin>", "not finite"]);
    assert_err(&pair("", "continuous", r#"<axis xyz="0 0 NaN"/>"#), &["joint \"j\" <axis>", "not finite"]);
    assert_err(&revolute(r#"<dynamics damping="nan"/>"#), &["joint \"j\" <dynamics>", "damping=\"nan\""]);
    let t = pair("", "revolute", r#"<limit lower="nan" upper="1" velocity="1"/>"#);
    assert_err(&t, &["joint \"j\" <limit>", "lower=\"nan\"", "NaN"]);
    let t = pair(r#"<collision><geometry><sphere radius="inf"/></geometry></collision>"#, "continuous", "");
    assert_err(&t, &["link \"a\" <collision> <sphere>", "radius=\"inf\""]);
}

#[test]
fn infinite_limits_mean_no_limit() {
    let t = pair("", "revolute", r#"<limit lower="-inf" upper="inf" effort="inf" velocity="2"/>"#);
    let r = from_str(&t, "ok.urdf").unwrap();
    let l = r.joints()[0].limits.unwrap();
    assert_eq!((l.lower, l.upper, l.effort, l.velocity), (Real::NEG_INFINITY, Real::INFINITY, None, Some(2.0)));
    // URDF 1.2: omitted attributes are infinite.
    let t = pair("", "prismatic", "<limit/>").replace("<robot name=\"t\">", "<robot name=\"t\" version=\"1.2\">");
    let r = from_str(&t, "ok.urdf").unwrap();
    let l = r.joints()[0].limits.unwrap();
    assert_eq!((l.lower, l.upper, l.effort, l.velocity), (Real::NEG_INFINITY, Real::INFINITY, None, None));
}

#[test]
fn malformed_numbers() {
    assert_err(
        &revolute(r#"<origin xyz="1 2"/>"#),
        &["joint \"j\" <origin> (line 10)", "xyz=\"1 2\" has 2 values, expected 3"],
    );
    // urdf-rs alone would silently drop the "x" and read (1, 2, 3).
    assert_err(&revolute(r#"<origin xyz="1 x 2 3"/>"#), &["has 4 values"]);
    assert_err(&revolute(r#"<origin xyz="1 x 2"/>"#), &["xyz=\"1 x 2\": \"x\" is not a number"]);
    assert_err(
        &with_inertia("abc", r#"ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1""#),
        &["link \"a\" <inertial> <mass> (line 3)", "value=\"abc\" is not a number"],
    );
    assert_err(
        &with_inertia("", r#"ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1""#),
        &["value=\"\" is not a number"],
    );
    assert_err(&revolute(r#"<dynamics friction="1,5"/>"#), &["friction=\"1,5\" is not a number"]);
    assert_err(
        &revolute(r#"<safety_controller k_velocity="fast"/>"#),
        &["joint \"j\" <safety_controller>", "k_velocity=\"fast\" is not a number"],
    );
}

#[test]
fn missing_elements_and_attributes() {
    assert_err(&revolute("").replace(r#"<child link="b"/>"#, ""), &["joint \"j\" (line 7)", "has no <child> element"]);
    assert_err(
        &revolute("").replace(r#"<parent link="a"/>"#, ""),
        &["joint \"j\" (line 7)", "has no <parent> element"],
    );
    assert_err(
        &revolute("").replace(r#"<child link="b"/>"#, "<child/>"),
        &["joint \"j\" <child>", "has no link attribute"],
    );
    assert_err(&revolute("").replace(r#" type="revolute""#, ""), &["joint \"j\" (line 7)", "has no type attribute"]);
    assert_err(&revolute("").replace(r#"<joint name="j""#, "<joint"), &["joint #1 (line 7)", "has no name attribute"]);
    assert_err(&revolute("").replace(r#"<link name="b">"#, "<link>"), &["link #2 (line 4)", "has no name attribute"]);
    assert_err(
        &with_inertia("1", r#"ixx="1" ixy="0" ixz="0" iyy="1" izz="1""#),
        &["link \"a\" <inertial> <inertia>", "has no iyz attribute"],
    );
    let t = pair("<inertial><mass value=\"1\"/></inertial>", "continuous", "");
    assert_err(&t, &["link \"a\" <inertial> (line 3)", "has no <inertia> element"]);
    let t =
        pair(r#"<inertial><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>"#, "continuous", "");
    assert_err(&t, &["has no <mass> element"]);
    assert_err(&pair("", "continuous", "<axis/>"), &["joint \"j\" <axis>", "has no xyz attribute"]);
    assert_err(
        &revolute(r#"<origin xyz="0 0 1"/><origin xyz="0 0 2"/>"#),
        &["joint \"j\" <origin>", "a second <origin>"],
    );
    let t = pair("<collision><origin/></collision>", "continuous", "");
    assert_err(&t, &["link \"a\" <collision>", "has no <geometry> element"]);
    let t = pair("<collision><geometry><cone radius=\"1\"/></geometry></collision>", "continuous", "");
    assert_err(&t, &["link \"a\" <collision> <cone>", "unknown geometry"]);
    let t = pair("<visual><geometry><box size=\"1 -1 1\"/></geometry></visual>", "continuous", "");
    assert_err(&t, &["link \"a\" <visual> <box>", "size=\"1 -1 1\"", "≥ 0"]);
    let t = pair("", "revolute", r#"<limit lower="0" upper="1"/>"#);
    assert_err(&t, &["joint \"j\" <limit>", "has no velocity attribute"]);
    let t = pair("<collision><geometry>?<sphere radius=\"1\"/></geometry></collision>", "continuous", "");
    assert_err(&t, &["link \"a\" <collision> <geometry> (line 3)", "unexpected text \"?\""]);
    let t = pair(
        "<visual><geometry><sphere radius=\"1\"/></geometry><material><color rgba=\"1 1 1\"/></material></visual>",
        "continuous",
        "",
    );
    assert_err(&t, &["link \"a\" <visual> <material>", "has no name attribute"]);
    let t = pair(
        "<visual><geometry><sphere radius=\"1\"/></geometry><material name=\"m\"><color rgba=\"1 1 1\"/></material></visual>",
        "continuous",
        "",
    );
    assert_err(&t, &["link \"a\" <visual> <material> <color>", "rgba=\"1 1 1\" has 3 values, expected 4"]);
}

#[test]
fn empty_and_non_urdf_files() {
    assert_err("", &["the file is empty"]);
    assert_err("  \n\t\n", &["the file is empty"]);
    assert_err("<html><body>hi</body></html>", &["<html> (line 1)", "not <robot>", "not a URDF"]);
    assert_err("name = \"puma\"\n[[link]]\njoint = \"revolute\"\n", &["not well-formed XML"]);
    assert_err("\u{feff}just some text", &["not well-formed XML"]);
    let e = err("<robot name=\"t\">\n  <link name=\"a\">\n</robot>\n");
    assert!(e.contains("not well-formed XML") && e.contains("3:"), "{e}");
    let e = err("<robot name=\"t\"><link name=\"a\" name=\"b\"/></robot>");
    assert!(e.contains("not well-formed XML"), "{e}");
    assert_err(
        r#"<robot xmlns:xacro="http://www.ros.org/wiki/xacro" name="t"><xacro:property name="l" value="1"/></robot>"#,
        &["xacro", "expand it first"],
    );
    assert_err(r#"<robot name="t"><xacro:macro name="m"/></robot>"#, &["xacro"]);
    // A robot without links.
    assert_err(r#"<robot name="t"/>"#, &["no links"]);
}

#[test]
fn unsupported_joint_types() {
    for (kind, dof) in [("floating", "6-DoF"), ("planar", "3-DoF"), ("spherical", "3-DoF")] {
        assert_err(
            &pair("", kind, ""),
            &[
                "joint \"j\" (line 7)",
                &format!("type \"{kind}\" is a {dof}"),
                "fixed-base",
                "make it type=\"fixed\"",
                "child link \"b\" becomes the root",
            ],
        );
    }
    assert_err(&pair("", "ball", ""), &["joint \"j\" (line 7)", "unknown joint type \"ball\"", "revolute, continuous"]);
}

#[test]
fn revolute_and_prismatic_joints_need_limits() {
    assert_err(
        &pair("", "revolute", r#"<axis xyz="0 0 1"/>"#),
        &["joint \"j\" (line 7)", "a revolute joint has no <limit>", "type=\"continuous\""],
    );
    assert_err(&pair("", "prismatic", r#"<axis xyz="0 0 1"/>"#), &["a prismatic joint has no <limit>"]);
    let r = from_str(&pair("", "continuous", r#"<axis xyz="0 0 1"/>"#), "ok.urdf").unwrap();
    assert_eq!(r.joints()[0].limits, None);
}

#[test]
fn builder_checks_reach_urdf_inputs() {
    assert_err(&pair("", "continuous", r#"<axis xyz="0 0 0"/>"#), &["joint \"j\" axis", "zero vector"]);
    let t = with_inertia("1", r#"ixx="-1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1""#);
    assert_err(&t, &["link \"a\" inertial", "not positive semi-definite"]);
    let t = with_inertia("-1", r#"ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1""#);
    assert_err(&t, &["link \"a\" inertial", "mass -1 is negative"]);
    let t = pair("", "revolute", r#"<limit lower="1" upper="-1" velocity="1"/>"#);
    assert_err(&t, &["joint \"j\" limit", "lower limit 1 is above upper limit -1"]);
    let t = revolute(r#"<dynamics damping="-0.5"/>"#);
    assert_err(&t, &["joint \"j\"", "viscous friction -0.5 is negative"]);
    assert_err(
        &revolute("").replace(r#"name="b""#, r#"name="""#).replace(r#"link="b""#, r#"link="""#),
        &["link #2", "no name"],
    );
}

#[test]
fn warnings_for_inertia_defaults_and_mimic() {
    // Triangle inequality broken on a moving link: a warning naming it.
    let t = pair("", "revolute", &format!("<axis xyz=\"0 0 1\"/>{LIMIT}")).replace(
        r#"ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1""#,
        r#"ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.3""#,
    );
    let r = from_str(&t, "w.urdf").unwrap();
    assert!(has_warning(&r, &["link \"b\" inertial", "triangle inequality"]), "{:?}", warnings(&r));
    // Missing <axis>.
    let r = from_str(&pair("", "revolute", LIMIT), "w.urdf").unwrap();
    assert!(has_warning(&r, &["joint \"j\" (line 7)", "no <axis>"]), "{:?}", warnings(&r));
    assert_eq!(r.joints()[0].axis, Vec3::x());
    // <mimic>.
    let r = from_str(&revolute(r#"<mimic joint="other"/>"#), "w.urdf").unwrap();
    assert!(has_warning(&r, &["joint \"j\" (line 7)", "<mimic joint=\"other\"> is ignored"]), "{:?}", warnings(&r));
    // A massless moving link: the parser's warning and the builder's singular-M warning.
    let t = revolute("").replace(
        r#"<inertial><mass value="1"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial>"#,
        "",
    );
    let r = from_str(&t, "w.urdf").unwrap();
    assert!(has_warning(&r, &["link \"b\" (line 4)", "no <inertial>: massless"]), "{:?}", warnings(&r));
    assert!(has_warning(&r, &["joint \"j\"", "M is singular"]), "{:?}", warnings(&r));
    // No warning for the root link without <inertial>.
    assert!(!warnings(&r).iter().any(|w| w.contains("link \"a\"")), "{:?}", warnings(&r));
}

#[test]
fn urdf_1_1_quaternion_origins() {
    let t = pair("", "continuous", r#"<origin xyz="0 0 1" quat_xyzw="0 0 0.7071067811865476 0.7071067811865476"/>"#)
        .replace("<robot name=\"t\">", "<robot name=\"t\" version=\"1.1\">");
    let r = from_str(&t, "q.urdf").unwrap();
    let rot = r.joints()[0].placement.rot;
    assert!(close(&rot, &rpy(0.0, 0.0, std::f64::consts::FRAC_PI_2), 1e-12), "{rot}");
}
