//! Simulation of a robot with elastic joints ([`ElasticRobot`], complete or Spong model) under a
//! motor-side controller, from the same [`Scenario`] as the rigid simulator.
//!
//! Plant (seed 000, "A more complete dynamic model"; Spong's model with `N ≡ 0`): the state is
//! `(q, q̇, θ, θ̇)`, `x = (q, θ)`, and the forward dynamics solve
//!
//! `𝓜(q) ẍ = (τ_C + τ_J, τ − f_m(θ̇) − τ_J) − 𝓢(q, ẋ) ẋ − (g(q), 0)`,  `τ_J = K (θ − q) + D (θ̇ − q̇)`,
//!
//! with the Cholesky factorization of the `2n × 2n` inertia matrix ([`elastic::mass_matrix`]); the
//! bias `𝓢 ẋ + g + (−τ_J, τ_J)` is [`elastic::inverse_dynamics`] at `ẍ = 0`. `τ_C = Σ J_cᵀ F` of the
//! scenario's contacts on the links, `τ` the motor torque after the actuator faults, `f_m` the motor
//! friction of the [`ElasticJoint`](crate::model::elastic::ElasticJoint) fields
//! (`F_v θ̇ + F_s sign(θ̇)`, when the scenario has `friction`; the joints' rigid friction is not used).
//!
//! Controller (sampled at `control_dt`, zero-order hold): PD on the motor positions with gravity
//! compensation, `θ_d = q_d + K⁻¹ g(q_d)`, `τ = K_p (θ_d − θ) + K_d (q̇_d − θ̇) + g(q_d)` on the
//! controller's model — the regulator of elastic-joint robots whose equilibrium `q = q_d` is
//! globally asymptotically stable for `K_p, K_d > 0` large enough against the gravity gradient
//! (Tomei, "A simple PD controller for robots with elastic joints", IEEE TAC 36(10), 1991; De Luca
//! and Book, "Robots with flexible elements", Springer Handbook of Robotics, ch. 11). For a moving
//! reference the motor velocity is compared with `q̇_d` (the term `K⁻¹ ġ(q_d)` is left out).
//! Computed torque needs the rigid model and is an error ([`ScenarioError::ElasticComputedTorque`]).
//!
//! Initial state: `θ0 = q0 + K⁻¹ g(q0)` (the springs hold the links against gravity), `θ̇0 = q̇0`.
//! Sensors: the scenario's position noise and encoder step act on `q` and `θ`, its velocity noise on
//! `q̇` and `θ̇`, its torque noise on `τ` and on the measured joint torque `τ_J`.
//!
//! Stiff joints: the classical Runge–Kutta method (explicit, as the rigid simulator) with a step
//! `h` small enough for the fastest mode of the springs and dampers: `ρ h ≤ 0.5` ([`STEP_RATE`]),
//! `ρ = max(ω_max, δ_max)` with `ω_max²` the largest eigenvalue of `𝓜(q0)⁻¹ K_full` and `δ_max` that
//! of `𝓜(q0)⁻¹ D_full` (`K_full = [[K, −K], [−K, K]]`, `D_full` likewise with `D`, plus the motor
//! viscous friction); every eigenvalue `λ` of the linearized spring–damper system has
//! `|λ| ≤ max(ω_max, δ_max)`, and `|λ| h ≤ 0.5` is well inside RK4's stability region (±2.8 on the
//! imaginary axis). The number of substeps per control period is the scenario's, raised to
//! `⌈ρ · control_dt / 0.5⌉` when that is more ([`ElasticRun::substeps`]), within
//! [`MAX_STEPS`](super::MAX_STEPS) (else [`Problem::StiffJoints`]).
//!
//! The guarantees of the rigid simulator hold: the scenario is checked before the run (an elastic
//! sample counts as one of a robot with `2n` joints for the memory limit), and a non-finite quantity,
//! a singular `𝓜` or a diverging state (links or motors) ends the run with the time and the quantity.

use nalgebra::{DMatrix, DVector, SymmetricEigen};

use super::check;
use super::error::{InvalidValue, Problem, ScenarioError, Singularity};
use super::plant::{Plant, diverged, finite, ns, singular};
use super::{Controller, STATE_BOUND, Sample, Scenario, apply_faults, measure_positions};
use crate::algorithms::Data;
use crate::algorithms::elastic::{self, ElasticData};
use crate::model::elastic::{ElasticModel, ElasticRobot};
use crate::rng::SplitMix64;
use crate::spatial::{Force, Real};

/// The largest `ρ h` of one integration step (see the [module docs](self)).
pub const STEP_RATE: Real = 0.5;

/// The motor side of one sample of an elastic-joint run (every vector has one value per joint).
#[derive(Clone, Debug, PartialEq)]
pub struct ElasticMeasurement {
    /// Measured motor positions `θ` (through the gear, link-side units).
    pub theta: Vec<Real>,
    /// Measured motor velocities `θ̇`.
    pub thetad: Vec<Real>,
    /// Measured joint torques `τ_J` (a joint torque sensor).
    pub tau_j: Vec<Real>,
    /// Ground truth: true motor positions.
    pub theta_true: Vec<Real>,
    /// Ground truth: true joint torques `K (θ − q) + D (θ̇ − q̇)`.
    pub tau_j_true: Vec<Real>,
}

/// The result of [`simulate_elastic`].
#[derive(Clone, Debug, PartialEq)]
pub struct ElasticRun {
    /// The samples, each with its [`ElasticMeasurement`].
    pub samples: Vec<Sample>,
    /// Integration steps per control period (the scenario's, or more for stiff joints).
    pub substeps: usize,
    /// The fastest rate of the springs and dampers at `q0`, `ρ` (1/s; see the [module docs](self)).
    pub rate: Real,
}

/// Runs `scenario` on the elastic robot `plant` under `model`, with the controller computed on
/// `controller_model` (pass a copy of `plant` for an exact model); see the [module docs](self).
///
/// # Errors
/// As [`simulate`](super::simulate); [`ScenarioError::ElasticComputedTorque`] for computed torque;
/// [`Problem::StiffJoints`] when the step the stiffest joint needs makes the run longer than
/// [`MAX_STEPS`](super::MAX_STEPS).
pub fn simulate_elastic(
    plant: &ElasticRobot,
    controller_model: &ElasticRobot,
    model: ElasticModel,
    scenario: &Scenario,
) -> Result<ElasticRun, ScenarioError> {
    let (robot, n) = (plant.robot(), plant.dof());
    let (kp, kd) = check::sizes(robot, controller_model.robot(), scenario)?;
    if matches!(scenario.controller, Controller::ComputedTorque { .. }) {
        return Err(ScenarioError::ElasticComputedTorque);
    }
    check::values_with_memory(robot, scenario, check::bytes_per_sample(2 * n))?;
    let mut p = ElasticPlant::new(plant, model, scenario.friction);
    let mut control = MotorPd { robot: controller_model, data: ElasticData::new(controller_model), kp, kd };
    let (q0, qd0) = (scenario.q0.clone(), scenario.qd0.clone());
    let m0 = p.inertia(&q0, 0.0)?;
    let rate = p.rate(&m0);
    let substeps = substeps(scenario, rate)?;
    let g0 = elastic::gravity(plant, &mut p.data, &q0)?;
    let theta0: Vec<Real> = (0..n).map(|i| q0[i] + g0[i] / plant.joints()[i].stiffness).collect();
    finite(robot, 0.0, &theta0, "initial motor position θ", "a stiffness is too small for the gravity load")?;
    let mut x: Vec<Real> = q0.iter().chain(&theta0).copied().collect();
    let mut v: Vec<Real> = qd0.iter().chain(&qd0).copied().collect();
    let mut rng = SplitMix64::new(scenario.sensors.seed);
    let steps = (scenario.duration / scenario.control_dt).round() as usize;
    let mut out = Vec::with_capacity(steps + 1);
    for k in 0..=steps {
        let t = (k as Real * scenario.control_dt * 1e9).round() / 1e9;
        p.diverged(t, &x, &v)?;
        let (sample, applied) = sample(&mut control, &mut p, &mut rng, scenario, t, (&x, &v))?;
        out.push(sample);
        if k == steps {
            break;
        }
        p.integrate_period(scenario, substeps, t, &applied, &mut x, &mut v)?;
    }
    Ok(ElasticRun { samples: out, substeps, rate })
}

/// The substeps per control period for the rate `rate` (the scenario's at least).
fn substeps(s: &Scenario, rate: Real) -> Result<usize, ScenarioError> {
    let needed = (rate * s.control_dt / STEP_RATE).ceil();
    let chosen = if needed > s.substeps as Real { needed } else { s.substeps as Real };
    let steps = (s.duration / s.control_dt).round() * chosen;
    if !chosen.is_finite() || steps > super::MAX_STEPS as Real {
        let problem = Problem::StiffJoints { rate, steps };
        return Err(InvalidValue { key: "substeps".into(), value: s.substeps as Real, problem }.into());
    }
    Ok(chosen as usize)
}

/// The motor-side PD + gravity compensation on the controller's model.
struct MotorPd<'a> {
    robot: &'a ElasticRobot,
    data: ElasticData,
    kp: &'a [Real],
    kd: &'a [Real],
}

impl MotorPd<'_> {
    /// `τ = K_p (q_d + K⁻¹ g(q_d) − θ) + K_d (q̇_d − θ̇) + g(q_d)` at the measured `(θ, θ̇)`; zero on
    /// unactuated joints.
    fn torque(
        &mut self,
        theta: &[Real],
        thetad: &[Real],
        qdes: &[Real],
        qddes: &[Real],
    ) -> Result<Vec<Real>, ScenarioError> {
        let g = elastic::gravity(self.robot, &mut self.data, qdes)?;
        let joints = self.robot.robot().joints();
        Ok((0..theta.len())
            .map(|i| {
                if !joints[i].drive.actuated {
                    return 0.0;
                }
                let theta_d = qdes[i] + g[i] / self.robot.joints()[i].stiffness;
                self.kp[i] * (theta_d - theta[i]) + self.kd[i] * (qddes[i] - thetad[i]) + g[i]
            })
            .collect())
    }
}

/// The sample at time `t` of the true state `x = (q, θ)`, `v = (q̇, θ̇)`, and the motor torque
/// applied until the next sample (every value checked to be finite).
fn sample(
    control: &mut MotorPd<'_>,
    p: &mut ElasticPlant<'_>,
    rng: &mut SplitMix64,
    scenario: &Scenario,
    t: Real,
    (x, v): (&[Real], &[Real]),
) -> Result<(Sample, Vec<Real>), ScenarioError> {
    let (robot, s) = (p.robot.robot(), &scenario.sensors);
    let n = robot.dof();
    let (q, theta, qd, thetad) = (&x[..n], &x[n..], &v[..n], &v[n..]);
    let qm = measure_positions(rng, q, s.q_noise, s.encoder_step);
    let thm = measure_positions(rng, theta, s.q_noise, s.encoder_step);
    let qdm: Vec<Real> = qd.iter().map(|v| v + s.qd_noise * rng.normal()).collect();
    let thdm: Vec<Real> = thetad.iter().map(|v| v + s.qd_noise * rng.normal()).collect();
    let hint = "sensors.q_noise or encoder_step is too large";
    finite(robot, t, &qm, "measured position q", hint)?;
    finite(robot, t, &thm, "measured motor position θ", hint)?;
    finite(robot, t, &qdm, "measured velocity q̇", "sensors.qd_noise is too large")?;
    finite(robot, t, &thdm, "measured motor velocity θ̇", "sensors.qd_noise is too large")?;
    let (qdes, qddes, _) = scenario.reference.at(t, n);
    let tau = control.torque(&thm, &thdm, &qdes, &qddes)?;
    let hint = "the controller's gains, the reference or the sensors' noise are too large";
    finite(robot, t, &tau, "commanded torque τ", hint)?;
    let applied = apply_faults(scenario, t, &tau);
    let tau_fault: Vec<Real> = applied.iter().zip(&tau).map(|(a, c)| a - c).collect();
    finite(robot, t, &applied, "applied torque τ", "a fault's bias is too large")?;
    finite(robot, t, &tau_fault, "fault torque τ_fault", "a fault's bias is too large")?;
    let tau_ext: Vec<Real> = p.links.contacts(&scenario.contacts, q, t)?.iter().copied().collect();
    let mut tau_j_true = vec![0.0; n];
    p.robot.joint_torque_into(q, qd, theta, thetad, &mut tau_j_true);
    finite(robot, t, &tau_j_true, "joint torque τ_J", "a stiffness or damping is too large")?;
    let taum: Vec<Real> = tau.iter().map(|v| v + s.tau_noise * rng.normal()).collect();
    let tau_j: Vec<Real> = tau_j_true.iter().map(|v| v + s.tau_noise * rng.normal()).collect();
    finite(robot, t, &taum, "measured torque τ", "sensors.tau_noise is too large")?;
    finite(robot, t, &tau_j, "measured joint torque τ_J", "sensors.tau_noise is too large")?;
    let elastic = ElasticMeasurement { theta: thm, thetad: thdm, tau_j, theta_true: theta.to_vec(), tau_j_true };
    let sample =
        Sample { t, q: qm, qd: qdm, tau: taum, q_true: q.to_vec(), tau_ext, tau_fault, elastic: Some(elastic) };
    Ok((sample, applied))
}

/// The elastic robot, its model and the work buffers of its forward dynamics.
struct ElasticPlant<'a> {
    robot: &'a ElasticRobot,
    model: ElasticModel,
    data: ElasticData,
    /// The link robot, for the contacts' `τ_C`.
    links: Plant<'a>,
    friction: bool,
    zero: Vec<Real>,
}

impl<'a> ElasticPlant<'a> {
    fn new(robot: &'a ElasticRobot, model: ElasticModel, friction: bool) -> Self {
        let (links, n) = (robot.robot(), robot.dof());
        ElasticPlant {
            robot,
            model,
            data: ElasticData::new(robot),
            links: Plant {
                robot: links,
                data: Data::new(links),
                jac: DMatrix::zeros(6, n),
                fext: vec![Force::zero(); n],
                friction: false,
            },
            friction,
            zero: vec![0.0; n],
        }
    }

    /// Fails with [`ScenarioError::Diverged`] when a link or motor position or velocity is not
    /// finite or beyond the physical range.
    fn diverged(&self, t: Real, x: &[Real], v: &[Real]) -> Result<(), ScenarioError> {
        let (robot, n) = (self.robot.robot(), self.robot.dof());
        diverged(robot, t, &x[..n], &v[..n], STATE_BOUND)?;
        let motors =
            x[n..].iter().map(|&v| ("motor position θ", v)).chain(v[n..].iter().map(|&v| ("motor velocity θ̇", v)));
        match motors.enumerate().find(|(_, (_, v))| !v.is_finite() || v.abs() > STATE_BOUND) {
            None => Ok(()),
            Some((k, (what, value))) => {
                let name = robot.joints().get(k % n).map_or("?", |j| j.name.as_str());
                let quantity = format!("{what}{} (\"{name}\")", k % n + 1);
                Err(ScenarioError::Diverged { t: ns(t), quantity, value })
            }
        }
    }

    /// `𝓜(q)`, checked to be finite and positive definite.
    ///
    /// # Errors
    /// A non-finite entry; [`ScenarioError::SingularInertia`] naming the joint or rotor.
    fn inertia(&mut self, q: &[Real], t: Real) -> Result<DMatrix<Real>, ScenarioError> {
        let m = elastic::mass_matrix(self.robot, self.model, &mut self.data, q)?.clone_owned();
        if let Some(k) = m.iter().position(|v| !v.is_finite()) {
            let (r, c) = (k % m.nrows() + 1, k / m.nrows() + 1);
            let quantity = format!("the inertia matrix entry 𝓜[{r}][{c}]");
            let hint = "a prismatic joint's position is too large";
            return Err(ScenarioError::NonFinite { t: ns(t), quantity, value: m.as_slice()[k], hint });
        }
        if m.clone().cholesky().is_none() {
            return Err(self.singular(t, &m));
        }
        Ok(m)
    }

    /// Why `m` is singular; a rotor without inertia says so.
    fn singular(&self, t: Real, m: &DMatrix<Real>) -> ScenarioError {
        match singular(self.robot.with_rotors(), t, m) {
            ScenarioError::SingularInertia { t, joint, name, cause: Singularity::NoInertia }
                if joint > self.robot.dof() =>
            {
                ScenarioError::SingularInertia { t, joint, name, cause: Singularity::NoRotorInertia }
            }
            e => e,
        }
    }

    /// `ρ = max(ω_max, δ_max)` of the springs and dampers at the inertia `m` (positive definite).
    fn rate(&self, m: &DMatrix<Real>) -> Real {
        let n = self.robot.dof();
        let Some(ch) = m.clone().cholesky() else { return Real::INFINITY };
        let l = ch.l();
        let largest = |coef: &dyn Fn(usize) -> (Real, Real)| {
            let mut k = DMatrix::zeros(2 * n, 2 * n);
            for i in 0..n {
                let (c, motor) = coef(i);
                k[(i, i)] = c;
                k[(n + i, n + i)] = c + motor;
                k[(i, n + i)] = -c;
                k[(n + i, i)] = -c;
            }
            // L⁻¹ K L⁻ᵀ: symmetric, with the eigenvalues of 𝓜⁻¹ K.
            let Some(x) = l.solve_lower_triangular(&k) else { return Real::INFINITY };
            let Some(a) = l.solve_lower_triangular(&x.transpose()) else { return Real::INFINITY };
            let a = (&a + a.transpose()) * 0.5;
            SymmetricEigen::new(a).eigenvalues.iter().copied().fold(0.0, Real::max)
        };
        let joints = self.robot.joints();
        let omega2 = largest(&|i| (joints[i].stiffness, 0.0));
        let friction = self.friction;
        let delta = largest(&|i| (joints[i].damping, if friction { joints[i].motor_viscous_friction } else { 0.0 }));
        omega2.sqrt().max(delta)
    }

    /// `ẍ` at `x = (q, θ)`, `v = (q̇, θ̇)` under the motor torque `tau` and the contacts active at `t`.
    ///
    /// # Errors
    /// A non-finite quantity or a singular `𝓜`; reported as [`ScenarioError::Diverged`] when the
    /// state (a Runge–Kutta stage) has left the physical range.
    fn xdd(
        &mut self,
        x: &[Real],
        v: &[Real],
        tau: &[Real],
        scenario: &Scenario,
        t: Real,
    ) -> Result<Vec<Real>, ScenarioError> {
        self.accelerations(x, v, tau, scenario, t).map_err(|e| self.diverged(t, x, v).err().unwrap_or(e))
    }

    fn accelerations(
        &mut self,
        x: &[Real],
        v: &[Real],
        tau: &[Real],
        scenario: &Scenario,
        t: Real,
    ) -> Result<Vec<Real>, ScenarioError> {
        let (robot, n) = (self.robot.robot(), self.robot.dof());
        let (q, theta, qd, thetad) = (&x[..n], &x[n..], &v[..n], &v[n..]);
        let tau_c = self.links.contacts(&scenario.contacts, q, t)?;
        let m = self.inertia(q, t)?;
        let z = &self.zero;
        let bias = elastic::inverse_dynamics(self.robot, self.model, &mut self.data, q, qd, z, theta, thetad, z)?;
        let hint = "the state or the contact forces are too large";
        finite(robot, t, &bias.as_slice()[..n], "link bias torque (Coriolis, gravity, springs) of joint ", hint)?;
        finite(robot, t, &bias.as_slice()[n..], "motor bias torque (Coriolis, springs) of joint ", hint)?;
        let mut rhs = DVector::zeros(2 * n);
        for i in 0..n {
            rhs[i] = tau_c[i] - bias[i];
            rhs[n + i] = tau[i] - bias[n + i];
            if self.friction {
                let p = &self.robot.joints()[i];
                let s = if thetad[i] > 0.0 {
                    1.0
                } else if thetad[i] < 0.0 {
                    -1.0
                } else {
                    0.0
                };
                rhs[n + i] -= p.motor_viscous_friction * thetad[i] + p.motor_coulomb_friction * s;
            }
        }
        let hint = "the motor friction coefficients or the velocities are too large";
        finite(robot, t, &rhs.as_slice()[n..], "motor torque after friction of joint ", hint)?;
        let Some(ch) = m.clone().cholesky() else { return Err(self.singular(t, &m)) };
        let a: Vec<Real> = ch.solve(&rhs).iter().copied().collect();
        let hint = "𝓜(q) is nearly singular or the torques are too large";
        finite(robot, t, &a[..n], "joint acceleration q̈", hint)?;
        finite(robot, t, &a[n..], "motor acceleration θ̈", hint)?;
        Ok(a)
    }

    /// Integrates one control period from `t` with `applied` held: `substeps` steps of the classical
    /// Runge–Kutta method, contacts switched at substep midpoints (as the rigid plant).
    fn integrate_period(
        &mut self,
        scenario: &Scenario,
        substeps: usize,
        t: Real,
        applied: &[Real],
        x: &mut [Real],
        v: &mut [Real],
    ) -> Result<(), ScenarioError> {
        let h = scenario.control_dt / substeps as Real;
        let add = |a: &[Real], d: &[Real], s: Real| a.iter().zip(d).map(|(a, b)| a + s * b).collect::<Vec<_>>();
        for sub in 0..substeps {
            let tc = t + sub as Real * h + h / 2.0;
            let k1v = self.xdd(x, v, applied, scenario, tc)?;
            let (x2, v2) = (add(x, v, h / 2.0), add(v, &k1v, h / 2.0));
            let k2v = self.xdd(&x2, &v2, applied, scenario, tc)?;
            let (x3, v3) = (add(x, &v2, h / 2.0), add(v, &k2v, h / 2.0));
            let k3v = self.xdd(&x3, &v3, applied, scenario, tc)?;
            let (x4, v4) = (add(x, &v3, h), add(v, &k3v, h));
            let k4v = self.xdd(&x4, &v4, applied, scenario, tc)?;
            for i in 0..x.len() {
                x[i] += h / 6.0 * (v[i] + 2.0 * v2[i] + 2.0 * v3[i] + v4[i]);
                v[i] += h / 6.0 * (k1v[i] + 2.0 * k2v[i] + 2.0 * k3v[i] + k4v[i]);
            }
        }
        Ok(())
    }
}
