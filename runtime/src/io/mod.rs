//! Files of the runtime: joint logs (CSV, the format of `DESIGN.md`) and simulation scenarios
//! (TOML, JSON). The dependency runs one way: `io` reads into and writes from the simulator's
//! types ([`crate::sim`]), which know nothing of files.

pub mod log;
pub mod scenario;
