//! `resgen detect`: offline collision/fault detection on a logged run
//! ([`resgen_runtime::detect`]), with optional residual traces (CSV) and a plot (SVG).

mod plot;

use std::path::Path;

pub use plot::plot;
use resgen_runtime::detect::{Detection, Options, detect};
use resgen_runtime::io::log::Log;
use resgen_runtime::{Robot, RuntimeDynamics};

/// Runs detection; returns the events as JSON lines.
pub fn run(robot: &Robot, log_path: &Path, options: &Options) -> Result<(String, Detection), String> {
    let log = Log::read(log_path, robot.dof()).map_err(|e| e.to_string())?;
    let mut dynamics = RuntimeDynamics::new(robot.clone());
    let det = detect(robot, &mut dynamics, &log, options).map_err(|e| format!("{}: {e}", log_path.display()))?;
    let mut out = String::new();
    for e in &det.events {
        let line = serde_json::to_string(e).map_err(|e| format!("cannot format an event: {e}"))?;
        out.push_str(&line);
        out.push('\n');
    }
    Ok((out, det))
}

/// Residual traces as CSV: `t,r1..rn[,sigma],eps1..epsn`.
pub fn residuals_csv(det: &Detection) -> String {
    let n = det.thresholds.len();
    let mut s = String::from("t");
    for i in 1..=n {
        s.push_str(&format!(",r{i}"));
    }
    if !det.trace.sigma.is_empty() {
        s.push_str(",sigma");
    }
    for i in 1..=n {
        s.push_str(&format!(",eps{i}"));
    }
    s.push('\n');
    for (k, t) in det.trace.t.iter().enumerate() {
        s.push_str(&format!("{t}"));
        for v in &det.trace.r[k] {
            s.push_str(&format!(",{v}"));
        }
        if let Some(sig) = det.trace.sigma.get(k) {
            s.push_str(&format!(",{sig}"));
        }
        for e in &det.thresholds {
            s.push_str(&format!(",{e}"));
        }
        s.push('\n');
    }
    s
}
