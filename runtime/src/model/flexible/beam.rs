//! The assumed modes of one planar Euler–Bernoulli link: boundary conditions, frequency equation,
//! mode shapes and modal integrals.
//!
//! Source: A. De Luca, B. Siciliano, "Closed-form dynamic model of planar multilink lightweight
//! robots", IEEE Trans. Systems, Man, and Cybernetics 21(4), 1991, Sec. II (the link's bending
//! equation `EI w'''' + ρ ẅ = 0`, separation `w(x, t) = Σ φ_i(x) δ_i(t)`, the modal equation
//! `φ'''' = β⁴ φ` with `ω² = β⁴ EI / ρ`, and the clamped-mass boundary conditions).
//!
//! With `ξ = x / ℓ` and `λ = β ℓ`, a mode is
//! `φ(x) = a sin λξ + b cos λξ + c e^{−λξ} + d e^{−λ(1−ξ)}`, the same space as
//! `sin, cos, sinh, cosh` ([`Mode::sinh_cosh_coefficients`] gives that form) but with every basis
//! function bounded by 1 on the link, so the 4×4 boundary matrix stays well scaled at high `λ`.
//! The boundary conditions, from the variation of
//! `½∫ρẇ² + ½m_p ẇ(ℓ)² + ½J_p ẇ'(ℓ)² + ½J_h ẇ'(0)² − ½∫EI w''²`, are
//!
//! - tip (`x = ℓ`): `EI φ''(ℓ) = J_p ω² φ'(ℓ)` and `EI φ'''(ℓ) = −m_p ω² φ(ℓ)`;
//! - base, [`BaseCondition::Clamped`] (De Luca–Siciliano's clamped-mass modes): `φ(0) = 0`,
//!   `φ'(0) = 0`; the hub inertia does not enter the modes;
//! - base, [`BaseCondition::Pinned`] (unconstrained modes of the link on its hub): `φ(0) = 0`,
//!   `EI φ''(0) = −J_h ω² φ'(0)`; the modes are then orthogonal to the rigid rotation `φ₀ = x`,
//!   so the joint angle is the axis about which the deflection carries no angular momentum.
//!
//! Both problems are self-adjoint: the modes are orthogonal for the mass form
//! `⟨φ_i, φ_j⟩ = ∫ρ φ_i φ_j dx + m_p φ_i(ℓ)φ_j(ℓ) + J_p φ'_i(ℓ)φ'_j(ℓ) + J_h φ'_i(0)φ'_j(0)`
//! and for the stiffness form `∫EI φ''_i φ''_j dx = ω_i² ⟨φ_i, φ_j⟩`. [`Beam::modes`] normalizes
//! them to `⟨φ_i, φ_i⟩ = 1` (the seed's `M_δδ = I`), so the modal stiffness is `ω_i²`.

use nalgebra::{DMatrix, Matrix4, SVD, SymmetricEigen, Vector4};

use crate::spatial::Real;

/// How the link is attached to its hub.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum BaseCondition {
    /// Clamped at the hub (`φ(0) = φ'(0) = 0`): De Luca–Siciliano's clamped-mass modes. The joint
    /// angle is the tangent of the link at its base.
    #[default]
    Clamped,
    /// Pinned on a hub of inertia `J_h` (`φ(0) = 0`, `EI φ''(0) = −J_h ω² φ'(0)`): unconstrained
    /// modes, orthogonal to the rigid rotation. The hub turns by `φ'(0)·δ` relative to the joint
    /// angle's axis.
    Pinned,
}

impl BaseCondition {
    /// Lower-case name (`clamped`, `pinned`).
    pub fn name(self) -> &'static str {
        match self {
            BaseCondition::Clamped => "clamped",
            BaseCondition::Pinned => "pinned",
        }
    }
}

/// A uniform planar Euler–Bernoulli link with a hub at its base and a payload at its tip (SI units).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Beam {
    /// Length `ℓ` (m), > 0.
    pub length: Real,
    /// Flexural rigidity `EI` (N·m²), > 0.
    pub flexural_rigidity: Real,
    /// Mass per unit length `ρ` (kg/m), > 0.
    pub mass_per_length: Real,
    /// Hub inertia `J_h` about the joint axis (kg·m²), ≥ 0.
    pub hub_inertia: Real,
    /// Tip (payload) mass `m_p` (kg), ≥ 0.
    pub tip_mass: Real,
    /// Tip (payload) inertia `J_p` about the normal to the plane through the tip (kg·m²), ≥ 0.
    pub tip_inertia: Real,
    /// Base boundary condition.
    pub base: BaseCondition,
}

/// Why the modes of a [`Beam`] could not be computed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum FlexibleLinkError {
    /// A physical parameter is out of range (non-finite, negative, or zero where it must be
    /// positive).
    #[error("flexible link: {name} = {value} is invalid; it must be {requirement}")]
    InvalidParameter {
        /// The parameter's name.
        name: &'static str,
        /// The value given.
        value: Real,
        /// The admissible range.
        requirement: &'static str,
    },
    /// No mode was asked for.
    #[error("flexible link: 0 modes requested; ask for at least 1 mode")]
    NoModes,
    /// Fewer roots of the frequency equation than requested were found in the scanned range.
    #[error(
        "flexible link: found {found} of {requested} roots of the frequency equation for \
         βℓ ≤ {limit}; ask for fewer modes"
    )]
    RootsNotFound {
        /// Modes requested.
        requested: usize,
        /// Roots found.
        found: usize,
        /// Upper end of the scan in `βℓ`.
        limit: Real,
    },
}

/// One normalized mode of a [`Beam`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mode {
    /// Root `λ = βℓ` of the frequency equation (dimensionless).
    pub lambda: Real,
    /// Natural frequency `ω = λ² √(EI / (ρ ℓ⁴))` (rad/s).
    pub omega: Real,
    /// Coefficients `(a, b, c, d)` of `φ(x) = a sin λξ + b cos λξ + c e^{−λξ} + d e^{−λ(1−ξ)}`,
    /// `ξ = x/ℓ`, after mass normalization (`φ` in kg^{-1/2}, so `δ` is in kg^{1/2}·m and
    /// `φ δ` in metres).
    pub coefficients: Vector4<Real>,
    /// Link length `ℓ` (m), to evaluate the shape in `x`.
    pub length: Real,
}

impl Mode {
    /// `k`-th derivative of the shape with respect to `x`, at `x ∈ [0, ℓ]` (m); exact for every `k`.
    pub fn derivative(&self, k: u32, x: Real) -> Real {
        basis(self.lambda, k, x / self.length).dot(&self.coefficients) / self.length.powi(k as i32)
    }

    /// The shape `φ(x)` at `x ∈ [0, ℓ]` (m).
    pub fn shape(&self, x: Real) -> Real {
        self.derivative(0, x)
    }

    /// The slope `φ'(x)` at `x ∈ [0, ℓ]` (m).
    pub fn slope(&self, x: Real) -> Real {
        self.derivative(1, x)
    }

    /// Coefficients `(A, B, C, D)` of the same shape written
    /// `φ(x) = A sin βx + B cos βx + C sinh βx + D cosh βx`, `β = λ/ℓ`.
    ///
    /// Exact in algebra; in floating point the sinh/cosh form cancels for large `λ` (its terms grow
    /// as `e^λ`), which is why [`Mode::shape`] uses the bounded basis.
    pub fn sinh_cosh_coefficients(&self) -> Vector4<Real> {
        let [a, b, c, d] = [self.coefficients[0], self.coefficients[1], self.coefficients[2], self.coefficients[3]];
        let e = (-self.lambda).exp();
        // e^{−λξ} = cosh λξ − sinh λξ;  e^{−λ(1−ξ)} = e^{−λ}(cosh λξ + sinh λξ).
        Vector4::new(a, b, -c + d * e, c + d * e)
    }
}

/// Derivatives of the bounded basis `(sin λξ, cos λξ, e^{−λξ}, e^{−λ(1−ξ)})` of order `k` in `ξ`.
fn basis(lambda: Real, k: u32, xi: Real) -> Vector4<Real> {
    let lk = lambda.powi(k as i32);
    let phase = xi * lambda + k as Real * std::f64::consts::FRAC_PI_2;
    let sign = if k.is_multiple_of(2) { 1.0 } else { -1.0 };
    Vector4::new(
        lk * phase.sin(),
        lk * phase.cos(),
        sign * lk * (-lambda * xi).exp(),
        lk * (-lambda * (1.0 - xi)).exp(),
    )
}

/// Gauss–Legendre nodes and weights on `[0, 1]` (Golub–Welsch: eigen-decomposition of the Jacobi
/// matrix of the Legendre recurrence).
fn gauss_legendre(n: usize) -> Vec<(Real, Real)> {
    let mut jacobi = DMatrix::<Real>::zeros(n, n);
    for k in 1..n {
        let b = k as Real / ((4 * k * k - 1) as Real).sqrt();
        jacobi[(k, k - 1)] = b;
        jacobi[(k - 1, k)] = b;
    }
    let eig = SymmetricEigen::new(jacobi);
    (0..n).map(|i| (0.5 * (eig.eigenvalues[i] + 1.0), eig.eigenvectors[(0, i)].powi(2))).collect()
}

/// Composite Gauss–Legendre rule on `[0, 1]`: `panels` panels of `order` points.
fn composite_rule(panels: usize, order: usize) -> Vec<(Real, Real)> {
    let base = gauss_legendre(order);
    let h = 1.0 / panels as Real;
    (0..panels).flat_map(|p| base.iter().map(move |&(x, w)| ((p as Real + x) * h, w * h))).collect()
}

/// Lower end of the root scan in `λ` (the pinned link's rigid rotation sits at `λ = 0`).
const SCAN_START: Real = 1e-2;
/// Scan step in `λ`. Consecutive roots interlace with those of the limiting boundary conditions
/// (free, pinned, guided, clamped tip), which keeps them a sizable fraction of `π` apart.
const SCAN_STEP: Real = 1e-2;

impl Beam {
    /// Checks the parameters' ranges.
    pub fn validate(&self) -> Result<(), FlexibleLinkError> {
        let positive = [
            ("length", self.length),
            ("flexural_rigidity", self.flexural_rigidity),
            ("mass_per_length", self.mass_per_length),
        ];
        for (name, value) in positive {
            if !(value.is_finite() && value > 0.0) {
                return Err(FlexibleLinkError::InvalidParameter { name, value, requirement: "finite and > 0" });
            }
        }
        let non_negative =
            [("hub_inertia", self.hub_inertia), ("tip_mass", self.tip_mass), ("tip_inertia", self.tip_inertia)];
        for (name, value) in non_negative {
            if !(value.is_finite() && value >= 0.0) {
                return Err(FlexibleLinkError::InvalidParameter { name, value, requirement: "finite and ≥ 0" });
            }
        }
        Ok(())
    }

    /// Dimensionless tip mass `m_p / (ρℓ)`, tip inertia `J_p / (ρℓ³)` and hub inertia `J_h / (ρℓ³)`.
    fn ratios(&self) -> (Real, Real, Real) {
        let m = self.mass_per_length * self.length;
        let j = m * self.length * self.length;
        (self.tip_mass / m, self.tip_inertia / j, self.hub_inertia / j)
    }

    /// The boundary matrix `H(λ)`: `H(λ) c = 0` for the coefficients `c` of a mode (rows: the four
    /// boundary conditions in `ξ`, each divided by a power of `λ` to keep its entries O(1)).
    pub fn boundary_matrix(&self, lambda: Real) -> Matrix4<Real> {
        let (mu_p, iota_p, iota_h) = self.ratios();
        let l4 = lambda.powi(4);
        let at = |k: u32, xi: Real| basis(lambda, k, xi) / lambda.powi(k as i32);
        // Tip, shear: φ_ξξξ(1) + μ_p λ⁴ φ(1) = 0, divided by λ³.
        let shear = at(3, 1.0) + at(0, 1.0) * (mu_p * lambda);
        // Tip, moment: φ_ξξ(1) − ι_p λ⁴ φ_ξ(1) = 0, divided by λ².
        let moment = at(2, 1.0) - at(1, 1.0) * (iota_p * l4 / lambda);
        let base_value = at(0, 0.0);
        let base_second = match self.base {
            BaseCondition::Clamped => at(1, 0.0),
            // φ_ξξ(0) + ι_h λ⁴ φ_ξ(0) = 0, divided by λ².
            BaseCondition::Pinned => at(2, 0.0) + at(1, 0.0) * (iota_h * l4 / lambda),
        };
        Matrix4::from_rows(&[base_value.transpose(), base_second.transpose(), moment.transpose(), shear.transpose()])
    }

    /// The frequency function `det H(λ)`: its positive roots are the `λ_i = β_i ℓ` of the modes.
    pub fn frequency_function(&self, lambda: Real) -> Real {
        self.boundary_matrix(lambda).determinant()
    }

    /// The first `count` roots `λ_i = β_i ℓ` of the frequency equation, increasing.
    ///
    /// Roots are bracketed by sign changes of [`Beam::frequency_function`] on a grid of step
    /// 0.01 from `λ = 0.01`, then refined by bisection to machine precision. A first root below
    /// 0.01 (a clamped link whose tip mass exceeds ~10⁸ times its own) is not found: the next
    /// root is then reported first.
    pub fn roots(&self, count: usize) -> Result<Vec<Real>, FlexibleLinkError> {
        self.validate()?;
        if count == 0 {
            return Err(FlexibleLinkError::NoModes);
        }
        // The i-th root is below (i + 1)π for every admissible parameter set (interlacing with the
        // limiting boundary conditions); scan a margin beyond it.
        let limit = (count as Real + 2.0) * std::f64::consts::PI;
        let mut roots = Vec::with_capacity(count);
        let mut lo = SCAN_START;
        let mut f_lo = self.frequency_function(lo);
        while roots.len() < count && lo < limit {
            let hi = lo + SCAN_STEP;
            let f_hi = self.frequency_function(hi);
            if f_lo == 0.0 {
                roots.push(lo);
            } else if f_lo * f_hi < 0.0 {
                roots.push(self.bisect(lo, hi, f_lo));
            }
            lo = hi;
            f_lo = f_hi;
        }
        if roots.len() < count {
            return Err(FlexibleLinkError::RootsNotFound { requested: count, found: roots.len(), limit });
        }
        Ok(roots)
    }

    /// Bisection of the frequency function on `[lo, hi]` with `f(lo) = f_lo` of the opposite sign
    /// to `f(hi)`.
    fn bisect(&self, mut lo: Real, mut hi: Real, mut f_lo: Real) -> Real {
        while hi - lo > 4.0 * Real::EPSILON * hi {
            let mid = 0.5 * (lo + hi);
            let f_mid = self.frequency_function(mid);
            if f_mid == 0.0 {
                return mid;
            }
            if (f_mid < 0.0) == (f_lo < 0.0) {
                lo = mid;
                f_lo = f_mid;
            } else {
                hi = mid;
            }
        }
        0.5 * (lo + hi)
    }

    /// The first `count` modes, mass-normalized (`⟨φ_i, φ_i⟩ = 1`) with `φ_i(ℓ) ≥ 0`.
    ///
    /// The coefficients are the right singular vector of `H(λ_i)` of least singular value.
    pub fn modes(&self, count: usize) -> Result<Vec<Mode>, FlexibleLinkError> {
        let rule = composite_rule(64, 16);
        let speed = (self.flexural_rigidity / self.mass_per_length).sqrt() / (self.length * self.length);
        let roots = self.roots(count)?;
        Ok(roots
            .into_iter()
            .map(|lambda| {
                let svd = SVD::new(self.boundary_matrix(lambda), false, true);
                let v_t = svd.v_t.as_ref().map_or_else(Matrix4::identity, |v| *v);
                let k = svd.singular_values.imin();
                let raw = v_t.row(k).transpose();
                let mut mode = Mode { lambda, omega: lambda * lambda * speed, coefficients: raw, length: self.length };
                let norm = self.mass_product(&mode, &mode, &rule).sqrt();
                let sign = if mode.shape(self.length) < 0.0 { -1.0 } else { 1.0 };
                mode.coefficients *= sign / norm;
                mode
            })
            .collect())
    }

    /// The mass form `⟨φ_i, φ_j⟩` (composite Gauss–Legendre for the distributed part).
    fn mass_product(&self, a: &Mode, b: &Mode, rule: &[(Real, Real)]) -> Real {
        let l = self.length;
        let distributed: Real = rule.iter().map(|&(xi, w)| w * a.shape(xi * l) * b.shape(xi * l)).sum();
        self.mass_per_length * l * distributed
            + self.tip_mass * a.shape(l) * b.shape(l)
            + self.tip_inertia * a.slope(l) * b.slope(l)
            + self.hub_inertia * a.slope(0.0) * b.slope(0.0)
    }

    /// The modal integrals of `modes` that the kinetic energy of a link carrying this beam needs.
    pub fn integrals(&self, modes: &[Mode]) -> ModalIntegrals {
        let rule = composite_rule(64, 16);
        let (l, rho) = (self.length, self.mass_per_length);
        let n = modes.len();
        let quad =
            |f: &dyn Fn(Real) -> Real| -> Real { rho * l * rule.iter().map(|&(xi, w)| w * f(xi * l)).sum::<Real>() };
        let first_moment = modes.iter().map(|m| quad(&|x| m.shape(x)) + self.tip_mass * m.shape(l)).collect::<Vec<_>>();
        let angular = modes
            .iter()
            .map(|m| {
                quad(&|x| x * m.shape(x))
                    + self.tip_mass * l * m.shape(l)
                    + self.tip_inertia * m.slope(l)
                    + self.hub_inertia * m.slope(0.0)
            })
            .collect::<Vec<_>>();
        let translational = DMatrix::from_fn(n, n, |i, j| {
            quad(&|x| modes[i].shape(x) * modes[j].shape(x)) + self.tip_mass * modes[i].shape(l) * modes[j].shape(l)
        });
        ModalIntegrals {
            mass: rho * l + self.tip_mass,
            first_moment_rigid: rho * l * l / 2.0 + self.tip_mass * l,
            inertia_rigid: rho * l * l * l / 3.0 + self.tip_mass * l * l + self.tip_inertia + self.hub_inertia,
            first_moment,
            angular,
            translational,
            tip_shape: modes.iter().map(|m| m.shape(l)).collect(),
            tip_slope: modes.iter().map(|m| m.slope(l)).collect(),
            base_slope: modes.iter().map(|m| m.slope(0.0)).collect(),
            stiffness: modes.iter().map(|m| m.omega * m.omega).collect(),
        }
    }
}

/// Modal integrals of a [`Beam`]'s normalized modes (SI units; `n_e` = number of modes).
///
/// With `w(x) = Σ φ_i(x) δ_i` and the link frame turning at `α̇`, a point at `x` moves at
/// `ṗ = ṗ₀ + α̇ R (−w, x) + R (0, ẇ)`; integrating `½ρ|ṗ|²` with the tip mass, tip inertia and hub
/// inertia gives the quantities below (De Luca–Siciliano 1991, Sec. III, the link's kinetic energy).
#[derive(Clone, Debug, PartialEq)]
pub struct ModalIntegrals {
    /// `ρℓ + m_p` (kg).
    pub mass: Real,
    /// `∫ρ x dx + m_p ℓ` (kg·m).
    pub first_moment_rigid: Real,
    /// `∫ρ x² dx + m_p ℓ² + J_p + J_h` (kg·m²): the undeformed link's inertia about the joint.
    pub inertia_rigid: Real,
    /// `∫ρ φ_i dx + m_p φ_i(ℓ)`, length `n_e`.
    pub first_moment: Vec<Real>,
    /// `∫ρ x φ_i dx + m_p ℓ φ_i(ℓ) + J_p φ'_i(ℓ) + J_h φ'_i(0)`, length `n_e` (zero for pinned modes,
    /// which are orthogonal to the rigid rotation).
    pub angular: Vec<Real>,
    /// `∫ρ φ_i φ_j dx + m_p φ_i(ℓ) φ_j(ℓ)`, `n_e × n_e`.
    pub translational: DMatrix<Real>,
    /// `φ_i(ℓ)`, length `n_e`.
    pub tip_shape: Vec<Real>,
    /// `φ'_i(ℓ)`, length `n_e`.
    pub tip_slope: Vec<Real>,
    /// `φ'_i(0)`, length `n_e` (zero for clamped modes).
    pub base_slope: Vec<Real>,
    /// Modal stiffness `ω_i²` (1/s²), length `n_e`.
    pub stiffness: Vec<Real>,
}
