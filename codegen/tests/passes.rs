//! Property tests of the expression graph and the passes over it, on random expression trees.
//!
//! A [`Tree`] is an s-expression over three variables `q0, q1, q2` with `+`, `*`, negation, `sin`
//! and `cos` of a variable and constants (0, 1, −1 and others, so that every folding rule fires).
//! It is built into a [`Graph`] only through the smart constructors, and the properties are:
//!
//! 1. simplification and hash-consing preserve values: the graph evaluates to what a direct
//!    `f64` evaluation of the tree gives, to 1e-12 relative to the tree's *absolute* evaluation
//!    (every constant, variable and operation replaced by its absolute value, which bounds the
//!    rounding error of any reassociation, so cancellation does not make the check flaky); the
//!    same tree, or its mirror image (operands of `+` and `*` swapped), gets the same id;
//! 2. every node's children come before it, no node is stored twice, constants are canonical, and
//!    the documented normal forms hold (no `−(−x)`, no negation inside a product, …);
//! 3. the forward [`Derivative`] and the reverse [`gradient`] agree with central differences
//!    (1e-6) and with each other (1e-10, relative to the absolute evaluation of the derivative);
//! 4. the scheduled program printed by [`body`] parses as Rust (`syn::parse2`), an interpreter of
//!    the parsed syntax gives exactly the graph's values (so precedence and parenthesization are
//!    right), and [`count`]'s totals match the reachable `+`, `*`, non-absorbed negation and
//!    trigonometric nodes, and the operators actually printed (negations are never bound to
//!    temporaries, so [`negations_bound_to_temporaries`] must find none);
//! 5. [`screaming_idents`] turns arbitrary strings into unique identifiers that parse as
//!    `syn::Ident`.

use std::collections::{BTreeSet, HashMap, HashSet};

use proc_macro2::{Ident, Span};
use proptest::prelude::*;
use quote::quote;
use resgen_codegen::emit::ident::screaming_idents;
use resgen_codegen::emit::rust::body;
use resgen_codegen::ir::{ExprId, Graph, Node, VarId};
use resgen_codegen::passes::count::{OpCount, count};
use resgen_codegen::passes::diff::{Derivative, gradient};
use resgen_codegen::passes::schedule::{Binding, schedule};

/// Number of variables of the random expressions.
const VARS: usize = 3;

/// A random expression, evaluated directly or built into a [`Graph`].
#[derive(Clone, Debug)]
enum Tree {
    Const(f64),
    Var(usize),
    Sin(usize),
    Cos(usize),
    Add(Box<Tree>, Box<Tree>),
    Mul(Box<Tree>, Box<Tree>),
    Neg(Box<Tree>),
}

use Tree::{Add, Const, Cos, Mul, Neg, Sin, Var};

fn add(a: Tree, b: Tree) -> Tree {
    Add(Box::new(a), Box::new(b))
}

fn mul(a: Tree, b: Tree) -> Tree {
    Mul(Box::new(a), Box::new(b))
}

impl Tree {
    /// Direct evaluation.
    fn eval(&self, x: &[f64]) -> f64 {
        match self {
            Const(c) => *c,
            Var(v) => x[*v],
            Sin(v) => x[*v].sin(),
            Cos(v) => x[*v].cos(),
            Add(a, b) => a.eval(x) + b.eval(x),
            Mul(a, b) => a.eval(x) * b.eval(x),
            Neg(a) => -a.eval(x),
        }
    }

    /// Evaluation with every leaf and operation replaced by its absolute value: the scale of the
    /// rounding error of any evaluation order.
    fn abs_eval(&self, x: &[f64]) -> f64 {
        match self {
            Const(c) => c.abs(),
            Var(v) => x[*v].abs(),
            Sin(v) => x[*v].sin().abs(),
            Cos(v) => x[*v].cos().abs(),
            Add(a, b) => a.abs_eval(x) + b.abs_eval(x),
            Mul(a, b) => a.abs_eval(x) * b.abs_eval(x),
            Neg(a) => a.abs_eval(x),
        }
    }

    /// Builds the tree through the graph's smart constructors.
    fn build(&self, g: &mut Graph, vars: &[VarId]) -> ExprId {
        match self {
            Const(c) => g.constant(*c),
            Var(v) => g.var_node(vars[*v]),
            Sin(v) => g.sin(vars[*v]),
            Cos(v) => g.cos(vars[*v]),
            Add(a, b) => {
                let (a, b) = (a.build(g, vars), b.build(g, vars));
                g.add(a, b)
            }
            Mul(a, b) => {
                let (a, b) = (a.build(g, vars), b.build(g, vars));
                g.mul(a, b)
            }
            Neg(a) => {
                let a = a.build(g, vars);
                g.neg(a)
            }
        }
    }

    /// The same expression with the operands of every `+` and `*` swapped.
    fn mirror(&self) -> Tree {
        match self {
            Add(a, b) => add(b.mirror(), a.mirror()),
            Mul(a, b) => mul(b.mirror(), a.mirror()),
            Neg(a) => Neg(Box::new(a.mirror())),
            t => t.clone(),
        }
    }
}

fn constant() -> impl Strategy<Value = f64> {
    prop_oneof![Just(0.0), Just(1.0), Just(-1.0), Just(2.0), Just(-0.5), -3.0..3.0f64]
}

fn leaf() -> impl Strategy<Value = Tree> {
    let var = 0..VARS;
    prop_oneof![
        3 => constant().prop_map(Const),
        3 => var.clone().prop_map(Var),
        2 => var.clone().prop_map(Sin),
        2 => var.clone().prop_map(Cos),
        // k·sin²v + k·cos²v, the trigonometric folding rule (in either order of the terms).
        1 => (constant(), var, any::<bool>()).prop_map(|(k, v, swap)| {
            let s = mul(Const(k), mul(Sin(v), Sin(v)));
            let c = mul(Const(k), mul(Cos(v), Cos(v)));
            if swap { add(c, s) } else { add(s, c) }
        }),
    ]
}

/// Random trees of depth ≤ 6; repeated subtrees (`a + a`, `a·(−a)`, `a + (−a)`) make the
/// sharing and cancellation rules fire.
fn tree() -> impl Strategy<Value = Tree> {
    leaf().prop_recursive(6, 64, 2, |inner| {
        prop_oneof![
            4 => (inner.clone(), inner.clone()).prop_map(|(a, b)| add(a, b)),
            4 => (inner.clone(), inner.clone()).prop_map(|(a, b)| mul(a, b)),
            2 => inner.clone().prop_map(|a| Neg(Box::new(a))),
            1 => inner.clone().prop_map(|a| add(a.clone(), a)),
            1 => inner.clone().prop_map(|a| add(a.clone(), Neg(Box::new(a)))),
            1 => inner.prop_map(|a| mul(a.clone(), Neg(Box::new(a)))),
        ]
    })
}

fn point() -> impl Strategy<Value = Vec<f64>> {
    proptest::collection::vec(-2.0..2.0f64, VARS)
}

/// A graph with the variables `q0, q1, q2`.
fn graph() -> (Graph, Vec<VarId>) {
    let mut g = Graph::new();
    let vars = (0..VARS).map(|i| g.new_var(format!("q{i}")).0).collect();
    (g, vars)
}

/// Evaluation of graph node `e` with absolute values (see [`Tree::abs_eval`]).
fn graph_abs_eval(g: &Graph, e: ExprId, x: &[f64]) -> f64 {
    // Derived angles (angle-sum folding) take their values from their operands.
    let x = g.var_values(x);
    let mut val = vec![0.0; e.index() + 1];
    for i in 0..=e.index() {
        val[i] = match g.nodes()[i] {
            Node::Const(b) => f64::from_bits(b).abs(),
            Node::Var(v) => x[v.0 as usize].abs(),
            Node::Sin(v) => x[v.0 as usize].sin().abs(),
            Node::Cos(v) => x[v.0 as usize].cos().abs(),
            Node::Add(a, b) => val[a.index()] + val[b.index()],
            Node::Mul(a, b) => val[a.index()] * val[b.index()],
            Node::Neg(a) => val[a.index()],
        };
    }
    val[e.index()]
}

/// Structural invariants of the whole graph (property 2).
fn check_invariants(g: &Graph) -> Result<(), TestCaseError> {
    let nodes = g.nodes();
    let distinct: HashSet<&Node> = nodes.iter().collect();
    prop_assert_eq!(distinct.len(), nodes.len(), "a node is stored twice");
    let is_const = |e: ExprId| matches!(nodes[e.index()], Node::Const(_));
    let is_neg = |e: ExprId| matches!(nodes[e.index()], Node::Neg(_));
    for (i, n) in nodes.iter().enumerate() {
        for c in n.children() {
            prop_assert!(c.index() < i, "node {} = {:?} has child {:?} after it", i, n, c);
        }
        match *n {
            Node::Const(b) => {
                let v = f64::from_bits(b);
                prop_assert!(v.is_finite(), "constant {} is not finite", v);
                prop_assert!(b != (-0.0f64).to_bits(), "−0 is stored");
            }
            Node::Var(v) | Node::Sin(v) | Node::Cos(v) => prop_assert!((v.0 as usize) < g.var_count()),
            Node::Add(a, b) => {
                prop_assert!(a < b, "node {}: + operands not ordered (or x + x kept)", i);
                prop_assert!(!(is_neg(a) && is_neg(b)), "node {}: (−x) + (−y) kept", i);
                prop_assert!(!g.is_zero(a) && !g.is_zero(b), "node {}: 0 + x kept", i);
                prop_assert!(!(is_const(a) && is_const(b)), "node {}: constant sum not folded", i);
                prop_assert!(nodes[a.index()] != Node::Neg(b) && nodes[b.index()] != Node::Neg(a), "x + (−x) kept");
            }
            Node::Mul(a, b) => {
                prop_assert!(!is_const(b), "node {}: constant factor not first", i);
                match g.as_const(a) {
                    Some(k) => prop_assert!(k > 0.0 && k != 1.0, "node {}: factor {} not folded", i, k),
                    None => prop_assert!(a <= b, "node {}: * operands not ordered", i),
                }
                prop_assert!(!is_neg(a) && !is_neg(b), "node {}: negation inside a product", i);
                if is_const(a) {
                    let nested = matches!(nodes[b.index()], Node::Mul(p, _) if is_const(p));
                    prop_assert!(!nested, "node {}: nested constant factors not merged", i);
                }
            }
            Node::Neg(a) => prop_assert!(!is_neg(a) && !is_const(a), "node {}: −(−x) or −constant kept", i),
        }
    }
    Ok(())
}

/// `|a − b| ≤ tol · scale`, with a readable failure.
fn close(what: &str, a: f64, b: f64, tol: f64, scale: f64) -> Result<(), TestCaseError> {
    let ok = (a - b).abs() <= tol * scale || (a == b);
    prop_assert!(ok, "{}: {} vs {} (difference {:e}, allowed {:e})", what, a, b, (a - b).abs(), tol * scale);
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// A tiny interpreter of the emitted straight-line programs (property 4).

/// Evaluates a function produced by [`emitted_fn`] at `q`.
fn interpret(f: &syn::ItemFn, q: &[f64]) -> Vec<f64> {
    let mut env: HashMap<String, f64> = HashMap::new();
    let stmts = &f.block.stmts;
    for s in &stmts[..stmts.len() - 1] {
        let syn::Stmt::Local(local) = s else { panic!("unexpected statement {}", quote!(#s)) };
        let init = &local.init.as_ref().expect("initialized").expr;
        match &local.pat {
            // let _ = q;
            syn::Pat::Wild(_) => {}
            // let [q0, _, q2] = *q;
            syn::Pat::Slice(p) => {
                assert_eq!(quote!(#init).to_string(), "* q", "unpacking");
                assert_eq!(p.elems.len(), q.len());
                for (e, v) in p.elems.iter().zip(q) {
                    if let syn::Pat::Ident(id) = e {
                        env.insert(id.ident.to_string(), *v);
                    }
                }
            }
            // let (s_q0, c_q0) = ComplexField::sin_cos(q0);
            syn::Pat::Tuple(p) => {
                let syn::Expr::Call(call) = &**init else { panic!("sin_cos call expected") };
                let callee = &call.func;
                assert_eq!(quote!(#callee).to_string(), "ComplexField :: sin_cos");
                let x = eval(&env, &call.args[0]);
                for (e, v) in p.elems.iter().zip([x.sin(), x.cos()]) {
                    if let syn::Pat::Ident(id) = e {
                        env.insert(id.ident.to_string(), v);
                    }
                }
            }
            // let t0: f64 = …;
            syn::Pat::Type(p) => {
                let syn::Pat::Ident(id) = &*p.pat else { panic!("temporary name expected") };
                let ty = &p.ty;
                assert_eq!(quote!(#ty).to_string(), "f64");
                let v = eval(&env, init);
                env.insert(id.ident.to_string(), v);
            }
            p => panic!("unexpected pattern {}", quote!(#p)),
        }
    }
    let syn::Stmt::Expr(syn::Expr::Array(outputs), None) = &stmts[stmts.len() - 1] else {
        panic!("the output array expected last")
    };
    outputs.elems.iter().map(|e| eval(&env, e)).collect()
}

fn eval(env: &HashMap<String, f64>, e: &syn::Expr) -> f64 {
    match e {
        syn::Expr::Paren(p) => eval(env, &p.expr),
        syn::Expr::Path(p) => {
            let name = p.path.get_ident().expect("a plain name").to_string();
            *env.get(&name).unwrap_or_else(|| panic!("{name} used before it is defined"))
        }
        syn::Expr::Lit(syn::ExprLit { lit: syn::Lit::Float(f), .. }) => f.base10_parse().expect("float"),
        syn::Expr::Lit(syn::ExprLit { lit: syn::Lit::Int(i), .. }) => i.base10_parse().expect("int"),
        syn::Expr::Unary(syn::ExprUnary { op: syn::UnOp::Neg(_), expr, .. }) => -eval(env, expr),
        syn::Expr::Binary(b) => {
            let (x, y) = (eval(env, &b.left), eval(env, &b.right));
            match b.op {
                syn::BinOp::Add(_) => x + y,
                syn::BinOp::Sub(_) => x - y,
                syn::BinOp::Mul(_) => x * y,
                _ => panic!("unexpected operator in {}", quote!(#b)),
            }
        }
        _ => panic!("unexpected expression {}", quote!(#e)),
    }
}

fn strip_parens(e: &syn::Expr) -> &syn::Expr {
    match e {
        syn::Expr::Paren(p) => strip_parens(&p.expr),
        e => e,
    }
}

/// Operations the emitted function performs, in [`OpCount`]'s categories (a negated literal is a
/// constant, not an operation; each bound result of `sin_cos` is one trigonometric function).
fn printed_ops(f: &syn::ItemFn) -> OpCount {
    fn walk(e: &syn::Expr, c: &mut OpCount) {
        match e {
            syn::Expr::Paren(p) => walk(&p.expr, c),
            syn::Expr::Unary(u) => {
                let neg = matches!(u.op, syn::UnOp::Neg(_));
                if neg && !matches!(strip_parens(&u.expr), syn::Expr::Lit(_)) {
                    c.additions += 1;
                }
                walk(&u.expr, c);
            }
            syn::Expr::Binary(b) => {
                match b.op {
                    syn::BinOp::Mul(_) => c.multiplications += 1,
                    _ => c.additions += 1,
                }
                walk(&b.left, c);
                walk(&b.right, c);
            }
            syn::Expr::Array(a) => a.elems.iter().for_each(|e| walk(e, c)),
            _ => {}
        }
    }
    let mut c = OpCount::default();
    for s in &f.block.stmts {
        match s {
            syn::Stmt::Local(local) => {
                if let syn::Pat::Tuple(p) = &local.pat {
                    c.trig += p.elems.iter().filter(|e| matches!(e, syn::Pat::Ident(_))).count();
                } else if let Some(init) = &local.init {
                    walk(&init.expr, &mut c);
                }
            }
            syn::Stmt::Expr(e, _) => walk(e, &mut c),
            _ => {}
        }
    }
    c
}

/// The body emitted for `outputs`, wrapped in a function returning them as an array, parsed.
fn emitted_fn(g: &Graph, outputs: &[ExprId], vars: &[VarId]) -> Result<(syn::ItemFn, OpCount), String> {
    let q = Ident::new("q", Span::call_site());
    let b = body(g, outputs, &[(q, vars.to_vec())]);
    let (statements, outs) = (b.statements, b.outputs);
    let n = outputs.len();
    let tokens = quote! {
        fn generated(q: &[f64; 3]) -> [f64; #n] {
            #statements
            [#(#outs),*]
        }
    };
    let text = tokens.to_string();
    syn::parse2::<syn::ItemFn>(tokens).map(|f| (f, b.ops)).map_err(|e| format!("{e}: {text}"))
}

/// [`count`]'s definition, computed independently from reachability: every reachable `+` and `*`
/// and trigonometric atom is one operation, a reachable negation is one addition unless every
/// use of it (by a reachable node or as an output) is as an operand of a `+`.
fn reachable_ops(g: &Graph, outputs: &[ExprId]) -> OpCount {
    let mut seen = BTreeSet::new();
    let mut stack: Vec<ExprId> = outputs.to_vec();
    while let Some(e) = stack.pop() {
        if seen.insert(e) {
            stack.extend(g.node(e).children());
        }
    }
    let mut uses: HashMap<ExprId, (u32, u32)> = HashMap::new(); // (all uses, uses by a `+`)
    for &o in outputs {
        uses.entry(o).or_default().0 += 1;
    }
    for &e in &seen {
        let by_add = matches!(g.node(e), Node::Add(..));
        for c in g.node(e).children() {
            let u = uses.entry(c).or_default();
            u.0 += 1;
            u.1 += u32::from(by_add);
        }
    }
    let mut c = OpCount::default();
    for &e in &seen {
        match g.node(e) {
            Node::Add(..) => c.additions += 1,
            Node::Mul(..) => c.multiplications += 1,
            Node::Sin(_) | Node::Cos(_) => c.trig += 1,
            Node::Neg(_) => {
                let (all, by_add) = uses[&e];
                if by_add < all {
                    c.additions += 1;
                }
            }
            Node::Const(_) | Node::Var(_) => {}
        }
    }
    c
}

/// Negations bound to a temporary although every use is an operand of a `+` (the schedule inlines
/// negations, so there are none; were there any, `count` would call them absorbed while the
/// printer emits `let t = -x;`).
fn negations_bound_to_temporaries(g: &Graph, outputs: &[ExprId]) -> usize {
    let s = schedule(g, outputs);
    let mut uses_by_add = vec![0u32; s.binding.len()];
    for (i, n) in g.nodes()[..s.binding.len()].iter().enumerate() {
        if s.binding[i] != Binding::Dead && matches!(n, Node::Add(..)) {
            n.children().for_each(|c| uses_by_add[c.index()] += 1);
        }
    }
    s.temps
        .iter()
        .filter(|&&e| matches!(g.node(e), Node::Neg(_)) && uses_by_add[e.index()] == s.uses[e.index()])
        .count()
}

/// The extra `-x` of negations printed in place at several uses that are not operands of a `+`
/// (several outputs, or operands of `*`): [`count`] counts such a negation once, as the one
/// operation of the graph that it is, while the printed text repeats it at each of those uses.
fn negations_repeated_in_print(g: &Graph, outputs: &[ExprId]) -> usize {
    let s = schedule(g, outputs);
    let top = s.binding.len();
    let mut uses_not_by_add = vec![0usize; top];
    for &o in outputs {
        uses_not_by_add[o.index()] += 1;
    }
    for (i, n) in g.nodes()[..top].iter().enumerate() {
        if s.binding[i] != Binding::Dead && !matches!(n, Node::Add(..)) {
            n.children().for_each(|c| uses_not_by_add[c.index()] += 1);
        }
    }
    (0..top)
        .filter(|&i| s.binding[i] == Binding::Inline && matches!(g.nodes()[i], Node::Neg(_)))
        .map(|i| uses_not_by_add[i].saturating_sub(1))
        .sum()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(400))]

    /// Property 1: the built graph evaluates like the tree; equal trees share one id.
    #[test]
    fn simplification_and_hash_consing_preserve_values(t in tree(), x in point()) {
        let (mut g, vars) = graph();
        let e = t.build(&mut g, &vars);
        let want = t.eval(&x);
        let got = g.eval(&[e], &x)[0];
        close(&format!("{} at {x:?}", g.sexpr(e)), got, want, 1e-12, t.abs_eval(&x))?;
        let len = g.len();
        prop_assert_eq!(t.build(&mut g, &vars), e, "the same tree built twice");
        prop_assert_eq!(g.len(), len, "rebuilding added nodes");
        prop_assert_eq!(t.mirror().build(&mut g, &vars), e, "the mirrored tree is a different node");
        check_invariants(&g)?;
    }

    /// Property 2 on a graph that also holds derivatives and gradients of several trees.
    #[test]
    fn children_come_before_parents(ts in proptest::collection::vec(tree(), 1..4)) {
        let (mut g, vars) = graph();
        for t in &ts {
            let e = t.build(&mut g, &vars);
            for &v in &vars {
                let d = Derivative::new(v).of(&mut g, e);
                let _ = Derivative::new(v).of(&mut g, d);
            }
            let _ = gradient(&mut g, e, &vars);
        }
        check_invariants(&g)?;
    }

    /// Property 3: forward and reverse derivatives against central differences and each other.
    #[test]
    fn derivatives_match_central_differences(t in tree(), x in point(), tangent in point()) {
        let (mut g, vars) = graph();
        let e = t.build(&mut g, &vars);
        let grad = gradient(&mut g, e, &vars);
        let h = 1e-5;
        let f_scale = t.abs_eval(&x);
        for (k, &v) in vars.iter().enumerate() {
            let forward = Derivative::new(v).of(&mut g, e);
            let (mut xp, mut xm) = (x.clone(), x.clone());
            xp[k] += h;
            xm[k] -= h;
            let fd = (t.eval(&xp) - t.eval(&xm)) / (2.0 * h);
            let vals = g.eval(&[forward, grad[k]], &x);
            let d_scale = graph_abs_eval(&g, forward, &x).max(graph_abs_eval(&g, grad[k], &x));
            let what = format!("∂/∂q{k} of {}", g.sexpr(e));
            close(&format!("{what}: forward vs reverse"), vals[0], vals[1], 1e-10, d_scale)?;
            close(&format!("{what}: forward vs central difference"), vals[0], fd, 1e-6, d_scale.max(f_scale).max(1.0))?;
            close(&format!("{what}: reverse vs central difference"), vals[1], fd, 1e-6, d_scale.max(f_scale).max(1.0))?;
        }
        // Directional derivative Σ t_v ∂e/∂v with constant tangents.
        let tangents: Vec<(VarId, ExprId)> = vars.iter().zip(&tangent).map(|(&v, &t)| (v, g.constant(t))).collect();
        let dir = Derivative::directional(&tangents).of(&mut g, e);
        let parts = g.eval(&grad, &x);
        let want: f64 = parts.iter().zip(&tangent).map(|(a, b)| a * b).sum();
        let scale = graph_abs_eval(&g, dir, &x).max(grad.iter().map(|&d| graph_abs_eval(&g, d, &x)).sum::<f64>() * 2.0);
        close("directional derivative", g.eval(&[dir], &x)[0], want, 1e-10, scale)?;
    }

    /// Property 4: the emitted program parses, computes exactly the graph's values, and its
    /// operation counts are right.
    #[test]
    fn emitted_code_parses_computes_the_graph_and_is_counted(
        ts in proptest::collection::vec(tree(), 1..5),
        x in point(),
    ) {
        let (mut g, vars) = graph();
        let mut outputs: Vec<ExprId> = ts.iter().map(|t| t.build(&mut g, &vars)).collect();
        // Derivatives too: they share subexpressions with the outputs, so there are temporaries.
        let d = Derivative::new(vars[0]).of(&mut g, outputs[0]);
        outputs.push(d);
        let (f, ops) = emitted_fn(&g, &outputs, &vars).map_err(TestCaseError::fail)?;
        let got = interpret(&f, &x);
        let want = g.eval(&outputs, &x);
        for (i, (a, b)) in got.iter().zip(&want).enumerate() {
            prop_assert!(a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan()) || (*a == 0.0 && *b == 0.0),
                "output {}: emitted code gives {} but the graph {}", i, a, b);
        }
        let sch = schedule(&g, &outputs);
        prop_assert_eq!(count(&g, &sch), ops);
        prop_assert_eq!(reachable_ops(&g, &outputs), ops, "count differs from the reachable nodes");
        prop_assert_eq!(ops.divisions, 0);
        // The printed operators: one more addition per negation that count calls absorbed but the
        // printer binds to a temporary (`let t = -x;` used by several sums), and per repetition of
        // a negation that the printer writes in place at several uses outside sums (`[-t1, -t1]`).
        let printed = printed_ops(&f);
        let mut expected = ops;
        expected.additions += negations_bound_to_temporaries(&g, &outputs) + negations_repeated_in_print(&g, &outputs);
        prop_assert_eq!(printed, expected, "printed operators differ from count");
    }

    /// Property 5: sanitized identifiers of arbitrary strings parse and are unique.
    #[test]
    fn sanitized_identifiers_parse_and_are_unique(names in proptest::collection::vec(name(), 0..12)) {
        let ids = screaming_idents(names.iter().map(String::as_str));
        prop_assert_eq!(ids.len(), names.len());
        let distinct: BTreeSet<&String> = ids.iter().collect();
        prop_assert_eq!(distinct.len(), ids.len(), "duplicates in {:?} from {:?}", ids, names);
        for id in &ids {
            prop_assert!(syn::parse_str::<syn::Ident>(id).is_ok(), "{:?} is not an identifier (from {:?})", id, names);
            prop_assert!(id.chars().all(|c| c.is_ascii_uppercase() || c.is_ascii_digit() || c == '_'), "{:?}", id);
        }
        prop_assert_eq!(screaming_idents(names.iter().map(String::as_str)), ids.clone(), "not deterministic");
        // A list of distinct names that are already SCREAMING_SNAKE_CASE is kept as it is.
        let unique: Vec<&String> = distinct.into_iter().collect();
        let again = screaming_idents(unique.iter().map(|s| s.as_str()));
        prop_assert_eq!(again.iter().collect::<Vec<_>>(), unique);
    }
}

/// Names: arbitrary Unicode, and hostile ASCII pieces (keywords, `::`, quotes, digits, `_`).
fn name() -> impl Strategy<Value = String> {
    let piece = prop_oneof![
        Just("fn".to_string()),
        Just("self".to_string()),
        Just("Self".to_string()),
        Just("crate".to_string()),
        Just("super".to_string()),
        Just("r#type".to_string()),
        Just("_".to_string()),
        Just("::".to_string()),
        Just(" ".to_string()),
        Just("-".to_string()),
        Just("\"".to_string()),
        Just("*/".to_string()),
        Just("2".to_string()),
        Just("a".to_string()),
        Just("A_2".to_string()),
        Just("é".to_string()),
        Just("関節".to_string()),
    ];
    prop_oneof![any::<String>(), proptest::collection::vec(piece, 0..5).prop_map(|p| p.concat()),]
}

/// The repeated negation the property-4 correction is about, as a plain example: `a − x` and
/// `b − x` share `−x`, which is bound to a temporary.
#[test]
fn shared_negation_example() {
    let (mut g, vars) = graph();
    let (a, b, x) = (g.var_node(vars[0]), g.var_node(vars[1]), g.var_node(vars[2]));
    let nx = g.neg(x);
    let (o1, o2) = (g.add(a, nx), g.add(b, nx));
    let (f, ops) = emitted_fn(&g, &[o1, o2], &vars).expect("parses");
    assert_eq!(ops, OpCount { additions: 2, ..OpCount::default() });
    assert_eq!(printed_ops(&f).additions, 2 + negations_bound_to_temporaries(&g, &[o1, o2]));
    assert_eq!(interpret(&f, &[1.0, 2.0, 0.25]), vec![0.75, 1.75]);
}
