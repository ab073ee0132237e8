//! Nonblocking without the transition graph (DESIGN.md section 6: "nonblocking is cheapest as a
//! second, backward BFS over inverse transition tables into its own bitmap"): for a model that
//! can invert its transitions ([`Model::predecessors`]) and was explored with a dense visited
//! set, a parallel search backwards from the reachable marked states, keeping only predecessors
//! that the forward search reached.
//!
//! Only the set of states that can reach a marked state matters here, not their distances, so
//! the search is not level-synchronous: every worker runs a first-in first-out worklist of its
//! own (its memory stays near the size of a breadth-first level) and hands half of it to
//! another worker (a `rayon` task) whenever no handed-off task is waiting, with no barrier per
//! level. The set does not depend on the order of the search, so the result is the same for
//! every thread count, and the same set the graph's backward search finds. The search stops as
//! soon as every reachable state is known to reach a marked state.

use std::collections::VecDeque;
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};

use rayon::prelude::*;

use crate::explore::Exploration;
use crate::model::Model;
use crate::visited::AtomicBitmap;

/// A worklist longer than twice this is split when no handed-off task is waiting.
const SPLIT: usize = 256;

/// States per task when scanning the exploration.
const SCAN: usize = 4096;

/// Found states are added to the shared count in batches of this many.
const BATCH: usize = 1024;

/// The bytes the backward search of `x` may take at most: its bitmap and, at worst, every
/// state in the worklists.
pub(crate) fn estimate_bytes(x: &Exploration) -> u64 {
    let bitmap = x.bitmap.as_ref().map_or(0, AtomicBitmap::bytes);
    bitmap + 16 * x.states.len() as u64
}

/// Whether the backward search applies to `x` (a complete, dense exploration of a model whose
/// transitions can be inverted).
pub(crate) fn applies<M: Model>(model: &M, x: &Exploration) -> bool {
    x.incomplete.is_none()
        && x.bitmap.is_some()
        && x.states
            .first()
            .is_some_and(|&s| model.predecessors(s, &mut Vec::new()))
}

/// The shared state of one search.
struct Search<'a, M> {
    model: &'a M,
    reach: &'a AtomicBitmap,
    co: AtomicBitmap,
    words: u64,
    /// Reachable states known to reach a marked state (counted in batches).
    found: AtomicUsize,
    /// The number of reachable states.
    total: usize,
    /// Set once `found == total`: nothing is left to find.
    done: AtomicBool,
    /// Spawned tasks not started yet.
    pending: AtomicUsize,
    /// The bytes of the worklists alive now, and the most at any time.
    live: AtomicU64,
    peak: AtomicU64,
}

impl<M: Model> Search<'_, M> {
    /// Hands `stack` to a new task.
    fn spawn<'s>(&'s self, scope: &rayon::Scope<'s>, stack: VecDeque<u64>) {
        self.pending.fetch_add(1, Ordering::Relaxed);
        self.grow(0, stack.capacity());
        scope.spawn(move |sc| {
            self.pending.fetch_sub(1, Ordering::Relaxed);
            self.work(sc, stack);
        });
    }

    fn count(&self, n: usize) {
        if self.found.fetch_add(n, Ordering::Relaxed) + n >= self.total {
            self.done.store(true, Ordering::Relaxed);
        }
    }

    /// Empties the worklist `stack`: every state on it is in `co`; its reachable predecessors
    /// not in `co` yet are added and pushed.
    fn work<'s>(&'s self, scope: &rayon::Scope<'s>, mut stack: VecDeque<u64>) {
        let mut buf = Vec::new();
        let mut fresh = 0;
        let mut cap = stack.capacity();
        while let Some(s) = stack.pop_front() {
            buf.clear();
            self.model.predecessors(s, &mut buf);
            for &p in &buf {
                if p >> 6 < self.words && self.reach.get(p) && self.co.test_and_set(p) {
                    stack.push_back(p);
                    fresh += 1;
                }
            }
            let now = stack.capacity() + buf.capacity();
            if now != cap {
                self.grow(cap, now);
                cap = now;
            }
            // The shared count lags behind by the other workers' batches, never ahead: when it
            // and this worker's batch make up every reachable state, none is left to find.
            if self.found.load(Ordering::Relaxed) + fresh >= self.total {
                self.done.store(true, Ordering::Relaxed);
            }
            if fresh >= BATCH {
                self.count(fresh);
                fresh = 0;
            }
            if self.done.load(Ordering::Relaxed) {
                break;
            }
            if stack.len() >= 2 * SPLIT && self.pending.load(Ordering::Relaxed) == 0 {
                let half = stack.split_off(stack.len() / 2);
                self.spawn(scope, half);
            }
        }
        self.count(fresh);
        self.live.fetch_sub(8 * cap as u64, Ordering::Relaxed);
    }

    /// Accounts for a worklist growing from `from` to `to` entries.
    fn grow(&self, from: usize, to: usize) {
        if to >= from {
            let d = 8 * (to - from) as u64;
            let live = self.live.fetch_add(d, Ordering::Relaxed) + d;
            self.peak.fetch_max(live, Ordering::Relaxed);
        } else {
            self.live
                .fetch_sub(8 * (from - to) as u64, Ordering::Relaxed);
        }
    }
}

/// The reachable states that can reach a reachable marked state, as a bitmap over the index
/// space, and the peak bytes taken. `x` must satisfy [`applies`].
pub(crate) fn coreachable<M: Model>(model: &M, x: &Exploration) -> (AtomicBitmap, u64) {
    let reach = x.bitmap.as_ref().expect("a dense exploration");
    let words = reach.words().len() as u64;
    let search = Search {
        model,
        reach,
        co: AtomicBitmap::new(words * 64),
        words,
        found: AtomicUsize::new(0),
        total: x.states.len(),
        done: AtomicBool::new(false),
        pending: AtomicUsize::new(0),
        live: AtomicU64::new(0),
        peak: AtomicU64::new(0),
    };
    // The states are distinct, so each marked one is set exactly once.
    let marked: Vec<u64> = x
        .states
        .par_chunks(SCAN)
        .flat_map_iter(|c| {
            c.iter()
                .copied()
                .filter(|&s| model.is_marked(s) && search.co.test_and_set(s))
        })
        .collect();
    search.count(marked.len());
    let s = &search;
    rayon::scope(|sc| {
        for chunk in marked.chunks(SPLIT) {
            s.spawn(sc, chunk.iter().copied().collect());
        }
    });
    let Search { co, peak, .. } = search;
    let bytes = co.bytes() + 8 * marked.capacity() as u64 + peak.into_inner();
    (co, bytes)
}

/// The position (in exploration order) of the first reachable state outside `co`, the result
/// of [`coreachable`] on `x`. `co` only holds reachable states, so it equals the reachable set
/// exactly when no state blocks: a comparison of the words decides that case.
pub(crate) fn first_blocking(x: &Exploration, co: &AtomicBitmap) -> Option<usize> {
    let reach = x.bitmap.as_ref().expect("a dense exploration");
    let same = reach
        .words()
        .par_chunks(SCAN)
        .zip(co.words().par_chunks(SCAN))
        .all(|(r, c)| {
            r.iter()
                .zip(c)
                .all(|(r, c)| r.load(Ordering::Relaxed) == c.load(Ordering::Relaxed))
        });
    if same {
        return None;
    }
    x.states
        .par_chunks(SCAN)
        .enumerate()
        .find_map_first(|(ci, c)| c.iter().position(|&s| !co.get(s)).map(|k| ci * SCAN + k))
}
