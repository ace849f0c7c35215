//! Detection stage: event segmentation. Per-sample exceedance flags become events with an onset,
//! an isolated link or joint, and an end; events on unrelated components run side by side.

use serde::{Serialize, Serializer};

use super::localize::PointKind;
use super::thresholds::Flags;
use super::{Mode, Trace};
use crate::Robot;
use crate::observers::isolation::{colliding_bodies, faulty_actuators};
use crate::spatial::Real;

/// What an [`Event`] reports (its JSON `event` field).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
#[non_exhaustive]
pub enum EventKind {
    /// A link collision ([`Mode::Collision`]).
    Collision,
    /// An intentional contact: a collision with little high-frequency content
    /// ([`Options::classify`](super::Options::classify)).
    Contact,
    /// An actuator fault ([`Mode::Fault`]).
    Fault,
    /// The end of an earlier event on the same link or joint.
    End,
}

/// One detected event (a JSON line of `resgen detect`, DESIGN.md "Logs for offline detection").
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Event {
    /// Onset time (s).
    pub t: Real,
    /// What happened.
    #[serde(rename = "event")]
    pub kind: EventKind,
    /// Link (collision: the body moved by joint `link`) or joint (fault), 0-based; its JSON form
    /// counts from 1, as in the papers.
    #[serde(serialize_with = "one_based")]
    pub link: usize,
    /// Its name.
    pub link_name: String,
    /// Residual at the onset.
    pub residual: Vec<Real>,
    /// Estimated contact force (N, world axes) at the event's residual peak: `(J_cᵀ)^# r` at the
    /// estimated point ([`crate::observers::contact`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub force: Option<[Real; 3]>,
    /// Estimated contact point (m, world frame): the line of action intersected with the link's
    /// collision geometry, or the line's point closest to the link origin without geometry.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub point: Option<[Real; 3]>,
    /// How the point was found.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub point_kind: Option<PointKind>,
    /// Rank of the link's Jacobian used for the wrench (6: force and point are determined; less,
    /// e.g. a link near the base: only the minimum-norm wrench that explains the residual).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub wrench_rank: Option<usize>,
    /// Sample of the event's residual peak (where force and point are estimated).
    #[serde(skip)]
    pub isolation_sample: usize,
    /// A closed-loop robot's collision: the cut joints of the loops whose cycle contains `link`
    /// (empty: the link is on an open sub-chain).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub loops: Option<Vec<String>>,
    /// A closed-loop robot's collision: every link on which some wrench explains the residual
    /// (`link` is the most specific of them).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub candidates: Option<Vec<String>>,
}

impl Event {
    /// An event of `kind` on `link` at sample `k` of `trace`, not localized.
    fn at(trace: &Trace, k: usize, kind: EventKind, link: usize, link_name: String) -> Event {
        Event {
            t: trace.t[k],
            kind,
            link,
            link_name,
            residual: trace.r[k].clone(),
            force: None,
            point: None,
            point_kind: None,
            wrench_rank: None,
            isolation_sample: k,
            loops: None,
            candidates: None,
        }
    }
}

/// Writes a 0-based index as the JSON contract's 1-based one.
fn one_based<S: Serializer>(index: &usize, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_u64(*index as u64 + 1)
}

/// The segmentation rules.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Segmentation {
    /// Collisions (an event owns its body's path and subtree, and deepens) or faults (one
    /// component each).
    pub mode: Mode,
    /// Time every owned component must stay quiet to end an event (s).
    pub end_hold: Real,
    /// With the energy residual: an event starts only where `|σ|` exceeds this too.
    pub energy_threshold: Option<Real>,
}

impl Segmentation {
    /// Events of `trace` from its `flags`, in time order, not localized (see the
    /// [module docs](super)). Several events may be active at once when they excite unrelated
    /// components (contacts on different branches of a tree, faults on different motors).
    pub(super) fn run(&self, robot: &Robot, trace: &Trace, flags: &Flags) -> Vec<Event> {
        let n = robot.dof();
        let mut s = Segmenter {
            rules: Rules { robot, trace, seg: *self },
            out: Vec::new(),
            active: Vec::new(),
            unexplained: vec![false; n],
        };
        let (mut exceeded, mut quiet) = (vec![false; n], vec![false; n]);
        for k in 0..trace.t.len() {
            flags.at(k, &mut exceeded, &mut quiet);
            s.step(k, &exceeded, &quiet);
        }
        let Segmenter { rules, mut out, active, .. } = s;
        for a in &active {
            rules.finish(&mut out, a, None);
        }
        out.sort_by(|x, y| x.t.total_cmp(&y.t));
        out
    }
}

/// An event in progress.
struct Active {
    /// Its onset event in the output.
    index: usize,
    /// Onset sample.
    onset: usize,
    /// Isolated body (collisions) or joint (faults), deepened while the event lasts.
    body: usize,
    /// First sample of the current quiet stretch of its components.
    quiet_since: Option<usize>,
}

/// What the segmentation reads.
#[derive(Clone, Copy)]
struct Rules<'a> {
    robot: &'a Robot,
    trace: &'a Trace,
    seg: Segmentation,
}

impl Rules<'_> {
    /// Whether an event on `c` owns component `i`: `i` on `c`'s path or in its subtree
    /// (collisions), `i == c` (faults).
    fn related(&self, i: usize, c: usize) -> bool {
        match self.seg.mode {
            Mode::Collision => self.robot.is_ancestor_or_self(i, c) || self.robot.is_ancestor_or_self(c, i),
            Mode::Fault => i == c,
        }
    }

    /// Name of body (collisions) or joint (faults) `i`.
    fn name(&self, i: usize) -> String {
        match self.seg.mode {
            Mode::Collision => self.robot.bodies().get(i).map(|b| b.name.clone()).unwrap_or_default(),
            Mode::Fault => self.robot.joints().get(i).map(|j| j.name.clone()).unwrap_or_default(),
        }
    }

    /// Whether the energy residual allows an onset at sample `k`.
    fn energy_ok(&self, k: usize) -> bool {
        match self.seg.energy_threshold {
            Some(e) => self.trace.sigma.get(k).is_some_and(|s| s.abs() > e),
            None => true,
        }
    }

    /// Sample of the peak of `a`'s own components (its force and point are estimated there),
    /// from its onset up to `end` (or the end of the trace).
    fn peak(&self, a: &Active, end: Option<usize>) -> usize {
        let len = self.trace.t.len();
        let last = end.unwrap_or(len);
        let mut peak = (a.onset, 0.0);
        for j in a.onset..last.max(a.onset + 1).min(len) {
            let r = &self.trace.r[j];
            let norm: Real = (0..r.len()).filter(|&i| self.related(i, a.body)).map(|i| r[i].powi(2)).sum();
            if norm > peak.1 {
                peak = (j, norm);
            }
        }
        peak.0
    }

    /// Settles `a`'s onset event (link, name, peak) and, when it ended at sample `end`, adds
    /// the end event.
    fn finish(&self, out: &mut Vec<Event>, a: &Active, end: Option<usize>) {
        let e = &mut out[a.index];
        e.link = a.body;
        e.link_name = self.name(a.body);
        e.isolation_sample = self.peak(a, end);
        if let Some(s) = end {
            out.push(Event::at(self.trace, s, EventKind::End, a.body, self.name(a.body)));
        }
    }
}

/// The segmentation's state between samples.
struct Segmenter<'a> {
    rules: Rules<'a>,
    out: Vec<Event>,
    active: Vec<Active>,
    /// The components of the current sample that no active event explains.
    unexplained: Vec<bool>,
}

impl Segmenter<'_> {
    /// Sample `k` with its exceedance and quiet flags.
    fn step(&mut self, k: usize, exceeded: &[bool], quiet: &[bool]) {
        self.track(k, exceeded, quiet);
        self.end_quiet(k);
        self.start(k, exceeded);
    }

    /// Active events take (and deepen to) their exceeded components and track their quiet time.
    fn track(&mut self, k: usize, exceeded: &[bool], quiet: &[bool]) {
        let rules = self.rules;
        for a in &mut self.active {
            if rules.seg.mode == Mode::Collision {
                for (i, &ex) in exceeded.iter().enumerate() {
                    if ex && i > a.body && rules.robot.is_ancestor_or_self(a.body, i) {
                        a.body = i;
                    }
                }
            }
            let calm = (0..exceeded.len()).filter(|&i| rules.related(i, a.body)).all(|i| quiet[i]);
            match (calm, a.quiet_since) {
                (true, None) => a.quiet_since = Some(k),
                (false, _) => a.quiet_since = None,
                _ => {}
            }
        }
    }

    /// Ends the events whose components have stayed quiet for the hold time at sample `k`.
    fn end_quiet(&mut self, k: usize) {
        let t = &self.rules.trace.t;
        let mut i = 0;
        while i < self.active.len() {
            match self.active[i].quiet_since {
                Some(s) if t[k] - t[s] >= self.rules.seg.end_hold => {
                    let a = self.active.remove(i);
                    self.rules.finish(&mut self.out, &a, Some(s));
                }
                _ => i += 1,
            }
        }
    }

    /// Exceeded components no active event explains start new events at sample `k`.
    fn start(&mut self, k: usize, exceeded: &[bool]) {
        let rules = self.rules;
        for (i, u) in self.unexplained.iter_mut().enumerate() {
            *u = exceeded[i] && !self.active.iter().any(|a| rules.related(i, a.body));
        }
        if !self.unexplained.iter().any(|&b| b) || !rules.energy_ok(k) {
            return;
        }
        let (starts, kind) = match rules.seg.mode {
            Mode::Collision => (colliding_bodies(rules.robot, &self.unexplained), EventKind::Collision),
            Mode::Fault => (faulty_actuators(&self.unexplained), EventKind::Fault),
        };
        for body in starts {
            self.out.push(Event::at(rules.trace, k, kind, body, rules.name(body)));
            self.active.push(Active { index: self.out.len() - 1, onset: k, body, quiet_since: None });
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sample_models::{TreeOptions, random_tree};

    /// A trace of two components over 12 samples (10 ms apart), `r[k][i] = f(k, i)`.
    fn trace(f: impl Fn(usize, usize) -> Real) -> Trace {
        Trace {
            t: (0..12).map(|k| k as Real * 0.01).collect(),
            r: (0..12).map(|k| (0..2).map(|i| f(k, i)).collect()).collect(),
            sigma: vec![],
        }
    }

    #[test]
    fn faults_on_two_motors_are_two_events_each_with_its_end() {
        let robot = random_tree(2, 3, TreeOptions::default()).unwrap();
        // Joint 0 beyond its threshold on samples 2..5, joint 1 on samples 3..8.
        let tr =
            trace(|k, i| if (i == 0 && (2..5).contains(&k)) || (i == 1 && (3..8).contains(&k)) { 1.0 } else { 0.0 });
        let flags = Flags::new(&tr, &[0.5, 0.5], None);
        let seg = Segmentation { mode: Mode::Fault, end_hold: 0.015, energy_threshold: None };
        let ev = seg.run(&robot, &tr, &flags);
        let summary: Vec<(EventKind, usize, Real)> = ev.iter().map(|e| (e.kind, e.link, e.t)).collect();
        assert_eq!(
            summary,
            vec![
                (EventKind::Fault, 0, tr.t[2]),
                (EventKind::Fault, 1, tr.t[3]),
                (EventKind::End, 0, tr.t[5]),
                (EventKind::End, 1, tr.t[8]),
            ]
        );
        assert_eq!(ev[0].link_name, robot.joints()[0].name);
        // The JSON form counts from 1.
        let json = serde_json::to_string(&ev[1]).unwrap();
        assert!(json.starts_with(r#"{"t":0.03,"event":"fault","link":2,"#), "{json}");
    }

    #[test]
    fn the_energy_residual_gates_onsets() {
        let robot = random_tree(2, 3, TreeOptions::default()).unwrap();
        let mut tr = trace(|k, i| if i == 0 && k >= 2 { 1.0 } else { 0.0 });
        tr.sigma = (0..12).map(|k| if k >= 6 { 2.0 } else { 0.0 }).collect();
        let flags = Flags::new(&tr, &[0.5, 0.5], None);
        let seg = Segmentation { mode: Mode::Fault, end_hold: 0.015, energy_threshold: Some(1.0) };
        let ev = seg.run(&robot, &tr, &flags);
        assert_eq!(ev.len(), 1, "{ev:?}");
        assert_eq!((ev[0].kind, ev[0].t), (EventKind::Fault, tr.t[6]));
    }
}
