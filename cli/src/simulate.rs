//! `resgen simulate`: runs a scenario file ([`resgen_runtime::io::scenario`]) on a robot and writes
//! the log that `resgen detect` reads, plus the ground truth.

use std::path::Path;

use resgen_runtime::Robot;
use resgen_runtime::io::log::Log;
use resgen_runtime::io::scenario;
use resgen_runtime::model::RobotBuilder;
use resgen_runtime::sim::{Sample, simulate, with_model_error};

/// Simulates; returns the log CSV and the ground-truth CSV
/// (`t,tau_ext1..n,tau_fault1..n,contact` with `contact` the 1-based link in contact, 0 for none).
pub fn run(
    robot: &Robot,
    description: &RobotBuilder,
    scenario_path: &Path,
    with_velocity: bool,
) -> Result<(String, String), String> {
    let sf = scenario::read(scenario_path, robot).map_err(|e| e.to_string())?;
    let controller_model = match sf.model_error {
        Some(m) => with_model_error(description, m.min, m.max, m.seed).map_err(|e| e.to_string())?,
        None => robot.clone(),
    };
    let samples =
        simulate(robot, &controller_model, &sf.scenario).map_err(|e| format!("{}: {e}", scenario_path.display()))?;
    let log = Log::from_samples(&samples, with_velocity);
    Ok((log.to_csv(), truth_csv(&samples, &sf.scenario)))
}

fn truth_csv(samples: &[Sample], s: &resgen_runtime::sim::Scenario) -> String {
    let n = samples.first().map_or(0, |x| x.q.len());
    let mut out = String::from("t");
    for i in 1..=n {
        out.push_str(&format!(",tau_ext{i}"));
    }
    for i in 1..=n {
        out.push_str(&format!(",tau_fault{i}"));
    }
    out.push_str(",contact\n");
    for x in samples {
        out.push_str(&format!("{}", x.t));
        for v in x.tau_ext.iter().chain(&x.tau_fault) {
            out.push_str(&format!(",{v}"));
        }
        let link = s.contacts.iter().filter(|c| x.t >= c.start && x.t < c.end).map(|c| c.body + 1).max().unwrap_or(0);
        out.push_str(&format!(",{link}\n"));
    }
    out
}
