//! The links' known external wrenches (openSYMORO's `FX … CZ`): their joint torque `τ_e = Σ Jᵀw`
//! against independent computations (transposed point Jacobians, the RNEA with the wrench in the
//! body's force balance, finite differences of the virtual work), their carriage through fixed
//! joints and locks, a 2R `.par` file against openSYMORO's recursion worked by hand, and simulated
//! runs in which the observers know the wrenches (no alarm) or do not (an alarm).

use std::f64::consts::{FRAC_PI_2, PI};

use nalgebra::{DMatrix, DVector};
use resgen_runtime::algorithms::{Data, external_wrench::external_wrench_torque, fk, jacobian, rnea};
use resgen_runtime::detect::{Options, Thresholds, detect};
use resgen_runtime::eval::{Samples, State, report};
use resgen_runtime::io::log::Log;
use resgen_runtime::model::{JointKind, JointSpec, JointSpecKind, LinkSpec, RobotBuilder};
use resgen_runtime::observers::momentum::{MomentumConfig, MomentumObserver, link_wrench_torque};
use resgen_runtime::parse::par;
use resgen_runtime::rng::SplitMix64;
use resgen_runtime::sample_models::{TreeOptions, random_state, random_tree_description};
use resgen_runtime::sim::{Controller, Reference, Scenario, Sensors, simulate};
use resgen_runtime::spatial::{Force, Inertia, Mat3, Real, Transform, Vec3};
use resgen_runtime::{Robot, RuntimeDynamics};

fn random_wrench(rng: &mut SplitMix64) -> Force {
    let v = |rng: &mut SplitMix64, s: Real| Vec3::new(rng.uniform(-s, s), rng.uniform(-s, s), rng.uniform(-s, s));
    let moment = v(rng, 2.0);
    Force::new(moment, v(rng, 10.0))
}

/// A random tree (fixed joints mid-chain, prismatic and oblique joints) whose links, merged ones
/// included, exert random wrenches.
fn loaded_tree(n: usize, seed: u64) -> Robot {
    let options = TreeOptions { prismatic: 0.3, fixed: 0.4, oblique_axes: true, ..TreeOptions::default() };
    let mut d = random_tree_description(n, seed, options);
    let mut rng = SplitMix64::new(seed + 100);
    for l in d.links.iter_mut().skip(1) {
        l.external_wrench = random_wrench(&mut rng);
    }
    d.build().unwrap()
}

fn close(a: &[Real], b: &[Real], tol: Real, what: &str) {
    let scale = b.iter().fold(1.0, |m: Real, x| m.max(x.abs()));
    let err = a.iter().zip(b).fold(0.0, |m: Real, (x, y)| m.max((x - y).abs()));
    assert_eq!(a.len(), b.len(), "{what}");
    assert!(err <= tol * scale, "{what}: error {err:e}\n{a:?}\n{b:?}");
}

/// `Σ_b J_bᵀ [R_b f_b; R_b m_b]` with the point Jacobians of the body origins (`jacobian.rs`).
fn by_jacobians(robot: &Robot, data: &mut Data, q: &[Real]) -> Vec<Real> {
    let n = robot.dof();
    fk::forward_kinematics(robot, data, q).unwrap();
    let mut tau = DVector::zeros(n);
    let mut jac = DMatrix::zeros(6, n);
    for (b, body) in robot.bodies().iter().enumerate() {
        let x = data.world_x_body[b];
        jacobian::point_jacobian_world(robot, data, Some(b), &x.trans, &mut jac).unwrap();
        let (f, m) = (x.rot * body.external_wrench.lin, x.rot * body.external_wrench.ang);
        tau += jac.transpose() * DVector::from_column_slice(&[f.x, f.y, f.z, m.x, m.y, m.z]);
    }
    tau.iter().copied().collect()
}

#[test]
fn the_wrench_torque_is_the_transposed_jacobians_and_the_rnea_with_the_wrenches_applied() {
    let mut rng = SplitMix64::new(11);
    for (n, seed) in [(1, 1), (3, 2), (6, 3), (9, 4)] {
        let robot = loaded_tree(n, seed);
        assert!(robot.has_external_wrenches());
        let mut data = Data::new(&robot);
        for _ in 0..10 {
            let (q, qd, qdd) = random_state(&robot, &mut rng);
            let tau_e = external_wrench_torque(&robot, &mut data, &q).unwrap().clone();
            close(tau_e.as_slice(), &by_jacobians(&robot, &mut data, &q), 1e-12, robot.name());
            // The environment pushes on each body with −w: the RNEA with that force in the body's
            // balance needs τ_e more motor torque than without.
            fk::forward_kinematics(&robot, &mut data, &q).unwrap();
            let on_body: Vec<Force> = (0..n)
                .map(|b| {
                    let w = robot.bodies()[b].external_wrench;
                    data.world_x_body[b].act_force(&Force::new(-w.ang, -w.lin))
                })
                .collect();
            let with = rnea::rnea_with_external(&robot, &mut data, &q, &qd, &qdd, &on_body).unwrap().clone();
            let without = rnea::rnea(&robot, &mut data, &q, &qd, &qdd).unwrap().clone();
            close((with - without).as_slice(), tau_e.as_slice(), 1e-11, robot.name());
        }
    }
}

/// `vee` of the skew-symmetric part of `a`.
fn vee(a: &Mat3) -> Vec3 {
    Vec3::new(a[(2, 1)] - a[(1, 2)], a[(0, 2)] - a[(2, 0)], a[(1, 0)] - a[(0, 1)]) * 0.5
}

#[test]
fn the_wrench_torque_is_the_virtual_work_of_the_wrenches() {
    // δW = Σ_b (f_b · δp_b + m_b · δθ_b) = τ_eᵀ δq, with the origin displacement δp_b and the
    // rotation δθ_b of each body taken by central differences of the forward kinematics.
    let mut rng = SplitMix64::new(12);
    let h = 1e-6;
    for (n, seed) in [(2, 5), (5, 6), (8, 7)] {
        let robot = loaded_tree(n, seed);
        let mut data = Data::new(&robot);
        for _ in 0..5 {
            let (q, _, _) = random_state(&robot, &mut rng);
            let tau_e = external_wrench_torque(&robot, &mut data, &q).unwrap().clone();
            fk::forward_kinematics(&robot, &mut data, &q).unwrap();
            let at_q = data.world_x_body.clone();
            let mut work = vec![0.0; n];
            for (i, w) in work.iter_mut().enumerate() {
                let pose = |data: &mut Data, s: Real| {
                    let mut qs = q.clone();
                    qs[i] += s * h;
                    fk::forward_kinematics(&robot, data, &qs).unwrap();
                    data.world_x_body.clone()
                };
                let (plus, minus) = (pose(&mut data, 1.0), pose(&mut data, -1.0));
                for b in 0..n {
                    let dp = (plus[b].trans - minus[b].trans) / (2.0 * h);
                    let dtheta = vee(&(plus[b].rot * minus[b].rot.transpose())) / (2.0 * h);
                    let wb = robot.bodies()[b].external_wrench;
                    *w += (at_q[b].rot * wb.lin).dot(&dp) + (at_q[b].rot * wb.ang).dot(&dtheta);
                }
            }
            close(&work, tau_e.as_slice(), 1e-7, robot.name());
        }
    }
}

/// Base, `a` (moving about z), `b` fixed on `a` at `a_x_b`, `c` moving on `b`.
fn merged(a_x_b: Transform, wrench_b: Force, wrench_on_a: Force) -> RobotBuilder {
    let rod = Inertia::from_com(1.0, &Vec3::new(0.1, 0.0, 0.0), &(Mat3::identity() * 0.01));
    let mut d = RobotBuilder::new("merged", "<test>");
    d.link(LinkSpec::new("base", Inertia::zero()));
    let mut a = LinkSpec::new("a", rod);
    a.external_wrench = wrench_on_a;
    d.link(a);
    let mut b = LinkSpec::new("b", rod);
    b.external_wrench = wrench_b;
    d.link(b);
    d.link(LinkSpec::new("c", rod));
    let mut j1 = JointSpec::new("j1", JointSpecKind::Moving(JointKind::Revolute), "base", "a");
    j1.axis = Vec3::new(0.0, 1.0, 1.0);
    d.joint(j1);
    let mut fixed = JointSpec::new("fixed", JointSpecKind::Fixed, "a", "b");
    fixed.origin = a_x_b;
    d.joint(fixed);
    let mut j2 = JointSpec::new("j2", JointSpecKind::Moving(JointKind::Prismatic), "b", "c");
    j2.axis = Vec3::x();
    d.joint(j2);
    d
}

#[test]
fn a_wrench_on_a_merged_or_locked_link_moves_to_its_body() {
    let a_x_b = Transform::from_xyz_rpy(&Vec3::new(0.3, -0.1, 0.2), &Vec3::new(0.4, -0.7, 1.1));
    let w = Force::new(Vec3::new(0.3, -0.2, 0.5), Vec3::new(4.0, 1.0, -2.0));
    // The wrench on `b`, merged into `a`'s body, is `a_X*_b w` on `a`: the same robot.
    let on_b = merged(a_x_b, w, Force::zero()).build().unwrap();
    let on_a = merged(a_x_b, Force::zero(), a_x_b.act_force(&w)).build().unwrap();
    let (mut d1, mut d2) = (Data::new(&on_b), Data::new(&on_a));
    let mut rng = SplitMix64::new(3);
    for _ in 0..10 {
        let (q, _, _) = random_state(&on_b, &mut rng);
        let t1 = external_wrench_torque(&on_b, &mut d1, &q).unwrap().clone();
        let t2 = external_wrench_torque(&on_a, &mut d2, &q).unwrap().clone();
        close(t1.as_slice(), t2.as_slice(), 1e-13, "merged");
        assert!(t1.amax() > 0.1, "{t1}");
    }
    // A locked joint: the child's wrench joins the parent body; τ_e of the locked robot is τ_e of
    // the full robot at the locked value, without the locked joint's row.
    let full = loaded_tree(6, 9);
    let (name, value) = (full.joints()[3].name.clone(), 0.4);
    let locked = full.lock(&name, value).unwrap();
    let (mut df, mut dl) = (Data::new(&full), Data::new(&locked));
    for _ in 0..10 {
        let (q, _, _) = random_state(&locked, &mut rng);
        let mut qf = q.clone();
        qf.insert(3, value);
        let tf = external_wrench_torque(&full, &mut df, &qf).unwrap().clone();
        let tl = external_wrench_torque(&locked, &mut dl, &q).unwrap().clone();
        let expected: Vec<Real> = tf.iter().enumerate().filter(|(i, _)| *i != 3).map(|(_, v)| *v).collect();
        close(tl.as_slice(), &expected, 1e-12, "locked");
    }
    // A link fixed to the base: its wrench needs no joint torque, and a warning says so.
    let mut d = merged(a_x_b, Force::zero(), Force::zero());
    d.joints[1].parent = "base".into();
    d.links[2].external_wrench = w;
    let r = d.build().unwrap();
    assert!(!r.has_external_wrenches());
    assert!(r.warnings().iter().any(|x| x.element.contains("\"b\"") && x.message.contains("fixed base")));
    // A non-finite wrench is refused, naming the link.
    let mut d = merged(a_x_b, Force::zero(), Force::zero());
    d.links[3].external_wrench.lin.y = Real::NAN;
    let e = d.build().unwrap_err().to_string();
    assert!(e.contains("link \"c\" external wrench") && e.contains("not finite"), "{e}");
}

fn planar2r() -> String {
    let path = format!("{}/tests/par/planar2r.par", env!("CARGO_MANIFEST_DIR"));
    std::fs::read_to_string(path).unwrap()
}

#[test]
fn eval_on_a_2r_par_file_follows_opensymoros_recursion_worked_by_hand() {
    // openSYMORO's fixed_inverse_dynmodel (pysymoro/nealgos.py) on the planar 2R, frame 2 at
    // d2 = 0.5 along x1, with the wrenches FX2 FY2 CZ2 on link 2 and CZ1 on link 1 (frames j, moments
    // about O_j). compute_joint_wrench: Fjnt2 = F2 + Fex2, Njnt2 = N2 + Nex2 + MS2 × V̇2, Γ2 = Njnt2_z;
    // then Fex1 += ¹R₂ Fjnt2 and Nex1 += ¹R₂ Njnt2 + ¹P₂ × (¹R₂ Fjnt2), Γ1 = Njnt1_z. The wrench
    // part is linear, so it adds to the rigid-body torque:
    //   Γ2 = … + CZ2
    //   Γ1 = … + CZ1 + CZ2 + d2 (sin θ2 FX2 + cos θ2 FY2)
    // (¹P₂ × ¹R₂ (FX2, FY2, 0) has z component d2 (sin θ2 FX2 + cos θ2 FY2)).
    let (fx, fy, cz1, cz2, d2) = (3.0, -2.0, 0.7, -0.4, 0.5);
    let wrenches = format!(
        "FX = {{0, {fx}}}\nFY = {{0, {fy}}}\nFZ = {{0, 0}}\nCX = {{0, 0}}\nCY = {{0, 0}}\nCZ = {{{cz1}, {cz2}}}\n"
    );
    let loaded = par::from_str(&(planar2r() + &wrenches), "loaded.par", &[]).unwrap();
    let plain = par::from_str(&planar2r(), "plain.par", &[]).unwrap();
    let applied = loaded.warnings().iter().find(|w| w.element == "keys FX FY FZ CX CY CZ").unwrap();
    assert!(applied.message.contains("link(s) 1, 2 are applied"), "{applied}");
    let mut rng = SplitMix64::new(4);
    let samples = Samples {
        samples: (0..10)
            .map(|_| {
                let (q, qd, qdd) = random_state(&plain, &mut rng);
                State { q, qd, qdd }
            })
            .collect(),
    };
    let (with, without) = (report(&loaded, &samples).unwrap(), report(&plain, &samples).unwrap());
    for (a, b) in with.samples.iter().zip(&without.samples) {
        let th2 = a.q[1];
        let hand = [cz1 + cz2 + d2 * (th2.sin() * fx + th2.cos() * fy), cz2];
        let added = [a.tau[0] - b.tau[0], a.tau[1] - b.tau[1]];
        close(&added, &hand, 1e-12, "τ(with) − τ(without)");
        close(a.external_wrench_torque.as_deref().unwrap(), &hand, 1e-12, "external_wrench_torque");
        assert_eq!((&a.M, &a.g), (&b.M, &b.g), "only τ changes");
    }
    assert!(without.samples.iter().all(|s| s.external_wrench_torque.is_none()));
    // Symbols: without a value they are taken as 0, with a warning naming them; with --param the
    // wrench is applied.
    let symbolic = planar2r() + "FX = {0, F2}\nFY = {0, 0}\nFZ = {0, 0}\nCX = {0, 0}\nCY = {0, 0}\nCZ = {0, 0}\n";
    let r = par::from_str(&symbolic, "s.par", &[]).unwrap();
    assert!(!r.has_external_wrenches());
    assert!(r.warnings().iter().any(|w| w.message.contains("FX = F2 at index 2") && w.message.contains("taken as 0")));
    let r = par::from_str(&symbolic, "s.par", &[("F2".to_string(), fx)]).unwrap();
    let mut data = Data::new(&r);
    let tau_e = external_wrench_torque(&r, &mut data, &[0.2, FRAC_PI_2]).unwrap();
    close(tau_e.as_slice(), &[d2 * fx, 0.0], 1e-12, "--param F2");
}

/// The YuMi left arm of `robots/yumi_left.par` with the wrenches `lists` (a force on link 4, a
/// force and a moment on the flange, link 7) in place of its zeros.
fn yumi(lists: &[(&str, &str)]) -> Robot {
    let path = format!("{}/../robots/yumi_left.par", env!("CARGO_MANIFEST_DIR"));
    let mut text = std::fs::read_to_string(path).unwrap();
    for (key, list) in lists {
        let zeros = format!("{key} = {{0, 0, 0, 0, 0, 0, 0}}");
        assert!(text.contains(&zeros), "{key}");
        text = text.replace(&zeros, &format!("{key} = {list}"));
    }
    par::from_str(&text, "yumi_left.par", &[]).unwrap()
}

#[test]
fn observers_that_know_the_wrenches_raise_no_alarm_and_those_that_do_not_do() {
    let loads = [("FX", "{0, 0, 0, 6, 0, 0, 0}"), ("FZ", "{0, 0, 0, 0, 0, 0, -15}"), ("CZ", "{0, 0, 0, 0, 0, 0, 0.8}")];
    let loaded = yumi(&loads);
    let plain = yumi(&[]);
    let n = loaded.dof();
    let offset = vec![0.2, -0.6, 0.3, -0.8, 0.4, 0.5, -0.2];
    let scenario = Scenario {
        duration: 1.5,
        control_dt: 1e-3,
        substeps: 4,
        q0: offset.clone(),
        qd0: vec![0.0; n],
        reference: Reference::Sinusoid {
            offset,
            amplitude: vec![0.3; n],
            omega: (0..n).map(|i| 1.0 + 0.2 * i as Real).collect(),
        },
        controller: Controller::ComputedTorque { kp: vec![400.0; n], kd: vec![40.0; n] },
        contacts: vec![],
        faults: vec![],
        sensors: Sensors::default(),
        friction: false,
    };
    // The plant feels the wrenches; its controller knows them and compensates them.
    let samples = simulate(&loaded, &loaded, &scenario).unwrap();
    let log = Log::from_samples(&samples, true);
    // Without the compensation the motors would hold less: the logged torque has τ_e in it.
    let mut data = Data::new(&loaded);
    let tau_e = external_wrench_torque(&loaded, &mut data, &samples[700].q_true).unwrap().clone();
    assert!(tau_e.amax() > 2.0, "{tau_e}");
    let options = Options {
        thresholds: Thresholds::Uniform(0.5),
        energy: Some((50.0, 0.5)),
        friction: Some(false),
        torque_hold: Some(true),
        ..Options::default()
    };
    let knows = detect(&loaded, &mut RuntimeDynamics::new(loaded.clone()), &log, &options).unwrap();
    let worst = knows.trace.r.iter().flatten().fold(0.0, |m: Real, v| m.max(v.abs()));
    assert!(knows.events.is_empty(), "false alarms: {:?}", knows.events);
    assert!(worst < 0.05, "residual {worst} with the wrenches known");
    let blind = detect(&plain, &mut RuntimeDynamics::new(plain.clone()), &log, &options).unwrap();
    assert!(!blind.events.is_empty(), "no alarm without the wrenches");
    let peak = blind.trace.r.iter().flatten().fold(0.0, |m: Real, v| m.max(v.abs()));
    let first = blind.events[0].t;
    println!(
        "known wrenches: max |r| {worst:.2e} N·m, no event; unknown: max |r| {peak:.2} N·m, {} event(s), first at t = {first} s",
        blind.events.len()
    );
    // The blind residual is the wrenches' external torque −τ_e (the observer has converged).
    let k = 700;
    close(&blind.trace.r[k], (-&tau_e).as_slice(), 2e-2, "blind residual");

    // The same by hand, with the observer fed link_wrench_torque as its known torque.
    let mut obs = MomentumObserver::new(MomentumConfig::new(n, 100.0, 1e-3)).unwrap();
    let mut dynamics = RuntimeDynamics::new(loaded.clone());
    let mut known = vec![0.0; n];
    let mut worst: Real = 0.0;
    for x in &samples {
        link_wrench_torque(&loaded, &mut data, &x.q, &mut known).unwrap();
        let r = obs.step(&mut dynamics, &x.q, &x.qd, &x.tau, &known).unwrap();
        worst = worst.max(r.amax());
    }
    assert!(worst < 0.05, "{worst}");
}

#[test]
fn a_robot_without_wrenches_has_zero_wrench_torque() {
    let robot = random_tree_description(4, 1, TreeOptions::default()).build().unwrap();
    assert!(!robot.has_external_wrenches());
    let mut data = Data::new(&robot);
    assert_eq!(external_wrench_torque(&robot, &mut data, &[0.1, 0.2, 0.3, PI]).unwrap().amax(), 0.0);
    assert!(external_wrench_torque(&robot, &mut data, &[0.1]).is_err());
}
