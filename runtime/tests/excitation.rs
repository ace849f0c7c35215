//! Excitation trajectories and friction runs (`ident::excitation`): the optimized Fourier series
//! keep the limits at every time and start at rest, their derivatives are those of their
//! positions, the optimizer lowers the condition number, identification on them is well-posed,
//! and the friction runs are what `identify_friction` needs.

use std::path::Path;

use nalgebra::{DMatrix, DVector};
use resgen_runtime::Robot;
use resgen_runtime::algorithms::{Data, rnea};
use resgen_runtime::ident::estimate::{LeastSquaresOptions, least_squares};
use resgen_runtime::ident::excitation::{
    Criterion, DEFAULT_ACCELERATION_LIMIT, DEFAULT_VELOCITY_LIMIT, Excitation, ExcitationError, ExcitationOptions,
    FrictionRunOptions, friction_runs, optimize_excitation, score, stacked_base_regressor,
};
use resgen_runtime::ident::friction::{FrictionLog, FrictionOptions, JointMotion, identify_friction};
use resgen_runtime::ident::regressor::{RegressorData, regressor};
use resgen_runtime::ident::{ParameterLayout, ParameterSet, robot_with_parameters, standard_parameters};
use resgen_runtime::model::JointKind;
use resgen_runtime::parse::{LoadOptions, load};
use resgen_runtime::sample_models::{TreeOptions, random_tree};
use resgen_runtime::spatial::Real;

fn robot(name: &str) -> Robot {
    load(Path::new(env!("CARGO_MANIFEST_DIR")).join("../robots").join(name), &LoadOptions::default()).expect(name)
}

/// `robot` with rotor inertia, viscous and Coulomb friction on every joint (distinct values).
fn with_drives(robot: &Robot) -> Robot {
    let layout = ParameterLayout::new(robot);
    let mut pi = standard_parameters(robot);
    for i in 0..robot.dof() {
        pi[layout.rotor_inertia(i)] = 0.01 * (i + 1) as Real;
        pi[layout.viscous(i)] = 0.3 + 0.1 * i as Real;
        pi[layout.coulomb(i)] = 0.8 + 0.25 * i as Real;
    }
    robot_with_parameters(robot, pi.as_slice()).expect("drives")
}

/// Small CI-sized options: few harmonics and evaluations.
fn quick(harmonics: usize, evaluations: usize) -> ExcitationOptions {
    ExcitationOptions {
        harmonics,
        max_evaluations: evaluations,
        starts: 2,
        period: 5.0,
        ..ExcitationOptions::default()
    }
}

/// Every property of an optimized excitation that does not depend on the robot's parameters.
fn check_excitation(name: &str, robot: &Robot, e: &Excitation) {
    let f = &e.trajectory;
    let n = robot.dof();
    assert!(e.optimized.condition.is_finite(), "{name}: {:?}", e.optimized);
    assert!(e.optimized.condition < e.initial.condition, "{name}: {:?} not below {:?}", e.optimized, e.initial);
    // At rest at the start and at the end of every period.
    for t in [0.0, f.period(), 3.0 * f.period()] {
        let (_, qd, qdd) = f.state(t);
        assert!(qd.iter().chain(&qdd).all(|v| v.abs() < 1e-12), "{name}: not at rest at {t}: {qd:?} {qdd:?}");
    }
    // The limits at every point of a dense grid (and between: the grid is not the optimizer's).
    let grid = 30_011;
    for k in 0..=grid {
        let t = k as Real * f.period() / grid as Real;
        let (q, qd, qdd) = f.state(t);
        for i in 0..n {
            let w = &e.windows[i];
            assert!(q[i] >= w.lower - 1e-12 && q[i] <= w.upper + 1e-12, "{name}: q{} = {} at {t}", i + 1, q[i]);
            assert!(qd[i].abs() <= w.velocity * (1.0 + 1e-12), "{name}: qd{} = {} at {t}", i + 1, qd[i]);
            assert!(qdd[i].abs() <= w.acceleration * (1.0 + 1e-12), "{name}: qdd{} = {} at {t}", i + 1, qdd[i]);
        }
    }
    // The derivatives are those of the positions (central differences).
    let h = 1e-5;
    for k in 0..40 {
        let t = 0.37 + k as Real * f.period() / 40.0;
        let (_, qd, qdd) = f.state(t);
        let (qp, qdp, _) = f.state(t + h);
        let (qm, qdm, _) = f.state(t - h);
        for i in 0..n {
            assert!(((qp[i] - qm[i]) / (2.0 * h) - qd[i]).abs() < 1e-7, "{name}: qd{} at {t}", i + 1);
            assert!(((qdp[i] - qdm[i]) / (2.0 * h) - qdd[i]).abs() < 1e-6, "{name}: qdd{} at {t}", i + 1);
        }
    }
    // The reported score is the trajectory's, and its condition number that of an SVD of the stack.
    let again = score(robot, &e.base, f, e.samples, e.criterion).unwrap();
    for (a, b) in [(again.condition, e.optimized.condition), (again.scaled_condition, e.optimized.scaled_condition)] {
        assert!((a - b).abs() <= 1e-9 * b, "{name}: {a} vs {b}");
    }
    let w = stacked_base_regressor(robot, &e.base, f, e.samples).unwrap();
    let sv = w.svd(false, false).singular_values;
    let svd_condition = sv.max() / sv.min();
    assert!((svd_condition - e.optimized.condition).abs() <= 1e-6 * svd_condition, "{name}: {svd_condition}");
}

#[test]
fn optimized_series_keep_the_limits_start_at_rest_and_lower_the_condition_number() {
    for (name, options) in [("double_pendulum.urdf", quick(3, 300)), ("puma560.toml", quick(3, 240))] {
        let r = robot(name);
        let e = optimize_excitation(&r, &options).unwrap();
        check_excitation(name, &r, &e);
        assert!(e.evaluations <= options.max_evaluations, "{name}: {} evaluations", e.evaluations);
        eprintln!(
            "{name}: L = {}, cond {:.4e} -> {:.4e} in {} evaluations, {:?}",
            options.harmonics, e.initial.condition, e.optimized.condition, e.evaluations, e.elapsed
        );
    }
}

#[test]
fn a_tree_with_prismatic_joints_is_excited_within_its_limits() {
    let options = TreeOptions { prismatic: 0.4, chain: 0.5, ..TreeOptions::default() };
    let r = random_tree(4, 3, options).unwrap();
    assert_eq!(r.joints().iter().filter(|j| j.kind == JointKind::Prismatic).count(), 2);
    let e = optimize_excitation(&r, &quick(3, 200)).unwrap();
    check_excitation("random tree", &r, &e);
    // The robot's velocity limits, else the defaults; prismatic joints take a fifth of the
    // rotational defaults, in m/s and m/s².
    for (j, w) in r.joints().iter().zip(&e.windows) {
        let unit = if j.kind == JointKind::Prismatic { 0.2 } else { 1.0 };
        let velocity = j.limits.and_then(|l| l.velocity).filter(|v| *v > 0.0).unwrap_or(DEFAULT_VELOCITY_LIMIT * unit);
        assert_eq!((w.velocity, w.acceleration), (velocity, DEFAULT_ACCELERATION_LIMIT * unit), "{}", j.name);
    }
}

#[test]
fn user_limits_are_kept_and_the_other_criteria_are_minimized() {
    // UR5: the URDF's velocity limits (3.15 rad/s) capped by the user's; a tighter acceleration.
    let r = robot("ur5.urdf");
    let options = ExcitationOptions {
        velocity_limit: Some(0.8),
        acceleration_limit: Some(2.0),
        criterion: Criterion::ScaledCondition,
        ..quick(2, 150)
    };
    let e = optimize_excitation(&r, &options).unwrap();
    assert!(e.windows.iter().all(|w| w.velocity == 0.8 && w.acceleration == 2.0));
    assert!(e.optimized.scaled_condition < e.initial.scaled_condition);
    check_excitation("ur5.urdf", &r, &e);
    let e = optimize_excitation(
        &robot("double_pendulum.urdf"),
        &ExcitationOptions { criterion: Criterion::LogDeterminant, ..quick(3, 200) },
    )
    .unwrap();
    assert!(
        e.optimized.log_determinant < e.initial.log_determinant && e.optimized.value == e.optimized.log_determinant
    );
    // Seeded: the same options give the same trajectory.
    let again = optimize_excitation(
        &robot("double_pendulum.urdf"),
        &ExcitationOptions { criterion: Criterion::LogDeterminant, ..quick(3, 200) },
    )
    .unwrap();
    assert_eq!(again.trajectory, e.trajectory);
}

/// The stacked torques `Y π` (the analysed set's columns) at the stack's samples.
fn stacked_torque(robot: &Robot, e: &Excitation, samples: usize) -> DVector<Real> {
    let n = robot.dof();
    let pi = standard_parameters(robot);
    let cols = e.base.columns();
    let mut data = RegressorData::new(robot);
    let mut tau = DVector::zeros(samples * n);
    for k in 0..samples {
        let (q, qd, qdd) = e.trajectory.state(k as Real * e.trajectory.period() / samples as Real);
        let y = regressor(robot, &mut data, &q, &qd, &qdd).unwrap();
        let t = y.columns(cols.start, cols.len()) * pi.rows(cols.start, cols.len());
        tau.rows_mut(k * n, n).copy_from(&t);
    }
    tau
}

#[test]
fn identification_on_an_optimized_trajectory_recovers_the_base_parameters() {
    for (name, set) in [("puma560.toml", ParameterSet::Inertial), ("double_pendulum.urdf", ParameterSet::All)] {
        let r = with_drives(&robot(name));
        let e = optimize_excitation(&r, &ExcitationOptions { parameters: set, ..quick(3, 200) }).unwrap();
        // More samples than the optimizer stacked, at other times.
        let samples = 257;
        let w = stacked_base_regressor(&r, &e.base, &e.trajectory, samples).unwrap();
        let tau = stacked_torque(&r, &e, samples);
        let want = e.base.base_values(standard_parameters(&r).as_slice()).unwrap();
        let got = least_squares(&w, &tau, r.dof(), &LeastSquaresOptions::default()).unwrap().parameters;
        let scale = want.norm();
        for (k, (g, t)) in got.iter().zip(want.iter()).enumerate() {
            let err = (g - t).abs() / t.abs().max(1e-3 * scale);
            assert!(err <= 1e-6, "{name}: {} = {g}, want {t} (relative error {err:e})", e.base.names()[k]);
        }
    }
}

#[test]
fn friction_runs_are_found_by_identify_friction_and_recover_the_friction() {
    let r = with_drives(&robot("puma560.toml"));
    let options = FrictionRunOptions { dt: 2e-3, speeds: 3, ..FrictionRunOptions::default() };
    let runs = friction_runs(&r, &options).unwrap();
    let tr = &runs.trajectory;
    let (samples, n) = (tr.len(), r.dof());
    // Within the limits; one joint moving at a time; at rest at the hold configuration at the ends.
    for k in 0..samples {
        let moving = (0..n).filter(|&i| tr.qd()[(k, i)] != 0.0 || tr.qdd()[(k, i)] != 0.0).count();
        assert!(moving <= 1, "sample {k}: {moving} joints move");
        for (i, w) in runs.windows.iter().enumerate() {
            let (q, qd, qdd) = (tr.q()[(k, i)], tr.qd()[(k, i)], tr.qdd()[(k, i)]);
            assert!(q >= w.lower - 1e-12 && q <= w.upper + 1e-12, "q{} = {q} at sample {k}", i + 1);
            assert!(qd.abs() <= w.velocity * (1.0 + 1e-12) && qdd.abs() <= w.acceleration * (1.0 + 1e-12));
        }
    }
    for k in [0, samples - 1] {
        for i in 0..n {
            assert!((tr.q()[(k, i)] - runs.hold[i]).abs() < 1e-9 && tr.qd()[(k, i)] == 0.0, "sample {k} joint {i}");
        }
    }
    // The positions integrate the velocities (trapezoidal rule, exact for linear velocities).
    for k in 1..samples {
        let dt = tr.time()[k] - tr.time()[k - 1];
        for i in 0..n {
            let step = 0.5 * (tr.qd()[(k, i)] + tr.qd()[(k - 1, i)]) * dt;
            assert!((tr.q()[(k, i)] - tr.q()[(k - 1, i)] - step).abs() < 1e-9, "sample {k} joint {i}");
        }
    }
    // τ from the runtime's inverse dynamics plus friction; the rigid-body torque known.
    let mut data = Data::new(&r);
    let (mut tau, mut rigid) = (DMatrix::zeros(samples, n), DMatrix::zeros(samples, n));
    for k in 0..samples {
        let row = |m: &DMatrix<Real>| m.row(k).iter().copied().collect::<Vec<_>>();
        let (q, qd, qdd) = (row(tr.q()), row(tr.qd()), row(tr.qdd()));
        let t = rnea::rnea(&r, &mut data, &q, &qd, &qdd).unwrap();
        for i in 0..n {
            let d = &r.joints()[i].drive;
            rigid[(k, i)] = t[i];
            tau[(k, i)] =
                t[i] + d.viscous_friction * qd[i] + d.coulomb_friction * qd[i].signum() * (qd[i] != 0.0) as u8 as Real;
        }
    }
    for (motion, tolerance) in [(JointMotion::Velocities(tr.qd()), 1e-9), (JointMotion::Positions(tr.q()), 1e-6)] {
        let log = FrictionLog { time: tr.time(), motion, tau: &tau, rigid_body_torque: Some(&rigid) };
        let friction = identify_friction(&log, &FrictionOptions::default()).unwrap();
        for (i, f) in friction.iter().enumerate() {
            let d = &r.joints()[i].drive;
            let (fv, fs) = (f.parameters.viscous, f.parameters.coulomb);
            assert!((fv - d.viscous_friction).abs() <= tolerance * d.viscous_friction, "joint {i}: FV {fv}");
            assert!((fs - d.coulomb_friction).abs() <= tolerance * d.coulomb_friction, "joint {i}: FS {fs}");
            // Every plateau is one interval, at its speed.
            let plateaus = &runs.joints[i].plateaus;
            assert_eq!(f.intervals.len(), plateaus.len(), "joint {i}");
            for (iv, p) in f.intervals.iter().zip(plateaus) {
                assert!((iv.mean_speed - p.speed).abs() < 1e-6 * p.speed.abs(), "joint {i}: {iv:?} vs {p:?}");
                assert!(iv.start_time >= p.start && iv.end_time <= p.end, "joint {i}: {iv:?} vs {p:?}");
            }
        }
    }
}

#[test]
fn bad_options_and_infeasible_limits_are_typed_errors() {
    let puma = robot("puma560.toml");
    let fails = |options: ExcitationOptions| optimize_excitation(&puma, &options).unwrap_err();
    let e = fails(ExcitationOptions { margin: 2.0, ..quick(2, 1) });
    assert!(matches!(e, ExcitationError::InfeasibleLimits { joint: 4, .. }), "{e:?}");
    assert!(e.to_string().starts_with("joint 5 \"q5\": its limits"), "{e}");
    for (options, option) in [
        (ExcitationOptions { harmonics: 1, ..quick(2, 1) }, "harmonics"),
        (ExcitationOptions { period: Real::NAN, ..quick(2, 1) }, "period"),
        (ExcitationOptions { margin: Real::INFINITY, ..quick(2, 1) }, "margin"),
        (ExcitationOptions { velocity_limit: Some(0.0), ..quick(2, 1) }, "velocity_limit"),
        (ExcitationOptions { acceleration_limit: Some(Real::NAN), ..quick(2, 1) }, "acceleration_limit"),
        (ExcitationOptions { samples: Some(4), ..quick(2, 1) }, "samples"),
        (ExcitationOptions { starts: 0, ..quick(2, 1) }, "starts"),
    ] {
        let e = fails(options);
        assert!(matches!(e, ExcitationError::InvalidOption { option: o, .. } if o == option), "{option}: {e:?}");
        assert!(e.to_string().contains(&format!("`{option}`")), "{e}");
    }
    // No moving joint: both joints of the double pendulum locked.
    let locked = load(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../robots/double_pendulum.urdf"),
        &LoadOptions { locks: vec![("joint1".into(), 0.0), ("joint2".into(), 0.0)], params: vec![] },
    )
    .unwrap();
    assert!(matches!(optimize_excitation(&locked, &quick(2, 1)), Err(ExcitationError::NoJoints { .. })));
    assert!(matches!(friction_runs(&locked, &FrictionRunOptions::default()), Err(ExcitationError::NoJoints { .. })));
    // Friction runs: a plateau too long for joint 5's range, a hold outside it, one speed.
    let e = friction_runs(&puma, &FrictionRunOptions { plateau: 200.0, ..FrictionRunOptions::default() }).unwrap_err();
    assert!(matches!(e, ExcitationError::RangeTooSmall { joint: 0, .. }), "{e:?}");
    assert!(e.to_string().starts_with("joint 1 \"q1\": the fastest plateau"), "{e}");
    let hold = Some(vec![0.0, 0.0, 0.0, 0.0, 3.0, 0.0]);
    let e = friction_runs(&puma, &FrictionRunOptions { hold, ..FrictionRunOptions::default() }).unwrap_err();
    assert!(matches!(e, ExcitationError::HoldOutOfRange { joint: 4, .. }), "{e:?}");
    let e = friction_runs(&puma, &FrictionRunOptions { speeds: 1, ..FrictionRunOptions::default() }).unwrap_err();
    assert!(matches!(e, ExcitationError::InvalidOption { option: "speeds", .. }), "{e:?}");
}
