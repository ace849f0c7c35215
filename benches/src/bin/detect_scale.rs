//! Offline detection on a long log: time and peak heap of each stage of `resgen detect` on the
//! Panda (fingers locked), as a markdown table. The log is any CSV log of that robot, e.g. the
//! collision scenario simulated for 1000 s (10⁶ samples):
//!
//! ```sh
//! P="robots/panda.urdf --lock panda_finger_joint1=0 --lock panda_finger_joint2=0"
//! sed 's/^duration = 3.0/duration = 1000.0/' robots/scenarios/panda_collision.toml > out/long.toml
//! cargo run --release -p resgen -- simulate $P --scenario out/long.toml --out out/long.csv
//! cargo run --release -p resgen-benches --bin detect_scale -- out/long.csv
//! ```
//!
//! Stages: reading the CSV (`Log::read`); `detect` with the default options (the model choice
//! compares every friction × torque-timing candidate, on stretches of a log beyond 20 000
//! samples); `detect` with the chosen candidate given (no choice to make); the same with the
//! thresholds it derived given (no threshold derivation); one bare momentum-residual run over the log. The differences between
//! the rows are the cost of each stage. Heap is counted by a counting allocator
//! (`allocation-counter`): the peak of live bytes during the stage, beyond what was live before.

use std::time::Instant;

use resgen_benches::panda_robot;
use resgen_runtime::RuntimeDynamics;
use resgen_runtime::detect::{Detection, Options, Thresholds, detect};
use resgen_runtime::io::log::Log;
use resgen_runtime::observers::momentum::{MomentumConfig, MomentumObserver};

/// Runs `f`, returning its result, its wall-clock time (s) and its peak heap (bytes).
fn stage<T>(f: impl FnOnce() -> T) -> (T, f64, u64) {
    let mut out = None;
    let start = Instant::now();
    let info = allocation_counter::measure(|| out = Some(f()));
    let secs = start.elapsed().as_secs_f64();
    match out {
        Some(v) => (v, secs, info.bytes_max),
        None => unreachable!("measure runs its closure"),
    }
}

fn print_row(name: &str, rows: usize, secs: f64, bytes: u64) {
    println!("| {name} | {secs:.2} | {:.1} | {:.0} |", bytes as f64 / 1e6, bytes as f64 / rows.max(1) as f64);
}

fn fail(what: &str, e: impl std::fmt::Display) -> ! {
    eprintln!("error: {what}: {e}");
    std::process::exit(1);
}

fn main() {
    let Some(path) = std::env::args().nth(1) else {
        eprintln!("usage: detect_scale LOG.csv (a log of the Panda with its fingers locked)");
        std::process::exit(2);
    };
    let robot = panda_robot();
    let (log, secs, bytes) = stage(|| Log::read(&path, robot.dof()));
    let log = log.unwrap_or_else(|e| fail("reading the log", e));
    let rows = log.len();
    println!("{rows} samples, {} joints\n", log.dof());
    println!("| stage | time (s) | peak heap (MB) | bytes per sample |");
    println!("|---|---:|---:|---:|");
    print_row("read the CSV (`Log::read`)", rows, secs, bytes);

    let mut dynamics = RuntimeDynamics::new(robot.clone());
    // Each variant runs twice and the faster run counts: the first run of a process also pays
    // for mapping fresh memory.
    let run = |dynamics: &mut RuntimeDynamics, options: &Options| -> (Detection, f64, u64) {
        let (_, first, _) = stage(|| detect(&robot, dynamics, &log, options));
        let (d, secs, bytes) = stage(|| detect(&robot, dynamics, &log, options));
        (d.unwrap_or_else(|e| fail("detection", e)), secs.min(first), bytes)
    };
    let (det, secs, bytes) = run(&mut dynamics, &Options::default());
    print_row("`detect`, default options", rows, secs, bytes);
    let fixed = Options { friction: Some(det.friction), torque_hold: Some(det.torque_hold), ..Options::default() };
    let (fixed_det, secs, bytes) = run(&mut dynamics, &fixed);
    print_row("`detect`, model choice given", rows, secs, bytes);
    let given = Options { thresholds: Thresholds::PerJoint(det.thresholds.clone()), ..fixed };
    let (_, secs, bytes) = run(&mut dynamics, &given);
    print_row("`detect`, model choice and thresholds given", rows, secs, bytes);

    let dt = log.sample_time().unwrap_or(1e-3);
    let mut cfg = MomentumConfig::new(robot.dof(), Options::default().gain, dt);
    cfg.torque_hold = det.torque_hold;
    let (_, secs, bytes) = stage(|| -> Result<(), Box<dyn std::error::Error>> {
        let mut obs = MomentumObserver::new(cfg)?;
        let qd = log.qd.as_ref().ok_or("the log has no velocities")?;
        for ((q, qd), tau) in log.q.iter().zip(qd).zip(&log.tau) {
            obs.step(&mut dynamics, q, qd, tau, &[])?;
        }
        Ok(())
    });
    print_row("one momentum-residual run (no trace kept)", rows, secs, bytes);
    println!(
        "\nevents: {}, friction model {}, torques {}; same events with the choice given: {}",
        det.events.len(),
        if det.friction { "subtracted" } else { "not subtracted" },
        if det.torque_hold { "held" } else { "interpolated" },
        if fixed_det.events == det.events { "yes" } else { "no" },
    );
}
