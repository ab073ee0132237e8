//! The local supervisors of the synthesized design: each follower's projection `P_k(K)` from
//! every root, explored in full ([`materialize`]: its size, and the automaton `verify --export`
//! writes), and the same projection run step by step ([`ProjectionRule`]: what the simulator
//! flies, so the supervisor flown is the one the direct test decided).

use std::sync::Arc;

use des::lockstep::{Expand, Search, Step};
use des::{Alphabet, Automaton, AutomatonBuilder, EventId, StateId};
use rustc_hash::FxHashMap;

use super::explicit::Explicit;
use super::projection::Projection;
use crate::design::LocalRule;

/// A local supervisor explored: states and transitions, and the automaton when asked.
#[derive(Clone, Debug)]
pub struct LocalSize {
    /// States of `P_k(K)` reachable from the roots.
    pub states: u64,
    /// Its transitions.
    pub transitions: u64,
}

/// Explores a projection from every root, recording its transitions when `record`.
struct Explore<'a, 'k, S> {
    p: &'a mut Projection<'k, S>,
    record: Option<Vec<(u32, u32, u32)>>,
    labels: Vec<u32>,
}

impl<S: checker::Packed> Expand for Explore<'_, '_, S> {
    type Node = u32;
    type Label = u32;
    type Found = ();

    fn expand(&mut self, &id: &u32, push: &mut dyn FnMut(u32, u32)) -> Step<()> {
        self.labels.clear();
        self.p.enabled(id, &mut self.labels);
        self.labels.sort_unstable();
        self.labels.dedup();
        for &l in &self.labels {
            let t = self.p.after(id, l).expect("a label a member enables");
            if let Some(r) = &mut self.record {
                r.push((id, l, t));
            }
            push(l, t);
        }
        Step::Go
    }
}

/// `P_k(K)` for the follower observing `observes`, from every root of `k`: its size, and with
/// `alphabet` (`K`'s, labels its event ids) the automaton named `name` over the observed events,
/// one initial state per root, every state marked (supervisors are all-marked).
pub fn materialize<S: checker::Packed>(
    k: &Explicit<S>,
    observes: Vec<bool>,
    alphabet: Option<(&Alphabet, String)>,
) -> (LocalSize, Option<Automaton>) {
    let mut p = Projection::new(k, observes.clone());
    let roots: Vec<u32> = k.roots().iter().map(|&q| p.root(q)).collect();
    let mut explore = Explore {
        p: &mut p,
        record: alphabet.is_some().then(Vec::new),
        labels: Vec::new(),
    };
    let out = Search::default()
        .keep_nodes()
        .run(&mut explore, roots.iter().copied());
    let size = LocalSize {
        states: out.nodes,
        transitions: out.edges,
    };
    let Some((alphabet, name)) = alphabet else {
        return (size, None);
    };
    let record = explore.record.take().unwrap_or_default();
    let mut own = Alphabet::new();
    let mut event: FxHashMap<u32, EventId> = FxHashMap::default();
    for e in alphabet.ids().filter(|e| observes[e.index()]) {
        event.insert(e.as_u32(), own.insert(alphabet.event(e).clone()));
    }
    let mut b = AutomatonBuilder::new(name, own);
    let mut state: FxHashMap<u32, StateId> = FxHashMap::default();
    for &id in &out.kept {
        let q = b.add_state(None);
        b.set_marked(q, true);
        state.insert(id, q);
    }
    for r in &roots {
        b.add_initial(state[r]);
    }
    for (from, l, to) in record {
        b.add_transition(state[&from], event[&l], state[&to]);
    }
    (size, Some(b.build()))
}

/// A follower's local supervisor `P_k(K)` run step by step, by event name: what the simulator
/// flies for the synthesized design.
pub struct ProjectionRule<S: checker::Packed> {
    k: Arc<Explicit<S>>,
    observes: Vec<bool>,
    ids: Arc<FxHashMap<String, u32>>,
    /// The current set of states of `K`, sorted.
    set: Vec<u32>,
    follower: usize,
}

impl<S: checker::Packed> ProjectionRule<S> {
    /// Follower `follower`'s rule over `k` (event ids by name `ids`), observing `observes`,
    /// started at root `root`.
    pub fn new(
        k: Arc<Explicit<S>>,
        ids: Arc<FxHashMap<String, u32>>,
        observes: Vec<bool>,
        follower: usize,
        root: u32,
    ) -> Self {
        let mut rule = Self {
            k,
            observes,
            ids,
            set: vec![root],
            follower,
        };
        rule.close();
        rule
    }

    fn label(&self, event: &str) -> Option<u32> {
        self.ids.get(event).copied()
    }

    fn close(&mut self) {
        let mut seen = rustc_hash::FxHashSet::default();
        super::projection::close(&self.k, &self.observes, &mut self.set, &mut seen);
    }
}

impl<S: checker::Packed> LocalRule for ProjectionRule<S> {
    fn observes(&self, event: &str) -> bool {
        self.label(event).is_some_and(|l| self.observes[l as usize])
    }

    fn permits(&self, event: &str) -> bool {
        match self.label(event) {
            Some(l) if self.observes[l as usize] => {
                self.set.iter().any(|&q| self.k.step(q, l).is_some())
            }
            _ => true,
        }
    }

    fn step(&mut self, event: &str) {
        let Some(l) = self.label(event).filter(|&l| self.observes[l as usize]) else {
            return;
        };
        let mut next: Vec<u32> = self.set.iter().filter_map(|&q| self.k.step(q, l)).collect();
        if !next.is_empty() {
            std::mem::swap(&mut self.set, &mut next);
            self.close();
        }
    }

    fn name(&self) -> String {
        format!("P_{}(K)", self.follower + 1)
    }
}
