//! End-to-end tests of `resgen info`: every joint, link and frame of a robot is listed with the
//! DoF, the tables are aligned, and bad inputs give clear errors.

use std::process::{Command, Output};

use resgen_tests::{reference, robot_path};
use serde_json::Value;

/// Runs the binary with `args`.
fn resgen(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_resgen")).args(args).output().expect("the resgen binary runs")
}

/// `resgen info` on `robots/<file>` with extra arguments; asserts success and returns stdout.
fn info(file: &str, extra: &[&str]) -> String {
    let robot = robot_path(file).display().to_string();
    let mut args = vec!["info", robot.as_str()];
    args.extend_from_slice(extra);
    let out = resgen(&args);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "resgen info {file} failed: {stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// The lines of the section that starts with `title`, up to the next blank line.
fn section<'a>(text: &'a str, title: &str) -> Vec<&'a str> {
    text.lines().skip_while(|l| !l.starts_with(title)).skip(1).take_while(|l| !l.trim().is_empty()).collect()
}

/// Names of a reference file's array `key`.
fn names(want: &Value, key: &str) -> Vec<String> {
    want[key].as_array().into_iter().flatten().filter_map(|v| v.as_str().map(String::from)).collect()
}

/// Checks the listing of a reference robot: DoF, every joint in q order, every link.
fn check_lists_everything(name: &str, file: &str) {
    let want = reference(name);
    let text = info(file, &[]);
    let dof = want["dof"].as_u64().expect("dof");
    assert!(
        text.lines().any(|l| l.split_whitespace().collect::<Vec<_>>() == ["dof", &dof.to_string()]),
        "{name}: no `dof {dof}` line:\n{text}"
    );
    assert!(text.lines().any(|l| l.split_whitespace().eq(["robot", name])), "{name}: robot name:\n{text}");

    // Joints in q order, 1-based, each in one row of the joints table.
    let joints = section(&text, "joints");
    let joint_names = names(&want, "joint_names");
    assert_eq!(joint_names.len() as u64, dof);
    let rows: Vec<&str> = joints.iter().skip(2).copied().collect();
    assert_eq!(rows.len(), joint_names.len(), "{name}: one row per joint:\n{text}");
    for (i, (row, joint)) in rows.iter().zip(&joint_names).enumerate() {
        let cells: Vec<&str> = row.split_whitespace().collect();
        assert_eq!(cells[..2], [(i + 1).to_string().as_str(), joint.as_str()], "{name}: row {row}");
    }

    // Every link (the reference frames are the links) has a row in the frames table, and each
    // moving body, one row per joint, is one of those links.
    let links = names(&want, "frames");
    let frames = section(&text, "frames");
    for link in &links {
        let listed = frames.iter().skip(2).any(|l| l.split_whitespace().next() == Some(link.as_str()));
        assert!(listed, "{name}: link {link} not in the frames table:\n{text}");
    }
    let bodies = section(&text, "bodies");
    assert_eq!(bodies.len() as u64, 2 + dof, "{name}: one row per body:\n{text}");
    for row in &bodies[2..] {
        let body = row.split_whitespace().nth(1).unwrap_or_default();
        assert!(links.iter().any(|l| l == body), "{name}: body {body} is not a link of the reference");
    }
}

#[test]
fn info_lists_puma560() {
    check_lists_everything("puma560", "puma560.toml");
}

#[test]
fn info_lists_yumi_left() {
    check_lists_everything("yumi_left", "yumi_left.toml");
}

#[test]
fn info_tables_are_aligned() {
    let text = info("puma560.toml", &[]);
    for title in ["joints", "bodies", "frames"] {
        let table = section(&text, title);
        let header = table[0];
        let rule = table[1];
        assert!(rule.trim().chars().all(|c| c == '-'), "{title}: rule {rule:?}");
        // Left-aligned columns start where their header starts.
        let start = |line: &str, col: usize| {
            let mut starts = Vec::new();
            let chars: Vec<char> = line.chars().collect();
            for k in 0..chars.len() {
                if chars[k] != ' ' && (k == 0 || (k >= 2 && chars[k - 1] == ' ' && chars[k - 2] == ' ')) {
                    starts.push(k);
                }
            }
            starts.get(col).copied()
        };
        for row in &table[2..] {
            assert_eq!(start(row, 1), start(header, 1), "{title}: name column of {row:?} vs {header:?}");
        }
    }
}

#[test]
fn info_parent_column_names_the_parent_joint() {
    let panda_locks = ["--lock", "panda_finger_joint1=0", "--lock", "panda_finger_joint2=0"];
    for (file, extra) in [("puma560.toml", &[][..]), ("panda.urdf", &panda_locks[..])] {
        let text = info(file, extra);
        let joints = section(&text, "joints");
        let header: Vec<&str> = joints[0].split("  ").map(str::trim).filter(|c| !c.is_empty()).collect();
        assert_eq!(header[..4], ["#", "name", "type", "parent joint"], "{file}: {}", joints[0]);
        // Serial chains: joint 1 sits on the base, joint i + 1 on joint i; each cell starts under
        // the header.
        let column = joints[0].find("parent joint").expect("the header");
        let rows: Vec<Vec<&str>> = joints[2..].iter().map(|r| r.split_whitespace().collect()).collect();
        for (i, (row, line)) in rows.iter().zip(&joints[2..]).enumerate() {
            let want = if i == 0 { "base" } else { rows[i - 1][1] };
            assert_eq!(row[3], want, "{file}: parent of {}", row[1]);
            assert!(line[column..].starts_with(want), "{file}: not under the header: {line:?}");
        }
    }
}

#[test]
fn info_shows_limits_and_warnings() {
    let text = info("puma560.toml", &[]);
    let joints = section(&text, "joints");
    assert!(joints[2].contains("-2.79253") && joints[2].contains("2.79253"), "limits of q1: {}", joints[2]);
    let warnings = section(&text, "warnings");
    assert!(warnings.iter().any(|l| l.contains("link1")), "warnings: {warnings:?}");
}

#[test]
fn info_with_a_locked_joint_has_one_dof_less() {
    let text = info("yumi_left.toml", &["--lock", "q7=0"]);
    assert!(text.lines().any(|l| l.split_whitespace().eq(["dof", "6"])), "{text}");
    assert!(!section(&text, "joints").iter().any(|l| l.split_whitespace().nth(1) == Some("q7")), "{text}");
    // The locked link stays addressable as a frame.
    assert!(section(&text, "frames").iter().any(|l| l.trim_start().starts_with("link7")), "{text}");
}

#[test]
fn info_errors_name_the_culprit() {
    let robot = robot_path("yumi_left.toml").display().to_string();
    for (args, code, needle) in [
        (vec!["info", "no_such_robot.urdf"], 1, "no_such_robot.urdf"),
        (vec!["info", robot.as_str(), "--lock", "q9=0"], 1, "q9"),
        (vec!["info", robot.as_str(), "--lock", "q1"], 2, "--lock"),
        (vec!["info", robot.as_str(), "--param", "a"], 2, "--param"),
        (vec!["info"], 2, "ROBOT_FILE"),
    ] {
        let out = resgen(&args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(code), "{args:?}: {stderr}");
        assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
        assert!(stderr.contains(needle), "{args:?}: stderr lacks {needle:?}: {stderr}");
    }
}

#[test]
fn info_on_a_urdf_nested_twenty_thousand_levels_deep_is_an_error() {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("deep.urdf");
    let depth = 20_000;
    let text = format!(
        "<robot name=\"deep\">\n<link name=\"l\">{}{}</link>\n</robot>\n",
        "<a>".repeat(depth),
        "</a>".repeat(depth)
    );
    std::fs::write(&path, text).expect("write the URDF");
    let path = path.display().to_string();
    let out = resgen(&["info", &path]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.starts_with(&format!("error: {path}: <a> (line 2): elements are nested more than 64 levels deep")),
        "{stderr}"
    );
}
