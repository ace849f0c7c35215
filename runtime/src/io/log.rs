//! Joint logs for offline detection: CSV with a header row `t,q1..qn,qd1..qdn,tau1..taun`
//! (SI units; the `qd` columns may be absent), the format of `DESIGN.md` ("Logs for offline
//! detection").

use std::path::Path;

use crate::sim::Sample;
use crate::spatial::Real;

/// A joint log: samples at (nominally) constant rate.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Log {
    /// Sample times (s).
    pub t: Vec<Real>,
    /// Joint positions per sample.
    pub q: Vec<Vec<Real>>,
    /// Joint velocities per sample, when the log has them.
    pub qd: Option<Vec<Vec<Real>>>,
    /// Motor torques per sample.
    pub tau: Vec<Vec<Real>>,
}

/// Why a log could not be read.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum LogError {
    /// The file could not be read or written.
    ///
    /// Occurs for a missing file, a permission problem, a path that is not a regular file (a FIFO,
    /// a device) and a file over the size limit ([`crate::input`]); the message names the file.
    #[error("{file}: {source}")]
    Io {
        /// The file.
        file: String,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// The content does not follow the format.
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

impl Log {
    /// The measured part of a simulation run (`t, q, qd, tau` of each [`Sample`]), the input of
    /// offline detection; the velocities are kept when `with_velocity`.
    pub fn from_samples(samples: &[Sample], with_velocity: bool) -> Log {
        Log {
            t: samples.iter().map(|s| s.t).collect(),
            q: samples.iter().map(|s| s.q.clone()).collect(),
            qd: with_velocity.then(|| samples.iter().map(|s| s.qd.clone()).collect()),
            tau: samples.iter().map(|s| s.tau.clone()).collect(),
        }
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.q.first().map_or(0, Vec::len)
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// Whether the log has no samples.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// Median sample period (s), or `None` with fewer than two samples.
    pub fn sample_time(&self) -> Option<Real> {
        let mut d: Vec<Real> = self.t.windows(2).map(|w| w[1] - w[0]).collect();
        if d.is_empty() {
            return None;
        }
        d.sort_by(|a, b| a.total_cmp(b));
        Some(d[d.len() / 2])
    }

    /// Parses CSV text for a robot with `n` joints (`file` names the source in errors).
    ///
    /// # Errors
    /// A header that is not `t,q1..qn[,qd1..qdn],tau1..taun`, a row with the wrong number of
    /// fields, a field that is not a finite number, or times that do not increase. A leading
    /// byte-order mark is skipped.
    pub fn parse(text: &str, file: &str, n: usize) -> Result<Log, LogError> {
        let text = crate::input::strip_bom(text);
        let mut lines = text.lines().enumerate().filter(|(_, l)| !l.trim().is_empty());
        let Some((_, header)) = lines.next() else {
            return Err(Parser::empty(file));
        };
        let mut p = Parser::new(header, file, n)?;
        for (idx, line) in lines {
            p.row(idx + 1, line)?;
        }
        p.finish()
    }

    /// Reads a CSV log file.
    ///
    /// # Errors
    /// As [`Log::parse`], or when the file cannot be read, is not a regular file or is larger than
    /// [`Kind::Log`](crate::input::Kind::Log)'s limit (see [`crate::input`]).
    pub fn read(path: impl AsRef<Path>, n: usize) -> Result<Log, LogError> {
        use std::io::BufRead;
        let file = path.as_ref().display().to_string();
        let io = |source| LogError::Io { file: file.clone(), source };
        let kind = crate::input::Kind::Log;
        // Line by line: the text is never held whole next to the samples parsed from it.
        let mut reader = std::io::BufReader::new(crate::input::open(path.as_ref(), kind).map_err(io)?);
        let (mut line, mut lineno, mut parser, mut bytes) = (String::new(), 0, None, 0u64);
        loop {
            line.clear();
            let read = reader.read_line(&mut line).map_err(io)?;
            if read == 0 {
                break;
            }
            bytes += read as u64;
            if bytes > kind.limit() {
                return Err(io(crate::input::limit_exceeded(bytes, kind)));
            }
            lineno += 1;
            let l = line.strip_suffix('\n').map_or(line.as_str(), |l| l.strip_suffix('\r').unwrap_or(l));
            let l = if lineno == 1 { crate::input::strip_bom(l) } else { l };
            if l.trim().is_empty() {
                continue;
            }
            match &mut parser {
                None => parser = Some(Parser::new(l, &file, n)?),
                Some(p) => p.row(lineno, l)?,
            }
        }
        parser.ok_or_else(|| Parser::empty(&file))?.finish()
    }

    /// CSV text of the log (shortest round-trip number formatting).
    pub fn to_csv(&self) -> String {
        let n = self.dof();
        let mut s = String::from("t");
        for p in ["q"].iter().chain(if self.qd.is_some() { ["qd"].iter() } else { [].iter() }).chain(["tau"].iter()) {
            for i in 1..=n {
                s.push_str(&format!(",{p}{i}"));
            }
        }
        s.push('\n');
        for k in 0..self.len() {
            s.push_str(&format!("{}", self.t[k]));
            let rows = [Some(&self.q[k]), self.qd.as_ref().map(|v| &v[k]), Some(&self.tau[k])];
            for row in rows.into_iter().flatten() {
                for x in row {
                    s.push_str(&format!(",{x}"));
                }
            }
            s.push('\n');
        }
        s
    }
}

/// The CSV parser of [`Log::parse`] and [`Log::read`], fed one non-blank line at a time.
struct Parser<'f> {
    file: &'f str,
    n: usize,
    cols: Vec<String>,
    log: Log,
}

impl<'f> Parser<'f> {
    /// A format error at `line` of `file`.
    fn fmt(file: &str, line: usize, message: String) -> LogError {
        LogError::Format { file: file.into(), line, message }
    }

    /// The error for a log without a header.
    fn empty(file: &str) -> LogError {
        Self::fmt(file, 1, "the log is empty; expected a header row t,q1..qn,qd1..qdn,tau1..taun".into())
    }

    /// A parser for the columns of `header`.
    fn new(header: &str, file: &'f str, n: usize) -> Result<Self, LogError> {
        let fmt = |line: usize, message: String| Self::fmt(file, line, message);
        let cols: Vec<String> = header.split(',').map(|c| c.trim().to_ascii_lowercase()).collect();
        let names = |p: &str| (1..=n).map(|i| format!("{p}{i}")).collect::<Vec<_>>();
        let with_qd: Vec<String> =
            std::iter::once("t".to_string()).chain(names("q")).chain(names("qd")).chain(names("tau")).collect();
        let without: Vec<String> = std::iter::once("t".to_string()).chain(names("q")).chain(names("tau")).collect();
        let has_qd = if cols == with_qd {
            true
        } else if cols == without {
            false
        } else {
            return Err(fmt(
                1,
                format!(
                    "header `{}` does not match the robot's {n} joints; expected `{}` (or without the qd columns)",
                    header.trim(),
                    with_qd.join(",")
                ),
            ));
        };
        Ok(Parser { file, n, cols, log: Log { qd: has_qd.then(Vec::new), ..Log::default() } })
    }

    /// Parses line `lineno` (1-based) into a sample.
    fn row(&mut self, lineno: usize, line: &str) -> Result<(), LogError> {
        let (file, n, width, cols, log) = (self.file, self.n, self.cols.len(), &self.cols, &mut self.log);
        let fmt = |line: usize, message: String| Self::fmt(file, line, message);
        let fields: Vec<&str> = line.split(',').map(str::trim).collect();
        if fields.len() != width {
            return Err(fmt(lineno, format!("{} fields, expected {width} (as in the header)", fields.len())));
        }
        let mut v = Vec::with_capacity(width);
        for (k, f) in fields.iter().enumerate() {
            match f.parse::<Real>() {
                Ok(x) if x.is_finite() => v.push(x),
                _ => return Err(fmt(lineno, format!("column `{}`: `{f}` is not a finite number", cols[k]))),
            }
        }
        if let Some(&last) = log.t.last()
            && v[0] <= last
        {
            return Err(fmt(lineno, format!("time {} does not increase (previous {last})", v[0])));
        }
        log.t.push(v[0]);
        log.q.push(v[1..1 + n].to_vec());
        let mut at = 1 + n;
        if let Some(qd) = &mut log.qd {
            qd.push(v[at..at + n].to_vec());
            at += n;
        }
        log.tau.push(v[at..at + n].to_vec());
        Ok(())
    }

    /// The log parsed so far.
    fn finish(self) -> Result<Log, LogError> {
        if self.log.t.is_empty() {
            return Err(Self::fmt(self.file, 1, "the log has a header but no samples".into()));
        }
        Ok(self.log)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reading_a_file_line_by_line_parses_as_the_whole_text_does() {
        let path = std::env::temp_dir().join(format!("resgen-log-read-{}.csv", std::process::id()));
        let text = "t,q1,tau1\r\n\n0,1,2\r\n  \n0.001,1.5,-2\n";
        std::fs::write(&path, text).unwrap();
        assert_eq!(Log::read(&path, 1).unwrap(), Log::parse(text, &path.display().to_string(), 1).unwrap());
        let bad = "t,q1,tau1\n\n0,1,2\n0.001,x,2\n";
        std::fs::write(&path, bad).unwrap();
        let e = Log::read(&path, 1).unwrap_err().to_string();
        assert_eq!(e, Log::parse(bad, &path.display().to_string(), 1).unwrap_err().to_string());
        assert!(e.contains(":4") && e.contains("`q1`"), "{e}");
        for empty in ["", "\n \n", "t,q1,tau1\n"] {
            std::fs::write(&path, empty).unwrap();
            let e = Log::read(&path, 1).unwrap_err().to_string();
            assert_eq!(e, Log::parse(empty, &path.display().to_string(), 1).unwrap_err().to_string());
        }
        std::fs::remove_file(&path).unwrap();
    }

    #[test]
    fn round_trip_and_errors() {
        let log = Log {
            t: vec![0.0, 0.001],
            q: vec![vec![0.1, 0.2], vec![0.1000001, 0.2]],
            qd: Some(vec![vec![0.0, 1.0], vec![0.5, -1.0]]),
            tau: vec![vec![1.5, -2.0], vec![1.25, 3.0]],
        };
        let text = log.to_csv();
        assert!(text.starts_with("t,q1,q2,qd1,qd2,tau1,tau2\n"));
        assert_eq!(Log::parse(&text, "x.csv", 2).unwrap(), log);
        let mut no_qd = log.clone();
        no_qd.qd = None;
        assert_eq!(Log::parse(&no_qd.to_csv(), "x.csv", 2).unwrap(), no_qd);
        let e = Log::parse(&text, "x.csv", 3).unwrap_err().to_string();
        assert!(e.contains("x.csv:1") && e.contains("3 joints"), "{e}");
        let e = Log::parse("t,q1,tau1\n0,1,2\n0.001,x,2\n", "x.csv", 1).unwrap_err().to_string();
        assert!(e.contains("x.csv:3") && e.contains("`q1`"), "{e}");
        let e = Log::parse("t,q1,tau1\n0,1,2\n0,1,2\n", "x.csv", 1).unwrap_err().to_string();
        assert!(e.contains("does not increase"), "{e}");
        let e = Log::parse("t,q1,tau1\n0,1\n", "x.csv", 1).unwrap_err().to_string();
        assert!(e.contains("2 fields"), "{e}");
        assert!(Log::parse("", "x.csv", 1).is_err());
    }
}
