//! One follower's projection `P_k(K)` built on the fly by subset construction (MATH.md 2.4, the
//! observer form: `L(P_k(K)) = p_k(L(K))`): a state is a set of states of `K` closed under the
//! events the follower does not observe, interned in a [`SetStore`].

use des::lockstep::SetStore;
use rustc_hash::FxHashSet;

use super::explicit::Explicit;

/// `P_k(K)` for the follower whose observed labels are `observes`.
#[derive(Debug)]
pub struct Projection<'a, S> {
    k: &'a Explicit<S>,
    observes: Vec<bool>,
    sets: SetStore,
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
        let mut set = std::mem::take(&mut self.buf);
        set.clear();
        set.extend(
            self.sets
                .members(id)
                .iter()
                .filter_map(|&p| self.k.step(p, label)),
        );
        let out = (!set.is_empty()).then(|| self.close(&mut set));
        self.buf = set;
        out
    }

    /// The observed labels some member of state `id` enables, appended to `out`.
    pub fn enabled(&self, id: u32, out: &mut Vec<u32>) {
        for &p in self.sets.members(id) {
            out.extend(
                self.k
                    .edges(p)
                    .iter()
                    .map(|&(l, _)| l)
                    .filter(|&l| self.observes[l as usize]),
            );
        }
    }

    /// Closes `set` under the unobserved labels and interns it.
    fn close(&mut self, set: &mut Vec<u32>) -> u32 {
        self.seen.clear();
        set.retain(|&q| self.seen.insert(q));
        let mut i = 0;
        while i < set.len() {
            let q = set[i];
            i += 1;
            for &(l, t) in self.k.edges(q) {
                if !self.observes[l as usize] && self.seen.insert(t) {
                    set.push(t);
                }
            }
        }
        set.sort_unstable();
        self.sets.intern(set)
    }
}
