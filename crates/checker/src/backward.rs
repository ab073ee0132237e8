//! Nonblocking without the transition graph (DESIGN.md section 6: "nonblocking is cheapest as a
//! second, backward BFS over inverse transition tables into its own bitmap"): for a model that
//! can invert its transitions ([`Model::predecessors`]) and was explored with a dense visited
//! set, a level-synchronous `rayon` search backwards from the reachable marked states, keeping
//! only predecessors that the forward search reached.
//!
//! The search is organized like the forward one (`crate::explore`): every frontier is in
//! increasing state order (read back from the bitmap against a plain copy of the states found
//! before it, or sorted when it is small), split into contiguous chunks, and small frontiers are
//! expanded by one worker. Contiguous chunks keep the workers' test-and-sets in different parts
//! of the bitmap, which matters more than any other cost on two cores.
//!
//! The set of states that can reach a marked state does not depend on the order of the search,
//! so the result is the same for every thread count, and the same set the graph's backward
//! search finds. The search stops as soon as every reachable state is known to reach a marked
//! state.

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Mutex, RwLock};

use rayon::prelude::*;

use crate::explore::{CHUNK, Exploration, MIN_CHUNK, SEQUENTIAL, read_new};
use crate::model::{Model, Packed};
use crate::visited::AtomicBitmap;

/// States per task when scanning the exploration.
const SCAN: usize = 4096;

/// The bytes the backward search of `x` may take at most: its bitmap, the copy read against,
/// and, at worst, every state in the frontiers.
pub(crate) fn estimate_bytes<S: Packed>(x: &Exploration<S>) -> u64 {
    let bitmap = x.bitmap.as_ref().map_or(0, AtomicBitmap::bytes);
    2 * bitmap + 16 * x.states.len() as u64
}

/// Whether the backward search applies to `x` (a complete, dense exploration of a model whose
/// transitions can be inverted).
pub(crate) fn applies<M: Model>(model: &M, x: &Exploration<M::State>) -> bool {
    x.incomplete.is_none()
        && x.bitmap.is_some()
        && x.states
            .first()
            .is_some_and(|&s| model.predecessors(s, &mut Vec::new()))
}

/// Adds to `co` the reachable predecessors of `chunk` that it lacks; pushes them to `new`
/// unless the next frontier is read back from the bitmap (`scan`).
fn expand<M: Model>(
    model: &M,
    reach: &AtomicBitmap,
    co: &AtomicBitmap,
    scan: bool,
    chunk: &[u64],
    new: &mut Vec<u64>,
) {
    let words = reach.words().len() as u64;
    let mut buf = Vec::new();
    for &s in chunk {
        buf.clear();
        model.predecessors(M::State::from_index(s), &mut buf);
        for &p in &buf {
            // A state with a nonzero upper word lies outside the index space.
            if (1..M::State::WORDS).any(|i| p.word(i) != 0) {
                continue;
            }
            let p = p.index();
            // Most predecessors are in `co` already: one load decides them.
            if p >> 6 < words && !co.get(p) && reach.get(p) && co.test_and_set(p) && !scan {
                new.push(p);
            }
        }
    }
}

/// The reachable states that can reach a reachable marked state, as a bitmap over the index
/// space, and the peak bytes taken. `x` must satisfy [`applies`].
pub(crate) fn coreachable<M: Model>(model: &M, x: &Exploration<M::State>) -> (AtomicBitmap, u64) {
    let reach = x.bitmap.as_ref().expect("a dense exploration");
    let words = reach.words().len();
    let co = AtomicBitmap::new(words as u64 * 64);
    let mut known = vec![0u64; words];
    let threads = rayon::current_num_threads();
    // The states are distinct, so each marked one is set exactly once.
    let mut frontier: Vec<u64> = x
        .states
        .par_chunks(SCAN)
        .flat_map_iter(|c| {
            c.iter()
                .copied()
                .filter(|&s| model.is_marked(s) && co.test_and_set(s.index()))
                .map(Packed::index)
        })
        .collect();
    frontier.par_sort_unstable();
    for &s in &frontier {
        known[(s >> 6) as usize] |= 1 << (s & 63);
    }
    let found = frontier.len();
    let total = x.states.len();
    let peak = if threads == 1 {
        sequential(model, reach, &co, &mut known, frontier, found, total)
    } else {
        parallel(
            model, reach, &co, &mut known, frontier, found, total, threads,
        )
    };
    let bytes = co.bytes() + 8 * known.len() as u64 + peak;
    (co, bytes)
}

/// Reads the next frontier into `next`: back from `co` when `scan`, else sorted from `next`.
fn number(co: &AtomicBitmap, known: &mut [u64], scan: bool, next: &mut Vec<u64>) {
    if scan {
        read_new(co, known, next);
    } else {
        next.sort_unstable();
        for &s in next.iter() {
            known[(s >> 6) as usize] |= 1 << (s & 63);
        }
    }
}

/// Whether the next frontier is read back from the bitmap: when scanning its words costs less
/// than sorting the frontier (as in the forward search).
fn scans(known: &[u64], frontier: usize) -> bool {
    known.len() <= 8 * frontier
}

/// The levels on one thread; returns the peak bytes of the frontiers.
fn sequential<M: Model>(
    model: &M,
    reach: &AtomicBitmap,
    co: &AtomicBitmap,
    known: &mut [u64],
    mut frontier: Vec<u64>,
    mut found: usize,
    total: usize,
) -> u64 {
    let mut peak = 0u64;
    let mut next = Vec::new();
    while !frontier.is_empty() && found < total {
        let scan = scans(known, frontier.len());
        next.clear();
        expand(model, reach, co, scan, &frontier, &mut next);
        number(co, known, scan, &mut next);
        found += next.len();
        peak = peak.max(8 * (frontier.capacity() + next.capacity()) as u64);
        std::mem::swap(&mut frontier, &mut next);
    }
    peak
}

/// A barrier for the workers of one search that spins (then yields) instead of sleeping: a
/// level of the backward search takes tens of microseconds, about what waking a sleeping
/// thread takes.
struct SpinBarrier {
    n: usize,
    count: AtomicUsize,
    generation: AtomicUsize,
    /// Set when a worker panicked: it will never arrive, so the others must not wait for it.
    poisoned: AtomicBool,
}

/// Poisons the barrier when its worker unwinds (a panic in the model), so that the other
/// workers panic too instead of waiting forever; `rayon::broadcast` then passes the panic on.
struct Arrival<'a>(&'a SpinBarrier);

impl Drop for Arrival<'_> {
    fn drop(&mut self) {
        if std::thread::panicking() {
            self.0.poisoned.store(true, Ordering::Release);
        }
    }
}

impl SpinBarrier {
    fn wait(&self) {
        let generation = self.generation.load(Ordering::Acquire);
        if self.count.fetch_add(1, Ordering::AcqRel) + 1 == self.n {
            self.count.store(0, Ordering::Relaxed);
            self.generation.fetch_add(1, Ordering::Release);
            return;
        }
        let mut spins = 0u32;
        while self.generation.load(Ordering::Acquire) == generation {
            assert!(
                !self.poisoned.load(Ordering::Acquire),
                "another worker of the backward search panicked"
            );
            if spins < 1 << 10 {
                std::hint::spin_loop();
                spins += 1;
            } else {
                // Another process has the core: let it run.
                std::thread::yield_now();
            }
        }
    }
}

/// What the first worker keeps between levels.
struct Leader<'a> {
    known: &'a mut [u64],
    found: usize,
    peak: u64,
}

/// The levels on `threads` workers running together (`rayon::broadcast`) from level to level,
/// with two spinning barriers per level instead of a fork and join: worker 0 numbers each new
/// frontier while the others wait. Each worker first takes the chunks of its own contiguous
/// share of the frontier, then helps the others with theirs. Returns the peak bytes of the
/// frontiers. The pool must be the run's own, as [`crate::Checker::run`] builds it: every
/// worker of the pool takes part, so two searches sharing a pool could each hold a worker that
/// the other one waits for.
#[allow(clippy::too_many_arguments)]
fn parallel<M: Model>(
    model: &M,
    reach: &AtomicBitmap,
    co: &AtomicBitmap,
    known: &mut [u64],
    frontier: Vec<u64>,
    found: usize,
    total: usize,
    threads: usize,
) -> u64 {
    let chunk_of = |len: usize| (len / (8 * threads)).clamp(MIN_CHUNK, CHUNK);
    // Worker `w`'s share of `n` chunks: `share(n, w)..share(n, w + 1)`.
    let share = |n: usize, w: usize| n * w / threads;
    let scan = AtomicBool::new(scans(known, frontier.len()));
    let done = AtomicBool::new(frontier.is_empty() || found >= total);
    let n0 = frontier.len().div_ceil(chunk_of(frontier.len()));
    let claim: Vec<AtomicUsize> = (0..threads)
        .map(|w| AtomicUsize::new(share(n0, w)))
        .collect();
    let frontier = RwLock::new(frontier);
    let parts: Mutex<Vec<Vec<u64>>> = Mutex::new(Vec::new());
    let leader = Mutex::new(Leader {
        known,
        found,
        peak: 0,
    });
    let barrier = SpinBarrier {
        n: threads,
        count: AtomicUsize::new(0),
        generation: AtomicUsize::new(0),
        poisoned: AtomicBool::new(false),
    };
    rayon::broadcast(|ctx| {
        let _arrival = Arrival(&barrier);
        let w = ctx.index();
        while !done.load(Ordering::Acquire) {
            {
                let f = frontier.read().unwrap_or_else(|p| p.into_inner());
                let scan = scan.load(Ordering::Relaxed);
                let mut new = Vec::new();
                if f.len() < SEQUENTIAL {
                    if w == 0 {
                        expand(model, reach, co, scan, &f, &mut new);
                    }
                } else {
                    let chunk = chunk_of(f.len());
                    let n = f.len().div_ceil(chunk);
                    for v in (0..threads).map(|k| (w + k) % threads) {
                        loop {
                            let c = claim[v].fetch_add(1, Ordering::Relaxed);
                            if c >= share(n, v + 1) {
                                break;
                            }
                            let part = &f[c * chunk..((c + 1) * chunk).min(f.len())];
                            expand(model, reach, co, scan, part, &mut new);
                        }
                    }
                }
                if !new.is_empty() {
                    parts.lock().unwrap_or_else(|p| p.into_inner()).push(new);
                }
            }
            barrier.wait();
            if w == 0 {
                let mut f = frontier.write().unwrap_or_else(|p| p.into_inner());
                let mut l = leader.lock().unwrap_or_else(|p| p.into_inner());
                let mut next: Vec<u64> = parts
                    .lock()
                    .unwrap_or_else(|p| p.into_inner())
                    .drain(..)
                    .flatten()
                    .collect();
                number(co, l.known, scan.load(Ordering::Relaxed), &mut next);
                l.found += next.len();
                l.peak = l.peak.max(8 * (f.capacity() + next.capacity()) as u64);
                *f = next;
                scan.store(scans(l.known, f.len()), Ordering::Relaxed);
                let n = f.len().div_ceil(chunk_of(f.len()));
                for (v, c) in claim.iter().enumerate() {
                    c.store(share(n, v), Ordering::Relaxed);
                }
                done.store(f.is_empty() || l.found >= total, Ordering::Release);
            }
            barrier.wait();
        }
    });
    leader.into_inner().unwrap_or_else(|p| p.into_inner()).peak
}

/// The position (in exploration order) of the first reachable state outside `co`, the result
/// of [`coreachable`] on `x`. `co` only holds reachable states, so it equals the reachable set
/// exactly when no state blocks: a comparison of the words decides that case.
pub(crate) fn first_blocking<S: Packed>(x: &Exploration<S>, co: &AtomicBitmap) -> Option<usize> {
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
        .find_map_first(|(ci, c)| {
            c.iter()
                .position(|&s| !co.get(s.index()))
                .map(|k| ci * SCAN + k)
        })
}

#[cfg(test)]
mod tests {
    use crate::{Checker, Model};

    /// A complete binary tree of `2^depth - 1` nodes whose edges lead from every node to its
    /// parent; the leaves are initial and the root is the only marked state. Every node reaches
    /// the root along exactly one path, so a backward search that failed to expand any state of
    /// a frontier would miss that state's whole subtree.
    struct Tree {
        nodes: u64,
    }

    impl Model for Tree {
        type State = u64;
        fn init_states(&self, out: &mut Vec<u64>) {
            out.extend(self.nodes / 2..self.nodes);
        }
        fn successors(&self, s: u64, out: &mut Vec<(u32, u64)>) {
            if s > 0 {
                out.push((0, (s - 1) / 2));
            }
        }
        fn predecessors(&self, s: u64, out: &mut Vec<u64>) -> bool {
            out.extend(
                [2 * s + 1, 2 * s + 2]
                    .into_iter()
                    .filter(|&c| c < self.nodes),
            );
            true
        }
        fn index_space(&self) -> Option<u64> {
            Some(self.nodes)
        }
        fn is_marked(&self, s: u64) -> bool {
            s == 0
        }
    }

    /// The tree, whose predecessors panic at one node of a wide frontier.
    struct Faulty(Tree);

    impl Model for Faulty {
        type State = u64;
        fn init_states(&self, out: &mut Vec<u64>) {
            self.0.init_states(out);
        }
        fn successors(&self, s: u64, out: &mut Vec<(u32, u64)>) {
            self.0.successors(s, out);
        }
        fn predecessors(&self, s: u64, out: &mut Vec<u64>) -> bool {
            assert!(s != 5000, "a model that panics");
            self.0.predecessors(s, out)
        }
        fn index_space(&self) -> Option<u64> {
            self.0.index_space()
        }
        fn is_marked(&self, s: u64) -> bool {
            self.0.is_marked(s)
        }
    }

    #[test]
    fn a_panic_in_the_model_reaches_the_caller_instead_of_stalling_the_workers() {
        let faulty = Faulty(Tree {
            nodes: (1 << 16) - 1,
        });
        for threads in [1, 2, 3] {
            let run = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                Checker::new(&faulty).threads(threads).nonblocking().run()
            }));
            assert!(run.is_err(), "{threads} threads");
        }
    }

    #[test]
    fn every_state_of_wide_frontiers_is_expanded_on_every_thread_count() {
        let depth = 16;
        let tree = Tree {
            nodes: (1 << depth) - 1,
        };
        for threads in [1, 2, 3, 4] {
            let r = Checker::new(&tree)
                .threads(threads)
                .nonblocking()
                .run()
                .expect("runs");
            assert_eq!(r.stats.states, tree.nodes);
            assert!(
                r.nonblocking.expect("requested").holds(),
                "{threads} threads"
            );
            // The root has no successor: reached from the first leaf along the left spine.
            let w = r.deadlock.witness().expect("the root deadlocks");
            assert_eq!(w.len(), depth - 1);
            assert_eq!(w.raw_states[0], tree.nodes / 2);
        }
    }
}
