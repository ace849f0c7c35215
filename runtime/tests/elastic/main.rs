//! Elastic-joint robots: the numeric complete and Spong models against Pinocchio's values (rotors as
//! extra bodies), their structural properties (seed 000), and the sidecar file's errors.

mod dh;
mod observers;
mod properties;
mod reference;
mod sidecar;
mod sim;

use resgen_runtime::Robot;
use resgen_runtime::model::elastic::ElasticRobot;
use resgen_runtime::parse::{LoadOptions, elastic, load};

/// A robot of `robots/` with its sidecar file `robots/<name>.elastic.toml` (Panda's fingers locked).
pub fn elastic_robot(name: &str) -> ElasticRobot {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../robots");
    let locks = if name == "panda" {
        vec![("panda_finger_joint1".to_string(), 0.0), ("panda_finger_joint2".to_string(), 0.0)]
    } else {
        vec![]
    };
    let robot: Robot = load(format!("{dir}/{name}.urdf"), &LoadOptions { locks, params: vec![] }).expect("robot");
    elastic::load(format!("{dir}/{name}.elastic.toml"), robot).expect("sidecar")
}
