//! The generalized-momentum residual.
//!
//! Source: De Luca & Mattone, "Actuator failure detection and isolation using generalized momenta",
//! ICRA 2003; De Luca, Albu-Schäffer, Haddadin, Hirzinger, IROS 2006; Haddadin, De Luca,
//! Albu-Schäffer, T-RO 2017, §IV-B; seed `001` ("Residual dynamics 1–5") and seed `003` eq. (6)–(7):
//!
//! `r(t) = K_o ( p(t) − p(0) − ∫₀ᵗ (τ_m − β(q, q̇) − τ_f + r) ds )`, `p = M(q) q̇`, `β = g − Sᵀq̇`,
//!
//! whose dynamics are `ṙ = K_o (τ_ext − r)`: each component is a first-order low-pass filter
//! `K_o,i / (s + K_o,i)` of the external joint torque, decoupled and needing neither `M⁻¹` nor `q̈`.
//!
//! Discretizations at sample time `T` (step `k`; input `τ = τ_m + τ_known`, model term
//! `m = β + τ_f`). The motor torque logged at sample `k` is taken to act until sample `k + 1`
//! (a controller output held by a zero-order hold, as in seed 001 and in [`crate::sim`]); with
//! [`MomentumConfig::torque_hold`] off it is instead interpolated linearly between samples.
//! * [`Discretization::Euler`] (as in the YuMi study, seed 001): `I_k = I_{k−1} + T (τ_{k−1} −
//!   m_{k−1} + r_{k−1})`, `r_k = K (p_k − p_0 − I_k)`; with `K T = 1` the residual is dead-beat
//!   (it equals a constant `τ_ext` one sample after it appears).
//! * [`Discretization::Exact`]: the filter `ṙ = K(τ̄_ext − r)` solved exactly over the step for the
//!   mean external torque `τ̄_ext = (p_k − p_{k−1})/T − τ̄ + (m_k + m_{k−1})/2` (trapezoidal rule for
//!   the model term): `r_k = α r_{k−1} + (1 − α) τ̄_ext`, `α = e^{−K T}`; its step response is the
//!   sampled `1 − e^{−K t}`.
//!
//! Underactuated robots: joints whose `Drive::actuated` is false get `τ_m = 0` (input matrix).
//! A known external torque (e.g. a wrist F/T sensor's `Jᵀ F`, seed 002's `κ_ext` term, computed by
//! [`wrench_torque`], or the links' constant external wrenches, [`link_wrench_torque`]) is an input
//! like the motor torque (`τ = τ_m + τ_known`), so the residual only sees unexpected contacts.

use nalgebra::DVector;

use super::{Friction, ObserverError, check_friction, check_result};
use crate::Robot;
use crate::dynamics::{Dynamics, check_finite, check_len};
use crate::spatial::Real;

/// How the residual's integral is discretized (see the [module docs](self)).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Discretization {
    /// Forward Euler, as in seed 001.
    Euler,
    /// Exact first-order filter with trapezoidal integration of the model terms.
    Exact,
}

/// Configuration of a [`MomentumObserver`].
#[derive(Clone, Debug, PartialEq)]
pub struct MomentumConfig {
    /// Per-joint gains `K_o,i` (1/s), length `n`.
    pub gains: Vec<Real>,
    /// Sample time `T` (s).
    pub dt: Real,
    /// Discretization.
    pub discretization: Discretization,
    /// Friction model per joint (subtracted from the motor torque), length `n`.
    pub friction: Vec<Friction>,
    /// Whether each joint has a motor (input matrix `B = diag(actuated)`), length `n`.
    pub actuated: Vec<bool>,
    /// Whether the torque of sample `k` is held until sample `k + 1` (zero-order hold, the
    /// default) rather than interpolated between samples.
    pub torque_hold: bool,
}

impl MomentumConfig {
    /// `n` joints, the same gain everywhere, exact discretization, no friction, all actuated.
    pub fn new(n: usize, gain: Real, dt: Real) -> Self {
        MomentumConfig {
            gains: vec![gain; n],
            dt,
            discretization: Discretization::Exact,
            friction: vec![Friction::NONE; n],
            actuated: vec![true; n],
            torque_hold: true,
        }
    }

    /// As [`new`](Self::new), with the robot's friction coefficients (`smoothing` for the Coulomb
    /// term, 0 for the sign function) and actuation flags.
    pub fn from_robot(robot: &Robot, gain: Real, dt: Real, smoothing: Real) -> Self {
        let mut c = Self::new(robot.dof(), gain, dt);
        (c.friction, c.actuated) = Friction::of_robot(robot, smoothing);
        c
    }
}

/// The momentum observer's state and buffers (see the [module docs](self)).
///
/// # Example
///
/// A random three-joint tree held still by its motors (`q̇ = 0`, `τ_m = g(q)`) is a sample the
/// model explains: the residual stays at zero. An external torque that takes over part of the
/// load shows up in `r` after a few time constants `1/K_o`.
///
/// ```
/// use nalgebra::DVector;
/// use resgen_runtime::observers::momentum::{MomentumConfig, MomentumObserver};
/// use resgen_runtime::sample_models::{TreeOptions, random_tree};
/// use resgen_runtime::{Dynamics, RuntimeDynamics};
///
/// let mut dynamics = RuntimeDynamics::new(random_tree(3, 1, TreeOptions::default())?);
/// let mut observer = MomentumObserver::new(MomentumConfig::new(3, 50.0, 1e-3))?; // K_o = 50/s, 1 kHz
/// let (q, qd) = ([0.3, -0.5, 1.0], [0.0; 3]);
/// let mut g = DVector::zeros(3);
/// dynamics.gravity(&q, &mut g)?;
/// for _ in 0..100 {
///     observer.step(&mut dynamics, &q, &qd, g.as_slice(), &[])?;
/// }
/// assert!(observer.residual().norm() < 1e-9);
///
/// // A push τ_ext: the motors now hold g(q) − τ_ext. After 0.2 s (10 time constants) r ≈ τ_ext.
/// let tau_ext = [0.0, 2.0, -1.0];
/// let tau_m: Vec<f64> = (0..3).map(|i| g[i] - tau_ext[i]).collect();
/// for _ in 0..200 {
///     observer.step(&mut dynamics, &q, &qd, &tau_m, &[])?;
/// }
/// let r = observer.residual();
/// assert!((0..3).all(|i| (r[i] - tau_ext[i]).abs() < 1e-3), "r = {r}");
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Clone, Debug)]
pub struct MomentumObserver {
    cfg: MomentumConfig,
    alpha: Vec<Real>,
    started: bool,
    p0: DVector<Real>,
    p_prev: DVector<Real>,
    tau_prev: DVector<Real>,
    m_prev: DVector<Real>,
    integral: DVector<Real>,
    r: DVector<Real>,
    kinetic_energy: Real,
    // Scratch (no state): p, β, input τ, model term m, T and the updated integral and residual of
    // the step being taken, committed once all are finite.
    p: DVector<Real>,
    beta: DVector<Real>,
    tau: DVector<Real>,
    m: DVector<Real>,
    t_next: Real,
    integral_next: DVector<Real>,
    r_next: DVector<Real>,
}

impl MomentumObserver {
    /// An observer for `n = cfg.gains.len()` joints.
    ///
    /// # Errors
    /// When the configuration's vectors differ in length, a gain or the sample time is not a
    /// positive finite number, or a friction coefficient is negative or not finite.
    pub fn new(cfg: MomentumConfig) -> Result<Self, ObserverError> {
        let n = cfg.gains.len();
        check_len("friction", cfg.friction.len(), n)?;
        check_len("actuated", cfg.actuated.len(), n)?;
        check_friction(&cfg.friction)?;
        for (i, &k) in cfg.gains.iter().enumerate() {
            if !(k.is_finite() && k > 0.0) {
                return Err(ObserverError::NonFinite { input: "gains (must be > 0)", index: i });
            }
        }
        if !(cfg.dt.is_finite() && cfg.dt > 0.0) {
            return Err(ObserverError::NonFinite { input: "dt (must be > 0)", index: 0 });
        }
        let alpha = cfg.gains.iter().map(|k| (-k * cfg.dt).exp()).collect();
        let z = DVector::zeros(n);
        Ok(MomentumObserver {
            cfg,
            alpha,
            started: false,
            p0: z.clone(),
            p_prev: z.clone(),
            tau_prev: z.clone(),
            m_prev: z.clone(),
            integral: z.clone(),
            r: z.clone(),
            p: z.clone(),
            beta: z.clone(),
            tau: z.clone(),
            m: z.clone(),
            t_next: 0.0,
            integral_next: z.clone(),
            r_next: z,
            kinetic_energy: 0.0,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &MomentumConfig {
        &self.cfg
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.cfg.gains.len()
    }

    /// Restarts the observer: the next step is taken as `t = 0` (`r = 0`).
    pub fn reset(&mut self) {
        self.started = false;
        self.r.fill(0.0);
        self.integral.fill(0.0);
    }

    /// The residual of the last step (an estimate of `τ_ext`, length `n`).
    pub fn residual(&self) -> &DVector<Real> {
        &self.r
    }

    /// Generalized momentum `p = M q̇` of the last step.
    pub fn momentum(&self) -> &DVector<Real> {
        &self.p_prev
    }

    /// Kinetic energy of the last step (for an energy observer sharing the same kernel call).
    pub fn kinetic_energy(&self) -> Real {
        self.kinetic_energy
    }

    /// One sample: joint positions `q`, velocities `qd`, motor torques `tau_m` and an optional known
    /// external joint torque `tau_known` (empty slice: none), each of length `n`. Returns `r`.
    ///
    /// # Errors
    /// A length mismatch, a non-finite input, or finite inputs so large that a model value or the
    /// updated residual overflows; the state is then unchanged.
    pub fn step<D: Dynamics + ?Sized>(
        &mut self,
        dynamics: &mut D,
        q: &[Real],
        qd: &[Real],
        tau_m: &[Real],
        tau_known: &[Real],
    ) -> Result<&DVector<Real>, ObserverError> {
        if let Err(e) = self.propose(dynamics, q, qd, tau_m, tau_known) {
            self.scrub();
            return Err(e);
        }
        self.commit();
        Ok(&self.r)
    }

    /// Clears the scratch buffers after a refused step, so that no overflowed value stays behind.
    fn scrub(&mut self) {
        for v in [&mut self.p, &mut self.beta, &mut self.tau, &mut self.m, &mut self.integral_next, &mut self.r_next] {
            v.fill(0.0);
        }
        self.t_next = 0.0;
    }

    /// The checks and the update of [`step`](Self::step) into the scratch buffers, leaving the
    /// state as it is; [`commit`](Self::commit) makes it the state.
    fn propose<D: Dynamics + ?Sized>(
        &mut self,
        dynamics: &mut D,
        q: &[Real],
        qd: &[Real],
        tau_m: &[Real],
        tau_known: &[Real],
    ) -> Result<(), ObserverError> {
        let n = self.dof();
        check_len("q", q.len(), n)?;
        check_len("qd", qd.len(), n)?;
        check_len("tau_m", tau_m.len(), n)?;
        if !tau_known.is_empty() {
            check_len("tau_known", tau_known.len(), n)?;
        }
        check_finite("q", q)?;
        check_finite("qd", qd)?;
        check_finite("tau_m", tau_m)?;
        check_finite("tau_known", tau_known)?;
        let t = dynamics.residual_terms(q, qd, &mut self.p, &mut self.beta)?;
        check_finite("model p (q, qd too large?)", self.p.as_slice())?;
        check_finite("model beta (q, qd too large?)", self.beta.as_slice())?;
        check_result("model kinetic energy (q, qd too large?)", &[t])?;
        for i in 0..n {
            let tm = if self.cfg.actuated[i] { tau_m[i] } else { 0.0 };
            self.tau[i] = tm + tau_known.get(i).copied().unwrap_or(0.0);
            self.m[i] = self.beta[i] + self.cfg.friction[i].torque(qd[i]);
        }
        check_result("input torque tau_m + tau_known (too large)", self.tau.as_slice())?;
        check_result("model term beta + friction (too large)", self.m.as_slice())?;
        self.t_next = t;
        if !self.started {
            return Ok(());
        }
        let dt = self.cfg.dt;
        for i in 0..n {
            let k = self.cfg.gains[i];
            match self.cfg.discretization {
                Discretization::Euler => {
                    self.integral_next[i] = self.integral[i] + dt * (self.tau_prev[i] - self.m_prev[i] + self.r[i]);
                    self.r_next[i] = k * (self.p[i] - self.p0[i] - self.integral_next[i]);
                }
                Discretization::Exact => {
                    let tau =
                        if self.cfg.torque_hold { self.tau_prev[i] } else { 0.5 * (self.tau_prev[i] + self.tau[i]) };
                    let mean = (self.p[i] - self.p_prev[i]) / dt - tau + 0.5 * (self.m[i] + self.m_prev[i]);
                    let a = self.alpha[i];
                    self.r_next[i] = a * self.r[i] + (1.0 - a) * mean;
                }
            }
        }
        check_result("residual integral (inputs too large for the sample time)", self.integral_next.as_slice())?;
        check_result("residual r (inputs too large for the sample time)", self.r_next.as_slice())?;
        Ok(())
    }

    /// Makes the update of the last successful [`propose`](Self::propose) the state.
    fn commit(&mut self) {
        self.kinetic_energy = self.t_next;
        if self.started {
            if self.cfg.discretization == Discretization::Euler {
                self.integral.copy_from(&self.integral_next);
            }
            self.r.copy_from(&self.r_next);
        } else {
            self.started = true;
            self.p0.copy_from(&self.p);
            self.integral.fill(0.0);
            self.r.fill(0.0);
        }
        self.p_prev.copy_from(&self.p);
        self.tau_prev.copy_from(&self.tau);
        self.m_prev.copy_from(&self.m);
    }
}

/// Two momentum residuals side by side, a low- and a high-bandwidth one, to tell a hard collision
/// (fast transient: the high-bandwidth residual rises well before the low-bandwidth one) from an
/// intentional, slowly building contact (both follow alike). Seed 000, last slide; Haddadin et al.
/// T-RO 2017, §VI ("collision/contact classification by frequency content").
#[derive(Clone, Debug)]
pub struct DualBandwidth {
    /// The low-bandwidth observer.
    pub low: MomentumObserver,
    /// The high-bandwidth observer.
    pub high: MomentumObserver,
}

impl DualBandwidth {
    /// Observers with gains `k_low < k_high` on every joint.
    ///
    /// # Errors
    /// As [`MomentumObserver::new`].
    pub fn new(base: &MomentumConfig, k_low: Real, k_high: Real) -> Result<Self, ObserverError> {
        let mut lo = base.clone();
        lo.gains.fill(k_low);
        let mut hi = base.clone();
        hi.gains.fill(k_high);
        Ok(DualBandwidth { low: MomentumObserver::new(lo)?, high: MomentumObserver::new(hi)? })
    }

    /// Steps both observers, or neither.
    ///
    /// # Errors
    /// As [`MomentumObserver::step`]; both states are then unchanged.
    pub fn step<D: Dynamics + ?Sized>(
        &mut self,
        dynamics: &mut D,
        q: &[Real],
        qd: &[Real],
        tau_m: &[Real],
        tau_known: &[Real],
    ) -> Result<(), ObserverError> {
        let proposed = self.low.propose(dynamics, q, qd, tau_m, tau_known);
        if let Err(e) = proposed.and_then(|()| self.high.propose(dynamics, q, qd, tau_m, tau_known)) {
            self.low.scrub();
            self.high.scrub();
            return Err(e);
        }
        self.low.commit();
        self.high.commit();
        Ok(())
    }

    /// `‖r_high − r_low‖ / max(‖r_high‖, floor)`: near 0 for a slow (intentional) contact, large
    /// during the transient of a hard collision; 0 when both residuals are zero. Computed scaled by
    /// the largest component, so that huge residuals do not overflow the norms; allocation-free.
    pub fn transient_ratio(&self, floor: Real) -> Real {
        let (hi, lo) = (self.high.residual(), self.low.residual());
        let s = hi.iter().chain(lo.iter()).fold(0.0, |m: Real, v| m.max(v.abs()));
        if s == 0.0 {
            return 0.0;
        }
        let d = hi.iter().zip(lo.iter()).map(|(a, b)| (a / s - b / s).powi(2)).sum::<Real>().sqrt();
        let h = hi.iter().map(|a| (a / s).powi(2)).sum::<Real>().sqrt();
        d / h.max(floor / s)
    }
}

/// Joint torque `τ = J_pᵀ [f; m]` of a known wrench acting on body `body` at the point `point`
/// (body coordinates), force `f` and moment `m` in world axes — e.g. what a wrist force/torque
/// sensor measures. Passed as `tau_known` to [`MomentumObserver::step`] it removes the sensed
/// interaction from the residual, seed 002's `α = κ_f τ̂_f − κ_ext Jᵀ F_ext` with `κ_ext = 1`.
/// `jac` is a `6 × n` work buffer, `out` has length `n`.
///
/// # Errors
/// Wrong buffer sizes, a body index out of range, non-finite inputs, or a torque that overflows
/// (`out` then holds no meaningful value).
#[allow(clippy::too_many_arguments)]
pub fn wrench_torque<D: Dynamics + ?Sized>(
    dynamics: &mut D,
    body: usize,
    point: &crate::spatial::Vec3,
    q: &[Real],
    force: &crate::spatial::Vec3,
    moment: &crate::spatial::Vec3,
    jac: &mut nalgebra::DMatrix<Real>,
    out: &mut [Real],
) -> Result<(), ObserverError> {
    let n = dynamics.dof();
    check_len("out", out.len(), n)?;
    check_len("q", q.len(), n)?;
    check_finite("point", point.as_slice())?;
    check_finite("q", q)?;
    check_finite("force", force.as_slice())?;
    check_finite("moment", moment.as_slice())?;
    dynamics.point_jacobian(body, point, q, jac)?;
    check_finite("model Jacobian (point too far?)", jac.as_slice())?;
    let w = [force.x, force.y, force.z, moment.x, moment.y, moment.z];
    for (j, o) in out.iter_mut().enumerate() {
        *o = (0..6).map(|r| jac[(r, j)] * w[r]).sum();
    }
    check_result("joint torque (wrench too large)", out)
}

/// The known external joint torque `τ_known = −τ_e(q)` of the links' constant external wrenches
/// (a `.par` file's `FX … CZ`, [`Body::external_wrench`](crate::model::Body)), into `out` (length
/// `n`), for joint positions `q` (length `n`): the wrenches are exerted by the links on their
/// environment, so the environment's torque on the joints is `−τ_e` with `τ_e = Σ_j J_jᵀ w_j`
/// ([`crate::algorithms::external_wrench`], openSYMORO's convention). Passed as `tau_known` to
/// [`MomentumObserver::step`] (or added to the wrist sensor's [`wrench_torque`]) it removes the
/// wrenches from the residual, as the wrist force/torque compensation does for the sensed
/// interaction. `data` holds the work buffers of `robot`; allocation-free.
///
/// # Errors
/// Wrong lengths, non-finite positions, or a torque that overflows (`out` then holds no meaningful
/// value).
pub fn link_wrench_torque(
    robot: &Robot,
    data: &mut crate::algorithms::Data,
    q: &[Real],
    out: &mut [Real],
) -> Result<(), ObserverError> {
    check_len("out", out.len(), robot.dof())?;
    check_finite("q", q)?;
    let tau_e = crate::algorithms::external_wrench::external_wrench_torque(robot, data, q)?;
    for (o, t) in out.iter_mut().zip(tau_e.iter()) {
        *o = -t;
    }
    check_result("joint torque of the links' external wrenches (q too large?)", out)
}
