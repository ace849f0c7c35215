//! One fixed case per fault the properties found: finite inputs whose sums, products or squares
//! overflow, malformed settings that were accepted, a refused step that still moved the state, and
//! a panic. Each case failed before its fix.

use nalgebra::DMatrix;
use resgen_runtime::model::{Collision, Shape};
use resgen_runtime::observers::contact::{ContactError, ContactEstimator, LineOfAction};
use resgen_runtime::observers::energy::EnergyObserver;
use resgen_runtime::observers::momentum::{
    Discretization, DualBandwidth, MomentumConfig, MomentumObserver, wrench_torque,
};
use resgen_runtime::observers::particle_filter::{ContactParticleFilter, CpfConfig};
use resgen_runtime::observers::threshold::{Threshold, combined};
use resgen_runtime::observers::velocity::{
    ModelBounds, NumericalDifferentiator, VelocityEstimator, VelocityObserver, VelocityObserverConfig, theorem1_gain,
};
use resgen_runtime::observers::velocity_threshold::{JointThresholds, ModelTorque, VelocityBin, VelocityThresholds};
use resgen_runtime::spatial::{Transform, Vec3, rot_axis};

use super::*;

const MAX: f64 = f64::MAX;

fn is_non_finite(e: &ObserverError) -> bool {
    matches!(e, ObserverError::NonFinite { .. })
}

#[test]
fn momentum_refuses_a_torque_sum_that_overflows() {
    let (_, mut d) = robot(2, 0);
    let mut obs = MomentumObserver::new(MomentumConfig::new(2, 50.0, 1e-3)).unwrap();
    let mut twin = obs.clone();
    let (q, qd) = ([0.1, 0.2], [0.0; 2]);
    obs.step(&mut d, &q, &qd, &[1.0, 2.0], &[]).unwrap();
    twin.step(&mut d, &q, &qd, &[1.0, 2.0], &[]).unwrap();
    let e = obs.step(&mut d, &q, &qd, &[MAX, 0.0], &[MAX, 0.0]).unwrap_err();
    assert!(is_non_finite(&e), "{e}");
    let r = obs.step(&mut d, &q, &qd, &[1.0, 2.0], &[]).unwrap().clone();
    assert_eq!(r, *twin.step(&mut d, &q, &qd, &[1.0, 2.0], &[]).unwrap());
}

#[test]
fn momentum_euler_integral_that_overflows_is_refused() {
    let (_, mut d) = robot(2, 0);
    let mut cfg = MomentumConfig::new(2, 0.5, 1.0);
    cfg.discretization = Discretization::Euler;
    let mut obs = MomentumObserver::new(cfg).unwrap();
    let refused = (0..10).find(|_| obs.step(&mut d, &[0.0; 2], &[0.0; 2], &[1e308, 0.0], &[]).is_err());
    assert!(refused.is_some(), "the integral reached {}", obs.residual());
    assert!(obs.residual().iter().all(|v| v.is_finite()));
}

#[test]
fn dual_bandwidth_steps_neither_observer_when_one_overflows() {
    let (_, mut d) = robot(2, 0);
    let mut cfg = MomentumConfig::new(2, 1.0, 1e-3);
    cfg.discretization = Discretization::Euler;
    let mut dual = DualBandwidth::new(&cfg, 1.0, 1e306).unwrap();
    dual.step(&mut d, &[0.0; 2], &[0.0; 2], &[1e6; 2], &[]).unwrap();
    assert!(dual.step(&mut d, &[0.0; 2], &[0.0; 2], &[1e6; 2], &[]).is_err());
    assert_eq!(dual.low.residual().as_slice(), &[0.0; 2], "the low-bandwidth observer was stepped alone");
}

#[test]
fn transient_ratio_of_huge_residuals_is_a_number() {
    let (_, mut d) = robot(2, 0);
    let mut dual = DualBandwidth::new(&MomentumConfig::new(2, 1.0, 1e-3), 10.0, 1000.0).unwrap();
    for _ in 0..3 {
        dual.step(&mut d, &[0.0; 2], &[0.0; 2], &[1e200, 1e200], &[]).unwrap();
    }
    let ratio = dual.transient_ratio(1e-9);
    assert!(ratio.is_finite() && ratio > 0.0, "{ratio}");
}

#[test]
fn energy_refuses_a_motor_power_that_overflows_and_names_a_bad_kinetic_energy() {
    let (_, mut d) = robot(2, 0);
    let mut obs =
        EnergyObserver::new(10.0, 1e-3, Discretization::Exact, vec![Friction::NONE; 2], vec![true; 2]).unwrap();
    obs.step(&mut d, &[0.0; 2], &[1e200; 2], &[1e200; 2], &[], Some(0.0)).unwrap();
    let e = obs.step(&mut d, &[0.0; 2], &[1e200; 2], &[1e200; 2], &[], Some(0.0)).unwrap_err();
    assert!(is_non_finite(&e), "{e}");
    assert_eq!(obs.residual(), 0.0);
    let e = obs.step(&mut d, &[0.0; 2], &[0.0; 2], &[0.0; 2], &[], Some(f64::NAN)).unwrap_err();
    assert_eq!(e, ObserverError::NonFinite { input: "kinetic_energy", index: 0 });
}

#[test]
fn non_finite_friction_is_refused_by_every_observer() {
    let bad = Friction { viscous: f64::NAN, coulomb: 0.1, smoothing: 0.0 };
    let mut cfg = MomentumConfig::new(2, 50.0, 1e-3);
    cfg.friction[1] = bad;
    assert!(MomentumObserver::new(cfg.clone()).is_err());
    assert!(ModelTorque::new(&cfg).is_err());
    assert!(EnergyObserver::new(10.0, 1e-3, Discretization::Exact, cfg.friction.clone(), vec![true; 2]).is_err());
    let mut vcfg = VelocityObserverConfig::new(2, 50.0, 1e-3);
    vcfg.friction[0] = Friction { viscous: -1.0, ..Friction::NONE };
    assert!(VelocityObserver::new(vcfg).is_err());
}

#[test]
fn wrench_torque_refuses_a_non_finite_point() {
    let (_, mut d) = robot(2, 0);
    let (mut jac, mut out) = (DMatrix::zeros(6, 2), [0.0; 2]);
    let (f, m) = (Vec3::new(1.0, 0.0, 0.0), Vec3::zeros());
    let e =
        wrench_torque(&mut d, 1, &Vec3::new(f64::NAN, 0.0, 0.0), &[0.0; 2], &f, &m, &mut jac, &mut out).unwrap_err();
    assert_eq!(e, ObserverError::NonFinite { input: "point", index: 0 });
}

#[test]
fn model_torque_refuses_a_torque_sum_that_overflows() {
    let mut hh = ModelTorque::new(&MomentumConfig::new(2, 50.0, 1e-3)).unwrap();
    hh.step(&[0.0; 2], &[0.0; 2], &[1.0; 2], &[]).unwrap();
    let mut twin = hh.clone();
    assert!(hh.step(&[0.0; 2], &[0.0; 2], &[MAX; 2], &[MAX; 2]).is_err());
    let h = hh.step(&[0.0; 2], &[0.0; 2], &[1.0; 2], &[]).unwrap().to_vec();
    assert_eq!(h, twin.step(&[0.0; 2], &[0.0; 2], &[1.0; 2], &[]).unwrap());
}

#[test]
fn velocity_detector_refuses_a_compensated_residual_that_overflows() {
    let bin = VelocityBin { fme: 0.0, slope: 0.0, lower: -1.0, upper: 1.0, samples: 100 };
    let joint = JointThresholds::new(50.0, -1.0, 0.1, -5, vec![bin; 10]).unwrap();
    let th = VelocityThresholds::new(1e-3, Discretization::Exact, false, vec![joint]).unwrap();
    let mut det = th.detector();
    assert!(det.step(&[1e308], &[0.0], &[1e308]).is_err());
    assert_eq!(det.compensated(), &[0.0]);
    assert_eq!(det.step(&[0.5], &[0.0], &[0.0]).unwrap(), &[false]);
}

#[test]
fn differentiator_refuses_a_jump_that_overflows_and_a_non_finite_torque() {
    let (_, mut d) = robot(1, 0);
    let mut diff = NumericalDifferentiator::new(1, 1e-3, None).unwrap();
    diff.step_positions(&[0.0]).unwrap();
    assert!(diff.step_positions(&[1e306]).is_err());
    assert_eq!(diff.estimate().as_slice(), &[0.0]);
    let e = diff.step(&mut d, &[0.0], &[f64::NAN]).unwrap_err();
    assert_eq!(e, ObserverError::NonFinite { input: "tau_m", index: 0 });
}

#[test]
fn model_bounds_of_a_robot_without_joints_is_an_error_not_a_panic() {
    let (robot, mut d) = robot(0, 0);
    assert!(ModelBounds::sample(&mut d, &robot, 3, 1).is_err());
    let (robot, mut d) = super::robot(2, 0);
    let b = ModelBounds::sample(&mut d, &robot, 3, 1).unwrap();
    assert!(theorem1_gain(&b, MAX, 1.0).is_err(), "an overflowing gain is refused");
}

#[test]
fn velocity_observer_refuses_a_sample_time_its_weights_overflow_on() {
    let e = VelocityObserver::new(VelocityObserverConfig::new(1, 1000.0, MAX)).unwrap_err();
    assert!(is_non_finite(&e), "{e}");
    let (_, mut d) = robot(2, 0);
    let mut obs = VelocityObserver::new(VelocityObserverConfig::new(2, 1e300, 1e-3)).unwrap();
    obs.step(&mut d, &[1e10, 0.0], &[0.0; 2]).unwrap();
    assert!(obs.z_into(&mut [0.0; 2]).is_err(), "z = x − k₀ q overflows");
}

#[test]
fn thresholds_are_fail_safe_and_checked() {
    let th = Threshold::Constant(vec![0.5, 0.5]);
    assert!(th.exceeded(&[f64::NAN, 0.0], 0, 0.0), "a NaN residual hides no collision");
    assert!(!th.exceeded(&[0.4, 0.0], 0, 0.0));
    assert!(combined(&[1.0, 0.0], &th, f64::NAN, 1.0, 0.0));
    assert!(th.check(2).is_ok() && th.check(3).is_err());
    assert!(Threshold::Constant(vec![f64::NAN, 0.5]).check(2).is_err());
    let exp = Threshold::Exponential { amplitude: vec![1.0], b: 800.0, c: 30.0, floor: vec![0.1] };
    assert!(exp.check(1).is_err(), "a peak e^800 overflows");
}

#[test]
fn contact_chain_refuses_a_residual_whose_normal_equations_overflow() {
    let (_, mut d) = robot(2, 0);
    let mut est = ContactEstimator::new(2);
    let e = est.wrench(&mut d, 1, &[0.1, 0.2], &[1e200, 0.0]).unwrap_err();
    assert!(matches!(e, ContactError::Input(ObserverError::NonFinite { .. })), "{e}");
    assert!(est.wrench(&mut d, 1, &[0.1, 0.2], &[1.0, 0.5]).is_ok());
}

#[test]
fn a_huge_wrench_has_a_line_of_action_and_one_beyond_f64_is_refused() {
    let x = Transform::identity();
    let line = LineOfAction::from_wrench(&Vec3::new(1e200, 0.0, 0.0), &Vec3::new(0.0, 1e200, 0.0), &x, 0.0).unwrap();
    assert!((line.foot_world - Vec3::new(0.0, 0.0, 1.0)).norm() < 1e-12, "{line:?}");
    let far = LineOfAction::from_wrench(&Vec3::new(1e-10, 0.0, 0.0), &Vec3::new(0.0, MAX, 0.0), &x, 0.0);
    assert!(matches!(far, Err(ContactError::Input(_))), "{far:?}");
}

fn sphere(radius: f64) -> Collision {
    Collision { link: "body".into(), body_x_shape: Transform::identity(), shape: Shape::Sphere { radius } }
}

#[test]
fn invalid_shapes_and_inverse_settings_are_refused() {
    let (_, mut d) = robot(2, 0);
    let mut est = ContactEstimator::new(2);
    let e = est.localize(&mut d, 1, &[sphere(0.05), sphere(f64::NAN)], &[0.1, 0.2], &[1.0, 0.5]).unwrap_err();
    assert_eq!(e, ContactError::InvalidShape { index: 1 });
    assert!(ContactParticleFilter::new(2, 1, &[sphere(-1.0)], CpfConfig::new(2, 0.1)).is_err());
    let mut cfg = CpfConfig::new(2, 0.1);
    cfg.inverse.rank_tolerance = f64::NAN;
    assert!(matches!(ContactParticleFilter::new(2, 1, &[sphere(0.05)], cfg), Err(ContactError::Config(_))));
}

#[test]
fn a_refused_particle_filter_update_moves_no_particle() {
    let (_, mut d) = robot(2, 0);
    let mut pf = ContactParticleFilter::new(2, 1, &[sphere(0.05)], CpfConfig::new(2, 0.1)).unwrap();
    pf.initialize(&Vec3::new(0.05, 0.0, 0.0)).unwrap();
    let mut twin = pf.clone();
    assert!(pf.update(&mut d, &[0.1, 0.2], &[1e200, 0.0]).is_err());
    let (q, r) = ([0.1, 0.2], [1.0, 0.5]);
    assert_eq!(pf.update(&mut d, &q, &r).unwrap(), twin.update(&mut d, &q, &r).unwrap());
}

#[test]
fn a_particle_filter_center_too_far_for_the_projection_is_refused() {
    let mut c = sphere(0.05);
    c.shape = Shape::Box { size: Vec3::new(0.1, 0.1, 0.1) };
    c.body_x_shape = Transform::new(rot_axis(&Vec3::new(1.0, 1.0, 1.0).normalize(), 0.7), Vec3::zeros());
    let mut pf = ContactParticleFilter::new(2, 1, &[c], CpfConfig::new(2, 0.1)).unwrap();
    assert!(pf.initialize(&Vec3::new(MAX, MAX, MAX)).is_err());
    assert!(!pf.is_initialized());
}
