//! Input files: every reader of the crate (robot files, joint logs, samples, scenarios, calibrated
//! thresholds) and of the CLI reads its file through [`read_text`], which refuses what is not a
//! regular file and what is larger than the limit of its [`Kind`] before reading it into memory.
//!
//! A FIFO, a character device such as `/dev/zero` or `/dev/stdin`, a socket or a directory is
//! refused from its metadata, without opening it (opening a FIFO blocks until a writer comes,
//! reading `/dev/zero` never ends). The limits, far above any real file of the kind:
//!
//! | kind | limit |
//! |---|---|
//! | robot file (URDF, DH/MDH TOML, `.par`) | 64 MiB |
//! | joint log (CSV) | 1 GiB |
//! | samples file, reference file (JSON) | 256 MiB |
//! | trajectory file (CSV) | 256 MiB |
//! | scenario file (TOML, JSON) | 16 MiB |
//! | thresholds file (JSON) | 64 MiB |
//! | identified model (`MODEL.json`) | 64 MiB |
//!
//! Text readers also accept a leading UTF-8 byte-order mark (as written by some Windows editors):
//! [`strip_bom`] removes it before parsing.

use std::io::Read;
use std::path::Path;

/// What an input file holds, which sets its size limit and how errors name it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum Kind {
    /// A robot description (URDF, DH/MDH TOML, openSYMORO `.par`).
    Robot,
    /// A joint log (CSV).
    Log,
    /// A samples file of `resgen eval` (JSON).
    Samples,
    /// A reference file of `resgen compare` (JSON).
    Reference,
    /// A simulation scenario (TOML, JSON).
    Scenario,
    /// A reference trajectory (CSV `t,q1..qn,qd1..qdn,qdd1..qddn`).
    Trajectory,
    /// Calibrated velocity thresholds (JSON).
    Thresholds,
    /// An identified dynamic model (`MODEL.json` of `resgen identify`).
    Model,
}

const MIB: u64 = 1 << 20;

impl Kind {
    /// The largest file of this kind that is read, in bytes (the table of the [module docs](self)).
    pub const fn limit(self) -> u64 {
        match self {
            Kind::Robot | Kind::Thresholds | Kind::Model => 64 * MIB,
            Kind::Log => 1024 * MIB,
            Kind::Samples | Kind::Reference | Kind::Trajectory => 256 * MIB,
            Kind::Scenario => 16 * MIB,
        }
    }

    /// How the file is named in messages (`robot file`, `joint log`, …).
    pub const fn name(self) -> &'static str {
        match self {
            Kind::Robot => "robot file",
            Kind::Log => "joint log",
            Kind::Samples => "samples file",
            Kind::Reference => "reference file",
            Kind::Scenario => "scenario file",
            Kind::Trajectory => "trajectory file",
            Kind::Thresholds => "thresholds file",
            Kind::Model => "model file",
        }
    }

    /// What to do with a file over the limit.
    const fn too_large_fix(self) -> &'static str {
        match self {
            Kind::Log => "split the log into shorter ones",
            Kind::Samples | Kind::Reference => "split the states over several files",
            Kind::Trajectory => "sample the trajectory less densely or split it",
            Kind::Robot | Kind::Scenario | Kind::Thresholds | Kind::Model => "check that the path names the right file",
        }
    }
}

/// Why [`read_text`] refused a path before reading it. It reaches the caller as the source of a
/// [`std::io::Error`] (of kind [`InvalidInput`](std::io::ErrorKind::InvalidInput) or
/// [`FileTooLarge`](std::io::ErrorKind::FileTooLarge)), so every reader's `Io` error carries it
/// with the file name.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum InputError {
    /// The path names a FIFO, a device, a socket or a directory, which could block or never end
    /// when read. Give the path of a regular file (write a stream to a file first).
    #[error("not a regular file but {found}; give the path of a {kind} (a regular file)")]
    NotAFile {
        /// What the path names, e.g. `a FIFO (named pipe)`.
        found: &'static str,
        /// The kind of file expected ([`Kind::name`]).
        kind: &'static str,
    },
    /// The file is larger than the limit of its kind ([`Kind::limit`]).
    #[error("the file has {size} bytes, more than the limit of {limit_mib} MiB for a {kind}; {fix}")]
    TooLarge {
        /// The file's size in bytes (at least; reading stops past the limit).
        size: u64,
        /// The limit in MiB.
        limit_mib: u64,
        /// The kind of file ([`Kind::name`]).
        kind: &'static str,
        /// What to do.
        fix: &'static str,
    },
}

/// What a non-regular file type is.
fn describe(t: std::fs::FileType) -> &'static str {
    if t.is_dir() {
        return "a directory";
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if t.is_fifo() {
            return "a FIFO (named pipe)";
        }
        if t.is_char_device() {
            return "a character device";
        }
        if t.is_block_device() {
            return "a block device";
        }
        if t.is_socket() {
            return "a socket";
        }
    }
    "a special file"
}

fn not_a_file(t: std::fs::FileType, kind: Kind) -> std::io::Error {
    std::io::Error::new(
        std::io::ErrorKind::InvalidInput,
        InputError::NotAFile { found: describe(t), kind: kind.name() },
    )
}

fn too_large(size: u64, kind: Kind) -> std::io::Error {
    std::io::Error::new(
        std::io::ErrorKind::FileTooLarge,
        InputError::TooLarge { size, limit_mib: kind.limit() / MIB, kind: kind.name(), fix: kind.too_large_fix() },
    )
}

/// Opens `path` for streaming after the checks of [`read_text`]: a regular file of at most
/// `kind.limit()` bytes. The reader stops one byte past the limit; a caller that reads more than
/// `kind.limit()` bytes reports [`limit_exceeded`].
///
/// # Errors
/// As [`read_text`], before anything is read.
pub fn open(path: &Path, kind: Kind) -> std::io::Result<std::io::Take<std::fs::File>> {
    let meta = std::fs::metadata(path)?;
    if !meta.is_file() {
        return Err(not_a_file(meta.file_type(), kind));
    }
    if meta.len() > kind.limit() {
        return Err(too_large(meta.len(), kind));
    }
    let file = std::fs::File::open(path)?;
    let meta = file.metadata()?;
    if !meta.is_file() {
        return Err(not_a_file(meta.file_type(), kind));
    }
    Ok(file.take(kind.limit() + 1))
}

/// The error of a file that grew past `kind.limit()` while it was read (`size` bytes read).
pub fn limit_exceeded(size: u64, kind: Kind) -> std::io::Error {
    too_large(size, kind)
}

/// Checks that `path` is a regular file of at most `kind.limit()` bytes, then reads it as UTF-8.
///
/// # Errors
/// The I/O errors of opening and reading (missing file, permissions, text that is not UTF-8), and
/// an [`InputError`] (as the source of the [`std::io::Error`]) for a path that is not a regular
/// file or a file over the limit.
pub fn read_text(path: &Path, kind: Kind) -> std::io::Result<String> {
    String::from_utf8(read_bytes(path, kind)?)
        .map_err(|_| std::io::Error::new(std::io::ErrorKind::InvalidData, "stream did not contain valid UTF-8"))
}

/// Checks that `path` is a regular file of at most `kind.limit()` bytes, then reads its bytes.
///
/// # Errors
/// As [`read_text`], but any bytes are accepted.
pub fn read_bytes(path: &Path, kind: Kind) -> std::io::Result<Vec<u8>> {
    // The reader stops one byte past the limit, so a file that grows while it is read is caught.
    let mut file = open(path, kind)?;
    let mut bytes = Vec::with_capacity(usize::try_from(file.get_ref().metadata()?.len()).unwrap_or(0));
    file.read_to_end(&mut bytes)?;
    if bytes.len() as u64 > kind.limit() {
        return Err(too_large(bytes.len() as u64, kind));
    }
    Ok(bytes)
}

/// `bytes` as text: UTF-8 when they are, else Latin-1 (ISO 8859-1, every byte one character, as
/// the original SYMORO+ files are written); the flag says whether the fallback was taken.
pub fn utf8_or_latin1(bytes: Vec<u8>) -> (String, bool) {
    match String::from_utf8(bytes) {
        Ok(text) => (text, false),
        Err(e) => (e.into_bytes().iter().map(|&b| char::from(b)).collect(), true),
    }
}

/// `text` without a leading UTF-8 byte-order mark (U+FEFF), which text readers accept.
pub fn strip_bom(text: &str) -> &str {
    text.strip_prefix('\u{feff}').unwrap_or(text)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn refusal(path: &Path, kind: Kind) -> String {
        let e = read_text(path, kind).expect_err("refused");
        let inner = e.get_ref().and_then(|s| s.downcast_ref::<InputError>());
        assert!(inner.is_some(), "not an InputError: {e:?}");
        e.to_string()
    }

    #[test]
    fn directories_are_refused() {
        let dir = std::env::temp_dir();
        assert_eq!(
            refusal(&dir, Kind::Robot),
            "not a regular file but a directory; give the path of a robot file (a regular file)"
        );
    }

    #[cfg(unix)]
    #[test]
    fn devices_are_refused_without_reading() {
        let e = refusal(Path::new("/dev/zero"), Kind::Log);
        assert_eq!(e, "not a regular file but a character device; give the path of a joint log (a regular file)");
    }

    #[cfg(unix)]
    #[test]
    fn fifos_are_refused_without_blocking() {
        let dir = std::env::temp_dir().join(format!("resgen-input-fifo-{}", std::process::id()));
        let _ = std::fs::remove_file(&dir);
        let made = std::process::Command::new("mkfifo").arg(&dir).status().is_ok_and(|s| s.success());
        assert!(made, "mkfifo failed");
        let e = refusal(&dir, Kind::Scenario);
        let _ = std::fs::remove_file(&dir);
        assert_eq!(e, "not a regular file but a FIFO (named pipe); give the path of a scenario file (a regular file)");
    }

    #[test]
    fn files_over_the_limit_are_refused_before_reading() {
        let path = std::env::temp_dir().join(format!("resgen-input-large-{}.json", std::process::id()));
        let file = std::fs::File::create(&path).expect("temp file");
        // A sparse file: its size is set without writing the bytes.
        file.set_len(Kind::Scenario.limit() + 1).expect("set_len");
        let e = refusal(&path, Kind::Scenario);
        assert_eq!(
            e,
            format!(
                "the file has {} bytes, more than the limit of 16 MiB for a scenario file; check that the path names the right file",
                16 * MIB + 1
            )
        );
        let text = read_text(&path, Kind::Log).map(|t| t.len());
        let _ = std::fs::remove_file(&path);
        assert_eq!(text.ok(), Some(16 * MIB as usize + 1), "within the log limit it is read");
    }

    #[test]
    fn a_byte_order_mark_is_stripped_once() {
        assert_eq!(strip_bom("\u{feff}t,q1"), "t,q1");
        assert_eq!(strip_bom("t,q1"), "t,q1");
        assert_eq!(strip_bom("\u{feff}\u{feff}x"), "\u{feff}x");
    }
}
