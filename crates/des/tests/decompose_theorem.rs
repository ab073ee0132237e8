//! The paper's Lemma 5 ("A ≅ P1(A) || P2(A) iff DC1-DC4", quotient projections) against the
//! direct test, on 20,000 random small deterministic automata with random two-agent event
//! splits, plus the laws the implementation must satisfy whatever the theorem says.
//!
//! The conditions and the direct test disagree on some automata: the smallest cases found are
//! pinned in `decompose_findings.rs` and written up in `docs/decompose.md` ("Findings"). This
//! test asserts what is *proved* there (the conditions in the quotient form are sufficient; every
//! disagreement with the quotient direct test is DC4 failing alone; ...) and prints the counts.

use std::cell::RefCell;

use des::arbitrary::{Params, automaton};
use des::bisim::bisimilar;
use des::compose::sync;
use des::decompose::{Agents, Direction, Options, Projection, Report, check};
use des::language::{Lang, language_equal};
use des::{Automaton, Verdict};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestCaseError, TestRng, TestRunner};

/// A random deterministic automaton with 1-6 states over 3 or 4 events, and for every event
/// where it goes: `0` agent 1 only, `1` agent 2 only, `2` both (`agents` agents: `0..agents`
/// one agent, `agents` all of them).
fn case(agents: u8) -> impl Strategy<Value = (Automaton, Vec<u8>)> {
    let shape = |k: usize| Params {
        full_alphabet: true,
        ..Params::deterministic(k, 6)
    };
    prop_oneof![automaton(shape(3)), automaton(shape(4))].prop_flat_map(move |a| {
        let k = a.alphabet().len();
        (Just(a), proptest::collection::vec(0..=agents, k))
    })
}

fn agents_of(a: &Automaton, split: &[u8], n: usize) -> Vec<Vec<String>> {
    let mut sets = vec![Vec::new(); n];
    for (e, &s) in a.alphabet().names().zip(split) {
        for (i, set) in sets.iter_mut().enumerate() {
            if s as usize == n || s as usize == i {
                set.push(e.to_string());
            }
        }
    }
    sets
}

fn runner(cases: u32) -> TestRunner {
    TestRunner::new_with_rng(
        Config {
            cases,
            failure_persistence: None,
            ..Config::default()
        },
        TestRng::deterministic_rng(RngAlgorithm::ChaCha),
    )
}

fn run(a: &Automaton, word: &[String]) -> bool {
    a.run_names(word).is_some()
}

fn project(word: &[String], set: &[String]) -> Vec<String> {
    word.iter().filter(|e| set.contains(e)).cloned().collect()
}

/// The laws every report must satisfy (docs/decompose.md, "What is proved").
fn laws(a: &Automaton, sets: &[Vec<String>], r: &Report) -> Result<(), TestCaseError> {
    let dq = r.quotient.direct.holds();
    let dobs = r.observer.direct.holds();
    prop_assert!(!matches!(r.observer.direct, Verdict::Unknown(_)));
    prop_assert!(!matches!(r.quotient.direct, Verdict::Unknown(_)));
    // The conditions in the quotient form are sufficient: DC3 and DC4 make the quotient team
    // bisimilar to a deterministic automaton with the language of A.
    if r.conditions_hold(Projection::Quotient) {
        prop_assert!(dq);
    }
    // The quotient team over-approximates the observer team.
    if dq {
        prop_assert!(dobs);
    }
    // DC1 and DC2 are necessary for decomposability (with observer projections).
    if dobs {
        prop_assert!(r.dc1.holds() && r.dc2.holds());
    }
    // In the observer form DC3 is the direct test itself.
    prop_assert_eq!(
        r.observer.dc3.witness().map(|w| w.trace.clone()),
        r.observer.direct.witness().map(|w| w.trace.clone())
    );
    prop_assert!(r.observer.dc4.holds());
    for d in [&r.observer.direct, &r.quotient.direct] {
        if let Some(w) = d.witness() {
            let prefix = &w.trace[..w.trace.len() - 1];
            prop_assert!(run(a, prefix));
            prop_assert_eq!(run(a, &w.trace), w.direction == Direction::AutomatonOnly);
        }
    }
    if let Some(w) = r.observer.direct.witness() {
        prop_assert_eq!(w.direction, Direction::TeamOnly);
    }
    // Cross-checks with the core's own algorithms.
    let qteam = sync(&r.quotient.locals.iter().collect::<Vec<_>>());
    prop_assert_eq!(dq, bisimilar(a, &qteam).holds());
    let oteam = sync(&r.observer.locals.iter().collect::<Vec<_>>());
    prop_assert_eq!(dobs, language_equal(a, &oteam, Lang::Generated).holds());
    // Witnesses replay.
    if let Some(w) = r.dc1.witness() {
        let mut to = w.reached_by.clone();
        prop_assert_eq!(
            a.run_names(&to).map(|q| a.state_label(q)),
            Some(w.state.clone())
        );
        for e in [&w.e1, &w.e2] {
            to.push(e.clone());
            prop_assert!(run(a, &to));
            to.pop();
        }
        for [x, y] in &w.missing {
            let mut s = w.reached_by.clone();
            s.extend([x.clone(), y.clone()]);
            prop_assert!(!run(a, &s));
        }
    }
    if let Some(w) = r.dc2.witness() {
        let with = |order: &[String; 2]| {
            let mut s = w.reached_by.clone();
            s.extend(order.iter().cloned());
            s.extend(w.separating.iter().cloned());
            s
        };
        prop_assert!(run(a, &with(&w.defined)));
        prop_assert!(!run(a, &with(&w.undefined)));
    }
    for (form, dc3) in [
        (&r.observer, &r.observer.dc3),
        (&r.quotient, &r.quotient.dc3),
    ] {
        let Some(w) = dc3.witness() else { continue };
        prop_assert!(!run(a, &w.trace));
        prop_assert!(run(a, &w.trace[..w.trace.len() - 1]));
        let team = sync(&form.locals.iter().collect::<Vec<_>>());
        prop_assert!(!language_equal(&team, a, Lang::Generated).holds());
        for (i, set) in sets.iter().enumerate() {
            prop_assert_eq!(&w.projections[i], &project(&w.trace, set));
            match &w.sources[i] {
                Some(s) => {
                    prop_assert!(run(a, s));
                    prop_assert_eq!(&project(s, set), &w.projections[i]);
                }
                // No string of A projects to p_i(t): the exact projection refuses it.
                None => prop_assert!(!run(&r.observer.locals[i], &w.projections[i])),
            }
        }
    }
    Ok(())
}

#[derive(Default, Debug)]
struct Tally {
    cases: usize,
    /// `[conditions hold][direct test holds]`: Lemma 5 as printed, quotient form.
    quotient: [[usize; 2]; 2],
    /// The quotient-form conditions against the observer direct test.
    against_observer: [[usize; 2]; 2],
    /// DC1, DC2, DC3 in the observer form (on the strings of A), DC4 in the quotient form,
    /// against the quotient direct test.
    string_dc3: [[usize; 2]; 2],
}

#[test]
fn lemma5_against_the_direct_test() {
    let tally = RefCell::new(Tally::default());
    runner(20_000)
        .run(&case(2), |(a, split)| {
            let sets = agents_of(&a, &split, 2);
            let agents = Agents::new(&a, &sets).expect("every event is in a set");
            let r = check(&a, &agents, &Options::default()).expect("deterministic");
            laws(&a, &sets, &r)?;
            let dq = r.quotient.direct.holds();
            let dobs = r.observer.direct.holds();
            let cq = r.conditions_hold(Projection::Quotient);
            let cs =
                r.dc1.holds() && r.dc2.holds() && r.observer.dc3.holds() && r.quotient.dc4.holds();
            // Finding 1: when the quotient conditions fail on a decomposable A, DC4 alone fails.
            if !cq && dq {
                prop_assert!(r.dc1.holds() && r.dc2.holds() && r.quotient.dc3.holds());
                prop_assert!(r.quotient.dc4.is_violated());
            }
            // Finding 2: conditions read on the strings of A hold but the quotient team is not
            // bisimilar to A only because some quotient over-approximates or branches.
            if cs && !dq {
                prop_assert!(r.differences.iter().any(Option::is_some));
            }
            let mut t = tally.borrow_mut();
            t.cases += 1;
            t.quotient[cq as usize][dq as usize] += 1;
            t.against_observer[cq as usize][dobs as usize] += 1;
            t.string_dc3[cs as usize][dq as usize] += 1;
            Ok(())
        })
        .unwrap();
    let t = tally.into_inner();
    eprintln!("{t:#?}");
    assert_eq!(t.cases, 20_000);
    // Sufficiency (proved) means no case where the conditions hold and the test fails.
    assert_eq!(t.quotient[1][0], 0);
    assert_eq!(t.against_observer[1][0], 0);
    // The table of docs/decompose.md ("Findings"), `[conditions][direct]`, pinned: the seed is
    // fixed, so a change of any count is a change of the conditions or the direct test.
    assert_eq!(t.quotient, [[5_352, 7], [0, 14_641]]);
    assert_eq!(t.against_observer, [[4_841, 518], [0, 14_641]]);
    assert_eq!(t.string_dc3, [[5_347, 7], [5, 14_641]]);
}

#[test]
fn three_agents_laws() {
    runner(3_000)
        .run(&case(3), |(a, split)| {
            let sets = agents_of(&a, &split, 3);
            let agents = Agents::new(&a, &sets).expect("every event is in a set");
            let r = check(&a, &agents, &Options::default()).expect("deterministic");
            laws(&a, &sets, &r)
        })
        .unwrap();
}

/// The conditions a checker reads on [`des::decompose::DirectRelation`] (what `certify` checks
/// on obligation 3's certificates): every pair's sets are closed under the events their agent
/// does not observe and hold its state (for the quotient: the root's; an agent's classes are
/// disjoint), an event every observing agent finds enabled in its set is enabled at the
/// state (and only then), and every step of `A` from a pair leads to a pair of the successor:
/// observer, one whose sets hold the observing agents' sets moved by the step; quotient, one for
/// every choice of a class of a moved state per observing agent (the others' sets unchanged).
fn relation_laws(
    a: &Automaton,
    agents: &Agents,
    rel: &des::decompose::DirectRelation,
    form: Projection,
) -> Result<(), TestCaseError> {
    let n = agents.len();
    let set = |i: usize, j: usize| &rel.sets[i][j];
    let moved = |i: usize, j: usize, e: des::EventId| -> Vec<des::StateId> {
        let mut out: Vec<_> = set(i, j)
            .iter()
            .filter_map(|&p| a.successor(p, e))
            .collect();
        out.sort_unstable();
        out.dedup();
        out
    };
    // The quotient's class of `p` for agent `i`.
    let class = |i: usize, p: des::StateId| rel.sets[i].iter().position(|c| c.contains(&p));
    if form == Projection::Quotient {
        for i in 0..n {
            let mut all: Vec<_> = rel.sets[i].iter().flatten().copied().collect();
            let count = all.len();
            all.sort_unstable();
            all.dedup();
            prop_assert_eq!(all.len(), count, "agent {}'s classes are disjoint", i);
            // The classes are of the reachable states (those with a class): a move between
            // two of them on an event the agent does not observe stays in a class.
            for (p, _, p2) in a.transitions().filter(|&(_, e, _)| !agents.contains(i, e)) {
                if let Some(c) = class(i, p) {
                    prop_assert_eq!(class(i, p2), Some(c));
                }
            }
        }
    }
    prop_assert_eq!(rel.pairs[0].0, a.initial_state().unwrap());
    for (k, (q, js)) in rel.pairs.iter().enumerate() {
        prop_assert_eq!(js.len(), n);
        for (i, &j) in js.iter().enumerate() {
            // An observer state holds every state the string may have led to; a quotient's
            // class need not (its nondeterministic steps may guess wrong, and bisimilarity only
            // asks that the enabled events agree).
            if form == Projection::Observer || k == 0 {
                prop_assert!(set(i, j).binary_search(q).is_ok());
            }
            for &p in set(i, j) {
                for e in a.alphabet().ids().filter(|&e| !agents.contains(i, e)) {
                    if let Some(p2) = a.successor(p, e) {
                        prop_assert!(set(i, j).binary_search(&p2).is_ok());
                    }
                }
            }
        }
        for e in a.alphabet().ids() {
            let joint = (0..n)
                .filter(|&i| agents.contains(i, e))
                .all(|i| set(i, js[i]).iter().any(|&p| a.successor(p, e).is_some()));
            prop_assert_eq!(joint, a.successor(*q, e).is_some());
            let Some(q2) = a.successor(*q, e) else {
                continue;
            };
            // Per agent, the index sets a successor pair may take.
            let choices: Vec<Vec<usize>> = (0..n)
                .map(|i| match (agents.contains(i, e), form) {
                    (false, _) => vec![js[i]],
                    (true, Projection::Observer) => Vec::new(),
                    (true, Projection::Quotient) => {
                        let mut c: Vec<usize> = moved(i, js[i], e)
                            .iter()
                            .filter_map(|&p| class(i, p))
                            .collect();
                        c.sort_unstable();
                        c.dedup();
                        c
                    }
                })
                .collect();
            if form == Projection::Observer {
                let follows = rel.pairs.iter().any(|(u, ks)| {
                    *u == q2
                        && (0..n).all(|i| {
                            if agents.contains(i, e) {
                                moved(i, js[i], e)
                                    .iter()
                                    .all(|p| set(i, ks[i]).binary_search(p).is_ok())
                            } else {
                                ks[i] == js[i]
                            }
                        })
                });
                prop_assert!(follows);
            } else {
                // Every combination of the choices is a listed pair.
                let mut combo = vec![0usize; n];
                loop {
                    let ks: Vec<usize> = (0..n).map(|i| choices[i][combo[i]]).collect();
                    prop_assert!(rel.pairs.iter().any(|(u, v)| *u == q2 && *v == ks));
                    let mut i = 0;
                    while i < n {
                        combo[i] += 1;
                        if combo[i] < choices[i].len() {
                            break;
                        }
                        combo[i] = 0;
                        i += 1;
                    }
                    if i == n {
                        break;
                    }
                }
            }
        }
    }
    Ok(())
}

#[test]
fn the_direct_relation_is_the_direct_test_with_its_evidence() {
    for form in [Projection::Observer, Projection::Quotient] {
        for n in [2usize, 3] {
            let held = std::cell::Cell::new(0);
            runner(1_000)
                .run(&case(n as u8), |(a, split)| {
                    let sets = agents_of(&a, &split, n);
                    let agents = Agents::new(&a, &sets).expect("every event is in a set");
                    let o = Options::default();
                    let r = check(&a, &agents, &o).expect("deterministic");
                    let rel = des::decompose::direct_relation(&a, &agents, form, &o)
                        .expect("deterministic");
                    prop_assert_eq!(rel.is_some(), r.form(form).direct.holds());
                    if let Some(rel) = rel {
                        relation_laws(&a, &agents, &rel, form)?;
                        held.set(held.get() + 1);
                    }
                    Ok(())
                })
                .unwrap();
            // Both outcomes occur on this fixed seed.
            assert!(
                (100..900).contains(&held.get()),
                "{} form, {n} agents: {} of 1,000 hold",
                form.word(),
                held.get()
            );
        }
    }
}
