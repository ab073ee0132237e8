//! State minimization of deterministic automata by partition refinement (Hopcroft's "process the
//! smaller half" strategy, in the form of Valmari & Lehtinen, "Efficient minimization of DFAs
//! with partial transition functions", STACS 2008), `O(m log n)` for `m` transitions.
//!
//! Two states are equivalent when they have the same future generated language and the same
//! future marked language; an undefined move behaves as a move to an implicit sink that is
//! distinguished from every real state, so the automaton is never completed. The quotient of the
//! accessible part by this equivalence is the minimal deterministic automaton for `(L, Lm)`, the
//! canonical state minimization (as libFAUDES `StateMin`, which does not complete either).
//!
//! [`language_classes`] exposes the equivalence itself; the decomposability check uses it for
//! DC2 (MATH.md section 2.5: "compute the language-equivalence classes once").

use crate::automaton::{Automaton, Edge};
use crate::error::{DesError, Result};
use crate::id::StateId;
use crate::reach::accessible;

/// The minimal deterministic automaton with the same generated and marked languages as `a`.
///
/// States of the result are anonymous and numbered in breadth-first order from the initial state
/// (events in id order), so equal languages over the same alphabet give identical results.
/// Errors with [`DesError::NotDeterministic`] (or [`DesError::NoInitialState`]) when `a` is not
/// deterministic; determinize first.
pub fn minimize(a: &Automaton) -> Result<Automaton> {
    a.require_deterministic()?;
    let acc = accessible(a);
    let class = language_classes(&acc, true)?;
    let classes = class.iter().map(|&c| c as usize + 1).max().unwrap_or(0);
    // A representative per class, then a breadth-first renumbering from the initial class.
    let mut rep = vec![u32::MAX; classes];
    for q in acc.states() {
        let c = class[q.index()] as usize;
        if rep[c] == u32::MAX {
            rep[c] = q.as_u32();
        }
    }
    let init = acc
        .initial_state()
        .ok_or_else(|| DesError::NoInitialState {
            automaton: a.name().to_string(),
        })?;
    let mut new_id = vec![u32::MAX; classes];
    let mut order: Vec<u32> = vec![class[init.index()]];
    new_id[class[init.index()] as usize] = 0;
    let mut offsets = vec![0u32];
    let mut edges: Vec<Edge> = Vec::new();
    let mut marked = Vec::with_capacity(classes);
    let mut i = 0;
    while i < order.len() {
        let q = StateId::from_u32(rep[order[i] as usize]);
        marked.push(acc.is_marked(q));
        for x in acc.edges(q) {
            let c = class[x.target.index()] as usize;
            if new_id[c] == u32::MAX {
                new_id[c] = order.len() as u32;
                order.push(c as u32);
            }
            edges.push(Edge {
                event: x.event,
                target: StateId::from_u32(new_id[c]),
            });
        }
        offsets.push(edges.len() as u32);
        i += 1;
    }
    let n = order.len();
    Ok(Automaton::from_rows(
        a.name().to_string(),
        acc.alphabet().clone(),
        vec![None; n],
        vec![StateId::new(0)],
        marked,
        offsets,
        edges,
    ))
}

/// The language-equivalence class of every state of `a` (all states, reachable or not): two
/// states get the same class id exactly when they have the same future generated language and,
/// when `respect_marking`, the same future marked language.
///
/// Class ids are dense, numbered in order of their first state. Needs at most one successor per
/// state and event (initial states do not matter), else [`DesError::NotDeterministic`].
pub fn language_classes(a: &Automaton, respect_marking: bool) -> Result<Vec<u32>> {
    let n = a.num_states();
    for q in a.states() {
        if a.edges(q).windows(2).any(|w| w[0].event == w[1].event) {
            return Err(DesError::NotDeterministic {
                automaton: a.name().to_string(),
                detail: format!(
                    "state '{}' has two successors under one event",
                    a.state_label(q)
                ),
            });
        }
    }
    // Transitions as parallel arrays: tail, label, head.
    let m = a.num_transitions();
    let mut tail = Vec::with_capacity(m);
    let mut label = Vec::with_capacity(m);
    let mut head = Vec::with_capacity(m);
    for (q, e, t) in a.transitions() {
        tail.push(q.as_u32());
        label.push(e.as_u32());
        head.push(t.as_u32());
    }

    let mut blocks = Partition::new(n);
    if respect_marking {
        for q in a.marked_states() {
            blocks.mark(q.as_u32());
        }
        blocks.split();
    }

    // Cords: transitions grouped by label (a counting sort), the splitters `(Q, e)`.
    let mut cords = Partition::new(m);
    if m > 0 {
        let k = a.alphabet().len();
        let mut start = vec![0usize; k + 1];
        for &l in &label {
            start[l as usize + 1] += 1;
        }
        for e in 0..k {
            start[e + 1] += start[e];
        }
        let mut fill = start.clone();
        for (t, &l) in label.iter().enumerate() {
            let slot = &mut fill[l as usize];
            cords.elems[*slot] = t as u32;
            cords.loc[t] = *slot as u32;
            *slot += 1;
        }
        cords.sets = 0;
        for e in 0..k {
            if start[e + 1] > start[e] {
                let c = cords.sets;
                cords.first[c] = start[e] as u32;
                cords.past[c] = start[e + 1] as u32;
                for i in start[e]..start[e + 1] {
                    cords.set_of[cords.elems[i] as usize] = c as u32;
                }
                cords.sets += 1;
            }
        }
    }

    // Incoming transitions of every state.
    let mut in_off = vec![0usize; n + 1];
    for &h in &head {
        in_off[h as usize + 1] += 1;
    }
    for q in 0..n {
        in_off[q + 1] += in_off[q];
    }
    let mut incoming = vec![0u32; m];
    let mut fill = in_off.clone();
    for (t, &h) in head.iter().enumerate() {
        incoming[fill[h as usize]] = t as u32;
        fill[h as usize] += 1;
    }

    // Main loop: every cord splits the blocks by the tails of its transitions; every new block
    // (always the smaller half of a split) splits the cords by the transitions entering it.
    let mut b = 1;
    let mut c = 0;
    while c < cords.sets {
        for i in cords.first[c]..cords.past[c] {
            blocks.mark(tail[cords.elems[i as usize] as usize]);
        }
        blocks.split();
        c += 1;
        while b < blocks.sets {
            for i in blocks.first[b]..blocks.past[b] {
                let q = blocks.elems[i as usize] as usize;
                for &t in &incoming[in_off[q]..in_off[q + 1]] {
                    cords.mark(t);
                }
            }
            cords.split();
            b += 1;
        }
    }

    // Renumber classes in order of their first state.
    let mut renumber = vec![u32::MAX; blocks.sets.max(1)];
    let mut next = 0u32;
    Ok((0..n)
        .map(|q| {
            let s = blocks.set_of[q] as usize;
            if renumber[s] == u32::MAX {
                renumber[s] = next;
                next += 1;
            }
            renumber[s]
        })
        .collect())
}

/// A refinable partition of `0..n` (Valmari & Lehtinen): the elements of set `s` are
/// `elems[first[s]..past[s]]`; marked elements are moved to the front of their set, and
/// [`Partition::split`] makes the marked (or the unmarked) part a new set, whichever is smaller.
struct Partition {
    sets: usize,
    elems: Vec<u32>,
    loc: Vec<u32>,
    set_of: Vec<u32>,
    first: Vec<u32>,
    past: Vec<u32>,
    marks: Vec<u32>,
    touched: Vec<u32>,
}

impl Partition {
    fn new(n: usize) -> Self {
        let mut first = vec![0; n.max(1)];
        let mut past = vec![0; n.max(1)];
        first[0] = 0;
        past[0] = n as u32;
        Partition {
            sets: usize::from(n > 0),
            elems: (0..n as u32).collect(),
            loc: (0..n as u32).collect(),
            set_of: vec![0; n],
            first,
            past,
            marks: vec![0; n.max(1)],
            touched: Vec::new(),
        }
    }

    fn mark(&mut self, e: u32) {
        let s = self.set_of[e as usize] as usize;
        let i = self.loc[e as usize] as usize;
        let j = (self.first[s] + self.marks[s]) as usize;
        if i < j {
            return; // already marked
        }
        let other = self.elems[j];
        self.elems[i] = other;
        self.loc[other as usize] = i as u32;
        self.elems[j] = e;
        self.loc[e as usize] = j as u32;
        if self.marks[s] == 0 {
            self.touched.push(s as u32);
        }
        self.marks[s] += 1;
    }

    fn split(&mut self) {
        while let Some(s) = self.touched.pop() {
            let s = s as usize;
            let j = self.first[s] + self.marks[s];
            self.marks[s] = 0;
            if j == self.past[s] {
                continue;
            }
            let z = self.sets;
            if j - self.first[s] <= self.past[s] - j {
                self.first[z] = self.first[s];
                self.past[z] = j;
                self.first[s] = j;
            } else {
                self.past[z] = self.past[s];
                self.first[z] = j;
                self.past[s] = j;
            }
            for i in self.first[z]..self.past[z] {
                self.set_of[self.elems[i as usize] as usize] = z as u32;
            }
            self.marks[z] = 0;
            self.sets += 1;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::automaton::from_lists;

    #[test]
    fn textbook_dfa_minimizes_to_known_size() {
        // Strings over {a, b} ending in "ab", with redundant states: 0,2 and 1,3 are equivalent.
        let a = from_lists(
            "A",
            &[
                ("0", "a", "1"),
                ("0", "b", "2"),
                ("1", "a", "3"),
                ("1", "b", "4"),
                ("2", "a", "1"),
                ("2", "b", "0"),
                ("3", "a", "3"),
                ("3", "b", "4"),
                ("4", "a", "1"),
                ("4", "b", "2"),
                ("5", "a", "5"),
            ],
            &["0"],
            &["4"],
            &[],
        );
        let m = minimize(&a).unwrap();
        assert_eq!(m.num_states(), 3);
        assert_eq!(m.num_transitions(), 6);
        assert_eq!(m.num_marked(), 1);
        assert!(m.is_marked(m.run_names(&["b", "a", "a", "b"]).unwrap()));
        assert!(!m.is_marked(m.run_names(&["a", "b", "a"]).unwrap()));
    }

    #[test]
    fn partial_moves_are_not_completed() {
        // x -a-> y, y -a-> z, z has no move; all unmarked: three distinct generated futures.
        let a = from_lists("P", &[("x", "a", "y"), ("y", "a", "z")], &["x"], &[], &[]);
        assert_eq!(minimize(&a).unwrap().num_states(), 3);
        // A cycle generates a^* from every state: one state.
        let c = from_lists(
            "C",
            &[("x", "a", "y"), ("y", "a", "z"), ("z", "a", "x")],
            &["x"],
            &[],
            &[],
        );
        let m = minimize(&c).unwrap();
        assert_eq!((m.num_states(), m.num_transitions()), (1, 1));
    }

    #[test]
    fn marking_can_be_ignored_by_classes() {
        let a = from_lists(
            "M",
            &[("x", "a", "y"), ("y", "a", "x")],
            &["x"],
            &["x"],
            &[],
        );
        assert_eq!(language_classes(&a, true).unwrap(), vec![0, 1]);
        assert_eq!(language_classes(&a, false).unwrap(), vec![0, 0]);
        assert_eq!(minimize(&a).unwrap().num_states(), 2);
    }

    #[test]
    fn nondeterministic_input_is_an_error() {
        let a = from_lists("N", &[("x", "a", "y"), ("x", "a", "x")], &["x"], &[], &[]);
        assert!(matches!(
            minimize(&a),
            Err(DesError::NotDeterministic { .. })
        ));
        assert!(matches!(
            language_classes(&a, true),
            Err(DesError::NotDeterministic { .. })
        ));
    }

    #[test]
    fn long_chain_of_distinct_states() {
        // a^n with only the end marked: n + 1 classes, none merge.
        let names: Vec<String> = (0..=50).map(|i| i.to_string()).collect();
        let t: Vec<(&str, &str, &str)> = (0..50)
            .map(|i| (names[i].as_str(), "a", names[i + 1].as_str()))
            .collect();
        let a = from_lists("L", &t, &["0"], &["50"], &[]);
        assert_eq!(minimize(&a).unwrap().num_states(), 51);
    }
}
