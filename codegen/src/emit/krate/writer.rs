//! The generated file, formatted piece by piece: each item, and each chunk of a function's
//! statements, goes through quote → syn → prettyplease on its own and is appended to the text, so
//! that the token streams and syntax trees alive at any time are those of one chunk, and memory
//! stays proportional to the output (the text itself) however large the functions grow.
//!
//! Pieces are formatted in the nesting they have in the file (inside `depth` modules), so the text
//! is byte for byte what formatting the whole file at once gives: prettyplease lays out every item
//! and every statement of a block from the start of its own line, independently of its neighbours.

use proc_macro2::TokenStream;
use quote::quote;

use super::emitter::ident;
use crate::CodegenError;
use crate::emit::rust::Program;

/// Statements formatted together (a few tens of kilobytes of text).
const CHUNK_STATEMENTS: usize = 256;

/// The marker statement that stands for a function's statements while its signature and result
/// expression are formatted.
const STATEMENTS_MARKER: &str = "__resgen_statements";

/// The marker item that stands for a module's items while its header is formatted.
const ITEMS_MARKER: &str = "__resgen_items";

/// The module the pieces are nested in while formatted.
const NEST: &str = "__resgen_nest";

/// The text of a generated file, built piece by piece.
pub(super) struct FileWriter {
    out: String,
    /// Number of modules enclosing the items written now.
    depth: usize,
    /// Text closing those modules, written by [`finish`](Self::finish).
    closing: String,
    /// Robot name (for errors).
    robot: String,
}

impl FileWriter {
    /// A file starting with `header`, for robot `robot`.
    pub fn new(header: String, robot: &str) -> Self {
        FileWriter { out: header, depth: 0, closing: String::new(), robot: robot.to_string() }
    }

    /// Formats `tokens` (a whole file) with prettyplease.
    fn format(&self, tokens: TokenStream) -> Result<String, CodegenError> {
        let file = syn::parse2::<syn::File>(tokens)
            .map_err(|e| CodegenError::Emit { robot: self.robot.clone(), message: e.to_string() })?;
        Ok(prettyplease::unparse(&file))
    }

    /// `tokens` wrapped in `levels` modules, formatted, with the first and last `levels + extra`
    /// lines removed: the text of `tokens` inside `levels` modules, without the first and last
    /// `extra` lines of its own.
    fn format_nested(&self, tokens: TokenStream, levels: usize, extra: usize) -> Result<String, CodegenError> {
        let nest = ident(NEST);
        let wrapped = (0..levels).fold(tokens, |inner, _| quote!(mod #nest { #inner }));
        let text = self.format(wrapped)?;
        Ok(strip_lines(&text, levels + extra).to_string())
    }

    /// Formats `tokens` (holding `marker!();` once) at the current depth and returns the text
    /// before and after the marker's line.
    fn split_at(&self, tokens: TokenStream, marker: &str) -> Result<(String, String), CodegenError> {
        let text = self.format_nested(tokens, self.depth, 0)?;
        let call = format!("{marker}!();\n");
        let missing = || CodegenError::Emit {
            robot: self.robot.clone(),
            message: format!("the formatted code lost the marker `{marker}`"),
        };
        let at = text.find(&call).ok_or_else(missing)?;
        let line_start = text[..at].rfind('\n').map_or(0, |i| i + 1);
        Ok((text[..line_start].to_string(), text[at + call.len()..].to_string()))
    }

    /// Appends `tokens`, a file's inner attributes and items, at the top of the file (depth 0).
    pub fn crate_root(&mut self, tokens: TokenStream) -> Result<(), CodegenError> {
        let text = self.format(tokens)?;
        self.out.push_str(&text);
        Ok(())
    }

    /// Opens a module: `head` is its attributes and `pub mod <name>`; the items written until
    /// [`finish`](Self::finish) go inside it.
    pub fn open_module(&mut self, head: TokenStream) -> Result<(), CodegenError> {
        let marker = ident(ITEMS_MARKER);
        let (before, after) = self.split_at(quote!(#head { #marker!(); }), ITEMS_MARKER)?;
        self.out.push_str(&before);
        self.closing = after + &self.closing;
        self.depth += 1;
        Ok(())
    }

    /// Appends `items`.
    pub fn items(&mut self, items: TokenStream) -> Result<(), CodegenError> {
        let text = self.format_nested(items, self.depth, 0)?;
        self.out.push_str(&text);
        Ok(())
    }

    /// Appends a function: `head` (attributes and signature), then a body with the statements of
    /// `program` followed by the result expression `result`.
    pub fn function(&mut self, head: TokenStream, program: &Program, result: TokenStream) -> Result<(), CodegenError> {
        let marker = ident(STATEMENTS_MARKER);
        let (before, after) = self.split_at(quote!(#head { #marker!(); #result }), STATEMENTS_MARKER)?;
        self.out.push_str(&before);
        let mut chunk = Vec::with_capacity(CHUNK_STATEMENTS);
        program.statements(|statement| -> Result<(), CodegenError> {
            chunk.push(statement);
            if chunk.len() == CHUNK_STATEMENTS {
                self.statements(std::mem::take(&mut chunk))?;
            }
            Ok(())
        })?;
        if !chunk.is_empty() {
            self.statements(chunk)?;
        }
        self.out.push_str(&after);
        Ok(())
    }

    /// Appends `statements` as they are in a function body at the current depth: they are
    /// formatted as the body of a function inside `depth` modules, without the wrapper's lines.
    fn statements(&mut self, statements: Vec<syn::Stmt>) -> Result<(), CodegenError> {
        let nest = ident(NEST);
        let mut f: syn::ItemFn = syn::parse_quote!(fn #nest() {});
        f.block.stmts = statements;
        let item = (0..self.depth).fold(syn::Item::Fn(f), |inner, _| {
            let mut m: syn::ItemMod = syn::parse_quote!(mod #nest {});
            m.content = Some((Default::default(), vec![inner]));
            syn::Item::Mod(m)
        });
        let file = syn::File { shebang: None, attrs: Vec::new(), items: vec![item] };
        let text = prettyplease::unparse(&file);
        self.out.push_str(strip_lines(&text, self.depth + 1));
        Ok(())
    }

    /// The complete text, with the modules opened by [`open_module`](Self::open_module) closed.
    pub fn finish(mut self) -> String {
        self.out.push_str(&self.closing);
        self.out
    }
}

/// `text` without its first `n` and last `n` lines.
fn strip_lines(text: &str, n: usize) -> &str {
    let mut start = 0;
    for _ in 0..n {
        start += text[start..].find('\n').map_or(text.len() - start, |i| i + 1);
    }
    let mut end = text.len();
    for _ in 0..n {
        // `end` is just past a newline (or the end); drop the line that ends there.
        let body = &text[start..end.saturating_sub(1).max(start)];
        end = body.rfind('\n').map_or(start, |i| start + i + 1);
    }
    &text[start..end]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn strip_lines_removes_the_wrapper() {
        assert_eq!(strip_lines("a {\n    x;\n}\n", 1), "    x;\n");
        assert_eq!(strip_lines("a {\n  b {\n    x;\n    y;\n  }\n}\n", 2), "    x;\n    y;\n");
        assert_eq!(strip_lines("x\n", 0), "x\n");
    }
}
