//! State minimization of deterministic automata by partition refinement (Hopcroft's "process the
//! smaller half" strategy, in the form of Valmari & Lehtinen, "Efficient minimization of DFAs
//! with partial transition functions", STACS 2008), `O(m log n)` for `m` transitions.
//!
//! A few rounds of Moore's refinement (hashed signatures) run first: they are cheap linear
//! passes, and when they reach a partition that is verified stable, that partition is the answer
//! and the Hopcroft loop (bound by chains of cache misses) is skipped; otherwise the Hopcroft loop
//! starts from them, which keeps the `O(m log n)` bound for inputs that need many rounds.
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

/// The minimal deterministic automaton with the same generated and marked languages as `a`.
///
/// States of the result are anonymous and numbered in breadth-first order from the initial state
/// (events in id order), so equal languages over the same alphabet give identical results.
/// Errors with [`DesError::NotDeterministic`] (or [`DesError::NoInitialState`]) when `a` is not
/// deterministic; determinize first.
pub fn minimize(a: &Automaton) -> Result<Automaton> {
    a.require_deterministic()?;
    // Classes of all states, reachable or not: the classes reachable from the initial one are
    // those of the accessible part (each is the residual language after some string), and a
    // representative of a class has the class's moves whether it is reachable or not. This
    // avoids copying the accessible part.
    let class = language_classes(a, true)?;
    let classes = class.iter().map(|&c| c as usize + 1).max().unwrap_or(0);
    // A representative per class, then a breadth-first renumbering from the initial class.
    let mut rep = vec![u32::MAX; classes];
    for q in a.states() {
        let c = class[q.index()] as usize;
        if rep[c] == u32::MAX {
            rep[c] = q.as_u32();
        }
    }
    let init = a.initial_state().ok_or_else(|| DesError::NoInitialState {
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
        marked.push(a.is_marked(q));
        for x in a.edges(q) {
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
        a.alphabet().clone(),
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
    let (initial, count, stable) = moore_rounds(a, respect_marking);
    if stable {
        return Ok(first_seen_numbering(&initial));
    }
    Ok(first_seen_numbering(&hopcroft(a, &initial, count)))
}

/// The classes numbered in order of their first element.
fn first_seen_numbering(class: &[u32]) -> Vec<u32> {
    let mut renumber = vec![u32::MAX; class.len()];
    let mut next = 0u32;
    class
        .iter()
        .map(|&c| {
            let slot = &mut renumber[c as usize];
            if *slot == u32::MAX {
                *slot = next;
                next += 1;
            }
            *slot
        })
        .collect()
}

/// The coarsest stable refinement of the partition `initial` (with `count` classes, class 0 a
/// largest): Valmari & Lehtinen's loop. Returns a block id per state.
fn hopcroft(a: &Automaton, initial: &[u32], count: usize) -> Vec<u32> {
    let n = a.num_states();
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

    let mut blocks = Partition::from_classes(initial, count);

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
            cords.slot[t].loc = *slot as u32;
            *slot += 1;
        }
        cords.sets = 0;
        for e in 0..k {
            if start[e + 1] > start[e] {
                let c = cords.sets;
                cords.range[c] = Range {
                    first: start[e] as u32,
                    past: start[e + 1] as u32,
                    marks: 0,
                };
                for i in start[e]..start[e + 1] {
                    cords.slot[cords.elems[i] as usize].set = c as u32;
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
        for i in cords.range[c].first..cords.range[c].past {
            blocks.mark(tail[cords.elems[i as usize] as usize]);
        }
        blocks.split();
        c += 1;
        while b < blocks.sets {
            for i in blocks.range[b].first..blocks.range[b].past {
                let q = blocks.elems[i as usize] as usize;
                for &t in &incoming[in_off[q]..in_off[q + 1]] {
                    cords.mark(t);
                }
            }
            cords.split();
            b += 1;
        }
    }

    (0..n).map(|q| blocks.set_of(q) as u32).collect()
}

/// Rounds of Moore's refinement run before the Hopcroft loop. Each is one pass over the
/// transitions whose memory accesses are independent (so they overlap), where the Hopcroft loop
/// chains several cache misses per mark; most automata stabilize within a few rounds and skip the
/// Hopcroft loop, and the loop keeps the worst case (long chains) at `O(m log n)`.
const MOORE_ROUNDS: usize = 32;

/// A partition coarser than language equivalence that respects the marking (so a valid start for
/// the Hopcroft loop, whose result is the coarsest stable refinement of its start): the marking
/// (or nothing), refined by at most [`MOORE_ROUNDS`] rounds of "same block, and the same block
/// under every event".
///
/// Signatures are compared by a 64-bit hash only. Equivalent states always get equal hashes, so a
/// collision can only merge inequivalent states, which the Hopcroft loop then separates: the
/// result stays exact. Returns the class of every state, the number of classes, and whether the
/// partition is already stable (then it is language equivalence and the Hopcroft loop is not
/// needed); when it is not, class 0 is a largest one (the one the Hopcroft loop never processes).
fn moore_rounds(a: &Automaton, respect_marking: bool) -> (Vec<u32>, usize, bool) {
    let n = a.num_states();
    let marked = a.num_marked();
    let split = respect_marking && marked > 0 && marked < n;
    let mut block: Vec<u32> = if split {
        a.marking().iter().map(|&m| u32::from(m)).collect()
    } else {
        vec![0; n]
    };
    // The number of distinct classes (ids are dense from the start).
    let mut count = if split { 2 } else { usize::from(n > 0) };
    let mut keyed: Vec<(u64, u32)> = Vec::with_capacity(n);
    let mut next = vec![0u32; n];
    for _ in 0..MOORE_ROUNDS {
        keyed.clear();
        for q in a.states() {
            let mut h = mix(u64::from(block[q.index()]));
            for x in a.edges(q) {
                h =
                    mix(h
                        ^ (u64::from(x.event.as_u32()) << 32 | u64::from(block[x.target.index()])));
            }
            // The lowest bit is the marking itself, so that no collision mixes marked and
            // unmarked states.
            let low = respect_marking && a.is_marked(q);
            keyed.push(((h & !1) | u64::from(low), q.as_u32()));
        }
        keyed.sort_unstable();
        let mut classes = 0u32;
        for (i, &(h, q)) in keyed.iter().enumerate() {
            if i == 0 || keyed[i - 1].0 != h {
                classes += 1;
            }
            next[q as usize] = classes - 1;
        }
        std::mem::swap(&mut block, &mut next);
        let unchanged = classes as usize == count;
        count = classes as usize;
        if unchanged {
            break;
        }
    }
    if is_stable(a, &block, count) {
        return (block, count, true);
    }
    // Make a largest class number 0.
    let mut size = vec![0usize; count];
    for &b in &block {
        size[b as usize] += 1;
    }
    if let Some(big) = (0..count).max_by_key(|&c| size[c])
        && big != 0
    {
        for b in &mut block {
            if *b == 0 {
                *b = big as u32;
            } else if *b == big as u32 {
                *b = 0;
            }
        }
    }
    (block, count, false)
}

/// Whether every class of `block` is stable: its states agree on marking (when the classes come
/// from a marking-respecting start, they do by construction) and on `(event, class of target)`
/// for every event. A stable partition coarser than language equivalence is language
/// equivalence.
fn is_stable(a: &Automaton, block: &[u32], count: usize) -> bool {
    let mut rep = vec![u32::MAX; count];
    a.states().all(|q| {
        let r = &mut rep[block[q.index()] as usize];
        if *r == u32::MAX {
            *r = q.as_u32();
            return true;
        }
        let (x, y) = (a.edges(StateId::from_u32(*r)), a.edges(q));
        x.len() == y.len()
            && x.iter().zip(y).all(|(u, v)| {
                u.event == v.event && block[u.target.index()] == block[v.target.index()]
            })
    })
}

/// A 64-bit mixing step (the finalizer of splitmix64).
fn mix(mut x: u64) -> u64 {
    x = x.wrapping_add(0x9e37_79b9_7f4a_7c15);
    x = (x ^ (x >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    x = (x ^ (x >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    x ^ (x >> 31)
}

/// A refinable partition of `0..n` (Valmari & Lehtinen): the elements of set `s` are
/// `elems[range[s].first..range[s].past]`; marked elements are moved to the front of their set,
/// and [`Partition::split`] makes the marked (or the unmarked) part a new set, whichever is
/// smaller. Per-element and per-set fields are packed together: `mark` is memory bound.
struct Partition {
    sets: usize,
    elems: Vec<u32>,
    slot: Vec<Slot>,
    range: Vec<Range>,
    touched: Vec<u32>,
}

/// Where an element is: its index in `elems` and its set.
#[derive(Clone, Copy)]
struct Slot {
    loc: u32,
    set: u32,
}

/// A set's run in `elems` and how many of its elements are marked.
#[derive(Clone, Copy)]
struct Range {
    first: u32,
    past: u32,
    marks: u32,
}

impl Partition {
    fn new(n: usize) -> Self {
        let mut range = vec![
            Range {
                first: 0,
                past: 0,
                marks: 0
            };
            n.max(1)
        ];
        range[0].past = n as u32;
        Partition {
            sets: usize::from(n > 0),
            elems: (0..n as u32).collect(),
            slot: (0..n as u32).map(|loc| Slot { loc, set: 0 }).collect(),
            range,
            touched: Vec::new(),
        }
    }

    /// The partition of `0..class.len()` into the `count` given classes, numbered as given.
    fn from_classes(class: &[u32], count: usize) -> Self {
        let n = class.len();
        let mut p = Partition::new(n);
        if n == 0 {
            return p;
        }
        let mut start = vec![0u32; count + 1];
        for &c in class {
            start[c as usize + 1] += 1;
        }
        for c in 0..count {
            start[c + 1] += start[c];
            p.range[c] = Range {
                first: start[c],
                past: start[c + 1],
                marks: 0,
            };
        }
        let mut fill = start;
        for (e, &c) in class.iter().enumerate() {
            let at = fill[c as usize];
            p.elems[at as usize] = e as u32;
            p.slot[e] = Slot { loc: at, set: c };
            fill[c as usize] += 1;
        }
        p.sets = count;
        p
    }

    fn set_of(&self, e: usize) -> usize {
        self.slot[e].set as usize
    }

    fn mark(&mut self, e: u32) {
        let Slot { loc, set } = self.slot[e as usize];
        let r = &mut self.range[set as usize];
        let j = r.first + r.marks;
        if loc < j {
            return; // already marked
        }
        if r.marks == 0 {
            self.touched.push(set);
        }
        r.marks += 1;
        let other = self.elems[j as usize];
        self.elems[loc as usize] = other;
        self.slot[other as usize].loc = loc;
        self.elems[j as usize] = e;
        self.slot[e as usize].loc = j;
    }

    fn split(&mut self) {
        while let Some(s) = self.touched.pop() {
            let s = s as usize;
            let r = self.range[s];
            let j = r.first + r.marks;
            self.range[s].marks = 0;
            if j == r.past {
                continue;
            }
            let z = self.sets;
            let (old, new) = if j - r.first <= r.past - j {
                ((j, r.past), (r.first, j))
            } else {
                ((r.first, j), (j, r.past))
            };
            self.range[s] = Range {
                first: old.0,
                past: old.1,
                marks: 0,
            };
            self.range[z] = Range {
                first: new.0,
                past: new.1,
                marks: 0,
            };
            for i in new.0..new.1 {
                self.slot[self.elems[i as usize] as usize].set = z as u32;
            }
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

    /// The Hopcroft loop alone, from the marking partition, agrees with the Moore rounds on
    /// random automata (most of which the Moore rounds settle, so this tests the loop itself).
    fn hopcroft_from_marking(a: &Automaton) -> Vec<u32> {
        let mut class: Vec<u32> = a.marking().iter().map(|&m| u32::from(m)).collect();
        let marked = a.num_marked();
        let count = usize::from(marked > 0) + usize::from(marked < a.num_states());
        if count == 1 {
            class.iter_mut().for_each(|c| *c = 0);
        } else if marked > a.num_states() - marked {
            class.iter_mut().for_each(|c| *c = 1 - *c);
        }
        first_seen_numbering(&hopcroft(a, &class, count))
    }

    proptest::proptest! {
        #[test]
        fn hopcroft_loop_agrees_with_moore_rounds(
            a in crate::arbitrary::automaton(crate::arbitrary::Params::deterministic(3, 12))
        ) {
            let (moore, _, stable) = moore_rounds(&a, true);
            proptest::prop_assert!(stable || a.num_states() > MOORE_ROUNDS);
            proptest::prop_assert_eq!(hopcroft_from_marking(&a), first_seen_numbering(&moore));
        }
    }

    #[test]
    fn long_chain_needs_the_hopcroft_loop() {
        // a^n with only the end marked: Moore's rounds separate one state per round.
        let names: Vec<String> = (0..=80).map(|i| i.to_string()).collect();
        let t: Vec<(&str, &str, &str)> = (0..80)
            .map(|i| (names[i].as_str(), "a", names[i + 1].as_str()))
            .collect();
        let a = from_lists("L", &t, &["0"], &["80"], &[]);
        let (_, _, stable) = moore_rounds(&a, true);
        assert!(!stable);
        assert_eq!(minimize(&a).unwrap().num_states(), 81);
        // Closing it into a cycle makes every state equivalent when nothing is marked.
        let mut t2 = t.clone();
        t2.push(("80", "a", "0"));
        let c = from_lists("C", &t2, &["0"], &[], &[]);
        assert_eq!(language_classes(&c, true).unwrap(), vec![0; 81]);
        // With one marked state on the cycle, all 81 are distinct again.
        let c = from_lists("C", &t2, &["0"], &["40"], &[]);
        assert_eq!(minimize(&c).unwrap().num_states(), 81);
        let mut u = language_classes(&c, true).unwrap();
        u.sort_unstable();
        u.dedup();
        assert_eq!(u.len(), 81);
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
