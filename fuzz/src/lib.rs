//! resgen-fuzz: fuzzing of every reader of resgen on stable Rust.
//!
//! One target per reader ([`targets::TARGETS`]: URDF, DH TOML, `.par`, log CSV, samples JSON,
//! scenario TOML and JSON, calibrated thresholds JSON) is a function of bytes that panics only on a
//! bug. The [`engine`] drives it with a seeded [`mutate::Mutator`] (byte edits, dictionary tokens,
//! edge numbers such as NaN, inf and 1e999, a byte-order mark, invalid UTF-8, deep nesting, line
//! splices, truncation) from the checked-in corpus (`fuzz/corpus/<target>/`), keeps the inputs
//! whose outcome is new, catches panics ([`std::panic::catch_unwind`]) and hangs (a watchdog;
//! inputs are at most 64 KiB), and saves each unique failure, minimized, under
//! `fuzz/artifacts/<target>/` (the findings directory, not checked in). The binary adds a
//! supervisor that finds the input of a crash that aborts the process (a stack overflow).
//!
//! A campaign (one target, or `all`), then a replay of its findings:
//!
//! ```sh
//! cargo run --release -p resgen-fuzz -- --target urdf --execs 1000000
//! cargo run --release -p resgen-fuzz -- --target all --execs 1000000 --seed 2
//! cargo run --release -p resgen-fuzz -- replay urdf fuzz/artifacts/urdf/crash-*.bin
//! ```
//!
//! The same seed, corpus and number of executions give the same inputs. The minimized input of
//! every finding is copied into the corpus once fixed; the tests (`fuzz/tests/smoke.rs`) replay
//! the whole corpus and run every target for a few thousand executions.

pub mod dictionary;
pub mod engine;
pub mod mutate;
pub mod targets;

use std::path::PathBuf;

/// The crate's directory (where `corpus/` and `artifacts/` are).
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}
