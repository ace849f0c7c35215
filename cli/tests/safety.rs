//! File safety of the CLI: no output ever overwrites an input or another output (also through a
//! link or `..`), output paths are checked before the work starts, outputs are replaced atomically,
//! `generate` leaves directories it did not write alone unless `--force`, and `detect --plot`
//! draws a robot without degrees of freedom.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The workspace root (robot paths are relative to it).
fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// Runs the binary with `args` from the workspace root.
fn resgen<S: AsRef<std::ffi::OsStr>>(args: &[S]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_resgen")).current_dir(root()).args(args).output().expect("run resgen")
}

/// Asserts success without a panic and returns stderr.
fn ok(out: &Output) -> String {
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "failed ({}): {stderr}", out.status);
    assert!(!stderr.contains("panicked"), "{stderr}");
    stderr
}

/// Asserts exit code 1 without a panic and every needle in stderr; returns stderr.
fn fails(out: &Output, needles: &[&str]) -> String {
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(out.status.code(), Some(1), "exit code; stderr: {stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    for n in needles {
        assert!(stderr.contains(n), "stderr lacks {n:?}: {stderr}");
    }
    stderr
}

/// `path` as a string argument.
fn s(path: &Path) -> &str {
    path.to_str().expect("UTF-8 temp path")
}

const PENDULUM: &str = "robots/double_pendulum.urdf";
const SCENARIO: &str = "duration = 1.0\n[reference]\nsinusoid = { amplitude = 0.4, omega = 1.5 }\n";

/// A temporary directory with a scenario, a copy of the robot file and the log simulated from them.
struct Run {
    dir: tempfile::TempDir,
    robot: PathBuf,
    scenario: PathBuf,
    log: PathBuf,
}

impl Run {
    fn new() -> Run {
        let dir = tempfile::tempdir().expect("temp dir");
        let robot = dir.path().join("robot.urdf");
        std::fs::copy(root().join(PENDULUM), &robot).expect("copy the robot");
        let scenario = dir.path().join("scenario.toml");
        std::fs::write(&scenario, SCENARIO).expect("write the scenario");
        let log = dir.path().join("log.csv");
        ok(&resgen(&["simulate", s(&robot), "--scenario", s(&scenario), "--out", s(&log)]));
        Run { dir, robot, scenario, log }
    }

    fn path(&self, name: &str) -> PathBuf {
        self.dir.path().join(name)
    }

    /// The bytes of every input, to check that a refused command left them alone.
    fn inputs(&self) -> Vec<Vec<u8>> {
        [&self.robot, &self.scenario, &self.log].iter().map(|p| std::fs::read(p).expect("read an input")).collect()
    }
}

const NOT_AN_INPUT: &str = "an output never overwrites an input";

#[test]
fn simulate_never_overwrites_its_inputs_or_writes_one_file_twice() {
    let run = Run::new();
    let before = run.inputs();
    let simulate = |out: &Path, truth: Option<&Path>| {
        let mut a = vec!["simulate", s(&run.robot), "--scenario", s(&run.scenario), "--out", s(out)];
        if let Some(t) = truth {
            a.extend(["--truth", s(t)]);
        }
        resgen(&a)
    };
    fails(&simulate(&run.scenario, None), &["--out", "--scenario", NOT_AN_INPUT]);
    fails(&simulate(&run.robot, None), &["--out", "the robot file", NOT_AN_INPUT]);
    fails(&simulate(&run.path("new.csv"), Some(&run.scenario)), &["--truth", "--scenario", NOT_AN_INPUT]);
    // Through `..` in a directory that does not exist yet.
    fails(&simulate(&run.path("no_dir/../scenario.toml"), None), &["--scenario", NOT_AN_INPUT]);
    // One file for both outputs.
    let both = run.path("both.csv");
    fails(&simulate(&both, Some(&both)), &["--out", "--truth", "are the same file"]);
    fails(&simulate(&both, Some(&run.path("x/../both.csv"))), &["are the same file"]);
    // Two new files whose names differ only in case are one file on a case-insensitive system.
    fails(&simulate(&run.path("Both.csv"), Some(&both)), &["differ only in letter case"]);
    assert!(!both.exists() && !run.path("Both.csv").exists(), "nothing is written");
    #[cfg(unix)]
    {
        let link = run.path("link.toml");
        std::os::unix::fs::symlink(&run.scenario, &link).expect("symlink");
        fails(&simulate(&link, None), &["link.toml", "--scenario", NOT_AN_INPUT]);
        let hard = run.path("hard.urdf");
        std::fs::hard_link(&run.robot, &hard).expect("hard link");
        fails(&simulate(&hard, None), &["hard.urdf", "the robot file", NOT_AN_INPUT]);
    }
    assert_eq!(run.inputs(), before, "an input changed");
}

#[test]
fn detect_and_calibrate_never_overwrite_their_inputs() {
    let run = Run::new();
    let th = run.path("th.json");
    ok(&resgen(&["calibrate", s(&run.robot), "--log", s(&run.log), "--out", s(&th), "--resolution", "0.2"]));
    let before = (run.inputs(), std::fs::read(&th).expect("thresholds"));
    let detect = |extra: &[&str]| {
        let mut a = vec!["detect", s(&run.robot), "--log", s(&run.log)];
        a.extend(extra);
        resgen(&a)
    };
    fails(&detect(&["--residuals", s(&run.log)]), &["--residuals", "--log", NOT_AN_INPUT]);
    fails(&detect(&["--plot", s(&run.robot)]), &["--plot", "the robot file", NOT_AN_INPUT]);
    fails(&detect(&["--calibration", s(&th), "--plot", s(&th)]), &["--plot", "--calibration", NOT_AN_INPUT]);
    let same = run.path("r.out");
    fails(&detect(&["--residuals", s(&same), "--plot", s(&same)]), &["--residuals", "--plot", "are the same file"]);
    assert!(!same.exists());
    let calibrate = |out: &Path| resgen(&["calibrate", s(&run.robot), "--log", s(&run.log), "--out", s(out)]);
    fails(&calibrate(&run.log), &["--out", "--log", NOT_AN_INPUT]);
    fails(&calibrate(&run.robot), &["--out", "the robot file", NOT_AN_INPUT]);
    assert_eq!((run.inputs(), std::fs::read(&th).expect("thresholds")), before, "an input changed");
    // Devices are written in place, and may take several outputs.
    #[cfg(unix)]
    ok(&detect(&["--residuals", "/dev/null", "--plot", "/dev/null"]));
}

#[test]
fn output_paths_are_checked_before_the_work_starts() {
    let run = Run::new();
    let file = run.path("a_file");
    std::fs::write(&file, "keep").expect("write");
    let detect = |extra: &[&str]| {
        let mut a = vec!["detect", s(&run.robot), "--log", s(&run.log)];
        a.extend(extra);
        resgen(&a)
    };
    // Under a file: refused before detection runs (no summary, no residuals written).
    let residuals = run.path("r.csv");
    let under = file.join("p.svg");
    let err = fails(
        &detect(&["--residuals", s(&residuals), "--plot", s(&under)]),
        &["--plot", "a_file is a file, not a directory"],
    );
    assert!(!err.contains("resgen detect:"), "detection ran first: {err}");
    assert!(!residuals.exists(), "an output was written before the failure");
    // A directory.
    let err = fails(&detect(&["--residuals", s(run.dir.path())]), &["--residuals", "is a directory"]);
    assert!(!err.contains("resgen detect:"), "{err}");
    // A read-only file is left alone.
    let locked = run.path("locked.csv");
    std::fs::write(&locked, "old").expect("write");
    let mut perms = std::fs::metadata(&locked).expect("metadata").permissions();
    perms.set_readonly(true);
    std::fs::set_permissions(&locked, perms).expect("chmod");
    fails(&detect(&["--residuals", s(&locked)]), &["--residuals", "read-only"]);
    assert_eq!(std::fs::read(&locked).expect("read"), b"old");
    // simulate: an unusable --truth stops the run before --out is written.
    let log2 = run.path("log2.csv");
    let a = ["simulate", s(&run.robot), "--scenario", s(&run.scenario), "--out", s(&log2), "--truth", s(&under)];
    fails(&resgen(&a), &["--truth", "is a file, not a directory"]);
    assert!(!log2.exists());
    // calibrate: into a directory.
    let a = ["calibrate", s(&run.robot), "--log", s(&run.log), "--out", s(run.dir.path())];
    fails(&resgen(&a), &["--out", "is a directory"]);
    // A directory that cannot be written (only when permissions apply to this user).
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt as _;
        let closed = run.path("closed");
        std::fs::create_dir(&closed).expect("mkdir");
        std::fs::set_permissions(&closed, std::fs::Permissions::from_mode(0o555)).expect("chmod");
        if std::fs::write(closed.join("probe"), "").is_err() {
            let err = fails(&detect(&["--plot", s(&closed.join("p.svg"))]), &["--plot", "cannot write in"]);
            assert!(!err.contains("resgen detect:"), "{err}");
        }
        std::fs::set_permissions(&closed, std::fs::Permissions::from_mode(0o755)).expect("chmod");
    }
}

#[test]
fn outputs_are_replaced_atomically() {
    let run = Run::new();
    let residuals = run.path("r.csv");
    std::fs::write(&residuals, "old results\n").expect("write");
    let detect = |out: &Path| resgen(&["detect", s(&run.robot), "--log", s(&run.log), "--residuals", s(out)]);
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt as _;
        std::fs::set_permissions(&residuals, std::fs::Permissions::from_mode(0o640)).expect("chmod");
        // A hard link of the old output keeps the old contents: the output is a new file renamed
        // over the old name, not the old file rewritten in place.
        let backup = run.path("backup.csv");
        std::fs::hard_link(&residuals, &backup).expect("hard link");
        ok(&detect(&residuals));
        assert_eq!(std::fs::read_to_string(&backup).expect("backup"), "old results\n");
        let mode = std::fs::metadata(&residuals).expect("metadata").permissions().mode() & 0o777;
        assert_eq!(mode, 0o640, "the output keeps its permissions");
        // A symbolic link stays a link; its target gets the new contents.
        let target = run.path("target.csv");
        std::fs::write(&target, "old").expect("write");
        let link = run.path("link.csv");
        std::os::unix::fs::symlink(&target, &link).expect("symlink");
        ok(&detect(&link));
        assert!(std::fs::symlink_metadata(&link).expect("lstat").file_type().is_symlink());
        assert!(std::fs::read_to_string(&target).expect("target").starts_with("t,r1,r2,"));
    }
    ok(&detect(&residuals));
    assert!(std::fs::read_to_string(&residuals).expect("residuals").starts_with("t,r1,r2,"));
    // Into directories that do not exist yet, and no temporary file is left behind.
    let nested = run.path("a/b/r.csv");
    ok(&detect(&nested));
    assert!(nested.is_file());
    for dir in [run.dir.path(), &run.path("a/b")] {
        for entry in std::fs::read_dir(dir).expect("list") {
            let name = entry.expect("entry").file_name().to_string_lossy().into_owned();
            assert!(!name.starts_with(".resgen-"), "left behind: {name}");
        }
    }
}

#[test]
fn generate_writes_only_into_new_empty_or_resgen_directories() {
    let tmp = tempfile::tempdir().expect("temp dir");
    let generate = |dir: &Path, extra: &[&str]| {
        let mut a = vec!["generate", PENDULUM, "--out", s(dir)];
        a.extend(extra);
        resgen(&a)
    };
    // A user's crate: refused, untouched; with --force, replaced.
    let user = tmp.path().join("user");
    std::fs::create_dir_all(user.join("src")).expect("mkdir");
    std::fs::write(user.join("Cargo.toml"), "[package]\nname = \"mine\"\n").expect("write");
    std::fs::write(user.join("src/lib.rs"), "pub fn mine() {}\n").expect("write");
    fails(&generate(&user, &[]), &["user", "not a crate written by resgen", "Cargo.toml", "--force"]);
    assert_eq!(std::fs::read_to_string(user.join("Cargo.toml")).expect("read"), "[package]\nname = \"mine\"\n");
    assert_eq!(std::fs::read_to_string(user.join("src/lib.rs")).expect("read"), "pub fn mine() {}\n");
    // Only its lib.rs is foreign.
    let half = tmp.path().join("half");
    ok(&generate(&half, &[]));
    std::fs::write(half.join("src/lib.rs"), "pub fn mine() {}\n").expect("write");
    fails(&generate(&half, &[]), &["lib.rs", "does not start with the \"@generated by resgen\" header"]);
    assert_eq!(std::fs::read_to_string(half.join("src/lib.rs")).expect("read"), "pub fn mine() {}\n");
    ok(&generate(&user, &["--force"]));
    assert!(std::fs::read_to_string(user.join("Cargo.toml")).expect("read").starts_with("# @generated by resgen "));
    // Another non-empty directory.
    let notes = tmp.path().join("notes");
    std::fs::create_dir(&notes).expect("mkdir");
    std::fs::write(notes.join("notes.txt"), "mine").expect("write");
    fails(&generate(&notes, &[]), &["no Cargo.toml or src/lib.rs", "--force"]);
    assert!(!notes.join("Cargo.toml").exists() && !notes.join("src").exists());
    // New, empty, and resgen's own crate (a second run): written.
    let fresh = tmp.path().join("fresh");
    ok(&generate(&fresh, &[]));
    let stderr = ok(&generate(&fresh, &[]));
    assert!(stderr.contains("Cargo.toml unchanged, src/lib.rs unchanged"), "{stderr}");
    let empty = tmp.path().join("empty");
    std::fs::create_dir(&empty).expect("mkdir");
    ok(&generate(&empty, &[]));
    // `src` is a file: nothing is written, even with --force.
    let src_file = tmp.path().join("src_file");
    std::fs::create_dir(&src_file).expect("mkdir");
    std::fs::write(src_file.join("src"), "mine").expect("write");
    fails(&generate(&src_file, &["--force"]), &["src is a file, not a directory"]);
    assert!(!src_file.join("Cargo.toml").exists(), "Cargo.toml was written");
    assert_eq!(std::fs::read_to_string(src_file.join("src")).expect("read"), "mine");
    // The robot file is never one of the crate's files, even with --force.
    let inside = tmp.path().join("inside");
    std::fs::create_dir(&inside).expect("mkdir");
    let robot = inside.join("Cargo.toml");
    std::fs::copy(root().join(PENDULUM), &robot).expect("copy");
    let a = ["generate", s(&robot), "--out", s(&inside), "--force"];
    fails(&resgen(&a), &["--out", "the robot file", NOT_AN_INPUT]);
    assert_eq!(std::fs::read(&robot).expect("read"), std::fs::read(root().join(PENDULUM)).expect("read"));
}

#[test]
fn plot_of_a_robot_without_degrees_of_freedom() {
    let tmp = tempfile::tempdir().expect("temp dir");
    let urdf = tmp.path().join("welded.urdf");
    std::fs::write(
        &urdf,
        r#"<robot name="welded">
  <link name="base"/>
  <link name="tip"><inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="weld" type="fixed"><parent link="base"/><child link="tip"/></joint>
</robot>
"#,
    )
    .expect("write");
    let log = tmp.path().join("log.csv");
    std::fs::write(&log, "t\n0\n0.001\n0.002\n0.003\n").expect("write");
    let plot = tmp.path().join("p.svg");
    let out = resgen(&["detect", s(&urdf), "--log", s(&log), "--plot", s(&plot)]);
    ok(&out);
    assert!(out.stdout.is_empty(), "no events");
    let svg = std::fs::read_to_string(&plot).expect("the plot");
    assert!(svg.contains("no residuals to plot: robot welded has no degrees of freedom"), "{svg}");
    // With the energy residual, its panel alone.
    ok(&resgen(&["detect", s(&urdf), "--log", s(&log), "--plot", s(&plot), "--energy", "0.5"]));
    let svg = std::fs::read_to_string(&plot).expect("the plot");
    assert!(svg.contains("energy residual") && !svg.contains("no residuals to plot"), "{svg}");
    // Every joint locked.
    let mut a = vec!["detect", PENDULUM, "--lock", "joint1=0", "--lock", "joint2=0.5", "--log", s(&log)];
    a.extend(["--plot", s(&plot)]);
    ok(&resgen(&a));
    let svg = std::fs::read_to_string(&plot).expect("the plot");
    assert!(svg.contains("has no degrees of freedom"), "{svg}");
}
