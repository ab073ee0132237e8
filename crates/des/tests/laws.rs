//! Algebraic laws of the language-level operations on random automata (issue 2, "proptest laws"):
//! composition, projection (both forms), determinization, minimization, language comparison and
//! bisimulation. Random automata come from `des::arbitrary`, built size-first.
//!
//! Membership of strings is checked against an independent reference (a direct simulation of the
//! possibly nondeterministic automaton, or a composition with a chain automaton), never against
//! the operation under test.

use des::arbitrary::{Params, automaton};
use des::bisim::{BisimEnding, BisimOptions, BisimWitness, Side, bisimilar, bisimilar_with};
use des::compose::sync;
use des::determinize::determinize;
use des::language::{Lang, is_included, language_equal, languages_equal};
use des::minimize::{language_classes, minimize};
use des::project::{project_observer_ids, project_quotient_ids, projections_differ};
use des::reach::accessible;
use des::{Automaton, AutomatonBuilder, EventId, StateId, Verdict};
use proptest::prelude::*;
use proptest::sample::subsequence;

fn det(events: usize, states: usize) -> impl Strategy<Value = Automaton> {
    automaton(Params::deterministic(events, states))
}

fn nondet(events: usize, states: usize) -> impl Strategy<Value = Automaton> {
    automaton(Params::nondeterministic(events, states))
}

/// An automaton with a subset of its events (as ids) to keep.
fn with_kept(
    a: impl Strategy<Value = Automaton>,
) -> impl Strategy<Value = (Automaton, Vec<EventId>)> {
    a.prop_flat_map(|a| {
        let ids: Vec<EventId> = a.alphabet().ids().collect();
        let k = ids.len();
        (Just(a), subsequence(ids, 0..=k))
    })
}

/// An automaton and a permutation of its states.
fn with_permutation(
    a: impl Strategy<Value = Automaton>,
) -> impl Strategy<Value = (Automaton, Vec<usize>)> {
    a.prop_flat_map(|a| {
        let n = a.num_states();
        (Just(a), Just((0..n).collect::<Vec<usize>>()).prop_shuffle())
    })
}

/// The same automaton with state `q` renamed `perm[q]` (an isomorphic copy).
fn renumber(a: &Automaton, perm: &[usize]) -> Automaton {
    let mut b = AutomatonBuilder::new("renumbered", a.alphabet().clone());
    b.add_states(a.num_states());
    let s = |q: StateId| StateId::new(perm[q.index()]);
    for q in a.states() {
        b.set_marked(s(q), a.is_marked(q));
    }
    for &q in a.initial() {
        b.add_initial(s(q));
    }
    for (q, e, t) in a.transitions() {
        b.add_transition(s(q), e, s(t));
    }
    b.build()
}

/// The same automaton started from `q` alone.
fn started_at(a: &Automaton, q: StateId) -> Automaton {
    let mut b = AutomatonBuilder::new("from", a.alphabet().clone());
    b.add_states(a.num_states());
    for p in a.states() {
        b.set_marked(p, a.is_marked(p));
    }
    b.add_initial(q);
    for (p, e, t) in a.transitions() {
        b.add_transition(p, e, t);
    }
    b.build()
}

/// Reference membership by direct simulation of the state sets: `(in L, in Lm)`.
fn accepts(a: &Automaton, word: &[String]) -> (bool, bool) {
    let mut current: Vec<StateId> = a.initial().to_vec();
    for name in word {
        let Some(e) = a.alphabet().get(name) else {
            return (false, false);
        };
        let mut next: Vec<StateId> = current
            .iter()
            .flat_map(|&q| a.edges_on(q, e).iter().map(|x| x.target))
            .collect();
        next.sort_unstable();
        next.dedup();
        current = next;
    }
    let generated = !current.is_empty();
    (generated, current.iter().any(|&q| a.is_marked(q)))
}

/// Every string over `names` of length at most `max_len`.
fn words(names: &[String], max_len: usize) -> Vec<Vec<String>> {
    let mut all = vec![Vec::new()];
    let mut layer = vec![Vec::new()];
    for _ in 0..max_len {
        let mut next = Vec::new();
        for w in &layer {
            for n in names {
                let mut v: Vec<String> = w.clone();
                v.push(n.clone());
                next.push(v);
            }
        }
        all.extend(next.iter().cloned());
        layer = next;
    }
    all
}

fn names(a: &Automaton) -> Vec<String> {
    a.alphabet().names().map(str::to_string).collect()
}

/// Reference for `t ∈ p(L(a))` / `t ∈ p(Lm(a))`: `a` composed with the chain accepting
/// `p^{-1}(t)` (the kept events of `t` in order, every other event of `a` looping everywhere)
/// reaches a state marked in the chain's end (and in `a`, for `Lm`).
fn in_projection(a: &Automaton, kept: &[bool], t: &[String]) -> (bool, bool) {
    let mut b = AutomatonBuilder::new("chain", a.alphabet().clone());
    let first = b.add_states(t.len() + 1);
    b.add_initial(first);
    b.set_marked(StateId::new(t.len()), true);
    for i in 0..=t.len() {
        for e in a.alphabet().ids() {
            if !kept[e.index()] {
                b.add_transition(StateId::new(i), e, StateId::new(i));
            }
        }
        if i < t.len() {
            let e = a.alphabet().get(&t[i]).expect("a kept event of a");
            b.add_transition(StateId::new(i), e, StateId::new(i + 1));
        }
    }
    let chain = b.build();
    let generated = sync(&[&a.all_marked(), &chain]).num_marked() > 0;
    let marked = sync(&[a, &chain]).num_marked() > 0;
    (generated, marked)
}

fn equal_both(a: &Automaton, b: &Automaton) -> bool {
    languages_equal(a, b).holds()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    // ---- sync (the paper's Definition 2) --------------------------------------------------

    #[test]
    fn sync_is_commutative(a in nondet(3, 8), b in det(3, 8)) {
        let ab = sync(&[&a, &b]);
        let ba = sync(&[&b, &a]);
        prop_assert!(language_equal(&ab, &ba, Lang::Generated).holds());
        prop_assert!(language_equal(&ab, &ba, Lang::Marked).holds());
    }

    #[test]
    fn sync_is_associative(a in det(3, 6), b in nondet(3, 5), c in det(3, 6)) {
        let left = sync(&[&sync(&[&a, &b]), &c]);
        let right = sync(&[&a, &sync(&[&b, &c])]);
        let flat = sync(&[&a, &b, &c]);
        prop_assert!(equal_both(&left, &right));
        prop_assert!(equal_both(&left, &flat));
    }

    // ---- determinize --------------------------------------------------------------------

    #[test]
    fn determinize_preserves_both_languages(a in nondet(3, 10)) {
        let d = determinize(&a);
        prop_assert!(a.initial().is_empty() || d.is_deterministic());
        prop_assert!(equal_both(&a, &d));
        for w in words(&names(&a), 4) {
            let expected = accepts(&a, &w);
            let q = d.run_names(&w);
            prop_assert_eq!((q.is_some(), q.is_some_and(|q| d.is_marked(q))), expected);
        }
    }

    // ---- minimize -----------------------------------------------------------------------

    #[test]
    fn minimize_preserves_the_language_and_is_minimal(a in det(3, 16)) {
        let m = minimize(&a).unwrap();
        prop_assert!(m.is_deterministic());
        prop_assert!(equal_both(&a, &m));
        let acc = accessible(&a);
        let classes = language_classes(&acc, true).unwrap();
        let distinct = classes.iter().max().map_or(0, |&c| c as usize + 1);
        prop_assert_eq!(m.num_states(), distinct);
        // Canonical: idempotent, and a determinization of it changes nothing.
        prop_assert_eq!(minimize(&m).unwrap(), m.clone());
        prop_assert_eq!(minimize(&determinize(&m)).unwrap(), m);
    }

    #[test]
    fn minimize_is_canonical_on_isomorphic_copies((a, perm) in with_permutation(det(3, 16))) {
        let copy = renumber(&a, &perm).with_name(a.name().to_string());
        prop_assert_eq!(minimize(&copy).unwrap(), minimize(&a).unwrap());
    }

    #[test]
    fn minimal_automata_of_isomorphic_nfas_are_equal((a, perm) in with_permutation(nondet(2, 8))) {
        let copy = renumber(&a, &perm).with_name(a.name().to_string());
        let (m1, m2) = (minimize(&determinize(&a)), minimize(&determinize(&copy)));
        if a.initial().is_empty() {
            prop_assert!(m1.is_err() && m2.is_err());
        } else {
            prop_assert_eq!(m1.unwrap(), m2.unwrap());
        }
    }

    #[test]
    fn language_classes_are_exactly_language_equivalence(a in det(2, 8), marking in any::<bool>()) {
        let classes = language_classes(&a, marking).unwrap();
        for p in a.states() {
            for q in a.states() {
                let (ap, aq) = (started_at(&a, p), started_at(&a, q));
                let same = language_equal(&ap, &aq, Lang::Generated).holds()
                    && (!marking || language_equal(&ap, &aq, Lang::Marked).holds());
                prop_assert_eq!(classes[p.index()] == classes[q.index()], same);
            }
        }
    }

    // ---- projection (both forms) -----------------------------------------------------------

    #[test]
    fn observer_projection_is_idempotent((a, keep) in with_kept(nondet(3, 10))) {
        let p = project_observer_ids(&a, &keep, None).unwrap();
        let all: Vec<EventId> = p.alphabet().ids().collect();
        let pp = project_observer_ids(&p, &all, None).unwrap();
        prop_assert_eq!(&pp, &p);
        prop_assert!(a.initial().is_empty() || p.is_deterministic());
    }

    #[test]
    fn quotient_projection_is_idempotent((a, keep) in with_kept(nondet(3, 10))) {
        let p = project_quotient_ids(&a, &keep).unwrap();
        let all: Vec<EventId> = p.alphabet().ids().collect();
        let pp = project_quotient_ids(&p, &all).unwrap();
        prop_assert_eq!(&pp, &p);
        prop_assert!(p.num_states() <= a.num_states());
    }

    #[test]
    fn observer_language_is_the_projection_of_the_language((a, keep) in with_kept(nondet(3, 6))) {
        let obs = project_observer_ids(&a, &keep, None).unwrap();
        let quot = project_quotient_ids(&a, &keep).unwrap();
        let mut kept = vec![false; a.alphabet().len()];
        for e in &keep {
            kept[e.index()] = true;
        }
        let kept_names: Vec<String> =
            keep.iter().map(|&e| a.alphabet().name(e).to_string()).collect();
        for t in words(&kept_names, 4) {
            let expected = in_projection(&a, &kept, &t);
            prop_assert_eq!(accepts(&obs, &t), expected, "observer on {:?}", t);
            // The quotient over-approximates.
            let q = accepts(&quot, &t);
            prop_assert!((!expected.0 || q.0) && (!expected.1 || q.1), "quotient on {:?}", t);
        }
    }

    #[test]
    fn quotient_only_over_approximates((a, keep) in with_kept(det(3, 10))) {
        let kept_names: Vec<&str> = keep.iter().map(|&e| a.alphabet().name(e)).collect();
        let quot = project_quotient_ids(&a, &keep).unwrap();
        let obs = project_observer_ids(&a, &keep, None).unwrap();
        prop_assert!(is_included(&obs, &quot, Lang::Generated).holds());
        prop_assert!(is_included(&obs, &quot, Lang::Marked).holds());
        match projections_differ(&a, &kept_names).unwrap() {
            None => prop_assert!(equal_both(&obs, &quot)),
            Some(w) => {
                prop_assert!(w.in_left);
                let q = accepts(&quot, &w.word);
                let o = accepts(&obs, &w.word);
                match w.language {
                    Lang::Generated => prop_assert!(q.0 && !o.0),
                    Lang::Marked => prop_assert!(q.1 && !o.1),
                }
            }
        }
    }

    // ---- language inclusion and equality ---------------------------------------------------

    #[test]
    fn inclusion_witnesses_are_shortest(a in nondet(2, 6), b in nondet(3, 6), marked in any::<bool>()) {
        let which = if marked { Lang::Marked } else { Lang::Generated };
        let pick = |r: (bool, bool)| if marked { r.1 } else { r.0 };
        let verdict = is_included(&a, &b, which);
        // Strings shorter than the witness (all short ones when it holds) are no witnesses.
        let shorter = match &verdict {
            Verdict::Violated(w) => {
                prop_assert!(w.in_left);
                prop_assert!(pick(accepts(&a, &w.word)) && !pick(accepts(&b, &w.word)));
                w.word.len()
            }
            Verdict::Holds => 6,
            Verdict::Unknown(r) => return Err(TestCaseError::fail(r.clone())),
        };
        for w in words(&names(&a), shorter.min(6)) {
            if w.len() < shorter {
                prop_assert!(!pick(accepts(&a, &w)) || pick(accepts(&b, &w)), "{:?}", w);
            }
        }
    }

    #[test]
    fn equality_is_mutual_inclusion(a in nondet(2, 5), b in det(2, 5)) {
        for which in [Lang::Generated, Lang::Marked] {
            let eq = language_equal(&a, &b, which);
            let both = is_included(&a, &b, which).holds() && is_included(&b, &a, which).holds();
            prop_assert_eq!(eq.holds(), both);
            if let Verdict::Violated(w) = eq {
                let (l, r) = (accepts(&a, &w.word), accepts(&b, &w.word));
                let (l, r) = if which == Lang::Marked { (l.1, r.1) } else { (l.0, r.0) };
                prop_assert_eq!(l, w.in_left);
                prop_assert_eq!(r, !w.in_left);
            }
        }
    }

    // ---- bisimulation (the paper's Definition 4) ------------------------------------------

    #[test]
    fn bisimilarity_is_reflexive(a in nondet(3, 10), marking in any::<bool>()) {
        let opts = BisimOptions { respect_marking: marking };
        prop_assert!(bisimilar_with(&a, &a, &opts).holds());
    }

    #[test]
    fn bisimilarity_is_symmetric(a in nondet(2, 4), b in nondet(2, 4), marking in any::<bool>()) {
        let opts = BisimOptions { respect_marking: marking };
        let ab = bisimilar_with(&a, &b, &opts);
        let ba = bisimilar_with(&b, &a, &opts);
        prop_assert_eq!(ab.holds(), ba.holds());
    }

    #[test]
    fn isomorphism_implies_bisimilarity((a, perm) in with_permutation(nondet(3, 10))) {
        let copy = renumber(&a, &perm);
        let opts = BisimOptions { respect_marking: true };
        prop_assert!(bisimilar_with(&a, &copy, &opts).holds());
        prop_assert!(bisimilar(&copy, &a).holds());
    }

    #[test]
    fn bisimilarity_implies_language_equality(a in nondet(2, 4), b in nondet(2, 4)) {
        let opts = BisimOptions { respect_marking: true };
        if bisimilar(&a, &b).holds() {
            prop_assert!(language_equal(&a, &b, Lang::Generated).holds());
        }
        if bisimilar_with(&a, &b, &opts).holds() {
            prop_assert!(equal_both(&a, &b));
        }
    }

    #[test]
    fn deterministic_bisimilarity_is_generated_language_equality(a in det(2, 4), b in det(2, 4)) {
        prop_assert_eq!(
            bisimilar(&a, &b).holds(),
            language_equal(&a, &b, Lang::Generated).holds()
        );
    }

    #[test]
    fn bisimulation_witnesses_are_losing_plays(a in nondet(2, 4), b in nondet(2, 4), marking in any::<bool>()) {
        let opts = BisimOptions { respect_marking: marking };
        if let Verdict::Violated(w) = bisimilar_with(&a, &b, &opts) {
            check_play(&a, &b, &w)?;
        }
        // Against its (trace-equivalent) determinization too.
        let d = determinize(&a);
        if let Verdict::Violated(w) = bisimilar_with(&a, &d, &opts) {
            check_play(&a, &d, &w)?;
        }
    }
}

/// The state of an anonymous automaton from its label `#k`.
fn state_of(label: &str) -> StateId {
    StateId::new(label[1..].parse::<usize>().expect("anonymous label") - 1)
}

/// Whether `name` is enabled at `q`.
fn enables(a: &Automaton, q: StateId, name: &str) -> bool {
    a.alphabet().get(name).is_some_and(|e| a.enables(q, e))
}

/// Replays a bisimulation witness: it starts at initial states, every step is a transition on
/// both sides, and the final position fails as its ending says.
fn check_play(a: &Automaton, b: &Automaton, w: &BisimWitness) -> Result<(), TestCaseError> {
    let Some((l0, r0)) = &w.start else {
        let BisimEnding::Initial { side } = w.ending else {
            return Err(TestCaseError::fail("no start without an Initial ending"));
        };
        let (has, lacks) = if side == Side::Left { (a, b) } else { (b, a) };
        prop_assert!(!has.initial().is_empty() && lacks.initial().is_empty());
        return Ok(());
    };
    let (mut l, mut r) = (state_of(l0), state_of(r0));
    prop_assert!(a.is_initial(l) && b.is_initial(r));
    for s in &w.steps {
        let (l1, r1) = (state_of(&s.left), state_of(&s.right));
        let step = |x: &Automaton, p: StateId, q: StateId| {
            x.alphabet()
                .get(&s.event)
                .is_some_and(|e| x.edges_on(p, e).iter().any(|t| t.target == q))
        };
        prop_assert!(step(a, l, l1) && step(b, r, r1), "{:?}", w);
        (l, r) = (l1, r1);
    }
    match &w.ending {
        BisimEnding::Event { side, event } => {
            let (x, y) = (enables(a, l, event), enables(b, r, event));
            prop_assert_eq!(
                (x, y),
                (*side == Side::Left, *side == Side::Right),
                "{:?}",
                w
            );
        }
        BisimEnding::Marking { side } => {
            prop_assert_eq!(
                (a.is_marked(l), b.is_marked(r)),
                (*side == Side::Left, *side == Side::Right)
            );
        }
        BisimEnding::Initial { .. } => {
            return Err(TestCaseError::fail("Initial ending with a start"));
        }
    }
    Ok(())
}

#[test]
fn chain_reference_sanity() {
    // The reference for projected membership, on a tiny case.
    let a = des::automaton::from_lists(
        "A",
        &[("0", "t", "1"), ("1", "a", "2")],
        &["0"],
        &["2"],
        &[],
    );
    let kept: Vec<bool> = a.alphabet().names().map(|n| n == "a").collect();
    assert_eq!(in_projection(&a, &kept, &["a".to_string()]), (true, true));
    assert_eq!(in_projection(&a, &kept, &[]), (true, false));
    assert_eq!(
        in_projection(&a, &kept, &["a".to_string(), "a".to_string()]),
        (false, false)
    );
}
