//! The dynamics of a system given by its Lagrangian (a model file of
//! [`resgen_runtime::parse::lagrangian`]): the energies' expressions are lowered onto the graph,
//! then the same steps as for a rigid robot follow (Siciliano et al. 2009, ch. 7):
//!
//! * `p = ∂T/∂q̇`, `Sᵀq̇ = ∂T/∂q`, `g = ∂U/∂q` by reverse-mode differentiation (`energy.rs`);
//! * `M = ∂p/∂q̇ = ∂²T/∂q̇²`, checked to be independent of `q̇` and to give back `T = ½ q̇ᵀ M q̇`
//!   (Lagrange's equations in the form `M q̈ + S q̇ + g` need `T` quadratic in the velocities);
//! * `τ = M q̈ + Ṁ q̇ − Sᵀ q̇ + g` (`lagrange.rs`) and the Christoffel matrix
//!   `S = ½ (Ṁ + ∂p/∂q − (∂p/∂q)ᵀ)` (eq. 7.45, `christoffel.rs`), so `Ṁ = S + Sᵀ` exactly.
//!
//! The graph has sums, products, negations and the sine and cosine of variables, so an expression
//! is lowered when: a quotient's divisor, a non-integer power's operands, and the arguments of
//! `sqrt`, `tan`, `exp` are constants (numbers and parameters; they are folded); integer powers of
//! any expression become products; `sin` and `cos` take a constant plus an integer combination
//! of the coordinates, `sin(k₁q₁ + … + c)`, expanded by the angle-addition formulas into the atoms
//! `sin qᵢ`, `cos qᵢ` (the graph folds `cos a cos b − sin a sin b` back to `cos(a + b)`). Anything
//! else is a [`LagrangianDeriveError::Unsupported`] naming the key and the column.

use resgen_runtime::parse::lagrangian::{BinOp, Expr, ExprKind, Func, LagrangianModel};
use resgen_runtime::spatial::Real;

use super::{christoffel, energy, lagrange};
use crate::ir::{ExprId, Graph, VarId};
use crate::passes::diff::Derivative;

/// Largest integer power of a non-constant expression that is expanded into products.
pub const MAX_POWER: i64 = 16;
/// Largest integer multiple of a coordinate inside `sin` and `cos`.
pub const MAX_MULTIPLE: i64 = 16;

/// Why a model's dynamics could not be derived.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum LagrangianDeriveError {
    /// An expression uses a form the derivation does not support (see the [module docs](self)).
    #[error("{file}: {key}, column {column}: {message}\n  {text}\n  {caret}^", caret = " ".repeat(column.saturating_sub(1)))]
    Unsupported {
        /// The model file.
        file: String,
        /// `energy.kinetic` or `energy.potential`.
        key: String,
        /// The expression's text.
        text: String,
        /// 1-based column of the unsupported part.
        column: usize,
        /// What is unsupported and how to write it instead.
        message: String,
    },
    /// The kinetic energy is not a quadratic form of the velocities, `T = ½ q̇ᵀ M(q) q̇`.
    #[error("{file}: energy.kinetic: T must be quadratic in the velocities (T = ½ q̇ᵀ M(q) q̇): {message}\n  {text}")]
    NotQuadratic {
        /// The model file.
        file: String,
        /// The expression's text.
        text: String,
        /// Which check failed.
        message: String,
    },
}

/// The derived dynamics of a Lagrangian model, as outputs of one graph (variables: `q`, `q̇`, `q̈`,
/// in the model's coordinate order).
#[derive(Clone, Debug)]
pub struct LagrangianDerivation {
    /// The expression graph.
    pub graph: Graph,
    /// Number of coordinates.
    pub n: usize,
    /// Coordinate variables.
    pub q: Vec<VarId>,
    /// Velocity variables.
    pub qd: Vec<VarId>,
    /// Acceleration variables.
    pub qdd: Vec<VarId>,
    /// `M(q) = ∂²T/∂q̇²`, row-major `n × n`.
    pub mass_matrix: Vec<ExprId>,
    /// `S(q, q̇)` (Christoffel form), row-major `n × n`.
    pub coriolis_matrix: Vec<ExprId>,
    /// `S q̇`.
    pub coriolis_vector: Vec<ExprId>,
    /// `g = ∂U/∂q`.
    pub gravity: Vec<ExprId>,
    /// `p = ∂T/∂q̇ = M q̇`.
    pub momentum: Vec<ExprId>,
    /// `β = g − Sᵀ q̇ = ∂(U − T)/∂q`.
    pub beta: Vec<ExprId>,
    /// `τ = M q̈ + S q̇ + g`.
    pub inverse_dynamics: Vec<ExprId>,
    /// `T`.
    pub kinetic_energy: ExprId,
    /// `U`.
    pub potential_energy: ExprId,
}

/// Every quantity at one state (units of the model's coordinates and energies).
#[derive(Clone, Debug, PartialEq)]
#[allow(non_snake_case)]
pub struct LagrangianValues {
    /// `M`, rows.
    pub M: Vec<Vec<Real>>,
    /// `S`, rows.
    pub C: Vec<Vec<Real>>,
    /// `S q̇`.
    pub c: Vec<Real>,
    /// `g`.
    pub g: Vec<Real>,
    /// `τ = M q̈ + S q̇ + g`.
    pub tau: Vec<Real>,
    /// `T`.
    pub kinetic_energy: Real,
    /// `U`.
    pub potential_energy: Real,
}

impl LagrangianDerivation {
    /// Evaluates every quantity at `(q, q̇, q̈)` (each of length `n`; checked by the caller) from
    /// the graph.
    pub fn evaluate(&self, q: &[Real], qd: &[Real], qdd: &[Real]) -> LagrangianValues {
        let n = self.n;
        let mut inputs = vec![Real::NAN; self.graph.var_count()];
        for (vars, vals) in [(&self.q, q), (&self.qd, qd), (&self.qdd, qdd)] {
            for (v, x) in vars.iter().zip(vals) {
                inputs[v.0 as usize] = *x;
            }
        }
        let outputs: Vec<ExprId> = [
            &self.mass_matrix[..],
            &self.coriolis_matrix,
            &self.coriolis_vector,
            &self.gravity,
            &self.inverse_dynamics,
            &[self.kinetic_energy, self.potential_energy],
        ]
        .concat();
        let vals = self.graph.eval(&outputs, &inputs);
        let rows = |v: &[Real]| v.chunks(n).map(<[Real]>::to_vec).collect::<Vec<_>>();
        let nn = n * n;
        LagrangianValues {
            M: rows(&vals[..nn]),
            C: rows(&vals[nn..2 * nn]),
            c: vals[2 * nn..2 * nn + n].to_vec(),
            g: vals[2 * nn + n..2 * nn + 2 * n].to_vec(),
            tau: vals[2 * nn + 2 * n..2 * nn + 3 * n].to_vec(),
            kinetic_energy: vals[2 * nn + 3 * n],
            potential_energy: vals[2 * nn + 3 * n + 1],
        }
    }
}

/// A lowering failure: column and message.
type Fail = (usize, String);

struct Lowering<'a> {
    params: Vec<Real>,
    q: &'a [VarId],
    q_e: &'a [ExprId],
    qd_e: &'a [ExprId],
}

/// `Σ kᵢ qᵢ + c` (coefficients per coordinate).
struct Linear {
    coeffs: Vec<Real>,
    constant: Real,
}

impl Lowering<'_> {
    fn constant(&self, g: &mut Graph, x: Real, column: usize) -> Result<ExprId, Fail> {
        g.constant_checked(x)
            .ok_or((column, format!("this part evaluates to {x}, not a finite number: check the parameters")))
    }

    fn lower(&self, g: &mut Graph, e: &Expr) -> Result<ExprId, Fail> {
        match &e.kind {
            ExprKind::Number(x) => self.constant(g, *x, e.column),
            ExprKind::Parameter(i) => self.constant(g, self.params[*i], e.column),
            ExprKind::Coordinate(i) => Ok(self.q_e[*i]),
            ExprKind::Velocity(i) => Ok(self.qd_e[*i]),
            ExprKind::Neg(a) => {
                let a = self.lower(g, a)?;
                Ok(g.neg(a))
            }
            ExprKind::Binary(op, a, b) => {
                let (la, lb) = (self.lower(g, a)?, self.lower(g, b)?);
                match op {
                    BinOp::Add => Ok(g.add(la, lb)),
                    BinOp::Sub => Ok(g.sub(la, lb)),
                    BinOp::Mul => Ok(g.mul(la, lb)),
                    BinOp::Div => match g.as_const(lb) {
                        Some(d) if d != 0.0 => {
                            let r = self.constant(g, 1.0 / d, b.column)?;
                            Ok(g.mul(la, r))
                        }
                        Some(_) => Err((e.column, "division by zero".into())),
                        None => Err((
                            e.column,
                            "division by an expression of the coordinates or velocities is not supported: divide by numbers and parameters only".into(),
                        )),
                    },
                    BinOp::Pow => self.power(g, la, lb, e.column, b.column),
                }
            }
            ExprKind::Call(f @ (Func::Sin | Func::Cos), a) => {
                let Some(lin) = self.linear(a) else {
                    return Err((
                        a.start(),
                        format!(
                            "{}(…) takes a constant plus an integer combination of the coordinates here (e.g. {}(q1 + 2*q2 - 0.5)): no velocities, products or functions of coordinates",
                            f.name(),
                            f.name()
                        ),
                    ));
                };
                let (s, c) = self.trig(g, &lin, a.start())?;
                Ok(if *f == Func::Sin { s } else { c })
            }
            ExprKind::Call(f, a) => {
                let la = self.lower(g, a)?;
                match g.as_const(la) {
                    Some(x) => self.constant(g, f.apply(x), e.column),
                    None => Err((
                        e.column,
                        format!(
                            "{}(…) of an expression of the coordinates or velocities is not supported: its argument must be numbers and parameters",
                            f.name()
                        ),
                    )),
                }
            }
        }
    }

    fn power(
        &self,
        g: &mut Graph,
        base: ExprId,
        exp: ExprId,
        column: usize,
        exp_column: usize,
    ) -> Result<ExprId, Fail> {
        let Some(k) = g.as_const(exp) else {
            return Err((
                exp_column,
                "the exponent must be numbers and parameters, not an expression of the coordinates or velocities"
                    .into(),
            ));
        };
        if let Some(b) = g.as_const(base) {
            return self.constant(g, b.powf(k), column);
        }
        if k.fract() != 0.0 || !(0.0..=MAX_POWER as Real).contains(&k) {
            return Err((
                exp_column,
                format!(
                    "a power of an expression of the coordinates or velocities needs an integer exponent from 0 to {MAX_POWER}, not {k}"
                ),
            ));
        }
        // Binary exponentiation.
        let (mut result, mut square, mut k) = (g.one(), base, k as u32);
        while k > 0 {
            if k & 1 == 1 {
                result = g.mul(result, square);
            }
            k >>= 1;
            if k > 0 {
                square = g.mul(square, square);
            }
        }
        Ok(result)
    }

    /// `e` as `Σ kᵢ qᵢ + c`, or `None` when it is not of that form.
    fn linear(&self, e: &Expr) -> Option<Linear> {
        let n = self.q.len();
        let constant = |c: Real| Some(Linear { coeffs: vec![0.0; n], constant: c });
        let is_const = |l: &Linear| l.coeffs.iter().all(|&k| k == 0.0);
        match &e.kind {
            ExprKind::Number(x) => constant(*x),
            ExprKind::Parameter(i) => constant(self.params[*i]),
            ExprKind::Coordinate(i) => {
                let mut coeffs = vec![0.0; n];
                coeffs[*i] = 1.0;
                Some(Linear { coeffs, constant: 0.0 })
            }
            ExprKind::Velocity(_) => None,
            ExprKind::Neg(a) => {
                let l = self.linear(a)?;
                Some(Linear { coeffs: l.coeffs.iter().map(|k| -k).collect(), constant: -l.constant })
            }
            ExprKind::Binary(op, a, b) => {
                let (la, lb) = (self.linear(a)?, self.linear(b)?);
                let combine = |s: Real| Linear {
                    coeffs: la.coeffs.iter().zip(&lb.coeffs).map(|(x, y)| x + s * y).collect(),
                    constant: la.constant + s * lb.constant,
                };
                let scale = |l: &Linear, s: Real| Linear {
                    coeffs: l.coeffs.iter().map(|k| k * s).collect(),
                    constant: l.constant * s,
                };
                match op {
                    BinOp::Add => Some(combine(1.0)),
                    BinOp::Sub => Some(combine(-1.0)),
                    BinOp::Mul if is_const(&la) => Some(scale(&lb, la.constant)),
                    BinOp::Mul if is_const(&lb) => Some(scale(&la, lb.constant)),
                    BinOp::Div if is_const(&lb) => Some(scale(&la, 1.0 / lb.constant)),
                    BinOp::Pow if is_const(&la) && is_const(&lb) => constant(la.constant.powf(lb.constant)),
                    _ => None,
                }
            }
            ExprKind::Call(f, a) => {
                let l = self.linear(a)?;
                if is_const(&l) { constant(f.apply(l.constant)) } else { None }
            }
        }
    }

    /// `(sin, cos)` of `Σ kᵢ qᵢ + c` by the angle-addition formulas.
    fn trig(&self, g: &mut Graph, lin: &Linear, column: usize) -> Result<(ExprId, ExprId), Fail> {
        let mut s = self.constant(g, lin.constant.sin(), column)?;
        let mut c = self.constant(g, lin.constant.cos(), column)?;
        for (i, &k) in lin.coeffs.iter().enumerate() {
            if k == 0.0 {
                continue;
            }
            if k.fract() != 0.0 || k.abs() > MAX_MULTIPLE as Real {
                return Err((
                    column,
                    format!(
                        "the coordinate multiples inside sin and cos must be integers from -{MAX_MULTIPLE} to {MAX_MULTIPLE}, not {k}"
                    ),
                ));
            }
            let (si, ci) = (g.sin(self.q[i]), g.cos(self.q[i]));
            let (mut sk, mut ck) = (si, ci);
            for _ in 1..k.abs() as i64 {
                let (a, b) = (g.mul(sk, ci), g.mul(ck, si));
                let (d, e) = (g.mul(ck, ci), g.mul(sk, si));
                sk = g.add(a, b);
                ck = g.sub(d, e);
            }
            if k < 0.0 {
                sk = g.neg(sk);
            }
            // sin(x + y) = sin x cos y + cos x sin y, cos(x + y) = cos x cos y − sin x sin y.
            let (a, b) = (g.mul(s, ck), g.mul(c, sk));
            let (d, e) = (g.mul(c, ck), g.mul(s, sk));
            s = g.add(a, b);
            c = g.sub(d, e);
        }
        Ok((s, c))
    }
}

/// Number of seeded states at which the quadratic form of `T` is checked.
const QUADRATIC_CHECKS: usize = 8;

/// Derives the dynamics of `model` (see the [module docs](self)).
///
/// # Errors
/// [`LagrangianDeriveError::Unsupported`] for an expression the graph cannot hold (naming the key
/// and column), [`LagrangianDeriveError::NotQuadratic`] when `∂²T/∂q̇²` depends on `q̇` or
/// `T ≠ ½ q̇ᵀ M q̇` (terms of degree 0 or 1 in the velocities) at seeded states.
pub fn derive_lagrangian(model: &LagrangianModel) -> Result<LagrangianDerivation, LagrangianDeriveError> {
    let n = model.dof();
    let mut g = Graph::new();
    let q: Vec<VarId> = (0..n).map(|i| g.new_var(format!("q{i}")).0).collect();
    let qd: Vec<VarId> = (0..n).map(|i| g.new_var(format!("qd{i}")).0).collect();
    let qdd: Vec<VarId> = (0..n).map(|i| g.new_var(format!("qdd{i}")).0).collect();
    let q_e: Vec<ExprId> = q.iter().map(|&v| g.var_node(v)).collect();
    let qd_e: Vec<ExprId> = qd.iter().map(|&v| g.var_node(v)).collect();
    let qdd_e: Vec<ExprId> = qdd.iter().map(|&v| g.var_node(v)).collect();
    let lowering = Lowering { params: model.parameter_values(), q: &q, q_e: &q_e, qd_e: &qd_e };
    let unsupported = |key: &str, text: &str, (column, message): Fail| LagrangianDeriveError::Unsupported {
        file: model.file.clone(),
        key: key.into(),
        text: text.into(),
        column,
        message,
    };
    let t =
        lowering.lower(&mut g, &model.kinetic).map_err(|f| unsupported("energy.kinetic", &model.kinetic_text, f))?;
    let u = lowering
        .lower(&mut g, &model.potential)
        .map_err(|f| unsupported("energy.potential", &model.potential_text, f))?;

    let grad = energy::gradients(&mut g, t, u, &q, &qd);
    let mut mass_matrix = vec![g.zero(); n * n];
    for (j, &v) in qd.iter().enumerate() {
        let mut d = Derivative::new(v);
        for i in 0..n {
            mass_matrix[i * n + j] = d.of(&mut g, grad.momentum[i]);
        }
    }
    check_quadratic(&mut g, model, t, &mass_matrix, &q, &qd)?;

    let along_qd: Vec<(VarId, ExprId)> = q.iter().copied().zip(qd_e.iter().copied()).collect();
    let mut tangent = Derivative::directional(&along_qd);
    let id = lagrange::inverse_dynamics(&mut g, &mut tangent, &grad, &qd, &qdd_e);
    let coriolis_matrix = christoffel::coriolis_matrix(&mut g, &mut tangent, &mass_matrix, &grad.momentum, &q);
    g.release_memo();
    Ok(LagrangianDerivation {
        graph: g,
        n,
        q,
        qd,
        qdd,
        mass_matrix,
        coriolis_matrix,
        coriolis_vector: id.coriolis_vector,
        gravity: grad.gravity,
        momentum: grad.momentum,
        beta: grad.beta,
        inverse_dynamics: id.inverse_dynamics,
        kinetic_energy: t,
        potential_energy: u,
    })
}

/// `M` must not depend on `q̇` (structurally, or numerically at seeded states when the structure
/// cannot tell), and `T − ½ q̇ᵀ M q̇` must vanish at seeded states (relative 1e-9).
fn check_quadratic(
    g: &mut Graph,
    model: &LagrangianModel,
    t: ExprId,
    mass_matrix: &[ExprId],
    q: &[VarId],
    qd: &[VarId],
) -> Result<(), LagrangianDeriveError> {
    let n = q.len();
    let fail = |message: String| LagrangianDeriveError::NotQuadratic {
        file: model.file.clone(),
        text: model.kinetic_text.clone(),
        message,
    };
    // Test states from the additive recurrence `{k φ}` (φ the golden ratio's conjugate), a
    // low-discrepancy sequence spread over [−2, 2) in every coordinate and velocity.
    let mut x: Real = 0.0;
    let mut next = || {
        x = (x + 0.618_033_988_749_895).fract();
        4.0 * x - 2.0
    };
    let states: Vec<Vec<Real>> = (0..QUADRATIC_CHECKS)
        .map(|_| {
            let mut inputs = vec![0.0; g.var_count()];
            for v in q.iter().chain(qd) {
                inputs[v.0 as usize] = next();
            }
            inputs
        })
        .collect();
    let mut dependent = Vec::new();
    for (k, &v) in qd.iter().enumerate() {
        let mut d = Derivative::new(v);
        for (ij, &m) in mass_matrix.iter().enumerate() {
            if g.may_depend_on(m, v) {
                let dm = d.of(g, m);
                if !g.is_zero(dm) {
                    dependent.push((ij, k, dm, m));
                }
            }
        }
    }
    let name = |k: usize| model.coordinates[k].as_str();
    for s in &states {
        for &(ij, k, dm, m) in &dependent {
            let vals = g.eval(&[dm, m], s);
            if vals[0].abs() > 1e-9 * vals[1].abs().max(1.0) {
                return Err(fail(format!(
                    "M[{}][{}] = ∂²T/∂{}_dot∂{}_dot depends on {}_dot",
                    ij / n + 1,
                    ij % n + 1,
                    name(ij / n),
                    name(ij % n),
                    name(k)
                )));
            }
        }
        let mut outputs = vec![t];
        outputs.extend_from_slice(mass_matrix);
        let vals = g.eval(&outputs, s);
        let qdv: Vec<Real> = qd.iter().map(|v| s[v.0 as usize]).collect();
        let mut quad = 0.0;
        let mut scale: Real = vals[0].abs();
        for i in 0..n {
            for j in 0..n {
                let term = 0.5 * qdv[i] * vals[1 + i * n + j] * qdv[j];
                quad += term;
                scale = scale.max(term.abs());
            }
        }
        if (vals[0] - quad).abs() > 1e-9 * scale.max(1e-300) && (vals[0] - quad).abs() > 1e-12 {
            return Err(fail(format!(
                "T − ½ q̇ᵀ M q̇ = {:e} at a test state: T has terms of degree 0 or 1 in the velocities (move velocity-free terms to energy.potential with the opposite sign, or drop them)",
                vals[0] - quad
            )));
        }
    }
    Ok(())
}
