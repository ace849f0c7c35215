//! Base parameters: counts derived by hand or published, the base regressor's rank and `Y_b π_b =
//! Y π`, the decision's independence of the draw and of the parameter values, and the equivalent
//! standard set's robot.

use std::fmt::Write;

use nalgebra::{DMatrix, DVector};
use resgen_runtime::ident::base::stacked_regressor;
use resgen_runtime::ident::regressor;
use resgen_runtime::ident::{
    BaseOptions, BaseParameters, IdentError, ParameterLayout, ParameterSet, RegressorData, base_parameters,
    standard_parameters,
};
use resgen_runtime::model::{JointKind, JointSpec, JointSpecKind, Limits, LinkSpec, RobotBuilder};
use resgen_runtime::parse::dh;
use resgen_runtime::rng::SplitMix64;
use resgen_runtime::sample_models::{random_inertia, random_state};
use resgen_runtime::spatial::{Inertia, Real, Transform, Vec3, rot_x};
use resgen_runtime::{Dynamics, Robot, RuntimeDynamics};

use super::{all_robots, par_file, rel_err, robot_file, shipped_robots, with_perturbed_inertia, with_random_drives};

fn inertial(robot: &Robot) -> BaseParameters {
    base_parameters(robot, ParameterSet::Inertial, &BaseOptions::default()).unwrap()
}

fn all(robot: &Robot) -> BaseParameters {
    base_parameters(robot, ParameterSet::All, &BaseOptions::default()).unwrap()
}

/// One row of a DH table: joint type, `a`, `alpha`, `d`.
type Row = (&'static str, Real, Real, Real);

/// A DH table (`convention` standard or modified) with a random physical inertia per link, so no
/// parameter is zero by accident.
fn dh_robot(name: &str, convention: &str, gravity: [Real; 3], rows: &[Row], seed: u64) -> Robot {
    let mut rng = SplitMix64::new(seed);
    let mut t = format!("name = \"{name}\"\nconvention = \"{convention}\"\ngravity = {gravity:?}\n");
    for &(joint, a, alpha, d) in rows {
        let mass = rng.uniform(0.5, 3.0);
        let com = rng.vec3(-0.1, 0.1);
        let (x, y, z) = (rng.uniform(0.01, 0.1), rng.uniform(0.01, 0.1), rng.uniform(0.01, 0.1));
        let _ = write!(
            t,
            "[[link]]\njoint = \"{joint}\"\na = {a:?}\nalpha = {alpha:?}\nd = {d:?}\nmass = {mass:?}\n\
             com = [{:?}, {:?}, {:?}]\ninertia = [{:?}, {:?}, {:?}, {:?}, {:?}, {:?}]\nlimits = [-2.5, 2.5]\n",
            com.x,
            com.y,
            com.z,
            y + z,
            x + z,
            x + y,
            0.1 * x,
            -0.1 * y,
            0.1 * z
        );
    }
    dh::from_str(&t, &format!("{name}.toml")).unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// `robot` with its base rotated by `angle` about the world x axis (gravity stays along world z).
fn tilted(robot: &Robot, angle: Real) -> Robot {
    let mut d = robot.description().clone();
    d.world_x_root = Transform::from_rotation(rot_x(angle)).compose(&d.world_x_root);
    d.build().unwrap()
}

/// A planar two-link arm (parallel z axes, link 1 of length 0.5) with the given gravity.
///
/// Derivation of its counts (standard parameters about the frame origins, `c_i = cos q_i`): only
/// `ZZ`, `MX`, `MY`, `M` move in the plane, and
/// `M₁₁ = ZZ1 + ZZ2 + l²M2 + 2l(MX2 c₂ − MY2 s₂)`, `M₁₂ = ZZ2 + l(MX2 c₂ − MY2 s₂)`, `M₂₂ = ZZ2`,
/// so the inertial part has 4 base parameters: `ZZR1 = ZZ1 + l²M2`, `ZZ2`, `MX2`, `MY2`.
/// Gravity in the plane adds `g₁ = g((MX1 + l M2) c₁ − MY1 s₁ + MX2 c₁₂ − MY2 s₁₂)`, i.e. the two
/// new combinations `MXR1 = MX1 + l M2` and `MY1`: 6. Gravity along the axes does no work: 4. (The
/// textbook "3 without gravity, 5 with" counts assume the centres of mass on the link axes, i.e.
/// `MY = 0`; the 10-parameter standard set does not.)
fn planar_2r(gravity: [Real; 3]) -> Robot {
    let rows = [("revolute", 0.0, 0.0, 0.0), ("revolute", 0.5, 0.0, 0.0)];
    dh_robot("planar2r", "modified", gravity, &rows, 3)
}

#[test]
fn planar_two_link_arm_has_4_or_6() {
    for (gravity, want) in [([0.0, 0.0, -9.81], 4), ([0.0, 0.0, 0.0], 4), ([0.0, -9.81, 0.0], 6)] {
        let b = inertial(&planar_2r(gravity));
        assert_eq!(b.count(), want, "gravity {gravity:?}: {:?}", b.expressions());
    }
    let b = inertial(&planar_2r([0.0, -9.81, 0.0]));
    assert_eq!(b.names(), ["ZZR1", "MXR1", "MY1", "ZZ2", "MX2", "MY2"]);
    assert_eq!(b.expressions()[..2], ["ZZ1 + 0.25*M2", "MX1 + 0.5*M2"]);
    // openSYMORO's planar 2R (gravity in the plane): the same six, and with the drives the rotor
    // of joint 1 regroups onto ZZR1 (both only scale q̈₁ in τ₁) while IA2, the frictions stay.
    let par = par_file("planar2r.par");
    assert_eq!(inertial(&par).names(), b.names());
    let full = all(&par);
    assert_eq!(full.count(), 6 + 1 + 4);
    assert_eq!(full.expressions()[0], "ZZ1 + 0.25*M2 + IA1");
    // The double pendulum of robots/ is such an arm (its URDF swings in a vertical plane).
    assert_eq!(inertial(&robot_file("double_pendulum.urdf", &[])).count(), 6);
}

/// The PUMA 560 (standard DH: joint 1 vertical, 2 ⟂ 1, 3 ∥ 2, spherical wrist): 36 base inertial
/// parameters. With Khalil and Gautier's regrouping rules (Gautier & Khalil, IEEE T-RA 6(3), 1990;
/// Khalil & Dombre 2002, ch. 12, whose Stäubli RX-90 example has this structure), link 1 keeps only
/// `ZZR1` (its axis is vertical, so its first moments do no work) and every further revolute link
/// keeps 7 of 10 (`YY_j`, `MZ_j`, `M_j` regroup onto links `j` and `j − 1`): `1 + 5 · 7 = 36`. The
/// rotor inertias add `IA3 … IA6`: `IA1` only scales `q̈₁` in `τ₁` like `ZZR1`, and `IA2` only
/// scales `q̈₂` in `τ₂` like `ZZR2` (axis 2 ⟂ axis 1: `ZZ2` is absent from `M₁₁`, and axis 3, the
/// only one parallel to 2, is beyond link 2), so 40 with the rotors, as in the RX-90 example; the
/// frictions are independent (12 more).
#[test]
fn puma560_has_36_base_inertial_parameters() {
    let puma = robot_file("puma560.toml", &[]);
    let b = inertial(&puma);
    assert_eq!(b.count(), 36);
    let n: Vec<&str> = b.names().iter().map(String::as_str).collect();
    assert_eq!(n[0], "ZZR1");
    assert!(!n.iter().any(|s| ["XX1", "MX1", "MY1", "M1", "M2"].contains(s)), "{n:?}");
    let full = all(&puma);
    assert_eq!(full.count(), 36 + 4 + 12);
    let layout = ParameterLayout::new(&puma);
    let regrouped_rotors: Vec<String> = (0..6)
        .filter(|&i| full.dependent().contains(&layout.rotor_inertia(i)))
        .map(|i| format!("IA{}", i + 1))
        .collect();
    assert_eq!(regrouped_rotors, ["IA1", "IA2"]);
    assert!(full.expressions()[0].ends_with(" + IA1"), "{}", full.expressions()[0]);
    // The same structure with other link lengths (non-zero where the PUMA's are) has the same count.
    for seed in 1..4 {
        let mut rng = SplitMix64::new(seed);
        let mut r = || rng.uniform(0.05, 0.6);
        let h = std::f64::consts::FRAC_PI_2;
        let rows = [
            ("revolute", 0.0, h, r()),
            ("revolute", r(), 0.0, 0.0),
            ("revolute", r(), -h, r()),
            ("revolute", 0.0, h, r()),
            ("revolute", 0.0, -h, 0.0),
            ("revolute", 0.0, 0.0, 0.0),
        ];
        let other = dh_robot("puma_like", "standard", [0.0, 0.0, -9.81], &rows, seed);
        assert_eq!(inertial(&other).count(), 36, "seed {seed}");
    }
}

/// The 7n − 6 pattern of a general arm whose first axis is vertical (Panda, YuMi: 43; UR5: 36) and
/// 7n − 4 once the base is tilted: gravity then acts about axis 1, so link 1's first moments `MXR1`,
/// `MYR1` become identifiable. A 7-joint arm on a tilted base has 45, as seed 002's Atlas arm
/// (its footnote 1: "70 dynamic parameters … reduced to n_b = 45").
#[test]
fn general_arms_have_7n_minus_6_or_7n_minus_4() {
    for (name, robot) in shipped_robots() {
        let n = robot.dof();
        let b = inertial(&robot);
        if name == "double_pendulum" {
            continue;
        }
        assert_eq!(b.count(), 7 * n - 6, "{name}");
        let t = inertial(&tilted(&robot, 0.6));
        assert_eq!(t.count(), 7 * n - 4, "{name} on a tilted base");
    }
}

/// A chain of three prismatic joints along z, y, x (a Cartesian arm) with random inertias.
fn cartesian_arm() -> Robot {
    let mut rng = SplitMix64::new(5);
    let mut b = RobotBuilder::new("ppp", "<test>");
    b.link(LinkSpec::new("base", Inertia::zero()));
    let mut parent = "base".to_string();
    for (i, axis) in [Vec3::z(), Vec3::y(), Vec3::x()].into_iter().enumerate() {
        let link = format!("l{}", i + 1);
        b.link(LinkSpec::new(&link, random_inertia(&mut rng)));
        let mut j = JointSpec::new(format!("j{}", i + 1), JointSpecKind::Moving(JointKind::Prismatic), &parent, &link);
        j.axis = axis;
        j.origin = Transform::from_translation(rng.vec3(-0.2, 0.2));
        j.limits = Some(Limits { lower: -0.5, upper: 0.5, velocity: None, effort: None });
        b.joint(j);
        parent = link;
    }
    b.build().unwrap()
}

/// Prismatic joints. A Cartesian (PPP) arm only translates, so only the masses act:
/// `τ_i = a_iᵀ Σ_{j ≥ i} m_j (Σ_{k ≤ j} a_k q̈_k − g)`; the columns of `M1`, `M2`, `M3` are
/// independent (`M3`'s alone reaches `τ₃`) and every other column is zero: 3. A polar (RP) arm,
/// joint 1 vertical and joint 2 sliding along a horizontal radius of link 1 (local coordinates
/// `x` along the slide, `y` across it): link 2's angular momentum about axis 1 is
/// `I q̇₁ + 2 m c_x q₂ q̇₁ + m q₂² q̇₁ − m c_y q̇₂` (`I` its inertia about axis 1 at `q₂ = 0`) and its
/// force along the slide `m q̈₂ − m (c_x + q₂) q̇₁² − m c_y q̈₁`, so `ZZ1 + I`, `m c_x`, `m c_y`, `m`:
/// 4. Sliding along the vertical axis instead, link 2 adds only `ZZ2 q̈₁` and `M2 (q̈₂ + g)`: 2.
#[test]
fn prismatic_chains() {
    let h = std::f64::consts::FRAC_PI_2;
    let g = [0.0, 0.0, -9.81];
    let b = inertial(&cartesian_arm());
    assert_eq!(b.count(), 3, "{:?}", b.expressions());
    assert_eq!(b.expressions(), ["M1", "M2", "M3"]);
    // Joint 2 of the polar arm slides along y₁ (alpha = −π/2 turns z₂ onto y₁).
    let polar = dh_robot("polar", "modified", g, &[("revolute", 0.0, 0.0, 0.0), ("prismatic", 0.0, -h, 0.0)], 6);
    let b = inertial(&polar);
    assert_eq!(b.count(), 4, "{:?}", b.expressions());
    assert_eq!(b.names()[0], "ZZR1");
    let cylindrical =
        dh_robot("cylindrical", "modified", g, &[("revolute", 0.0, 0.0, 0.0), ("prismatic", 0.0, 0.0, 0.0)], 6);
    let b = inertial(&cylindrical);
    assert_eq!(b.expressions(), ["ZZ1 + ZZ2", "M2"]);
}

/// The base regressor `Y_b = Y[:, independent]` has full column rank on states the selection never
/// saw, and `Y_b π_b = Y π` there, for the file's parameters and for unrelated ones.
#[test]
fn base_regressor_has_full_rank_and_reproduces_the_torque() {
    for (name, robot) in all_robots() {
        let robot = with_random_drives(&robot, 2);
        let n = robot.dof();
        for set in [ParameterSet::Inertial, ParameterSet::All] {
            let b = base_parameters(&robot, set, &BaseOptions::default()).unwrap();
            let cols = b.columns();
            let w =
                stacked_regressor(&robot, 0..ParameterLayout::new(&robot).len(), 3 * b.count() / n + 20, 99).unwrap();
            let wb = w.select_columns(b.independent());
            let svd = wb.clone().svd(false, false);
            let s = &svd.singular_values;
            let ratio = s.min() / s.max();
            assert!(ratio > 1e-8, "{name} {set:?}: Y_b is rank-deficient (σ_min/σ_max = {ratio:e})");
            for (label, pi) in
                [("file", standard_parameters(&robot)), ("perturbed", with_perturbed_inertia(&robot, 4, 0.5).1)]
            {
                let mut part = DVector::zeros(pi.len());
                part.rows_mut(cols.start, cols.len()).copy_from(&pi.rows(cols.start, cols.len()));
                let pi_b = b.base_values(pi.as_slice()).unwrap();
                let e = rel_err(&(&wb * &pi_b), &(&w * &part));
                assert!(e < 1e-10, "{name} {set:?} ({label}): Y_b π_b vs Y π: {e:e}");
            }
            // One state through base_regressor: the same columns.
            let mut reg = RegressorData::new(&robot);
            let (q, qd, qdd) = random_state(&robot, &mut SplitMix64::new(5));
            let y = regressor::regressor(&robot, &mut reg, &q, &qd, &qdd).unwrap();
            let mut yb = DMatrix::zeros(n, b.count());
            b.base_regressor(y, &mut yb).unwrap();
            assert_eq!(yb, y.select_columns(b.independent()));
            assert!(b.base_regressor(y, &mut DMatrix::zeros(n, b.count() + 1)).is_err());
        }
    }
}

/// The decision depends on neither the random draw nor the parameter values: other seeds and
/// numbers of states, and robots with other inertial values, give the same independent columns
/// and (to rounding) the same `K`; the inertial selection is the start of the full one.
#[test]
fn the_decision_is_invariant() {
    for (name, robot) in all_robots() {
        let reference = inertial(&robot);
        for seed in [1, 2, 3] {
            let options = BaseOptions { seed, states: Some(40 + 10 * seed as usize) };
            let (other, _) = with_perturbed_inertia(&robot, seed, 0.9);
            let b = base_parameters(&other, ParameterSet::Inertial, &options).unwrap();
            assert_eq!(b.independent(), reference.independent(), "{name}, seed {seed}");
            let dk = (b.k() - reference.k()).amax();
            assert!(dk < 1e-9 * (1.0 + reference.k().amax()), "{name}, seed {seed}: K moved by {dk:e}");
            assert_eq!(b.names(), reference.names(), "{name}, seed {seed}");
        }
        let full = all(&robot);
        let prefix: Vec<usize> =
            full.independent().iter().copied().filter(|&c| c < full.layout().inertial_len()).collect();
        assert_eq!(prefix, reference.independent(), "{name}");
        // The gap behind every decision is wide.
        for b in [&reference, &full] {
            assert!(b.rank_gap() > 1e9, "{name}: gap {:e}", b.rank_gap());
            assert!(b.regrouping_residual() < 1e-12, "{name}: residual {:e}", b.regrouping_residual());
        }
    }
}

/// The equivalent standard set (`π_1 = π_b`, `π_2 = 0`) gives a robot with the original's `τ`,
/// `M`, `g`, `β`, `p` — though it is usually not physical. The rigid-body dynamics leave out the
/// rotors, so where a rotor inertia is regrouped onto an inertial parameter (the whole-`π` set) the
/// comparison is of `M + diag IA`, `p + IA q̇` and `τ + IA q̈ + τ_f`, the quantities `π` determines.
#[test]
fn the_equivalent_standard_set_has_the_same_dynamics() {
    for (name, robot) in all_robots() {
        let (robot, pi) = with_perturbed_inertia(&with_random_drives(&robot, 8), 6, 0.2);
        let n = robot.dof();
        for set in [ParameterSet::Inertial, ParameterSet::All] {
            let b = base_parameters(&robot, set, &BaseOptions::default()).unwrap();
            let pi_b = b.base_values(pi.as_slice()).unwrap();
            let twin = b.equivalent_robot(&robot, pi_b.as_slice()).unwrap();
            let pi_eq = standard_parameters(&twin);
            for &c in b.dependent() {
                assert_eq!(pi_eq[c], 0.0);
            }
            assert_eq!(b.base_values(pi_eq.as_slice()).unwrap(), pi_b);
            let robots = [robot.clone(), twin];
            let mut dynamics = robots.clone().map(RuntimeDynamics::new);
            let mut rng = SplitMix64::new(12);
            for _ in 0..10 {
                let (q, qd, qdd) = random_state(&robot, &mut rng);
                let mut out = Vec::new();
                for (r, d) in robots.iter().zip(&mut dynamics) {
                    let (mut m, mut tau, mut g, mut beta, mut p, mut bb) = (
                        DMatrix::zeros(n, n),
                        DVector::zeros(n),
                        DVector::zeros(n),
                        DVector::zeros(n),
                        DVector::zeros(n),
                        DVector::zeros(n),
                    );
                    d.mass_matrix(&q, &mut m).unwrap();
                    d.inverse_dynamics(&q, &qd, &qdd, &mut tau).unwrap();
                    d.gravity(&q, &mut g).unwrap();
                    d.beta(&q, &qd, &mut beta).unwrap();
                    d.residual_terms(&q, &qd, &mut p, &mut bb).unwrap();
                    assert_eq!(bb, beta);
                    // M, τ and p include the rotor inertias IA; friction is added here.
                    for (i, j) in r.joints().iter().enumerate() {
                        let dr = &j.drive;
                        tau[i] += dr.viscous_friction * qd[i] + dr.coulomb_friction * regressor::sign(qd[i]);
                    }
                    out.push((m, [tau, g, beta, p]));
                }
                let scale = out[0].0.amax().max(1.0);
                assert!((&out[0].0 - &out[1].0).amax() < 1e-10 * scale, "{name} {set:?}: M");
                for (k, what) in ["τ", "g", "β", "p"].iter().enumerate() {
                    let err = rel_err(&out[1].1[k], &out[0].1[k]);
                    assert!(err < 1e-10, "{name} {set:?}: {what} differs by {err:e}");
                }
            }
        }
    }
}

#[test]
fn bad_requests_are_refused() {
    let mut b = RobotBuilder::new("rock", "<test>");
    b.link(LinkSpec::new("base", Inertia::zero()));
    let robot = b.build().unwrap();
    let e = base_parameters(&robot, ParameterSet::Inertial, &BaseOptions::default()).unwrap_err();
    assert!(matches!(e, IdentError::NoJoints { .. }), "{e}");
    // Fewer rows than parameters cannot show the rank: refused, with the numbers.
    let puma = robot_file("puma560.toml", &[]);
    let e = base_parameters(&puma, ParameterSet::Inertial, &BaseOptions { seed: 1, states: Some(9) }).unwrap_err();
    assert!(matches!(e, IdentError::TooFewStates { rows: 54, columns: 60, .. }), "{e}");
    assert!(e.to_string().contains("54 rows for 60 parameters"), "{e}");
}
