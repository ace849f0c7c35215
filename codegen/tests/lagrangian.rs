//! Dynamics derived from a Lagrangian model file against independent computations: the numeric
//! rigid-body runtime for a 2R planar arm and a 3R anthropomorphic arm written out as T and U, the
//! textbook cart-pole, the skew symmetry of Ṁ − 2S by finite differences, and the errors.

use resgen_codegen::model::lagrangian::{LagrangianDeriveError, LagrangianValues, derive_lagrangian};
use resgen_runtime::algorithms::{coriolis, crba, energy, rnea};
use resgen_runtime::parse::{dh, lagrangian};
use resgen_runtime::rng::SplitMix64;
use resgen_runtime::{Data, Robot};

/// 2R planar arm (Siciliano et al. 2009, §7.3.2): links of length l, CoM at lc from the joint,
/// inertia I about the CoM's normal to the plane, gravity along −y.
const ARM_2R_DH: &str = r#"
name = "arm2r"
convention = "standard"
gravity = [0.0, -9.81, 0.0]
[[link]]
joint = "revolute"
a = 0.9
alpha = 0.0
d = 0.0
mass = 3.2
com = [-0.45, 0.0, 0.0]
inertia = [0.05, 0.21, 0.27, 0.0, 0.0, 0.0]
[[link]]
joint = "revolute"
a = 0.7
alpha = 0.0
d = 0.0
mass = 1.7
com = [-0.4, 0.0, 0.0]
inertia = [0.03, 0.09, 0.11, 0.0, 0.0, 0.0]
"#;

const ARM_2R: &str = r#"
kind = "lagrangian"
name = "arm2r"
coordinates = ["q1", "q2"]
[parameters]
m1 = 3.2
m2 = 1.7
l1 = 0.9
lc1 = 0.45
lc2 = 0.3
I1 = 0.27
I2 = 0.11
g0 = 9.81
[energy]
kinetic = "0.5*(m1*lc1^2 + I1)*q1_dot^2 + 0.5*m2*(l1^2*q1_dot^2 + lc2^2*(q1_dot + q2_dot)^2 + 2*l1*lc2*cos(q2)*q1_dot*(q1_dot + q2_dot)) + 0.5*I2*(q1_dot + q2_dot)^2"
potential = "g0*(m1*lc1*sin(q1) + m2*(l1*sin(q1) + lc2*sin(q1 + q2)))"
"#;

/// 3R anthropomorphic arm (Siciliano et al. 2009, §2.9.4): a vertical axis, then two parallel
/// horizontal ones; link 1's CoM on the vertical axis, links 2 and 3 with their CoMs on the link
/// and principal inertias (A, B, C) in their DH frames.
const ARM_3R_DH: &str = r#"
name = "arm3r"
convention = "standard"
gravity = [0.0, 0.0, -9.81]
[[link]]
joint = "revolute"
a = 0.0
alpha = 1.5707963267948966
d = 0.6
mass = 4.0
com = [0.0, 0.0, 0.0]
inertia = [0.07, 0.35, 0.08, 0.0, 0.0, 0.0]
[[link]]
joint = "revolute"
a = 0.8
alpha = 0.0
d = 0.0
mass = 2.5
com = [-0.45, 0.0, 0.0]
inertia = [0.02, 0.13, 0.15, 0.0, 0.0, 0.0]
[[link]]
joint = "revolute"
a = 0.6
alpha = 0.0
d = 0.0
mass = 1.2
com = [-0.35, 0.0, 0.0]
inertia = [0.01, 0.04, 0.05, 0.0, 0.0, 0.0]
"#;

const ARM_3R: &str = r#"
kind = "lagrangian"
name = "arm3r"
coordinates = ["q1", "q2", "q3"]
[parameters]
m1 = 4.0
m2 = 2.5
m3 = 1.2
d1 = 0.6
l2 = 0.8
lc2 = 0.35
lc3 = 0.25
I1 = 0.35
A2 = 0.02
B2 = 0.13
C2 = 0.15
A3 = 0.01
B3 = 0.04
C3 = 0.05
g0 = 9.81
[energy]
kinetic = "0.5*I1*q1_dot^2 + 0.5*m2*(lc2^2*q2_dot^2 + (lc2*cos(q2))^2*q1_dot^2) + 0.5*(A2*sin(q2)^2 + B2*cos(q2)^2)*q1_dot^2 + 0.5*C2*q2_dot^2 + 0.5*m3*((l2*sin(q2)*q2_dot + lc3*sin(q2 + q3)*(q2_dot + q3_dot))^2 + (l2*cos(q2)*q2_dot + lc3*cos(q2 + q3)*(q2_dot + q3_dot))^2 + (l2*cos(q2) + lc3*cos(q2 + q3))^2*q1_dot^2) + 0.5*(A3*sin(q2 + q3)^2 + B3*cos(q2 + q3)^2)*q1_dot^2 + 0.5*C3*(q2_dot + q3_dot)^2"
potential = "g0*(m1*d1 + m2*(d1 + lc2*sin(q2)) + m3*(d1 + l2*sin(q2) + lc3*sin(q2 + q3)))"
"#;

const CART_POLE: &str = r#"
kind = "lagrangian"
name = "cart_pole"
coordinates = ["x", "theta"]
[parameters]
M = 1.0
m = 0.2
l = 0.5
g0 = 9.81
[energy]
kinetic = "0.5*(M + m)*x_dot^2 + m*l*x_dot*theta_dot*cos(theta) + 0.5*m*l^2*theta_dot^2"
potential = "m*g0*l*cos(theta)"
"#;

/// A state `(q, q̇, q̈)`.
#[derive(Debug)]
struct State {
    q: Vec<f64>,
    qd: Vec<f64>,
    qdd: Vec<f64>,
}

/// The rigid runtime's values (recursive algorithms: CRBA, RNEA, Christoffel matrix, energies).
#[allow(non_snake_case)]
struct Rigid {
    M: Vec<Vec<f64>>,
    C: Vec<Vec<f64>>,
    c: Vec<f64>,
    g: Vec<f64>,
    tau: Vec<f64>,
    kinetic_energy: f64,
    potential_energy: f64,
}

fn rows(m: &nalgebra::DMatrix<f64>) -> Vec<Vec<f64>> {
    (0..m.nrows()).map(|i| m.row(i).iter().copied().collect()).collect()
}

fn evaluate(robot: &Robot, data: &mut Data, s: &State) -> Result<Rigid, resgen_runtime::dynamics::DimensionError> {
    let m = rows(crba::mass_matrix(robot, data, &s.q)?);
    let cm = coriolis::coriolis_matrix(robot, data, &s.q, &s.qd)?.clone();
    let c: Vec<f64> = (&cm * nalgebra::DVector::from_column_slice(&s.qd)).iter().copied().collect();
    let g: Vec<f64> = rnea::gravity(robot, data, &s.q)?.iter().copied().collect();
    let tau: Vec<f64> = rnea::rnea(robot, data, &s.q, &s.qd, &s.qdd)?.iter().copied().collect();
    let kinetic_energy = energy::kinetic_energy(robot, data, &s.q, &s.qd)?;
    let potential_energy = energy::potential_energy(robot, data, &s.q)?;
    Ok(Rigid { M: m, C: rows(&cm), c, g, tau, kinetic_energy, potential_energy })
}

fn model(text: &str) -> lagrangian::LagrangianModel {
    lagrangian::from_str(text, "model.toml").unwrap()
}

fn state(rng: &mut SplitMix64, n: usize) -> State {
    State { q: rng.vector(n, -3.0, 3.0), qd: rng.vector(n, -2.0, 2.0), qdd: rng.vector(n, -4.0, 4.0) }
}

fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max)
}

fn flat(m: &[Vec<f64>]) -> Vec<f64> {
    m.concat()
}

/// Worst absolute difference between the Lagrangian derivation and the rigid runtime over seeded
/// states, for M, S, S q̇, g, τ, T, U.
fn agreement(model_text: &str, dh_text: &str, seed: u64) -> f64 {
    let robot: Robot = dh::from_str(dh_text, "robot.toml").unwrap();
    let model = model(model_text);
    let d = derive_lagrangian(&model).unwrap();
    assert_eq!(d.n, robot.dof());
    let mut data = Data::new(&robot);
    let mut rng = SplitMix64::new(seed);
    let mut worst: f64 = 0.0;
    for _ in 0..50 {
        let s = state(&mut rng, d.n);
        let rigid = evaluate(&robot, &mut data, &s).unwrap();
        let lag = d.evaluate(&s.q, &s.qd, &s.qdd);
        for (name, a, b) in [
            ("M", flat(&lag.M), flat(&rigid.M)),
            ("C", flat(&lag.C), flat(&rigid.C)),
            ("c", lag.c.clone(), rigid.c.clone()),
            ("g", lag.g.clone(), rigid.g.clone()),
            ("tau", lag.tau.clone(), rigid.tau.clone()),
            ("T", vec![lag.kinetic_energy], vec![rigid.kinetic_energy]),
            ("U", vec![lag.potential_energy], vec![rigid.potential_energy]),
        ] {
            let e = max_diff(&a, &b);
            assert!(e <= 1e-10, "{name} differs by {e:e} at {s:?}: {a:?} vs {b:?}");
            worst = worst.max(e);
        }
    }
    worst
}

#[test]
fn arm_2r_agrees_with_the_rigid_runtime() {
    let worst = agreement(ARM_2R, ARM_2R_DH, 11);
    eprintln!("2R arm: worst |Lagrangian − rigid| = {worst:e}");
}

#[test]
fn arm_3r_agrees_with_the_rigid_runtime() {
    let worst = agreement(ARM_3R, ARM_3R_DH, 12);
    eprintln!("3R arm: worst |Lagrangian − rigid| = {worst:e}");
}

#[test]
fn a_wrong_energy_is_caught_by_the_comparison() {
    // The same 2R model with lc2 misstated: the comparison must see it.
    let wrong = ARM_2R.replace("lc2 = 0.3", "lc2 = 0.31");
    let robot: Robot = dh::from_str(ARM_2R_DH, "robot.toml").unwrap();
    let d = derive_lagrangian(&model(&wrong)).unwrap();
    let s = State { q: vec![0.3, 0.4], qd: vec![0.5, -0.6], qdd: vec![0.7, 0.8] };
    let rigid = evaluate(&robot, &mut Data::new(&robot), &s).unwrap();
    assert!(max_diff(&flat(&d.evaluate(&s.q, &s.qd, &s.qdd).M), &flat(&rigid.M)) > 1e-3);
}

#[test]
fn cart_pole_matches_its_closed_form() {
    let d = derive_lagrangian(&model(CART_POLE)).unwrap();
    let (mc, m, l, g0) = (1.0, 0.2, 0.5, 9.81);
    let mut rng = SplitMix64::new(13);
    let mut worst: f64 = 0.0;
    for _ in 0..50 {
        let s = state(&mut rng, 2);
        let (th, xd, thd) = (s.q[1], s.qd[0], s.qd[1]);
        let mm = [mc + m, m * l * th.cos(), m * l * th.cos(), m * l * l];
        let c = [-m * l * th.sin() * thd * thd, 0.0];
        let g = [0.0, -m * g0 * l * th.sin()];
        // Christoffel matrix: S = [[0, −m l sinθ θ̇], [0, 0]].
        let sm = [0.0, -m * l * th.sin() * thd, 0.0, 0.0];
        let tau: Vec<f64> = (0..2).map(|i| mm[2 * i] * s.qdd[0] + mm[2 * i + 1] * s.qdd[1] + c[i] + g[i]).collect();
        let t = 0.5 * (mc + m) * xd * xd + m * l * xd * thd * th.cos() + 0.5 * m * l * l * thd * thd;
        let v = d.evaluate(&s.q, &s.qd, &s.qdd);
        for (a, b) in [
            (flat(&v.M), mm.to_vec()),
            (flat(&v.C), sm.to_vec()),
            (v.c.clone(), c.to_vec()),
            (v.g.clone(), g.to_vec()),
            (v.tau.clone(), tau),
            (vec![v.kinetic_energy, v.potential_energy], vec![t, m * g0 * l * th.cos()]),
        ] {
            let e = max_diff(&a, &b);
            assert!(e <= 1e-12, "{a:?} vs {b:?}");
            worst = worst.max(e);
        }
    }
    eprintln!("cart-pole: worst |derived − closed form| = {worst:e}");
}

/// `Ṁ − 2S` is skew-symmetric, with `Ṁ` by central differences of `M` along `q̇`.
#[test]
fn mdot_minus_2s_is_skew() {
    for text in [ARM_2R, ARM_3R, CART_POLE] {
        let d = derive_lagrangian(&model(text)).unwrap();
        let n = d.n;
        let mut rng = SplitMix64::new(14);
        for _ in 0..20 {
            let s = state(&mut rng, n);
            let h = 1e-6;
            let at = |t: f64| -> LagrangianValues {
                let q: Vec<f64> = s.q.iter().zip(&s.qd).map(|(q, v)| q + t * v).collect();
                d.evaluate(&q, &s.qd, &s.qdd)
            };
            let (plus, minus, here) = (at(h), at(-h), at(0.0));
            let mut worst: f64 = 0.0;
            for i in 0..n {
                for j in 0..n {
                    let nij = (plus.M[i][j] - minus.M[i][j]) / (2.0 * h) - 2.0 * here.C[i][j];
                    let nji = (plus.M[j][i] - minus.M[j][i]) / (2.0 * h) - 2.0 * here.C[j][i];
                    worst = worst.max((nij + nji).abs());
                }
            }
            assert!(worst <= 1e-7, "N + Nᵀ = {worst:e}");
        }
    }
}

/// The lowered graph gives the values of the parsed expressions (the AST's own evaluator), also
/// for powers, quotients by parameters, constant functions and integer multiples inside sin/cos.
#[test]
fn lowering_preserves_values() {
    let text = r#"
kind = "lagrangian"
name = "forms"
coordinates = ["a", "b"]
[parameters]
k = 2.0
[energy]
kinetic = "(1 + sin(a)^2/k)*a_dot^2/2 + cos(2*a - 3*b + 0.3)*a_dot*b_dot/(4*k) + (3 + sqrt(k) + exp(-k) + tan(0.2))*b_dot^2 + (a^3 - b^2)^2*b_dot^2/100"
potential = "k^3*cos(-b) + sin(a - b)^3 - 2*cos(b + 2*a)/k^-1 + a^0"
"#;
    let m = model(text);
    let d = derive_lagrangian(&m).unwrap();
    let p = m.parameter_values();
    let mut rng = SplitMix64::new(15);
    for _ in 0..50 {
        let s = state(&mut rng, 2);
        let v = d.evaluate(&s.q, &s.qd, &s.qdd);
        let t = m.kinetic.eval(&p, &s.q, &s.qd);
        let u = m.potential.eval(&p, &s.q, &s.qd);
        assert!((v.kinetic_energy - t).abs() <= 1e-12 * t.abs().max(1.0), "{} vs {t}", v.kinetic_energy);
        assert!((v.potential_energy - u).abs() <= 1e-12 * u.abs().max(1.0), "{} vs {u}", v.potential_energy);
    }
}

fn derive_error(kinetic: &str, potential: &str) -> LagrangianDeriveError {
    let text = format!(
        "kind = \"lagrangian\"\nname = \"t\"\ncoordinates = [\"x\", \"theta\"]\n[parameters]\nm = 2.0\n[energy]\nkinetic = {kinetic:?}\npotential = {potential:?}\n"
    );
    derive_lagrangian(&model(&text)).unwrap_err()
}

#[test]
fn unsupported_forms_name_the_key_and_column() {
    let cases = [
        ("0.5*m*x_dot^2/x", "0", "energy.kinetic", 14, "division by an expression"),
        ("0.5*m*x_dot^2", "sqrt(x)", "energy.potential", 1, "sqrt(…) of an expression"),
        ("0.5*m*x_dot^2", "m*sin(x*theta)", "energy.potential", 7, "integer combination of the coordinates"),
        ("0.5*m*x_dot^2*cos(x_dot)", "0", "energy.kinetic", 19, "no velocities"),
        ("0.5*m*x_dot^2", "x^0.5", "energy.potential", 3, "integer exponent"),
        ("0.5*m*x_dot^2", "x^theta", "energy.potential", 3, "the exponent must be numbers and parameters"),
        ("0.5*m*x_dot^2", "cos(0.5*theta)", "energy.potential", 5, "integers from -16 to 16"),
        ("0.5*m*x_dot^2", "x/(m - 2)", "energy.potential", 2, "division by zero"),
    ];
    for (t, u, key, col, expected) in cases {
        let e = derive_error(t, u);
        let msg = e.to_string();
        let LagrangianDeriveError::Unsupported { key: k, column, .. } = &e else { panic!("{msg}") };
        assert_eq!((k.as_str(), *column), (key, col), "{msg}");
        assert!(msg.starts_with(&format!("model.toml: {key}, column {col}: ")), "{msg}");
        assert!(msg.contains(expected), "expected {expected:?} in {msg}");
    }
}

#[test]
fn kinetic_energy_must_be_quadratic_in_the_velocities() {
    for (t, expected) in [
        ("0.5*m*x_dot^2 + x_dot^3*theta_dot", "M[1][1] = ∂²T/∂x_dot∂x_dot depends on x_dot"),
        ("0.5*m*x_dot^2*theta_dot^2", "M[1][2] = ∂²T/∂x_dot∂theta_dot depends on x_dot"),
        ("0.5*m*x_dot^2 + m*x_dot", "terms of degree 0 or 1 in the velocities"),
        ("0.5*m*x_dot^2 + x^2", "terms of degree 0 or 1 in the velocities"),
    ] {
        let e = derive_error(t, "0");
        let msg = e.to_string();
        assert!(matches!(e, LagrangianDeriveError::NotQuadratic { .. }), "{msg}");
        assert!(msg.starts_with("model.toml: energy.kinetic: T must be quadratic in the velocities"), "{msg}");
        assert!(msg.contains(expected), "expected {expected:?} in {msg}");
    }
}

/// Expressions as deep as the grammar allows are lowered and derived (no stack exhaustion on a
/// test thread's stack), and give the right values.
#[test]
fn deepest_expressions_are_derived() {
    let kinetic = format!("0.5*x_dot^2*({})", vec!["m"; 990].join(" + "));
    let potential = vec!["theta"; 995].join(" + ");
    let d = derive_lagrangian(&model(&format!(
        "kind = \"lagrangian\"\nname = \"t\"\ncoordinates = [\"x\", \"theta\"]\n[parameters]\nm = 2.0\n[energy]\nkinetic = {kinetic:?}\npotential = {potential:?}\n"
    )));
    let d = match d {
        Ok(d) => d,
        Err(e) => panic!("{e}"),
    };
    let v = d.evaluate(&[0.1, 0.2], &[0.3, 0.4], &[0.5, 0.6]);
    assert!((v.M[0][0] - 1980.0).abs() <= 1e-9, "{:?}", v.M);
    assert!((v.g[1] - 995.0).abs() <= 1e-9 && v.g[0] == 0.0, "{:?}", v.g);
    assert!((v.tau[0] - 1980.0 * 0.5).abs() <= 1e-9);
}

/// The FLEXARM model file of the assumed-modes builder (`robots/flexarm.toml`) derives: `M` is
/// symmetric positive definite with the modal block `M_δδ = I` (modes normalized as in the seed),
/// independent of the cyclic `θ₁`, and `Ṁ − 2S` is skew.
#[test]
fn flexarm_model_file_derives() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../robots/flexarm.toml");
    let m = lagrangian::read(path).unwrap();
    assert_eq!(m.coordinates, ["theta1", "theta2", "delta1", "delta2"]);
    assert_eq!(m.stiffness.as_ref().map(Vec::len), Some(4));
    let d = derive_lagrangian(&m).unwrap();
    let mut rng = SplitMix64::new(16);
    for _ in 0..20 {
        let mut s = state(&mut rng, 4);
        s.q[2] *= 0.05;
        s.q[3] *= 0.01;
        let v = d.evaluate(&s.q, &s.qd, &s.qdd);
        let mm = nalgebra::DMatrix::from_fn(4, 4, |i, j| v.M[i][j]);
        assert!((&mm - mm.transpose()).amax() <= 1e-14);
        assert!(mm.clone().cholesky().is_some(), "M not positive definite: {mm}");
        for i in 2..4 {
            for j in 2..4 {
                assert!((v.M[i][j] - if i == j { 1.0 } else { 0.0 }).abs() <= 1e-12, "M_δδ = {:?}", v.M);
            }
        }
        let mut shifted = s.q.clone();
        shifted[0] += 1.234;
        let w = d.evaluate(&shifted, &s.qd, &s.qdd);
        assert!(max_diff(&flat(&v.M), &flat(&w.M)) <= 1e-12, "M depends on theta1");
        let h = 1e-6;
        let at = |t: f64| {
            let q: Vec<f64> = s.q.iter().zip(&s.qd).map(|(q, v)| q + t * v).collect();
            d.evaluate(&q, &s.qd, &s.qdd)
        };
        let (plus, minus) = (at(h), at(-h));
        for i in 0..4 {
            for j in 0..4 {
                let nij = (plus.M[i][j] - minus.M[i][j]) / (2.0 * h) - 2.0 * v.C[i][j];
                let nji = (plus.M[j][i] - minus.M[j][i]) / (2.0 * h) - 2.0 * v.C[j][i];
                assert!((nij + nji).abs() <= 1e-7, "N + Nᵀ = {:e}", nij + nji);
            }
        }
    }
}
