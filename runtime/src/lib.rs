//! resgen runtime: the robot model, its parsers and the numeric rigid-body dynamics.
//!
//! * [`Robot`] — an immutable kinematic tree read from URDF ([`parse::urdf`]), DH/MDH TOML tables
//!   ([`parse::dh`]) or openSYMORO `.par` files ([`parse::par`]); [`parse::load`] picks by extension.
//! * [`algorithms`] — forward kinematics, Jacobians, RNEA, CRBA, the Christoffel-form Coriolis
//!   matrix, gravity and energies, on preallocated [`algorithms::Data`].
//! * [`Dynamics`] — the interface observers use, implemented by [`RuntimeDynamics`] and by every
//!   generated crate.
//! * [`spatial`] — the 6D algebra they are written in.

// Numeric code indexes several per-joint arrays with one index, as the equations do.
#![allow(clippy::needless_range_loop)]

pub mod algorithms;
pub mod detect;
pub mod dynamics;
pub mod error;
pub mod eval;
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
