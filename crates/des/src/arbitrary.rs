//! Random automata for property tests and differential tests, built size-first (`STYLE.md`:
//! pick the number of states, then in-range transitions; never filter).
//!
//! Enabled by the `arbitrary` feature. Events come from a pool [`Alphabet`] whose flags are fixed,
//! so that automata drawn for one test agree on every shared event's flags.

use proptest::prelude::*;
use proptest::sample::subsequence;

use crate::alphabet::{Alphabet, Event};
use crate::automaton::{Automaton, AutomatonBuilder};
use crate::id::{EventId, StateId};

/// The shape of the random automata to draw.
#[derive(Clone, Debug)]
pub struct Params {
    /// The event pool; every automaton uses a nonempty subset of it (or all of it, see
    /// [`Params::full_alphabet`]).
    pub pool: Alphabet,
    /// At least one state, at most this many.
    pub max_states: usize,
    /// Whether the automaton is deterministic (one initial state, one successor per event).
    pub deterministic: bool,
    /// For deterministic automata, the chance in percent that an event is enabled at a state;
    /// for nondeterministic ones the average number of edges per state is about
    /// `density * |E| / 100`.
    pub density: u32,
    /// The chance in percent that a state is marked.
    pub marked_percent: u32,
    /// Whether every automaton uses the whole pool as its alphabet.
    pub full_alphabet: bool,
}

/// A pool of `n` events named `a`, `b`, ... (then `e26`, `e27`, ...); every third event, starting
/// with the second, is uncontrollable.
pub fn pool(n: usize) -> Alphabet {
    Alphabet::from_events((0..n).map(|i| {
        let name = if i < 26 {
            ((b'a' + i as u8) as char).to_string()
        } else {
            format!("e{i}")
        };
        Event {
            name,
            controllable: i % 3 != 1,
            observable: true,
        }
    }))
}

impl Params {
    /// Deterministic automata over a pool of `events` events with up to `max_states` states.
    pub fn deterministic(events: usize, max_states: usize) -> Self {
        Params {
            pool: pool(events),
            max_states,
            deterministic: true,
            density: 45,
            marked_percent: 40,
            full_alphabet: false,
        }
    }

    /// Nondeterministic automata (possibly several initial states) of the same shape.
    pub fn nondeterministic(events: usize, max_states: usize) -> Self {
        Params {
            deterministic: false,
            ..Self::deterministic(events, max_states)
        }
    }
}

/// A strategy for automata of the given shape.
pub fn automaton(params: Params) -> impl Strategy<Value = Automaton> {
    let k = params.pool.len().max(1);
    let max_states = params.max_states.max(1);
    (1..=max_states).prop_flat_map(move |n| {
        let p = params.clone();
        let events = if p.full_alphabet {
            Just((0..k).collect::<Vec<usize>>()).boxed()
        } else {
            subsequence((0..k).collect::<Vec<usize>>(), 1..=k).boxed()
        };
        let marked = proptest::collection::vec(0..100u32, n);
        let (edges, inits) = if p.deterministic {
            (
                proptest::collection::vec((0..100u32, 0..n), n * k).boxed(),
                proptest::collection::vec(0..n, 1..=1).boxed(),
            )
        } else {
            let m = (n * k * p.density as usize / 100).max(1);
            (
                proptest::collection::vec((0..(n * k) as u32, 0..n), 0..=2 * m).boxed(),
                proptest::collection::vec(0..n, 1..=2).boxed(),
            )
        };
        (events, marked, edges, inits).prop_map(move |(events, marked, edges, inits)| {
            build(&p, n, k, &events, &marked, &edges, &inits)
        })
    })
}

fn build(
    p: &Params,
    n: usize,
    k: usize,
    events: &[usize],
    marked: &[u32],
    edges: &[(u32, usize)],
    inits: &[usize],
) -> Automaton {
    let alphabet = Alphabet::from_events(events.iter().map(|&i| p.pool.events()[i].clone()));
    let mut b = AutomatonBuilder::new("random", alphabet);
    b.add_states(n);
    for (q, &m) in marked.iter().enumerate() {
        b.set_marked(StateId::new(q), m < p.marked_percent);
    }
    for &q in inits {
        b.add_initial(StateId::new(q));
    }
    let used = events.len();
    if p.deterministic {
        for (slot, &(roll, t)) in edges.iter().enumerate() {
            let (q, e) = (slot / k, slot % k);
            if e < used && roll < p.density {
                b.add_transition(StateId::new(q), EventId::new(e), StateId::new(t));
            }
        }
    } else {
        for &(slot, t) in edges {
            let (q, e) = (slot as usize / k, slot as usize % k);
            if e < used {
                b.add_transition(StateId::new(q), EventId::new(e), StateId::new(t));
            }
        }
    }
    b.build()
}
