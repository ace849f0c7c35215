//! The symbolic elastic-joint derivation (kinetic energy of links and rotors, differentiated),
//! evaluated by the graph interpreter, against the numeric runtime (rotors as extra bodies of a
//! rigid tree, recursive algorithms) on random states: URDF arms with rotors, DH tables, random trees
//! with prismatic joints, fixed joints mid-chain, oblique axes and rotors placed off their joints.

use nalgebra::{DMatrix, DVector};
use resgen_codegen::model::elastic::{ElasticDerivation, derive_elastic};
use resgen_runtime::Robot;
use resgen_runtime::algorithms::elastic::{self, ElasticData};
use resgen_runtime::model::elastic::{ElasticJoint, ElasticModel, ElasticRobot, RotorPlacement};
use resgen_runtime::parse::{LoadOptions, load};
use resgen_runtime::rng::SplitMix64;
use resgen_runtime::sample_models::{TreeOptions, random_transform, random_tree};

fn random_elastic(robot: Robot, seed: u64) -> ElasticRobot {
    let mut rng = SplitMix64::new(seed);
    let params: Vec<(String, ElasticJoint)> = robot
        .joints()
        .iter()
        .enumerate()
        .map(|(i, j)| {
            let mut p = ElasticJoint::new(rng.uniform(100.0, 5000.0));
            p.damping = rng.uniform(0.0, 5.0);
            p.gear_ratio = rng.uniform(-120.0, 120.0);
            p.rotor_inertia = rng.uniform(1e-5, 1e-3);
            p.rotor_transverse_inertia = rng.uniform(1e-5, 1e-3);
            p.rotor_mass = rng.uniform(0.0, 1.0);
            if i % 3 == 1 {
                p.rotor = Some(RotorPlacement { link_x_rotor: random_transform(&mut rng), axis: rng.unit_vec3() });
            }
            (j.name.clone(), p)
        })
        .collect();
    ElasticRobot::new(robot, &params, "<test>").expect("elastic robot")
}

fn robots() -> Vec<ElasticRobot> {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../robots/");
    let ur5 = load(format!("{dir}ur5.urdf"), &LoadOptions::default()).unwrap();
    let mut out = vec![resgen_runtime::parse::elastic::load(format!("{dir}ur5.elastic.toml"), ur5).unwrap()];
    for (k, f) in ["puma560.toml", "yumi_left.toml"].iter().enumerate() {
        out.push(random_elastic(load(format!("{dir}{f}"), &LoadOptions::default()).unwrap(), k as u64));
    }
    for (n, seed) in [(1, 1), (4, 2), (7, 3)] {
        out.push(random_elastic(random_tree(n, seed, TreeOptions::default()).unwrap(), 10 + seed));
    }
    out
}

fn inputs(d: &ElasticDerivation, s: &[Vec<f64>; 6]) -> Vec<f64> {
    let mut v = vec![0.0; d.graph.var_count()];
    for (vars, x) in [&d.q, &d.qd, &d.qdd, &d.theta, &d.thetad, &d.thetadd].iter().zip(s) {
        for (var, value) in vars.iter().zip(x) {
            v[var.0 as usize] = *value;
        }
    }
    v
}

fn close(a: &[f64], b: &[f64], what: &str) {
    assert_eq!(a.len(), b.len(), "{what}: lengths");
    let scale = b.iter().fold(1.0f64, |m, x| m.max(x.abs()));
    for (i, (x, y)) in a.iter().zip(b).enumerate() {
        assert!((x - y).abs() <= 1e-10 * scale, "{what}[{i}]: symbolic {x} vs runtime {y}");
    }
}

#[test]
fn symbolic_elastic_quantities_match_the_runtime() {
    for robot in robots() {
        for model in [ElasticModel::Complete, ElasticModel::Spong] {
            let name = format!("{} {model:?}", robot.robot().name());
            let d = derive_elastic(&robot, model);
            let n = d.n;
            let mut data = ElasticData::new(&robot);
            let mut rng = SplitMix64::new(3);
            for _ in 0..4 {
                let s: [Vec<f64>; 6] = std::array::from_fn(|_| rng.vector(n, -1.5, 1.5));
                let [q, qd, qdd, th, thd, thdd] = &s;
                let x = inputs(&d, &s);
                let ev = |e: &[resgen_codegen::ir::ExprId]| d.graph.eval(e, &x);
                let m = elastic::mass_matrix(&robot, model, &mut data, q).unwrap().transpose();
                close(&ev(&d.mass_matrix), m.as_slice(), &format!("{name} M_full"));
                let c = elastic::coriolis_matrix(&robot, model, &mut data, q, qd, thd).unwrap().transpose();
                close(&ev(&d.coriolis_matrix), c.as_slice(), &format!("{name} S_full"));
                let xd = DVector::from_iterator(2 * n, qd.iter().chain(thd).copied());
                close(&ev(&d.coriolis_vector), (c.transpose() * &xd).as_slice(), &format!("{name} S ẋ"));
                let g = elastic::gravity(&robot, &mut data, q).unwrap().clone();
                close(&ev(&d.gravity), g.as_slice(), &format!("{name} g_full"));
                let mm = DMatrix::from_row_slice(2 * n, 2 * n, &ev(&d.mass_matrix));
                close(&ev(&d.momentum), (&mm * &xd).as_slice(), &format!("{name} p"));
                let tau = elastic::inverse_dynamics(&robot, model, &mut data, q, qd, qdd, th, thd, thdd).unwrap();
                close(&ev(&d.inverse_dynamics), tau.as_slice(), &format!("{name} tau_full"));
                close(&ev(&d.joint_torque), data.joint_torque.as_slice(), &format!("{name} τ_J"));
                let t = elastic::kinetic_energy(&robot, model, &mut data, q, qd, thd).unwrap();
                let u = elastic::potential_energy(&robot, &mut data, q, th).unwrap();
                let e =
                    ev(&[d.kinetic_energy, d.gravity_energy, d.elastic_energy, d.total_energy, d.link_kinetic_energy]);
                close(&[e[0], e[1] + e[2], e[3]], &[t, u, t + u], &format!("{name} energies"));
                let qd_only = DVector::from_iterator(2 * n, qd.iter().copied().chain(std::iter::repeat_n(0.0, n)));
                let t_q = 0.5 * qd_only.dot(&(&mm * &qd_only));
                close(&[e[4]], &[t_q], &format!("{name} T_q"));
                // β = g − ∂T/∂q from the momentum's time derivative: ṗ = 𝓜ẍ + 𝓜̇ẋ, and
                // 𝓜ẍ + 𝓢ẋ = ṗ − ∂T/∂x, so β = g + 𝓢ẋ − 𝓜̇ẋ with 𝓜̇ = 𝓢 + 𝓢ᵀ.
                let beta = &g - &c * &xd;
                close(&ev(&d.beta), beta.as_slice(), &format!("{name} β"));
            }
        }
    }
}
