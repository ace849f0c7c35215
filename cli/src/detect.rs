//! `resgen detect`: offline collision/fault detection on a logged run
//! ([`resgen_runtime::detect`]), with optional residual traces (CSV) and a plot (SVG).

use std::path::Path;

use plotters::prelude::*;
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

/// Plots every residual component with its ± threshold band and the detected events (SVG), like
/// the papers' residual figures.
pub fn plot(det: &Detection, robot: &Robot, path: &Path) -> Result<(), String> {
    let n = det.thresholds.len().max(1);
    let rows = n + usize::from(!det.trace.sigma.is_empty());
    let height = (150 * rows).min(4000) as u32;
    let root = SVGBackend::new(path, (900, height)).into_drawing_area();
    let err = |e: &dyn std::fmt::Display| format!("{}: cannot draw the plot: {e}", path.display());
    root.fill(&WHITE).map_err(|e| err(&e))?;
    let panels = root.split_evenly((rows, 1));
    let (t0, t1) = (
        det.trace.t.first().copied().unwrap_or(0.0),
        det.trace.t.last().copied().unwrap_or(1.0).max(det.trace.t.first().copied().unwrap_or(0.0) + 1e-9),
    );
    for (i, panel) in panels.iter().enumerate() {
        let (series, eps, label): (Vec<(f64, f64)>, Option<f64>, String) = if i < n {
            let name = robot.joints().get(i).map(|j| j.name.as_str()).unwrap_or("");
            (
                det.trace.t.iter().zip(&det.trace.r).map(|(t, r)| (*t, r[i])).collect(),
                det.thresholds.get(i).copied(),
                format!("r{} ({name})", i + 1),
            )
        } else {
            (
                det.trace.t.iter().zip(&det.trace.sigma).map(|(t, s)| (*t, *s)).collect(),
                det.energy_threshold,
                "sigma (energy residual)".to_string(),
            )
        };
        let peak = series.iter().map(|p| p.1.abs()).fold(eps.unwrap_or(0.0) * 1.2, f64::max).max(1e-9);
        let mut chart = ChartBuilder::on(panel)
            .margin(6)
            .caption(&label, ("sans-serif", 14))
            .x_label_area_size(22)
            .y_label_area_size(50)
            .build_cartesian_2d(t0..t1, -peak * 1.1..peak * 1.1)
            .map_err(|e| err(&e))?;
        let mut mesh = chart.configure_mesh();
        mesh.light_line_style(WHITE);
        if i + 1 == rows {
            mesh.x_desc("t [s]");
        }
        mesh.draw().map_err(|e| err(&e))?;
        if let Some(e) = eps {
            for s in [e, -e] {
                chart.draw_series(LineSeries::new([(t0, s), (t1, s)], RED.stroke_width(1))).map_err(|x| err(&x))?;
            }
        }
        chart.draw_series(LineSeries::new(series, BLUE.stroke_width(1))).map_err(|e| err(&e))?;
        for ev in &det.events {
            let color = if ev.kind == resgen_runtime::detect::EventKind::End { GREEN } else { BLACK };
            chart
                .draw_series(LineSeries::new([(ev.t, -peak * 1.1), (ev.t, peak * 1.1)], color.stroke_width(1)))
                .map_err(|e| err(&e))?;
        }
    }
    root.present().map_err(|e| err(&e))?;
    Ok(())
}
