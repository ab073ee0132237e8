//! Nonblocking by the backward search over the composition's inverse tables
//! (`Model::predecessors`, no transition graph) against the graph's backward search and against
//! `des::compose::sync` with `des::nonblocking::is_nonblocking`, on random compositions of 2 to 6
//! automata, deterministic and nondeterministic, with many blocking cases; on 1, 2 and 4
//! threads; the graph-free searches of a sparse exploration (`implicit`: nonblocking and
//! convergence over the reverse adjacency tabulated from the successors) against the stored
//! graph; compositions with a Rust
//! component and a priority rule, whose predecessors are confirmed by forward steps. Also the
//! law behind it: the predecessors are exactly the inverse of the successors.

use checker::{
    Checker, Component, Composition, CompositionBuilder, Config, Model, Report, Role, VisitedMode,
};
use des::{Automaton, Event};
use proptest::prelude::*;
use proptest::strategy::ValueTree;

/// The same model without predecessors: nonblocking then runs over the reverse adjacency that
/// `implicit` tabulates from the successors, in a dense exploration too.
struct GraphOnly<'a>(&'a Composition);

impl Model for GraphOnly<'_> {
    type State = u64;

    fn init_states(&self, out: &mut Vec<u64>) {
        self.0.init_states(out);
    }
    fn successors(&self, state: u64, out: &mut Vec<(u32, u64)>) {
        self.0.successors(state, out);
    }
    fn index_space(&self) -> Option<u64> {
        self.0.index_space()
    }
    fn is_marked(&self, state: u64) -> bool {
        self.0.is_marked(state)
    }
    fn label_name(&self, label: u32) -> String {
        self.0.label_name(label)
    }
    fn state_name(&self, state: u64) -> String {
        self.0.state_name(state)
    }
}

/// The model with the top bit set in every state, so that a sparse exploration numbers the same
/// states in the same order but cannot sort a level's misses keyed with their indices in one
/// word (it looks them up in its table instead).
struct HighBit<'a>(&'a Composition);

const TOP: u64 = 1 << 63;

impl Model for HighBit<'_> {
    type State = u64;

    fn init_states(&self, out: &mut Vec<u64>) {
        self.0.init_states(out);
        out.iter_mut().for_each(|s| *s |= TOP);
    }
    fn successors(&self, state: u64, out: &mut Vec<(u32, u64)>) {
        let from = out.len();
        self.0.successors(state & !TOP, out);
        out[from..].iter_mut().for_each(|(_, t)| *t |= TOP);
    }
    fn is_marked(&self, state: u64) -> bool {
        self.0.is_marked(state & !TOP)
    }
    fn label_name(&self, label: u32) -> String {
        self.0.label_name(label)
    }
    fn state_name(&self, state: u64) -> String {
        self.0.state_name(state & !TOP)
    }
}

fn run<M: Model<State = u64>>(model: &M, threads: usize) -> Report {
    Checker::new(model)
        .config(Config {
            threads,
            ..Config::default()
        })
        .nonblocking()
        .run()
        .expect("runs")
}

/// Nonblocking and convergence, on the implicit graph or (`stored`) on the stored one.
fn run_both<M: Model<State = u64>>(model: &M, visited: VisitedMode, stored: bool) -> Report {
    Checker::new(model)
        .config(Config {
            threads: 1,
            visited,
            stored_graph: stored,
            ..Config::default()
        })
        .nonblocking()
        .convergence(Vec::new())
        .run()
        .expect("runs")
}

/// Everything the two paths must agree on: counts, verdicts and the witnesses state by state.
fn fingerprint(r: &Report) -> String {
    format!(
        "{} {} {} {:?} {:?} {:?}",
        r.stats.states,
        r.stats.transitions,
        r.stats.depth,
        r.deadlock,
        r.nonblocking,
        r.convergence
    )
}

/// [`fingerprint`] with the top bit of every witness state cleared ([`HighBit`]).
fn fingerprint_low(r: &Report) -> String {
    let mut r = r.clone();
    for v in std::iter::once(&mut r.deadlock)
        .chain(r.nonblocking.iter_mut())
        .chain(r.convergence.iter_mut())
    {
        if let des::Verdict::Violated(c) = v {
            c.raw_states.iter_mut().for_each(|s| *s &= !TOP);
        }
    }
    fingerprint(&r)
}

/// Every predecessor of a reachable state has it as a successor, and every transition between
/// reachable states shows up among the predecessors of its target.
fn predecessors_invert_successors(model: &Composition, r: &Report) {
    let space = model.space();
    // Reachable states by a plain sequential search.
    let mut seen = std::collections::HashSet::new();
    let mut queue: Vec<u64> = model.initial_states().to_vec();
    seen.extend(queue.iter().copied());
    let mut succ = Vec::new();
    let mut pred = Vec::new();
    while let Some(s) = queue.pop() {
        succ.clear();
        model.successors(s, &mut succ);
        for &(_, t) in &succ {
            pred.clear();
            assert!(model.predecessors(t, &mut pred), "invertible");
            assert!(pred.contains(&s), "{s} -> {t} but {s} is not a predecessor");
            if seen.insert(t) {
                queue.push(t);
            }
        }
        pred.clear();
        model.predecessors(s, &mut pred);
        for &p in &pred {
            assert!(p < space);
            succ.clear();
            model.successors(p, &mut succ);
            assert!(
                succ.iter().any(|&(_, t)| t == s),
                "{p} is no predecessor of {s}"
            );
        }
    }
    assert_eq!(seen.len() as u64, r.stats.states);
}

fn check(automata: Vec<Automaton>) -> bool {
    let refs: Vec<&Automaton> = automata.iter().collect();
    let model = Composition::of(&refs).expect("builds");
    let fast = run(&model, 1);
    // A dense visited set and predecessors: the conditions of the backward search.
    assert!(fast.stats.dense);
    assert!(model.predecessors(model.initial_states()[0], &mut Vec::new()));
    let want = fingerprint(&fast);
    for threads in [1, 2, 4] {
        assert_eq!(
            fingerprint(&run(&GraphOnly(&model), threads)),
            want,
            "reverse adjacency, {threads}"
        );
        assert_eq!(
            fingerprint(&run(&model, threads)),
            want,
            "backward, {threads}"
        );
    }
    // Sparse: nonblocking and convergence without the graph, against the graph.
    let stored = fingerprint(&run_both(&model, VisitedMode::Dense, true));
    for visited in [VisitedMode::Dense, VisitedMode::Sparse] {
        assert_eq!(
            fingerprint(&run_both(&model, visited, false)),
            stored,
            "implicit, {visited:?}"
        );
    }
    for threads in [1, 2] {
        let high = Checker::new(&HighBit(&model))
            .config(Config {
                threads,
                visited: VisitedMode::Sparse,
                ..Config::default()
            })
            .nonblocking()
            .convergence(Vec::new())
            .run()
            .expect("runs");
        assert_eq!(fingerprint_low(&high), stored, "top bit set, {threads}");
    }
    let product = des::compose::sync(&refs);
    assert_eq!(fast.stats.states as usize, product.num_states());
    let nb = fast.nonblocking.clone().expect("requested");
    let des_nb = des::nonblocking::is_nonblocking(&product);
    assert_eq!(nb.word(), des_nb.word());
    assert_eq!(
        nb.witness().map(|c| c.len()),
        des_nb.witness().map(|w| w.events.len())
    );
    if let Some(c) = nb.witness() {
        // The witness is a path of the model ending where no marked state is reachable.
        for (w, &l) in c.raw_states.windows(2).zip(&c.raw_labels) {
            let mut out = Vec::new();
            model.successors(w[0], &mut out);
            assert!(out.contains(&(l, w[1])));
        }
    }
    predecessors_invert_successors(&model, &fast);
    nb.is_violated()
}

mod common;

fn automata(deterministic: bool) -> impl Strategy<Value = Vec<Automaton>> {
    common::automata(deterministic, 40)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(96))]

    #[test]
    fn deterministic_backward_search_agrees(a in automata(true)) {
        check(a);
    }

    #[test]
    fn nondeterministic_backward_search_agrees(a in automata(false)) {
        check(a);
    }
}

/// The random cases include blocking ones (counted over a fixed sample, so the properties above
/// test both verdicts).
#[test]
fn the_sample_has_blocking_and_nonblocking_cases() {
    let mut runner = proptest::test_runner::TestRunner::deterministic();
    let (mut blocking, mut total) = (0, 0);
    for deterministic in [true, false] {
        for _ in 0..40 {
            let a = automata(deterministic)
                .new_tree(&mut runner)
                .expect("generates")
                .current();
            blocking += check(a) as usize;
            total += 1;
        }
    }
    assert!(blocking > 0 && blocking < total, "{blocking} of {total}");
}

/// A transfer line of six machines, through the backward search: nonblocking, and the same
/// report as through the graph.
#[test]
fn the_transfer_line_is_nonblocking_by_the_backward_search() {
    let line = checker::families::transfer_line(6);
    let model = Composition::of(&line.iter().collect::<Vec<_>>()).unwrap();
    let fast = run(&model, 2);
    assert!(fast.nonblocking.as_ref().unwrap().holds());
    assert_eq!(fingerprint(&fast), fingerprint(&run(&GraphOnly(&model), 2)));
}

/// A Rust component: its candidate predecessors (all its states by default) are confirmed by
/// forward steps. `flip` toggles it; its second event (`go`, or an event it shares with the
/// automata) is allowed only while component 1 is in its state 0.
struct Toggle(String);

impl Component for Toggle {
    fn name(&self) -> &str {
        "toggle"
    }
    fn num_states(&self) -> u32 {
        2
    }
    fn initial(&self) -> Vec<u32> {
        vec![0]
    }
    fn events(&self) -> Vec<Event> {
        vec![
            Event::controllable("flip"),
            Event::controllable(self.0.clone()),
        ]
    }
    fn is_marked(&self, own: u32) -> bool {
        own == 1
    }
    fn step(&self, own: u32, global: &[u32], event: usize, out: &mut Vec<u32>) {
        match event {
            0 => out.push(1 - own),
            _ if global.get(1).is_none_or(|&q| q == 0) => out.push(own),
            _ => {}
        }
    }
}

#[test]
fn a_rust_component_has_confirmed_predecessors() {
    let model = CompositionBuilder::new()
        .component(Box::new(Toggle("go".into())), Role::Other)
        .build()
        .unwrap();
    let mut out = Vec::new();
    assert!(model.predecessors(0, &mut out));
    assert_eq!(out, [1, 0], "flip from 1, go from 0");
    let r = run(&model, 1);
    assert_eq!(r.stats.states, 2);
    assert!(r.nonblocking.unwrap().holds());
}

/// The automata with a [`Toggle`] sharing the first automaton's first event, and with
/// `urgent`, a priority rule: that event preempts `flip` and the automata's other events.
fn with_rust_component(automata: Vec<Automaton>, urgent: bool) -> Composition {
    let events: Vec<String> = automata[0]
        .alphabet()
        .events()
        .iter()
        .map(|e| e.name.clone())
        .collect();
    let shared = events.first().cloned().unwrap_or_else(|| "go".into());
    let mut b = CompositionBuilder::new().component(Box::new(Toggle(shared.clone())), Role::Other);
    let mut others: Vec<String> = vec!["flip".into()];
    for a in automata {
        for e in a.alphabet().events() {
            if e.name != shared && !others.contains(&e.name) {
                others.push(e.name.clone());
            }
        }
        b = b.automaton(a, Role::Other);
    }
    if urgent {
        b = b.priority(vec![shared], others);
    }
    b.build().expect("builds")
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// With a Rust component reading another component's state and a priority rule, the
    /// predecessors are still exactly the inverse of the successors, and nonblocking and
    /// convergence without the graph agree with the graph.
    #[test]
    fn rust_components_and_priorities_have_exact_predecessors(
        a in common::automata(true, 30),
        urgent in any::<bool>(),
    ) {
        let model = with_rust_component(a, urgent);
        let r = run(&model, 1);
        predecessors_invert_successors(&model, &r);
        let stored = fingerprint(&run_both(&model, VisitedMode::Dense, true));
        for visited in [VisitedMode::Dense, VisitedMode::Sparse] {
            prop_assert_eq!(fingerprint(&run_both(&model, visited, false)), stored.clone());
        }
    }

    #[test]
    fn nondeterministic_rust_compositions_have_exact_predecessors(
        a in common::automata(false, 30),
        urgent in any::<bool>(),
    ) {
        let model = with_rust_component(a, urgent);
        let r = run(&model, 1);
        predecessors_invert_successors(&model, &r);
        let stored = fingerprint(&run_both(&model, VisitedMode::Dense, true));
        prop_assert_eq!(fingerprint(&run_both(&model, VisitedMode::Sparse, false)), stored);
    }
}
