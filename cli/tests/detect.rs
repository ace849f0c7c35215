//! `resgen simulate` then `resgen detect` end to end: the collision of the example scenario is
//! reported once, on link 4, right after its onset; a collision-free run reports nothing; bad
//! inputs give clear errors.

use std::path::PathBuf;
use std::process::Command;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn resgen(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_resgen")).current_dir(root()).args(args).output().expect("run resgen")
}

const PANDA: [&str; 5] = ["robots/panda.urdf", "--lock", "panda_finger_joint1=0", "--lock", "panda_finger_joint2=0"];

#[test]
fn simulated_collision_is_detected_on_link_4() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("log.csv");
    let truth = dir.path().join("truth.csv");
    let plot = dir.path().join("r.svg");
    let res = dir.path().join("r.csv");
    let mut a = vec!["simulate"];
    a.extend(PANDA);
    a.extend([
        "--scenario",
        "robots/scenarios/panda_collision.toml",
        "--out",
        log.to_str().unwrap(),
        "--truth",
        truth.to_str().unwrap(),
    ]);
    let o = resgen(&a);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let mut a = vec!["detect"];
    a.extend(PANDA);
    a.extend(["--log", log.to_str().unwrap(), "--plot", plot.to_str().unwrap(), "--residuals", res.to_str().unwrap()]);
    let o = resgen(&a);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let events: Vec<serde_json::Value> =
        String::from_utf8_lossy(&o.stdout).lines().map(|l| serde_json::from_str(l).unwrap()).collect();
    let collisions: Vec<_> = events.iter().filter(|e| e["event"] == "collision").collect();
    assert_eq!(collisions.len(), 1, "{events:?}");
    assert_eq!(collisions[0]["link"], 4);
    assert_eq!(collisions[0]["link_name"], "panda_link4");
    let t = collisions[0]["t"].as_f64().unwrap();
    assert!((1.5..=1.503).contains(&t), "detected at {t}");
    assert_eq!(collisions[0]["residual"].as_array().unwrap().len(), 7);
    // The JSON contract's field order.
    let first = String::from_utf8_lossy(&o.stdout).lines().next().unwrap_or_default().to_string();
    assert!(
        first.starts_with(r#"{"t":1.501,"event":"collision","link":4,"link_name":"panda_link4","residual":["#),
        "{first}"
    );
    // The plot: units on both axes, a legend, no signed zero among the tick labels.
    let svg = std::fs::read_to_string(&plot).unwrap();
    assert!(svg.contains("<svg"));
    for text in [
        "t [s]",
        "r₁ [N·m]",
        "r₇ [N·m]",
        "residual",
        "threshold band ±ε",
        "event onset",
        "event end",
        "collision, link 4",
    ] {
        assert!(svg.lines().any(|l| l.trim() == text), "no {text:?} in the plot");
    }
    assert!(
        !svg.lines().any(|l| l.trim().starts_with("-0") && l.trim().trim_start_matches(['-', '0', '.']).is_empty())
    );
    assert!(std::fs::read_to_string(&res).unwrap().starts_with("t,r1,"));
    assert!(std::fs::read_to_string(&truth).unwrap().starts_with("t,tau_ext1"));
    // Without velocities in the log, central differences are used and the result is the same link.
    let mut a = vec!["simulate"];
    a.extend(PANDA);
    a.extend(["--scenario", "robots/scenarios/panda_collision.toml", "--out", log.to_str().unwrap(), "--no-velocity"]);
    assert!(resgen(&a).status.success());
    let mut a = vec!["detect"];
    a.extend(PANDA);
    a.extend(["--log", log.to_str().unwrap()]);
    let o = resgen(&a);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.lines().next().is_some_and(|l| l.contains("\"link\":4")), "{out}");
}

#[test]
fn collision_free_run_reports_nothing_and_errors_are_clear() {
    let dir = tempfile::tempdir().unwrap();
    let scen = dir.path().join("free.toml");
    std::fs::write(&scen, "duration = 2.0\n[reference]\nsinusoid = { amplitude = 0.4, omega = 1.5 }\n").unwrap();
    let log = dir.path().join("log.csv");
    let mut a = vec!["simulate"];
    a.extend(PANDA);
    a.extend(["--scenario", scen.to_str().unwrap(), "--out", log.to_str().unwrap()]);
    let o = resgen(&a);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let mut a = vec!["detect"];
    a.extend(PANDA);
    a.extend(["--log", log.to_str().unwrap(), "--energy", "0.5"]);
    let o = resgen(&a);
    assert!(o.status.success());
    assert!(o.stdout.is_empty(), "{}", String::from_utf8_lossy(&o.stdout));
    // A log of another robot: the header names what is expected.
    let o = resgen(&["detect", "robots/ur5.urdf", "--log", log.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && err.contains("log.csv:1") && err.contains("6 joints"), "{err}");
    assert!(!err.contains("panicked"));
    let bad = dir.path().join("bad.toml");
    std::fs::write(&bad, "duration = 1.0\n[[contact]]\nlink_name = \"nope\"\nforce = [1.0, 0.0, 0.0]\nstart = 0.1\n")
        .unwrap();
    let mut a = vec!["simulate"];
    a.extend(PANDA);
    a.extend(["--scenario", bad.to_str().unwrap(), "--out", log.to_str().unwrap()]);
    let o = resgen(&a);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && err.contains("nope"), "{err}");
}

#[test]
fn calibrated_velocity_thresholds_drive_detection() {
    let dir = tempfile::tempdir().unwrap();
    let free = dir.path().join("free.toml");
    let body = "duration = 3.0\nfriction = true\nq0 = [0.0, 0.3, 0.0, -1.8, 0.0, 2.0, 0.8]\n[reference]\nsinusoid = { amplitude = 0.5, omega = [0.8, 1.0, 1.2, 1.4, 1.6, 1.8, 2.0] }\n";
    std::fs::write(&free, body).unwrap();
    let hit = dir.path().join("hit.toml");
    std::fs::write(
        &hit,
        format!(
            "{body}[[contact]]\nlink = 6\npoint = [0.05, 0.0, 0.05]\nforce = [0.0, 8.0, -6.0]\nstart = 2.0\nend = 2.3\n"
        ),
    )
    .unwrap();
    let (free_log, hit_log, th) = (dir.path().join("free.csv"), dir.path().join("hit.csv"), dir.path().join("th.json"));
    for (s, l) in [(&free, &free_log), (&hit, &hit_log)] {
        let mut a = vec!["simulate"];
        a.extend(PANDA);
        a.extend(["--scenario", s.to_str().unwrap(), "--out", l.to_str().unwrap()]);
        assert!(resgen(&a).status.success());
    }
    let mut a = vec!["calibrate"];
    a.extend(PANDA);
    a.extend(["--log", free_log.to_str().unwrap(), "--out", th.to_str().unwrap()]);
    let o = resgen(&a);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(std::fs::read_to_string(&th).unwrap().contains("\"version\""));
    // The calibration log itself raises no alarm.
    let mut a = vec!["detect"];
    a.extend(PANDA);
    a.extend(["--log", free_log.to_str().unwrap(), "--calibration", th.to_str().unwrap()]);
    let o = resgen(&a);
    assert!(o.status.success() && o.stdout.is_empty(), "{}", String::from_utf8_lossy(&o.stdout));
    let mut a = vec!["detect"];
    a.extend(PANDA);
    a.extend(["--log", hit_log.to_str().unwrap(), "--calibration", th.to_str().unwrap()]);
    let o = resgen(&a);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let first: serde_json::Value =
        serde_json::from_str(String::from_utf8_lossy(&o.stdout).lines().next().expect("an event")).unwrap();
    assert_eq!(first["event"], "collision");
    assert_eq!(first["link"], 6);
    let t = first["t"].as_f64().unwrap();
    assert!((2.0..2.01).contains(&t), "{first}");
    // A malformed calibration file is reported by name.
    std::fs::write(&th, "{\"format\": 1}").unwrap();
    let o = resgen(&a);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && err.contains("th.json"), "{err}");
}
