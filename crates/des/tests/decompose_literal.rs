//! DC3 as printed, checked literally on bounded strings, against our exact DC3.
//!
//! The printed DC3: for all reachable `q` and strings `s ≠ s'` defined at `q` whose projections
//! onto the shared events start with the same event, every string of
//! `pre(p1(s)) | pre(p2(s'))` and of `pre(p1(s')) | pre(p2(s))` is defined at `q`. This file
//! enumerates it for strings up to a length bound (a brute-force reference, exponential in the
//! bound) and compares it with the exact finite test `L(O1 || O2) ⊆ L(A)` (observer form).

use des::arbitrary::{Params, automaton};
use des::automaton::from_lists;
use des::decompose::{Agents, Options, check};
use des::{Automaton, EventId, StateId};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};

/// Strings of length at most `bound` defined at `q`, with their events.
fn strings_from(a: &Automaton, q: StateId, bound: usize) -> Vec<Vec<EventId>> {
    let mut out = vec![Vec::new()];
    let mut frontier = vec![(q, Vec::new())];
    for _ in 0..bound {
        let mut next = Vec::new();
        for (x, s) in &frontier {
            for e in a.edges(*x) {
                let mut t: Vec<EventId> = s.clone();
                t.push(e.event);
                out.push(t.clone());
                next.push((e.target, t));
            }
        }
        frontier = next;
    }
    out
}

/// Whether every string `t` with `p1(t)` a prefix of `u1` and `p2(t)` a prefix of `u2` is
/// defined at `q` (`in1`, `in2`: the agents' membership masks).
fn interleavings_defined(
    a: &Automaton,
    q: StateId,
    u1: &[EventId],
    u2: &[EventId],
    in1: &[bool],
    in2: &[bool],
) -> bool {
    let mut stack = vec![(q, 0usize, 0usize)];
    let mut seen = std::collections::HashSet::new();
    while let Some((x, i, j)) = stack.pop() {
        if !seen.insert((x, i, j)) {
            continue;
        }
        let mut moves = Vec::new();
        if let Some(&e) = u1.get(i) {
            if !in2[e.index()] {
                moves.push((e, i + 1, j));
            } else if u2.get(j) == Some(&e) {
                moves.push((e, i + 1, j + 1));
            }
        }
        if let Some(&e) = u2.get(j) {
            if !in1[e.index()] {
                moves.push((e, i, j + 1));
            }
        }
        for (e, i2, j2) in moves {
            match a.successor(x, e) {
                Some(y) => stack.push((y, i2, j2)),
                None => return false,
            }
        }
    }
    true
}

/// DC3 as printed, for strings of length at most `bound` from every reachable state.
fn literal_dc3(a: &Automaton, sets: &[Vec<String>; 2], bound: usize) -> bool {
    let mask = |set: &[String]| -> Vec<bool> {
        a.alphabet()
            .names()
            .map(|n| set.iter().any(|x| x == n))
            .collect()
    };
    let (in1, in2) = (mask(&sets[0]), mask(&sets[1]));
    let shared = |e: &EventId| in1[e.index()] && in2[e.index()];
    let project = |s: &[EventId], m: &[bool]| -> Vec<EventId> {
        s.iter().copied().filter(|e| m[e.index()]).collect()
    };
    let reach = des::reach::accessible_mask(a);
    for q in a.states().filter(|q| reach[q.index()]) {
        let strings: Vec<(Vec<EventId>, EventId)> = strings_from(a, q, bound)
            .into_iter()
            .filter_map(|s| s.iter().copied().find(|e| shared(e)).map(|f| (s, f)))
            .collect();
        for (s, f) in &strings {
            for (s2, f2) in &strings {
                if s == s2 || f != f2 {
                    continue;
                }
                let ok =
                    interleavings_defined(a, q, &project(s, &in1), &project(s2, &in2), &in1, &in2);
                if !ok {
                    return false;
                }
            }
        }
    }
    true
}

#[test]
fn finding_2_satisfies_the_literal_dc3() {
    let a = from_lists(
        "quotient_not_sufficient",
        &[
            ("q0", "c", "q0"),
            ("q0", "a", "q1"),
            ("q0", "b", "q1"),
            ("q1", "a", "q1"),
            ("q1", "b", "q1"),
        ],
        &["q0"],
        &[],
        &[],
    );
    let sets = [
        vec!["a".to_string(), "c".into()],
        vec!["b".to_string(), "c".into()],
    ];
    assert!(literal_dc3(&a, &sets, 6));
}

#[test]
fn the_literal_dc3_catches_the_interleaving_case() {
    let a = from_lists(
        "A",
        &[
            ("q0", "x", "q1"),
            ("q1", "sigma", "q2"),
            ("q0", "sigma", "q3"),
            ("q3", "y", "q4"),
        ],
        &["q0"],
        &[],
        &[],
    );
    let sets = [
        vec!["x".to_string(), "sigma".into()],
        vec!["y".to_string(), "sigma".into()],
    ];
    assert!(!literal_dc3(&a, &sets, 2));
}

#[test]
fn bounded_literal_dc3_against_the_exact_test() {
    let mut runner = TestRunner::new_with_rng(
        Config {
            cases: 3_000,
            failure_persistence: None,
            ..Config::default()
        },
        TestRng::deterministic_rng(RngAlgorithm::ChaCha),
    );
    let strategy = automaton(Params {
        full_alphabet: true,
        ..Params::deterministic(4, 5)
    })
    .prop_flat_map(|a| {
        let k = a.alphabet().len();
        (Just(a), proptest::collection::vec(0..3u8, k))
    });
    let counts = std::cell::RefCell::new([[0usize; 2]; 2]);
    runner
        .run(&strategy, |(a, split)| {
            let mut sets = [Vec::new(), Vec::new()];
            for (e, &s) in a.alphabet().names().zip(&split) {
                if s != 1 {
                    sets[0].push(e.to_string());
                }
                if s != 0 {
                    sets[1].push(e.to_string());
                }
            }
            let r = check(&a, &Agents::new(&a, &sets).unwrap(), &Options::default()).unwrap();
            let exact = r.observer.dc3.holds();
            let literal = literal_dc3(&a, &sets, 4);
            // The exact test implies the literal condition: every interleaving the printed DC3
            // names is in the observer team's language.
            if exact {
                prop_assert!(literal);
            }
            if r.dc1.holds() && r.dc2.holds() {
                counts.borrow_mut()[exact as usize][literal as usize] += 1;
            }
            Ok(())
        })
        .unwrap();
    // `[exact][literal]` over the cases where DC1 and DC2 hold: on this sample the bounded
    // literal DC3 and the exact test never disagree (docs/decompose.md, "Limits").
    let c = counts.into_inner();
    eprintln!("DC1 and DC2 hold: [exact][literal] = {c:?}");
    assert_eq!(
        c[0][1], 0,
        "the literal DC3 held where the exact test failed"
    );
    assert!(c[0][0] > 0 && c[1][1] > 0, "the sample has both verdicts");
}
