//! The calibrated thresholds of seed 004: per joint `γ` (21), and per velocity bin `τ̂_fme` (19)–(20)
//! and the band `L`, `U` of eq. (28).

use crate::observers::momentum::Discretization;
use crate::spatial::Real;

/// Largest number of bins per joint a calibration may create (memory: a few words per bin).
pub const MAX_BINS: usize = 100_000;
/// Largest magnitude of a bin index (integers are exact in `f64` up to 2⁵³).
pub const MAX_BIN_INDEX: Real = 4_503_599_627_370_496.0; // 2^52

/// Why thresholds assembled from their parts ([`JointThresholds::new`], [`VelocityThresholds::new`])
/// were refused.
///
/// Occurs when the parts come from elsewhere than a calibration (a file, a hand-written table) and
/// a value is out of range; `field` names it (e.g. `bins[4].lower`), `problem` says what is
/// expected.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("thresholds field `{field}`: {problem}")]
#[non_exhaustive]
pub struct InvalidThresholds {
    /// Path of the value, relative to what was being built: `gain`, `bins[3].upper`, `dt`.
    pub field: String,
    /// What is wrong.
    pub problem: String,
}

impl InvalidThresholds {
    fn new(field: impl Into<String>, problem: impl Into<String>) -> Self {
        InvalidThresholds { field: field.into(), problem: problem.into() }
    }
}

fn positive(field: &str, x: Real) -> Result<(), InvalidThresholds> {
    if x.is_finite() && x > 0.0 {
        Ok(())
    } else {
        Err(InvalidThresholds::new(field, format!("must be > 0, found {x}")))
    }
}

fn finite(field: &str, x: Real) -> Result<(), InvalidThresholds> {
    if x.is_finite() {
        Ok(())
    } else {
        Err(InvalidThresholds::new(field, format!("must be a finite number, found {x}")))
    }
}

/// One velocity bin of a joint: `τ̂_fme` on the bin and the bounds `L`, `U` of eq. (28).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VelocityBin {
    /// `τ̂_fme` at the bin centre (N·m or N).
    pub fme: Real,
    /// `dτ̂_fme/dq̇` on the bin (N·m·s/rad or N·s/m); 0 for the paper's quantized function.
    pub slope: Real,
    /// `L(q̇)` on the bin: lower bound of the compensated residual (26).
    pub lower: Real,
    /// `U(q̇)` on the bin: upper bound of the compensated residual (26).
    pub upper: Real,
    /// Calibration samples whose velocity fell in the bin.
    pub samples: usize,
}

/// The thresholds of one joint (see the [module docs](super)).
#[derive(Clone, Debug, PartialEq)]
pub struct JointThresholds {
    gain: Real,
    gamma: Real,
    bin_width: Real,
    first_bin: i64,
    bins: Vec<VelocityBin>,
    // Derived: the widest bounds over all bins, used outside the calibrated range.
    envelope: (Real, Real),
}

/// Where a velocity falls among a joint's bins.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Place {
    Below,
    In(usize),
    Above,
}

impl JointThresholds {
    /// The thresholds of one joint from their parts: observer gain `K_I` (1/s), `γ`, bin width `w`,
    /// first bin index `k₀` and the bins in increasing velocity (bin `b` covers
    /// `[(k₀ + b) w, (k₀ + b + 1) w)`).
    ///
    /// # Errors
    /// A gain or bin width that is not positive, a value that is not finite, no bins, more than
    /// 100 000 bins or a bin index of magnitude 2⁵² or more, or a bin whose `lower` exceeds its
    /// `upper`.
    pub fn new(
        gain: Real,
        gamma: Real,
        bin_width: Real,
        first_bin: i64,
        bins: Vec<VelocityBin>,
    ) -> Result<Self, InvalidThresholds> {
        positive("gain", gain)?;
        finite("gamma", gamma)?;
        positive("bin_width", bin_width)?;
        if bins.is_empty() {
            return Err(InvalidThresholds::new("bins", "must not be empty"));
        }
        if bins.len() > MAX_BINS || first_bin.unsigned_abs() as Real >= MAX_BIN_INDEX {
            return Err(InvalidThresholds::new("bins", format!("at most {MAX_BINS} bins of index below 2^52")));
        }
        for (b, bin) in bins.iter().enumerate() {
            let field = |name: &str| format!("bins[{b}].{name}");
            finite(&field("fme"), bin.fme)?;
            finite(&field("slope"), bin.slope)?;
            finite(&field("lower"), bin.lower)?;
            finite(&field("upper"), bin.upper)?;
            if bin.lower > bin.upper {
                return Err(InvalidThresholds::new(
                    field("lower"),
                    format!("lower {} exceeds upper {}", bin.lower, bin.upper),
                ));
            }
        }
        Ok(Self::from_fit(gain, gamma, bin_width, first_bin, bins))
    }

    /// From a calibration, whose parts are in range by construction.
    pub(super) fn from_fit(gain: Real, gamma: Real, bin_width: Real, first_bin: i64, bins: Vec<VelocityBin>) -> Self {
        let lo = bins.iter().map(|b| b.lower).fold(Real::INFINITY, Real::min);
        let hi = bins.iter().map(|b| b.upper).fold(Real::NEG_INFINITY, Real::max);
        JointThresholds { gain, gamma, bin_width, first_bin, bins, envelope: (lo, hi) }
    }

    /// Observer gain `K_I` (1/s).
    pub fn gain(&self) -> Real {
        self.gain
    }

    /// `γ` of eq. (21).
    pub fn gamma(&self) -> Real {
        self.gamma
    }

    /// Bin width `w` (rad/s or m/s).
    pub fn bin_width(&self) -> Real {
        self.bin_width
    }

    /// Index `k₀` of the first bin: bin `b` covers `[(k₀ + b) w, (k₀ + b + 1) w)`.
    pub fn first_bin(&self) -> i64 {
        self.first_bin
    }

    /// The bins, in increasing velocity.
    pub fn bins(&self) -> &[VelocityBin] {
        &self.bins
    }

    /// The bin edges (one more than bins).
    pub fn edges(&self) -> Vec<Real> {
        (0..=self.bins.len()).map(|b| (self.first_bin + b as i64) as Real * self.bin_width).collect()
    }

    /// Centre of bin `b`.
    pub fn center(&self, b: usize) -> Real {
        ((self.first_bin + b as i64) as Real + 0.5) * self.bin_width
    }

    /// The widest bounds `(min L, max U)` over all bins.
    pub fn envelope(&self) -> (Real, Real) {
        self.envelope
    }

    #[inline]
    fn place(&self, qd: Real) -> Place {
        let x = (qd / self.bin_width).floor() - self.first_bin as Real;
        if x >= self.bins.len() as Real {
            Place::Above
        } else if x >= 0.0 {
            Place::In(x as usize)
        } else {
            // Below the range, and NaN.
            Place::Below
        }
    }

    /// The bin containing `qd`, if inside the calibrated range.
    pub fn bin_index(&self, qd: Real) -> Option<usize> {
        match self.place(qd) {
            Place::In(b) => Some(b),
            _ => None,
        }
    }

    /// `τ̂_fme(q̇)`: the bin's affine piece (outside the range, the outermost bin's, extrapolated).
    #[inline]
    pub fn fme(&self, qd: Real) -> Real {
        let b = match self.place(qd) {
            Place::In(b) => b,
            Place::Below => 0,
            Place::Above => self.bins.len().saturating_sub(1),
        };
        match self.bins.get(b) {
            Some(bin) => bin.fme + bin.slope * (qd - self.center(b)),
            None => 0.0,
        }
    }

    /// `(L(q̇), U(q̇))` of eq. (28) (outside the calibrated range: the envelope).
    #[inline]
    pub fn band(&self, qd: Real) -> (Real, Real) {
        match self.place(qd) {
            Place::In(b) => self.bins.get(b).map_or(self.envelope, |bin| (bin.lower, bin.upper)),
            _ => self.envelope,
        }
    }
}

/// Seed 004's velocity-based variable thresholds for all joints of one observer (see the
/// [module docs](super)). Made by [`calibrate`](Self::calibrate) or [`new`](Self::new) (a file:
/// [`crate::io::calibration::read`]); run with a [`VelocityDetector`](super::VelocityDetector).
#[derive(Clone, Debug, PartialEq)]
pub struct VelocityThresholds {
    pub(super) dt: Real,
    pub(super) discretization: Discretization,
    pub(super) friction: bool,
    pub(super) joints: Vec<JointThresholds>,
}

impl VelocityThresholds {
    /// Thresholds from their parts: the sample time `T` (s) and discretization of the observer
    /// they were calibrated for, whether that observer subtracted a friction model, and the joints.
    ///
    /// # Errors
    /// A sample time that is not positive, or no joints.
    pub fn new(
        dt: Real,
        discretization: Discretization,
        friction: bool,
        joints: Vec<JointThresholds>,
    ) -> Result<Self, InvalidThresholds> {
        positive("dt", dt)?;
        if joints.is_empty() {
            return Err(InvalidThresholds::new("joints", "must not be empty"));
        }
        Ok(VelocityThresholds { dt, discretization, friction, joints })
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.joints.len()
    }

    /// Sample time `T` (s) of the observer the thresholds were calibrated for.
    pub fn dt(&self) -> Real {
        self.dt
    }

    /// Whether the observer of the calibration subtracted a friction model (detection must do the
    /// same).
    pub fn friction(&self) -> bool {
        self.friction
    }

    /// The observer's discretization (defines the convolution of eqs. (31)–(32)).
    pub fn discretization(&self) -> Discretization {
        self.discretization
    }

    /// The thresholds of joint `i`.
    pub fn joint(&self, i: usize) -> Option<&JointThresholds> {
        self.joints.get(i)
    }

    /// All joints.
    pub fn joints(&self) -> &[JointThresholds] {
        &self.joints
    }

    /// `(LT, UT)` of eqs. (31)–(32) for joint `joint` at velocity `qd`, given `ĥ` and the filtered
    /// friction error `K_I (e^{−K_I t} * τ̂_fme(q̇))` (the state a [`VelocityDetector`](super::VelocityDetector) keeps).
    /// A missing joint gets `(−∞, +∞)`.
    pub fn bounds(&self, joint: usize, qd: Real, h: Real, fme_filtered: Real) -> (Real, Real) {
        match self.joints.get(joint) {
            Some(j) => {
                let (l, u) = j.band(qd);
                let base = j.gamma * h + fme_filtered;
                (l + base, u + base)
            }
            None => (Real::NEG_INFINITY, Real::INFINITY),
        }
    }
}
