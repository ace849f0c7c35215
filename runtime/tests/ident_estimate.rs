//! The estimators of the two-step identification (seed 002, §II-D): friction from simulated
//! constant-velocity runs, weighted least squares on synthetic linear models with known
//! parameters and noise (recovery, the coverage of the reported standard deviations, the noise
//! estimates), rank-deficient stacks, and the errors.

use nalgebra::{DMatrix, DVector};
use resgen_runtime::ident::estimate::{
    EstimateError, LeastSquaresOptions, Method, Weighting, conditioning, fit, friction_corrected_torque,
    friction_regressor, identify_one_step, identify_two_step, least_squares,
};
use resgen_runtime::ident::friction::{
    Direction, FrictionError, FrictionLog, FrictionOptions, FrictionParameters, JointMotion, identify_friction,
    identify_joint_friction, speed_intervals,
};
use resgen_runtime::rng::SplitMix64;

// ---------------------------------------------------------------------------------------------
// Synthetic linear models
// ---------------------------------------------------------------------------------------------

/// A stacked regressor `N n × p` with structure: smooth "trajectory" signals, per-joint
/// magnitudes that differ, and columns of different units (scales up to 1e3 apart).
fn regressor(rng: &mut SplitMix64, samples: usize, joints: usize, p: usize) -> DMatrix<f64> {
    let freq: Vec<f64> = (0..p * joints).map(|_| rng.uniform(0.2, 3.0)).collect();
    let phase: Vec<f64> = (0..p * joints).map(|_| rng.uniform(0.0, 6.3)).collect();
    let unit: Vec<f64> = (0..p).map(|c| 10f64.powi((c % 4) as i32 - 1)).collect();
    DMatrix::from_fn(samples * joints, p, |r, c| {
        let (k, j) = (r / joints, r % joints);
        let t = k as f64 * 0.01;
        let i = c * joints + j;
        unit[c] * ((freq[i] * t + phase[i]).sin() + 0.3 * rng.normal())
    })
}

fn parameters(rng: &mut SplitMix64, p: usize) -> DVector<f64> {
    DVector::from_fn(p, |c, _| {
        rng.uniform(0.5, 2.0) * if c % 2 == 0 { 1.0 } else { -1.0 } * 10f64.powi(1 - (c % 4) as i32)
    })
}

/// `b = W β + e`, `e_j ~ N(0, σ_j²)` on joint `j`'s rows.
fn noisy(w: &DMatrix<f64>, beta: &DVector<f64>, sigma: &[f64], rng: &mut SplitMix64) -> DVector<f64> {
    let n = sigma.len();
    let mut b = w * beta;
    for (r, v) in b.iter_mut().enumerate() {
        *v += sigma[r % n] * rng.normal();
    }
    b
}

fn max_relative(a: &DVector<f64>, b: &DVector<f64>) -> f64 {
    a.iter().zip(b.iter()).map(|(x, y)| (x - y).abs() / y.abs().max(1e-300)).fold(0.0, f64::max)
}

#[test]
fn noise_free_data_are_recovered_by_every_variant() {
    let mut rng = SplitMix64::new(11);
    // 1 200 rows: several blocks of the blocked QR.
    let (samples, joints, p) = (400, 3, 9);
    let w = regressor(&mut rng, samples, joints, p);
    let beta = parameters(&mut rng, p);
    let b = &w * &beta;
    for weighting in [Weighting::Estimated, Weighting::Unweighted, Weighting::Known(vec![0.1, 1.0, 10.0])] {
        let options = LeastSquaresOptions { weighting: weighting.clone(), ..Default::default() };
        let e = least_squares(&w, &b, joints, &options).unwrap();
        assert!(max_relative(&e.parameters, &beta) < 1e-9, "{weighting:?}: {}", max_relative(&e.parameters, &beta));
        assert!(max_relative(&e.ordinary, &beta) < 1e-9);
        assert!(e.fit.rms.iter().all(|&r| r < 1e-9 * b.amax()));
        assert!(e.std.iter().zip(beta.iter()).all(|(s, x)| *s < 1e-9 * x.abs()));
        assert_eq!(e.fit.samples, samples);
    }

    // One-step and two-step with friction in the torques.
    let qd = DMatrix::from_fn(samples, joints, |k, j| (0.03 * k as f64 + j as f64).sin() * (1.0 + j as f64));
    let friction: Vec<FrictionParameters> =
        (0..joints).map(|j| FrictionParameters::known(0.5 + 0.2 * j as f64, 1.0 + 0.7 * j as f64)).collect();
    let phi_f = friction_regressor(&qd);
    let f = DVector::from_iterator(
        2 * joints,
        friction.iter().map(|f| f.viscous).chain(friction.iter().map(|f| f.coulomb)),
    );
    let tau = &b + &phi_f * &f;
    let two = identify_two_step(&w, &tau, &qd, &friction, &LeastSquaresOptions::default()).unwrap();
    assert_eq!(two.method, Method::TwoStep);
    assert!(max_relative(&two.base(), &beta) < 1e-9);
    assert_eq!(two.friction, friction);
    let one = identify_one_step(&w, &tau, &qd, &LeastSquaresOptions::default()).unwrap();
    assert_eq!((one.method, one.base_parameters, one.estimate.parameters.len()), (Method::OneStep, p, p + 2 * joints));
    assert!(max_relative(&one.base(), &beta) < 1e-9);
    for (got, want) in one.friction.iter().zip(&friction) {
        assert!((got.viscous - want.viscous).abs() < 1e-9 * want.viscous);
        assert!((got.coulomb - want.coulomb).abs() < 1e-9 * want.coulomb);
    }
    // The one-step stack equals the explicit [Φ_b Φ_f].
    let full = DMatrix::from_fn(w.nrows(), p + 2 * joints, |r, c| if c < p { w[(r, c)] } else { phi_f[(r, c - p)] });
    let explicit = least_squares(&full, &tau, joints, &LeastSquaresOptions::default()).unwrap();
    assert!((explicit.parameters - &one.estimate.parameters).amax() < 1e-12 * f.amax().max(beta.amax()));
    // Eq. (16) gives the torques of the base model alone.
    let corrected = friction_corrected_torque(&tau, &qd, &friction).unwrap();
    assert!((&corrected - &b).amax() < 1e-12 * tau.amax());
}

/// The coverage of the reported standard deviations over 100 seeded noise draws on one design.
#[test]
fn standard_deviations_cover_the_errors_and_noise_levels_are_recovered() {
    let mut rng = SplitMix64::new(2024);
    // Enough samples that the (r_j − p) of Gautier's σ_j estimate is not a visible bias
    // (at most √(r_j / (r_j − p)) − 1 = 0.7 %).
    let (samples, joints, p) = (600, 3, 8);
    let sigma = [0.05, 0.3, 1.5];
    let w = regressor(&mut rng, samples, joints, p);
    let beta = parameters(&mut rng, p);
    let runs = 100;
    let (mut within1, mut within3) = (vec![0usize; p], vec![0usize; p]);
    let mut errors_wls = vec![Vec::new(); p];
    let mut errors_ols = vec![Vec::new(); p];
    let mut reported = vec![0.0; p];
    let mut sigma_ratio = vec![0.0; joints];
    for run in 0..runs {
        let mut noise = SplitMix64::new(1000 + run as u64);
        let b = noisy(&w, &beta, &sigma, &mut noise);
        let e = least_squares(&w, &b, joints, &LeastSquaresOptions::default()).unwrap();
        for i in 0..p {
            let err = e.parameters[i] - beta[i];
            within1[i] += (err.abs() <= e.std[i]) as usize;
            within3[i] += (err.abs() <= 3.0 * e.std[i]) as usize;
            errors_wls[i].push(err);
            errors_ols[i].push(e.ordinary[i] - beta[i]);
            reported[i] += e.std[i] / runs as f64;
        }
        for j in 0..joints {
            let ratio = e.noise_std[j] / sigma[j];
            assert!((0.9..1.1).contains(&ratio), "run {run}, joint {j}: σ̂/σ = {ratio}");
            sigma_ratio[j] += ratio / runs as f64;
        }
        // The weighted residual variance is about 1 when the weights are the noise levels.
        assert!((0.85..1.15).contains(&e.weighted_residual_variance), "{}", e.weighted_residual_variance);
    }
    let rms = |v: &[f64]| (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt();
    let total1: usize = within1.iter().sum();
    let fraction1 = total1 as f64 / (runs * p) as f64;
    println!("within 1 std: {within1:?} ({fraction1:.3} overall); within 3 std: {within3:?}");
    println!("σ̂_j / σ_j averaged over the runs: {sigma_ratio:?}");
    for i in 0..p {
        let (wls, ols) = (rms(&errors_wls[i]), rms(&errors_ols[i]));
        println!(
            "parameter {i}: empirical RMS error {wls:.3e}, mean reported std {:.3e} (ratio {:.3}); OLS RMS error {ols:.3e}",
            reported[i],
            wls / reported[i]
        );
        assert!(within3[i] >= 95, "parameter {i}: {} of {runs} within 3 std", within3[i]);
        // The reported std is the scatter of the estimates: neither too small nor too large.
        let ratio = wls / reported[i];
        assert!((0.8..1.25).contains(&ratio), "parameter {i}: empirical / reported std = {ratio}");
        // Weighting by the noise levels beats the ordinary least squares (Gauss–Markov).
        assert!(wls < ols, "parameter {i}: WLS {wls} vs OLS {ols}");
    }
    // Not grossly conservative: about 68 % within one std.
    assert!((0.61..0.75).contains(&fraction1), "{fraction1} within 1 std");
    for (j, r) in sigma_ratio.iter().enumerate() {
        assert!((r - 1.0).abs() < 0.015, "joint {j}: mean σ̂/σ = {r}");
    }
}

#[test]
fn known_weights_and_unweighted_give_consistent_covariances() {
    let mut rng = SplitMix64::new(5);
    let (samples, joints, p) = (300, 2, 5);
    let sigma = [0.2, 2.0];
    let w = regressor(&mut rng, samples, joints, p);
    let beta = parameters(&mut rng, p);
    let b = noisy(&w, &beta, &sigma, &mut rng);
    let known = LeastSquaresOptions { weighting: Weighting::Known(sigma.to_vec()), ..Default::default() };
    let e = least_squares(&w, &b, joints, &known).unwrap();
    assert_eq!(e.weights_std, sigma.to_vec());
    // With the true Σ, C = σ_w² (Fᵀ Σ⁻¹ F)⁻¹, computed here independently by the normal equations.
    let wr = DMatrix::from_fn(w.nrows(), p, |r, c| w[(r, c)] / sigma[r % joints]);
    let info = (wr.transpose() * &wr).try_inverse().unwrap();
    let expected = &info * e.weighted_residual_variance;
    assert!((&e.covariance - &expected).amax() < 1e-8 * expected.amax());
    let unweighted = LeastSquaresOptions { weighting: Weighting::Unweighted, ..Default::default() };
    let u = least_squares(&w, &b, joints, &unweighted).unwrap();
    assert_eq!(u.parameters, u.ordinary);
    assert_eq!(u.ordinary, e.ordinary);
    let info = (w.transpose() * &w).try_inverse().unwrap();
    let rss: f64 = (&b - &w * &u.parameters).norm_squared();
    let expected = info * (rss / (w.nrows() - p) as f64);
    assert!((&u.covariance - &expected).amax() < 1e-8 * expected.amax());
    // The fit statistics match a direct computation.
    let residual = &b - &w * &e.parameters;
    for j in 0..joints {
        let mse = (0..samples).map(|k| residual[k * joints + j].powi(2)).sum::<f64>() / samples as f64;
        assert!((e.fit.mse[j] - mse).abs() < 1e-12 * mse);
        assert!((e.fit.rms[j] - mse.sqrt()).abs() < 1e-12 * mse.sqrt());
    }
    assert_eq!(fit(&w, &b, joints, &e.parameters).unwrap(), e.fit);
    // Relative std in percent.
    for i in 0..p {
        assert!((e.relative_std[i] - 100.0 * e.std[i] / e.parameters[i].abs()).abs() < 1e-9 * e.relative_std[i]);
    }
}

#[test]
fn condition_numbers_are_those_of_the_weighted_stack() {
    let mut rng = SplitMix64::new(8);
    let (samples, joints, p) = (100, 2, 4);
    let w = regressor(&mut rng, samples, joints, p);
    let beta = parameters(&mut rng, p);
    let b = noisy(&w, &beta, &[0.1, 1.0], &mut rng);
    let e = least_squares(&w, &b, joints, &LeastSquaresOptions::default()).unwrap();
    let weighted = DMatrix::from_fn(w.nrows(), p, |r, c| w[(r, c)] / e.weights_std[r % joints]);
    let s = weighted.clone().svd(false, false).singular_values;
    let (max, min) = (s.max(), s.min());
    assert!((e.conditioning.condition - max / min).abs() < 1e-8 * max / min);
    let scaled = DMatrix::from_fn(w.nrows(), p, |r, c| weighted[(r, c)] / weighted.column(c).norm());
    let s = scaled.svd(false, false).singular_values;
    assert!((e.conditioning.scaled_condition - s.max() / s.min()).abs() < 1e-8 * s.max() / s.min());
    // The columns span 1e-1 … 1e2: scaling removes most of the raw condition number.
    assert!(e.conditioning.scaled_condition < e.conditioning.condition / 10.0);
    let c = conditioning(&w, joints).unwrap();
    let s = w.svd(false, false).singular_values;
    assert!((c.condition - s.max() / s.min()).abs() < 1e-8 * s.max() / s.min());
}

// ---------------------------------------------------------------------------------------------
// Rank deficiency
// ---------------------------------------------------------------------------------------------

fn not_excited(e: EstimateError) -> (Vec<usize>, Vec<usize>) {
    match e {
        EstimateError::NotExcited { columns, involved, .. } => (columns, involved),
        other => panic!("expected NotExcited, got {other}"),
    }
}

#[test]
fn a_parameter_the_data_do_not_excite_is_named() {
    let mut rng = SplitMix64::new(3);
    let (samples, joints, p) = (80, 2, 7);
    let mut w = regressor(&mut rng, samples, joints, p);
    let beta = parameters(&mut rng, p);
    w.column_mut(4).fill(0.0);
    let b = &w * &beta;
    let err = least_squares(&w, &b, joints, &LeastSquaresOptions::default()).unwrap_err();
    assert!(err.to_string().contains("columns [4]"), "{err}");
    assert_eq!(not_excited(err), (vec![4], vec![4]));

    // Column 5 a combination of columns 1 and 3 (as standard parameters that regroup).
    let mut w = regressor(&mut rng, samples, joints, p);
    let combination = w.column(1) * 2.0 - w.column(3) * 0.5;
    w.set_column(5, &combination);
    let b = &w * &beta;
    let (columns, involved) = not_excited(least_squares(&w, &b, joints, &LeastSquaresOptions::default()).unwrap_err());
    assert_eq!(involved, vec![1, 3, 5]);
    assert_eq!(columns.len(), 1);
    assert!(involved.contains(&columns[0]));
    // Removing the named column leaves a full-rank stack.
    let keep: Vec<usize> = (0..p).filter(|c| *c != columns[0]).collect();
    let reduced = w.select_columns(&keep);
    assert!(least_squares(&reduced, &b, joints, &LeastSquaresOptions::default()).is_ok());

    // Two independent defects: two columns named.
    let mut w2 = w.clone();
    w2.column_mut(0).fill(0.0);
    let (columns, _) = not_excited(least_squares(&w2, &b, joints, &LeastSquaresOptions::default()).unwrap_err());
    assert_eq!(columns.len(), 2);
    assert!(columns.contains(&0));

    // Badly conditioned rather than exactly deficient: refused under the default limit, accepted
    // (with large standard deviations) under a looser one.
    let mut w3 = regressor(&mut rng, samples, joints, p);
    let noise = DVector::from_fn(w3.nrows(), |_, _| 1e-10 * rng.normal());
    let nearly = w3.column(2) * 3.0 + noise * w3.column(2).norm();
    w3.set_column(6, &nearly);
    let b = &w3 * &beta;
    let (columns, involved) = not_excited(least_squares(&w3, &b, joints, &LeastSquaresOptions::default()).unwrap_err());
    assert_eq!(involved, vec![2, 6]);
    assert_eq!(columns, vec![6]);
    let loose = LeastSquaresOptions { max_condition: 1e14, ..Default::default() };
    let e = least_squares(&w3, &b, joints, &loose).unwrap();
    assert!(e.conditioning.scaled_condition > 1e8);
}

#[test]
fn one_step_names_friction_columns_a_trajectory_does_not_separate() {
    let mut rng = SplitMix64::new(4);
    let (samples, joints, p) = (120, 2, 3);
    let w = regressor(&mut rng, samples, joints, p);
    // Joint 1 always at +0.4: its viscous and Coulomb columns are proportional.
    let qd = DMatrix::from_fn(samples, joints, |k, j| if j == 0 { (0.1 * k as f64).sin() } else { 0.4 });
    let b = DVector::from_fn(w.nrows(), |r, _| w.row(r).sum());
    let (columns, involved) = not_excited(identify_one_step(&w, &b, &qd, &LeastSquaresOptions::default()).unwrap_err());
    // p + j is FV of joint j, p + n + j is FS.
    assert_eq!(involved, vec![p + 1, p + joints + 1]);
    assert_eq!(columns.len(), 1);
}

#[test]
fn malformed_stacks_are_typed_errors() {
    let w = DMatrix::from_fn(30, 2, |r, c| (r + c) as f64 * 0.1 + (r * c) as f64 * 0.01);
    let b = DVector::from_fn(30, |r, _| r as f64);
    let o = LeastSquaresOptions::default();
    assert_eq!(least_squares(&w, &b, 4, &o).unwrap_err(), EstimateError::RowsNotMultiple { rows: 30, joints: 4 });
    assert!(matches!(least_squares(&w, &b, 0, &o), Err(EstimateError::Empty(_))));
    assert!(matches!(
        least_squares(&w, &DVector::zeros(29), 3, &o),
        Err(EstimateError::Dimension { input: "torque", expected: 30, got: 29, .. })
    ));
    let mut bad = w.clone();
    bad[(7, 1)] = f64::NAN;
    let err = least_squares(&bad, &b, 3, &o).unwrap_err();
    assert_eq!(err, EstimateError::NonFinite { input: "regressor", sample: 2, joint: 1, column: Some(1) });
    assert!(err.to_string().contains("sample 2, joint 1, column 1"), "{err}");
    let mut bad_b = b.clone();
    bad_b[5] = f64::INFINITY;
    assert_eq!(
        least_squares(&w, &bad_b, 3, &o).unwrap_err(),
        EstimateError::NonFinite { input: "torque", sample: 1, joint: 2, column: None }
    );
    // 10 samples per joint for 12 parameters.
    let wide = DMatrix::from_fn(30, 12, |r, c| ((r * 12 + c) as f64).sin());
    assert_eq!(
        least_squares(&wide, &b, 3, &o).unwrap_err(),
        EstimateError::TooFewRows { joint: None, rows: 10, parameters: 12 }
    );
    let known = LeastSquaresOptions { weighting: Weighting::Known(vec![1.0, 2.0]), ..Default::default() };
    assert!(matches!(least_squares(&w, &b, 3, &known), Err(EstimateError::Dimension { input: "weighting", .. })));
    let known = LeastSquaresOptions { weighting: Weighting::Known(vec![1.0, 0.0, 1.0]), ..Default::default() };
    assert!(matches!(least_squares(&w, &b, 3, &known), Err(EstimateError::InvalidOption { option: "weighting", .. })));
    let tight = LeastSquaresOptions { max_condition: 0.5, ..Default::default() };
    assert!(matches!(least_squares(&w, &b, 3, &tight), Err(EstimateError::InvalidOption { .. })));
    // Friction and velocities that do not match the stack.
    let qd = DMatrix::from_element(9, 3, 0.1);
    assert!(matches!(
        identify_one_step(&w, &b, &qd, &o),
        Err(EstimateError::Dimension { input: "qd", expected: 10, got: 9, .. })
    ));
    let qd = DMatrix::from_element(10, 3, 0.1);
    let friction = vec![FrictionParameters::known(1.0, 1.0); 2];
    assert!(matches!(
        identify_two_step(&w, &b, &qd, &friction, &o),
        Err(EstimateError::Dimension { input: "friction", expected: 3, got: 2, .. })
    ));
    assert!(matches!(fit(&w, &b, 3, &DVector::zeros(3)), Err(EstimateError::Dimension { input: "parameters", .. })));
}

// ---------------------------------------------------------------------------------------------
// Friction from constant-velocity runs
// ---------------------------------------------------------------------------------------------

/// A single-joint velocity profile: from rest, ramps at `accel` to each plateau speed, held for
/// `hold` seconds, then back to rest. Returns `(t, q, q̇)` sampled at `dt`.
fn profile(speeds: &[f64], hold: f64, accel: f64, dt: f64, q0: f64) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    // Breakpoints of the piecewise-linear q̇(t).
    let mut knots = vec![(0.0, 0.0), (0.3, 0.0)];
    let mut v_prev = 0.0;
    for &v in speeds.iter().chain(std::iter::once(&0.0)) {
        let (t_end, _) = *knots.last().unwrap();
        let ramp = (v - v_prev).abs() / accel;
        knots.push((t_end + ramp, v));
        knots.push((t_end + ramp + hold, v));
        v_prev = v;
    }
    let t_total = knots.last().unwrap().0;
    let speed_at = |t: f64| {
        let i = knots.windows(2).position(|w| t <= w[1].0).unwrap_or(knots.len() - 2);
        let ((t0, v0), (t1, v1)) = (knots[i], knots[i + 1]);
        if t1 > t0 { v0 + (v1 - v0) * (t - t0) / (t1 - t0) } else { v1 }
    };
    let steps = (t_total / dt) as usize;
    let (mut t, mut q, mut qd) = (Vec::new(), Vec::new(), Vec::new());
    let mut pos = q0;
    for k in 0..steps {
        let tk = k as f64 * dt;
        let v = speed_at(tk);
        if k > 0 {
            pos += 0.5 * (v + qd[k - 1]) * dt;
        }
        t.push(tk);
        q.push(pos);
        qd.push(v);
    }
    (t, q, qd)
}

const SPEEDS: [f64; 8] = [0.1, -0.1, 0.25, -0.25, 0.5, -0.5, 1.0, -1.0];

/// Two joints run one after the other (joint 0 then joint 1, the other at rest), with
/// `τ = g(q) + FV q̇ + FS sgn q̇ + noise`, `g` a two-link planar arm's gravity.
struct FrictionRun {
    time: Vec<f64>,
    q: DMatrix<f64>,
    qd: DMatrix<f64>,
    tau: DMatrix<f64>,
    gravity: DMatrix<f64>,
}

const FV: [f64; 2] = [1.3, 0.4];
const FS: [f64; 2] = [2.0, 0.6];

fn friction_run(speeds: &[f64], hold: f64, noise: f64, rng: &mut SplitMix64) -> FrictionRun {
    let dt = 1e-3;
    let (t0, q0, qd0) = profile(speeds, hold, 2.0, dt, -1.0);
    let (_, q1, qd1) = profile(speeds, hold, 2.0, dt, 0.3);
    let m = t0.len();
    let samples = 2 * m;
    let time: Vec<f64> = (0..samples).map(|k| k as f64 * dt).collect();
    let q = DMatrix::from_fn(samples, 2, |k, j| match (j, k < m) {
        (0, true) => q0[k],
        (0, false) => q0[m - 1],
        (_, true) => q1[0],
        (_, false) => q1[k - m],
    });
    let qd = DMatrix::from_fn(samples, 2, |k, j| match (j, k < m) {
        (0, true) => qd0[k],
        (_, false) if j == 1 => qd1[k - m],
        _ => 0.0,
    });
    let gravity = DMatrix::from_fn(samples, 2, |k, j| {
        let (a, b) = (q[(k, 0)], q[(k, 0)] + q[(k, 1)]);
        if j == 0 { 20.0 * a.cos() + 6.0 * b.cos() } else { 6.0 * b.cos() }
    });
    let tau = DMatrix::from_fn(samples, 2, |k, j| {
        let v = qd[(k, j)];
        gravity[(k, j)] + FV[j] * v + FS[j] * v.signum() * (v != 0.0) as u8 as f64 + noise * rng.normal()
    });
    FrictionRun { time, q, qd, tau, gravity }
}

#[test]
fn friction_is_recovered_from_constant_velocity_runs() {
    let mut rng = SplitMix64::new(77);
    let run = friction_run(&SPEEDS, 1.5, 0.2, &mut rng);
    let log = FrictionLog {
        time: &run.time,
        motion: JointMotion::Velocities(&run.qd),
        tau: &run.tau,
        rigid_body_torque: Some(&run.gravity),
    };
    let friction = identify_friction(&log, &FrictionOptions::default()).unwrap();
    for (j, f) in friction.iter().enumerate() {
        println!(
            "joint {j}: FV {:.5} ± {:.5} (true {}), FS {:.5} ± {:.5} (true {}), {} intervals, residual RMS {:.2e}",
            f.parameters.viscous,
            f.parameters.viscous_std,
            FV[j],
            f.parameters.coulomb,
            f.parameters.coulomb_std,
            FS[j],
            f.intervals.len(),
            f.residual_rms
        );
        assert_eq!(f.joint, j);
        // One interval per plateau, each inside its plateau, in time order.
        assert_eq!(f.intervals.len(), SPEEDS.len());
        for (interval, speed) in f.intervals.iter().zip(SPEEDS) {
            assert!((interval.mean_speed - speed).abs() < 1e-9, "{interval:?}");
            assert!(interval.end_time - interval.start_time >= 0.5);
            for k in interval.start..interval.end {
                assert_eq!(run.qd[(k, j)], speed);
            }
        }
        let p = f.parameters;
        assert!((p.viscous - FV[j]).abs() < 3.0 * p.viscous_std.max(1e-12) && (p.viscous - FV[j]).abs() < 0.01 * FV[j]);
        assert!((p.coulomb - FS[j]).abs() < 3.0 * p.coulomb_std.max(1e-12) && (p.coulomb - FS[j]).abs() < 0.01 * FS[j]);
    }
    // Without the gravity torque, joint 0's fit is biased by g (its means carry 20 cos q).
    let raw = FrictionLog { rigid_body_torque: None, ..log };
    let biased = identify_joint_friction(&raw, 0, &FrictionOptions::default()).unwrap();
    assert!(biased.residual_rms > 10.0 * friction[0].residual_rms);
}

#[test]
fn friction_from_positions_only() {
    let mut rng = SplitMix64::new(78);
    let run = friction_run(&SPEEDS, 1.5, 0.1, &mut rng);
    // Encoder quantization of 1e-5 rad; q̇ and q̈ come from the local slopes.
    let q = run.q.map(|x| (x / 1e-5).round() * 1e-5);
    let log = FrictionLog {
        time: &run.time,
        motion: JointMotion::Positions(&q),
        tau: &run.tau,
        rigid_body_torque: Some(&run.gravity),
    };
    let friction = identify_friction(&log, &FrictionOptions::default()).unwrap();
    for (j, f) in friction.iter().enumerate() {
        assert_eq!(f.intervals.len(), SPEEDS.len());
        let p = f.parameters;
        assert!((p.viscous - FV[j]).abs() < 0.01 * FV[j], "joint {j}: {p:?}");
        assert!((p.coulomb - FS[j]).abs() < 0.01 * FS[j], "joint {j}: {p:?}");
    }
}

/// The coverage of the friction standard deviations over 100 seeded runs of 16 plateaus each (14
/// degrees of freedom: a correct std puts 99 % of the errors within 3 std and 67 % within 1).
#[test]
fn friction_standard_deviations_cover_the_errors() {
    let speeds: Vec<f64> = (1..=8).flat_map(|i| [0.1 * i as f64, -0.1 * i as f64]).collect();
    let runs = 100;
    let (mut within1, mut within3) = ([0usize; 4], [0usize; 4]);
    for run in 0..runs {
        let mut rng = SplitMix64::new(500 + run);
        // Noisy enough that the interval means scatter visibly.
        let r = friction_run(&speeds, 1.0, 3.0, &mut rng);
        let log = FrictionLog {
            time: &r.time,
            motion: JointMotion::Velocities(&r.qd),
            tau: &r.tau,
            rigid_body_torque: Some(&r.gravity),
        };
        for (j, f) in identify_friction(&log, &FrictionOptions::default()).unwrap().iter().enumerate() {
            assert_eq!(f.intervals.len(), speeds.len());
            let p = f.parameters;
            let (ev, ec) = ((p.viscous - FV[j]).abs(), (p.coulomb - FS[j]).abs());
            within1[2 * j] += (ev <= p.viscous_std) as usize;
            within1[2 * j + 1] += (ec <= p.coulomb_std) as usize;
            within3[2 * j] += (ev <= 3.0 * p.viscous_std) as usize;
            within3[2 * j + 1] += (ec <= 3.0 * p.coulomb_std) as usize;
        }
    }
    let fraction1 = within1.iter().sum::<usize>() as f64 / (4 * runs) as f64;
    println!("friction within 1 std (FV0, FS0, FV1, FS1): {within1:?}, within 3 std: {within3:?} of {runs}");
    assert!(within3.iter().all(|&c| c >= 95), "{within3:?}");
    assert!((0.57..0.76).contains(&fraction1), "{fraction1} within 1 std");
}

fn single_joint_log(speeds: &[f64]) -> (Vec<f64>, DMatrix<f64>, DMatrix<f64>) {
    let (t, _, qd) = profile(speeds, 1.5, 2.0, 1e-3, 0.0);
    let n = t.len();
    let qd = DMatrix::from_column_slice(n, 1, &qd);
    let tau = qd.map(|v| {
        0.5 * v
            + if v > 0.0 {
                1.0
            } else if v < 0.0 {
                -1.0
            } else {
                0.0
            }
    });
    (t, qd, tau)
}

fn friction_error(speeds: &[f64]) -> FrictionError {
    let (t, qd, tau) = single_joint_log(speeds);
    let log = FrictionLog { time: &t, motion: JointMotion::Velocities(&qd), tau: &tau, rigid_body_torque: None };
    identify_friction(&log, &FrictionOptions::default()).unwrap_err()
}

#[test]
fn friction_errors_name_the_joint_and_the_problem() {
    // Always at rest (or below min_speed).
    assert!(matches!(friction_error(&[0.01, -0.01]), FrictionError::NoInterval { joint: 0, .. }));
    assert_eq!(
        friction_error(&[0.2, 0.5, 1.0]),
        FrictionError::OneDirection { joint: 0, found: Direction::Positive, intervals: 3 }
    );
    assert_eq!(friction_error(&[0.3, -0.3]), FrictionError::TooFewIntervals { joint: 0, found: 2, required: 3 });
    assert!(matches!(friction_error(&[0.3, -0.3, 0.3]), FrictionError::SingleSpeed { joint: 0, .. }));
    let message = friction_error(&[-0.2, -0.4, -0.8]).to_string();
    assert!(message.contains("joint 0") && message.contains("negative direction"), "{message}");

    // The second joint of a two-joint log named.
    let (t, qd1, tau1) = single_joint_log(&[0.2, -0.2, 0.6, -0.6]);
    let n = t.len();
    let qd = DMatrix::from_fn(n, 2, |k, j| if j == 0 { qd1[k] } else { 0.3 });
    let mut tau = DMatrix::from_fn(n, 2, |k, j| if j == 0 { tau1[k] } else { 1.0 });
    let log = FrictionLog { time: &t, motion: JointMotion::Velocities(&qd), tau: &tau, rigid_body_torque: None };
    assert!(matches!(
        identify_friction(&log, &FrictionOptions::default()),
        Err(FrictionError::OneDirection { joint: 1, found: Direction::Positive, .. })
    ));
    // Joint 0 alone is fine.
    assert!(identify_joint_friction(&log, 0, &FrictionOptions::default()).is_ok());
    assert_eq!(speed_intervals(&log, 1, &FrictionOptions::default()).unwrap().len(), 1);
    assert!(matches!(identify_joint_friction(&log, 2, &FrictionOptions::default()), Err(FrictionError::Empty(_))));

    tau[(123, 1)] = f64::NAN;
    let log = FrictionLog { time: &t, motion: JointMotion::Velocities(&qd), tau: &tau, rigid_body_torque: None };
    let err = identify_friction(&log, &FrictionOptions::default()).unwrap_err();
    assert_eq!(err, FrictionError::NonFinite { input: "tau", joint: Some(1), sample: 123 });
    assert!(err.to_string().contains("sample 123 of joint 1"), "{err}");

    let mut t_bad = t.clone();
    t_bad[10] = t_bad[9];
    let log = FrictionLog { time: &t_bad, motion: JointMotion::Velocities(&qd), tau: &tau, rigid_body_torque: None };
    assert!(matches!(
        identify_friction(&log, &FrictionOptions::default()),
        Err(FrictionError::Time { sample: 10, .. })
    ));

    let short = DMatrix::zeros(n - 1, 2);
    let log =
        FrictionLog { time: &t, motion: JointMotion::Velocities(&qd), tau: &tau, rigid_body_torque: Some(&short) };
    assert!(matches!(
        identify_friction(&log, &FrictionOptions::default()),
        Err(FrictionError::Dimension { input: "rigid_body_torque", .. })
    ));
    let log = FrictionLog { time: &t, motion: JointMotion::Velocities(&qd), tau: &tau, rigid_body_torque: None };
    let bad = FrictionOptions { min_intervals: 2, ..Default::default() };
    assert!(matches!(identify_friction(&log, &bad), Err(FrictionError::InvalidOption { option: "min_intervals", .. })));
    let bad = FrictionOptions { min_speed: f64::NAN, ..Default::default() };
    assert!(matches!(identify_friction(&log, &bad), Err(FrictionError::InvalidOption { option: "min_speed", .. })));
}

/// Friction identified from constant-velocity runs, then the base parameters from an exciting
/// log: the seed's sequential procedure end to end on a linear model, against the one-step
/// estimate on the same data.
#[test]
fn two_step_pipeline_with_identified_friction() {
    let mut rng = SplitMix64::new(99);
    let run = friction_run(&SPEEDS, 1.5, 0.2, &mut rng);
    let log = FrictionLog {
        time: &run.time,
        motion: JointMotion::Velocities(&run.qd),
        tau: &run.tau,
        rigid_body_torque: Some(&run.gravity),
    };
    let friction: Vec<FrictionParameters> =
        identify_friction(&log, &FrictionOptions::default()).unwrap().iter().map(|f| f.parameters).collect();

    let (samples, joints, p) = (600, 2, 6);
    let w = regressor(&mut rng, samples, joints, p);
    let beta = parameters(&mut rng, p);
    let qd = DMatrix::from_fn(samples, joints, |k, j| 0.8 * (0.02 * k as f64 * (1.0 + j as f64) + 0.4).sin());
    let truth: Vec<FrictionParameters> = (0..joints).map(|j| FrictionParameters::known(FV[j], FS[j])).collect();
    let f = DVector::from_iterator(4, [FV[0], FV[1], FS[0], FS[1]]);
    let sigma = [0.1, 0.05];
    let tau = noisy(&w, &beta, &sigma, &mut rng) + friction_regressor(&qd) * &f;
    let two = identify_two_step(&w, &tau, &qd, &friction, &LeastSquaresOptions::default()).unwrap();
    let exact = identify_two_step(&w, &tau, &qd, &truth, &LeastSquaresOptions::default()).unwrap();
    let one = identify_one_step(&w, &tau, &qd, &LeastSquaresOptions::default()).unwrap();
    for i in 0..p {
        let s = two.base_std()[i];
        // The friction error is small against the torque noise: within 4 std of the truth.
        assert!((two.base()[i] - beta[i]).abs() < 4.0 * s, "parameter {i}");
        assert!((exact.base()[i] - beta[i]).abs() < 4.0 * exact.base_std()[i], "parameter {i}");
        assert!((one.base()[i] - beta[i]).abs() < 4.0 * one.base_std()[i], "parameter {i}");
    }
    for j in 0..joints {
        let f = one.friction[j];
        assert!((f.viscous - FV[j]).abs() < 4.0 * f.viscous_std);
        assert!((f.coulomb - FS[j]).abs() < 4.0 * f.coulomb_std);
        // The two-step noise estimate sees the torque noise, not a friction error.
        assert!((two.estimate.noise_std[j] / sigma[j] - 1.0).abs() < 0.15, "{:?}", two.estimate.noise_std);
    }
}

/// Seed 002's single-joint runs on a real chain (the PUMA 560): each joint in turn runs the
/// plateaus with the others held, the torques come from the runtime's inverse dynamics (ramps
/// included) plus friction and noise, and only the model's gravity `g(q)` is removed. On a
/// serial chain a joint moving alone feels no velocity torque of its own (`M_jj` does not depend
/// on `q_j`), so at constant speed `τ_j − g_j(q)` is friction alone.
#[test]
fn friction_of_every_puma_joint_from_single_joint_runs() {
    use resgen_runtime::parse::{LoadOptions, load};
    use resgen_runtime::{Dynamics, RuntimeDynamics};

    let robot = load(concat!(env!("CARGO_MANIFEST_DIR"), "/../robots/puma560.toml"), &LoadOptions::default()).unwrap();
    let n = robot.dof();
    let mut dynamics = RuntimeDynamics::new(robot);
    let dt = 2e-3;
    let speeds = [0.2, -0.2, 0.4, -0.4, 0.6, -0.6, 0.8, -0.8, 1.0, -1.0];
    let home = [0.3, 1.2, -0.4, 0.5, 0.7, -0.2];
    let fv: Vec<f64> = (0..n).map(|j| 2.0 / (1.0 + j as f64)).collect();
    let fs: Vec<f64> = (0..n).map(|j| 4.0 / (1.0 + j as f64)).collect();
    let (mut q, mut qd, mut qdd) = (Vec::new(), Vec::new(), Vec::new());
    for j in 0..n {
        let (_, qj, qdj) = profile(&speeds, 1.0, 2.0, dt, home[j]);
        // q̈ of the piecewise-linear velocity (its slope between samples).
        for k in 0..qj.len() {
            let mut state = home;
            state[j] = qj[k];
            let mut v = [0.0; 6];
            v[j] = qdj[k];
            let mut a = [0.0; 6];
            a[j] = if k + 1 < qj.len() { (qdj[k + 1] - qdj[k]) / dt } else { 0.0 };
            q.push(state);
            qd.push(v);
            qdd.push(a);
        }
    }
    let samples = q.len();
    let time: Vec<f64> = (0..samples).map(|k| k as f64 * dt).collect();
    let mut rng = SplitMix64::new(560);
    let (mut tau, mut gravity) = (DMatrix::zeros(samples, n), DMatrix::zeros(samples, n));
    let (mut t, mut g) = (DVector::zeros(n), DVector::zeros(n));
    for k in 0..samples {
        dynamics.inverse_dynamics(&q[k], &qd[k], &qdd[k], &mut t).unwrap();
        dynamics.gravity(&q[k], &mut g).unwrap();
        for j in 0..n {
            let v = qd[k][j];
            let friction = fv[j] * v
                + if v > 0.0 {
                    fs[j]
                } else if v < 0.0 {
                    -fs[j]
                } else {
                    0.0
                };
            tau[(k, j)] = t[j] + friction + 0.02 * rng.normal();
            gravity[(k, j)] = g[j];
        }
    }
    let qd = DMatrix::from_fn(samples, n, |k, j| qd[k][j]);
    let log =
        FrictionLog { time: &time, motion: JointMotion::Velocities(&qd), tau: &tau, rigid_body_torque: Some(&gravity) };
    let friction = identify_friction(&log, &FrictionOptions::default()).unwrap();
    for (j, f) in friction.iter().enumerate() {
        let p = f.parameters;
        println!(
            "PUMA joint {j}: FV {:.4} ± {:.4} (true {:.4}), FS {:.4} ± {:.4} (true {:.4})",
            p.viscous, p.viscous_std, fv[j], p.coulomb, p.coulomb_std, fs[j]
        );
        assert_eq!(f.intervals.len(), speeds.len(), "joint {j}");
        assert!((p.viscous - fv[j]).abs() < 0.01 * fv[j] && (p.viscous - fv[j]).abs() < 5.0 * p.viscous_std);
        assert!((p.coulomb - fs[j]).abs() < 0.01 * fs[j] && (p.coulomb - fs[j]).abs() < 5.0 * p.coulomb_std);
    }
}
