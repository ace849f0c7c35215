//! Agreement with openSYMORO: for every open robot of `tests/opensymoro/` (a `.par` file and the
//! values openSYMORO computed from it, `NAME.json`; `tests/opensymoro/README.md` says how they were
//! made), the runtime's pose of every frame (`fk`), its mass matrix (`crba`, rotor inertias `IA`
//! included) and its torques `τ = rnea (IA q̈ included) + FV q̇ + FS sign(q̇)` agree with openSYMORO's
//! direct geometric model, inertia matrix and inverse dynamic model to a relative `1e-10`.
//!
//! openSYMORO numbers frames 1 … NF as the `.par` file does; the runtime names frame `j`'s link
//! `link<j>` and its joint after the joint variable (`th<j>`, `r<j>`). openSYMORO's joint rates
//! are those of `θ_j` (`r_j`) itself, so a joint whose variable enters reversed (`θ_j = −th_j + c`,
//! `dvar_dq = −1`) has its torque, its rates and its row and column of the mass matrix negated; a
//! fixed frame (`sigma = 2`) has a zero row and column in openSYMORO's matrix and no joint in the
//! runtime.

use nalgebra::DMatrix;
use resgen_runtime::Robot;
use resgen_runtime::algorithms::{Data, crba, fk, rnea};
use resgen_runtime::parse::par;
use resgen_runtime::spatial::{Real, Transform};
use serde_json::Value;

const TOL: Real = 1e-10;

/// The open robots with openSYMORO reference values.
const OPEN: [&str; 6] = ["rx90", "stanford", "tree", "yumi_left", "planar3r", "fixedmid"];

fn data_file(name: &str) -> String {
    let path = format!("{}/tests/opensymoro/{name}", env!("CARGO_MANIFEST_DIR"));
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

fn reference(name: &str) -> Value {
    serde_json::from_str(&data_file(&format!("{name}.json"))).unwrap_or_else(|e| panic!("{name}.json: {e}"))
}

fn num(v: &Value) -> Real {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

fn ints(v: &Value) -> Vec<i64> {
    v.as_array().unwrap().iter().map(|x| x.as_i64().unwrap()).collect()
}

/// Where openSYMORO's frame `j` (1-based) lives in the runtime's robot.
struct FrameMap {
    /// Frame index in `Robot::frames`.
    frame: usize,
    /// Joint index (q order) and `dθ_j/dq`, `None` for a fixed frame.
    joint: Option<(usize, Real)>,
}

fn frame_map(robot: &Robot, r: &Value) -> Vec<FrameMap> {
    frame_map_of(robot, r, r["NF"].as_u64().unwrap() as usize)
}

/// [`frame_map`] of frames `1..=count` (a closed loop's tree: its `NL` links).
fn frame_map_of(robot: &Robot, r: &Value, nf: usize) -> Vec<FrameMap> {
    let sigma = ints(&r["sigma"]);
    let slope = ints(&r["dvar_dq"]);
    (0..nf)
        .map(|j| {
            let link = format!("link{}", j + 1);
            let frame = robot.frame_index(&link).unwrap_or_else(|| panic!("{}: no frame {link}", robot.name()));
            let joint = (sigma[j] != 2).then(|| {
                let var = r["variable"][j].as_str().unwrap();
                let i = robot.joint_index(var).unwrap_or_else(|| panic!("{}: no joint {var}", robot.name()));
                (i, slope[j] as Real)
            });
            FrameMap { frame, joint }
        })
        .collect()
}

/// `max |a − b| / max(|b|, floor)` over the entries.
fn relative(a: &[Real], b: &[Real], floor: Real) -> Real {
    assert_eq!(a.len(), b.len());
    let scale = b.iter().fold(floor, |m, x| m.max(x.abs()));
    a.iter().zip(b).fold(0.0, |m: Real, (x, y)| m.max((x - y).abs())) / scale
}

fn entries(t: &Transform) -> Vec<Real> {
    let mut v: Vec<Real> = t.rot.iter().copied().collect();
    v.extend(t.trans.iter());
    v
}

fn reference_pose(m: &Value) -> Transform {
    let e = |r: usize, c: usize| num(&m[r][c]);
    Transform::new(
        nalgebra::Matrix3::new(e(0, 0), e(0, 1), e(0, 2), e(1, 0), e(1, 1), e(1, 2), e(2, 0), e(2, 1), e(2, 2)),
        nalgebra::Vector3::new(e(0, 3), e(1, 3), e(2, 3)),
    )
}

/// The worst relative errors (poses, mass matrix, torques) of one robot over its states.
fn compare(name: &str) -> [Real; 3] {
    let robot = par::from_str(&data_file(&format!("{name}.par")), &format!("{name}.par"), &[])
        .unwrap_or_else(|e| panic!("{name}.par: {e}"));
    let r = reference(name);
    assert_eq!(r["robot"], name);
    assert_eq!(r["closed_loop"], false, "{name}: an open robot");
    let map = frame_map(&robot, &r);
    let n = robot.dof();
    assert_eq!(map.iter().filter(|f| f.joint.is_some()).count(), n, "{name}: one joint per moving frame");
    let nl = r["NL"].as_u64().unwrap() as usize;
    let states = r["states"].as_array().unwrap();
    assert!(states.len() >= 5, "{name}: {} states", states.len());
    let mut data = Data::new(&robot);
    let root_x_world = robot.world_x_root().inverse();
    let mut worst = [0.0; 3];
    for (s, state) in states.iter().enumerate() {
        let (mut q, mut qd, mut qdd) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        for (j, f) in map.iter().enumerate() {
            if let Some((i, _)) = f.joint {
                q[i] = num(&state["q"][j]);
                qd[i] = num(&state["qd"][j]);
                qdd[i] = num(&state["qdd"][j]);
            }
        }

        // DGM: openSYMORO's 0T_j is the pose in frame 0, the runtime's in the world.
        fk::forward_kinematics(&robot, &mut data, &q).unwrap();
        for (j, f) in map.iter().enumerate() {
            let got = root_x_world.compose(&fk::frame_pose(&robot, &data, f.frame));
            let want = reference_pose(&state["dgm"][j]);
            let e = relative(&entries(&got), &entries(&want), 1.0);
            assert!(e <= TOL, "{name}, state {s}, frame {}: pose error {e:e}\n{got:?}\nvs {want:?}", j + 1);
            worst[0] = Real::max(worst[0], e);
        }

        // INM: openSYMORO's A over frames 1 … NL, zero rows and columns for fixed frames.
        let a = &state["inm"];
        let mut want = DMatrix::zeros(n, n);
        for (j, fj) in map.iter().take(nl).enumerate() {
            for (k, fk_) in map.iter().take(nl).enumerate() {
                let v = num(&a[j][k]);
                match (fj.joint, fk_.joint) {
                    (Some((i, sj)), Some((l, sk))) => want[(i, l)] = sj * sk * v,
                    _ => assert_eq!(v, 0.0, "{name}: A[{}][{}] of a fixed frame", j + 1, k + 1),
                }
            }
        }
        let m = crba::mass_matrix(&robot, &mut data, &q).unwrap().clone();
        let e = relative(m.as_slice(), want.as_slice(), 0.0);
        assert!(e <= TOL, "{name}, state {s}: mass matrix error {e:e}\n{m}\nvs {want}");
        worst[1] = Real::max(worst[1], e);

        // IDM: GAM_j = torque about z_j + IA q̈ + FV q̇ + FS sign(q̇), in θ_j's direction.
        let tau = rnea::rnea(&robot, &mut data, &q, &qd, &qdd).unwrap().clone();
        let mut got = vec![0.0; n];
        let mut want = vec![0.0; n];
        for (j, f) in map.iter().take(nl).enumerate() {
            let gam = num(&state["idm"][j]);
            match f.joint {
                Some((i, sj)) => {
                    let d = &robot.joints()[i].drive;
                    got[i] = tau[i] + d.viscous_friction * qd[i] + d.coulomb_friction * qd[i].signum();
                    want[i] = sj * gam;
                }
                None => assert_eq!(gam, 0.0, "{name}: GAM{} of a fixed frame", j + 1),
            }
        }
        let e = relative(&got, &want, 0.0);
        assert!(e <= TOL, "{name}, state {s}: torque error {e:e}\n{got:?}\nvs {want:?}");
        worst[2] = Real::max(worst[2], e);
    }
    eprintln!(
        "{name}: worst relative errors over {} states: poses {:.1e}, M {:.1e}, τ {:.1e}",
        states.len(),
        worst[0],
        worst[1],
        worst[2]
    );
    worst
}

#[test]
fn rx90_agrees_with_opensymoro() {
    compare("rx90");
}

#[test]
fn stanford_arm_with_its_prismatic_joint_agrees_with_opensymoro() {
    compare("stanford");
}

#[test]
fn tree_with_a_fixed_frame_a_passive_and_a_reversed_joint_agrees_with_opensymoro() {
    compare("tree");
}

#[test]
fn yumi_left_agrees_with_opensymoro() {
    compare("yumi_left");
}

#[test]
fn planar_3r_on_a_turned_base_agrees_with_opensymoro() {
    compare("planar3r");
}

#[test]
fn a_fixed_frame_mid_chain_agrees_with_opensymoro() {
    compare("fixedmid");
}

#[test]
fn every_open_reference_exercises_rotor_inertia_and_friction() {
    // The torques must depend on IA, FV and FS, or the IDM comparisons would not check them.
    let with_terms = OPEN
        .iter()
        .filter(|name| {
            let robot = par::from_str(&data_file(&format!("{name}.par")), "x.par", &[]).unwrap();
            robot.joints().iter().any(|j| j.drive.rotor_inertia > 0.0 && j.drive.viscous_friction > 0.0)
                && robot.joints().iter().any(|j| j.drive.coulomb_friction > 0.0)
        })
        .count();
    assert!(with_terms >= 5, "{with_terms} robots with IA, FV, FS");
    let prismatic = OPEN.iter().filter(|n| ints(&reference(n)["sigma"]).contains(&1)).count();
    let fixed = OPEN.iter().filter(|n| ints(&reference(n)["sigma"]).contains(&2)).count();
    let trees = OPEN
        .iter()
        .filter(|n| {
            let ant = ints(&reference(n)["ant"]);
            (1..ant.len()).any(|j| ant[..j].contains(&ant[j]))
        })
        .count();
    assert!(prismatic >= 2 && fixed >= 2 && trees >= 1, "{prismatic} prismatic, {fixed} fixed, {trees} trees");
}

#[test]
fn closed_loop_references_close_their_loops() {
    // The closed-loop states (for the closed-loop comparison) satisfy the loop closure of the
    // stored poses: cut frame i and closing frame j coincide, in every state.
    for name in ["sr400", "twoloops"] {
        let r = reference(name);
        assert_eq!(r["closed_loop"], true);
        for (s, state) in r["states"].as_array().unwrap().iter().enumerate() {
            for pair in r["loops"].as_array().unwrap() {
                let (i, j) = (pair[0].as_u64().unwrap() as usize, pair[1].as_u64().unwrap() as usize);
                let (ti, tj) = (reference_pose(&state["dgm"][i - 1]), reference_pose(&state["dgm"][j - 1]));
                let e = relative(&entries(&ti), &entries(&tj), 1.0);
                assert!(e <= 1e-14, "{name}, state {s}: frames {i} and {j} differ by {e:e}");
            }
            let c = &state["closure_residuals"];
            for key in ["position", "velocity", "acceleration", "openSYMORO_velocity_constraints"] {
                assert!(num(&c[key]) <= 1e-14, "{name}, state {s}: {key} residual {}", c[key]);
            }
        }
    }
}

/// The closed-loop robots against openSYMORO: resgen solves the passive and cut joints from the
/// active ones and must land on the reference's closed state; its passive rates must satisfy
/// openSYMORO's own loop-constraint equations (`kinematic_constraints`); the tree's poses, `A` and
/// `GAM` at that state are openSYMORO's; and the active-joint torques of the reduced model are
/// the virtual-work reduction `Γ_a = Γ_tr,a + (∂q_p/∂q_a)ᵀ Γ_tr,p` of openSYMORO's tree torques
/// (the `active_torque` the README describes).
fn compare_closed(name: &str) -> [Real; 4] {
    use resgen_runtime::Dynamics;
    use resgen_runtime::dynamics::closed_loop;
    let robot = par::from_str_closed_loop(&data_file(&format!("{name}.par")), &format!("{name}.par"), &[])
        .unwrap_or_else(|e| panic!("{name}.par: {e}"));
    let r = reference(name);
    assert_eq!(r["closed_loop"], true);
    let tree = robot.tree();
    let joint_of = |j: usize| -> usize {
        let var = r["variable"][j - 1].as_str().unwrap();
        tree.joint_index(var).unwrap_or_else(|| panic!("{name}: no tree joint {var}"))
    };
    let active: Vec<usize> = ints(&r["active"]).iter().map(|&j| joint_of(j as usize)).collect();
    assert_eq!(active, robot.active(), "{name}: the active joints are openSYMORO's (mu = 1)");
    let passive: Vec<usize> = ints(&r["passive"]).iter().map(|&j| j as usize).collect();
    let cut: Vec<usize> = ints(&r["cut"]).iter().map(|&j| j as usize).collect();
    assert_eq!(cut.len(), robot.loops().len());
    let slope = ints(&r["dvar_dq"]);
    assert!(slope.iter().all(|&s| s == 1), "{name}: no reversed variable in the closed-loop references");
    let mut dynamics = closed_loop::runtime(&robot);
    let mut data = Data::new(tree);
    let nl = r["NL"].as_u64().unwrap() as usize;
    let map = frame_map_of(tree, &r, nl);
    let na = robot.dof();
    let mut worst = [0.0; 4];
    for (s, state) in r["states"].as_array().unwrap().iter().enumerate() {
        let at = |key: &str, j: usize| num(&state[key][j - 1]);
        let q_a: Vec<Real> = ints(&r["active"]).iter().map(|&j| at("q", j as usize)).collect();
        let qd_a: Vec<Real> = ints(&r["active"]).iter().map(|&j| at("qd", j as usize)).collect();
        let qdd_a: Vec<Real> = ints(&r["active"]).iter().map(|&j| at("qdd", j as usize)).collect();
        // The assembly branch, as a user gives it: the reference's passive and cut positions
        // rounded to 0.1 rad (a four-bar with equal opposite sides also closes crossed).
        let guess: Vec<Real> = passive.iter().chain(&cut).map(|&j| (10.0 * at("q", j)).round() / 10.0).collect();
        dynamics.set_initial_guess(&guess).unwrap();
        let ts = dynamics.tree_state(&q_a, &qd_a, &qdd_a).unwrap_or_else(|e| panic!("{name}, state {s}: {e}"));
        // Passive and cut positions, rates and accelerations: resgen's solution vs the reference's.
        let mut got = Vec::new();
        let mut want = Vec::new();
        for key in ["q", "qd", "qdd"] {
            let (t, c) = match key {
                "q" => (&ts.q, &ts.q_cut),
                "qd" => (&ts.qd, &ts.qd_cut),
                _ => (&ts.qdd, &ts.qdd_cut),
            };
            for &j in &passive {
                got.push(t[joint_of(j)]);
                want.push(at(key, j));
            }
            for (l, &j) in cut.iter().enumerate() {
                got.push(c[l]);
                want.push(at(key, j));
            }
        }
        let e = relative(&got, &want, 1.0);
        assert!(e <= 1e-9, "{name}, state {s}: passive/cut motion error {e:e}\n{got:?}\nvs {want:?}");
        worst[0] = Real::max(worst[0], e);
        // openSYMORO's loop constraints hold for resgen's passive and cut rates.
        let lc = &state["loop_constraints"];
        let vec_of = |idx: &[usize], tree_part: bool| -> Vec<Real> {
            idx.iter().enumerate().map(|(l, &j)| if tree_part { ts.qd[joint_of(j)] } else { ts.qd_cut[l] }).collect()
        };
        let (va, vp, vc) = (qd_a.clone(), vec_of(&passive, true), vec_of(&cut, false));
        let apply = |m: &Value, v: &[Real], out: &mut Vec<Real>| {
            for (row, o) in m.as_array().unwrap().iter().zip(out.iter_mut()) {
                *o += row.as_array().unwrap().iter().zip(v).map(|(x, y)| num(x) * y).sum::<Real>();
            }
        };
        let rows = |m: &Value| m.as_array().map_or(0, Vec::len);
        let mut first = vec![0.0; rows(&lc["W_a"])];
        apply(&lc["W_a"], &va, &mut first);
        apply(&lc["W_p"], &vp, &mut first);
        let mut second = vec![0.0; rows(&lc["W_ac"])];
        apply(&lc["W_ac"], &va, &mut second);
        apply(&lc["W_pc"], &vp, &mut second);
        apply(&lc["W_c"], &vc, &mut second);
        let scale = qd_a.iter().fold(1.0, |m: Real, x| m.max(x.abs()));
        let residual = first.iter().chain(&second).fold(0.0, |m: Real, x| m.max(x.abs())) / scale;
        assert!(residual <= 1e-12, "{name}, state {s}: openSYMORO's loop constraints violated by {residual:e}");
        worst[1] = Real::max(worst[1], residual);
        // The tree at the closed state: poses of the links.
        fk::forward_kinematics(tree, &mut data, &ts.q).unwrap();
        let root_x_world = tree.world_x_root().inverse();
        for (j, f) in map.iter().take(nl).enumerate() {
            let got = root_x_world.compose(&fk::frame_pose(tree, &data, f.frame));
            let e = relative(&entries(&got), &entries(&reference_pose(&state["dgm"][j])), 1.0);
            assert!(e <= TOL, "{name}, state {s}, frame {}: pose error {e:e}", j + 1);
            worst[2] = Real::max(worst[2], e);
        }
        // Active-joint torques: the reduced model (inertia, Coriolis, gravity, IA) plus the active
        // joints' friction.
        let mut tau = nalgebra::DVector::zeros(na);
        dynamics.inverse_dynamics(&q_a, &qd_a, &qdd_a, &mut tau).unwrap();
        let got: Vec<Real> = (0..na)
            .map(|k| {
                let d = &tree.joints()[active[k]].drive;
                tau[k] + d.viscous_friction * qd_a[k] + d.coulomb_friction * qd_a[k].signum()
            })
            .collect();
        let want: Vec<Real> = state["active_torque"].as_array().unwrap().iter().map(num).collect();
        let e = relative(&got, &want, 0.0);
        assert!(e <= TOL, "{name}, state {s}: active torque error {e:e}\n{got:?}\nvs {want:?}");
        worst[3] = Real::max(worst[3], e);
    }
    eprintln!(
        "{name}: worst relative errors: passive motion {:.1e}, openSYMORO constraints {:.1e}, poses {:.1e}, Γ_a {:.1e}",
        worst[0], worst[1], worst[2], worst[3]
    );
    worst
}

#[test]
fn sr400_parallelogram_agrees_with_opensymoro() {
    compare_closed("sr400");
}

#[test]
fn two_loop_mechanism_agrees_with_opensymoro() {
    compare_closed("twoloops");
}
