//! Text output of the subcommands: aligned tables (`resgen info`, `resgen compare`, the op counts),
//! stdout that tolerates a closed pipe, and the output files.
//!
//! Output files keep three rules, here and nowhere else:
//!
//! * **Nothing a user gave is overwritten.** [`check_outputs`] compares every output of a command
//!   with every input (robot file, scenario, log, calibration) and with the other outputs by
//!   identity: the canonical path (so symbolic links, `..` and the letter case of a
//!   case-insensitive file system are seen through) and, on Unix, the device and inode of an
//!   existing file (so a hard link to an input is refused too). Two outputs that do not exist yet
//!   and differ only in letter case count as one file (they are one on a case-insensitive file
//!   system).
//! * **Outputs are validated before the work starts** ([`prepare_output`]): the path is not a
//!   directory nor a read-only file, and its directory exists or can be created, and is writable.
//! * **Outputs are written atomically** ([`write_output`]): into a temporary file in the same
//!   directory, then renamed over the target, so an interrupted run leaves the old file whole. An
//!   existing file keeps its permissions, and a symbolic link stays a link (its target is
//!   replaced). A device or FIFO (`/dev/null`) is written in place.

use std::fmt::Write as _;
use std::fs::Metadata;
use std::io::Write as _;
use std::path::{Component, Path, PathBuf};

use crate::error::Error;

/// Column alignment.
#[derive(Clone, Copy)]
pub enum Align {
    /// Padded on the right.
    Left,
    /// Padded on the left.
    Right,
}

/// Writes `rows` as columns separated by two spaces and indented by two; when `header_rows` is
/// `Some(k)`, the first `k` rows are a header followed by a rule.
pub fn table(out: &mut String, header_rows: Option<usize>, align: &[Align], rows: &[Vec<String>]) {
    let cols = rows.iter().map(Vec::len).max().unwrap_or(0);
    let mut width = vec![0usize; cols];
    for row in rows {
        for (w, cell) in width.iter_mut().zip(row) {
            *w = (*w).max(cell.chars().count());
        }
    }
    let line = |out: &mut String, row: &[String]| {
        let mut s = String::from(" ");
        for (k, cell) in row.iter().enumerate() {
            let pad = width[k].saturating_sub(cell.chars().count());
            s.push(' ');
            match align.get(k).copied().unwrap_or(Align::Left) {
                Align::Left => {
                    s.push_str(cell);
                    s.extend(std::iter::repeat_n(' ', pad));
                }
                Align::Right => {
                    s.extend(std::iter::repeat_n(' ', pad));
                    s.push_str(cell);
                }
            }
            s.push(' ');
        }
        let _ = writeln!(out, "{}", s.trim_end());
    };
    for (r, row) in rows.iter().enumerate() {
        line(out, row);
        if header_rows == Some(r + 1) {
            let total: usize = width.iter().sum::<usize>() + 2 * cols.saturating_sub(1);
            let _ = writeln!(out, "  {}", "-".repeat(total));
        }
    }
}

/// A number for a message: four significant digits, in scientific notation outside
/// [1e-4, 1e6) (`0.06`, `1e-300`, `6.4e299`), never hundreds of zeros.
pub fn number(x: f64) -> String {
    let a = x.abs();
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let trim = |s: String| if s.contains('.') { s.trim_end_matches('0').trim_end_matches('.').to_string() } else { s };
    if (1e-4..1e6).contains(&a) {
        let decimals = (3 - a.log10().floor() as i32).max(0) as usize;
        trim(format!("{x:.decimals$}"))
    } else {
        let s = format!("{x:.3e}");
        match s.split_once('e') {
            Some((mantissa, exp)) => format!("{}e{exp}", trim(mantissa.to_string())),
            None => s,
        }
    }
}

/// Writes `text` to stdout; a closed pipe (`resgen info … | head`) is not an error.
///
/// # Errors
/// When stdout cannot be written for another reason.
pub fn print_stdout(text: &str) -> Result<(), Error> {
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
        Err(e) => Err(Error::Stdout(e)),
    }
}

/// Why an output path cannot be used ([`Error::OutputPath`]).
#[derive(Debug, thiserror::Error)]
pub enum OutputProblem {
    /// The path is a directory: give a file path.
    #[error("is a directory; give a file path")]
    IsDirectory,
    /// The file is read-only: make it writable or choose another path.
    #[error("the file is read-only; make it writable or choose another path")]
    ReadOnly,
    /// A file stands where a directory above the output must be.
    #[error("{} is a file, not a directory", file.display())]
    UnderFile {
        /// The file.
        file: PathBuf,
    },
    /// The output's directory cannot be written (permissions, a read-only file system).
    #[error("cannot write in {}: {source}", dir.display())]
    NotWritable {
        /// The directory (or the nearest existing one above it).
        dir: PathBuf,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// The path cannot be resolved (a current directory that was removed).
    #[error("cannot resolve the path: {source}")]
    Resolve {
        /// Why.
        #[source]
        source: std::io::Error,
    },
}

/// A file a subcommand reads or writes, for [`check_outputs`]: what names it (`--log`, `the robot
/// file`) and its path, if given.
pub type NamedPath<'a> = (&'static str, Option<&'a Path>);

/// Checks a command's outputs before its work starts: each path is usable ([`prepare_output`]), no
/// output is one of the `inputs`, and no two outputs are the same file.
///
/// # Errors
/// [`Error::OutputPath`] for an unusable path, [`Error::OutputIsInput`] for an output that is an
/// input, [`Error::SameOutput`] for two outputs that are one file.
pub fn check_outputs(inputs: &[NamedPath<'_>], outputs: &[NamedPath<'_>]) -> Result<(), Error> {
    let inputs: Vec<(&'static str, &Path, Identity)> = inputs
        .iter()
        .filter_map(|&(what, path)| path.map(|p| (what, p)))
        .filter_map(|(what, path)| Some((what, path, identity(path).ok()?)))
        .filter(|(_, _, id)| id.exists)
        .collect();
    let mut checked: Vec<(&'static str, &Path, Identity)> = Vec::new();
    for (option, path) in outputs.iter().filter_map(|&(option, path)| path.map(|p| (option, p))) {
        let id = prepare_output(option, path)?;
        // An output that does not exist yet is never an input, whatever its letter case: on a
        // case-insensitive file system it would exist.
        if let Some((what, input, _)) = inputs.iter().find(|(_, _, i)| id.same_file(i) == Some(false)) {
            return Err(Error::OutputIsInput { option, output: path.to_path_buf(), what, input: input.to_path_buf() });
        }
        if let Some((first, other, case_only)) =
            checked.iter().find_map(|(o, p, i)| id.same_file(i).map(|case_only| (*o, *p, case_only)))
        {
            return Err(Error::SameOutput {
                first,
                first_path: other.to_path_buf(),
                second: option,
                second_path: path.to_path_buf(),
                case_only,
            });
        }
        checked.push((option, path, id));
    }
    Ok(())
}

/// Checks one output path before the work starts: it is not a directory nor a read-only file, and
/// its directory exists (or the nearest existing one above it is a directory, where the rest can
/// be created) and is writable (a temporary file can be made in it). A device or FIFO passes as
/// it is.
///
/// # Errors
/// [`Error::OutputPath`] naming `option`, the path and the problem.
pub fn prepare_output(option: &'static str, path: &Path) -> Result<Identity, Error> {
    let fail = |problem| Error::OutputPath { option, path: path.to_path_buf(), problem };
    let id = identity(path).map_err(|source| fail(OutputProblem::Resolve { source }))?;
    let dir = match &id.metadata {
        Some(m) if m.is_dir() => return Err(fail(OutputProblem::IsDirectory)),
        Some(m) if !m.is_file() => return Ok(id),
        Some(m) if m.permissions().readonly() => return Err(fail(OutputProblem::ReadOnly)),
        Some(_) => id.path.parent().map_or_else(|| PathBuf::from("."), Path::to_path_buf),
        None => {
            let (dir, metadata) =
                nearest_existing(&id.path).map_err(|source| fail(OutputProblem::Resolve { source }))?;
            if !metadata.is_dir() {
                return Err(fail(OutputProblem::UnderFile { file: dir }));
            }
            dir
        }
    };
    probe(&dir).map_err(|source| fail(OutputProblem::NotWritable { dir, source }))?;
    Ok(id)
}

/// Whether a file can be created in `dir`: creates a file of a fresh name there and removes it.
///
/// # Errors
/// The operating system's reason when the file cannot be created.
fn probe(dir: &Path) -> std::io::Result<()> {
    let nanos = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.subsec_nanos());
    let name = format!(".resgen-check-{}-{nanos}", std::process::id());
    let path = dir.join(name);
    std::fs::OpenOptions::new().write(true).create_new(true).open(&path)?;
    std::fs::remove_file(&path)
}

/// Writes an output file atomically: creates the directories above it, writes a temporary file
/// next to it and renames it over the file (a device or FIFO is written in place).
///
/// # Errors
/// [`Error::Write`] naming the file.
pub fn write_output(path: &Path, bytes: &[u8]) -> Result<(), Error> {
    let err = |source| Error::Write { path: path.to_path_buf(), source };
    let id = identity(path).map_err(err)?;
    let permissions = match &id.metadata {
        Some(m) if !m.is_file() && !m.is_dir() => return std::fs::write(&id.path, bytes).map_err(err),
        Some(m) => Some(m.permissions()),
        None => None,
    };
    let dir = id.path.parent().unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir).map_err(err)?;
    let mut builder = tempfile::Builder::new();
    builder.prefix(".resgen-").suffix(".tmp");
    #[cfg(unix)]
    if permissions.is_none() {
        // What `File::create` gives a new file: read-write for all, less the umask.
        use std::os::unix::fs::PermissionsExt as _;
        builder.permissions(std::fs::Permissions::from_mode(0o666));
    }
    let mut tmp = builder.tempfile_in(dir).map_err(err)?;
    tmp.write_all(bytes).map_err(err)?;
    if let Some(p) = permissions {
        tmp.as_file().set_permissions(p).map_err(err)?;
    }
    tmp.as_file().sync_all().map_err(err)?;
    tmp.persist(&id.path).map_err(|e| err(e.error))?;
    Ok(())
}

/// Writes an output file as [`write_output`] does unless it already holds exactly `bytes` (so its
/// modification time stays and nothing rebuilds). Returns whether it wrote.
///
/// # Errors
/// As [`write_output`].
pub fn write_if_changed(path: &Path, bytes: &[u8]) -> Result<bool, Error> {
    if std::fs::read(path).is_ok_and(|old| old == bytes) {
        return Ok(false);
    }
    write_output(path, bytes)?;
    Ok(true)
}

/// What a path is on disk, for comparing files and writing them.
#[derive(Debug)]
pub struct Identity {
    /// The canonical path: of the file when it exists, else of its nearest existing ancestor
    /// joined with the rest (whose `..` are resolved by name: none of it exists, so none of it is
    /// a link).
    path: PathBuf,
    /// The file's metadata, when it exists.
    metadata: Option<Metadata>,
    /// Whether it exists as a regular file (devices and FIFOs are never one of the inputs).
    exists: bool,
}

impl Identity {
    /// Whether `self` and `other` are the same regular file: `Some(false)` when their canonical
    /// paths (or, on Unix, device and inode) are equal, `Some(true)` when one does not exist yet and
    /// the paths differ only in letter case, `None` otherwise.
    fn same_file(&self, other: &Identity) -> Option<bool> {
        let special = |i: &Identity| i.metadata.as_ref().is_some_and(|m| !m.is_file());
        if special(self) || special(other) {
            return None;
        }
        if self.path == other.path || (self.exists && other.exists && same_inode(self, other)) {
            return Some(false);
        }
        let lower = |i: &Identity| i.path.to_string_lossy().to_lowercase();
        ((!self.exists || !other.exists) && lower(self) == lower(other)).then_some(true)
    }
}

/// Whether two existing files have the same device and inode.
#[cfg(unix)]
fn same_inode(a: &Identity, b: &Identity) -> bool {
    use std::os::unix::fs::MetadataExt as _;
    match (&a.metadata, &b.metadata) {
        (Some(x), Some(y)) => x.dev() == y.dev() && x.ino() == y.ino(),
        _ => false,
    }
}

/// Without inodes the canonical path decides.
#[cfg(not(unix))]
fn same_inode(_: &Identity, _: &Identity) -> bool {
    false
}

/// The [`Identity`] of `path`.
///
/// # Errors
/// When no ancestor of `path` can be resolved (a current directory that was removed).
fn identity(path: &Path) -> std::io::Result<Identity> {
    let path = match std::fs::canonicalize(path) {
        Ok(p) => p,
        Err(_) => {
            let (base, _) = nearest_existing(path)?;
            let rest = path.strip_prefix(&base).unwrap_or(path);
            let mut p = std::fs::canonicalize(base)?;
            for c in rest.components() {
                match c {
                    Component::ParentDir => {
                        p.pop();
                    }
                    Component::Normal(name) => p.push(name),
                    _ => {}
                }
            }
            p
        }
    };
    let metadata = std::fs::metadata(&path).ok();
    let exists = metadata.as_ref().is_some_and(Metadata::is_file);
    Ok(Identity { path, metadata, exists })
}

/// The nearest proper ancestor of `path` that exists (`.` for a relative path none of whose
/// ancestors do), with its metadata.
///
/// # Errors
/// When none exists (a current directory that was removed).
fn nearest_existing(path: &Path) -> std::io::Result<(PathBuf, Metadata)> {
    let mut last = None;
    for a in path.ancestors().skip(1) {
        let a = if a.as_os_str().is_empty() { Path::new(".") } else { a };
        match std::fs::metadata(a) {
            Ok(m) => return Ok((a.to_path_buf(), m)),
            Err(e) => last = Some(e),
        }
    }
    match last {
        Some(e) => Err(e),
        None => std::fs::metadata(".").map(|m| (PathBuf::from("."), m)),
    }
}
