//! The expression graph: a hash-consed DAG of scalar expressions in the joint variables.
//!
//! Nodes live in one arena ([`Graph`]) and refer to their children by [`ExprId`]; a child always
//! has a smaller id than its parent (egg's `RecExpr` invariant), so the node vector in id order
//! *is* an evaluation schedule. Every node is created through a smart constructor that folds
//! constants, propagates 0/1/−1, pulls negations outward and orders the operands of commutative
//! operators, then looks the node up in a memo table: structurally equal expressions get the same
//! id, which is common-subexpression elimination by construction.
//!
//! The sine and cosine of a variable are atoms ([`Node::Sin`], [`Node::Cos`]) so that every joint
//! angle's trigonometric functions are computed once and shared.

mod graph;
mod memo;

pub(crate) use graph::graph_id;
pub use graph::{ExprId, Graph, Node, VarId};
