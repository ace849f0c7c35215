//! A record's checks and its velocities and accelerations: the local-slope derivatives, their
//! window, and the samples near a velocity reversal (step 2 of the module docs).

use super::{IdentifyError, JointRecord, Processing, RecordProblem, RecordRole};
use crate::ident::friction::local_slope;
use crate::spatial::Real;

/// The half-width in samples of a centred window of `window` seconds: `round(window / (2 Δt))`
/// with `Δt` the median sample time, at least 1.
pub fn half_width(t: &[Real], window: Real) -> usize {
    let mut dts: Vec<Real> = t.windows(2).map(|w| w[1] - w[0]).collect();
    if dts.is_empty() {
        return 1;
    }
    let mid = dts.len() / 2;
    let (_, median, _) = dts.select_nth_unstable_by(mid, |a, b| a.total_cmp(b));
    let h = (window / (2.0 * *median)).round();
    if h.is_finite() && h >= 1.0 { (h as usize).min(t.len()) } else { 1 }
}

/// Checks a record's shape and values for `n` joints.
pub(super) fn check_record(record: &JointRecord<'_>, n: usize, role: RecordRole) -> Result<(), IdentifyError> {
    let fail = |problem| Err(IdentifyError::Record { role, problem });
    let samples = record.t.len();
    if samples == 0 {
        return fail(RecordProblem::Shape { what: "the log".into(), unit: "samples", expected: 1, got: 0 });
    }
    let mut lists: Vec<(&'static str, &[Vec<Real>])> = vec![("q", record.q), ("tau", record.tau)];
    if let Some(qd) = record.qd {
        lists.push(("qd", qd));
    }
    if let Some(qdd) = record.qdd {
        lists.push(("qdd", qdd));
    }
    for (what, list) in &lists {
        if list.len() != samples {
            return fail(RecordProblem::Shape {
                what: (*what).into(),
                unit: "rows",
                expected: samples,
                got: list.len(),
            });
        }
        for (k, row) in list.iter().enumerate() {
            if row.len() != n {
                return fail(RecordProblem::Shape {
                    what: format!("{what}[{k}]"),
                    unit: "values",
                    expected: n,
                    got: row.len(),
                });
            }
            if row.iter().any(|v| !v.is_finite()) {
                return fail(RecordProblem::NonFinite { what, sample: k });
            }
        }
    }
    for (k, &t) in record.t.iter().enumerate() {
        if !t.is_finite() {
            return fail(RecordProblem::NonFinite { what: "t", sample: k });
        }
        if k > 0 && t <= record.t[k - 1] {
            return fail(RecordProblem::Time { sample: k });
        }
    }
    Ok(())
}

/// Velocities and accelerations of every sample (rows), with how they were obtained.
pub(super) struct Motion {
    pub(super) qd: Vec<Vec<Real>>,
    pub(super) qdd: Vec<Vec<Real>>,
    pub(super) processing: Processing,
}

/// The local slope of every joint's column of `rows` against `t`.
fn slope_rows(t: &[Real], rows: &[Vec<Real>], n: usize, h: usize) -> Vec<Vec<Real>> {
    let mut out = vec![vec![0.0; n]; rows.len()];
    for j in 0..n {
        let column: Vec<Real> = rows.iter().map(|r| r[j]).collect();
        for (k, v) in local_slope(t, &column, h).into_iter().enumerate() {
            out[k][j] = v;
        }
    }
    out
}

pub(super) fn motion(record: &JointRecord<'_>, n: usize, window: Real) -> Motion {
    let h = half_width(record.t, window);
    let qd_differentiated = record.qd.is_none();
    let qd = match record.qd {
        Some(qd) => qd.to_vec(),
        None => slope_rows(record.t, record.q, n, h),
    };
    let qdd_differentiated = record.qdd.is_none();
    let qdd = match record.qdd {
        Some(qdd) => qdd.to_vec(),
        None => slope_rows(record.t, &qd, n, h),
    };
    let trimmed = h * (usize::from(qd_differentiated) + usize::from(qdd_differentiated));
    let samples = record.t.len();
    Motion {
        qd,
        qdd,
        processing: Processing {
            qd_differentiated,
            qdd_differentiated,
            half_width: h,
            trimmed,
            samples,
            used: 0,
            reversals: 0,
        },
    }
}

/// Per sample, whether some joint's velocity changes sign within `reach` samples of it (none when
/// `reach` is 0: logged accelerations need no window). The Coulomb torque jumps at a reversal and
/// the joint's acceleration with it; a local slope across the jump smooths it over the window,
/// which would bias the friction estimates.
pub(super) fn near_reversal(qd: &[Vec<Real>], reach: usize) -> Vec<bool> {
    let samples = qd.len();
    let mut near = vec![false; samples];
    if reach == 0 || samples == 0 {
        return near;
    }
    let sign = |v: Real| {
        if v > 0.0 {
            1
        } else if v < 0.0 {
            -1
        } else {
            0
        }
    };
    for j in 0..qd[0].len() {
        for k in 1..samples {
            if sign(qd[k][j]) != sign(qd[k - 1][j]) {
                // The window of sample i reaches the jump between k − 1 and k when i − reach < k and
                // i + reach ≥ k.
                let (lo, hi) = (k.saturating_sub(reach), (k + reach).min(samples));
                near[lo..hi].iter_mut().for_each(|x| *x = true);
            }
        }
    }
    near
}
