//! Why two reports cannot be compared entry by entry.

use serde_json::Value;

/// Why two reports compared by `resgen compare` cannot be compared entry by entry.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum Mismatch {
    /// The values of a quantity have different shapes, or some are missing.
    #[error("{what}: shapes differ or values are missing: {got} vs {want}")]
    Shape {
        /// The quantity (`samples[3].M`).
        what: String,
        /// The compared value.
        got: Value,
        /// The value it is compared with.
        want: Value,
    },
    /// A report has no pose or Jacobian of a frame.
    #[error("samples[{sample}]: no {quantity} of frame \"{frame}\"")]
    MissingFrame {
        /// The state (0-based).
        sample: usize,
        /// `fk` or `jacobian`.
        quantity: &'static str,
        /// The frame.
        frame: String,
    },
}
