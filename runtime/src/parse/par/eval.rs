//! The constant-expression evaluator of `.par` values: the grammar below `KEY =`, evaluated while
//! it is parsed into an [`Affine`] value, `c + Σ k·symbol` over the symbols that have no value.
//!
//! Values are sums of numbers, `pi`, `--param` values and functions of them (`sin cos tan sqrt exp
//! abs atan2`), with `+ - * / ^` and parentheses; a symbol without a value may only appear
//! linearly (the joint variable, `th2 + pi/2`, or a parameter that the reader reports as missing).

use super::lex::Tok;
use super::syntax::{Parser, describe};
use crate::ModelError;
use crate::spatial::Real;

/// Deepest nesting of parentheses and unary operators in one value.
const MAX_DEPTH: usize = 64;

/// `c + Σ k·symbol` over the symbols that have no value.
#[derive(Clone, Debug, Default, PartialEq)]
pub(super) struct Affine {
    /// The constant part.
    pub(super) c: Real,
    /// Symbols and their coefficients (none zero, each symbol once).
    pub(super) terms: Vec<(String, Real)>,
}

impl Affine {
    pub(super) fn constant(c: Real) -> Self {
        Affine { c, terms: Vec::new() }
    }

    pub(super) fn symbol(name: &str) -> Self {
        Affine { c: 0.0, terms: vec![(name.to_string(), 1.0)] }
    }

    pub(super) fn is_constant(&self) -> bool {
        self.terms.is_empty()
    }

    pub(super) fn scaled(mut self, s: Real) -> Self {
        self.c *= s;
        for t in &mut self.terms {
            t.1 *= s;
        }
        self.terms.retain(|t| t.1 != 0.0);
        self
    }

    pub(super) fn plus(mut self, o: Affine, sign: Real) -> Self {
        self.c += sign * o.c;
        for (name, k) in o.terms {
            match self.terms.iter_mut().find(|t| t.0 == name) {
                Some(t) => t.1 += sign * k,
                None => self.terms.push((name, sign * k)),
            }
        }
        self.terms.retain(|t| t.1 != 0.0);
        self
    }

    /// The symbols, quoted, for messages.
    pub(super) fn names(&self) -> String {
        self.terms.iter().map(|t| format!("`{}`", t.0)).collect::<Vec<_>>().join(", ")
    }
}

impl Parser<'_> {
    /// `term (('+' | '-') term)*`.
    pub(super) fn expr(&mut self, depth: usize) -> Result<Affine, ModelError> {
        let mut acc = self.term(depth)?;
        while let Some(op @ ('+' | '-')) = self.peek_punct() {
            self.pos += 1;
            let rhs = self.term(depth)?;
            acc = acc.plus(rhs, if op == '+' { 1.0 } else { -1.0 });
        }
        Ok(acc)
    }

    /// `unary (('*' | '/') unary)*`: a product needs a constant factor, a quotient a constant
    /// non-zero divisor.
    fn term(&mut self, depth: usize) -> Result<Affine, ModelError> {
        let mut acc = self.unary(depth)?;
        while let Some(op @ ('*' | '/')) = self.peek_punct() {
            self.pos += 1;
            let rhs = self.unary(depth)?;
            acc = if op == '*' {
                match (acc.is_constant(), rhs.is_constant()) {
                    (true, _) => rhs.scaled(acc.c),
                    (_, true) => acc.scaled(rhs.c),
                    _ => return Err(self.nonlinear(&acc.plus(rhs, 1.0), "multiplies symbols")),
                }
            } else {
                if !rhs.is_constant() {
                    return Err(self.nonlinear(&rhs, "divides by a symbol"));
                }
                if rhs.c == 0.0 {
                    return Err(self.invalid("division by zero", "correct the value"));
                }
                acc.scaled(1.0 / rhs.c)
            };
        }
        Ok(acc)
    }

    /// The value is not affine in its symbols.
    fn nonlinear(&self, a: &Affine, what: &str) -> ModelError {
        self.invalid(
            format!(
                "the value {what} ({}) that have no number: only sums of numbers and one symbol are understood",
                a.names()
            ),
            "give the parameters values with --param NAME=VALUE, or write the value as a number",
        )
    }

    /// `('-' | '+') unary | primary ('^' unary)?`; powers of constants only.
    fn unary(&mut self, depth: usize) -> Result<Affine, ModelError> {
        if depth > MAX_DEPTH {
            return Err(self.error_here("the value is nested too deeply"));
        }
        match self.peek_punct() {
            Some('-') => {
                self.pos += 1;
                Ok(self.unary(depth + 1)?.scaled(-1.0))
            }
            Some('+') => {
                self.pos += 1;
                self.unary(depth + 1)
            }
            _ => {
                let base = self.primary(depth)?;
                if self.peek_punct() == Some('^') {
                    self.pos += 1;
                    let e = self.unary(depth + 1)?;
                    if !base.is_constant() || !e.is_constant() {
                        return Err(self.nonlinear(&base.plus(e, 1.0), "raises symbols to a power"));
                    }
                    return Ok(Affine::constant(base.c.powf(e.c)));
                }
                Ok(base)
            }
        }
    }

    /// A number, `(expr)`, `pi`, a `--param` value, a symbol, or a function call.
    fn primary(&mut self, depth: usize) -> Result<Affine, ModelError> {
        let Some(t) = self.peek() else {
            return Err(self.error_here("expected a value, found the end of the file"));
        };
        match &t.tok {
            Tok::Num(v) => {
                self.pos += 1;
                Ok(Affine::constant(*v))
            }
            Tok::Punct('{') if self.list_line.is_some() => {
                Err(self.error_here("nested lists are not supported: write a flat list"))
            }
            Tok::Punct('(') => {
                self.pos += 1;
                let v = self.expr(depth + 1)?;
                if self.peek_punct() != Some(')') {
                    let found = describe(self.peek());
                    return Err(self.error_here(format!("expected `)`, found {found}")));
                }
                self.pos += 1;
                Ok(v)
            }
            Tok::Ident(name) => {
                self.pos += 1;
                if self.peek_punct() == Some('(') {
                    return self.call(name, depth);
                }
                if name == "pi" || name == "Pi" {
                    return Ok(Affine::constant(std::f64::consts::PI));
                }
                if let Some(v) = self.params.get(name.as_str()) {
                    self.item_params.push(name.clone());
                    return Ok(Affine::constant(*v));
                }
                Ok(Affine::symbol(name))
            }
            _ => {
                let found = describe(Some(t));
                Err(self.error_here(format!("expected a value, found {found}")))
            }
        }
    }

    /// `name(args)` of a known function, on constant arguments.
    fn call(&mut self, name: &str, depth: usize) -> Result<Affine, ModelError> {
        let arity = match name {
            "sin" | "cos" | "tan" | "sqrt" | "exp" | "abs" => 1,
            "atan2" => 2,
            _ => {
                return Err(
                    self.error_here(format!("unknown function `{name}` (known: sin, cos, tan, sqrt, exp, abs, atan2)"))
                );
            }
        };
        self.pos += 1; // `(`
        let mut args = Vec::new();
        loop {
            let a = self.expr(depth + 1)?;
            if !a.is_constant() {
                return Err(self.nonlinear(&a, &format!("applies `{name}` to symbols")));
            }
            args.push(a.c);
            match self.peek_punct() {
                Some(',') => self.pos += 1,
                Some(')') => {
                    self.pos += 1;
                    break;
                }
                _ => {
                    let found = describe(self.peek());
                    return Err(self.error_here(format!("expected `,` or `)` in `{name}(…)`, found {found}")));
                }
            }
        }
        if args.len() != arity {
            return Err(
                self.invalid(format!("`{name}` takes {arity} argument(s), {} given", args.len()), "correct the call")
            );
        }
        let x = args[0];
        Ok(Affine::constant(match name {
            "sin" => x.sin(),
            "cos" => x.cos(),
            "tan" => x.tan(),
            "sqrt" => x.sqrt(),
            "exp" => x.exp(),
            "abs" => x.abs(),
            _ => x.atan2(args[1]),
        }))
    }
}

#[cfg(test)]
mod tests {
    use std::collections::BTreeMap;

    use super::*;
    use crate::parse::par::lex::lex;
    use crate::parse::par::syntax::statements;

    /// The value of `v = <text>`.
    fn value(text: &str, params: &[(&str, Real)]) -> Result<Affine, ModelError> {
        let params: BTreeMap<String, Real> = params.iter().map(|(k, v)| (k.to_string(), *v)).collect();
        let source = format!("v = {text}");
        let lexed = lex(&source, "t.par")?;
        let entries = statements(&source, "t.par", &lexed.tokens, &params)?;
        Ok(entries[0].items[0].val.clone())
    }

    /// The error message for `v = <text>` (empty when it reads).
    fn error(text: &str) -> String {
        value(text, &[]).err().map(|e| e.to_string()).unwrap_or_default()
    }

    #[test]
    fn constants_fold() {
        assert_eq!(value("2*(1 + 3)^2/4 - -1", &[]).ok(), Some(Affine::constant(9.0)));
        assert_eq!(value("atan2(1, 0) - pi/2", &[]).ok(), Some(Affine::constant(0.0)));
        assert_eq!(value("2*D3", &[("D3", 0.25)]).ok(), Some(Affine::constant(0.5)));
    }

    #[test]
    fn symbols_stay_affine() {
        let v = value("-th2 + pi/2 + 2*th2", &[]).ok();
        assert_eq!(v, Some(Affine { c: std::f64::consts::FRAC_PI_2, terms: vec![("th2".into(), 1.0)] }));
        assert_eq!(value("th2 - th2", &[]).ok(), Some(Affine::constant(0.0)));
    }

    #[test]
    fn nonlinear_values_are_errors() {
        let e = error("a*b");
        assert!(e.contains("key v: the value multiplies symbols (`a`, `b`) that have no number"), "{e}");
        assert_eq!(error("1/0"), "t.par: key v: division by zero; correct the value");
        let e = error("sinh(1)");
        assert!(e.contains("unknown function `sinh`"), "{e}");
    }
}
