//! The elastic-joint part of a generated crate (seed 000, "A more complete dynamic model"): its
//! constants (stiffness, damping, gear ratios, motor inertias, motor friction), the closed-form
//! functions of [`ElasticDerivation`] in the coordinates `(q, θ)` (`COORDS = 2·DOF`), the fused
//! elastic residual kernel, and the `resgen_runtime::dynamics::elastic::ElasticDynamics`
//! implementation of `Model`.

use proc_macro2::TokenStream;
use quote::quote;
use resgen_runtime::model::elastic::{ElasticModel, ElasticRobot};

use super::Mode;
use super::emitter::{Ctx, ident, matrix_expr, vector_expr};
use super::runtime_impl::runtime_cfg;
use crate::CodegenError;
use crate::emit::rust::{float_lit, usize_lit};
use crate::ir::{ExprId, VarId};
use crate::model::elastic::ElasticDerivation;

/// The constants of the elastic model.
pub(super) fn constants(robot: &ElasticRobot, model: ElasticModel) -> TokenStream {
    let coords = usize_lit(2 * robot.dof());
    let name = model.name();
    let array = |f: &dyn Fn(usize) -> f64| {
        let v: Vec<TokenStream> = (0..robot.dof()).map(|i| float_lit(f(i))).collect();
        quote!([#(#v),*])
    };
    let p = robot.joints();
    let (k, d, n) = (array(&|i| p[i].stiffness), array(&|i| p[i].damping), array(&|i| p[i].gear_ratio));
    let (im, mm) = (array(&|i| p[i].rotor_inertia), array(&|i| robot.motor_inertia(i)));
    let (fv, fs) = (array(&|i| p[i].motor_viscous_friction), array(&|i| p[i].motor_coulomb_friction));
    quote! {
        /// Number of coordinates `(q, θ)` of the elastic-joint model (`2·DOF`).
        pub const COORDS: usize = #coords;
        /// The elastic-joint model of the `elastic_*` functions (`complete`: motor–link coupling
        /// `N(q)`; `spong`: `N = 0`).
        pub const ELASTIC_MODEL: &str = #name;
        /// Joint stiffness `K` (N·m/rad or N/m).
        pub const STIFFNESS: [f64; DOF] = #k;
        /// Joint damping `D` (N·m·s/rad or N·s/m).
        pub const DAMPING: [f64; DOF] = #d;
        /// Gear ratios `n` (the rotor turns by `n θ`).
        pub const GEAR_RATIO: [f64; DOF] = #n;
        /// Rotor spin inertias `I_m` (rotor side, kg·m²).
        pub const ROTOR_INERTIA: [f64; DOF] = #im;
        /// Motor-side inertias `n² I_m` (the diagonal of `M_m`).
        pub const MOTOR_INERTIA: [f64; DOF] = #mm;
        /// Motor-side viscous friction (θ units).
        pub const MOTOR_VISCOUS_FRICTION: [f64; DOF] = #fv;
        /// Motor-side Coulomb friction (θ units).
        pub const MOTOR_COULOMB_FRICTION: [f64; DOF] = #fs;
    }
}

/// How a function's result expression is built from its output expressions.
type ResultExpr = Box<dyn Fn(&[TokenStream]) -> TokenStream>;

/// One generated function: name, documentation and signature, outputs, input arrays, result.
struct Function<'a> {
    name: &'static str,
    head: TokenStream,
    outputs: Vec<ExprId>,
    inputs: &'a [&'static str],
    result: ResultExpr,
}

/// The elastic functions, in emission order.
fn list(e: &ElasticDerivation) -> Vec<Function<'static>> {
    let c = 2 * e.n;
    let n = e.n;
    let matrix = move |o: &[TokenStream]| matrix_expr(c, c, o);
    let vector = |o: &[TokenStream]| vector_expr(o);
    let scalar = |o: &[TokenStream]| o[0].clone();
    let fused: Vec<ExprId> = e.momentum.iter().chain(&e.beta[..n]).copied().chain([e.kinetic_energy]).collect();
    vec![
        Function {
            name: "elastic_mass_matrix",
            head: quote! {
                /// Inertia matrix `𝓜(q) = [[M, N], [Nᵀ, M_m]]` of links and rotors over `(q, θ)` (the Hessian of
                /// the kinetic energy in the velocities).
                pub fn elastic_mass_matrix(q: &[f64; DOF]) -> SMatrix<f64, COORDS, COORDS>
            },
            outputs: e.mass_matrix.clone(),
            inputs: &["q"],
            result: Box::new(matrix),
        },
        Function {
            name: "elastic_coriolis_matrix",
            head: quote! {
                /// Christoffel matrix `𝓢(q, q̇, θ̇)` of `𝓜` (`𝓜̇ = 𝓢 + 𝓢ᵀ`).
                pub fn elastic_coriolis_matrix(q: &[f64; DOF], qd: &[f64; DOF], thetad: &[f64; DOF]) -> SMatrix<f64, COORDS, COORDS>
            },
            outputs: e.coriolis_matrix.clone(),
            inputs: &["q", "qd", "thetad"],
            result: Box::new(matrix),
        },
        Function {
            name: "elastic_coriolis_vector",
            head: quote! {
                /// `𝓢(q, q̇, θ̇) (q̇, θ̇)`: the Coriolis and centrifugal terms of links and motors.
                pub fn elastic_coriolis_vector(q: &[f64; DOF], qd: &[f64; DOF], thetad: &[f64; DOF]) -> SVector<f64, COORDS>
            },
            outputs: e.coriolis_vector.clone(),
            inputs: &["q", "qd", "thetad"],
            result: Box::new(vector),
        },
        Function {
            name: "elastic_gravity",
            head: quote! {
                /// `(g(q), 0)`: gravity of links and rotor masses, zero on the motor side.
                pub fn elastic_gravity(q: &[f64; DOF]) -> SVector<f64, COORDS>
            },
            outputs: e.gravity.clone(),
            inputs: &["q"],
            result: Box::new(vector),
        },
        Function {
            name: "joint_torque",
            head: quote! {
                /// Elastic joint torque `τ_J = K (θ − q) + D (θ̇ − q̇)`.
                pub fn joint_torque(q: &[f64; DOF], qd: &[f64; DOF], theta: &[f64; DOF], thetad: &[f64; DOF]) -> SVector<f64, DOF>
            },
            outputs: e.joint_torque.clone(),
            inputs: &["q", "qd", "theta", "thetad"],
            result: Box::new(vector),
        },
        Function {
            name: "elastic_inverse_dynamics",
            head: quote! {
                /// `(τ_C, τ) = 𝓜 ẍ + 𝓢 ẋ + (g, 0) + (−τ_J, τ_J)`: the external joint torque and the motor
                /// torque that produce the motion (motor friction not included).
                pub fn elastic_inverse_dynamics(
                    q: &[f64; DOF], qd: &[f64; DOF], qdd: &[f64; DOF], theta: &[f64; DOF], thetad: &[f64; DOF], thetadd: &[f64; DOF],
                ) -> SVector<f64, COORDS>
            },
            outputs: e.inverse_dynamics.clone(),
            inputs: &["q", "qd", "qdd", "theta", "thetad", "thetadd"],
            result: Box::new(vector),
        },
        Function {
            name: "elastic_kinetic_energy",
            head: quote! {
                /// Kinetic energy of links and rotors `T = ½ ẋᵀ 𝓜 ẋ`.
                pub fn elastic_kinetic_energy(q: &[f64; DOF], qd: &[f64; DOF], thetad: &[f64; DOF]) -> f64
            },
            outputs: vec![e.kinetic_energy],
            inputs: &["q", "qd", "thetad"],
            result: Box::new(scalar),
        },
        Function {
            name: "link_kinetic_energy",
            head: quote! {
                /// Link-side kinetic energy `T_q = ½ q̇ᵀ M q̇` (rotor masses carried by the links).
                pub fn link_kinetic_energy(q: &[f64; DOF], qd: &[f64; DOF]) -> f64
            },
            outputs: vec![e.link_kinetic_energy],
            inputs: &["q", "qd"],
            result: Box::new(scalar),
        },
        Function {
            name: "gravity_energy",
            head: quote! {
                /// Gravity potential `U_g(q)` of links and rotors.
                pub fn gravity_energy(q: &[f64; DOF]) -> f64
            },
            outputs: vec![e.gravity_energy],
            inputs: &["q"],
            result: Box::new(scalar),
        },
        Function {
            name: "elastic_energy",
            head: quote! {
                /// Spring energy `U_e = ½ (θ − q)ᵀ K (θ − q)`.
                pub fn elastic_energy(q: &[f64; DOF], theta: &[f64; DOF]) -> f64
            },
            outputs: vec![e.elastic_energy],
            inputs: &["q", "theta"],
            result: Box::new(scalar),
        },
        Function {
            name: "elastic_residual_terms",
            head: quote! {
                /// The fused elastic residual kernel: the momenta `p = ∂T/∂ẋ = (M q̇ + N θ̇, Nᵀ q̇ + M_m θ̇)`,
                /// `β_q = g − ∂T/∂q` and `T` in one pass sharing every common subexpression.
                pub fn elastic_residual_terms(q: &[f64; DOF], qd: &[f64; DOF], thetad: &[f64; DOF]) -> ElasticResidualTerms
            },
            outputs: fused,
            inputs: &["q", "qd", "thetad"],
            result: Box::new(move |o: &[TokenStream]| {
                let (p, beta, t) = (vector_expr(&o[..c]), vector_expr(&o[c..c + n]), &o[c + n]);
                quote!(ElasticResidualTerms { p: #p, beta: #beta, kinetic_energy: #t })
            }),
        },
    ]
}

/// The variables of an input array of the elastic derivation.
fn vars(e: &ElasticDerivation, name: &str) -> Vec<VarId> {
    match name {
        "q" => e.q.clone(),
        "qd" => e.qd.clone(),
        "qdd" => e.qdd.clone(),
        "theta" => e.theta.clone(),
        "thetad" => e.thetad.clone(),
        _ => e.thetadd.clone(),
    }
}

/// Writes the `ElasticResidualTerms` type and the elastic functions.
///
/// # Errors
/// [`CodegenError::Emit`] when the emitted tokens do not parse (a bug in the emitter).
pub(super) fn functions(ctx: &mut Ctx, e: &ElasticDerivation) -> Result<(), CodegenError> {
    ctx.w.items(quote! {
        /// Result of [`elastic_residual_terms`].
        #[derive(Clone, Copy, Debug, PartialEq)]
        pub struct ElasticResidualTerms {
            /// Momenta `p = (p_q, p_θ)`.
            pub p: SVector<f64, COORDS>,
            /// `β_q = g − ∂T/∂q`.
            pub beta: SVector<f64, DOF>,
            /// Kinetic energy of links and rotors.
            pub kinetic_energy: f64,
        }
    })?;
    for f in list(e) {
        let inputs: Vec<_> = f.inputs.iter().map(|a| (ident(a), vars(e, a))).collect();
        ctx.function_of(&e.graph, &inputs, f.name, f.head, &f.outputs, |o| (f.result)(o))?;
    }
    Ok(())
}

/// The per-robot elastic momentum residual: the fixed-size counterpart of the runtime's
/// `resgen_runtime::observers::elastic::momentum::ElasticMomentumObserver`, with the same equations and
/// discretization, on the generated `elastic_residual_terms` and `joint_torque`.
pub(super) fn observer_tokens() -> TokenStream {
    quote! {
        /// The measurements an [`ElasticResidualObserver`] uses (seed 000, "Robots with elastic
        /// joints": the three momentum residuals of the elastic-joint model).
        #[derive(Clone, Copy, Debug, PartialEq, Eq)]
        pub enum ElasticTorqueSource {
            /// Measured joint torques `τ_J` (joint torque sensors): `ṗ_q = τ_J − β_q + τ_C`.
            JointTorque,
            /// `τ_J = K (θ − q) + D (θ̇ − q̇)` from the motor and link positions.
            Stiffness,
            /// The motor torque `τ` and the total momentum `p_q + p_θ`:
            /// `ṗ_q + ṗ_θ = τ − f_m(θ̇) − β_q + τ_C`.
            Total,
        }

        /// Momentum residual of this elastic-joint robot, `ṙ = K_r (τ_C − r)` (seed 000, "Robots with
        /// elastic joints"; the complete model's momenta `p_q = M q̇ + N θ̇`, `p_θ = Nᵀ q̇ + M_m θ̇`),
        /// on the fused kernel [`elastic_residual_terms`]: `r = K_r (p − p₀ − ∫(u − β_q + r))` with
        /// `u` the source's torque, discretized exactly (`r_k = α r_{k−1} + (1 − α) τ̄_C`,
        /// `α = e^{−K_r T}`), the motor torque held between samples and the joint torque and motor
        /// friction averaged over the interval, as the runtime's `ElasticMomentumObserver`.
        /// Fixed-size, allocation-free, panic-free.
        #[derive(Clone, Copy, Debug, PartialEq)]
        pub struct ElasticResidualObserver {
            alpha: [f64; DOF],
            dt: f64,
            source: ElasticTorqueSource,
            started: bool,
            p_prev: [f64; DOF],
            hold_prev: [f64; DOF],
            trap_prev: [f64; DOF],
            beta_prev: [f64; DOF],
            r: [f64; DOF],
        }

        impl ElasticResidualObserver {
            /// Observer with gains `gains` (1/s) and sample time `dt` (s) on `source`. `None` when a
            /// gain or `dt` is not a positive finite number.
            pub fn new(gains: [f64; DOF], dt: f64, source: ElasticTorqueSource) -> Option<Self> {
                let ok = |x: f64| x.is_finite() && x > 0.0;
                if !ok(dt) || !gains.iter().all(|&k| ok(k)) {
                    return None;
                }
                let mut alpha = [0.0; DOF];
                for i in 0..DOF {
                    alpha[i] = ComplexField::exp(-gains[i] * dt);
                }
                Some(ElasticResidualObserver {
                    alpha,
                    dt,
                    source,
                    started: false,
                    p_prev: [0.0; DOF],
                    hold_prev: [0.0; DOF],
                    trap_prev: [0.0; DOF],
                    beta_prev: [0.0; DOF],
                    r: [0.0; DOF],
                })
            }

            /// Restarts the observer: the next step is `t = 0` (`r = 0`).
            pub fn reset(&mut self) {
                self.started = false;
                self.r = [0.0; DOF];
            }

            /// The residual of the last step (an estimate of `τ_C`).
            pub fn residual(&self) -> &[f64; DOF] {
                &self.r
            }

            /// One sample: link positions and velocities `q`, `q̇`, motor positions and velocities
            /// through the gear `θ`, `θ̇`, motor torques `τ` (used by `Total`) and measured joint
            /// torques `τ_J` (used by `JointTorque`); an input the source does not use is ignored.
            /// Returns `false`, leaving the state unchanged, when an input it uses is not finite or a
            /// model value or the updated residual overflows.
            pub fn step(
                &mut self,
                q: &[f64; DOF],
                qd: &[f64; DOF],
                theta: &[f64; DOF],
                thetad: &[f64; DOF],
                tau_m: &[f64; DOF],
                tau_j: &[f64; DOF],
            ) -> bool {
                let finite = |x: &[f64; DOF]| x.iter().all(|v| v.is_finite());
                let used = match self.source {
                    ElasticTorqueSource::JointTorque => finite(tau_j),
                    ElasticTorqueSource::Stiffness => finite(theta),
                    ElasticTorqueSource::Total => finite(tau_m),
                };
                if !(used && finite(q) && finite(qd) && finite(thetad)) {
                    return false;
                }
                let k = elastic_residual_terms(q, qd, thetad);
                let spring = match self.source {
                    ElasticTorqueSource::Stiffness => joint_torque(q, qd, theta, thetad),
                    _ => SVector::<f64, DOF>::zeros(),
                };
                let (mut p, mut hold, mut trap) = ([0.0; DOF], [0.0; DOF], [0.0; DOF]);
                for i in 0..DOF {
                    (p[i], hold[i], trap[i]) = match self.source {
                        ElasticTorqueSource::JointTorque => (k.p[i], 0.0, tau_j[i]),
                        ElasticTorqueSource::Stiffness => (k.p[i], 0.0, spring[i]),
                        ElasticTorqueSource::Total => {
                            let s = if thetad[i] > 0.0 { 1.0 } else if thetad[i] < 0.0 { -1.0 } else { 0.0 };
                            let friction = MOTOR_VISCOUS_FRICTION[i] * thetad[i] + MOTOR_COULOMB_FRICTION[i] * s;
                            (k.p[i] + k.p[DOF + i], tau_m[i], -friction)
                        }
                    };
                }
                let mut r = [0.0; DOF];
                if self.started {
                    for i in 0..DOF {
                        let input = self.hold_prev[i] + 0.5 * (self.trap_prev[i] + trap[i]);
                        let mean = (p[i] - self.p_prev[i]) / self.dt - input + 0.5 * (k.beta[i] + self.beta_prev[i]);
                        r[i] = self.alpha[i] * self.r[i] + (1.0 - self.alpha[i]) * mean;
                    }
                }
                let model = p.iter().chain(k.beta.iter()).chain(trap.iter());
                if !(model.chain(r.iter()).all(|v| v.is_finite())) {
                    return false;
                }
                self.started = true;
                self.r = r;
                self.p_prev = p;
                self.hold_prev = hold;
                self.trap_prev = trap;
                for i in 0..DOF {
                    self.beta_prev[i] = k.beta[i];
                }
                true
            }
        }
    }
}

/// The `ElasticDynamics` implementation of `Model` (with the runtime, as `Dynamics`).
pub(super) fn runtime_tokens(mode: &Mode, model: ElasticModel) -> TokenStream {
    let cfg = runtime_cfg(mode);
    let model = match model {
        ElasticModel::Complete => quote!(ElasticModel::Complete),
        ElasticModel::Spong => quote!(ElasticModel::Spong),
    };
    quote! {
        #cfg
        mod elastic_impl {
            use super::*;
            use nalgebra::DVector;
            use resgen_runtime::algorithms::DimensionError;
            use resgen_runtime::dynamics::check_vector;
            use resgen_runtime::model::elastic::ElasticModel;

            fn arr<'a>(input: &'static str, x: &'a [f64]) -> Result<&'a [f64; DOF], DimensionError> {
                x.try_into().map_err(|_| DimensionError { input, expected: DOF, got: x.len() })
            }

            impl resgen_runtime::dynamics::elastic::ElasticDynamics for Model {
                fn dof(&self) -> usize { DOF }
                fn model(&self) -> ElasticModel { #model }
                fn elastic_residual_terms(&mut self, q: &[f64], qd: &[f64], thetad: &[f64], p: &mut DVector<f64>, beta: &mut DVector<f64>) -> Result<f64, DimensionError> {
                    check_vector("p", p, COORDS)?;
                    check_vector("beta", beta, DOF)?;
                    let r = elastic_residual_terms(arr("q", q)?, arr("qd", qd)?, arr("thetad", thetad)?);
                    p.copy_from(&r.p);
                    beta.copy_from(&r.beta);
                    Ok(r.kinetic_energy)
                }
                fn joint_torque(&mut self, q: &[f64], qd: &[f64], theta: &[f64], thetad: &[f64], out: &mut DVector<f64>) -> Result<(), DimensionError> {
                    check_vector("out", out, DOF)?;
                    out.copy_from(&joint_torque(arr("q", q)?, arr("qd", qd)?, arr("theta", theta)?, arr("thetad", thetad)?));
                    Ok(())
                }
                fn joint_damping(&self) -> &[f64] { &DAMPING }
                fn link_kinetic_energy(&mut self, q: &[f64], qd: &[f64]) -> Result<f64, DimensionError> {
                    Ok(link_kinetic_energy(arr("q", q)?, arr("qd", qd)?))
                }
                fn gravity_energy(&mut self, q: &[f64]) -> Result<f64, DimensionError> {
                    Ok(gravity_energy(arr("q", q)?))
                }
                fn elastic_energy(&mut self, q: &[f64], theta: &[f64]) -> Result<f64, DimensionError> {
                    Ok(elastic_energy(arr("q", q)?, arr("theta", theta)?))
                }
            }
        }
    }
}
