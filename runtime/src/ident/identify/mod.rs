//! The identification pipeline from logged joint data to identified base parameters and friction:
//! the engine behind `resgen identify`.
//!
//! Sources: Mronga et al., "Atlas hydraulic arms", IROS 2016, §II-D (`shared/seeds/002_*.txt`):
//! the two-step method (friction from constant-velocity runs, eq. (15), then the base parameters by
//! weighted least squares on the friction-corrected torques, eqs. (16)–(18)) and the one-step
//! variant (friction and base parameters together, eq. (14)); Gautier, "Numerical calculation of
//! the base inertial parameters of robots", J. Robotic Systems 8(4), 1991 (the base parameters,
//! [`super::base`]); Gautier, "Dynamic identification of robots with power model", ICRA 1997, and
//! Khalil & Dombre, *Modeling, Identification and Control of Robots*, 2002, §12.5 (the filtering
//! and decimation of the data before the stack).
//!
//! # The steps
//!
//! 1. **Base parameters** of the robot's rigid-body inertial parameters ([`ParameterSet::Inertial`],
//!    [`base_parameters`] with [`IdentifyOptions::base`]): the structure (kinematics) comes from
//!    the robot, the values are what is identified. Rotor inertias (`IA`) are taken from the robot
//!    file as known (their torque `IA q̈` is subtracted from the logged torques, and the identified
//!    model keeps them); friction is identified (eq. (15)).
//! 2. **Velocities and accelerations.** A record's `q̇` is used as logged, else it is the local
//!    least-squares slope of `q` ([`local_slope`]: the first-degree Savitzky–Golay derivative over
//!    a centred window of [`IdentifyOptions::derivative_window`] seconds, which is also the
//!    low-pass filter: a window of `2h + 1` samples averages the noise of as many values); `q̈` is
//!    used as logged (the optional `qdd` columns of a log), else it is the same local slope of
//!    `q̇`. A derivative computed near the ends of the record has a clipped window, so the first and
//!    last `h` samples (`2h` when both derivatives are computed) are left out of the stack. So are
//!    the samples whose window reaches a velocity reversal of any joint (a change of sign of its
//!    `q̇`): the Coulomb torque, and the acceleration with it, jump there, and the local slope
//!    would smooth the jump over the window, biasing the friction estimates (Khalil & Dombre
//!    2002, §12.5, leave the low-velocity samples out for the same reason).
//!    The torques and positions are not filtered: the window is short against the motion (its
//!    relative error on a sine of angular frequency `ω` is about `(ω h Δt)² / 10`, 4·10⁻⁴ for 1 Hz
//!    and the default 20 ms window) and long against the sample time. The window trades this
//!    smoothing error (which fast transients, e.g. a controller settling, make larger) against
//!    the noise of the derivative (a local slope over `m = 2h + 1` samples multiplies white noise
//!    of standard deviation `σ` by `√(12 / (m (m² − 1))) / Δt`: 36 σ for 1 kHz and 20 ms).
//!    **Torque timing** ([`IdentifyOptions::torque_timing`]): a torque *sampled* at `t_k` (a
//!    sensor's) is matched with the state at `t_k`. A torque *held* from `t_k` to `t_{k+1}` (a
//!    controller's output, `resgen simulate`'s logs) acts at every instant of the hold, and is
//!    matched with the state in its middle, `t_k + Δt/2`: the means of samples `k` and `k + 1`'s
//!    `q`, `q̇`, `q̈` (their local slopes are centred there too). Matching a held torque with the
//!    state at `t_k` would bias the estimate by half a sample (a configuration-dependent
//!    `(Δt/2) ∂g/∂q q̇`, which looks like viscous friction). The torques themselves are never
//!    averaged, so both timings see the same torque noise. By default both are identified and the
//!    one whose residuals are smaller (the product of the per-joint mean squares) is kept, as
//!    `resgen detect` chooses its torque timing.
//! 3. **Decimation** ([`IdentifyOptions::decimate`]): every `k`-th of the remaining samples is
//!    stacked (`k = 1`: all, the seed's choice). Samples closer than the derivative window share
//!    their velocity noise, so their residuals are correlated and the standard deviations
//!    optimistic; decimating by `h` makes them nearly independent at the cost of averaging less
//!    torque noise.
//! 4. **Stack** `F = [Y_b(q_k, q̇_k, q̈_k)]` (`N n × b`, sample-major, [`regressor`] restricted to
//!    the independent columns, so `Y_b π_b` is the rigid-body torque) and `b = [τ_k]`.
//! 5. **Friction and base parameters.**
//!    * Two steps ([`Method::TwoStep`]): friction per joint from the friction record ([`identify_friction`]),
//!      its rigid-body torque removed with the robot's own (prior) model `Y_b π_b,0`, then the
//!      base parameters by [`identify_two_step`]. The friction record's rigid-body torque is then
//!      recomputed with the identified `π̂_b` and both steps repeated, until no friction
//!      parameter moves by more than 10⁻³ of its standard deviation (or 10⁻¹⁰ of its value), at
//!      most [`IdentifyOptions::friction_passes`] times: the seed removes the rigid-body torque
//!      with a prior model; alternating removes the prior model's error from the friction.
//!    * One step ([`Method::OneStep`]): [`identify_one_step`].
//! 6. **Fit** on the identification record (the estimator's) and on a validation record (the
//!    same processing, [`estimate::fit`](super::estimate::fit) of the whole model
//!    `Y_b π̂_b + FV q̇ + FS sgn q̇`).
//!
//! # Example
//!
//! A two-joint arm moved along known sines, its torques computed exactly; the base parameters and
//! the friction come back:
//!
//! ```
//! use resgen_runtime::algorithms::{Data, rnea};
//! use resgen_runtime::ident::identify::{IdentifyOptions, JointRecord, identify};
//! use resgen_runtime::ident::{BaseOptions, ParameterSet, base_parameters, standard_parameters};
//! use resgen_runtime::sample_models::{TreeOptions, random_tree};
//!
//! let robot = random_tree(2, 4, TreeOptions { chain: 1.0, ..TreeOptions::default() }).unwrap();
//! let (fv, fs) = ([0.3, 0.1], [0.5, 0.2]);
//! let mut data = Data::new(&robot);
//! let (mut t, mut q, mut qd, mut qdd, mut tau) = (vec![], vec![], vec![], vec![], vec![]);
//! for k in 0..3000 {
//!     let s = k as f64 * 1e-3;
//!     let (w1, w2) = (2.1, 3.7);
//!     let qk = vec![0.8 * (w1 * s).sin() + 0.3 * (2.9 * s).cos(), 1.1 * (w2 * s).sin()];
//!     let qdk = vec![0.8 * w1 * (w1 * s).cos() - 0.87 * (2.9 * s).sin(), 1.1 * w2 * (w2 * s).cos()];
//!     let qddk = vec![-0.8 * w1 * w1 * (w1 * s).sin() - 2.523 * (2.9 * s).cos(), -1.1 * w2 * w2 * (w2 * s).sin()];
//!     let mut tk = rnea::rnea(&robot, &mut data, &qk, &qdk, &qddk).unwrap().as_slice().to_vec();
//!     for i in 0..2 {
//!         tk[i] += fv[i] * qdk[i] + fs[i] * qdk[i].signum();
//!     }
//!     t.push(s);
//!     q.push(qk);
//!     qd.push(qdk);
//!     qdd.push(qddk);
//!     tau.push(tk);
//! }
//! let record = JointRecord { t: &t, q: &q, qd: Some(&qd), qdd: Some(&qdd), tau: &tau };
//! let result = identify(&robot, &record, None, None, &IdentifyOptions::default())?;
//! let base = base_parameters(&robot, ParameterSet::Inertial, &BaseOptions::default())?;
//! let truth = base.base_values(standard_parameters(&robot).as_slice())?;
//! assert!((result.base_values() - &truth).amax() < 1e-8 * truth.amax());
//! assert!((result.friction()[1].coulomb - 0.2).abs() < 1e-8);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! [`ParameterSet::Inertial`]: crate::ident::base::ParameterSet::Inertial
//! [`base_parameters`]: crate::ident::base::base_parameters
//! [`local_slope`]: crate::ident::friction::local_slope
//! [`regressor`]: crate::ident::regressor::regressor
//! [`Method::TwoStep`]: crate::ident::estimate::Method::TwoStep
//! [`identify_friction`]: crate::ident::friction::identify_friction
//! [`identify_two_step`]: crate::ident::estimate::identify_two_step
//! [`Method::OneStep`]: crate::ident::estimate::Method::OneStep
//! [`identify_one_step`]: crate::ident::estimate::identify_one_step

mod error;
mod pipeline;
mod prepare;
mod record;
#[cfg(test)]
mod tests;
mod types;

pub use error::{IdentifyError, RecordProblem};
pub use pipeline::identify;
pub use prepare::stack;
pub use record::half_width;
pub use types::{Identified, IdentifyOptions, JointRecord, Processing, RecordRole, Stack, TorqueTiming};
