//! The identification pipeline ([`resgen_runtime::ident::identify`]) on logs of robots whose true
//! parameters differ from the nominal ones: exact recovery of the base parameters and the
//! friction from noise-free logs (one-step, and two-step with constant-velocity runs), the
//! coverage of the reported standard deviations with torque noise, a log that does not excite the
//! parameters, differentiated velocities and accelerations, and the model file (`MODEL.json`):
//! round trip, applying it to its robot and refusing other robots.

use nalgebra::DVector;
use resgen_runtime::algorithms::external_wrench::external_wrench_torque;
use resgen_runtime::algorithms::{Data, rnea};
use resgen_runtime::ident::estimate::Method;
use resgen_runtime::ident::identify::{
    IdentifyError, IdentifyOptions, JointRecord, RecordRole, TorqueTiming, identify,
};
use resgen_runtime::ident::{BaseOptions, ParameterSet, base_parameters, standard_parameters};
use resgen_runtime::io::identified_model::{
    ModelFile, ModelFileError, ModelWarning, RobotMismatch, Sources, base_torque,
};
use resgen_runtime::model::Drive;
use resgen_runtime::parse::{LoadOptions, load};
use resgen_runtime::rng::SplitMix64;
use resgen_runtime::sample_models::{TreeOptions, random_tree};
use resgen_runtime::spatial::{Force, Inertia, Real, Vec3};
use resgen_runtime::{Dynamics, Robot, RuntimeDynamics};

fn robot(file: &str, locks: &[(&str, f64)]) -> Robot {
    let options = LoadOptions { locks: locks.iter().map(|(n, v)| (n.to_string(), *v)).collect(), params: vec![] };
    load(format!("{}/../robots/{file}", env!("CARGO_MANIFEST_DIR")), &options).unwrap()
}

fn panda() -> Robot {
    robot("panda.urdf", &[("panda_finger_joint1", 0.0), ("panda_finger_joint2", 0.0)])
}

/// `nominal` with every body's mass, centre of mass and rotational inertia about the CoM scaled
/// by seeded factors in `[1 − e, 1 + e]` (a physically consistent "true" robot) and friction.
fn perturbed(nominal: &Robot, e: Real, seed: u64, fv: &[Real], fs: &[Real]) -> Robot {
    let mut rng = SplitMix64::new(seed);
    let inertias: Vec<Inertia> = nominal
        .bodies()
        .iter()
        .map(|b| {
            let i = &b.inertia;
            let com = i.com().unwrap_or_default();
            let (fm, fc, fi) =
                (rng.uniform(1.0 - e, 1.0 + e), rng.uniform(1.0 - e, 1.0 + e), rng.uniform(1.0 - e, 1.0 + e));
            Inertia::from_com(i.mass * fm, &(com * fc), &(i.i_com() * fi))
        })
        .collect();
    let drives: Vec<Drive> = nominal
        .joints()
        .iter()
        .enumerate()
        .map(|(i, j)| Drive { viscous_friction: fv[i], coulomb_friction: fs[i], ..j.drive })
        .collect();
    nominal.with_dynamic_parameters(&inertias, &drives).unwrap()
}

/// A joint log held in rows.
#[derive(Clone, Default)]
struct Rows {
    t: Vec<Real>,
    q: Vec<Vec<Real>>,
    qd: Vec<Vec<Real>>,
    qdd: Vec<Vec<Real>>,
    tau: Vec<Vec<Real>>,
}

impl Rows {
    fn record(&self, with_qd: bool, with_qdd: bool) -> JointRecord<'_> {
        JointRecord {
            t: &self.t,
            q: &self.q,
            qd: with_qd.then_some(self.qd.as_slice()),
            qdd: with_qdd.then_some(self.qdd.as_slice()),
            tau: &self.tau,
        }
    }

    /// Appends a state with `τ = RNEA(true robot) + FV q̇ + FS sgn q̇ (+ noise)`.
    fn push(&mut self, truth: &Robot, data: &mut Data, t: Real, q: Vec<Real>, qd: Vec<Real>, qdd: Vec<Real>) {
        let mut tau = rnea::rnea(truth, data, &q, &qd, &qdd).unwrap().as_slice().to_vec();
        for (i, j) in truth.joints().iter().enumerate() {
            let s = if qd[i] > 0.0 {
                1.0
            } else if qd[i] < 0.0 {
                -1.0
            } else {
                0.0
            };
            tau[i] += j.drive.viscous_friction * qd[i] + j.drive.coulomb_friction * s;
        }
        self.t.push(t);
        self.q.push(q);
        self.qd.push(qd);
        self.qdd.push(qdd);
        self.tau.push(tau);
    }

    fn add_noise(&mut self, sigma: &[Real], rng: &mut SplitMix64) {
        for row in &mut self.tau {
            for (v, s) in row.iter_mut().zip(sigma) {
                *v += s * rng.normal();
            }
        }
    }
}

/// The mid-range and half-range of every joint's limits (±π for unlimited joints).
fn ranges(robot: &Robot) -> Vec<(Real, Real)> {
    robot
        .joints()
        .iter()
        .map(|j| match j.limits {
            Some(l) if l.lower.is_finite() && l.upper.is_finite() => {
                (0.5 * (l.lower + l.upper), 0.5 * (l.upper - l.lower))
            }
            _ => (0.0, std::f64::consts::PI),
        })
        .collect()
}

/// A multi-sine excitation: per joint three sines of distinct frequencies (0.1–0.7 Hz), total
/// amplitude `fraction` of the half-range around mid-range; exact `q, q̇, q̈`.
fn multisine(truth: &Robot, duration: Real, dt: Real, fraction: Real, seed: u64) -> Rows {
    let n = truth.dof();
    let mut rng = SplitMix64::new(seed);
    let r = ranges(truth);
    let waves: Vec<Vec<(Real, Real, Real)>> = (0..n)
        .map(|i| {
            (0..3)
                .map(|k| {
                    let f = 0.1 + 0.2 * k as Real + 0.06 * i as Real + rng.uniform(0.0, 0.03);
                    (fraction * r[i].1 / 3.0, 2.0 * std::f64::consts::PI * f, rng.uniform(0.0, std::f64::consts::TAU))
                })
                .collect()
        })
        .collect();
    let mut rows = Rows::default();
    let mut data = Data::new(truth);
    let steps = (duration / dt).round() as usize;
    for s in 0..=steps {
        let t = s as Real * dt;
        let (mut q, mut qd, mut qdd) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        for i in 0..n {
            q[i] = r[i].0;
            for &(a, w, p) in &waves[i] {
                q[i] += a * (w * t + p).sin();
                qd[i] += a * w * (w * t + p).cos();
                qdd[i] -= a * w * w * (w * t + p).sin();
            }
        }
        rows.push(truth, &mut data, t, q, qd, qdd);
    }
    rows
}

/// Constant-velocity runs, one joint after the other (the others held at mid-range): from rest,
/// for each speed `v`, ramp at `accel` to `+v`, hold `hold` s, ramp to `−v`, hold, ramp to rest;
/// exact piecewise-constant accelerations.
fn constant_velocity_runs(truth: &Robot, speeds: &[Real], hold: Real, accel: Real, dt: Real) -> Rows {
    let n = truth.dof();
    let r = ranges(truth);
    let mut rows = Rows::default();
    let mut data = Data::new(truth);
    let mut t = 0.0;
    for j in 0..n {
        // Segments (duration, acceleration) of joint j's motion.
        let mut segments = vec![(0.2, 0.0)];
        for &v in speeds {
            segments.extend([
                (v / accel, accel),
                (hold, 0.0),
                (2.0 * v / accel, -accel),
                (hold, 0.0),
                (v / accel, accel),
            ]);
        }
        segments.push((0.2, 0.0));
        // Start below mid-range so that the excursion (+v hold, then back) stays centred.
        let excursion = speeds.iter().map(|v| v * hold + v * v / accel).fold(0.0, Real::max);
        let (mut pos, mut vel): (Real, Real) = (r[j].0 - 0.5 * excursion, 0.0);
        for (duration, a) in segments {
            let steps = (duration / dt).round() as usize;
            for _ in 0..steps {
                let (mut q, mut qd, mut qdd) = (r.iter().map(|x| x.0).collect::<Vec<_>>(), vec![0.0; n], vec![0.0; n]);
                q[j] = pos;
                qd[j] = if vel.abs() < 1e-12 { 0.0 } else { vel };
                qdd[j] = a;
                rows.push(truth, &mut data, t, q, qd, qdd);
                pos += vel * dt + 0.5 * a * dt * dt;
                vel += a * dt;
                t += dt;
            }
        }
    }
    rows
}

fn true_base(nominal: &Robot, truth: &Robot) -> DVector<Real> {
    let base = base_parameters(nominal, ParameterSet::Inertial, &BaseOptions::default()).unwrap();
    base.base_values(standard_parameters(truth).as_slice()).unwrap()
}

/// `max_i |x_i − y_i| / max_i |y_i|`.
fn relative_error(x: &DVector<Real>, y: &DVector<Real>) -> Real {
    (x - y).amax() / y.amax()
}

/// The largest `|x_i − y_i| / |y_i|` over the parameters with `|y_i| ≥ 10⁻⁶ max |y|` (the others
/// are zero up to rounding in the true set, e.g. a product of inertia of a symmetric body).
fn worst_relative(x: &DVector<Real>, y: &DVector<Real>) -> Real {
    let floor = 1e-6 * y.amax();
    x.iter().zip(y.iter()).filter(|(_, b)| b.abs() >= floor).map(|(a, b)| (a - b).abs() / b.abs()).fold(0.0, Real::max)
}

/// The options for logs whose torques are those of the sample instants (computed from the exact
/// state), without the automatic choice of the timing (which identifies twice).
fn sampled() -> IdentifyOptions {
    IdentifyOptions { torque_timing: Some(TorqueTiming::Sampled), ..IdentifyOptions::default() }
}

const PANDA_FV: [Real; 7] = [0.8, 0.7, 0.6, 0.5, 0.3, 0.2, 0.1];
const PANDA_FS: [Real; 7] = [1.5, 1.2, 1.0, 0.8, 0.5, 0.4, 0.3];

#[test]
fn noise_free_logs_recover_the_base_parameters_and_the_friction() {
    let nominal = panda();
    let truth = perturbed(&nominal, 0.2, 7, &PANDA_FV, &PANDA_FS);
    let want = true_base(&nominal, &truth);
    let excite = multisine(&truth, 10.0, 2e-3, 0.6, 3);

    // One step: friction and base parameters together.
    let one = identify(&nominal, &excite.record(true, true), None, None, &IdentifyOptions::default()).unwrap();
    // The torques are those of the sample instants: the automatic choice finds it.
    assert_eq!((one.torque_timing, one.timing_chosen), (TorqueTiming::Sampled, true));
    let error = relative_error(&one.base_values(), &want);
    println!("one-step: {} base parameters, max error {error:.2e} of max |π_b|", want.len());
    assert!(error < 1e-6, "one-step recovery error {error:e}");
    let worst = worst_relative(&one.base_values(), &want);
    println!("one-step: worst relative error of a parameter {worst:.2e}");
    assert!(worst < 1e-6, "one-step: a parameter's relative error is {worst:e}");
    for (j, f) in one.friction().iter().enumerate() {
        assert!((f.viscous - PANDA_FV[j]).abs() < 1e-6 * PANDA_FV[j], "FV{} = {}", j + 1, f.viscous);
        assert!((f.coulomb - PANDA_FS[j]).abs() < 1e-6 * PANDA_FS[j], "FS{} = {}", j + 1, f.coulomb);
    }
    assert!(one.identification.estimate.fit.rms.iter().all(|&r| r < 1e-8), "{:?}", one.identification.estimate.fit);

    // Two steps: friction from constant-velocity runs (the nominal model's rigid-body torque
    // removed first, then the identified one's), then the base parameters.
    let runs = constant_velocity_runs(&truth, &[0.2, 0.5, 0.9], 0.8, 3.0, 4e-3);
    let options = IdentifyOptions { method: Method::TwoStep, ..sampled() };
    let two = identify(&nominal, &excite.record(true, true), Some(&runs.record(true, true)), None, &options).unwrap();
    let error = relative_error(&two.base_values(), &want);
    println!("two-step: {} passes, max error {error:.2e} of max |π_b|", two.passes);
    assert!(error < 1e-6, "two-step recovery error {error:e} after {} passes", two.passes);
    assert!(worst_relative(&two.base_values(), &want) < 1e-6);
    assert!(two.passes >= 2, "the first pass uses the nominal model's rigid-body torque");
    let fits = two.friction_fits.as_ref().expect("two-step keeps the friction fits");
    for (j, f) in two.friction().iter().enumerate() {
        assert!((f.viscous - PANDA_FV[j]).abs() < 1e-6 * PANDA_FV[j], "FV{} = {}", j + 1, f.viscous);
        assert!((f.coulomb - PANDA_FS[j]).abs() < 1e-6 * PANDA_FS[j], "FS{} = {}", j + 1, f.coulomb);
        assert_eq!(fits[j].intervals.len(), 6, "joint {}: ± three speeds", j + 1);
    }
    // A single pass (the seed's: the nominal model's rigid-body torque) leaves a friction error.
    let single = IdentifyOptions { friction_passes: 1, ..options };
    let first = identify(&nominal, &excite.record(true, true), Some(&runs.record(true, true)), None, &single).unwrap();
    let worst = first.friction().iter().zip(&PANDA_FS).map(|(f, fs)| (f.coulomb - fs).abs() / fs).fold(0.0, Real::max);
    println!("two-step, one pass: worst relative FS error {worst:.2e}");
    assert!(worst > 1e-4, "the nominal model's error shows in one pass ({worst:e})");

    // Validation on another trajectory: the identified model predicts its torques.
    let valid = multisine(&truth, 4.0, 2e-3, 0.5, 11);
    let v = identify(&nominal, &excite.record(true, true), None, Some(&valid.record(true, true)), &sampled()).unwrap();
    let (fit, processing) = v.validation.as_ref().unwrap();
    assert_eq!(processing.used, valid.t.len());
    assert!(fit.rms.iter().all(|&r| r < 1e-8), "{fit:?}");
}

#[test]
fn differentiated_velocities_and_accelerations_come_close() {
    let nominal = robot("ur5.urdf", &[]);
    let fv = [0.5, 0.5, 0.4, 0.2, 0.2, 0.1];
    let fs = [1.0, 1.0, 0.8, 0.4, 0.3, 0.2];
    let truth = perturbed(&nominal, 0.2, 5, &fv, &fs);
    let want = true_base(&nominal, &truth);
    let excite = multisine(&truth, 20.0, 1e-3, 0.6, 8);
    let exact = identify(&nominal, &excite.record(true, true), None, None, &sampled()).unwrap();
    let from_qd = identify(&nominal, &excite.record(true, false), None, None, &sampled()).unwrap();
    let from_q = identify(&nominal, &excite.record(false, false), None, None, &sampled()).unwrap();
    let h = from_q.processing.half_width;
    assert_eq!((from_q.processing.trimmed, from_qd.processing.trimmed, exact.processing.trimmed), (2 * h, h, 0));
    // Samples whose window reaches a velocity reversal are left out too (the Coulomb torque jumps).
    assert!(from_q.processing.reversals > 0 && exact.processing.reversals == 0);
    assert_eq!(from_q.processing.used + from_q.processing.reversals, excite.t.len() - 4 * h);
    let e = [&exact, &from_qd, &from_q].map(|x| relative_error(&x.base_values(), &want));
    println!("UR5 recovery, exact / q̈ differentiated / q̇ and q̈ differentiated: {:.2e} {:.2e} {:.2e}", e[0], e[1], e[2]);
    assert!(e[0] < 1e-6);
    // The window's smoothing error (about (ω h Δt)² / 10 on each sine) is what remains.
    assert!(e[1] < 2e-3 && e[2] < 2e-3, "{e:?}");
    // Decimation keeps every k-th sample and still recovers exact data.
    let options = IdentifyOptions { decimate: 7, ..sampled() };
    let decimated = identify(&nominal, &excite.record(true, true), None, None, &options).unwrap();
    assert_eq!(decimated.processing.used, excite.t.len().div_ceil(7));
    assert!(relative_error(&decimated.base_values(), &want) < 1e-6);
}

/// A simulated log (`resgen simulate`'s: the controller's torque held over each control period):
/// matching the held torque with the state at the sample instant biases the friction by half a
/// sample (`(Δt/2) ∂g/∂q q̇` looks like viscous friction); matching it with the middle of the hold
/// does not, and the automatic choice finds the held timing.
#[test]
fn held_torques_of_a_simulated_log_are_matched_with_the_middle_of_the_hold() {
    use resgen_runtime::sim::{Controller, Reference, Scenario, Sensors, simulate};
    let nominal = robot("ur5.urdf", &[]);
    let fv = [0.4, 0.4, 0.3, 0.2, 0.1, 0.1];
    let fs = [0.8, 0.8, 0.6, 0.3, 0.2, 0.1];
    let truth = perturbed(&nominal, 0.2, 6, &fv, &fs);
    let offset = vec![0.0, -1.2, 1.2, -1.5, -1.5, 0.0];
    let scenario = Scenario {
        duration: 12.0,
        control_dt: 1e-3,
        substeps: 5,
        q0: offset.clone(),
        qd0: vec![0.0; 6],
        reference: Reference::Sinusoid {
            offset,
            amplitude: vec![1.2, 0.6, 0.9, 1.0, 1.0, 1.2],
            omega: vec![0.9, 1.3, 1.7, 2.3, 2.9, 3.7],
        },
        controller: Controller::ComputedTorque { kp: vec![400.0; 6], kd: vec![40.0; 6] },
        contacts: vec![],
        faults: vec![],
        sensors: Sensors::default(),
        friction: true,
    };
    let samples = simulate(&truth, &truth, &scenario).unwrap();
    let rows = Rows {
        t: samples.iter().map(|s| s.t).collect(),
        q: samples.iter().map(|s| s.q.clone()).collect(),
        qd: samples.iter().map(|s| s.qd.clone()).collect(),
        tau: samples.iter().map(|s| s.tau.clone()).collect(),
        ..Rows::default()
    };
    let record = rows.record(true, false);
    let auto = identify(&nominal, &record, None, None, &IdentifyOptions::default()).unwrap();
    assert_eq!((auto.torque_timing, auto.timing_chosen), (TorqueTiming::Held, true));
    let at_samples = identify(&nominal, &record, None, None, &sampled()).unwrap();
    let error = |r: &resgen_runtime::ident::identify::Identified| {
        r.friction().iter().zip(&fv).map(|(f, v)| (f.viscous - v).abs()).fold(0.0, Real::max)
    };
    let (held, sampled_error) = (error(&auto), error(&at_samples));
    let want = true_base(&nominal, &truth);
    let e = [relative_error(&auto.base_values(), &want), relative_error(&at_samples.base_values(), &want)];
    println!(
        "simulated UR5: worst FV error {held:.2e} (held) vs {sampled_error:.2e} (sampled); base parameters \
         {:.2e} vs {:.2e} of max |π_b|",
        e[0], e[1]
    );
    assert!(held < 0.3 * sampled_error, "held {held:e}, sampled {sampled_error:e}");
    assert!(held < 0.02 * fv[0], "held {held:e}");
    assert!(auto.processing.reversals > 0, "samples near velocity reversals are left out");
    assert!(e[0] < 0.5 * e[1] && e[0] < 1e-2, "{e:?}");
}

/// Torque noise of different levels per joint: the estimates lie within 3 reported standard
/// deviations of the truth for at least 95 % of (run, parameter) pairs, and the noise levels are
/// estimated.
#[test]
fn standard_deviations_cover_the_errors_of_noisy_logs() {
    let nominal =
        random_tree(3, 21, TreeOptions { chain: 1.0, prismatic: 0.0, fixed: 0.0, ..TreeOptions::default() }).unwrap();
    let fv = [0.3, 0.2, 0.1];
    let fs = [0.6, 0.4, 0.2];
    let truth = perturbed(&nominal, 0.2, 2, &fv, &fs);
    let want = true_base(&nominal, &truth);
    let clean = multisine(&truth, 8.0, 4e-3, 0.7, 5);
    let sigma = [0.05, 0.02, 0.005];
    let (mut inside, mut total) = (0, 0);
    let runs = 40;
    for seed in 0..runs {
        let mut rows = clean.clone();
        rows.add_noise(&sigma, &mut SplitMix64::new(1000 + seed));
        let r = identify(&nominal, &rows.record(true, true), None, None, &sampled()).unwrap();
        let (x, s) = (r.base_values(), r.base_std());
        for a in 0..x.len() {
            total += 1;
            inside += usize::from((x[a] - want[a]).abs() <= 3.0 * s[a]);
        }
        for (j, f) in r.friction().iter().enumerate() {
            total += 2;
            inside += usize::from((f.viscous - fv[j]).abs() <= 3.0 * f.viscous_std);
            inside += usize::from((f.coulomb - fs[j]).abs() <= 3.0 * f.coulomb_std);
        }
        for (j, s) in r.identification.estimate.noise_std.iter().enumerate() {
            assert!((s / sigma[j] - 1.0).abs() < 0.1, "run {seed}: noise {s} for {}", sigma[j]);
        }
    }
    let coverage = inside as Real / total as Real;
    println!("coverage within 3 std: {inside}/{total} = {:.1} %", 100.0 * coverage);
    assert!(coverage >= 0.95, "coverage {coverage}");
}

#[test]
fn a_log_that_does_not_excite_the_parameters_names_them() {
    let nominal = robot("ur5.urdf", &[]);
    let truth = perturbed(&nominal, 0.1, 1, &[0.1; 6], &[0.2; 6]);
    let mut excite = multisine(&truth, 6.0, 2e-3, 0.6, 4);
    // The wrist's last joint never moves: its body's rotation about the axis is not seen.
    let mut data = Data::new(&truth);
    let mut still = Rows::default();
    for k in 0..excite.t.len() {
        let (mut q, mut qd, mut qdd) = (excite.q[k].clone(), excite.qd[k].clone(), excite.qdd[k].clone());
        (q[5], qd[5], qdd[5]) = (0.3, 0.0, 0.0);
        still.push(&truth, &mut data, excite.t[k], q, qd, qdd);
    }
    excite = still;
    let e = identify(&nominal, &excite.record(true, true), None, None, &sampled()).unwrap_err();
    let text = e.to_string();
    match &e {
        IdentifyError::NotExcited { role, parameters, .. } => {
            assert_eq!(*role, RecordRole::Identification);
            assert!(parameters.iter().any(|p| p.ends_with('6')), "{parameters:?}");
            assert!(parameters.iter().any(|p| p == "FV6" || p == "FS6"), "{parameters:?}");
        }
        other => panic!("expected NotExcited, got {other:?}"),
    }
    assert!(text.contains("does not excite") && text.contains("richer excitation"), "{text}");
    // Too short for the derivative window.
    let short = Rows {
        t: excite.t[..20].to_vec(),
        q: excite.q[..20].to_vec(),
        tau: excite.tau[..20].to_vec(),
        ..Rows::default()
    };
    let e = identify(&nominal, &short.record(false, false), None, None, &sampled()).unwrap_err();
    assert!(e.to_string().contains("the identification log") && e.to_string().contains("longer log"), "{e}");
    // Two-step without a friction log.
    let options = IdentifyOptions { method: Method::TwoStep, ..sampled() };
    let e = identify(&nominal, &excite.record(true, true), None, None, &options).unwrap_err();
    assert!(matches!(e, IdentifyError::NoFrictionRecord), "{e}");
}

fn model_of(nominal: &Robot, truth: &Robot, seed: u64) -> ModelFile {
    let excite = multisine(truth, 6.0, 2e-3, 0.6, seed);
    let identified = identify(nominal, &excite.record(true, true), None, None, &sampled()).unwrap();
    let sources = Sources {
        robot: "robots/panda.urdf".into(),
        locks: vec![("panda_finger_joint1".into(), 0.0), ("panda_finger_joint2".into(), 0.0)],
        identification: "excite.csv".into(),
        derivative_window: 0.05,
        decimate: 1,
        max_condition: 1e8,
        ..Sources::default()
    };
    ModelFile::new(nominal, &identified, &sources)
}

#[test]
fn a_model_file_round_trips_and_applies_to_its_robot_only() {
    let nominal = panda();
    let truth = perturbed(&nominal, 0.2, 9, &PANDA_FV, &PANDA_FS);
    let model = model_of(&nominal, &truth, 2);
    let text = model.to_json_string("model.json").unwrap();
    let back = ModelFile::parse(&text, "model.json").unwrap();
    assert_eq!(back, model, "numbers round-trip exactly");
    assert_eq!(back.method, "one-step");
    assert_eq!(back.base_parameters.len(), back.robot.base_parameter_count);

    // The robot with the model's parameters has the true robot's dynamics: τ, M, g, the kinetic
    // energy (all determined by the base parameters), and its τ is Y_b π̂_b by the regressor.
    let applied = back.apply(&nominal, "model.json").unwrap();
    assert!(applied.warnings.is_empty(), "{:?}", applied.warnings);
    let (mut a, mut b) = (RuntimeDynamics::new(applied.robot.clone()), RuntimeDynamics::new(truth.clone()));
    let mut rng = SplitMix64::new(4);
    let n = nominal.dof();
    for _ in 0..10 {
        let (q, qd, qdd) = resgen_runtime::sample_models::random_state(&nominal, &mut rng);
        let (mut ta, mut tb) = (DVector::zeros(n), DVector::zeros(n));
        a.inverse_dynamics(&q, &qd, &qdd, &mut ta).unwrap();
        b.inverse_dynamics(&q, &qd, &qdd, &mut tb).unwrap();
        assert!((&ta - &tb).amax() < 1e-6 * tb.amax(), "{ta} vs {tb}");
        let yb = DVector::from_vec(base_torque(&back, &nominal, "model.json", &q, &qd, &qdd).unwrap());
        assert!((&ta - &yb).amax() < 1e-9 * ta.amax());
        let (mut ma, mut mb) = (nalgebra::DMatrix::zeros(n, n), nalgebra::DMatrix::zeros(n, n));
        a.mass_matrix(&q, &mut ma).unwrap();
        b.mass_matrix(&q, &mut mb).unwrap();
        assert!((&ma - &mb).amax() < 1e-6 * mb.amax());
        let (ka, kb) = (a.kinetic_energy(&q, &qd).unwrap(), b.kinetic_energy(&q, &qd).unwrap());
        assert!((ka - kb).abs() < 1e-6 * kb.abs());
    }
    for (i, j) in applied.robot.joints().iter().enumerate() {
        assert!((j.drive.viscous_friction - PANDA_FV[i]).abs() < 1e-6);
        assert!((j.drive.coulomb_friction - PANDA_FS[i]).abs() < 1e-6);
    }

    // Another robot, the same robot with other locks, or other kinematics: refused by name.
    let other = |robot: &Robot| match back.apply(robot, "model.json") {
        Err(ModelFileError::OtherRobot { mismatch, .. }) => *mismatch,
        other => panic!("expected OtherRobot, got {other:?}"),
    };
    assert!(matches!(other(&robot("ur5.urdf", &[])), RobotMismatch::Name { .. }));
    let locked = nominal.lock("panda_joint7", 0.0).unwrap();
    assert!(matches!(other(&locked), RobotMismatch::Joints { .. }));
    let text = back.apply(&locked, "model.json").unwrap_err().to_string();
    assert!(text.contains("model.json was identified on robot \"panda\"") && text.contains("--lock"), "{text}");
    let mut longer = back.clone();
    longer.robot.joints[3].xyz[0] += 0.01;
    assert!(matches!(
        longer.apply(&nominal, "model.json"),
        Err(ModelFileError::OtherRobot { mismatch, .. }) if matches!(*mismatch, RobotMismatch::Joint { what: "placement", .. })
    ));
    let mut regrouped = back.clone();
    regrouped.base_parameters[0].expression.push_str(" + 0.5*M7");
    assert!(matches!(
        regrouped.apply(&nominal, "model.json"),
        Err(ModelFileError::OtherRobot { mismatch, .. }) if matches!(*mismatch, RobotMismatch::BaseParameters { .. })
    ));

    // A negative friction estimate is used as 0, with a warning.
    let mut negative = back.clone();
    negative.friction[2].viscous = -0.01;
    let applied = negative.apply(&nominal, "model.json").unwrap();
    assert!(matches!(&applied.warnings[..], [ModelWarning::NegativeFriction { parameter: "FV", .. }]));
    assert_eq!(applied.robot.joints()[2].drive.viscous_friction, 0.0);
}

#[test]
fn model_files_with_bad_fields_are_refused_by_name() {
    let nominal = panda();
    let truth = perturbed(&nominal, 0.2, 9, &PANDA_FV, &PANDA_FS);
    let mut model = model_of(&nominal, &truth, 2);
    // An estimate of exactly 0 has an infinite relative std: written as null, read back.
    model.base_parameters[1].value = 0.0;
    model.base_parameters[1].relative_std = None;
    let text = model.to_json_string("m.json").unwrap();
    assert!(text.contains("\"relative_std\": null"), "{text}");
    assert_eq!(ModelFile::parse(&text, "m.json").unwrap(), model);

    let mut bad = model.clone();
    bad.base_parameters[0].std = Real::INFINITY;
    let e = bad.to_json_string("m.json").unwrap_err().to_string();
    assert!(e.contains("base_parameters[0].std") && e.contains("not a finite number"), "{e}");

    let edit = |from: &str, to: &str| {
        assert!(text.contains(from), "{from}");
        ModelFile::parse(&text.replacen(from, to, 1), "m.json").unwrap_err().to_string()
    };
    let e = edit("\"resgen-identified-model\"", "\"resgen-velocity-thresholds\"");
    assert!(e.contains("not a model file") && e.contains("resgen-velocity-thresholds"), "{e}");
    let e = edit("\"version\": 1", "\"version\": 7");
    assert!(e.contains("version 7"), "{e}");
    let e = edit("\"method\": \"one-step\"", "\"method\": \"three-step\"");
    assert!(e.contains("field `method`"), "{e}");
    let first = &model.base_parameters[0].expression;
    let e = edit(&format!("\"expression\": \"{first}\""), "\"expression\": \"ZZ1 + 2*QQ3\"");
    assert!(e.contains("base_parameters[0].expression") && e.contains("QQ3"), "{e}");
    let e = ModelFile::parse("{\"format\": \"resgen-identified-model\", \"version\": 1}", "m.json").unwrap_err();
    assert!(e.to_string().contains("missing field"), "{e}");
    let e = ModelFile::parse("not json", "m.json").unwrap_err();
    assert!(e.to_string().starts_with("m.json: "), "{e}");
}

/// The Panda with constant external wrenches on links 4 and 7 (a carried load, a tool pressing).
fn loaded_panda() -> Robot {
    let mut d = panda().description().clone();
    for (link, w) in [
        ("panda_link4", Force::new(Vec3::zeros(), Vec3::new(0.0, 8.0, 0.0))),
        ("panda_link7", Force::new(Vec3::new(0.0, 0.0, 0.6), Vec3::new(3.0, 0.0, -12.0))),
    ] {
        d.links.iter_mut().find(|l| l.name == link).unwrap().external_wrench = w;
    }
    d.build().unwrap()
}

/// Adds the links' wrench torque `τ_e(q)` to every logged torque (the motors hold the wrenches).
fn with_wrench_torque(mut rows: Rows, truth: &Robot) -> Rows {
    let mut data = Data::new(truth);
    for (tau, q) in rows.tau.iter_mut().zip(&rows.q) {
        let tau_e = external_wrench_torque(truth, &mut data, q).unwrap();
        tau.iter_mut().zip(tau_e.iter()).for_each(|(t, e)| *t += e);
    }
    rows
}

#[test]
fn known_external_wrenches_are_not_taken_for_inertia_or_friction() {
    let nominal = loaded_panda();
    assert!(nominal.has_external_wrenches());
    let truth = perturbed(&nominal, 0.2, 7, &PANDA_FV, &PANDA_FS);
    let want = true_base(&nominal, &truth);
    let excite = with_wrench_torque(multisine(&truth, 10.0, 2e-3, 0.6, 3), &truth);
    let runs = with_wrench_torque(constant_velocity_runs(&truth, &[0.2, 0.5, 0.9], 0.8, 3.0, 4e-3), &truth);
    let one = identify(&nominal, &excite.record(true, true), None, None, &sampled()).unwrap();
    assert!(relative_error(&one.base_values(), &want) < 1e-6, "one-step with the wrenches known");
    let options = IdentifyOptions { method: Method::TwoStep, ..sampled() };
    let two = identify(&nominal, &excite.record(true, true), Some(&runs.record(true, true)), None, &options).unwrap();
    assert!(relative_error(&two.base_values(), &want) < 1e-6, "two-step with the wrenches known");
    for (j, f) in two.friction().iter().enumerate() {
        assert!((f.coulomb - PANDA_FS[j]).abs() < 1e-6 * PANDA_FS[j], "FS{} = {}", j + 1, f.coulomb);
    }
    // A model that does not know them takes their torque for inertial parameters.
    let blind = identify(&panda(), &excite.record(true, true), None, None, &sampled()).unwrap();
    let error = relative_error(&blind.base_values(), &want);
    assert!(error > 1e-2, "the wrenches' torque left in the log: error {error:e}");
}
