//! One follower's projection `P_k(K)` built on the fly by subset construction (MATH.md 2.4, the
//! observer form: `L(P_k(K)) = p_k(L(K))`): a state is a set of states of `K` closed under the
//! events the follower does not observe, interned in a [`SetStore`]. Like a lazy DFA, it keeps
//! what it computed: each state's enabled labels when the state is met, each transition when it
//! is first taken (the searches meet a projection's state in many nodes).

use des::lockstep::SetStore;
use rustc_hash::{FxHashMap, FxHashSet};

use super::explicit::Explicit;

/// `P_k(K)` for the follower whose observed labels are `observes`.
#[derive(Debug)]
pub struct Projection<'a, S> {
    k: &'a Explicit<S>,
    observes: Vec<bool>,
    sets: SetStore,
    /// State `id`'s observed labels that some member enables, sorted, once each:
    /// `labels[starts[id]..starts[id + 1]]`.
    labels: Vec<u32>,
    starts: Vec<usize>,
    /// The transitions taken so far: `(state, label)` to the state after.
    after: FxHashMap<(u32, u32), u32>,
    buf: Vec<u32>,
    seen: FxHashSet<u32>,
}

impl<'a, S: checker::Packed> Projection<'a, S> {
    /// The projection of `k` on the labels `observes` marks.
    pub fn new(k: &'a Explicit<S>, observes: Vec<bool>) -> Self {
        Self {
            k,
            observes,
            sets: SetStore::default(),
            labels: Vec::new(),
            starts: vec![0],
            after: FxHashMap::default(),
            buf: Vec::new(),
            seen: FxHashSet::default(),
        }
    }

    /// Whether the follower observes `label`.
    pub fn observes(&self, label: u32) -> bool {
        self.observes[label as usize]
    }

    /// The projection's state where `K` is at root `q`: the closure of `{q}`.
    pub fn root(&mut self, q: u32) -> u32 {
        let mut set = std::mem::take(&mut self.buf);
        set.clear();
        set.push(q);
        let id = self.close(&mut set);
        self.buf = set;
        id
    }

    /// The members of state `id`, sorted.
    pub fn members(&self, id: u32) -> &[u32] {
        self.sets.members(id)
    }

    /// The number of states met so far.
    pub fn states(&self) -> usize {
        self.sets.len()
    }

    /// The state after the observed `label` from state `id`, when some member enables it.
    pub fn after(&mut self, id: u32, label: u32) -> Option<u32> {
        self.labels(id).binary_search(&label).ok()?;
        if let Some(&t) = self.after.get(&(id, label)) {
            return Some(t);
        }
        let mut set = std::mem::take(&mut self.buf);
        set.clear();
        set.extend(
            self.sets
                .members(id)
                .iter()
                .filter_map(|&p| self.k.step(p, label)),
        );
        // A label some member enables leads somewhere.
        let t = self.close(&mut set);
        self.buf = set;
        self.after.insert((id, label), t);
        Some(t)
    }

    /// The observed labels some member of state `id` enables, appended to `out` (sorted, once
    /// each).
    pub fn enabled(&self, id: u32, out: &mut Vec<u32>) {
        out.extend_from_slice(self.labels(id));
    }

    fn labels(&self, id: u32) -> &[u32] {
        let id = id as usize;
        &self.labels[self.starts[id]..self.starts[id + 1]]
    }

    /// Closes `set` under the unobserved labels and interns it; a new state's enabled labels
    /// are noted.
    fn close(&mut self, set: &mut Vec<u32>) -> u32 {
        close(self.k, &self.observes, set, &mut self.seen);
        let id = self.sets.intern(set);
        if id as usize + 1 == self.starts.len() {
            let mut found: Vec<u32> = set
                .iter()
                .flat_map(|&p| self.k.edges(p).iter().map(|&(l, _)| l))
                .filter(|&l| self.observes[l as usize])
                .collect();
            found.sort_unstable();
            found.dedup();
            self.labels.extend_from_slice(&found);
            self.starts.push(self.labels.len());
        }
        id
    }
}

/// Closes `set` (states of `k`) under the labels `observes` does not mark: afterwards it holds
/// every state reachable from its members by unobserved events, once each, sorted. `seen` is
/// scratch space. The one closure of both forms of `P_k(K)`: [`Projection`] and the
/// simulator's [`super::locals::ProjectionRule`].
pub(crate) fn close<S: checker::Packed>(
    k: &Explicit<S>,
    observes: &[bool],
    set: &mut Vec<u32>,
    seen: &mut FxHashSet<u32>,
) {
    seen.clear();
    set.retain(|&q| seen.insert(q));
    let mut i = 0;
    while i < set.len() {
        let q = set[i];
        i += 1;
        for &(l, t) in k.edges(q) {
            if !observes[l as usize] && seen.insert(t) {
                set.push(t);
            }
        }
    }
    set.sort_unstable();
}
