//! Rust emission: straight-line function bodies ([`rust`]), identifier hygiene ([`ident`]), the
//! per-robot crate's `src/lib.rs` ([`krate`]) with its residual observer ([`observer`]), and its
//! `Cargo.toml` ([`cargo_toml`]).

pub mod cargo_toml;
pub mod ident;
pub mod krate;
pub mod observer;
pub mod rust;
