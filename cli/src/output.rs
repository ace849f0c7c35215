//! Text output of the subcommands: aligned tables (`resgen info`, `resgen compare`, the op counts)
//! and stdout that tolerates a closed pipe.

use std::fmt::Write as _;
use std::io::Write as _;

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

/// Creates the missing directories above an output file (`--out out/log.csv` into a fresh
/// `out/`), so that every subcommand accepts the same kind of output path.
///
/// # Errors
/// [`Error::Write`] naming the file when a directory cannot be created.
pub fn prepare_output(path: &std::path::Path) -> Result<(), Error> {
    match path.parent() {
        Some(dir) if !dir.as_os_str().is_empty() && !dir.exists() => {
            std::fs::create_dir_all(dir).map_err(|source| Error::Write { path: path.to_path_buf(), source })
        }
        _ => Ok(()),
    }
}

/// Writes an output file, creating the directories above it ([`prepare_output`]).
///
/// # Errors
/// [`Error::Write`] naming the file.
pub fn write_output(path: &std::path::Path, bytes: &[u8]) -> Result<(), Error> {
    prepare_output(path)?;
    std::fs::write(path, bytes).map_err(|source| Error::Write { path: path.to_path_buf(), source })
}
