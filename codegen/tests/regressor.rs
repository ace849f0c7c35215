//! The symbolic identification regressors `Y`, `Y_p`, `Y_β`, evaluated by the graph interpreter,
//! times the standard parameters, against the numeric runtime (recursive algorithms, an
//! independent derivation) on random states: the robot files, random trees with prismatic joints,
//! fixed joints mid-chain and oblique axes; with the robots' own parameters and with random ones
//! (the regressor depends on the geometry only).

use nalgebra::DVector;
use resgen_codegen::model::regressor::{
    RegressorDerivation, derive_regressor, parameter_count, parameter_names, standard_parameters,
};
use resgen_runtime::algorithms::{Data, rnea};
use resgen_runtime::model::JointKind;
use resgen_runtime::parse::{LoadOptions, load};
use resgen_runtime::rng::SplitMix64;
use resgen_runtime::sample_models::{TreeOptions, random_inertia, random_state, random_tree};
use resgen_runtime::{Dynamics, Robot, RuntimeDynamics};

fn robots() -> Vec<Robot> {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../robots/");
    let mut out = vec![];
    for f in ["ur5.urdf", "puma560.toml", "yumi_left.toml", "double_pendulum.urdf"] {
        out.push(load(format!("{dir}{f}"), &LoadOptions::default()).unwrap());
    }
    let locks = LoadOptions { locks: vec![("panda_finger_joint1".into(), 0.0)], ..LoadOptions::default() };
    out.push(load(format!("{dir}panda.urdf"), &locks).unwrap());
    for (n, seed) in [(1, 1), (4, 2), (7, 3)] {
        out.push(random_tree(n, seed, TreeOptions::default()).unwrap());
    }
    // What the set must cover.
    let joints = || out.iter().flat_map(|r| r.joints());
    assert!(joints().any(|j| j.kind == JointKind::Prismatic), "a prismatic joint");
    assert!(
        out.iter().any(|r| r.joints().iter().enumerate().any(|(i, j)| i > 0 && j.parent != Some(i - 1))),
        "a kinematic tree"
    );
    assert!(out.iter().any(|r| r.description().links.len() > r.dof() + 1), "fixed links merged mid-chain");
    assert!(joints().any(|j| j.axis.iter().filter(|a| a.abs() > 1e-6).count() > 1), "an oblique axis");
    out
}

/// The same robot with random link inertias and drives (the geometry unchanged).
fn randomized(robot: &Robot, seed: u64) -> Robot {
    let mut rng = SplitMix64::new(seed);
    let mut d = robot.description().clone();
    for l in &mut d.links {
        l.inertia = random_inertia(&mut rng);
    }
    for j in &mut d.joints {
        j.drive.rotor_inertia = rng.uniform(0.0, 0.5);
        j.drive.viscous_friction = rng.uniform(0.0, 2.0);
        j.drive.coulomb_friction = rng.uniform(0.0, 2.0);
    }
    d.build().unwrap()
}

fn inputs(d: &RegressorDerivation, q: &[f64], qd: &[f64], qdd: &[f64]) -> Vec<f64> {
    let mut v = vec![0.0; d.graph.var_count()];
    for i in 0..d.n {
        v[d.q[i].0 as usize] = q[i];
        v[d.qd[i].0 as usize] = qd[i];
        v[d.qdd[i].0 as usize] = qdd[i];
        v[d.qd_sign[i].0 as usize] = sign(qd[i]);
    }
    v
}

fn sign(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}

/// `m π` for a row-major `n × P` matrix of values.
fn times(m: &[f64], pi: &[f64]) -> Vec<f64> {
    m.chunks(pi.len()).map(|row| row.iter().zip(pi).map(|(a, b)| a * b).sum()).collect()
}

fn close(a: &[f64], b: &[f64], what: &str) {
    assert_eq!(a.len(), b.len(), "{what}: lengths");
    let scale = b.iter().fold(1.0f64, |m, x| m.max(x.abs()));
    for (i, (x, y)) in a.iter().zip(b).enumerate() {
        assert!((x - y).abs() <= 1e-10 * scale, "{what}[{i}]: regressor {x} vs runtime {y}");
    }
}

/// `Y π`, `Y_p π`, `Y_β π` of the derivation `d` (of a robot with `params`'s geometry) against the
/// runtime on `params`: `rnea + FV q̇ + FS sign(q̇)` (RNEA with the rotor inertias `IA`), and
/// `RuntimeDynamics`'s `p = M q̇` (`M` holding `diag IA`) and `β`.
fn check(d: &RegressorDerivation, params: &Robot, name: &str) {
    let n = d.n;
    let pi = standard_parameters(params);
    assert_eq!(pi.len(), d.params);
    let mut data = Data::new(params);
    let mut dynamics = RuntimeDynamics::new(params.clone());
    let mut rng = SplitMix64::new(11);
    for k in 0..6 {
        let (q, mut qd, qdd) = random_state(params, &mut rng);
        if k == 0 {
            // sign(0) = 0: joints at rest contribute no Coulomb friction.
            qd.iter_mut().step_by(2).for_each(|v| *v = 0.0);
        }
        let x = inputs(d, &q, &qd, &qdd);
        let ev = |e: &[resgen_codegen::ir::ExprId]| d.graph.eval(e, &x);
        let mut tau = rnea::rnea(params, &mut data, &q, &qd, &qdd).unwrap().clone();
        for (i, j) in params.joints().iter().enumerate() {
            tau[i] += j.drive.viscous_friction * qd[i] + j.drive.coulomb_friction * sign(qd[i]);
        }
        close(&times(&ev(&d.regressor), &pi), tau.as_slice(), &format!("{name} Y π"));
        let (mut p, mut beta) = (DVector::zeros(n), DVector::zeros(n));
        dynamics.residual_terms(&q, &qd, &mut p, &mut beta).unwrap();
        close(&times(&ev(&d.momentum_regressor), &pi), p.as_slice(), &format!("{name} Y_p π"));
        close(&times(&ev(&d.beta_regressor), &pi), beta.as_slice(), &format!("{name} Y_β π"));
        // The drive columns of Y_β and the friction columns of Y_p vanish.
        let bv = ev(&d.beta_regressor);
        let pv = ev(&d.momentum_regressor);
        for r in 0..n {
            assert!(bv[r * d.params + 10 * n..(r + 1) * d.params].iter().all(|&v| v == 0.0), "{name} Y_β drives");
            assert!(pv[r * d.params + 11 * n..(r + 1) * d.params].iter().all(|&v| v == 0.0), "{name} Y_p friction");
        }
    }
}

#[test]
fn regressor_times_the_standard_parameters_is_the_runtime_dynamics() {
    for robot in robots() {
        let d = derive_regressor(&robot);
        assert_eq!(d.params, parameter_count(&robot));
        check(&d, &robot, robot.name());
    }
}

#[test]
fn regressor_depends_on_the_geometry_only() {
    for (k, robot) in robots().iter().enumerate() {
        let d = derive_regressor(robot);
        for seed in 0..2 {
            let other = randomized(robot, 100 * k as u64 + seed);
            assert_ne!(standard_parameters(&other), standard_parameters(robot));
            check(&d, &other, &format!("{} randomized {seed}", robot.name()));
        }
    }
}

#[test]
fn names_follow_the_layout() {
    let robot = random_tree(2, 4, TreeOptions::default()).unwrap();
    let names = parameter_names(&robot);
    let want = "XX1 XY1 XZ1 YY1 YZ1 ZZ1 MX1 MY1 MZ1 M1 XX2 XY2 XZ2 YY2 YZ2 ZZ2 MX2 MY2 MZ2 M2 IA1 IA2 FV1 FV2 FS1 FS2";
    assert_eq!(names.join(" "), want);
    let pi = standard_parameters(&robot);
    let b = &robot.bodies()[1].inertia;
    assert_eq!(pi[10 + 1], b.i_o[(0, 1)]);
    assert_eq!(pi[10 + 7], b.h.y);
    assert_eq!(pi[19], b.mass);
    assert_eq!(pi[21], robot.joints()[1].drive.rotor_inertia);
    assert_eq!(pi[25], robot.joints()[1].drive.coulomb_friction);
}

#[test]
fn the_size_estimate_covers_the_regressor_and_elastic_parts() {
    use resgen_codegen::estimate::estimate;
    use resgen_codegen::{CrateOptions, base_regressor_options, generate, generate_elastic, generate_regressor};
    let options =
        CrateOptions { source_label: String::new(), runtime_path: String::new(), package: None, standalone: false };
    let root = std::path::PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../robots"));
    for file in ["ur5.urdf", "puma560.toml"] {
        let robot = load(root.join(file), &LoadOptions::default()).unwrap();
        let e = estimate(&robot);
        let plain = generate(&robot, &options).unwrap().lib_rs.len() as u64;
        let with = generate_regressor(&robot, &base_regressor_options(&robot).unwrap(), &options).unwrap();
        let with = with.lib_rs.len() as u64;
        assert!(with > plain);
        // The estimate with the part grows at least as much as the crate does.
        let (e0, e1) = (e.lib_rs_bytes as f64, e.with_parts(false, true).lib_rs_bytes as f64);
        assert!(
            e1 / e0 >= with as f64 / plain as f64,
            "{file}: estimate ×{} vs emitted ×{}",
            e1 / e0,
            with as f64 / plain as f64
        );
        assert!(with <= e.with_parts(false, true).lib_rs_bytes, "{file}: {with} bytes emitted");
    }
    let robot = load(root.join("ur5.urdf"), &LoadOptions::default()).unwrap();
    let e = estimate(&robot);
    let plain = generate(&robot, &options).unwrap().lib_rs.len() as f64;
    let elastic = resgen_runtime::parse::elastic::load(root.join("ur5.elastic.toml"), robot).unwrap();
    let model = resgen_runtime::model::elastic::ElasticModel::Complete;
    let with = generate_elastic(&elastic, model, &options).unwrap().lib_rs.len() as f64;
    assert!(e.with_parts(true, false).lib_rs_bytes as f64 / e.lib_rs_bytes as f64 >= with / plain);
}

#[test]
fn the_generator_lays_out_the_parameters_as_the_runtime_does() {
    use resgen_runtime::ident::{ParameterLayout, standard_parameters as runtime_parameters};
    for robot in robots() {
        let layout = ParameterLayout::new(&robot);
        assert_eq!(parameter_count(&robot), layout.len(), "{}", robot.name());
        assert_eq!(parameter_names(&robot), layout.names(), "{}", robot.name());
        let (a, b) = (standard_parameters(&robot), runtime_parameters(&robot));
        for (k, (x, y)) in a.iter().zip(b.iter()).enumerate() {
            assert!((x - y).abs() <= 1e-15 * (1.0 + y.abs()), "{}: {} = {x} vs {y}", robot.name(), layout.name(k));
        }
    }
}
