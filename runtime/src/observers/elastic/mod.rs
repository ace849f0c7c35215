//! Residuals of elastic-joint robots, generic over [`ElasticDynamics`].
//!
//! Source: seed 000, slides "Robots with elastic joints — Link collisions: alternatives for vector
//! and scalar residuals" (Haddadin, Albu-Schäffer, De Luca, Hirzinger, IROS 2008; Haddadin, De Luca,
//! Albu-Schäffer, T-RO 2017) and "Momentum-based residual for the complete model". With the momenta
//! `p = (p_q, p_θ)` and `β_q = g − ∂T/∂q` of [`ElasticDynamics`] (which give `S_qqᵀ q̇ + S_θqᵀ θ̇ − g`
//! of the seed as `−β_q`), the momentum residuals are
//!
//! | [`TorqueSource`] | residual | needs |
//! |---|---|---|
//! | `JointTorque` | `r = K_r (p_q − ∫ (τ_J − β_q + r))` | measured `τ_J` (no stiffness: VSAs) |
//! | `Stiffness` | the same with `τ_J = K (θ − q) + D (θ̇ − q̇)` | `θ` (no torque sensor) |
//! | `Total` | `r = K_r (p_q + p_θ − ∫ (τ − f_m − β_q + r))` | motor torque `τ` (best for SEAs) |
//!
//! and each satisfies `ṙ = K_r (τ_C − r)` (the FDI property: `r` is a first-order filter of the
//! external joint torque, one joint each). Under the complete model `p_q = M q̇ + N(q) θ̇` (seed:
//! constant `N` for planar arms, `N(q)` in general); under Spong's `p_q = M q̇`.
//!
//! The energy residuals (`σ̇ = k_σ (q̇ᵀ τ_C − σ)`, detection only) are
//! `σ = k_σ (E_q − ∫ (q̇ᵀ τ_J + σ))` with `E_q = T_q + U_g` for the link-side sources (Spong's model
//! only: under the complete model the link energy exchanges power with the rotors through `N`), and
//! `σ = k_σ (E_EJ − ∫ (θ̇ᵀ (τ − f_m) − (θ̇ − q̇)ᵀ D (θ̇ − q̇) + σ))` with `E_EJ = T + U_g + U_e` for
//! `Total`.
//!
//! Discretization at sample time `T`: the exact first-order filter over each step, as the rigid
//! residuals ([`super::momentum::Discretization::Exact`]): the motor torque of sample `k` is held
//! until sample `k + 1`; measured or computed joint torques, friction and model terms are
//! integrated by the trapezoidal rule.

pub mod energy;
pub mod momentum;

use super::ObserverError;
pub use crate::dynamics::elastic::ElasticDynamics;
use crate::spatial::Real;

/// Which measurements drive an elastic residual (see the [module docs](self)).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TorqueSource {
    /// Measured joint torques `τ_J` (joint torque sensors).
    JointTorque,
    /// `τ_J = K (θ − q) + D (θ̇ − q̇)` from the motor and link positions.
    Stiffness,
    /// The motor torque `τ` and the total momentum.
    Total,
}

impl TorqueSource {
    /// Lower-case name (`tauj`, `stiffness`, `total`).
    pub fn name(self) -> &'static str {
        match self {
            TorqueSource::JointTorque => "tauj",
            TorqueSource::Stiffness => "stiffness",
            TorqueSource::Total => "total",
        }
    }
}

/// One sample of an elastic robot; every slice has length `n`, except `tau_m` (empty unless the
/// source is [`TorqueSource::Total`]) and `tau_j` (empty unless it is [`TorqueSource::JointTorque`]).
#[derive(Clone, Copy, Debug)]
pub struct ElasticSample<'a> {
    /// Link positions `q`.
    pub q: &'a [Real],
    /// Link velocities `q̇`.
    pub qd: &'a [Real],
    /// Motor positions through the gear `θ`.
    pub theta: &'a [Real],
    /// Motor velocities `θ̇`.
    pub thetad: &'a [Real],
    /// Motor torques `τ` (link-side units).
    pub tau_m: &'a [Real],
    /// Measured joint torques `τ_J`.
    pub tau_j: &'a [Real],
}

/// Why an elastic observer refused a configuration or a step (the state is unchanged).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ElasticObserverError {
    /// A length mismatch, a non-finite input or model value, or a bad gain or sample time.
    #[error(transparent)]
    Observer(#[from] ObserverError),
    /// The energy residual of a link-side source was asked of the complete model.
    ///
    /// Under the complete model the link energy `T_q + U_g` is not driven by `q̇ᵀ τ_J` alone (the
    /// rotors exchange power through `N(q)`). Use the `total` source, or Spong's model.
    #[error(
        "the energy residual of the `{variant}` source needs Spong's model; with the complete model use the `total` source"
    )]
    LinkEnergyNeedsSpong {
        /// The source asked for.
        variant: &'static str,
    },
    /// The sample lacks the input the source needs.
    #[error("the `{variant}` residual needs `{input}` ({n} values), the sample has none")]
    MissingInput {
        /// The source.
        variant: &'static str,
        /// The missing input.
        input: &'static str,
        /// Its length.
        n: usize,
    },
}

impl From<crate::dynamics::DimensionError> for ElasticObserverError {
    fn from(e: crate::dynamics::DimensionError) -> Self {
        ElasticObserverError::Observer(e.into())
    }
}

impl From<crate::dynamics::NonFinite> for ElasticObserverError {
    fn from(e: crate::dynamics::NonFinite) -> Self {
        ElasticObserverError::Observer(e.into())
    }
}

/// Checks the sample's lengths and values for `source` (`n` joints).
fn check_sample(s: &ElasticSample, source: TorqueSource, n: usize) -> Result<(), ElasticObserverError> {
    use crate::dynamics::{check_finite, check_len};
    for (name, v) in [("q", s.q), ("qd", s.qd), ("theta", s.theta), ("thetad", s.thetad)] {
        check_len(name, v.len(), n)?;
        check_finite(name, v)?;
    }
    let needed = match source {
        TorqueSource::JointTorque => Some(("tau_j", s.tau_j)),
        TorqueSource::Total => Some(("tau_m", s.tau_m)),
        TorqueSource::Stiffness => None,
    };
    if let Some((input, v)) = needed {
        if v.is_empty() && n > 0 {
            return Err(ElasticObserverError::MissingInput { variant: source.name(), input, n });
        }
        check_len(input, v.len(), n)?;
        check_finite(input, v)?;
    }
    Ok(())
}

/// Checks a gain and a sample time.
fn check_gain_dt(gains: &[Real], dt: Real) -> Result<(), ObserverError> {
    for (i, &k) in gains.iter().enumerate() {
        if !(k.is_finite() && k > 0.0) {
            return Err(ObserverError::NonFinite { input: "gains (must be > 0)", index: i });
        }
    }
    if !(dt.is_finite() && dt > 0.0) {
        return Err(ObserverError::NonFinite { input: "dt (must be > 0)", index: 0 });
    }
    Ok(())
}
