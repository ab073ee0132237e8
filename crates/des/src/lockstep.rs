//! The breadth-first search over product nodes with shortest traces that the lockstep
//! comparisons of this workspace share: a node is a tuple of states explored together (an
//! automaton and a team of its projections, two automata in lockstep, a closed loop and its
//! decentralized twin), the search stops at the first node where the sides disagree, and the
//! witness is a shortest string to it (MATH.md 2.5, "overall exact decision"; the direct test of
//! the paper's Theorem 1).
//!
//! The search owns the visited set, the order of the nodes and their parent walk; a caller owns
//! only what a node is and what its successors are ([`Expand`]). The result does not depend on
//! how the visited set is kept ([`Seen`]: hashed by default, or a caller's dense index).
//!
//! Nodes are expanded in the order they were met, so the first disagreement found is at a node of
//! least depth, and among those the first met: the same witness on every run.

use std::hash::Hash;

use rustc_hash::FxHashMap;

/// A visited set over search nodes: [`Seen::insert`] says whether the node is new. The search
/// numbers the nodes itself; a set only tells new from old.
pub trait Seen<N> {
    /// Records `node`; whether it was not there before.
    fn insert(&mut self, node: &N) -> bool;
}

/// The default visited set: the nodes hashed exactly.
#[derive(Debug)]
pub struct Hashed<N>(rustc_hash::FxHashSet<N>);

impl<N> Default for Hashed<N> {
    fn default() -> Self {
        Self(rustc_hash::FxHashSet::default())
    }
}

impl<N: Clone + Eq + Hash> Seen<N> for Hashed<N> {
    fn insert(&mut self, node: &N) -> bool {
        if self.0.contains(node) {
            false
        } else {
            self.0.insert(node.clone());
            true
        }
    }
}

/// What expanding one node found: its successors went to the sink; `Stop(found)` ends the
/// search at this node with a disagreement (the successors pushed before it are kept in the
/// count, not explored).
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Step<F> {
    /// The node agrees; go on.
    Go,
    /// The node disagrees: stop with this finding (the event on which the sides part is the
    /// finding's to say; the trace ends at the node).
    Stop(F),
}

/// The successors of a node and the disagreements at it: the one thing a search's caller writes.
pub trait Expand {
    /// A node of the search.
    type Node: Clone;
    /// What labels an edge (an event).
    type Label: Clone;
    /// What a disagreement reports.
    type Found;
    /// Expands `node`: every successor as `push(label, successor)`, in a fixed order, and
    /// [`Step::Stop`] when the node is a disagreement.
    fn expand(
        &mut self,
        node: &Self::Node,
        push: &mut dyn FnMut(Self::Label, Self::Node),
    ) -> Step<Self::Found>;
}

/// How a search ended.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum End<N, L, F> {
    /// Every reachable node was expanded without a disagreement.
    Agrees,
    /// The first disagreement: the labels from a root to `node`, the node, and the finding.
    Differs {
        /// The labels on a shortest path from a root to `node`.
        trace: Vec<L>,
        /// The root the trace starts from.
        root: N,
        /// The node that disagrees.
        node: N,
        /// What [`Expand::expand`] reported there.
        found: F,
    },
    /// The node budget ran out before either: the number of nodes met.
    Budget(u64),
}

/// The result of a search: how it ended, and the nodes and edges it went through.
#[derive(Clone, Debug)]
pub struct Outcome<N, L, F> {
    /// How the search ended.
    pub end: End<N, L, F>,
    /// Nodes met (roots included).
    pub nodes: u64,
    /// Edges from the nodes expanded (to new nodes and to nodes met before).
    pub edges: u64,
    /// With [`Search::keep_nodes`], every node met, in the order met (when the search agrees:
    /// the reachable nodes, a relation closed under the lockstep).
    pub kept: Vec<N>,
}

/// A breadth-first search over the nodes [`Expand`] defines, from a set of roots.
#[derive(Debug)]
pub struct Search<S> {
    seen: S,
    max_nodes: Option<u64>,
    keep: bool,
}

impl<N: Clone + Eq + Hash> Default for Search<Hashed<N>> {
    fn default() -> Self {
        Self::with_seen(Hashed::default())
    }
}

impl<S> Search<S> {
    /// A search over the visited set `seen` (empty), without a budget.
    pub fn with_seen(seen: S) -> Self {
        Self {
            seen,
            max_nodes: None,
            keep: false,
        }
    }

    /// Stops with [`End::Budget`] once more than `max` nodes are met (`None`: no bound).
    pub fn max_nodes(mut self, max: Option<u64>) -> Self {
        self.max_nodes = max;
        self
    }

    /// Returns every node met in [`Outcome::kept`].
    pub fn keep_nodes(mut self) -> Self {
        self.keep = true;
        self
    }

    /// Runs the search from `roots` (repeats are met once).
    pub fn run<E>(
        mut self,
        expand: &mut E,
        roots: impl IntoIterator<Item = E::Node>,
    ) -> Outcome<E::Node, E::Label, E::Found>
    where
        E: Expand,
        S: Seen<E::Node>,
    {
        // Node i's parent and the label from it (u32::MAX: a root).
        let mut nodes: Vec<E::Node> = Vec::new();
        let mut parent: Vec<(u32, Option<E::Label>)> = Vec::new();
        let over = |n: usize, max: Option<u64>| max.is_some_and(|m| n as u64 > m);
        for r in roots {
            if self.seen.insert(&r) {
                nodes.push(r);
                parent.push((u32::MAX, None));
                if over(nodes.len(), self.max_nodes) {
                    return self.finish(End::Budget(nodes.len() as u64), nodes, 0);
                }
            }
        }
        let mut edges = 0u64;
        let mut next: Vec<(E::Label, E::Node)> = Vec::new();
        let mut i = 0;
        while i < nodes.len() {
            next.clear();
            let step = expand.expand(&nodes[i], &mut |l, n| next.push((l, n)));
            edges += next.len() as u64;
            if let Step::Stop(found) = step {
                let (trace, root) = walk(&nodes, &parent, i);
                let node = nodes[i].clone();
                return self.finish(
                    End::Differs {
                        trace,
                        root,
                        node,
                        found,
                    },
                    nodes,
                    edges,
                );
            }
            for (l, n) in next.drain(..) {
                if self.seen.insert(&n) {
                    nodes.push(n);
                    parent.push((i as u32, Some(l)));
                    if over(nodes.len(), self.max_nodes) {
                        let met = nodes.len() as u64;
                        return self.finish(End::Budget(met), nodes, edges);
                    }
                }
            }
            i += 1;
        }
        self.finish(End::Agrees, nodes, edges)
    }

    fn finish<N, L, F>(self, end: End<N, L, F>, nodes: Vec<N>, edges: u64) -> Outcome<N, L, F> {
        Outcome {
            end,
            nodes: nodes.len() as u64,
            edges,
            kept: if self.keep { nodes } else { Vec::new() },
        }
    }
}

/// The labels on the tree path from a root to node `i`, and that root.
fn walk<N: Clone, L: Clone>(nodes: &[N], parent: &[(u32, Option<L>)], mut i: usize) -> (Vec<L>, N) {
    let mut trace = Vec::new();
    while let (p, Some(l)) = &parent[i] {
        trace.push(l.clone());
        i = *p as usize;
    }
    trace.reverse();
    (trace, nodes[i].clone())
}

/// A dense visited set over pairs `(a, b)` with `a < width_a` and `b < width_b`: a bit per pair
/// when the product fits `max_bits`, hashed otherwise.
#[derive(Debug)]
pub enum PairSeen {
    /// A bit per pair.
    Dense {
        /// The range of the second component.
        width: u64,
        /// The bits.
        bits: Vec<u64>,
    },
    /// The pairs hashed.
    Sparse(rustc_hash::FxHashSet<(u32, u32)>),
}

impl PairSeen {
    /// A set over `width_a x width_b` pairs, dense when that is at most `max_bits` bits.
    pub fn new(width_a: usize, width_b: usize, max_bits: u64) -> Self {
        let total = width_a as u64 * width_b as u64;
        if total <= max_bits {
            PairSeen::Dense {
                width: width_b as u64,
                bits: vec![0; total.div_ceil(64) as usize],
            }
        } else {
            PairSeen::Sparse(Default::default())
        }
    }
}

impl Seen<(u32, u32)> for PairSeen {
    fn insert(&mut self, &(a, b): &(u32, u32)) -> bool {
        match self {
            PairSeen::Dense { width, bits } => {
                let i = u64::from(a) * *width + u64::from(b);
                let (w, m) = ((i / 64) as usize, 1u64 << (i % 64));
                let new = bits[w] & m == 0;
                bits[w] |= m;
                new
            }
            PairSeen::Sparse(set) => set.insert((a, b)),
        }
    }
}

/// Interned sets of states, for searches whose nodes hold subsets (projections built on the
/// fly by subset construction): a set's id is its index, the same set always gets the same id.
#[derive(Debug, Default)]
pub struct SetStore {
    ids: FxHashMap<Box<[u32]>, u32>,
    sets: Vec<Box<[u32]>>,
}

impl SetStore {
    /// The id of `set` (sorted, without duplicates), interning it when it is new.
    pub fn intern(&mut self, set: &[u32]) -> u32 {
        if let Some(&id) = self.ids.get(set) {
            return id;
        }
        let id = self.sets.len() as u32;
        let boxed: Box<[u32]> = set.into();
        self.sets.push(boxed.clone());
        self.ids.insert(boxed, id);
        id
    }

    /// The members of set `id`.
    pub fn members(&self, id: u32) -> &[u32] {
        &self.sets[id as usize]
    }

    /// The number of sets interned.
    pub fn len(&self) -> usize {
        self.sets.len()
    }

    /// Whether no set is interned.
    pub fn is_empty(&self) -> bool {
        self.sets.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Counting modulo `m` and modulo `n` in lockstep on `+1`: they part where exactly one of
    /// them is at zero.
    struct Mods(u32, u32);

    impl Expand for Mods {
        type Node = (u32, u32);
        type Label = char;
        type Found = (u32, u32);
        fn expand(
            &mut self,
            &(a, b): &(u32, u32),
            push: &mut dyn FnMut(char, (u32, u32)),
        ) -> Step<(u32, u32)> {
            if (a == 0) != (b == 0) {
                return Step::Stop((a, b));
            }
            push('+', ((a + 1) % self.0, (b + 1) % self.1));
            push('=', (a, b));
            Step::Go
        }
    }

    #[test]
    fn the_first_disagreement_is_at_least_depth_with_its_trace() {
        let out = Search::default().run(&mut Mods(3, 5), [(0, 0)]);
        assert_eq!(
            out.end,
            End::Differs {
                trace: vec!['+'; 3],
                root: (0, 0),
                node: (0, 3),
                found: (0, 3),
            }
        );
        assert_eq!(out.nodes, 4);
        // Three nodes expanded, two edges each.
        assert_eq!(out.edges, 6);
    }

    #[test]
    fn equal_counters_agree_and_every_node_is_kept_once() {
        let out = Search::default()
            .keep_nodes()
            .run(&mut Mods(4, 4), [(0, 0), (2, 2), (0, 0)]);
        assert_eq!(out.end, End::Agrees);
        assert_eq!(out.nodes, 4);
        assert_eq!(out.kept, vec![(0, 0), (2, 2), (1, 1), (3, 3)]);
        assert_eq!(out.edges, 8);
    }

    #[test]
    fn a_dense_pair_set_gives_the_hashed_result() {
        let dense = Search::with_seen(PairSeen::new(3, 5, 64)).run(&mut Mods(3, 5), [(0, 0)]);
        let sparse = Search::with_seen(PairSeen::new(3, 5, 0)).run(&mut Mods(3, 5), [(0, 0)]);
        assert!(matches!(PairSeen::new(3, 5, 64), PairSeen::Dense { .. }));
        assert_eq!(dense.end, sparse.end);
        assert_eq!(dense.nodes, sparse.nodes);
    }

    #[test]
    fn the_budget_ends_the_search_with_the_nodes_met() {
        let out = Search::default()
            .max_nodes(Some(2))
            .run(&mut Mods(7, 7), [(0, 0)]);
        assert_eq!(out.end, End::Budget(3));
    }

    #[test]
    fn a_set_keeps_its_id() {
        let mut s = SetStore::default();
        let a = s.intern(&[1, 2, 3]);
        let b = s.intern(&[4]);
        assert_eq!(s.intern(&[1, 2, 3]), a);
        assert_ne!(a, b);
        assert_eq!(s.members(b), &[4]);
        assert_eq!(s.len(), 2);
    }
}
