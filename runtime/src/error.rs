//! Errors of model building and parsing.

/// Why a robot description could not be turned into a [`Robot`](crate::Robot).
///
/// Every variant names the file and the element at fault; its message ends with what to change.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ModelError {
    /// The file could not be read.
    ///
    /// Occurs when the path does not exist or is not readable. Check the path.
    #[error("{file}: cannot read the file: {source}")]
    Io {
        /// The file.
        file: String,
        /// The underlying I/O error.
        #[source]
        source: std::io::Error,
    },
    /// The file is not well-formed in its syntax (XML, TOML, `.par`).
    ///
    /// The message carries the parser's position where one is known.
    #[error("{file}: {message}")]
    Syntax {
        /// The file.
        file: String,
        /// What the syntax parser reported, with line/column where known.
        message: String,
    },
    /// The file is well-formed but describes something resgen cannot model, or is inconsistent.
    ///
    /// `element` names the culprit (e.g. `joint "elbow"`, `[[link]] 3`, `key theta, index 2`), and
    /// `fix` says what to change.
    #[error("{file}: {element}: {problem}; {fix}")]
    Invalid {
        /// The file (or `<builder>` for models built in code).
        file: String,
        /// The culprit element.
        element: String,
        /// What is wrong.
        problem: String,
        /// What to change.
        fix: String,
    },
    /// The file's format is recognized but its reader is not compiled in.
    ///
    /// Occurs when `resgen-runtime` is built without the format's Cargo feature (the default
    /// build reads no file format). Enable the feature named in the message, or `full`.
    #[error(
        "{file}: reading {format} files needs resgen-runtime's `{feature}` feature; enable it in Cargo.toml \
         (resgen-runtime = {{ features = [\"{feature}\"] }}) or use the `full` feature"
    )]
    FormatDisabled {
        /// The file.
        file: String,
        /// The format, e.g. `URDF`.
        format: &'static str,
        /// The Cargo feature that enables it.
        feature: &'static str,
    },
    /// The file's type is not recognized from its extension.
    #[error("{file}: unknown robot file type; use .urdf, .toml (DH/MDH table) or .par (openSYMORO)")]
    UnknownFormat {
        /// The file.
        file: String,
    },
}

impl ModelError {
    /// Shorthand for [`ModelError::Invalid`].
    pub fn invalid(
        file: impl Into<String>,
        element: impl Into<String>,
        problem: impl Into<String>,
        fix: impl Into<String>,
    ) -> Self {
        ModelError::Invalid { file: file.into(), element: element.into(), problem: problem.into(), fix: fix.into() }
    }
}

/// A problem that leaves the model usable, reported to the user (e.g. "link X is massless").
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Warning {
    /// The element concerned.
    pub element: String,
    /// What was noticed and what was assumed.
    pub message: String,
}

impl std::fmt::Display for Warning {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}: {}", self.element, self.message)
    }
}
