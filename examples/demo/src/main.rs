//! The resgen main job, end to end on a Franka Panda:
//!
//! 1. read `robots/panda.urdf` (fingers locked) and generate its crate in memory; check that it is
//!    byte-identical to the checked-in `generated/panda` that this program links;
//! 2. simulate the arm tracking a trajectory at 1 kHz with a 25 N push on link 4 from t = 1.5 s
//!    to 1.8 s (`resgen_runtime::sim`, RK4 plant, computed-torque controller);
//! 3. run the generated fused-kernel `ResidualObserver` (momentum and energy residuals) on every
//!    sample, detect the collision with constant thresholds, isolate the link, and estimate the
//!    contact force at the true point by `(J_cᵀ)^# r`;
//! 4. cross-check against the generic observer running on the numeric runtime, and time one
//!    observer step of each.
//!
//! Run from the workspace root: `cargo run --release -p resgen-demo`.

use std::path::Path;
use std::time::Instant;

use resgen_runtime::Robot;
use resgen_runtime::observers::momentum::{MomentumConfig, MomentumObserver};
use resgen_runtime::parse::{LoadOptions, load};
use resgen_runtime::sim::{Contact, Controller, Reference, Sample, Scenario, Sensors, simulate};
use resgen_runtime::spatial::Vec3;
use resgen_runtime::{Dynamics, RuntimeDynamics};

const LOCKS: [(&str, f64); 2] = [("panda_finger_joint1", 0.0), ("panda_finger_joint2", 0.0)];
/// Observer gain `K_o` (1/s) and sample time (s).
const GAIN: f64 = 100.0;
const DT: f64 = 1e-3;
/// Constant detection thresholds (N·m).
const THRESHOLDS: [f64; 7] = [0.2; 7];

type Error = Box<dyn std::error::Error>;

fn main() -> Result<(), Error> {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let locks: Vec<(String, f64)> = LOCKS.iter().map(|(n, v)| (n.to_string(), *v)).collect();
    let robot = load(root.join("robots/panda.urdf"), &LoadOptions { locks: locks.clone(), params: vec![] })?;

    let same = generation(&robot, &root, &locks)?;
    let (scenario, contact) = scenario(robot.dof());
    let log = simulate(&robot, &robot, &scenario)?;
    println!(
        "2. simulated 3 s at 1 kHz: {:.1} N on link 4 (panda_link4) from t = 1.5 s to 1.8 s",
        contact.force.norm()
    );
    let mut rt = RuntimeDynamics::new(robot.clone());
    let max_diff = detection(&robot, &mut rt, &log)?;
    contact_force(&log, &contact)?;
    timing(&mut rt, &log, max_diff)?;
    if !same {
        return Err("the checked-in generated/panda is stale".into());
    }
    Ok(())
}

/// Step 1: generates the Panda crate in memory; returns whether it equals the checked-in one.
fn generation(robot: &Robot, root: &Path, locks: &[(String, f64)]) -> Result<bool, Error> {
    let t0 = Instant::now();
    let krate = resgen_codegen::generate(
        robot,
        &resgen_codegen::CrateOptions {
            source_label: resgen_codegen::source_label("robots/panda.urdf", locks),
            runtime_path: "../../runtime".into(),
            package: Some("resgen-panda".into()),
            standalone: false,
        },
    )?;
    let gen_time = t0.elapsed();
    let checked_in = std::fs::read_to_string(root.join("generated/panda/src/lib.rs"))?;
    let same = checked_in == krate.lib_rs;
    let fused = krate.ops.iter().find(|(f, _)| f == "residual_terms").map(|(_, o)| o.total()).unwrap_or(0);
    println!(
        "1. generated the Panda crate ({} DoF) in {:.0} ms: {} lines, fused residual kernel {fused} operations; {}",
        robot.dof(),
        gen_time.as_secs_f64() * 1e3,
        krate.lib_rs.lines().count(),
        if same { "identical to generated/panda" } else { "DIFFERS from generated/panda (regenerate it)" }
    );
    Ok(same)
}

/// Step 2: the simulated run, a sinusoidal reference under computed torque with a push on link 4.
fn scenario(n: usize) -> (Scenario, Contact) {
    let offset = vec![0.0, 0.3, 0.0, -1.8, 0.0, 2.0, 0.8];
    let contact = Contact {
        rise: 0.0,
        body: 3,
        point: Vec3::new(0.05, 0.05, 0.0),
        force: Vec3::new(15.0, -12.0, 10.0),
        start: 1.5,
        end: 1.8,
    };
    let scenario = Scenario {
        duration: 3.0,
        control_dt: DT,
        substeps: 5,
        q0: offset.clone(),
        qd0: vec![0.0; n],
        reference: Reference::Sinusoid {
            offset,
            amplitude: vec![0.3; n],
            omega: (0..n).map(|i| 1.0 + 0.2 * i as f64).collect(),
        },
        controller: Controller::ComputedTorque { kp: vec![400.0; n], kd: vec![40.0; n] },
        contacts: vec![contact.clone()],
        faults: vec![],
        sensors: Sensors::default(),
        friction: false,
    };
    (scenario, contact)
}

fn arr(v: &[f64]) -> [f64; 7] {
    std::array::from_fn(|i| v[i])
}

/// Step 3: the generated observer on every sample, detection with constant thresholds and
/// isolation over a 20 ms window after the onset (the deepest body whose residual exceeded), next
/// to the generic observer on the runtime; returns the largest difference of the two residuals.
fn detection(robot: &Robot, rt: &mut RuntimeDynamics, log: &[Sample]) -> Result<f64, Error> {
    let n = robot.dof();
    let mut obs = resgen_panda::ResidualObserver::new([GAIN; 7], 50.0, DT, false).ok_or("observer configuration")?;
    let mut generic = MomentumObserver::new(MomentumConfig::new(n, GAIN, DT))?;
    let mut detected: Option<(f64, [f64; 7])> = None;
    let mut exceeded = vec![false; n];
    let mut max_diff = 0.0f64;
    for s in log {
        obs.step(&arr(&s.q), &arr(&s.qd), &arr(&s.tau));
        let r = *obs.residual();
        let rg = generic.step(rt, &s.q, &s.qd, &s.tau, &[])?;
        max_diff = (0..n).fold(max_diff, |m, i| m.max((r[i] - rg[i]).abs()));
        if detected.is_none() && (0..n).any(|i| r[i].abs() > THRESHOLDS[i]) {
            detected = Some((s.t, r));
        }
        if let Some((t, _)) = detected
            && s.t <= t + 0.02
        {
            for i in 0..n {
                exceeded[i] |= r[i].abs() > THRESHOLDS[i];
            }
        }
    }
    let (t, r) = detected.ok_or("the collision was not detected")?;
    let link = resgen_runtime::observers::isolation::colliding_body(robot, &exceeded).map_or(0, |b| b + 1);
    println!(
        "3. generated ResidualObserver (K_o = {GAIN}/s, thresholds 0.2 N·m): collision detected at t = {t:.3} s, \
         {:.0} ms after the onset, isolated on link {link} ({})",
        (t - 1.5) * 1e3,
        robot.bodies().get(link.wrapping_sub(1)).map_or("?", |b| b.name.as_str())
    );
    println!("   residual at detection: {:?}", r.map(|v| (v * 1000.0).round() / 1000.0 + 0.0));
    Ok(max_diff)
}

/// The contact force at the known point from the residual 100 ms into the contact:
/// `F = (J_cᵀ)^# r` (seed 001), with the generated point Jacobian.
fn contact_force(log: &[Sample], contact: &Contact) -> Result<(), Error> {
    let k_force = log.iter().position(|s| s.t >= 1.6).unwrap_or(0);
    let mut obs = resgen_panda::ResidualObserver::new([GAIN; 7], 50.0, DT, false).ok_or("observer")?;
    for s in &log[..=k_force] {
        obs.step(&arr(&s.q), &arr(&s.qd), &arr(&s.tau));
    }
    let q = arr(&log[k_force].q);
    let p = contact.point;
    let jac = resgen_panda::point_jacobian(contact.body, &[p.x, p.y, p.z], &q).ok_or("jacobian")?;
    let jv = jac.fixed_rows::<3>(0).into_owned();
    let rr = nalgebra::SVector::<f64, 7>::from(*obs.residual());
    let f_hat = (jv * jv.transpose()).try_inverse().map(|a| a * (jv * rr)).ok_or("singular contact Jacobian")?;
    let f = contact.force;
    println!(
        "   contact force at the known point, t = 1.6 s: [{:.2}, {:.2}, {:.2}] N (applied [{:.1}, {:.1}, {:.1}] N)",
        f_hat[0], f_hat[1], f_hat[2], f.x, f.y, f.z
    );
    Ok(())
}

/// Step 4: one observer step of each, timed on a sample inside the contact.
fn timing(rt: &mut RuntimeDynamics, log: &[Sample], max_diff: f64) -> Result<(), Error> {
    let n = rt.dof();
    let mut obs = resgen_panda::ResidualObserver::new([GAIN; 7], 50.0, DT, false).ok_or("observer configuration")?;
    let mut generic = MomentumObserver::new(MomentumConfig::new(n, GAIN, DT))?;
    let s = &log[1600];
    let (q, qd, tau) = (arr(&s.q), arr(&s.qd), arr(&s.tau));
    let reps = 20_000;
    let t1 = Instant::now();
    for _ in 0..reps {
        obs.step(std::hint::black_box(&q), std::hint::black_box(&qd), std::hint::black_box(&tau));
    }
    let gen_ns = t1.elapsed().as_secs_f64() * 1e9 / reps as f64;
    let t2 = Instant::now();
    for _ in 0..reps / 10 {
        let _ = generic.step(rt, std::hint::black_box(&s.q), &s.qd, &s.tau, &[]);
    }
    let rt_ns = t2.elapsed().as_secs_f64() * 1e9 / (reps / 10) as f64;
    println!(
        "4. generated vs generic observer on the runtime: max |Δr| = {max_diff:.1e} N·m over the run; \
         one 1 kHz step: generated {gen_ns:.0} ns, runtime {rt_ns:.0} ns ({:.0}×)",
        rt_ns / gen_ns
    );
    Ok(())
}
