//! Dependency graphs of a system: strongly connected components (Tarjan) order the units and
//! find algebraic loops, as OMSimulator does.

/// A directed graph on nodes `0..n`.
#[derive(Debug, Clone, Default)]
pub struct Graph {
    edges: Vec<Vec<usize>>,
}

impl Graph {
    pub fn new(n: usize) -> Graph {
        Graph {
            edges: vec![Vec::new(); n],
        }
    }

    pub fn len(&self) -> usize {
        self.edges.len()
    }

    pub fn is_empty(&self) -> bool {
        self.edges.is_empty()
    }

    /// Adds the edge `from → to` (once).
    pub fn edge(&mut self, from: usize, to: usize) {
        if !self.edges[from].contains(&to) {
            self.edges[from].push(to);
        }
    }

    /// Whether `from → to` is an edge.
    pub fn has_edge(&self, from: usize, to: usize) -> bool {
        self.edges[from].contains(&to)
    }

    /// The strongly connected components in topological order (a component comes before every
    /// component it has an edge to), each listed in ascending node order. Tarjan's algorithm,
    /// iterative, so a large graph cannot overflow the stack.
    pub fn components(&self) -> Vec<Vec<usize>> {
        const NONE: usize = usize::MAX;
        let n = self.len();
        let (mut index, mut low) = (vec![NONE; n], vec![0; n]);
        let mut on_stack = vec![false; n];
        let (mut stack, mut out) = (Vec::new(), Vec::new());
        let mut next = 0;
        for root in 0..n {
            if index[root] != NONE {
                continue;
            }
            // (node, position in its edge list)
            let mut work = vec![(root, 0usize)];
            index[root] = next;
            low[root] = next;
            next += 1;
            stack.push(root);
            on_stack[root] = true;
            while let Some(&mut (v, ref mut pos)) = work.last_mut() {
                if let Some(&w) = self.edges[v].get(*pos) {
                    *pos += 1;
                    if index[w] == NONE {
                        index[w] = next;
                        low[w] = next;
                        next += 1;
                        stack.push(w);
                        on_stack[w] = true;
                        work.push((w, 0));
                    } else if on_stack[w] {
                        low[v] = low[v].min(index[w]);
                    }
                    continue;
                }
                work.pop();
                if let Some(&(parent, _)) = work.last() {
                    low[parent] = low[parent].min(low[v]);
                }
                if low[v] == index[v] {
                    let mut component = Vec::new();
                    while let Some(w) = stack.pop() {
                        on_stack[w] = false;
                        component.push(w);
                        if w == v {
                            break;
                        }
                    }
                    component.sort_unstable();
                    out.push(component);
                }
            }
        }
        // Tarjan emits a component after every component it reaches: reverse for topological.
        out.reverse();
        out
    }

    /// The components in a topological order that otherwise keeps node order: of the
    /// components whose predecessors are all placed, the one with the smallest node comes
    /// next (Kahn's algorithm on the condensation). Unconnected nodes stay in their order.
    pub fn ordered_components(&self) -> Vec<Vec<usize>> {
        let comps = self.components();
        let mut of = vec![0; self.len()];
        for (c, nodes) in comps.iter().enumerate() {
            for &n in nodes {
                of[n] = c;
            }
        }
        let mut succ: Vec<Vec<usize>> = vec![Vec::new(); comps.len()];
        let mut preds = vec![0usize; comps.len()];
        for (v, edges) in self.edges.iter().enumerate() {
            for &w in edges {
                let (a, b) = (of[v], of[w]);
                if a != b && !succ[a].contains(&b) {
                    succ[a].push(b);
                    preds[b] += 1;
                }
            }
        }
        let mut ready: std::collections::BTreeSet<(usize, usize)> = (0..comps.len())
            .filter(|&c| preds[c] == 0)
            .map(|c| (comps[c][0], c))
            .collect();
        let mut out = Vec::with_capacity(comps.len());
        while let Some((key, c)) = ready.iter().next().copied() {
            ready.remove(&(key, c));
            for &d in &succ[c] {
                preds[d] -= 1;
                if preds[d] == 0 {
                    ready.insert((comps[d][0], d));
                }
            }
            out.push(comps[c].clone());
        }
        out
    }

    /// The components that are cycles: more than one node, or a node with an edge to itself.
    pub fn cycles(&self) -> Vec<Vec<usize>> {
        self.components()
            .into_iter()
            .filter(|c| c.len() > 1 || self.has_edge(c[0], c[0]))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn graph(n: usize, edges: &[(usize, usize)]) -> Graph {
        let mut g = Graph::new(n);
        for &(a, b) in edges {
            g.edge(a, b);
        }
        g
    }

    #[test]
    fn a_chain_comes_out_in_its_order_whatever_the_numbering() {
        let g = graph(4, &[(2, 0), (0, 3), (3, 1)]);
        assert_eq!(g.components(), [vec![2], vec![0], vec![3], vec![1]]);
        assert!(g.cycles().is_empty());
    }

    #[test]
    fn cycles_are_found_and_ordered_between_what_feeds_them_and_what_they_feed() {
        // 0 → {1, 2, 3 cycle} → 4, and a separate self-loop on 5.
        let g = graph(6, &[(0, 1), (1, 2), (2, 3), (3, 1), (3, 4), (5, 5)]);
        let c = g.components();
        let pos = |n: usize| c.iter().position(|k| k.contains(&n)).unwrap();
        assert!(c.contains(&vec![1, 2, 3]), "{c:?}");
        assert!(pos(0) < pos(1) && pos(1) < pos(4), "{c:?}");
        let mut cycles = g.cycles();
        cycles.sort();
        assert_eq!(cycles, [vec![1, 2, 3], vec![5]]);
    }

    #[test]
    fn the_ordered_components_keep_node_order_where_the_edges_allow() {
        // No edges: as numbered. 3 → 1: 1 waits for 3; 2, free, keeps its place before 3.
        assert_eq!(
            graph(3, &[]).ordered_components(),
            [vec![0], vec![1], vec![2]]
        );
        assert_eq!(
            graph(4, &[(3, 1)]).ordered_components(),
            [vec![0], vec![2], vec![3], vec![1]]
        );
        // A cycle {1, 2} fed by 3 comes after it.
        assert_eq!(
            graph(4, &[(1, 2), (2, 1), (3, 1)]).ordered_components(),
            [vec![0], vec![3], vec![1, 2]]
        );
    }

    #[test]
    fn a_long_chain_does_not_overflow_the_stack() {
        let n = 200_000;
        let mut g = Graph::new(n);
        for i in 0..n - 1 {
            g.edge(i, i + 1);
        }
        g.edge(n - 1, 0);
        assert_eq!(g.cycles().len(), 1);
        assert_eq!(g.cycles()[0].len(), n);
    }
}
