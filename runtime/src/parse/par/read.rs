//! Reading the entries of a `.par` file by key: the keys openSYMORO writes, their older spellings,
//! list lengths checked against `NF`, `NL` or `NJ`, integers, flags, and numbers whose symbols
//! without a value are recorded rather than rejected on the spot (so that all of them are reported
//! together).

use std::collections::{BTreeMap, BTreeSet};

use super::syntax::{Entry, Item};
use crate::ModelError;
use crate::error::Warning;
use crate::spatial::Real;

/// Keys of per-frame lists (`NF` values).
const FRAME_KEYS: [&str; 9] = ["ant", "sigma", "mu", "gamma", "b", "alpha", "d", "theta", "r"];
/// Keys of per-link inertial lists (`NL` values).
pub(super) const INERTIA_KEYS: [&str; 10] = ["XX", "XY", "XZ", "YY", "YZ", "ZZ", "MX", "MY", "MZ", "M"];
/// Keys of per-link drive lists (`NL` values).
pub(super) const DRIVE_KEYS: [&str; 3] = ["IA", "FV", "FS"];
/// Keys of per-link external wrenches (`NL` values): force `FX FY FZ`, then moment `CX CY CZ`.
pub(super) const WRENCH_KEYS: [&str; 6] = ["FX", "FY", "FZ", "CX", "CY", "CZ"];
/// Keys of per-joint flexibility (`NJ` values): `eta` (1: the joint is flexible) and its
/// stiffness `k`.
pub(super) const FLEX_KEYS: [&str; 2] = ["eta", "k"];
/// Keys of per-joint symbol names (`NJ` values), ignored.
pub(super) const JOINT_KEYS: [&str; 3] = ["QP", "QDP", "GAM"];
/// Base velocity and acceleration keys (3 values each, must be zero).
pub(super) const BASE_KEYS: [&str; 4] = ["W0", "WP0", "V0", "VP0"];
/// Scalar keys.
const SCALAR_KEYS: [&str; 6] = ["NL", "NJ", "NF", "Type", "is_floating", "is_mobile"];

/// Older spellings accepted by openSYMORO's reader.
fn canonical_key(key: &str) -> &str {
    match key {
        "Ant" => "ant",
        "Mu" => "mu",
        "Sigma" => "sigma",
        "B" => "b",
        "Alpha" => "alpha",
        "Theta" => "theta",
        "R" => "r",
        "Gamma" => "gamma",
        k => k,
    }
}

/// A key this reader knows (after [`canonical_key`]).
fn is_known_key(key: &str) -> bool {
    FRAME_KEYS
        .iter()
        .chain(&INERTIA_KEYS)
        .chain(&DRIVE_KEYS)
        .chain(&WRENCH_KEYS)
        .chain(&JOINT_KEYS)
        .chain(&FLEX_KEYS)
        .chain(&BASE_KEYS)
        .chain(&SCALAR_KEYS)
        .chain(&["G", "Z"])
        .any(|k| *k == key)
}

/// A symbol without a value, where it was met.
pub(super) struct Missing {
    pub(super) symbol: String,
    /// The key as written.
    pub(super) key: String,
    /// 1-based index in the list.
    pub(super) index: usize,
    pub(super) line: usize,
}

/// The entries of a file by canonical key, read on demand; what reading finds on the way (symbols
/// without a value, keys left out, warnings) is recorded for the report.
pub(super) struct Reader<'a> {
    pub(super) file: &'a str,
    pub(super) entries: BTreeMap<String, Entry>,
    /// Symbols without a value met by [`Reader::number`], in reading order.
    pub(super) missing: Vec<Missing>,
    pub(super) warnings: Vec<Warning>,
    /// Keys read but not given, in reading order.
    pub(super) absent: Vec<&'static str>,
    /// `--param` names substituted somewhere in the file.
    pub(super) used_params: BTreeSet<String>,
}

/// `key KEY, index I` (1-based).
pub(super) fn element(key: &str, index: usize) -> String {
    format!("key {key}, index {index}")
}

impl<'a> Reader<'a> {
    /// Files the entries by canonical key: unknown keys are warned about and skipped, a key given
    /// twice (under any spelling) is an error.
    pub(super) fn new(file: &'a str, statements: Vec<Entry>) -> Result<Self, ModelError> {
        let mut r = Reader {
            file,
            entries: BTreeMap::new(),
            missing: Vec::new(),
            warnings: Vec::new(),
            absent: Vec::new(),
            used_params: BTreeSet::new(),
        };
        for e in statements {
            let key = canonical_key(&e.key).to_string();
            if !is_known_key(&key) {
                r.warnings.push(Warning {
                    element: format!("key {}", e.key),
                    message: format!("unknown key (line {}), ignored", e.line),
                });
                continue;
            }
            if let Some(prev) = r.entries.get(&key) {
                return Err(r.invalid(
                    format!("key {}", e.key),
                    format!("given twice (`{}` on line {} and `{}` on line {})", prev.key, prev.line, e.key, e.line),
                    "keep one of them",
                ));
            }
            r.used_params.extend(e.items.iter().flat_map(|i| i.params_used.iter().cloned()));
            r.entries.insert(key, e);
        }
        Ok(r)
    }

    /// A [`ModelError::Invalid`] on `element`.
    pub(super) fn invalid(
        &self,
        element: impl Into<String>,
        problem: impl Into<String>,
        fix: impl Into<String>,
    ) -> ModelError {
        ModelError::invalid(self.file, element, problem, fix)
    }

    /// The entry of a list key, checked to have `n` values; `count` is `NF`, `NL` or `NJ`, or for
    /// fixed sizes a hint on the layout.
    pub(super) fn list(&self, key: &'static str, n: usize, count: &str) -> Result<Option<&Entry>, ModelError> {
        let Some(e) = self.entries.get(key) else { return Ok(None) };
        if e.items.len() != n {
            let (why, fix) = match count {
                "NF" => (format!("NF = {n}"), format!("give {n} value(s), one per frame")),
                "NL" => (format!("NL = {n}"), format!("give {n} value(s), one per link")),
                "NJ" => (format!("NJ = {n}"), format!("give {n} value(s), one per joint")),
                _ => (format!("{} takes {n}", e.key), format!("give {n} value(s){count}")),
            };
            return Err(self.invalid(
                format!("key {}", e.key),
                format!("has {} value(s) (line {}), but {why}", e.items.len(), e.line),
                fix,
            ));
        }
        Ok(Some(e))
    }

    /// A number; symbols without a value are recorded (the value then reads as its constant part).
    pub(super) fn number(&mut self, key: &str, index: usize, item: &Item) -> Real {
        for (s, _) in &item.val.terms {
            self.missing.push(Missing { symbol: s.clone(), key: key.to_string(), index, line: item.line });
        }
        item.val.c
    }

    /// Numbers of a list key with `n` values, `default` when the key is absent.
    pub(super) fn numbers(
        &mut self,
        key: &'static str,
        n: usize,
        count: &str,
        default: Real,
    ) -> Result<Vec<Real>, ModelError> {
        let Some(e) = self.list(key, n, count)?.cloned() else {
            self.absent.push(key);
            return Ok(vec![default; n]);
        };
        Ok(e.items.iter().enumerate().map(|(i, it)| self.number(&e.key, i + 1, it)).collect())
    }

    /// The integer value of `item` (`index` 0 for a scalar key).
    pub(super) fn integer(&self, key: &str, index: usize, item: &Item) -> Result<i64, ModelError> {
        let v = item.val.c;
        if !item.val.is_constant() || v.fract() != 0.0 || v.abs() > 1e9 {
            let el = if index == 0 { format!("key {key}") } else { element(key, index) };
            return Err(self.invalid(el, format!("`{}` is not an integer", item.text), "give a whole number"));
        }
        Ok(v as i64)
    }

    /// A per-frame list of small integers from `allowed` (`default` when the key is absent).
    pub(super) fn small_ints(
        &mut self,
        key: &'static str,
        n: usize,
        allowed: &[i64],
        default: i64,
        what: &str,
    ) -> Result<Vec<i64>, ModelError> {
        let Some(e) = self.list(key, n, "NF")?.cloned() else {
            self.absent.push(key);
            return Ok(vec![default; n]);
        };
        let mut out = Vec::with_capacity(n);
        for (i, it) in e.items.iter().enumerate() {
            let v = self.integer(&e.key, i + 1, it)?;
            if !allowed.contains(&v) {
                return Err(self.invalid(
                    element(&e.key, i + 1),
                    format!("{v} is not a valid {what}"),
                    format!("use one of {allowed:?}"),
                ));
            }
            out.push(v);
        }
        Ok(out)
    }

    /// The value of a scalar key, if given.
    pub(super) fn scalar(&self, key: &str) -> Result<Option<&Item>, ModelError> {
        let Some(e) = self.entries.get(key) else { return Ok(None) };
        match (e.list, e.items.as_slice()) {
            (false, [item]) => Ok(Some(item)),
            _ => Err(self.invalid(
                format!("key {}", e.key),
                format!("must be a single value, not a list (line {})", e.line),
                format!("write `{} = value`", e.key),
            )),
        }
    }

    /// The integer value of a scalar key, if given.
    pub(super) fn scalar_int(&self, key: &str) -> Result<Option<i64>, ModelError> {
        match self.scalar(key)? {
            Some(item) => Ok(Some(self.integer(key, 0, item)?)),
            None => Ok(None),
        }
    }

    /// A 0/1 (or False/True) scalar key; absent reads as false.
    pub(super) fn scalar_bool(&self, key: &str) -> Result<bool, ModelError> {
        let Some(item) = self.scalar(key)? else { return Ok(false) };
        match item.text.as_str() {
            "1" | "True" | "true" => Ok(true),
            "0" | "False" | "false" => Ok(false),
            t => Err(self.invalid(format!("key {key}"), format!("`{t}` is not a boolean"), "write 0 or 1")),
        }
    }
}
