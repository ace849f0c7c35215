//! A model file as JSON text: written, parsed, read, and its fields checked against each other.

use std::path::Path;

use super::expression::{Layout, parse_expression};
use super::{FILE_FORMAT, FILE_VERSION, ModelFile, ModelFileError};

impl ModelFile {
    /// The model as pretty-printed JSON text, with a final newline.
    ///
    /// # Errors
    /// [`ModelFileError::Field`] naming a non-finite number (JSON cannot hold it; `file` names
    /// the output in the message).
    pub fn to_json_string(&self, file: &str) -> Result<String, ModelFileError> {
        self.check_numbers(file)?;
        let mut text = serde_json::to_string_pretty(self)
            .map_err(|e| ModelFileError::Json { file: file.to_string(), message: e.to_string() })?;
        text.push('\n');
        Ok(text)
    }

    /// Parses a model file's JSON text (`file` names it in errors; a leading byte-order mark is
    /// skipped) and checks it ([`ModelFile::check`]).
    ///
    /// # Errors
    /// [`ModelFileError::Json`], [`ModelFileError::Format`] or [`ModelFileError::Field`].
    pub fn parse(text: &str, file: &str) -> Result<ModelFile, ModelFileError> {
        let text = crate::input::strip_bom(text);
        let json = |e: serde_json::Error| ModelFileError::Json { file: file.to_string(), message: e.to_string() };
        let value: serde_json::Value = serde_json::from_str(text).map_err(json)?;
        let shown = |v: &serde_json::Value| match v {
            serde_json::Value::String(s) => s.clone(),
            serde_json::Value::Null => "missing".to_string(),
            other => other.to_string(),
        };
        if value.get("format").and_then(|v| v.as_str()) != Some(FILE_FORMAT)
            || value.get("version").and_then(|v| v.as_u64()) != Some(FILE_VERSION)
        {
            return Err(ModelFileError::Format {
                file: file.to_string(),
                format: shown(value.get("format").unwrap_or(&serde_json::Value::Null)),
                version: shown(value.get("version").unwrap_or(&serde_json::Value::Null)),
            });
        }
        let model: ModelFile = serde_json::from_str(text).map_err(json)?;
        model.check(file)?;
        Ok(model)
    }

    /// Reads a model file.
    ///
    /// # Errors
    /// [`ModelFileError::Io`] when it cannot be read (also when it is not a regular file or over
    /// [`Kind::Model`](crate::input::Kind::Model)'s limit), else as [`ModelFile::parse`].
    pub fn read(path: impl AsRef<Path>) -> Result<ModelFile, ModelFileError> {
        let file = path.as_ref().display().to_string();
        let text = crate::input::read_text(path.as_ref(), crate::input::Kind::Model)
            .map_err(|source| ModelFileError::Io { file: file.clone(), source })?;
        ModelFile::parse(&text, &file)
    }

    fn check_numbers(&self, file: &str) -> Result<(), ModelFileError> {
        let field = |field: String| ModelFileError::Field {
            file: file.to_string(),
            field,
            problem: "is not a finite number".to_string(),
        };
        for (k, b) in self.base_parameters.iter().enumerate() {
            for (name, v) in [("value", b.value), ("std", b.std)] {
                if !v.is_finite() {
                    return Err(field(format!("base_parameters[{k}].{name}")));
                }
            }
        }
        for (k, f) in self.friction.iter().enumerate() {
            for (name, v) in [
                ("viscous", f.viscous),
                ("viscous_std", f.viscous_std),
                ("coulomb", f.coulomb),
                ("coulomb_std", f.coulomb_std),
            ] {
                if !v.is_finite() {
                    return Err(field(format!("friction[{k}].{name}")));
                }
            }
        }
        if let Some(k) = self.noise_std.iter().position(|v| !v.is_finite()) {
            return Err(field(format!("noise_std[{k}]")));
        }
        for (name, v) in [
            ("condition_number", self.condition_number),
            ("scaled_condition_number", self.scaled_condition_number),
            ("max_condition", self.max_condition),
        ] {
            if !v.is_finite() {
                return Err(field(name.to_string()));
            }
        }
        let fits = std::iter::once(("identification", &self.fit.identification))
            .chain(self.fit.validation.as_ref().map(|v| ("validation", v)));
        for (which, fit) in fits {
            for (name, list) in [("rms", &fit.rms), ("mse", &fit.mse)] {
                if let Some(k) = list.iter().position(|v| !v.is_finite()) {
                    return Err(field(format!("fit.{which}.{name}[{k}]")));
                }
            }
        }
        Ok(())
    }

    /// Checks the file's fields against each other: one friction entry and noise level per joint,
    /// one base parameter per independent column, finite numbers, parseable expressions.
    ///
    /// # Errors
    /// [`ModelFileError::Field`] naming the field.
    pub fn check(&self, file: &str) -> Result<(), ModelFileError> {
        self.check_numbers(file)?;
        let bad = |field: &str, problem: String| {
            Err(ModelFileError::Field { file: file.to_string(), field: field.to_string(), problem })
        };
        let r = &self.robot;
        if self.method != "two-step" && self.method != "one-step" {
            return bad("method", format!("is \"{}\", expected \"two-step\" or \"one-step\"", self.method));
        }
        if r.parameter_set != "inertial" {
            return bad("robot.parameter_set", format!("is \"{}\", expected \"inertial\"", r.parameter_set));
        }
        if r.joints.len() != r.dof {
            return bad("robot.joints", format!("has {} entries for {} joints (robot.dof)", r.joints.len(), r.dof));
        }
        if self.friction.len() != r.dof {
            return bad("friction", format!("has {} entries for {} joints", self.friction.len(), r.dof));
        }
        if self.noise_std.len() != r.dof {
            return bad("noise_std", format!("has {} entries for {} joints", self.noise_std.len(), r.dof));
        }
        for (k, (f, j)) in self.friction.iter().zip(&r.joints).enumerate() {
            if f.joint != j.name {
                return bad(&format!("friction[{k}].joint"), format!("is \"{}\", expected \"{}\"", f.joint, j.name));
            }
        }
        let b = self.base_parameters.len();
        if b != r.base_parameter_count || r.independent_columns.len() != b {
            return bad(
                "base_parameters",
                format!(
                    "has {b} entries, robot.base_parameter_count {} and robot.independent_columns {}",
                    r.base_parameter_count,
                    r.independent_columns.len()
                ),
            );
        }
        let p = 10 * r.bodies;
        if let Some(k) = r.independent_columns.iter().position(|&c| c >= p) {
            return bad(&format!("robot.independent_columns[{k}]"), format!("is not below 10 × {} bodies", r.bodies));
        }
        if r.independent_columns.windows(2).any(|w| w[0] >= w[1]) {
            return bad("robot.independent_columns", "is not strictly increasing".to_string());
        }
        let layout = Layout { bodies: r.bodies };
        for (k, e) in self.base_parameters.iter().enumerate() {
            if let Err(problem) = parse_expression(&e.expression, &layout) {
                return bad(&format!("base_parameters[{k}].expression"), problem.to_string());
            }
        }
        Ok(())
    }
}
