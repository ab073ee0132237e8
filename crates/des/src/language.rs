//! Language inclusion and equality, with shortest distinguishing strings (Cassandras & Lafortune,
//! section 2.2; DESIGN.md section 3).
//!
//! `L(A)` is the generated language (every string that has a path from an initial state), `Lm(A)`
//! the marked language (strings with a path ending in a marked state); [`Lang`] selects one.
//!
//! **Events are matched by name**: languages are sets of strings of event *names*, so two
//! automata over different alphabets can be compared. An event of the left automaton that the
//! right one does not know simply cannot be matched by the right one (a string using it is not in
//! the right language); the flags of events play no role here.
//!
//! Both operands may be nondeterministic. Inclusion `L(a) ⊆ L(b)` determinizes only `b` (the
//! left side is explored as it is) and searches the product breadth first, so the witness is a
//! shortest string of `L(a) \ L(b)`.

use serde::Serialize;

use crate::automaton::Automaton;
use crate::determinize::determinize_within;
use crate::id::{EventId, StateId};
use crate::lockstep::{Budget, End, PairSeen, Seen, Step, from_fn};
use crate::verdict::Verdict;

/// Which language of an automaton to compare.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Lang {
    /// The generated (prefix-closed) language `L`.
    Generated,
    /// The marked language `Lm`.
    Marked,
}

/// A string in exactly one of two languages: the witness of a failed inclusion or equality.
#[derive(Clone, Debug, PartialEq, Eq, Hash, Serialize)]
pub struct WordWitness {
    /// The language the string was checked against.
    pub language: Lang,
    /// The string, as event names (empty for the empty string).
    pub word: Vec<String>,
    /// `true` when the string is in the left operand's language and not the right's; `false`
    /// for the other way round.
    pub in_left: bool,
}

/// Whether `which` language of `a` is included in that of `b`; a violation carries a shortest
/// string of `a`'s language that is not in `b`'s (`in_left` is `true`).
pub fn is_included(a: &Automaton, b: &Automaton, which: Lang) -> Verdict<WordWitness> {
    is_included_with(a, b, which, None)
}

/// [`is_included`] with a budget on the determinization of `b`: [`Verdict::Unknown`] when it
/// would need more than `max_states` states.
pub fn is_included_with(
    a: &Automaton,
    b: &Automaton,
    which: Lang,
    max_states: Option<usize>,
) -> Verdict<WordWitness> {
    is_included_within(a, b, which, &Budget::states(max_states))
}

/// [`is_included`] within a budget on the determinization of `b` and on the search over pairs
/// of states of `a` and of the deterministic `b`: [`Verdict::Unknown`] with the reason when
/// either would exceed `budget.max_states` states, or `budget.limit` stops it.
pub fn is_included_within(
    a: &Automaton,
    b: &Automaton,
    which: Lang,
    budget: &Budget,
) -> Verdict<WordWitness> {
    let det;
    let b = if b.is_deterministic() {
        b
    } else {
        match determinize_within(b, budget) {
            Ok(d) => {
                det = d;
                &det
            }
            Err(e) => return Verdict::Unknown(format!("cannot determinize '{}': {e}", b.name())),
        }
    };
    match shortest_excess(a, b, which, budget) {
        Err(reason) => Verdict::Unknown(reason),
        Ok(None) => Verdict::Holds,
        Ok(Some(word)) => Verdict::Violated(WordWitness {
            language: which,
            word: word
                .iter()
                .map(|&e| a.alphabet().name(e).to_string())
                .collect(),
            in_left: true,
        }),
    }
}

/// Whether `which` languages of `a` and `b` are equal; a violation carries a shortest string of
/// the symmetric difference and on which side it is (ties go to the left side).
pub fn language_equal(a: &Automaton, b: &Automaton, which: Lang) -> Verdict<WordWitness> {
    language_equal_with(a, b, which, None)
}

/// [`language_equal`] with a budget on each determinization (see [`is_included_with`]).
pub fn language_equal_with(
    a: &Automaton,
    b: &Automaton,
    which: Lang,
    max_states: Option<usize>,
) -> Verdict<WordWitness> {
    language_equal_within(a, b, which, &Budget::states(max_states))
}

/// [`language_equal`] within a budget on each determinization and each search over pairs (see
/// [`is_included_within`]).
pub fn language_equal_within(
    a: &Automaton,
    b: &Automaton,
    which: Lang,
    budget: &Budget,
) -> Verdict<WordWitness> {
    let left = is_included_within(a, b, which, budget);
    let right = is_included_within(b, a, which, budget).map(|mut w| {
        w.in_left = false;
        w
    });
    match (left, right) {
        (Verdict::Violated(l), Verdict::Violated(r)) => {
            Verdict::Violated(if r.word.len() < l.word.len() { r } else { l })
        }
        (Verdict::Violated(w), _) | (_, Verdict::Violated(w)) => Verdict::Violated(w),
        (Verdict::Unknown(r), _) | (_, Verdict::Unknown(r)) => Verdict::Unknown(r),
        (Verdict::Holds, Verdict::Holds) => Verdict::Holds,
    }
}

/// Whether both the generated and the marked languages of `a` and `b` are equal (what `des
/// equal` decides); a difference in the generated language is reported first.
///
/// The witness is the one [`language_equal`] gives for that language (a shortest string, ties to
/// the left side). Two deterministic operands take one breadth-first search over pairs of states
/// for both languages instead of four.
pub fn languages_equal(a: &Automaton, b: &Automaton) -> Verdict<WordWitness> {
    languages_equal_within(a, b, &Budget::default())
}

/// [`languages_equal`] within a budget on every determinization and every search over pairs of
/// states: [`Verdict::Unknown`] with the reason when one would exceed `budget.max_states`
/// states (pairs), or `budget.limit` (asked with the number met) stops it.
pub fn languages_equal_within(
    a: &Automaton,
    b: &Automaton,
    budget: &Budget,
) -> Verdict<WordWitness> {
    if a.is_deterministic() && b.is_deterministic() {
        return match deterministic_difference(a, b, budget) {
            Err(reason) => Verdict::Unknown(reason),
            Ok(None) => Verdict::Holds,
            Ok(Some(w)) => Verdict::Violated(w),
        };
    }
    match language_equal_within(a, b, Lang::Generated, budget) {
        Verdict::Holds => language_equal_within(a, b, Lang::Marked, budget),
        other => other,
    }
}

/// The first difference of two deterministic automata: a shortest string generated by exactly
/// one (ties to the left), else a shortest string marked by exactly one. While the generated
/// languages agree, every string reaches a pair of real states, so one search over those pairs
/// finds both kinds of difference. `Err` is the reason the budget stopped the search.
fn deterministic_difference(
    a: &Automaton,
    b: &Automaton,
    budget: &Budget,
) -> Result<Option<WordWitness>, String> {
    let map = |x: &Automaton, y: &Automaton| -> Vec<Option<EventId>> {
        x.alphabet().names().map(|n| y.alphabet().get(n)).collect()
    };
    let (to_b, to_a) = (map(a, b), map(b, a));
    let (Some(a0), Some(b0)) = (a.initial_state(), b.initial_state()) else {
        return Ok(None);
    };
    let mut seen = PairSeen::of_states(a.num_states(), b.num_states());
    seen.insert(&(a0, b0));
    let mut pairs: Vec<(StateId, StateId)> = vec![(a0, b0)];
    let mut parent: Vec<(u32, EventId)> = vec![(u32::MAX, EventId::new(0))];
    let names = |word: Vec<EventId>, last: Option<String>| -> Vec<String> {
        let mut w: Vec<String> = word
            .iter()
            .map(|&e| a.alphabet().name(e).to_string())
            .collect();
        w.extend(last);
        w
    };
    // A right-only event found in the current layer waits for a left-only one of the same layer.
    let mut right_only: Option<(usize, EventId)> = None;
    let mut marked: Option<(usize, bool, usize)> = None;
    let (mut layer, mut layer_end) = (0usize, 1usize);
    let mut i = 0;
    while i < pairs.len() {
        let (p, r) = pairs[i];
        for x in a.edges(p) {
            match to_b[x.event.index()].and_then(|e| b.successor(r, e)) {
                None => {
                    let last = a.alphabet().name(x.event).to_string();
                    return Ok(Some(WordWitness {
                        language: Lang::Generated,
                        word: names(path_to(&parent, i), Some(last)),
                        in_left: true,
                    }));
                }
                Some(t) => {
                    if seen.insert(&(x.target, t)) {
                        let met = pairs.len() as u64 + 1;
                        if let Some(why) = budget.stops(met, "compared pairs of states") {
                            return Err(why);
                        }
                        pairs.push((x.target, t));
                        parent.push((i as u32, x.event));
                    }
                }
            }
        }
        if right_only.is_none()
            && let Some(y) = b
                .edges(r)
                .iter()
                .find(|y| to_a[y.event.index()].is_none_or(|e| !a.enables(p, e)))
        {
            right_only = Some((i, y.event));
        }
        let (mp, mr) = (a.is_marked(p), b.is_marked(r));
        if mp != mr && marked.is_none_or(|(_, left, l)| l == layer && !left && mp) {
            marked = Some((i, mp, layer));
        }
        i += 1;
        if i == layer_end {
            if let Some((at, e)) = right_only {
                return Ok(Some(WordWitness {
                    language: Lang::Generated,
                    word: names(path_to(&parent, at), Some(b.alphabet().name(e).to_string())),
                    in_left: false,
                }));
            }
            layer += 1;
            layer_end = pairs.len();
        }
    }
    Ok(marked.map(|(at, in_left, _)| WordWitness {
        language: Lang::Marked,
        word: names(path_to(&parent, at), None),
        in_left,
    }))
}

/// A shortest string of `which(a)` not in `which(b)`, for deterministic `b`, as events of `a`:
/// the lockstep search ([`crate::lockstep`]) over pairs of a state of `a` and one of `b` or the
/// dead state `b.num_states()` (the string has left `L(b)`). `Err` is the reason the budget
/// stopped the search.
fn shortest_excess(
    a: &Automaton,
    b: &Automaton,
    which: Lang,
    budget: &Budget,
) -> Result<Option<Vec<EventId>>, String> {
    let to_b: Vec<Option<EventId>> = a.alphabet().names().map(|n| b.alphabet().get(n)).collect();
    let dead = b.num_states() as u32;
    let b0 = b.initial_state().map_or(dead, |q| q.as_u32());
    // The disagreement found: the event of `a` on which the string leaves `L(b)`, or none when
    // the string to the pair is the witness.
    let mut expand = from_fn(
        |&(p, r): &(u32, u32), push: &mut dyn FnMut(EventId, (u32, u32))| {
            let p = StateId::from_u32(p);
            let excess = match which {
                // Only at a root: a string leaving `L(b)` stops on its last event.
                Lang::Generated => r == dead,
                Lang::Marked => a.is_marked(p) && (r == dead || !b.is_marked(StateId::from_u32(r))),
            };
            if excess {
                return Step::Stop(None);
            }
            for x in a.edges(p) {
                let next = if r == dead {
                    dead
                } else {
                    to_b[x.event.index()]
                        .and_then(|e| b.successor(StateId::from_u32(r), e))
                        .map_or(dead, |t| t.as_u32())
                };
                if next == dead && which == Lang::Generated {
                    return Step::Stop(Some(x.event));
                }
                push(x.event, (x.target.as_u32(), next));
            }
            Step::Go
        },
    );
    let roots = a.initial().iter().map(|p| (p.as_u32(), b0));
    let seen = PairSeen::of_states(a.num_states(), b.num_states() + 1);
    let end = budget.search(seen).run(&mut expand, roots).end;
    if let Some(reason) = budget.reason(&end, "compared pairs of states") {
        return Err(reason);
    }
    match end {
        End::Differs {
            mut trace, found, ..
        } => {
            trace.extend(found);
            Ok(Some(trace))
        }
        End::Agrees | End::Budget(_) | End::Limit(_) => Ok(None),
    }
}

/// The events on the BFS tree path to discovered pair `i`.
fn path_to(parent: &[(u32, EventId)], mut i: usize) -> Vec<EventId> {
    let mut word = Vec::new();
    while parent[i].0 != u32::MAX {
        word.push(parent[i].1);
        i = parent[i].0 as usize;
    }
    word.reverse();
    word
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::automaton::from_lists;
    use crate::determinize::determinize_with;

    fn witness(v: Verdict<WordWitness>) -> (Vec<String>, bool) {
        match v {
            Verdict::Violated(w) => (w.word, w.in_left),
            other => panic!("expected a violation, got {other:?}"),
        }
    }

    fn words(w: &[&str]) -> Vec<String> {
        w.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn inclusion_of_prefix_closed_languages() {
        let ab = from_lists(
            "AB",
            &[("0", "a", "1"), ("1", "b", "2")],
            &["0"],
            &["2"],
            &[],
        );
        let abc = from_lists(
            "ABC",
            &[("0", "a", "1"), ("1", "b", "2"), ("2", "c", "3")],
            &["0"],
            &["3"],
            &[],
        );
        assert!(is_included(&ab, &abc, Lang::Generated).holds());
        assert_eq!(
            witness(is_included(&abc, &ab, Lang::Generated)),
            (words(&["a", "b", "c"]), true)
        );
        // Marked: {ab} vs {abc}, both ways violated, by the shorter string first.
        assert_eq!(
            witness(is_included(&ab, &abc, Lang::Marked)),
            (words(&["a", "b"]), true)
        );
        assert_eq!(
            witness(language_equal(&abc, &ab, Lang::Marked)),
            (words(&["a", "b"]), false)
        );
    }

    #[test]
    fn shortest_witness_is_found() {
        // Left: a^* b; right: a a a b only. Shortest in left not right: "b".
        let left = from_lists(
            "L",
            &[("0", "a", "0"), ("0", "b", "1")],
            &["0"],
            &["1"],
            &[],
        );
        let right = from_lists(
            "R",
            &[
                ("0", "a", "1"),
                ("1", "a", "2"),
                ("2", "a", "3"),
                ("3", "b", "4"),
            ],
            &["0"],
            &["4"],
            &[],
        );
        assert_eq!(
            witness(is_included(&left, &right, Lang::Marked)),
            (words(&["b"]), true)
        );
        assert_eq!(
            witness(is_included(&left, &right, Lang::Generated)),
            (words(&["b"]), true)
        );
        assert!(is_included(&right, &left, Lang::Marked).holds());
    }

    #[test]
    fn events_unknown_to_the_right_cannot_be_matched() {
        let a = from_lists("A", &[("0", "x", "1")], &["0"], &[], &[]);
        let b = from_lists("B", &[("0", "y", "1")], &["0"], &[], &[]);
        assert_eq!(
            witness(is_included(&a, &b, Lang::Generated)),
            (words(&["x"]), true)
        );
        // Marked languages are both empty.
        assert!(language_equal(&a, &b, Lang::Marked).holds());
    }

    #[test]
    fn nondeterministic_operands() {
        // a.b + a.c (nondeterministic) has the same languages as a.(b + c).
        let nd = from_lists(
            "ND",
            &[
                ("0", "a", "1"),
                ("0", "a", "2"),
                ("1", "b", "3"),
                ("2", "c", "4"),
            ],
            &["0"],
            &["3", "4"],
            &[],
        );
        let d = from_lists(
            "D",
            &[("0", "a", "1"), ("1", "b", "2"), ("1", "c", "3")],
            &["0"],
            &["2", "3"],
            &[],
        );
        assert!(languages_equal(&nd, &d).holds());
        assert!(languages_equal(&d, &nd).holds());
        let d2 = from_lists(
            "D2",
            &[("0", "a", "1"), ("1", "b", "2")],
            &["0"],
            &["2"],
            &[],
        );
        assert_eq!(
            witness(languages_equal(&nd, &d2)),
            (words(&["a", "c"]), true)
        );
    }

    #[test]
    fn empty_string_and_missing_initial_state() {
        let none = from_lists("N", &[("0", "a", "1")], &[], &["0"], &[]);
        let one = from_lists("O", &[], &["0"], &["0"], &[]);
        assert_eq!(
            witness(is_included(&one, &none, Lang::Generated)),
            (words(&[]), true)
        );
        assert_eq!(
            witness(is_included(&one, &none, Lang::Marked)),
            (words(&[]), true)
        );
        assert!(is_included(&none, &one, Lang::Generated).holds());
    }

    proptest::proptest! {
        /// The one-search path for deterministic operands gives the witness of the general path
        /// (up to the choice among equally short strings on the right side).
        #[test]
        fn deterministic_search_agrees_with_four_inclusions(
            a in crate::arbitrary::automaton(crate::arbitrary::Params::deterministic(3, 6)),
            b in crate::arbitrary::automaton(crate::arbitrary::Params::deterministic(3, 6)),
        ) {
            let fast = languages_equal(&a, &b);
            let slow = match language_equal(&a, &b, Lang::Generated) {
                Verdict::Holds => language_equal(&a, &b, Lang::Marked),
                other => other,
            };
            match (fast, slow) {
                (Verdict::Holds, Verdict::Holds) => {}
                (Verdict::Violated(f), Verdict::Violated(s)) => {
                    proptest::prop_assert_eq!(f.language, s.language);
                    proptest::prop_assert_eq!(f.in_left, s.in_left);
                    proptest::prop_assert_eq!(f.word.len(), s.word.len());
                    if f.in_left {
                        proptest::prop_assert_eq!(&f.word, &s.word);
                    }
                    let (on, off) = if f.in_left { (&a, &b) } else { (&b, &a) };
                    let run = |x: &Automaton| x.run_names(&f.word);
                    match f.language {
                        Lang::Generated => {
                            proptest::prop_assert!(run(on).is_some() && run(off).is_none());
                        }
                        Lang::Marked => {
                            proptest::prop_assert!(run(on).is_some_and(|q| on.is_marked(q)));
                            proptest::prop_assert!(!run(off).is_some_and(|q| off.is_marked(q)));
                        }
                    }
                }
                (f, s) => proptest::prop_assert!(false, "{:?} vs {:?}", f, s),
            }
        }
    }

    #[test]
    fn budget_gives_unknown() {
        let nd = from_lists(
            "ND",
            &[
                ("0", "a", "1"),
                ("0", "a", "2"),
                ("1", "b", "3"),
                ("2", "c", "4"),
            ],
            &["0"],
            &["3", "4"],
            &[],
        );
        let d = determinize_with(&nd, None).unwrap();
        assert!(matches!(
            is_included_with(&d, &nd, Lang::Generated, Some(2)),
            Verdict::Unknown(_)
        ));
        assert!(is_included_with(&d, &nd, Lang::Generated, Some(10)).holds());
    }
}
