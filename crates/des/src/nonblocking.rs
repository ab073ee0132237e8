//! Nonblocking and nonconflict: the property behind the paper's Lemma 2 (modular supervisors,
//! after Kumar & Garg 1995 and Wonham & Ramadge 1988).
//!
//! An automaton is *nonblocking* when every accessible state is coaccessible: from every state
//! the system can reach, some string still leads to a marked state (Cassandras & Lafortune 2008,
//! section 2.5.1; MATH.md 3.1). Automata `A_1, ..., A_n` are *nonconflicting* when their
//! parallel composition `A_1 || ... || A_n` is nonblocking (MATH.md 3.4). That is the check
//! behind the paper's Lemma 2: the conjunction `S_1 || S_2 || A` of nonblocking modular
//! supervisors is nonblocking exactly when they do not conflict (Wonham & Ramadge's modular
//! theorem). The paper states the lemma for prefix-closed specifications, where conflict at the
//! language level cannot arise, but blocking with respect to the plant's marking still can, so
//! `nonconflicting(&[s1, s2, plant])` is the obligation to discharge.
//!
//! The decision costs one forward and one backward search, linear in states plus transitions
//! (the algorithmic check of MATH.md 3.4). Only when the property fails is a witness built: a
//! breadth-first search with parent links from the initial states gives a *shortest* path to an
//! accessible state from which no marked state can be reached.
//!
//! ## Example
//! Two users that each need events `a` and `b`, in opposite orders, deadlock together although
//! each is nonblocking alone:
//! ```
//! use des::automaton::from_lists;
//! use des::nonblocking::{is_nonblocking, nonconflicting};
//! let a = from_lists("A", &[("0", "a", "1"), ("1", "b", "2")], &["0"], &["2"], &[]);
//! let b = from_lists("B", &[("0", "b", "1"), ("1", "a", "2")], &["0"], &["2"], &[]);
//! assert!(is_nonblocking(&a).holds() && is_nonblocking(&b).holds());
//! let verdict = nonconflicting(&[&a, &b]);
//! assert_eq!(verdict.witness().expect("they conflict").states, ["0|0"]);
//! ```

use serde::Serialize;

use crate::automaton::Automaton;
use crate::compose::{ComposeOptions, sync_with};
use crate::error::DesError;
use crate::id::{EventId, StateId};
use crate::verdict::Verdict;

/// A shortest path from an initial state to a blocking state (accessible, not coaccessible).
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct BlockingWitness {
    /// The events of the path, by name.
    pub events: Vec<String>,
    /// The labels of the states visited, starting with the initial state and ending with the
    /// blocking state (one more entry than `events`). States of a composition are labelled by
    /// their component tuple `q1|q2|...`.
    pub states: Vec<String>,
}

impl BlockingWitness {
    /// The label of the blocking state the path ends in.
    pub fn blocking_state(&self) -> &str {
        self.states.last().map(String::as_str).unwrap_or("")
    }
}

impl std::fmt::Display for BlockingWitness {
    /// Prints the path as `q0 --e1--> q1 --e2--> ... qk (blocking)`.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let mut states = self.states.iter();
        if let Some(first) = states.next() {
            write!(f, "{first}")?;
        }
        for (e, q) in self.events.iter().zip(states) {
            write!(f, " --{e}--> {q}")?;
        }
        write!(f, " (blocking: no marked state is reachable)")
    }
}

/// Whether `a` is nonblocking: every state reachable from an initial state can reach a marked
/// state. Works for nondeterministic automata too.
///
/// An automaton without initial states generates the empty language and is nonblocking.
/// When violated, the witness is a shortest path (fewest events) to a blocking state.
pub fn is_nonblocking(a: &Automaton) -> Verdict<BlockingWitness> {
    match blocking_states(a) {
        None => Verdict::Holds,
        Some(blocking) => Verdict::Violated(shortest_path_to(a, &blocking)),
    }
}

/// Whether the parallel composition of `operands` is nonblocking (nonconflict, MATH.md 3.4).
///
/// The witness is a shortest path in the composition whose states are labelled by their
/// component tuples `q1|q2|...`. Zero operands compose to the empty automaton, which is
/// nonblocking.
pub fn nonconflicting(operands: &[&Automaton]) -> Verdict<BlockingWitness> {
    nonconflicting_with(operands, None)
}

/// [`nonconflicting`] with a budget on the composition: when it would exceed `max_states`
/// reachable states the verdict is [`Verdict::Unknown`] with the reason.
pub fn nonconflicting_with(
    operands: &[&Automaton],
    max_states: Option<usize>,
) -> Verdict<BlockingWitness> {
    let options = ComposeOptions {
        max_states,
        ..ComposeOptions::default()
    };
    nonconflicting_counted(operands, &options).0
}

/// [`nonconflicting`] under the state budget and the limit of `options` (whose naming this
/// function decides: anonymous states, named ones for a witness), and the states and
/// transitions of the composition when it was built. When the composition would exceed the
/// budget or the limit stops it, the verdict is [`Verdict::Unknown`] with the reason.
pub fn nonconflicting_counted(
    operands: &[&Automaton],
    options: &ComposeOptions,
) -> (Verdict<BlockingWitness>, Option<(usize, usize)>) {
    let anonymous = ComposeOptions {
        name_states: false,
        ..options.clone()
    };
    let composed = match sync_with(operands, &anonymous) {
        Ok(c) => c,
        Err(e) => return (unknown(e), None),
    };
    let counts = Some((composed.num_states(), composed.num_transitions()));
    if is_nonblocking(&composed).holds() {
        return (Verdict::Holds, counts);
    }
    drop(composed);
    // Names are only worth their cost for the witness. Composition is deterministic (breadth
    // first from the same initial tuples), so the named run has the same states and ids.
    let named = ComposeOptions {
        name_states: true,
        ..options.clone()
    };
    let verdict = match sync_with(operands, &named) {
        Ok(c) => is_nonblocking(&c),
        Err(e) => unknown(e),
    };
    (verdict, counts)
}

fn unknown(e: DesError) -> Verdict<BlockingWitness> {
    Verdict::Unknown(format!("the composition was not built: {e}"))
}

/// The blocking states of `a` (accessible and not coaccessible) as a mask, or `None` when there
/// are none.
///
/// Breadth-first search forward from the initial states, counting in-degrees on the way; a
/// compact reverse table (sources only) of the accessible part; breadth-first search backward
/// from the accessible marked states. Queues rather than stacks, and rows filled in forward
/// search order, keep the memory access close to sequential on automata numbered breadth first
/// (every composition): on the 524,288-state transfer line this is several times faster than
/// depth-first search. A path from an accessible state to a mark stays in the accessible part,
/// so leaving out the other edges loses nothing.
fn blocking_states(a: &Automaton) -> Option<Vec<bool>> {
    let n = a.num_states();
    let mut accessible = vec![false; n];
    let mut queue: Vec<u32> = Vec::new();
    for &q in a.initial() {
        if !accessible[q.index()] {
            accessible[q.index()] = true;
            queue.push(q.as_u32());
        }
    }
    // offsets[t + 1] counts the edges entering t from accessible states, then is summed.
    let mut offsets = vec![0u32; n + 1];
    let mut head = 0;
    while head < queue.len() {
        let q = queue[head];
        head += 1;
        for x in a.edges(StateId::from_u32(q)) {
            let t = x.target.index();
            offsets[t + 1] += 1;
            if !accessible[t] {
                accessible[t] = true;
                queue.push(t as u32);
            }
        }
    }
    for i in 0..n {
        offsets[i + 1] += offsets[i];
    }
    let mut fill = offsets.clone();
    let mut sources = vec![0u32; offsets[n] as usize];
    for &q in &queue {
        for x in a.edges(StateId::from_u32(q)) {
            let slot = &mut fill[x.target.index()];
            sources[*slot as usize] = q;
            *slot += 1;
        }
    }
    drop(fill);
    let mut coaccessible = vec![false; n];
    let mut back: Vec<u32> = Vec::new();
    for &q in &queue {
        if a.is_marked(StateId::from_u32(q)) {
            coaccessible[q as usize] = true;
            back.push(q);
        }
    }
    let mut head = 0;
    while head < back.len() {
        let q = back[head] as usize;
        head += 1;
        for &p in &sources[offsets[q] as usize..offsets[q + 1] as usize] {
            if !coaccessible[p as usize] {
                coaccessible[p as usize] = true;
                back.push(p);
            }
        }
    }
    if back.len() == queue.len() {
        return None;
    }
    Some(
        accessible
            .iter()
            .zip(&coaccessible)
            .map(|(&x, &y)| x && !y)
            .collect(),
    )
}

/// A shortest path from an initial state of `a` to some state where `target` is true; `target`
/// must contain an accessible state.
fn shortest_path_to(a: &Automaton, target: &[bool]) -> BlockingWitness {
    const NONE: u32 = u32::MAX;
    let n = a.num_states();
    // parent[q] = (predecessor, event) on a shortest path; roots point to themselves.
    let mut parent: Vec<(u32, u32)> = vec![(NONE, NONE); n];
    let mut queue: Vec<StateId> = Vec::new();
    for &q in a.initial() {
        if parent[q.index()].0 == NONE {
            parent[q.index()] = (q.as_u32(), NONE);
            queue.push(q);
        }
    }
    let mut head = 0;
    let mut found = None;
    while head < queue.len() {
        let q = queue[head];
        head += 1;
        if target[q.index()] {
            found = Some(q);
            break;
        }
        for x in a.edges(q) {
            let t = x.target.index();
            if parent[t].0 == NONE {
                parent[t] = (q.as_u32(), x.event.as_u32());
                queue.push(x.target);
            }
        }
    }
    let mut events = Vec::new();
    let mut states = Vec::new();
    if let Some(mut q) = found {
        loop {
            states.push(a.state_label(q));
            let (p, e) = parent[q.index()];
            if e == NONE {
                break;
            }
            events.push(a.alphabet().name(EventId::from_u32(e)).to_string());
            q = StateId::from_u32(p);
        }
    }
    events.reverse();
    states.reverse();
    BlockingWitness { events, states }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::automaton::from_lists;

    #[test]
    fn a_trim_cycle_is_nonblocking() {
        let m = from_lists(
            "M",
            &[("I", "s", "W"), ("W", "f", "I")],
            &["I"],
            &["I"],
            &["s"],
        );
        assert_eq!(is_nonblocking(&m), Verdict::Holds);
    }

    #[test]
    fn the_witness_is_a_shortest_path_to_a_blocking_state() {
        // Two routes into the dead end D: a long one via B, C and a short one via E. The trap
        // T is a cycle with no marked state, one step farther than D.
        let a = from_lists(
            "A",
            &[
                ("0", "a", "B"),
                ("B", "b", "C"),
                ("C", "c", "D"),
                ("0", "x", "E"),
                ("E", "y", "D"),
                ("0", "m", "M"),
                ("M", "back", "0"),
                ("E", "z", "F"),
                ("F", "w", "T"),
                ("T", "loop", "T"),
                ("E", "home", "M"),
                ("B", "hb", "M"),
                ("C", "hc", "M"),
                ("F", "hf", "M"),
            ],
            &["0"],
            &["M"],
            &[],
        );
        let v = is_nonblocking(&a);
        let w = v.witness().expect("D is reachable and cannot reach M");
        assert_eq!(w.events, ["x", "y"]);
        assert_eq!(w.states, ["0", "E", "D"]);
        assert_eq!(w.blocking_state(), "D");
        assert_eq!(
            w.to_string(),
            "0 --x--> E --y--> D (blocking: no marked state is reachable)"
        );
    }

    #[test]
    fn an_initial_blocking_state_gives_the_empty_path() {
        let a = from_lists("A", &[("0", "a", "1")], &["0"], &[], &[]);
        let w = is_nonblocking(&a)
            .witness()
            .cloned()
            .expect("nothing is marked");
        assert!(w.events.is_empty());
        assert_eq!(w.states, ["0"]);
    }

    #[test]
    fn unreachable_blocking_states_do_not_count() {
        let a = from_lists(
            "A",
            &[("0", "a", "0"), ("X", "b", "Y")],
            &["0"],
            &["0"],
            &[],
        );
        assert!(is_nonblocking(&a).holds());
    }

    #[test]
    fn no_initial_state_is_vacuously_nonblocking() {
        let a = from_lists("A", &[("0", "a", "1")], &[], &[], &[]);
        assert!(is_nonblocking(&a).holds());
    }

    #[test]
    fn nondeterministic_blocking_branch_is_found() {
        // Under `a` the automaton may go to a marked state or to a dead one.
        let a = from_lists(
            "A",
            &[("0", "a", "1"), ("0", "a", "2")],
            &["0"],
            &["1"],
            &[],
        );
        let w = is_nonblocking(&a)
            .witness()
            .cloned()
            .expect("state 2 blocks");
        assert_eq!(w.events, ["a"]);
        assert_eq!(w.states, ["0", "2"]);
    }

    /// Two users of one resource: each takes it with `a_i` and gives it back with `b_i`; the
    /// resource model allows either order.
    fn user(i: u32, marked_after_take: bool) -> Automaton {
        let (a, b) = (format!("a{i}"), format!("b{i}"));
        let marked: &[&str] = if marked_after_take { &["T"] } else { &["I"] };
        from_lists(
            &format!("U{i}"),
            &[("I", &a, "T"), ("T", &b, "I")],
            &["I"],
            marked,
            &[a.as_str()],
        )
    }

    #[test]
    fn nonconflicting_pair_holds() {
        let (u1, u2) = (user(1, false), user(2, false));
        let mutex = from_lists(
            "R",
            &[
                ("F", "a1", "H1"),
                ("H1", "b1", "F"),
                ("F", "a2", "H2"),
                ("H2", "b2", "F"),
            ],
            &["F"],
            &["F"],
            &[],
        );
        assert!(nonconflicting(&[&u1, &u2, &mutex]).holds());
        assert!(nonconflicting(&[]).holds());
    }

    #[test]
    fn conflicting_pair_is_witnessed_in_the_composition() {
        // A wants `a` then `b`, B wants `b` then `a`: together they deadlock at the start, and
        // the start is not marked.
        let a = from_lists(
            "A",
            &[("0", "a", "1"), ("1", "b", "2")],
            &["0"],
            &["2"],
            &[],
        );
        let b = from_lists(
            "B",
            &[("0", "b", "1"), ("1", "a", "2")],
            &["0"],
            &["2"],
            &[],
        );
        assert!(is_nonblocking(&a).holds() && is_nonblocking(&b).holds());
        let w = nonconflicting(&[&a, &b])
            .witness()
            .cloned()
            .expect("deadlock");
        assert!(w.events.is_empty());
        assert_eq!(w.states, ["0|0"]);
    }

    #[test]
    fn conflict_after_a_prefix_names_component_states() {
        // The start is marked; after `c`, A can only go on with `a` and B only with `b`.
        let a = from_lists(
            "A",
            &[("0", "c", "1"), ("1", "a", "2"), ("0", "b", "0")],
            &["0"],
            &["0", "2"],
            &[],
        );
        let b = from_lists(
            "B",
            &[("p", "c", "q"), ("q", "b", "r"), ("p", "a", "p")],
            &["p"],
            &["p", "r"],
            &[],
        );
        let w = nonconflicting(&[&a, &b])
            .witness()
            .cloned()
            .expect("conflict");
        assert_eq!(w.events, ["c"]);
        assert_eq!(w.states, ["0|p", "1|q"]);
    }

    #[test]
    fn a_budget_gives_unknown() {
        let (u1, u2) = (user(1, true), user(2, true));
        match nonconflicting_with(&[&u1, &u2], Some(3)) {
            Verdict::Unknown(reason) => assert!(reason.contains("exceeds the limit of 3")),
            other => panic!("expected unknown, got {other:?}"),
        }
        assert!(nonconflicting_with(&[&u1, &u2], Some(4)).holds());
    }
}
