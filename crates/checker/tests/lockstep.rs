//! Obligation 5's lockstep (`checker::lockstep`, the engine's exploration of the pair model)
//! against a plain sequential breadth-first search over pairs written here: on random
//! compositions of deterministic automata, compared with themselves after one automaton is
//! minimized (bisimilar, so the lockstep holds) and after one automaton is replaced by another
//! (mostly different), on 1 and 2 threads. The same verdict; when it holds, the same pairs and
//! transitions; when it is violated, a first difference at the same depth.

mod common;

use std::collections::{HashMap, VecDeque};

use checker::lockstep::lockstep;
use checker::{Composition, Model};
use des::Verdict;
use proptest::prelude::*;

/// What the reference search found: holds with (pairs, transitions), a difference at a
/// depth, or nondeterminism.
#[derive(Debug, PartialEq)]
enum Reference {
    Holds(u64, u64),
    Differs(usize),
    Nondeterministic,
}

/// The lockstep as the sequential breadth-first search it always meant: pairs in the order
/// met, the first that differs ends it.
fn reference(a: &Composition, b: &Composition, map: &[Option<u32>]) -> Reference {
    let (mut ia, mut ib) = (Vec::new(), Vec::new());
    a.init_states(&mut ia);
    b.init_states(&mut ib);
    let mut depth: HashMap<(u64, u64), usize> = HashMap::new();
    let mut queue = VecDeque::new();
    for p in ia.into_iter().zip(ib) {
        if depth.insert(p, 0).is_none() {
            queue.push_back(p);
        }
    }
    let mut transitions = 0;
    while let Some((x, y)) = queue.pop_front() {
        let d = depth[&(x, y)];
        let (mut sa, mut sb) = (Vec::new(), Vec::new());
        a.successors(x, &mut sa);
        b.successors(y, &mut sb);
        let mut sb: Vec<(Option<u32>, u64)> =
            sb.into_iter().map(|(l, t)| (map[l as usize], t)).collect();
        sa.sort_unstable();
        sb.sort_unstable();
        if sa.windows(2).any(|w| w[0].0 == w[1].0) || sb.windows(2).any(|w| w[0].0 == w[1].0) {
            return Reference::Nondeterministic;
        }
        let same = sa.len() == sb.len() && sa.iter().zip(&sb).all(|(p, q)| Some(p.0) == q.0);
        if !same || a.is_marked(x) != b.is_marked(y) {
            return Reference::Differs(d);
        }
        for ((_, x2), (_, y2)) in sa.into_iter().zip(sb) {
            transitions += 1;
            if let std::collections::hash_map::Entry::Vacant(v) = depth.entry((x2, y2)) {
                v.insert(d + 1);
                queue.push_back((x2, y2));
            }
        }
    }
    Reference::Holds(depth.len() as u64, transitions)
}

fn compose(automata: &[des::Automaton]) -> Composition {
    Composition::of(&automata.iter().collect::<Vec<_>>()).expect("composes")
}

/// Both lockstep searches on `a` against `b`, on 1 and 2 threads; returns the reference.
fn agree(a: &[des::Automaton], b: &[des::Automaton]) -> Reference {
    let (ca, cb) = (compose(a), compose(b));
    let map: Vec<Option<u32>> = cb
        .alphabet()
        .ids()
        .map(|e| ca.alphabet().get(cb.alphabet().name(e)).map(|x| x.as_u32()))
        .collect();
    let want = reference(&ca, &cb, &map);
    for threads in [1, 2] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("pool");
        let got = pool.install(|| lockstep(&ca, &cb, &|l| map[l as usize], None));
        match (&want, &got.verdict) {
            (Reference::Holds(pairs, transitions), Verdict::Holds) => {
                assert_eq!((got.pairs, got.transitions), (*pairs, *transitions));
            }
            (Reference::Differs(depth), Verdict::Violated(d)) => {
                assert_eq!(d.events.len(), *depth, "{d:?}");
            }
            (Reference::Nondeterministic, Verdict::Unknown(why)) => {
                assert!(why.contains("nondeterministic"), "{why}");
            }
            (w, g) => panic!("reference {w:?}, lockstep {g:?} on {threads} threads"),
        }
    }
    want
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]

    #[test]
    fn a_composition_and_its_minimized_form_agree(a in common::automata(true, 40)) {
        let mut b = a.clone();
        b[0] = des::minimize::minimize(&a[0]).expect("minimizes");
        let r = agree(&a, &b);
        prop_assert!(matches!(r, Reference::Holds(..)), "{r:?}");
    }

    #[test]
    fn different_compositions_are_found_different_at_the_same_depth(
        a in common::automata(true, 40),
    ) {
        let mut b = a.clone();
        b[0] = a[1].clone();
        agree(&a, &b);
    }
}

/// The random cases of the second property include differences at several depths and some
/// pairs that agree throughout (counted over a fixed sample, so both verdicts are tested).
#[test]
fn the_sample_has_differences_and_agreements() {
    use proptest::strategy::ValueTree;
    let mut runner = proptest::test_runner::TestRunner::deterministic();
    let (mut differs, mut deep, mut holds) = (0, 0, 0);
    for _ in 0..64 {
        let a = common::automata(true, 40)
            .new_tree(&mut runner)
            .expect("generates")
            .current();
        let mut b = a.clone();
        b[0] = a[1].clone();
        match agree(&a, &b) {
            Reference::Differs(d) => {
                differs += 1;
                deep += (d > 0) as usize;
            }
            Reference::Holds(..) => holds += 1,
            Reference::Nondeterministic => {}
        }
    }
    assert!(
        differs >= 8 && deep >= 4 && holds >= 1,
        "{differs} {deep} {holds}"
    );
}
