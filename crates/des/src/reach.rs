//! Accessibility, coaccessibility and trimming (Cassandras & Lafortune, section 2.2.1).
//!
//! A state is *accessible* when some string leads to it from an initial state, and
//! *coaccessible* when some string leads from it to a marked state; `trim` keeps the states that
//! are both.

use crate::automaton::Automaton;
use crate::id::StateId;

/// The accessible states, as a mask over state ids.
pub fn accessible_mask(a: &Automaton) -> Vec<bool> {
    let mut seen = vec![false; a.num_states()];
    let mut stack: Vec<StateId> = Vec::new();
    for &q in a.initial() {
        if !seen[q.index()] {
            seen[q.index()] = true;
            stack.push(q);
        }
    }
    while let Some(q) = stack.pop() {
        for x in a.edges(q) {
            if !seen[x.target.index()] {
                seen[x.target.index()] = true;
                stack.push(x.target);
            }
        }
    }
    seen
}

/// The coaccessible states, as a mask over state ids (backward search from the marked states).
pub fn coaccessible_mask(a: &Automaton) -> Vec<bool> {
    let rev = a.reverse();
    let mut seen = a.marking().to_vec();
    let mut stack: Vec<StateId> = a.marked_states().collect();
    while let Some(q) = stack.pop() {
        for x in rev.incoming(q) {
            if !seen[x.target.index()] {
                seen[x.target.index()] = true;
                stack.push(x.target);
            }
        }
    }
    seen
}

/// The accessible part of `a`.
pub fn accessible(a: &Automaton) -> Automaton {
    a.restrict(&accessible_mask(a)).0
}

/// The coaccessible part of `a`.
pub fn coaccessible(a: &Automaton) -> Automaton {
    a.restrict(&coaccessible_mask(a)).0
}

/// The trim part of `a`: the states that are both accessible and coaccessible.
pub fn trim(a: &Automaton) -> Automaton {
    let acc = accessible_mask(a);
    let co = coaccessible_mask(a);
    let keep: Vec<bool> = acc.iter().zip(&co).map(|(&x, &y)| x && y).collect();
    a.restrict(&keep).0
}

/// Whether every state of `a` is accessible and coaccessible.
pub fn is_trim(a: &Automaton) -> bool {
    let acc = accessible_mask(a);
    let co = coaccessible_mask(a);
    acc.iter().zip(&co).all(|(&x, &y)| x && y)
}
