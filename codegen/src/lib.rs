//! resgen code generator: closed-form robot dynamics derived symbolically and emitted as
//! robot-specific Rust.
//!
//! * [`ir`] — the hash-consed expression graph;
//! * [`passes`] — differentiation, scheduling, operation counts;
//! * [`model`] — closed-form derivations of M, S, g, Jacobians, energies from a robot model;
//! * [`emit`] — Rust emission: function bodies, identifiers, the crate's `src/lib.rs` and `Cargo.toml`.
//!
//! Entry points: [`generate`] a crate in memory and [`GeneratedCrate::write_to`] a directory;
//! [`Builder`] for `build.rs`.

// Numeric code indexes several per-joint arrays with one index, as the equations do.
#![allow(clippy::needless_range_loop)]

mod builder;
pub mod emit;
mod error;
mod generated;
pub mod ir;
pub mod model;
pub mod passes;

pub use builder::{Builder, Generated};
pub use emit::krate::OpTable;
pub use error::CodegenError;
pub use generated::{CrateOptions, GeneratedCrate, WrittenFiles, generate, source_label, write_if_changed};
