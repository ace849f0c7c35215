//! Value parsers of the numeric options: each accepts only the range its option means and
//! otherwise gives clap's usage error (exit code 2) naming the option, the value and the accepted
//! range (`invalid value 'NaN' for '--threshold <T>': expected a finite number > 0 (N·m or N)`).

use resgen_runtime::spatial::Real;

/// The largest `resgen calibrate --spread`: more than a calibration's most bins (100 000), so it
/// already widens every bin to all of them.
pub const MAX_SPREAD: usize = 100_000;

/// The most random states of `resgen compare --samples`: each state's report holds every
/// quantity of the robot, so a million takes gigabytes.
pub const MAX_SAMPLES: usize = 1_000_000;

/// A parser of finite numbers greater than 0, in `unit`: gains, thresholds, bin widths.
pub fn positive(unit: &'static str) -> impl Fn(&str) -> Result<Real, String> + Clone + Send + Sync + 'static {
    move |s: &str| match number(s) {
        Some(x) if x > 0.0 => Ok(x),
        _ => Err(format!("expected a finite number > 0 ({unit}), got \"{s}\"")),
    }
}

/// A parser of finite numbers at least 0, in `unit`: margins.
pub fn non_negative(unit: &'static str) -> impl Fn(&str) -> Result<Real, String> + Clone + Send + Sync + 'static {
    move |s: &str| match number(s) {
        Some(x) if x >= 0.0 => Ok(x),
        _ => Err(format!("expected a finite number >= 0 ({unit}), got \"{s}\"")),
    }
}

/// A parser of whole numbers from `min` to `max` (`what` names them in the message): harmonics,
/// evaluations, starting points, speeds.
pub fn count(
    min: usize,
    max: usize,
    what: &'static str,
) -> impl Fn(&str) -> Result<usize, String> + Clone + Send + Sync + 'static {
    move |s: &str| match s.trim().parse::<usize>() {
        Ok(n) if (min..=max).contains(&n) => Ok(n),
        _ => Err(format!("expected a whole number of {what} from {min} to {max}, got \"{s}\"")),
    }
}

/// Parses `resgen calibrate --spread`: a whole number of bins from 0 to [`MAX_SPREAD`].
pub fn spread(s: &str) -> Result<usize, String> {
    match s.trim().parse::<usize>() {
        Ok(n) if n <= MAX_SPREAD => Ok(n),
        _ => Err(format!("expected a whole number of bins from 0 to {MAX_SPREAD}, got \"{s}\"")),
    }
}

/// Parses `resgen compare --samples`: a whole number of states from 0 to [`MAX_SAMPLES`].
pub fn samples(s: &str) -> Result<usize, String> {
    match s.trim().parse::<usize>() {
        Ok(n) if n <= MAX_SAMPLES => Ok(n),
        _ => Err(format!("expected a whole number of states from 0 to {MAX_SAMPLES}, got \"{s}\"")),
    }
}

/// The largest `resgen identify --decimate`: beyond it a log of a day at 1 kHz keeps a handful
/// of samples.
pub const MAX_DECIMATE: usize = 1_000_000;

/// Parses `resgen identify --decimate`: a whole number from 1 to [`MAX_DECIMATE`].
pub fn decimate(s: &str) -> Result<usize, String> {
    match s.trim().parse::<usize>() {
        Ok(n) if (1..=MAX_DECIMATE).contains(&n) => Ok(n),
        _ => Err(format!("expected a whole number of samples from 1 to {MAX_DECIMATE}, got \"{s}\"")),
    }
}

/// Parses `resgen identify --max-condition`: a finite number above 1.
pub fn condition_limit(s: &str) -> Result<Real, String> {
    match number(s) {
        Some(x) if x > 1.0 => Ok(x),
        _ => Err(format!("expected a finite number > 1, got \"{s}\"")),
    }
}

/// `s` as a finite number.
fn number(s: &str) -> Option<Real> {
    s.trim().parse::<Real>().ok().filter(|x| x.is_finite())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_are_enforced() {
        let p = positive("1/s");
        assert_eq!(p("100"), Ok(100.0));
        for bad in ["0", "-1", "NaN", "inf", "-inf", "abc", ""] {
            assert!(p(bad).is_err_and(|e| e.contains("> 0 (1/s)")), "{bad}");
        }
        let n = non_negative("N");
        assert_eq!(n("0"), Ok(0.0));
        assert!(n("-0.1").is_err() && n("NaN").is_err() && n("inf").is_err());
        assert_eq!(spread("100000"), Ok(100_000));
        assert!(spread("100001").is_err() && spread("-1").is_err() && spread("18446744073709551615").is_err());
        let h = count(2, 50, "harmonics");
        assert_eq!(h("2"), Ok(2));
        assert!(h("1").is_err_and(|e| e.contains("harmonics from 2 to 50")) && h("51").is_err() && h("x").is_err());
        assert_eq!(samples("0"), Ok(0));
        assert!(samples("1000001").is_err());
        assert_eq!(decimate("1"), Ok(1));
        assert!(decimate("0").is_err() && decimate("1000001").is_err() && decimate("x").is_err());
        assert_eq!(condition_limit("1e8"), Ok(1e8));
        assert!(condition_limit("1").is_err() && condition_limit("inf").is_err());
    }
}
