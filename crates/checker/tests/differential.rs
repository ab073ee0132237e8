//! The parallel engine against two independent references on random compositions of 2 to 6
//! automata (STYLE.md: test a parallel engine against a small sequential reference):
//!
//! - a tiny sequential explorer over tuples written here (state and transition counts, depth,
//!   shortest distances to deadlocks and to bad states, closed-loop controllability);
//! - `des::compose::sync` with `des::nonblocking::is_nonblocking` (counts, nonblocking, the
//!   length of the shortest blocking witness, cycles of unmarked states).
//!
//! Every counterexample is replayed on the component automata, and every run is repeated on 1, 2
//! and 4 threads and with the hash-set visited set: the results must be identical.

use std::collections::{HashMap, VecDeque};

use checker::{
    Checker, Composition, CompositionBuilder, Config, Counterexample, Report, Role, VisitedMode,
};
use des::{Alphabet, Automaton, EventId, StateId, Verdict};
use proptest::prelude::*;

/// The reference: breadth-first search over tuples with a hash map, straight from Definition 2.
struct Reference {
    states: usize,
    transitions: usize,
    depth: usize,
    /// Shortest distance to a deadlock.
    deadlock: Option<usize>,
    /// Shortest distance to a tuple satisfying the bad predicate.
    bad: Option<usize>,
    /// Shortest distance to a controllability violation.
    uncontrollable: Option<usize>,
}

fn reference(automata: &[Automaton], bad: &dyn Fn(&[u32]) -> bool, plants: usize) -> Reference {
    let (alphabet, maps) = Alphabet::union(automata.iter().map(|a| a.alphabet()));
    let local = |i: usize, g: EventId| -> Option<EventId> {
        maps[i].iter().position(|&x| x == g).map(EventId::new)
    };
    let mut dist: HashMap<Vec<u32>, usize> = HashMap::new();
    let mut queue = VecDeque::new();
    let mut combos: Vec<Vec<u32>> = vec![vec![]];
    for a in automata {
        combos = combos
            .iter()
            .flat_map(|c| {
                a.initial().iter().map(move |q| {
                    let mut c = c.clone();
                    c.push(q.as_u32());
                    c
                })
            })
            .collect();
    }
    for c in combos {
        if !dist.contains_key(&c) {
            dist.insert(c.clone(), 0);
            queue.push_back(c);
        }
    }
    let mut r = Reference {
        states: 0,
        transitions: 0,
        depth: 0,
        deadlock: None,
        bad: None,
        uncontrollable: None,
    };
    while let Some(t) = queue.pop_front() {
        let d = dist[&t];
        r.states += 1;
        r.depth = r.depth.max(d);
        if bad(&t) && r.bad.is_none() {
            r.bad = Some(d);
        }
        let mut succ: Vec<Vec<u32>> = Vec::new();
        for g in alphabet.ids() {
            let mut next = vec![t.clone()];
            let mut any = false;
            for (i, a) in automata.iter().enumerate() {
                let Some(le) = local(i, g) else { continue };
                any = true;
                let targets = a.edges_on(StateId::from_u32(t[i]), le);
                next = next
                    .iter()
                    .flat_map(|n| {
                        targets.iter().map(move |x| {
                            let mut n = n.clone();
                            n[i] = x.target.as_u32();
                            n
                        })
                    })
                    .collect();
            }
            if any {
                succ.extend(next);
            }
            // Closed-loop controllability with the first `plants` automata as plants and the
            // others as supervisors.
            if !alphabet.is_controllable(g) {
                let plant_parts: Vec<usize> =
                    (0..plants).filter(|&i| local(i, g).is_some()).collect();
                let enabled = |i: usize| {
                    automata[i].enables(StateId::from_u32(t[i]), local(i, g).expect("in"))
                };
                if !plant_parts.is_empty()
                    && plant_parts.iter().all(|&i| enabled(i))
                    && (plants..automata.len()).any(|i| local(i, g).is_some() && !enabled(i))
                    && r.uncontrollable.is_none()
                {
                    r.uncontrollable = Some(d);
                }
            }
        }
        if succ.is_empty() && r.deadlock.is_none() {
            r.deadlock = Some(d);
        }
        r.transitions += succ.len();
        for n in succ {
            if !dist.contains_key(&n) {
                dist.insert(n.clone(), d + 1);
                queue.push_back(n);
            }
        }
    }
    r
}

/// Replays a counterexample on the component automata: it starts in an initial tuple and every
/// step moves exactly the participants of its event along one of their edges.
fn replay(model: &Composition, automata: &[Automaton], c: &Counterexample) {
    assert_eq!(c.raw_states.len(), c.raw_labels.len() + 1);
    assert_eq!(c.states.len(), c.events.len() + 1);
    assert!(model.initial_states().contains(&c.raw_states[0]));
    for (k, &l) in c.raw_labels.iter().enumerate() {
        let (from, to) = (
            model.decode(c.raw_states[k]),
            model.decode(c.raw_states[k + 1]),
        );
        let name = model.alphabet().name(EventId::from_u32(l));
        assert_eq!(c.events[k], name);
        for (i, a) in automata.iter().enumerate() {
            match a.alphabet().get(name) {
                Some(e) => assert!(
                    a.edges_on(StateId::from_u32(from[i]), e)
                        .iter()
                        .any(|x| x.target.as_u32() == to[i]),
                    "step {k} ({name}) is not a transition of component {i}"
                ),
                None => assert_eq!(from[i], to[i], "component {i} moved on a foreign event"),
            }
        }
    }
}

fn length(v: &Verdict<Counterexample>) -> Option<usize> {
    v.witness().map(|c| c.len())
}

/// What must not depend on the thread count or the visited set.
fn fingerprint(r: &Report) -> String {
    format!(
        "{} {} {} {:?} {:?} {:?} {:?}",
        r.stats.states,
        r.stats.transitions,
        r.stats.depth,
        r.deadlock,
        r.invariants,
        r.nonblocking,
        r.convergence
    )
}

fn check(automata: Vec<Automaton>, plants: usize) {
    let plants = plants.min(automata.len());
    let bad = |t: &[u32]| t.len() >= 2 && t[0] == 1 && t[1] == 0;
    let mut b = CompositionBuilder::new();
    for (i, a) in automata.iter().enumerate() {
        let role = if i < plants {
            Role::Plant
        } else {
            Role::Supervisor
        };
        b = b.automaton(a.clone(), role);
    }
    let model = b.predicate("bad", bad).build().expect("builds");
    let run = |threads: usize, visited: VisitedMode| {
        model
            .checker()
            .config(Config {
                threads,
                visited,
                ..Config::default()
            })
            .invariant(model.controllability())
            .nonblocking()
            .convergence(Vec::new())
            .run()
            .expect("runs")
    };
    let r = run(1, VisitedMode::Auto);
    let want = fingerprint(&r);
    for (threads, mode) in [
        (2, VisitedMode::Auto),
        (4, VisitedMode::Auto),
        (2, VisitedMode::Sparse),
    ] {
        assert_eq!(
            fingerprint(&run(threads, mode)),
            want,
            "{threads} threads, {mode:?}"
        );
    }

    let refr = reference(&automata, &bad, plants);
    assert_eq!(r.stats.states as usize, refr.states);
    assert_eq!(r.stats.transitions as usize, refr.transitions);
    assert_eq!(r.stats.depth, refr.depth);
    assert_eq!(length(&r.deadlock), refr.deadlock);
    assert_eq!(length(r.invariant("bad").unwrap()), refr.bad);
    assert_eq!(
        length(r.invariant("controllability").unwrap()),
        refr.uncontrollable
    );

    let refs: Vec<&Automaton> = automata.iter().collect();
    let product = des::compose::sync(&refs);
    assert_eq!(r.stats.states as usize, product.num_states());
    assert_eq!(r.stats.transitions as usize, product.num_transitions());
    let nb = r.nonblocking.clone().expect("requested");
    let des_nb = des::nonblocking::is_nonblocking(&product);
    assert_eq!(nb.word(), des_nb.word());
    assert_eq!(length(&nb), des_nb.witness().map(|w| w.events.len()));
    let conv = r.convergence.clone().expect("requested");
    assert_eq!(conv.is_violated(), unmarked_cycle(&product));

    for v in [&r.deadlock, &nb, &conv]
        .into_iter()
        .chain(r.invariants.iter().map(|(_, v)| v))
    {
        if let Some(c) = v.witness() {
            replay(&model, &automata, c);
        }
    }
    if let Some(c) = conv.witness() {
        let start = c.loop_start.expect("a lasso");
        assert_eq!(c.raw_states[start], *c.raw_states.last().unwrap());
        assert!(start < c.raw_states.len() - 1);
        for &s in &c.raw_states[start..] {
            assert!(!checker::Model::is_marked(&model, s));
        }
    }
    if let Some(c) = r.deadlock.witness() {
        let mut out = Vec::new();
        checker::Model::successors(&model, *c.raw_states.last().unwrap(), &mut out);
        assert!(out.is_empty());
    }
}

/// Whether the reachable product has a cycle of unmarked states (self-loops included).
fn unmarked_cycle(a: &Automaton) -> bool {
    let n = a.num_states();
    let alive: Vec<bool> = a.states().map(|q| !a.is_marked(q)).collect();
    // 0 = new, 1 = on stack, 2 = done.
    let mut color = vec![0u8; n];
    for root in 0..n {
        if !alive[root] || color[root] != 0 {
            continue;
        }
        let mut stack = vec![(root, 0usize)];
        color[root] = 1;
        while let Some(&mut (q, ref mut k)) = stack.last_mut() {
            let edges = a.edges(StateId::new(q));
            if *k < edges.len() {
                let t = edges[*k].target.index();
                *k += 1;
                if !alive[t] {
                    continue;
                }
                match color[t] {
                    1 => return true,
                    0 => {
                        color[t] = 1;
                        stack.push((t, 0));
                    }
                    _ => {}
                }
            } else {
                color[q] = 2;
                stack.pop();
            }
        }
    }
    false
}

mod common;

fn automata(deterministic: bool) -> impl Strategy<Value = Vec<Automaton>> {
    common::automata(deterministic, 60)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(96))]

    #[test]
    fn deterministic_compositions_agree(a in automata(true), plants in 1usize..4) {
        check(a, plants);
    }

    #[test]
    fn nondeterministic_compositions_agree(a in automata(false), plants in 1usize..4) {
        check(a, plants);
    }
}

#[test]
fn a_budget_ends_with_unknown_and_partial_statistics() {
    let line = checker::families::transfer_line(6);
    let model = Composition::of(&line.iter().collect::<Vec<_>>()).unwrap();
    let r = Checker::new(&model)
        .max_states(Some(100))
        .nonblocking()
        .run()
        .unwrap();
    assert!(!r.stats.complete);
    assert!(r.stats.states <= 200 && r.stats.states > 0);
    assert!(matches!(r.deadlock, Verdict::Unknown(ref m) if m.contains("100")));
    assert!(matches!(r.nonblocking, Some(Verdict::Unknown(_))));
}

#[test]
fn a_memory_budget_ends_with_unknown_before_allocating() {
    // The reference grid's bitmaps (2 MB) exceed a 64 KB budget: the run falls back to the hash
    // set. The budget holds against the process's resident memory (`checker::memory`), which
    // is already more than 64 KB: the run stops before it stores a state, with verdict unknown.
    let grid = checker::families::Grid::reference();
    let r = Checker::new(&grid)
        .config(Config {
            threads: 2,
            memory_budget: 64 << 10,
            ..Config::default()
        })
        .run()
        .unwrap();
    assert!(!r.stats.complete);
    assert!(!r.stats.dense);
    assert_eq!(r.stats.states, 0);
    assert!(
        matches!(r.deadlock, Verdict::Unknown(ref m) if m.contains("memory budget of 65536 bytes")
            && m.contains("MiB resident")),
        "{:?}",
        r.deadlock
    );
}

/// A ring of `n` states over 69 controllable events and one uncontrollable one (more than one
/// mask word), with two or three transitions per state (four with `nondeterministic`) but 22
/// at state 1 (a hub: its transitions are searched, not scanned): large and sparse enough for the composition's sparse table layout (more than 2^16 dense rows,
/// more than 16 of them per transition).
fn sparse_ring(n: usize, nondeterministic: bool) -> Automaton {
    let mut alphabet = Alphabet::new();
    let events: Vec<EventId> = (0..69)
        .map(|i| alphabet.insert(des::Event::controllable(format!("e{i}"))))
        .collect();
    let u = alphabet.insert(des::Event::uncontrollable("u"));
    let mut b = des::AutomatonBuilder::new("ring", alphabet);
    b.add_states(n);
    let q = |i: usize| StateId::new(i % n);
    b.add_initial(q(0));
    for i in 0..n {
        let (a, c) = (i % 69, (i * 7 + 3) % 69);
        b.add_transition(q(i), events[a], q(i + 1));
        if c != a {
            b.add_transition(q(i), events[c], q(i * 13 + 5));
        }
        if i % 5 == 0 {
            b.add_transition(q(i), u, q(i + 2));
        }
        if nondeterministic && i % 3 == 0 {
            b.add_transition(q(i), events[a], q(i + 7));
        }
        if i == 1 {
            for k in (11..69).step_by(3) {
                b.add_transition(q(i), events[k], q(40 * k));
            }
        }
        b.set_marked(q(i), i % 10 == 0);
    }
    b.build()
}

/// A three-state cycle over `e0`, `e1`, `e2` of the ring, disabling `u` outside its state 0.
fn ring_partner() -> Automaton {
    let mut alphabet = Alphabet::new();
    let e: Vec<EventId> = (0..3)
        .map(|i| alphabet.insert(des::Event::controllable(format!("e{i}"))))
        .collect();
    let u = alphabet.insert(des::Event::uncontrollable("u"));
    let mut b = des::AutomatonBuilder::new("partner", alphabet);
    b.add_states(3);
    b.add_initial(StateId::new(0));
    for (i, &x) in e.iter().enumerate() {
        b.add_transition(StateId::new(i), x, StateId::new((i + 1) % 3));
    }
    b.add_transition(StateId::new(0), u, StateId::new(0));
    b.set_marked(StateId::new(0), true);
    b.build()
}

#[test]
fn large_sparse_automata_are_stepped_like_small_dense_ones() {
    for nondeterministic in [false, true] {
        let ring = sparse_ring(1_100, nondeterministic);
        assert!(ring.num_states() * ring.alphabet().len() > 1 << 16);
        assert!(ring.num_states() * ring.alphabet().len() > 16 * ring.num_transitions());
        assert_eq!(ring.is_deterministic(), !nondeterministic);
        assert_eq!(ring.edges(StateId::new(1)).len(), 22);
        // The ring alone, and under its partner (a plant and a supervisor).
        check(vec![ring.clone()], 1);
        check(vec![ring, ring_partner()], 1);
    }
}
