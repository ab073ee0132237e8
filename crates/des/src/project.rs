//! Natural projection `P_E'(A)` onto a set `E'` of kept events, in both forms of DESIGN.md
//! section 3 and MATH.md section 2.4.
//!
//! - The **observer** ([`project_observer`]): epsilon-closure plus subset construction over the
//!   events outside `E'` (Cassandras & Lafortune's standard projection). Deterministic, with
//!   `L = p(L(A))` and `Lm = p(Lm(A))` exactly. Worst case `2^|Q|` states.
//! - The **quotient** ([`project_quotient`]), the paper's wording for `P_i(A)` in Lemma 5: replace
//!   the events outside `E'` by epsilon and merge the epsilon-related states, i.e. take the
//!   quotient by the smallest equivalence containing every epsilon move. At most `|Q|` states; it
//!   may be nondeterministic (hence the paper's DC4) and may over-approximate `p(L(A))`, since
//!   the merge is symmetric.
//!
//! Always `p(L(A)) ⊆ L(quotient)` and `p(Lm(A)) ⊆ Lm(quotient)`; [`projections_differ`] reports
//! a shortest string where the inclusion is strict.
//!
//! In both forms the alphabet of the result is the kept events, with their flags, in the order of
//! `A`'s alphabet. The quotient is taken over all of `Q`, as in the definition; apply
//! [`crate::reach::accessible`] first to merge only reachable states.

use crate::alphabet::Alphabet;
use crate::automaton::{Automaton, AutomatonBuilder};
use crate::determinize::subset_construction;
use crate::error::{DesError, Result};
use crate::id::{EventId, StateId};
use crate::language::{Lang, WordWitness, language_equal};
use crate::lockstep::Budget;
use crate::verdict::Verdict;

/// The observer projection of `a` onto the events named in `keep_names` (every name must be an
/// event of `a`, else [`DesError::UnknownEvent`]).
pub fn project_observer(a: &Automaton, keep_names: &[&str]) -> Result<Automaton> {
    project_observer_ids(a, &kept_ids(a, keep_names)?, None)
}

/// The observer projection of `a` onto the events `keep` (ids of `a`'s alphabet), with an
/// optional state budget ([`DesError::TooLarge`]).
///
/// States are anonymous, numbered breadth first from `UR(Q0)`; without an initial state the
/// result has no states.
pub fn project_observer_ids(
    a: &Automaton,
    keep: &[EventId],
    max_states: Option<usize>,
) -> Result<Automaton> {
    project_observer_within(a, keep, &Budget::states(max_states))
}

/// [`project_observer_ids`] within a budget: [`DesError::TooLarge`] beyond
/// `budget.max_states` states, [`DesError::Stopped`] when `budget.limit`, asked with the number
/// of subsets built so far, gives a reason.
pub fn project_observer_within(
    a: &Automaton,
    keep: &[EventId],
    budget: &Budget,
) -> Result<Automaton> {
    let (map, alphabet) = kept_alphabet(a, keep)?;
    subset_construction(a, &map, alphabet, budget, "observer projection states")
}

/// The paper's quotient projection of `a` onto the events named in `keep_names`.
pub fn project_quotient(a: &Automaton, keep_names: &[&str]) -> Result<Automaton> {
    project_quotient_ids(a, &kept_ids(a, keep_names)?)
}

/// The paper's quotient projection of `a` onto the events `keep` (ids of `a`'s alphabet).
///
/// State `i` of the result is the class `i` of [`epsilon_classes`]; it is initial when the class
/// holds an initial state and marked when it holds a marked state, and `[q] -e-> [q']` whenever
/// some `q1 ~ q`, `q1' ~ q'` have `q1 -e-> q1'` with `e` kept. States are anonymous.
pub fn project_quotient_ids(a: &Automaton, keep: &[EventId]) -> Result<Automaton> {
    let (map, alphabet) = kept_alphabet(a, keep)?;
    let class = classes(a, &map);
    let count = class.iter().map(|c| c.index() + 1).max().unwrap_or(0);
    let mut b = AutomatonBuilder::new(a.name(), alphabet);
    b.add_states(count);
    for &q in a.initial() {
        b.add_initial(class[q.index()]);
    }
    for q in a.marked_states() {
        b.set_marked(class[q.index()], true);
    }
    for (q, e, t) in a.transitions() {
        if let Some(e) = map[e.index()] {
            b.add_transition(class[q.index()], e, class[t.index()]);
        }
    }
    Ok(b.build())
}

/// The classes of the smallest equivalence on the states of `a` containing every move on an
/// event outside `keep`: the state of [`project_quotient_ids`] each state of `a` falls in.
/// Classes are numbered in order of their first state.
pub fn epsilon_classes(a: &Automaton, keep: &[EventId]) -> Result<Vec<StateId>> {
    let (map, _) = kept_alphabet(a, keep)?;
    Ok(classes(a, &map))
}

/// Compares the two forms on the events named in `keep_names`: `None` when the quotient has the
/// same generated and marked languages as the observer (that is, exactly `p(L(A))` and
/// `p(Lm(A))`), else a shortest string where they differ, generated language first.
///
/// The witness's left side is the quotient; since the observer's languages are always included
/// in the quotient's, `in_left` is `true` (the string is one the quotient over-approximates).
pub fn projections_differ(a: &Automaton, keep_names: &[&str]) -> Result<Option<WordWitness>> {
    let keep = kept_ids(a, keep_names)?;
    let quotient = project_quotient_ids(a, &keep)?;
    let observer = project_observer_ids(a, &keep, None)?;
    for which in [Lang::Generated, Lang::Marked] {
        match language_equal(&quotient, &observer, which) {
            Verdict::Holds => {}
            Verdict::Violated(w) => return Ok(Some(w)),
            Verdict::Unknown(reason) => return Err(DesError::Invalid(reason)),
        }
    }
    Ok(None)
}

/// The ids of the named events of `a`.
fn kept_ids(a: &Automaton, names: &[&str]) -> Result<Vec<EventId>> {
    names
        .iter()
        .map(|n| {
            a.alphabet().get(n).ok_or_else(|| DesError::UnknownEvent {
                event: n.to_string(),
                context: format!(" in the alphabet of '{}'", a.name()),
            })
        })
        .collect()
}

/// For every event of `a`, its id in the kept alphabet (or `None`: an epsilon move), and the kept
/// alphabet itself.
fn kept_alphabet(a: &Automaton, keep: &[EventId]) -> Result<(Vec<Option<EventId>>, Alphabet)> {
    let k = a.alphabet().len();
    let mut kept = vec![false; k];
    for &e in keep {
        if e.index() >= k {
            return Err(DesError::Invalid(format!(
                "event id {e} is not in the alphabet of '{}' ({k} events)",
                a.name()
            )));
        }
        kept[e.index()] = true;
    }
    let mut alphabet = Alphabet::new();
    let map = a
        .alphabet()
        .ids()
        .map(|e| kept[e.index()].then(|| alphabet.insert(a.alphabet().event(e).clone())))
        .collect();
    Ok((map, alphabet))
}

/// Union-find over the epsilon moves, classes renumbered by first state.
fn classes(a: &Automaton, map: &[Option<EventId>]) -> Vec<StateId> {
    let n = a.num_states();
    let mut parent: Vec<u32> = (0..n as u32).collect();
    fn find(parent: &mut [u32], mut x: u32) -> u32 {
        while parent[x as usize] != x {
            let up = parent[parent[x as usize] as usize];
            parent[x as usize] = up;
            x = up;
        }
        x
    }
    for (q, e, t) in a.transitions() {
        if map[e.index()].is_none() {
            let (rq, rt) = (find(&mut parent, q.as_u32()), find(&mut parent, t.as_u32()));
            if rq != rt {
                // Union towards the smaller root keeps the renumbering below simple.
                let (lo, hi) = if rq < rt { (rq, rt) } else { (rt, rq) };
                parent[hi as usize] = lo;
            }
        }
    }
    let mut id = vec![u32::MAX; n];
    let mut next = 0u32;
    (0..n as u32)
        .map(|q| {
            let r = find(&mut parent, q) as usize;
            if id[r] == u32::MAX {
                id[r] = next;
                next += 1;
            }
            StateId::from_u32(id[r])
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::automaton::from_lists;

    /// MATH.md 2.4: q0 -a-> q1, q1 -tau-> q2, q0 -c-> q2, q1 -d-> q5, projected on {a, c, d}.
    fn math_example() -> Automaton {
        from_lists(
            "A",
            &[
                ("q0", "a", "q1"),
                ("q1", "tau", "q2"),
                ("q0", "c", "q2"),
                ("q1", "d", "q5"),
            ],
            &["q0"],
            &["q0", "q1", "q2", "q5"],
            &[],
        )
    }

    #[test]
    fn math_example_forms_differ_on_c_d() {
        let a = math_example();
        let keep = ["a", "c", "d"];
        let q = project_quotient(&a, &keep).unwrap();
        let o = project_observer(&a, &keep).unwrap();
        assert_eq!(q.num_states(), 3); // {q0}, {q1, q2}, {q5}
        assert!(q.run_names(&["c", "d"]).is_some());
        assert!(o.run_names(&["c", "d"]).is_none());
        for w in [&[][..], &["a"][..], &["a", "d"][..], &["c"][..]] {
            assert!(o.run_names(w).is_some(), "{w:?}");
        }
        // p(L(A)) = {ε, a, ad, c}: the observer has exactly these four strings.
        assert_eq!(o.num_states(), 4);
        assert_eq!(o.num_transitions(), 3);
        let diff = projections_differ(&a, &keep).unwrap().unwrap();
        assert_eq!(diff.language, Lang::Generated);
        assert_eq!(diff.word, vec!["c".to_string(), "d".to_string()]);
        assert!(diff.in_left);
        insta::assert_snapshot!(
            "math_example_difference_json",
            serde_json::to_string_pretty(&diff).unwrap()
        );
    }

    #[test]
    fn forms_agree_when_no_merge_adds_behaviour() {
        let a = from_lists(
            "B",
            &[("0", "a", "1"), ("1", "t", "2"), ("2", "b", "3")],
            &["0"],
            &["3"],
            &[],
        );
        assert_eq!(projections_differ(&a, &["a", "b"]).unwrap(), None);
        let o = project_observer(&a, &["a", "b"]).unwrap();
        assert!(o.is_marked(o.run_names(&["a", "b"]).unwrap()));
    }

    #[test]
    fn forms_can_differ_only_in_marking() {
        // 0 -a-> 1, 0 -b-> 2 (marked), 2 -t-> 1: {1, 2} merge, so the quotient marks "a",
        // while the observer reaches UR(1) = {1}, unmarked; the generated languages agree.
        let a = from_lists(
            "M",
            &[("0", "a", "1"), ("0", "b", "2"), ("2", "t", "1")],
            &["0"],
            &["2"],
            &[],
        );
        let diff = projections_differ(&a, &["a", "b"]).unwrap().unwrap();
        assert_eq!(diff.language, Lang::Marked);
        assert_eq!(diff.word, vec!["a".to_string()]);
    }

    #[test]
    fn quotient_can_be_nondeterministic_and_keeps_flags() {
        let a = from_lists(
            "N",
            &[("0", "t", "1"), ("0", "a", "2"), ("1", "a", "3")],
            &["0"],
            &[],
            &["a"],
        );
        let q = project_quotient(&a, &["a"]).unwrap();
        assert!(!q.is_deterministic());
        assert_eq!(q.alphabet().len(), 1);
        assert!(q.alphabet().is_controllable(EventId::new(0)));
        let o = project_observer(&a, &["a"]).unwrap();
        assert!(o.is_deterministic());
        assert_eq!(o.num_states(), 2);
        let classes = epsilon_classes(&a, &[a.alphabet().get("a").unwrap()]).unwrap();
        assert_eq!(classes[0], classes[1]);
        assert_ne!(classes[0], classes[2]);
    }

    #[test]
    fn unknown_event_names_are_errors() {
        let a = math_example();
        let err = project_observer(&a, &["a", "zz"]).unwrap_err();
        assert!(matches!(err, DesError::UnknownEvent { ref event, .. } if event == "zz"));
        assert_eq!(err.to_string(), "unknown event 'zz' in the alphabet of 'A'");
        assert!(project_quotient(&a, &["zz"]).is_err());
        assert!(project_quotient_ids(&a, &[EventId::new(9)]).is_err());
    }

    #[test]
    fn observer_budget() {
        let a = math_example();
        assert!(matches!(
            project_observer_ids(&a, &[EventId::new(0)], Some(1)),
            Err(DesError::TooLarge { .. })
        ));
    }
}
