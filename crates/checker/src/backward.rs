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

use rayon::prelude::*;

use crate::explore::{CHUNK, Exploration, MIN_CHUNK, SEQUENTIAL, read_new};
use crate::model::Model;
use crate::visited::AtomicBitmap;

/// States per task when scanning the exploration.
const SCAN: usize = 4096;

/// The bytes the backward search of `x` may take at most: its bitmap, the copy read against,
/// and, at worst, every state in the frontiers.
pub(crate) fn estimate_bytes(x: &Exploration) -> u64 {
    let bitmap = x.bitmap.as_ref().map_or(0, AtomicBitmap::bytes);
    2 * bitmap + 16 * x.states.len() as u64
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

/// Adds to `co` the reachable predecessors of `chunk` that it lacks; pushes them to `new`
/// unless the next frontier is read back from the bitmap (`scan`). Returns how many.
fn expand<M: Model>(
    model: &M,
    reach: &AtomicBitmap,
    co: &AtomicBitmap,
    scan: bool,
    chunk: &[u64],
    new: &mut Vec<u64>,
) -> usize {
    let words = reach.words().len() as u64;
    let mut buf = Vec::new();
    let mut fresh = 0;
    for &s in chunk {
        buf.clear();
        model.predecessors(s, &mut buf);
        for &p in &buf {
            // Most predecessors are in `co` already: one load decides them.
            if p >> 6 < words && !co.get(p) && reach.get(p) && co.test_and_set(p) {
                if !scan {
                    new.push(p);
                }
                fresh += 1;
            }
        }
    }
    fresh
}

/// The reachable states that can reach a reachable marked state, as a bitmap over the index
/// space, and the peak bytes taken. `x` must satisfy [`applies`].
pub(crate) fn coreachable<M: Model>(model: &M, x: &Exploration) -> (AtomicBitmap, u64) {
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
                .filter(|&s| model.is_marked(s) && co.test_and_set(s))
        })
        .collect();
    frontier.par_sort_unstable();
    for &s in &frontier {
        known[(s >> 6) as usize] |= 1 << (s & 63);
    }
    let mut found = frontier.len();
    let mut peak = 0u64;
    let mut next = Vec::new();
    while !frontier.is_empty() && found < x.states.len() {
        // As in the forward search: read the next frontier back from the bitmap when scanning
        // the words costs less than sorting it.
        let scan = words <= 8 * frontier.len();
        next.clear();
        let fresh = if threads == 1 || frontier.len() < SEQUENTIAL {
            expand(model, reach, &co, scan, &frontier, &mut next)
        } else {
            let chunk = (frontier.len() / (8 * threads)).clamp(MIN_CHUNK, CHUNK);
            let parts: Vec<(usize, Vec<u64>)> = frontier
                .par_chunks(chunk)
                .fold(
                    || (0, Vec::new()),
                    |(n, mut new), c| {
                        let k = expand(model, reach, &co, scan, c, &mut new);
                        (n + k, new)
                    },
                )
                .collect();
            for (_, p) in &parts {
                next.extend_from_slice(p);
            }
            parts.iter().map(|(n, _)| n).sum()
        };
        if scan {
            read_new(&co, &mut known, &mut next);
        } else {
            next.par_sort_unstable();
            for &s in &next {
                known[(s >> 6) as usize] |= 1 << (s & 63);
            }
        }
        debug_assert_eq!(next.len(), fresh);
        found += fresh;
        peak = peak.max(8 * (frontier.capacity() + next.capacity()) as u64);
        std::mem::swap(&mut frontier, &mut next);
    }
    let bytes = co.bytes() + 8 * known.len() as u64 + peak;
    (co, bytes)
}

/// The position (in exploration order) of the first reachable state outside `co`, the result
/// of [`coreachable`] on `x`. `co` only holds reachable states, so it equals the reachable set
/// exactly when no state blocks: a comparison of the words decides that case.
pub(crate) fn first_blocking(x: &Exploration, co: &AtomicBitmap) -> Option<usize> {
    use std::sync::atomic::Ordering;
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
