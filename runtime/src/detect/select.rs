//! Detection stage: the model choice. Friction model and torque timing that the options leave
//! open are settled on the log: the residuals of every candidate combination are run and the one
//! whose residuals are smallest (sum over joints of the median `|r_i|`) is kept.

use super::residuals::{ModelChoice, Residuals, residuals};
use super::thresholds::median;
use super::{DetectError, Options, Thresholds};
use crate::Robot;
use crate::dynamics::Dynamics;
use crate::io::log::Log;
use crate::spatial::Real;

/// Runs the candidates of [`candidates`] and keeps the one with the smallest [`score`] (the first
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
    let mut best: Option<(Real, ModelChoice, Residuals)> = None;
    for choice in candidates(robot, options) {
        let run = residuals(robot, dynamics, log, dt, options, choice)?;
        let score = score(&run);
        if best.as_ref().is_none_or(|(b, _, _)| score < *b) {
            best = Some((score, choice, run));
        }
    }
    match best {
        Some((_, choice, run)) => Ok((choice, run)),
        // `candidates` is never empty; run the fixed choice if it were.
        None => {
            let choice = ModelChoice { friction: false, torque_hold: true };
            Ok((choice, residuals(robot, dynamics, log, dt, options, choice)?))
        }
    }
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
    (0..n)
        .map(|i| {
            let mut col: Vec<Real> = run.trace.r.iter().map(|r| r[i].abs()).collect();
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
