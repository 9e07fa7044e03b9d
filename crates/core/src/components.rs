//! Connected components by union-find, for the connectivity metric
//! `C(t) = rank(L)/(n − 1) = (n − components)/(n − 1)` (36).
use serde::{Deserialize, Serialize};

/// Disjoint sets over `0..n` with path halving and union by size.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct UnionFind {
    parent: Vec<u32>,
    size: Vec<u32>,
    components: usize,
}

impl UnionFind {
    /// `n` singletons.
    pub fn new(n: usize) -> Self {
        let mut uf = Self::default();
        uf.reset(n);
        uf
    }

    /// Back to `n` singletons, reusing the allocation.
    pub fn reset(&mut self, n: usize) {
        self.parent.clear();
        self.parent.extend(0..n as u32);
        self.size.clear();
        self.size.resize(n, 1);
        self.components = n;
    }

    /// The representative of `x`'s set.
    pub fn find(&mut self, mut x: usize) -> usize {
        while self.parent[x] as usize != x {
            let grand = self.parent[self.parent[x] as usize];
            self.parent[x] = grand;
            x = grand as usize;
        }
        x
    }

    /// Joins the sets of `a` and `b`.
    pub fn union(&mut self, a: usize, b: usize) {
        let (ra, rb) = (self.find(a), self.find(b));
        if ra == rb {
            return;
        }
        let (big, small) = if self.size[ra] >= self.size[rb] { (ra, rb) } else { (rb, ra) };
        self.parent[small] = big as u32;
        self.size[big] += self.size[small];
        self.components -= 1;
    }

    /// Number of disjoint sets.
    pub fn components(&self) -> usize {
        self.components
    }
}

/// `C = (n − components)/(n − 1)`; a network of one sensor (or none) counts as connected.
pub fn connectivity(n: usize, components: usize) -> f64 {
    if n <= 1 {
        1.0
    } else {
        (n - components) as f64 / (n - 1) as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn components_match_a_graph_search(n in 1usize..60, edges in proptest::collection::vec((0usize..60, 0usize..60), 0..80)) {
            let edges: Vec<_> = edges.into_iter().filter(|&(a, b)| a < n && b < n).collect();
            let mut uf = UnionFind::new(n);
            for &(a, b) in &edges { uf.union(a, b); }
            // Reference: depth-first search over an adjacency list.
            let mut adj = vec![Vec::new(); n];
            for &(a, b) in &edges { adj[a].push(b); adj[b].push(a); }
            let mut seen = vec![false; n];
            let mut comps = 0;
            for s in 0..n {
                if seen[s] { continue; }
                comps += 1;
                let mut stack = vec![s];
                seen[s] = true;
                while let Some(v) = stack.pop() {
                    for &w in &adj[v] { if !seen[w] { seen[w] = true; stack.push(w); } }
                }
            }
            prop_assert_eq!(uf.components(), comps);
        }
    }

    #[test]
    fn connectivity_of_path_and_isolated() {
        assert_eq!(connectivity(5, 1), 1.0);
        assert_eq!(connectivity(5, 5), 0.0);
        assert_eq!(connectivity(1, 1), 1.0);
    }
}
