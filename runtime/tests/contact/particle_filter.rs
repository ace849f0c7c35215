//! The contact particle filter (seed 003): reproducibility, accuracy under sensor noise against
//! the pseudo-inverse, and convergence of its variants without noise.

use super::*;

#[test]
fn particle_filter_is_reproducible() {
    let robot = yumi();
    let shapes = cylinders(&robot, 5);
    let mut d = RuntimeDynamics::new(robot.clone());
    let r = [0.3, -0.2, 0.1, 0.4, -0.1, 0.2, 0.0];
    let go = |seed: u64, d: &mut RuntimeDynamics| {
        let mut cfg = CpfConfig::new(7, 0.05);
        cfg.seed = seed;
        let mut pf = ContactParticleFilter::new(7, 5, &shapes, cfg).unwrap();
        pf.initialize(&Vec3::new(0.0, -0.06, 0.0)).unwrap();
        (0..10).map(|_| pf.update(d, &YUMI_QD, &r).unwrap().point_body).last().unwrap()
    };
    assert_eq!(go(7, &mut d), go(7, &mut d));
    assert_ne!(go(7, &mut d), go(8, &mut d));
}

/// One noisy run on YuMi's link 6: the pseudo-inverse/line-of-action point and the CPF point at
/// 20 Hz during a 1.5 s contact. Returns their mean errors over the ticks from 0.5 s on.
fn noisy_run(
    seed: u64,
    q0: &[Real],
    motion_std: Real,
    tau_noise: Real,
    q_noise: Real,
    verbose: bool,
) -> (Real, Real, Real) {
    let robot = yumi();
    let b = 5;
    let shapes = cylinders(&robot, b);
    let mut rng = resgen_runtime::rng::SplitMix64::new(1000 + seed);
    let (p, _, fb) = side_contact(
        &shapes[0],
        rng.uniform(0.0, 2.0 * PI),
        rng.uniform(-0.6, 0.6),
        15.0,
        rng.uniform(0.0, 0.4),
        rng.unit(),
    );
    let f = world_force(&robot, b, q0, &fb);
    let (t0, t1) = (0.5, 2.0);
    let contact = Contact { rise: 0.0, body: b, point: p, force: f, start: t0, end: t1 };
    let sensors = Sensors { tau_noise, q_noise, seed, ..Sensors::default() };
    let (log, r) = run(&robot, &hold(q0, t1, vec![contact], sensors), Discretization::Exact, 50.0);
    // Residual noise level from the contact-free window (the CPF's σ).
    let quiet: Vec<&Vec<Real>> = log.iter().zip(&r).filter(|(x, _)| x.t > 0.2 && x.t < t0).map(|(_, r)| r).collect();
    let sigma: Vec<Real> = (0..7)
        .map(|i| (quiet.iter().map(|r| r[i] * r[i]).sum::<Real>() / quiet.len() as Real).sqrt().max(1e-4))
        .collect();
    let mut d = RuntimeDynamics::new(robot.clone());
    let mut est = ContactEstimator::new(7);
    let mut cfg = CpfConfig::new(7, 0.1);
    cfg.measurement_std = sigma.clone();
    cfg.motion_std = motion_std;
    cfg.seed = seed;
    let mut pf = ContactParticleFilter::new(7, b, &shapes, cfg).unwrap();
    let (mut e_pinv, mut e_cpf, mut e_avg, mut count) = (0.0, 0.0, 0.0, 0);
    let mut window = [0.0; 7];
    let mut samples = 0;
    let mut tick = 0;
    // Ticks every 50 samples (20 Hz) from 0.1 s after the onset.
    let k0 = log.iter().position(|x| x.t >= t0 + 0.1 - 1e-9).unwrap();
    for k in k0..log.len() {
        let x = &log[k];
        for i in 0..7 {
            window[i] += r[k][i];
        }
        samples += 1;
        if (k - k0) % 50 != 0 {
            continue;
        }
        // A 20 Hz tick.
        let Ok(loc) = est.localize(&mut d, b, &shapes, &x.q, &r[k]) else { continue };
        if !pf.is_initialized() {
            pf.initialize_from(&loc).unwrap();
        }
        let cpf = pf.update(&mut d, &x.q, &r[k]).unwrap();
        // Baseline with the residual averaged over the last 50 ms window (same information budget).
        let mean: Vec<Real> = window.iter().map(|v| v / samples as Real).collect();
        let avg = est.localize(&mut d, b, &shapes, &x.q, &mean).ok();
        window.fill(0.0);
        samples = 0;
        let ep = (loc.point.point_body - p).norm();
        let ec = (cpf.point_body - p).norm();
        let ea = avg.map(|a| (a.point.point_body - p).norm()).unwrap_or(ep);
        if verbose && tick % 6 == 0 {
            eprintln!(
                "    t = {:.2}: pinv {:.1} mm ({:?}) {}, CPF {:.1} mm {} (ESS {:.0}, spread {:.1} mm), windowed pinv {:.1} mm",
                x.t,
                ep * 1e3,
                loc.point.kind,
                fmt(&loc.point.point_body),
                ec * 1e3,
                fmt(&cpf.point_body),
                cpf.ess,
                cpf.spread * 1e3,
                ea * 1e3
            );
        }
        if x.t >= t0 + 0.5 - 1e-9 && x.t < t1 - 1e-9 {
            e_pinv += ep;
            e_cpf += ec;
            e_avg += ea;
            count += 1;
        }
        tick += 1;
    }
    let c = count.max(1) as Real;
    if verbose {
        eprintln!("  residual noise σ = {:?}", sigma.iter().map(|s| format!("{s:.3}")).collect::<Vec<_>>());
    }
    (e_pinv / c, e_cpf / c, e_avg / c)
}

/// Mean errors over `seeds` runs: (pseudo-inverse, CPF, windowed pseudo-inverse, CPF wins).
fn noisy_runs(q0: &[Real], seeds: u64, tau_noise: Real, q_noise: Real, name: &str) -> (Real, Real, Real, u64) {
    let (mut sp, mut sc, mut sa, mut wins) = (0.0, 0.0, 0.0, 0);
    for seed in 1..=seeds {
        let (ep, ec, ea) = noisy_run(seed, q0, 0.005, tau_noise, q_noise, seed == 1);
        eprintln!(
            "  {name}, seed {seed}: mean point error pseudo-inverse {:.1} mm, CPF {:.1} mm, windowed pseudo-inverse {:.1} mm",
            ep * 1e3,
            ec * 1e3,
            ea * 1e3
        );
        sp += ep;
        sc += ec;
        sa += ea;
        if ec < ep {
            wins += 1;
        }
    }
    let s = seeds as Real;
    eprintln!(
        "{name}: σ_τ = {tau_noise} N·m, σ_q = {q_noise} rad, {seeds} runs: mean error pseudo-inverse {:.1} mm, CPF {:.1} \
         mm (better in {wins}/{seeds}); pseudo-inverse on the 50 ms-averaged residual {:.1} mm (seed 003: 100 mm vs \
         25 mm)",
        sp / s * 1e3,
        sc / s * 1e3,
        sa / s * 1e3
    );
    (sp / s, sc / s, sa / s, wins)
}

#[test]
fn particle_filter_beats_pseudo_inverse_under_sensor_noise() {
    // Seed 003 §IV-C: on link 6, pseudo-inverse error 10 cm (off the link), CPF 2.5 cm (150
    // particles, 20 Hz). Here: YuMi link 6 (cylinder r = 6 cm), 15 N contacts at random points on
    // the side (up to 23° off the normal), momentum observer K_o = 50 (exact discretization),
    // motor-torque noise σ_τ = 1 N·m and encoder noise σ_q = 2e-4 rad; CPF with 150 particles,
    // 5 mm random walk, σ_meas from a contact-free window, initialized at the first
    // pseudo-inverse point; errors averaged over the ticks from 0.5 s to 1.5 s into the contact.
    let (tau_noise, q_noise, seeds) = (1.0, 2e-4, 6);
    let (sp, sc, _, wins) = noisy_runs(&YUMI_Q, seeds, tau_noise, q_noise, "generic configuration");
    assert!(sc < 0.75 * sp, "CPF {sc} vs pseudo-inverse {sp}");
    assert!(wins * 2 > seeds, "CPF better in {wins}/{seeds}");
    // At seed 001's q_d (link-6 Jacobian condition 865) both degrade, the CPF less.
    let (sp, sc, _, wins) = noisy_runs(&YUMI_QD, seeds, tau_noise, q_noise, "seed 001 q_d");
    assert!(sc < sp && wins * 2 > seeds, "CPF {sc} vs pseudo-inverse {sp}");
}

#[test]
fn particle_filter_variants_converge_without_noise() {
    // Exact residual: every constraint and estimate mode lands on the true point.
    let robot = yumi();
    let b = 5;
    let shapes = cylinders(&robot, b);
    let (p, _, fb) = side_contact(&shapes[0], 2.2, 0.3, 15.0, 0.3, 0.5);
    let f = world_force(&robot, b, &YUMI_QD, &fb);
    let mut d = RuntimeDynamics::new(robot.clone());
    let mut jac = DMatrix::zeros(6, 7);
    d.point_jacobian(b, &p, &YUMI_QD, &mut jac).unwrap();
    let tau: Vec<Real> = (0..7).map(|j| (0..3).map(|i| jac[(i, j)] * f[i]).sum()).collect();
    for (constraint, mode) in [
        (ForceConstraint::Free, EstimateMode::WeightedMean),
        (ForceConstraint::Push, EstimateMode::WeightedMean),
        (ForceConstraint::Push, EstimateMode::Best),
        (ForceConstraint::FrictionCone { mu: 0.6, edges: 6 }, EstimateMode::WeightedMean),
    ] {
        let mut cfg = CpfConfig::new(7, 0.02);
        cfg.constraint = constraint;
        cfg.estimate = mode;
        cfg.motion_std = 0.003;
        let mut pf = ContactParticleFilter::new(7, b, &shapes, cfg).unwrap();
        // Start 3 cm away from the truth (on the surface).
        pf.initialize(&(p + Vec3::new(0.0, 0.0, 0.03))).unwrap();
        let mut last = None;
        for _ in 0..40 {
            last = Some(pf.update(&mut d, &YUMI_QD, &tau).unwrap());
        }
        let e = last.unwrap();
        eprintln!(
            "{constraint:?}, {mode:?}: point error {:.1} mm, |f̂ − f| = {:.2} N, ESS {:.0}",
            (e.point_body - p).norm() * 1e3,
            (e.force - f).norm(),
            e.ess
        );
        assert!((e.point_body - p).norm() < 6e-3);
        assert!((e.force - f).norm() < 0.1 * f.norm());
    }
}
