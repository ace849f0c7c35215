//! Straight-line Rust for a set of outputs of the graph: variable unpacking, trigonometric atoms,
//! temporaries in schedule order, and the output expressions.

use std::collections::{BTreeSet, HashSet};

use proc_macro2::{Ident, Literal, Span, TokenStream};
use quote::{ToTokens, quote};

use crate::ir::{ExprId, Graph, Node, VarId};
use crate::passes::count::{OpCount, count};
use crate::passes::schedule::{Binding, Schedule, derived_vars, schedule};

/// Identifier of a variable inside generated functions (`q0`, `qd3`, `px`, …: the graph's names,
/// which the derivation chose to be valid identifiers).
fn var_ident(g: &Graph, v: VarId) -> Ident {
    Ident::new(g.var_name(v), Span::call_site())
}

fn trig_ident(g: &Graph, v: VarId, sin: bool) -> Ident {
    let name = format!("{}_{}", if sin { "s" } else { "c" }, g.var_name(v));
    Ident::new(&name, Span::call_site())
}

/// An unsuffixed integer literal.
pub fn usize_lit(v: usize) -> TokenStream {
    let lit = Literal::usize_unsuffixed(v);
    quote!(#lit)
}

/// A float literal that round-trips exactly (Rust's shortest representation); negative values
/// are a negation of the literal (callers parenthesize operands).
pub fn float_lit(v: f64) -> TokenStream {
    if v.is_infinite() {
        return if v > 0.0 { quote!(f64::INFINITY) } else { quote!(f64::NEG_INFINITY) };
    }
    let lit = Literal::f64_unsuffixed(v.abs());
    if v < 0.0 { quote!(-#lit) } else { quote!(#lit) }
}

/// The body of one generated function, all in memory (see [`Program`] for the streamed form).
pub struct Body {
    /// `let` statements: unpacking, trigonometric atoms, temporaries.
    pub statements: TokenStream,
    /// One expression per output.
    pub outputs: Vec<TokenStream>,
    /// Operation counts.
    pub ops: OpCount,
}

/// No temporary: the node is printed in place.
const NO_TEMP: u32 = u32::MAX;

/// The straight-line program computing a set of outputs: its schedule, the names of its
/// temporaries, and its operation counts. The statements are produced one at a time as syntax
/// trees ([`Program::statements`]), built directly rather than parsed from tokens, so that a
/// caller can format and drop them as it goes: memory then stays proportional to one statement,
/// not to the whole function.
pub struct Program<'g> {
    g: &'g Graph,
    s: Schedule,
    /// Per argument array: its name and its variables.
    inputs: Vec<(Ident, Vec<VarId>)>,
    /// Per node (up to the largest output): the number `k` of its temporary `t<k>`, or [`NO_TEMP`].
    temps: Vec<u32>,
    /// Variables, sines and cosines that some kept node uses.
    live_atoms: HashSet<Node>,
    /// Derived angles (`a + b`) the program needs, operands before sums.
    derived: Vec<VarId>,
    /// Operation counts.
    pub ops: OpCount,
}

/// A path expression naming `id`.
fn path(id: Ident) -> syn::Expr {
    syn::Expr::Path(syn::ExprPath { attrs: Vec::new(), qself: None, path: syn::Path::from(id) })
}

fn paren(e: syn::Expr) -> syn::Expr {
    syn::Expr::Paren(syn::ExprParen { attrs: Vec::new(), paren_token: Default::default(), expr: Box::new(e) })
}

fn binary(left: syn::Expr, op: syn::BinOp, right: syn::Expr) -> syn::Expr {
    syn::Expr::Binary(syn::ExprBinary { attrs: Vec::new(), left: Box::new(left), op, right: Box::new(right) })
}

fn negation(e: syn::Expr) -> syn::Expr {
    syn::Expr::Unary(syn::ExprUnary { attrs: Vec::new(), op: syn::UnOp::Neg(Default::default()), expr: Box::new(e) })
}

/// The expression of [`float_lit`], as a tree.
fn float_expr(v: f64) -> syn::Expr {
    if v.is_infinite() {
        return if v > 0.0 { syn::parse_quote!(f64::INFINITY) } else { syn::parse_quote!(f64::NEG_INFINITY) };
    }
    let lit = syn::Expr::Lit(syn::ExprLit { attrs: Vec::new(), lit: syn::Lit::new(Literal::f64_unsuffixed(v.abs())) });
    if v < 0.0 { negation(lit) } else { lit }
}

/// `let <id>: f64 = <value>;`
fn let_f64(id: Ident, value: syn::Expr) -> syn::Stmt {
    let pat =
        syn::Pat::Ident(syn::PatIdent { attrs: Vec::new(), by_ref: None, mutability: None, ident: id, subpat: None });
    let ty: syn::Type = syn::parse_quote!(f64);
    syn::Stmt::Local(syn::Local {
        attrs: Vec::new(),
        let_token: Default::default(),
        pat: syn::Pat::Type(syn::PatType {
            attrs: Vec::new(),
            pat: Box::new(pat),
            colon_token: Default::default(),
            ty: Box::new(ty),
        }),
        init: Some(syn::LocalInit { eq_token: Default::default(), expr: Box::new(value), diverge: None }),
        semi_token: Default::default(),
    })
}

impl<'g> Program<'g> {
    /// Schedules `outputs` of `g`. `inputs` lists, per argument array, the array's name and its
    /// variables in order: unused ones are unpacked as `_`.
    pub fn new(g: &'g Graph, outputs: &[ExprId], inputs: &[(Ident, Vec<VarId>)]) -> Self {
        let s = schedule(g, outputs);
        let ops = count(g, &s);
        let live_atoms: HashSet<Node> = s
            .binding
            .iter()
            .zip(g.nodes())
            .filter(|(b, n)| **b != Binding::Dead && matches!(n, Node::Var(_) | Node::Sin(_) | Node::Cos(_)))
            .map(|(_, n)| *n)
            .collect();
        let derived = derived_vars(g, &s);
        // Temporaries are numbered in schedule order; trigonometric atoms keep their own names.
        let mut temps = vec![NO_TEMP; s.binding.len()];
        let mut next = 0u32;
        for &e in &s.temps {
            if !matches!(g.node(e), Node::Sin(_) | Node::Cos(_)) {
                temps[e.index()] = next;
                next += 1;
            }
        }
        Program { g, s, inputs: inputs.to_vec(), temps, live_atoms, derived, ops }
    }

    fn live(&self, v: &Node) -> bool {
        self.live_atoms.contains(v)
    }

    fn temp(&self, e: ExprId) -> Option<Ident> {
        match self.temps.get(e.index()) {
            Some(&k) if k != NO_TEMP => Some(Ident::new(&format!("t{k}"), Span::call_site())),
            _ => None,
        }
    }

    fn is_temp(&self, e: ExprId) -> bool {
        self.temps.get(e.index()).is_some_and(|&k| k != NO_TEMP)
    }

    /// Expression for node `e`: a name if bound, else the expression printed in place.
    fn expr(&self, e: ExprId) -> syn::Expr {
        match self.temp(e) {
            Some(t) => path(t),
            None => self.inline(e),
        }
    }

    /// An operand: parenthesized when it is a compound inline expression.
    fn operand(&self, e: ExprId) -> syn::Expr {
        let inner = self.expr(e);
        let atomic = self.is_temp(e)
            || matches!(self.g.node(e), Node::Var(_) | Node::Sin(_) | Node::Cos(_))
            || matches!(self.g.node(e), Node::Const(b) if f64::from_bits(b) >= 0.0);
        if atomic { inner } else { paren(inner) }
    }

    fn inline(&self, e: ExprId) -> syn::Expr {
        let g = self.g;
        let sub = || syn::BinOp::Sub(Default::default());
        match g.node(e) {
            Node::Const(b) => float_expr(f64::from_bits(b)),
            Node::Var(v) => path(var_ident(g, v)),
            Node::Sin(v) => path(trig_ident(g, v, true)),
            Node::Cos(v) => path(trig_ident(g, v, false)),
            Node::Add(a, b) => match (g.node(a), g.node(b)) {
                (_, Node::Neg(y)) if !self.is_temp(b) => binary(self.operand(a), sub(), self.operand(y)),
                (Node::Neg(x), _) if !self.is_temp(a) => binary(self.operand(b), sub(), self.operand(x)),
                _ => binary(self.operand(a), syn::BinOp::Add(Default::default()), self.operand(b)),
            },
            Node::Mul(a, b) => binary(self.operand(a), syn::BinOp::Mul(Default::default()), self.operand(b)),
            Node::Neg(a) => negation(self.operand(a)),
        }
    }

    /// One expression per output (names of temporaries, or expressions printed in place).
    pub fn outputs(&self) -> Vec<TokenStream> {
        self.s.outputs.iter().map(|&o| self.expr(o).into_token_stream()).collect()
    }

    /// The `let` statements in order, one call of `emit` each: unpacking of the argument arrays,
    /// derived angles, trigonometric atoms (one `sin_cos` per variable), temporaries.
    ///
    /// # Errors
    /// The first error `emit` returns (the remaining statements are not produced).
    pub fn statements<E>(&self, mut emit: impl FnMut(syn::Stmt) -> Result<(), E>) -> Result<(), E> {
        let g = self.g;
        let operand_of_derived: HashSet<VarId> =
            self.derived.iter().filter_map(|&v| g.var_sum(v)).flat_map(|(a, b)| [a, b]).collect();
        for (array, vars) in &self.inputs {
            let used: Vec<bool> = vars
                .iter()
                .map(|&v| {
                    self.live(&Node::Var(v))
                        || self.live(&Node::Sin(v))
                        || self.live(&Node::Cos(v))
                        || operand_of_derived.contains(&v)
                })
                .collect();
            if !used.iter().any(|&u| u) {
                emit(syn::parse_quote!(let _ = #array;))?;
                continue;
            }
            let names = vars.iter().zip(&used).map(|(&v, &u)| {
                if u {
                    let id = var_ident(g, v);
                    quote!(#id)
                } else {
                    quote!(_)
                }
            });
            emit(syn::parse_quote!(let [#(#names),*] = *#array;))?;
        }
        for &v in &self.derived {
            if let Some((a, b)) = g.var_sum(v) {
                let (id, ia, ib) = (var_ident(g, v), var_ident(g, a), var_ident(g, b));
                emit(let_f64(id, binary(path(ia), syn::BinOp::Add(Default::default()), path(ib))))?;
            }
        }
        let mut trig_done = BTreeSet::new();
        for &e in &self.s.temps {
            match (g.node(e), self.temp(e)) {
                (Node::Sin(v) | Node::Cos(v), _) => {
                    if trig_done.insert(v) {
                        let x = var_ident(g, v);
                        let atom = |sin: bool, node: Node| {
                            if self.live(&node) {
                                let id = trig_ident(g, v, sin);
                                quote!(#id)
                            } else {
                                quote!(_)
                            }
                        };
                        let (si, ci) = (atom(true, Node::Sin(v)), atom(false, Node::Cos(v)));
                        emit(syn::parse_quote!(let (#si, #ci) = ComplexField::sin_cos(#x);))?;
                    }
                }
                (_, Some(t)) => emit(let_f64(t, self.inline(e)))?,
                // Every other scheduled node has a temporary.
                (_, None) => {}
            }
        }
        Ok(())
    }
}

/// Emits the straight-line program computing `outputs` in one piece (see [`Program`]). `inputs`
/// lists, per argument array, the array's name and its variables in order: unused ones are
/// unpacked as `_`.
pub fn body(g: &Graph, outputs: &[ExprId], inputs: &[(Ident, Vec<VarId>)]) -> Body {
    let p = Program::new(g, outputs, inputs);
    let mut statements = TokenStream::new();
    let _ = p.statements(|st| {
        statements.extend(st.into_token_stream());
        Ok::<(), std::convert::Infallible>(())
    });
    Body { statements, outputs: p.outputs(), ops: p.ops }
}
