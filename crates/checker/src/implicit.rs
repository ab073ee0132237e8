//! Nonblocking and convergence without a stored transition graph (DESIGN.md section 6), for a
//! model that inverts its transitions ([`Model::predecessors`]): the graph stays implicit in
//! the model's successor and predecessor functions, and only an index of the reachable states
//! and a few bits and counters per state are kept.
//!
//! - [`coreachable`]: a backward breadth-first search from the marked states over the
//!   predecessors, for explorations whose visited set was a hash set (a dense exploration uses
//!   the parallel bitmap search of `crate::backward`).
//! - [`cyclic_core`]: the unmarked states that lie on, or between, cycles of unmarked states,
//!   by peeling (the Kahn elimination of `crate::graph`'s `cyclic_core`, with the same
//!   result): first the states no cycle leads to (in-degree zero, over successors), then the
//!   states that lead to no cycle (out-degree zero, over predecessors). What remains is empty
//!   exactly when the unmarked part is acyclic, self-loops of exempt labels aside.
//!
//! Memory per reachable state: the sorted index (8 bytes) and its map back to exploration
//! positions (4 bytes), plus 1 bit for [`coreachable`], or two 32-bit degree counters and 2
//! bits for [`cyclic_core`]. `docs/checker.md` gives the totals.

use std::sync::atomic::{AtomicU32, Ordering};

use bitvec::prelude::*;
use rayon::prelude::*;

use crate::explore::{CHUNK, Exploration};
use crate::model::{Model, Packed};
use crate::visited::AtomicBitmap;

/// The reachable states in increasing order, and the exploration position of each.
pub(crate) struct Index<S> {
    sorted: Vec<S>,
    position: Vec<u32>,
}

impl<S: Packed> Index<S> {
    pub(crate) fn build(x: &Exploration<S>) -> Self {
        let mut pairs: Vec<(S, u32)> = x
            .states
            .iter()
            .enumerate()
            .map(|(p, &s)| (s, p as u32))
            .collect();
        pairs.par_sort_unstable();
        let (sorted, position) = pairs.into_iter().unzip();
        Self { sorted, position }
    }

    /// The bytes it takes.
    pub(crate) fn bytes(&self) -> u64 {
        (std::mem::size_of::<S>() as u64 + 4) * self.sorted.len() as u64
    }

    /// The rank of a reachable state; `None` for a state that was never reached.
    #[inline]
    fn rank(&self, s: S) -> Option<usize> {
        self.sorted.binary_search(&s).ok()
    }

    fn len(&self) -> usize {
        self.sorted.len()
    }
}

/// The bytes [`coreachable`] and [`cyclic_core`] take at most for `x`, index included.
pub(crate) fn estimate_bytes<S: Packed>(x: &Exploration<S>) -> u64 {
    // Index, two degree counters, the bits and, at worst, a frontier of every state.
    (std::mem::size_of::<S>() as u64 + 4 + 8 + 8 + 1) * x.states.len() as u64
}

/// Whether the implicit searches apply: a complete exploration of a model that inverts its
/// transitions.
pub(crate) fn applies<M: Model>(model: &M, x: &Exploration<M::State>) -> bool {
    x.incomplete.is_none()
        && x.states
            .first()
            .is_some_and(|&s| model.predecessors(s, &mut Vec::new()))
}

/// The exploration position of the first reachable state that cannot reach a marked state,
/// by a backward search over the predecessors.
pub(crate) fn first_blocking<M: Model>(model: &M, index: &Index<M::State>) -> Option<usize> {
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
                let mut buf = Vec::new();
                let mut next = Vec::new();
                for &r in chunk {
                    buf.clear();
                    model.predecessors(index.sorted[r], &mut buf);
                    for &p in &buf {
                        if let Some(q) = index.rank(p)
                            && !co.get(q as u64)
                            && co.test_and_set(q as u64)
                        {
                            next.push(q);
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
/// not in `exempt`, both over ranks of `index`.
pub(crate) struct Core {
    pub(crate) alive: BitVec,
    pub(crate) bad_loop: BitVec,
}

/// The successors of `s` other than itself that are reachable, with multiplicity, as ranks; and
/// whether `s` has a self-loop with a label outside `exempt`.
fn successors_of<M: Model>(
    model: &M,
    index: &Index<M::State>,
    exempt: &[u32],
    s: M::State,
    buf: &mut Vec<(u32, M::State)>,
    out: &mut Vec<usize>,
) -> bool {
    buf.clear();
    out.clear();
    model.successors(s, buf);
    let mut looped = false;
    for &(l, t) in buf.iter() {
        if t == s {
            looped |= !exempt.contains(&l);
        } else if let Some(q) = index.rank(t) {
            out.push(q);
        }
    }
    looped
}

/// The cyclic core of the unmarked reachable states of `x` (self-loops count only when their
/// label is not in `exempt`).
pub(crate) fn cyclic_core<M: Model>(model: &M, index: &Index<M::State>, exempt: &[u32]) -> Core {
    let n = index.len();
    let mut alive: BitVec = (0..n).map(|r| !model.is_marked(index.sorted[r])).collect();
    // The degrees inside the unmarked states, in parallel (self-loops with a label outside
    // `exempt` count once each way).
    let live: Vec<usize> = alive.iter_ones().collect();
    let indeg: Vec<AtomicU32> = (0..n).map(|_| AtomicU32::new(0)).collect();
    let counted: Vec<(usize, u32, bool)> = live
        .par_chunks(CHUNK)
        .flat_map_iter(|chunk| {
            let (mut buf, mut succ) = (Vec::new(), Vec::new());
            let mut out = Vec::with_capacity(chunk.len());
            for &q in chunk {
                let looped =
                    successors_of(model, index, exempt, index.sorted[q], &mut buf, &mut succ);
                let mut outdeg = u32::from(looped);
                if looped {
                    indeg[q].fetch_add(1, Ordering::Relaxed);
                }
                for &t in &succ {
                    if alive[t] {
                        outdeg += 1;
                        indeg[t].fetch_add(1, Ordering::Relaxed);
                    }
                }
                out.push((q, outdeg, looped));
            }
            out
        })
        .collect();
    let mut indeg: Vec<u32> = indeg.into_iter().map(AtomicU32::into_inner).collect();
    let mut outdeg = vec![0u32; n];
    let mut bad_loop = bitvec![0; n];
    for (q, d, looped) in counted {
        outdeg[q] = d;
        bad_loop.set(q, looped);
    }
    let (mut buf, mut succ) = (Vec::new(), Vec::new());
    // Peel the states without predecessors in the core (no cycle leads to them).
    let mut stack: Vec<usize> = live.iter().copied().filter(|&q| indeg[q] == 0).collect();
    while let Some(q) = stack.pop() {
        alive.set(q, false);
        successors_of(model, index, exempt, index.sorted[q], &mut buf, &mut succ);
        for &t in &succ {
            if alive[t] {
                indeg[t] -= 1;
                outdeg[q] -= 1;
                if indeg[t] == 0 {
                    stack.push(t);
                }
            }
        }
    }
    // Then the states without successors in the core (they lead to no cycle), over the
    // predecessors: each distinct live predecessor loses its edges to the peeled state.
    let mut stack: Vec<usize> = alive.iter_ones().filter(|&q| outdeg[q] == 0).collect();
    let mut preds = Vec::new();
    let mut ranks = Vec::new();
    while let Some(q) = stack.pop() {
        if !alive[q] {
            continue;
        }
        alive.set(q, false);
        let s = index.sorted[q];
        preds.clear();
        model.predecessors(s, &mut preds);
        ranks.clear();
        ranks.extend(
            preds
                .iter()
                .filter(|&&p| p != s)
                .filter_map(|&p| index.rank(p)),
        );
        ranks.sort_unstable();
        ranks.dedup();
        for &p in &ranks {
            if !alive[p] {
                continue;
            }
            successors_of(model, index, exempt, index.sorted[p], &mut buf, &mut succ);
            let edges = succ.iter().filter(|&&t| t == q).count() as u32;
            outdeg[p] -= edges;
            if outdeg[p] == 0 {
                stack.push(p);
            }
        }
    }
    Core { alive, bad_loop }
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
        exempt: &[u32],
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
            successors_of(model, index, exempt, index.sorted[q], &mut buf, &mut succ);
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
