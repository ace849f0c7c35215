//! Trajectory files: the sampled reference trajectories of `resgen excite` (excitation and
//! constant-velocity runs) and of the scenario key `[reference] trajectory`, as CSV with a header
//! row `t,q1..qn,qd1..qdn,qdd1..qddn` (SI units: s, rad or m, rad/s or m/s, rad/s² or m/s²), one
//! row per sample, times strictly increasing (`docs/formats/trajectory.md`). Column names are read
//! case-insensitively; blank lines are skipped; a leading byte-order mark is accepted.
//!
//! The file is read into a [`Trajectory`] (the simulator's reference type), written from one with
//! the shortest round-trip number formatting (in scientific notation below 10⁻⁴ and from 10¹⁵ in
//! magnitude, e.g. `2.7755575615628914e-17`), so writing and reading back gives the same values.

use std::path::Path;

use nalgebra::DMatrix;

use crate::sim::{Trajectory, TrajectoryError};
use crate::spatial::Real;

/// Why a trajectory file could not be read.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum TrajectoryFileError {
    /// The file could not be read: missing, unreadable, not a regular file, or over
    /// [`Kind::Trajectory`](crate::input::Kind::Trajectory)'s size limit.
    #[error("{file}: {source}")]
    Io {
        /// The file.
        file: String,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// The content does not follow the format: the header, a row's number of fields, a field that
    /// is not a finite number, times that do not increase, or no sample at all.
    #[error("{file}:{line}: {message}")]
    Format {
        /// The file.
        file: String,
        /// 1-based line.
        line: usize,
        /// What is wrong and what is expected.
        message: String,
    },
}

/// The header of a trajectory of `n` joints: `t,q1..qn,qd1..qdn,qdd1..qddn`.
pub fn header(n: usize) -> String {
    let mut s = String::from("t");
    for p in ["q", "qd", "qdd"] {
        for i in 1..=n {
            s.push_str(&format!(",{p}{i}"));
        }
    }
    s
}

/// A number in the shortest form that reads back as the same value: plain, or in scientific
/// notation below `1e-4` and from `1e15` in magnitude (where the plain form is long).
fn write_number(out: &mut String, x: Real) {
    use std::fmt::Write as _;
    let a = x.abs();
    let _ = if x != 0.0 && !(1e-4..1e15).contains(&a) { write!(out, "{x:e}") } else { write!(out, "{x}") };
}

/// The CSV text of `trajectory` (header and one row per sample, shortest round-trip numbers).
pub fn to_csv(trajectory: &Trajectory) -> String {
    let n = trajectory.dof();
    let mut s = header(n);
    s.push('\n');
    for (k, &t) in trajectory.time().iter().enumerate() {
        write_number(&mut s, t);
        for m in [trajectory.q(), trajectory.qd(), trajectory.qdd()] {
            for i in 0..n {
                s.push(',');
                write_number(&mut s, m[(k, i)]);
            }
        }
        s.push('\n');
    }
    s
}

/// Parses the CSV text of a trajectory of `n` joints (`file` names the source in errors).
///
/// # Errors
/// [`TrajectoryFileError::Format`] naming the line: a header other than `t,q1..qn,qd1..qdn,
/// qdd1..qddn` (it says how many joints the header has and the robot needs), a row with another
/// number of fields, a field that is not a finite number (naming its column), times that do not
/// increase, no sample.
pub fn parse(text: &str, file: &str, n: usize) -> Result<Trajectory, TrajectoryFileError> {
    let text = crate::input::strip_bom(text);
    let fmt = |line: usize, message: String| TrajectoryFileError::Format { file: file.into(), line, message };
    let mut lines = text.lines().enumerate().filter(|(_, l)| !l.trim().is_empty());
    let want = header(n);
    let Some((_, head)) = lines.next() else {
        return Err(fmt(1, format!("the trajectory is empty; expected a header row `{want}`")));
    };
    let cols: Vec<String> = head.split(',').map(|c| c.trim().to_ascii_lowercase()).collect();
    if cols != want.split(',').map(str::to_string).collect::<Vec<_>>() {
        let found = if cols.len() > 1 && (cols.len() - 1).is_multiple_of(3) {
            format!(" (it has the columns of {} joints)", (cols.len() - 1) / 3)
        } else {
            String::new()
        };
        return Err(fmt(
            1,
            format!("header `{}` does not match the robot's {n} joints{found}; expected `{want}`", head.trim()),
        ));
    }
    let width = cols.len();
    let (mut time, mut values) = (Vec::new(), Vec::new());
    for (idx, line) in lines {
        let lineno = idx + 1;
        let fields: Vec<&str> = line.split(',').map(str::trim).collect();
        if fields.len() != width {
            return Err(fmt(lineno, format!("{} fields, expected {width} (as in the header)", fields.len())));
        }
        let mut row = Vec::with_capacity(width);
        for (k, f) in fields.iter().enumerate() {
            match f.parse::<Real>() {
                Ok(x) if x.is_finite() => row.push(x),
                _ => return Err(fmt(lineno, format!("column `{}`: `{f}` is not a finite number", cols[k]))),
            }
        }
        if let Some(&last) = time.last()
            && row[0] <= last
        {
            return Err(fmt(lineno, format!("time {} does not increase (previous {last})", row[0])));
        }
        time.push(row[0]);
        values.push(row);
    }
    if time.is_empty() {
        return Err(fmt(1, "the trajectory has a header but no samples".into()));
    }
    let rows = time.len();
    let block = |g: usize| DMatrix::from_fn(rows, n, |k, i| values[k][1 + g * n + i]);
    let (q, qd, qdd) = (block(0), block(1), block(2));
    Trajectory::new(time, q, qd, qdd).map_err(|e| match e {
        // The rows were checked above; a robot without joints is the one way left.
        TrajectoryError::Empty(what) => fmt(1, format!("a trajectory needs at least one joint and sample (no {what})")),
        other => fmt(1, other.to_string()),
    })
}

/// Reads a trajectory file of `n` joints through [`input::read_text`](crate::input::read_text):
/// a path that is not a regular file, or a file over
/// [`Kind::Trajectory`](crate::input::Kind::Trajectory)'s limit, is refused before it is read.
///
/// # Errors
/// As [`parse`], or an unreadable file ([`TrajectoryFileError::Io`]).
pub fn read(path: impl AsRef<Path>, n: usize) -> Result<Trajectory, TrajectoryFileError> {
    let p = path.as_ref();
    let file = p.display().to_string();
    let text = crate::input::read_text(p, crate::input::Kind::Trajectory)
        .map_err(|source| TrajectoryFileError::Io { file: file.clone(), source })?;
    parse(&text, &file, n)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_errors_name_the_line_and_column() {
        let m = |v: &[Real]| DMatrix::from_row_slice(2, 2, v);
        let tr = Trajectory::new(
            vec![0.0, 0.01],
            m(&[0.1, -0.2, 0.1 + 1e-9, -0.2]),
            m(&[0.0, 0.0, 1e-7, 0.0]),
            m(&[0.5, 0.0, 0.25, 1.0 / 3.0]),
        )
        .unwrap();
        let text = to_csv(&tr);
        assert!(text.starts_with("t,q1,q2,qd1,qd2,qdd1,qdd2\n0,0.1,-0.2,0,0,0.5,0\n"), "{text}");
        assert!(text.contains(",1e-7,"), "{text}");
        assert_eq!(parse(&text, "x.csv", 2).unwrap(), tr);
        assert_eq!(parse(&format!("\u{feff}{}", text.to_uppercase()), "x.csv", 2).unwrap(), tr);
        let e = parse(&text, "x.csv", 3).unwrap_err().to_string();
        assert!(e.starts_with("x.csv:1: ") && e.contains("robot's 3 joints (it has the columns of 2 joints)"), "{e}");
        let e = parse("t,q1,qd1,qdd1\n0,0,0,0\n\n0.1,x,0,0\n", "x.csv", 1).unwrap_err().to_string();
        assert_eq!(e, "x.csv:4: column `q1`: `x` is not a finite number");
        let e = parse("t,q1,qd1,qdd1\n0,0,0,0\n0,0,0,0\n", "x.csv", 1).unwrap_err().to_string();
        assert_eq!(e, "x.csv:3: time 0 does not increase (previous 0)");
        let e = parse("t,q1,qd1,qdd1\n0,0,0\n", "x.csv", 1).unwrap_err().to_string();
        assert_eq!(e, "x.csv:2: 3 fields, expected 4 (as in the header)");
        let e = parse("t,q1,qd1,qdd1\n0,0,inf,0\n", "x.csv", 1).unwrap_err().to_string();
        assert!(e.contains("`qd1`: `inf`"), "{e}");
        assert!(parse("t,q1,qd1,qdd1\n", "x.csv", 1).unwrap_err().to_string().contains("no samples"));
        assert!(parse("", "x.csv", 1).unwrap_err().to_string().contains("empty"));
        assert!(parse("t\n0\n", "x.csv", 0).unwrap_err().to_string().contains("at least one joint"));
    }
}
