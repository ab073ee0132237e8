//! The power-of-two fast path of `Composition` (grouped event masks and markings, digits read
//! from the packed state, precomputed changes of the packed state) against the general path on
//! the same composition.
//!
//! The general path is forced by appending a component of 3 states without events: the radices
//! are no longer all powers of two, but that component is the highest digit and stays in its
//! state 0, so both compositions pack every tuple to the same integer. For every integer of the
//! index space (reachable or not), the successors (labels, targets and their order), the
//! predecessors and the marking must be identical.

use checker::{Composition, Model};
use des::arbitrary::{Params, automaton};
use des::{Alphabet, Automaton, AutomatonBuilder, EventId, StateId};
use proptest::prelude::*;

/// `a` with unreachable sink states added up to the next power of two (unmarked; half of them
/// marked when `marked` is set, so that markings vary inside a group of digits).
fn padded(a: &Automaton, marked: bool) -> Automaton {
    let n = a.num_states().next_power_of_two();
    let mut b = AutomatonBuilder::new(a.name(), a.alphabet().clone());
    b.add_states(n);
    for q in 0..n {
        let m = if q < a.num_states() {
            a.is_marked(StateId::new(q))
        } else {
            marked && q % 2 == 0
        };
        b.set_marked(StateId::new(q), m);
    }
    for &q in a.initial() {
        b.add_initial(q);
    }
    for (q, e, t) in a.transitions() {
        b.add_transition(q, e, t);
    }
    b.build()
}

/// A component of 3 states with no events, state 0 initial and every state marked.
fn three_states() -> Automaton {
    let mut b = AutomatonBuilder::new("Z", Alphabet::new());
    b.add_states(3);
    b.add_initial(StateId::new(0));
    for q in 0..3 {
        b.set_marked(StateId::new(q), true);
    }
    b.build()
}

/// Compares the two paths on every integer of the power-of-two composition's index space.
fn same_on_every_state(automata: &[Automaton]) -> Result<(), TestCaseError> {
    let refs: Vec<&Automaton> = automata.iter().collect();
    let fast = Composition::of(&refs).expect("composes");
    let z = three_states();
    let mut with_z = refs.clone();
    with_z.push(&z);
    let general = Composition::of(&with_z).expect("composes");
    prop_assert_eq!(fast.initial_states(), general.initial_states());
    let (mut a, mut b) = (Vec::new(), Vec::new());
    let (mut pa, mut pb) = (Vec::new(), Vec::new());
    for s in 0..fast.space() {
        a.clear();
        b.clear();
        fast.successors(s, &mut a);
        general.successors(s, &mut b);
        prop_assert_eq!(&a, &b, "successors of {}", s);
        pa.clear();
        pb.clear();
        prop_assert_eq!(
            fast.predecessors(s, &mut pa),
            general.predecessors(s, &mut pb)
        );
        prop_assert_eq!(&pa, &pb, "predecessors of {}", s);
        prop_assert_eq!(fast.is_marked(s), general.is_marked(s), "marking of {}", s);
        prop_assert_eq!(fast.decode(s), general.decode(s)[..automata.len()].to_vec());
    }
    Ok(())
}

fn compositions(deterministic: bool) -> impl Strategy<Value = Vec<Automaton>> {
    let params = if deterministic {
        Params::deterministic(6, 8)
    } else {
        Params::nondeterministic(6, 8)
    };
    (
        proptest::collection::vec(automaton(params), 2..=6),
        any::<bool>(),
    )
        .prop_map(|(v, marked)| v.iter().map(|a| padded(a, marked)).collect())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]

    /// Deterministic components: successors on the fast path, predecessors on the grouped
    /// masks (with one or several predecessors per participant).
    #[test]
    fn deterministic_compositions(automata in compositions(true)) {
        same_on_every_state(&automata)?;
    }

    /// Nondeterministic components: successors on the general path, predecessors on the
    /// grouped masks with combinations of several predecessors.
    #[test]
    fn nondeterministic_compositions(automata in compositions(false)) {
        same_on_every_state(&automata)?;
    }
}

/// A ring of `n` states on event `a` (state `q` to `q + 1 mod n`), state 0 initial and marked,
/// and `b` a self-loop at the odd states.
fn ring(n: usize) -> Automaton {
    let alphabet = Alphabet::from_events([
        des::Event::controllable("a"),
        des::Event::uncontrollable("b"),
    ]);
    let mut b = AutomatonBuilder::new("ring", alphabet);
    b.add_states(n);
    b.add_initial(StateId::new(0));
    b.set_marked(StateId::new(0), true);
    for q in 0..n {
        b.add_transition(StateId::new(q), EventId::new(0), StateId::new((q + 1) % n));
        if q % 2 == 1 {
            b.add_transition(StateId::new(q), EventId::new(1), StateId::new(q));
        }
    }
    b.build()
}

/// A component wider than one group of digits (2,048 states: 11 bits) between small ones, and
/// the transfer line's components: groups that end early and digits of one state.
#[test]
fn wide_digits_and_one_state_components() {
    let toggle = des::automaton::from_lists(
        "T",
        &[("0", "a", "1"), ("1", "c", "0")],
        &["0"],
        &["0"],
        &["a", "c"],
    );
    let one = des::automaton::from_lists("O", &[("0", "c", "0")], &["0"], &["0"], &["c"]);
    same_on_every_state(&[toggle.clone(), ring(2048), one.clone(), toggle]).unwrap();
    same_on_every_state(&checker::families::transfer_line(4)).unwrap();
    // 64 events (the most of one mask word) and 63.
    for events in [64, 63] {
        let names: Vec<String> = (0..events).map(|i| format!("e{i}")).collect();
        let lists: Vec<(String, &str, String)> = names
            .iter()
            .enumerate()
            .map(|(i, e)| ((i % 4).to_string(), e.as_str(), ((i + 1) % 4).to_string()))
            .collect();
        let lists: Vec<(&str, &str, &str)> = lists
            .iter()
            .map(|(q, e, t)| (q.as_str(), *e, t.as_str()))
            .collect();
        let wide = des::automaton::from_lists("W", &lists, &["0"], &["0"], &[]);
        assert_eq!(wide.alphabet().len(), events);
        let last = des::automaton::from_lists(
            "L",
            &[("0", names[events - 1].as_str(), "1"), ("1", "e0", "0")],
            &["0"],
            &["1"],
            &[],
        );
        same_on_every_state(&[wide, last]).unwrap();
    }
    same_on_every_state(&[one, ring(4)]).unwrap();
}
