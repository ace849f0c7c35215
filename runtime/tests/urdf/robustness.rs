//! Hostile URDF input: absurd nesting is refused by the XML pass (before `urdf-rs`, whose
//! conversion is recursive, sees it) quickly and without recursion, and negative effort and
//! velocity limits are refused with the element and its line.

use std::time::Instant;

use super::*;

/// A `<robot>` whose single link holds `depth - 2` nested `<a>` elements (`<robot>` is level 1).
fn nested(depth: usize) -> String {
    let inner = depth - 2;
    let mut s = String::with_capacity(8 * inner + 64);
    s.push_str("<robot name=\"deep\">\n<link name=\"l\">");
    s.push_str(&"<a>".repeat(inner));
    s.push_str(&"</a>".repeat(inner));
    s.push_str("</link>\n</robot>\n");
    s
}

#[test]
fn nesting_up_to_the_limit_is_read() {
    assert_eq!(resgen_runtime::parse::urdf::MAX_DEPTH, 64);
    let r = from_str(&nested(64), "deep.urdf").expect("64 levels are accepted");
    assert_eq!(r.dof(), 0);
}

#[test]
fn deeper_nesting_is_refused_with_the_element_and_its_line() {
    let e = from_str(&nested(65), "deep.urdf").map(drop).unwrap_err().to_string();
    assert_eq!(
        e,
        "deep.urdf: <a> (line 2): elements are nested more than 64 levels deep; a URDF is 4 to 5 levels deep \
         (<robot><link><collision><geometry><box>): check that every element is closed"
    );
}

#[test]
fn twenty_thousand_and_a_million_levels_are_refused_fast() {
    for depth in [20_000, 1_000_000] {
        let text = nested(depth);
        let started = Instant::now();
        let e = from_str(&text, "deep.urdf").map(drop).unwrap_err().to_string();
        let took = started.elapsed();
        assert!(e.contains("nested more than 64 levels deep"), "{e}");
        assert!(took.as_secs_f64() < 10.0, "{depth} levels took {took:?}");
        // Unclosed: roxmltree's own error, without recursion either.
        let open = text.replace("</a>", "");
        let e = from_str(&open, "deep.urdf").map(drop).unwrap_err().to_string();
        assert!(e.contains("not well-formed XML"), "{e}");
    }
}

/// A revolute joint with the given `<limit>` attributes.
fn limited(attrs: &str) -> String {
    format!(
        r#"<robot name="t">
  <link name="a"/>
  <link name="b"><inertial><mass value="1"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>
  <joint name="j" type="revolute">
    <parent link="a"/>
    <child link="b"/>
    <axis xyz="0 0 1"/>
    <limit {attrs}/>
  </joint>
</robot>
"#
    )
}

#[test]
fn negative_effort_and_velocity_limits_are_refused() {
    for (attrs, what) in [
        (r#"lower="-1" upper="1" effort="-5" velocity="1""#, r#"effort="-5" is negative"#),
        (r#"lower="-1" upper="1" effort="5" velocity="-0.5""#, r#"velocity="-0.5" is negative"#),
        (r#"lower="-1" upper="1" effort="-inf" velocity="1""#, r#"effort="-inf" is negative"#),
    ] {
        let e = from_str(&limited(attrs), "lim.urdf").map(drop).unwrap_err().to_string();
        assert_eq!(
            e,
            format!(
                "lim.urdf: joint \"j\" <limit> (line 8): {what}; write a limit ≥ 0 (a magnitude; inf means no limit)"
            )
        );
    }
    let e = from_str(&limited(r#"lower="-1" upper="1" effort="nan" velocity="1""#), "lim.urdf").unwrap_err();
    assert!(e.to_string().contains(r#"effort="nan" is not a number (NaN)"#), "{e}");
}

#[test]
fn zero_and_infinite_effort_and_velocity_limits_are_read() {
    let r = from_str(&limited(r#"lower="-1" upper="1" effort="0" velocity="inf""#), "lim.urdf").expect("reads");
    let l = r.joints()[0].limits.expect("limits");
    assert_eq!((l.effort, l.velocity), (Some(0.0), None));
    let r = from_str(&limited(r#"lower="-1" upper="1" effort="-0" velocity="2""#), "lim.urdf").expect("reads");
    assert_eq!(r.joints()[0].limits.and_then(|l| l.velocity), Some(2.0));
}

#[test]
fn lower_above_upper_is_refused() {
    let e = from_str(&limited(r#"lower="2" upper="1" effort="1" velocity="1""#), "lim.urdf").unwrap_err();
    assert!(e.to_string().contains("joint \"j\" limit: lower limit 2 is above upper limit 1"), "{e}");
    // An absent upper limit is 0 (urdf-rs's default, as urdfdom's).
    let e = from_str(&limited(r#"lower="0.5" effort="1" velocity="1""#), "lim.urdf").unwrap_err();
    assert!(e.to_string().contains("lower limit 0.5 is above upper limit 0"), "{e}");
}
