//! The memo table of the hash-consed graph: an open-addressing set of node ids, hashed and
//! compared by the nodes they name. It stores 4 bytes per slot (a `HashMap<Node, ExprId>` stores
//! 24 and more), so that the table is a small part of the graph's memory however large it grows.

use super::graph::{ExprId, Node, graph_id};

/// An empty slot.
const EMPTY: u32 = u32::MAX;

/// The set of interned node ids (see the [module docs](self)).
#[derive(Clone, Debug, Default)]
pub(super) struct Memo {
    /// Power-of-two many slots (or none), at most three quarters full.
    slots: Vec<u32>,
    /// Ids stored.
    len: usize,
}

/// A well-mixed 64-bit hash of a node (deterministic: the table's layout never shows in the
/// graph, but reproducible runs are easier to reason about).
fn hash(n: &Node) -> u64 {
    let (tag, a, b): (u64, u64, u64) = match *n {
        Node::Const(bits) => (1, bits, 0),
        Node::Var(v) => (2, u64::from(v.0), 0),
        Node::Sin(v) => (3, u64::from(v.0), 0),
        Node::Cos(v) => (4, u64::from(v.0), 0),
        Node::Add(x, y) => (5, x.index() as u64, y.index() as u64),
        Node::Mul(x, y) => (6, x.index() as u64, y.index() as u64),
        Node::Neg(x) => (7, x.index() as u64, 0),
    };
    let mix = |mut z: u64| {
        // SplitMix64's finalizer.
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    };
    mix(mix(mix(tag ^ a.rotate_left(8)) ^ b) ^ tag)
}

impl Memo {
    /// Number of ids stored.
    pub fn len(&self) -> usize {
        self.len
    }

    /// The id of the node equal to `n` among `nodes`, if stored.
    pub fn get(&self, nodes: &[Node], n: &Node) -> Option<ExprId> {
        if self.slots.is_empty() {
            return None;
        }
        let mask = self.slots.len() - 1;
        let mut i = hash(n) as usize & mask;
        loop {
            match self.slots[i] {
                EMPTY => return None,
                id if nodes[id as usize] == *n => return Some(graph_id(id as usize)),
                _ => i = (i + 1) & mask,
            }
        }
    }

    /// Stores `id` (not stored yet), whose node is `nodes[id]`.
    pub fn insert(&mut self, nodes: &[Node], id: ExprId) {
        if (self.len + 1) * 4 > self.slots.len() * 3 {
            self.grow(nodes, (self.len + 1) * 2);
        }
        self.place(&nodes[id.index()], id.index() as u32);
        self.len += 1;
    }

    fn place(&mut self, n: &Node, id: u32) {
        let mask = self.slots.len() - 1;
        let mut i = hash(n) as usize & mask;
        while self.slots[i] != EMPTY {
            i = (i + 1) & mask;
        }
        self.slots[i] = id;
    }

    /// Rehashes into at least `capacity` slots.
    fn grow(&mut self, nodes: &[Node], capacity: usize) {
        let old = std::mem::replace(&mut self.slots, vec![EMPTY; capacity.next_power_of_two().max(16)]);
        for id in old.into_iter().filter(|&id| id != EMPTY) {
            self.place(&nodes[id as usize], id);
        }
    }

    /// A table holding every node of `nodes` (in which equal nodes do not repeat).
    pub fn rebuild(nodes: &[Node]) -> Memo {
        let mut m = Memo::default();
        m.grow(nodes, nodes.len() * 2);
        for (i, n) in nodes.iter().enumerate() {
            m.place(n, i as u32);
        }
        m.len = nodes.len();
        m
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ir::VarId;

    #[test]
    fn every_stored_node_is_found_across_growth_and_rebuild() {
        let nodes: Vec<Node> = (0..5000u32)
            .map(|i| match i % 3 {
                0 => Node::Const(u64::from(i)),
                1 => Node::Var(VarId(i)),
                _ => Node::Add(graph_id(i as usize / 2), graph_id(i as usize / 3)),
            })
            .collect();
        let mut m = Memo::default();
        for i in 0..nodes.len() {
            assert_eq!(m.get(&nodes, &nodes[i]), None);
            m.insert(&nodes, graph_id(i));
        }
        let rebuilt = Memo::rebuild(&nodes);
        for table in [&m, &rebuilt] {
            assert_eq!(table.len(), nodes.len());
            assert!(table.slots.len() * 3 >= table.len() * 4);
            for (i, n) in nodes.iter().enumerate() {
                assert_eq!(table.get(&nodes, n), Some(graph_id(i)));
            }
            assert_eq!(table.get(&nodes, &Node::Sin(VarId(1))), None);
        }
    }
}
