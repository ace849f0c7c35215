//! DH / modified-DH TOML tables: poses, energies and dynamics against direct products of the
//! convention's elementary transforms, for random tables with revolute and prismatic joints; and
//! the error messages for malformed tables.

use nalgebra::Matrix4;
use resgen_runtime::algorithms::{Data, energy, fk};
use resgen_runtime::parse::dh;
use resgen_runtime::rng::SplitMix64;

fn rx(a: f64) -> Matrix4<f64> {
    let (s, c) = a.sin_cos();
    Matrix4::new(1.0, 0.0, 0.0, 0.0, 0.0, c, -s, 0.0, 0.0, s, c, 0.0, 0.0, 0.0, 0.0, 1.0)
}
fn rz(a: f64) -> Matrix4<f64> {
    let (s, c) = a.sin_cos();
    Matrix4::new(c, -s, 0.0, 0.0, s, c, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0)
}
fn tx(a: f64) -> Matrix4<f64> {
    Matrix4::new_translation(&nalgebra::Vector3::new(a, 0.0, 0.0))
}
fn tz(d: f64) -> Matrix4<f64> {
    Matrix4::new_translation(&nalgebra::Vector3::new(0.0, 0.0, d))
}

struct Row {
    prismatic: bool,
    a: f64,
    alpha: f64,
    d: f64,
    theta: f64,
    offset: f64,
    mass: f64,
    com: [f64; 3],
    inertia: [f64; 6],
}

fn random_rows(rng: &mut SplitMix64, n: usize) -> Vec<Row> {
    (0..n)
        .map(|_| {
            let (a, b, c) = (rng.uniform(0.05, 0.3), rng.uniform(0.05, 0.3), rng.uniform(0.05, 0.3));
            let m = rng.uniform(0.5, 3.0);
            Row {
                prismatic: rng.unit() < 0.4,
                a: rng.uniform(-0.4, 0.4),
                alpha: [0.0, std::f64::consts::FRAC_PI_2, -std::f64::consts::FRAC_PI_2, rng.uniform(-3.0, 3.0)]
                    [rng.below(4)],
                d: rng.uniform(-0.4, 0.4),
                theta: rng.uniform(-1.0, 1.0),
                offset: rng.uniform(-0.5, 0.5),
                mass: m,
                com: [rng.uniform(-0.1, 0.1), rng.uniform(-0.1, 0.1), rng.uniform(-0.1, 0.1)],
                inertia: [
                    m * (b * b + c * c) / 12.0,
                    m * (a * a + c * c) / 12.0,
                    m * (a * a + b * b) / 12.0,
                    rng.uniform(-1e-3, 1e-3),
                    rng.uniform(-1e-3, 1e-3),
                    rng.uniform(-1e-3, 1e-3),
                ],
            }
        })
        .collect()
}

fn toml_of(rows: &[Row], convention: &str, base: Option<&Matrix4<f64>>) -> String {
    let mut s = format!("name = \"t\"\nconvention = \"{convention}\"\ngravity = [0.3, -0.2, -9.81]\n");
    if let Some(b) = base {
        let r: Vec<String> =
            (0..4).map(|i| format!("[{}, {}, {}, {}]", b[(i, 0)], b[(i, 1)], b[(i, 2)], b[(i, 3)])).collect();
        s += &format!("base = [{}]\n", r.join(", "));
    }
    for r in rows {
        s += &format!(
            "[[link]]\njoint = \"{}\"\na = {:?}\nalpha = {:?}\nd = {:?}\ntheta = {:?}\noffset = {:?}\nmass = {:?}\ncom = {:?}\ninertia = {:?}\n",
            if r.prismatic { "prismatic" } else { "revolute" },
            r.a,
            r.alpha,
            r.d,
            r.theta,
            r.offset,
            r.mass,
            r.com,
            r.inertia
        );
    }
    s
}

/// DH frames `F_1..F_n` by direct products of the elementary transforms.
fn frames(rows: &[Row], modified: bool, base: &Matrix4<f64>, q: &[f64]) -> Vec<Matrix4<f64>> {
    let mut t = *base;
    let mut out = Vec::new();
    for (r, &qi) in rows.iter().zip(q) {
        let (th, d) = if r.prismatic { (r.theta, r.d + r.offset + qi) } else { (r.theta + r.offset + qi, r.d) };
        let a = if modified { rx(r.alpha) * tx(r.a) * rz(th) * tz(d) } else { rz(th) * tz(d) * tx(r.a) * rx(r.alpha) };
        t *= a;
        out.push(t);
    }
    out
}

/// Kinetic and potential energy from the direct frames: CoM velocities and angular velocities by
/// central differences along q̇, T = Σ ½ (m |v_c|² + ωᵀ R I_c Rᵀ ω), U = −Σ m gᵀ p_c.
fn energies(rows: &[Row], modified: bool, base: &Matrix4<f64>, q: &[f64], qd: &[f64]) -> (f64, f64) {
    let h = 1e-6;
    let g = nalgebra::Vector3::new(0.3, -0.2, -9.81);
    let qp: Vec<f64> = q.iter().zip(qd).map(|(a, b)| a + h * b).collect();
    let qm: Vec<f64> = q.iter().zip(qd).map(|(a, b)| a - h * b).collect();
    let (f0, fp, fm) =
        (frames(rows, modified, base, q), frames(rows, modified, base, &qp), frames(rows, modified, base, &qm));
    let mut t = 0.0;
    let mut u = 0.0;
    for (i, r) in rows.iter().enumerate() {
        let c = nalgebra::Vector4::new(r.com[0], r.com[1], r.com[2], 1.0);
        let p0 = (f0[i] * c).xyz();
        let v = ((fp[i] * c).xyz() - (fm[i] * c).xyz()) / (2.0 * h);
        let rot = |m: &Matrix4<f64>| m.fixed_view::<3, 3>(0, 0).into_owned();
        let dr = rot(&fp[i]) * rot(&fm[i]).transpose();
        let w = nalgebra::Vector3::new(dr[(2, 1)] - dr[(1, 2)], dr[(0, 2)] - dr[(2, 0)], dr[(1, 0)] - dr[(0, 1)])
            / (4.0 * h);
        let [ixx, iyy, izz, ixy, ixz, iyz] = r.inertia;
        let ic = nalgebra::Matrix3::new(ixx, ixy, ixz, ixy, iyy, iyz, ixz, iyz, izz);
        let iw = rot(&f0[i]) * ic * rot(&f0[i]).transpose();
        t += 0.5 * (r.mass * v.norm_squared() + w.dot(&(iw * w)));
        u -= r.mass * g.dot(&p0);
    }
    (t, u)
}

#[test]
fn random_tables_match_direct_products_in_both_conventions() {
    let mut rng = SplitMix64::new(7);
    for case in 0..12 {
        let modified = case % 2 == 1;
        let rows = random_rows(&mut rng, 2 + case % 6);
        let base = if case % 3 == 0 {
            Matrix4::new_translation(&nalgebra::Vector3::new(0.1, -0.3, 0.5)) * rz(0.7) * rx(-0.4)
        } else {
            Matrix4::identity()
        };
        let text = toml_of(&rows, if modified { "modified" } else { "standard" }, Some(&base));
        let robot = dh::from_str(&text, "random.toml").unwrap_or_else(|e| panic!("{e}\n{text}"));
        assert_eq!(robot.dof(), rows.len());
        let mut data = Data::new(&robot);
        for _ in 0..5 {
            let q = rng.vector(rows.len(), -2.0, 2.0);
            let qd = rng.vector(rows.len(), -1.5, 1.5);
            let want = frames(&rows, modified, &base, &q);
            fk::forward_kinematics(&robot, &mut data, &q).unwrap();
            for (i, w) in want.iter().enumerate() {
                let k = robot.frame_index(&format!("link{}", i + 1)).expect("frame link<i>");
                let got = fk::frame_pose(&robot, &data, k).to_homogeneous_rows();
                for r in 0..4 {
                    for c in 0..4 {
                        assert!((got[r][c] - w[(r, c)]).abs() < 1e-12, "case {case} link{} pose ({r},{c})", i + 1);
                    }
                }
            }
            let (t, u) = energies(&rows, modified, &base, &q, &qd);
            let t2 = energy::kinetic_energy(&robot, &mut data, &q, &qd).unwrap();
            let u2 = energy::potential_energy(&robot, &mut data, &q).unwrap();
            assert!((t - t2).abs() < 1e-7 * t.max(1.0), "case {case}: T = {t2}, direct {t}");
            assert!((u - u2).abs() < 1e-10 * u.abs().max(1.0), "case {case}: U = {u2}, direct {u}");
        }
    }
}

#[test]
fn names_limits_drive_and_tool_are_carried() {
    let text = r#"
name = "arm"
convention = "standard"
gravity = [0.0, 0.0, -9.81]
tool = [[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.1], [0.0, 0.0, 0.0, 1.0]]
[[link]]
name = "shoulder"
joint = "revolute"
a = 0.0
alpha = 1.5707963267948966
d = 0.3
mass = 2.0
limits = [-1.0, 2.0]
viscous_friction = 0.5
coulomb_friction = 0.2
rotor_inertia = 0.01
gear_ratio = 100.0
[[link]]
name = "slider"
joint = "prismatic"
a = 0.2
alpha = 0.0
d = 0.0
mass = 1.0
"#;
    let robot = dh::from_str(text, "arm.toml").unwrap();
    assert_eq!(robot.name(), "arm");
    assert_eq!(robot.joints()[0].name, "q1");
    assert_eq!(robot.bodies()[0].name, "shoulder");
    assert_eq!(robot.bodies()[1].name, "slider");
    let j = &robot.joints()[0];
    let l = j.limits.expect("limits");
    assert_eq!((l.lower, l.upper), (-1.0, 2.0));
    // The rotor inertia is rotor-side: reflected on the joint through the gear, IA = 0.01 · 100².
    assert_eq!(
        (j.drive.viscous_friction, j.drive.coulomb_friction, j.drive.rotor_inertia, j.drive.gear_ratio),
        (0.5, 0.2, 0.01 * 100.0 * 100.0, 100.0)
    );
    let tool = robot.frame_index("tool").expect("tool frame");
    assert_eq!(robot.frames()[tool].body, Some(1));
    // Frames: base, shoulder, slider, tool (the internal joint frames are not addressable).
    let names: Vec<&str> = robot.frames().iter().map(|f| f.name.as_str()).collect();
    assert_eq!(names, ["base", "shoulder", "slider", "tool"]);
    assert!(robot.warnings().is_empty(), "{:?}", robot.warnings());
}

fn err(text: &str) -> String {
    dh::from_str(text, "bad.toml").map(|_| ()).expect_err("must fail").to_string()
}

#[test]
fn malformed_tables_are_rejected_with_the_culprit_named() {
    let link = "[[link]]\njoint = \"revolute\"\na = 0.0\nalpha = 0.0\nd = 0.0\n";
    let e = err(&format!("convention = \"sideways\"\n{link}"));
    assert!(e.contains("bad.toml") && e.contains("sideways"), "{e}");
    let e = err(&format!("convention = \"standard\"\n{link}lenght = 2.0\n"));
    assert!(e.contains("lenght") && e.contains("line"), "{e}");
    let e = err("convention = \"standard\"\n[[link]]\njoint = \"revolute\"\na = 0.0\nd = 0.0\n");
    assert!(e.contains("alpha"), "{e}");
    let e = err(&format!("convention = \"standard\"\n{link}mass = nan\n"));
    assert!(e.contains("[[link]] 1") && e.contains("finite"), "{e}");
    let e = err(&format!("convention = \"standard\"\n{link}joint2 = 1\n"));
    assert!(e.contains("joint2"), "{e}");
    let e = err("convention = \"standard\"\n");
    assert!(e.contains("no links"), "{e}");
    let e = err(&format!("convention = \"standard\"\n{link}mass = 1.0\ninertia = [1.0, 1.0, 1.0, 2.0, 0.0, 0.0]\n"));
    assert!(e.contains("link1") && e.contains("positive semi-definite"), "{e}");
    let e = err(&format!(
        "convention = \"standard\"\nbase = [[2.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]]\n{link}"
    ));
    assert!(e.contains("base") && e.contains("rigid"), "{e}");
    let e = err(&format!("convention = \"standard\"\n{}", link.replace("revolute", "ball")));
    assert!(e.contains("bad.toml") && e.contains("ball") && e.contains("prismatic"), "{e}");
    let e = err(&format!("convention = \"standard\"\n{link}limits = [1.0, -1.0]\n"));
    assert!(e.contains("q1") && e.contains("limit"), "{e}");
}

#[test]
fn defaults_are_reported() {
    let robot = dh::from_str(
        "convention = \"modified\"\n[[link]]\njoint = \"revolute\"\na = 0.0\nalpha = 0.0\nd = 0.0\n",
        "d.toml",
    )
    .unwrap();
    let w: Vec<String> = robot.warnings().iter().map(|w| w.to_string()).collect();
    assert!(w.iter().any(|w| w.contains("gravity") && w.contains("-9.81")), "{w:?}");
    assert!(w.iter().any(|w| w.contains("[[link]] 1") && w.contains("massless")), "{w:?}");
}

#[test]
fn puma_inconsistent_inertia_is_a_warning_not_an_error() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../robots/puma560.toml");
    let robot = dh::from_str(&std::fs::read_to_string(path).unwrap(), path).unwrap();
    let w: Vec<String> = robot.warnings().iter().map(|w| w.to_string()).collect();
    assert!(w.iter().any(|w| w.contains("link1") && w.contains("triangle")), "{w:?}");
    assert!(w.iter().any(|w| w.contains("link3") && w.contains("triangle")), "{w:?}");
}
