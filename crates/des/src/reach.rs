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
///
/// Only the predecessor *sources* are needed, so the reverse table is a compressed-row array of
/// `u32` built by one counting sort, half the size of [`Automaton::reverse`].
pub fn coaccessible_mask(a: &Automaton) -> Vec<bool> {
    let n = a.num_states();
    let mut offsets = vec![0u32; n + 1];
    for q in a.states() {
        for x in a.edges(q) {
            offsets[x.target.index() + 1] += 1;
        }
    }
    for i in 0..n {
        offsets[i + 1] += offsets[i];
    }
    let mut fill = offsets.clone();
    let mut sources = vec![0u32; a.num_transitions()];
    for q in a.states() {
        for x in a.edges(q) {
            let slot = &mut fill[x.target.index()];
            sources[*slot as usize] = q.as_u32();
            *slot += 1;
        }
    }
    let mut seen = a.marking().to_vec();
    let mut stack: Vec<u32> = a.marked_states().map(|q| q.as_u32()).collect();
    while let Some(q) = stack.pop() {
        let row = &sources[offsets[q as usize] as usize..offsets[q as usize + 1] as usize];
        for &p in row {
            if !seen[p as usize] {
                seen[p as usize] = true;
                stack.push(p);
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::automaton::from_lists;

    #[test]
    fn masks_and_trim() {
        // 0 -a-> 1 -b-> 2 (marked); 1 -c-> 3 (dead end); 4 unreachable -a-> 2.
        let a = from_lists(
            "A",
            &[
                ("0", "a", "1"),
                ("1", "b", "2"),
                ("1", "c", "3"),
                ("4", "a", "2"),
            ],
            &["0"],
            &["2"],
            &[],
        );
        assert_eq!(accessible_mask(&a), vec![true, true, true, true, false]);
        assert_eq!(coaccessible_mask(&a), vec![true, true, true, false, true]);
        let t = trim(&a);
        assert_eq!((t.num_states(), t.num_transitions()), (3, 2));
        assert!(is_trim(&t));
        assert!(!is_trim(&a));
        assert_eq!(accessible(&a).num_states(), 4);
        assert_eq!(coaccessible(&a).num_states(), 4);
    }

    #[test]
    fn cycles_and_self_loops() {
        let a = from_lists(
            "A",
            &[
                ("0", "a", "0"),
                ("0", "b", "1"),
                ("1", "a", "0"),
                ("2", "a", "2"),
            ],
            &["0"],
            &["1"],
            &[],
        );
        assert_eq!(coaccessible_mask(&a), vec![true, true, false]);
        assert_eq!(trim(&a).num_states(), 2);
    }
}
