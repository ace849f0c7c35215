//! `resgen generate`: writes a robot's crate (`Cargo.toml`, `src/lib.rs`) with
//! [`resgen_codegen::generate`] and [`GeneratedCrate::write_to`], which rewrites only the files
//! whose bytes change.
//!
//! The crate's optional `resgen-runtime` dependency points at the runtime crate of the source tree
//! this binary was built from, by a path relative to the output directory. A crate written directly
//! under the resgen workspace's `generated/` directory is a workspace member (`generated/*`); any
//! other gets an empty `[workspace]` table so that it builds on its own.

use std::path::{Path, PathBuf};
use std::time::Instant;

use clap::Args;
use resgen_codegen::estimate::{GENERATED_SIZE_LIMIT, GENERATED_SIZE_WARNING, estimate};
use resgen_codegen::{CrateOptions, GeneratedCrate, WrittenFiles, source_label};
use resgen_runtime::Robot;
use resgen_runtime::spatial::Real;

use crate::error::Error;
use crate::robot::RobotArgs;

/// Arguments of `resgen generate`.
#[derive(Debug, Args)]
pub struct GenerateArgs {
    /// The robot.
    #[command(flatten)]
    pub robot: RobotArgs,
    /// Output directory of the crate (created if needed; files are rewritten only when they change).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Package name (default: resgen-<DIR's name with '_' as '-'>).
    #[arg(long, value_name = "PACKAGE")]
    pub name: Option<String>,
    /// Largest estimated size of src/lib.rs to generate (MB); the estimate comes from the robot's
    /// tree structure, before anything is derived (a warning is printed beyond 16 MB).
    #[arg(long, value_name = "MB", default_value_t = GENERATED_SIZE_LIMIT / 1_000_000)]
    pub max_size: u64,
}

/// `resgen generate`: loads the robot (warnings on stderr), writes its crate and prints the
/// summary on stderr.
///
/// # Errors
/// As [`summary`].
pub fn run(args: &GenerateArgs) -> Result<(), Error> {
    let robot = args.robot.load()?;
    let text = summary(&robot, &args.robot.robot, &args.robot.locks, &args.out, args.name.as_deref(), args.max_size)?;
    eprint!("{text}");
    Ok(())
}

/// The resgen workspace this binary was built from (canonical).
///
/// # Errors
/// When the directory no longer exists (a binary copied away from its source tree).
pub fn workspace_root() -> Result<PathBuf, Error> {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/..");
    std::fs::canonicalize(dir).map_err(|source| Error::Workspace { dir, source })
}

/// The `resgen-runtime` crate directory of that workspace (canonical).
///
/// # Errors
/// When it does not exist.
pub fn runtime_dir() -> Result<PathBuf, Error> {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../runtime");
    std::fs::canonicalize(dir).map_err(|source| Error::RuntimeCrate { dir, source })
}

/// `to` relative to the directory `from` (both canonical), with `/` separators, for `Cargo.toml`.
///
/// # Errors
/// When no relative path exists (e.g. different Windows drives).
pub fn relative(to: &Path, from: &Path) -> Result<String, Error> {
    let rel = pathdiff::diff_paths(to, from)
        .ok_or_else(|| Error::NoRelativePath { from: from.to_path_buf(), to: to.to_path_buf() })?;
    let s = rel.to_string_lossy().replace('\\', "/");
    Ok(if s.is_empty() { ".".to_string() } else { s })
}

/// The default package name for output directory `dir`: `resgen-<dir name>` with `_` → `-` (and any
/// character Cargo does not allow in a package name → `-`).
pub fn default_package(dir: &Path) -> String {
    let name = dir.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let name: String = name
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() || c == '-' { c.to_ascii_lowercase() } else { '-' })
        .collect();
    let name = name.trim_matches('-');
    if name.is_empty() { "resgen-robot".to_string() } else { format!("resgen-{name}") }
}

/// Whether the crate directory `out` (canonical) is a member of the resgen workspace, whose
/// `generated/` directory (canonical, if it exists) is `generated`: the workspace's members include
/// `generated/*`, so exactly the direct children of that directory are.
pub fn is_workspace_member(out: &Path, generated: Option<&Path>) -> bool {
    generated.is_some() && out.parent() == generated
}

/// Checks a `--name` value: a valid Cargo package name.
fn check_package(name: &str) -> Result<(), Error> {
    let ok_chars = name.chars().all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_');
    if name.is_empty() || !ok_chars || !name.starts_with(|c: char| c.is_ascii_alphabetic()) {
        return Err(Error::PackageName { name: name.to_string() });
    }
    Ok(())
}

/// The header label of the crate: the robot file as given when relative (so that the checked-in
/// crates name `robots/panda.urdf`), else its file name, followed by the locks.
pub fn label(robot_file: &Path, locks: &[(String, Real)]) -> String {
    let file = if robot_file.is_relative() {
        robot_file.to_string_lossy().into_owned()
    } else {
        robot_file.file_name().map(|f| f.to_string_lossy().into_owned()).unwrap_or_default()
    };
    source_label(&file, locks)
}

/// What [`write_crate`] did.
#[derive(Debug)]
pub struct Written {
    /// The generated crate.
    pub krate: GeneratedCrate,
    /// Which of its files changed (and were written).
    pub files: WrittenFiles,
    /// Seconds spent deriving and emitting.
    pub seconds: f64,
}

/// Checks the estimated size of `robot`'s crate against `max_mb` (MB) before anything is derived,
/// and prints a warning on stderr beyond [`GENERATED_SIZE_WARNING`].
///
/// # Errors
/// [`Error::TooLarge`] beyond the limit.
pub fn check_size(robot: &Robot, max_mb: u64) -> Result<(), Error> {
    let e = estimate(robot);
    let mb = e.lib_rs_bytes as f64 / 1e6;
    if e.lib_rs_bytes > max_mb.saturating_mul(1_000_000) {
        return Err(Error::TooLarge {
            robot: robot.name().to_string(),
            dof: robot.dof(),
            estimate_mb: mb,
            limit_mb: max_mb,
            memory_gb: e.memory_bytes as f64 / 1e9,
        });
    }
    if e.lib_rs_bytes > GENERATED_SIZE_WARNING {
        eprintln!(
            "warning: robot \"{}\" ({} DoF): the generated src/lib.rs is estimated at {mb:.0} MB; generation takes about {:.1} GB of memory and compiling the crate takes minutes",
            robot.name(),
            robot.dof(),
            e.memory_bytes as f64 / 1e9,
        );
    }
    Ok(())
}

/// Generates `robot`'s crate into `dir` (created if needed) with the given options; `standalone`
/// and `runtime_path` are filled in from `dir` when `None`. The size is checked first
/// ([`check_size`], limit `max_mb` MB).
///
/// # Errors
/// When the crate is estimated beyond the limit, the directory cannot be created or written, or
/// the workspace paths are unavailable.
pub fn write_crate(
    robot: &Robot,
    dir: &Path,
    label: String,
    package: Option<String>,
    standalone: Option<bool>,
    max_mb: u64,
) -> Result<Written, Error> {
    check_size(robot, max_mb)?;
    std::fs::create_dir_all(dir).map_err(|source| Error::OutputDir { path: dir.to_path_buf(), source })?;
    let out = std::fs::canonicalize(dir).map_err(|source| Error::Resolve { path: dir.to_path_buf(), source })?;
    let runtime_path = relative(&runtime_dir()?, &out)?;
    let standalone = match standalone {
        Some(s) => s,
        None => {
            let generated = workspace_root().ok().and_then(|w| std::fs::canonicalize(w.join("generated")).ok());
            !is_workspace_member(&out, generated.as_deref())
        }
    };
    let package = Some(package.unwrap_or_else(|| default_package(&out)));
    let options = CrateOptions { source_label: label, runtime_path, package, standalone };
    let start = Instant::now();
    let krate = resgen_codegen::generate(robot, &options)?;
    let seconds = start.elapsed().as_secs_f64();
    let files = krate.write_to(dir)?;
    Ok(Written { krate, files, seconds })
}

/// Writes the crate (estimated at most `max_mb` MB) and returns the summary for stderr (one line,
/// then the op-count table).
///
/// # Errors
/// As [`write_crate`], and for an invalid `--name`.
pub fn summary(
    robot: &Robot,
    robot_file: &Path,
    locks: &[(String, Real)],
    out: &Path,
    name: Option<&str>,
    max_mb: u64,
) -> Result<String, Error> {
    if let Some(n) = name {
        check_package(n)?;
    }
    let w = write_crate(robot, out, label(robot_file, locks), name.map(String::from), None, max_mb)?;
    let state = |changed: bool| if changed { "written" } else { "unchanged" };
    let mut text = format!(
        "generated {} ({} DoF, package {}) in {}: Cargo.toml {}, src/lib.rs {}; {:.2} s\n",
        robot.name(),
        robot.dof(),
        w.krate.package,
        out.display(),
        state(w.files.cargo_toml),
        state(w.files.lib_rs),
        w.seconds,
    );
    text.push_str(&crate::ops::render(&w.krate.ops));
    Ok(text)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn package_names_and_labels() {
        assert_eq!(default_package(Path::new("generated/double_pendulum")), "resgen-double-pendulum");
        assert_eq!(default_package(Path::new("/tmp/My Robot")), "resgen-my-robot");
        assert_eq!(default_package(Path::new("/")), "resgen-robot");
        assert!(check_package("resgen-x_1").is_ok());
        assert!(check_package("1x").is_err_and(|e| e.to_string().contains("--name")));
        assert!(check_package("a b").is_err());
        let locks = vec![("panda_finger_joint1".to_string(), 0.0), ("j".to_string(), -0.5)];
        assert_eq!(
            label(Path::new("robots/panda.urdf"), &locks),
            "robots/panda.urdf --lock panda_finger_joint1=0 --lock j=-0.5"
        );
        assert_eq!(label(Path::new("/abs/dir/ur5.urdf"), &[]), "ur5.urdf");
    }

    #[test]
    fn only_direct_children_of_generated_are_members() {
        let g = Some(Path::new("/ws/generated"));
        assert!(is_workspace_member(Path::new("/ws/generated/panda"), g));
        assert!(!is_workspace_member(Path::new("/ws/generated/a/panda"), g));
        assert!(!is_workspace_member(Path::new("/ws/generated"), g));
        assert!(!is_workspace_member(Path::new("/tmp/panda"), g));
        assert!(!is_workspace_member(Path::new("/ws/generated/panda"), None));
    }

    #[test]
    fn relative_paths_use_slashes() {
        assert_eq!(
            relative(Path::new("/a/runtime"), Path::new("/a/generated/panda")).ok().as_deref(),
            Some("../../runtime")
        );
        assert_eq!(relative(Path::new("/a"), Path::new("/a")).ok().as_deref(), Some("."));
    }
}
