//! Synthesis by the engine (`checker::synthesis`) against known answers:
//! - the supremal controllable nonblocking supervisor equals `des::control::supcon` of the
//!   explicitly composed plant and the specification "avoid the bad states", in states and
//!   transitions, on random compositions (deterministic, with blocking and uncontrollable
//!   cases), on 1 and 2 threads;
//! - the convergent supervisor's domain equals a naive attractor computed here over the
//!   explicit automaton (full passes until nothing changes), with and without a priority rule;
//! - the laws both supervisors promise, decided by the engine on the supervised plant: no bad
//!   state, no deadlock, nonblocking, and for the convergent one no cycle outside the marked
//!   states (convergence) and every transition outside rank 0 strictly lowering the rank.

use checker::synthesis::{Class, Controls, NO_RANK, Supervised, Supervisor, synthesize};
use checker::{Checker, Composition, Config, Invariant, Model};
use des::{Automaton, StateId};
use proptest::prelude::*;
use proptest::strategy::ValueTree;

/// The explicit plant: the synchronous product of 2 to 4 random deterministic automata.
fn plant() -> impl Strategy<Value = Automaton> {
    (2usize..=4)
        .prop_flat_map(|n| {
            let mut p = des::arbitrary::Params::deterministic(6, 5);
            p.density = 75;
            p.marked_percent = 40;
            proptest::collection::vec(des::arbitrary::automaton(p), n)
        })
        .prop_map(|parts| des::compose::sync(&parts.iter().collect::<Vec<_>>()))
        .prop_filter("an initial state", |a| a.initial_state().is_some())
}

/// The bad states: every state whose number is `salt` modulo `modulus`.
fn bad_of(a: &Automaton, salt: usize, modulus: usize) -> Vec<bool> {
    (0..a.num_states())
        .map(|q| (q * 7 + salt) % modulus == 0)
        .collect()
}

/// The label classes: the alphabet's flags, and with `priority` the events `e0`, `e3` urgent
/// (when controllable) and `e1`, `e4` preempted (when uncontrollable).
fn controls(a: &Automaton, priority: bool) -> Controls {
    let mut c = Controls::new(a.alphabet().len());
    for e in a.alphabet().ids() {
        let name = a.alphabet().name(e);
        let ctrl = a.alphabet().is_controllable(e);
        let class = match (ctrl, priority, name) {
            (true, true, "e0" | "e3") => Class::Urgent,
            (false, true, "e1" | "e4") => Class::Preempted,
            (true, _, _) => Class::Controllable,
            (false, _, _) => Class::Uncontrollable,
        };
        c.set(e.index() as u32, class);
    }
    c
}

fn config(threads: usize) -> Config {
    Config {
        threads,
        ..Config::default()
    }
}

/// The state number of a packed state of the one-automaton composition.
fn state(model: &Composition, s: u64) -> usize {
    model.decode(s)[0] as usize
}

fn check_supremal(a: Automaton, salt: usize, modulus: usize, threads: usize) {
    let bad = bad_of(&a, salt, modulus);
    let keep: Vec<bool> = bad.iter().map(|b| !b).collect();
    let (spec, _) = a.restrict(&keep);
    let expected = des::control::supcon(&a, &spec).expect("supcon runs");
    let model = Composition::of(&[&a]).expect("composes");
    let syn = synthesize(
        &model,
        controls(&a, false),
        |s| bad[state(&model, s)],
        &config(threads),
    )
    .expect("synthesizes");
    assert!(syn.incomplete.is_none());
    let sup = Supervised::new(&model, &syn, Supervisor::Supremal);
    let report = Checker::new(&sup)
        .config(config(threads))
        .nonblocking()
        .invariant(Invariant::new("bad", |s| bad[state(&model, s)]))
        .run()
        .expect("runs");
    assert_eq!(
        (report.stats.states, report.stats.transitions),
        (
            expected.num_states() as u64,
            expected.num_transitions() as u64
        ),
        "supremal supervisor against supcon"
    );
    assert!(report.invariant("bad").expect("asked").holds());
    assert!(report.nonblocking.expect("asked").holds());
    let excluded = syn.excluded(Supervisor::Supremal);
    assert_eq!(excluded.is_empty(), expected.num_states() > 0);
}

/// The naive attractor over the explicit automaton, with the same classes: rank 0 the largest
/// set of good marked states the supervisor can stay in, then levels by full passes.
fn naive_ranks(a: &Automaton, c: &Controls, bad: &[bool]) -> Vec<u32> {
    let n = a.num_states();
    let edges = |q: usize| {
        a.edges(StateId::new(q))
            .iter()
            .map(|e| (c.class(e.event.index() as u32), e.target.index()))
            .collect::<Vec<_>>()
    };
    let can_stay = |q: usize, inside: &dyn Fn(usize) -> bool| {
        let (mut unc_out, mut pre_out, mut urgent_in, mut step) = (false, false, false, false);
        for (class, t) in edges(q) {
            let ok = inside(t);
            match class {
                Class::Uncontrollable => {
                    unc_out |= !ok;
                    step = true;
                }
                Class::Preempted => {
                    pre_out |= !ok;
                    step = true;
                }
                Class::Urgent => urgent_in |= ok,
                Class::Controllable => step |= ok,
            }
        }
        !unc_out && (urgent_in || !pre_out && step)
    };
    let mut zero: Vec<bool> = (0..n)
        .map(|q| !bad[q] && a.is_marked(StateId::new(q)))
        .collect();
    loop {
        let next: Vec<bool> = (0..n)
            .map(|q| zero[q] && can_stay(q, &|t| zero[t]))
            .collect();
        if next == zero {
            break;
        }
        zero = next;
    }
    let mut rank: Vec<u32> = zero.iter().map(|&z| if z { 0 } else { NO_RANK }).collect();
    let mut level = 0;
    loop {
        level += 1;
        let new: Vec<usize> = (0..n)
            .filter(|&q| rank[q] == NO_RANK && !bad[q] && can_stay(q, &|t| rank[t] < level))
            .collect();
        if new.is_empty() {
            return rank;
        }
        for q in new {
            rank[q] = level;
        }
    }
}

fn check_convergent(a: Automaton, salt: usize, modulus: usize, priority: bool) {
    let bad = bad_of(&a, salt, modulus);
    let model = Composition::of(&[&a]).expect("composes");
    let c = controls(&a, priority);
    let naive = naive_ranks(&a, &c, &bad);
    let syn = synthesize(&model, c, |s| bad[state(&model, s)], &config(2)).expect("synthesizes");
    // Every plant state reached by the engine has the naive rank (the others are unreachable).
    let plant = Checker::new(&model).config(config(1)).run().expect("runs");
    assert_eq!(syn.stats.plant_states, plant.stats.states);
    let mut ranked = 0;
    for (q, &expected) in naive.iter().enumerate() {
        let s = model.encode(&[q as u32]).expect("encodes");
        let r = syn.rank(s);
        if r != NO_RANK {
            ranked += 1;
            assert_eq!(r, expected, "rank of state {q}");
        }
    }
    assert_eq!(ranked, syn.stats.ranked_states);
    // ... and every reachable state with a naive rank has one.
    let reach = des::reach::accessible_mask(&a);
    let naive_ranked = (0..a.num_states())
        .filter(|&q| reach[q] && naive[q] != NO_RANK)
        .count() as u64;
    assert_eq!(ranked, naive_ranked);
    let sup = Supervised::new(&model, &syn, Supervisor::Convergent);
    let report = Checker::new(&sup)
        .config(config(2))
        .nonblocking()
        .convergence(Vec::new())
        .invariant(Invariant::new("bad", |s| bad[state(&model, s)]))
        .run()
        .expect("runs");
    assert!(report.invariant("bad").expect("asked").holds());
    assert!(report.deadlock.holds(), "{:?}", report.deadlock);
    assert!(report.nonblocking.expect("asked").holds());
    assert!(report.convergence.expect("asked").holds());
    // The rank law, transition by transition.
    let mut init = Vec::new();
    sup.init_states(&mut init);
    let mut seen: std::collections::BTreeSet<u64> = init.iter().copied().collect();
    let mut stack = init;
    let mut buf = Vec::new();
    while let Some(s) = stack.pop() {
        buf.clear();
        sup.successors(s, &mut buf);
        let r = syn.rank(s);
        for &(_, t) in &buf {
            let q = syn.rank(t);
            assert!(q != NO_RANK && (q < r || q == 0 && r == 0));
            if seen.insert(t) {
                stack.push(t);
            }
        }
    }
    // An excluded initial state has no naive rank either.
    for s in syn.excluded(Supervisor::Convergent) {
        assert_eq!(naive[state(&model, s)], NO_RANK);
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]

    #[test]
    fn supremal_supervisor_is_supcon(a in plant(), salt in 0usize..5, modulus in 3usize..9) {
        check_supremal(a, salt, modulus, 1);
    }

    #[test]
    fn supremal_supervisor_is_supcon_on_two_threads(a in plant(), salt in 0usize..5, modulus in 3usize..9) {
        check_supremal(a, salt, modulus, 2);
    }

    #[test]
    fn convergent_supervisor_is_the_attractor(a in plant(), salt in 0usize..5, modulus in 3usize..9) {
        check_convergent(a, salt, modulus, false);
    }

    #[test]
    fn convergent_supervisor_with_priority(a in plant(), salt in 0usize..5, modulus in 3usize..9) {
        check_convergent(a, salt, modulus, true);
    }
}

/// The random cases cover both outcomes of synthesis: an empty supervisor and a nonempty one,
/// and supervisors that differ from the plant.
#[test]
fn the_sample_has_empty_partial_and_full_supervisors() {
    let mut runner = proptest::test_runner::TestRunner::deterministic();
    let (mut empty, mut partial, mut full) = (0, 0, 0);
    for i in 0..60 {
        let a = plant().new_tree(&mut runner).expect("generates").current();
        let bad = bad_of(&a, i % 5, 3 + i % 6);
        let model = Composition::of(&[&a]).expect("composes");
        let syn = synthesize(
            &model,
            controls(&a, false),
            |s| bad[state(&model, s)],
            &config(1),
        )
        .expect("synthesizes");
        match syn.stats.supremal_states {
            0 => empty += 1,
            k if k < syn.stats.plant_states => partial += 1,
            _ => full += 1,
        }
    }
    assert!(empty > 0 && partial > 0, "{empty} {partial} {full}");
}

/// The same plant without an index space: ranks are then looked up in the sorted index instead
/// of the dense table.
struct Sparse<'a>(&'a Composition);

impl Model for Sparse<'_> {
    type State = u64;

    fn init_states(&self, out: &mut Vec<u64>) {
        self.0.init_states(out);
    }
    fn successors(&self, state: u64, out: &mut Vec<(u32, u64)>) {
        self.0.successors(state, out);
    }
    fn is_marked(&self, state: u64) -> bool {
        self.0.is_marked(state)
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn dense_and_sorted_rank_lookups_agree(a in plant(), salt in 0usize..5, modulus in 3usize..9) {
        let bad = bad_of(&a, salt, modulus);
        let model = Composition::of(&[&a]).expect("composes");
        let sparse = Sparse(&model);
        let c = controls(&a, true);
        let x = synthesize(&model, c.clone(), |s| bad[state(&model, s)], &config(2)).expect("runs");
        let y = synthesize(&sparse, c, |s| bad[state(&model, s)], &config(2)).expect("runs");
        let key = |st: &checker::synthesis::SynthesisStats| {
            (st.plant_states, st.plant_transitions, st.bad_states, st.supremal_states, st.supremal_rounds, st.ranked_states, st.levels)
        };
        prop_assert_eq!(key(&x.stats), key(&y.stats));
        for q in 0..a.num_states() as u64 {
            prop_assert_eq!(x.rank(q), y.rank(q));
            prop_assert_eq!(x.supremal(q), y.supremal(q));
        }
    }
}
