//! What the differential tests share: random compositions of small automata.

use des::Automaton;
use des::arbitrary::{Params, automaton};
use proptest::prelude::*;

/// Compositions of 2 to 6 automata of up to 5 states over 6 events (deterministic or not),
/// dense, with `marked_percent` of their states marked.
pub fn automata(deterministic: bool, marked_percent: u32) -> impl Strategy<Value = Vec<Automaton>> {
    (2usize..=6).prop_flat_map(move |n| {
        let mut p = if deterministic {
            Params::deterministic(6, 5)
        } else {
            Params::nondeterministic(6, 5)
        };
        p.density = 75;
        p.marked_percent = marked_percent;
        proptest::collection::vec(automaton(p), n)
    })
}
