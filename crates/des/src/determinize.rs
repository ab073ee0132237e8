//! Determinization by subset construction (Cassandras & Lafortune, section 2.3.4).
//!
//! The states of the result are the reachable nonempty sets of states of the input, starting from
//! the set of initial states; a set is marked when it contains a marked state. Both the generated
//! and the marked language are preserved: `L(det(A)) = L(A)` and `Lm(det(A)) = Lm(A)`.
//!
//! The same engine, with some events read as epsilon moves, is the observer form of natural
//! projection (MATH.md section 2.4, "standard projection"), in [`crate::project`]; both use one
//! crate-internal subset construction.
//!
//! Subsets are kept sorted in one flat `Vec<u32>`; a `HashMap` keyed by the sorted subset interns
//! them (looked up by slice, so only new subsets allocate).

use std::collections::HashMap;

use crate::alphabet::Alphabet;
use crate::automaton::{Automaton, Edge};
use crate::error::{DesError, Result};
use crate::id::{EventId, StateId};
use crate::lockstep::{Budget, Limit};
use crate::reach::accessible;

/// The deterministic automaton accepting the same generated and marked languages as `a`.
///
/// A deterministic `a` comes back as its accessible part (state names kept); otherwise the states
/// of the result are anonymous and numbered in breadth-first order of discovery. An automaton
/// without initial state generates the empty language; its determinization has no states.
pub fn determinize(a: &Automaton) -> Automaton {
    match determinize_with(a, None) {
        Ok(d) => d,
        Err(_) => unreachable!("no state budget was set"),
    }
}

/// [`determinize`] with a state budget: [`DesError::TooLarge`] when the result would have more
/// than `max_states` states.
pub fn determinize_with(a: &Automaton, max_states: Option<usize>) -> Result<Automaton> {
    determinize_within(a, &Budget::states(max_states))
}

/// [`determinize`] within a budget: [`DesError::TooLarge`] when the result would have more than
/// `budget.max_states` states, [`DesError::Stopped`] when `budget.limit`, asked with the number
/// of subsets built so far, gives a reason.
pub fn determinize_within(a: &Automaton, budget: &Budget) -> Result<Automaton> {
    let max_states = budget.max_states;
    if a.is_deterministic() {
        let acc = accessible(a);
        if let Some(limit) = max_states
            && acc.num_states() > limit
        {
            return Err(DesError::TooLarge {
                what: "determinized states".into(),
                given: acc.num_states(),
                limit,
            });
        }
        return Ok(acc);
    }
    let map: Vec<Option<EventId>> = a.alphabet().ids().map(Some).collect();
    subset_construction(a, &map, a.alphabet().clone(), budget, "determinized states")
}

/// The subset construction over the reachable subsets of `a`, reading every event `e` of `a` as
/// `event_map[e]` of `alphabet`, or as an epsilon move when `event_map[e]` is `None`.
///
/// With epsilon moves every subset is closed under them (the unobservable reach `UR` of
/// MATH.md 2.4): the initial state is `UR(Q0)` and `Δ(S, e) = UR({δ(x, e') : x ∈ S,
/// event_map[e'] = e})`, defined when nonempty. `what` names the states in a budget error;
/// `budget.limit` is asked with the number of subsets built so far.
pub(crate) fn subset_construction(
    a: &Automaton,
    event_map: &[Option<EventId>],
    alphabet: Alphabet,
    budget: &Budget,
    what: &str,
) -> Result<Automaton> {
    let n = a.num_states();
    let k = alphabet.len();
    let limit = budget.max_states.unwrap_or(StateId::MAX).min(StateId::MAX);
    let stop = budget.limit.as_ref();

    // Split the edges once into epsilon successors and relabelled observable edges (CSR each).
    let mut eps_off = Vec::with_capacity(n + 1);
    let mut eps: Vec<u32> = Vec::new();
    let mut obs_off = Vec::with_capacity(n + 1);
    let mut obs: Vec<(u32, u32)> = Vec::new();
    eps_off.push(0usize);
    obs_off.push(0usize);
    for q in a.states() {
        for x in a.edges(q) {
            match event_map[x.event.index()] {
                None => eps.push(x.target.as_u32()),
                Some(e) => obs.push((e.as_u32(), x.target.as_u32())),
            }
        }
        eps_off.push(eps.len());
        obs_off.push(obs.len());
    }
    let has_eps = !eps.is_empty();

    let mut sets = SubsetTable::default();
    let mut closure = Closure {
        stamp: vec![0; if has_eps { n } else { 0 }],
        generation: 0,
        stack: Vec::new(),
        out: Vec::new(),
    };
    let mut scratch: Vec<u32> = a.initial().iter().map(|q| q.as_u32()).collect();
    let mut offsets = vec![0u32];
    let mut edges: Vec<Edge> = Vec::new();
    if scratch.is_empty() {
        return Ok(Automaton::from_rows(
            a.name().to_string(),
            alphabet,
            Vec::new(),
            Vec::new(),
            Vec::new(),
            offsets,
            edges,
        ));
    }
    closure.close(&mut scratch, has_eps, &eps_off, &eps);
    sets.intern(&scratch, a, limit, stop, what)?;

    let mut buckets: Vec<Vec<u32>> = vec![Vec::new(); k];
    let mut touched: Vec<u32> = Vec::new();
    let mut current: Vec<u32> = Vec::new();
    let mut state = 0usize;
    while state < sets.len() {
        current.clear();
        current.extend_from_slice(sets.members(state));
        for &q in &current {
            for &(e, t) in &obs[obs_off[q as usize]..obs_off[q as usize + 1]] {
                let bucket = &mut buckets[e as usize];
                if bucket.is_empty() {
                    touched.push(e);
                }
                bucket.push(t);
            }
        }
        touched.sort_unstable();
        for &e in &touched {
            scratch.clear();
            scratch.append(&mut buckets[e as usize]);
            closure.close(&mut scratch, has_eps, &eps_off, &eps);
            let target = sets.intern(&scratch, a, limit, stop, what)?;
            edges.push(Edge {
                event: EventId::from_u32(e),
                target: StateId::from_u32(target),
            });
        }
        touched.clear();
        offsets.push(edges.len() as u32);
        state += 1;
    }
    let count = sets.len();
    Ok(Automaton::from_rows(
        a.name().to_string(),
        alphabet,
        vec![None; count],
        vec![StateId::new(0)],
        sets.marked,
        offsets,
        edges,
    ))
}

/// The interned subsets: sorted members in one flat vector, and the index by content.
#[derive(Default)]
struct SubsetTable {
    data: Vec<u32>,
    starts: Vec<usize>,
    marked: Vec<bool>,
    index: HashMap<Box<[u32]>, u32>,
}

impl SubsetTable {
    fn len(&self) -> usize {
        self.marked.len()
    }

    fn members(&self, id: usize) -> &[u32] {
        let end = self.data.len();
        let hi = self.starts.get(id + 1).copied().unwrap_or(end);
        &self.data[self.starts[id]..hi]
    }

    /// The id of the sorted, nonempty subset `set`, added when new.
    /// [`DesError::TooLarge`] beyond `limit` subsets; [`DesError::Stopped`] when `stop`,
    /// asked with the number of subsets, gives a reason.
    fn intern(
        &mut self,
        set: &[u32],
        a: &Automaton,
        limit: usize,
        stop: Option<&Limit>,
        what: &str,
    ) -> Result<u32> {
        if let Some(&id) = self.index.get(set) {
            return Ok(id);
        }
        let id = self.marked.len();
        if id >= limit {
            return Err(DesError::TooLarge {
                what: what.to_string(),
                given: id + 1,
                limit,
            });
        }
        if let Some(why) = stop.and_then(|l| l.ask(id as u64 + 1)) {
            return Err(DesError::Stopped(why));
        }
        self.starts.push(self.data.len());
        self.data.extend_from_slice(set);
        self.marked
            .push(set.iter().any(|&q| a.is_marked(StateId::from_u32(q))));
        self.index.insert(set.into(), id as u32);
        Ok(id as u32)
    }
}

/// Reusable buffers for sorting a set and closing it under epsilon moves.
struct Closure {
    stamp: Vec<u32>,
    generation: u32,
    stack: Vec<u32>,
    out: Vec<u32>,
}

impl Closure {
    /// Replaces `set` by its epsilon closure (or just itself when there are no epsilon moves),
    /// sorted and without duplicates.
    fn close(&mut self, set: &mut Vec<u32>, has_eps: bool, eps_off: &[usize], eps: &[u32]) {
        if !has_eps {
            set.sort_unstable();
            set.dedup();
            return;
        }
        if self.generation == u32::MAX {
            self.stamp.iter_mut().for_each(|s| *s = 0);
            self.generation = 0;
        }
        self.generation += 1;
        let g = self.generation;
        self.out.clear();
        for &q in set.iter() {
            if self.stamp[q as usize] != g {
                self.stamp[q as usize] = g;
                self.stack.push(q);
            }
        }
        while let Some(q) = self.stack.pop() {
            self.out.push(q);
            for &t in &eps[eps_off[q as usize]..eps_off[q as usize + 1]] {
                if self.stamp[t as usize] != g {
                    self.stamp[t as usize] = g;
                    self.stack.push(t);
                }
            }
        }
        self.out.sort_unstable();
        std::mem::swap(set, &mut self.out);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::automaton::from_lists;

    /// The classic NFA for "strings over {a, b} whose second-to-last letter is a": 3 states,
    /// whose subset construction has exactly 4 reachable subsets.
    fn second_to_last_a() -> Automaton {
        from_lists(
            "N",
            &[
                ("0", "a", "0"),
                ("0", "b", "0"),
                ("0", "a", "1"),
                ("1", "a", "2"),
                ("1", "b", "2"),
            ],
            &["0"],
            &["2"],
            &[],
        )
    }

    #[test]
    fn classic_nfa_has_four_subsets() {
        let n = second_to_last_a();
        assert!(!n.is_deterministic());
        let d = determinize(&n);
        assert!(d.is_deterministic());
        assert_eq!(d.num_states(), 4);
        assert_eq!(d.num_transitions(), 8);
        assert_eq!(d.num_marked(), 2);
        for (word, marked) in [
            (&["a", "a"][..], true),
            (&["b", "a", "b"][..], true),
            (&["a", "b", "b"][..], false),
            (&["b"][..], false),
            (&[][..], false),
        ] {
            let q = d.run_names(word).expect("complete automaton");
            assert_eq!(d.is_marked(q), marked, "{word:?}");
        }
    }

    #[test]
    fn several_initial_states_start_from_their_union() {
        let n = from_lists(
            "N",
            &[("p", "a", "p2"), ("q", "b", "q2")],
            &["p", "q"],
            &["q2"],
            &[],
        );
        let d = determinize(&n);
        assert_eq!(d.num_states(), 3);
        assert!(d.run_names(&["a"]).is_some());
        assert!(d.is_marked(d.run_names(&["b"]).unwrap()));
        assert!(!d.is_marked(d.run_names(&["a"]).unwrap()));
        assert!(d.run_names(&["a", "b"]).is_none());
    }

    #[test]
    fn deterministic_input_gives_its_accessible_part() {
        let a = from_lists(
            "D",
            &[("x", "a", "y"), ("z", "a", "x")],
            &["x"],
            &["y"],
            &[],
        );
        let d = determinize(&a);
        assert_eq!(d.num_states(), 2);
        assert_eq!(d.state_name(StateId::new(0)), Some("x"));
    }

    #[test]
    fn no_initial_state_gives_the_empty_automaton() {
        let a = from_lists("E", &[("x", "a", "y"), ("x", "a", "x")], &[], &["y"], &[]);
        let d = determinize(&a);
        assert_eq!(d.num_states(), 0);
        assert!(d.initial().is_empty());
    }

    #[test]
    fn budget_is_an_error_not_a_panic() {
        let err = determinize_with(&second_to_last_a(), Some(3)).unwrap_err();
        assert_eq!(
            err,
            DesError::TooLarge {
                what: "determinized states".into(),
                given: 4,
                limit: 3
            }
        );
        assert_eq!(
            determinize_with(&second_to_last_a(), Some(4))
                .unwrap()
                .num_states(),
            4
        );
    }

    #[test]
    fn a_limit_stops_the_subset_construction() {
        // Asked every 2 subsets, with the count met: it stops at the fourth.
        let limit = Limit::new(2, |met| (met >= 4).then(|| format!("stopped at {met}")));
        let budget = Budget {
            max_states: None,
            limit: Some(limit),
        };
        assert_eq!(
            determinize_within(&second_to_last_a(), &budget).unwrap_err(),
            DesError::Stopped("stopped at 4".into())
        );
        // A limit that never stops changes nothing.
        let never = Budget {
            max_states: None,
            limit: Some(Limit::new(1, |_| None)),
        };
        assert_eq!(
            determinize_within(&second_to_last_a(), &never)
                .unwrap()
                .num_states(),
            4
        );
    }
}
