//! Controllability and `supcon`, the supremal controllable nonblocking sublanguage: the
//! supervisor existence result the paper uses as its Lemma 1 (after Kumar & Garg 1995), computed
//! as in Cassandras & Lafortune 2008, sections 3.4-3.5, Wonham's TCT `supcon` and libFAUDES
//! `SupCon` / `IsControllable` (MATH.md 3.1-3.3, DESIGN.md section 3).
//!
//! Lemma 1 says a nonblocking supervisor `S` with `Lm(S || A) = K` exists when
//! `∅ ≠ K = pr(K) ∩ Lm(A)` and `K` is *controllable*: `pr(K) E_uc ∩ L(A) ⊆ pr(K)`, with the
//! prefix closure `pr(K)` (MATH.md 3.1: the paper's "for all s in K" is only right for closed `K`).
//! [`is_controllable`] decides that condition with a shortest witness, and [`supcon`] computes the
//! largest `K` that satisfies it inside a specification.
//!
//! ## Conventions
//! - **Events are matched by name.** The uncontrollable events are the plant's (`E_uc` of the
//!   plant's alphabet); the specification's flags are ignored.
//! - **Lifting.** A plant event missing from the specification's alphabet is not constrained by
//!   it: the specification is read as if it had a self-loop on that event at every state (its
//!   inverse projection to the plant's alphabet, libFAUDES `InvProject`). This is exactly
//!   `sync(plant, spec)`.
//! - **Specification-only events are an error** ([`DesError::Invalid`]): the plant can never
//!   generate them, so such an event is almost always a misspelling; libFAUDES likewise refuses
//!   alphabets that do not match after lifting.
//! - Plant and specification must be deterministic ([`DesError::NotDeterministic`]). An automaton
//!   without an initial state generates the empty language and is accepted: the empty
//!   specification is controllable, and `supcon` with an empty plant or specification is empty.

use serde::Serialize;

use crate::automaton::{Automaton, AutomatonBuilder, Edge};
use crate::compose::{ComposeOptions, sync_with};
use crate::error::{DesError, Result};
use crate::id::{EventId, StateId};
use crate::verdict::Verdict;

/// How a specification fails to be controllable: after the string `string`, which both the plant
/// and the specification generate, the plant can do the uncontrollable `event`, and the
/// specification does not allow it.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct ControllabilityWitness {
    /// A shortest string `s` of `pr(K) ∩ L(G)` that has an uncontrollable continuation outside
    /// `pr(K)`, by event names.
    pub string: Vec<String>,
    /// The uncontrollable event `sigma` with `s sigma ∈ L(G) \ pr(K)`.
    pub event: String,
    /// The label of the plant state reached by `s`.
    pub plant_state: String,
    /// The label of the specification state reached by `s`.
    pub spec_state: String,
}

impl std::fmt::Display for ControllabilityWitness {
    /// Prints `after 's1 f1 s1' the plant (at W|I) can do the uncontrollable 'f1', which the
    /// specification (at F) disables`.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.string.is_empty() {
            write!(f, "initially")?;
        } else {
            write!(f, "after '{}'", self.string.join(" "))?;
        }
        write!(
            f,
            " the plant (at {}) can do the uncontrollable '{}', which the specification (at {}) \
             disables",
            self.plant_state, self.event, self.spec_state
        )
    }
}

/// Whether the generated language of `spec` is controllable with respect to `L(plant)` and the
/// plant's uncontrollable events: `L(H) E_uc ∩ L(G) ⊆ L(H)`, with `H` lifted to the plant's
/// alphabet (see the module doc).
///
/// This is libFAUDES `IsControllable` semantics: the specification's *generated* language stands
/// for `pr(K)`. For `K = Lm(H)` with a specification that is not trim, pass
/// [`crate::reach::trim`]`(spec)` so that `L(H) = pr(Lm(H))`.
///
/// When violated, the witness is a shortest string `s` (fewest events) after which the plant can
/// do an uncontrollable event the specification disables; among strings of that length, the one
/// found first in breadth-first order (events in the plant's alphabet order).
///
/// # Errors
/// [`DesError::NotDeterministic`] when plant or specification is nondeterministic,
/// [`DesError::Invalid`] when the specification has an event the plant does not.
pub fn is_controllable(
    plant: &Automaton,
    spec: &Automaton,
) -> Result<Verdict<ControllabilityWitness>> {
    let Some(closed) = Closed::new(plant, spec, &ComposeOptions::default())? else {
        return Ok(Verdict::Holds);
    };
    let uc = uncontrollable(plant);
    for &x in &closed.order {
        let g = closed.plant_state[x.index()];
        if let Some(sigma) = disabled_uncontrollable(plant.edges(g), closed.product.edges(x), &uc) {
            return Ok(Verdict::Violated(ControllabilityWitness {
                string: closed.path_to(x, plant),
                event: plant.alphabet().name(sigma).to_string(),
                plant_state: plant.state_label(g),
                spec_state: spec.state_label(closed.spec_state[x.index()]),
            }));
        }
    }
    Ok(Verdict::Holds)
}

/// The supervisor for `Lm(plant) ∩ Lm(spec)`: a trim deterministic automaton whose marked
/// language is the supremal controllable sublanguage `supC(Lm(G) ∩ Lm(H))` (with respect to
/// `L(G)` and the plant's uncontrollable events) and whose generated language is its prefix
/// closure, so it is nonblocking.
///
/// The result's alphabet is the plant's, with the plant's flags; its states are anonymous. When
/// no nonblocking supervisor exists (the supremal sublanguage is empty) the result has no states
/// and no initial state. See [`supcon_with`] for state names and a state budget.
///
/// # Errors
/// As [`is_controllable`].
pub fn supcon(plant: &Automaton, spec: &Automaton) -> Result<Automaton> {
    supcon_with(plant, spec, &ComposeOptions::default())
}

/// [`supcon`] with options for the product of plant and specification: `name_states` names each
/// state of the result `g|h` after its plant and specification states, and `max_states` bounds
/// the product ([`DesError::TooLarge`] beyond it).
///
/// The algorithm is the fixpoint of MATH.md 3.3 in its worklist form: in the product, a state
/// where the plant enables an uncontrollable event that the product lacks is removed, and every
/// removal is propagated backwards along uncontrollable transitions (their sources become bad in
/// turn, libFAUDES `TraverseUncontrollableBackwards`); then the states that can no longer reach a
/// marked state are removed the same way, until nothing changes; last, the part reachable from
/// the initial state is kept. Each wave costs `O(states + transitions)`.
pub fn supcon_with(
    plant: &Automaton,
    spec: &Automaton,
    options: &ComposeOptions,
) -> Result<Automaton> {
    let name = format!("supcon({},{})", plant.name(), spec.name());
    let Some(closed) = Closed::new(plant, spec, options)? else {
        return Ok(AutomatonBuilder::new(name, plant.alphabet().clone()).build());
    };
    let product = &closed.product;
    let n = product.num_states();
    let uc = uncontrollable(plant);
    let rev = product.reverse();

    let mut alive = vec![true; n];
    let mut removed: Vec<StateId> = Vec::new();
    for x in product.states() {
        let g = closed.plant_state[x.index()];
        if disabled_uncontrollable(plant.edges(g), product.edges(x), &uc).is_some() {
            alive[x.index()] = false;
            removed.push(x);
        }
    }
    let mut coaccessible = vec![false; n];
    let mut stack: Vec<StateId> = Vec::new();
    loop {
        // A state with an uncontrollable transition into a removed state would have to disable
        // it, which it cannot: it goes too.
        while let Some(x) = removed.pop() {
            for inc in rev.incoming(x) {
                let y = inc.target;
                if uc[inc.event.index()] && alive[y.index()] {
                    alive[y.index()] = false;
                    removed.push(y);
                }
            }
        }
        // Coaccessibility within the surviving states.
        coaccessible.iter_mut().for_each(|c| *c = false);
        for x in product.marked_states() {
            if alive[x.index()] {
                coaccessible[x.index()] = true;
                stack.push(x);
            }
        }
        while let Some(x) = stack.pop() {
            for inc in rev.incoming(x) {
                let y = inc.target.index();
                if alive[y] && !coaccessible[y] {
                    coaccessible[y] = true;
                    stack.push(inc.target);
                }
            }
        }
        for x in product.states() {
            if alive[x.index()] && !coaccessible[x.index()] {
                alive[x.index()] = false;
                removed.push(x);
            }
        }
        if removed.is_empty() {
            break;
        }
    }

    // Keep what the initial state still reaches: removals can cut states off, and a cut-off
    // state cannot make a reachable one bad (its predecessors are cut off too).
    let mut keep = vec![false; n];
    for &q in product.initial() {
        if alive[q.index()] && !keep[q.index()] {
            keep[q.index()] = true;
            stack.push(q);
        }
    }
    while let Some(x) = stack.pop() {
        for e in product.edges(x) {
            let t = e.target.index();
            if alive[t] && !keep[t] {
                keep[t] = true;
                stack.push(e.target);
            }
        }
    }
    let (result, _) = product.restrict(&keep);
    Ok(result.with_flags_from(plant.alphabet()).with_name(name))
}

/// The uncontrollable events of the plant, as a mask over its event ids.
fn uncontrollable(plant: &Automaton) -> Vec<bool> {
    plant
        .alphabet()
        .ids()
        .map(|e| !plant.alphabet().is_controllable(e))
        .collect()
}

/// The first uncontrollable event the plant enables (`plant_edges`, from a deterministic plant)
/// that the product state (`product_edges`, a subset by event) lacks. Both lists are sorted by
/// event and use the plant's event ids.
fn disabled_uncontrollable(
    plant_edges: &[Edge],
    product_edges: &[Edge],
    uc: &[bool],
) -> Option<EventId> {
    let mut j = 0;
    for p in plant_edges {
        while j < product_edges.len() && product_edges[j].event < p.event {
            j += 1;
        }
        let present = j < product_edges.len() && product_edges[j].event == p.event;
        if !present && uc[p.event.index()] {
            return Some(p.event);
        }
    }
    None
}

/// The closed loop `plant || spec` with, for each of its states, the plant and specification
/// states it pairs, and a breadth-first tree from the initial state.
struct Closed {
    product: Automaton,
    plant_state: Vec<StateId>,
    spec_state: Vec<StateId>,
    /// `(parent, event)` on a shortest path from the initial state (the root has no event).
    parent: Vec<(StateId, Option<EventId>)>,
    /// The states in breadth-first order (nondecreasing distance from the initial state).
    order: Vec<StateId>,
}

impl Closed {
    /// Checks the arguments and builds the closed loop; `None` when either generates the empty
    /// language.
    fn new(plant: &Automaton, spec: &Automaton, options: &ComposeOptions) -> Result<Option<Self>> {
        for e in spec.alphabet().names() {
            if !plant.alphabet().contains(e) {
                return Err(DesError::Invalid(format!(
                    "event '{e}' of specification '{}' is not an event of plant '{}': the \
                     specification's alphabet must be part of the plant's",
                    spec.name(),
                    plant.name()
                )));
            }
        }
        let plant_empty = plant.initial().is_empty();
        let spec_empty = spec.initial().is_empty();
        if !plant_empty {
            plant.require_deterministic()?;
        }
        if !spec_empty {
            spec.require_deterministic()?;
        }
        if plant_empty || spec_empty {
            return Ok(None);
        }
        let product = sync_with(&[plant, spec], options)?;
        // `Alphabet::union` lists the plant's events first, in order, and the spec adds none:
        // product event ids are the plant's.
        debug_assert!(
            plant
                .alphabet()
                .names()
                .eq(product.alphabet().names().take(plant.alphabet().len()))
                && product.alphabet().len() == plant.alphabet().len()
        );
        let spec_ids: Vec<Option<EventId>> = plant
            .alphabet()
            .names()
            .map(|e| spec.alphabet().get(e))
            .collect();

        let n = product.num_states();
        let unset = StateId::from_u32(u32::MAX);
        let mut plant_state = vec![unset; n];
        let mut spec_state = vec![unset; n];
        let mut parent = vec![(unset, None); n];
        let mut order = Vec::with_capacity(n);
        // Invariants of `sync` on deterministic operands, checked above: one initial tuple, and
        // every closed-loop transition is a plant transition and (when the spec has the event) a
        // spec transition.
        const INVARIANT: &str = "sync of deterministic operands";
        let x0 = product.initial_state().expect(INVARIANT);
        let g0 = plant.initial_state().expect(INVARIANT);
        let h0 = spec.initial_state().expect(INVARIANT);
        plant_state[x0.index()] = g0;
        spec_state[x0.index()] = h0;
        parent[x0.index()] = (x0, None);
        order.push(x0);
        let mut head = 0;
        while head < order.len() {
            let x = order[head];
            head += 1;
            let (g, h) = (plant_state[x.index()], spec_state[x.index()]);
            for edge in product.edges(x) {
                let y = edge.target;
                if plant_state[y.index()] != unset {
                    continue;
                }
                let gy = plant.successor(g, edge.event).expect(INVARIANT);
                let hy = match spec_ids[edge.event.index()] {
                    Some(se) => spec.successor(h, se).expect(INVARIANT),
                    None => h,
                };
                plant_state[y.index()] = gy;
                spec_state[y.index()] = hy;
                parent[y.index()] = (x, Some(edge.event));
                order.push(y);
            }
        }
        Ok(Some(Closed {
            product,
            plant_state,
            spec_state,
            parent,
            order,
        }))
    }

    /// The events of the breadth-first path from the initial state to `x`, by (plant) name.
    fn path_to(&self, mut x: StateId, plant: &Automaton) -> Vec<String> {
        let mut events = Vec::new();
        while let (p, Some(e)) = self.parent[x.index()] {
            events.push(plant.alphabet().name(e).to_string());
            x = p;
        }
        events.reverse();
        events
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::automaton::from_lists;
    use crate::compose::sync;
    use crate::nonblocking::is_nonblocking;
    use crate::reach::is_trim;

    fn machine(i: u32) -> Automaton {
        let (s, f) = (format!("s{i}"), format!("f{i}"));
        from_lists(
            &format!("M{i}"),
            &[("I", &s, "W"), ("W", &f, "I")],
            &["I"],
            &["I"],
            &[s.as_str()],
        )
    }

    /// The small factory: two machines in a row, a one-slot buffer between them.
    fn factory() -> (Automaton, Automaton) {
        let named = ComposeOptions {
            name_states: true,
            max_states: None,
        };
        let plant = sync_with(&[&machine(1), &machine(2)], &named)
            .expect("no budget")
            .with_name("factory");
        let buffer = from_lists(
            "buffer",
            &[("E", "f1", "F"), ("F", "s2", "E")],
            &["E"],
            &["E"],
            &["s2"],
        );
        (plant, buffer)
    }

    #[test]
    fn small_factory_supervisor_has_six_states_and_eight_transitions() {
        let (plant, buffer) = factory();
        let named = ComposeOptions {
            name_states: true,
            max_states: None,
        };
        let s = supcon_with(&plant, &buffer, &named).expect("valid input");
        assert_eq!(s.num_states(), 6);
        assert_eq!(s.num_transitions(), 8);
        assert_eq!(s.num_marked(), 1);
        assert!(is_trim(&s) && s.is_deterministic());
        assert_eq!(s.alphabet(), plant.alphabet());
        assert!(is_nonblocking(&s).holds());
        assert!(is_controllable(&plant, &s).expect("valid input").holds());
        // The supervisor forbids starting M1 while the buffer is full.
        let full = s.run_names(&["s1", "f1"]).expect("M1 may fill the buffer");
        assert_eq!(s.state_name(full), Some("I|I|F"));
        assert!(s.run_names(&["s1", "f1", "s1"]).is_none());
        assert!(s.run_names(&["s1", "f1", "s2", "s1", "f1"]).is_some());
        let mut states: Vec<&str> = s.states().filter_map(|q| s.state_name(q)).collect();
        states.sort_unstable();
        assert_eq!(
            states,
            ["I|I|E", "I|I|F", "I|W|E", "I|W|F", "W|I|E", "W|W|E"]
        );
    }

    #[test]
    fn small_factory_buffer_is_not_controllable() {
        let (plant, buffer) = factory();
        let v = is_controllable(&plant, &buffer).expect("valid input");
        let w = v
            .witness()
            .expect("the buffer would have to stop M1 finishing");
        assert_eq!(w.string, ["s1", "f1", "s1"]);
        assert_eq!(w.event, "f1");
        assert_eq!(w.plant_state, "W|I");
        assert_eq!(w.spec_state, "F");
        assert_eq!(
            w.to_string(),
            "after 's1 f1 s1' the plant (at W|I) can do the uncontrollable 'f1', which the \
             specification (at F) disables"
        );
    }

    #[test]
    fn the_plant_itself_is_controllable_and_its_own_supervisor() {
        let (plant, _) = factory();
        assert!(is_controllable(&plant, &plant).expect("valid").holds());
        let s = supcon(&plant, &plant).expect("valid");
        assert_eq!(s.num_states(), plant.num_states());
        assert_eq!(s.num_transitions(), plant.num_transitions());
    }

    #[test]
    fn a_specification_over_fewer_events_is_lifted() {
        // Forbid f2 altogether: since f2 is uncontrollable, M2 must never start.
        let (plant, _) = factory();
        // One state and no transitions over {f2}; the spec calls f2 controllable, which is ignored.
        let no_f2 = from_lists("no_f2", &[], &["x"], &["x"], &["f2"]);
        let w = is_controllable(&plant, &no_f2)
            .expect("valid")
            .witness()
            .cloned()
            .expect("s2 then f2");
        assert_eq!(w.string, ["s2"]);
        assert_eq!(w.event, "f2");
        let s = supcon(&plant, &no_f2).expect("valid");
        // M1 cycles freely, M2 stays idle.
        assert_eq!((s.num_states(), s.num_transitions()), (2, 2));
        assert!(s.run_names(&["s1", "f1", "s1"]).is_some());
        assert!(s.run_names(&["s2"]).is_none());
    }

    #[test]
    fn no_nonblocking_supervisor_gives_the_empty_automaton() {
        // The plant can always escape to the trap T by the uncontrollable u; T is unmarked.
        let plant = from_lists(
            "P",
            &[("0", "c", "1"), ("1", "d", "0"), ("0", "u", "T")],
            &["0"],
            &["1"],
            &["c", "d"],
        );
        let s = supcon(&plant, &plant).expect("valid");
        assert_eq!(s.num_states(), 0);
        assert!(s.initial().is_empty());
        assert_eq!(s.alphabet(), plant.alphabet());
        // The trap is harmless once it is marked: then the plant is its own supervisor.
        let plant = from_lists(
            "P",
            &[("0", "c", "1"), ("1", "d", "0"), ("0", "u", "T")],
            &["0"],
            &["1", "T"],
            &["c", "d"],
        );
        let s = supcon(&plant, &plant).expect("valid");
        assert_eq!((s.num_states(), s.num_transitions()), (3, 3));
    }

    #[test]
    fn uncontrollable_removal_propagates_backwards() {
        // 0 -c-> 1 -u-> 2 -u-> 3, and the spec forbids the second u (after c u, only c).
        let plant = from_lists(
            "P",
            &[
                ("0", "c", "1"),
                ("1", "u", "2"),
                ("2", "u", "3"),
                ("0", "d", "4"),
            ],
            &["0"],
            &["0", "1", "2", "3", "4"],
            &["c", "d"],
        );
        let spec = from_lists(
            "K",
            &[("a", "c", "b"), ("b", "u", "e"), ("a", "d", "a")],
            &["a"],
            &["a", "b", "e"],
            &[],
        );
        let w = is_controllable(&plant, &spec)
            .expect("valid")
            .witness()
            .cloned()
            .expect("c u then u");
        assert_eq!(
            (w.string.clone(), w.event.as_str()),
            (vec!["c".into(), "u".into()], "u")
        );
        let s = supcon(&plant, &spec).expect("valid");
        // States 2 and (via u) 1 go; 0 survives by disabling c.
        assert_eq!((s.num_states(), s.num_transitions()), (2, 1));
        assert!(s.run_names(&["d"]).is_some());
        assert!(s.run_names(&["c"]).is_none());
        assert!(is_controllable(&plant, &s).expect("valid").holds());
    }

    #[test]
    fn a_blocking_cycle_is_cut_by_the_fixpoint() {
        // After c the plant can loop on u forever without reaching a mark; disabling c is the
        // only remedy. The spec allows everything.
        let plant = from_lists(
            "P",
            &[
                ("0", "c", "1"),
                ("1", "u", "1"),
                ("0", "d", "2"),
                ("2", "e", "0"),
            ],
            &["0"],
            &["2"],
            &["c", "d", "e"],
        );
        let s = supcon(&plant, &plant).expect("valid");
        assert_eq!((s.num_states(), s.num_transitions()), (2, 2));
        assert!(is_nonblocking(&s).holds());
        assert!(s.run_names(&["c"]).is_none());
    }

    #[test]
    fn spec_only_events_are_rejected() {
        let (plant, _) = factory();
        let typo = from_lists("typo", &[("0", "f_1", "0")], &["0"], &["0"], &[]);
        let err = is_controllable(&plant, &typo).expect_err("f_1 is not a plant event");
        assert_eq!(
            err.to_string(),
            "event 'f_1' of specification 'typo' is not an event of plant 'factory': the \
             specification's alphabet must be part of the plant's"
        );
        assert!(supcon(&plant, &typo).is_err());
    }

    #[test]
    fn nondeterministic_operands_are_rejected() {
        let (plant, _) = factory();
        let nd = from_lists(
            "nd",
            &[("0", "s1", "1"), ("0", "s1", "2")],
            &["0"],
            &["0"],
            &[],
        );
        assert!(matches!(
            is_controllable(&plant, &nd),
            Err(DesError::NotDeterministic { .. })
        ));
        let spec = from_lists("K", &[("0", "s1", "0")], &["0"], &["0"], &[]);
        assert!(matches!(
            supcon(&nd, &spec),
            Err(DesError::NotDeterministic { .. })
        ));
    }

    #[test]
    fn empty_languages_are_accepted() {
        let (plant, buffer) = factory();
        let empty = AutomatonBuilder::new("empty", buffer.alphabet().clone()).build();
        assert!(is_controllable(&plant, &empty).expect("valid").holds());
        assert_eq!(supcon(&plant, &empty).expect("valid").num_states(), 0);
        let empty_plant = AutomatonBuilder::new("none", plant.alphabet().clone()).build();
        assert!(
            is_controllable(&empty_plant, &buffer)
                .expect("valid")
                .holds()
        );
        assert_eq!(
            supcon(&empty_plant, &buffer).expect("valid").num_states(),
            0
        );
    }

    #[test]
    fn a_state_budget_is_an_error() {
        let (plant, buffer) = factory();
        let small = ComposeOptions {
            name_states: false,
            max_states: Some(5),
        };
        assert!(matches!(
            supcon_with(&plant, &buffer, &small),
            Err(DesError::TooLarge { limit: 5, .. })
        ));
        let plant2 = sync(&[&machine(1), &machine(2)]);
        assert_eq!(supcon(&plant2, &buffer).expect("valid").num_states(), 6);
    }
}
