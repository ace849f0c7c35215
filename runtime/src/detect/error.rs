//! Why offline detection could not run: [`DetectError`].

use crate::observers::ObserverError;
use crate::spatial::Real;

/// Why detection (or [`calibration_data`](super::calibration_data)) could not run.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum DetectError {
    /// The log has another number of joints than the robot.
    ///
    /// Occurs when the log was recorded on another robot, or with joints locked differently (a
    /// locked joint is not a degree of freedom). Load the robot the log was made with.
    #[error("the log has {log} joints, the robot {robot}")]
    JointCount {
        /// Joints in the log.
        log: usize,
        /// Degrees of freedom of the robot.
        robot: usize,
    },
    /// The log has fewer than two samples, so it has no sample time.
    #[error("the log needs at least two samples (it has {samples})")]
    TooFewSamples {
        /// Samples in the log.
        samples: usize,
    },
    /// [`VelocitySource::Measured`](super::VelocitySource::Measured) on a log without `qd`
    /// columns: use [`VelocitySource::Difference`](super::VelocitySource::Difference) or the
    /// velocity observer.
    #[error("the log has no qd columns: use the difference velocity source")]
    NoVelocity,
    /// Calibrated thresholds made for another number of joints: calibrate on a log of this robot.
    #[error("the calibration has {calibration} joints, the robot {robot}")]
    CalibrationJoints {
        /// Joints of the calibration.
        calibration: usize,
        /// Degrees of freedom of the robot.
        robot: usize,
    },
    /// Calibrated thresholds made at another sample time: their filters depend on it, so
    /// calibrate on a log of the same rate.
    #[error(
        "the calibration was made at a sample time of {calibration} s, the log's is {log} s: calibrate on a log of the same rate"
    )]
    CalibrationRate {
        /// Sample time of the calibration (s).
        calibration: Real,
        /// Sample time of the log (s).
        log: Real,
    },
    /// [`Thresholds::PerJoint`](super::Thresholds::PerJoint) with another number of values than
    /// the robot has joints: give one per joint.
    #[error("--thresholds has {given} values, the robot has {robot} joints")]
    ThresholdCount {
        /// Values given.
        given: usize,
        /// Degrees of freedom of the robot.
        robot: usize,
    },
    /// An observer refused its configuration (e.g. a gain that is not positive and finite).
    #[error("{observer}: {source}")]
    Setup {
        /// Which observer (`momentum observer`, `velocity observer`, ...).
        observer: &'static str,
        /// Why.
        #[source]
        source: ObserverError,
    },
    /// Elastic-joint detection cannot run as asked: the log lacks the columns of the residual
    /// source, calibrated thresholds were given, or an energy residual does not fit the model.
    #[error("{message}")]
    Elastic {
        /// What and what to do.
        message: String,
    },
    /// The observer refused a sample (e.g. a value that is not finite).
    #[error("sample {sample} (t = {t} s): {source}")]
    Observer {
        /// Sample index.
        sample: usize,
        /// Its time.
        t: Real,
        /// Why.
        #[source]
        source: ObserverError,
    },
}

impl DetectError {
    /// Wraps an observer's refusal of its configuration.
    pub(super) fn setup(observer: &'static str) -> impl FnOnce(ObserverError) -> Self {
        move |source| DetectError::Setup { observer, source }
    }

    /// Wraps an observer's refusal of sample `sample` at time `t`.
    pub(super) fn at(sample: usize, t: Real) -> impl FnOnce(ObserverError) -> Self {
        move |source| DetectError::Observer { sample, t, source }
    }
}
