//! Closed-loop robots: the generator's loop kinematics against the runtime's (ARCHITECTURE.md
//! principle 1: two independent derivations), each entry within 1e-10 of the runtime's relative to
//! `max(1, max |runtime|)`:
//!
//! * the checked-in crate `resgen-sr400` (`robots/sr400.par`): its closure error `e` and
//!   constraint Jacobian `W` at seeded states, closed or not, and its bias `d/dt(W) ẋ` at closed
//!   states (the runtime takes both bodies' accelerations at the cut joint's origin, which is the
//!   derivative of `W ẋ` where the loop is closed); and through `ClosedLoopDynamics` over the
//!   crate's `Model` and `Loops`, the dynamics in the active joints (`M_a`, `S_a`, `g_a`, `τ_a`,
//!   `p`, `β`, `T`, `U`) against the runtime's tree and loops;
//! * every closed-loop fixture (SR400; the planar five-bar, revolute joints only; the slider-crank,
//!   a prismatic tree joint; a crank and slotted lever, `tests/closed_loop/slotted_lever.par`, a
//!   prismatic cut joint on a turning body; openSYMORO's two-loop mechanism): the same quantities with the loop
//!   closed forms evaluated from the generator's expression graph (the rotation of `e` by the
//!   emitted log map of `resgen-sr400`, the same function in every crate) over the runtime's tree;
//! * the emitted log map against the rotation vectors of rotations of known axis and angle;
//! * `Loops`' argument checks, and `closed_loop_dynamics` refusing another robot.

use std::path::PathBuf;

use nalgebra::{DMatrix, DVector};
use resgen_codegen::ir::ExprId;
use resgen_codegen::model::closed_loop::{LoopDerivation, derive_loops};
use resgen_runtime::algorithms::closed_loop::{RuntimeLoops, rotation_log};
use resgen_runtime::dynamics::closed_loop::{self, ClosedLoopDynamics, LoopKinematics};
use resgen_runtime::dynamics::{DimensionError, check_len, check_matrix, check_vector};
use resgen_runtime::model::closed_loop::ClosedLoopRobot;
use resgen_runtime::parse::{LoadOptions, load_closed_loop};
use resgen_runtime::rng::SplitMix64;
use resgen_runtime::spatial::{Vec3, rot_axis};
use resgen_runtime::{Dynamics, RuntimeDynamics};
use resgen_sr400 as sr400;
use resgen_tests::{robot_path, workspace_root};

/// Largest error, relative to `max(1, max |runtime|)`.
const TOL: f64 = 1e-10;

/// The largest relative error per quantity, asserted within [`TOL`] as it is recorded.
#[derive(Default)]
struct Worst(Vec<(String, f64)>);

impl Worst {
    fn check(&mut self, what: &str, got: &[f64], want: &[f64]) {
        assert_eq!(got.len(), want.len(), "{what}: lengths");
        let scale = want.iter().fold(1.0f64, |m, x| m.max(x.abs()));
        let e = got.iter().zip(want).fold(0.0f64, |m, (a, b)| m.max((a - b).abs())) / scale;
        assert!(e <= TOL, "{what}: relative error {e:e}\n generated {got:?}\n runtime   {want:?}");
        match self.0.iter_mut().find(|(w, _)| w == what) {
            Some(entry) => entry.1 = entry.1.max(e),
            None => self.0.push((what.to_string(), e)),
        }
    }

    fn report(&self, name: &str) {
        for (what, e) in &self.0 {
            eprintln!("{name}: {what}: max relative error {e:.2e}");
        }
    }
}

/// A closed-loop fixture: the robot, an assembled active configuration, the initial guess of its
/// passive and cut joints, and the spread of the seeded active positions about it.
struct Fixture {
    name: &'static str,
    robot: ClosedLoopRobot,
    q_a: Vec<f64>,
    guess: Vec<f64>,
    spread: f64,
}

fn load(path: PathBuf) -> ClosedLoopRobot {
    load_closed_loop(&path, &LoadOptions::default()).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn sr400_robot() -> ClosedLoopRobot {
    load(robot_path("sr400.par"))
}

fn fixture_at_zero(name: &'static str, robot: ClosedLoopRobot) -> Fixture {
    let (na, nx) = (robot.dof(), robot.passive().len() + robot.loops().len());
    Fixture { name, robot, q_a: vec![0.0; na], guess: vec![0.0; nx], spread: 0.25 }
}

/// The two-loop mechanism at the first state of its openSYMORO reference, with that state's
/// passive and cut positions rounded to 0.1 rad as the initial guess (the assembly branch).
fn twoloops() -> Fixture {
    let dir = workspace_root().join("runtime/tests/opensymoro");
    let robot = load(dir.join("twoloops.par"));
    let text = std::fs::read_to_string(dir.join("twoloops.json")).expect("twoloops.json");
    let r: serde_json::Value = serde_json::from_str(&text).expect("twoloops.json parses");
    let list = |key: &str| -> Vec<usize> {
        r[key].as_array().expect("a list").iter().map(|v| v.as_u64().expect("a joint number") as usize).collect()
    };
    let q = |j: usize| r["states"][0]["q"][j - 1].as_f64().expect("a position");
    let q_a = list("active").into_iter().map(q).collect();
    let guess = list("passive").into_iter().chain(list("cut")).map(|j| (10.0 * q(j)).round() / 10.0).collect();
    Fixture { name: "twoloops", robot, q_a, guess, spread: 0.05 }
}

fn fixtures() -> Vec<Fixture> {
    let dir = workspace_root().join("runtime/tests/closed_loop");
    vec![
        fixture_at_zero("sr400", sr400_robot()),
        fixture_at_zero("fivebar", load(dir.join("fivebar.par"))),
        fixture_at_zero("slidercrank", load(dir.join("slidercrank.par"))),
        fixture_at_zero("slotted_lever", load(workspace_root().join("tests/closed_loop/slotted_lever.par"))),
        twoloops(),
    ]
}

/// A state of the whole tree at which every loop is closed (the runtime's passive solution), with
/// the active joints' values it was solved from.
struct Closed {
    q_a: Vec<f64>,
    qd_a: Vec<f64>,
    qdd_a: Vec<f64>,
    q_t: Vec<f64>,
    q_c: Vec<f64>,
    qd_t: Vec<f64>,
    qd_c: Vec<f64>,
}

/// Seeded closed states of `f`: active positions within `±spread` of its configuration,
/// velocities within `±3 spread`, accelerations within `±5 spread`.
fn closed_states(f: &Fixture, seed: u64, count: usize) -> Vec<Closed> {
    let mut d = closed_loop::runtime(&f.robot);
    d.set_initial_guess(&f.guess).expect("guess size");
    let mut rng = SplitMix64::new(seed);
    let n = f.robot.dof();
    (0..count)
        .map(|_| {
            let q_a: Vec<f64> = f.q_a.iter().map(|q| q + rng.uniform(-f.spread, f.spread)).collect();
            let qd_a = rng.vector(n, -3.0 * f.spread, 3.0 * f.spread);
            let qdd_a = rng.vector(n, -5.0 * f.spread, 5.0 * f.spread);
            let s = d.tree_state(&q_a, &qd_a, &qdd_a).unwrap_or_else(|e| panic!("{}: {e}", f.name));
            Closed { q_a, qd_a, qdd_a, q_t: s.q, q_c: s.q_cut, qd_t: s.qd, qd_c: s.qd_cut }
        })
        .collect()
}

/// Seeded tree and cut joint positions (±1.5), generally not closing the loops.
fn open_states(robot: &ClosedLoopRobot, seed: u64, count: usize) -> Vec<(Vec<f64>, Vec<f64>)> {
    let mut rng = SplitMix64::new(seed);
    let (n, b) = (robot.tree().dof(), robot.loops().len());
    (0..count).map(|_| (rng.vector(n, -1.5, 1.5), rng.vector(b, -1.5, 1.5))).collect()
}

/// The loop closed forms of [`derive_loops`] evaluated by the graph interpreter, as a
/// [`LoopKinematics`]; the rotation part of the closure error by the emitted log map.
struct GraphLoops {
    d: LoopDerivation,
    x: Vec<f64>,
    closure: Vec<ExprId>,
}

impl GraphLoops {
    fn new(robot: &ClosedLoopRobot) -> Self {
        let d = derive_loops(robot);
        let closure = d.position_error.iter().chain(&d.relative_rotation).copied().collect();
        GraphLoops { x: vec![0.0; d.graph.var_count()], d, closure }
    }

    fn check(&self, q_t: &[f64], q_c: &[f64]) -> Result<(), DimensionError> {
        check_len("q_tree", q_t.len(), self.d.n)?;
        check_len("q_cut", q_c.len(), self.d.cuts)
    }

    fn set(&mut self, q_t: &[f64], q_c: &[f64], qd_t: &[f64], qd_c: &[f64]) {
        let d = &self.d;
        for (vars, values) in [(&d.q, q_t), (&d.q_cut, q_c), (&d.qd, qd_t), (&d.qd_cut, qd_c)] {
            for (v, &x) in vars.iter().zip(values) {
                self.x[v.0 as usize] = x;
            }
        }
    }

    fn eval(&self, outputs: &[ExprId]) -> Vec<f64> {
        self.d.graph.eval(outputs, &self.x)
    }
}

impl LoopKinematics for GraphLoops {
    fn tree_dof(&self) -> usize {
        self.d.n
    }

    fn cut_joints(&self) -> usize {
        self.d.cuts
    }

    fn closure_error(&mut self, q_t: &[f64], q_c: &[f64], e: &mut DVector<f64>) -> Result<(), DimensionError> {
        self.check(q_t, q_c)?;
        check_vector("e", e, 6 * self.d.cuts)?;
        self.set(q_t, q_c, &[], &[]);
        let v = self.eval(&self.closure);
        let b = self.d.cuts;
        for l in 0..b {
            let r = &v[3 * b + 9 * l..3 * b + 9 * l + 9];
            let w = sr400::rotation_log(&[[r[0], r[1], r[2]], [r[3], r[4], r[5]], [r[6], r[7], r[8]]]);
            for k in 0..3 {
                e[6 * l + k] = v[3 * l + k];
                e[6 * l + 3 + k] = w[k];
            }
        }
        Ok(())
    }

    fn constraint_jacobian(&mut self, q_t: &[f64], q_c: &[f64], w: &mut DMatrix<f64>) -> Result<(), DimensionError> {
        self.check(q_t, q_c)?;
        let (rows, cols) = (6 * self.d.cuts, self.d.n + self.d.cuts);
        check_matrix("w", w, rows, cols)?;
        self.set(q_t, q_c, &[], &[]);
        w.copy_from(&DMatrix::from_row_slice(rows, cols, &self.eval(&self.d.constraint_jacobian)));
        Ok(())
    }

    fn constraint_bias(
        &mut self,
        q_t: &[f64],
        q_c: &[f64],
        qd_t: &[f64],
        qd_c: &[f64],
        bias: &mut DVector<f64>,
    ) -> Result<(), DimensionError> {
        self.check(q_t, q_c)?;
        check_len("qd_tree", qd_t.len(), self.d.n)?;
        check_len("qd_cut", qd_c.len(), self.d.cuts)?;
        check_vector("bias", bias, 6 * self.d.cuts)?;
        self.set(q_t, q_c, qd_t, qd_c);
        bias.copy_from_slice(&self.eval(&self.d.constraint_bias));
        Ok(())
    }
}

/// `e` and `W` at open and closed states, and the bias at closed states: `loops` against the
/// runtime's.
fn check_loop_kinematics(f: &Fixture, loops: &mut dyn LoopKinematics, worst: &mut Worst) {
    let mut runtime = RuntimeLoops::new(f.robot.clone());
    let (rows, cols) = (6 * f.robot.loops().len(), f.robot.tree().dof() + f.robot.loops().len());
    let (mut e1, mut e2, mut b1, mut b2) =
        (DVector::zeros(rows), DVector::zeros(rows), DVector::zeros(rows), DVector::zeros(rows));
    let (mut w1, mut w2) = (DMatrix::zeros(rows, cols), DMatrix::zeros(rows, cols));
    let closed = closed_states(f, 11, 40);
    let positions =
        open_states(&f.robot, 12, 100).into_iter().chain(closed.iter().map(|s| (s.q_t.clone(), s.q_c.clone())));
    for (q_t, q_c) in positions {
        loops.closure_error(&q_t, &q_c, &mut e1).unwrap();
        runtime.closure_error(&q_t, &q_c, &mut e2).unwrap();
        worst.check("closure error", e1.as_slice(), e2.as_slice());
        loops.constraint_jacobian(&q_t, &q_c, &mut w1).unwrap();
        runtime.constraint_jacobian(&q_t, &q_c, &mut w2).unwrap();
        worst.check("W", w1.as_slice(), w2.as_slice());
    }
    for s in &closed {
        runtime.closure_error(&s.q_t, &s.q_c, &mut e2).unwrap();
        assert!(e2.amax() <= 1e-12, "{}: a closed state with closure error {:e}", f.name, e2.amax());
        loops.constraint_bias(&s.q_t, &s.q_c, &s.qd_t, &s.qd_c, &mut b1).unwrap();
        runtime.constraint_bias(&s.q_t, &s.q_c, &s.qd_t, &s.qd_c, &mut b2).unwrap();
        worst.check("bias", b1.as_slice(), b2.as_slice());
    }
}

/// The dynamics in the active joints of `generated` against the runtime's, at closed states of `f`.
fn check_reduced_dynamics<D: Dynamics, K: LoopKinematics>(
    f: &Fixture,
    generated: &mut ClosedLoopDynamics<D, K>,
    worst: &mut Worst,
) {
    let mut runtime = closed_loop::runtime(&f.robot);
    runtime.set_initial_guess(&f.guess).unwrap();
    generated.set_initial_guess(&f.guess).unwrap();
    let n = f.robot.dof();
    let (mut m1, mut m2) = (DMatrix::zeros(n, n), DMatrix::zeros(n, n));
    let (mut u1, mut u2, mut v1, mut v2) = (DVector::zeros(n), DVector::zeros(n), DVector::zeros(n), DVector::zeros(n));
    for s in closed_states(f, 13, 25) {
        let (q, qd, qdd) = (&s.q_a, &s.qd_a, &s.qdd_a);
        generated.mass_matrix(q, &mut m1).unwrap();
        runtime.mass_matrix(q, &mut m2).unwrap();
        worst.check("M_a", m1.as_slice(), m2.as_slice());
        generated.coriolis_matrix(q, qd, &mut m1).unwrap();
        runtime.coriolis_matrix(q, qd, &mut m2).unwrap();
        worst.check("S_a", m1.as_slice(), m2.as_slice());
        generated.gravity(q, &mut u1).unwrap();
        runtime.gravity(q, &mut u2).unwrap();
        worst.check("g_a", u1.as_slice(), u2.as_slice());
        generated.inverse_dynamics(q, qd, qdd, &mut u1).unwrap();
        runtime.inverse_dynamics(q, qd, qdd, &mut u2).unwrap();
        worst.check("tau_a", u1.as_slice(), u2.as_slice());
        let t1 = generated.residual_terms(q, qd, &mut u1, &mut v1).unwrap();
        let t2 = runtime.residual_terms(q, qd, &mut u2, &mut v2).unwrap();
        worst.check("p", u1.as_slice(), u2.as_slice());
        worst.check("beta", v1.as_slice(), v2.as_slice());
        let u = [generated.potential_energy(q).unwrap(), runtime.potential_energy(q).unwrap()];
        worst.check("T, U", &[t1, u[0]], &[t2, u[1]]);
    }
}

#[test]
fn the_checked_in_crate_has_the_runtimes_loop_kinematics() {
    let f = fixture_at_zero("sr400", sr400_robot());
    assert_eq!((sr400::DOF, sr400::CUT_JOINTS, sr400::ACTIVE_DOF), (8, 1, 6));
    assert_eq!(sr400::ACTIVE_JOINTS[..], *f.robot.active());
    assert_eq!(sr400::PASSIVE_JOINTS[..], *f.robot.passive());
    let mut worst = Worst::default();
    check_loop_kinematics(&f, &mut sr400::Loops, &mut worst);
    // The fixed-size functions behind `Loops`, directly.
    let mut runtime = RuntimeLoops::new(f.robot.clone());
    let (mut e, mut w) = (DVector::zeros(6), DMatrix::zeros(6, 9));
    for (q_t, q_c) in open_states(&f.robot, 14, 20) {
        let (qt, qc): (&[f64; 8], &[f64; 1]) = (q_t.as_slice().try_into().unwrap(), q_c.as_slice().try_into().unwrap());
        runtime.closure_error(&q_t, &q_c, &mut e).unwrap();
        worst.check("closure_error()", sr400::closure_error(qt, qc).as_slice(), e.as_slice());
        runtime.constraint_jacobian(&q_t, &q_c, &mut w).unwrap();
        worst.check("constraint_jacobian()", sr400::constraint_jacobian(qt, qc).as_slice(), w.as_slice());
    }
    worst.report("sr400 (generated crate)");
}

#[test]
fn the_checked_in_crates_reduced_dynamics_are_the_runtimes() {
    let f = fixture_at_zero("sr400", sr400_robot());
    let mut generated = sr400::closed_loop_dynamics(&f.robot).expect("the crate's robot");
    let mut worst = Worst::default();
    check_reduced_dynamics(&f, &mut generated, &mut worst);
    worst.report("sr400 (generated crate, ClosedLoopDynamics<Model, Loops>)");
}

#[test]
fn the_symbolic_loops_of_every_fixture_are_the_runtimes() {
    for f in fixtures() {
        let mut worst = Worst::default();
        check_loop_kinematics(&f, &mut GraphLoops::new(&f.robot), &mut worst);
        let tree = RuntimeDynamics::new(f.robot.tree().clone());
        let mut generated = ClosedLoopDynamics::new(&f.robot, tree, GraphLoops::new(&f.robot)).unwrap();
        check_reduced_dynamics(&f, &mut generated, &mut worst);
        worst.report(&format!("{} (symbolic loops)", f.name));
    }
}

#[test]
fn the_emitted_log_map_is_the_rotation_vector() {
    let mut rng = SplitMix64::new(15);
    let pi = std::f64::consts::PI;
    let mut angles: Vec<f64> = (0..200).map(|_| rng.uniform(0.0, pi)).collect();
    angles.extend([0.0, 1e-12, 1e-9, 1e-6, 0.5, pi - 1e-6, pi - 1e-9, pi]);
    let mut worst = Worst::default();
    for (k, &angle) in angles.iter().enumerate() {
        let axis = match k % 4 {
            0 => Vec3::x(),
            1 => -Vec3::z(),
            _ => rng.unit_vec3(),
        };
        let r = rot_axis(&axis, angle);
        let rows =
            [[r[(0, 0)], r[(0, 1)], r[(0, 2)]], [r[(1, 0)], r[(1, 1)], r[(1, 2)]], [r[(2, 0)], r[(2, 1)], r[(2, 2)]]];
        let got = sr400::rotation_log(&rows);
        worst.check("log(R) vs the runtime", &got, rotation_log(&r).as_slice());
        // Away from π, the rotation vector is unique: axis × angle.
        if angle < pi - 1e-3 {
            worst.check("log(R) vs axis × angle", &got, (axis * angle).as_slice());
        } else {
            // At π the axis is determined up to sign: ±axis × angle.
            let v = Vec3::from(got);
            let e = (v - axis * angle).amax().min((v + axis * angle).amax());
            assert!(e <= 1e-6, "log of a rotation by {angle} about {axis:?}: {v:?}");
        }
    }
    worst.report("rotation_log");
}

#[test]
fn loops_check_their_arguments_and_the_robot() {
    let mut loops = sr400::Loops;
    let (mut e, mut w, mut b) = (DVector::zeros(6), DMatrix::zeros(6, 9), DVector::zeros(6));
    let err = loops.closure_error(&[0.0; 7], &[0.0], &mut e).unwrap_err();
    assert_eq!((err.input, err.expected, err.got), ("q_tree", 8, 7));
    let err = loops.constraint_jacobian(&[0.0; 8], &[0.0, 0.0], &mut w).unwrap_err();
    assert_eq!((err.input, err.expected, err.got), ("q_cut", 1, 2));
    let err = loops.constraint_bias(&[0.0; 8], &[0.0], &[0.0; 8], &[0.0], &mut DVector::zeros(5)).unwrap_err();
    assert_eq!(err.input, "bias");
    let err = loops.constraint_bias(&[0.0; 8], &[0.0], &[0.0; 9], &[0.0], &mut b).unwrap_err();
    assert_eq!(err.input, "qd_tree");
    assert_eq!(loops.closure_error(&[0.0; 8], &[0.0], &mut DVector::zeros(7)).unwrap_err().input, "e");
    assert!(loops.closure_error(&[0.0; 8], &[0.0], &mut e).is_ok());
    for f in fixtures().into_iter().filter(|f| f.name != "sr400") {
        let err = sr400::closed_loop_dynamics(&f.robot).map(|_| ()).unwrap_err();
        // The two-loop mechanism's tree joints are named as SR400's (th1 … th8).
        let what = if f.name == "twoloops" { "cut joints" } else { "tree joints" };
        assert_eq!(err.what, what, "{}", f.name);
        assert!(err.to_string().contains("SR400"), "{err}");
    }
    // The same tree with another actuated joint.
    let text = std::fs::read_to_string(robot_path("sr400.par")).unwrap().replace("mu = {1,1,0,", "mu = {1,0,1,");
    let other = resgen_runtime::parse::par::from_str_closed_loop(&text, "sr400.par", &[]).expect("a valid robot");
    assert_eq!(sr400::closed_loop_dynamics(&other).map(|_| ()).unwrap_err().what, "active joints");
}
