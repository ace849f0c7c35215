//! Size guard of the generator: the size of a robot's generated `src/lib.rs`, and the memory its
//! generation takes, estimated from the tree structure alone (no derivation), and the limits
//! beyond which generating is not worth it.
//!
//! The emitted code is a sum of per-body and per-frame parts (poses, Jacobians, their shares of
//! the mass and Christoffel matrices) whose sizes grow with the depth `d` of the body or frame
//! (the number of joints between it and the base). The estimate is
//! `42 kB + 23 kB × max(Σ d over the frames, Σ d over the bodies)`, fitted to the sizes emitted
//! for synthetic serial chains of 2–40 DoF with general geometry (`random_tree`, oblique and
//! coordinate axes; `benches/src/bin/estimate_check.rs` prints the comparison): within −40 %/+20 %
//! of the actual size there (within ±20 % from 7 DoF on), and +26 % for the 100-DoF chain
//! (157 MB estimated, 125 MB emitted); it grows about as `n²` for a chain.
//! Real robots, whose geometry is simpler, come out 2–5× smaller than estimated (Panda: 0.39 MB
//! emitted, 1.5 MB estimated): the estimate errs on the side of caution.
//!
//! ```
//! use resgen_codegen::estimate::{GENERATED_SIZE_LIMIT, estimate};
//! use resgen_runtime::sample_models::{TreeOptions, random_tree};
//!
//! let chain = |n| random_tree(n, 7, TreeOptions { chain: 1.0, ..Default::default() }).expect("valid");
//! let small = estimate(&chain(7));
//! assert!(small.lib_rs_bytes < GENERATED_SIZE_LIMIT / 10);
//! assert!(estimate(&chain(200)).lib_rs_bytes > GENERATED_SIZE_LIMIT);
//! ```

use resgen_runtime::Robot;

/// Estimated size of `src/lib.rs` beyond which `resgen generate` warns (bytes; a chain of about
/// 30 DoF with general geometry): generation takes a minute or more, rustc needs minutes and
/// gigabytes to compile a file this large, and the straight-line code is no longer faster than
/// the numeric runtime's recursive algorithms.
pub const GENERATED_SIZE_WARNING: u64 = 16_000_000;

/// Estimated size of `src/lib.rs` beyond which `resgen generate` refuses (bytes, overridable
/// with `--max-size`; a chain of about 65 DoF with general geometry): generation then takes
/// several minutes (its time grows as about `n^2.5`: 3 min for 42 MB at 50 DoF) and the crate
/// does not compile in reasonable time or memory.
pub const GENERATED_SIZE_LIMIT: u64 = 64_000_000;

/// Peak memory of a generation per byte of emitted `src/lib.rs` (the derivation's graph, the
/// emitter's syntax trees and the text; `benches/src/bin/generate_scale.rs` measures 2.7–3.9 on
/// chains of 10–50 DoF, the larger chains at the low end).
pub const MEMORY_PER_OUTPUT_BYTE: u64 = 4;

/// What [`estimate`] returns.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SizeEstimate {
    /// Estimated size of the generated `src/lib.rs` (bytes).
    pub lib_rs_bytes: u64,
    /// Estimated peak memory of the generation (bytes).
    pub memory_bytes: u64,
}

/// Growth of the crate with the elastic-joint functions (`generate --elastic`): measured ×1.90
/// (UR5) and ×2.05 (Panda), rounded up.
pub const ELASTIC_FACTOR: f64 = 2.25;

/// Growth of the crate with the identification regressors and base regressors (`generate
/// --regressor`): measured ×1.47 (Panda), ×1.60 (YuMi arm), ×1.64 (UR5), ×1.69 (PUMA 560),
/// rounded up.
pub const REGRESSOR_FACTOR: f64 = 1.9;

impl SizeEstimate {
    /// The estimate of a crate with the optional parts: the elastic-joint functions
    /// ([`ELASTIC_FACTOR`]) and the identification regressors ([`REGRESSOR_FACTOR`]).
    pub fn with_parts(self, elastic: bool, regressor: bool) -> SizeEstimate {
        let mut f = 1.0;
        if elastic {
            f *= ELASTIC_FACTOR;
        }
        if regressor {
            f *= REGRESSOR_FACTOR;
        }
        let lib_rs_bytes = (self.lib_rs_bytes as f64 * f) as u64;
        SizeEstimate { lib_rs_bytes, memory_bytes: lib_rs_bytes.saturating_mul(MEMORY_PER_OUTPUT_BYTE) }
    }
}

/// The fit of the [module docs](self): constant and per unit of summed depth (bytes).
const FIT: (f64, f64) = (41_600.0, 23_000.0);

/// Number of joints between body `body` (or the base, `None`) and the base.
fn depth(robot: &Robot, body: Option<usize>) -> u64 {
    let mut d = 0;
    let mut k = body;
    while let Some(i) = k {
        d += 1;
        k = robot.parent(i);
    }
    d
}

/// Estimates the size of `robot`'s generated crate from its tree structure, in time linear in
/// the number of bodies times the tree's depth (see the [module docs](self)).
pub fn estimate(robot: &Robot) -> SizeEstimate {
    let bodies: u64 = (0..robot.dof()).map(|i| depth(robot, Some(i))).sum();
    let frames: u64 = robot.frames().iter().map(|f| depth(robot, f.body)).sum();
    let bytes = FIT.0 + FIT.1 * bodies.max(frames) as f64;
    // Saturates on absurd trees (the cast of a too-large float is u64::MAX).
    let lib_rs_bytes = bytes as u64;
    SizeEstimate { lib_rs_bytes, memory_bytes: lib_rs_bytes.saturating_mul(MEMORY_PER_OUTPUT_BYTE) }
}
