//! Flexible links by assumed modes (seed 000, "Robots with flexible links"; De Luca–Siciliano 1991).
//!
//! [`Beam`] solves the eigenproblem of one planar Euler–Bernoulli link with hub and tip inertia
//! (frequency equation, normalized mode shapes, modal integrals); [`FlexArm`] turns the two-link
//! FLEXARM (rigid link 1, flexible link 2) into a Lagrangian model: kinetic and potential energy as
//! expression strings, stiffness, damping and input matrices, and its model file.

mod beam;
mod flexarm;

pub use beam::{BaseCondition, Beam, FlexibleLinkError, ModalIntegrals, Mode};
pub use flexarm::{FlexArm, FlexArmModel};
