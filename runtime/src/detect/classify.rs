//! Detection stage (with [`Options::classify`](super::Options::classify)): hard collisions or
//! intentional contacts, from a high- and a low-bandwidth residual (seed 000, "Collision or
//! collaboration?").

use super::Trace;
use super::events::{Event, EventKind};
use crate::spatial::Real;

/// Reports as [`EventKind::Contact`] every collision whose residual `trace.r` (gain `gain`)
/// stays close to the low-bandwidth one `r_low` (gain `gain / 10`): `max ‖r − r_low‖ < ½ max ‖r‖`
/// over `3 / K_low` after the onset, i.e. little high-frequency content. `r_low` is sample-major
/// (as many values per sample as `trace.r` has).
pub(super) fn classify(events: &mut [Event], trace: &Trace, r_low: &[Real], gain: Real) {
    let n = trace.r.first().map_or(0, Vec::len);
    let window = 3.0 / (gain / 10.0);
    for e in events.iter_mut().filter(|e| e.kind == EventKind::Collision) {
        let onset = trace.t.partition_point(|&t| t < e.t);
        let (mut diff, mut high) = (0.0f64, 0.0f64);
        for k in onset..trace.t.len() {
            if trace.t[k] > e.t + window {
                break;
            }
            let d: Real = trace.r[k].iter().zip(&r_low[k * n..(k + 1) * n]).map(|(a, b)| (a - b) * (a - b)).sum();
            let h: Real = trace.r[k].iter().map(|a| a * a).sum();
            diff = diff.max(d.sqrt());
            high = high.max(h.sqrt());
        }
        if diff < 0.5 * high {
            e.kind = EventKind::Contact;
        }
    }
}
