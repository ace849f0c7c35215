//! Readers over a [`roxmltree`] document that name the element at fault and its line: single and
//! required child elements, required attributes, and numeric attributes checked for range.

use roxmltree::{Document, Node};

use crate::ModelError;
use crate::spatial::Real;

/// Whether a number may be infinite.
#[derive(Clone, Copy, PartialEq)]
pub(super) enum Allowed {
    /// Finite.
    Finite,
    /// Finite and ≥ 0 (geometry sizes).
    NonNegative,
    /// Not NaN (limits: ±∞ means no limit).
    NotNan,
    /// Not NaN and ≥ 0 (effort and velocity limits: ∞ means no limit).
    NotNegative,
    /// Any number (values resgen does not use).
    Any,
}

/// The document being checked and its file name, for messages.
pub(super) struct Ctx<'a, 'input> {
    pub(super) file: &'a str,
    pub(super) doc: &'a Document<'input>,
}

impl Ctx<'_, '_> {
    /// The 1-based line where `n` starts.
    pub(super) fn line(&self, n: Node) -> u32 {
        self.doc.text_pos_at(n.range().start).row
    }

    /// `owner <tag> (line n)`.
    pub(super) fn at(&self, owner: &str, n: Node) -> String {
        format!("{owner} <{}> (line {})", n.tag_name().name(), self.line(n))
    }

    /// A [`ModelError::Invalid`] on `element`.
    pub(super) fn invalid(
        &self,
        element: impl Into<String>,
        problem: impl Into<String>,
        fix: impl Into<String>,
    ) -> ModelError {
        ModelError::invalid(self.file, element, problem, fix)
    }

    /// The child elements called `tag`; an error when there are more than one.
    pub(super) fn single<'a, 'i>(
        &self,
        owner: &str,
        n: Node<'a, 'i>,
        tag: &str,
    ) -> Result<Option<Node<'a, 'i>>, ModelError> {
        let mut it = n.children().filter(|c| c.is_element() && c.tag_name().name() == tag);
        let first = it.next();
        if let Some(second) = it.next() {
            return Err(self.invalid(
                self.at(owner, second),
                format!("a second <{tag}> (the first is on line {})", first.map_or(0, |f| self.line(f))),
                format!("keep one <{tag}>"),
            ));
        }
        Ok(first)
    }

    /// The single child element `tag`, which must be there (`fix` says what to add).
    pub(super) fn required<'a, 'i>(
        &self,
        owner: &str,
        n: Node<'a, 'i>,
        tag: &str,
        fix: &str,
    ) -> Result<Node<'a, 'i>, ModelError> {
        self.single(owner, n, tag)?.ok_or_else(|| {
            self.invalid(
                format!("{owner} (line {})", self.line(n)),
                format!("has no <{tag}> element"),
                format!("add {fix}"),
            )
        })
    }

    /// The attribute `attr`, which must be there (`fix` is an example value).
    pub(super) fn attr<'a>(&self, owner: &str, n: Node<'a, '_>, attr: &str, fix: &str) -> Result<&'a str, ModelError> {
        n.attribute(attr).ok_or_else(|| {
            self.invalid(self.at(owner, n), format!("has no {attr} attribute"), format!("add {attr}=\"{fix}\""))
        })
    }

    /// `v`, read from `attr="raw"`, is in `range`.
    pub(super) fn check_value(
        &self,
        owner: &str,
        n: Node,
        attr: &str,
        raw: &str,
        v: Real,
        range: Allowed,
    ) -> Result<(), ModelError> {
        let bad = match range {
            Allowed::Finite => !v.is_finite(),
            Allowed::NonNegative => !v.is_finite() || v < 0.0,
            Allowed::NotNan => v.is_nan(),
            Allowed::NotNegative => v.is_nan() || v < 0.0,
            Allowed::Any => false,
        };
        if bad {
            let (what, fix) = match range {
                Allowed::Finite => ("is not finite (NaN or infinity)", "write finite numbers"),
                Allowed::NonNegative => ("is not a finite number ≥ 0", "write finite sizes ≥ 0 (m)"),
                Allowed::NotNan | Allowed::Any => ("is not a number (NaN)", "write a number (inf means no limit)"),
                Allowed::NotNegative if v.is_nan() => {
                    ("is not a number (NaN)", "write a number ≥ 0 (inf means no limit)")
                }
                Allowed::NotNegative => ("is negative", "write a limit ≥ 0 (a magnitude; inf means no limit)"),
            };
            return Err(self.invalid(self.at(owner, n), format!("{attr}=\"{raw}\" {what}"), fix));
        }
        Ok(())
    }

    /// An optional scalar attribute.
    pub(super) fn scalar(&self, owner: &str, n: Node, attr: &str, range: Allowed) -> Result<Option<Real>, ModelError> {
        let Some(raw) = n.attribute(attr) else { return Ok(None) };
        let v: Real = raw.trim().parse().map_err(|_| {
            self.invalid(
                self.at(owner, n),
                format!("{attr}=\"{raw}\" is not a number"),
                format!("write a decimal number, e.g. {attr}=\"0.5\""),
            )
        })?;
        self.check_value(owner, n, attr, raw, v, range)?;
        Ok(Some(v))
    }

    /// A scalar attribute that must be there.
    pub(super) fn required_scalar(&self, owner: &str, n: Node, attr: &str, range: Allowed) -> Result<Real, ModelError> {
        self.attr(owner, n, attr, "0.5")?;
        self.scalar(owner, n, attr, range).map(|v| v.unwrap_or(0.0))
    }

    /// An optional attribute of three numbers.
    pub(super) fn vector(&self, owner: &str, n: Node, attr: &str, range: Allowed) -> Result<bool, ModelError> {
        self.numbers(owner, n, attr, range, 3)
    }

    /// An optional attribute of `count` numbers separated by spaces.
    pub(super) fn numbers(
        &self,
        owner: &str,
        n: Node,
        attr: &str,
        range: Allowed,
        count: usize,
    ) -> Result<bool, ModelError> {
        let Some(raw) = n.attribute(attr) else { return Ok(false) };
        let words: Vec<&str> = raw.split_whitespace().collect();
        let fix = match count {
            3 => format!("write three numbers separated by spaces, e.g. {attr}=\"0 0 1\""),
            _ => format!("write {count} numbers separated by spaces"),
        };
        if words.len() != count {
            return Err(self.invalid(
                self.at(owner, n),
                format!("{attr}=\"{raw}\" has {} values, expected {count}", words.len()),
                fix,
            ));
        }
        for w in words {
            let v: Real = w.parse().map_err(|_| {
                self.invalid(self.at(owner, n), format!("{attr}=\"{raw}\": \"{w}\" is not a number"), fix.clone())
            })?;
            self.check_value(owner, n, attr, raw, v, range)?;
        }
        Ok(true)
    }
}
