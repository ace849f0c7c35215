//! Shared pieces of resgen's benchmarks: the Panda model as the checked-in `resgen-panda` crate is
//! generated, fixed random states, and the generation-scaling measurements on synthetic serial
//! chains (used by the `generation` binary and by the growth test in `tests/`).

use std::path::PathBuf;
use std::time::{Duration, Instant};

use resgen_codegen::ir::ExprId;
use resgen_codegen::model::{Derivation, Selection, derive};
use resgen_codegen::passes::count::{OpCount, count};
use resgen_codegen::passes::schedule::schedule;
use resgen_codegen::{CrateOptions, GeneratedCrate, generate, source_label};
use resgen_runtime::Robot;
use resgen_runtime::parse::{LoadOptions, load};
use resgen_runtime::rng::SplitMix64;
use resgen_runtime::sample_models::{TreeOptions, random_state, random_tree};
use resgen_runtime::spatial::Real;

/// Seed of the benchmark states.
pub const STATE_SEED: u64 = 0x5EED_BE4C;

/// Seed of the synthetic chains of the scaling study.
pub const CHAIN_SEED: u64 = 7;

/// Degrees of freedom of the scaling study's chains (the `generation` binary's report).
pub const CHAIN_SIZES: [usize; 6] = [2, 4, 7, 12, 20, 30];

/// The joints locked in the checked-in Panda crate (the fingers).
pub const PANDA_LOCKS: [(&str, Real); 2] = [("panda_finger_joint1", 0.0), ("panda_finger_joint2", 0.0)];

/// Workspace root directory.
pub fn workspace_root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).parent().map(PathBuf::from).unwrap_or_default()
}

fn panda_locks() -> Vec<(String, Real)> {
    PANDA_LOCKS.iter().map(|(n, v)| (n.to_string(), *v)).collect()
}

/// `robots/panda.urdf` with the fingers locked, i.e. the model of the `resgen-panda` crate.
///
/// # Panics
/// When the robot file cannot be loaded.
pub fn panda_robot() -> Robot {
    let options = LoadOptions { locks: panda_locks(), params: vec![] };
    let path = workspace_root().join("robots").join("panda.urdf");
    load(&path, &options).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// [`panda_robot`] with the elastic joints of `robots/panda.elastic.toml`, i.e. the model of the
/// `resgen-panda-elastic` crate.
///
/// # Panics
/// When the sidecar file cannot be loaded.
pub fn panda_elastic_robot() -> resgen_runtime::model::elastic::ElasticRobot {
    let path = workspace_root().join("robots").join("panda.elastic.toml");
    resgen_runtime::parse::elastic::load(&path, panda_robot()).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The [`CrateOptions`] the checked-in `resgen-panda` crate is generated with.
pub fn panda_crate_options() -> CrateOptions {
    CrateOptions {
        source_label: source_label("robots/panda.urdf", &panda_locks()),
        runtime_path: "../../runtime".into(),
        package: Some("resgen-panda".into()),
        standalone: false,
    }
}

/// One joint state `(q, q̇, q̈)`.
pub type State = (Vec<Real>, Vec<Real>, Vec<Real>);

/// `count` random states of `robot` from the seed `seed` ([`random_state`]).
pub fn random_states(robot: &Robot, count: usize, seed: u64) -> Vec<State> {
    let mut rng = SplitMix64::new(seed);
    (0..count).map(|_| random_state(robot, &mut rng)).collect()
}

/// A synthetic serial chain of `n` moving joints: [`random_tree`] with `chain: 1.0`, otherwise the
/// default options (revolute/continuous/prismatic mix, fixed links with mass mid-chain), with
/// oblique (random-direction) or coordinate joint axes.
///
/// # Panics
/// Never for these options (the builder's error is unreachable).
pub fn serial_chain(n: usize, oblique_axes: bool) -> Robot {
    let options = TreeOptions { chain: 1.0, oblique_axes, ..Default::default() };
    random_tree(n, CHAIN_SEED, options).expect("random chains are valid robots")
}

/// The functions whose operation counts the scaling study reports, in table order.
pub const COUNTED: [&str; 5] = ["mass_matrix", "coriolis_matrix", "gravity", "residual_terms", "inverse_dynamics"];

/// The outputs of the generated function `name` (one of [`COUNTED`]), as the emitter selects them.
fn outputs(d: &Derivation, name: &str) -> Vec<ExprId> {
    match name {
        "mass_matrix" => d.mass_matrix.clone(),
        "coriolis_matrix" => d.coriolis_matrix.clone(),
        "gravity" => d.gravity.clone(),
        // The fused kernel: p, β and T from one schedule.
        "residual_terms" => d.momentum.iter().chain(&d.beta).copied().chain([d.kinetic_energy]).collect(),
        "inverse_dynamics" => d.inverse_dynamics.clone(),
        _ => panic!("unknown function {name}"),
    }
}

/// Operation counts of one robot's generated functions, without emitting code.
#[derive(Clone, Debug)]
pub struct OpCounts {
    /// Degrees of freedom.
    pub n: usize,
    /// Nodes of the shared expression graph after the whole derivation.
    pub graph_nodes: usize,
    /// Time of [`derive`].
    pub derive_time: Duration,
    /// Counts per function of [`COUNTED`] (same order); `None` for the Christoffel matrix when it
    /// was not derived.
    pub ops: [Option<OpCount>; 5],
}

impl OpCounts {
    /// Total operation count of function `name` (one of [`COUNTED`]).
    pub fn total(&self, name: &str) -> Option<usize> {
        let i = COUNTED.iter().position(|&c| c == name)?;
        self.ops[i].map(|c| c.total())
    }
}

/// Derives `robot` (with or without the Christoffel matrix) and counts the operations of the
/// [`COUNTED`] functions exactly as the emitter does (schedule + count), without emitting.
pub fn op_counts(robot: &Robot, coriolis_matrix: bool) -> OpCounts {
    let start = Instant::now();
    let d = derive(robot, Selection { coriolis_matrix });
    let derive_time = start.elapsed();
    let ops = COUNTED.map(|name| {
        if name == "coriolis_matrix" && !coriolis_matrix {
            return None;
        }
        let outs = outputs(&d, name);
        Some(count(&d.graph, &schedule(&d.graph, &outs)))
    });
    OpCounts { n: d.n, graph_nodes: d.graph.len(), derive_time, ops }
}

/// Runs [`generate`] (derivation and emission of the whole crate) and returns the crate and the
/// wall-clock time it took.
///
/// # Panics
/// When emission fails (a bug in the generator).
pub fn timed_generate(robot: &Robot, options: &CrateOptions) -> (GeneratedCrate, Duration) {
    let start = Instant::now();
    let c = generate(robot, options).unwrap_or_else(|e| panic!("{}: {e}", robot.name()));
    (c, start.elapsed())
}

/// Options for generating a synthetic robot (labels only; the crate is not written).
pub fn synthetic_crate_options(robot: &Robot) -> CrateOptions {
    CrateOptions {
        source_label: format!("<sample_models {}>", robot.name()),
        runtime_path: "../../runtime".into(),
        package: None,
        standalone: true,
    }
}

/// Total operation count of function `name` in the op table of a generated crate.
pub fn crate_op_total(c: &GeneratedCrate, name: &str) -> Option<usize> {
    c.ops.iter().find(|(f, _)| f == name).map(|(_, o)| o.total())
}

/// Least-squares slope of `log y` against `log x`: the empirical growth exponent of `y(x)`.
pub fn growth_exponent(points: &[(usize, usize)]) -> f64 {
    let pts: Vec<(f64, f64)> = points.iter().map(|&(x, y)| ((x as f64).ln(), (y.max(1) as f64).ln())).collect();
    let k = pts.len() as f64;
    let (mx, my) = (pts.iter().map(|p| p.0).sum::<f64>() / k, pts.iter().map(|p| p.1).sum::<f64>() / k);
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx) * (p.0 - mx)).sum();
    sxy / sxx
}
