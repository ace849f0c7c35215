//! Simulation of a robot under a discrete-time controller, with contacts, actuator faults, sensor
//! noise and model error: the test bench of the observers.
//!
//! Plant: forward dynamics `q̈ = M(q)⁻¹ (τ_applied + Σ J_cᵀ F − C(q, q̇) q̇ − g(q) − τ_f(q̇))`
//! (Featherstone RBDA §6.1, via CRBA and RNEA with external forces) integrated with the classical
//! fourth-order Runge–Kutta method at a fine step. Controller: sampled at the control period and
//! held (zero-order hold), as in the YuMi study (seed 001): PD + gravity compensation, or computed
//! torque `τ = M̂(q̈_d + K_p e + K_d ė) + n̂`. Model error: multiplicative factors on mass, CoM and
//! inertia per link (seed 001, "Uncertain model").

use nalgebra::{DMatrix, DVector};

use crate::algorithms::{Data, crba, fk, jacobian, rnea};
use crate::dynamics::{Dynamics, RuntimeDynamics};
use crate::model::RobotBuilder;
use crate::rng::SplitMix64;
use crate::spatial::{Force, Inertia, Real, Vec3};
use crate::{ModelError, Robot};

/// A force on a body during a time window.
#[derive(Clone, Debug, PartialEq)]
pub struct Contact {
    /// Body index (0-based; link `body + 1` in the papers' numbering).
    pub body: usize,
    /// Application point in the body frame (m).
    pub point: Vec3,
    /// Force in world coordinates (N).
    pub force: Vec3,
    /// Start time (s).
    pub start: Real,
    /// End time (s; `INFINITY` for a persistent contact).
    pub end: Real,
    /// Rise time (s): the force ramps linearly from zero to `force` over this time (0: a step, as
    /// in a hard collision; a few hundred ms: an intentional push).
    pub rise: Real,
}

impl Contact {
    /// The force at time `t` (zero outside the window).
    pub fn force_at(&self, t: Real) -> Vec3 {
        if t < self.start || t >= self.end {
            return Vec3::zeros();
        }
        let scale = if self.rise > 0.0 { ((t - self.start) / self.rise).min(1.0) } else { 1.0 };
        self.force * scale
    }
}

/// An actuator fault from `start` on.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FaultKind {
    /// The motor adds a constant torque.
    Bias(Real),
    /// The motor delivers only `factor` (0..1) of the commanded torque.
    LossOfEffectiveness(Real),
    /// The motor delivers nothing.
    TotalLoss,
}

/// An actuator fault.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fault {
    /// Joint index.
    pub joint: usize,
    /// What goes wrong.
    pub kind: FaultKind,
    /// Start time (s).
    pub start: Real,
}

/// Desired joint motion.
#[derive(Clone, Debug, PartialEq)]
pub enum Reference {
    /// Hold a configuration.
    Setpoint(Vec<Real>),
    /// `q_d,i(t) = offset_i + amplitude_i sin(ω_i t)`.
    Sinusoid {
        /// Offsets.
        offset: Vec<Real>,
        /// Amplitudes.
        amplitude: Vec<Real>,
        /// Angular frequencies (rad/s).
        omega: Vec<Real>,
    },
}

impl Reference {
    /// `(q_d, q̇_d, q̈_d)` at time `t`.
    pub fn at(&self, t: Real, n: usize) -> (Vec<Real>, Vec<Real>, Vec<Real>) {
        match self {
            Reference::Setpoint(q) => (q.clone(), vec![0.0; n], vec![0.0; n]),
            Reference::Sinusoid { offset, amplitude, omega } => {
                let mut q = vec![0.0; n];
                let mut qd = vec![0.0; n];
                let mut qdd = vec![0.0; n];
                for i in 0..n {
                    let (a, w, o) = (amplitude[i], omega[i], offset[i]);
                    q[i] = o + a * (w * t).sin();
                    qd[i] = a * w * (w * t).cos();
                    qdd[i] = -a * w * w * (w * t).sin();
                }
                (q, qd, qdd)
            }
        }
    }
}

/// Control law, evaluated at the control rate on the (possibly erroneous) controller model.
#[derive(Clone, Debug, PartialEq)]
pub enum Controller {
    /// `τ = K_p (q_d − q) + K_d (q̇_d − q̇) + ĝ(q)`.
    PdGravity {
        /// Proportional gains.
        kp: Vec<Real>,
        /// Derivative gains.
        kd: Vec<Real>,
    },
    /// `τ = M̂(q) (q̈_d + K_p (q_d − q) + K_d (q̇_d − q̇)) + Ĉ q̇ + ĝ` (feedback linearization).
    ComputedTorque {
        /// Proportional gains (1/s²).
        kp: Vec<Real>,
        /// Derivative gains (1/s).
        kd: Vec<Real>,
    },
}

/// Measurement imperfections.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sensors {
    /// Standard deviation of position noise (rad or m).
    pub q_noise: Real,
    /// Standard deviation of velocity noise.
    pub qd_noise: Real,
    /// Standard deviation of motor-torque noise (N·m).
    pub tau_noise: Real,
    /// Encoder quantization step (0: none); applied to the measured positions.
    pub encoder_step: Real,
    /// Seed of the noise generator.
    pub seed: u64,
}

impl Default for Sensors {
    fn default() -> Self {
        Sensors { q_noise: 0.0, qd_noise: 0.0, tau_noise: 0.0, encoder_step: 0.0, seed: 1 }
    }
}

/// A simulation run.
#[derive(Clone, Debug, PartialEq)]
pub struct Scenario {
    /// Duration (s).
    pub duration: Real,
    /// Control (and logging) period (s).
    pub control_dt: Real,
    /// Integration steps per control period.
    pub substeps: usize,
    /// Initial positions.
    pub q0: Vec<Real>,
    /// Initial velocities.
    pub qd0: Vec<Real>,
    /// Desired motion.
    pub reference: Reference,
    /// Control law.
    pub controller: Controller,
    /// Contacts.
    pub contacts: Vec<Contact>,
    /// Actuator faults.
    pub faults: Vec<Fault>,
    /// Sensor model.
    pub sensors: Sensors,
    /// Whether the plant has the joints' friction (`Drive` coefficients, sign function).
    pub friction: bool,
}

/// One logged sample (at the control rate).
#[derive(Clone, Debug, PartialEq)]
pub struct Sample {
    /// Time (s).
    pub t: Real,
    /// Measured positions.
    pub q: Vec<Real>,
    /// Measured velocities.
    pub qd: Vec<Real>,
    /// Measured motor torques (what the motors were commanded; faults are unknown to the log).
    pub tau: Vec<Real>,
    /// Ground truth: true positions.
    pub q_true: Vec<Real>,
    /// Ground truth: external joint torque `Σ J_cᵀ F` of the contacts active at `t` (they act on the
    /// interval from `t` to the next sample).
    pub tau_ext: Vec<Real>,
    /// Ground truth: fault torque `τ_applied − τ_commanded`.
    pub tau_fault: Vec<Real>,
}

struct Plant<'a> {
    robot: &'a Robot,
    data: Data,
    jac: DMatrix<Real>,
    fext: Vec<Force>,
    friction: bool,
}

impl Plant<'_> {
    /// External joint torque of the active contacts at time `t`, and the spatial forces.
    fn contacts(&mut self, contacts: &[Contact], q: &[Real], t: Real) -> DVector<Real> {
        let n = self.robot.dof();
        let mut tau = DVector::zeros(n);
        self.fext.iter_mut().for_each(|f| *f = Force::zero());
        if contacts.iter().all(|c| t < c.start || t >= c.end) {
            return tau;
        }
        let _ = fk::forward_kinematics(self.robot, &mut self.data, q);
        for c in contacts.iter().filter(|c| t >= c.start && t < c.end && c.body < n) {
            let p = self.data.world_x_body[c.body].transform_point(&c.point);
            let f = c.force_at(t);
            self.fext[c.body] += Force::at_point(&f, &p);
            let _ = jacobian::point_jacobian_world(self.robot, &self.data, Some(c.body), &p, &mut self.jac);
            let w = DVector::from_column_slice(&[f.x, f.y, f.z, 0.0, 0.0, 0.0]);
            tau += self.jac.transpose() * w;
        }
        tau
    }

    fn qdd(&mut self, q: &[Real], qd: &[Real], tau: &[Real], contacts: &[Contact], t: Real) -> Vec<Real> {
        let n = self.robot.dof();
        let _ = self.contacts(contacts, q, t);
        let zero = vec![0.0; n];
        let bias = rnea::rnea_with_external(self.robot, &mut self.data, q, qd, &zero, &self.fext)
            .map(|b| b.clone_owned())
            .unwrap_or_else(|_| DVector::zeros(n));
        let mut rhs = DVector::from_column_slice(tau) - bias;
        if self.friction {
            for (i, j) in self.robot.joints().iter().enumerate() {
                let s = if qd[i] > 0.0 {
                    1.0
                } else if qd[i] < 0.0 {
                    -1.0
                } else {
                    0.0
                };
                rhs[i] -= j.drive.viscous_friction * qd[i] + j.drive.coulomb_friction * s;
            }
        }
        let m = crba::mass_matrix(self.robot, &mut self.data, q)
            .map(|m| m.clone_owned())
            .unwrap_or_else(|_| DMatrix::identity(n, n));
        match m.cholesky() {
            Some(ch) => ch.solve(&rhs).iter().copied().collect(),
            None => vec![0.0; n],
        }
    }
}

/// Why a scenario cannot run.
///
/// Every message starts with `scenario:` and says what to change.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ScenarioError {
    /// The controller's model and the plant have different numbers of joints.
    ///
    /// Occurs when the controller's model was built with other `--lock`s; build both from the same
    /// description.
    #[error("scenario: the controller model has {model} joints, the plant {plant}")]
    ControllerModel {
        /// Joints of the controller's model.
        model: usize,
        /// Joints of the plant.
        plant: usize,
    },
    /// `q0` or `qd0` does not have one value per joint.
    #[error("scenario: q0 and qd0 must have {n} values")]
    InitialState {
        /// The robot's number of joints.
        n: usize,
    },
    /// The control period is not positive, the duration is negative or there are no substeps.
    #[error("scenario: control_dt must be > 0, duration ≥ 0, substeps ≥ 1")]
    Timing,
    /// A contact is on a body the robot does not have.
    #[error("scenario: contact on body {body} but the robot has {n} bodies")]
    ContactBody {
        /// The contact's body (0-based).
        body: usize,
        /// The robot's number of bodies.
        n: usize,
    },
    /// A fault is on a joint the robot does not have.
    #[error("scenario: fault on joint {joint} but the robot has {n} joints")]
    FaultJoint {
        /// The fault's joint (0-based).
        joint: usize,
        /// The robot's number of joints.
        n: usize,
    },
    /// `kp` or `kd` does not have one value per joint.
    #[error("scenario: controller gains must have {n} values")]
    Gains {
        /// The robot's number of joints.
        n: usize,
    },
    /// The state left any physical range (a position or velocity above 10⁶ or not finite).
    ///
    /// The controller is unstable at this sampling: lower the gains, shorten `control_dt` or add
    /// substeps.
    #[error(
        "scenario: the simulation diverged at t = {t} s (joint \"{joint}\"): the controller gains are too high for \
         the control period or the robot's inertia (try lower kp/kd, a shorter control_dt or more substeps)"
    )]
    Diverged {
        /// Time of the first diverged sample (s).
        t: Real,
        /// The first joint out of range.
        joint: String,
    },
}

/// Checks that `scenario` fits `plant` and `controller_model`; returns the controller's gains.
fn check<'s>(
    plant: &Robot,
    controller_model: &Robot,
    scenario: &'s Scenario,
) -> Result<(&'s [Real], &'s [Real]), ScenarioError> {
    let n = plant.dof();
    if controller_model.dof() != n {
        return Err(ScenarioError::ControllerModel { model: controller_model.dof(), plant: n });
    }
    if scenario.q0.len() != n || scenario.qd0.len() != n {
        return Err(ScenarioError::InitialState { n });
    }
    if !(scenario.control_dt > 0.0 && scenario.duration >= 0.0 && scenario.substeps > 0) {
        return Err(ScenarioError::Timing);
    }
    if let Some(c) = scenario.contacts.iter().find(|c| c.body >= n) {
        return Err(ScenarioError::ContactBody { body: c.body, n });
    }
    if let Some(f) = scenario.faults.iter().find(|f| f.joint >= n) {
        return Err(ScenarioError::FaultJoint { joint: f.joint, n });
    }
    let (kp, kd) = match &scenario.controller {
        Controller::PdGravity { kp, kd } | Controller::ComputedTorque { kp, kd } => (kp, kd),
    };
    if kp.len() != n || kd.len() != n {
        return Err(ScenarioError::Gains { n });
    }
    Ok((kp, kd))
}

/// The controller: its model of the robot and its work buffers.
struct ControlLaw<'s> {
    law: &'s Controller,
    kp: &'s [Real],
    kd: &'s [Real],
    model: RuntimeDynamics,
    mq: DMatrix<Real>,
    buf: DVector<Real>,
}

impl ControlLaw<'_> {
    /// The commanded torque at measured `(qm, q̇m)` for the desired `(q_d, q̇_d, q̈_d)` (zero on
    /// unactuated joints).
    fn torque(
        &mut self,
        plant: &Robot,
        qm: &[Real],
        qdm: &[Real],
        desired: &(Vec<Real>, Vec<Real>, Vec<Real>),
    ) -> Vec<Real> {
        let n = qm.len();
        let (qdes, qddes, qdddes) = desired;
        let (kp, kd) = (self.kp, self.kd);
        let mut tau = vec![0.0; n];
        match self.law {
            Controller::PdGravity { .. } => {
                let _ = self.model.gravity(qm, &mut self.buf);
                for i in 0..n {
                    tau[i] = kp[i] * (qdes[i] - qm[i]) + kd[i] * (qddes[i] - qdm[i]) + self.buf[i];
                }
            }
            Controller::ComputedTorque { .. } => {
                let a: Vec<Real> =
                    (0..n).map(|i| qdddes[i] + kp[i] * (qdes[i] - qm[i]) + kd[i] * (qddes[i] - qdm[i])).collect();
                let _ = self.model.mass_matrix(qm, &mut self.mq);
                let _ = self.model.inverse_dynamics(qm, qdm, &vec![0.0; n], &mut self.buf);
                let ma = &self.mq * DVector::from_column_slice(&a);
                for i in 0..n {
                    tau[i] = ma[i] + self.buf[i];
                }
            }
        }
        for (i, j) in plant.joints().iter().enumerate() {
            if !j.drive.actuated {
                tau[i] = 0.0;
            }
        }
        tau
    }
}

impl Plant<'_> {
    /// Integrates one control period from `t` with the torque `applied` held: `substeps` steps of
    /// the classical Runge–Kutta method, contacts switched at substep midpoints.
    fn integrate_period(&mut self, scenario: &Scenario, t: Real, applied: &[Real], q: &mut [Real], qd: &mut [Real]) {
        let n = q.len();
        let h = scenario.control_dt / scenario.substeps as Real;
        for sub in 0..scenario.substeps {
            let ts = t + sub as Real * h;
            // Contacts are switched at substep boundaries: evaluated at the substep's midpoint.
            let tc = ts + h / 2.0;
            let add = |x: &[Real], dx: &[Real], s: Real| x.iter().zip(dx).map(|(a, b)| a + s * b).collect::<Vec<_>>();
            let k1v = self.qdd(q, qd, applied, &scenario.contacts, tc);
            let k1q = qd.to_vec();
            let (q2, v2) = (add(q, &k1q, h / 2.0), add(qd, &k1v, h / 2.0));
            let k2v = self.qdd(&q2, &v2, applied, &scenario.contacts, tc);
            let (q3, v3) = (add(q, &v2, h / 2.0), add(qd, &k2v, h / 2.0));
            let k3v = self.qdd(&q3, &v3, applied, &scenario.contacts, tc);
            let (q4, v4) = (add(q, &v3, h), add(qd, &k3v, h));
            let k4v = self.qdd(&q4, &v4, applied, &scenario.contacts, tc);
            for i in 0..n {
                q[i] += h / 6.0 * (k1q[i] + 2.0 * v2[i] + 2.0 * v3[i] + v4[i]);
                qd[i] += h / 6.0 * (k1v[i] + 2.0 * k2v[i] + 2.0 * k3v[i] + k4v[i]);
            }
        }
    }
}

/// Runs `scenario` on `plant` (the true robot), with the controller computed on `controller_model`
/// (the robot as the controller knows it; pass a copy of `plant` for an exact model).
///
/// # Errors
/// Inconsistent vector lengths, a non-positive period, a contact/fault on a missing joint, or a
/// run that diverges.
pub fn simulate(plant: &Robot, controller_model: &Robot, scenario: &Scenario) -> Result<Vec<Sample>, ScenarioError> {
    let n = plant.dof();
    let (kp, kd) = check(plant, controller_model, scenario)?;
    let mut control = ControlLaw {
        law: &scenario.controller,
        kp,
        kd,
        model: RuntimeDynamics::new(controller_model.clone()),
        mq: DMatrix::zeros(n, n),
        buf: DVector::zeros(n),
    };
    let mut p = Plant {
        robot: plant,
        data: Data::new(plant),
        jac: DMatrix::zeros(6, n),
        fext: vec![Force::zero(); n],
        friction: scenario.friction,
    };
    let mut rng = SplitMix64::new(scenario.sensors.seed);
    let steps = (scenario.duration / scenario.control_dt).round() as usize;
    let (mut q, mut qd) = (scenario.q0.clone(), scenario.qd0.clone());
    let mut out = Vec::with_capacity(steps + 1);
    for k in 0..=steps {
        // Rounded to the nanosecond so that logged times read as written (1.501, not 1.5010000000000001).
        let t = (k as Real * scenario.control_dt * 1e9).round() / 1e9;
        // Measurement.
        let s = &scenario.sensors;
        let mut qm: Vec<Real> = q.iter().map(|v| v + s.q_noise * rng.normal()).collect();
        if s.encoder_step > 0.0 {
            qm.iter_mut().for_each(|v| *v = (*v / s.encoder_step).round() * s.encoder_step);
        }
        let qdm: Vec<Real> = qd.iter().map(|v| v + s.qd_noise * rng.normal()).collect();
        // Control (on measurements, with the controller's model).
        let tau = control.torque(plant, &qm, &qdm, &scenario.reference.at(t, n));
        // Faults act between the command and the joint.
        let mut applied = tau.clone();
        for f in scenario.faults.iter().filter(|f| t >= f.start) {
            match f.kind {
                FaultKind::Bias(b) => applied[f.joint] += b,
                FaultKind::LossOfEffectiveness(e) => applied[f.joint] *= e,
                FaultKind::TotalLoss => applied[f.joint] = 0.0,
            }
        }
        let tau_ext: Vec<Real> = p.contacts(&scenario.contacts, &q, t).iter().copied().collect();
        let taum: Vec<Real> = tau.iter().map(|v| v + s.tau_noise * rng.normal()).collect();
        out.push(Sample {
            t,
            q: qm,
            qd: qdm,
            tau: taum,
            q_true: q.clone(),
            tau_ext,
            tau_fault: applied.iter().zip(&tau).map(|(a, c)| a - c).collect(),
        });
        if let Some(i) = q.iter().chain(&qd).position(|v| !v.is_finite() || v.abs() > 1e6) {
            let joint = plant.joints().get(i % n).map_or("?", |j| j.name.as_str());
            return Err(ScenarioError::Diverged { t, joint: joint.into() });
        }
        if k == steps {
            break;
        }
        p.integrate_period(scenario, t, &applied, &mut q, &mut qd);
    }
    Ok(out)
}

/// A copy of `description` with multiplicative errors on every link's mass, CoM and rotational
/// inertia about the CoM, each factor drawn uniformly in `[1 − e, 1 + e]`, with `e` itself drawn in
/// `[lo, hi]` per link and parameter (seed 001: "(10, 15)% uncertainty").
///
/// # Errors
/// As [`RobotBuilder::build`].
pub fn with_model_error(description: &RobotBuilder, lo: Real, hi: Real, seed: u64) -> Result<Robot, ModelError> {
    let mut d = description.clone();
    let mut rng = SplitMix64::new(seed);
    for l in &mut d.links {
        let mut factor = || {
            let e = rng.uniform(lo, hi);
            if rng.unit() < 0.5 { 1.0 - e } else { 1.0 + e }
        };
        let (fm, fc, fi) = (factor(), factor(), factor());
        let i = &l.inertia;
        let (com, ic) = (i.com().unwrap_or_else(Vec3::zeros), i.i_com());
        l.inertia = Inertia::from_com(i.mass * fm, &(com * fc), &(ic * fi));
    }
    d.build()
}
