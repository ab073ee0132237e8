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

/// Options of [`sync_with`] and [`product_with`].
#[derive(Clone, Debug, Default)]
pub struct ComposeOptions {
    /// Name every product state `q1|q2|...` after its components' labels (costs one string per
    /// state; off by default).
    pub name_states: bool,
    /// Stop with [`DesError::TooLarge`] when the reachable product exceeds this many states.
    pub max_states: Option<usize>,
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
    let (alphabet, maps) = Alphabet::union(operands.iter().map(|a| a.alphabet()));
    // For every union event: the operands that take part and their local id of the event.
    let mut participants: Vec<Vec<(usize, EventId)>> = vec![Vec::new(); alphabet.len()];
    for (i, map) in maps.iter().enumerate() {
        for (local, global) in map.iter().enumerate() {
            participants[global.index()].push((i, EventId::new(local)));
        }
    }
    let events: Vec<(EventId, Vec<(usize, EventId)>)> = alphabet
        .ids()
        .map(|e| (e, std::mem::take(&mut participants[e.index()])))
        .collect();
    explore(operands, alphabet, &events, options, "sync")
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

/// Index of visited tuples: dense over the mixed-radix space when it is small, hashed otherwise.
enum Visited {
    Dense {
        radix: Vec<u64>,
        slots: Vec<u32>,
    },
    Packed {
        radix: Vec<u64>,
        map: HashMap<u64, u32>,
    },
    Wide(HashMap<Box<[u32]>, u32>),
}

const DENSE_LIMIT: u64 = 1 << 24;

impl Visited {
    fn new(sizes: &[usize]) -> Self {
        let mut space: Option<u64> = Some(1);
        let mut radix = Vec::with_capacity(sizes.len());
        for &s in sizes {
            radix.push(space.unwrap_or(0));
            space = space.and_then(|x| x.checked_mul(s.max(1) as u64));
        }
        match space {
            Some(total) if total <= DENSE_LIMIT => Visited::Dense {
                radix,
                slots: vec![u32::MAX; total as usize],
            },
            Some(_) => Visited::Packed {
                radix,
                map: HashMap::new(),
            },
            None => Visited::Wide(HashMap::new()),
        }
    }

    fn key(radix: &[u64], tuple: &[u32]) -> u64 {
        tuple.iter().zip(radix).map(|(&q, &r)| q as u64 * r).sum()
    }

    /// The id of `tuple`, inserting it with `next` when new; returns `(id, inserted)`.
    fn get_or_insert(&mut self, tuple: &[u32], next: u32) -> (u32, bool) {
        match self {
            Visited::Dense { radix, slots } => {
                let slot = &mut slots[Self::key(radix, tuple) as usize];
                if *slot == u32::MAX {
                    *slot = next;
                    (next, true)
                } else {
                    (*slot, false)
                }
            }
            Visited::Packed { radix, map } => {
                let k = Self::key(radix, tuple);
                let mut inserted = false;
                let id = *map.entry(k).or_insert_with(|| {
                    inserted = true;
                    next
                });
                (id, inserted)
            }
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

fn explore(
    operands: &[&Automaton],
    alphabet: Alphabet,
    events: &[(EventId, Vec<(usize, EventId)>)],
    options: &ComposeOptions,
    what: &str,
) -> Result<Automaton> {
    let n = operands.len();
    let limit = options.max_states.unwrap_or(StateId::MAX).min(StateId::MAX);
    let sizes: Vec<usize> = operands.iter().map(|a| a.num_states()).collect();
    let mut visited = Visited::new(&sizes);
    let mut tuples: Vec<u32> = Vec::new();
    let mut marked = Vec::new();
    let mut names = Vec::new();
    let mut initial = Vec::new();

    let mut add = |tuple: &[u32],
                   tuples: &mut Vec<u32>,
                   marked: &mut Vec<bool>,
                   names: &mut Vec<Option<String>>|
     -> Result<u32> {
        let next = marked.len() as u32;
        let (id, inserted) = visited.get_or_insert(tuple, next);
        if inserted {
            if marked.len() >= limit {
                return Err(DesError::TooLarge {
                    what: format!("{what} states"),
                    given: marked.len() + 1,
                    limit,
                });
            }
            tuples.extend_from_slice(tuple);
            marked.push(
                tuple
                    .iter()
                    .zip(operands)
                    .all(|(&q, a)| a.is_marked(StateId::from_u32(q))),
            );
            names.push(options.name_states.then(|| {
                tuple
                    .iter()
                    .zip(operands)
                    .map(|(&q, a)| a.state_label(StateId::from_u32(q)))
                    .collect::<Vec<_>>()
                    .join("|")
            }));
        }
        Ok(id)
    };

    // Initial tuples: every combination of the operands' initial states.
    let mut combos: Vec<Vec<u32>> = vec![Vec::new()];
    for a in operands {
        let mut next = Vec::new();
        for c in &combos {
            for q in a.initial() {
                let mut c2 = c.clone();
                c2.push(q.as_u32());
                next.push(c2);
            }
        }
        combos = next;
    }
    if n > 0 {
        for c in &combos {
            let id = add(c, &mut tuples, &mut marked, &mut names)?;
            initial.push(StateId::from_u32(id));
        }
    }

    let mut offsets = vec![0u32];
    let mut edges: Vec<Edge> = Vec::new();
    let mut current = vec![0u32; n];
    let mut row: Vec<Edge> = Vec::new();
    // Successor lists of the participants of one event, and a cursor over their combinations.
    let mut choice: Vec<&[Edge]> = Vec::new();
    let mut cursor: Vec<usize> = Vec::new();
    let mut state = 0usize;
    while state < marked.len() {
        current.copy_from_slice(&tuples[state * n..(state + 1) * n]);
        row.clear();
        'events: for (g, parts) in events {
            choice.clear();
            for &(i, local) in parts {
                let succ = operands[i].edges_on(StateId::from_u32(current[i]), local);
                if succ.is_empty() {
                    continue 'events;
                }
                choice.push(succ);
            }
            if parts.is_empty() {
                continue;
            }
            cursor.clear();
            cursor.resize(parts.len(), 0);
            let mut next = current.clone();
            loop {
                for (k, &(i, _)) in parts.iter().enumerate() {
                    next[i] = choice[k][cursor[k]].target.as_u32();
                }
                let id = add(&next, &mut tuples, &mut marked, &mut names)?;
                row.push(Edge {
                    event: *g,
                    target: StateId::from_u32(id),
                });
                // Advance the odometer over the combinations.
                let mut k = 0;
                loop {
                    if k == parts.len() {
                        break;
                    }
                    cursor[k] += 1;
                    if cursor[k] < choice[k].len() {
                        break;
                    }
                    cursor[k] = 0;
                    k += 1;
                }
                if k == parts.len() {
                    break;
                }
            }
        }
        // Events are visited in id order; only nondeterministic targets need sorting.
        row.sort_unstable();
        row.dedup();
        edges.extend_from_slice(&row);
        offsets.push(edges.len() as u32);
        state += 1;
    }
    let name = operands
        .iter()
        .map(|a| a.name())
        .collect::<Vec<_>>()
        .join(if what == "sync" { "||" } else { "x" });
    Ok(Automaton::from_rows(
        name, alphabet, names, initial, marked, offsets, edges,
    ))
}
