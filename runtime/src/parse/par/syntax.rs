//! The `.par` statement parser: tokens to `KEY = value` and `KEY = {v1, v2, …}` entries, each value
//! evaluated on the spot (the expression grammar is in [`super::eval`]).
//!
//! A statement ends at the end of its line or at `;`; inside `{ … }` newlines are skipped, so lists
//! may span lines.

use std::collections::BTreeMap;

use super::eval::Affine;
use super::lex::{Tok, Token, syntax};
use crate::ModelError;
use crate::spatial::Real;

/// One value of a list (or a scalar), with its text for messages.
#[derive(Clone, Debug)]
pub(super) struct Item {
    pub(super) val: Affine,
    pub(super) line: usize,
    pub(super) text: String,
    /// `--param` values substituted in this item.
    pub(super) params_used: Vec<String>,
}

/// `KEY = value` or `KEY = {values}`.
#[derive(Clone, Debug)]
pub(super) struct Entry {
    /// The key as written.
    pub(super) key: String,
    pub(super) line: usize,
    pub(super) list: bool,
    pub(super) items: Vec<Item>,
}

/// Reads every statement of a lexed file; `params` give values to symbols (`--param`).
///
/// # Errors
/// [`ModelError::Syntax`] for malformed statements and values, with line and column;
/// [`ModelError::Invalid`] for values that cannot be evaluated (see [`super::eval`]).
pub(super) fn statements(
    text: &str,
    file: &str,
    tokens: &[Token],
    params: &BTreeMap<String, Real>,
) -> Result<Vec<Entry>, ModelError> {
    let mut parser = Parser {
        text,
        file,
        toks: tokens,
        pos: 0,
        params,
        item_params: Vec::new(),
        key: String::new(),
        index: 0,
        list_line: None,
    };
    parser.statements()
}

/// A recursive-descent parser over the tokens of one file.
pub(super) struct Parser<'a> {
    text: &'a str,
    file: &'a str,
    toks: &'a [Token],
    pub(super) pos: usize,
    pub(super) params: &'a BTreeMap<String, Real>,
    /// Parameters substituted in the current item.
    pub(super) item_params: Vec<String>,
    /// Key and index of the value being read, for messages.
    key: String,
    index: usize,
    /// Line of the `{` of the list being read, if any (newlines are skipped inside lists).
    pub(super) list_line: Option<usize>,
}

/// How a token reads in a message.
pub(super) fn describe(t: Option<&Token>) -> String {
    match t.map(|t| &t.tok) {
        None => "the end of the file".into(),
        Some(Tok::Ident(s)) => format!("`{s}`"),
        Some(Tok::Num(_)) => "a number".into(),
        Some(Tok::Punct(c)) => format!("`{c}`"),
        Some(Tok::Newline) => "the end of the line".into(),
    }
}

impl<'a> Parser<'a> {
    pub(super) fn peek(&mut self) -> Option<&'a Token> {
        if self.list_line.is_some() {
            while self.toks.get(self.pos).is_some_and(|t| t.tok == Tok::Newline) {
                self.pos += 1;
            }
        }
        self.toks.get(self.pos)
    }

    pub(super) fn peek_punct(&mut self) -> Option<char> {
        match self.peek().map(|t| &t.tok) {
            Some(Tok::Punct(c)) => Some(*c),
            _ => None,
        }
    }

    /// Syntax error at the next token (or at the end of the file).
    pub(super) fn error_here(&mut self, message: impl std::fmt::Display) -> ModelError {
        let list = self.list_line;
        let t = self.peek();
        let (line, col) = match t {
            Some(t) => (t.line, t.col),
            None => {
                let line = self.text.matches('\n').count() + 1;
                (line, self.text.rsplit('\n').next().map_or(1, |l| l.chars().count() + 1))
            }
        };
        let mut m = format!("{message}");
        if let (Some(l), None) = (list, t) {
            m.push_str(&format!(" (the list of `{}` opened on line {l} is not closed with `}}`)", self.key));
        }
        syntax(self.file, line, col, m)
    }

    fn element(&self) -> String {
        if self.index == 0 { format!("key {}", self.key) } else { format!("key {}, index {}", self.key, self.index) }
    }

    /// A [`ModelError::Invalid`] on the value being read.
    pub(super) fn invalid(&self, problem: impl Into<String>, fix: impl Into<String>) -> ModelError {
        ModelError::invalid(self.file, self.element(), problem, fix)
    }

    fn statements(&mut self) -> Result<Vec<Entry>, ModelError> {
        let mut entries = Vec::new();
        loop {
            while self.toks.get(self.pos).is_some_and(|t| matches!(t.tok, Tok::Newline | Tok::Punct(';'))) {
                self.pos += 1;
            }
            let Some(t) = self.toks.get(self.pos) else { break };
            let Tok::Ident(key) = &t.tok else {
                let what = if t.tok == Tok::Punct('}') {
                    "`}` without an opening `{`".to_string()
                } else {
                    format!("expected a key (as in `NL = 2`), found {}", describe(Some(t)))
                };
                return Err(self.error_here(what));
            };
            self.pos += 1;
            self.key = key.clone();
            self.index = 0;
            if self.peek_punct() != Some('=') {
                return Err(self.error_here(format!("expected `=` after the key `{key}`")));
            }
            self.pos += 1;
            entries.push(self.entry(key, t.line)?);
        }
        Ok(entries)
    }

    /// The value or list after `KEY =`, written on `line`.
    fn entry(&mut self, key: &str, line: usize) -> Result<Entry, ModelError> {
        if self.peek_punct() == Some('{') {
            self.pos += 1;
            self.list_line = Some(line);
            let items = self.list_items()?;
            self.list_line = None;
            return Ok(Entry { key: key.to_string(), line, list: true, items });
        }
        let item = self.item()?;
        match self.peek().map(|t| &t.tok) {
            None | Some(Tok::Newline) | Some(Tok::Punct(';')) => {}
            _ => {
                let found = describe(self.peek());
                return Err(self.error_here(format!(
                    "unexpected {found} after the value of `{key}` (a list is written `{key} = {{v1, v2}}`)"
                )));
            }
        }
        Ok(Entry { key: key.to_string(), line, list: false, items: vec![item] })
    }

    fn list_items(&mut self) -> Result<Vec<Item>, ModelError> {
        let mut items = Vec::new();
        if self.peek_punct() == Some('}') {
            self.pos += 1;
            return Ok(items);
        }
        loop {
            self.index = items.len() + 1;
            items.push(self.item()?);
            match self.peek_punct() {
                Some(',') => {
                    self.pos += 1;
                }
                Some('}') => {
                    self.pos += 1;
                    return Ok(items);
                }
                Some('{') => return Err(self.error_here("nested lists are not supported: write a flat list")),
                _ => {
                    let found = describe(self.peek());
                    return Err(
                        self.error_here(format!("expected `,` or `}}` in the list of `{}`, found {found}", self.key))
                    );
                }
            }
        }
    }

    fn item(&mut self) -> Result<Item, ModelError> {
        self.item_params.clear();
        let first = self.peek();
        let (line, start) = first.map_or((0, self.text.len()), |t| (t.line, t.start));
        let val = self.expr(0)?;
        let end = self.toks.get(self.pos.saturating_sub(1)).map_or(start, |t| t.end).max(start);
        let text = self.text.get(start..end).unwrap_or("").trim().to_string();
        if !val.c.is_finite() || val.terms.iter().any(|t| !t.1.is_finite()) {
            return Err(self.invalid(format!("`{text}` is not a finite number"), "give a finite value"));
        }
        Ok(Item { val, line, text, params_used: std::mem::take(&mut self.item_params) })
    }
}
