//! The supervised closed loop `K` of the synthesized design as an explicit deterministic
//! automaton: its reachable states numbered in breadth-first order, their transitions in label
//! order, and one root per initial tuple the supervisor keeps. The direct test, the local
//! supervisors and obligation 5 all read `K` through this table.

use checker::{Model, Packed};
use rustc_hash::FxHashMap;

/// `K`, explicit: states `0..len`, a transition table, the roots.
#[derive(Clone, Debug)]
pub struct Explicit<S> {
    states: Vec<S>,
    /// `edges[first[q]..first[q + 1]]`: the transitions of state `q`, in label order.
    first: Vec<u32>,
    edges: Vec<(u32, u32)>,
    roots: Vec<u32>,
}

/// Why `K` was not built.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum TooLarge {
    /// Its states exceed the state budget: the number met.
    States(u64),
    /// The limit (the run's memory budget) stopped it: its reason.
    Limit(String),
}

impl<S: Packed> Explicit<S> {
    /// Explores `model` (deterministic: one successor per label) breadth-first from its initial
    /// states; more than `max_states` states (when given), or a reason of `limit` (asked with
    /// the number of states met, as a search of `des::lockstep` asks it), is [`TooLarge`].
    pub fn explore<M: Model<State = S>>(
        model: &M,
        max_states: Option<u64>,
        mut limit: Option<des::lockstep::Limit>,
    ) -> Result<Self, TooLarge> {
        let mut index: FxHashMap<S, u32> = FxHashMap::default();
        let mut states = Vec::new();
        let mut init = Vec::new();
        model.init_states(&mut init);
        let mut roots = Vec::with_capacity(init.len());
        let mut add = |s: S, states: &mut Vec<S>| -> Result<u32, TooLarge> {
            if let Some(&i) = index.get(&s) {
                return Ok(i);
            }
            let i = states.len() as u32;
            if max_states.is_some_and(|m| u64::from(i) >= m) {
                return Err(TooLarge::States(u64::from(i) + 1));
            }
            if let Some(why) = limit.as_mut().and_then(|l| l.ask(u64::from(i) + 1)) {
                return Err(TooLarge::Limit(why));
            }
            index.insert(s, i);
            states.push(s);
            Ok(i)
        };
        for s in init {
            let before = states.len();
            let i = add(s, &mut states)?;
            if states.len() > before {
                roots.push(i);
            }
        }
        let mut first = vec![0u32];
        let mut edges = Vec::new();
        let mut succ = Vec::new();
        let mut q = 0;
        while q < states.len() {
            succ.clear();
            model.successors(states[q], &mut succ);
            succ.sort_unstable_by_key(|&(l, _)| l);
            for &(l, t) in &succ {
                let t = add(t, &mut states)?;
                edges.push((l, t));
            }
            first.push(edges.len() as u32);
            q += 1;
        }
        Ok(Self {
            states,
            first,
            edges,
            roots,
        })
    }

    /// The number of states.
    pub fn len(&self) -> usize {
        self.states.len()
    }

    /// Whether `K` has no state (every initial tuple excluded).
    pub fn is_empty(&self) -> bool {
        self.states.is_empty()
    }

    /// The number of transitions.
    pub fn transitions(&self) -> usize {
        self.edges.len()
    }

    /// The roots: one state per initial tuple, in the model's order.
    pub fn roots(&self) -> &[u32] {
        &self.roots
    }

    /// The packed plant state of `q`.
    pub fn state(&self, q: u32) -> S {
        self.states[q as usize]
    }

    /// The transitions `(label, target)` of `q`, in label order.
    pub fn edges(&self, q: u32) -> &[(u32, u32)] {
        &self.edges[self.first[q as usize] as usize..self.first[q as usize + 1] as usize]
    }

    /// The target of `q`'s transition on `label`, if it has one.
    pub fn step(&self, q: u32, label: u32) -> Option<u32> {
        // A handful of transitions per state: a scan beats a binary search.
        self.edges(q)
            .iter()
            .find(|&&(l, _)| l == label)
            .map(|&(_, t)| t)
    }

    /// The state reached from `root` by `labels`, every state on the way (root first).
    pub fn walk(&self, root: u32, labels: &[u32]) -> Vec<u32> {
        let mut out = vec![root];
        let mut q = root;
        for &l in labels {
            match self.step(q, l) {
                Some(t) => q = t,
                None => break,
            }
            out.push(q);
        }
        out
    }
}
