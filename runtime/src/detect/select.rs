//! Detection stage: the model choice. Friction model and torque timing that the options leave
//! open are settled on the log: the residuals of every candidate combination are run and the one
//! whose residuals are smallest (sum over joints of the median `|r_i|`) is kept.
//!
//! On a log longer than [`SELECTION_SAMPLES`], the candidates are compared on
//! [`SELECTION_STRETCHES`] evenly spaced stretches that together hold that many samples (the
//! momentum residual alone, restarted at each stretch, its rise from zero left out), and only the
//! chosen one is run over the whole log: the choice then costs a fixed amount of work and memory
//! instead of one full run per candidate.

use super::residuals::{ModelChoice, Residuals, momentum_magnitudes, residuals, slowest_gain};
use super::thresholds::median;
use super::{DetectError, Options, Thresholds};
use crate::Robot;
use crate::dynamics::Dynamics;
use crate::io::log::Log;
use crate::spatial::Real;

/// Longest log whose candidates are each run over every sample (20 s at 1 kHz).
pub const SELECTION_SAMPLES: usize = 20_000;

/// Number of stretches the candidates are compared on in a longer log.
pub const SELECTION_STRETCHES: usize = 10;

/// Runs the candidates of [`candidates`] and keeps the one with the smallest score (the first
/// of equal ones); returns it with its residuals.
///
/// # Errors
/// As [`residuals`].
pub(super) fn select<D: Dynamics + ?Sized>(
    robot: &Robot,
    dynamics: &mut D,
    log: &Log,
    dt: Real,
    options: &Options,
) -> Result<(ModelChoice, Residuals), DetectError> {
    let choices = candidates(robot, options);
    if choices.len() > 1 && log.len() > SELECTION_SAMPLES {
        let mut best: Option<(Real, ModelChoice)> = None;
        for &choice in &choices {
            let score = stretch_score(robot, dynamics, log, dt, options, choice)?;
            if best.is_none_or(|(b, _)| score < b) {
                best = Some((score, choice));
            }
        }
        let choice = best.map_or(FALLBACK, |(_, c)| c);
        return Ok((choice, residuals(robot, dynamics, log, dt, options, choice)?));
    }
    let mut best: Option<(Real, ModelChoice, Residuals)> = None;
    for choice in choices {
        let run = residuals(robot, dynamics, log, dt, options, choice)?;
        let score = score(&run);
        if best.as_ref().is_none_or(|(b, _, _)| score < *b) {
            best = Some((score, choice, run));
        }
    }
    match best {
        Some((_, choice, run)) => Ok((choice, run)),
        // `candidates` is never empty; run the fixed choice if it were.
        None => Ok((FALLBACK, residuals(robot, dynamics, log, dt, options, FALLBACK)?)),
    }
}

/// The choice run if there were no candidates (there always are).
const FALLBACK: ModelChoice = ModelChoice { friction: false, torque_hold: true };

/// The score of `choice` on the stretches of a long log (see the [module docs](self)).
///
/// # Errors
/// As [`momentum_magnitudes`].
fn stretch_score<D: Dynamics + ?Sized>(
    robot: &Robot,
    dynamics: &mut D,
    log: &Log,
    dt: Real,
    options: &Options,
    choice: ModelChoice,
) -> Result<Real, DetectError> {
    let len = SELECTION_SAMPLES / SELECTION_STRETCHES;
    // Five time constants of the slowest joint: the residual's rise from zero.
    let rise = 5.0 / (slowest_gain(robot, dt, options, choice) * dt);
    let skip = if rise.is_finite() && rise < (len / 2) as Real { rise.ceil() as usize } else { len / 2 };
    let mut magnitudes = vec![Vec::with_capacity(SELECTION_SAMPLES); robot.dof()];
    for j in 0..SELECTION_STRETCHES {
        let start = j * (log.len() - len) / (SELECTION_STRETCHES - 1);
        momentum_magnitudes(robot, dynamics, log, dt, options, choice, start..start + len, skip, &mut magnitudes)?;
    }
    Ok(magnitudes.iter_mut().map(|m| median(m)).sum())
}

/// The combinations to try, friction-major: the options' own choices where given. Calibrated
/// thresholds fix both when not given: they were fitted with held torques and with (or without)
/// the friction model. Without friction coefficients in the robot, subtracting its friction model
/// changes nothing and is not tried.
pub(super) fn candidates(robot: &Robot, options: &Options) -> Vec<ModelChoice> {
    let calibrated = match &options.thresholds {
        Thresholds::Calibrated(th) => Some(th.friction()),
        _ => None,
    };
    let has_friction =
        robot.joints().iter().any(|j| j.drive.viscous_friction != 0.0 || j.drive.coulomb_friction != 0.0);
    let frictions = match (options.friction, calibrated) {
        (Some(f), _) | (None, Some(f)) => vec![f],
        (None, None) if has_friction => vec![true, false],
        (None, None) => vec![false],
    };
    let holds = match (options.torque_hold, calibrated) {
        (Some(h), _) => vec![h],
        (None, Some(_)) => vec![true],
        (None, None) => vec![true, false],
    };
    frictions
        .iter()
        .flat_map(|&friction| holds.iter().map(move |&torque_hold| ModelChoice { friction, torque_hold }))
        .collect()
}

/// Size of a run's residuals: the sum over joints of the median `|r_i|` (robust to the minority
/// of samples an event occupies).
fn score(run: &Residuals) -> Real {
    let n = run.trace.r.first().map_or(0, Vec::len);
    let mut col = Vec::with_capacity(run.trace.r.len());
    (0..n)
        .map(|i| {
            col.clear();
            col.extend(run.trace.r.iter().map(|r| r[i].abs()));
            median(&mut col)
        })
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sample_models::{TreeOptions, random_tree};

    fn choices(v: &[(bool, bool)]) -> Vec<ModelChoice> {
        v.iter().map(|&(friction, torque_hold)| ModelChoice { friction, torque_hold }).collect()
    }

    #[test]
    fn open_choices_are_all_tried_and_given_ones_kept() {
        // Random trees have friction coefficients on every joint.
        let robot = random_tree(3, 1, TreeOptions::default()).unwrap();
        let o = Options::default();
        assert_eq!(candidates(&robot, &o), choices(&[(true, true), (true, false), (false, true), (false, false)]));
        let o = Options { friction: Some(false), ..Options::default() };
        assert_eq!(candidates(&robot, &o), choices(&[(false, true), (false, false)]));
        let o = Options { friction: Some(true), torque_hold: Some(false), ..Options::default() };
        assert_eq!(candidates(&robot, &o), choices(&[(true, false)]));
    }
}
