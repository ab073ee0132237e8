//! Nonblocking without the transition graph (DESIGN.md section 6: "nonblocking is cheapest as a
//! second, backward BFS over inverse transition tables into its own bitmap"): for a model that
//! can invert its transitions ([`Model::predecessors`]) and was explored with a dense visited
//! set, a level-synchronous `rayon` search backwards from the reachable marked states, keeping
//! only predecessors that the forward search reached.
//!
//! The set of states that can reach a marked state does not depend on the order of the search,
//! so the result is the same for every thread count, and the same set the graph's backward
//! search finds.

use rayon::prelude::*;

use crate::explore::Exploration;
use crate::model::Model;
use crate::visited::AtomicBitmap;

const CHUNK: usize = 1024;

/// The bytes the backward search of `x` may take at most: its bitmap and, at worst, every
/// state in the frontiers.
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

/// The reachable states that can reach a reachable marked state, as a bitmap over the index
/// space, and the peak bytes taken. `x` must satisfy [`applies`].
pub(crate) fn coreachable<M: Model>(model: &M, x: &Exploration) -> (AtomicBitmap, u64) {
    let reach = x.bitmap.as_ref().expect("a dense exploration");
    let words = reach.words().len() as u64;
    let co = AtomicBitmap::new(words * 64);
    // The states are distinct, so each marked one is set exactly once.
    let mut frontier: Vec<u64> = x
        .states
        .par_iter()
        .copied()
        .filter(|&s| model.is_marked(s) && co.test_and_set(s))
        .collect();
    let mut found = frontier.len();
    let mut peak = 0u64;
    while !frontier.is_empty() && found < x.states.len() {
        let parts: Vec<Vec<u64>> = frontier
            .par_chunks(CHUNK)
            .map(|chunk| {
                let mut new = Vec::new();
                let mut buf = Vec::new();
                for &s in chunk {
                    buf.clear();
                    model.predecessors(s, &mut buf);
                    for &p in &buf {
                        if p >> 6 < words && reach.get(p) && co.test_and_set(p) {
                            new.push(p);
                        }
                    }
                }
                new
            })
            .collect();
        let next: Vec<u64> = parts.concat();
        peak = peak.max(8 * (frontier.capacity() + next.capacity()) as u64);
        found += next.len();
        frontier = next;
    }
    let bytes = co.bytes() + peak;
    (co, bytes)
}
