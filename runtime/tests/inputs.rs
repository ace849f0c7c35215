//! Every reader that opens a path refuses, without blocking or reading, what is not a regular file
//! (a FIFO, `/dev/zero`, a directory) and files over the size limit of their kind, with an error
//! naming the path; and every text reader accepts a leading UTF-8 byte-order mark.

use std::path::{Path, PathBuf};

use resgen_runtime::eval::Samples;
use resgen_runtime::input::Kind;
use resgen_runtime::io::calibration;
use resgen_runtime::io::identified_model::ModelFile;
use resgen_runtime::io::log::Log;
use resgen_runtime::io::scenario;
use resgen_runtime::io::trajectory;
use resgen_runtime::parse::{LoadOptions, dh, load, par, urdf};

const BOM: &str = "\u{feff}";

fn robots() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../robots")
}

fn robot_text(name: &str) -> String {
    std::fs::read_to_string(robots().join(name)).expect("robot file")
}

fn pendulum() -> resgen_runtime::Robot {
    urdf::from_str(&robot_text("double_pendulum.urdf"), "double_pendulum.urdf").expect("the double pendulum")
}

/// A scratch directory of this test process.
fn scratch(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("resgen-inputs-{}-{tag}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch directory");
    dir
}

/// Every reader of a path, as `(kind of file, reader)`; each returns its error message.
/// A reader under test: reads a path, the error as text.
type Reader = Box<dyn Fn(&Path) -> Result<(), String>>;

fn readers() -> Vec<(&'static str, Reader)> {
    let err = |e: &dyn std::fmt::Display| e.to_string();
    vec![
        ("robot file", Box::new(move |p: &Path| load(p, &LoadOptions::default()).map(drop).map_err(|e| err(&e)))),
        ("joint log", Box::new(move |p: &Path| Log::read(p, 2).map(drop).map_err(|e| err(&e)))),
        ("thresholds file", Box::new(move |p: &Path| calibration::read(p).map(drop).map_err(|e| err(&e)))),
        ("scenario file", Box::new(move |p: &Path| scenario::read(p, &pendulum()).map(drop).map_err(|e| err(&e)))),
        ("trajectory file", Box::new(move |p: &Path| trajectory::read(p, 2).map(drop).map_err(|e| err(&e)))),
        ("model file", Box::new(move |p: &Path| ModelFile::read(p).map(drop).map_err(|e| err(&e)))),
    ]
}

/// `path` (a special file named like a file of every kind) is refused by every reader with a
/// message naming the path and `found`.
#[track_caller]
fn assert_refused(path: &Path, found: &str) {
    for (kind, read) in readers() {
        let started = std::time::Instant::now();
        let e = read(path).expect_err("refused");
        assert!(started.elapsed().as_secs() < 5, "{kind}: took {:?}", started.elapsed());
        let want = format!("not a regular file but {found}; give the path of a {kind} (a regular file)");
        assert!(e.starts_with(&path.display().to_string()), "{kind}: {e}");
        assert!(e.contains(&want), "{kind}: {want:?} not in {e:?}");
    }
}

#[cfg(unix)]
#[test]
fn a_fifo_is_refused_by_every_reader_without_blocking() {
    let dir = scratch("fifo");
    for name in ["robot.urdf", "robot.toml", "robot.par", "log.csv", "thresholds.json", "scenario.toml", "model.json"] {
        let path = dir.join(name);
        let made = std::process::Command::new("mkfifo").arg(&path).status().is_ok_and(|s| s.success());
        assert!(made, "mkfifo {}", path.display());
        assert_refused(&path, "a FIFO (named pipe)");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[cfg(unix)]
#[test]
fn dev_zero_is_refused_by_every_reader_without_reading() {
    assert_refused(Path::new("/dev/zero"), "a character device");
    // Through a link with a robot file's extension, too.
    let dir = scratch("dev-zero");
    let link = dir.join("zero.urdf");
    std::os::unix::fs::symlink("/dev/zero", &link).expect("symlink");
    assert_refused(&link, "a character device");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_directory_is_refused_by_every_reader() {
    let dir = scratch("dir");
    let sub = dir.join("robot.urdf");
    std::fs::create_dir(&sub).expect("directory");
    assert_refused(&sub, "a directory");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn files_over_the_limit_are_refused_with_the_limit() {
    let dir = scratch("large");
    let cases = [
        ("robot.urdf", Kind::Robot, 64, "robot file", "check that the path names the right file"),
        ("thresholds.json", Kind::Thresholds, 64, "thresholds file", "check that the path names the right file"),
        ("excite.csv", Kind::Trajectory, 256, "trajectory file", "sample the trajectory less densely or split it"),
        ("model.json", Kind::Model, 64, "model file", "check that the path names the right file"),
    ];
    for (name, kind, mib, what, fix) in cases {
        let path = dir.join(name);
        // Sparse: the size is set, nothing is written.
        std::fs::File::create(&path).and_then(|f| f.set_len(kind.limit() + 1)).expect("sparse file");
        let e = match kind {
            Kind::Robot => load(&path, &LoadOptions::default()).map(drop).map_err(|e| e.to_string()),
            Kind::Trajectory => trajectory::read(&path, 2).map(drop).map_err(|e| e.to_string()),
            Kind::Model => ModelFile::read(&path).map(drop).map_err(|e| e.to_string()),
            _ => calibration::read(&path).map(drop).map_err(|e| e.to_string()),
        }
        .expect_err("refused");
        let want = format!(
            "{}: {}the file has {} bytes, more than the limit of {mib} MiB for a {what}; {fix}",
            path.display(),
            if kind == Kind::Robot { "cannot read the file: " } else { "" },
            kind.limit() + 1
        );
        assert_eq!(e, want);
    }
    assert_eq!(Kind::Log.limit(), 1 << 30);
    let path = dir.join("log.csv");
    std::fs::File::create(&path).and_then(|f| f.set_len(Kind::Log.limit() + 1)).expect("sparse file");
    let e = Log::read(&path, 2).map(drop).map_err(|e| e.to_string()).expect_err("refused");
    assert!(e.ends_with("more than the limit of 1024 MiB for a joint log; split the log into shorter ones"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_byte_order_mark_is_accepted_by_the_robot_readers() {
    let bom = |name: &str| format!("{BOM}{}", robot_text(name));
    let plain = urdf::from_str(&robot_text("double_pendulum.urdf"), "p.urdf").expect("plain URDF");
    let with = urdf::from_str(&bom("double_pendulum.urdf"), "p.urdf").expect("URDF with a BOM");
    assert_eq!(with.joints(), plain.joints());
    let plain = dh::from_str(&robot_text("puma560.toml"), "p.toml").expect("plain DH");
    let with = dh::from_str(&bom("puma560.toml"), "p.toml").expect("DH with a BOM");
    assert_eq!(with.joints(), plain.joints());
    let plain = par::from_str(&robot_text("yumi_left.par"), "y.par", &[]).expect("plain .par");
    let with = par::from_str(&bom("yumi_left.par"), "y.par", &[]).expect(".par with a BOM");
    assert_eq!(with.joints(), plain.joints());
    // Through `load`, from a file.
    let dir = scratch("bom");
    let path = dir.join("yumi.par");
    std::fs::write(&path, bom("yumi_left.par")).expect("write");
    assert_eq!(load(&path, &LoadOptions::default()).expect("load").joints(), plain.joints());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_byte_order_mark_is_accepted_before_a_log_header() {
    let traj = "t,q1,qd1,qdd1\n0,0.5,0,1\n0.001,0.5000005,0.001,1\n";
    let plain = trajectory::parse(traj, "e.csv", 1).expect("plain trajectory");
    assert_eq!(trajectory::parse(&format!("{BOM}{traj}"), "e.csv", 1).expect("trajectory with a BOM"), plain);
    let text = "t,q1,tau1\n0,0.5,1\n0.001,0.25,2\n";
    let plain = Log::parse(text, "l.csv", 1).expect("plain log");
    assert_eq!(Log::parse(&format!("{BOM}{text}"), "l.csv", 1).expect("log with a BOM"), plain);
    let dir = scratch("bom-log");
    let path = dir.join("l.csv");
    std::fs::write(&path, format!("{BOM}{text}")).expect("write");
    assert_eq!(Log::read(&path, 1).expect("read"), plain);
    let _ = std::fs::remove_dir_all(&dir);
    // A BOM elsewhere is still an error, with a message naming the column.
    let e = Log::parse(&format!("t,q1,tau1\n{BOM}0,0.5,1\n"), "l.csv", 1).unwrap_err().to_string();
    assert!(e.starts_with("l.csv:2: column `t`"), "{e}");
}

#[test]
fn a_byte_order_mark_is_accepted_before_json() {
    let samples = r#"{"samples": [{"q": [0.1, 0.2], "qd": [0, 0], "qdd": [1, 2]}]}"#;
    let plain = Samples::from_json(samples).expect("plain samples");
    assert_eq!(Samples::from_json(&format!("{BOM}{samples}")).expect("samples with a BOM"), plain);
    let thresholds = r#"{"format": "resgen-velocity-thresholds", "version": 1, "dt": 0.001,
        "discretization": "exact", "joints": [{"gain": 100.0, "gamma": 0.02, "bin_width": 0.06,
        "first_bin": 0, "bins": [{"fme": 0.01, "slope": 0.3, "lower": -0.002, "upper": 0.002, "samples": 3}]}]}"#;
    let plain = calibration::parse(thresholds, "t.json").expect("plain thresholds");
    assert_eq!(calibration::parse(&format!("{BOM}{thresholds}"), "t.json").expect("with a BOM"), plain);
}

#[test]
fn a_byte_order_mark_is_accepted_before_a_scenario() {
    let robot = pendulum();
    for (text, json) in [(r#"{"duration": 0.5}"#, true), ("duration = 0.5\n", false)] {
        let plain = scenario::parse(text, "s", json, &robot).expect("plain scenario");
        let with = scenario::parse(&format!("{BOM}{text}"), "s", json, &robot).expect("scenario with a BOM");
        assert_eq!(with.scenario.duration, plain.scenario.duration);
    }
}
