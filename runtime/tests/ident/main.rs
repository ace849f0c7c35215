//! Dynamic identification's numeric foundation: the regressors against the runtime's dynamics
//! ([`regressor`]) and the base parameters ([`base`]) on the robots of `robots/`, openSYMORO
//! files, random trees and hand-derivable arms.
//!
//! This file holds the robots the tests share.

mod base;
mod regressor;

use nalgebra::DVector;
use resgen_runtime::Robot;
use resgen_runtime::ident::{ParameterLayout, robot_with_parameters, standard_parameters};
use resgen_runtime::parse::{LoadOptions, load};
use resgen_runtime::rng::SplitMix64;
use resgen_runtime::sample_models::{TreeOptions, random_tree};
use resgen_runtime::spatial::Real;

fn robots_dir() -> String {
    concat!(env!("CARGO_MANIFEST_DIR"), "/../robots").to_string()
}

/// `robots/<file>` with the given locks.
fn robot_file(file: &str, locks: &[(&str, Real)]) -> Robot {
    let options = LoadOptions { locks: locks.iter().map(|(n, v)| (n.to_string(), *v)).collect(), params: Vec::new() };
    load(format!("{}/{file}", robots_dir()), &options).unwrap_or_else(|e| panic!("{file}: {e}"))
}

/// `runtime/tests/par/<file>`.
fn par_file(file: &str) -> Robot {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/par/").to_string() + file;
    load(&path, &LoadOptions::default()).unwrap_or_else(|e| panic!("{file}: {e}"))
}

/// The Panda with its fingers locked, as every test of the project uses it.
fn panda() -> Robot {
    robot_file("panda.urdf", &[("panda_finger_joint1", 0.0), ("panda_finger_joint2", 0.0)])
}

/// Every robot of `robots/` (the Panda with locked fingers), by name.
fn shipped_robots() -> Vec<(&'static str, Robot)> {
    vec![
        ("double_pendulum", robot_file("double_pendulum.urdf", &[])),
        ("panda", panda()),
        ("ur5", robot_file("ur5.urdf", &[])),
        ("puma560", robot_file("puma560.toml", &[])),
        ("yumi_left.toml", robot_file("yumi_left.toml", &[])),
        ("yumi_left.par", robot_file("yumi_left.par", &[])),
    ]
}

/// Random trees with prismatic and continuous joints, fixed links with mass mid-chain, branches
/// and oblique axes.
fn random_trees() -> Vec<(String, Robot)> {
    [(6, 1), (8, 4), (10, 9)]
        .iter()
        .map(|&(n, seed)| (format!("random_tree({n}, {seed})"), random_tree(n, seed, TreeOptions::default()).unwrap()))
        .collect()
}

/// The robots the regressor tests run on: the shipped ones, the `.par` tree (a prismatic joint,
/// a passive joint, a fixed frame with mass) and random trees.
fn all_robots() -> Vec<(String, Robot)> {
    let mut out: Vec<(String, Robot)> = shipped_robots().into_iter().map(|(n, r)| (n.to_string(), r)).collect();
    out.push(("tree.par".to_string(), par_file("tree.par")));
    out.extend(random_trees());
    out
}

/// `robot` with random positive drive parameters (`IA`, `FV`, `FS`), so the drive columns count.
fn with_random_drives(robot: &Robot, seed: u64) -> Robot {
    let layout = ParameterLayout::new(robot);
    let mut rng = SplitMix64::new(seed);
    let mut pi = standard_parameters(robot);
    for k in layout.drive_range() {
        pi[k] = rng.uniform(0.01, 0.5);
    }
    robot_with_parameters(robot, pi.as_slice()).unwrap()
}

/// `robot` with every inertial parameter perturbed by up to ±`spread` (relative), drives kept: a
/// parameter set unrelated to the file's (not necessarily physical).
fn with_perturbed_inertia(robot: &Robot, seed: u64, spread: Real) -> (Robot, DVector<Real>) {
    let layout = ParameterLayout::new(robot);
    let mut rng = SplitMix64::new(seed);
    let mut pi = standard_parameters(robot);
    for k in layout.inertial_range() {
        pi[k] = pi[k] * (1.0 + rng.uniform(-spread, spread)) + rng.uniform(-0.01, 0.01);
    }
    (robot_with_parameters(robot, pi.as_slice()).unwrap(), pi)
}

/// `‖a − b‖∞ / max(1, ‖b‖∞)`.
fn rel_err(a: &DVector<Real>, b: &DVector<Real>) -> Real {
    (a - b).amax() / b.amax().max(1.0)
}
