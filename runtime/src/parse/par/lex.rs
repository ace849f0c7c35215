//! The `.par` lexer: text to tokens with line and column, skipping `(* … *)` comments (nested, as in
//! Mathematica) and picking the robot's name out of the comment `Robotname = 'name'`.

use crate::ModelError;
use crate::spatial::Real;

/// The kind of a token.
#[derive(Clone, Debug, PartialEq)]
pub(super) enum Tok {
    /// A key, symbol or function name (`NL`, `th2`, `sin`).
    Ident(String),
    /// A number literal.
    Num(Real),
    /// One of `+-*/^(){},=;` (`**` is read as `^`).
    Punct(char),
    /// The end of a line (statements end there, outside lists).
    Newline,
}

/// A token and where it was written.
#[derive(Clone, Debug)]
pub(super) struct Token {
    pub(super) tok: Tok,
    /// 1-based line.
    pub(super) line: usize,
    /// 1-based column, in characters.
    pub(super) col: usize,
    /// Byte range in the text.
    pub(super) start: usize,
    pub(super) end: usize,
}

/// The tokens of a file and the robot name found in its comments.
pub(super) struct Lexed {
    pub(super) tokens: Vec<Token>,
    pub(super) robot_name: Option<String>,
}

/// A [`ModelError::Syntax`] at `line`, `col`.
pub(super) fn syntax(file: &str, line: usize, col: usize, message: impl std::fmt::Display) -> ModelError {
    ModelError::Syntax { file: file.into(), message: format!("line {line}, column {col}: {message}") }
}

/// `Robotname = 'name'` inside a comment (how openSYMORO writes the robot's name).
fn robot_name_in(comment: &str) -> Option<String> {
    let rest = &comment[comment.find("Robotname")? + "Robotname".len()..];
    let rest = rest.trim_start().strip_prefix('=')?.trim_start();
    let quote = rest.chars().next().filter(|c| *c == '\'' || *c == '"')?;
    let body = &rest[1..];
    let name = &body[..body.find(quote)?];
    let name = name.trim();
    (!name.is_empty()).then(|| name.to_string())
}

/// Splits `text` into tokens.
///
/// # Errors
/// [`ModelError::Syntax`] with line and column for an unterminated comment, a `*)` without its
/// `(*`, a malformed number or a character that has no place in a `.par` file.
pub(super) fn lex(text: &str, file: &str) -> Result<Lexed, ModelError> {
    let mut lexer =
        Lexer { text, file, chars: text.char_indices().collect(), i: 0, line: 1, col: 1, tokens: Vec::new() };
    let mut robot_name = None;
    while let Some(c) = lexer.at(lexer.i) {
        let start = lexer.offset(lexer.i);
        if c == '\n' {
            lexer.push(Tok::Newline, start, start + 1);
            lexer.i += 1;
            lexer.line += 1;
            lexer.col = 1;
        } else if c.is_whitespace() {
            lexer.advance(1);
        } else if c == '(' && lexer.at(lexer.i + 1) == Some('*') {
            let comment = lexer.comment()?;
            if robot_name.is_none() {
                robot_name = robot_name_in(comment);
            }
        } else if c == '*' && lexer.at(lexer.i + 1) == Some(')') {
            return Err(lexer.error("`*)` closes a comment that was never opened with `(*`"));
        } else if c.is_ascii_digit() || (c == '.' && lexer.at(lexer.i + 1).is_some_and(|d| d.is_ascii_digit())) {
            lexer.number()?;
        } else if c.is_ascii_alphabetic() || c == '_' {
            let j = lexer.scan(lexer.i, |d| d.is_ascii_alphanumeric() || d == '_');
            let end = lexer.offset(j);
            lexer.push(Tok::Ident(text[start..end].to_string()), start, end);
            lexer.advance(j - lexer.i);
        } else if c == '*' && lexer.at(lexer.i + 1) == Some('*') {
            // Python's power operator, as openSYMORO writes expressions: `a**2` is `a^2`.
            lexer.push(Tok::Punct('^'), start, start + 2);
            lexer.advance(2);
        } else if "+-*/^(){},=;".contains(c) {
            lexer.push(Tok::Punct(c), start, start + c.len_utf8());
            lexer.advance(1);
        } else {
            return Err(lexer.error(format!("unexpected character `{c}`")));
        }
    }
    Ok(Lexed { tokens: lexer.tokens, robot_name })
}

/// The lexer's position: `i` indexes `chars`, `line` and `col` are 1-based.
struct Lexer<'a> {
    text: &'a str,
    file: &'a str,
    chars: Vec<(usize, char)>,
    i: usize,
    line: usize,
    col: usize,
    tokens: Vec<Token>,
}

impl<'a> Lexer<'a> {
    fn at(&self, i: usize) -> Option<char> {
        self.chars.get(i).map(|c| c.1)
    }

    /// Byte offset of character `i` (the text's length past the end).
    fn offset(&self, i: usize) -> usize {
        self.chars.get(i).map_or(self.text.len(), |c| c.0)
    }

    /// Moves `n` characters along the current line.
    fn advance(&mut self, n: usize) {
        self.i += n;
        self.col += n;
    }

    /// The first index from `j` on whose character is not `accept`ed.
    fn scan(&self, mut j: usize, accept: impl Fn(char) -> bool) -> usize {
        while self.at(j).is_some_and(&accept) {
            j += 1;
        }
        j
    }

    fn push(&mut self, tok: Tok, start: usize, end: usize) {
        self.tokens.push(Token { tok, line: self.line, col: self.col, start, end });
    }

    fn error(&self, message: impl std::fmt::Display) -> ModelError {
        syntax(self.file, self.line, self.col, message)
    }

    /// Skips a comment, possibly nested (as in Mathematica) and spanning lines, that opens at the
    /// current `(*`; returns its text between the outer `(*` and `*)`.
    fn comment(&mut self) -> Result<&'a str, ModelError> {
        let (line, col) = (self.line, self.col);
        let mut depth = 1;
        self.advance(2);
        let body_start = self.offset(self.i);
        loop {
            match self.at(self.i) {
                None => {
                    return Err(syntax(self.file, line, col, "unterminated comment: `(*` is never closed by `*)`"));
                }
                Some('(') if self.at(self.i + 1) == Some('*') => {
                    depth += 1;
                    self.advance(2);
                }
                Some('*') if self.at(self.i + 1) == Some(')') => {
                    depth -= 1;
                    self.advance(2);
                    if depth == 0 {
                        break;
                    }
                }
                Some('\n') => {
                    self.i += 1;
                    self.line += 1;
                    self.col = 1;
                }
                Some(_) => self.advance(1),
            }
        }
        let text: &'a str = self.text;
        Ok(&text[body_start..self.offset(self.i).saturating_sub(2).max(body_start)])
    }

    /// Reads the number that starts here: digits and dots, an optional exponent; letters, digits,
    /// `_` or `.` right after it make it malformed.
    fn number(&mut self) -> Result<(), ModelError> {
        let start = self.offset(self.i);
        let mut j = self.scan(self.i, |d| d.is_ascii_digit() || d == '.');
        if self.at(j).is_some_and(|e| e == 'e' || e == 'E') {
            let k = if self.at(j + 1).is_some_and(|s| s == '+' || s == '-') { j + 2 } else { j + 1 };
            if self.at(k).is_some_and(|d| d.is_ascii_digit()) {
                j = self.scan(k, |d| d.is_ascii_digit());
            }
        }
        let tail = self.scan(j, |d| d.is_ascii_alphanumeric() || d == '_' || d == '.');
        let end = self.offset(tail);
        let s = &self.text[start..end];
        let value = if tail > j { None } else { s.parse::<Real>().ok() };
        let Some(value) = value else {
            return Err(self.error(format!("malformed number `{s}`")));
        };
        self.push(Tok::Num(value), start, end);
        self.advance(tail - self.i);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn kinds(text: &str) -> Vec<Tok> {
        lex(text, "t.par").map(|l| l.tokens.into_iter().map(|t| t.tok).collect()).unwrap_or_default()
    }

    #[test]
    fn tokens_numbers_and_nested_comments() {
        assert_eq!(
            kinds("d = {0, 1.5e-1} (* a (* nested *) comment *)\n"),
            vec![
                Tok::Ident("d".into()),
                Tok::Punct('='),
                Tok::Punct('{'),
                Tok::Num(0.0),
                Tok::Punct(','),
                Tok::Num(0.15),
                Tok::Punct('}'),
                Tok::Newline,
            ]
        );
    }

    #[test]
    fn robot_name_from_a_comment() {
        let lexed = lex("(* Robotname = 'RX90' *)\nNL = 1", "t.par").ok();
        assert_eq!(lexed.and_then(|l| l.robot_name).as_deref(), Some("RX90"));
        assert_eq!(robot_name_in(" Robotname = \"\" "), None);
    }

    #[test]
    fn errors_carry_line_and_column() {
        let message = |text: &str| lex(text, "t.par").err().map(|e| e.to_string()).unwrap_or_default();
        assert_eq!(message("NL = 1\n  x = 2.5x"), "t.par: line 2, column 7: malformed number `2.5x`");
        assert_eq!(message("(* open\n"), "t.par: line 1, column 1: unterminated comment: `(*` is never closed by `*)`");
        assert_eq!(
            message("a = 1 *)"),
            "t.par: line 1, column 7: `*)` closes a comment that was never opened with `(*`"
        );
        assert_eq!(message("a = #"), "t.par: line 1, column 5: unexpected character `#`");
    }
}
