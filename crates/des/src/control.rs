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
//!   inverse projection to the plant's alphabet, libFAUDES `InvProject`). The closed loop is
//!   thus `sync(plant, spec)`; it is explored here pair by pair, with a dense pair index.
//! - **Specification-only events are an error** ([`DesError::Invalid`]): the plant can never
//!   generate them, so such an event is almost always a misspelling; libFAUDES likewise refuses
//!   alphabets that do not match after lifting.
//! - Plant and specification must be deterministic ([`DesError::NotDeterministic`]). An automaton
//!   without an initial state generates the empty language and is accepted: the empty
//!   specification is controllable, and `supcon` with an empty plant or specification is empty.
//!
//! Whether several supervisors work together without blocking (the paper's Lemma 2) is
//! [`crate::nonblocking::nonconflicting`].
//!
//! ## Example: the small factory
//! Two machines `I -s_i-> W -f_i-> I` (starting `s_i` is controllable, finishing `f_i` is not)
//! with a one-slot buffer between them. The buffer specification alone is not controllable (it
//! would have to stop machine 1 finishing); the supervisor stops machine 1 *starting* instead.
//! ```
//! use des::automaton::from_lists;
//! use des::compose::sync;
//! use des::control::{is_controllable, supcon};
//! let m1 = from_lists("M1", &[("I", "s1", "W"), ("W", "f1", "I")], &["I"], &["I"], &["s1"]);
//! let m2 = from_lists("M2", &[("I", "s2", "W"), ("W", "f2", "I")], &["I"], &["I"], &["s2"]);
//! let buffer = from_lists("B", &[("E", "f1", "F"), ("F", "s2", "E")], &["E"], &["E"], &[]);
//! let plant = sync(&[&m1, &m2]);
//!
//! let verdict = is_controllable(&plant, &buffer)?;
//! let witness = verdict.witness().expect("not controllable");
//! assert_eq!((witness.string.join(" "), witness.event.as_str()), ("s1 f1 s1".into(), "f1"));
//!
//! let supervisor = supcon(&plant, &buffer)?;
//! assert_eq!((supervisor.num_states(), supervisor.num_transitions()), (6, 8));
//! assert!(is_controllable(&plant, &supervisor)?.holds());
//! # Ok::<(), des::DesError>(())
//! ```

use std::collections::HashMap;

use serde::Serialize;

use crate::automaton::{Automaton, AutomatonBuilder, Edge};
use crate::compose::ComposeOptions;
use crate::error::{DesError, Result};
use crate::id::{EventId, StateId};
use crate::lockstep::{Budget, End, Limit, PairSeen, Step, from_fn};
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
/// The closed loop is explored breadth first (MATH.md 3.2) and the search stops at the first
/// violation, so the witness is a shortest string `s` (fewest events) after which the plant can
/// do an uncontrollable event the specification disables; among strings of that length, the one
/// found first with events in the plant's alphabet order.
///
/// # Errors
/// [`DesError::NotDeterministic`] when plant or specification is nondeterministic,
/// [`DesError::Invalid`] when the specification has an event the plant does not.
pub fn is_controllable(
    plant: &Automaton,
    spec: &Automaton,
) -> Result<Verdict<ControllabilityWitness>> {
    is_controllable_within(plant, spec, &Budget::default())
}

/// [`is_controllable`] within a budget on the closed loop it searches: when more than
/// `budget.max_states` pairs of plant and specification states are met, or `budget.limit`
/// (asked with the number of pairs met) gives a reason, before the search is decided, the
/// verdict is [`Verdict::Unknown`] with the reason.
///
/// # Errors
/// As [`is_controllable`].
pub fn is_controllable_within(
    plant: &Automaton,
    spec: &Automaton,
    budget: &Budget,
) -> Result<Verdict<ControllabilityWitness>> {
    let Some(lp) = ClosedLoop::new(plant, spec, None, None)? else {
        return Ok(Verdict::Holds);
    };
    // The lockstep search of `crate::lockstep` over the pairs (plant state, specification
    // state), stopping on the first uncontrollable event the specification disables.
    let mut expand = from_fn(
        |&(g, h): &(StateId, StateId), push: &mut dyn FnMut(EventId, (StateId, StateId))| {
            for edge in plant.edges(g) {
                match lp.spec_step(h, edge.event) {
                    Some(h2) => push(edge.event, (edge.target, h2)),
                    None if lp.uc[edge.event.index()] => return Step::Stop(edge.event),
                    None => {}
                }
            }
            Step::Go
        },
    );
    let seen = PairSeen::of_states(plant.num_states(), spec.num_states());
    let out = budget.search(seen).run(&mut expand, [lp.pair(0)]);
    if let Some(reason) = budget.reason(&out.end, "closed-loop states") {
        return Ok(Verdict::Unknown(reason));
    }
    if let End::Differs {
        trace,
        node: (g, h),
        found: event,
        ..
    } = out.end
    {
        let name = |e: EventId| plant.alphabet().name(e).to_string();
        return Ok(Verdict::Violated(ControllabilityWitness {
            string: trace.into_iter().map(name).collect(),
            event: name(event),
            plant_state: plant.state_label(g),
            spec_state: spec.state_label(h),
        }));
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

/// [`supcon`] with options for the closed loop of plant and specification: `name_states` names
/// each state of the result `g|h` after its plant and specification states, `max_states`
/// bounds the closed loop ([`DesError::TooLarge`] beyond it), and `limit` is asked with the
/// number of closed-loop states built so far ([`DesError::Stopped`] when it gives a reason).
///
/// The algorithm is the fixpoint of MATH.md 3.3 in its worklist form: in the closed loop, a state
/// where the plant enables an uncontrollable event that the specification disables is removed,
/// and every removal is propagated backwards along uncontrollable transitions (their sources
/// would have to disable an uncontrollable event in turn, libFAUDES
/// `TraverseUncontrollableBackwards`); then the states that can no longer reach a marked state
/// are removed the same way, until nothing changes; last, the part reachable from the initial
/// state is kept. Each wave costs `O(states + transitions)`.
///
/// # Errors
/// As [`is_controllable`], [`DesError::TooLarge`] when the closed loop exceeds `max_states`, and
/// [`DesError::Stopped`] when the limit stops it.
pub fn supcon_with(
    plant: &Automaton,
    spec: &Automaton,
    options: &ComposeOptions,
) -> Result<Automaton> {
    let name = format!("supcon({},{})", plant.name(), spec.name());
    let Some(mut lp) = ClosedLoop::new(plant, spec, options.max_states, options.limit.as_ref())?
    else {
        return Ok(AutomatonBuilder::new(name, plant.alphabet().clone()).build());
    };

    // The closed loop, explored breadth first: rows of (plant event, target), and the states
    // where the specification disables an uncontrollable event the plant enables.
    let mut offsets: Vec<u32> = vec![0];
    let mut edges: Vec<Edge> = Vec::new();
    let mut alive: Vec<bool> = Vec::new();
    let mut x = 0usize;
    while x < lp.len() {
        let (g, h) = lp.pair(x);
        let mut good = true;
        for edge in plant.edges(g) {
            match lp.spec_step(h, edge.event) {
                Some(h2) => {
                    let y = lp.add(edge.target, h2)?;
                    edges.push(Edge {
                        event: edge.event,
                        target: StateId::from_u32(y),
                    });
                }
                None => good &= !lp.uc[edge.event.index()],
            }
        }
        offsets.push(edges.len() as u32);
        alive.push(good);
        x += 1;
    }
    let n = lp.len();
    let marked: Vec<bool> = (0..n)
        .map(|x| {
            let (g, h) = lp.pair(x);
            plant.is_marked(g) && spec.is_marked(h)
        })
        .collect();

    // Incoming edges `(event, source)` per state, by counting sort.
    let mut indegree = vec![0u32; n + 1];
    for e in &edges {
        indegree[e.target.index() + 1] += 1;
    }
    for i in 0..n {
        indegree[i + 1] += indegree[i];
    }
    let in_offsets = indegree;
    let mut fill = in_offsets.clone();
    let mut incoming = vec![
        Edge {
            event: EventId::new(0),
            target: StateId::new(0),
        };
        edges.len()
    ];
    for src in 0..n {
        for e in &edges[offsets[src] as usize..offsets[src + 1] as usize] {
            let slot = &mut fill[e.target.index()];
            incoming[*slot as usize] = Edge {
                event: e.event,
                target: StateId::new(src),
            };
            *slot += 1;
        }
    }
    drop(fill);
    let into = |q: usize| &incoming[in_offsets[q] as usize..in_offsets[q + 1] as usize];

    let mut removed: Vec<u32> = (0..n as u32).filter(|&x| !alive[x as usize]).collect();
    let mut coaccessible = vec![false; n];
    let mut queue: Vec<u32> = Vec::new();
    loop {
        // A state with an uncontrollable transition into a removed state would have to disable
        // it, which it cannot: it goes too.
        while let Some(x) = removed.pop() {
            for e in into(x as usize) {
                let y = e.target.index();
                if lp.uc[e.event.index()] && alive[y] {
                    alive[y] = false;
                    removed.push(y as u32);
                }
            }
        }
        // Coaccessibility within the surviving states, breadth first backwards.
        coaccessible.iter_mut().for_each(|c| *c = false);
        queue.clear();
        queue.extend((0..n as u32).filter(|&x| alive[x as usize] && marked[x as usize]));
        for &x in &queue {
            coaccessible[x as usize] = true;
        }
        let mut head = 0;
        while head < queue.len() {
            let x = queue[head] as usize;
            head += 1;
            for e in into(x) {
                let y = e.target.index();
                if alive[y] && !coaccessible[y] {
                    coaccessible[y] = true;
                    queue.push(y as u32);
                }
            }
        }
        removed.extend((0..n as u32).filter(|&x| alive[x as usize] && !coaccessible[x as usize]));
        if removed.is_empty() {
            break;
        }
        for &x in &removed {
            alive[x as usize] = false;
        }
    }

    // Keep what the initial state still reaches, renumbered in breadth-first order. Removals can
    // cut states off; a cut-off state cannot make a reachable one bad (its predecessors are cut
    // off too).
    const DROPPED: u32 = u32::MAX;
    let mut renumber = vec![DROPPED; n];
    let mut order: Vec<u32> = Vec::new();
    if alive[0] {
        renumber[0] = 0;
        order.push(0);
    }
    let mut head = 0;
    while head < order.len() {
        let x = order[head] as usize;
        head += 1;
        for e in &edges[offsets[x] as usize..offsets[x + 1] as usize] {
            let t = e.target.index();
            if alive[t] && renumber[t] == DROPPED {
                renumber[t] = order.len() as u32;
                order.push(t as u32);
            }
        }
    }
    let mut out_offsets = Vec::with_capacity(order.len() + 1);
    out_offsets.push(0u32);
    let mut out_edges = Vec::new();
    for &x in &order {
        let x = x as usize;
        for e in &edges[offsets[x] as usize..offsets[x + 1] as usize] {
            let t = renumber[e.target.index()];
            if t != DROPPED {
                out_edges.push(Edge {
                    event: e.event,
                    target: StateId::from_u32(t),
                });
            }
        }
        out_offsets.push(out_edges.len() as u32);
    }
    let names = order
        .iter()
        .map(|&x| {
            options.name_states.then(|| {
                let (g, h) = lp.pair(x as usize);
                format!("{}|{}", plant.state_label(g), spec.state_label(h))
            })
        })
        .collect();
    let out_marked = order.iter().map(|&x| marked[x as usize]).collect();
    let initial = if order.is_empty() {
        Vec::new()
    } else {
        vec![StateId::new(0)]
    };
    Ok(Automaton::from_rows(
        name,
        plant.alphabet().clone(),
        names,
        initial,
        out_marked,
        out_offsets,
        out_edges,
    ))
}

/// The closed loop `plant || spec` of two deterministic automata, explored pair by pair: state
/// `x` of the loop is the pair `(g, h)` of a plant and a specification state, numbered in order
/// of discovery. Transitions follow the plant's edges; the specification moves on its events and
/// stays put on the plant's other events (the lifting).
struct ClosedLoop<'a> {
    spec: &'a Automaton,
    /// For every plant event, the specification's event of that name, if any.
    spec_ids: Vec<Option<EventId>>,
    /// Whether each plant event is uncontrollable.
    uc: Vec<bool>,
    /// `spec_step` as a dense table (target plus one, 0 when disabled) over specification
    /// states times plant events, when that is small: it replaces two binary searches per step.
    spec_table: Option<Vec<u32>>,
    index: PairIndex,
    plant_state: Vec<u32>,
    spec_state: Vec<u32>,
    limit: usize,
    /// Asked with the number of pairs built ([`DesError::Stopped`]).
    stop: Option<&'a Limit>,
}

impl<'a> ClosedLoop<'a> {
    /// Checks the arguments and starts the loop at the pair of initial states; `None` when plant
    /// or specification generates the empty language.
    fn new(
        plant: &Automaton,
        spec: &'a Automaton,
        limit: Option<usize>,
        stop: Option<&'a Limit>,
    ) -> Result<Option<Self>> {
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
        let (Some(g0), Some(h0)) = (initial_of(plant)?, initial_of(spec)?) else {
            return Ok(None);
        };
        let spec_ids: Vec<Option<EventId>> = plant
            .alphabet()
            .names()
            .map(|e| spec.alphabet().get(e))
            .collect();
        let uc = plant
            .alphabet()
            .ids()
            .map(|e| !plant.alphabet().is_controllable(e))
            .collect();
        let spec_table = spec_table(spec, &spec_ids);
        let mut lp = ClosedLoop {
            spec,
            spec_ids,
            uc,
            spec_table,
            index: PairIndex::new(plant.num_states(), spec.num_states()),
            plant_state: Vec::new(),
            spec_state: Vec::new(),
            limit: limit.unwrap_or(StateId::MAX).min(StateId::MAX),
            stop,
        };
        lp.add(g0, h0)?;
        Ok(Some(lp))
    }

    /// The number of pairs discovered so far.
    fn len(&self) -> usize {
        self.plant_state.len()
    }

    /// The plant and specification states of pair `x`.
    fn pair(&self, x: usize) -> (StateId, StateId) {
        (
            StateId::from_u32(self.plant_state[x]),
            StateId::from_u32(self.spec_state[x]),
        )
    }

    /// The id of pair `(g, h)`, numbering it next when it is new.
    fn add(&mut self, g: StateId, h: StateId) -> Result<u32> {
        let next = self.plant_state.len() as u32;
        let id = self.index.get_or_insert(g.as_u32(), h.as_u32(), next);
        if id == next {
            if self.plant_state.len() >= self.limit {
                return Err(DesError::TooLarge {
                    what: "closed-loop states".into(),
                    given: self.plant_state.len() + 1,
                    limit: self.limit,
                });
            }
            if let Some(why) = self.stop.and_then(|l| l.ask(next as u64 + 1)) {
                return Err(DesError::Stopped(why));
            }
            self.plant_state.push(g.as_u32());
            self.spec_state.push(h.as_u32());
        }
        Ok(id)
    }

    /// Where the specification goes from `h` when the plant does event `e` (a plant event id):
    /// `None` when the specification disables it.
    #[inline]
    fn spec_step(&self, h: StateId, e: EventId) -> Option<StateId> {
        if let Some(table) = &self.spec_table {
            let t = table[h.index() * self.spec_ids.len() + e.index()];
            return (t != 0).then(|| StateId::from_u32(t - 1));
        }
        match self.spec_ids[e.index()] {
            Some(se) => self.spec.successor(h, se),
            None => Some(h),
        }
    }
}

/// Specification tables up to this many entries are built (`u32` each).
const SPEC_TABLE: usize = 1 << 22;

/// The dense form of [`ClosedLoop::spec_step`], when it has at most [`SPEC_TABLE`] entries.
fn spec_table(spec: &Automaton, spec_ids: &[Option<EventId>]) -> Option<Vec<u32>> {
    let width = spec_ids.len();
    let size = spec.num_states().checked_mul(width)?;
    if size > SPEC_TABLE {
        return None;
    }
    // Plant events the specification does not know are self-loops.
    let mut table = vec![0u32; size];
    for h in spec.states() {
        let row = &mut table[h.index() * width..(h.index() + 1) * width];
        for (slot, id) in row.iter_mut().zip(spec_ids) {
            *slot = match id {
                Some(se) => spec.successor(h, *se).map_or(0, |t| t.as_u32() + 1),
                None => h.as_u32() + 1,
            };
        }
    }
    Some(table)
}

/// The initial state of a deterministic automaton, `None` when it has none (the empty
/// language), or the error when it is nondeterministic.
fn initial_of(a: &Automaton) -> Result<Option<StateId>> {
    if a.initial().is_empty() {
        return Ok(None);
    }
    a.require_deterministic()?;
    Ok(a.initial_state())
}

/// Ids of visited `(plant, spec)` pairs: a dense table over the pair space when it is small
/// (zero-initialized, so untouched pages cost nothing), hashed otherwise.
enum PairIndex {
    /// `slots[g * width + h]` is the pair's id plus one, or 0 when unvisited.
    Dense {
        width: usize,
        slots: Vec<u32>,
    },
    Hashed(HashMap<u64, u32>),
}

/// Pair spaces up to this size get a dense table (`u32` each).
const DENSE_PAIRS: usize = 1 << 25;

impl PairIndex {
    fn new(plant_states: usize, spec_states: usize) -> Self {
        match plant_states.checked_mul(spec_states) {
            Some(space) if space <= DENSE_PAIRS => PairIndex::Dense {
                width: spec_states,
                slots: vec![0; space],
            },
            _ => PairIndex::Hashed(HashMap::new()),
        }
    }

    /// The id of `(g, h)`; a new pair gets `next`.
    #[inline]
    fn get_or_insert(&mut self, g: u32, h: u32, next: u32) -> u32 {
        match self {
            PairIndex::Dense { width, slots } => {
                let slot = &mut slots[g as usize * *width + h as usize];
                if *slot == 0 {
                    *slot = next + 1;
                }
                *slot - 1
            }
            PairIndex::Hashed(map) => *map.entry((g as u64) << 32 | h as u64).or_insert(next),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::automaton::from_lists;
    use crate::compose::{sync, sync_with};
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
            ..ComposeOptions::default()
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
            ..ComposeOptions::default()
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
            ..ComposeOptions::default()
        };
        assert!(matches!(
            supcon_with(&plant, &buffer, &small),
            Err(DesError::TooLarge { limit: 5, .. })
        ));
        let plant2 = sync(&[&machine(1), &machine(2)]);
        assert_eq!(supcon(&plant2, &buffer).expect("valid").num_states(), 6);
    }

    #[test]
    fn a_limit_stops_the_closed_loop_and_the_controllability_search() {
        use crate::lockstep::{Budget, Limit};
        let (plant, buffer) = factory();
        let stop_at_3 = || Limit::new(1, |met| (met >= 3).then(|| format!("stopped at {met}")));
        let options = ComposeOptions {
            limit: Some(stop_at_3()),
            ..ComposeOptions::default()
        };
        assert_eq!(
            supcon_with(&plant, &buffer, &options).unwrap_err(),
            DesError::Stopped("stopped at 3".into())
        );
        // The search meets 3 pairs before its witness (after s1 f1 s1): undecided.
        let limited = Budget {
            max_states: None,
            limit: Some(stop_at_3()),
        };
        assert_eq!(
            is_controllable_within(&plant, &buffer, &limited).unwrap(),
            Verdict::Unknown("stopped at 3".into())
        );
        let bounded = Budget::states(Some(2));
        assert_eq!(
            is_controllable_within(&plant, &buffer, &bounded).unwrap(),
            Verdict::Unknown("closed-loop states: 3 exceeds the limit of 2".into())
        );
        assert!(
            is_controllable_within(&plant, &buffer, &Budget::default())
                .unwrap()
                .witness()
                .is_some()
        );
    }

    /// The `n`-machine transfer line: machines in a row, a one-slot buffer between neighbours
    /// (`f_i` fills buffer `i`, `s_{i+1}` empties it). Returns the plant and the specification.
    fn transfer_line(n: u32) -> (Automaton, Automaton) {
        let machines: Vec<Automaton> = (1..=n).map(machine).collect();
        let buffers: Vec<Automaton> = (1..n)
            .map(|i| {
                let (f, s) = (format!("f{i}"), format!("s{}", i + 1));
                from_lists(
                    &format!("B{i}"),
                    &[("E", &f, "F"), ("F", &s, "E")],
                    &["E"],
                    &["E"],
                    &[],
                )
            })
            .collect();
        (
            sync(&machines.iter().collect::<Vec<_>>()),
            sync(&buffers.iter().collect::<Vec<_>>()),
        )
    }

    #[test]
    fn transfer_line_supervisors_have_the_counted_size() {
        // The supervisor keeps exactly the states where no machine works in front of a full
        // buffer: 3 legal (machine, buffer) pairs per buffer, 2 states of the last machine. Its
        // transitions: s_1 needs (I, E) at buffer 1; f_i (i < n) needs (W, E) at buffer i; f_n
        // needs the last machine working; s_i (1 < i < n) needs (I, F) at buffer i - 1 and
        // (I, E) at buffer i; s_n needs (I, F) at buffer n - 1 and the last machine idle.
        for n in 2..=7u32 {
            let (plant, spec) = transfer_line(n);
            let p = |k: u32| 3usize.pow(k);
            let states = 2 * p(n - 1);
            let transitions = 2 * p(n - 2)
                + (n as usize - 1) * 2 * p(n - 2)
                + p(n - 1)
                + if n > 2 {
                    (n as usize - 2) * 2 * p(n - 3)
                } else {
                    0
                }
                + p(n - 2);
            let s = supcon(&plant, &spec).expect("valid");
            assert_eq!((s.num_states(), s.num_transitions()), (states, transitions));
            assert!(is_controllable(&plant, &s).expect("valid").holds());
            assert!(is_nonblocking(&s).holds());
            let w = is_controllable(&plant, &spec).expect("valid");
            assert_eq!(
                w.witness().map(|w| w.string.len()),
                Some(3),
                "s1 f1 s1, then f1"
            );
        }
    }

    /// A readable listing of an automaton with named states, sorted, for snapshots.
    fn listing(a: &Automaton) -> String {
        let label = |q| a.state_label(q);
        let mut lines: Vec<String> = a
            .transitions()
            .map(|(q, e, t)| format!("{} --{}--> {}", label(q), a.alphabet().name(e), label(t)))
            .collect();
        lines.sort();
        let initial: Vec<String> = a.initial().iter().map(|&q| label(q)).collect();
        let marked: Vec<String> = a.marked_states().map(label).collect();
        format!(
            "states: {}, transitions: {}\ninitial: {}\nmarked: {}\n{}\n",
            a.num_states(),
            a.num_transitions(),
            initial.join(", "),
            marked.join(", "),
            lines.join("\n")
        )
    }

    #[test]
    fn small_factory_snapshot() {
        let (plant, buffer) = factory();
        let named = ComposeOptions {
            name_states: true,
            max_states: None,
            ..ComposeOptions::default()
        };
        let s = supcon_with(&plant, &buffer, &named).expect("valid");
        let witness = is_controllable(&plant, &buffer).expect("valid");
        insta::assert_snapshot!(format!(
            "{}\nbuffer controllable: {}\n{}\n{}",
            listing(&s),
            witness.word(),
            witness.witness().expect("violated"),
            serde_json::to_string(&witness).expect("serializable")
        ));
    }
}
