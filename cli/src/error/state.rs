//! Why a state of a samples (or reference) file does not fit the robot.

/// Why a state of a samples (or reference) file does not fit the robot.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum StateError {
    /// A vector has another length than the robot's degrees of freedom: a samples file of another
    /// robot (or other `--lock`s).
    #[error(
        "samples[{sample}].{vector} has {len} values, expected {dof}: robot \"{robot}\" has {dof} degrees of freedom \
         (joints in q order: {})",
        if joints.is_empty() { "none".to_string() } else { joints.join(", ") }
    )]
    Length {
        /// The state (0-based).
        sample: usize,
        /// `q`, `qd` or `qdd`.
        vector: &'static str,
        /// Its length.
        len: usize,
        /// The robot's degrees of freedom.
        dof: usize,
        /// The robot's name.
        robot: String,
        /// The robot's joints, in q order.
        joints: Vec<String>,
    },
    /// A value is not finite (only reachable from code: JSON cannot hold NaN or ∞).
    #[error("samples[{sample}].{vector}[{index}] = {value} is not finite")]
    NotFinite {
        /// The state (0-based).
        sample: usize,
        /// `q`, `qd` or `qdd`.
        vector: &'static str,
        /// The entry (0-based).
        index: usize,
        /// Its value.
        value: f64,
    },
}
