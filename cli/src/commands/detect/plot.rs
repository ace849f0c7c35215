//! The residual figure of `resgen detect --plot` (SVG): one panel per residual component with its
//! threshold band and the events, stacked on a shared time axis, with a legend.

use std::ops::Range;
use std::path::Path;

use plotters::coord::Shift;
use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint};
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use resgen_runtime::Robot;
use resgen_runtime::detect::{Detection, Event, EventKind};
use resgen_runtime::model::JointKind;

use crate::error::Error;

/// Figure width (px).
const WIDTH: u32 = 900;
/// Height of the legend strip on top (px).
const LEGEND: u32 = 30;
/// Height of a row of event labels under the legend (px).
const LABEL_ROW: u32 = 16;
/// Most rows of event labels.
const LABEL_ROWS: usize = 3;
/// Height of one panel (px).
const PANEL: u32 = 122;
/// Height of the note that replaces the panels of a robot without degrees of freedom (px).
const NO_PANELS: u32 = 40;
/// Height of the time axis under the last panel (px).
const AXIS: u32 = 44;
/// Width of the residual-axis labels (px).
const Y_AXIS: u32 = 78;
/// Margins of a panel: left, right, top (the component's name), bottom (px).
const MARGIN: (u32, u32, u32, u32) = (8, 18, 18, 6);

const FONT: &str = "sans-serif";
/// Font size of tick labels, panel names and event labels, in plotters' units (the SVG's is
/// 1/1.24 of it).
const SMALL: f64 = 14.0;
/// Font size of axis labels and the legend.
const LARGE: f64 = 15.0;
// Colours: residual, threshold band, onset and end markers, text, axes and frame.
const RESIDUAL: RGBColor = RGBColor(31, 119, 180);
const THRESHOLD: RGBColor = RGBColor(214, 39, 40);
const ONSET: RGBColor = RGBColor(20, 20, 20);
const END: RGBColor = RGBColor(120, 120, 120);
const TEXT: RGBColor = RGBColor(40, 40, 40);
const AXIS_LINE: RGBColor = RGBColor(110, 110, 110);

/// One panel's content.
struct Panel {
    /// `(t, value)` samples.
    series: Vec<(f64, f64)>,
    /// Half-width of the threshold band.
    threshold: Option<f64>,
    /// Axis label, with its unit: `r₁ [N·m]`.
    axis: String,
    /// What the component is: the joint's name.
    title: String,
}

type Area<'a> = DrawingArea<SVGBackend<'a>, Shift>;
type Drawn<T> = Result<T, DrawingAreaErrorKind<std::io::Error>>;

/// Plots every residual component with its ± threshold band and the detected events (SVG), like
/// the papers' residual figures, and writes the figure to `path` ([`crate::output::write_output`]).
/// A robot without degrees of freedom has no residuals: its figure says so under the legend.
///
/// # Errors
/// When the figure cannot be drawn or the SVG file cannot be written.
pub fn plot(det: &Detection, robot: &Robot, path: &Path) -> Result<(), Error> {
    let mut svg = String::new();
    draw(det, robot, &mut svg).map_err(|source| Error::Plot { path: path.to_path_buf(), source })?;
    crate::output::write_output(path, svg.as_bytes())
}

/// Draws the figure into `svg`.
fn draw(det: &Detection, robot: &Robot, svg: &mut String) -> Drawn<()> {
    let panels = panels(det, robot);
    let time = time_axis(det);
    let labels = event_labels(&det.events, robot, &time);
    let rows = labels.iter().map(|l| l.row + 1).max().unwrap_or(0) as u32;
    let body = if panels.is_empty() { NO_PANELS } else { PANEL * panels.len() as u32 + AXIS };
    let height = LEGEND + 4 + LABEL_ROW * rows + body;
    let root = SVGBackend::with_string(svg, (WIDTH, height)).into_drawing_area();
    root.fill(&WHITE)?;
    let (legend, rest) = root.split_vertically(LEGEND);
    let (label_area, mut rest) = rest.split_vertically(4 + LABEL_ROW * rows);
    draw_legend(&legend)?;
    draw_event_labels(&label_area, &labels)?;
    if panels.is_empty() {
        let text = format!("no residuals to plot: robot {} has no degrees of freedom", robot.name());
        let style = (FONT, LARGE).into_font().color(&TEXT).pos(Pos::new(HPos::Left, VPos::Center));
        rest.draw(&Text::new(text, ((MARGIN.0 + Y_AXIS) as i32, (NO_PANELS / 2) as i32), style))?;
    }
    for (i, panel) in panels.iter().enumerate() {
        let last = i + 1 == panels.len();
        let (area, below) = rest.split_vertically(if last { PANEL + AXIS } else { PANEL });
        rest = below;
        draw_panel(&area, panel, &time, &det.events, last)?;
    }
    root.present()?;
    Ok(())
}

/// The panels: one per joint (`r_i`, N·m or N for prismatic joints), then the energy residual
/// (`σ`, W) when it ran.
fn panels(det: &Detection, robot: &Robot) -> Vec<Panel> {
    let mut panels: Vec<Panel> = (0..det.thresholds.len())
        .map(|i| {
            let joint = robot.joints().get(i);
            let unit = match joint.map(|j| j.kind) {
                Some(JointKind::Prismatic) => "N",
                _ => "N·m",
            };
            Panel {
                series: det.trace.t.iter().zip(&det.trace.r).filter_map(|(t, r)| Some((*t, *r.get(i)?))).collect(),
                threshold: det.thresholds.get(i).copied(),
                axis: format!("r{} [{unit}]", subscript(i + 1)),
                title: joint.map_or_else(|| format!("joint {}", i + 1), |j| j.name.clone()),
            }
        })
        .collect();
    if !det.trace.sigma.is_empty() {
        panels.push(Panel {
            series: det.trace.t.iter().copied().zip(det.trace.sigma.iter().copied()).collect(),
            threshold: det.energy_threshold,
            axis: "σ [W]".into(),
            title: "energy residual".into(),
        });
    }
    panels
}

/// A linear axis over `range` with grid lines and labels at `ticks`, written with `decimals`
/// decimals (plotters' own key-point binding cannot be meshed on `f64`).
#[derive(Clone, Debug)]
struct Axis {
    range: Range<f64>,
    ticks: Vec<f64>,
    decimals: usize,
}

impl Ranged for Axis {
    type FormatOption = DefaultFormatting;
    type ValueType = f64;

    fn map(&self, v: &f64, limit: (i32, i32)) -> i32 {
        let span = self.range.end - self.range.start;
        let frac = if span > 0.0 { (v - self.range.start) / span } else { 0.5 };
        limit.0 + (f64::from(limit.1 - limit.0) * frac).round() as i32
    }

    fn key_points<H: KeyPointHint>(&self, hint: H) -> Vec<f64> {
        if hint.weight().allow_light_points() { Vec::new() } else { self.ticks.clone() }
    }

    fn range(&self) -> Range<f64> {
        self.range.clone()
    }
}

/// The shared time axis: ticks every 1, 2 or 5 × 10^k s, at most 10 intervals.
fn time_axis(det: &Detection) -> Axis {
    let t0 = det.trace.t.first().copied().unwrap_or(0.0);
    let t1 = det.trace.t.last().copied().unwrap_or(1.0).max(t0 + 1e-9);
    let step = nice_step(t1 - t0, 10);
    let first = (t0 / step - 1e-9).ceil() as i64;
    let last = (t1 / step + 1e-9).floor() as i64;
    Axis { range: t0..t1, ticks: (first..=last).map(|k| k as f64 * step).collect(), decimals: decimals(step) }
}

/// A symmetric residual axis `±limit` with ticks at `0, ±limit/2, ±limit`, `limit` a round
/// value a little above `peak`.
fn residual_axis(peak: f64) -> Axis {
    let limit = if peak > 0.0 && peak.is_finite() { nice_ceil(1.08 * peak) } else { 1.0 };
    Axis {
        range: -limit..limit,
        ticks: vec![-limit, -0.5 * limit, 0.0, 0.5 * limit, limit],
        decimals: decimals(0.5 * limit),
    }
}

/// Draws one panel: frame, grid, threshold band, residual, event markers; the time axis under
/// the last one.
fn draw_panel(area: &Area<'_>, panel: &Panel, time: &Axis, events: &[Event], last: bool) -> Drawn<()> {
    let peak = panel.series.iter().map(|p| p.1.abs()).fold(panel.threshold.unwrap_or(0.0) * 1.25, f64::max);
    let y = residual_axis(peak);
    let (t0, t1, limit) = (time.range.start, time.range.end, y.range.end);
    let (x_decimals, y_decimals) = (time.decimals, y.decimals);
    let mut chart = ChartBuilder::on(area)
        .margin_left(MARGIN.0)
        .margin_right(MARGIN.1)
        .margin_top(MARGIN.2)
        .margin_bottom(MARGIN.3)
        .y_label_area_size(Y_AXIS)
        .x_label_area_size(if last { AXIS } else { 0 })
        .build_cartesian_2d(time.clone(), y)?;
    let x_format = |v: &f64| tick_label(*v, x_decimals);
    let y_format = |v: &f64| tick_label(*v, y_decimals);
    let mut mesh = chart.configure_mesh();
    mesh.bold_line_style(BLACK.mix(0.08))
        .light_line_style(TRANSPARENT)
        .axis_style(AXIS_LINE)
        .label_style((FONT, SMALL).into_font().color(&TEXT))
        .axis_desc_style((FONT, LARGE).into_font().color(&TEXT))
        .x_label_formatter(&x_format)
        .y_label_formatter(&y_format)
        .y_desc(panel.axis.as_str());
    if last {
        mesh.x_desc("t [s]");
    }
    mesh.draw()?;
    if let Some(e) = panel.threshold {
        chart.draw_series(std::iter::once(Rectangle::new([(t0, -e), (t1, e)], THRESHOLD.mix(0.1).filled())))?;
        for s in [e, -e] {
            chart.draw_series(LineSeries::new([(t0, s), (t1, s)], THRESHOLD.mix(0.8).stroke_width(1)))?;
        }
    }
    chart.draw_series(LineSeries::new(panel.series.iter().copied(), RESIDUAL.stroke_width(1)))?;
    for ev in events {
        let (color, dash) = marker(ev.kind);
        chart.draw_series(DashedLineSeries::new(
            [(ev.t, -limit), (ev.t, limit)],
            dash.0,
            dash.1,
            color.stroke_width(1),
        ))?;
    }
    // Close the frame: plotters draws the left axis, and the bottom one under the last panel.
    let bottom = if last { (t1, -limit) } else { (t0, -limit) };
    let frame = [bottom, (t1, -limit), (t1, limit), (t0, limit)];
    chart.draw_series(LineSeries::new(frame, AXIS_LINE.stroke_width(1)))?;
    // The component's name above the frame's top-left corner.
    let (x, y) = relative(area, chart.backend_coord(&(t0, limit)));
    let style = (FONT, SMALL).into_font().color(&TEXT).pos(Pos::new(HPos::Left, VPos::Bottom));
    area.draw(&Text::new(panel.title.clone(), (x, y - 3), style))?;
    Ok(())
}

/// Colour and (dash, gap) lengths of an event's vertical marker.
fn marker(kind: EventKind) -> (RGBColor, (u32, u32)) {
    match kind {
        EventKind::End => (END, (2, 3)),
        _ => (ONSET, (6, 3)),
    }
}

/// An absolute backend coordinate relative to `area`'s origin.
fn relative(area: &Area<'_>, (x, y): (i32, i32)) -> (i32, i32) {
    let (x0, y0) = area.get_base_pixel();
    (x - x0, y - y0)
}

/// The legend strip: residual, threshold band, onset and end markers, aligned with the panels.
fn draw_legend(area: &Area<'_>) -> Drawn<()> {
    let y = (LEGEND / 2 + 2) as i32;
    let style = (FONT, LARGE).into_font().color(&TEXT).pos(Pos::new(HPos::Left, VPos::Center));
    let mut x = (MARGIN.0 + Y_AXIS) as i32;
    let label = |x: &mut i32, text: &str| -> Drawn<()> {
        area.draw(&Text::new(text.to_string(), (*x + 30, y), style.clone()))?;
        *x += 30 + 7 * text.chars().count() as i32 + 28;
        Ok(())
    };
    area.draw(&PathElement::new([(x, y), (x + 24, y)], RESIDUAL.stroke_width(2)))?;
    label(&mut x, "residual")?;
    area.draw(&Rectangle::new([(x, y - 6), (x + 24, y + 6)], THRESHOLD.mix(0.1).filled()))?;
    for dy in [-6, 6] {
        area.draw(&PathElement::new([(x, y + dy), (x + 24, y + dy)], THRESHOLD.mix(0.8).stroke_width(1)))?;
    }
    label(&mut x, "threshold band ±ε")?;
    for (kind, text) in [(EventKind::Collision, "event onset"), (EventKind::End, "event end")] {
        let (color, (dash, gap)) = marker(kind);
        let segment = [(x + 12, y - 8), (x + 12, y + 8)];
        area.draw(&DashedPathElement::new(segment, dash, gap, color.stroke_width(1)))?;
        label(&mut x, text)?;
    }
    Ok(())
}

/// The name of an event's onset above the panels, at the pixel column of its marker.
struct Label {
    text: String,
    /// Marker column (px).
    x: i32,
    /// Whether the text ends at the marker (near the right edge) rather than starting there.
    leftward: bool,
    /// Row, from the top.
    row: usize,
}

/// Labels of the onsets (`collision, link 4`), each in the first row where it does not overlap
/// an earlier one; a label that fits in none of [`LABEL_ROWS`] rows is left out (its marker stays).
fn event_labels(events: &[Event], robot: &Robot, time: &Axis) -> Vec<Label> {
    // The panels' plot area, as plotters lays it out.
    let (left, right) = ((MARGIN.0 + Y_AXIS) as i32, (WIDTH - MARGIN.1) as i32);
    let mut free_from = [i32::MIN; LABEL_ROWS];
    let mut labels = Vec::new();
    for ev in events.iter().filter(|e| e.kind != EventKind::End) {
        let (what, place) = match ev.kind {
            EventKind::Collision => ("collision", "link"),
            EventKind::Contact => ("contact", "link"),
            EventKind::Fault => ("fault", "joint"),
            _ => ("event", if ev.link < robot.dof() { "link" } else { "joint" }),
        };
        let text = format!("{what}, {place} {}", ev.link + 1);
        let x = time.map(&ev.t, (left, right));
        // About 6.5 px per character in the labels' font.
        let w = (6.5 * text.chars().count() as f64).ceil() as i32;
        let leftward = x + 4 + w > WIDTH as i32;
        let start = if leftward { x - 4 - w } else { x + 4 };
        let Some(row) = free_from.iter().position(|&f| start >= f) else { continue };
        free_from[row] = start + w + 10;
        labels.push(Label { text, x, leftward, row });
    }
    labels
}

/// Draws the onset labels.
fn draw_event_labels(area: &Area<'_>, labels: &[Label]) -> Drawn<()> {
    for l in labels {
        let (anchor, x) = if l.leftward { (HPos::Right, l.x - 4) } else { (HPos::Left, l.x + 4) };
        let y = (2 + LABEL_ROW / 2 + LABEL_ROW * l.row as u32) as i32;
        let style = (FONT, SMALL).into_font().color(&TEXT).pos(Pos::new(anchor, VPos::Center));
        area.draw(&Text::new(l.text.clone(), (x, y), style))?;
    }
    Ok(())
}

/// `n` in subscript digits (`r₁₂`).
fn subscript(n: usize) -> String {
    n.to_string().chars().map(|c| char::from_u32(0x2080 + c.to_digit(10).unwrap_or(0)).unwrap_or(c)).collect()
}

/// The smallest of 1, 2, 3, 4, 5, 6, 8 (× a power of ten) not below `x > 0`: a round axis limit
/// whose half is round too.
fn nice_ceil(x: f64) -> f64 {
    let p = 10f64.powf(x.log10().floor());
    [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 8.0, 10.0]
        .iter()
        .map(|m| m * p)
        .find(|&v| v >= x * (1.0 - 1e-12))
        .unwrap_or(10.0 * p)
}

/// A round tick step (1, 2 or 5 × a power of ten) giving at most `max` intervals over `span > 0`.
fn nice_step(span: f64, max: usize) -> f64 {
    let raw = span / max as f64;
    let p = 10f64.powf(raw.log10().floor());
    [1.0, 2.0, 5.0, 10.0].iter().map(|m| m * p).find(|&v| v >= raw * (1.0 - 1e-12)).unwrap_or(10.0 * p)
}

/// Decimals that write every multiple of `step` exactly (up to 6).
fn decimals(step: f64) -> usize {
    (0..6)
        .find(|&d| {
            let s = step * 10f64.powi(d as i32);
            (s - s.round()).abs() < 1e-6 * s.abs().max(1.0)
        })
        .unwrap_or(6)
}

/// A tick label with `decimals` decimals; zero is `0` (never `-0.0`).
fn tick_label(v: f64, decimals: usize) -> String {
    let s = format!("{v:.decimals$}");
    if s.trim_start_matches('-').chars().all(|c| c == '0' || c == '.') { "0".into() } else { s }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_are_round_and_zero_has_no_sign() {
        assert_eq!(tick_label(-1e-17, 1), "0");
        assert_eq!(tick_label(-0.0, 2), "0");
        assert_eq!(tick_label(-0.25, 2), "-0.25");
        assert_eq!(nice_ceil(4.73), 5.0);
        assert_eq!(nice_ceil(0.135), 0.2);
        assert_eq!(nice_ceil(1.0), 1.0);
        assert_eq!(decimals(0.075), 3);
        assert_eq!(decimals(0.1), 1);
        assert_eq!(decimals(2.5), 1);
        assert_eq!(decimals(5.0), 0);
        assert_eq!(nice_step(3.0, 10), 0.5);
        assert_eq!(subscript(12), "₁₂");
    }

    #[test]
    fn prismatic_joints_are_in_newtons_and_the_energy_residual_in_watts() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../robots/panda.urdf");
        let robot = resgen_runtime::parse::load(path, &Default::default()).unwrap();
        let n = robot.dof();
        let det = Detection {
            events: vec![],
            trace: resgen_runtime::detect::Trace { t: vec![0.0, 1.0], r: vec![vec![0.0; n]; 2], sigma: vec![0.0; 2] },
            thresholds: vec![0.1; n],
            energy_threshold: Some(0.5),
            friction: false,
            torque_hold: true,
        };
        let axes: Vec<String> = panels(&det, &robot).into_iter().map(|p| p.axis).collect();
        assert_eq!(axes.len(), 10);
        assert_eq!((axes[0].as_str(), axes[7].as_str(), axes[9].as_str()), ("r₁ [N·m]", "r₈ [N]", "σ [W]"));
    }
}
