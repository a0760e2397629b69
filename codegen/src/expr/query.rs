//! Structural queries on the arena (free symbols, reachability, DAG size) and the check of
//! the canonical-form invariants.

use super::*;

impl Arena {
    /// Whether symbol `s` occurs in `e`.
    pub fn contains(&self, e: Id, s: Sym) -> bool {
        let w = s.index() / 64;
        self.free[e.index()]
            .get(w)
            .is_some_and(|bits| bits & (1 << (s.index() % 64)) != 0)
    }

    /// The free symbols of `e`, ascending.
    pub fn free_syms(&self, e: Id) -> Vec<Sym> {
        let mut out = Vec::new();
        for (w, bits) in self.free[e.index()].iter().enumerate() {
            for b in 0..64 {
                if bits & (1 << b) != 0 {
                    out.push(Sym((w * 64 + b) as u32));
                }
            }
        }
        out
    }

    /// All nodes reachable from `roots`, ascending (a topological order).
    pub fn reachable(&self, roots: &[Id]) -> Vec<Id> {
        // A bitset and a sort of what was visited: the cost follows the subgraph, not the
        // arena (callers ask for small subgraphs of large arenas many times).
        let mut seen = vec![0u64; self.nodes.len().div_ceil(64)];
        let mut out = Vec::new();
        let mut stack: Vec<Id> = roots.to_vec();
        while let Some(id) = stack.pop() {
            let (w, bit) = (id.index() / 64, 1u64 << (id.index() % 64));
            if seen[w] & bit != 0 {
                continue;
            }
            seen[w] |= bit;
            out.push(id);
            stack.extend_from_slice(self.node(id).children());
        }
        out.sort_unstable();
        out
    }

    /// Number of distinct nodes reachable from `roots` (the size of the shared DAG).
    pub fn dag_size(&self, roots: &[Id]) -> usize {
        self.reachable(roots).len()
    }

    /// Checks the arena's invariants; returns the first violation found.
    pub fn check(&self) -> Result<(), String> {
        for (i, n) in self.nodes.iter().enumerate() {
            let id = Id(i as u32);
            if self.memo.get(n) != Some(&id) {
                return Err(format!(
                    "node {i} is not in the memo table under its own id"
                ));
            }
            for c in n.children() {
                if c.index() >= i {
                    return Err(format!("node {i} has child {} created after it", c.index()));
                }
            }
            match n {
                Node::Add(xs) | Node::Mul(xs) => {
                    if xs.len() < 2 {
                        return Err(format!("node {i}: n-ary node with {} operands", xs.len()));
                    }
                    let is_add = matches!(n, Node::Add(_));
                    for (k, x) in xs.iter().enumerate() {
                        let child = self.node(*x);
                        if matches!(child, Node::Const(_)) && k != 0 {
                            return Err(format!("node {i}: constant operand not first"));
                        }
                        if is_add && matches!(child, Node::Add(_)) {
                            return Err(format!("node {i}: nested sum"));
                        }
                        if !is_add && matches!(child, Node::Mul(_)) {
                            return Err(format!("node {i}: nested product"));
                        }
                    }
                    let rest = if matches!(self.node(xs[0]), Node::Const(_)) {
                        &xs[1..]
                    } else {
                        &xs[..]
                    };
                    if rest.windows(2).any(|w| w[0] >= w[1]) {
                        return Err(format!("node {i}: operands not sorted or not unique"));
                    }
                }
                Node::Pow(b, k) => {
                    if *k == 0 || *k == 1 {
                        return Err(format!("node {i}: power with exponent {k}"));
                    }
                    if matches!(self.node(*b), Node::Const(_) | Node::Mul(_) | Node::Pow(..)) {
                        return Err(format!("node {i}: power of a constant, product or power"));
                    }
                }
                _ => {}
            }
        }
        Ok(())
    }
}
