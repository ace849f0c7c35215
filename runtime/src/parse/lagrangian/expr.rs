//! The expression grammar of Lagrangian model files: lexer, recursive-descent parser, AST and a
//! numeric evaluator.
//!
//! ```text
//! sum     = product (("+" | "-") product)*
//! product = unary (("*" | "/") unary)*
//! unary   = ("-" | "+") unary | power
//! power   = atom (("^" | "**") unary)?          right-associative: 2^3^2 = 2^(3^2), -x^2 = -(x^2)
//! atom    = number | name | function "(" sum ")" | "(" sum ")"
//! ```
//!
//! Numbers are decimal (`2`, `0.5`, `.5`, `1e-3`); names are `[A-Za-z_][A-Za-z0-9_]*` and resolve
//! to a parameter, a coordinate `c` or its velocity `c_dot`; the functions are
//! [`Func::NAMES`]. Columns are 1-based and count characters.

use crate::spatial::Real;

/// A function of the grammar.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Func {
    /// Sine (argument in rad).
    Sin,
    /// Cosine (argument in rad).
    Cos,
    /// Tangent (argument in rad).
    Tan,
    /// Square root.
    Sqrt,
    /// Natural exponential.
    Exp,
}

impl Func {
    /// The function names, in the order of the docs.
    pub const NAMES: [&'static str; 5] = ["sin", "cos", "tan", "sqrt", "exp"];

    /// The function called `name`.
    pub fn from_name(name: &str) -> Option<Func> {
        Some(match name {
            "sin" => Func::Sin,
            "cos" => Func::Cos,
            "tan" => Func::Tan,
            "sqrt" => Func::Sqrt,
            "exp" => Func::Exp,
            _ => return None,
        })
    }

    /// The function's name in the grammar.
    pub fn name(self) -> &'static str {
        match self {
            Func::Sin => "sin",
            Func::Cos => "cos",
            Func::Tan => "tan",
            Func::Sqrt => "sqrt",
            Func::Exp => "exp",
        }
    }

    /// The function's value at `x`.
    pub fn apply(self, x: Real) -> Real {
        match self {
            Func::Sin => x.sin(),
            Func::Cos => x.cos(),
            Func::Tan => x.tan(),
            Func::Sqrt => x.sqrt(),
            Func::Exp => x.exp(),
        }
    }
}

/// A binary operator.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BinOp {
    /// `a + b`.
    Add,
    /// `a − b`.
    Sub,
    /// `a · b`.
    Mul,
    /// `a / b`.
    Div,
    /// `a ^ b`.
    Pow,
}

/// What an expression node is.
#[derive(Clone, Debug, PartialEq)]
pub enum ExprKind {
    /// A number literal (finite).
    Number(Real),
    /// Parameter `i` of the model (index into [`LagrangianModel::parameters`](super::LagrangianModel::parameters)).
    Parameter(usize),
    /// Coordinate `q_i`.
    Coordinate(usize),
    /// Velocity `q̇_i` (written `c_dot`).
    Velocity(usize),
    /// `−a`.
    Neg(Box<Expr>),
    /// `a op b`.
    Binary(BinOp, Box<Expr>, Box<Expr>),
    /// `f(a)`.
    Call(Func, Box<Expr>),
}

/// An expression node with the 1-based column where it starts in its source text.
#[derive(Clone, Debug, PartialEq)]
pub struct Expr {
    /// The node.
    pub kind: ExprKind,
    /// 1-based column (in characters) of the node's first character (of the operator for a
    /// binary node).
    pub column: usize,
    /// Height of the tree (1 for a leaf), at most [`MAX_TREE_DEPTH`].
    pub depth: usize,
}

impl Expr {
    /// A node over its children (its [`Expr::depth`] computed from theirs).
    fn new(kind: ExprKind, column: usize) -> Expr {
        let depth = 1 + match &kind {
            ExprKind::Neg(a) | ExprKind::Call(_, a) => a.depth,
            ExprKind::Binary(_, a, b) => a.depth.max(b.depth),
            _ => 0,
        };
        Expr { kind, column, depth }
    }

    /// Value of the expression for parameter values `params`, coordinates `q` and velocities `qd`
    /// (indexed as the model's lists; an index out of range reads NaN).
    pub fn eval(&self, params: &[Real], q: &[Real], qd: &[Real]) -> Real {
        let get = |v: &[Real], i: usize| v.get(i).copied().unwrap_or(Real::NAN);
        match &self.kind {
            ExprKind::Number(x) => *x,
            ExprKind::Parameter(i) => get(params, *i),
            ExprKind::Coordinate(i) => get(q, *i),
            ExprKind::Velocity(i) => get(qd, *i),
            ExprKind::Neg(a) => -a.eval(params, q, qd),
            ExprKind::Binary(op, a, b) => {
                let (a, b) = (a.eval(params, q, qd), b.eval(params, q, qd));
                match op {
                    BinOp::Add => a + b,
                    BinOp::Sub => a - b,
                    BinOp::Mul => a * b,
                    BinOp::Div => a / b,
                    BinOp::Pow => a.powf(b),
                }
            }
            ExprKind::Call(f, a) => f.apply(a.eval(params, q, qd)),
        }
    }

    /// 1-based column of the expression's leftmost character (a binary node's [`Expr::column`] is
    /// its operator's; a parenthesized operand starts inside its parentheses).
    pub fn start(&self) -> usize {
        match &self.kind {
            ExprKind::Binary(_, a, _) => a.start().min(self.column),
            _ => self.column,
        }
    }

    /// The first velocity in the expression, as `(coordinate index, column)`; `None` when there is none.
    pub fn first_velocity(&self) -> Option<(usize, usize)> {
        match &self.kind {
            ExprKind::Velocity(i) => Some((*i, self.column)),
            ExprKind::Number(_) | ExprKind::Parameter(_) | ExprKind::Coordinate(_) => None,
            ExprKind::Neg(a) | ExprKind::Call(_, a) => a.first_velocity(),
            ExprKind::Binary(_, a, b) => a.first_velocity().or_else(|| b.first_velocity()),
        }
    }
}

/// The names an expression may use: parameters, coordinates (velocities are `c_dot`).
#[derive(Clone, Copy, Debug)]
pub struct Names<'a> {
    /// Parameter names, in order.
    pub parameters: &'a [String],
    /// Coordinate names, in order.
    pub coordinates: &'a [String],
}

impl Names<'_> {
    /// The known names for a message: `coordinates x, theta; velocities x_dot, theta_dot; …`.
    pub fn listing(&self) -> String {
        let coords = self.coordinates.join(", ");
        let vels: Vec<String> = self.coordinates.iter().map(|c| format!("{c}_dot")).collect();
        let params = if self.parameters.is_empty() { "(none)".to_string() } else { self.parameters.join(", ") };
        format!(
            "coordinates {coords}; velocities {}; parameters {params}; functions {}",
            vels.join(", "),
            Func::NAMES.join(", ")
        )
    }

    fn resolve(&self, name: &str) -> Option<ExprKind> {
        if let Some(i) = self.parameters.iter().position(|p| p == name) {
            return Some(ExprKind::Parameter(i));
        }
        if let Some(i) = self.coordinates.iter().position(|c| c == name) {
            return Some(ExprKind::Coordinate(i));
        }
        let base = name.strip_suffix("_dot")?;
        self.coordinates.iter().position(|c| c == base).map(ExprKind::Velocity)
    }
}

/// A syntax or name error at a column of an expression.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SyntaxError {
    /// 1-based column (in characters).
    pub column: usize,
    /// What is wrong and what to write instead.
    pub message: String,
}

fn err<T>(column: usize, message: impl Into<String>) -> Result<T, SyntaxError> {
    Err(SyntaxError { column, message: message.into() })
}

#[derive(Clone, Debug, PartialEq)]
enum Tok {
    Num(Real),
    Name(String),
    Op(char),
    Pow,
    Open,
    Close,
}

fn describe(t: &Tok) -> String {
    match t {
        Tok::Num(x) => format!("the number {x}"),
        Tok::Name(n) => format!("the name `{n}`"),
        Tok::Op(c) => format!("`{c}`"),
        Tok::Pow => "`^`".into(),
        Tok::Open => "`(`".into(),
        Tok::Close => "`)`".into(),
    }
}

fn lex(text: &str) -> Result<Vec<(Tok, usize)>, SyntaxError> {
    let chars: Vec<char> = text.chars().collect();
    let mut out = Vec::new();
    let mut i = 0;
    while i < chars.len() {
        let c = chars[i];
        let col = i + 1;
        if c.is_whitespace() {
            i += 1;
        } else if c.is_ascii_digit() || (c == '.' && chars.get(i + 1).is_some_and(char::is_ascii_digit)) {
            let start = i;
            while i < chars.len() && (chars[i].is_ascii_digit() || chars[i] == '.') {
                i += 1;
            }
            if i < chars.len() && (chars[i] == 'e' || chars[i] == 'E') {
                let mut j = i + 1;
                if j < chars.len() && (chars[j] == '+' || chars[j] == '-') {
                    j += 1;
                }
                if j < chars.len() && chars[j].is_ascii_digit() {
                    i = j;
                    while i < chars.len() && chars[i].is_ascii_digit() {
                        i += 1;
                    }
                }
            }
            let lit: String = chars[start..i].iter().collect();
            let value: Real = match lit.parse() {
                Ok(v) => v,
                Err(_) => {
                    return err(
                        col,
                        format!("`{lit}` is not a number: write digits with at most one `.`, e.g. 0.25 or 2.5e-3"),
                    );
                }
            };
            if !value.is_finite() {
                return err(col, format!("the number `{lit}` is too large for a 64-bit float"));
            }
            if i < chars.len() && (chars[i].is_ascii_alphabetic() || chars[i] == '_') {
                return err(
                    i + 1,
                    format!("a name follows the number `{lit}` directly: write the product with `*` (e.g. `{lit}*x`)"),
                );
            }
            out.push((Tok::Num(value), col));
        } else if c.is_ascii_alphabetic() || c == '_' {
            let start = i;
            while i < chars.len() && (chars[i].is_ascii_alphanumeric() || chars[i] == '_') {
                i += 1;
            }
            out.push((Tok::Name(chars[start..i].iter().collect()), col));
        } else {
            i += 1;
            let t = match c {
                '*' if chars.get(i) == Some(&'*') => {
                    i += 1;
                    Tok::Pow
                }
                '^' => Tok::Pow,
                '+' | '-' | '*' | '/' => Tok::Op(c),
                '(' => Tok::Open,
                ')' => Tok::Close,
                _ => {
                    return err(
                        col,
                        format!(
                            "unexpected character `{}`: expressions use numbers, names, + - * / ^, parentheses and {}",
                            c.escape_default(),
                            Func::NAMES.join(", ")
                        ),
                    );
                }
            };
            out.push((t, col));
        }
    }
    Ok(out)
}

struct Parser<'a> {
    toks: Vec<(Tok, usize)>,
    pos: usize,
    end_col: usize,
    names: Names<'a>,
    /// Columns of the open parentheses not yet closed.
    open: Vec<usize>,
}

/// Nesting depth beyond which an expression is refused (the parser and evaluators recurse).
pub const MAX_DEPTH: usize = 200;

/// Height beyond which an expression tree is refused (its consumers recurse over it; a chain
/// `a + b + c + …` is as deep as it has terms).
pub const MAX_TREE_DEPTH: usize = 1000;

impl Parser<'_> {
    fn checked(&self, e: Expr) -> Result<Expr, SyntaxError> {
        if e.depth > MAX_TREE_DEPTH {
            return err(
                e.column,
                format!(
                    "the expression is more than {MAX_TREE_DEPTH} operations deep (a sum of n terms is n deep): group terms in parentheses, e.g. (a + b + …) + (c + d + …)"
                ),
            );
        }
        Ok(e)
    }

    fn peek(&self) -> Option<&(Tok, usize)> {
        self.toks.get(self.pos)
    }

    fn missing_operand(&self) -> SyntaxError {
        match self.toks.get(self.pos) {
            None => match self.pos.checked_sub(1).and_then(|p| self.toks.get(p)) {
                Some((t, c)) => SyntaxError {
                    column: *c,
                    message: format!("the expression ends after {}: an operand is missing", describe(t)),
                },
                None => SyntaxError {
                    column: 1,
                    message: "the expression is empty: write an expression such as `0`".into(),
                },
            },
            Some((Tok::Close, c)) if self.open.is_empty() => {
                SyntaxError { column: *c, message: "unbalanced parentheses: this `)` closes no `(`".into() }
            }
            Some((t, c)) => SyntaxError { column: *c, message: format!("expected an operand, found {}", describe(t)) },
        }
    }

    fn sum(&mut self, depth: usize) -> Result<Expr, SyntaxError> {
        let mut a = self.product(depth)?;
        while let Some((Tok::Op(c @ ('+' | '-')), col)) = self.peek().cloned() {
            self.pos += 1;
            let b = self.product(depth)?;
            let op = if c == '+' { BinOp::Add } else { BinOp::Sub };
            a = self.checked(Expr::new(ExprKind::Binary(op, Box::new(a), Box::new(b)), col))?;
        }
        Ok(a)
    }

    fn product(&mut self, depth: usize) -> Result<Expr, SyntaxError> {
        let mut a = self.unary(depth)?;
        while let Some((Tok::Op(c @ ('*' | '/')), col)) = self.peek().cloned() {
            self.pos += 1;
            let b = self.unary(depth)?;
            let op = if c == '*' { BinOp::Mul } else { BinOp::Div };
            a = self.checked(Expr::new(ExprKind::Binary(op, Box::new(a), Box::new(b)), col))?;
        }
        Ok(a)
    }

    fn unary(&mut self, depth: usize) -> Result<Expr, SyntaxError> {
        if depth > MAX_DEPTH {
            let col = self.peek().map_or(self.end_col, |t| t.1);
            return err(col, format!("the expression nests deeper than {MAX_DEPTH} levels: split it"));
        }
        match self.peek().cloned() {
            Some((Tok::Op('-'), col)) => {
                self.pos += 1;
                let a = self.unary(depth + 1)?;
                self.checked(Expr::new(ExprKind::Neg(Box::new(a)), col))
            }
            Some((Tok::Op('+'), _)) => {
                self.pos += 1;
                self.unary(depth + 1)
            }
            _ => {
                let base = self.atom(depth)?;
                if let Some((Tok::Pow, col)) = self.peek().cloned() {
                    self.pos += 1;
                    let e = self.unary(depth + 1)?;
                    return self.checked(Expr::new(ExprKind::Binary(BinOp::Pow, Box::new(base), Box::new(e)), col));
                }
                Ok(base)
            }
        }
    }

    fn parenthesized(&mut self, depth: usize, open_col: usize) -> Result<Expr, SyntaxError> {
        self.open.push(open_col);
        let inner = self.sum(depth + 1)?;
        match self.peek() {
            Some((Tok::Close, _)) => {
                self.pos += 1;
                self.open.pop();
                Ok(inner)
            }
            None => err(open_col, "unbalanced parentheses: this `(` is never closed; add a `)`"),
            Some((t, c)) => err(*c, format!("expected `)` or an operator, found {}", describe(t))),
        }
    }

    fn atom(&mut self, depth: usize) -> Result<Expr, SyntaxError> {
        let Some((tok, col)) = self.peek().cloned() else {
            return Err(self.missing_operand());
        };
        match tok {
            Tok::Num(x) => {
                self.pos += 1;
                Ok(Expr::new(ExprKind::Number(x), col))
            }
            Tok::Open => {
                self.pos += 1;
                self.parenthesized(depth, col)
            }
            Tok::Name(name) => {
                self.pos += 1;
                let called = matches!(self.peek(), Some((Tok::Open, _)));
                if let Some(f) = Func::from_name(&name) {
                    let Some((Tok::Open, open_col)) = self.peek().cloned() else {
                        return err(
                            col,
                            format!("`{name}` is a function: write its argument in parentheses, `{name}(…)`"),
                        );
                    };
                    self.pos += 1;
                    let arg = self.parenthesized(depth, open_col)?;
                    return self.checked(Expr::new(ExprKind::Call(f, Box::new(arg)), col));
                }
                match self.names.resolve(&name) {
                    Some(_) if called => {
                        err(col, format!("`{name}` is not a function: write the product with `*`, `{name}*(…)`"))
                    }
                    Some(kind) => Ok(Expr::new(kind, col)),
                    None if called => {
                        err(col, format!("unknown function `{name}`; the functions are {}", Func::NAMES.join(", ")))
                    }
                    None => err(col, format!("unknown name `{name}`; known names: {}", self.names.listing())),
                }
            }
            Tok::Op(_) | Tok::Pow | Tok::Close => Err(self.missing_operand()),
        }
    }
}

/// Parses `text` with the names of `names`.
///
/// # Errors
/// A [`SyntaxError`] at the column of the first problem: an unexpected character, a malformed or
/// overflowing number, a missing operand, unbalanced parentheses, an unknown name or function, a
/// name used as a function, two operands without an operator between them, nesting deeper than
/// [`MAX_DEPTH`].
pub fn parse(text: &str, names: Names<'_>) -> Result<Expr, SyntaxError> {
    let toks = lex(text)?;
    let end_col = text.chars().count() + 1;
    let mut p = Parser { toks, pos: 0, end_col, names, open: Vec::new() };
    let e = p.sum(0)?;
    match p.peek() {
        None => Ok(e),
        Some((Tok::Close, c)) => err(*c, "unbalanced parentheses: this `)` closes no `(`"),
        Some((t, c)) => err(*c, format!("expected an operator (+ - * / ^) before {}", describe(t))),
    }
}
