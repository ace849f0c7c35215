//! Parsers: every supported file format ends in a [`RobotBuilder`] and then a [`Robot`].
//!
//! | extension | format | module |
//! |---|---|---|
//! | `.urdf` | URDF (ROS) | [`urdf`] |
//! | `.toml` | DH / modified-DH table (format of `DESIGN.md`) | [`dh`] |
//! | `.par` | openSYMORO robot file | [`par`] |

mod common;
pub mod dh;
pub mod par;
pub mod urdf;

use std::path::Path;

use crate::model::RobotBuilder;
use crate::spatial::Real;
use crate::{ModelError, Robot};

/// Options applied while loading a robot file.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LoadOptions {
    /// Joints to lock, with their values (rad or m), applied in order (`--lock NAME=VALUE`).
    pub locks: Vec<(String, Real)>,
    /// Values for symbolic parameters of `.par` files (`--param NAME=VALUE`).
    pub params: Vec<(String, Real)>,
}

/// Reads a robot file into a description, choosing the parser by extension.
///
/// # Errors
/// When the file cannot be read, its extension is unknown, or the parser rejects it.
pub fn load_description(path: impl AsRef<Path>, options: &LoadOptions) -> Result<RobotBuilder, ModelError> {
    let path = path.as_ref();
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|source| ModelError::Io { file: file.clone(), source })?;
    let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    let mut builder = match ext.as_deref() {
        Some("urdf") | Some("xml") => urdf::description_from_str(&text, &file)?,
        Some("toml") => dh::description_from_str(&text, &file)?,
        Some("par") => par::description_from_str(&text, &file, &options.params)?,
        _ => return Err(ModelError::UnknownFormat { file }),
    };
    if !options.params.is_empty() && ext.as_deref() != Some("par") {
        return Err(ModelError::invalid(
            &file,
            "--param",
            "symbolic parameters only exist in openSYMORO .par files",
            "drop the --param options for this file",
        ));
    }
    for (name, value) in &options.locks {
        builder.lock(name, *value)?;
    }
    Ok(builder)
}

/// Reads and builds a robot (see [`load_description`]).
///
/// # Errors
/// As [`load_description`] and [`RobotBuilder::build`].
pub fn load(path: impl AsRef<Path>, options: &LoadOptions) -> Result<Robot, ModelError> {
    load_description(path, options)?.build()
}
