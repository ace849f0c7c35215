//! Joint logs for offline detection: CSV with a header row `t,q1..qn,qd1..qdn,tau1..taun`
//! (SI units; the `qd` columns may be absent), the format of `DESIGN.md` ("Logs for offline
//! detection").
//!
//! An optional group `qdd1..qddn` (joint accelerations) may follow the `qd` columns (or the `q`
//! columns when `qd` is absent): `resgen identify` uses measured or exactly known accelerations
//! instead of differentiating the velocities; the other commands ignore it.
//!
//! Logs of elastic-joint robots (`resgen simulate --elastic`) have optional groups of columns after
//! those: `theta1..thetan` (motor positions through the gear), `thetad1..thetadn` (motor
//! velocities) and `tauJ1..tauJn` (measured joint torques), in this order, each group with all `n`
//! columns or none (a partial group is an error that names the missing column). Without them the
//! format is the rigid one, unchanged. Column names are read case-insensitively.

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
    /// Joint accelerations per sample, when the log has them (the optional `qdd` columns).
    pub qdd: Option<Vec<Vec<Real>>>,
    /// Motor torques per sample.
    pub tau: Vec<Vec<Real>>,
    /// Motor positions `θ` per sample (elastic joints), when the log has them.
    pub theta: Option<Vec<Vec<Real>>>,
    /// Motor velocities `θ̇` per sample (elastic joints), when the log has them.
    pub thetad: Option<Vec<Vec<Real>>>,
    /// Measured joint torques `τ_J` per sample (elastic joints), when the log has them.
    pub tau_j: Option<Vec<Vec<Real>>>,
}

/// The column groups of a log, in their order: prefix as written, whether it may be absent.
const GROUPS: [(&str, bool); 7] =
    [("q", false), ("qd", true), ("qdd", true), ("tau", false), ("theta", true), ("thetad", true), ("tauJ", true)];

/// Why a log could not be read.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum LogError {
    /// The file could not be read or written.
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
    /// The measured part of a simulation run (`t, q, qd, tau` of each [`Sample`], and `theta,
    /// thetad, tauJ` of an elastic run's), the input of offline detection; the velocities (`qd`,
    /// `thetad`) are kept when `with_velocity`.
    pub fn from_samples(samples: &[Sample], with_velocity: bool) -> Log {
        let elastic = !samples.is_empty() && samples.iter().all(|s| s.elastic.is_some());
        let motor = |f: fn(&crate::sim::ElasticMeasurement) -> &Vec<Real>| {
            elastic.then(|| samples.iter().filter_map(|s| s.elastic.as_ref()).map(|e| f(e).clone()).collect())
        };
        Log {
            t: samples.iter().map(|s| s.t).collect(),
            q: samples.iter().map(|s| s.q.clone()).collect(),
            qd: with_velocity.then(|| samples.iter().map(|s| s.qd.clone()).collect()),
            qdd: None,
            tau: samples.iter().map(|s| s.tau.clone()).collect(),
            theta: motor(|e| &e.theta),
            thetad: if with_velocity { motor(|e| &e.thetad) } else { None },
            tau_j: motor(|e| &e.tau_j),
        }
    }

    /// The groups of columns after `t`, in order, with their values when the log has them.
    fn groups(&self) -> [(&'static str, Option<&Vec<Vec<Real>>>); 7] {
        [
            ("q", Some(&self.q)),
            ("qd", self.qd.as_ref()),
            ("qdd", self.qdd.as_ref()),
            ("tau", Some(&self.tau)),
            ("theta", self.theta.as_ref()),
            ("thetad", self.thetad.as_ref()),
            ("tauJ", self.tau_j.as_ref()),
        ]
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
    /// A header that is not `t,q1..qn[,qd1..qdn][,qdd1..qddn],tau1..taun[,theta1..thetan][,thetad1..thetadn]
    /// [,tauJ1..tauJn]` (a partial optional group names its missing column), a row with the wrong
    /// number of fields, a field that is not a finite number, or times that do not increase. A
    /// leading byte-order mark is skipped.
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
        let groups = self.groups();
        let mut s = String::from("t");
        for (p, _) in groups.iter().filter(|(_, v)| v.is_some()) {
            for i in 1..=n {
                s.push_str(&format!(",{p}{i}"));
            }
        }
        s.push('\n');
        for k in 0..self.len() {
            s.push_str(&format!("{}", self.t[k]));
            for (_, v) in &groups {
                for x in v.iter().flat_map(|v| &v[k]) {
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
    header: String,
    t: Vec<Real>,
    values: [Option<Vec<Vec<Real>>>; 7],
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
        let cols: Vec<String> = header.split(',').map(|c| c.trim().to_ascii_lowercase()).collect();
        let present =
            header_groups(&cols, n).map_err(|m| Self::fmt(file, 1, m.unwrap_or_else(|| mismatch(header, n))))?;
        let values = std::array::from_fn(|g| present[g].then(Vec::new));
        Ok(Parser { file, n, cols, header: header.to_string(), t: Vec::new(), values })
    }

    /// Parses line `lineno` (1-based) into a sample.
    fn row(&mut self, lineno: usize, line: &str) -> Result<(), LogError> {
        let (file, n, width) = (self.file, self.n, self.cols.len());
        let fmt = |line: usize, message: String| Self::fmt(file, line, message);
        let fields: Vec<&str> = line.split(',').map(str::trim).collect();
        if fields.len() != width {
            return Err(fmt(lineno, format!("{} fields, expected {width} (as in the header)", fields.len())));
        }
        let mut v = Vec::with_capacity(width);
        for (k, f) in fields.iter().enumerate() {
            match f.parse::<Real>() {
                Ok(x) if x.is_finite() => v.push(x),
                _ => return Err(fmt(lineno, format!("column `{}`: `{f}` is not a finite number", self.cols[k]))),
            }
        }
        if let Some(&last) = self.t.last()
            && v[0] <= last
        {
            return Err(fmt(lineno, format!("time {} does not increase (previous {last})", v[0])));
        }
        self.t.push(v[0]);
        let mut at = 1;
        for group in self.values.iter_mut().flatten() {
            group.push(v[at..at + n].to_vec());
            at += n;
        }
        Ok(())
    }

    /// The log parsed so far.
    fn finish(self) -> Result<Log, LogError> {
        if self.t.is_empty() {
            return Err(Self::fmt(self.file, 1, "the log has a header but no samples".into()));
        }
        let [q, qd, qdd, tau, theta, thetad, tau_j] = self.values;
        let (Some(q), Some(tau)) = (q, tau) else {
            return Err(Self::fmt(self.file, 1, mismatch(&self.header, self.n)));
        };
        Ok(Log { t: self.t, q, qd, qdd, tau, theta, thetad, tau_j })
    }
}

/// The message for a header whose mandatory columns do not fit `n` joints.
fn mismatch(header: &str, n: usize) -> String {
    let names = |p: &str| (1..=n).map(|i| format!(",{p}{i}")).collect::<String>();
    format!(
        "header `{}` does not match the robot's {n} joints; expected `t{}{}{}` (or without the qd columns, \
         optionally with qdd1..qdd{n} before the tau columns), optionally followed by the elastic joints' \
         theta1..theta{n}, thetad1..thetad{n}, tauJ1..tauJ{n}",
        header.trim(),
        names("q"),
        names("qd"),
        names("tau")
    )
}

/// Which of [`GROUPS`] the lower-cased header `cols` has for `n` joints. `Err(None)`: the
/// mandatory columns do not fit (the caller says what is expected); `Err(Some(m))`: a partial
/// optional group or an unknown column, `m` says which.
fn header_groups(cols: &[String], n: usize) -> Result<[bool; 7], Option<String>> {
    if cols.first().map(String::as_str) != Some("t") {
        return Err(None);
    }
    if n == 0 {
        // No joints: every group is empty, the rigid ones count as present (as `t` alone reads).
        return if cols.len() == 1 { Ok([true, true, false, true, false, false, false]) } else { Err(None) };
    }
    // The column's name without its joint number.
    let prefix = |c: &str| c.trim_end_matches(|ch: char| ch.is_ascii_digit()).to_string();
    let mut present = [false; 7];
    let mut at = 1;
    for (g, (p, optional)) in GROUPS.iter().enumerate() {
        let lower = p.to_ascii_lowercase();
        if cols.get(at).map(|c| prefix(c)) != Some(lower.clone()) {
            if *optional {
                continue;
            }
            return Err(None);
        }
        for i in 1..=n {
            if cols.get(at + i - 1).map(String::as_str) != Some(&format!("{lower}{i}")) {
                if !optional {
                    return Err(None);
                }
                let found = cols.get(at + i - 1).map_or("the end of the header".to_string(), |c| format!("`{c}`"));
                return Err(Some(format!(
                    "column `{p}{i}` is missing (found {found}): give all {n} {p} columns {p}1..{p}{n} or none"
                )));
            }
        }
        present[g] = true;
        at += n;
    }
    match cols.get(at) {
        None => Ok(present),
        Some(c) if GROUPS.iter().any(|(p, opt)| *opt && prefix(c) == p.to_ascii_lowercase()) => Err(Some(format!(
            "column `{c}` is out of place or repeated: the optional columns come in the order qd, qdd (both \
             before tau), then after tau1..tau{n} theta, thetad, tauJ, each group once"
        ))),
        Some(_) => Err(None),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_errors() {
        let log = Log {
            t: vec![0.0, 0.001],
            q: vec![vec![0.1, 0.2], vec![0.1000001, 0.2]],
            qd: Some(vec![vec![0.0, 1.0], vec![0.5, -1.0]]),
            tau: vec![vec![1.5, -2.0], vec![1.25, 3.0]],
            ..Log::default()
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
        // A robot without joints: `t` alone.
        let empty = Log::parse("t\n0\n0.001\n", "x.csv", 0).unwrap();
        assert_eq!((empty.len(), empty.to_csv().as_str()), (2, "t\n0\n0.001\n"));
    }

    #[test]
    fn accelerations_round_trip_with_or_without_velocities() {
        let mut log = Log {
            t: vec![0.0, 0.001],
            q: vec![vec![0.1, 0.2], vec![0.1000001, 0.2]],
            qd: Some(vec![vec![0.0, 1.0], vec![0.5, -1.0]]),
            qdd: Some(vec![vec![2.0, -3.0], vec![0.25, 4.0]]),
            tau: vec![vec![1.5, -2.0], vec![1.25, 3.0]],
            ..Log::default()
        };
        let text = log.to_csv();
        assert!(text.starts_with("t,q1,q2,qd1,qd2,qdd1,qdd2,tau1,tau2\n"), "{text}");
        assert_eq!(Log::parse(&text, "x.csv", 2).unwrap(), log);
        log.qd = None;
        let text = log.to_csv();
        assert!(text.starts_with("t,q1,q2,qdd1,qdd2,tau1,tau2\n"), "{text}");
        assert_eq!(Log::parse(&text, "x.csv", 2).unwrap(), log);
        let e = Log::parse("t,q1,q2,qdd1,tau1,tau2\n0,1,1,1,1,1\n", "x.csv", 2).unwrap_err().to_string();
        assert!(e.contains("`qdd2` is missing"), "{e}");
        let e = Log::parse("t,q1,q2,tau1,tau2,qdd1,qdd2\n0,1,1,1,1,1,1\n", "x.csv", 2).unwrap_err().to_string();
        assert!(e.contains("`qdd1` is out of place"), "{e}");
    }

    fn elastic_log() -> Log {
        Log {
            t: vec![0.0, 0.001],
            q: vec![vec![0.1, 0.2], vec![0.1000001, 0.2]],
            qd: Some(vec![vec![0.0, 1.0], vec![0.5, -1.0]]),
            qdd: None,
            tau: vec![vec![1.5, -2.0], vec![1.25, 3.0]],
            theta: Some(vec![vec![0.11, 0.19], vec![0.1100002, 0.19]]),
            thetad: Some(vec![vec![0.01, 1.1], vec![0.6, -0.9]]),
            tau_j: Some(vec![vec![1.4, -1.9], vec![1.2, 2.9]]),
        }
    }

    #[test]
    fn elastic_columns_round_trip_in_any_combination() {
        let full = elastic_log();
        let text = full.to_csv();
        let header = "t,q1,q2,qd1,qd2,tau1,tau2,theta1,theta2,thetad1,thetad2,tauJ1,tauJ2\n";
        assert!(text.starts_with(header), "{text}");
        assert_eq!(Log::parse(&text, "x.csv", 2).unwrap(), full);
        for mask in 0..16u32 {
            let mut log = full.clone();
            let bit = |b: u32| mask & (1 << b) != 0;
            if bit(0) {
                log.qd = None;
            }
            if bit(1) {
                log.theta = None;
            }
            if bit(2) {
                log.thetad = None;
            }
            if bit(3) {
                log.tau_j = None;
            }
            assert_eq!(Log::parse(&log.to_csv(), "x.csv", 2).unwrap(), log, "mask {mask}");
        }
        // Without the elastic columns the text is the rigid format.
        let mut rigid = full.clone();
        (rigid.theta, rigid.thetad, rigid.tau_j) = (None, None, None);
        assert!(rigid.to_csv().starts_with("t,q1,q2,qd1,qd2,tau1,tau2\n0,0.1,0.2,0,1,1.5,-2\n"), "{}", rigid.to_csv());
    }

    #[test]
    fn partial_or_misplaced_elastic_groups_name_the_column() {
        let rows = |cols: usize| (0..2).map(|k| format!("{k}{}\n", ",1".repeat(cols - 1))).collect::<String>();
        let case = |header: &str| {
            let cols = header.split(',').count();
            Log::parse(&format!("{header}\n{}", rows(cols)), "x.csv", 2).unwrap_err().to_string()
        };
        let e = case("t,q1,q2,tau1,tau2,theta1,thetad1,thetad2");
        assert!(e.contains("x.csv:1") && e.contains("`theta2` is missing") && e.contains("`thetad1`"), "{e}");
        let e = case("t,q1,q2,tau1,tau2,theta1,theta2,tauJ1");
        assert!(e.contains("`tauJ2` is missing") && e.contains("the end of the header"), "{e}");
        let e = case("t,q1,q2,tau1,tau2,thetad1,thetad2,theta1,theta2");
        assert!(e.contains("`theta1` is out of place"), "{e}");
        let e = case("t,q1,q2,tau1,tau2,theta2,theta1");
        assert!(e.contains("`theta1` is missing") && e.contains("`theta2`"), "{e}");
        let e = case("t,q1,q2,tau1,tau2,speed1,speed2");
        assert!(e.contains("does not match the robot's 2 joints") && e.contains("tauJ1..tauJ2"), "{e}");
        // Case-insensitive names, as the rigid columns.
        let log = Log::parse(&format!("T,Q1,Q2,TAU1,TAU2,TAUJ1,TAUJ2\n{}", rows(7)), "x.csv", 2).unwrap();
        assert_eq!(log.tau_j, Some(vec![vec![1.0, 1.0]; 2]));
        assert_eq!((log.theta, log.thetad, log.qd), (None, None, None));
    }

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
}
