//! Dynamic identification: the parameters of `τ = Y(q, q̇, q̈) π` from joint logs, after seed 002
//! (Mronga et al., IROS 2016, §II-D; `shared/seeds/002_*.txt`): friction per joint from
//! constant-velocity runs ([`friction`], step 1), then the base parameters by weighted least squares
//! on the friction-corrected torques, or friction and base parameters together ([`estimate`],
//! step 2, eqs. (14)–(19)). The estimators take plain matrices (the stacked regressor, the torques,
//! the velocities), independent of how the regressor was computed.

pub mod estimate;
pub mod friction;
