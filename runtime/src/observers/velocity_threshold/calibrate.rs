//! Calibration of seed 004's thresholds on a collision-free log: the least squares (41) for `γ` and
//! `τ̂_fme(q̇)`, then the bounds `L`, `U` of eq. (28).

use nalgebra::{DMatrix, DVector};

use super::thresholds::{MAX_BIN_INDEX, MAX_BINS};
use super::{
    CalibrationProblem, JointThresholds, Lowpass, VelocityBin, VelocityThresholdError, VelocityThresholds, compensate,
    positive,
};
use crate::dynamics::{check_finite, check_len};
use crate::observers::ObserverError;
use crate::observers::momentum::{Discretization, MomentumConfig};
use crate::spatial::Real;

/// Filtered regressors below this magnitude are dropped (they are ≤ 1 by construction).
const NEGLIGIBLE: Real = 1e-13;

/// Options of [`VelocityThresholds::calibrate`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CalibrationOptions {
    /// Bin width `w` (rad/s or m/s); the KUKA study used 0.06 rad/s (§V-B).
    pub resolution: Real,
    /// A bin with fewer samples gets no parameters of its own (see the [module docs](super)).
    pub min_samples: usize,
    /// Fit `γ` of eq. (21) (otherwise `γ = 0`).
    pub fit_gamma: bool,
    /// Fit a slope per bin (piecewise-affine `τ̂_fme`); `false` is the paper's quantized,
    /// piecewise-constant function.
    pub slopes: bool,
    /// Each well-sampled bin's `L`, `U` become the extremes over the well-sampled bins within
    /// `spread` bins of it. The residual is filtered, so its error at a given time depends on the
    /// velocities of the last few `1/K_I` seconds, not only on the current one; on another
    /// trajectory (other accelerations) the same error shows up a bin or two further. 0 is the
    /// paper's rule.
    pub spread: usize,
    /// Added to every `U` and subtracted from every `L` (N·m or N); 0 is the paper's rule.
    pub margin: Real,
    /// Also added to every `U` and subtracted from every `L`, as a fraction of the joint's
    /// envelope half-width `(max U − min L)/2` (a safety factor that scales with each joint's
    /// residual level); 0 is the paper's rule.
    pub relative_margin: Real,
}

impl Default for CalibrationOptions {
    fn default() -> Self {
        CalibrationOptions {
            resolution: 0.06,
            min_samples: 20,
            fit_gamma: true,
            slopes: true,
            spread: 0,
            margin: 0.0,
            relative_margin: 0.0,
        }
    }
}

/// A collision-free log for [`VelocityThresholds::calibrate`]: per sample `q̇`, the residual `r̂`
/// and `ĥ` ([`ModelTorque`](super::ModelTorque)), from consecutive observer steps starting at the observer's first
/// step (the filters of (41) start there too). Several runs may be appended, each opened with
/// [`new_run`](Self::new_run) after the observer was reset.
#[derive(Clone, Debug, PartialEq)]
pub struct CalibrationData {
    gains: Vec<Real>,
    dt: Real,
    discretization: Discretization,
    friction: bool,
    qd: Vec<Real>,
    r: Vec<Real>,
    h: Vec<Real>,
    run_starts: Vec<usize>,
}

impl CalibrationData {
    /// An empty log for an observer configured by `cfg` (its gains, sample time and
    /// discretization define the filter of eq. (41)).
    ///
    /// # Errors
    /// A gain or the sample time not positive.
    pub fn new(cfg: &MomentumConfig) -> Result<Self, ObserverError> {
        for (i, &k) in cfg.gains.iter().enumerate() {
            positive("gains (must be > 0)", k, i)?;
        }
        positive("dt (must be > 0)", cfg.dt, 0)?;
        Ok(CalibrationData {
            gains: cfg.gains.clone(),
            dt: cfg.dt,
            discretization: cfg.discretization,
            friction: cfg.friction.iter().any(|f| f.viscous != 0.0 || f.coulomb != 0.0),
            qd: Vec::new(),
            r: Vec::new(),
            h: Vec::new(),
            run_starts: vec![0],
        })
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.gains.len()
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.qd.len() / self.dof().max(1)
    }

    /// Whether there are no samples.
    pub fn is_empty(&self) -> bool {
        self.qd.is_empty()
    }

    /// The next sample starts a new run (the observer and [`ModelTorque`](super::ModelTorque) were reset).
    pub fn new_run(&mut self) {
        let k = self.len();
        if self.run_starts.last() != Some(&k) {
            self.run_starts.push(k);
        }
    }

    /// Appends a sample: velocities `qd`, residual `r` and `ĥ` `h`, each of length `n`.
    ///
    /// # Errors
    /// A length mismatch or a non-finite value; nothing is appended then.
    pub fn push(&mut self, qd: &[Real], r: &[Real], h: &[Real]) -> Result<(), ObserverError> {
        let n = self.dof();
        check_len("qd", qd.len(), n)?;
        check_len("r", r.len(), n)?;
        check_len("h", h.len(), n)?;
        check_finite("qd", qd)?;
        check_finite("r", r)?;
        check_finite("h", h)?;
        self.qd.extend_from_slice(qd);
        self.r.extend_from_slice(r);
        self.h.extend_from_slice(h);
        Ok(())
    }

    fn runs(&self) -> impl Iterator<Item = (usize, usize)> + '_ {
        let len = self.len();
        self.run_starts.iter().enumerate().map(move |(j, &s)| (s, self.run_starts.get(j + 1).copied().unwrap_or(len)))
    }
}

impl VelocityThresholds {
    /// Fits `γ`, `τ̂_fme(q̇)` (eq. (41)) and `L(q̇)`, `U(q̇)` (eq. (28)) from a collision-free log
    /// (see the [module docs](super)).
    ///
    /// # Errors
    /// An option out of range; an empty log; a joint without any bin of `min_samples` samples; a
    /// singular least-squares system; values so large that the fit or the bounds overflow.
    pub fn calibrate(log: &CalibrationData, options: &CalibrationOptions) -> Result<Self, VelocityThresholdError> {
        let opt = |option, problem: &str| VelocityThresholdError::InvalidOption { option, problem: problem.into() };
        if !(options.resolution.is_finite() && options.resolution > 0.0) {
            return Err(opt("resolution", "must be a positive number of rad/s"));
        }
        if options.min_samples == 0 {
            return Err(opt("min_samples", "must be at least 1"));
        }
        if !(options.margin.is_finite() && options.margin >= 0.0) {
            return Err(opt("margin", "must be a finite number ≥ 0"));
        }
        if !(options.relative_margin.is_finite() && options.relative_margin >= 0.0) {
            return Err(opt("relative_margin", "must be a finite number ≥ 0"));
        }
        if log.dof() == 0 || log.is_empty() {
            return Err(VelocityThresholdError::Calibration { joint: 0, problem: CalibrationProblem::EmptyLog });
        }
        let joints =
            (0..log.dof()).map(|i| calibrate_joint(Column { log, i }, options)).collect::<Result<Vec<_>, _>>()?;
        Ok(VelocityThresholds { dt: log.dt, discretization: log.discretization, friction: log.friction, joints })
    }
}

/// The regression design of one joint: bins, the pieces they use and the parameter layout.
struct Design {
    width: Real,
    first_bin: i64,
    nbins: usize,
    /// Well-sampled bins (one affine piece each).
    pieces: Vec<usize>,
    /// Piece used by each bin.
    piece_of_bin: Vec<usize>,
    /// Parameters per piece (1 or 2).
    stride: usize,
    /// Column offset of the pieces (1 when `γ` is fitted).
    offset: usize,
}

impl Design {
    /// Uniform bins of width `options.resolution` over the joint's velocities, and the affine
    /// piece each bin uses (its own when well sampled, else the nearest well-sampled bin's). Also
    /// returns the samples per bin. `offset` is left at 0.
    fn new(col: Column<'_>, options: &CalibrationOptions) -> Result<(Self, Vec<usize>), CalibrationProblem> {
        let len = col.log.len();
        let w = options.resolution;
        let (lo, hi) =
            (0..len).map(|k| col.qd(k)).fold((Real::INFINITY, Real::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
        let first = (lo / w).floor();
        let last = (hi / w).floor();
        let nbins_f = last - first + 1.0;
        if !(nbins_f.is_finite() && nbins_f <= MAX_BINS as Real && first.abs() < MAX_BIN_INDEX) {
            return Err(CalibrationProblem::TooManyBins { lo, hi, width: w, max_bins: MAX_BINS });
        }
        let nbins = nbins_f as usize;
        let mut design = Design {
            width: w,
            first_bin: first as i64,
            nbins,
            pieces: Vec::new(),
            piece_of_bin: vec![0; nbins],
            stride: if options.slopes { 2 } else { 1 },
            offset: 0,
        };
        let mut counts = vec![0usize; nbins];
        for k in 0..len {
            counts[design.bin(col.qd(k))] += 1;
        }
        design.pieces = (0..nbins).filter(|&b| counts[b] >= options.min_samples).collect();
        if design.pieces.is_empty() {
            return Err(CalibrationProblem::SparseBins { width: w, min_samples: options.min_samples, samples: len });
        }
        for b in 0..nbins {
            // Nearest well-sampled bin (ties: the lower one).
            let mut best = 0;
            for (j, &p) in design.pieces.iter().enumerate() {
                if p.abs_diff(b) < design.pieces[best].abs_diff(b) {
                    best = j;
                }
            }
            design.piece_of_bin[b] = best;
        }
        Ok((design, counts))
    }

    fn bin(&self, qd: Real) -> usize {
        let x = (qd / self.width).floor() - self.first_bin as Real;
        if x >= 0.0 { (x as usize).min(self.nbins - 1) } else { 0 }
    }

    fn center(&self, b: usize) -> Real {
        ((self.first_bin + b as i64) as Real + 0.5) * self.width
    }

    fn params(&self) -> usize {
        self.offset + self.stride * self.pieces.len()
    }

    /// Adds `s ×` the basis functions at velocity `qd` to `z`.
    fn add_basis(&self, z: &mut [Real], qd: Real, s: Real) {
        let j = self.piece_of_bin[self.bin(qd)];
        let col = self.offset + self.stride * j;
        z[col] += s;
        if self.stride == 2 {
            // Normalized to [−1, 1] on the piece's own bin.
            z[col + 1] += s * (qd - self.center(self.pieces[j])) / (0.5 * self.width);
        }
    }
}

/// One joint's samples in a calibration log.
#[derive(Clone, Copy)]
struct Column<'a> {
    log: &'a CalibrationData,
    i: usize,
}

impl Column<'_> {
    fn at(&self, v: &[Real], k: usize) -> Real {
        v[k * self.log.dof() + self.i]
    }

    fn qd(&self, k: usize) -> Real {
        self.at(&self.log.qd, k)
    }

    fn r(&self, k: usize) -> Real {
        self.at(&self.log.r, k)
    }

    fn h(&self, k: usize) -> Real {
        self.at(&self.log.h, k)
    }
}

/// The thresholds of joint `col.i`: the fit (41), then the bounds (28).
fn calibrate_joint(col: Column<'_>, options: &CalibrationOptions) -> Result<JointThresholds, VelocityThresholdError> {
    let fail = |problem| VelocityThresholdError::Calibration { joint: col.i, problem };
    let log = col.log;
    let len = log.len();
    let (mut design, counts) = Design::new(col, options).map_err(fail)?;
    // ĥ's scale (its regressor is normalized to unit RMS).
    let h_rms = ((0..len).map(|k| col.h(k).powi(2)).sum::<Real>() / len as Real).sqrt();
    let fit_gamma = options.fit_gamma && h_rms > 1e-12;
    design.offset = usize::from(fit_gamma);
    let lp = Lowpass::new(log.gains[col.i], log.dt, log.discretization);
    let theta = least_squares(col, &design, &lp, fit_gamma.then_some(h_rms)).map_err(fail)?;
    let gamma = if fit_gamma { theta[0] / h_rms } else { 0.0 };
    let w = design.width;
    let mut bins: Vec<VelocityBin> = (0..design.nbins)
        .map(|b| {
            let j = design.piece_of_bin[b];
            let col = design.offset + design.stride * j;
            let slope = if design.stride == 2 { theta[col + 1] / (0.5 * w) } else { 0.0 };
            let fme = theta[col] + slope * (design.center(b) - design.center(design.pieces[j]));
            VelocityBin { fme, slope, lower: 0.0, upper: 0.0, samples: counts[b] }
        })
        .collect();
    let fitted = JointThresholds::from_fit(log.gains[col.i], gamma, w, design.first_bin, bins.clone());
    set_bounds(col, &design, &lp, &fitted, options, &mut bins);
    // The checks of a table read from a file: finite values (huge residuals or velocities may
    // overflow the fit or the bounds), lower ≤ upper.
    JointThresholds::new(log.gains[col.i], gamma, w, design.first_bin, bins)
        .map_err(|e| fail(CalibrationProblem::Overflow { reason: e.to_string() }))
}

/// The parameters of (41), `[γ h_rms, piece parameters…]`, by the normal equations with a tiny
/// ridge and Cholesky; `h_rms` is `None` when `γ` is not fitted.
fn least_squares(
    col: Column<'_>,
    design: &Design,
    lp: &Lowpass,
    h_rms: Option<Real>,
) -> Result<DVector<Real>, CalibrationProblem> {
    let p = design.params();
    // Normal equations of (41): rows [ĥ/h_rms, K/(s+K) φ_1(q̇), …].
    let mut ata = DMatrix::<Real>::zeros(p, p);
    let mut atb = DVector::<Real>::zeros(p);
    let mut z = vec![0.0; p];
    let mut nz: Vec<usize> = Vec::with_capacity(p);
    for (s, e) in col.log.runs() {
        z.fill(0.0);
        for k in s..e {
            if k > s {
                // z_k = decay z_{k−1} + gain u_k, u the (trapezoidal or previous) basis input.
                z.iter_mut().for_each(|v| *v *= lp.decay);
                if lp.exact {
                    design.add_basis(&mut z, col.qd(k - 1), 0.5 * lp.gain);
                    design.add_basis(&mut z, col.qd(k), 0.5 * lp.gain);
                } else {
                    design.add_basis(&mut z, col.qd(k - 1), lp.gain);
                }
                z.iter_mut().for_each(|v| {
                    if v.abs() < NEGLIGIBLE {
                        *v = 0.0;
                    }
                });
            }
            if let Some(h_rms) = h_rms {
                z[0] = col.h(k) / h_rms;
            }
            let y = col.r(k);
            nz.clear();
            nz.extend((0..p).filter(|&c| z[c] != 0.0));
            for (a, &ca) in nz.iter().enumerate() {
                let va = z[ca];
                atb[ca] += va * y;
                for &cb in &nz[a..] {
                    ata[(ca, cb)] += va * z[cb];
                }
            }
        }
    }
    let mut scale: Real = 0.0;
    for c in 0..p {
        scale = scale.max(ata[(c, c)]);
    }
    let ridge = 1e-10 * scale.max(Real::MIN_POSITIVE);
    for c in 0..p {
        ata[(c, c)] += ridge;
        for d in c + 1..p {
            ata[(d, c)] = ata[(c, d)];
        }
    }
    let theta = match ata.cholesky() {
        Some(ch) => ch.solve(&atb),
        None => {
            return Err(CalibrationProblem::Singular);
        }
    };
    if theta.iter().any(|v| !v.is_finite()) {
        return Err(CalibrationProblem::NonFinite);
    }
    Ok(theta)
}

/// `L`, `U` (28) of every bin: the extremes of the compensated residual (26) under the `fitted`
/// thresholds, computed as the detector does, then spread and widened as `options` say.
fn set_bounds(
    col: Column<'_>,
    design: &Design,
    lp: &Lowpass,
    fitted: &JointThresholds,
    options: &CalibrationOptions,
    bins: &mut [VelocityBin],
) {
    let nbins = design.nbins;
    let mut lower = vec![Real::INFINITY; nbins];
    let mut upper = vec![Real::NEG_INFINITY; nbins];
    for (s, e) in col.log.runs() {
        let (mut f, mut x_prev) = (0.0, 0.0);
        for k in s..e {
            let v = col.qd(k);
            let x = fitted.fme(v);
            f = if k > s { lp.step(f, lp.model_input(x_prev, x)) } else { 0.0 };
            x_prev = x;
            let c = compensate(col.r(k), fitted.gamma(), col.h(k), f);
            let b = design.bin(v);
            lower[b] = lower[b].min(c);
            upper[b] = upper[b].max(c);
        }
    }
    let well = |b: usize| bins[b].samples >= options.min_samples;
    let env_lo = (0..nbins).filter(|&b| well(b)).map(|b| lower[b]).fold(Real::INFINITY, Real::min);
    let env_hi = (0..nbins).filter(|&b| well(b)).map(|b| upper[b]).fold(Real::NEG_INFINITY, Real::max);
    let widen = options.margin + options.relative_margin * 0.5 * (env_hi - env_lo);
    let bounds: Vec<(Real, Real)> = (0..nbins)
        .map(|b| {
            if well(b) {
                let near = b.saturating_sub(options.spread)..=b.saturating_add(options.spread).min(nbins - 1);
                near.filter(|&c| well(c)).fold((lower[b], upper[b]), |(l, u), c| (l.min(lower[c]), u.max(upper[c])))
            } else {
                (env_lo.min(lower[b]), env_hi.max(upper[b]))
            }
        })
        .collect();
    for (bin, (l, u)) in bins.iter_mut().zip(bounds) {
        bin.lower = l - widen;
        bin.upper = u + widen;
    }
}
