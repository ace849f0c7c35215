//! The rotor inertia reflected on a joint (openSYMORO's `IA`, a DH table's `rotor_inertia ·
//! gear_ratio²`) enters the dynamics as openSYMORO's inverse dynamic model has it: `M_ii += IA_i`,
//! `τ_i += IA_i q̈_i`, `T += ½ IA_i q̇_i²`, the Coriolis matrix and gravity unchanged; the
//! Christoffel property `Ṁ = S + Sᵀ` still holds; and an elastic joint's rotor is not counted
//! twice (the link robot's `IA` is dropped with a warning).

use nalgebra::{DMatrix, DVector};
use resgen_runtime::algorithms::{Data, coriolis, crba, energy, rnea};
use resgen_runtime::model::elastic::{ElasticJoint, ElasticRobot};
use resgen_runtime::parse::{dh, par};
use resgen_runtime::rng::SplitMix64;
use resgen_runtime::sample_models::random_state;
use resgen_runtime::{Dynamics, Robot, RuntimeDynamics};

const IA: [f64; 2] = [0.05, 0.02];

fn planar_2r(ia: &str) -> Robot {
    let path = format!("{}/tests/par/planar2r.par", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap();
    assert!(text.contains("IA = {0,0}"));
    par::from_str(&text.replace("IA = {0,0}", ia), "planar2r.par", &[]).unwrap()
}

#[test]
fn ia_enters_the_inertia_matrix_the_inverse_dynamics_and_the_kinetic_energy() {
    let (bare, with) = (planar_2r("IA = {0,0}"), planar_2r("IA = {0.05, 0.02}"));
    assert_eq!(with.joints()[0].drive.rotor_inertia, IA[0]);
    let (mut d0, mut d1) = (Data::new(&bare), Data::new(&with));
    let mut rng = SplitMix64::new(5);
    for _ in 0..20 {
        let (q, qd, qdd) = random_state(&with, &mut rng);
        let m0 = crba::mass_matrix(&bare, &mut d0, &q).unwrap().clone();
        let m1 = crba::mass_matrix(&with, &mut d1, &q).unwrap().clone();
        let diag = DMatrix::from_diagonal(&DVector::from_column_slice(&IA));
        assert!((&m1 - &m0 - diag).amax() < 1e-14);
        let t0 = rnea::rnea(&bare, &mut d0, &q, &qd, &qdd).unwrap().clone();
        let t1 = rnea::rnea(&with, &mut d1, &q, &qd, &qdd).unwrap().clone();
        for i in 0..2 {
            assert!((t1[i] - t0[i] - IA[i] * qdd[i]).abs() < 1e-12, "τ_{i}");
        }
        // The rebuilt equation of motion: τ = M q̈ + S q̇ + g with the same S and g.
        let s0 = coriolis::coriolis_matrix(&bare, &mut d0, &q, &qd).unwrap().clone();
        let s1 = coriolis::coriolis_matrix(&with, &mut d1, &q, &qd).unwrap().clone();
        assert!((&s1 - &s0).amax() < 1e-14);
        let g1 = rnea::gravity(&with, &mut d1, &q).unwrap().clone();
        let (qdv, qddv) = (DVector::from_column_slice(&qd), DVector::from_column_slice(&qdd));
        assert!((&m1 * &qddv + &s1 * &qdv + &g1 - &t1).amax() < 1e-12);
        let e0 = energy::kinetic_energy(&bare, &mut d0, &q, &qd).unwrap();
        let e1 = energy::kinetic_energy(&with, &mut d1, &q, &qd).unwrap();
        let rotors = 0.5 * (IA[0] * qd[0] * qd[0] + IA[1] * qd[1] * qd[1]);
        assert!((e1 - e0 - rotors).abs() < 1e-13);
        assert!((e1 - 0.5 * qdv.dot(&(&m1 * &qdv))).abs() < 1e-12);
    }
}

#[test]
fn the_christoffel_property_holds_with_rotor_inertias() {
    let robot = planar_2r("IA = {0.05, 0.02}");
    let mut dynamics = RuntimeDynamics::new(robot.clone());
    let mut rng = SplitMix64::new(8);
    let (q, qd, _) = random_state(&robot, &mut rng);
    let h = 1e-6;
    let (mut mp, mut mm, mut s) = (DMatrix::zeros(2, 2), DMatrix::zeros(2, 2), DMatrix::zeros(2, 2));
    let shifted = |t: f64| -> Vec<f64> { q.iter().zip(&qd).map(|(a, b)| a + b * t).collect() };
    dynamics.mass_matrix(&shifted(h), &mut mp).unwrap();
    dynamics.mass_matrix(&shifted(-h), &mut mm).unwrap();
    dynamics.coriolis_matrix(&q, &qd, &mut s).unwrap();
    let m_dot = (mp - mm) / (2.0 * h);
    assert!((&m_dot - &s - s.transpose()).amax() < 1e-7);
}

#[test]
fn a_dh_rotor_is_reflected_through_its_gear() {
    let row = |extra: &str| {
        format!(
            "name = \"arm\"\nconvention = \"standard\"\n[[link]]\njoint = \"revolute\"\na = 0.3\nalpha = 0.0\nd = 0.0\n\
             mass = 1.0\ncom = [-0.15, 0.0, 0.0]\ninertia = [0.01, 0.01, 0.01, 0.0, 0.0, 0.0]\n{extra}"
        )
    };
    let bare = dh::from_str(&row(""), "arm.toml").unwrap();
    let geared = dh::from_str(&row("rotor_inertia = 2e-5\ngear_ratio = 100.0\n"), "arm.toml").unwrap();
    let (mut d0, mut d1) = (Data::new(&bare), Data::new(&geared));
    let m0 = crba::mass_matrix(&bare, &mut d0, &[0.3]).unwrap()[(0, 0)];
    let m1 = crba::mass_matrix(&geared, &mut d1, &[0.3]).unwrap()[(0, 0)];
    assert!((m1 - m0 - 2e-5 * 100.0 * 100.0).abs() < 1e-14, "{m1} vs {m0}");
    // An elastic row's rotor is the elastic model's (behind the spring): no IA on the link side.
    let elastic =
        dh::from_str(&row("rotor_inertia = 2e-5\ngear_ratio = 100.0\nstiffness = 1000.0\n"), "arm.toml").unwrap();
    assert_eq!(elastic.joints()[0].drive.rotor_inertia, 0.0);
}

#[test]
fn an_elastic_joint_does_not_count_its_rotor_twice() {
    let robot = planar_2r("IA = {0.05, 0.02}");
    let params: Vec<(String, ElasticJoint)> =
        robot.joints().iter().map(|j| (j.name.clone(), ElasticJoint::new(1000.0))).collect();
    let elastic = ElasticRobot::new(robot, &params, "arm.elastic.toml").unwrap();
    assert!(elastic.robot().joints().iter().all(|j| j.drive.rotor_inertia == 0.0));
    let said: Vec<String> = elastic.warnings().iter().map(|w| format!("{}: {}", w.element, w.message)).collect();
    assert_eq!(said.len(), 2, "{said:?}");
    assert!(said[0].contains("IA = 0.05") && said[0].contains("arm.elastic.toml"), "{said:?}");
}
