//! Parallel composition `A_1 || ... || A_n` (the paper's Definition 2, any number of operands) and
//! the product (meet) `A_1 × A_2`.
//!
//! Shared events synchronize, private events interleave, `Qm = Qm_1 × ... × Qm_n`; only the
//! reachable part is built, breadth first, so state ids follow the BFS order from the initial
//! tuples. Nondeterministic operands are allowed: a step takes every combination of the
//! participants' successors.

use std::collections::HashMap;

use crate::alphabet::Alphabet;
use crate::automaton::{Automaton, Edge};
use crate::error::{DesError, Result};
use crate::id::{EventId, StateId};
use crate::lockstep::Limit;

/// Options of [`sync_with`] and [`product_with`].
#[derive(Clone, Debug, Default)]
pub struct ComposeOptions {
    /// Name every product state `q1|q2|...` after its components' labels (costs one string per
    /// state; off by default).
    pub name_states: bool,
    /// Stop with [`DesError::TooLarge`] when the reachable product exceeds this many states.
    pub max_states: Option<usize>,
    /// Stop with [`DesError::Stopped`] when the limit, asked with the number of product states
    /// so far, gives a reason (a run's memory budget: `checker::memory::des_limit`).
    pub limit: Option<Limit>,
}

/// The parallel composition of `operands` with anonymous states.
///
/// # Panics
/// Never for well-formed automata; see [`sync_with`] for the fallible form with a state budget.
pub fn sync(operands: &[&Automaton]) -> Automaton {
    sync_with(operands, &ComposeOptions::default()).expect("no state budget was set")
}

/// The parallel composition of `operands`, with options.
pub fn sync_with(operands: &[&Automaton], options: &ComposeOptions) -> Result<Automaton> {
    let (alphabet, events) = sync_events(operands);
    explore(operands, alphabet, &events, options, "sync")
}

/// The parallel composition of `operands`, with options, and the tuple of every state: state
/// `q`'s components are `tuples[q * n .. (q + 1) * n]` for `n` operands, each a state of its
/// operand. For callers that read a product's states back as their components' (the
/// decomposition's certificate does).
pub fn sync_tuples(
    operands: &[&Automaton],
    options: &ComposeOptions,
) -> Result<(Automaton, Vec<StateId>)> {
    let (alphabet, events) = sync_events(operands);
    let (a, tuples) = explore_general(operands, alphabet, &events, options, "sync")?;
    Ok((a, tuples.into_iter().map(StateId::from_u32).collect()))
}

/// The union alphabet of `operands` and, for every union event, the operands that take part
/// and their local id of the event.
#[allow(clippy::type_complexity)]
fn sync_events(operands: &[&Automaton]) -> (Alphabet, Vec<(EventId, Vec<(usize, EventId)>)>) {
    let (alphabet, maps) = Alphabet::union(operands.iter().map(|a| a.alphabet()));
    let mut participants: Vec<Vec<(usize, EventId)>> = vec![Vec::new(); alphabet.len()];
    for (i, map) in maps.iter().enumerate() {
        for (local, global) in map.iter().enumerate() {
            participants[global.index()].push((i, EventId::new(local)));
        }
    }
    let events = alphabet
        .ids()
        .map(|e| (e, std::mem::take(&mut participants[e.index()])))
        .collect();
    (alphabet, events)
}

/// The product (meet) of two automata: only events of both alphabets occur, and they
/// synchronize; the alphabet of the result is the intersection of the operands' alphabets.
pub fn product(a: &Automaton, b: &Automaton) -> Automaton {
    product_with(a, b, &ComposeOptions::default()).expect("no state budget was set")
}

/// The product (meet) of two automata, with options.
pub fn product_with(a: &Automaton, b: &Automaton, options: &ComposeOptions) -> Result<Automaton> {
    let mut alphabet = Alphabet::new();
    let mut events = Vec::new();
    for ea in a.alphabet().ids() {
        let name = a.alphabet().name(ea);
        if let Some(eb) = b.alphabet().get(name) {
            let mut ev = a.alphabet().event(ea).clone();
            ev.controllable |= b.alphabet().is_controllable(eb);
            ev.observable &= b.alphabet().is_observable(eb);
            let g = alphabet.insert(ev);
            events.push((g, vec![(0, ea), (1, eb)]));
        }
    }
    explore(&[a, b], alphabet, &events, options, "product")
}

/// Index of visited tuples: dense over the mixed-radix space when it is small, hashed by the
/// packed mixed-radix key when that fits in a `u64`, hashed by the whole tuple otherwise.
enum Visited {
    Dense(Vec<u32>),
    Packed(HashMap<u64, u32>),
    Wide(HashMap<Box<[u32]>, u32>),
}

/// Largest mixed-radix space indexed densely (4 bytes per potential state).
const DENSE_LIMIT: u64 = 1 << 24;

const UNSEEN: u32 = u32::MAX;

impl Visited {
    /// The visited index for operands of these sizes, and the radix of each digit when the
    /// mixed-radix key fits in a `u64`.
    fn new(sizes: &[usize]) -> (Self, Option<Vec<u64>>) {
        let mut space: Option<u64> = Some(1);
        let mut radix = Vec::with_capacity(sizes.len());
        for &s in sizes {
            radix.push(space.unwrap_or(0));
            space = space.and_then(|x| x.checked_mul(s.max(1) as u64));
        }
        match space {
            Some(total) if total <= DENSE_LIMIT => {
                (Visited::Dense(vec![UNSEEN; total as usize]), Some(radix))
            }
            Some(_) => (Visited::Packed(HashMap::new()), Some(radix)),
            None => (Visited::Wide(HashMap::new()), None),
        }
    }

    /// The id of the tuple with this key (or this tuple), inserting `next` when new; returns
    /// `(id, inserted)`.
    #[inline]
    fn get_or_insert(&mut self, key: u64, tuple: &[u32], next: u32) -> (u32, bool) {
        match self {
            Visited::Dense(slots) => {
                let slot = &mut slots[key as usize];
                if *slot == UNSEEN {
                    *slot = next;
                    (next, true)
                } else {
                    (*slot, false)
                }
            }
            Visited::Packed(map) => match map.entry(key) {
                std::collections::hash_map::Entry::Occupied(o) => (*o.get(), false),
                std::collections::hash_map::Entry::Vacant(v) => {
                    v.insert(next);
                    (next, true)
                }
            },
            Visited::Wide(map) => {
                if let Some(&id) = map.get(tuple) {
                    (id, false)
                } else {
                    map.insert(tuple.into(), next);
                    (next, true)
                }
            }
        }
    }
}

/// The product states found so far: their tuples (row-major), marking and names.
struct States<'a> {
    operands: &'a [&'a Automaton],
    name_states: bool,
    limit: usize,
    stop: Option<&'a Limit>,
    what: &'a str,
    visited: Visited,
    tuples: Vec<u32>,
    marked: Vec<bool>,
    names: Vec<Option<String>>,
}

impl States<'_> {
    fn len(&self) -> usize {
        self.marked.len()
    }

    /// The id of `tuple` (with mixed-radix `key`), adding it when new.
    #[inline]
    fn add(&mut self, key: u64, tuple: &[u32]) -> Result<u32> {
        let next = self.marked.len() as u32;
        let (id, inserted) = self.visited.get_or_insert(key, tuple, next);
        if inserted {
            if self.marked.len() >= self.limit {
                return Err(DesError::TooLarge {
                    what: format!("{} states", self.what),
                    given: self.marked.len() + 1,
                    limit: self.limit,
                });
            }
            if let Some(why) = self.stop.and_then(|l| l.ask(next as u64 + 1)) {
                return Err(DesError::Stopped(why));
            }
            self.tuples.extend_from_slice(tuple);
            let ops = self.operands;
            self.marked.push(
                tuple
                    .iter()
                    .zip(ops)
                    .all(|(&q, a)| a.is_marked(StateId::from_u32(q))),
            );
            if self.name_states {
                self.names.push(Some(
                    tuple
                        .iter()
                        .zip(ops)
                        .map(|(&q, a)| a.state_label(StateId::from_u32(q)))
                        .collect::<Vec<_>>()
                        .join("|"),
                ));
            }
        }
        Ok(id)
    }
}

/// Per-operand successor lookup: for every `(state, local event)` the range of that state's
/// edges under the event, so a step needs no binary search. Operands whose table would be too
/// large fall back to [`Automaton::edges_on`].
struct Lookup<'a> {
    automaton: &'a Automaton,
    events: usize,
    ranges: Vec<(u32, u32)>,
}

/// Largest lookup table built per operand (entries of 8 bytes).
const LOOKUP_LIMIT: usize = 1 << 22;

impl<'a> Lookup<'a> {
    fn new(automaton: &'a Automaton) -> Self {
        let events = automaton.alphabet().len();
        let mut ranges = Vec::new();
        if automaton.num_states().saturating_mul(events) <= LOOKUP_LIMIT {
            ranges = vec![(0, 0); automaton.num_states() * events];
            for q in automaton.states() {
                let out = automaton.edges(q);
                let mut i = 0;
                while i < out.len() {
                    let e = out[i].event;
                    let mut j = i;
                    while j < out.len() && out[j].event == e {
                        j += 1;
                    }
                    ranges[q.index() * events + e.index()] = (i as u32, j as u32);
                    i = j;
                }
            }
        }
        Lookup {
            automaton,
            events,
            ranges,
        }
    }

    #[inline]
    fn successors(&self, q: u32, e: EventId) -> &'a [Edge] {
        let q = StateId::from_u32(q);
        if self.ranges.is_empty() {
            return self.automaton.edges_on(q, e);
        }
        let (lo, hi) = self.ranges[q.index() * self.events + e.index()];
        &self.automaton.edges(q)[lo as usize..hi as usize]
    }
}

fn explore(
    operands: &[&Automaton],
    alphabet: Alphabet,
    events: &[(EventId, Vec<(usize, EventId)>)],
    options: &ComposeOptions,
    what: &str,
) -> Result<Automaton> {
    if let Some(fast) = Packed::new(operands, events, options) {
        return fast.explore(alphabet, what);
    }
    explore_general(operands, alphabet, events, options, what).map(|(a, _)| a)
}

/// For every operand state, the union events it takes part in but cannot do there, as bitsets
/// over the events' positions: an event is enabled at a tuple iff no participant disables it.
/// One flat table: operand `i`'s state `q` has its bitset at `(base[i] + q) * words`.
struct EventMasks {
    words: usize,
    /// The events that have at least one participant.
    all: Vec<u64>,
    base: Vec<usize>,
    disabled: Vec<u64>,
}

impl EventMasks {
    fn new(operands: &[&Automaton], events: &[(EventId, Vec<(usize, EventId)>)]) -> Self {
        let words = events.len().div_ceil(64).max(1);
        let mut all = vec![0u64; words];
        let mut own: Vec<Vec<(usize, EventId)>> = vec![Vec::new(); operands.len()];
        for (k, (_, parts)) in events.iter().enumerate() {
            if !parts.is_empty() {
                all[k / 64] |= 1 << (k % 64);
            }
            for &(i, local) in parts {
                own[i].push((k, local));
            }
        }
        let mut base = Vec::with_capacity(operands.len());
        let mut disabled: Vec<u64> = Vec::new();
        for (a, own) in operands.iter().zip(&own) {
            base.push(disabled.len() / words);
            let start = disabled.len();
            disabled.resize(start + a.num_states() * words, 0);
            for q in a.states() {
                for &(k, local) in own {
                    if !a.enables(q, local) {
                        disabled[start + q.index() * words + k / 64] |= 1 << (k % 64);
                    }
                }
            }
        }
        EventMasks {
            words,
            all,
            base,
            disabled,
        }
    }

    /// Writes into `enabled` the positions of the events enabled at the tuple `current`.
    #[inline]
    fn enabled_at(&self, current: &[u32], enabled: &mut [u64]) {
        enabled.copy_from_slice(&self.all);
        if self.words == 1 {
            let blocked = current
                .iter()
                .zip(&self.base)
                .fold(0u64, |m, (&q, &b)| m | self.disabled[b + q as usize]);
            enabled[0] &= !blocked;
        } else {
            for (&q, &b) in current.iter().zip(&self.base) {
                let at = (b + q as usize) * self.words;
                for (word, &d) in enabled.iter_mut().zip(&self.disabled[at..at + self.words]) {
                    *word &= !d;
                }
            }
        }
    }
}

/// The common case made fast: every operand deterministic, its state fits a few bits, and the
/// whole tuple fits in one `u64` key (`key = sum of q_i << shift_i`). A state of the product is
/// then stored as its key alone, a step rewrites the participants' bit fields, and successors come
/// from one flat `(state, local event) -> target` table per operand.
struct Packed<'a> {
    operands: &'a [&'a Automaton],
    events: &'a [(EventId, Vec<(usize, EventId)>)],
    max_states: usize,
    stop: Option<&'a Limit>,
    shift: Vec<u32>,
    mask: Vec<u64>,
    /// `delta[i][q * |E_i| + e]`: the target, or `u32::MAX` when undefined.
    delta: Vec<Vec<u32>>,
    total_bits: u32,
}

impl<'a> Packed<'a> {
    fn new(
        operands: &'a [&'a Automaton],
        events: &'a [(EventId, Vec<(usize, EventId)>)],
        options: &'a ComposeOptions,
    ) -> Option<Self> {
        if options.name_states || operands.is_empty() {
            return None;
        }
        let mut shift = Vec::with_capacity(operands.len());
        let mut mask = Vec::with_capacity(operands.len());
        let mut total_bits = 0u32;
        for a in operands {
            if a.initial().len() != 1 || !a.is_deterministic() {
                return None;
            }
            let bits = usize::BITS - (a.num_states().max(1) - 1).leading_zeros();
            shift.push(total_bits);
            mask.push(if bits == 0 { 0 } else { (1u64 << bits) - 1 });
            total_bits += bits;
            if total_bits > 63 || a.num_states().saturating_mul(a.alphabet().len()) > LOOKUP_LIMIT {
                return None;
            }
        }
        let delta = operands
            .iter()
            .map(|a| {
                let k = a.alphabet().len();
                let mut t = vec![u32::MAX; a.num_states() * k];
                for (q, e, r) in a.transitions() {
                    t[q.index() * k + e.index()] = r.as_u32();
                }
                t
            })
            .collect();
        Some(Packed {
            operands,
            events,
            max_states: options.max_states.unwrap_or(StateId::MAX).min(StateId::MAX),
            stop: options.limit.as_ref(),
            shift,
            mask,
            delta,
            total_bits,
        })
    }

    fn explore(self, alphabet: Alphabet, what: &str) -> Result<Automaton> {
        let n = self.operands.len();
        let events = self.events;
        let masks = EventMasks::new(self.operands, events);
        let widths: Vec<usize> = self.operands.iter().map(|a| a.alphabet().len()).collect();
        let marking: Vec<&[bool]> = self.operands.iter().map(|a| a.marking()).collect();

        let dense = self.total_bits <= 24;
        let mut slots: Vec<u32> = if dense {
            vec![UNSEEN; 1usize << self.total_bits]
        } else {
            Vec::new()
        };
        let mut map: HashMap<u64, u32> = HashMap::new();
        let mut keys: Vec<u64> = Vec::with_capacity(if dense {
            slots.len().min(1 << 22)
        } else {
            1024
        });
        let mut marked: Vec<bool> = Vec::with_capacity(keys.capacity());
        let mut offsets: Vec<u32> = Vec::with_capacity(keys.capacity() + 1);
        let mut edges: Vec<Edge> = Vec::with_capacity(keys.capacity() * 4);
        let mut current = vec![0u32; n];
        let mut enabled = vec![0u64; masks.words];

        let initial_key = self
            .operands
            .iter()
            .zip(&self.shift)
            .fold(0u64, |k, (a, &sh)| {
                k | ((a.initial()[0].as_u32() as u64) << sh)
            });
        let is_marked = |key: u64| -> bool {
            marking
                .iter()
                .zip(self.shift.iter().zip(&self.mask))
                .all(|(m, (&sh, &mk))| m[((key >> sh) & mk) as usize])
        };
        if dense {
            slots[initial_key as usize] = 0;
        } else {
            map.insert(initial_key, 0);
        }
        keys.push(initial_key);
        marked.push(is_marked(initial_key));
        offsets.push(0);

        let mut state = 0usize;
        while state < keys.len() {
            let key = keys[state];
            for (i, c) in current.iter_mut().enumerate() {
                *c = ((key >> self.shift[i]) & self.mask[i]) as u32;
            }
            masks.enabled_at(&current, &mut enabled);
            for (w, &word) in enabled.iter().enumerate() {
                let mut word = word;
                while word != 0 {
                    let k = w * 64 + word.trailing_zeros() as usize;
                    word &= word - 1;
                    let (g, parts) = &events[k];
                    let mut next = key;
                    for &(i, local) in parts {
                        let t = self.delta[i][current[i] as usize * widths[i] + local.index()];
                        next = (next & !(self.mask[i] << self.shift[i]))
                            | ((t as u64) << self.shift[i]);
                    }
                    let fresh = keys.len() as u32;
                    let id = if dense {
                        let slot = &mut slots[next as usize];
                        if *slot == UNSEEN {
                            *slot = fresh;
                        }
                        *slot
                    } else {
                        *map.entry(next).or_insert(fresh)
                    };
                    if id == fresh {
                        if keys.len() >= self.max_states {
                            return Err(DesError::TooLarge {
                                what: format!("{what} states"),
                                given: keys.len() + 1,
                                limit: self.max_states,
                            });
                        }
                        if let Some(why) = self.stop.and_then(|l| l.ask(keys.len() as u64 + 1)) {
                            return Err(DesError::Stopped(why));
                        }
                        keys.push(next);
                        marked.push(is_marked(next));
                    }
                    edges.push(Edge {
                        event: *g,
                        target: StateId::from_u32(id),
                    });
                }
            }
            offsets.push(edges.len() as u32);
            state += 1;
        }
        let name = self
            .operands
            .iter()
            .map(|a| a.name())
            .collect::<Vec<_>>()
            .join(if what == "sync" { "||" } else { "x" });
        let names = vec![None; marked.len()];
        Ok(Automaton::from_rows(
            name,
            alphabet,
            names,
            vec![StateId::new(0)],
            marked,
            offsets,
            edges,
        ))
    }
}

fn explore_general(
    operands: &[&Automaton],
    alphabet: Alphabet,
    events: &[(EventId, Vec<(usize, EventId)>)],
    options: &ComposeOptions,
    what: &str,
) -> Result<(Automaton, Vec<u32>)> {
    let n = operands.len();
    let sizes: Vec<usize> = operands.iter().map(|a| a.num_states()).collect();
    let (visited, radix) = Visited::new(&sizes);
    // A dense index bounds the number of states: reserve for it up front (at most 64 MiB).
    let reserve = match &visited {
        Visited::Dense(slots) => slots.len().min((16 << 20) / n.max(1)),
        _ => 0,
    };
    let radix = radix.unwrap_or_else(|| vec![0; n]);
    let key_of = |t: &[u32]| -> u64 {
        t.iter()
            .zip(&radix)
            .fold(0u64, |k, (&q, &r)| k.wrapping_add(q as u64 * r))
    };
    let mut states = States {
        operands,
        name_states: options.name_states,
        limit: options.max_states.unwrap_or(StateId::MAX).min(StateId::MAX),
        stop: options.limit.as_ref(),
        what,
        visited,
        tuples: Vec::with_capacity(reserve * n),
        marked: Vec::with_capacity(reserve),
        names: Vec::new(),
    };

    // Initial tuples: every combination of the operands' initial states.
    let mut initial = Vec::new();
    if n > 0 {
        let mut combos: Vec<Vec<u32>> = vec![Vec::new()];
        for a in operands {
            combos = combos
                .iter()
                .flat_map(|c| {
                    a.initial().iter().map(move |q| {
                        let mut c2 = c.clone();
                        c2.push(q.as_u32());
                        c2
                    })
                })
                .collect();
        }
        for c in &combos {
            initial.push(StateId::from_u32(states.add(key_of(c), c)?));
        }
    }

    let lookups: Vec<Lookup> = operands.iter().map(|a| Lookup::new(a)).collect();
    let masks = EventMasks::new(operands, events);
    let mut enabled = vec![0u64; masks.words];
    let mut offsets = vec![0u32];
    let mut edges: Vec<Edge> = Vec::with_capacity(states.len() * 4);
    let mut current = vec![0u32; n];
    let mut next = vec![0u32; n];
    let mut row: Vec<Edge> = Vec::new();
    // Successor lists of the participants of one event, and a cursor over their combinations.
    let mut choice: Vec<&[Edge]> = Vec::new();
    let mut cursor: Vec<usize> = Vec::new();
    let mut state = 0usize;
    while state < states.len() {
        current.copy_from_slice(&states.tuples[state * n..(state + 1) * n]);
        next.copy_from_slice(&current);
        let key = key_of(&current);
        row.clear();
        masks.enabled_at(&current, &mut enabled);
        for (w, &word) in enabled.iter().enumerate() {
            let mut word = word;
            while word != 0 {
                let k = w * 64 + word.trailing_zeros() as usize;
                word &= word - 1;
                let (g, parts) = &events[k];
                choice.clear();
                for &(i, local) in parts {
                    choice.push(lookups[i].successors(current[i], local));
                }
                if choice.iter().all(|c| c.len() == 1) {
                    // Deterministic participants: one successor tuple.
                    let mut k2 = key;
                    for (c, &(i, _)) in choice.iter().zip(parts) {
                        let t = c[0].target.as_u32();
                        next[i] = t;
                        k2 = k2
                            .wrapping_add(t as u64 * radix[i])
                            .wrapping_sub(current[i] as u64 * radix[i]);
                    }
                    let id = states.add(k2, &next)?;
                    row.push(Edge {
                        event: *g,
                        target: StateId::from_u32(id),
                    });
                    for &(i, _) in parts {
                        next[i] = current[i];
                    }
                    continue;
                }
                cursor.clear();
                cursor.resize(parts.len(), 0);
                loop {
                    let mut k2 = key;
                    for (c, &(i, _)) in parts.iter().enumerate() {
                        let t = choice[c][cursor[c]].target.as_u32();
                        next[i] = t;
                        k2 = k2
                            .wrapping_add(t as u64 * radix[i])
                            .wrapping_sub(current[i] as u64 * radix[i]);
                    }
                    let id = states.add(k2, &next)?;
                    row.push(Edge {
                        event: *g,
                        target: StateId::from_u32(id),
                    });
                    // Advance the odometer over the combinations.
                    let mut c = 0;
                    while c < parts.len() {
                        cursor[c] += 1;
                        if cursor[c] < choice[c].len() {
                            break;
                        }
                        cursor[c] = 0;
                        c += 1;
                    }
                    if c == parts.len() {
                        break;
                    }
                }
                for &(i, _) in parts {
                    next[i] = current[i];
                }
            }
        }
        // Events are visited in id order, so rows are sorted unless an operand was
        // nondeterministic.
        if row.windows(2).any(|w| w[0] >= w[1]) {
            row.sort_unstable();
            row.dedup();
        }
        edges.extend_from_slice(&row);
        offsets.push(edges.len() as u32);
        state += 1;
    }
    let name = operands
        .iter()
        .map(|a| a.name())
        .collect::<Vec<_>>()
        .join(if what == "sync" { "||" } else { "x" });
    let States {
        mut names,
        marked,
        tuples,
        ..
    } = states;
    if !options.name_states {
        names = vec![None; marked.len()];
    }
    Ok((
        Automaton::from_rows(name, alphabet, names, initial, marked, offsets, edges),
        tuples,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::automaton::from_lists;
    use crate::families::{buffer, machine, transfer_line};

    #[test]
    fn private_events_interleave() {
        let p = sync(&[&machine(1), &machine(2)]);
        assert_eq!(
            (p.num_states(), p.num_transitions(), p.num_marked()),
            (4, 8, 1)
        );
        assert_eq!(p.alphabet().len(), 4);
    }

    #[test]
    fn tuples_are_the_components_states() {
        let ops = [&machine(1), &buffer(1), &machine(2)];
        let (p, tuples) = sync_tuples(&ops, &ComposeOptions::default()).unwrap();
        assert_eq!(p, sync(&ops));
        assert_eq!(tuples.len(), 3 * p.num_states());
        let tuple = |q: StateId| &tuples[q.index() * 3..q.index() * 3 + 3];
        assert_eq!(tuple(p.initial()[0]), [StateId::new(0); 3]);
        for (q, e, r) in p.transitions() {
            let name = p.alphabet().name(e);
            for (i, a) in ops.iter().enumerate() {
                let want = match a.alphabet().get(name) {
                    Some(ea) => a.successor(tuple(q)[i], ea).unwrap(),
                    None => tuple(q)[i],
                };
                assert_eq!(tuple(r)[i], want, "{name} from {q:?} in operand {i}");
            }
        }
    }

    #[test]
    fn shared_events_synchronize() {
        // M1 || B1 || M2: f1 and s2 are shared with the buffer.
        let p = sync_with(
            &[&machine(1), &buffer(1), &machine(2)],
            &ComposeOptions {
                name_states: true,
                max_states: None,
                ..ComposeOptions::default()
            },
        )
        .unwrap();
        assert_eq!(p.num_states(), 8);
        assert_eq!(p.state_name(p.initial()[0]), Some("I|E|I"));
        // s2 needs a full buffer.
        assert_eq!(p.run_names(&["s2"]), None);
        assert!(p.run_names(&["s1", "f1", "s2"]).is_some());
        assert!(p.run_names(&["s1", "f1", "s1", "f1"]).is_none());
    }

    #[test]
    fn transfer_line_has_the_pinned_size() {
        let line = transfer_line(10);
        let refs: Vec<&Automaton> = line.iter().collect();
        let p = sync(&refs);
        assert_eq!(p.num_states(), 524_288);
        assert_eq!(p.num_transitions(), 2_883_584);
    }

    #[test]
    fn nondeterministic_operands_take_every_combination() {
        let a = from_lists(
            "A",
            &[("0", "x", "1"), ("0", "x", "2"), ("1", "y", "0")],
            &["0"],
            &["0"],
            &[],
        );
        let b = from_lists(
            "B",
            &[("p", "x", "q"), ("p", "x", "r")],
            &["p"],
            &["q"],
            &[],
        );
        let p = sync(&[&a, &b]);
        // (0,p) -x-> (1,q) (1,r) (2,q) (2,r); y only from states with a at 1.
        assert_eq!(p.num_states(), 7);
        assert_eq!(p.edges(p.initial()[0]).len(), 4);
        assert!(!p.is_deterministic());
        assert_eq!(p.num_marked(), 1);
    }

    #[test]
    fn several_initial_states_multiply() {
        let a = from_lists("A", &[("0", "x", "1")], &["0", "1"], &[], &[]);
        let b = from_lists("B", &[("p", "z", "q")], &["p", "q"], &[], &[]);
        let p = sync(&[&a, &b]);
        assert_eq!(p.initial().len(), 4);
        assert_eq!(p.num_states(), 4);
    }

    #[test]
    fn product_keeps_only_common_events() {
        let a = from_lists(
            "A",
            &[("0", "x", "1"), ("1", "y", "0")],
            &["0"],
            &["0"],
            &[],
        );
        let b = from_lists(
            "B",
            &[("p", "x", "q"), ("q", "z", "p")],
            &["p"],
            &["p"],
            &[],
        );
        let p = product(&a, &b);
        assert_eq!(p.alphabet().names().collect::<Vec<_>>(), vec!["x"]);
        assert_eq!((p.num_states(), p.num_transitions()), (2, 1));
    }

    #[test]
    fn state_budget_is_an_error() {
        let err = sync_with(
            &[&machine(1), &machine(2), &machine(3)],
            &ComposeOptions {
                name_states: false,
                max_states: Some(5),
                ..ComposeOptions::default()
            },
        )
        .unwrap_err();
        assert!(matches!(err, DesError::TooLarge { limit: 5, .. }), "{err}");
    }

    /// A limit is asked with the number of product states so far, on the packed path and the
    /// general one (named states), and its reason ends the composition.
    #[test]
    fn a_limit_stops_the_composition_with_its_reason() {
        for name_states in [false, true] {
            let asked = std::sync::Arc::new(std::sync::Mutex::new(Vec::new()));
            let log = asked.clone();
            let limit = Limit::new(2, move |n| {
                log.lock().unwrap().push(n);
                (n >= 6).then(|| format!("stopped at {n}"))
            });
            let options = ComposeOptions {
                name_states,
                max_states: None,
                limit: Some(limit),
            };
            let err = sync_with(&[&machine(1), &machine(2), &machine(3)], &options).unwrap_err();
            assert_eq!(
                err,
                DesError::Stopped("stopped at 6".into()),
                "{name_states}"
            );
            assert_eq!(*asked.lock().unwrap(), vec![2, 4, 6], "{name_states}");
            // A limit that never stops changes nothing.
            let free = ComposeOptions {
                name_states,
                max_states: None,
                limit: Some(Limit::new(1, |_| None)),
            };
            let plain = ComposeOptions {
                name_states,
                ..ComposeOptions::default()
            };
            let ops = [&machine(1), &machine(2), &machine(3)];
            assert_eq!(
                sync_with(&ops, &free).unwrap(),
                sync_with(&ops, &plain).unwrap()
            );
        }
    }

    proptest::proptest! {
        /// The packed fast path and the general explorer build the same automaton, state for
        /// state (both are breadth first with events in id order); naming states forces the
        /// general one.
        #[test]
        fn packed_and_general_explorers_agree(
            a in crate::arbitrary::automaton(crate::arbitrary::Params::deterministic(5, 7)),
            b in crate::arbitrary::automaton(crate::arbitrary::Params::deterministic(5, 7)),
            c in crate::arbitrary::automaton(crate::arbitrary::Params::deterministic(5, 4)),
        ) {
            let fast = sync(&[&a, &b, &c]);
            let general = sync_with(
                &[&a, &b, &c],
                &ComposeOptions { name_states: true, ..ComposeOptions::default() },
            )
            .unwrap();
            proptest::prop_assert_eq!(fast, general.anonymous());
        }
    }

    #[test]
    fn empty_composition_is_empty() {
        let p = sync(&[]);
        assert_eq!(p.num_states(), 0);
    }
}
