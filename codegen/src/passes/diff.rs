//! Symbolic differentiation.
//!
//! * [`Derivative`] — forward mode: `∂e/∂v` for one variable `v`, memoized over the DAG so shared
//!   subexpressions are differentiated once (the rules of e.g. Griewank & Walther, *Evaluating
//!   Derivatives*, 2nd ed. 2008, §3.1, applied to expressions instead of values).
//! * [`gradient`] — reverse mode: `∂y/∂v` for a scalar `y` and many variables at once, by
//!   propagating adjoints from `y` down the DAG in decreasing id order (Griewank & Walther §3.2).
//!   The adjoint expressions are new nodes in the same graph, so the gradient costs a small
//!   multiple of `y` itself: the route to the fused residual kernel (ARCHITECTURE.md principle 2:
//!   `p = ∂T/∂q̇`, `β = ∂(U − T)/∂q`).
//!
//! Rules: `d(a+b) = da + db`, `d(ab) = a db + b da`, `d(−a) = −da`, `d sin v = cos v dv`,
//! `d cos v = −sin v dv`.

use std::collections::HashMap;

use crate::ir::{ExprId, Graph, Node, VarId};

/// Forward-mode (tangent) derivative, memoized across calls: `Σ_v t_v ∂e/∂v` for a set of
/// variables `v` with tangent expressions `t_v` — a partial derivative when one variable has tangent
/// 1, a time derivative `ė = Σ_k q̇_k ∂e/∂q_k` when the tangents of the `q_k` are the `q̇_k`.
#[derive(Clone, Debug)]
pub struct Derivative {
    tangents: HashMap<VarId, ExprId>,
    vars: Vec<VarId>,
    memo: HashMap<ExprId, ExprId>,
}

impl Derivative {
    /// Partial derivative with respect to `var`.
    pub fn new(var: VarId) -> Self {
        Derivative { tangents: HashMap::new(), vars: vec![var], memo: HashMap::new() }
    }

    /// Directional derivative `Σ_v t_v ∂e/∂v` for `(v, t_v)` pairs.
    pub fn directional(tangents: &[(VarId, ExprId)]) -> Self {
        Derivative {
            tangents: tangents.iter().copied().collect(),
            vars: tangents.iter().map(|t| t.0).collect(),
            memo: HashMap::new(),
        }
    }

    fn depends(&self, g: &Graph, e: ExprId) -> bool {
        self.vars.iter().any(|&v| g.may_depend_on(e, v))
    }

    /// Tangent of variable `v` (1 for a partial derivative); a derived angle `a + b` has the sum
    /// of its operands' tangents.
    fn tangent(&self, g: &mut Graph, v: VarId) -> ExprId {
        if let Some((a, b)) = g.var_sum(v) {
            let (ta, tb) = (self.tangent(g, a), self.tangent(g, b));
            return g.add(ta, tb);
        }
        if !self.vars.contains(&v) {
            return g.zero();
        }
        match self.tangents.get(&v) {
            Some(&t) => t,
            None => g.one(),
        }
    }

    /// `∂e/∂var`.
    pub fn of(&mut self, g: &mut Graph, e: ExprId) -> ExprId {
        if !self.depends(g, e) {
            return g.zero();
        }
        if let Some(&d) = self.memo.get(&e) {
            return d;
        }
        // Iterative post-order over the sub-DAG that depends on `var` (no recursion-depth limit).
        let mut stack = vec![(e, false)];
        while let Some((x, expanded)) = stack.pop() {
            if self.memo.contains_key(&x) {
                continue;
            }
            if !self.depends(g, x) {
                let z = g.zero();
                self.memo.insert(x, z);
                continue;
            }
            let node = g.node(x);
            if !expanded {
                stack.push((x, true));
                for c in node.children() {
                    if !self.memo.contains_key(&c) {
                        stack.push((c, false));
                    }
                }
                continue;
            }
            let d = match node {
                Node::Const(_) => g.zero(),
                Node::Var(v) => self.tangent(g, v),
                Node::Sin(v) => {
                    let t = self.tangent(g, v);
                    let c = g.cos(v);
                    g.mul(c, t)
                }
                Node::Cos(v) => {
                    let t = self.tangent(g, v);
                    let s = g.sin(v);
                    let ms = g.neg(s);
                    g.mul(ms, t)
                }
                Node::Add(a, b) => {
                    let (da, db) = (self.memo[&a], self.memo[&b]);
                    g.add(da, db)
                }
                Node::Mul(a, b) => {
                    let (da, db) = (self.memo[&a], self.memo[&b]);
                    let t1 = g.mul(da, b);
                    let t2 = g.mul(a, db);
                    g.add(t1, t2)
                }
                Node::Neg(a) => {
                    let da = self.memo[&a];
                    g.neg(da)
                }
            };
            self.memo.insert(x, d);
        }
        self.memo[&e]
    }
}

/// Reverse-mode gradient of the scalar `y` with respect to each of `vars`: returns
/// `[∂y/∂v for v in vars]`.
pub fn gradient(g: &mut Graph, y: ExprId, vars: &[VarId]) -> Vec<ExprId> {
    let top = y.index() + 1;
    let mut adj: Vec<Option<ExprId>> = vec![None; top];
    let mut var_adj: HashMap<VarId, ExprId> = HashMap::new();
    adj[y.index()] = Some(g.one());
    let accumulate = |g: &mut Graph, adj: &mut Vec<Option<ExprId>>, x: ExprId, d: ExprId| {
        if g.is_zero(d) {
            return;
        }
        adj[x.index()] = Some(match adj[x.index()] {
            Some(a) => g.add(a, d),
            None => d,
        });
    };
    for i in (0..top).rev() {
        let Some(a) = adj[i] else { continue };
        let node = g.nodes()[i];
        match node {
            Node::Const(_) => {}
            Node::Var(v) => {
                let acc = match var_adj.get(&v) {
                    Some(&p) => g.add(p, a),
                    None => a,
                };
                var_adj.insert(v, acc);
            }
            Node::Sin(v) => {
                let c = g.cos(v);
                let d = g.mul(a, c);
                let acc = match var_adj.get(&v) {
                    Some(&p) => g.add(p, d),
                    None => d,
                };
                var_adj.insert(v, acc);
            }
            Node::Cos(v) => {
                let s = g.sin(v);
                let d = g.mul(a, s);
                let acc = match var_adj.get(&v) {
                    Some(&p) => g.sub(p, d),
                    None => g.neg(d),
                };
                var_adj.insert(v, acc);
            }
            Node::Add(x, z) => {
                accumulate(g, &mut adj, x, a);
                accumulate(g, &mut adj, z, a);
            }
            Node::Mul(x, z) => {
                let dx = g.mul(a, z);
                accumulate(g, &mut adj, x, dx);
                let dz = g.mul(a, x);
                accumulate(g, &mut adj, z, dz);
            }
            Node::Neg(x) => {
                let d = g.neg(a);
                accumulate(g, &mut adj, x, d);
            }
        }
    }
    // Derived angles pass their adjoint to their operands (they were created after them, so in
    // decreasing id order every derived angle is done before its operands).
    let mut derived: Vec<VarId> = var_adj.keys().copied().filter(|&v| g.var_sum(v).is_some()).collect();
    while let Some(v) = derived.iter().copied().max() {
        derived.retain(|&x| x != v);
        let (Some((a, b)), Some(&adj)) = (g.var_sum(v), var_adj.get(&v)) else { continue };
        for c in [a, b] {
            let acc = match var_adj.get(&c) {
                Some(&p) => g.add(p, adj),
                None => adj,
            };
            var_adj.insert(c, acc);
            if g.var_sum(c).is_some() && !derived.contains(&c) {
                derived.push(c);
            }
        }
    }
    vars.iter().map(|v| var_adj.get(v).copied().unwrap_or_else(|| g.zero())).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// f(x, y) = sin(x)·y² + cos(x)·x − 3y
    fn sample(g: &mut Graph) -> (VarId, VarId, ExprId) {
        let (vx, x) = g.new_var("x");
        let (vy, y) = g.new_var("y");
        let s = g.sin(vx);
        let c = g.cos(vx);
        let y2 = g.mul(y, y);
        let t1 = g.mul(s, y2);
        let t2 = g.mul(c, x);
        let three = g.constant(3.0);
        let t3 = g.mul(three, y);
        let a = g.add(t1, t2);
        (vx, vy, g.sub(a, t3))
    }

    #[test]
    fn forward_and_reverse_agree_with_central_differences() {
        let mut g = Graph::new();
        let (vx, vy, f) = sample(&mut g);
        let dfx = Derivative::new(vx).of(&mut g, f);
        let dfy = Derivative::new(vy).of(&mut g, f);
        let grad = gradient(&mut g, f, &[vx, vy]);
        // Directional derivative along (2, −1) equals 2 ∂f/∂x − ∂f/∂y.
        let two = g.constant(2.0);
        let m1 = g.constant(-1.0);
        let dir = Derivative::directional(&[(vx, two), (vy, m1)]).of(&mut g, f);
        let p = [0.7, -1.3];
        let h = 1e-6;
        let fd = |dx: f64, dy: f64| {
            let a = g.eval(&[f], &[p[0] + dx, p[1] + dy])[0];
            let b = g.eval(&[f], &[p[0] - dx, p[1] - dy])[0];
            (a - b) / (2.0 * h)
        };
        let (fx, fy) = (fd(h, 0.0), fd(0.0, h));
        let v = g.eval(&[dfx, dfy, grad[0], grad[1], dir], &p);
        assert!((v[4] - (2.0 * fx - fy)).abs() < 1e-8);
        assert!((v[0] - fx).abs() < 1e-8 && (v[2] - fx).abs() < 1e-8, "{v:?} vs {fx}");
        assert!((v[1] - fy).abs() < 1e-8 && (v[3] - fy).abs() < 1e-8, "{v:?} vs {fy}");
    }

    #[test]
    fn independent_variables_give_exact_zero() {
        let mut g = Graph::new();
        let (vx, x) = g.new_var("x");
        let (vz, _) = g.new_var("z");
        let s = g.sin(vx);
        let f = g.mul(s, x);
        let d = Derivative::new(vz).of(&mut g, f);
        assert!(g.is_zero(d));
        let r = gradient(&mut g, f, &[vz])[0];
        assert!(g.is_zero(r));
    }
}
