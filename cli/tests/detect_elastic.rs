//! `resgen detect --elastic` on simulated elastic-joint logs (UR5 and Panda with their sidecar
//! files): a contact on a link is detected after it starts, isolated on that link, with each residual
//! variant (tauj, stiffness, total, complete) and with the default chosen from the log's columns (a
//! log without tauJ columns falls back to stiffness); the energy residual is accepted with `total`;
//! bad combinations are clear errors.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn resgen(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_resgen")).current_dir(root()).args(args).output().expect("run resgen")
}

/// A PD + gravity scenario of 0.6 s around `q0` (a sinusoid of 0.3 rad at 3 rad/s when `moving`,
/// else a setpoint) with a push on `link` from 0.3 s.
fn scenario(q0: &[f64], link: usize, moving: bool) -> String {
    let q0: Vec<String> = q0.iter().map(|v| v.to_string()).collect();
    let reference = if moving {
        format!("sinusoid = {{ offset = [{q}], amplitude = 0.3, omega = 3.0 }}", q = q0.join(", "))
    } else {
        format!("setpoint = [{q}]", q = q0.join(", "))
    };
    format!(
        "duration = 0.6\ncontrol_dt = 0.001\nsubsteps = 1\nq0 = [{q}]\n[reference]\n{reference}\n\
         [controller]\nkind = \"pd_gravity\"\nkp = 300.0\nkd = 30.0\n[[contact]]\nlink = {link}\npoint = [0.05, 0.0, 0.0]\n\
         force = [25.0, -20.0, 25.0]\nstart = 0.3\n",
        q = q0.join(", ")
    )
}

fn events(out: &Output) -> Vec<serde_json::Value> {
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8_lossy(&out.stdout).lines().map(|l| serde_json::from_str(l).expect("JSON line")).collect()
}

/// Simulates `robot` with a contact on `link`, writes the log (without the tauJ columns when
/// `drop_tau_j`), and returns its path.
fn simulated_log(dir: &Path, robot: &[&str], q0: &[f64], link: usize, drop_tau_j: bool, moving: bool) -> PathBuf {
    let s = dir.join("s.toml");
    std::fs::write(&s, scenario(q0, link, moving)).unwrap();
    let log = dir.join(if moving { "moving.csv" } else { "log.csv" });
    let mut a = vec!["simulate"];
    a.extend(robot);
    a.extend(["--scenario", s.to_str().unwrap(), "--out", log.to_str().unwrap()]);
    let out = resgen(&a);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    if drop_tau_j {
        let text = std::fs::read_to_string(&log).unwrap();
        let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
        let keep: Vec<usize> = (0..header.len()).filter(|&i| !header[i].starts_with("tauJ")).collect();
        let cut: String = text
            .lines()
            .map(|l| {
                let f: Vec<&str> = l.split(',').collect();
                keep.iter().map(|&i| f[i]).collect::<Vec<_>>().join(",") + "\n"
            })
            .collect();
        std::fs::write(&log, cut).unwrap();
    }
    log
}

fn check_collision(events: &[serde_json::Value], link: usize, what: &str) {
    assert!(!events.is_empty(), "{what}: no event");
    let e = &events[0];
    let t = e["t"].as_f64().or_else(|| e["start"].as_f64()).unwrap_or(f64::NAN);
    assert!(e.to_string().contains("collision"), "{what}: {e}");
    assert!((0.3..0.35).contains(&t), "{what}: detected at {t} ({e})");
    assert_eq!(e["link"].as_u64(), Some(link as u64), "{what}: isolated on {e}");
}

#[test]
fn every_residual_variant_detects_and_isolates_a_contact() {
    let dir = tempfile::tempdir().unwrap();
    let ur5 = ["robots/ur5.urdf", "--elastic", "robots/ur5.elastic.toml"];
    let q0 = [0.3, -1.2, 1.4, -0.6, 0.8, 0.1];
    let log = simulated_log(dir.path(), &ur5, &q0, 3, false, false);
    let moving = simulated_log(dir.path(), &ur5, &q0, 3, false, true);
    let moving = moving.to_str().unwrap();
    let log = log.to_str().unwrap();
    for residual in ["tauj", "stiffness", "total", "complete"] {
        let mut a = vec!["detect"];
        a.extend(ur5);
        a.extend(["--log", log, "--residual", residual]);
        check_collision(&events(&resgen(&a)), 3, residual);
    }
    // Default (the log has tauJ columns: tauj), with the energy residual of the total source.
    let mut a = vec!["detect"];
    a.extend(ur5);
    a.extend(["--log", log]);
    let out = resgen(&a);
    assert!(String::from_utf8_lossy(&out.stderr).contains("elastic residual `tauj`"));
    check_collision(&events(&out), 3, "default");
    let mut a = vec!["detect"];
    a.extend(ur5);
    a.extend(["--log", moving, "--residual", "total", "--energy", "0.5"]);
    check_collision(&events(&resgen(&a)), 3, "total with energy, robot in motion");
    // The energy residual of a link-side source needs Spong's model.
    let mut a = vec!["detect"];
    a.extend(ur5);
    a.extend(["--log", log, "--residual", "stiffness", "--energy", "0.5"]);
    let out = resgen(&a);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("Spong"), "{}", String::from_utf8_lossy(&out.stderr));
}

#[test]
fn a_log_without_joint_torques_uses_the_stiffness() {
    let dir = tempfile::tempdir().unwrap();
    let panda = [
        "robots/panda.urdf",
        "--lock",
        "panda_finger_joint1=0",
        "--lock",
        "panda_finger_joint2=0",
        "--elastic",
        "robots/panda.elastic.toml",
    ];
    let q0 = [0.0, -0.5, 0.0, -2.0, 0.0, 1.6, 0.8];
    let log = simulated_log(dir.path(), &panda, &q0, 4, true, false);
    let log = log.to_str().unwrap();
    let mut a = vec!["detect"];
    a.extend(panda);
    a.extend(["--log", log]);
    let out = resgen(&a);
    assert!(String::from_utf8_lossy(&out.stderr).contains("elastic residual `stiffness`"));
    check_collision(&events(&out), 4, "panda default without tauJ");
    let mut a = vec!["detect"];
    a.extend(panda);
    a.extend(["--log", log, "--residual", "tauj"]);
    let out = resgen(&a);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("tauJ1..tauJ7"), "{}", String::from_utf8_lossy(&out.stderr));
    // --residual on a rigid robot.
    let out = resgen(&["detect", "robots/ur5.urdf", "--log", log, "--residual", "tauj"]);
    assert_eq!(out.status.code(), Some(1));
}

/// Column `name` of a residual CSV written by `detect --residuals`, for rows with `t < t_end`.
fn column_before(csv: &str, name: &str, t_end: f64) -> Vec<f64> {
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let j = header.iter().position(|h| *h == name).unwrap_or_else(|| panic!("no column {name} in {header:?}"));
    lines
        .map(|l| l.split(',').map(|v| v.parse::<f64>().unwrap()).collect::<Vec<_>>())
        .filter(|row| row[0] < t_end)
        .map(|row| row[j])
        .collect()
}

#[test]
fn the_total_residual_subtracts_the_motor_friction() {
    let dir = tempfile::tempdir().unwrap();
    // UR5's sidecar with motor-side friction on every joint.
    let sidecar = std::fs::read_to_string(root().join("robots/ur5.elastic.toml")).unwrap();
    let with_friction =
        sidecar.replace("\nstiffness =", "\nmotor_viscous_friction = 0.5\nmotor_coulomb_friction = 0.3\nstiffness =");
    assert_eq!(with_friction.matches("motor_viscous_friction").count(), 6);
    let elastic = dir.path().join("ur5_friction.elastic.toml");
    std::fs::write(&elastic, with_friction).unwrap();
    let ur5 = ["robots/ur5.urdf", "--elastic", elastic.to_str().unwrap()];
    let q0 = [0.0, -1.2, 1.4, -0.6, 1.2, 0.0];
    // The simulated motors have this friction (`friction = true`).
    let s = dir.path().join("s.toml");
    std::fs::write(&s, format!("friction = true\n{}", scenario(&q0, 3, true))).unwrap();
    let log = dir.path().join("friction.csv");
    let mut a = vec!["simulate"];
    a.extend(ur5);
    a.extend(["--scenario", s.to_str().unwrap(), "--out", log.to_str().unwrap()]);
    let out = resgen(&a);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let log = log.to_str().unwrap();
    let peak = |no_friction: bool| {
        let residuals = dir.path().join(format!("r{no_friction}.csv"));
        let mut a = vec!["detect"];
        a.extend(ur5);
        a.extend(["--log", log, "--residual", "total", "--threshold", "50", "--residuals"]);
        a.push(residuals.to_str().unwrap());
        if no_friction {
            a.push("--no-friction");
        }
        let out = resgen(&a);
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let stderr = String::from_utf8_lossy(&out.stderr).to_string();
        let said = if no_friction { "friction model not subtracted" } else { "friction model subtracted" };
        assert!(stderr.contains(said), "{stderr}");
        let csv = std::fs::read_to_string(&residuals).unwrap();
        // Before the contact (0.3 s), after the start-up transient of the filter.
        (1..=6)
            .flat_map(|i| column_before(&csv, &format!("r{i}"), 0.29).into_iter().skip(100))
            .fold(0.0_f64, |m, v| m.max(v.abs()))
    };
    let (subtracted, ignored) = (peak(false), peak(true));
    // The moving motors' friction (0.5 θ̇ + 0.3 sign θ̇ N·m) shows in the
    // residual when it is not subtracted, and is gone when it is.
    assert!(subtracted * 20.0 < ignored, "subtracted {subtracted} vs not {ignored}");
}
