//! The state shared by the emitters of one crate (the derivation, the operation counts of the
//! functions emitted so far, the file being written) and the nalgebra literals they build from a
//! function's outputs.

use proc_macro2::{Ident, Span, TokenStream};
use quote::quote;

use super::OpTable;
use super::writer::FileWriter;
use crate::CodegenError;
use crate::emit::rust::{Program, float_lit};
use crate::ir::{ExprId, Graph, VarId};
use crate::model::sym::STransform;
use crate::model::{Derivation, SJacobian};

/// An identifier (the callers pass valid ones: fixed names, or names with a numeric suffix).
pub(super) fn ident(s: &str) -> Ident {
    Ident::new(s, Span::call_site())
}

/// One crate's derivation, the operation counts of the functions emitted so far, and the text.
pub(super) struct Ctx<'a> {
    /// The derivation every function body is scheduled from.
    pub d: &'a Derivation,
    /// Operation counts of the functions emitted so far.
    pub ops: OpTable,
    /// The file, written as the functions are emitted.
    pub w: FileWriter,
}

impl Ctx<'_> {
    /// The variables of the named input arrays (`q`, `qd`, `qdd`, `point`).
    fn inputs(&self, arrays: &[&str]) -> Vec<(Ident, Vec<VarId>)> {
        arrays
            .iter()
            .map(|a| {
                let vars = match *a {
                    "q" => self.d.q.clone(),
                    "qd" => self.d.qd.clone(),
                    "qdd" => self.d.qdd.clone(),
                    _ => self.d.point.to_vec(),
                };
                (ident(a), vars)
            })
            .collect()
    }

    /// Writes function `name`: `head` (attributes and signature), then the straight-line body
    /// computing `outputs` from the input `arrays`, ending in `result` of the output expressions.
    /// Records its operation count under `name`.
    ///
    /// # Errors
    /// [`CodegenError::Emit`] when the emitted tokens do not parse (a bug in the emitter).
    pub fn function(
        &mut self,
        name: &str,
        head: TokenStream,
        outputs: &[ExprId],
        arrays: &[&str],
        result: impl FnOnce(&[TokenStream]) -> TokenStream,
    ) -> Result<(), CodegenError> {
        let d = self.d;
        let inputs = self.inputs(arrays);
        self.function_of(&d.graph, &inputs, name, head, outputs, result)
    }

    /// As [`function`](Self::function) for `outputs` of another graph `graph` (the elastic
    /// derivation's), whose input arrays are given with their variables.
    ///
    /// # Errors
    /// [`CodegenError::Emit`] when the emitted tokens do not parse (a bug in the emitter).
    pub fn function_of(
        &mut self,
        graph: &Graph,
        inputs: &[(Ident, Vec<VarId>)],
        name: &str,
        head: TokenStream,
        outputs: &[ExprId],
        result: impl FnOnce(&[TokenStream]) -> TokenStream,
    ) -> Result<(), CodegenError> {
        let program = Program::new(graph, outputs, inputs);
        self.ops.push((name.to_string(), program.ops));
        let result = result(&program.outputs());
        self.w.function(head, &program, result)
    }
}

/// `SMatrix` literal from row-major entries.
pub(super) fn matrix_expr(rows: usize, cols: usize, entries: &[TokenStream]) -> TokenStream {
    let columns = (0..cols).map(|c| {
        let col = (0..rows).map(|r| &entries[r * cols + c]);
        quote!([#(#col),*])
    });
    quote!(SMatrix::from_array_storage(ArrayStorage([#(#columns),*])))
}

/// `SVector` literal from its entries.
pub(super) fn vector_expr(entries: &[TokenStream]) -> TokenStream {
    quote!(SVector::from_array_storage(ArrayStorage([[#(#entries),*]])))
}

/// The 12 outputs of a pose: rotation row-major, then translation.
pub(super) fn pose_outputs(x: &STransform) -> Vec<ExprId> {
    x.rot.iter().flatten().chain(x.trans.iter()).copied().collect()
}

/// Matrix4 from 12 outputs (rotation row-major, then translation).
pub(super) fn pose_expr(o: &[TokenStream]) -> TokenStream {
    let (z, one) = (float_lit(0.0), float_lit(1.0));
    let rows = [
        [o[0].clone(), o[1].clone(), o[2].clone(), o[9].clone()],
        [o[3].clone(), o[4].clone(), o[5].clone(), o[10].clone()],
        [o[6].clone(), o[7].clone(), o[8].clone(), o[11].clone()],
        [z.clone(), z.clone(), z, one],
    ];
    let flat: Vec<TokenStream> = rows.into_iter().flatten().collect();
    matrix_expr(4, 4, &flat)
}

/// The outputs of a Jacobian, column-major.
pub(super) fn jacobian_outputs(j: &SJacobian) -> Vec<ExprId> {
    j.iter().flatten().copied().collect()
}

/// Jacobian `SMatrix<6, N>` from column-major outputs.
pub(super) fn jacobian_expr(n: usize, o: &[TokenStream]) -> TokenStream {
    let columns = (0..n).map(|c| {
        let col = &o[c * 6..c * 6 + 6];
        quote!([#(#col),*])
    });
    quote!(SMatrix::from_array_storage(ArrayStorage([#(#columns),*])))
}
