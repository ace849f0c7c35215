//! The reduced-order velocity observer (Cristofaro & De Luca, IEEE Control Systems Letters 2023;
//! seed 000) on simulated YuMi runs: convergence with an exact model, Theorem 1's gain, and the
//! seed's KUKA LWR4 study — with quantized encoders the momentum residual fed with the observer's
//! `q̂̇` isolates six link collisions (L4 ±, L5 ±, L2 ±) with no false alarm, where the backward
//! difference of the encoder positions makes the residual too noisy to detect them.

use std::f64::consts::PI;

use nalgebra::{DMatrix, DVector};
use resgen_runtime::algorithms::DimensionError;
use resgen_runtime::observers::ObserverError;
use resgen_runtime::observers::isolation::colliding_body;
use resgen_runtime::observers::momentum::{MomentumConfig, MomentumObserver};
use resgen_runtime::observers::velocity::{
    Integration, ModelBounds, NumericalDifferentiator, PositionInterpolation, VelocityEstimator, VelocityObserver,
    VelocityObserverConfig, theorem1_gain,
};
use resgen_runtime::parse::{LoadOptions, load};
use resgen_runtime::rng::SplitMix64;
use resgen_runtime::sample_models::random_state;
use resgen_runtime::sim::{Contact, Controller, Reference, Sample, Scenario, Sensors, simulate};
use resgen_runtime::spatial::{Real, Transform, Vec3};
use resgen_runtime::{Dynamics, Robot, RuntimeDynamics};

const N: usize = 7;
const DT: f64 = 1e-3;
/// A 14-bit encoder on the joint side (the LWR4 order of magnitude): 3.8e-4 rad.
const ENCODER: f64 = 2.0 * PI / 16384.0;

fn yumi() -> Robot {
    load(concat!(env!("CARGO_MANIFEST_DIR"), "/../robots/yumi_left.toml"), &LoadOptions::default()).unwrap()
}

const OFFSET: [f64; N] = [0.0, 2.5, 0.0, -1.2, 0.5, 1.0, 0.0];
const OMEGA: [f64; N] = [2.0, 2.5, 3.0, 2.2, 2.7, 3.1, 1.9];

/// All joints on sinusoids of 0.4 rad (angular frequencies `speed · OMEGA`), computed torque.
/// The plant starts on the reference (`q̇(0) = q̇_d(0)`).
fn motion(speed: f64, duration: f64, dt: f64, encoder_step: f64, contacts: Vec<Contact>) -> Scenario {
    let omega: Vec<f64> = OMEGA.iter().map(|w| w * speed).collect();
    Scenario {
        duration,
        control_dt: dt,
        substeps: (dt / 1e-4).round().max(1.0) as usize,
        q0: OFFSET.to_vec(),
        qd0: omega.iter().map(|w| 0.4 * w).collect(),
        reference: Reference::Sinusoid { offset: OFFSET.to_vec(), amplitude: vec![0.4; N], omega },
        controller: Controller::ComputedTorque { kp: vec![400.0; N], kd: vec![40.0; N] },
        contacts,
        faults: vec![],
        sensors: Sensors { encoder_step, ..Sensors::default() },
        friction: false,
    }
}

fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

/// Velocity-estimate error `‖q̂̇ − q̇‖` at every sample (the log's `qd` is exact: no velocity noise).
fn estimate_errors(robot: &Robot, log: &[Sample], cfg: VelocityObserverConfig) -> Vec<f64> {
    let mut d = RuntimeDynamics::new(robot.clone());
    let mut obs = VelocityObserver::new(cfg).unwrap();
    log.iter()
        .map(|x| {
            let e = obs.step(&mut d, &x.q, &x.tau).unwrap();
            norm(&(0..N).map(|i| e[i] - x.qd[i]).collect::<Vec<_>>())
        })
        .collect()
}

#[test]
fn estimate_converges_to_the_true_velocity_with_an_exact_model() {
    let robot = yumi();
    let logs = [
        simulate(&robot, &robot, &motion(1.0, 2.0, DT, 0.0, vec![])).unwrap(),
        simulate(&robot, &robot, &motion(1.0, 2.0, DT / 2.0, 0.0, vec![])).unwrap(),
    ];
    let e0 = norm(&logs[0][0].qd); // the observer starts from q̂̇ = 0
    let worst_after = |e: &[f64], log: &[Sample], t0: f64| {
        e.iter().zip(log).filter(|(_, x)| x.t >= t0).fold(0.0f64, |m, (v, _)| m.max(*v))
    };
    let at = |e: &[f64], log: &[Sample], t: f64| e[log.iter().position(|x| x.t >= t - 1e-12).unwrap()];

    // Moderate gain: exponential transient at the rate k₀, then second-order discretization error.
    let k0 = 30.0;
    let mut worst = [[0.0; 2]; 2];
    for (s, integration) in [Integration::ExponentialEuler, Integration::ExponentialHeun].into_iter().enumerate() {
        for (j, log) in logs.iter().enumerate() {
            let mut cfg = VelocityObserverConfig::new(N, k0, log[1].t - log[0].t);
            cfg.integration = integration;
            let e = estimate_errors(&robot, log, cfg);
            worst[s][j] = worst_after(&e, log, 1.0);
            if j == 0 && integration == Integration::ExponentialHeun {
                let (e1, e6) = (at(&e, log, 1.0 / k0), at(&e, log, 6.0 / k0));
                let rate = (e1 / e6).ln() / (5.0 / k0);
                eprintln!(
                    "k0 = {k0}: ‖ε‖ = {e0:.3} at 0, {e1:.3e} at 1/k0, {e6:.3e} at 6/k0: decay rate {rate:.1} 1/s"
                );
                assert!((0.75 * k0..1.25 * k0).contains(&rate), "decay rate {rate}");
            }
        }
        eprintln!(
            "k0 = {k0}, {integration:?}: max ‖q̂̇ − q̇‖ after 1 s = {:.3e} rad/s at 1 ms, {:.3e} at 0.5 ms (ratio {:.2})",
            worst[s][0],
            worst[s][1],
            worst[s][0] / worst[s][1]
        );
    }
    let (euler, heun) = (worst[0], worst[1]);
    assert!(euler[0] < 5e-3 && (1.8..2.2).contains(&(euler[0] / euler[1])), "Euler: {euler:?}");
    assert!(heun[0] < 1e-5 && (3.5..4.5).contains(&(heun[0] / heun[1])), "Heun: {heun:?}");

    // Theorem 1's gain (k₀ T ≈ 130: the exponential integration is what keeps it stable).
    let mut d = RuntimeDynamics::new(robot.clone());
    let bounds = ModelBounds::sample(&mut d, &robot, 2000, 7).unwrap();
    let v_max = logs[0].iter().map(|x| norm(&x.qd)).fold(0.0, f64::max);
    let eta = 0.1;
    let k_th = theorem1_gain(&bounds, v_max, eta).unwrap();
    let mut w = [0.0; 2];
    for (j, log) in logs.iter().enumerate() {
        for interpolation in [PositionInterpolation::Quadratic, PositionInterpolation::Linear] {
            let mut cfg = VelocityObserverConfig::new(N, k_th, log[1].t - log[0].t);
            cfg.interpolation = interpolation;
            let e = estimate_errors(&robot, log, cfg);
            let after = worst_after(&e, log, 0.01);
            if interpolation == PositionInterpolation::Quadratic {
                w[j] = after;
            } else if j == 0 {
                // The line through two samples lags by T/2 when k₀T ≫ 1 (the backward difference).
                eprintln!("  (linear interpolation: {after:.3e} rad/s, the T/2 lag of the backward difference)");
                assert!(after > 10.0 * w[0]);
            }
        }
    }
    eprintln!(
        "Theorem 1: v_max = {v_max:.3} rad/s, η = {eta} → k0 = {k_th:.0} 1/s (k0 T = {:.0}): max error after \
         10 ms = {:.3e} rad/s at 1 ms, {:.3e} at 0.5 ms; guaranteed region ‖ε(0)‖ < {:.2e} rad/s, here ‖ε(0)‖ = {e0:.2}",
        k_th * DT,
        w[0],
        w[1],
        bounds.attraction_radius(eta)
    );
    assert!(k_th * DT > 50.0);
    assert!(w[0] < 5e-5 && w[0] / w[1] > 3.0, "{w:?}");
}

#[test]
fn theorem1_gain_from_sampled_bounds() {
    let robot = yumi();
    let mut d = RuntimeDynamics::new(robot.clone());
    let b = ModelBounds::sample(&mut d, &robot, 2000, 11).unwrap();
    eprintln!(
        "YuMi over 2000 configurations: λ_min(M) = {:.3e}, λ_max(M) = {:.3} kg·m², c0 = {:.3} kg·m²",
        b.lambda_min, b.lambda_max, b.c0
    );
    assert_eq!(b.samples, 2000);
    assert!(0.0 < b.lambda_min && b.lambda_min < b.lambda_max && b.c0 > 0.0);
    // k₀ = (c₀ v_max + η) / λ_min.
    for (v, eta) in [(0.0, 1.0), (1.0, 0.1), (3.0, 0.01)] {
        let k = theorem1_gain(&b, v, eta).unwrap();
        assert!((k - (b.c0 * v + eta) / b.lambda_min).abs() <= 1e-12 * k);
        eprintln!("  v_max = {v} rad/s, η = {eta}: k0 ≥ {k:.0} 1/s");
    }
    // The sampled bounds hold on fresh configurations and directions: ‖S(q, x) y‖ ≤ c₀ ‖x‖ ‖y‖,
    // λ(M(q)) within [λ_min, λ_max] (up to the sampling's optimism, here none seen).
    let mut rng = SplitMix64::new(99);
    let (mut m, mut s) = (DMatrix::zeros(N, N), DMatrix::zeros(N, N));
    let (mut worst, mut lo, mut hi) = (0.0f64, f64::INFINITY, 0.0f64);
    for _ in 0..500 {
        let (q, x, _) = random_state(&robot, &mut rng);
        let y = DVector::from_vec(rng.vector(N, -1.0, 1.0));
        d.coriolis_matrix(&q, &x, &mut s).unwrap();
        worst = worst.max((&s * &y).norm() / (norm(&x) * y.norm()));
        d.mass_matrix(&q, &mut m).unwrap();
        let eig = m.clone().symmetric_eigenvalues();
        (lo, hi) = (lo.min(eig.min()), hi.max(eig.max()));
    }
    eprintln!(
        "  500 fresh samples: max ‖S(q, x) y‖ / (‖x‖ ‖y‖) = {worst:.3} (c0 = {:.3}), λ(M) in [{lo:.3e}, {hi:.3}]",
        b.c0
    );
    assert!(worst <= b.c0);
    assert!(lo >= b.lambda_min && hi <= b.lambda_max);
    assert!((b.attraction_radius(0.5) - (b.lambda_min / b.lambda_max).sqrt() * 0.5 / b.c0).abs() < 1e-15);
    // Arguments.
    assert!(theorem1_gain(&b, -1.0, 0.1).is_err());
    assert!(theorem1_gain(&b, 1.0, 0.0).is_err());
    assert!(theorem1_gain(&b, f64::NAN, 0.1).is_err());
    assert!(theorem1_gain(&ModelBounds { lambda_min: 0.0, ..b }, 1.0, 0.1).is_err());
    assert!(ModelBounds::sample(&mut d, &robot, 0, 1).is_err());
    let four = resgen_runtime::sample_models::random_tree(4, 3, Default::default()).unwrap();
    assert!(matches!(ModelBounds::sample(&mut d, &four, 10, 1), Err(ObserverError::Dimension(_))));
}

/// Momentum residual (exact discretization, gain `k_r`) with the velocity from `est`, at every
/// sample of `log`.
fn residuals<E: VelocityEstimator>(robot: &Robot, log: &[Sample], est: &mut E, k_r: f64) -> Vec<Vec<f64>> {
    let mut d = RuntimeDynamics::new(robot.clone());
    let mut m = MomentumObserver::new(MomentumConfig::new(N, k_r, DT)).unwrap();
    log.iter()
        .map(|x| {
            let v = est.step(&mut d, &x.q, &x.tau).unwrap().as_slice().to_vec();
            m.step(&mut d, &x.q, &v, &x.tau, &[]).unwrap().as_slice().to_vec()
        })
        .collect()
}

/// Velocity sources in front of the residual.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Source {
    Observer(f64),
    BackwardDifference,
    LowPass(f64),
}

impl Source {
    fn residuals(self, robot: &Robot, log: &[Sample], k_r: f64) -> Vec<Vec<f64>> {
        match self {
            Source::Observer(k0) => {
                let mut o = VelocityObserver::new(VelocityObserverConfig::new(N, k0, DT)).unwrap();
                residuals(robot, log, &mut o, k_r)
            }
            Source::BackwardDifference => {
                residuals(robot, log, &mut NumericalDifferentiator::new(N, DT, None).unwrap(), k_r)
            }
            Source::LowPass(w) => {
                residuals(robot, log, &mut NumericalDifferentiator::new(N, DT, Some(w)).unwrap(), k_r)
            }
        }
    }
}

/// The seed's sequence: links 4, 5, 2 (bodies 3, 4, 1), each pushed twice (±), 0.3 s each, every
/// 0.6 s from t = 1 s, with 10 N along the contact point's velocity direction due to the link's
/// own joint at the start of the contact (so that the link's own joint feels it).
fn collisions(robot: &Robot, free: &[Sample], force: f64) -> Vec<Contact> {
    let spec = [
        (3, Vec3::new(0.03, 0.12, 0.0), 1.0),
        (3, Vec3::new(0.03, 0.12, 0.0), -1.0),
        (4, Vec3::new(0.0, 0.03, -0.1), 1.0),
        (4, Vec3::new(0.0, 0.03, -0.1), -1.0),
        (1, Vec3::new(0.02, -0.1, 0.0), 1.0),
        (1, Vec3::new(0.02, -0.1, 0.0), -1.0),
    ];
    let mut d = RuntimeDynamics::new(robot.clone());
    let mut jac = DMatrix::zeros(6, N);
    spec.iter()
        .enumerate()
        .map(|(k, &(body, point, sign))| {
            let start = 1.0 + 0.6 * k as f64;
            let q = &free[(start / DT).round() as usize].q_true;
            d.point_jacobian(body, &point, q, &mut jac).unwrap();
            let dir = Vec3::new(jac[(0, body)], jac[(1, body)], jac[(2, body)]).normalize();
            Contact { rise: 0.0, body, point, force: dir * (sign * force), start, end: start + 0.3 }
        })
        .collect()
}

/// Per-joint thresholds from a contact-free calibration run: `1.5 max |r_i| + 0.02 N·m` after the
/// start-up transient (t > 0.5 s).
fn calibrate(free: &[Sample], r: &[Vec<f64>]) -> Vec<f64> {
    (0..N).map(|i| 1.5 * peak(free, r, i, |t| t > 0.5) + 0.02).collect()
}

fn peak(log: &[Sample], r: &[Vec<f64>], i: usize, when: impl Fn(f64) -> bool) -> f64 {
    log.iter().zip(r).filter(|(x, _)| when(x.t)).fold(0.0f64, |m, (_, r)| m.max(r[i].abs()))
}

fn rms(log: &[Sample], r: &[Vec<f64>], i: usize, when: impl Fn(f64) -> bool) -> f64 {
    let v: Vec<f64> = log.iter().zip(r).filter(|(x, _)| when(x.t)).map(|(_, r)| r[i] * r[i]).collect();
    (v.iter().sum::<f64>() / v.len() as f64).sqrt()
}

/// Outcome of one collision: detection delay (ms) and the isolated body at each alarm sample.
#[derive(Debug)]
struct Outcome {
    body: usize,
    delay_ms: Option<f64>,
    isolated: Vec<usize>,
}

impl Outcome {
    fn right(&self) -> usize {
        self.isolated.iter().filter(|&&b| b == self.body).count()
    }
    /// Detected, and isolated on the right link at ≥ 95 % of the alarm samples (the first alarm
    /// may name an ancestor: the proximal components of `Jᵀ F` can cross their thresholds first).
    fn correct(&self) -> bool {
        self.delay_ms.is_some() && self.right() as f64 >= 0.95 * self.isolated.len() as f64
    }
}

/// Quiet samples: after the start-up transient and away from the contacts (0.25 s after each
/// contact's end for the residual and the controller to settle).
fn quiet(contacts: &[Contact], t: f64) -> bool {
    t > 0.5 && contacts.iter().all(|c| t < c.start || t > c.end + 0.25)
}

struct Evaluation {
    false_alarms: usize,
    quiet_samples: usize,
    outcomes: Vec<Outcome>,
}

fn evaluate(robot: &Robot, log: &[Sample], r: &[Vec<f64>], eps: &[f64], contacts: &[Contact]) -> Evaluation {
    let exceeded = |r: &[f64]| (0..N).map(|i| r[i].abs() > eps[i]).collect::<Vec<_>>();
    let q: Vec<bool> = log.iter().map(|x| quiet(contacts, x.t)).collect();
    let false_alarms = log.iter().zip(r).zip(&q).filter(|((_, r), q)| **q && exceeded(r).contains(&true)).count();
    let outcomes = contacts
        .iter()
        .map(|c| {
            let mut o = Outcome { body: c.body, delay_ms: None, isolated: vec![] };
            for (x, r) in log.iter().zip(r).filter(|(x, _)| x.t >= c.start && x.t < c.end) {
                if let Some(b) = colliding_body(robot, &exceeded(r)) {
                    o.delay_ms.get_or_insert(((x.t - c.start) * 1e3).round());
                    o.isolated.push(b);
                }
            }
            o
        })
        .collect();
    Evaluation { false_alarms, quiet_samples: q.iter().filter(|&&q| q).count(), outcomes }
}

fn report(name: &str, eps: &[f64], e: &Evaluation) {
    eprintln!("{name}: thresholds {eps:.3?} N·m; false alarms {}/{} quiet samples", e.false_alarms, e.quiet_samples);
    for o in &e.outcomes {
        let mut set = o.isolated.clone();
        set.sort_unstable();
        set.dedup();
        eprintln!(
            "    link {} (body {}): detected after {:?} ms, first isolated body {:?}, right at {}/{} alarm samples {:?}",
            o.body + 1,
            o.body,
            o.delay_ms,
            o.isolated.first(),
            o.right(),
            o.isolated.len(),
            set
        );
    }
}

const K_R: f64 = 50.0;
const K0: f64 = 30.0;

#[test]
fn with_quantized_encoders_the_observer_isolates_collisions_where_differentiation_fails() {
    let robot = yumi();
    let free = simulate(&robot, &robot, &motion(1.0, 5.0, DT, ENCODER, vec![])).unwrap();
    let contacts = collisions(&robot, &free, 10.0);
    let log = simulate(&robot, &robot, &motion(1.0, 5.0, DT, ENCODER, contacts.clone())).unwrap();
    let own_peak: Vec<f64> = contacts
        .iter()
        .map(|c| {
            peak(&log, &log.iter().map(|x| x.tau_ext.clone()).collect::<Vec<_>>(), c.body, |t| {
                t >= c.start && t < c.end
            })
        })
        .collect();
    eprintln!(
        "encoder step {ENCODER:.3e} rad, K_o = {K_R} 1/s, k0 = {K0} 1/s; |τ_ext| at the link's own joint {own_peak:.3?} N·m"
    );

    let obs = Source::Observer(K0);
    let bd = Source::BackwardDifference;
    let (r_obs_free, r_bd_free) = (obs.residuals(&robot, &free, K_R), bd.residuals(&robot, &free, K_R));
    let (eps_obs, eps_bd) = (calibrate(&free, &r_obs_free), calibrate(&free, &r_bd_free));
    let (r_obs, r_bd) = (obs.residuals(&robot, &log, K_R), bd.residuals(&robot, &log, K_R));

    let when = |t: f64| quiet(&contacts, t);
    let rms_obs: Vec<f64> = (0..N).map(|i| rms(&log, &r_obs, i, when)).collect();
    let rms_bd: Vec<f64> = (0..N).map(|i| rms(&log, &r_bd, i, when)).collect();
    eprintln!("residual noise RMS (quiet samples), observer:            {rms_obs:.4?} N·m");
    eprintln!("residual noise RMS (quiet samples), backward difference: {rms_bd:.4?} N·m");
    for i in 0..4 {
        assert!(rms_bd[i] > 10.0 * rms_obs[i], "joint {}: {} vs {}", i + 1, rms_bd[i], rms_obs[i]);
    }

    // The observer: no false alarm, every collision detected and isolated on the right link.
    let e_obs = evaluate(&robot, &log, &r_obs, &eps_obs, &contacts);
    report("observer (thresholds calibrated on a contact-free run)", &eps_obs, &e_obs);
    assert_eq!(e_obs.false_alarms, 0);
    for o in &e_obs.outcomes {
        assert!(o.correct() && o.delay_ms.is_some_and(|d| d <= 60.0), "observer: {o:?}");
    }
    // Margins: each collision's own-joint torque is ≥ 2× the observer's threshold there …
    for (c, p) in contacts.iter().zip(&own_peak) {
        assert!(*p > 2.0 * eps_obs[c.body], "link {}: {p} vs ε = {}", c.body + 1, eps_obs[c.body]);
    }

    // Backward difference, thresholds calibrated the same way: silent but blind.
    let e = evaluate(&robot, &log, &r_bd, &eps_bd, &contacts);
    report("backward difference (same calibration)", &eps_bd, &e);
    let found = e.outcomes.iter().filter(|o| o.correct()).count();
    assert!(found <= 1, "backward difference isolated {found} collisions");
    // … but below the backward difference's (false-alarm-free) threshold.
    for (c, p) in contacts.iter().zip(&own_peak) {
        assert!(*p < eps_bd[c.body], "link {}: {p} vs ε = {}", c.body + 1, eps_bd[c.body]);
    }
    // Even the oracle thresholds (the largest |r_i| over this run's own quiet samples: the lowest
    // with no false alarm, not known in practice) miss or misplace some collisions, and catch the
    // others late and intermittently.
    let eps_oracle: Vec<f64> = (0..N).map(|i| peak(&log, &r_bd, i, when) * (1.0 + 1e-9) + 1e-9).collect();
    let oracle = evaluate(&robot, &log, &r_bd, &eps_oracle, &contacts);
    report("backward difference (oracle thresholds)", &eps_oracle, &oracle);
    assert_eq!(oracle.false_alarms, 0);
    let failed = oracle.outcomes.iter().filter(|o| !o.correct()).count();
    assert!(failed >= 2, "backward difference (oracle) failed on {failed} collisions only");
    for (o, b) in e_obs.outcomes.iter().zip(&oracle.outcomes) {
        assert!(o.right() >= 4 * b.right(), "link {}: {} vs {} right samples", o.body + 1, o.right(), b.right());
    }
    // Thresholds low enough to detect these collisions (the observer's) raise false alarms.
    let e = evaluate(&robot, &log, &r_bd, &eps_obs, &contacts);
    report("backward difference (observer's thresholds)", &eps_obs, &e);
    assert!(e.false_alarms as f64 > 0.5 * e.quiet_samples as f64);

    // For comparison (not the seed's claim): a first-order low-pass at the observer's bandwidth.
    let lp = Source::LowPass(K0);
    let eps_lp = calibrate(&free, &lp.residuals(&robot, &free, K_R));
    let e = evaluate(&robot, &log, &lp.residuals(&robot, &log, K_R), &eps_lp, &contacts);
    report(&format!("low-passed difference, ω_c = {K0} rad/s (same calibration)"), &eps_lp, &e);
}

#[test]
fn a_low_pass_on_the_difference_lags_in_fast_motion_the_observer_does_not() {
    // Twice the speed: a low-pass at the observer's bandwidth lags by 1/ω_c, and the residual sees
    // the lag error `≈ −M q⃛ / ω_c`, which grows with the cube of the frequency; the observer's
    // model term predicts the acceleration instead.
    let robot = yumi();
    let free = simulate(&robot, &robot, &motion(2.0, 5.0, DT, ENCODER, vec![])).unwrap();
    let contacts = collisions(&robot, &free, 10.0);
    let log = simulate(&robot, &robot, &motion(2.0, 5.0, DT, ENCODER, contacts.clone())).unwrap();
    let mut results = vec![];
    for src in [Source::Observer(K0), Source::LowPass(K0)] {
        let eps = calibrate(&free, &src.residuals(&robot, &free, K_R));
        let e = evaluate(&robot, &log, &src.residuals(&robot, &log, K_R), &eps, &contacts);
        report(&format!("twice the speed, {src:?}"), &eps, &e);
        results.push((eps, e));
    }
    let (obs, lp) = (&results[0], &results[1]);
    assert_eq!(obs.1.false_alarms, 0);
    assert!(obs.1.outcomes.iter().all(Outcome::correct), "{:?}", obs.1.outcomes);
    // Joint 2 carries the largest inertia: its threshold grows most with the lag.
    assert!(lp.0[1] > 3.0 * obs.0[1], "joint 2 thresholds {} vs {}", lp.0[1], obs.0[1]);
    let missed = lp.1.outcomes.iter().filter(|o| !o.correct()).count();
    assert!(missed >= 1, "the low-passed difference isolated all collisions");
}

/// Delegates to the runtime but can poison the mass matrix (NaN or not positive definite).
struct Faulty {
    inner: RuntimeDynamics,
    poison: Option<f64>,
}

impl Dynamics for Faulty {
    fn dof(&self) -> usize {
        self.inner.dof()
    }
    fn mass_matrix(&mut self, q: &[Real], m: &mut DMatrix<Real>) -> Result<(), DimensionError> {
        self.inner.mass_matrix(q, m)?;
        if let Some(v) = self.poison {
            m[(2, 2)] = v;
        }
        Ok(())
    }
    fn coriolis_matrix(&mut self, q: &[Real], qd: &[Real], s: &mut DMatrix<Real>) -> Result<(), DimensionError> {
        self.inner.coriolis_matrix(q, qd, s)
    }
    fn coriolis_vector(&mut self, q: &[Real], qd: &[Real], c: &mut DVector<Real>) -> Result<(), DimensionError> {
        self.inner.coriolis_vector(q, qd, c)
    }
    fn coriolis_transpose_qd(
        &mut self,
        q: &[Real],
        qd: &[Real],
        out: &mut DVector<Real>,
    ) -> Result<(), DimensionError> {
        self.inner.coriolis_transpose_qd(q, qd, out)
    }
    fn gravity(&mut self, q: &[Real], g: &mut DVector<Real>) -> Result<(), DimensionError> {
        self.inner.gravity(q, g)
    }
    fn beta(&mut self, q: &[Real], qd: &[Real], out: &mut DVector<Real>) -> Result<(), DimensionError> {
        self.inner.beta(q, qd, out)
    }
    fn inverse_dynamics(
        &mut self,
        q: &[Real],
        qd: &[Real],
        qdd: &[Real],
        tau: &mut DVector<Real>,
    ) -> Result<(), DimensionError> {
        self.inner.inverse_dynamics(q, qd, qdd, tau)
    }
    fn kinetic_energy(&mut self, q: &[Real], qd: &[Real]) -> Result<Real, DimensionError> {
        self.inner.kinetic_energy(q, qd)
    }
    fn potential_energy(&mut self, q: &[Real]) -> Result<Real, DimensionError> {
        self.inner.potential_energy(q)
    }
    fn residual_terms(
        &mut self,
        q: &[Real],
        qd: &[Real],
        p: &mut DVector<Real>,
        beta: &mut DVector<Real>,
    ) -> Result<Real, DimensionError> {
        self.inner.residual_terms(q, qd, p, beta)
    }
    fn body_pose(&mut self, body: usize, q: &[Real]) -> Result<Transform, DimensionError> {
        self.inner.body_pose(body, q)
    }
    fn point_jacobian(
        &mut self,
        body: usize,
        point: &Vec3,
        q: &[Real],
        jac: &mut DMatrix<Real>,
    ) -> Result<(), DimensionError> {
        self.inner.point_jacobian(body, point, q, jac)
    }
}

#[test]
fn bad_inputs_and_model_values_are_rejected_and_the_state_kept() {
    let robot = yumi();
    let mut d = Faulty { inner: RuntimeDynamics::new(robot.clone()), poison: None };
    let mut cfg = VelocityObserverConfig::new(N, 50.0, DT);
    cfg.substeps = 2;
    let mut obs = VelocityObserver::new(cfg).unwrap();
    let tau = vec![0.5; N];
    let q = |k: usize| (0..N).map(|i| 0.3 + 1e-3 * (k * (i + 1)) as f64).collect::<Vec<_>>();
    for k in 0..5 {
        obs.step(&mut d, &q(k), &tau).unwrap();
    }
    let twin = obs.clone();
    let before = obs.estimate().clone();
    let mut bad = q(5);
    bad[4] = f64::NAN;
    assert_eq!(obs.step(&mut d, &bad, &tau).unwrap_err(), ObserverError::NonFinite { input: "q", index: 4 });
    let mut bad_tau = tau.clone();
    bad_tau[6] = f64::INFINITY;
    assert_eq!(obs.step(&mut d, &q(5), &bad_tau).unwrap_err(), ObserverError::NonFinite { input: "tau_m", index: 6 });
    assert!(matches!(obs.step(&mut d, &q(5)[..6], &tau), Err(ObserverError::Dimension(_))));
    d.poison = Some(f64::NAN);
    assert!(matches!(
        obs.step(&mut d, &q(5), &tau),
        Err(ObserverError::NonFinite { input: "model M (q too large?)", .. })
    ));
    d.poison = Some(-1.0);
    assert_eq!(
        obs.step(&mut d, &q(5), &tau).unwrap_err(),
        ObserverError::NonFinite { input: "model M (not positive definite)", index: 2 }
    );
    d.poison = None;
    assert_eq!(obs.estimate(), &before);
    // The refused samples left no trace: the next step is the one of an observer that never saw them.
    let mut twin = twin;
    let a = obs.step(&mut d, &q(5), &tau).unwrap().clone();
    assert_eq!(&a, twin.step(&mut d, &q(5), &tau).unwrap());
    assert!(a.iter().all(|v| v.is_finite()));
    let mut z = vec![0.0; N];
    obs.z_into(&mut z).unwrap();
    for i in 0..N {
        assert!((z[i] - (a[i] - 50.0 * q(5)[i])).abs() < 1e-12);
    }
    // Reset: the next step is the first sample again, from the initial estimate.
    obs.reset();
    assert!(obs.step(&mut d, &q(6), &tau).unwrap().iter().all(|&v| v == 0.0));
    obs.reset_to(&[0.1; N]).unwrap();
    assert!(obs.step(&mut d, &q(7), &tau).unwrap().iter().all(|&v| v == 0.1));
    assert!(obs.reset_to(&[f64::NAN; N]).is_err());
    // Configuration.
    for (gain, dt, substeps) in [(0.0, DT, 1), (50.0, f64::NAN, 1), (50.0, DT, 0), (-1.0, DT, 1)] {
        let mut c = VelocityObserverConfig::new(N, gain, dt);
        c.substeps = substeps;
        assert!(VelocityObserver::new(c).is_err());
    }
    let mut c = VelocityObserverConfig::new(N, 50.0, DT);
    c.actuated.pop();
    assert!(matches!(VelocityObserver::new(c), Err(ObserverError::Dimension(_))));
    // The differentiator.
    let mut nd = NumericalDifferentiator::new(N, DT, Some(100.0)).unwrap();
    nd.step_positions(&q(0)).unwrap();
    let v = nd.step_positions(&q(1)).unwrap().clone();
    assert!(nd.step_positions(&bad).is_err());
    assert_eq!(nd.estimate(), &v);
    let beta = (-100.0 * DT).exp();
    assert!((v[1] - (1.0 - beta) * 2e-3 / DT).abs() < 1e-12);
    nd.reset();
    assert!(nd.step(&mut d, &q(3), &tau).unwrap().iter().all(|&v| v == 0.0));
    assert!(NumericalDifferentiator::new(N, 0.0, None).is_err());
    assert!(NumericalDifferentiator::new(N, DT, Some(-1.0)).is_err());
}

#[test]
fn steps_do_not_allocate() {
    let robot = yumi();
    let mut d = RuntimeDynamics::new(robot);
    let mut heun = VelocityObserverConfig::new(N, 80.0, DT);
    heun.substeps = 3;
    let mut euler = VelocityObserverConfig::new(N, 8e4, DT);
    euler.integration = Integration::ExponentialEuler;
    euler.interpolation = PositionInterpolation::Linear;
    let (mut a, mut b) = (VelocityObserver::new(heun).unwrap(), VelocityObserver::new(euler).unwrap());
    let mut nd = NumericalDifferentiator::new(N, DT, Some(50.0)).unwrap();
    let tau = vec![0.5; N];
    let qs: Vec<Vec<f64>> = (0..12).map(|k| (0..N).map(|i| 0.2 + 1e-3 * (k * i) as f64).collect()).collect();
    a.step(&mut d, &qs[0], &tau).unwrap();
    b.step(&mut d, &qs[0], &tau).unwrap();
    let info = allocation_counter::measure(|| {
        for q in &qs[1..] {
            a.step(&mut d, q, &tau).unwrap();
            b.step(&mut d, q, &tau).unwrap();
            nd.step(&mut d, q, &tau).unwrap();
        }
    });
    assert_eq!(info.count_total, 0);
}
