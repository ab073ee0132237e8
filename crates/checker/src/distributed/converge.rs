//! Convergence across the workers (DESIGN.md section 6, issue 12): the cyclic core of the
//! unmarked reachable states peeled by the owners of the states, as `crate::implicit`'s
//! `cyclic_core` peels it in one process, then the core's first state and a walk in it to a
//! cycle, chosen by the shared-memory engine's rules.
//!
//! Every worker indexes the states it owns (`crate::implicit::Index`, moved out of its levels
//! and back) and keeps one counter and a few bits per state. Degrees count *distinct*
//! neighbours other than the state itself, so that a removal notifies each neighbour once; the
//! peels' result is their unique fixpoint, whatever is counted, as long as the counts and the
//! notifications agree:
//!
//! 1. **States that lead to no cycle.** A state's counter starts at the number of its unmarked
//!    successors, computed at home (marking is a property of the state). A state whose counter
//!    is zero, and that has no self-loop of a label that is not exempt, is peeled; its removal
//!    is sent to the owner of each of its predecessors (`Model::predecessors`, exact on the
//!    reachable states), which decrements the predecessor's counter when it owns that state
//!    and it is still in the set.
//! 2. **States no cycle leads to.** Every state left sends one increment to the owner of each of
//!    its successors; the states whose counter stays zero are peeled in rounds, each removal
//!    sent to its successors' owners.
//!
//! Each round is one exchange and one reduction of the number of states peeled; the peel ends
//! when a round peels nothing anywhere. The first state of the core is the least state of the
//! first level that has one (the engine's least exploration position), and the walk takes, at
//! each step, the successor in the core of least position (two reductions per step), exactly
//! as `crate::implicit`'s walk does: the lasso is the shared engine's.
//!
//! Memory per state owned, at the peak: the index (its key, its position and the directory,
//! about `8 N + 5` bytes for `N`-word states), one 32-bit counter and three bits. The levels
//! move into the index and back, so the states are not held twice.

use bitvec::prelude::*;
use rustc_hash::FxHashMap;
use timely::worker::Worker;

use super::bfs::{BATCH, Local, Rounds, all_reduce, decode, encode};
use crate::implicit::Index;
use crate::model::{Model, Packed};

/// A lasso of the core found across the workers: the first state of the core, its level, and
/// a walk in the core from it until a cycle closes (`walk[cycle_at]` is repeated by the last
/// state, or the last state has a self-loop whose label is not exempt).
pub(crate) struct Lasso<S> {
    pub(crate) level: usize,
    pub(crate) start: S,
    pub(crate) walk: Vec<S>,
    pub(crate) cycle_at: usize,
}

/// The states a worker owns, indexed by rank, with the level of each.
struct Owned<S> {
    index: Index<S>,
    /// Where each level starts in the states the index was built from.
    starts: Vec<usize>,
}

impl<S: Packed> Owned<S> {
    /// Moves the levels into an index.
    fn of(levels: &mut Vec<Vec<S>>) -> Self {
        let mut starts = vec![0usize];
        let mut flat = Vec::with_capacity(levels.iter().map(Vec::len).sum());
        for l in levels.drain(..) {
            flat.extend_from_slice(&l);
            starts.push(flat.len());
        }
        Self {
            index: Index::build(flat),
            starts,
        }
    }

    /// The levels again.
    fn into_levels(self) -> Vec<Vec<S>> {
        let states = self.index.into_states();
        self.starts
            .windows(2)
            .map(|w| states[w[0]..w[1]].to_vec())
            .collect()
    }

    /// The level of rank `r`.
    fn level(&self, r: usize) -> usize {
        let p = self.index.position(r);
        self.starts.partition_point(|&s| s <= p) - 1
    }

    /// The least `(level, state)` among `ranks`.
    fn least(&self, ranks: impl Iterator<Item = usize>) -> Option<(usize, S)> {
        ranks.map(|r| (self.level(r), self.index.sorted[r])).min()
    }
}

/// States on their way to their owners, in records of [`BATCH`] states.
struct Outbox {
    bufs: Vec<Vec<u64>>,
    words: usize,
}

impl Outbox {
    fn new(peers: usize, words: usize) -> Self {
        Self {
            bufs: vec![Vec::new(); peers],
            words,
        }
    }

    /// Queues `s` for worker `to`. When that fills a record, sends it, steps the worker so
    /// that records flow meanwhile, and returns the states of the round that have arrived here
    /// so far (else nothing).
    fn push<S: Packed>(
        &mut self,
        net: &mut Rounds,
        worker: &mut Worker,
        to: usize,
        s: S,
    ) -> Vec<S> {
        let b = &mut self.bufs[to];
        encode(s, b);
        if b.len() < BATCH * self.words {
            return Vec::new();
        }
        net.send_full(to, b);
        worker.step();
        let mut got = Vec::new();
        for w in net.arrived() {
            got.extend(w.chunks_exact(self.words).map(decode::<S>));
            net.recycle(w);
        }
        got
    }

    /// Sends what is left and ends the round: the states sent to this worker.
    fn finish<S: Packed>(&mut self, net: &mut Rounds, worker: &mut Worker) -> Vec<S> {
        for (o, b) in self.bufs.iter_mut().enumerate() {
            if !b.is_empty() {
                net.send(o, std::mem::take(b));
            }
        }
        net.finish(worker)
            .iter()
            .flat_map(|w| w.chunks_exact(self.words).map(decode::<S>))
            .collect()
    }
}

/// The distinct states of `buf` other than `s`, into `out`.
/// The peel's first frontier: the ranks alive with a zero counter and no bad self-loop.
fn at_zero(alive: &BitVec, counters: &[u32], bad_loop: &BitVec) -> Vec<usize> {
    alive
        .iter_ones()
        .filter(|&r| counters[r] == 0 && !bad_loop[r])
        .collect()
}

fn distinct_others<S: Packed>(s: S, buf: impl Iterator<Item = S>, out: &mut Vec<S>) {
    out.clear();
    out.extend(buf.filter(|&t| t != s));
    out.sort_unstable();
    out.dedup();
}

/// What a peel reads and changes on one worker.
struct Peel<'a, S: Packed> {
    owned: &'a Owned<S>,
    reach: &'a Local<S>,
    alive: &'a BitVec,
    bad_loop: &'a BitVec,
    counters: Vec<u32>,
}

impl<S: Packed> Peel<'_, S> {
    /// Decrements the counter of `t` when this worker has it in the set; pushes its rank to
    /// `next` when that frees it.
    fn decrement(&mut self, t: S, next: &mut Vec<usize>) {
        if let Some(r) = self.owned.index.rank(t).filter(|&r| self.alive[r]) {
            debug_assert!(self.counters[r] > 0, "a removal counted once");
            self.counters[r] = self.counters[r].saturating_sub(1);
            if self.counters[r] == 0 && !self.bad_loop[r] {
                next.push(r);
            }
        }
    }

    /// Peels in rounds from `frontier` (ranks whose counter is zero): the removal of each
    /// state decrements the counters of the states `targets` lists for it, at their owners.
    /// Returns the ranks peeled here.
    fn run(
        &mut self,
        net: &mut Rounds,
        worker: &mut Worker,
        mut frontier: Vec<usize>,
        mut targets: impl FnMut(S, &mut Vec<S>),
    ) -> BitVec {
        let (me, peers) = (worker.index(), worker.peers());
        let mut peeled = bitvec![0; self.owned.index.len()];
        let mut out = Outbox::new(peers, S::WORDS);
        let mut ts = Vec::new();
        loop {
            let (sums, _) = all_reduce::<u64>(net, worker, &[frontier.len() as u64], &[]);
            if sums[0] == 0 {
                return peeled;
            }
            let mut next = Vec::new();
            for &q in &frontier {
                peeled.set(q, true);
                targets(self.owned.index.sorted[q], &mut ts);
                for &t in &ts {
                    let o = self.reach.owner(t, peers);
                    if o == me {
                        self.decrement(t, &mut next);
                    } else {
                        for a in out.push(net, worker, o, t) {
                            self.decrement(a, &mut next);
                        }
                    }
                }
            }
            for t in out.finish::<S>(net, worker) {
                self.decrement(t, &mut next);
            }
            frontier = next;
        }
    }
}

/// The first lasso of the core of the unmarked reachable states, found across the workers
/// (the same on every worker), or `None` when the unmarked part is acyclic (self-loops of
/// `exempt` labels aside). `levels` are this worker's levels (moved into an index meanwhile),
/// `reach` its visited set. The model must invert its transitions.
pub(crate) fn first_lasso<M: Model>(
    net: &mut Rounds,
    worker: &mut Worker,
    model: &M,
    levels: &mut Vec<Vec<M::State>>,
    reach: &Local<M::State>,
    exempt: &[u32],
) -> Option<Lasso<M::State>> {
    let owned = Owned::of(levels);
    let lasso = lasso_of(net, worker, model, &owned, reach, exempt);
    *levels = owned.into_levels();
    lasso
}

fn lasso_of<M: Model>(
    net: &mut Rounds,
    worker: &mut Worker,
    model: &M,
    owned: &Owned<M::State>,
    reach: &Local<M::State>,
    exempt: &[u32],
) -> Option<Lasso<M::State>> {
    let (me, peers) = (worker.index(), worker.peers());
    let index = &owned.index;
    let n = index.len();
    let mut alive: BitVec = (0..n).map(|r| !model.is_marked(index.sorted[r])).collect();
    let mut bad_loop = bitvec![0; n];
    let mut counters = vec![0u32; n];
    let (mut buf, mut ts) = (Vec::new(), Vec::new());
    let looped = |s: M::State, buf: &[(u32, M::State)]| {
        buf.iter().any(|&(l, t)| t == s && !exempt.contains(&l))
    };
    // Out-degrees into the unmarked states, at home.
    for r in alive.iter_ones() {
        let s = index.sorted[r];
        buf.clear();
        model.successors(s, &mut buf);
        bad_loop.set(r, looped(s, &buf));
        distinct_others(s, buf.iter().map(|&(_, t)| t), &mut ts);
        counters[r] = ts.iter().filter(|&&t| !model.is_marked(t)).count() as u32;
    }
    let frontier = at_zero(&alive, &counters, &bad_loop);
    let mut preds = Vec::new();
    let mut peel = Peel {
        owned,
        reach,
        alive: &alive,
        bad_loop: &bad_loop,
        counters,
    };
    let peeled = peel.run(net, worker, frontier, |s, out| {
        preds.clear();
        model.predecessors(s, &mut preds);
        distinct_others(s, preds.iter().copied(), out);
    });
    let mut counters = peel.counters;
    alive &= !peeled;
    // In-degrees from what is left, sent to the successors' owners.
    counters.iter_mut().for_each(|c| *c = 0);
    let mut out = Outbox::new(peers, M::State::WORDS);
    let mut incoming = Vec::new();
    for r in alive.iter_ones() {
        let s = index.sorted[r];
        buf.clear();
        model.successors(s, &mut buf);
        distinct_others(s, buf.iter().map(|&(_, t)| t), &mut ts);
        for &t in &ts {
            let o = reach.owner(t, peers);
            if o == me {
                incoming.push(t);
            } else {
                let arrived = out.push(net, worker, o, t);
                incoming.extend(arrived);
            }
        }
    }
    incoming.extend(out.finish::<M::State>(net, worker));
    for t in incoming {
        if let Some(r) = index.rank(t).filter(|&r| alive[r]) {
            counters[r] += 1;
        }
    }
    let frontier = at_zero(&alive, &counters, &bad_loop);
    let mut peel = Peel {
        owned,
        reach,
        alive: &alive,
        bad_loop: &bad_loop,
        counters,
    };
    let peeled = peel.run(net, worker, frontier, |s, out| {
        buf.clear();
        model.successors(s, &mut buf);
        distinct_others(s, buf.iter().map(|&(_, t)| t), out);
    });
    drop(peel);
    alive &= !peeled;
    // The core's first state, then the walk.
    let (level, start) = least_across(net, worker, owned.least(alive.iter_ones()))?;
    let mut walk = vec![start];
    let mut at = FxHashMap::default();
    at.insert(start, 0usize);
    let mut q = start;
    loop {
        buf.clear();
        model.successors(q, &mut buf);
        if looped(q, &buf) {
            let i = walk.len() - 1;
            walk.push(q);
            return Some(Lasso {
                level,
                start,
                walk,
                cycle_at: i,
            });
        }
        let here = buf
            .iter()
            .filter(|&&(_, t)| t != q)
            .filter_map(|&(_, t)| index.rank(t))
            .filter(|&r| alive[r]);
        let (_, next) = least_across(net, worker, owned.least(here))
            .expect("a state of the cyclic core has a successor in it");
        walk.push(next);
        if let Some(&i) = at.get(&next) {
            return Some(Lasso {
                level,
                start,
                walk,
                cycle_at: i,
            });
        }
        at.insert(next, walk.len() - 1);
        q = next;
    }
}

/// The least `(level, state)` over every worker's `mine`.
fn least_across<S: Packed>(
    net: &mut Rounds,
    worker: &mut Worker,
    mine: Option<(usize, S)>,
) -> Option<(usize, S)> {
    let (_, level) = all_reduce::<u64>(net, worker, &[], &[mine.map(|(l, _)| l as u64)]);
    let level = level[0]? as usize;
    let state = mine.filter(|&(l, _)| l == level).map(|(_, s)| s);
    let (_, state) = all_reduce(net, worker, &[], &[state]);
    state[0].map(|s| (level, s))
}
