//! The contact chain (normal equations, wrench, line of action, contact point, force at a point)
//! and the contact particle filter under hostile configurations, shapes and samples.

use proptest::prelude::*;
use resgen_runtime::model::{Collision, Shape};
use resgen_runtime::observers::contact::{
    ContactError, ContactEstimator, ContactPoint, Damping, ForceEstimate, InverseConfig, InverseInfo, LineOfAction,
    WrenchEstimate,
};
use resgen_runtime::observers::particle_filter::{
    ContactParticleFilter, CpfConfig, CpfEstimate, EstimateMode, ForceConstraint, Particle,
};
use resgen_runtime::spatial::{Real, Transform, Vec3, rot_axis};

use super::*;

fn size() -> impl Strategy<Value = Real> {
    prop_oneof![12 => 0.01..0.3f64, 1 => hostile()]
}

fn shape() -> impl Strategy<Value = Shape> {
    prop_oneof![
        (size(), size(), size()).prop_map(|(x, y, z)| Shape::Box { size: Vec3::new(x, y, z) }),
        (size(), size()).prop_map(|(radius, length)| Shape::Cylinder { radius, length }),
        (size(), size()).prop_map(|(radius, length)| Shape::Capsule { radius, length }),
        size().prop_map(|radius| Shape::Sphere { radius }),
        Just(Shape::Mesh { filename: "link.stl".into(), scale: Vec3::repeat(1.0) }),
    ]
}

fn collision() -> impl Strategy<Value = Collision> {
    let offset = prop_oneof![12 => -0.2..0.2f64, 1 => hostile()];
    (shape(), -1.0..1.0f64, -1.0..1.0f64, 0.1..1.0f64, -3.0..3.0f64, offset.clone(), offset.clone(), offset).prop_map(
        |(shape, ax, ay, az, angle, x, y, z)| Collision {
            link: "body".into(),
            body_x_shape: Transform::new(rot_axis(&Vec3::new(ax, ay, az).normalize(), angle), Vec3::new(x, y, z)),
            shape,
        },
    )
}

/// Whether a shape is usable by the contact chain: a primitive with sizes in `[0, 1e6]` m in a
/// frame with an offset within 1e6 m (meshes are skipped, not refused).
fn collision_ok(c: &Collision) -> bool {
    let size = |v: &Real| (0.0..=1e6).contains(v);
    let t = &c.body_x_shape;
    let frame = t.rot.iter().all(|v| v.abs() <= 1.0 + 1e-6) && t.trans.iter().all(|v| v.abs() <= 1e6);
    let sizes = match &c.shape {
        Shape::Box { size: s } => s.iter().all(size),
        Shape::Cylinder { radius, length } | Shape::Capsule { radius, length } => size(radius) && size(length),
        Shape::Sphere { radius } => size(radius),
        Shape::Mesh { .. } => return true,
    };
    frame && sizes
}

fn inverse_config() -> impl Strategy<Value = InverseConfig> {
    let v = || prop_oneof![6 => 0.0..0.05f64, 1 => hostile()];
    let damping = prop_oneof![
        Just(Damping::None),
        v().prop_map(Damping::Constant),
        (v(), v()).prop_map(|(epsilon, lambda_max)| Damping::Adaptive { epsilon, lambda_max }),
    ];
    (damping, prop_oneof![6 => 0.0..1e-3f64, 1 => hostile()])
        .prop_map(|(damping, rank_tolerance)| InverseConfig { damping, rank_tolerance })
}

fn inverse_ok(c: &InverseConfig) -> bool {
    let ok = |v: Real| v.is_finite() && v >= 0.0;
    ok(c.rank_tolerance)
        && match c.damping {
            Damping::None => true,
            Damping::Constant(l) => ok(l),
            Damping::Adaptive { epsilon, lambda_max } => ok(epsilon) && ok(lambda_max),
        }
}

fn finite(xs: &[Real]) -> bool {
    xs.iter().all(|v| v.is_finite())
}

fn info_ok(i: &InverseInfo) -> bool {
    finite(&[i.sigma_max, i.sigma_min, i.sigma_min_all, i.lambda]) && (i.condition.is_finite() || i.rank == 0)
}

fn wrench_ok(w: &WrenchEstimate) -> bool {
    let x = &w.world_x_body;
    finite(w.force.as_slice())
        && finite(w.moment.as_slice())
        && finite(x.rot.as_slice())
        && finite(x.trans.as_slice())
        && info_ok(&w.info)
        && w.fit_error.is_finite()
}

fn line_ok(l: &LineOfAction) -> bool {
    [l.foot_world, l.foot_body, l.direction_world, l.direction_body, l.origin_world]
        .iter()
        .all(|v| finite(v.as_slice()))
        && finite(&[l.force_norm, l.moment_along_force])
}

fn point_ok(p: &ContactPoint) -> bool {
    finite(p.point_body.as_slice()) && finite(p.normal_body.as_slice()) && finite(&[p.lambda, p.distance_to_line])
}

fn force_ok(f: &ForceEstimate) -> bool {
    finite(f.force.as_slice()) && finite(f.point_world.as_slice()) && info_ok(&f.info) && f.cost.is_finite()
}

/// Whether a contact call's arguments are malformed (the call must then fail).
fn malformed(n: usize, body: usize, q: &[Real], r: &[Real]) -> bool {
    body >= n || q.len() != n || r.len() != n || !finite(q) || !finite(r)
}

proptest! {
    #![proptest_config(config(96))]

    #[test]
    fn contact_chain_is_finite_or_refused(
        (n, seed) in (0..=4usize, 0..6u64),
        body in 0..5usize,
        (q, r) in (arg(4), arg(4)),
        point in prop::collection::vec(hostile(), 3),
        collisions in prop::collection::vec(collision(), 0..3),
        (wrench_inverse, point_inverse) in (inverse_config(), inverse_config()),
        min_force in prop_oneof![6 => 0.0..1e-3f64, 1 => hostile()],
        weights in prop::collection::vec(prop_oneof![6 => 0.1..10.0f64, 1 => hostile()], 0..=5),
    ) {
        let (_, mut d) = robot(n, seed);
        let (q, r): (Vec<Real>, Vec<Real>) = (q.into_iter().take(n).collect(), r.into_iter().take(n).collect());
        let mut est = ContactEstimator::new(n);
        let w_before = est.weights().to_vec();
        let set = est.set_weights(&weights);
        let w_ok = weights.len() == n && weights.iter().all(|&w| positive(w));
        prop_assert_eq!(set.is_ok(), w_ok);
        if !w_ok {
            prop_assert_eq!(est.weights(), w_before.as_slice());
        }
        est.wrench_inverse = wrench_inverse;
        est.point_inverse = point_inverse;
        est.min_force = min_force;
        let bad = malformed(n, body, &q, &r);
        let weights = est.weights().to_vec();

        match est.wrench(&mut d, body, &q, &r) {
            Ok(w) => {
                prop_assert!(!bad && inverse_ok(&wrench_inverse));
                prop_assert!(wrench_ok(&w), "{w:?}");
                if let Ok(line) = est.line_of_action(&w) {
                    prop_assert!(min_force.is_finite() && min_force >= 0.0);
                    prop_assert!(line_ok(&line), "{line:?}");
                }
            }
            Err(e) => prop_assert!(!matches!(e, ContactError::NoForce { .. } | ContactError::NoGeometry), "{e:?}"),
        }
        let p = Vec3::new(point[0], point[1], point[2]);
        match est.contact_force(&mut d, body, &p, &q, &r) {
            Ok(f) => {
                prop_assert!(!bad && inverse_ok(&point_inverse) && finite(&point));
                prop_assert!(force_ok(&f), "{f:?}");
            }
            Err(e) => prop_assert!(!matches!(e, ContactError::NoForce { .. } | ContactError::NoGeometry), "{e:?}"),
        }
        match est.localize(&mut d, body, &collisions, &q, &r) {
            Ok(l) => {
                prop_assert!(!bad && collisions.iter().all(collision_ok));
                prop_assert!(wrench_ok(&l.wrench) && line_ok(&l.line) && point_ok(&l.point) && force_ok(&l.force), "{l:?}");
            }
            Err(ContactError::Config(_)) => {
                let settings_ok = inverse_ok(&wrench_inverse)
                    && inverse_ok(&point_inverse)
                    && min_force.is_finite()
                    && min_force >= 0.0;
                prop_assert!(!(settings_ok && collisions.iter().all(collision_ok)));
            }
            Err(_) => {}
        }
        prop_assert_eq!(est.weights(), weights.as_slice());
        // No NaN in the workspace (the settings, which the test set, aside).
        (est.wrench_inverse, est.point_inverse, est.min_force) = (InverseConfig::default(), InverseConfig::default(), 0.0);
        check_clean(&est)?;
    }
}

fn cpf_config(n: usize) -> impl Strategy<Value = CpfConfig> {
    let std = || prop_oneof![8 => 0.0..0.05f64, 1 => hostile()];
    let constraint = prop_oneof![
        Just(ForceConstraint::Free),
        Just(ForceConstraint::Push),
        (prop_oneof![6 => 0.0..1.5f64, 1 => hostile()], 0..10usize)
            .prop_map(|(mu, edges)| ForceConstraint::FrictionCone { mu, edges }),
    ];
    (
        (0..12usize, std(), std()),
        prop_oneof![9 => Just(n), 1 => 0..=n + 1]
            .prop_flat_map(|m| prop::collection::vec(prop_oneof![8 => 0.01..1.0f64, 1 => hostile()], m)),
        prop_oneof![8 => 0.0..=1.0f64, 1 => hostile()],
        constraint,
        inverse_config(),
        prop_oneof![Just(EstimateMode::WeightedMean), Just(EstimateMode::Best)],
        any::<u64>(),
    )
        .prop_map(
            |(
                (particles, motion_std, init_std),
                measurement_std,
                resample_threshold,
                constraint,
                inverse,
                estimate,
                seed,
            )| {
                CpfConfig {
                    particles,
                    motion_std,
                    init_std,
                    measurement_std,
                    resample_threshold,
                    constraint,
                    inverse,
                    estimate,
                    seed,
                }
            },
        )
}

fn cpf_ok(c: &CpfConfig, n: usize, body: usize, collisions: &[Collision]) -> bool {
    let nonneg = |v: Real| v.is_finite() && v >= 0.0;
    let cone = match c.constraint {
        ForceConstraint::FrictionCone { mu, edges } => nonneg(mu) && (3..=8).contains(&edges),
        _ => true,
    };
    body < n
        && c.measurement_std.len() == n
        && c.measurement_std.iter().all(|&s| positive(s) && (1.0 / (s * s)).is_finite())
        && c.particles > 0
        && (0.0..=1e6).contains(&c.motion_std)
        && (0.0..=1e6).contains(&c.init_std)
        && (0.0..=1.0).contains(&c.resample_threshold)
        && cone
        && inverse_ok(&c.inverse)
        && collisions.iter().all(collision_ok)
        && collisions.iter().any(|c| !matches!(c.shape, Shape::Mesh { .. }))
}

fn particle_bits(p: &Particle) -> Vec<u64> {
    let mut b = bits(p.point.iter().chain(p.normal.iter()).chain(p.force.iter()).chain([&p.cost, &p.weight]));
    b.push(p.shape as u64);
    b
}

fn cpf_snapshot(pf: &ContactParticleFilter) -> Vec<u64> {
    let mut s: Vec<u64> = pf.particles().iter().flat_map(particle_bits).collect();
    let (updates, resamples) = pf.counts();
    s.extend([u64::from(pf.is_initialized()), updates as u64, resamples as u64]);
    s
}

fn estimate_ok(e: &CpfEstimate) -> bool {
    [e.point_body, e.point_world, e.normal_body, e.force].iter().all(|v| finite(v.as_slice()))
        && finite(&[e.cost, e.ess, e.spread])
}

/// Joints, seed, body, shapes, configuration and the calls of one particle-filter case.
type CpfCase = (usize, u64, usize, Vec<Collision>, CpfConfig, Vec<Vec<Vec<f64>>>);

/// One call on the filter: an update with `[q, r]`, an initialization around a point (one
/// three-element list), or a spread initialization (no list).
fn cpf_case() -> impl Strategy<Value = CpfCase> {
    (1..=4usize, 0..6u64, 0..5usize).prop_flat_map(|(n, seed, body)| {
        let event = prop_oneof![
            8 => args(n, 2),
            2 => prop::collection::vec(hostile(), 3).prop_map(|c| vec![c]),
            1 => Just(vec![]),
        ];
        (
            Just(n),
            Just(seed),
            Just(body),
            prop::collection::vec(collision(), 0..3),
            cpf_config(n),
            prop::collection::vec(event, 1..16),
        )
    })
}

proptest! {
    #![proptest_config(config(48))]

    #[test]
    fn particle_filter_refuses_bad_samples_and_keeps_its_state((n, seed, body, collisions, cfg, events) in cpf_case()) {
        let (_, mut d) = robot(n, seed);
        let made = ContactParticleFilter::new(n, body, &collisions, cfg.clone());
        prop_assert_eq!(made.is_ok(), cpf_ok(&cfg, n, body, &collisions), "{:?}", made.as_ref().err());
        let Ok(mut pf) = made else { return Ok(()) };
        let mut twin = pf.clone();
        for a in &events {
            let before = cpf_snapshot(&pf);
            match a.as_slice() {
                [] => {
                    pf.initialize_spread();
                    twin.initialize_spread();
                    check_accepted(&pf, &[])?;
                }
                [c] => {
                    let center = Vec3::new(c[0], c[1], c[2]);
                    match pf.initialize(&center) {
                        Ok(()) => {
                            prop_assert!(finite(c));
                            prop_assert!(twin.initialize(&center).is_ok());
                            check_accepted(&pf, &[])?;
                        }
                        Err(e) => {
                            // A finite center may be too far for the projection.
                            let overflow = matches!(e, ContactError::Input(ObserverError::NonFinite { .. }));
                            prop_assert!(!finite(c) || overflow, "{e:?}");
                            check_clean(&pf)?;
                            prop_assert_eq!(cpf_snapshot(&pf), before);
                        }
                    }
                }
                [q, r] => match pf.update(&mut d, q, r) {
                    Ok(e) => {
                        prop_assert!(!malformed(n, body, q, r));
                        prop_assert_eq!(twin.update(&mut d, q, r), Ok(e));
                        prop_assert!(estimate_ok(&e), "{e:?}");
                        check_accepted(&pf, &[])?;
                    }
                    Err(e) => {
                        let refusable = malformed(n, body, q, r)
                            || !pf.is_initialized()
                            || matches!(e, ContactError::Input(ObserverError::NonFinite { .. }));
                        prop_assert!(refusable, "{e:?}");
                        check_clean(&pf)?;
                        prop_assert_eq!(cpf_snapshot(&pf), before);
                    }
                },
                _ => unreachable!(),
            }
            prop_assert_eq!(cpf_snapshot(&pf), cpf_snapshot(&twin));
        }
    }
}
