//! Files the observers read and write: joint logs (CSV, the format of `DESIGN.md`) and simulation
//! scenarios.
//! Calibrated velocity thresholds (JSON): [`calibration`].

pub mod calibration;
pub mod log;
pub mod scenario;
