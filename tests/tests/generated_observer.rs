//! The residual observer emitted into a generated crate against the generic observers on the
//! numeric runtime, over a whole simulated run with a collision (≤ 1e-9), and the first-order
//! response of both to the contact.

use resgen_runtime::observers::energy::EnergyObserver;
use resgen_runtime::observers::momentum::{MomentumConfig, MomentumObserver};
use resgen_runtime::parse::{LoadOptions, load};
use resgen_runtime::sim::{Contact, Controller, Reference, Scenario, Sensors, simulate};
use resgen_runtime::spatial::Vec3;
use resgen_runtime::{Robot, RuntimeDynamics};
use resgen_tests::{GENERATED, robot_path};

fn robot(dir: &str) -> Robot {
    let g = GENERATED.iter().find(|g| g.dir == dir).expect("known crate");
    load(robot_path(g.file), &LoadOptions { locks: g.lock_list(), params: vec![] }).expect("robot")
}

#[test]
fn generated_observer_matches_the_generic_one_on_panda() {
    let robot = robot("panda");
    let n = robot.dof();
    let offset: Vec<f64> = robot.joints().iter().map(|j| j.limits.map_or(0.0, |l| 0.5 * (l.lower + l.upper))).collect();
    let contact = Contact {
        rise: 0.0,
        body: 4,
        point: Vec3::new(0.05, 0.02, 0.0),
        force: Vec3::new(10.0, 5.0, -12.0),
        start: 0.6,
        end: 0.9,
    };
    let scenario = Scenario {
        duration: 1.2,
        control_dt: 1e-3,
        substeps: 4,
        q0: offset.clone(),
        qd0: vec![0.2; n],
        reference: Reference::Sinusoid { offset, amplitude: vec![0.4; n], omega: vec![2.0; n] },
        controller: Controller::ComputedTorque { kp: vec![300.0; n], kd: vec![35.0; n] },
        contacts: vec![contact],
        faults: vec![],
        sensors: Sensors::default(),
        friction: true,
    };
    let log = simulate(&robot, &robot, &scenario).unwrap();
    let (k, ke) = (150.0, 80.0);
    let mut generic = MomentumObserver::new(MomentumConfig::from_robot(&robot, k, 1e-3, 0.0)).unwrap();
    let c = generic.config().clone();
    let mut energy = EnergyObserver::new(ke, 1e-3, c.discretization, c.friction.clone(), c.actuated.clone()).unwrap();
    let mut rt = RuntimeDynamics::new(robot.clone());
    let mut gen_obs = resgen_panda::ResidualObserver::new([k; 7], ke, 1e-3, true).unwrap();
    let (mut worst_r, mut worst_s, mut peak) = (0.0f64, 0.0f64, 0.0f64);
    for s in &log {
        let r = generic.step(&mut rt, &s.q, &s.qd, &s.tau, &[]).unwrap().clone();
        let sigma = energy.step(&mut rt, &s.q, &s.qd, &s.tau, &[], Some(generic.kinetic_energy())).unwrap();
        let arr = |v: &[f64]| -> [f64; 7] { v.try_into().unwrap() };
        assert!(gen_obs.step(&arr(&s.q), &arr(&s.qd), &arr(&s.tau)));
        for i in 0..n {
            worst_r = worst_r.max((gen_obs.residual()[i] - r[i]).abs());
            peak = peak.max(r[i].abs());
        }
        worst_s = worst_s.max((gen_obs.energy_residual() - sigma).abs());
    }
    eprintln!(
        "generated vs generic observer over {} samples: max |Δr| = {worst_r:.2e} (peak {peak:.2}), max |Δσ| = {worst_s:.2e}",
        log.len()
    );
    assert!(peak > 1.0, "the contact must excite the residual");
    assert!(worst_r <= 1e-9 && worst_s <= 1e-9);
    // Non-finite input: refused, state kept.
    let before = *gen_obs.residual();
    assert!(!gen_obs.step(&[f64::NAN; 7], &[0.0; 7], &[0.0; 7]));
    assert_eq!(*gen_obs.residual(), before);
}
