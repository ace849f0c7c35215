//! Simulation of a closed-loop robot: the reduced dynamics in the active joints
//! ([`crate::dynamics::closed_loop`]) under the same scenarios, controllers, contacts, faults and
//! sensors as an open robot.
//!
//! Plant: `M_a(q) q̈ = τ_applied + Σ J_a,cᵀ F − S_a(q, q̇) q̇ − g_a(q) − τ_f(q̇)`, with `J_a,c =
//! J_c G` the contact point's Jacobian with respect to the active joints (the virtual work of the
//! contact force on the passive joints' motion included), `τ_f` the active joints' friction;
//! classical RK4 at `substeps` per control period. The passive joints are solved at every
//! evaluation (warm-started), so the loops stay closed to round-off: no constraint drift.

use nalgebra::{DMatrix, DVector};

use super::control::ControlLaw;
use super::error::ScenarioError;
use super::plant::ns;
use super::{STATE_BOUND, Sample, Scenario, apply_faults, measure_positions};
use crate::Dynamics;
use crate::dynamics::closed_loop::{self, RuntimeClosedLoop};
use crate::model::closed_loop::ClosedLoopRobot;
use crate::rng::SplitMix64;
use crate::spatial::Real;

/// Runs `scenario` on the closed-loop robot `plant` with the controller computed on
/// `controller_model` (the robot as the controller knows it). Per-joint vectors of the scenario
/// (`q0`, gains, reference, faults) are over the active joints; contacts are on the tree's bodies.
/// `Sample::tau_ext` is the contacts' torque on the active joints, `Σ J_a,cᵀ F`.
///
/// # Errors
/// As [`simulate`](super::simulate), and [`ScenarioError::LoopClosure`] when the loops cannot
/// close during the run.
pub fn simulate_closed_loop(
    plant: &ClosedLoopRobot,
    controller_model: &ClosedLoopRobot,
    scenario: &Scenario,
) -> Result<Vec<Sample>, ScenarioError> {
    let n = plant.dof();
    let (kp, kd) = sizes(plant, controller_model, scenario)?;
    let names: Vec<String> = plant.active().iter().map(|&j| plant.tree().joints()[j].name.clone()).collect();
    super::check::values_named(&names, scenario)?;
    let mut control = ControlLaw {
        law: &scenario.controller,
        kp,
        kd,
        model: closed_loop::runtime(controller_model),
        mq: DMatrix::zeros(n, n),
        buf: DVector::zeros(n),
    };
    let mut p = Plant::new(plant, scenario.friction);
    let at = |t: Real| move |e: ScenarioError| with_time(e, t);
    p.accel(scenario, 0.0, &scenario.q0, &scenario.qd0, &vec![0.0; n]).map_err(at(0.0))?;
    let mut rng = SplitMix64::new(scenario.sensors.seed);
    let steps = (scenario.duration / scenario.control_dt).round() as usize;
    let (mut q, mut qd) = (scenario.q0.clone(), scenario.qd0.clone());
    let actuated = vec![true; n];
    let mut out = Vec::with_capacity(steps + 1);
    for k in 0..=steps {
        let t = (k as Real * scenario.control_dt * 1e9).round() / 1e9;
        diverged(&names, t, &q, &qd)?;
        let s = &scenario.sensors;
        let qm = measure_positions(&mut rng, &q, s.q_noise, s.encoder_step);
        let qdm: Vec<Real> = qd.iter().map(|v| v + s.qd_noise * rng.normal()).collect();
        finite(&names, t, &qm, "measured position q")?;
        finite(&names, t, &qdm, "measured velocity q̇")?;
        let tau = control.torque(&actuated, &qm, &qdm, &scenario.reference.at(t, n)).map_err(at(t))?;
        finite(&names, t, &tau, "commanded torque τ")?;
        let applied = apply_faults(scenario, t, &tau);
        finite(&names, t, &applied, "applied torque τ")?;
        let tau_fault: Vec<Real> = applied.iter().zip(&tau).map(|(a, c)| a - c).collect();
        let tau_ext = p.contacts(scenario, t, &q).map_err(at(t))?;
        let taum: Vec<Real> = tau.iter().map(|v| v + s.tau_noise * rng.normal()).collect();
        finite(&names, t, &taum, "measured torque τ")?;
        out.push(Sample { t, q: qm, qd: qdm, tau: taum, q_true: q.clone(), tau_ext, tau_fault, elastic: None });
        if k == steps {
            break;
        }
        let h = scenario.control_dt / scenario.substeps as Real;
        for i in 0..scenario.substeps {
            let t0 = t + i as Real * h;
            (q, qd) = p.rk4(scenario, t0, h, &q, &qd, &applied).map_err(at(t0))?;
        }
    }
    Ok(out)
}

/// The sizes of `scenario` against the closed-loop robot (active joints, tree bodies); the gains.
fn sizes<'s>(
    plant: &ClosedLoopRobot,
    model: &ClosedLoopRobot,
    scenario: &'s Scenario,
) -> Result<(&'s [Real], &'s [Real]), ScenarioError> {
    if model.tree().dof() != plant.tree().dof() {
        return Err(ScenarioError::ControllerModel { model: model.tree().dof(), plant: plant.tree().dof() });
    }
    super::check::sizes_of(plant.dof(), plant.tree().dof(), model.dof(), scenario)
}

/// A loop-closure failure (reported by the dynamics as a dimension error naming it) at time `t`.
fn with_time(e: ScenarioError, t: Real) -> ScenarioError {
    match e {
        ScenarioError::Dimension(d) if d.expected == d.got => {
            ScenarioError::LoopClosure { t: ns(t), message: d.to_string() }
        }
        other => other,
    }
}

fn finite(names: &[String], t: Real, v: &[Real], what: &str) -> Result<(), ScenarioError> {
    match v.iter().position(|x| !x.is_finite()) {
        None => Ok(()),
        Some(i) => Err(ScenarioError::NonFinite {
            t: ns(t),
            quantity: format!("{what}{} (\"{}\")", i + 1, names[i]),
            value: v[i],
            hint: "the controller's gains, the reference, a fault or the sensors' noise are too large",
        }),
    }
}

fn diverged(names: &[String], t: Real, q: &[Real], qd: &[Real]) -> Result<(), ScenarioError> {
    let n = q.len();
    match q.iter().chain(qd).position(|v| !v.is_finite() || v.abs() > STATE_BOUND) {
        None => Ok(()),
        Some(i) => {
            let (what, value) = if i < n { ("joint position q", q[i]) } else { ("joint velocity q̇", qd[i - n]) };
            Err(ScenarioError::Diverged {
                t: ns(t),
                quantity: format!("{what}{} (\"{}\")", i % n + 1, names[i % n]),
                value,
            })
        }
    }
}

/// The plant: the true robot's reduced dynamics and buffers.
struct Plant<'a> {
    robot: &'a ClosedLoopRobot,
    dynamics: RuntimeClosedLoop,
    friction: bool,
    m: DMatrix<Real>,
    c: DVector<Real>,
    g: DVector<Real>,
    jac: DMatrix<Real>,
}

impl<'a> Plant<'a> {
    fn new(robot: &'a ClosedLoopRobot, friction: bool) -> Self {
        let n = robot.dof();
        Plant {
            robot,
            dynamics: closed_loop::runtime(robot),
            friction,
            m: DMatrix::zeros(n, n),
            c: DVector::zeros(n),
            g: DVector::zeros(n),
            jac: DMatrix::zeros(6, n),
        }
    }

    /// `Σ J_a,cᵀ F` of the contacts active at `t`.
    fn contacts(&mut self, scenario: &Scenario, t: Real, q: &[Real]) -> Result<Vec<Real>, ScenarioError> {
        let mut tau = vec![0.0; q.len()];
        for c in &scenario.contacts {
            let f = c.force_at(t);
            if f == crate::spatial::Vec3::zeros() {
                continue;
            }
            self.dynamics.point_jacobian(c.body, &c.point, q, &mut self.jac)?;
            for (i, ti) in tau.iter_mut().enumerate() {
                *ti += self.jac.fixed_view::<3, 1>(0, i).dot(&f);
            }
        }
        Ok(tau)
    }

    /// `q̈` at `(q, q̇)` under `applied` at time `t`.
    fn accel(
        &mut self,
        scenario: &Scenario,
        t: Real,
        q: &[Real],
        qd: &[Real],
        applied: &[Real],
    ) -> Result<DVector<Real>, ScenarioError> {
        let ext = self.contacts(scenario, t, q)?;
        self.dynamics.mass_matrix(q, &mut self.m)?;
        self.dynamics.coriolis_vector(q, qd, &mut self.c)?;
        self.dynamics.gravity(q, &mut self.g)?;
        let mut rhs = DVector::from_fn(q.len(), |i, _| applied[i] + ext[i] - self.c[i] - self.g[i]);
        if self.friction {
            for (k, &j) in self.robot.active().iter().enumerate() {
                let d = &self.robot.tree().joints()[j].drive;
                let v = qd[k];
                rhs[k] -= d.viscous_friction * v + d.coulomb_friction * if v == 0.0 { 0.0 } else { v.signum() };
            }
        }
        let Some(chol) = self.m.clone().cholesky() else {
            return Err(ScenarioError::LoopClosure {
                t: ns(t),
                message: "the reduced inertia matrix is not positive definite (a singular configuration of the loops)"
                    .into(),
            });
        };
        Ok(chol.solve(&rhs))
    }

    /// One RK4 step of length `h` from `(q, q̇)` at `t`.
    fn rk4(
        &mut self,
        scenario: &Scenario,
        t: Real,
        h: Real,
        q: &[Real],
        qd: &[Real],
        applied: &[Real],
    ) -> Result<(Vec<Real>, Vec<Real>), ScenarioError> {
        let (q0, v0) = (DVector::from_column_slice(q), DVector::from_column_slice(qd));
        let a1 = self.accel(scenario, t, q0.as_slice(), v0.as_slice(), applied)?;
        let (q2, v2) = (&q0 + &v0 * (0.5 * h), &v0 + &a1 * (0.5 * h));
        let a2 = self.accel(scenario, t + 0.5 * h, q2.as_slice(), v2.as_slice(), applied)?;
        let (q3, v3) = (&q0 + &v2 * (0.5 * h), &v0 + &a2 * (0.5 * h));
        let a3 = self.accel(scenario, t + 0.5 * h, q3.as_slice(), v3.as_slice(), applied)?;
        let (q4, v4) = (&q0 + &v3 * h, &v0 + &a3 * h);
        let a4 = self.accel(scenario, t + h, q4.as_slice(), v4.as_slice(), applied)?;
        let q1 = &q0 + (&v0 + 2.0 * &v2 + 2.0 * &v3 + &v4) * (h / 6.0);
        let v1 = &v0 + (&a1 + 2.0 * &a2 + 2.0 * &a3 + &a4) * (h / 6.0);
        Ok((q1.as_slice().to_vec(), v1.as_slice().to_vec()))
    }
}
