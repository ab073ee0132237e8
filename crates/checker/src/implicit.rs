//! Nonblocking and convergence after a sparse exploration, without the forward transition graph
//! (DESIGN.md section 6): the reachable states are indexed by rank, the model's successors are
//! run twice more to tabulate its *reverse* adjacency (one 32-bit source rank per transition),
//! and both properties are decided over it.
//!
//! - [`first_blocking`]: a backward breadth-first search from the marked states over the
//!   reverse adjacency (the closed loop's predecessors, tabulated: the model's own
//!   `Model::predecessors` is not needed, and where it confirms every candidate by a forward
//!   step, as for the closed loop, tabulating is several times cheaper).
//! - [`cyclic_core`]: the unmarked states that lie on, or between, cycles of unmarked states,
//!   by peeling in parallel rounds (the Kahn elimination of `crate::graph`'s `cyclic_core`, with
//!   the same result, its unique fixpoint):
//!   first the states that lead to no cycle (out-degree zero, over the reverse adjacency), then
//!   the states no cycle leads to (in-degree zero, over the model's successors of the states
//!   peeled). What remains is empty exactly when the unmarked part is acyclic, self-loops of
//!   exempt labels aside.
//!
//! The results are sets (and minima over exploration positions), so they do not depend on the
//! order in which the parallel passes fill the adjacency: the same for every thread count.
//!
//! Memory per reachable state, at the peak (`docs/checker.md` gives the totals): the sorted
//! index (`8 N` bytes for `N`-word states), its map back to exploration positions (4) and its
//! directory (4 bytes per bucket of 8 to 32 states on average), the
//! adjacency's offsets (4) and one 32-bit counter (4), 4 bytes per transition other than a
//! self-loop, and a few bits. The states in exploration order are moved into the index while
//! it lives and rebuilt from it afterwards, so they are not held twice.

use std::sync::atomic::{AtomicU32, Ordering};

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
        position.par_sort_unstable_by_key(|&p| states[p as usize]);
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
    #[cfg(feature = "distributed")]
    pub(crate) fn position(&self, r: usize) -> usize {
        self.position[r] as usize
    }
}

/// The bytes the searches of this module take at most for `x`: the index with the states
/// (while it is built and while they are rebuilt), or the index, the adjacency, its counters
/// and bits, whichever is more.
pub(crate) fn estimate_bytes<S: Packed>(x: &Exploration<S>) -> u64 {
    let key = std::mem::size_of::<S>() as u64;
    let n = x.states.len() as u64;
    let swap = (2 * key + 4) * n;
    let searches = (key + 4 + 4 + 4 + 1) * n + 4 * x.stats.transitions;
    swap.max(searches)
}

/// Whether the searches apply: a complete exploration whose ranks and transitions are counted
/// in 32 bits.
pub(crate) fn applies<S: Packed>(x: &Exploration<S>) -> bool {
    x.incomplete.is_none()
        && x.states.len() < u32::MAX as usize
        && x.stats.transitions < u32::MAX as u64
}

/// The reverse adjacency of the reachable states over ranks: every transition `r -> q` with
/// `q != r` appears once (with multiplicity) in the sources of `q`; self-loops are summarized
/// by one bit per state.
pub(crate) struct Reverse {
    offsets: Vec<u32>,
    sources: Vec<AtomicU32>,
    /// One counter per state, zero between uses (the peels' degrees).
    counters: Vec<AtomicU32>,
    /// The states with a self-loop whose label is not exempt (convergence).
    bad_loop: BitVec,
}

/// Runs `f(rank, successors)` for every rank in `ranks`, in parallel chunks; `f`'s results are
/// collected, chunk by chunk in rank order.
fn for_successors<M, R, F>(model: &M, index: &Index<M::State>, ranks: &[usize], f: F) -> Vec<R>
where
    M: Model,
    R: Send,
    F: Fn(usize, &[(u32, M::State)], &mut Vec<R>) + Sync,
{
    ranks
        .par_chunks(CHUNK)
        .flat_map_iter(|chunk| {
            let mut buf = Vec::new();
            let mut out = Vec::new();
            for &r in chunk {
                buf.clear();
                model.successors(index.sorted[r], &mut buf);
                f(r, &buf, &mut out);
            }
            out
        })
        .collect()
}

impl Reverse {
    /// Tabulates the reverse adjacency by two parallel passes over the model's successors (the
    /// first counts every state's predecessors, the second fills them in); `exempt` labels of
    /// self-loops do not count as loops.
    pub(crate) fn build<M: Model>(model: &M, index: &Index<M::State>, exempt: &[u32]) -> Self {
        let n = index.len();
        let all: Vec<usize> = (0..n).collect();
        let counters: Vec<AtomicU32> = (0..n).map(|_| AtomicU32::new(0)).collect();
        let rank = |t| {
            index
                .rank(t)
                .expect("a complete exploration reached every successor")
        };
        let loops: Vec<usize> = for_successors(model, index, &all, |r, succ, out| {
            let s = index.sorted[r];
            let mut looped = false;
            for &(l, t) in succ {
                if t == s {
                    looped |= !exempt.contains(&l);
                } else {
                    counters[rank(t)].fetch_add(1, Ordering::Relaxed);
                }
            }
            if looped {
                out.push(r);
            }
        });
        let mut bad_loop = bitvec![0; n];
        for r in loops {
            bad_loop.set(r, true);
        }
        let mut offsets = Vec::with_capacity(n + 1);
        let mut total = 0u32;
        offsets.push(0);
        for c in &counters {
            total += c.load(Ordering::Relaxed);
            offsets.push(total);
        }
        let sources: Vec<AtomicU32> = (0..total).map(|_| AtomicU32::new(0)).collect();
        // Each transition takes the last free slot of its target (the counter counts down).
        for_successors(model, index, &all, |r, succ, _: &mut Vec<()>| {
            let s = index.sorted[r];
            for &(_, t) in succ {
                if t != s {
                    let q = rank(t);
                    let k = counters[q].fetch_sub(1, Ordering::Relaxed) - 1;
                    sources[(offsets[q] + k) as usize].store(r as u32, Ordering::Relaxed);
                }
            }
        });
        Self {
            offsets,
            sources,
            counters,
            bad_loop,
        }
    }

    /// The bytes it takes.
    pub(crate) fn bytes(&self) -> u64 {
        4 * (self.offsets.len() + self.sources.len() + self.counters.len()) as u64
            + self.bad_loop.len() as u64 / 8
    }

    /// The sources of the transitions into rank `q` (one per transition).
    #[inline]
    pub(crate) fn sources(&self, q: usize) -> impl Iterator<Item = usize> + '_ {
        self.sources[self.offsets[q] as usize..self.offsets[q + 1] as usize]
            .iter()
            .map(|x| x.load(Ordering::Relaxed) as usize)
    }

    /// Sets every counter to zero.
    fn clear_counters(&self) {
        self.counters
            .par_iter()
            .for_each(|c| c.store(0, Ordering::Relaxed));
    }
}

/// The exploration position of the first reachable state that cannot reach a marked state,
/// by a backward search over the reverse adjacency.
pub(crate) fn first_blocking<M: Model>(
    model: &M,
    index: &Index<M::State>,
    rev: &Reverse,
) -> Option<usize> {
    let n = index.len();
    let co = AtomicBitmap::new(n as u64);
    let mut frontier: Vec<usize> = (0..n)
        .into_par_iter()
        .filter(|&r| model.is_marked(index.sorted[r]) && co.test_and_set(r as u64))
        .collect();
    let mut found = frontier.len();
    while !frontier.is_empty() && found < n {
        // Each level in parallel chunks; a rank enters the next level once (test-and-set).
        frontier = frontier
            .par_chunks(CHUNK)
            .flat_map_iter(|chunk| {
                let mut next = Vec::new();
                for &q in chunk {
                    for p in rev.sources(q) {
                        if !co.get(p as u64) && co.test_and_set(p as u64) {
                            next.push(p);
                        }
                    }
                }
                next
            })
            .collect();
        found += frontier.len();
    }
    (0..n)
        .into_par_iter()
        .filter(|&r| !co.get(r as u64))
        .map(|r| index.position[r] as usize)
        .min()
}

/// The cyclic core of the unmarked states, and which of them have a self-loop whose label is
/// not exempt, both over ranks of the index.
pub(crate) struct Core {
    pub(crate) alive: BitVec,
    pub(crate) bad_loop: BitVec,
}

/// The cyclic core of the unmarked reachable states (self-loops count only when their label
/// was not exempt when `rev` was built). A state with such a self-loop lies on a cycle and is
/// never peeled.
pub(crate) fn cyclic_core<M: Model>(model: &M, index: &Index<M::State>, rev: &Reverse) -> Core {
    let n = index.len();
    let unmarked: Vec<bool> = (0..n)
        .into_par_iter()
        .map(|r| !model.is_marked(index.sorted[r]))
        .collect();
    let mut alive: BitVec = unmarked.iter().copied().collect();
    drop(unmarked);
    let bad_loop = &rev.bad_loop;
    let counters = &rev.counters;
    let live: Vec<usize> = alive.iter_ones().collect();
    // Out-degrees inside the unmarked states, then peel the states that lead to no cycle.
    {
        let alive = &alive;
        live.par_chunks(CHUNK).for_each(|chunk| {
            for &q in chunk {
                for p in rev.sources(q) {
                    if alive[p] {
                        counters[p].fetch_add(1, Ordering::Relaxed);
                    }
                }
            }
        });
    }
    let count = |q: usize| counters[q].load(Ordering::Relaxed);
    let frontier: Vec<usize> = live
        .par_iter()
        .copied()
        .filter(|&q| count(q) == 0 && !bad_loop[q])
        .collect();
    // A state's counter reaches zero once, when the last of its successors inside the set
    // is peeled: each state enters a round once, and the rounds peel what the sequential
    // elimination peels (its result is the unique fixpoint), in parallel.
    let peeled = peel(n, frontier, |q, next| {
        for p in rev.sources(q) {
            if alive[p] && counters[p].fetch_sub(1, Ordering::Relaxed) == 1 && !bad_loop[p] {
                next.push(p);
            }
        }
    });
    clear_peeled(&mut alive, &peeled);
    rev.clear_counters();
    // In-degrees inside what is left, then peel the states no cycle leads to (over the model's
    // successors of each state peeled).
    let live: Vec<usize> = alive.iter_ones().collect();
    {
        let alive = &alive;
        live.par_chunks(CHUNK).for_each(|chunk| {
            for &q in chunk {
                let d = rev.sources(q).filter(|&p| alive[p]).count() as u32;
                counters[q].store(d, Ordering::Relaxed);
            }
        });
    }
    let frontier: Vec<usize> = live
        .par_iter()
        .copied()
        .filter(|&q| count(q) == 0 && !bad_loop[q])
        .collect();
    let peeled = peel_with_buffer(n, frontier, |q, buf: &mut Vec<(u32, M::State)>, next| {
        let s = index.sorted[q];
        buf.clear();
        model.successors(s, buf);
        for &(_, t) in buf.iter() {
            if t == s {
                continue;
            }
            let r = index
                .rank(t)
                .expect("a complete exploration reached every successor");
            if alive[r] && counters[r].fetch_sub(1, Ordering::Relaxed) == 1 && !bad_loop[r] {
                next.push(r);
            }
        }
    });
    clear_peeled(&mut alive, &peeled);
    rev.clear_counters();
    Core {
        alive,
        bad_loop: bad_loop.clone(),
    }
}

/// The states peeled by rounds from `frontier`, as a bitmap over the `n` ranks: each round's
/// states in parallel chunks, `step(q, next)` pushing the states that `q`'s removal frees.
fn peel(
    n: usize,
    frontier: Vec<usize>,
    step: impl Fn(usize, &mut Vec<usize>) + Sync,
) -> AtomicBitmap {
    peel_with_buffer(n, frontier, |q, _: &mut Vec<()>, next| step(q, next))
}

/// Clears in `alive` the states of `peeled`.
fn clear_peeled(alive: &mut BitVec, peeled: &AtomicBitmap) {
    for (r, mut a) in alive.iter_mut().enumerate() {
        if peeled.get(r as u64) {
            *a = false;
        }
    }
}

/// [`peel`] with a scratch buffer per chunk for `step`.
fn peel_with_buffer<B: Default + Send>(
    n: usize,
    mut frontier: Vec<usize>,
    step: impl Fn(usize, &mut B, &mut Vec<usize>) + Sync,
) -> AtomicBitmap {
    let peeled = AtomicBitmap::new(n as u64);
    while !frontier.is_empty() {
        frontier = frontier
            .par_chunks(CHUNK)
            .flat_map_iter(|chunk| {
                let (mut buf, mut next) = (B::default(), Vec::new());
                for &q in chunk {
                    peeled.test_and_set(q as u64);
                    step(q, &mut buf, &mut next);
                }
                next
            })
            .collect();
    }
    peeled
}

/// The successors of `s` other than itself, as ranks, with multiplicity.
fn successor_ranks<M: Model>(
    model: &M,
    index: &Index<M::State>,
    s: M::State,
    buf: &mut Vec<(u32, M::State)>,
    out: &mut Vec<usize>,
) {
    buf.clear();
    out.clear();
    model.successors(s, buf);
    out.extend(
        buf.iter()
            .filter(|&&(_, t)| t != s)
            .filter_map(|&(_, t)| index.rank(t)),
    );
}

impl Core {
    /// The exploration position of the first state of the core, and its rank.
    pub(crate) fn first<S: Packed>(&self, index: &Index<S>) -> Option<(usize, usize)> {
        self.alive
            .iter_ones()
            .map(|r| (index.position[r] as usize, r))
            .min()
    }

    /// A walk inside the core from rank `start` until it closes a cycle: the states visited and
    /// the index where the cycle begins (the last state repeats that one). At each step it
    /// takes the successor in the core that comes first in exploration order, as the stored
    /// graph's walk does.
    pub(crate) fn walk_to_cycle<M: Model>(
        &self,
        model: &M,
        index: &Index<M::State>,
        start: usize,
    ) -> (Vec<M::State>, usize) {
        let mut walk = vec![start];
        let mut at = rustc_hash::FxHashMap::default();
        at.insert(start, 0usize);
        let (mut buf, mut succ) = (Vec::new(), Vec::new());
        let mut q = start;
        loop {
            if self.bad_loop[q] {
                let i = walk.len() - 1;
                walk.push(q);
                return (walk.iter().map(|&r| index.sorted[r]).collect(), i);
            }
            successor_ranks(model, index, index.sorted[q], &mut buf, &mut succ);
            let next = succ
                .iter()
                .copied()
                .filter(|&t| self.alive[t])
                .min_by_key(|&t| index.position[t])
                .expect("a state of the cyclic core has a successor in it");
            walk.push(next);
            if let Some(&i) = at.get(&next) {
                return (walk.iter().map(|&r| index.sorted[r]).collect(), i);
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
