//! Automata `(Q, Q0, E, delta, Qm)`: the paper's Definition 1, with a nondeterministic form for
//! projections before determinization and for bisimulation.
//!
//! The transition relation is stored as one flat compressed-row table: the edges leaving state `q`
//! are `edges[offsets[q]..offsets[q + 1]]`, sorted by `(event, target)` without duplicates, so the
//! successors of `q` under one event are a contiguous run found by binary search. An [`Automaton`]
//! is immutable; [`AutomatonBuilder`] makes one.

use crate::alphabet::{Alphabet, Event};
use crate::error::{DesError, Result};
use crate::id::{EventId, StateId};

/// One transition leaving a state.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Edge {
    /// The event (first field, so edges sort by event).
    pub event: EventId,
    /// The target state.
    pub target: StateId,
}

/// A finite automaton over a named alphabet, deterministic or not.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Automaton {
    name: String,
    alphabet: Alphabet,
    state_names: Vec<Option<String>>,
    initial: Vec<StateId>,
    marked: Vec<bool>,
    offsets: Vec<u32>,
    edges: Vec<Edge>,
}

impl Automaton {
    /// The automaton's name (used in messages and file headers).
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The same automaton under another name.
    pub fn with_name(mut self, name: impl Into<String>) -> Self {
        self.name = name.into();
        self
    }

    /// The alphabet `E`.
    pub fn alphabet(&self) -> &Alphabet {
        &self.alphabet
    }

    /// The number of states `|Q|`.
    pub fn num_states(&self) -> usize {
        self.marked.len()
    }

    /// The number of transitions.
    pub fn num_transitions(&self) -> usize {
        self.edges.len()
    }

    /// All states in id order.
    pub fn states(&self) -> impl ExactSizeIterator<Item = StateId> + Clone + use<> {
        (0..self.marked.len()).map(StateId::new)
    }

    /// The initial states `Q0`, sorted (exactly one for a deterministic automaton).
    pub fn initial(&self) -> &[StateId] {
        &self.initial
    }

    /// The initial state of a deterministic automaton: the single initial state, if there is
    /// exactly one.
    pub fn initial_state(&self) -> Option<StateId> {
        match self.initial.as_slice() {
            [q] => Some(*q),
            _ => None,
        }
    }

    /// Whether `q` is initial.
    pub fn is_initial(&self, q: StateId) -> bool {
        self.initial.binary_search(&q).is_ok()
    }

    /// Whether `q` is marked (`q ∈ Qm`).
    pub fn is_marked(&self, q: StateId) -> bool {
        self.marked[q.index()]
    }

    /// The marking as a mask over state ids.
    pub fn marking(&self) -> &[bool] {
        &self.marked
    }

    /// The marked states in id order.
    pub fn marked_states(&self) -> impl Iterator<Item = StateId> + '_ {
        self.states().filter(|&q| self.marked[q.index()])
    }

    /// The number of marked states.
    pub fn num_marked(&self) -> usize {
        self.marked.iter().filter(|&&m| m).count()
    }

    /// The name of state `q`, if it has one (anonymous states have none).
    pub fn state_name(&self, q: StateId) -> Option<&str> {
        self.state_names[q.index()].as_deref()
    }

    /// A printable label for `q`: its name, or `#` and its 1-based number when anonymous.
    pub fn state_label(&self, q: StateId) -> String {
        match self.state_name(q) {
            Some(n) => n.to_string(),
            None => format!("#{}", q.index() + 1),
        }
    }

    /// The edges leaving `q`, sorted by `(event, target)`.
    #[inline]
    pub fn edges(&self, q: StateId) -> &[Edge] {
        let lo = self.offsets[q.index()] as usize;
        let hi = self.offsets[q.index() + 1] as usize;
        &self.edges[lo..hi]
    }

    /// The edges leaving `q` under event `e` (more than one only when nondeterministic).
    #[inline]
    pub fn edges_on(&self, q: StateId, e: EventId) -> &[Edge] {
        let out = self.edges(q);
        let lo = out.partition_point(|x| x.event < e);
        let hi = lo + out[lo..].partition_point(|x| x.event == e);
        &out[lo..hi]
    }

    /// The first successor of `q` under `e`: `delta(q, e)` for a deterministic automaton.
    #[inline]
    pub fn successor(&self, q: StateId, e: EventId) -> Option<StateId> {
        self.edges_on(q, e).first().map(|x| x.target)
    }

    /// Whether `e` is enabled at `q` (`delta(q, e)!`).
    #[inline]
    pub fn enables(&self, q: StateId, e: EventId) -> bool {
        !self.edges_on(q, e).is_empty()
    }

    /// All transitions `(q, e, q')` in order.
    pub fn transitions(&self) -> impl Iterator<Item = (StateId, EventId, StateId)> + '_ {
        self.states()
            .flat_map(move |q| self.edges(q).iter().map(move |x| (q, x.event, x.target)))
    }

    /// Runs a string from the initial state of a deterministic automaton; `None` when some event
    /// is not enabled (or is not in the alphabet).
    pub fn run(&self, word: &[EventId]) -> Option<StateId> {
        let mut q = self.initial_state()?;
        for &e in word {
            q = self.successor(q, e)?;
        }
        Some(q)
    }

    /// Runs a string given by event names (see [`Automaton::run`]).
    pub fn run_names<S: AsRef<str>>(&self, word: &[S]) -> Option<StateId> {
        let ids: Option<Vec<EventId>> =
            word.iter().map(|n| self.alphabet.get(n.as_ref())).collect();
        self.run(&ids?)
    }

    /// Whether the automaton is deterministic: exactly one initial state and at most one
    /// successor per state and event.
    pub fn is_deterministic(&self) -> bool {
        self.nondeterminism().is_none()
    }

    /// A description of where the automaton is nondeterministic, or `None` when it is
    /// deterministic.
    pub fn nondeterminism(&self) -> Option<String> {
        match self.initial.len() {
            0 => return Some("it has no initial state".into()),
            1 => {}
            n => return Some(format!("it has {n} initial states")),
        }
        for q in self.states() {
            for w in self.edges(q).windows(2) {
                if w[0].event == w[1].event {
                    return Some(format!(
                        "state '{}' has two successors under '{}' ('{}' and '{}')",
                        self.state_label(q),
                        self.alphabet.name(w[0].event),
                        self.state_label(w[0].target),
                        self.state_label(w[1].target)
                    ));
                }
            }
        }
        None
    }

    /// `Ok` when the automaton is deterministic, else [`DesError::NotDeterministic`].
    pub fn require_deterministic(&self) -> Result<()> {
        if self.initial.is_empty() {
            return Err(DesError::NoInitialState {
                automaton: self.name.clone(),
            });
        }
        match self.nondeterminism() {
            None => Ok(()),
            Some(detail) => Err(DesError::NotDeterministic {
                automaton: self.name.clone(),
                detail,
            }),
        }
    }

    /// The reverse transition table: for every state, its incoming `(event, source)` edges.
    pub fn reverse(&self) -> Reverse {
        let n = self.num_states();
        let mut counts = vec![0u32; n + 1];
        for x in &self.edges {
            counts[x.target.index() + 1] += 1;
        }
        for i in 0..n {
            counts[i + 1] += counts[i];
        }
        let mut fill = counts.clone();
        let mut edges = vec![
            Edge {
                event: EventId::new(0),
                target: StateId::new(0)
            };
            self.edges.len()
        ];
        for q in self.states() {
            for x in self.edges(q) {
                let slot = &mut fill[x.target.index()];
                edges[*slot as usize] = Edge {
                    event: x.event,
                    target: q,
                };
                *slot += 1;
            }
        }
        Reverse {
            offsets: counts,
            edges,
        }
    }

    /// The sub-automaton on the states where `keep` is true, renumbered in order; transitions
    /// touching a removed state are removed. Returns it with the map from old to new ids.
    pub fn restrict(&self, keep: &[bool]) -> (Automaton, Vec<Option<StateId>>) {
        let mut map = vec![None; self.num_states()];
        let mut b = AutomatonBuilder::new(self.name.clone(), self.alphabet.clone());
        for q in self.states() {
            if keep[q.index()] {
                let nq = b.add_state(self.state_names[q.index()].clone());
                b.set_marked(nq, self.marked[q.index()]);
                map[q.index()] = Some(nq);
            }
        }
        for &q in &self.initial {
            if let Some(nq) = map[q.index()] {
                b.add_initial(nq);
            }
        }
        for (q, e, t) in self.transitions() {
            if let (Some(nq), Some(nt)) = (map[q.index()], map[t.index()]) {
                b.add_transition(nq, e, nt);
            }
        }
        (b.build(), map)
    }

    /// The same automaton over a larger alphabet: every event of `extra` not yet present is added
    /// (with its flags), without transitions. Event ids of existing events are unchanged.
    pub fn with_events<'a>(&self, extra: impl IntoIterator<Item = &'a Event>) -> Automaton {
        let mut out = self.clone();
        for e in extra {
            out.alphabet.insert(e.clone());
        }
        out
    }

    /// The same automaton with an alphabet whose flags are replaced by those of `flags` for every
    /// event `flags` knows.
    pub fn with_flags_from(&self, flags: &Alphabet) -> Automaton {
        let mut out = self.clone();
        for id in out.alphabet.ids() {
            if let Some(f) = flags.get(out.alphabet.name(id)) {
                let ev = flags.event(f).clone();
                out.alphabet.set_controllable(id, ev.controllable);
                out.alphabet.set_observable(id, ev.observable);
            }
        }
        out
    }

    /// The same automaton with `initial` (sorted, without duplicates) as its initial states.
    ///
    /// # Panics
    /// Panics when an initial state is out of range (a bug of the caller).
    pub fn with_initial(&self, initial: &[StateId]) -> Automaton {
        let mut out = self.clone();
        out.initial = initial.to_vec();
        assert!(
            out.initial.iter().all(|q| q.index() < out.num_states()),
            "initial state out of range"
        );
        out.initial.sort_unstable();
        out.initial.dedup();
        out
    }

    /// The same automaton with every state marked (how the paper realizes supervisors).
    pub fn all_marked(&self) -> Automaton {
        let mut out = self.clone();
        out.marked.iter_mut().for_each(|m| *m = true);
        out
    }

    /// The same automaton with state `q` named `names[q]`.
    ///
    /// # Panics
    /// Panics when `names` does not have one entry per state: a bug of the caller.
    pub fn with_state_names(mut self, names: Vec<Option<String>>) -> Automaton {
        assert_eq!(names.len(), self.num_states(), "one name per state");
        self.state_names = names;
        self
    }

    /// The same automaton with its states anonymous.
    pub fn anonymous(&self) -> Automaton {
        let mut out = self.clone();
        out.state_names.iter_mut().for_each(|n| *n = None);
        out
    }
}

/// Incoming edges per state (see [`Automaton::reverse`]); each [`Edge::target`] is the *source*.
#[derive(Clone, Debug)]
pub struct Reverse {
    offsets: Vec<u32>,
    edges: Vec<Edge>,
}

impl Reverse {
    /// The edges entering `q`, as `(event, source)`.
    #[inline]
    pub fn incoming(&self, q: StateId) -> &[Edge] {
        &self.edges[self.offsets[q.index()] as usize..self.offsets[q.index() + 1] as usize]
    }
}

/// Builds an [`Automaton`] state by state.
#[derive(Clone, Debug)]
pub struct AutomatonBuilder {
    name: String,
    alphabet: Alphabet,
    state_names: Vec<Option<String>>,
    initial: Vec<StateId>,
    marked: Vec<bool>,
    transitions: Vec<(StateId, Edge)>,
}

impl AutomatonBuilder {
    /// Starts an automaton with this name and alphabet and no states.
    pub fn new(name: impl Into<String>, alphabet: Alphabet) -> Self {
        Self {
            name: name.into(),
            alphabet,
            state_names: Vec::new(),
            initial: Vec::new(),
            marked: Vec::new(),
            transitions: Vec::new(),
        }
    }

    /// The alphabet being built over (events may still be added).
    pub fn alphabet_mut(&mut self) -> &mut Alphabet {
        &mut self.alphabet
    }

    /// The alphabet being built over.
    pub fn alphabet(&self) -> &Alphabet {
        &self.alphabet
    }

    /// Adds a state, named or anonymous, unmarked and not initial.
    pub fn add_state(&mut self, name: Option<String>) -> StateId {
        let id = StateId::new(self.marked.len());
        self.state_names.push(name);
        self.marked.push(false);
        id
    }

    /// Adds `n` anonymous states and returns the first.
    pub fn add_states(&mut self, n: usize) -> StateId {
        let first = StateId::new(self.marked.len());
        self.state_names.resize(self.state_names.len() + n, None);
        self.marked.resize(self.marked.len() + n, false);
        first
    }

    /// The number of states so far.
    pub fn num_states(&self) -> usize {
        self.marked.len()
    }

    /// Makes `q` initial.
    pub fn add_initial(&mut self, q: StateId) {
        self.initial.push(q);
    }

    /// Marks or unmarks `q`.
    pub fn set_marked(&mut self, q: StateId, marked: bool) {
        self.marked[q.index()] = marked;
    }

    /// Names `q`.
    pub fn set_state_name(&mut self, q: StateId, name: Option<String>) {
        self.state_names[q.index()] = name;
    }

    /// Adds the transition `q --e--> t` (duplicates are merged by [`Self::build`]).
    pub fn add_transition(&mut self, q: StateId, e: EventId, t: StateId) {
        self.transitions.push((
            q,
            Edge {
                event: e,
                target: t,
            },
        ));
    }

    /// Finishes the automaton: sorts and deduplicates transitions and initial states.
    ///
    /// # Panics
    /// Panics when a transition or initial state names a state or event that was never added:
    /// that is a bug of the caller, never a property of input data (parsers check names first).
    pub fn build(mut self) -> Automaton {
        let n = self.marked.len();
        let ne = self.alphabet.len();
        for (q, x) in &self.transitions {
            assert!(
                q.index() < n && x.target.index() < n,
                "transition names an unknown state"
            );
            assert!(x.event.index() < ne, "transition names an unknown event");
        }
        for q in &self.initial {
            assert!(q.index() < n, "initial state out of range");
        }
        self.transitions.sort_unstable();
        self.transitions.dedup();
        self.initial.sort_unstable();
        self.initial.dedup();
        let mut offsets = vec![0u32; n + 1];
        for (q, _) in &self.transitions {
            offsets[q.index() + 1] += 1;
        }
        for i in 0..n {
            offsets[i + 1] += offsets[i];
        }
        let edges = self.transitions.into_iter().map(|(_, x)| x).collect();
        Automaton {
            name: self.name,
            alphabet: self.alphabet,
            state_names: self.state_names,
            initial: self.initial,
            marked: self.marked,
            offsets,
            edges,
        }
    }
}

/// Builds small automata from text-like lists, for tests and examples.
///
/// `transitions` are `(source, event, target)` by name; states are created in order of first
/// appearance (initial states first); every event that appears is added to the alphabet as
/// uncontrollable unless listed in `controllable`.
pub fn from_lists(
    name: &str,
    transitions: &[(&str, &str, &str)],
    initial: &[&str],
    marked: &[&str],
    controllable: &[&str],
) -> Automaton {
    let mut alphabet = Alphabet::new();
    for (_, e, _) in transitions {
        alphabet.insert(Event {
            name: e.to_string(),
            controllable: controllable.contains(e),
            observable: true,
        });
    }
    for e in controllable {
        alphabet.insert(Event::controllable(*e));
    }
    let mut b = AutomatonBuilder::new(name, alphabet);
    let mut ids = std::collections::HashMap::new();
    let mut state = |b: &mut AutomatonBuilder, s: &str| -> StateId {
        *ids.entry(s.to_string())
            .or_insert_with(|| b.add_state(Some(s.to_string())))
    };
    for s in initial {
        let q = state(&mut b, s);
        b.add_initial(q);
    }
    for (s, e, t) in transitions {
        let q = state(&mut b, s);
        let r = state(&mut b, t);
        let ev = b.alphabet().get(e).expect("event inserted above");
        b.add_transition(q, ev, r);
    }
    for s in marked {
        let q = state(&mut b, s);
        b.set_marked(q, true);
    }
    b.build()
}

impl Automaton {
    /// Assembles an automaton from a compressed-row table whose rows are already sorted and
    /// deduplicated (used by the composition algorithms, which emit rows in order).
    pub(crate) fn from_rows(
        name: String,
        alphabet: Alphabet,
        state_names: Vec<Option<String>>,
        mut initial: Vec<StateId>,
        marked: Vec<bool>,
        offsets: Vec<u32>,
        edges: Vec<Edge>,
    ) -> Automaton {
        debug_assert_eq!(offsets.len(), marked.len() + 1);
        debug_assert_eq!(state_names.len(), marked.len());
        initial.sort_unstable();
        initial.dedup();
        Automaton {
            name,
            alphabet,
            state_names,
            initial,
            marked,
            offsets,
            edges,
        }
    }
}
