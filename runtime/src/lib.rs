//! resgen runtime: the robot model, its parsers and the numeric rigid-body dynamics.
//!
//! # Modules
//!
//! | module | what | feature |
//! |---|---|---|
//! | [`spatial`] | the 6D (spatial) algebra the algorithms are written in; `Real = f64` | core |
//! | [`model`] | [`Robot`], an immutable kinematic tree, and [`model::RobotBuilder`] that validates a description into one | core |
//! | [`error`] | [`ModelError`] (model building and parsing) and [`Warning`] | core |
//! | [`input`] | reading input files: regular files only, a size limit per kind, the byte-order mark | core |
//! | [`parse`] | [`parse::load`]: a robot file by extension (URDF, DH/MDH TOML, openSYMORO `.par`) | core; one feature per format |
//! | [`algorithms`] | forward kinematics, Jacobians, RNEA, CRBA, the Christoffel-form Coriolis matrix, gravity and energies, on preallocated [`Data`] | core |
//! | [`dynamics`] | the [`Dynamics`] interface, its errors and argument checks, and [`RuntimeDynamics`] on the algorithms | core |
//! | [`ident`] | dynamic identification: the standard parameters `π`, the regressors `τ = Y π` (and of `p`, `β`), base parameters, friction from constant-velocity runs, weighted least squares | core |
//! | [`observers`] | collision and fault observers generic over [`Dynamics`] (momentum and energy residuals, thresholds, isolation, velocity observer, contact estimation, particle filter) | core |
//! | [`sim`] | the simulator the observers are tested on: forward dynamics under a controller, contacts, faults, sensor noise | core |
//! | [`rng`] | the seeded generator behind everything random | core |
//! | [`sample_models`] | random robots and states for tests and benchmarks | core |
//! | `io` | joint logs (CSV), scenario files (TOML, JSON) and calibrated velocity thresholds (JSON) | `io` |
//! | `eval` | every quantity at given states, the `resgen eval` report | `io` |
//! | `detect` | offline detection and isolation on a log | `io` |
//!
//! Every generated crate implements [`Dynamics`] too, so an observer runs on either.
//!
//! # Cargo features
//!
//! The default build is the core: what a generated crate's `runtime` feature pulls into a
//! controller (nalgebra, thiserror). The rest is opt-in:
//!
//! | feature | enables | dependencies |
//! |---|---|---|
//! | (none) | `spatial`, `model`, `error`, `parse::load`, `algorithms`, `dynamics`, `observers`, `ident`, `sim`, `rng`, `sample_models` | nalgebra, thiserror |
//! | `urdf` | `parse::urdf` | urdf-rs, roxmltree |
//! | `dh` | `parse::dh` | toml, serde |
//! | `par` | `parse::par` | none |
//! | `lagrangian` | `parse::lagrangian` (Lagrangian model files) | toml |
//! | `io` | `io`, `eval`, `detect` | serde, serde_json, toml |
//! | `full` | all of the above | all of the above |
//!
//! [`parse::load`] on a file whose format is not compiled in returns
//! [`ModelError::FormatDisabled`] naming the feature.
//!
//! # Example
//!
//! Load a robot, then check the equations of motion on the numeric runtime: the inverse dynamics
//! `τ = M(q) q̈ + S(q, q̇) q̇ + g(q)` and the symmetry of `M`.
//!
//! ```
//! use nalgebra::{DMatrix, DVector};
//! use resgen_runtime::parse::{LoadOptions, load};
//! use resgen_runtime::{Dynamics, RuntimeDynamics};
//!
//! let file = concat!(env!("CARGO_MANIFEST_DIR"), "/../robots/double_pendulum.urdf");
//! let robot = load(file, &LoadOptions::default())?;
//! let n = robot.dof();
//! let mut dynamics = RuntimeDynamics::new(robot);
//!
//! let (q, qd, qdd) = ([0.4, -0.7], [1.0, 0.5], [-2.0, 3.0]);
//! let (mut m, mut c, mut g, mut tau) =
//!     (DMatrix::zeros(n, n), DVector::zeros(n), DVector::zeros(n), DVector::zeros(n));
//! dynamics.mass_matrix(&q, &mut m)?;
//! dynamics.coriolis_vector(&q, &qd, &mut c)?;
//! dynamics.gravity(&q, &mut g)?;
//! dynamics.inverse_dynamics(&q, &qd, &qdd, &mut tau)?;
//!
//! assert!((&m - m.transpose()).amax() < 1e-12);
//! let rebuilt = &m * DVector::from_column_slice(&qdd) + &c + &g;
//! assert!((&tau - rebuilt).amax() < 1e-9 * (1.0 + tau.amax()));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

// Numeric code indexes several per-joint arrays with one index, as the equations do.
#![allow(clippy::needless_range_loop)]

pub mod algorithms;
#[cfg(feature = "io")]
pub mod detect;
pub mod dynamics;
pub mod error;
#[cfg(feature = "io")]
pub mod eval;
pub mod ident;
pub mod input;
#[cfg(feature = "io")]
pub mod io;
pub mod model;
pub mod observers;
pub mod parse;
pub mod rng;
pub mod sample_models;
pub mod sim;
pub mod spatial;

pub use algorithms::Data;
pub use dynamics::{Dynamics, RuntimeDynamics};
pub use error::{ModelError, Warning};
pub use model::Robot;
