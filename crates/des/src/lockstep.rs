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
//!
//! [`Search::run`] expands the nodes one by one ([`Expand`]); [`Search::run_rounds`] expands
//! rounds of consecutive nodes in parallel on the current rayon pool ([`ExpandShared`]) and
//! merges their successors into the visited set one after the other in that order, so its
//! outcome is the one-by-one search's for any thread count. The parallel runner lives here, not
//! in `checker`, because it shares the visited set, the budget and the parent walk of the
//! sequential one (a private `Tree`); `checker` is for explored models of packed states.
//!
//! The searches on it: `des`'s decomposition test (`decompose`: the direct test, its relation,
//! the separating strings of DC4, the lift of DC3's witness), language inclusion
//! (`language::is_included`), bisimulation of deterministic automata (`bisim`),
//! controllability (`control::is_controllable`), and `formation::split`'s direct test of `K_C'`
//! (in rounds). `language::languages_equal` keeps a loop of its own on [`PairSeen`]: it ends a
//! level before it reports a difference, so that ties go to the left operand. `checker::lockstep`, the closed-loop
//! lockstep of obligation 5, is not: it is a model explored by the engine's parallel search
//! (its packed states, bitmap visited set, memory budget and distributed runs), whose parent
//! walk is the engine's counterexample path.

use std::hash::Hash;
use std::marker::PhantomData;

use rustc_hash::FxHashMap;

use crate::id::StateId;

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

/// The types a [`FromFn`] expands over, held by none of its values.
type Types<N, L, F> = fn() -> (N, L, F);

/// An [`Expand`] written as a closure, made by [`from_fn`].
pub struct FromFn<N, L, F, G> {
    expand: G,
    types: PhantomData<Types<N, L, F>>,
}

/// An [`Expand`] from a closure that takes the node and the sink of its successors and returns
/// the step: for a search whose expansion needs no state of its own.
pub fn from_fn<N, L, F, G>(expand: G) -> FromFn<N, L, F, G>
where
    G: FnMut(&N, &mut dyn FnMut(L, N)) -> Step<F>,
{
    FromFn {
        expand,
        types: PhantomData,
    }
}

impl<N: Clone, L: Clone, F, G> Expand for FromFn<N, L, F, G>
where
    G: FnMut(&N, &mut dyn FnMut(L, N)) -> Step<F>,
{
    type Node = N;
    type Label = L;
    type Found = F;
    fn expand(&mut self, node: &N, push: &mut dyn FnMut(L, N)) -> Step<F> {
        (self.expand)(node, push)
    }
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
    /// A [`Limit`] stopped the search before either: its reason.
    Limit(String),
}

/// A bound a search holds besides its node budget, asked every `every` nodes met with the
/// number met so far: a reason stops the search with [`End::Limit`], and an explicit product
/// ([`crate::compose::ComposeOptions::limit`]) with [`crate::DesError::Stopped`]. Crate
/// `checker` makes the one of a run's memory budget (`checker::memory::des_limit`), which reads
/// the process's resident set. Clones share the check.
#[derive(Clone)]
pub struct Limit {
    every: u64,
    check: std::sync::Arc<dyn Fn(u64) -> Option<String> + Send + Sync>,
}

impl Limit {
    /// The limit that calls `check` every `every` nodes (at least 1).
    pub fn new(every: u64, check: impl Fn(u64) -> Option<String> + Send + Sync + 'static) -> Self {
        Self {
            every: every.max(1),
            check: std::sync::Arc::new(check),
        }
    }

    /// What the limit says after `met` nodes: its reason when `met` is a multiple of `every`
    /// and the check stops; `None` otherwise (for a search of its own that holds the same bound
    /// as [`Search::limit`]).
    pub fn ask(&self, met: u64) -> Option<String> {
        if met % self.every == 0 {
            (self.check)(met)
        } else {
            None
        }
    }
}

impl std::fmt::Debug for Limit {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Limit").field("every", &self.every).finish()
    }
}

/// The bounds of one construction or decision that can grow beyond its inputs' size (a subset
/// construction, a closed loop, a lockstep search over pairs): at most `max_states` states (or
/// nodes) built, and the [`Limit`] asked as they are met. The operations that take one
/// (`determinize::determinize_within`, `project::project_observer_within`,
/// `control::is_controllable_within`, `language::languages_equal_within`,
/// `bisim::bisimilar_within`) end with [`crate::DesError::TooLarge`] or
/// [`crate::DesError::Stopped`] when they build an automaton, and with
/// [`crate::Verdict::Unknown`] and the reason when they decide something. The default bounds
/// nothing.
#[derive(Clone, Debug, Default)]
pub struct Budget {
    /// The most states (or search nodes) built; `None`: no bound.
    pub max_states: Option<usize>,
    /// Asked with the number of states met so far (a run's memory budget:
    /// `checker::memory::des_limit`); `None`: no limit.
    pub limit: Option<Limit>,
}

impl Budget {
    /// At most `max_states` states (or nodes), without a limit: the budget of the `*_with`
    /// functions, which take a state bound alone.
    pub fn states(max_states: Option<usize>) -> Self {
        Budget {
            max_states,
            limit: None,
        }
    }

    /// The reason a search under this budget gives for its end, when the budget or the limit
    /// ended it (`what` names the nodes, "closed-loop states"): the text of
    /// [`crate::DesError::TooLarge`] or the limit's reason; `None` for the other ends.
    pub fn reason<N, L, F>(&self, end: &End<N, L, F>, what: &str) -> Option<String> {
        match end {
            End::Budget(met) => Some(
                crate::DesError::TooLarge {
                    what: what.to_string(),
                    given: usize::try_from(*met).unwrap_or(usize::MAX),
                    limit: self.max_states.unwrap_or(usize::MAX),
                }
                .to_string(),
            ),
            End::Limit(why) => Some(why.clone()),
            End::Agrees | End::Differs { .. } => None,
        }
    }

    /// The reason this budget stops a construction about to hold its `met`-th state (`what`
    /// names them): beyond `max_states`, the text of [`crate::DesError::TooLarge`]; else the
    /// limit's reason, when it gives one; `None` when it goes on.
    pub fn stops(&self, met: u64, what: &str) -> Option<String> {
        if self.max_states.is_some_and(|m| met > m as u64) {
            return self.reason::<(), (), ()>(&End::Budget(met), what);
        }
        self.limit.as_ref().and_then(|l| l.ask(met))
    }

    /// A search over `seen` bounded by this budget: [`Search::max_nodes`] and [`Search::limit`].
    pub fn search<S>(&self, seen: S) -> Search<S> {
        Search::with_seen(seen)
            .max_nodes(self.max_states.map(|m| m as u64))
            .limit(self.limit.clone())
    }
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

/// A visited set that keeps no nodes of its own: it finds them by index in the search's list of
/// the nodes met (a caller's index by part of a node, for nodes too large to hold twice). The
/// sets of [`Seen`] are ones too, looking at their own copy.
pub trait SeenAmong<N> {
    /// Records `node`, given `met`, the nodes met so far in the order met; whether it was not
    /// among them. A node found new is then appended to `met` (at index `met.len()`).
    fn insert(&mut self, met: &[N], node: &N) -> bool;
}

impl<N: Clone + Eq + Hash> SeenAmong<N> for Hashed<N> {
    fn insert(&mut self, _: &[N], node: &N) -> bool {
        Seen::insert(self, node)
    }
}

/// The successors of a node for [`Search::run_rounds`], where nodes are expanded in parallel:
/// [`Expand`] with the caller's state shared by the workers of a round (`&self`, so `Sync`),
/// and a [`ExpandShared::settle`] that runs on one thread, in the search's order, between the
/// rounds. A caller that meets new shared things while expanding (sets of states to intern)
/// writes them in the task's notes and makes them its own in `settle`.
pub trait ExpandShared: Sync {
    /// A node of the search.
    type Node: Clone + Send + Sync;
    /// What labels an edge (an event).
    type Label: Clone + Send;
    /// What a disagreement reports.
    type Found: Send;
    /// A worker's buffers, made once per task of a round.
    type Scratch;
    /// What a task hands the merge besides the successors ([`Batch::notes`]).
    type Notes: Default + Send;
    /// Fresh buffers for a worker.
    fn scratch(&self) -> Self::Scratch;
    /// Expands `node`: every successor as [`Batch::push`], in a fixed order (edges to nodes
    /// the caller knows were met may be counted with [`Batch::met`] instead), and
    /// [`Step::Stop`] when the node is a disagreement.
    fn expand(
        &self,
        node: &Self::Node,
        scratch: &mut Self::Scratch,
        out: &mut Batch<Self::Node, Self::Label, Self::Notes>,
    ) -> Step<Self::Found>;
    /// Makes a successor as a worker wrote it the node it stands for, before the search looks
    /// it up; `notes` are those of the task that pushed it. By default the node as it is.
    fn settle(&mut self, notes: &Self::Notes, node: &mut Self::Node) {
        let _ = (notes, node);
    }
}

/// What one task of a round of [`Search::run_rounds`] found: the successors of a run of
/// consecutive nodes, in order, and the caller's notes.
#[derive(Debug)]
pub struct Batch<N, L, X> {
    succ: Vec<(L, N)>,
    met: u64,
    /// The caller's notes on these successors, read back by [`ExpandShared::settle`].
    pub notes: X,
}

impl<N, L, X> Batch<N, L, X> {
    /// A successor of the node being expanded, on `label`.
    pub fn push(&mut self, label: L, node: N) {
        self.succ.push((label, node));
    }

    /// Counts `n` edges of the node being expanded to nodes met already (the node itself, a
    /// successor pushed before) without pushing them: [`Outcome::edges`] counts them as if
    /// pushed.
    pub fn met(&mut self, n: u64) {
        self.met += n;
    }
}

/// A task's batch with, per node expanded, the end of its successors in the batch, its edges
/// counted with [`Batch::met`], and its step (the task stops at a disagreement).
struct Task<E: ExpandShared> {
    batch: Batch<E::Node, E::Label, E::Notes>,
    ends: Vec<(usize, u64, Step<E::Found>)>,
}

/// Nodes per round of [`Search::run_rounds`] and per task of a round, unless set with
/// [`Search::rounds`].
const ROUND: usize = 1 << 15;
const TASK: usize = 512;

/// A breadth-first search over the nodes [`Expand`] defines, from a set of roots.
#[derive(Debug)]
pub struct Search<S> {
    seen: S,
    max_nodes: Option<u64>,
    limit: Option<Limit>,
    keep: bool,
    round: usize,
    task: usize,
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
            limit: None,
            keep: false,
            round: ROUND,
            task: TASK,
        }
    }

    /// Stops with [`End::Budget`] once more than `max` nodes are met (`None`: no bound).
    pub fn max_nodes(mut self, max: Option<u64>) -> Self {
        self.max_nodes = max;
        self
    }

    /// Stops with [`End::Limit`] when `limit` gives a reason (`None`: no limit).
    pub fn limit(mut self, limit: Option<Limit>) -> Self {
        self.limit = limit;
        self
    }

    /// Returns every node met in [`Outcome::kept`].
    pub fn keep_nodes(mut self) -> Self {
        self.keep = true;
        self
    }

    /// For [`Search::run_rounds`]: `round` nodes expanded per round, in tasks of `task` nodes
    /// (both at least 1; by default 2^15 and 512). The result does not depend on them.
    pub fn rounds(mut self, round: usize, task: usize) -> Self {
        self.round = round.max(1);
        self.task = task.max(1);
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
        let mut tree = Tree::new(self.max_nodes, self.limit.take(), self.keep);
        for r in roots {
            if self.seen.insert(&r) && tree.add(None, r) {
                return tree.budget(0);
            }
        }
        let mut edges = 0u64;
        let mut next: Vec<(E::Label, E::Node)> = Vec::new();
        let mut i = 0;
        while i < tree.nodes.len() {
            next.clear();
            let step = expand.expand(&tree.nodes[i], &mut |l, n| next.push((l, n)));
            edges += next.len() as u64;
            if let Step::Stop(found) = step {
                return tree.differs(i, found, edges);
            }
            for (l, n) in next.drain(..) {
                if self.seen.insert(&n) && tree.add(Some((i, l)), n) {
                    return tree.budget(edges);
                }
            }
            i += 1;
        }
        tree.finish(End::Agrees, edges)
    }

    /// [`Search::run`] for an expansion that runs in parallel on the current rayon pool: rounds
    /// of consecutive nodes are expanded by tasks side by side, then their successors are
    /// settled and merged into the visited set one after the other in the search's order. The
    /// outcome (end, witness, counts, nodes kept) is the one of expanding the nodes one by one,
    /// for any number of threads.
    pub fn run_rounds<E>(
        mut self,
        expand: &mut E,
        roots: impl IntoIterator<Item = E::Node>,
    ) -> Outcome<E::Node, E::Label, E::Found>
    where
        E: ExpandShared,
        S: SeenAmong<E::Node>,
    {
        let mut tree = Tree::new(self.max_nodes, self.limit.take(), self.keep);
        for r in roots {
            if self.seen.insert(&tree.nodes, &r) && tree.add(None, r) {
                return tree.budget(0);
            }
        }
        let mut edges = 0u64;
        let mut i = 0;
        while i < tree.nodes.len() {
            let end = tree.nodes.len().min(i + self.round);
            for task in expand_round(&*expand, &tree.nodes[i..end], self.task) {
                let Batch { succ, notes, .. } = task.batch;
                let mut succ = succ.into_iter();
                let mut from = 0;
                for (to, met, step) in task.ends {
                    edges += (to - from) as u64 + met;
                    if let Step::Stop(found) = step {
                        return tree.differs(i, found, edges);
                    }
                    for (l, mut n) in succ.by_ref().take(to - from) {
                        expand.settle(&notes, &mut n);
                        if self.seen.insert(&tree.nodes, &n) && tree.add(Some((i, l)), n) {
                            return tree.budget(edges);
                        }
                    }
                    from = to;
                    i += 1;
                }
            }
        }
        tree.finish(End::Agrees, edges)
    }
}

/// One round of [`Search::run_rounds`]: `nodes` expanded in tasks of `task` nodes on the
/// current rayon pool, the tasks in order. A task stops at its first disagreement: the merge
/// stops there too.
fn expand_round<E: ExpandShared>(expand: &E, nodes: &[E::Node], task: usize) -> Vec<Task<E>> {
    use rayon::prelude::*;
    nodes
        .par_chunks(task)
        .map_init(
            || expand.scratch(),
            |scratch, chunk| {
                let mut out = Task {
                    batch: Batch {
                        succ: Vec::new(),
                        met: 0,
                        notes: E::Notes::default(),
                    },
                    ends: Vec::with_capacity(chunk.len()),
                };
                for node in chunk {
                    let step = expand.expand(node, scratch, &mut out.batch);
                    let stop = matches!(step, Step::Stop(_));
                    let met = std::mem::take(&mut out.batch.met);
                    out.ends.push((out.batch.succ.len(), met, step));
                    if stop {
                        break;
                    }
                }
                out
            },
        )
        .collect()
}

/// The nodes met so far, in the order met (the roots first), with their parent links and the
/// budget on them: the part of a search that does not depend on how nodes are expanded.
struct Tree<N, L> {
    nodes: Vec<N>,
    /// Nodes `0..roots` are roots; node `roots + j` was met from node `parent[j].0` on the
    /// label `parent[j].1`.
    roots: usize,
    parent: Vec<(u32, L)>,
    max_nodes: Option<u64>,
    limit: Option<Limit>,
    /// The reason the limit gave, once it did.
    stopped: Option<String>,
    keep: bool,
}

impl<N: Clone, L: Clone> Tree<N, L> {
    fn new(max_nodes: Option<u64>, limit: Option<Limit>, keep: bool) -> Self {
        Self {
            nodes: Vec::new(),
            roots: 0,
            parent: Vec::new(),
            max_nodes,
            limit,
            stopped: None,
            keep,
        }
    }

    /// Appends a new node, a root when `from` is `None` (roots come first), else met from
    /// node `from.0` on `from.1`; whether the budget is now exceeded or the limit stops.
    fn add(&mut self, from: Option<(usize, L)>, node: N) -> bool {
        match from {
            None => self.roots += 1,
            Some((i, l)) => self.parent.push((i as u32, l)),
        }
        self.nodes.push(node);
        let met = self.nodes.len() as u64;
        if let Some(limit) = &self.limit
            && let Some(why) = limit.ask(met)
        {
            self.stopped = Some(why);
            return true;
        }
        self.max_nodes.is_some_and(|m| met > m)
    }

    /// The labels on the tree path from a root to node `i`, and that root.
    fn walk(&self, mut i: usize) -> (Vec<L>, N) {
        let mut trace = Vec::new();
        while i >= self.roots {
            let (p, l) = &self.parent[i - self.roots];
            trace.push(l.clone());
            i = *p as usize;
        }
        trace.reverse();
        (trace, self.nodes[i].clone())
    }

    /// The outcome of a disagreement `found` at node `i`.
    fn differs<F>(self, i: usize, found: F, edges: u64) -> Outcome<N, L, F> {
        let (trace, root) = self.walk(i);
        let node = self.nodes[i].clone();
        let end = End::Differs {
            trace,
            root,
            node,
            found,
        };
        self.finish(end, edges)
    }

    /// The outcome of a search stopped by its budget or its limit.
    fn budget<F>(mut self, edges: u64) -> Outcome<N, L, F> {
        let end = match self.stopped.take() {
            Some(why) => End::Limit(why),
            None => End::Budget(self.nodes.len() as u64),
        };
        self.finish(end, edges)
    }

    fn finish<F>(self, end: End<N, L, F>, edges: u64) -> Outcome<N, L, F> {
        Outcome {
            end,
            nodes: self.nodes.len() as u64,
            edges,
            kept: if self.keep { self.nodes } else { Vec::new() },
        }
    }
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
        match (width_a as u64).checked_mul(width_b as u64) {
            Some(total) if total <= max_bits => PairSeen::Dense {
                width: width_b as u64,
                bits: vec![0; total.div_ceil(64) as usize],
            },
            _ => PairSeen::Sparse(Default::default()),
        }
    }

    /// A set over the pairs of states of automata with `width_a` and `width_b` states, as
    /// `des`'s searches keep them: a bit per pair up to 2^27 pairs (16 MiB).
    pub fn of_states(width_a: usize, width_b: usize) -> Self {
        Self::new(width_a, width_b, 1 << 27)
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

impl SeenAmong<(u32, u32)> for PairSeen {
    fn insert(&mut self, _: &[(u32, u32)], node: &(u32, u32)) -> bool {
        Seen::insert(self, node)
    }
}

/// Pairs of states of two automata, as their indices.
impl Seen<(StateId, StateId)> for PairSeen {
    fn insert(&mut self, &(a, b): &(StateId, StateId)) -> bool {
        Seen::insert(self, &(a.as_u32(), b.as_u32()))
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

    /// The id of `set` (sorted, without duplicates) when it is interned already.
    pub fn get(&self, set: &[u32]) -> Option<u32> {
        self.ids.get(set).copied()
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
    fn a_limit_is_asked_every_so_many_nodes_and_stops_with_its_reason() {
        let asked = std::sync::Arc::new(std::sync::Mutex::new(Vec::new()));
        let log = asked.clone();
        let limit = Limit::new(2, move |met| {
            log.lock().unwrap().push(met);
            (met >= 6).then(|| format!("stopped at {met}"))
        });
        // Counting modulo 10 twice agrees everywhere: only the limit ends it early.
        let out = Search::default()
            .limit(Some(limit))
            .run(&mut Mods(10, 10), [(0, 0)]);
        assert_eq!(out.end, End::Limit("stopped at 6".into()));
        assert_eq!(out.nodes, 6);
        assert_eq!(*asked.lock().unwrap(), vec![2, 4, 6]);
        // Without it, the search agrees.
        let out = Search::default().run(&mut Mods(10, 10), [(0, 0)]);
        assert_eq!((out.end, out.nodes), (End::Agrees, 10));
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

    /// A graph whose node `i` has edges to `succ[i]` and disagrees when `stop[i]`; in rounds a
    /// self-loop is counted without a push and a successor is pushed marked with bit 31, which
    /// `settle` clears.
    #[derive(Clone, Debug)]
    struct Graph {
        succ: Vec<Vec<u32>>,
        stop: Vec<bool>,
    }

    const MARK: u32 = 1 << 31;

    impl Expand for Graph {
        type Node = u32;
        type Label = usize;
        type Found = u32;
        fn expand(&mut self, &i: &u32, push: &mut dyn FnMut(usize, u32)) -> Step<u32> {
            for (k, &t) in self.succ[i as usize].iter().enumerate() {
                push(k, t);
            }
            if self.stop[i as usize] {
                return Step::Stop(i);
            }
            Step::Go
        }
    }

    impl ExpandShared for Graph {
        type Node = u32;
        type Label = usize;
        type Found = u32;
        type Scratch = ();
        type Notes = ();
        fn scratch(&self) {}
        fn expand(&self, &i: &u32, _: &mut (), out: &mut Batch<u32, usize, ()>) -> Step<u32> {
            for (k, &t) in self.succ[i as usize].iter().enumerate() {
                if t == i {
                    out.met(1);
                } else {
                    out.push(k, t | MARK);
                }
            }
            if self.stop[i as usize] {
                return Step::Stop(i);
            }
            Step::Go
        }
        fn settle(&mut self, _: &(), node: &mut u32) {
            *node &= !MARK;
        }
    }

    /// Graphs built size first: the number of nodes, then in-range edges and stops.
    fn graphs() -> impl Strategy<Value = Graph> {
        (1usize..40).prop_flat_map(|n| {
            let succ = proptest::collection::vec(proptest::collection::vec(0..n as u32, 0..4), n);
            let stop = proptest::collection::vec(proptest::bool::weighted(0.05), n);
            (succ, stop).prop_map(|(succ, stop)| Graph { succ, stop })
        })
    }

    fn in_pool<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(f)
    }

    use proptest::prelude::*;

    proptest! {
        #[test]
        fn rounds_give_the_one_by_one_outcome(
            g in graphs(),
            roots in proptest::collection::vec(0u32..40, 1..4),
            max in proptest::option::of(1u64..30),
            (round, task) in (1usize..6, 1usize..4),
        ) {
            let roots: Vec<u32> = roots.into_iter().filter(|&r| (r as usize) < g.succ.len()).collect();
            let one = Search::default()
                .max_nodes(max)
                .keep_nodes()
                .run(&mut g.clone(), roots.clone());
            for threads in [1, 3] {
                let par = in_pool(threads, || {
                    Search::default()
                        .max_nodes(max)
                        .keep_nodes()
                        .rounds(round, task)
                        .run_rounds(&mut g.clone(), roots.clone())
                });
                prop_assert_eq!(&par.end, &one.end);
                prop_assert_eq!(par.nodes, one.nodes);
                prop_assert_eq!(par.edges, one.edges);
                prop_assert_eq!(&par.kept, &one.kept);
            }
        }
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
