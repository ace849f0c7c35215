//! The pseudo-inverse chain: seed 001's link-6 case, force and wrench identification at known
//! points, damped inverses near singularities, contact points on cylinders, geometry queries,
//! input checks and allocation.

use super::*;

#[test]
fn seed001_link6_off_origin_contact() {
    // Seed 001, "Collision link 6 – off origin": regulation from q0 = π/2 to q_d with computed
    // torque K_p = K_d = 200, 1 ms, K_o = 1000 (Euler, dead-beat), F = (0, −10, 0) N applied at the
    // world offset ⁰r_{6,c} = (0.05, 0.03, 0) m from frame 6's origin from t = 5 s.
    let robot = yumi();
    let mut s = Scenario {
        duration: 5.0,
        control_dt: 1e-3,
        substeps: 10,
        q0: vec![FRAC_PI_2; 7],
        qd0: vec![0.0; 7],
        reference: Reference::Setpoint(YUMI_QD.to_vec()),
        controller: Controller::ComputedTorque { kp: vec![200.0; 7], kd: vec![200.0; 7] },
        contacts: vec![],
        faults: vec![],
        sensors: Sensors::default(),
        friction: false,
    };
    // The body-frame point at the onset configuration (the simulator's contacts are body-fixed).
    let before = simulate(&robot, &robot, &s).unwrap();
    let q5 = before.last().unwrap().q_true.clone();
    let mut d = RuntimeDynamics::new(robot.clone());
    let x6 = d.body_pose(5, &q5).unwrap();
    let r6c = Vec3::new(0.05, 0.03, 0.0);
    let force = Vec3::new(0.0, -10.0, 0.0);
    let point_body = x6.rot.transpose() * r6c;
    s.duration = 5.03;
    s.contacts = vec![Contact { rise: 0.0, body: 5, point: point_body, force, start: 5.0, end: f64::INFINITY }];
    let (log, r) = run(&robot, &s, Discretization::Euler, 1000.0);

    // Detection with seed 001's ε_nom = [0.05 0.05 0.03 0.05 …] e^{1−30t}, with that amplitude kept
    // as a floor (as in tests/observers.rs) so that the threshold does not vanish.
    let amp = vec![0.05, 0.05, 0.03, 0.05, 0.05, 0.05, 0.05];
    let eps = Threshold::Exponential { amplitude: amp.clone(), b: 1.0, c: 30.0, floor: amp };
    let k = log.iter().zip(&r).position(|(x, r)| eps.any_exceeded(r, x.t)).expect("detected");
    let t_det = log[k].t;
    let exceeded: Vec<bool> = (0..7).map(|i| eps.exceeded(&r[k], i, t_det)).collect();
    let isolated = colliding_body(&robot, &exceeded);
    // With the paper's pure exponential (no floor) every non-zero component counts at t = 5 s.
    let nonzero: Vec<bool> = r[k].iter().map(|v| v.abs() > 1e-9).collect();
    eprintln!(
        "seed 001 link 6 off origin: detected at t = {t_det:.3} s (paper 5.001); r = {:?}",
        r[k].iter().map(|v| format!("{v:+.4}")).collect::<Vec<_>>()
    );
    eprintln!(
        "  isolated body with the 0.05 floor: {:?} (link {:?}); with ε → 0 (any |r_i| > 1e-9): link {:?} (paper: 6)",
        isolated,
        isolated.map(|b| b + 1),
        colliding_body(&robot, &nonzero).map(|b| b + 1)
    );
    assert!((t_det - 5.001).abs() < 1e-9, "detected at {t_det}");

    // Identification on link 6 at the detection sample and 10 ms later, with the paper's plain
    // pseudo-inverse. At q_d the link-6 Jacobian is ill-conditioned (axes 1 and 3 nearly
    // parallel, σ_min ≈ 2e-3) and the seed's force lies along its weak direction.
    let mut est = ContactEstimator::new(7);
    est.wrench_inverse.damping = Damping::None;
    est.point_inverse.damping = Damping::None;
    for damping in
        [Damping::Adaptive { epsilon: 1e-3, lambda_max: 1e-2 }, Damping::Adaptive { epsilon: 0.02, lambda_max: 0.05 }]
    {
        let mut e = ContactEstimator::new(7);
        e.wrench_inverse.damping = damping;
        let w = e.wrench(&mut d, 5, &log[k].q, &r[k]).unwrap();
        eprintln!(
            "  with {damping:?}: f̂ = {} N (λ = {:.3}, σ_min = {:.1e})",
            fmt(&w.force),
            w.info.lambda,
            w.info.sigma_min
        );
    }
    // Link 6's cylinder with its lower cap through the contact point (q(5 s) is 0.01 rad from q_d).
    let (body_x_shape, shape) = z_cylinder(point_body.z, 0.05, 0.06);
    let shell = vec![Collision { link: "link6".into(), body_x_shape, shape }];
    for kk in [k, k + 10] {
        let x = &log[kk];
        let loc = est.localize(&mut d, 5, &shell, &x.q, &r[kk]).unwrap();
        let w = &loc.wrench;
        // The paper's "estimated momentum" is the moment of F̂_ext at the estimated point.
        let m_at_foot = w.moment - loc.line.foot_world.cross(&w.force);
        eprintln!(
            "  t = {:.3}: ⁰r_6,d = {} m (paper (0.0509, 0, −0.018), expected (0.05, 0, 0)); f̂ = {} N (paper \
             (−0.0067, −9.9626, 0.0659)); moment at ⁰r_6,d = {} N·m (paper (0, 0.0168, −0.0001)); m̂ about the \
             origin = {} N·m (exact (0, 0, −0.5)); rank {} cond {:.1}",
            x.t,
            fmt(&loc.line.foot_world),
            fmt(&w.force),
            fmt(&m_at_foot),
            fmt(&w.moment),
            w.info.rank,
            w.info.condition
        );
        let truth_world = x6.rot * point_body;
        eprintln!(
            "  contact point on the link-6 cylinder ({:?}): {} m (body), true {} m; error {:.2e} m; force at it {} N",
            loc.point.kind,
            fmt(&loc.point.point_body),
            fmt(&point_body),
            (loc.point.point_body - point_body).norm(),
            fmt(&loc.force.force)
        );
        assert_eq!(w.info.rank, 6);
        assert!((loc.line.foot_world - Vec3::new(0.05, 0.0, 0.0)).norm() < 2e-3, "foot {}", fmt(&loc.line.foot_world));
        assert!((w.force - force).norm() < 0.05, "f̂ = {}", fmt(&w.force));
        assert!(w.moment.norm() < 0.01 + (truth_world.cross(&force)).norm());
        assert_eq!(loc.point.kind, PointKind::Entry);
        assert!((loc.point.point_body - point_body).norm() < 2e-3);
        assert!((loc.force.force - force).norm() < 0.05);
    }
}

/// Residual after the contact's transient, and the exact `τ_ext` of the same sample.
struct Case {
    name: String,
    body: usize,
    point: Vec3,
    force_world: Vec3,
}

fn identification_cases(robot: &Robot, q0: &[Real], bodies: &[usize], tag: &str) -> Vec<Case> {
    let mut cases = Vec::new();
    for &b in bodies {
        let c = &cylinders(robot, b)[0];
        for (i, &(theta, s, tilt, mix)) in
            [(0.3, 0.2, 0.3, 0.0), (2.5, -0.4, 0.0, 0.0), (4.4, 0.6, 0.4, 0.5)].iter().enumerate()
        {
            // Link 7 of YuMi is tiny (M₇₇ ≈ 1.6e-5 kg·m²): keep its forces radial.
            let (tilt, mix) = if tag == "YuMi" && b == 6 { (tilt, 0.0) } else { (tilt, mix) };
            let (p, _, f) = side_contact(c, theta, s, 12.0, tilt, mix);
            cases.push(Case {
                name: format!("{tag} link {} #{i}", b + 1),
                body: b,
                point: p,
                force_world: world_force(robot, b, q0, &f),
            });
        }
    }
    cases
}

#[test]
fn force_and_wrench_identification_at_known_points_on_yumi_and_panda() {
    let mut worst_force = 0.0f64;
    for (robot, q0, tag) in [(yumi(), YUMI_Q.to_vec(), "YuMi"), (panda(), PANDA_Q.to_vec(), "Panda")] {
        let n = robot.dof();
        let mut d = RuntimeDynamics::new(robot.clone());
        let mut est = ContactEstimator::new(n);
        for case in identification_cases(&robot, &q0, &[2, 3, 4, 5, 6], tag) {
            let contact = Contact {
                rise: 0.0,
                body: case.body,
                point: case.point,
                force: case.force_world,
                start: 0.05,
                end: 1.0,
            };
            let (log, r) =
                run(&robot, &hold(&q0, 0.35, vec![contact], Sensors::default()), Discretization::Exact, 200.0);
            let k = log.len() - 1;
            let x = &log[k];
            let truth = case.force_world;
            // Exact τ_ext (isolates the inversion) and the observer's residual (the pipeline).
            let fe = est.contact_force(&mut d, case.body, &case.point, &x.q_true, &x.tau_ext).unwrap();
            let fr = est.contact_force(&mut d, case.body, &case.point, &x.q, &r[k]).unwrap();
            let w = est.wrench(&mut d, case.body, &x.q, &r[k]).unwrap();
            let p_world = d.body_pose(case.body, &x.q).unwrap().rot * case.point;
            let m_true = p_world.cross(&truth);
            eprintln!(
                "{:<16} rank J_c {} (cond {:>6.1}), J_i {}: |f̂ − f| = {:.2e} N (τ_ext), {:.2e} N (r); wrench |f̂ − f| = \
                 {:.2e} N, |m̂ − m| = {:.2e} N·m",
                case.name,
                fr.info.rank,
                fr.info.condition,
                w.info.rank,
                (fe.force - truth).norm(),
                (fr.force - truth).norm(),
                (w.force - truth).norm(),
                (w.moment - m_true).norm()
            );
            if tag == "Panda" && case.body == 2 {
                // Panda's shoulder axes 1–3 meet at one point o: a force on link 3 along p − o
                // exerts no joint torque. The minimum-norm estimate is the observable part.
                assert_eq!(fr.info.rank, 2, "{}", case.name);
                let o = d.body_pose(1, &x.q_true).unwrap().trans;
                let u = (d.body_pose(2, &x.q_true).unwrap().transform_point(&case.point) - o).normalize();
                let observable = truth - u * u.dot(&truth);
                assert!((fe.force - observable).norm() < 1e-6 * truth.norm(), "{}: {}", case.name, fmt(&fe.force));
                assert!(fe.cost < 1e-12, "{}: the estimate explains τ_ext", case.name);
                continue;
            }
            assert_eq!(fr.info.rank, 3, "{}", case.name);
            assert!((fe.force - truth).norm() < 1e-6 * truth.norm(), "{}: {}", case.name, fmt(&fe.force));
            assert!(
                (fr.force - truth).norm() < 0.01 * truth.norm(),
                "{}: {} vs {}",
                case.name,
                fmt(&fr.force),
                fmt(&truth)
            );
            worst_force = worst_force.max((fr.force - truth).norm() / truth.norm());
            if w.info.rank == 6 {
                assert!((w.force - truth).norm() < 0.01 * truth.norm(), "{}: wrench force", case.name);
                assert!((w.moment - m_true).norm() < 0.01 * m_true.norm().max(0.1), "{}: wrench moment", case.name);
            }
            // Without the point, links with rank J_i < 6 only give the minimum-norm wrench.
            assert_eq!(w.info.rank, (case.body + 1).min(6), "{}", case.name);
        }
    }
    eprintln!("worst relative force error from the residual: {:.2e}", worst_force);
}

#[test]
fn damped_inverse_stays_bounded_near_a_singularity() {
    // Panda near its stretched, aligned configuration (axes 1, 3, 5, 7 nearly collinear): the
    // Jacobian of link 7 has a tiny singular value; the residual carries 0.05 N·m noise only.
    let robot = panda();
    let mut d = RuntimeDynamics::new(robot.clone());
    let q = [0.0, 1e-4, 0.0, -1e-4, 0.0, 1e-4, 0.0];
    let r = [0.03, -0.05, 0.04, 0.02, -0.05, 0.01, 0.05];
    let rnorm = r.iter().map(|v| v * v).sum::<Real>().sqrt();
    let mut plain = ContactEstimator::new(7);
    plain.wrench_inverse = InverseConfig { damping: Damping::None, rank_tolerance: 1e-9 };
    let wp = plain.wrench(&mut d, 6, &q, &r).unwrap();
    let mut damped = ContactEstimator::new(7);
    damped.wrench_inverse = InverseConfig { damping: Damping::Constant(0.05), rank_tolerance: 1e-9 };
    let wd = damped.wrench(&mut d, 6, &q, &r).unwrap();
    let adaptive = ContactEstimator::new(7).wrench(&mut d, 6, &q, &r).unwrap();
    let norm = |w: &resgen_runtime::observers::contact::WrenchEstimate| w.to_vector().norm();
    eprintln!(
        "near-singular Panda link 7: σ_min = {:.2e}, σ_max = {:.2}; ‖F̂‖ plain {:.3e}, damped λ = 0.05 {:.3e} (bound \
         ‖r‖/2λ = {:.3e}), adaptive (λ = {:.3}) {:.3e}",
        wp.info.sigma_min_all,
        wp.info.sigma_max,
        norm(&wp),
        norm(&wd),
        rnorm / 0.1,
        adaptive.info.lambda,
        norm(&adaptive)
    );
    assert!(wp.info.sigma_min_all < 1e-3);
    assert!(norm(&wp) > 100.0, "the plain pseudo-inverse amplifies the noise");
    assert!(norm(&wd) <= rnorm / 0.1 + 1e-9 && norm(&wd) < 2.0);
    assert!(adaptive.info.lambda > 0.009 && norm(&adaptive) < 2.0);
    // At the exact singularity the rank drops and nothing becomes non-finite.
    let w0 = plain.wrench(&mut d, 6, &[0.0; 7], &r).unwrap();
    let wd0 = damped.wrench(&mut d, 6, &[0.0; 7], &r).unwrap();
    eprintln!(
        "  at q = 0: rank {}, σ_min {:.1e}; ‖F̂‖ plain {:.3e}, damped {:.3e}",
        w0.info.rank,
        w0.info.sigma_min_all,
        w0.to_vector().norm(),
        wd0.to_vector().norm()
    );
    assert!(w0.to_vector().iter().all(|v| v.is_finite()) && wd0.to_vector().norm() < 2.0);
    // A genuine contact near the singularity: the damped force at the known point stays accurate in
    // the well-observed directions and finite overall.
    let c = &cylinders(&robot, 5)[0];
    let (p, _, fb) = side_contact(c, 1.0, 0.0, 10.0, 0.2, 0.3);
    let f = world_force(&robot, 5, &q, &fb);
    let mut jac = DMatrix::zeros(6, 7);
    d.point_jacobian(5, &p, &q, &mut jac).unwrap();
    let tau: Vec<Real> = (0..7).map(|j| r[j] + (0..3).map(|i| jac[(i, j)] * f[i]).sum::<Real>()).collect();
    let fr = damped.contact_force(&mut d, 5, &p, &q, &tau).unwrap();
    eprintln!(
        "  force at a known point on link 6: {} N vs {} N (rank {}, cond {:.1})",
        fmt(&fr.force),
        fmt(&f),
        fr.info.rank,
        fr.info.condition
    );
    assert!(fr.force.iter().all(|v| v.is_finite()) && (fr.force - f).norm() < 0.2 * f.norm());
}

#[test]
fn contact_point_on_cylinder_links_from_the_line_of_action() {
    let mut worst = 0.0f64;
    for (robot, q0, tag, bodies) in
        [(yumi(), YUMI_Q.to_vec(), "YuMi", vec![5usize, 6]), (panda(), PANDA_Q.to_vec(), "Panda", vec![5, 6])]
    {
        let mut d = RuntimeDynamics::new(robot.clone());
        let mut est = ContactEstimator::new(robot.dof());
        for &b in &bodies {
            let shapes = cylinders(&robot, b);
            for (i, &(theta, s, tilt, mix)) in
                [(0.2, 0.1, 0.0, 0.0), (1.9, -0.5, 0.35, 0.0), (3.6, 0.4, 0.3, 1.0), (5.1, -0.2, 0.5, 0.5)]
                    .iter()
                    .enumerate()
            {
                let mix = if tag == "YuMi" && b == 6 { 0.0 } else { mix };
                let (p, n, fb) = side_contact(&shapes[0], theta, s, 15.0, tilt, mix);
                let f = world_force(&robot, b, &q0, &fb);
                let contact = Contact { rise: 0.0, body: b, point: p, force: f, start: 0.05, end: 1.0 };
                let (log, r) =
                    run(&robot, &hold(&q0, 0.35, vec![contact], Sensors::default()), Discretization::Exact, 200.0);
                let k = log.len() - 1;
                let loc = est.localize(&mut d, b, &shapes, &log[k].q, &r[k]).unwrap();
                let err = (loc.point.point_body - p).norm();
                worst = worst.max(err);
                eprintln!(
                    "{tag} link {} #{i}: {:?}, point error {:.2e} m, normal error {:.1e}, |f̂ − f| = {:.2e} N, moment along f \
                     {:.1e} N·m",
                    b + 1,
                    loc.point.kind,
                    err,
                    (loc.point.normal_body - n).norm(),
                    (loc.force.force - f).norm(),
                    loc.line.moment_along_force
                );
                assert_eq!(loc.point.kind, PointKind::Entry);
                assert!(err < 3e-3, "{tag} link {} #{i}: error {err}", b + 1);
                assert!((loc.force.force - f).norm() < 0.05 * f.norm());
            }
        }
    }
    eprintln!("worst contact-point error (exact model, no noise): {:.2e} m", worst);
}

#[test]
fn geometry_primitives_and_fallbacks() {
    // Box, sphere, capsule: entry points of a line along −x at height 0.01.
    let (o, dir) = (Vec3::new(1.0, 0.0, 0.01), -Vec3::x());
    let cases = [
        (Shape::Box { size: Vec3::new(0.2, 0.1, 0.1) }, 0.9),
        (Shape::Sphere { radius: 0.1 }, 1.0 - (0.01f64 - 0.0001).sqrt()),
        (Shape::Capsule { radius: 0.05, length: 0.2 }, 0.95),
        (Shape::Cylinder { radius: 0.05, length: 0.2 }, 0.95),
    ];
    for (shape, expected) in &cases {
        let (lin, lout) = line_interval(shape, &o, &dir).unwrap();
        assert!((lin - expected).abs() < 1e-12 && lout > lin, "{shape:?}: {lin}");
        let p = o + dir * lin;
        assert!(signed_distance(shape, &p).unwrap().abs() < 1e-12);
        let (q, nrm) = closest_surface_point(shape, &p).unwrap();
        assert!((q - p).norm() < 1e-12 && nrm.dot(&dir) < 0.0, "{shape:?}");
        // Off the surface along the normal, outside and inside: projected back to p.
        for h in [0.003, -0.003] {
            let (q2, n2) = closest_surface_point(shape, &(p + nrm * h)).unwrap();
            assert!((q2 - p).norm() < 1e-9 && (n2 - nrm).norm() < 1e-9, "{shape:?} {h}");
            assert!((signed_distance(shape, &(p + nrm * h)).unwrap() - h).abs() < 1e-9);
        }
    }
    // Capsule caps and box interior projection.
    let cap = Shape::Capsule { radius: 0.05, length: 0.2 };
    let (lin, _) = line_interval(&cap, &Vec3::new(0.0, 0.0, 1.0), &-Vec3::z()).unwrap();
    assert!((lin - 0.85).abs() < 1e-12);
    let (q, n) =
        closest_surface_point(&Shape::Box { size: Vec3::new(0.2, 0.1, 0.4) }, &Vec3::new(0.01, 0.04, 0.0)).unwrap();
    assert!((q - Vec3::new(0.01, 0.05, 0.0)).norm() < 1e-12 && (n - Vec3::y()).norm() < 1e-12);

    // A line that misses: the closest surface point, flagged.
    let body = Transform::identity();
    let shapes = vec![Collision {
        link: "l".into(),
        body_x_shape: Transform::new(frame_with_z(&Vec3::x()), Vec3::new(0.0, 0.0, 0.1)),
        shape: Shape::Cylinder { radius: 0.05, length: 0.3 },
    }];
    // Force along −y through (0, −∞..∞, 0.2): axis of the cylinder is x at z = 0.1, radius 5 cm.
    let f = Vec3::new(0.0, -5.0, 0.0);
    let m = Vec3::new(0.0, 0.0, 0.2).cross(&f);
    let line = LineOfAction::from_wrench(&f, &m, &body, 1e-6).unwrap();
    let c = intersect(&line, &shapes);
    assert_eq!(c.kind, PointKind::ClosestToLine);
    assert!((c.point_body - Vec3::new(0.0, 0.0, 0.15)).norm() < 1e-6, "{}", fmt(&c.point_body));
    assert!((c.distance_to_line - 0.05).abs() < 1e-6);
    // Hitting it from above, pushing down: the entry is the top of the cylinder, not the bottom.
    let f = Vec3::new(0.0, 0.0, -5.0);
    let m = Vec3::new(0.02, 0.0, 0.0).cross(&f);
    let c = intersect(&LineOfAction::from_wrench(&f, &m, &body, 1e-6).unwrap(), &shapes);
    assert_eq!(c.kind, PointKind::Entry);
    assert!((c.point_body - Vec3::new(0.02, 0.0, 0.15)).norm() < 1e-9 && (c.normal_body - Vec3::z()).norm() < 1e-9);
    // Pulling (force up) enters from below.
    let c = intersect(&LineOfAction::from_wrench(&-f, &-m, &body, 1e-6).unwrap(), &shapes);
    assert!((c.point_body - Vec3::new(0.02, 0.0, 0.05)).norm() < 1e-9);

    // Meshes (Panda's own collision geometry): the line's foot, flagged; no particle filter.
    let p = panda_description().build().unwrap();
    let meshes = &p.bodies()[5].collisions;
    assert!(!meshes.is_empty() && meshes.iter().all(|c| matches!(c.shape, Shape::Mesh { .. })));
    let line = LineOfAction::from_wrench(&Vec3::new(1.0, 0.0, 0.0), &Vec3::new(0.0, 0.1, 0.0), &body, 1e-6).unwrap();
    let c = intersect(&line, meshes);
    assert_eq!(c.kind, PointKind::Unsupported);
    assert_eq!(c.point_body, line.foot_body);
    assert_eq!(ContactParticleFilter::new(7, 5, meshes, CpfConfig::new(7, 0.1)).unwrap_err(), ContactError::NoGeometry);
    // No force, no line.
    assert!(matches!(
        LineOfAction::from_wrench(&Vec3::zeros(), &Vec3::x(), &body, 1e-6),
        Err(ContactError::NoForce { .. })
    ));
}

#[test]
fn bad_inputs_are_reported_not_panicking() {
    let robot = yumi();
    let mut d = RuntimeDynamics::new(robot.clone());
    let mut est = ContactEstimator::new(7);
    let q = YUMI_QD;
    assert!(est.wrench(&mut d, 9, &q, &[0.0; 7]).is_err());
    assert!(est.wrench(&mut d, 5, &q, &[0.0; 6]).is_err());
    let mut bad = [0.1; 7];
    bad[2] = f64::NAN;
    assert!(est.wrench(&mut d, 5, &q, &bad).is_err());
    // Zero residual: zero wrench, and no line of action.
    let w = est.wrench(&mut d, 5, &q, &[0.0; 7]).unwrap();
    assert_eq!(w.to_vector().norm(), 0.0);
    assert!(est.line_of_action(&w).is_err());
    assert!(est.localize(&mut d, 5, &cylinders(&robot, 5), &q, &[0.0; 7]).is_err());
    let mut pf = ContactParticleFilter::new(7, 5, &cylinders(&robot, 5), CpfConfig::new(7, 0.1)).unwrap();
    assert!(pf.update(&mut d, &q, &[0.1; 7]).is_err(), "not initialized");
    pf.initialize(&Vec3::new(0.0, 0.06, 0.0)).unwrap();
    assert!(pf.update(&mut d, &q, &bad).is_err());
    assert!(pf.update(&mut d, &q, &[0.1; 7]).is_ok());
    assert!(
        ContactParticleFilter::new(7, 5, &cylinders(&robot, 5), CpfConfig { particles: 0, ..CpfConfig::new(7, 0.1) })
            .is_err()
    );
}

#[test]
fn estimator_and_particle_filter_do_not_allocate() {
    let robot = yumi();
    let mut d = RuntimeDynamics::new(robot.clone());
    let shapes = cylinders(&robot, 5);
    let mut est = ContactEstimator::new(7);
    let q = YUMI_QD;
    let r = [0.3, -0.2, 0.1, 0.4, -0.1, 0.2, 0.0];
    let mut cfg = CpfConfig::new(7, 0.05);
    cfg.constraint = ForceConstraint::FrictionCone { mu: 0.5, edges: 4 };
    let mut pf = ContactParticleFilter::new(7, 5, &shapes, cfg).unwrap();
    pf.initialize(&Vec3::new(0.0, -0.06, 0.0)).unwrap();
    pf.update(&mut d, &q, &r).unwrap();
    let mut cfg = CpfConfig::new(7, 0.05);
    cfg.estimate = EstimateMode::Best;
    let mut push = ContactParticleFilter::new(7, 5, &shapes, cfg).unwrap();
    push.initialize_spread();
    let info = allocation_counter::measure(|| {
        for _ in 0..3 {
            push.update(&mut d, &q, &r).unwrap();
        }
        for _ in 0..5 {
            let loc = est.localize(&mut d, 5, &shapes, &q, &r).unwrap();
            let _ = est.contact_force(&mut d, 5, &loc.point.point_body, &q, &r).unwrap();
            let _ = est.wrench(&mut d, 3, &q, &r).unwrap();
            pf.initialize(&loc.point.point_body).unwrap();
            for _ in 0..3 {
                pf.update(&mut d, &q, &r).unwrap();
            }
        }
    });
    assert_eq!(info.count_total, 0);
}
