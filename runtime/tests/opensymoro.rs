//! Agreement with openSYMORO: for every open robot of `tests/opensymoro/` (a `.par` file and the
//! values openSYMORO computed from it, `NAME.json`; `tests/opensymoro/README.md` says how they were
//! made), the runtime's pose of every frame (`fk`), its mass matrix (`crba`, rotor inertias `IA`
//! included) and its torques `τ = rnea (IA q̈ included) + FV q̇ + FS sign(q̇)` agree with openSYMORO's
//! direct geometric model, inertia matrix and inverse dynamic model to a relative `1e-10`.
//!
//! openSYMORO numbers frames 1 … NF as the `.par` file does; the runtime names frame `j`'s link
//! `link<j>` and its joint after the joint variable (`th<j>`, `r<j>`, or `j<j>` when the frame
//! has a constant θ). openSYMORO's joint rates are those of `θ_j` (`r_j`) itself, so a joint
//! whose variable enters reversed (`θ_j = −th_j + c`, `dvar_dq = −1`) has its torque, its rates
//! and its row and column of the mass matrix negated; a fixed frame (`sigma = 2`) has a zero row
//! and column in openSYMORO's matrix and no joint in the runtime.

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
    let nf = r["NF"].as_u64().unwrap() as usize;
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
