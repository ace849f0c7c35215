//! Thresholds files: seed 004's calibrated [`VelocityThresholds`] as versioned JSON, written after
//! `resgen calibrate` and read back for detection.
//!
//! ```json
//! {"format": "resgen-velocity-thresholds", "version": 1, "dt": 0.001, "discretization": "exact",
//!  "friction": true,
//!  "joints": [{"gain": 100.0, "gamma": 0.02, "bin_width": 0.06, "first_bin": -5,
//!              "bins": [{"fme": 0.01, "slope": 0.3, "lower": -0.002, "upper": 0.002, "samples": 233}]}]}
//! ```
//!
//! `discretization` is `"exact"` or `"euler"`; `friction` (optional, default `true`) says whether
//! the calibration's observer subtracted a friction model. Numbers round-trip exactly (serde_json's
//! shortest representation on output, its correctly rounded `float_roundtrip` parser on input).
//! [`read`] checks every field and names the file and the field (`joints[1].bins[4].upper`) on
//! error.

use std::path::Path;

use serde::Serialize;
use serde_json::{Map, Value};

use crate::observers::momentum::Discretization;
use crate::observers::velocity_threshold::{InvalidThresholds, JointThresholds, VelocityBin, VelocityThresholds};
use crate::spatial::Real;

/// The `format` field of a thresholds file.
pub const FILE_FORMAT: &str = "resgen-velocity-thresholds";
/// The `version` field this build writes and reads.
pub const FILE_VERSION: u64 = 1;

/// Why a thresholds file could not be read or written.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum CalibrationFileError {
    /// The file could not be read or written.
    ///
    /// Occurs for a missing file, a directory that does not exist or a permission problem, a path
    /// that is not a regular file (a FIFO, a device) and a file over the size limit
    /// ([`crate::input`]); the message names the file.
    #[error("{file}: {source}")]
    Io {
        /// The file.
        file: String,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// The file is not JSON (the message has the line and column).
    ///
    /// Occurs for a truncated or hand-edited file; write it again with `resgen calibrate`.
    #[error("{file}: not valid JSON: {message}")]
    Json {
        /// The file.
        file: String,
        /// The parser's message.
        message: String,
    },
    /// A field is missing, unknown, of the wrong type or out of range.
    ///
    /// Occurs for a file of another format or version, or edited by hand; the message names the
    /// field and says what is expected.
    #[error("{file}: field `{field}`: {problem}")]
    Field {
        /// The file.
        file: String,
        /// Path of the field, e.g. `joints[2].bins[5].upper`.
        field: String,
        /// What is wrong.
        problem: String,
    },
}

/// The file as written: one joint.
#[derive(Serialize)]
struct JointEntry {
    gain: Real,
    gamma: Real,
    bin_width: Real,
    first_bin: i64,
    bins: Vec<BinEntry>,
}

/// The file as written: one velocity bin.
#[derive(Serialize)]
struct BinEntry {
    fme: Real,
    slope: Real,
    lower: Real,
    upper: Real,
    samples: usize,
}

/// The file as written.
#[derive(Serialize)]
struct ThresholdsFile {
    format: &'static str,
    version: u64,
    dt: Real,
    discretization: &'static str,
    friction: bool,
    joints: Vec<JointEntry>,
}

fn discretization_name(d: Discretization) -> &'static str {
    match d {
        Discretization::Exact => "exact",
        Discretization::Euler => "euler",
    }
}

/// The thresholds as JSON text (the format of the [module docs](self)).
///
/// # Errors
/// Never in practice (all values are finite); a serializer error otherwise.
pub fn to_json_string(th: &VelocityThresholds) -> Result<String, serde_json::Error> {
    let bin =
        |b: &VelocityBin| BinEntry { fme: b.fme, slope: b.slope, lower: b.lower, upper: b.upper, samples: b.samples };
    let file = ThresholdsFile {
        format: FILE_FORMAT,
        version: FILE_VERSION,
        dt: th.dt(),
        discretization: discretization_name(th.discretization()),
        friction: th.friction(),
        joints: th
            .joints()
            .iter()
            .map(|j| JointEntry {
                gain: j.gain(),
                gamma: j.gamma(),
                bin_width: j.bin_width(),
                first_bin: j.first_bin(),
                bins: j.bins().iter().map(bin).collect(),
            })
            .collect(),
    };
    serde_json::to_string_pretty(&file)
}

/// Writes the thresholds to `path` as JSON (see the [module docs](self)).
///
/// # Errors
/// The file cannot be written.
pub fn write(th: &VelocityThresholds, path: impl AsRef<Path>) -> Result<(), CalibrationFileError> {
    let path = path.as_ref();
    let file = path.display().to_string();
    let text =
        to_json_string(th).map_err(|e| CalibrationFileError::Json { file: file.clone(), message: e.to_string() })?;
    std::fs::write(path, text + "\n").map_err(|source| CalibrationFileError::Io { file, source })
}

/// Reads thresholds written by [`write()`].
///
/// # Errors
/// The file cannot be read (also when it is not a regular file or is larger than
/// [`Kind::Thresholds`](crate::input::Kind::Thresholds)'s limit, see [`crate::input`]), is not
/// JSON, or a field is missing, unknown, of the wrong type or
/// out of range (the error names the file and the field, e.g. `joints[1].bins[4].upper`).
pub fn read(path: impl AsRef<Path>) -> Result<VelocityThresholds, CalibrationFileError> {
    let path = path.as_ref();
    let file = path.display().to_string();
    let text = crate::input::read_text(path, crate::input::Kind::Thresholds)
        .map_err(|source| CalibrationFileError::Io { file: file.clone(), source })?;
    parse(&text, &file)
}

/// Parses thresholds from JSON text; `file` names the source in errors. A leading byte-order mark
/// is skipped.
///
/// # Errors
/// As [`read`].
pub fn parse(text: &str, file: &str) -> Result<VelocityThresholds, CalibrationFileError> {
    let root: Value = serde_json::from_str(crate::input::strip_bom(text))
        .map_err(|e| CalibrationFileError::Json { file: file.into(), message: e.to_string() })?;
    Reader { file }.thresholds(&root)
}

/// Walks a parsed file, naming the file and the field in every error.
struct Reader<'a> {
    file: &'a str,
}

/// How a JSON value is named in an error.
fn describe(v: &Value) -> String {
    match v {
        Value::Null => "null".into(),
        Value::Bool(b) => format!("the boolean {b}"),
        Value::Number(x) => format!("the number {x}"),
        Value::String(s) if s.chars().count() > 40 => "a string".into(),
        Value::String(s) => format!("the string {s:?}"),
        Value::Array(_) => "an array".into(),
        Value::Object(_) => "an object".into(),
    }
}

fn join(path: &str, key: &str) -> String {
    if path.is_empty() { key.to_string() } else { format!("{path}.{key}") }
}

impl Reader<'_> {
    fn err(&self, field: &str, problem: impl Into<String>) -> CalibrationFileError {
        CalibrationFileError::Field { file: self.file.into(), field: field.into(), problem: problem.into() }
    }

    /// A range error of the part at `path`, its field named relative to it.
    fn invalid(&self, path: &str, e: InvalidThresholds) -> CalibrationFileError {
        self.err(&join(path, &e.field), e.problem)
    }

    fn object<'v>(
        &self,
        v: &'v Value,
        path: &str,
        keys: &[&str],
    ) -> Result<&'v Map<String, Value>, CalibrationFileError> {
        let obj = v.as_object().ok_or_else(|| self.err(path, format!("expected an object, found {}", describe(v))))?;
        if let Some(k) = obj.keys().find(|k| !keys.contains(&k.as_str())) {
            return Err(self.err(&join(path, k), format!("unknown field; expected one of {}", keys.join(", "))));
        }
        Ok(obj)
    }

    fn get<'v>(&self, obj: &'v Map<String, Value>, path: &str, key: &str) -> Result<&'v Value, CalibrationFileError> {
        obj.get(key).ok_or_else(|| self.err(&join(path, key), "missing"))
    }

    fn number(&self, obj: &Map<String, Value>, path: &str, key: &str) -> Result<Real, CalibrationFileError> {
        let v = self.get(obj, path, key)?;
        match v.as_f64() {
            Some(x) if x.is_finite() => Ok(x),
            _ => Err(self.err(&join(path, key), format!("expected a finite number, found {}", describe(v)))),
        }
    }

    fn integer(&self, obj: &Map<String, Value>, path: &str, key: &str) -> Result<i64, CalibrationFileError> {
        let v = self.get(obj, path, key)?;
        v.as_i64().ok_or_else(|| self.err(&join(path, key), format!("expected an integer, found {}", describe(v))))
    }

    fn array<'v>(
        &self,
        obj: &'v Map<String, Value>,
        path: &str,
        key: &str,
    ) -> Result<&'v [Value], CalibrationFileError> {
        let v = self.get(obj, path, key)?;
        v.as_array()
            .map(Vec::as_slice)
            .ok_or_else(|| self.err(&join(path, key), format!("expected an array, found {}", describe(v))))
    }

    fn thresholds(&self, root: &Value) -> Result<VelocityThresholds, CalibrationFileError> {
        let obj = self.object(root, "", &["format", "version", "dt", "discretization", "friction", "joints"])?;
        let format = self.get(obj, "", "format")?;
        if format.as_str() != Some(FILE_FORMAT) {
            return Err(self.err("format", format!("expected the string {FILE_FORMAT:?}, found {}", describe(format))));
        }
        let version = self.get(obj, "", "version")?;
        match version.as_u64() {
            Some(FILE_VERSION) => {}
            Some(v) => {
                return Err(
                    self.err("version", format!("unsupported version {v}; this build reads version {FILE_VERSION}"))
                );
            }
            None => return Err(self.err("version", format!("expected an integer, found {}", describe(version)))),
        }
        let dt = self.number(obj, "", "dt")?;
        let d = self.get(obj, "", "discretization")?;
        let discretization = match d.as_str() {
            Some("exact") => Discretization::Exact,
            Some("euler") => Discretization::Euler,
            _ => {
                return Err(
                    self.err("discretization", format!("expected \"exact\" or \"euler\", found {}", describe(d)))
                );
            }
        };
        let joints = self
            .array(obj, "", "joints")?
            .iter()
            .enumerate()
            .map(|(i, v)| self.joint(v, &format!("joints[{i}]")))
            .collect::<Result<Vec<_>, _>>()?;
        // Optional (absent in files written before it existed): the calibration's friction model.
        let friction = match obj.get("friction") {
            None => true,
            Some(Value::Bool(b)) => *b,
            Some(v) => return Err(self.err("friction", format!("expected true or false, found {}", describe(v)))),
        };
        VelocityThresholds::new(dt, discretization, friction, joints).map_err(|e| self.invalid("", e))
    }

    fn joint(&self, v: &Value, path: &str) -> Result<JointThresholds, CalibrationFileError> {
        let obj = self.object(v, path, &["gain", "gamma", "bin_width", "first_bin", "bins"])?;
        let gain = self.number(obj, path, "gain")?;
        let gamma = self.number(obj, path, "gamma")?;
        let bin_width = self.number(obj, path, "bin_width")?;
        let first_bin = self.integer(obj, path, "first_bin")?;
        let bins = self
            .array(obj, path, "bins")?
            .iter()
            .enumerate()
            .map(|(b, v)| self.bin(v, &format!("{path}.bins[{b}]")))
            .collect::<Result<Vec<_>, _>>()?;
        JointThresholds::new(gain, gamma, bin_width, first_bin, bins).map_err(|e| self.invalid(path, e))
    }

    fn bin(&self, v: &Value, path: &str) -> Result<VelocityBin, CalibrationFileError> {
        let o = self.object(v, path, &["fme", "slope", "lower", "upper", "samples"])?;
        Ok(VelocityBin {
            fme: self.number(o, path, "fme")?,
            slope: self.number(o, path, "slope")?,
            lower: self.number(o, path, "lower")?,
            upper: self.number(o, path, "upper")?,
            samples: {
                let s = self.get(o, path, "samples")?;
                s.as_u64().and_then(|s| usize::try_from(s).ok()).ok_or_else(|| {
                    self.err(&join(path, "samples"), format!("expected a non-negative integer, found {}", describe(s)))
                })?
            },
        })
    }
}

#[cfg(test)]
mod tests {
    use crate::rng::SplitMix64;

    /// serde_json (with `float_roundtrip`) writes the shortest representation and reads it back
    /// correctly rounded: every finite `f64` survives a file, bit for bit.
    #[test]
    fn floats_round_trip_bit_for_bit() {
        let mut rng = SplitMix64::new(7);
        let mut values = vec![
            0.0,
            -0.0,
            1.0,
            0.1,
            0.06,
            1e-300,
            -2.2250738585072014e-308,
            5e-324,
            f64::MIN_POSITIVE,
            f64::MAX,
            f64::MIN,
            f64::EPSILON,
            0.0010000000000000009,
            -1.2091808408167145e-8,
        ];
        while values.len() < 20_000 {
            let x = f64::from_bits(rng.next_u64());
            if x.is_finite() {
                values.push(x);
            }
            values.push(rng.uniform(-1.0, 1.0) * 10f64.powi(rng.below(40) as i32 - 20));
        }
        let text = serde_json::to_string_pretty(&values).expect("finite values serialize");
        let back: Vec<f64> = serde_json::from_str(&text).expect("serde_json reads its own output");
        assert_eq!(back.len(), values.len());
        for (a, b) in values.iter().zip(&back) {
            assert_eq!(a.to_bits(), b.to_bits(), "{a:e} read back as {b:e}");
        }
    }
}
