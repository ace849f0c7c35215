//! Files of the runtime: joint logs (CSV, the format of README.md, "Collision detection on logged data"), simulation scenarios
//! (TOML, JSON), reference trajectories (CSV, [`trajectory`]), calibrated velocity thresholds (JSON,
//! [`calibration`]), identified models (JSON, [`identified_model`]) and the FLEXARM
//! Lagrangian model file (TOML, [`flexarm`]). The dependency runs
//! one way: `io` reads into and writes from the simulator's and the observers' types
//! ([`crate::sim`], [`crate::observers`]), which know nothing of files.

pub mod calibration;
pub mod flexarm;
pub mod identified_model;
pub mod log;
pub mod scenario;
pub mod trajectory;
