//! The explored transition graph, for the properties that need more than one forward pass:
//! nonblocking (a backward search from the marked states over the inverse transition table, into
//! its own bitmap) and convergence (cycles outside the marked states).
//!
//! Nodes are the positions of the states in the exploration (level order). Self-loops are not
//! stored: they never matter for reachability; for convergence a per-node flag records whether
//! the node has a self-loop whose label is not exempt.

use std::collections::HashMap;
use std::sync::atomic::Ordering;

use bitvec::prelude::*;
use rayon::prelude::*;

use crate::explore::Exploration;
use crate::model::{Model, Packed};
use crate::visited::{Key, Mix};

/// Maps a state to its position in the exploration.
enum Index<S: Packed> {
    /// Rank in the visited bitmap (prefix popcounts per word), then rank to position.
    Dense {
        words: Vec<u64>,
        prefix: Vec<u32>,
        position: Vec<u32>,
    },
    /// A hash map from state to position.
    Sparse(HashMap<Key<S>, u32, Mix>),
}

impl<S: Packed> Index<S> {
    fn build(x: &Exploration<S>) -> Self {
        match &x.bitmap {
            Some(b) => {
                let words: Vec<u64> = b
                    .words()
                    .iter()
                    .map(|w| w.load(Ordering::Relaxed))
                    .collect();
                let mut prefix = Vec::with_capacity(words.len());
                let mut acc = 0u32;
                for w in &words {
                    prefix.push(acc);
                    acc += w.count_ones();
                }
                let mut idx = Index::Dense {
                    words,
                    prefix,
                    position: Vec::new(),
                };
                let mut position = vec![0u32; x.states.len()];
                for (p, &s) in x.states.iter().enumerate() {
                    position[idx.rank(s.index())] = p as u32;
                }
                if let Index::Dense { position: slot, .. } = &mut idx {
                    *slot = position;
                }
                idx
            }
            None => Index::Sparse(
                x.states
                    .iter()
                    .enumerate()
                    .map(|(p, &s)| (Key(s), p as u32))
                    .collect(),
            ),
        }
    }

    #[inline]
    fn rank(&self, s: u64) -> usize {
        match self {
            Index::Dense { words, prefix, .. } => {
                let w = (s >> 6) as usize;
                let below = words[w] & ((1u64 << (s & 63)) - 1);
                prefix[w] as usize + below.count_ones() as usize
            }
            Index::Sparse(_) => unreachable!("rank is only used in dense mode"),
        }
    }

    /// The position of a reachable state; `None` for a state that was never found (a
    /// successor of an unexpanded state).
    #[inline]
    fn position(&self, s: S) -> Option<u32> {
        match self {
            Index::Dense {
                words, position, ..
            } => {
                let s = s.index();
                let w = words.get((s >> 6) as usize)?;
                if w & (1u64 << (s & 63)) == 0 {
                    return None;
                }
                Some(position[self.rank(s)])
            }
            Index::Sparse(m) => m.get(&Key(s)).copied(),
        }
    }
}

/// Forward and inverse transition tables over explored positions.
pub(crate) struct Graph {
    offsets: Vec<u32>,
    targets: Vec<u32>,
    rev_offsets: Vec<u32>,
    sources: Vec<u32>,
    /// Nodes with a self-loop whose label is not exempt.
    pub(crate) bad_loop: BitVec,
    /// Marked nodes.
    pub(crate) marked: BitVec,
}

impl Graph {
    /// The memory the graph of `x` would take, in bytes.
    pub(crate) fn estimate_bytes<S: Packed>(x: &Exploration<S>) -> u64 {
        let n = x.states.len() as u64;
        let index = match &x.bitmap {
            Some(b) => b.bytes() * 3 / 2 + 4 * n,
            None => (8 + std::mem::size_of::<S>() as u64) * n,
        };
        8 * x.stats.transitions + 8 * n + index
    }

    /// Builds the graph of the explored states of `x` (all must be expanded). Self-loops with a
    /// label in `exempt` are not flagged.
    pub(crate) fn build<M: Model>(model: &M, x: &Exploration<M::State>, exempt: &[u32]) -> Graph {
        let index = Index::build(x);
        let n = x.states.len();
        struct Part {
            degrees: Vec<u32>,
            targets: Vec<u32>,
            loops: Vec<u32>,
            marked: Vec<u32>,
        }
        let parts: Vec<Part> = x
            .states
            .par_chunks(4096)
            .enumerate()
            .map(|(ci, chunk)| {
                let mut part = Part {
                    degrees: Vec::with_capacity(chunk.len()),
                    targets: Vec::new(),
                    loops: Vec::new(),
                    marked: Vec::new(),
                };
                let mut buf = Vec::new();
                for (k, &s) in chunk.iter().enumerate() {
                    let p = (ci * 4096 + k) as u32;
                    buf.clear();
                    model.successors(s, &mut buf);
                    let before = part.targets.len();
                    let mut looped = false;
                    for &(l, t) in &buf {
                        if t == s {
                            looped |= !exempt.contains(&l);
                        } else if let Some(q) = index.position(t) {
                            part.targets.push(q);
                        }
                    }
                    if looped {
                        part.loops.push(p);
                    }
                    if model.is_marked(s) {
                        part.marked.push(p);
                    }
                    part.degrees.push((part.targets.len() - before) as u32);
                }
                part
            })
            .collect();
        drop(index);
        let mut offsets = Vec::with_capacity(n + 1);
        offsets.push(0u32);
        let total: usize = parts.iter().map(|p| p.targets.len()).sum();
        let mut targets = Vec::with_capacity(total);
        let mut bad_loop = bitvec![0; n];
        let mut marked = bitvec![0; n];
        for p in parts {
            for d in p.degrees {
                let last = *offsets.last().expect("nonempty");
                offsets.push(last + d);
            }
            targets.extend_from_slice(&p.targets);
            for q in p.loops {
                bad_loop.set(q as usize, true);
            }
            for q in p.marked {
                marked.set(q as usize, true);
            }
        }
        // The inverse table by counting sort; sources come out in increasing order.
        let mut rev_offsets = vec![0u32; n + 1];
        for &t in &targets {
            rev_offsets[t as usize + 1] += 1;
        }
        for i in 0..n {
            rev_offsets[i + 1] += rev_offsets[i];
        }
        let mut fill = rev_offsets.clone();
        let mut sources = vec![0u32; targets.len()];
        for q in 0..n {
            for &t in &targets[offsets[q] as usize..offsets[q + 1] as usize] {
                sources[fill[t as usize] as usize] = q as u32;
                fill[t as usize] += 1;
            }
        }
        Graph {
            offsets,
            targets,
            rev_offsets,
            sources,
            bad_loop,
            marked,
        }
    }

    /// The bytes the tables take.
    pub(crate) fn bytes(&self) -> u64 {
        4 * (self.offsets.len() + self.targets.len() + self.rev_offsets.len() + self.sources.len())
            as u64
            + (self.bad_loop.len() as u64 / 4)
    }

    fn succ(&self, q: usize) -> &[u32] {
        &self.targets[self.offsets[q] as usize..self.offsets[q + 1] as usize]
    }

    fn pred(&self, q: usize) -> &[u32] {
        &self.sources[self.rev_offsets[q] as usize..self.rev_offsets[q + 1] as usize]
    }

    /// The nodes that can reach a marked node (backward breadth-first search).
    pub(crate) fn coreachable(&self) -> BitVec {
        let mut seen = self.marked.clone();
        let mut queue: Vec<u32> = self.marked.iter_ones().map(|q| q as u32).collect();
        let mut head = 0;
        while head < queue.len() {
            let q = queue[head] as usize;
            head += 1;
            for &p in self.pred(q) {
                if !seen[p as usize] {
                    seen.set(p as usize, true);
                    queue.push(p);
                }
            }
        }
        seen
    }

    /// The unmarked nodes that lie on, or lead within the unmarked nodes to, a cycle of unmarked
    /// nodes (self-loops count only when flagged in [`Graph::bad_loop`]). Empty exactly when
    /// the unmarked part is acyclic.
    pub(crate) fn cyclic_core(&self) -> BitVec {
        let n = self.marked.len();
        let mut alive = !self.marked.clone();
        // Peel nodes without predecessors, then nodes without successors, inside `alive`.
        let mut indeg = vec![0u32; n];
        let mut outdeg = vec![0u32; n];
        for q in alive.iter_ones() {
            let loops = self.bad_loop[q] as u32;
            indeg[q] = loops + self.pred(q).iter().filter(|&&p| alive[p as usize]).count() as u32;
            outdeg[q] = loops + self.succ(q).iter().filter(|&&t| alive[t as usize]).count() as u32;
        }
        let mut stack: Vec<usize> = alive.iter_ones().filter(|&q| indeg[q] == 0).collect();
        while let Some(q) = stack.pop() {
            alive.set(q, false);
            for &t in self.succ(q) {
                let t = t as usize;
                if alive[t] {
                    indeg[t] -= 1;
                    if indeg[t] == 0 {
                        stack.push(t);
                    }
                }
            }
        }
        for q in alive.iter_ones() {
            let loops = self.bad_loop[q] as u32;
            outdeg[q] = loops + self.succ(q).iter().filter(|&&t| alive[t as usize]).count() as u32;
        }
        let mut stack: Vec<usize> = alive.iter_ones().filter(|&q| outdeg[q] == 0).collect();
        while let Some(q) = stack.pop() {
            alive.set(q, false);
            for &p in self.pred(q) {
                let p = p as usize;
                if alive[p] {
                    outdeg[p] -= 1;
                    if outdeg[p] == 0 {
                        stack.push(p);
                    }
                }
            }
        }
        alive
    }

    /// A walk inside `core` from `start` until it closes a cycle: the nodes visited and the
    /// index where the cycle begins (the last node repeats that one). Every node of `core` has
    /// a successor in `core` (or a flagged self-loop), so the walk always closes.
    pub(crate) fn walk_to_cycle(&self, core: &BitSlice, start: usize) -> (Vec<usize>, usize) {
        let mut walk = vec![start];
        let mut at: HashMap<usize, usize, Mix> = HashMap::default();
        at.insert(start, 0);
        let mut q = start;
        loop {
            if self.bad_loop[q] {
                let at = walk.len() - 1;
                walk.push(q);
                return (walk, at);
            }
            let next = self
                .succ(q)
                .iter()
                .map(|&t| t as usize)
                .filter(|&t| core[t])
                .min()
                .expect("a node of the cyclic core has a successor in it");
            walk.push(next);
            if let Some(&i) = at.get(&next) {
                return (walk, i);
            }
            at.insert(next, walk.len() - 1);
            q = next;
        }
    }
}
