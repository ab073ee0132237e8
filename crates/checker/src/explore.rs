//! The exploration engine: level-synchronous breadth-first search parallelized with `rayon`
//! (DESIGN.md section 6).
//!
//! Every level is expanded by the worker threads in contiguous chunks (small levels by one
//! worker: waking the others would cost more); new states go into the visited set with an atomic
//! test-and-set (the bitmap, the sharded hash set), or, with the position table of one-word
//! states, the successors are looked up in it and those it lacks are collected. A level is then
//! numbered in increasing state order (in dense mode, read back as the bits of the visited
//! bitmap missing from a plain copy taken after the previous level, when the level is large
//! enough for a scan of the words to cost less than a sort; sorted otherwise, and with the
//! position table sorted, deduplicated and put into the table), so state numbers, counts and
//! counterexamples do not depend on the thread count or on scheduling. With the position table,
//! the chunks also record their successors by position when asked ([`explore_recording`]): the
//! forward adjacency that `crate::implicit` decides nonblocking and convergence over; the
//! level's sort then carries each miss's index beside its word, so that the recorded targets
//! get their positions without a second lookup ([`sort_keyed`]). No parent
//! link is stored: a counterexample is rebuilt backwards by finding, level by level, the first
//! state of the previous level that has the current one as a successor, which is the same
//! predecessor a sequential search would keep.

use std::sync::atomic::{AtomicBool, AtomicU32, AtomicU64, Ordering};
use std::time::Instant;

use rayon::prelude::*;
use serde::Serialize;

use crate::implicit::Forward;
use crate::memory::Meter;
use crate::model::{Model, Packed};
use crate::visited::{AtomicBitmap, PositionTable, SHARDS, ShardedSet, Visited};

/// How the visited set is chosen.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum VisitedMode {
    /// A bitmap when the model has an index space whose bitmaps fit [`Config::dense_limit`]
    /// and are not far emptier than a hash set would be: at most [`SMALL_BITMAP`] bytes, or at
    /// most [`BITMAP_BYTES_PER_INITIAL_STATE`] bytes per initial state (a model with many
    /// initial states and a sparse index space, like the formation closed loop, gets a hash
    /// set); else a hash set.
    #[default]
    Auto,
    /// Always a bitmap (falls back to a hash set when the model has no index space or the
    /// bitmaps would exceed the memory budget).
    Dense,
    /// Always a hash set.
    Sparse,
}

impl VisitedMode {
    /// Whether the visited set is a bitmap: `bitmap_bytes` are the two bitmaps' bytes (`None`
    /// without an index space), for a model of `initial` distinct initial states, with at most
    /// `room` bytes of memory left and the given [`Config::dense_limit`].
    pub(crate) fn dense(
        self,
        bitmap_bytes: Option<u64>,
        initial: usize,
        dense_limit: u64,
        room: u64,
    ) -> bool {
        match (self, bitmap_bytes) {
            (VisitedMode::Sparse, _) | (_, None) => false,
            (VisitedMode::Dense, Some(b)) => b <= room,
            (VisitedMode::Auto, Some(b)) => b <= room.min(auto_bitmap_bytes(initial, dense_limit)),
        }
    }
}

/// The most bytes (both bitmaps) [`VisitedMode::Auto`] gives a model of `initial` initial states
/// under `dense_limit`, memory permitting: [`SMALL_BITMAP`] always, more at
/// [`BITMAP_BYTES_PER_INITIAL_STATE`] per initial state, never beyond the limit.
fn auto_bitmap_bytes(initial: usize, dense_limit: u64) -> u64 {
    dense_limit.min(SMALL_BITMAP.max(BITMAP_BYTES_PER_INITIAL_STATE * initial as u64))
}

/// The largest index space for which [`VisitedMode::Auto`] chooses a bitmap under the default
/// [`Config::dense_limit`] (memory permitting), for a model of `initial` initial states: a
/// model with a larger space gets a hash set whatever its packing, so padding its index space
/// ([`crate::CompositionBuilder::bit_fields`]) changes nothing there.
pub fn largest_auto_bitmap_space(initial: usize) -> u64 {
    // Two bitmaps of n bits take n / 4 bytes.
    4 * auto_bitmap_bytes(initial, DEFAULT_DENSE_LIMIT)
}

/// Bitmaps up to this many bytes (both together) are always used in [`VisitedMode::Auto`].
pub const SMALL_BITMAP: u64 = 64 << 20;

/// The default [`Config::dense_limit`]: 512 MiB, two bitmaps of 2^31 bits.
pub const DEFAULT_DENSE_LIMIT: u64 = 512 << 20;

/// Larger bitmaps are used in [`VisitedMode::Auto`] when they take at most this many bytes
/// per initial state.
pub const BITMAP_BYTES_PER_INITIAL_STATE: u64 = 64;

/// Limits and resources of one run.
#[derive(Clone, Debug)]
pub struct Config {
    /// Worker threads; 0 means rayon's default (one per core).
    pub threads: usize,
    /// Stop with verdict unknown when the model has more reachable states than this.
    pub max_states: Option<u64>,
    /// Stop with verdict unknown when the process's resident memory would exceed this many
    /// bytes: measured where it can be read, else estimated (`crate::memory`). The default is
    /// the process-wide [`crate::memory::budget`].
    pub memory_budget: u64,
    /// The largest dense visited set (both bitmaps together) chosen automatically, in bytes
    /// ([`DEFAULT_DENSE_LIMIT`] unless set).
    pub dense_limit: u64,
    /// Which visited set to use.
    pub visited: VisitedMode,
    /// Decide nonblocking and convergence on a stored transition graph even when the model
    /// inverts its transitions (the reference the graph-free searches are tested against).
    pub stored_graph: bool,
    /// A planted bug, for the certificate tests only (issue 15): the sparse visited set drops
    /// every new state whose mixed hash is divisible by this number (it is neither stored nor
    /// explored), as a faulty engine would. Never set it otherwise.
    #[doc(hidden)]
    pub drop_one_in: Option<u64>,
    /// End the search after the first level in which an invariant is violated (its
    /// counterexample is still a shortest one; the other properties are then unknown).
    pub stop_at_violation: bool,
}

impl Default for Config {
    fn default() -> Self {
        Self {
            threads: 0,
            max_states: None,
            memory_budget: crate::memory::budget(),
            dense_limit: DEFAULT_DENSE_LIMIT,
            visited: VisitedMode::Auto,
            stored_graph: false,
            drop_one_in: None,
            stop_at_violation: false,
        }
    }
}

/// A snapshot reported to the progress callback after every level.
#[derive(Clone, Copy, Debug)]
pub struct Progress {
    /// The BFS depth reached.
    pub depth: usize,
    /// States found so far.
    pub states: u64,
    /// Transitions explored so far.
    pub transitions: u64,
    /// States in the frontier about to be expanded.
    pub frontier: u64,
    /// Seconds since the start.
    pub seconds: f64,
}

/// Statistics of a run (complete or not).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Stats {
    /// Reachable states found (all of them when the run is complete).
    pub states: u64,
    /// Transitions leaving the expanded states.
    pub transitions: u64,
    /// The largest BFS distance from an initial state.
    pub depth: usize,
    /// Wall-clock seconds of the run: the exploration plus, when requested, deciding
    /// nonblocking and convergence (building the transition graph where they need it).
    pub seconds: f64,
    /// States per second of the forward exploration alone.
    pub states_per_second: f64,
    /// Peak memory of the visited set, the state table and (when built) the transition graph or
    /// the backward search's bitmaps and frontiers.
    pub peak_bytes: u64,
    /// `peak_bytes / states`.
    pub bytes_per_state: f64,
    /// Bytes of the visited set alone.
    pub visited_bytes: u64,
    /// Whether the visited set was a bitmap.
    pub dense: bool,
    /// Worker threads used.
    pub threads: usize,
    /// Whether every reachable state was explored.
    pub complete: bool,
}

/// One named invariant over packed states `S`: the states satisfying `bad` must be
/// unreachable.
pub struct Invariant<'a, S = u64> {
    /// The property's name.
    pub name: String,
    /// The predicate of the bad states.
    pub bad: Box<dyn Fn(S) -> bool + Send + Sync + 'a>,
    /// An optional explanation of why a bad state is bad (shown with the counterexample).
    pub explain: Option<Box<dyn Fn(S) -> String + Send + Sync + 'a>>,
    /// Labels no reachable state may enable: a state is bad too when one of its transitions
    /// carries one (decided on the successors the search computes anyway, so only where states
    /// are expanded; the lockstep's differences, `crate::lockstep`).
    pub(crate) enables: Vec<u32>,
}

impl<'a, S> Invariant<'a, S> {
    /// An invariant "no reachable state satisfies `bad`".
    pub fn new(name: impl Into<String>, bad: impl Fn(S) -> bool + Send + Sync + 'a) -> Self {
        Self {
            name: name.into(),
            bad: Box::new(bad),
            explain: None,
            enables: Vec::new(),
        }
    }

    /// [`Invariant::new`] with an explanation of why a bad state is bad.
    pub fn explained(
        name: impl Into<String>,
        bad: impl Fn(S) -> bool + Send + Sync + 'a,
        explain: impl Fn(S) -> String + Send + Sync + 'a,
    ) -> Self {
        Self {
            explain: Some(Box::new(explain)),
            ..Self::new(name, bad)
        }
    }

    /// The invariant "no reachable state enables a transition labelled with one of `labels`".
    pub(crate) fn never_enables(name: impl Into<String>, labels: Vec<u32>) -> Self {
        Self {
            enables: labels,
            ..Self::new(name, |_| false)
        }
    }

    /// Whether the state `s`, whose transitions are `successors`, is bad.
    #[inline]
    fn hit<T>(&self, s: S, successors: &[(u32, T)]) -> bool {
        (self.bad)(s)
            || (!self.enables.is_empty()
                && successors.iter().any(|(l, _)| self.enables.contains(l)))
    }
}

/// The result of the forward search: every reachable state in level order, plus what was found
/// while expanding them.
pub(crate) struct Exploration<S: Packed> {
    /// Reachable states, level by level, each level in increasing order.
    pub(crate) states: Vec<S>,
    /// `states[level_starts[d]..level_starts[d + 1]]` is level `d`.
    pub(crate) level_starts: Vec<usize>,
    /// The first expanded state without successors.
    pub(crate) deadlock: Option<usize>,
    /// For every invariant, the first state violating it.
    pub(crate) hits: Vec<Option<usize>>,
    /// Why the run stopped early, when it did.
    pub(crate) incomplete: Option<String>,
    /// Statistics.
    pub(crate) stats: Stats,
    /// The visited bitmap in dense mode (used to number states for the graph).
    pub(crate) bitmap: Option<AtomicBitmap>,
    /// The forward adjacency over positions, recorded while the levels were expanded when the
    /// caller asked for it and the visited set gives positions ([`Visited::Positions`]): runs
    /// covering every position in order (`crate::implicit`).
    pub(crate) forward: Option<Vec<Forward>>,
}

impl<S: Packed> Exploration<S> {
    /// The level of the state at position `pos`.
    pub(crate) fn level_of(&self, pos: usize) -> usize {
        self.level_starts.partition_point(|&s| s <= pos) - 1
    }

    /// A shortest path from an initial state to the state at `pos`: the states and the labels.
    /// The predecessor chosen at each step is the first state of the previous level (in state
    /// order) that has the current state as a successor, and the label the first one leading
    /// there.
    pub(crate) fn path_to<M: Model<State = S>>(&self, model: &M, pos: usize) -> (Vec<S>, Vec<u32>) {
        let mut states = vec![self.states[pos]];
        let mut labels = Vec::new();
        let mut level = self.level_of(pos);
        while level > 0 {
            let target = *states.last().expect("nonempty");
            let prev = &self.states[self.level_starts[level - 1]..self.level_starts[level]];
            let found = prev.par_iter().find_map_first(|&s| {
                let mut buf = Vec::new();
                model.successors(s, &mut buf);
                buf.iter()
                    .find(|&&(_, t)| t == target)
                    .map(|&(l, _)| (s, l))
            });
            let (s, l) = found.expect("a state of level d has a predecessor in level d-1");
            states.push(s);
            labels.push(l);
            level -= 1;
        }
        states.reverse();
        labels.reverse();
        (states, labels)
    }
}

/// The largest chunk of a level handed to one worker at a time.
pub(crate) const CHUNK: usize = 1024;

/// The smallest chunk of a level handed to one worker at a time.
pub(crate) const MIN_CHUNK: usize = 32;

/// Levels smaller than this are expanded by the calling worker alone.
pub(crate) const SEQUENTIAL: usize = 1024;

/// Per-worker accumulator of one level.
struct Acc<S> {
    new: Vec<S>,
    transitions: u64,
    deadlock: Option<usize>,
    hits: Vec<Option<usize>>,
    outside: Option<u64>,
    buf: Vec<(u32, S)>,
    /// The successors bound for the hash set, by shard, inserted once per chunk (one lock per
    /// shard and chunk instead of one per successor).
    pending: Vec<Vec<S>>,
    /// With [`Visited::Positions`]: per state of the chunk, where its successors end in
    /// `pending[0]` and whether it has a self-loop whose label is not exempt; the successors'
    /// positions (`u32::MAX` for a state not seen before the level).
    ends: Vec<(u32, bool)>,
    found: Vec<u32>,
    /// With [`Visited::Positions`]: the chunks expanded, each with its states not seen before
    /// the level and, when recorded, its forward adjacency.
    parts: Vec<Part<S>>,
}

/// One chunk of a level expanded with [`Visited::Positions`].
struct Part<S> {
    /// The successors not in the table before the level (with repetitions).
    misses: Vec<S>,
    /// The chunk's forward adjacency, when recorded: the targets not in the table before the
    /// level hold their index into `misses` until the level is numbered.
    forward: Option<Forward>,
    /// The indices of those targets in `forward`'s targets.
    unresolved: Vec<u32>,
}

/// Looks up the successors of one chunk of states (from position `base`) gathered in `acc`
/// ([`Acc::ends`], [`Acc::pending`]) in the position table: the states not found become the
/// part's misses (except those the planted bug `drop` drops), and the forward adjacency is
/// recorded when `record` (the exempt labels of self-loops) is given.
fn look_up<S: Packed>(
    table: &PositionTable,
    states: &[S],
    acc: &mut Acc<S>,
    base: usize,
    record: bool,
    drop: impl Fn(S) -> bool,
) -> Part<S> {
    let pending = &acc.pending[0];
    acc.found.clear();
    table.find_all(states, pending, &mut acc.found);
    let mut part = Part {
        misses: Vec::new(),
        forward: record.then(|| Forward::new(base, acc.ends.len())),
        unresolved: Vec::new(),
    };
    let mut at = 0usize;
    for &(end, looped) in &acc.ends {
        let before = part.forward.as_ref().map_or(0, |f| f.targets.len());
        for (&t, &p) in pending[at..end as usize]
            .iter()
            .zip(&acc.found[at..end as usize])
        {
            if p != u32::MAX {
                if let Some(f) = &mut part.forward {
                    f.targets.push(p);
                }
            } else if !drop(t) {
                if let Some(f) = &mut part.forward {
                    part.unresolved.push(f.targets.len() as u32);
                    f.targets.push(part.misses.len() as u32);
                }
                part.misses.push(t);
            }
        }
        if let Some(f) = &mut part.forward {
            f.end_node(before, looped);
        }
        at = end as usize;
    }
    acc.ends.clear();
    acc.pending[0].clear();
    part
}

fn min_opt(a: Option<usize>, b: Option<usize>) -> Option<usize> {
    match (a, b) {
        (Some(x), Some(y)) => Some(x.min(y)),
        (x, None) => x,
        (None, y) => y,
    }
}

/// Inserts the successors in `acc.buf` into the dense visited set; returns how many were new.
/// With `scan`, the new states are read back from the bitmap after the level, else they are
/// pushed. (One pass: a first pass of plain loads to overlap the cache misses cost more, in
/// mispredicted branches, than it saved, on the transfer line and on the grid alike.)
#[inline]
fn insert_dense<S: Packed>(
    seen: &AtomicBitmap,
    scan: bool,
    space_end: u64,
    acc: &mut Acc<S>,
) -> u64 {
    let mut fresh = 0;
    for &(_, t) in &acc.buf {
        let i = t.index();
        if i >= space_end {
            acc.outside = Some(i);
        } else if seen.test_and_set(i) {
            if !scan {
                acc.new.push(t);
            }
            fresh += 1;
        }
    }
    fresh
}

/// Appends to `out`, in increasing order, the states set in `seen` but not in `known` (a
/// plain copy of `seen` as of the last read), and brings `known` up to date. No worker may
/// write `seen` meanwhile.
pub(crate) fn read_new<S: Packed>(seen: &AtomicBitmap, known: &mut [u64], out: &mut Vec<S>) {
    const WORDS: usize = 4096;
    let read = |ci: usize, words: &[AtomicU64], old: &mut [u64], out: &mut Vec<S>| {
        for (k, (w, o)) in words.iter().zip(old).enumerate() {
            let now = w.load(Ordering::Relaxed);
            let mut bits = now & !*o;
            if bits == 0 {
                continue;
            }
            *o = now;
            let base = ((ci * WORDS + k) as u64) << 6;
            while bits != 0 {
                out.push(S::from_index(base + bits.trailing_zeros() as u64));
                bits &= bits - 1;
            }
        }
    };
    if known.len() <= 4 * WORDS {
        // A few thousand words are read faster than the other workers wake up.
        for (ci, (words, old)) in seen
            .words()
            .chunks(WORDS)
            .zip(known.chunks_mut(WORDS))
            .enumerate()
        {
            read(ci, words, old, out);
        }
        return;
    }
    let parts: Vec<Vec<S>> = seen
        .words()
        .par_chunks(WORDS)
        .zip(known.par_chunks_mut(WORDS))
        .enumerate()
        .map(|(ci, (words, old))| {
            let mut part = Vec::new();
            read(ci, words, old, &mut part);
            part
        })
        .collect();
    for p in parts {
        out.extend_from_slice(&p);
    }
}

/// Removes the repetitions from `v[start..]`, which is sorted (`Vec::dedup` on a tail).
pub(crate) fn dedup_from<T: PartialEq + Copy>(v: &mut Vec<T>, start: usize) {
    let mut k = start;
    for i in start..v.len() {
        if k == start || v[i] != v[k - 1] {
            v[k] = v[i];
            k += 1;
        }
    }
    v.truncate(k);
}

/// Why a level expanded with [`Visited::Positions`] was not numbered.
enum Unnumbered {
    /// More states than the state budget allows.
    Budget,
    /// The position table could not grow for this many states.
    Memory(u64),
    /// More states than 32-bit positions number.
    Positions,
}

/// Numbers the new states of a level expanded with [`Visited::Positions`]: the parts' misses,
/// sorted and deduplicated, appended to `states` and put into the table, and the recorded
/// targets among them resolved to their positions ([`sort_keyed`] where the sort can carry
/// each miss's index, else looked up in the table once it is filled). Returns the level's
/// forward adjacency (when recorded) and the bytes the sort and the resolution borrowed; on
/// failure `states` is as before the level. `room(states_bytes, more)` says whether the table
/// may grow by `more` bytes beside the states' `states_bytes`.
fn number_level<S: Packed>(
    states: &mut Vec<S>,
    accs: &mut [Acc<S>],
    table: &mut PositionTable,
    max_states: u64,
    room: impl Fn(u64, u64) -> bool,
) -> (Result<Vec<Forward>, Unnumbered>, u64) {
    let start = states.len();
    let key = std::mem::size_of::<S>() as u64;
    let mut parts: Vec<Part<S>> = accs.iter_mut().flat_map(|a| a.parts.drain(..)).collect();
    // Where each part's misses start among the level's.
    let offsets: Vec<usize> = parts
        .iter()
        .scan(0, |at, p| {
            let first = *at;
            *at += p.misses.len();
            Some(first)
        })
        .collect();
    let misses: usize = parts.iter().map(|p| p.misses.len()).sum();
    let recorded = parts.iter().any(|p| p.forward.is_some());
    let keyed = if recorded {
        sort_keyed(states, &mut parts, &offsets, misses)
    } else {
        None
    };
    let scratch = match &keyed {
        // The keys with the sort's buffer, then the keys with the positions.
        Some(_) => 16 * misses as u64,
        None => {
            states.reserve_exact(misses);
            for p in &parts {
                states.extend_from_slice(&p.misses);
            }
            // A one-word state is ordered as its word: a radix sort, with a buffer the size of
            // the level (the closed loop's bit-field words use 34 bits of 64, and bytes that
            // are the same in every state take no pass).
            radsort::sort_by_key(&mut states[start..], |s| s.word(0));
            dedup_from(states, start);
            misses as u64 * key
        }
    };
    let total = states.len() as u64;
    let why = if total > max_states {
        Some(Unnumbered::Budget)
    } else if total >= u32::MAX as u64 {
        Some(Unnumbered::Positions)
    } else {
        let states_bytes = (states.capacity() * std::mem::size_of::<S>()) as u64;
        table
            .insert_from(states, start, |more| room(states_bytes, more))
            .err()
            .map(|_| Unnumbered::Memory(total))
    };
    if let Some(why) = why {
        states.truncate(start);
        return (Err(why), scratch);
    }
    let (states, table) = (&*states, &*table);
    let forward = parts
        .into_par_iter()
        .zip(offsets)
        .filter_map(|(p, offset)| {
            let mut f = p.forward?;
            match &keyed {
                Some(at) => {
                    for &k in &p.unresolved {
                        let k = k as usize;
                        f.targets[k] = at[offset + f.targets[k] as usize].load(Ordering::Relaxed);
                    }
                }
                None => {
                    let mut found = Vec::with_capacity(p.misses.len());
                    table.find_all(states, &p.misses, &mut found);
                    for &k in &p.unresolved {
                        let k = k as usize;
                        f.targets[k] = found[f.targets[k] as usize];
                    }
                }
            }
            debug_assert!(
                p.unresolved
                    .iter()
                    .all(|&k| f.targets[k as usize] != u32::MAX),
                "a new state is in the table"
            );
            f.targets.shrink_to_fit();
            Some(f)
        })
        .collect();
    (Ok(forward), scratch)
}

/// Sorts the parts' misses (one-word states) together with their indices, as keys of one word
/// each, the state's word above the miss's index among all the parts' `misses` (part `i`'s
/// from `offsets[i]`), when both fit in 64 bits (else `None`, and nothing changes); appends
/// the distinct states to `states` in increasing order and returns each miss's position
/// there: the resolution then needs no lookup. The keys are written part by part and read
/// back in pieces that start at a new state, on the run's workers; the radix sort between is
/// sequential (`rdst`'s parallel one was no faster on the closed loop's levels of 191,090 and
/// 195,246 misses). The parts let their misses go.
fn sort_keyed<S: Packed>(
    states: &mut Vec<S>,
    parts: &mut [Part<S>],
    offsets: &[usize],
    misses: usize,
) -> Option<Vec<AtomicU32>> {
    if S::WORDS != 1 {
        return None;
    }
    let used = parts
        .par_iter()
        .map(|p| p.misses.iter().fold(0, |a, s| a | s.word(0)))
        .reduce(|| 0, |a, b| a | b);
    let index_bits = usize::BITS - misses.leading_zeros();
    let word_bits = u64::BITS - used.leading_zeros();
    if misses == 0 || word_bits + index_bits > u64::BITS {
        return None;
    }
    let mut keys = vec![0u64; misses];
    let ends = offsets.iter().skip(1).chain([&misses]);
    let lengths = offsets.iter().zip(ends).map(|(first, end)| end - first);
    let jobs: Vec<_> = parts
        .iter_mut()
        .zip(split_lengths(&mut keys, lengths))
        .zip(offsets)
        .collect();
    jobs.into_par_iter().for_each(|((p, out), &first)| {
        for (i, (k, s)) in out.iter_mut().zip(&p.misses).enumerate() {
            *k = s.word(0) << index_bits | (first + i) as u64;
        }
        p.misses = Vec::new();
    });
    radsort::sort(&mut keys);
    let word = |k: u64| k >> index_bits;
    // Pieces of about equal size, each starting at a new state.
    let pieces = 4 * rayon::current_num_threads();
    let mut bounds = vec![0usize];
    for c in 1..pieces {
        let mut b = (c * misses / pieces).max(*bounds.last().expect("nonempty"));
        while b > 0 && b < misses && word(keys[b]) == word(keys[b - 1]) {
            b += 1;
        }
        if b < misses && b > *bounds.last().expect("nonempty") {
            bounds.push(b);
        }
    }
    bounds.push(misses);
    let distinct = |piece: &[u64]| {
        1 + piece
            .windows(2)
            .filter(|w| word(w[0]) != word(w[1]))
            .count()
    };
    let counts: Vec<usize> = bounds
        .par_windows(2)
        .map(|w| distinct(&keys[w[0]..w[1]]))
        .collect();
    let start = states.len();
    states.resize(start + counts.iter().sum::<usize>(), S::default());
    let at = crate::memory::zeroed::<AtomicU32>(misses);
    let firsts = counts.iter().scan(start, |at, &c| {
        let first = *at;
        *at += c;
        Some(first)
    });
    let jobs: Vec<_> = bounds
        .windows(2)
        .map(|w| &keys[w[0]..w[1]])
        .zip(split_lengths(&mut states[start..], counts.iter().copied()))
        .zip(firsts)
        .collect();
    let mask = (1u64 << index_bits) - 1;
    jobs.into_par_iter().for_each(|((piece, out), first)| {
        let mut k = 0usize;
        for (i, &key) in piece.iter().enumerate() {
            if i > 0 && word(key) != word(piece[i - 1]) {
                k += 1;
            }
            out[k] = S::from_index(word(key));
            at[(key & mask) as usize].store((first + k) as u32, Ordering::Relaxed);
        }
    });
    Some(at)
}

/// `v` cut into consecutive pieces of the given `lengths` (which add up to at most its
/// length), for the workers to fill side by side.
pub(crate) fn split_lengths<T>(
    mut v: &mut [T],
    lengths: impl Iterator<Item = usize>,
) -> Vec<&mut [T]> {
    let mut pieces = Vec::new();
    for n in lengths {
        let (piece, rest) = v.split_at_mut(n);
        pieces.push(piece);
        v = rest;
    }
    pieces
}

/// Explores `model` breadth first. Must run inside the thread pool of the run.
pub(crate) fn explore<M: Model>(
    model: &M,
    config: &Config,
    invariants: &[Invariant<'_, M::State>],
    progress: Option<&(dyn Fn(&Progress) + Sync)>,
    threads: usize,
) -> Exploration<M::State> {
    explore_recording(model, config, invariants, progress, threads, None)
}

/// [`explore`], recording the forward adjacency over positions ([`Exploration::forward`]) when
/// `record` gives the labels whose self-loops are exempt and the visited set gives positions.
pub(crate) fn explore_recording<M: Model>(
    model: &M,
    config: &Config,
    invariants: &[Invariant<'_, M::State>],
    progress: Option<&(dyn Fn(&Progress) + Sync)>,
    threads: usize,
    record: Option<&[u32]>,
) -> Exploration<M::State> {
    let t0 = Instant::now();
    let mut init = Vec::new();
    model.init_states(&mut init);
    init.sort_unstable();
    init.dedup();

    let space = model.index_space();
    // What the process already holds (the model, its initial states) is measured, so the room
    // left is what the budget allows beyond it.
    let meter = Meter::new(config.memory_budget);
    let room = config.memory_budget.saturating_sub(meter.last());
    let bitmap_bytes = space.map(|n| 2 * AtomicBitmap::bytes_for(n));
    let dense = config
        .visited
        .dense(bitmap_bytes, init.len(), config.dense_limit, room);
    let mut visited = if dense {
        let n = space.expect("dense implies an index space");
        Visited::Dense {
            seen: AtomicBitmap::new(n),
            known: vec![0; AtomicBitmap::bytes_for(n) as usize / 8],
        }
    } else if M::State::WORDS == 1 {
        Visited::Positions(PositionTable::new(init.len()))
    } else {
        Visited::Sparse(ShardedSet::new())
    };
    let fixed_bytes = if dense { visited.bytes() } else { 0 };
    // Bytes per state besides the bitmap: the state table, plus the hash set in sparse mode
    // (the table of words at worst three eighths full, the sharded set at worst half full).
    let key = std::mem::size_of::<M::State>() as u64;
    let per_state: u64 = match &visited {
        Visited::Dense { .. } => key,
        Visited::Positions(_) => key + PositionTable::MAX_BYTES_PER_STATE,
        Visited::Sparse(_) => key + 2 * ShardedSet::<M::State>::SLOT_BYTES,
    };

    let mut incomplete = None;
    let over_budget = |states: u64| {
        format!(
            "memory budget of {} bytes exceeded after {states} states ({} MiB resident)",
            config.memory_budget,
            meter.last() >> 20
        )
    };
    if meter.exceeds(
        fixed_bytes + init.len() as u64 * per_state,
        init.len() as u64 * per_state,
    ) {
        // Not even the initial states fit: nothing is allocated for them.
        incomplete = Some(over_budget(0));
        init.clear();
    }
    if let Some(k) = space.and_then(|n| init.par_iter().position_first(|s| s.index() >= n)) {
        incomplete = Some(format!(
            "the model's initial state {:?} lies outside its index space",
            init[k]
        ));
        init.truncate(k);
    }
    // The initial states are distinct (sorted and deduplicated): all of them are new.
    let states: Vec<M::State> = init;
    match &mut visited {
        Visited::Dense { seen, known } => {
            for &s in &states {
                let i = s.index();
                known[(i >> 6) as usize] |= 1 << (i & 63);
                seen.test_and_set(i);
            }
        }
        Visited::Sparse(set) => set.insert_distinct(&states),
        Visited::Positions(table) => table
            .insert_from(&states, 0, |_| true)
            .expect("room is always granted"),
    }
    // The transitions are recorded only where the visited set gives positions.
    let record = record.filter(|_| matches!(visited, Visited::Positions(_)));
    let mut forward: Vec<Forward> = Vec::new();
    let mut forward_bytes = 0u64;
    let mut states = states;
    let mut level_starts = vec![0, states.len()];
    let mut transitions = 0u64;
    let mut deadlock = None;
    let mut hits: Vec<Option<usize>> = vec![None; invariants.len()];
    let max_states = config.max_states.unwrap_or(u64::MAX);
    if states.len() as u64 > max_states {
        incomplete = Some(format!(
            "state budget exceeded: more than {max_states} states"
        ));
    }
    let space_end = space.unwrap_or(u64::MAX);
    let discovered = AtomicU64::new(states.len() as u64);
    let stop = AtomicBool::new(false);
    let mut peak = fixed_bytes + states.capacity() as u64 * key + visited.bytes();

    while incomplete.is_none() {
        let d = level_starts.len() - 2;
        let (lo, hi) = (level_starts[d], level_starts[d + 1]);
        if lo == hi {
            level_starts.pop();
            break;
        }
        if let Some(cb) = progress {
            cb(&Progress {
                depth: d,
                states: states.len() as u64,
                transitions,
                frontier: (hi - lo) as u64,
                seconds: t0.elapsed().as_secs_f64(),
            });
        }
        // Read the next level back from its bitmap when scanning the words costs less than
        // sorting, judged by the size of the current level.
        let scan = match &visited {
            Visited::Dense { seen, .. } => seen.words().len() as u64 <= 8 * (hi - lo) as u64,
            Visited::Sparse(_) | Visited::Positions(_) => false,
        };
        let n_inv = invariants.len();
        let fresh_acc = || Acc {
            new: Vec::new(),
            transitions: 0,
            deadlock: None,
            hits: vec![None; n_inv],
            outside: None,
            buf: Vec::new(),
            pending: Vec::new(),
            ends: Vec::new(),
            found: Vec::new(),
            parts: Vec::new(),
        };
        // Expands the states `chunk`, the first of which is at position `base`.
        let expand = |mut acc: Acc<M::State>, base: usize, chunk: &[M::State]| {
            if stop.load(Ordering::Relaxed) {
                return acc;
            }
            let mut fresh = 0u64;
            for (k, &s) in chunk.iter().enumerate() {
                let pos = base + k;
                acc.buf.clear();
                model.successors(s, &mut acc.buf);
                if acc.buf.is_empty() && acc.deadlock.is_none() {
                    acc.deadlock = Some(pos);
                }
                acc.transitions += acc.buf.len() as u64;
                fresh += match &visited {
                    Visited::Dense { seen, .. } => insert_dense(seen, scan, space_end, &mut acc),
                    Visited::Positions(_) => {
                        // Self-loops need no lookup: the state is its own successor.
                        if acc.pending.is_empty() {
                            acc.pending = vec![Vec::new()];
                        }
                        let mut looped = false;
                        for &(l, t) in &acc.buf {
                            if t == s {
                                looped |= record.is_some_and(|exempt| !exempt.contains(&l));
                            } else {
                                acc.pending[0].push(t);
                            }
                        }
                        acc.ends.push((acc.pending[0].len() as u32, looped));
                        0
                    }
                    Visited::Sparse(_) => {
                        if acc.pending.is_empty() {
                            acc.pending = vec![Vec::new(); SHARDS];
                        }
                        for &(_, t) in &acc.buf {
                            let mixed = t.hash64().wrapping_mul(0x9e37_79b9_7f4a_7c15) >> 32;
                            if config.drop_one_in.is_some_and(|d| mixed % d == 0) {
                                continue;
                            }
                            acc.pending[ShardedSet::<M::State>::shard_of(t)].push(t);
                        }
                        0
                    }
                };
                for (i, inv) in invariants.iter().enumerate() {
                    if acc.hits[i].is_none() && inv.hit(s, &acc.buf) {
                        acc.hits[i] = Some(pos);
                    }
                }
            }
            match &visited {
                Visited::Sparse(set) => {
                    for (shard, xs) in acc.pending.iter_mut().enumerate() {
                        if !xs.is_empty() {
                            fresh += set.insert_shard(shard, xs, &mut acc.new);
                            xs.clear();
                        }
                    }
                }
                Visited::Positions(table) if !acc.pending.is_empty() => {
                    let drop = |t: M::State| {
                        config.drop_one_in.is_some_and(|d| {
                            (t.hash64().wrapping_mul(0x9e37_79b9_7f4a_7c15) >> 32) % d == 0
                        })
                    };
                    let part = look_up(table, &states, &mut acc, base, record.is_some(), drop);
                    fresh += part.misses.len() as u64;
                    acc.parts.push(part);
                }
                _ => {}
            }
            // With positions, `fresh` counts the new states with their repetitions: at most
            // the states the level adds, exact only once it is numbered.
            let total = discovered.fetch_add(fresh, Ordering::Relaxed) + fresh;
            meter.count(chunk.len() as u64);
            // Still to come this level: the state table's share of the new states.
            let pending = total.saturating_sub(hi as u64) * key;
            let over = total > max_states && !matches!(visited, Visited::Positions(_));
            if over || meter.exceeds(fixed_bytes + total * per_state + forward_bytes, pending) {
                stop.store(true, Ordering::Relaxed);
            }
            acc
        };
        let level = &states[lo..hi];
        let mut accs: Vec<Acc<M::State>> = if threads == 1 || level.len() < SEQUENTIAL {
            // A small level costs less than waking the other workers.
            vec![expand(fresh_acc(), lo, level)]
        } else {
            // Chunks small enough for every worker to get several, so that a level of a few
            // thousand states is still shared evenly.
            let chunk = (level.len() / (8 * threads)).clamp(MIN_CHUNK, CHUNK);
            level
                .par_chunks(chunk)
                .enumerate()
                .fold(fresh_acc, |acc, (ci, c)| expand(acc, lo + ci * chunk, c))
                .collect()
        };

        let total = discovered.load(Ordering::Relaxed);
        if let Some(t) = accs.iter().find_map(|a| a.outside) {
            incomplete = Some(format!(
                "the model produced state {t} outside its index space {}",
                space.unwrap_or(0)
            ));
        } else if stop.load(Ordering::Relaxed) {
            incomplete = Some(if total > max_states {
                format!("state budget exceeded: more than {max_states} states")
            } else {
                over_budget(total)
            });
        }
        // The bytes the level's sort borrows beside the states.
        let mut scratch = 0;
        if incomplete.is_none()
            && let Visited::Positions(table) = &mut visited
        {
            let room = |states_bytes: u64, more: u64| {
                let held = fixed_bytes + states_bytes + forward_bytes;
                !meter.exceeds(held + more, more)
            };
            let (numbered, borrowed) =
                number_level(&mut states, &mut accs, table, max_states, room);
            scratch = borrowed;
            match numbered {
                Ok(parts) => {
                    for f in parts {
                        forward_bytes += f.bytes();
                        forward.push(f);
                    }
                    discovered.store(states.len() as u64, Ordering::Relaxed);
                }
                Err(why) => {
                    incomplete = Some(match why {
                        Unnumbered::Budget => {
                            format!("state budget exceeded: more than {max_states} states")
                        }
                        Unnumbered::Memory(total) => over_budget(total),
                        Unnumbered::Positions => format!(
                            "more than {} states: the visited set numbers them in 32 bits",
                            u32::MAX - 1
                        ),
                    });
                }
            }
        }
        if incomplete.is_some() {
            // The partial level is dropped: what is reported stays independent of scheduling.
            break;
        }
        for a in &accs {
            transitions += a.transitions;
            deadlock = min_opt(deadlock, a.deadlock);
            for (h, x) in hits.iter_mut().zip(&a.hits) {
                *h = min_opt(*h, *x);
            }
        }
        match &mut visited {
            // Numbered already.
            Visited::Positions(_) => {}
            Visited::Dense { seen, known } if scan => read_new(seen, known, &mut states),
            v => {
                let start = states.len();
                // Exactly the room the level needs: a table grown by doubling holds up to twice
                // the states it has.
                states.reserve_exact(accs.iter().map(|a| a.new.len()).sum());
                for a in accs {
                    states.extend_from_slice(&a.new);
                }
                if M::State::WORDS == 1 {
                    // A one-word state is ordered as its word: a radix sort, with a buffer the
                    // size of the level (the closed loop's bit-field words use 34 bits of 64,
                    // and bytes that are the same in every state take no pass).
                    radsort::sort_by_key(&mut states[start..], |s| s.word(0));
                    scratch = (states.len() - start) as u64 * key;
                } else {
                    states[start..].par_sort_unstable();
                }
                if let Visited::Dense { known, .. } = v {
                    for &t in &states[start..] {
                        let i = t.index();
                        known[(i >> 6) as usize] |= 1 << (i & 63);
                    }
                }
            }
        }
        level_starts.push(states.len());
        peak = peak.max(visited.bytes() + states.capacity() as u64 * key + scratch + forward_bytes);
        // A reading takes some microseconds (14 here, from `/proc/self/status`) with the other
        // workers idle: after a level small enough for one worker, the readings every
        // `Meter::EVERY` states counted suffice (the closed loop has 85 such levels of 95).
        if hi - lo >= SEQUENTIAL {
            meter.read();
        }
        if config.stop_at_violation && hits.iter().any(Option::is_some) {
            incomplete = Some("stopped at the first violation".into());
        }
    }
    if incomplete.is_some() {
        // Invariants of the discovered but unexpanded level are still decided exactly.
        let d = level_starts.len() - 2;
        let (lo, hi) = (level_starts[d], level_starts[d + 1]);
        for (i, inv) in invariants.iter().enumerate() {
            if hits[i].is_none() {
                hits[i] = states[lo..hi]
                    .par_iter()
                    .position_first(|&s| (inv.bad)(s))
                    .map(|k| lo + k);
            }
        }
    }
    let seconds = t0.elapsed().as_secs_f64();
    let n = states.len() as u64;
    let visited_bytes = visited.bytes();
    peak = peak.max(visited_bytes + states.capacity() as u64 * key + forward_bytes);
    let stats = Stats {
        states: n,
        transitions,
        depth: level_starts.len().saturating_sub(2),
        seconds,
        states_per_second: if seconds > 0.0 {
            n as f64 / seconds
        } else {
            0.0
        },
        peak_bytes: peak,
        bytes_per_state: if n > 0 { peak as f64 / n as f64 } else { 0.0 },
        visited_bytes,
        dense,
        threads,
        complete: incomplete.is_none(),
    };
    let incomplete_none = incomplete.is_none();
    let bitmap = match visited {
        Visited::Dense { seen, .. } => Some(seen),
        Visited::Sparse(_) | Visited::Positions(_) => None,
    };
    Exploration {
        states,
        level_starts,
        deadlock,
        hits,
        incomplete,
        stats,
        bitmap,
        forward: (record.is_some() && incomplete_none).then(|| {
            forward.sort_unstable_by_key(|f| f.first);
            forward
        }),
    }
}
