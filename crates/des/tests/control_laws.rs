//! Laws of supervisory control on random automata (issue 2: "`supcon` result controllable,
//! nonblocking, contained in the spec"), plus differential checks of `is_nonblocking`,
//! `is_controllable` and `supcon` against small naive references written here from the
//! definitions (MATH.md 3.1-3.4), independent of the code under test.
//!
//! Random automata come from `des::arbitrary`, built size-first. Plants use the whole event pool
//! (five events, `b` and `e` uncontrollable) and specifications a random part of it, so every
//! specification is lifted by a random set of self-loops.

use std::collections::{HashMap, VecDeque};

use des::arbitrary::{Params, automaton};
use des::compose::sync;
use des::control::{is_controllable, supcon};
use des::language::{Lang, is_included, language_equal};
use des::nonblocking::{BlockingWitness, is_nonblocking, nonconflicting};
use des::reach::{is_trim, trim};
use des::{Automaton, AutomatonBuilder, EventId, StateId, Verdict};
use proptest::prelude::*;

const EVENTS: usize = 5;

/// Plants: the whole pool, fairly dense and often marked, so that about half the cases have a
/// nonempty supervisor (measured: 120 of 256, 8.5 states on average; the larger plants below:
/// 137 of 256, 37 states on average).
fn plant() -> impl Strategy<Value = Automaton> {
    automaton(Params {
        full_alphabet: true,
        marked_percent: 50,
        density: 60,
        ..Params::deterministic(EVENTS, 10)
    })
}

/// Specifications: part of the pool, permissive; controllable about half the time.
fn spec() -> impl Strategy<Value = Automaton> {
    automaton(Params {
        marked_percent: 70,
        density: 75,
        ..Params::deterministic(EVENTS, 5)
    })
}

/// Larger plants over six events (`b` and `e` uncontrollable), with specifications over part of
/// them, for the differential check against the plain fixpoint.
fn large_plant() -> impl Strategy<Value = Automaton> {
    automaton(Params {
        full_alphabet: true,
        marked_percent: 50,
        density: 60,
        ..Params::deterministic(6, 30)
    })
}

fn large_spec() -> impl Strategy<Value = Automaton> {
    automaton(Params {
        marked_percent: 70,
        density: 80,
        ..Params::deterministic(6, 8)
    })
}

/// 1024 cases unless `PROPTEST_CASES` says otherwise (the whole file runs in about a second).
fn config() -> ProptestConfig {
    let mut config = ProptestConfig::default();
    if std::env::var_os("PROPTEST_CASES").is_none() {
        config.cases = 1024;
    }
    config
}

/// Deterministic automata that block about half the time.
fn det() -> impl Strategy<Value = Automaton> {
    automaton(Params::deterministic(4, 9))
}

fn nondet() -> impl Strategy<Value = Automaton> {
    automaton(Params::nondeterministic(4, 9))
}

// ---------------------------------------------------------------------------------------------
// Naive references.

/// The states of `a` reachable from `from` (a plain depth-first search).
fn reachable_from(a: &Automaton, from: &[StateId]) -> Vec<bool> {
    let mut seen = vec![false; a.num_states()];
    let mut stack = from.to_vec();
    while let Some(q) = stack.pop() {
        if !std::mem::replace(&mut seen[q.index()], true) {
            stack.extend(a.edges(q).iter().map(|x| x.target));
        }
    }
    seen
}

/// Blocking states by the definition: accessible, and no marked state reachable from it.
fn naive_blocking(a: &Automaton) -> Vec<bool> {
    let acc = reachable_from(a, a.initial());
    a.states()
        .map(|q| {
            acc[q.index()]
                && !reachable_from(a, &[q])
                    .iter()
                    .zip(a.marking())
                    .any(|(&r, &m)| r && m)
        })
        .collect()
}

/// The fewest events from an initial state to a state in `target`.
fn distance_to(a: &Automaton, target: &[bool]) -> Option<usize> {
    let mut dist = vec![usize::MAX; a.num_states()];
    let mut queue = VecDeque::new();
    for &q in a.initial() {
        dist[q.index()] = 0;
        queue.push_back(q);
    }
    while let Some(q) = queue.pop_front() {
        if target[q.index()] {
            return Some(dist[q.index()]);
        }
        for x in a.edges(q) {
            if dist[x.target.index()] == usize::MAX {
                dist[x.target.index()] = dist[q.index()] + 1;
                queue.push_back(x.target);
            }
        }
    }
    None
}

/// The state of `a` with this label.
fn by_label(a: &Automaton, label: &str) -> StateId {
    a.states()
        .find(|&q| a.state_label(q) == label)
        .unwrap_or_else(|| panic!("no state labelled {label}"))
}

/// Checks that a blocking witness is a path of `a` from an initial state to a blocking state
/// (by the naive definition) and as short as possible.
fn check_blocking_witness(a: &Automaton, w: &BlockingWitness) -> Result<(), TestCaseError> {
    let blocking = naive_blocking(a);
    prop_assert_eq!(w.states.len(), w.events.len() + 1);
    let path: Vec<StateId> = w.states.iter().map(|l| by_label(a, l)).collect();
    prop_assert!(a.is_initial(path[0]));
    for (i, e) in w.events.iter().enumerate() {
        let e = a.alphabet().get(e).expect("witness events are events of a");
        prop_assert!(
            a.edges_on(path[i], e)
                .iter()
                .any(|x| x.target == path[i + 1])
        );
    }
    prop_assert!(blocking[path[w.events.len()].index()]);
    prop_assert_eq!(Some(w.events.len()), distance_to(a, &blocking));
    Ok(())
}

/// Runs `word` on the specification lifted to the plant's alphabet: events the specification
/// does not know leave it where it is.
fn run_lifted<S: AsRef<str>>(spec: &Automaton, word: &[S]) -> Option<StateId> {
    let mut h = spec.initial_state()?;
    for e in word {
        if let Some(se) = spec.alphabet().get(e.as_ref()) {
            h = spec.successor(h, se)?;
        }
    }
    Some(h)
}

/// The closed loop of plant and lifted specification as explicit pairs, in breadth-first order:
/// `(pairs, transitions (x, plant event, y))`.
type Pairs = Vec<(StateId, StateId)>;
fn closed_loop(plant: &Automaton, spec: &Automaton) -> (Pairs, Vec<(usize, EventId, usize)>) {
    let mut pairs = Vec::new();
    let mut index = HashMap::new();
    let mut transitions = Vec::new();
    let (Some(g0), Some(h0)) = (plant.initial_state(), spec.initial_state()) else {
        return (pairs, transitions);
    };
    pairs.push((g0, h0));
    index.insert((g0, h0), 0);
    let mut x = 0;
    while x < pairs.len() {
        let (g, h) = pairs[x];
        for edge in plant.edges(g) {
            let name = plant.alphabet().name(edge.event);
            let next = match spec.alphabet().get(name) {
                Some(se) => spec.successor(h, se),
                None => Some(h),
            };
            if let Some(h2) = next {
                let key = (edge.target, h2);
                let y = *index.entry(key).or_insert_with(|| {
                    pairs.push(key);
                    pairs.len() - 1
                });
                transitions.push((x, edge.event, y));
            }
        }
        x += 1;
    }
    (pairs, transitions)
}

/// The length of a shortest violating string by the definition, `None` when there is none: a
/// violation is a reachable pair where the plant enables an uncontrollable event that the lifted
/// specification disables.
fn naive_controllability(plant: &Automaton, spec: &Automaton) -> Option<usize> {
    let (pairs, transitions) = closed_loop(plant, spec);
    let mut depth = vec![usize::MAX; pairs.len()];
    if !pairs.is_empty() {
        depth[0] = 0;
    }
    // Pairs are in breadth-first order, so depths settle in one pass.
    for &(x, _, y) in &transitions {
        if depth[y] == usize::MAX {
            depth[y] = depth[x] + 1;
        }
    }
    let mut best = None;
    for (x, &(g, h)) in pairs.iter().enumerate() {
        let bad = plant.edges(g).iter().any(|edge| {
            let name = plant.alphabet().name(edge.event);
            !plant.alphabet().is_controllable(edge.event)
                && spec
                    .alphabet()
                    .get(name)
                    .is_some_and(|se| spec.successor(h, se).is_none())
        });
        if bad {
            best = Some(best.map_or(depth[x], |b: usize| b.min(depth[x])));
        }
    }
    best
}

/// `supcon` by the plain fixpoint of MATH.md 3.3, without worklists: remove every pair with a
/// disabled uncontrollable event or an uncontrollable edge into a removed pair, remove what is
/// not accessible or not coaccessible, repeat until nothing changes.
fn naive_supcon(plant: &Automaton, spec: &Automaton) -> Automaton {
    let (pairs, transitions) = closed_loop(plant, spec);
    let n = pairs.len();
    let marked: Vec<bool> = pairs
        .iter()
        .map(|&(g, h)| plant.is_marked(g) && spec.is_marked(h))
        .collect();
    let mut alive = vec![true; n];
    loop {
        let mut changed = false;
        for x in 0..n {
            if !alive[x] {
                continue;
            }
            let (g, _) = pairs[x];
            let ok = plant.edges(g).iter().all(|edge| {
                plant.alphabet().is_controllable(edge.event)
                    || transitions
                        .iter()
                        .any(|&(s, e, t)| s == x && e == edge.event && alive[t])
            });
            if !ok {
                alive[x] = false;
                changed = true;
            }
        }
        let mut acc = vec![false; n];
        if n > 0 && alive[0] {
            acc[0] = true;
        }
        let mut co: Vec<bool> = (0..n).map(|x| alive[x] && marked[x]).collect();
        let mut grew = true;
        while grew {
            grew = false;
            for &(s, _, t) in &transitions {
                if alive[s] && alive[t] {
                    if acc[s] && !acc[t] {
                        acc[t] = true;
                        grew = true;
                    }
                    if co[t] && !co[s] {
                        co[s] = true;
                        grew = true;
                    }
                }
            }
        }
        for x in 0..n {
            if alive[x] && !(acc[x] && co[x]) {
                alive[x] = false;
                changed = true;
            }
        }
        if !changed {
            break;
        }
    }
    let mut b = AutomatonBuilder::new("naive", plant.alphabet().clone());
    let ids: Vec<Option<StateId>> = (0..n)
        .map(|x| alive[x].then(|| b.add_state(None)))
        .collect();
    for x in 0..n {
        if let Some(q) = ids[x] {
            b.set_marked(q, marked[x]);
        }
    }
    if let Some(Some(q0)) = ids.first() {
        b.add_initial(*q0);
    }
    for &(s, e, t) in &transitions {
        if let (Some(p), Some(q)) = (ids[s], ids[t]) {
            b.add_transition(p, e, q);
        }
    }
    b.build()
}

// ---------------------------------------------------------------------------------------------
// Laws.

proptest! {
    #![proptest_config(config())]

    /// Issue 2: the supervisor is controllable, nonblocking, trim, deterministic, and its marked
    /// language is contained in the plant's and the (lifted) specification's.
    #[test]
    fn supcon_is_a_nonblocking_controllable_sublanguage(g in plant(), h in spec()) {
        let s = supcon(&g, &h).expect("deterministic, spec alphabet inside the plant's");
        prop_assert!(is_controllable(&g, &s).expect("valid").holds());
        prop_assert!(is_nonblocking(&s).holds());
        prop_assert!(is_trim(&s));
        prop_assert!(s.num_states() == 0 || s.is_deterministic());
        prop_assert_eq!(s.alphabet(), g.alphabet());
        let target = sync(&[&g, &h]);
        prop_assert!(is_included(&s, &target, Lang::Marked).holds());
        prop_assert!(is_included(&s, &g, Lang::Generated).holds());
        // Lemma 1's realisation: the closed loop S || G is nonblocking.
        prop_assert!(nonconflicting(&[&s, &g]).holds());
    }

    /// `supcon` agrees exactly (same pairs kept) with the plain fixpoint.
    #[test]
    fn supcon_agrees_with_the_plain_fixpoint(g in plant(), h in spec()) {
        let s = supcon(&g, &h).expect("valid");
        let r = naive_supcon(&g, &h);
        prop_assert_eq!(s.num_states(), r.num_states());
        prop_assert_eq!(s.num_transitions(), r.num_transitions());
        prop_assert!(language_equal(&s, &r, Lang::Marked).holds());
        prop_assert!(language_equal(&s, &r, Lang::Generated).holds());
    }

    /// The same on larger plants.
    #[test]
    fn supcon_agrees_with_the_plain_fixpoint_on_larger_plants(
        g in large_plant(),
        h in large_spec(),
    ) {
        let s = supcon(&g, &h).expect("valid");
        let r = naive_supcon(&g, &h);
        prop_assert_eq!(s.num_states(), r.num_states());
        prop_assert_eq!(s.num_transitions(), r.num_transitions());
        prop_assert!(language_equal(&s, &r, Lang::Marked).holds());
        prop_assert!(is_controllable(&g, &s).expect("valid").holds());
    }

    /// `supcon` is idempotent, and a supervisor is its own supervisor.
    #[test]
    fn supcon_is_idempotent(g in plant(), h in spec()) {
        let s = supcon(&g, &h).expect("valid");
        let s2 = supcon(&g, &s).expect("valid");
        prop_assert!(language_equal(&s, &s2, Lang::Marked).holds());
        prop_assert_eq!(s.num_states(), s2.num_states());
        prop_assert_eq!(s.num_transitions(), s2.num_transitions());
    }

    /// Supremality where it can be seen directly: `supcon` returns all of
    /// `K = Lm(G) ∩ Lm(H)` exactly when `K` (as the trim closed loop) is controllable.
    #[test]
    fn supcon_keeps_a_controllable_target_whole(g in plant(), h in spec()) {
        let s = supcon(&g, &h).expect("valid");
        let k = trim(&sync(&[&g, &h]));
        let whole = language_equal(&s, &k, Lang::Marked).holds();
        prop_assert_eq!(whole, is_controllable(&g, &k).expect("valid").holds());
    }

    /// Modular supervisors (MATH.md 3.4, the setting of the paper's Lemma 2): when the
    /// supervisors of two specifications are nonconflicting, their conjunction is the supervisor
    /// of the conjoined specification.
    #[test]
    fn nonconflicting_supervisors_conjoin(g in plant(), h1 in spec(), h2 in spec()) {
        let s1 = supcon(&g, &h1).expect("valid");
        let s2 = supcon(&g, &h2).expect("valid");
        let both = supcon(&g, &sync(&[&h1, &h2])).expect("valid");
        let conj = sync(&[&s1, &s2]);
        prop_assert!(is_included(&both, &conj, Lang::Marked).holds());
        if nonconflicting(&[&s1, &s2]).holds() {
            prop_assert!(language_equal(&both, &conj, Lang::Marked).holds());
        }
    }

    /// `is_controllable` agrees with the definition, and its witness is valid and shortest.
    #[test]
    fn is_controllable_agrees_with_the_definition(g in plant(), h in spec()) {
        let v = is_controllable(&g, &h).expect("valid");
        let naive = naive_controllability(&g, &h);
        prop_assert_eq!(v.holds(), naive.is_none());
        if let Some(w) = v.witness() {
            prop_assert_eq!(Some(w.string.len()), naive);
            let q = g.run_names(&w.string).expect("s is in L(G)");
            let sigma = g.alphabet().get(&w.event).expect("a plant event");
            prop_assert!(!g.alphabet().is_controllable(sigma));
            prop_assert!(g.enables(q, sigma));
            prop_assert_eq!(&w.plant_state, &g.state_label(q));
            let p = run_lifted(&h, &w.string).expect("s is in L(H)");
            prop_assert_eq!(&w.spec_state, &h.state_label(p));
            let mut longer = w.string.clone();
            longer.push(w.event.clone());
            prop_assert!(run_lifted(&h, &longer).is_none());
        }
        prop_assert!(is_controllable(&g, &g).expect("valid").holds());
    }

    /// `is_nonblocking` agrees with the definition on nondeterministic automata, with a valid
    /// shortest witness.
    #[test]
    fn is_nonblocking_agrees_with_the_definition(a in nondet()) {
        let v = is_nonblocking(&a);
        let blocking = naive_blocking(&a);
        prop_assert_eq!(v.holds(), !blocking.iter().any(|&b| b));
        if let Some(w) = v.witness() {
            check_blocking_witness(&a, w)?;
        }
    }

    /// The same on deterministic automata.
    #[test]
    fn is_nonblocking_agrees_on_deterministic_automata(a in det()) {
        let v = is_nonblocking(&a);
        prop_assert_eq!(v.holds(), !naive_blocking(&a).iter().any(|&b| b));
        if let Some(w) = v.witness() {
            check_blocking_witness(&a, w)?;
        }
    }

    /// `nonconflicting` is nonblocking of the composition, with a witness in it.
    #[test]
    fn nonconflicting_is_nonblocking_of_the_composition(a in nondet(), b in nondet()) {
        let v = nonconflicting(&[&a, &b]);
        let c = sync(&[&a, &b]);
        prop_assert_eq!(v.holds(), is_nonblocking(&c).holds());
        if let Verdict::Violated(w) = &v {
            let blocking = naive_blocking(&c);
            prop_assert_eq!(Some(w.events.len()), distance_to(&c, &blocking));
            // Component labels: the path replays in each operand.
            let (pa, pb): (Vec<&str>, Vec<&str>) = w
                .states
                .iter()
                .map(|l| l.split_once('|').expect("a pair label"))
                .unzip();
            for (op, path) in [(&a, pa), (&b, pb)] {
                prop_assert!(op.is_initial(by_label(op, path[0])));
                for (i, e) in w.events.iter().enumerate() {
                    let (p, q) = (by_label(op, path[i]), by_label(op, path[i + 1]));
                    match op.alphabet().get(e) {
                        Some(e) => prop_assert!(op.edges_on(p, e).iter().any(|x| x.target == q)),
                        None => prop_assert_eq!(p, q),
                    }
                }
            }
        }
    }
}
