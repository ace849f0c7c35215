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
