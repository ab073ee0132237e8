//! Nonblocking and convergence after a sparse exploration, without a stored transition graph
//! (DESIGN.md section 6), over the reachable states by exploration position: their *forward*
//! adjacency ([`Forward`], one 32-bit position per transition other than a self-loop), which
//! the exploration records where its visited set gives positions (`crate::explore`) and
//! [`forward_pass`] tabulates otherwise (over a rank [`Index`]), is turned into the *reverse*
//! adjacency ([`Reverse`]), and both properties are decided over them; the witnesses'
//! shortest paths are walked back over the reverse one ([`path_to`]).
//!
//! - [`first_blocking`]: a backward breadth-first search from the marked states over the
//!   reverse adjacency (the closed loop's predecessors, tabulated: the model's own
//!   `Model::predecessors` is not needed, and where it confirms every candidate by a forward
//!   step, as for the closed loop, tabulating is several times cheaper).
//! - The cyclic core: the unmarked states that lie on, or between, cycles of unmarked states,
//!   by peeling in parallel (the Kahn elimination of `crate::graph`'s `cyclic_core`, with
//!   the same result, its unique fixpoint), both over the reverse adjacency ([`cyclic_core`]):
//!   first the states that lead to no cycle (out-degree zero), then, among the states left,
//!   the states no cycle leads to (in-degree zero, over their transitions among each other).
//!   What remains is empty exactly when the unmarked part is acyclic, self-loops of exempt
//!   labels aside.
//!
//! The results are sets (and minima over exploration positions), so they do not depend on the
//! order in which the parallel passes fill the adjacency: the same for every thread count.
//!
//! Memory per reachable state, at the peak (`docs/checker.md` gives the totals), beside the
//! states in exploration order (`8 N` bytes for `N`-word states): the forward adjacency (4
//! bytes per transition other than a self-loop and one per state) with, while the reverse
//! adjacency is filled from it, the reverse one's offsets (4) and sources (4 per transition);
//! or, in the searches, the reverse adjacency with one 32-bit counter (4) and a few bits, and,
//! for the second half of the cyclic core, 12 bytes per state that leads to a cycle and 4 per
//! transition among those states. The rank index of [`forward_pass`], when the exploration did
//! not record the adjacency, adds `8 N + 4` and its directory while the pass runs.

use std::sync::atomic::{AtomicBool, AtomicU32, Ordering};

use bitvec::prelude::*;
use rayon::prelude::*;

use crate::explore::{CHUNK, Exploration};
use crate::model::{Model, Packed};
use crate::visited::AtomicBitmap;

/// The fewest states per bucket of the index's directory, on average: the directory takes as
/// many of the order keys' top bits as make at most `len / BUCKET` buckets, so a bucket holds 8
/// to 32 states on average, and a rank is found by one load of the directory and a binary
/// search of one bucket (a cache line or two of states when the keys spread evenly).
const BUCKET: usize = 8;

/// The reachable states in increasing order, and the exploration position of each.
pub(crate) struct Index<S> {
    pub(crate) sorted: Vec<S>,
    position: Vec<u32>,
    /// The directory: the states whose [`Packed::order_key`] minus `min`, shifted right by
    /// `shift`, is `j` are `sorted[dir[j]..dir[j + 1]]`.
    dir: Vec<u32>,
    min: u128,
    shift: u32,
    /// The rank of every state of the model's index space ([`u32::MAX`] for an unreached
    /// one), when [`Index::densify`] found it small enough: a lookup is then one load.
    dense: Option<Vec<u32>>,
}

impl<S: Packed> Index<S> {
    /// The index of the states `states` in exploration order (taken: see [`Index::into_states`]).
    pub(crate) fn build(states: Vec<S>) -> Self {
        let mut position: Vec<u32> = (0..states.len() as u32).collect();
        // A stable sort, since it merges runs: the exploration numbers every level in state
        // order, so the states come as one sorted run per level (half the time of an unstable
        // sort on the closed loop, for a buffer of 4 bytes per state while it runs).
        position.par_sort_by_key(|&p| states[p as usize]);
        let sorted: Vec<S> = position.par_iter().map(|&p| states[p as usize]).collect();
        drop(states);
        let (min, max) = match (sorted.first(), sorted.last()) {
            (Some(a), Some(b)) => (a.order_key(), b.order_key()),
            _ => (0, 0),
        };
        // About one bucket per BUCKET states: the span's top bits, as many as that takes.
        let span_bits = 128 - (max - min).leading_zeros();
        let want_bits = (sorted.len() / BUCKET).max(1).ilog2();
        let shift = span_bits.saturating_sub(want_bits).min(127);
        let buckets = ((max - min) >> shift) as usize + 1;
        let mut dir = Vec::with_capacity(buckets + 1);
        dir.push(0u32);
        let mut at = 0usize;
        for j in 1..=buckets {
            while at < sorted.len() && (((sorted[at].order_key() - min) >> shift) as usize) < j {
                at += 1;
            }
            dir.push(at as u32);
        }
        Self {
            sorted,
            position,
            dir,
            min,
            shift,
            dense: None,
        }
    }

    /// Tabulates the rank of every state of the index space `space` (the model's
    /// `Model::index_space`) when that takes at most `max_bytes`; returns whether it did.
    pub(crate) fn densify(&mut self, space: Option<u64>, max_bytes: u64) -> bool {
        let Some(space) = space else {
            return false;
        };
        if space.saturating_mul(4) > max_bytes || self.sorted.len() >= u32::MAX as usize {
            return false;
        }
        let mut dense = vec![u32::MAX; space as usize];
        for (r, s) in self.sorted.iter().enumerate() {
            dense[s.index() as usize] = r as u32;
        }
        self.dense = Some(dense);
        true
    }

    /// The states in exploration order again.
    #[cfg(any(test, feature = "distributed"))]
    pub(crate) fn into_states(self) -> Vec<S> {
        let mut states = vec![S::default(); self.sorted.len()];
        for (&s, &p) in self.sorted.iter().zip(&self.position) {
            states[p as usize] = s;
        }
        states
    }

    /// The bytes it takes.
    pub(crate) fn bytes(&self) -> u64 {
        let key = std::mem::size_of::<S>() as u64;
        (key + 4) * self.sorted.len() as u64
            + 4 * self.dir.len() as u64
            + self.dense.as_ref().map_or(0, |d| 4 * d.len() as u64)
    }

    /// The rank of a reachable state; `None` for a state that was never reached.
    #[inline]
    pub(crate) fn rank(&self, s: S) -> Option<usize> {
        if let Some(d) = &self.dense {
            return d
                .get(s.index() as usize)
                .filter(|&&r| r != u32::MAX)
                .map(|&r| r as usize);
        }
        let j = s.order_key().checked_sub(self.min)? >> self.shift;
        let j = usize::try_from(j)
            .ok()
            .filter(|&j| j + 1 < self.dir.len())?;
        let (lo, hi) = (self.dir[j] as usize, self.dir[j + 1] as usize);
        self.sorted[lo..hi].binary_search(&s).ok().map(|i| lo + i)
    }

    pub(crate) fn len(&self) -> usize {
        self.sorted.len()
    }

    /// The exploration position of rank `r` (its place in the states the index was built
    /// from).
    #[inline]
    pub(crate) fn position(&self, r: usize) -> usize {
        self.position[r] as usize
    }
}
/// The bytes the searches of this module take at most for `x`, the states included: the
/// tabulation of the forward adjacency when the exploration did not record it (a rank index
/// beside the states), the reverse adjacency while it is built from the forward one, or the
/// searches over it (its offsets and sources, a counter and a few bits per state, and the
/// second peel of the cyclic core, for as many states and transitions as there are at
/// worst), whichever is more.
pub(crate) fn estimate_bytes<S: Packed>(x: &Exploration<S>) -> u64 {
    let key = std::mem::size_of::<S>() as u64;
    let n = x.states.len() as u64;
    let t = x.stats.transitions;
    // 4 bytes per transition and one per state.
    let forward = 4 * t + n;
    let tabulate = match x.forward {
        Some(_) => 0,
        None => (key + 5) * n + forward,
    };
    let reverse = forward + 4 * n + 4 * t + n / 8;
    let searches = 8 * n + 4 * t + n / 2 + (12 * n + 4 * t);
    key * n + tabulate.max(reverse).max(searches)
}

/// Whether the searches apply: a complete exploration whose positions and transitions are
/// counted in 32 bits.
pub(crate) fn applies<S: Packed>(x: &Exploration<S>) -> bool {
    x.incomplete.is_none()
        && x.states.len() < u32::MAX as usize
        && x.stats.transitions < u32::MAX as u64
}

/// The successors other than self-loops of a run of consecutive nodes (exploration positions,
/// or ranks of an [`Index`]), as node numbers, node by node: each node's count in `degrees`
/// (255 stands for a count of 255 or more, which `large` gives). The exploration records it
/// while it expands a chunk of a level; [`forward_pass`] tabulates it from the successors.
pub(crate) struct Forward {
    /// The run's first node.
    pub(crate) first: usize,
    /// The successors of the run's nodes, one node after the other.
    pub(crate) targets: Vec<u32>,
    degrees: Vec<u8>,
    large: Vec<(u32, u32)>,
    /// The nodes of the run with a self-loop whose label is not exempt.
    looped: Vec<u32>,
}

impl Forward {
    /// An empty run from node `first`, with room for `nodes` nodes.
    pub(crate) fn new(first: usize, nodes: usize) -> Self {
        Self {
            first,
            targets: Vec::with_capacity(2 * nodes),
            degrees: Vec::with_capacity(nodes),
            large: Vec::new(),
            looped: Vec::new(),
        }
    }

    /// Ends the run's next node: its successors are the targets pushed since there were
    /// `before`; `looped` when it has a self-loop whose label is not exempt.
    #[inline]
    pub(crate) fn end_node(&mut self, before: usize, looped: bool) {
        let k = self.degrees.len();
        let d = self.targets.len() - before;
        self.degrees.push(d.min(255) as u8);
        if d >= 255 {
            self.large.push((k as u32, d as u32));
        }
        if looped {
            self.looped.push((self.first + k) as u32);
        }
    }

    /// The out-degree of each node of the run, in node order.
    fn degrees(&self) -> impl Iterator<Item = usize> + '_ {
        let mut large = self.large.iter().peekable();
        self.degrees
            .iter()
            .enumerate()
            .map(move |(k, &d)| match large.peek() {
                Some(&&(j, big)) if d == 255 && j as usize == k => {
                    large.next();
                    big as usize
                }
                _ => d as usize,
            })
    }

    /// The bytes it takes.
    pub(crate) fn bytes(&self) -> u64 {
        4 * self.targets.capacity() as u64
            + self.degrees.capacity() as u64
            + 8 * (self.large.capacity() + self.looped.capacity()) as u64
    }
}

/// The nodes `0..n` of the runs `forward` with a self-loop whose label is not exempt.
fn looped(n: usize, forward: &[Forward]) -> BitVec {
    let mut bits = bitvec![0; n];
    for f in forward {
        for &r in &f.looped {
            bits.set(r as usize, true);
        }
    }
    bits
}

/// Runs `fill(a, piece)` on the workers for each piece of `v` from `a` to the next of the
/// increasing `bounds` (the first 0, the last `v.len()`).
fn for_ranges<T: Send>(v: &mut [T], bounds: &[usize], fill: impl Fn(usize, &mut [T]) + Sync) {
    let lengths = bounds.windows(2).map(|w| w[1] - w[0]);
    let jobs: Vec<_> = crate::explore::split_lengths(v, lengths)
        .into_iter()
        .zip(bounds.iter().copied())
        .collect();
    jobs.into_par_iter().for_each(|(piece, a)| fill(a, piece));
}

/// Turns the cursors of a fill by offsets (`cursors[q]` was where node `q`'s entries start and
/// stands at the next node's start once they are filled) back into the offsets: each moves up
/// one, and the first node starts at `first`.
fn shift_into_offsets(cursors: &mut [u32], first: u32) {
    for q in (1..cursors.len()).rev() {
        cursors[q] = cursors[q - 1];
    }
    if let Some(c) = cursors.first_mut() {
        *c = first;
    }
}

/// Tabulates the forward adjacency of `nodes` (the states in node order) by one parallel pass
/// over the model's successors, `node` numbering each successor (`None` only for a state never
/// reached, which a complete exploration never gives); `exempt` labels of self-loops do not
/// count as loops.
pub(crate) fn forward_pass<M: Model>(
    model: &M,
    nodes: &[M::State],
    node: impl Fn(M::State) -> Option<u32> + Sync,
    exempt: &[u32],
) -> Vec<Forward> {
    let n = nodes.len();
    (0..n.div_ceil(CHUNK))
        .into_par_iter()
        .map(|c| {
            let first = c * CHUNK;
            let last = (first + CHUNK).min(n);
            let mut f = Forward::new(first, last - first);
            let mut buf = Vec::new();
            for &s in &nodes[first..last] {
                buf.clear();
                model.successors(s, &mut buf);
                let (before, mut looped) = (f.targets.len(), false);
                for &(l, t) in &buf {
                    if t == s {
                        looped |= !exempt.contains(&l);
                    } else {
                        f.targets
                            .push(node(t).expect("a complete exploration reached every successor"));
                    }
                }
                f.end_node(before, looped);
            }
            f.targets.shrink_to_fit();
            f
        })
        .collect()
}

/// The reverse adjacency of the reachable states over nodes (exploration positions, or ranks
/// for [`Reverse::build`]): every transition `r -> q` with `q != r` appears once (with
/// multiplicity) in the sources of `q`; self-loops are summarized by one bit per state.
pub(crate) struct Reverse {
    /// Where each node's sources start in `sources` (and, last, their number).
    offsets: Vec<u32>,
    /// The sources of the transitions into each node, node after node, in increasing order.
    sources: Vec<u32>,
    /// One counter per state (the out-degree peel's): each state's out-degree when built (its
    /// transitions other than self-loops, with multiplicity), which [`cyclic_core`] uses up;
    /// zero after it.
    counters: Vec<AtomicU32>,
    /// Whether [`cyclic_core`] has used the out-degrees up.
    degrees_used: AtomicBool,
    /// The states with a self-loop whose label is not exempt (convergence).
    bad_loop: BitVec,
    /// The bytes it held at most while it was built.
    build_peak: u64,
}

impl Reverse {
    /// The reverse adjacency over the ranks of `index`, tabulated by one parallel pass over
    /// the model's successors ([`forward_pass`]); `exempt` labels of self-loops do not count
    /// as loops.
    pub(crate) fn build<M: Model>(model: &M, index: &Index<M::State>, exempt: &[u32]) -> Self {
        let forward = forward_pass(
            model,
            &index.sorted,
            |t| index.rank(t).map(|r| r as u32),
            exempt,
        );
        Self::from_forward(index.len(), forward)
    }

    /// The reverse adjacency of the forward adjacency `forward` (runs covering the nodes
    /// `0..n` in order), which it lets go. The nodes are cut into one range per worker, and
    /// each worker reads every run's targets and counts, then fills in, only the transitions
    /// into its own range: plain loads and stores, no atomic read-modify-write (whose locked
    /// instructions took most of the time of a fill shared by all workers), and the sources
    /// of each node come in increasing order. Every worker reads all of `forward`, a stream
    /// of 4 bytes per transition, which costs less than the random writes it saves.
    pub(crate) fn from_forward(n: usize, mut forward: Vec<Forward>) -> Self {
        let kept: u64 = forward.iter().map(Forward::bytes).sum();
        let bad_loop = looped(n, &forward);
        let workers = rayon::current_num_threads().max(1);
        // The in-degrees, over ranges of about as many nodes each.
        let mut offsets = vec![0u32; n + 1];
        let even: Vec<usize> = (0..=workers).map(|c| c * n / workers).collect();
        for_ranges(&mut offsets[..n], &even, |a, counts| {
            for f in &forward {
                for &q in &f.targets {
                    if let Some(c) = counts.get_mut((q as usize).wrapping_sub(a)) {
                        *c += 1;
                    }
                }
            }
        });
        // The in-degrees become where each node's sources start (`offsets[n]` the total).
        let mut total = 0u32;
        for o in &mut offsets {
            let d = *o;
            *o = total;
            total += d;
        }
        let mut sources = vec![0u32; total as usize];
        let held = 4 * (offsets.len() + sources.len()) as u64 + n as u64 / 8;
        // The fill, over ranges of about as many transitions each: each range's offsets are
        // its cursors, moved back after.
        let mut cuts: Vec<usize> = (0..=workers)
            .map(|c| {
                let want = (c as u64 * total as u64 / workers as u64) as u32;
                offsets[..n].partition_point(|&o| o < want)
            })
            .collect();
        cuts[workers] = n;
        let lengths = cuts
            .windows(2)
            .map(|w| (offsets[w[1]] - offsets[w[0]]) as usize);
        let pieces = crate::explore::split_lengths(&mut sources, lengths);
        let lengths = cuts.windows(2).map(|w| w[1] - w[0]);
        let jobs: Vec<_> = crate::explore::split_lengths(&mut offsets[..n], lengths)
            .into_iter()
            .zip(pieces)
            .zip(cuts.iter().copied())
            .collect();
        jobs.into_par_iter().for_each(|((cursors, piece), a)| {
            let Some(&base) = cursors.first() else {
                return;
            };
            for f in &forward {
                let mut at = 0usize;
                for (k, d) in f.degrees().enumerate() {
                    let r = (f.first + k) as u32;
                    for &q in &f.targets[at..at + d] {
                        if let Some(c) = cursors.get_mut((q as usize).wrapping_sub(a)) {
                            piece[(*c - base) as usize] = r;
                            *c += 1;
                        }
                    }
                    at += d;
                }
            }
            shift_into_offsets(cursors, base);
        });
        // The successors are let go; their out-degrees stay, as the counters.
        forward.par_iter_mut().for_each(|f| f.targets = Vec::new());
        let counters = crate::memory::zeroed::<AtomicU32>(n);
        let build_peak = (held + kept)
            .max(held + 4 * n as u64 + forward.iter().map(Forward::bytes).sum::<u64>());
        forward.par_iter().for_each(|f| {
            for (k, d) in f.degrees().enumerate() {
                counters[f.first + k].store(d as u32, Ordering::Relaxed);
            }
        });
        drop(forward);
        Self {
            offsets,
            sources,
            counters,
            degrees_used: AtomicBool::new(false),
            bad_loop,
            build_peak,
        }
    }

    /// The bytes it takes.
    pub(crate) fn bytes(&self) -> u64 {
        4 * (self.offsets.len() + self.sources.len() + self.counters.len()) as u64
            + self.bad_loop.len() as u64 / 8
    }

    /// The bytes it took at most, while it was built or since.
    pub(crate) fn peak_bytes(&self) -> u64 {
        self.bytes().max(self.build_peak)
    }

    /// The sources of the transitions into node `q` (one per transition).
    #[inline]
    pub(crate) fn sources(&self, q: usize) -> impl Iterator<Item = usize> + '_ {
        let (lo, hi) = (self.offsets[q] as usize, self.offsets[q + 1] as usize);
        self.sources[lo..hi].iter().map(|&x| x as usize)
    }
}

/// The position of the first reachable state (in exploration order) that cannot reach a marked
/// state (those not in `unmarked`, [`unmarked`]), by a backward search over the reverse
/// adjacency over positions.
pub(crate) fn first_blocking(rev: &Reverse, unmarked: &BitVec) -> Option<usize> {
    let n = unmarked.len();
    let co = AtomicBitmap::new(n as u64);
    let frontier: Vec<usize> = (0..n)
        .into_par_iter()
        .with_min_len(CHUNK)
        .filter(|&p| !unmarked[p] && co.test_and_set(p as u64))
        .collect();
    // A set, whatever the order: each position is pushed once (test-and-set), by whichever
    // worker finds it first.
    drain(frontier, |q, next| {
        for p in rev.sources(q) {
            if !co.get(p as u64) && co.test_and_set(p as u64) {
                next.push(p);
            }
        }
    });
    (0..n).into_par_iter().find_first(|&p| !co.get(p as u64))
}

/// A shortest path from an initial state to position `p` over the reverse adjacency over
/// positions, with `level_starts` the exploration's levels: the states and the labels. It is
/// the path `Exploration::path_to` finds by running the successors of the levels before it:
/// at each step the predecessor in the previous level that comes first in state order (the
/// least position among the sources there), and the first label leading from it.
pub(crate) fn path_to<M: Model>(
    model: &M,
    states: &[M::State],
    rev: &Reverse,
    level_starts: &[usize],
    p: usize,
) -> (Vec<M::State>, Vec<u32>) {
    let mut level = level_starts.partition_point(|&s| s <= p) - 1;
    let mut path = vec![p];
    let mut q = p;
    while level > 0 {
        let before = level_starts[level - 1]..level_starts[level];
        q = rev
            .sources(q)
            .filter(|p| before.contains(p))
            .min()
            .expect("a state of level d has a predecessor in level d-1");
        path.push(q);
        level -= 1;
    }
    path.reverse();
    let path: Vec<M::State> = path.iter().map(|&q| states[q]).collect();
    let mut buf = Vec::new();
    let labels = path
        .windows(2)
        .map(|w| {
            buf.clear();
            model.successors(w[0], &mut buf);
            buf.iter()
                .find(|&&(_, t)| t == w[1])
                .map(|&(l, _)| l)
                .expect("the predecessor has the state as a successor")
        })
        .collect();
    (path, labels)
}

/// The cyclic core of the unmarked states over positions, and which of them have a self-loop
/// whose label is not exempt.
pub(crate) struct Core {
    pub(crate) alive: BitVec,
    pub(crate) bad_loop: BitVec,
    /// The bytes its second peel took beside the reverse adjacency ([`peel_unreached`]).
    pub(crate) bytes: u64,
}

/// The unmarked states of `states`, a word of them at a time.
pub(crate) fn unmarked<M: Model>(model: &M, states: &[M::State]) -> BitVec {
    let n = states.len();
    let words: Vec<usize> = (0..n.div_ceil(usize::BITS as usize))
        .into_par_iter()
        .map(|w| {
            let first = w * usize::BITS as usize;
            (first..(first + usize::BITS as usize).min(n))
                .filter(|&p| !model.is_marked(states[p]))
                .fold(0usize, |bits, p| bits | 1 << (p - first))
        })
        .collect();
    let mut bits = BitVec::<usize, Lsb0>::from_vec(words);
    bits.truncate(n);
    bits
}

/// The cyclic core of the unmarked reachable states `alive` ([`unmarked`]): the states that
/// lie on, or between, cycles of unmarked states. First the states that lead to no cycle are
/// peeled (out-degree zero inside the set, over the reverse adjacency `rev`), then, among the
/// states left (those that lead to a cycle, usually few), the states no cycle leads to
/// (in-degree zero inside them, over their transitions among each other, inverted from `rev`:
/// [`peel_unreached`]). Peeling in either order leaves the same set, the unique fixpoint of
/// both eliminations: a state some cycle leads to and that leads to one has every state of
/// such paths in the set. Self-loops count only when their label was not exempt when `rev` was
/// built.
pub(crate) fn cyclic_core(rev: &Reverse, mut alive: BitVec) -> Core {
    let n = alive.len();
    assert!(
        !rev.degrees_used.swap(true, Ordering::Relaxed),
        "the cyclic core consumes the out-degrees of its reverse adjacency: one core per build"
    );
    let bad_loop = &rev.bad_loop;
    let counters = &rev.counters;
    // Out-degrees inside the set (the counters hold every state's out-degree: take away the
    // transitions into the states outside it, the marked ones), then peel the states that lead
    // to no cycle.
    {
        let alive = &alive;
        (0..n)
            .into_par_iter()
            .with_min_len(CHUNK)
            .filter(|&q| !alive[q])
            .for_each(|q| {
                for p in rev.sources(q) {
                    if alive[p] {
                        counters[p].fetch_sub(1, Ordering::Relaxed);
                    }
                }
            });
    }
    peel(&mut alive, counters, bad_loop, |q| rev.sources(q));
    let bytes = peel_unreached(rev, &mut alive);
    counters
        .par_iter()
        .for_each(|c| c.store(0, Ordering::Relaxed));
    Core {
        alive,
        bad_loop: bad_loop.clone(),
        bytes,
    }
}

/// The second half of [`cyclic_core`]: peels from `alive`, the states that lead to a cycle
/// (each with its out-degree inside them in `rev`'s counters, as the first half leaves them),
/// the states no cycle among them leads to. Their transitions among each other are inverted
/// from `rev` into an adjacency over their ranks in `alive` (the counters hold each one's rank
/// meanwhile), and peeled by in-degree. Returns the bytes it took: 12 per state of `alive`
/// and 4 per transition among them, and a few bits.
fn peel_unreached(rev: &Reverse, alive: &mut BitVec) -> u64 {
    let members: Vec<u32> = alive.iter_ones().map(|q| q as u32).collect();
    let m = members.len();
    if m == 0 {
        return 0;
    }
    let counters = &rev.counters;
    // Where each member's successors start among the members' transitions (its out-degree
    // inside them, in the counters): the fill's cursors, shifted into offsets after it.
    let offsets: Vec<AtomicU32> = std::iter::once(0)
        .chain(members.iter().scan(0u32, |total, &q| {
            *total += counters[q as usize].load(Ordering::Relaxed);
            Some(*total)
        }))
        .map(AtomicU32::new)
        .collect();
    let edges = offsets[m].load(Ordering::Relaxed) as usize;
    // The counters hold the members' ranks from here on.
    members
        .par_iter()
        .enumerate()
        .for_each(|(j, &q)| counters[q as usize].store(j as u32, Ordering::Relaxed));
    let targets = crate::memory::zeroed::<AtomicU32>(edges);
    let in_degrees: Vec<AtomicU32> = {
        let set: &BitVec = alive;
        members
            .par_iter()
            .enumerate()
            .map(|(j, &q)| {
                let mut d = 0;
                for p in rev.sources(q as usize).filter(|&p| set[p]) {
                    let i = counters[p].load(Ordering::Relaxed) as usize;
                    let slot = offsets[i].fetch_add(1, Ordering::Relaxed);
                    targets[slot as usize].store(j as u32, Ordering::Relaxed);
                    d += 1;
                }
                AtomicU32::new(d)
            })
            .collect()
    };
    let mut offsets: Vec<u32> = offsets.into_iter().map(AtomicU32::into_inner).collect();
    shift_into_offsets(&mut offsets, 0);
    let mut local = bitvec![1; m];
    let local_loops: BitVec = members.iter().map(|&q| rev.bad_loop[q as usize]).collect();
    peel(&mut local, &in_degrees, &local_loops, |i| {
        let (lo, hi) = (offsets[i] as usize, offsets[i + 1] as usize);
        targets[lo..hi]
            .iter()
            .map(|t| t.load(Ordering::Relaxed) as usize)
    });
    for j in local.iter_zeros() {
        alive.set(members[j] as usize, false);
    }
    12 * m as u64 + 4 * edges as u64 + 3 * m as u64 / 8
}

/// Peels from `alive` every state whose counter is zero and that has no self-loop counted as a
/// loop (`bad_loop`), and then every state the peeled ones bring to zero: `neighbours(q)` are
/// the states whose counters `q` counts towards (once per transition). A
/// state's counter reaches zero once, when the last of the transitions it counts is peeled:
/// each state is pushed once, and the workers peel what the sequential elimination peels (its
/// result is the unique fixpoint), in parallel ([`drain`]).
fn peel<I: Iterator<Item = usize>>(
    alive: &mut BitVec,
    counters: &[AtomicU32],
    bad_loop: &BitVec,
    neighbours: impl Fn(usize) -> I + Sync,
) {
    const _: () = assert!(usize::BITS == 64, "a bit vector's words are the bitmap's");
    let n = alive.len();
    let set: &BitVec = alive;
    let count = |q: usize| counters[q].load(Ordering::Relaxed);
    let frontier: Vec<usize> = (0..n)
        .into_par_iter()
        .with_min_len(CHUNK)
        .filter(|&q| set[q] && count(q) == 0 && !bad_loop[q])
        .collect();
    let peeled = AtomicBitmap::new(n as u64);
    drain(frontier, |q, next| {
        peeled.test_and_set(q as u64);
        for r in neighbours(q) {
            if set[r] && counters[r].fetch_sub(1, Ordering::Relaxed) == 1 && !bad_loop[r] {
                next.push(r);
            }
        }
    });
    // Both keep bit `r` in word `r / 64` at `1 << (r % 64)`: a word at a time.
    for (a, p) in alive.as_raw_mut_slice().iter_mut().zip(peeled.words()) {
        *a &= !(p.load(Ordering::Relaxed) as usize);
    }
}

/// The fewest states a worker keeps for itself before it shares the rest of its stack.
const SHARE: usize = 256;

/// Runs `step` on every state of `frontier` and on every state a step pushes, in parallel and
/// in no fixed order: the searches' results are sets (and a peel's is its unique fixpoint), so
/// they do not depend on it. Each worker takes its states from a stack of its own and hands
/// all but [`SHARE`] of them to an idle worker once the stack holds twice that, instead of
/// waiting for each other at the end of every level: the level-synchronous rounds this
/// replaced took 91 levels for the backward search over the paper's phase-1 closed loop and
/// 118 and 121 for its two peels, and the searches 19.4 against 14.4 ms in all.
fn drain(frontier: Vec<usize>, step: impl Fn(usize, &mut Vec<usize>) + Sync) {
    fn work<'s, F: Fn(usize, &mut Vec<usize>) + Sync>(
        scope: &rayon::Scope<'s>,
        mut stack: Vec<usize>,
        step: &'s F,
    ) {
        while let Some(q) = stack.pop() {
            step(q, &mut stack);
            if stack.len() >= 2 * SHARE {
                let shared = stack.split_off(SHARE);
                scope.spawn(move |scope| work(scope, shared, step));
            }
        }
    }
    let step = &step;
    rayon::scope(|scope| {
        for chunk in frontier.chunks(CHUNK) {
            let stack = chunk.to_vec();
            scope.spawn(move |scope| work(scope, stack, step));
        }
    });
}

/// The position of the reachable state `s` in `states`, whose levels (`level_starts`) are each
/// in increasing order: a binary search of every level (for the few steps of a witness).
fn position_in_levels<S: Packed>(states: &[S], level_starts: &[usize], s: S) -> Option<usize> {
    level_starts
        .windows(2)
        .find_map(|w| states[w[0]..w[1]].binary_search(&s).ok().map(|i| w[0] + i))
}

impl Core {
    /// The position of the state of the core that comes first in exploration order.
    pub(crate) fn first(&self) -> Option<usize> {
        self.alive.first_one()
    }

    /// A walk inside the core from position `start` until it closes a cycle: the states
    /// visited and the index where the cycle begins (the last state repeats that one). At each
    /// step it takes the successor in the core that comes first in exploration order, as the
    /// stored graph's walk does.
    pub(crate) fn walk_to_cycle<M: Model>(
        &self,
        model: &M,
        states: &[M::State],
        level_starts: &[usize],
        start: usize,
    ) -> (Vec<M::State>, usize) {
        let mut walk = vec![start];
        let mut at = rustc_hash::FxHashMap::default();
        at.insert(start, 0usize);
        let mut buf = Vec::new();
        let mut q = start;
        loop {
            if self.bad_loop[q] {
                let i = walk.len() - 1;
                walk.push(q);
                return (walk.iter().map(|&p| states[p]).collect(), i);
            }
            buf.clear();
            model.successors(states[q], &mut buf);
            let next = buf
                .iter()
                .filter(|&&(_, t)| t != states[q])
                .filter_map(|&(_, t)| position_in_levels(states, level_starts, t))
                .filter(|&t| self.alive[t])
                .min()
                .expect("a state of the cyclic core has a successor in it");
            walk.push(next);
            if let Some(&i) = at.get(&next) {
                return (walk.iter().map(|&p| states[p]).collect(), i);
            }
            at.insert(next, walk.len() - 1);
            q = next;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Wide;
    use proptest::prelude::*;

    /// Every member of `states` has its rank in the sorted, deduplicated set, and the states
    /// next to members that are not members have none.
    fn ranks_agree<S: Packed>(states: Vec<S>, neighbours: impl Fn(S) -> Vec<S>) {
        let mut set = states.clone();
        set.sort_unstable();
        set.dedup();
        let mut order = set.clone();
        // Exploration order other than sorted order, so positions and ranks differ.
        order.reverse();
        let index = Index::build(order);
        assert_eq!(index.len(), set.len());
        for (r, &s) in set.iter().enumerate() {
            assert_eq!(index.rank(s), Some(r), "{s:?}");
            for t in neighbours(s) {
                if set.binary_search(&t).is_err() {
                    assert_eq!(index.rank(t), None, "{t:?}");
                }
            }
        }
        assert_eq!(index.into_states().len(), set.len());
    }

    /// A hub with `fan` successors (one of them twice), which go back to it and on to the next
    /// one, a self-loop of label 7 on state 2 and of label 9 (exempt) on state 3.
    struct Fan {
        fan: u64,
    }

    impl Model for Fan {
        type State = u64;
        fn init_states(&self, out: &mut Vec<u64>) {
            out.push(0);
        }
        fn successors(&self, s: u64, out: &mut Vec<(u32, u64)>) {
            if s == 0 {
                out.extend((1..=self.fan).map(|t| (0, t)));
                out.push((1, 5));
            } else {
                out.push((2, 0));
                out.push((3, s % self.fan + 1));
            }
            match s {
                2 => out.push((7, 2)),
                3 => out.push((9, 3)),
                _ => {}
            }
        }
    }

    /// The one-pass tabulation gives every state its sources with multiplicity, also past the
    /// one-byte out-degree (a hub of 300 successors), and the self-loops that are not exempt.
    #[test]
    fn the_reverse_adjacency_is_the_inverse_of_the_successors() {
        for fan in [6, 254, 255, 300] {
            let model = Fan { fan };
            // Exploration order other than sorted order.
            let index = Index::build((0..=fan).rev().collect());
            let rev = Reverse::build(&model, &index, &[9]);
            let mut want = vec![Vec::new(); index.len()];
            let mut buf = Vec::new();
            for r in 0..index.len() {
                buf.clear();
                model.successors(index.sorted[r], &mut buf);
                for &(_, t) in &buf {
                    if t != index.sorted[r] {
                        want[index.rank(t).unwrap()].push(r);
                    }
                }
            }
            for (q, w) in want.iter_mut().enumerate() {
                let mut got: Vec<usize> = rev.sources(q).collect();
                got.sort_unstable();
                w.sort_unstable();
                assert_eq!(&got, w, "fan {fan}, state {q}");
            }
            let looped: Vec<usize> = rev.bad_loop.iter_ones().collect();
            assert_eq!(looped, vec![index.rank(2).unwrap()], "fan {fan}");
            assert!(rev.peak_bytes() >= rev.bytes());
        }
    }

    fn u64_neighbours(s: u64) -> Vec<u64> {
        vec![s.wrapping_add(1), s.wrapping_sub(1), 0, u64::MAX]
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]

        /// Spread keys, keys clustered in a narrow range at a high offset (most buckets
        /// empty, a few full), and a few keys far from the rest.
        #[test]
        fn rank_is_exact_for_u64(
            spread in proptest::collection::vec(any::<u64>(), 0..300),
            base in any::<u64>(),
            cluster in proptest::collection::vec(0u64..64, 0..300),
            outliers in proptest::collection::vec(any::<u64>(), 0..3),
        ) {
            ranks_agree(spread, u64_neighbours);
            let mut skewed: Vec<u64> = cluster.iter().map(|&c| base.wrapping_add(c)).collect();
            skewed.extend(outliers);
            ranks_agree(skewed, u64_neighbours);
        }

        /// Wide states compare by their last word first; the directory keys on the top two.
        #[test]
        fn rank_is_exact_for_wide_states(
            words in proptest::collection::vec((0u64..4, 0u64..4, any::<u64>()), 0..300),
        ) {
            let w3: Vec<Wide<3>> = words.iter().map(|&(a, b, c)| Wide([c, a, b])).collect();
            ranks_agree(w3, |Wide([c, a, b])| {
                vec![Wide([c.wrapping_add(1), a, b]), Wide([c, a + 1, b]), Wide([c, a, b + 1])]
            });
            let w2: Vec<Wide<2>> = words.iter().map(|&(a, _, c)| Wide([c, a])).collect();
            ranks_agree(w2, |Wide([c, a])| vec![Wide([c.wrapping_add(1), a]), Wide([c, a + 1])]);
            let pairs: Vec<(u64, u64)> = words.iter().map(|&(a, _, c)| (a, c)).collect();
            ranks_agree(pairs, |(a, c)| vec![(a, c.wrapping_add(1)), (a + 1, c)]);
        }
    }
}
