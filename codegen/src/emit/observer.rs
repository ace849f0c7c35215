//! The per-robot residual observer emitted into every generated crate: the momentum residual and
//! the energy residual on the fused kernel, fixed-size and allocation-free.
//!
//! It implements the same equations and discretization as the generic observers of the runtime
//! (`resgen_runtime::observers::{momentum, energy}`, exact discretization with the motor torque held
//! between samples), so the two agree to round-off on any run: De Luca & Mattone 2003 / seed 001
//! (`r = K_o (p − p₀ − ∫(τ_m − β − τ_f + r))`) and De Luca et al. 2006 / seed 003 (`σ`).

use proc_macro2::TokenStream;
use quote::quote;
use resgen_runtime::Robot;

use super::rust::float_lit;

/// Friction and actuation constants plus the `ResidualObserver` type.
pub fn tokens(robot: &Robot) -> TokenStream {
    let fv: Vec<TokenStream> = robot.joints().iter().map(|j| float_lit(j.drive.viscous_friction)).collect();
    let fc: Vec<TokenStream> = robot.joints().iter().map(|j| float_lit(j.drive.coulomb_friction)).collect();
    let act: Vec<bool> = robot.joints().iter().map(|j| j.drive.actuated).collect();
    let methods = methods();
    quote! {
        /// Viscous friction coefficients per joint, from the robot file.
        pub const FRICTION_VISCOUS: [f64; DOF] = [#(#fv),*];
        /// Coulomb friction coefficients per joint, from the robot file.
        pub const FRICTION_COULOMB: [f64; DOF] = [#(#fc),*];
        /// Whether each joint has a motor (passive joints get zero motor torque).
        pub const ACTUATED: [bool; DOF] = [#(#act),*];

        /// Momentum residual `r` and energy residual `σ` of this robot on the fused kernel
        /// [`residual_terms`] (De Luca & Mattone 2003; De Luca et al. 2006; seeds 001, 003):
        /// `r = K_o (p − p₀ − ∫(τ_m − β − τ_f + r))`, `σ = k_σ (E − E₀ − ∫(q̇ᵀ(τ_m − τ_f) + σ))`,
        /// discretized exactly (`r_k = α r_{k−1} + (1 − α) τ̄_ext`, `α = e^{−K_o T}`) with the motor
        /// torque of each sample held until the next. Fixed-size, allocation-free, panic-free.
        #[derive(Clone, Copy, Debug, PartialEq)]
        pub struct ResidualObserver {
            alpha: [f64; DOF],
            energy_alpha: f64,
            dt: f64,
            friction: bool,
            started: bool,
            p_prev: [f64; DOF],
            tau_prev: [f64; DOF],
            m_prev: [f64; DOF],
            qd_prev: [f64; DOF],
            e_prev: f64,
            fric_prev: f64,
            r: [f64; DOF],
            sigma: f64,
        }

        #[inline]
        fn friction_torque(i: usize, qd: f64) -> f64 {
            let s = if qd > 0.0 { 1.0 } else if qd < 0.0 { -1.0 } else { 0.0 };
            FRICTION_VISCOUS[i] * qd + FRICTION_COULOMB[i] * s
        }

        #methods
    }
}

/// `impl ResidualObserver`: construction, reset, the residuals, and the step (the exact
/// discretization of both residuals, on the generated `residual_terms` and `potential_energy`).
fn methods() -> TokenStream {
    quote! {
        impl ResidualObserver {
            /// Observer with momentum gains `gains` (1/s), energy gain `energy_gain` (1/s), sample
            /// time `dt` (s), subtracting the friction model when `friction` is true. `None` when a
            /// gain or `dt` is not a positive finite number.
            pub fn new(gains: [f64; DOF], energy_gain: f64, dt: f64, friction: bool) -> Option<Self> {
                let ok = |x: f64| x.is_finite() && x > 0.0;
                if !ok(dt) || !ok(energy_gain) || !gains.iter().all(|&k| ok(k)) {
                    return None;
                }
                let mut alpha = [0.0; DOF];
                for i in 0..DOF {
                    alpha[i] = ComplexField::exp(-gains[i] * dt);
                }
                Some(ResidualObserver {
                    alpha,
                    energy_alpha: ComplexField::exp(-energy_gain * dt),
                    dt,
                    friction,
                    started: false,
                    p_prev: [0.0; DOF],
                    tau_prev: [0.0; DOF],
                    m_prev: [0.0; DOF],
                    qd_prev: [0.0; DOF],
                    e_prev: 0.0,
                    fric_prev: 0.0,
                    r: [0.0; DOF],
                    sigma: 0.0,
                })
            }

            /// Restarts the observer: the next step is `t = 0`.
            pub fn reset(&mut self) {
                self.started = false;
                self.r = [0.0; DOF];
                self.sigma = 0.0;
            }

            /// Momentum residual of the last step (estimate of `τ_ext`).
            pub fn residual(&self) -> &[f64; DOF] {
                &self.r
            }

            /// Energy residual of the last step (estimate of `q̇ᵀ τ_ext`).
            pub fn energy_residual(&self) -> f64 {
                self.sigma
            }

            /// One sample of positions, velocities and motor torques. Returns `false`, leaving the
            /// state unchanged, when an input is not finite, or when finite inputs are so large
            /// that a model value or an updated residual overflows (so an accepted step leaves the
            /// state finite).
            pub fn step(&mut self, q: &[f64; DOF], qd: &[f64; DOF], tau_m: &[f64; DOF]) -> bool {
                if !(q.iter().chain(qd.iter()).chain(tau_m.iter()).all(|v| v.is_finite())) {
                    return false;
                }
                let k = residual_terms(q, qd);
                let e = k.kinetic_energy + potential_energy(q);
                let mut tau = [0.0; DOF];
                let mut m = [0.0; DOF];
                let mut fric = 0.0;
                for i in 0..DOF {
                    tau[i] = if ACTUATED[i] { tau_m[i] } else { 0.0 };
                    let f = if self.friction { friction_torque(i, qd[i]) } else { 0.0 };
                    m[i] = k.beta[i] + f;
                    fric += qd[i] * f;
                }
                let mut r = [0.0; DOF];
                let mut sigma = 0.0;
                if self.started {
                    let dt = self.dt;
                    let mut motor = 0.0;
                    for i in 0..DOF {
                        let mean = (k.p[i] - self.p_prev[i]) / dt - self.tau_prev[i] + 0.5 * (m[i] + self.m_prev[i]);
                        r[i] = self.alpha[i] * self.r[i] + (1.0 - self.alpha[i]) * mean;
                        motor += 0.5 * (self.qd_prev[i] + qd[i]) * self.tau_prev[i];
                    }
                    let mean = (e - self.e_prev) / dt - motor + 0.5 * (fric + self.fric_prev);
                    sigma = self.energy_alpha * self.sigma + (1.0 - self.energy_alpha) * mean;
                }
                let model = k.p.iter().chain(k.beta.iter()).chain(m.iter());
                if !([e, fric, sigma].iter().chain(model).chain(r.iter()).all(|v| v.is_finite())) {
                    return false;
                }
                self.started = true;
                self.r = r;
                self.sigma = sigma;
                for i in 0..DOF {
                    self.p_prev[i] = k.p[i];
                }
                self.tau_prev = tau;
                self.m_prev = m;
                self.qd_prev = *qd;
                self.e_prev = e;
                self.fric_prev = fric;
                true
            }
        }
    }
}
