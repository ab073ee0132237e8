//! The breadth-first search of one timely worker (DESIGN.md section 6, issue 12).
//!
//! Every worker owns the states whose mixed hash falls on it ([`owner`]) and keeps them, level by
//! level and each level in increasing order, with its own exact hash set of every state it has
//! seen; or, when the shared-memory engine would use a bitmap, the states of the blocks of
//! 2^[`block_bits`] consecutive indices dealt to it in turn, with its slice of the bitmap
//! ([`Local`]: 1 bit per potential state over all workers together). A level is expanded by
//! the owners of its states; each successor goes to its owner in batches of [`BATCH`] states
//! (a record `(worker, words)` routed by timely's `Exchange`), unless this worker sent it
//! before ([`Sent`]), and the owner keeps the new ones as its share of the next level (read
//! back from its slice in order, as the shared engine reads its bitmap, or sorted).
//!
//! The levels are synchronous: each exchange is one timestamp of one dataflow, closed by
//! advancing the input and stepping the worker until the probe has passed it (timely's
//! progress tracking says that every record of the round has been received everywhere). After
//! the states, a second round sends every worker's summary of the level (new states,
//! transitions, the least deadlocked state, the least bad state of each invariant) to every
//! worker, which all reduce them the same way: every worker decides the same stop, the same
//! budget and the same verdict positions, and no coordinator is needed.
//!
//! The rules are those of `crate::explore`: a deadlock or an invariant hit is the least state of
//! the first level that has one (the least exploration position, since levels are numbered
//! in state order); a budget crossed while expanding level `d` drops the level being found, keeps
//! levels `0..=d`, and still decides the invariants on level `d`.

use std::cell::RefCell;
use std::collections::HashSet;
use std::rc::Rc;
use std::time::{Duration, Instant};

use timely::container::CapacityContainerBuilder;
use timely::dataflow::channels::pact::Exchange;
use timely::dataflow::operators::generic::operator::Operator;
use timely::dataflow::operators::{Input, Probe};
use timely::dataflow::{InputHandle, ProbeHandle};
use timely::worker::Worker;

use super::converge::{Lasso, first_lasso};
use crate::explore::{Config, Invariant, Progress};
use crate::memory;
use crate::model::{Model, Packed};
use crate::visited::{Key, Mix, ShardedSet};

/// States per exchanged record.
pub(crate) const BATCH: usize = 4096;

/// The bytes of one record besides its words, as bincode writes it between processes: the
/// target worker (4) and the length of the words (8).
pub(crate) const RECORD_OVERHEAD: u64 = 12;

/// One exchanged record: the target worker and packed words.
type Rec = (u32, Vec<u64>);

/// The records received, by round, not yet taken.
type Inbox = Rc<RefCell<Vec<(u64, Vec<Rec>)>>>;

/// The owner worker of `s` among `peers` (a mixed hash of all its words).
#[inline]
pub(crate) fn owner<S: Packed>(s: S, peers: usize) -> usize {
    let h = s.hash64();
    let h = (h ^ (h >> 29)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    let h = h ^ (h >> 32);
    // Bits 40.. of the hash: each worker's hash table takes its buckets from the low bits and
    // its control bytes from the top 7 of the same hash, which must stay spread on every
    // worker (`h % peers` fixed the low bit of every key on a worker of two).
    ((h >> 40) % peers as u64) as usize
}

/// The most bits per block of the index space in dense mode: blocks are dealt to the workers
/// in turn, each worker getting at least 64 blocks when the index space is large enough.
/// Large blocks keep the successors that change only low digits on their parent's worker
/// (on the reference grid, 2^16 sends 21% of the transitions to the other of two workers,
/// 2^12 sends 35%).
pub(crate) const MAX_BLOCK_BITS: u32 = 16;

/// The bits per block for an index space of `n` states on `peers` workers: at least 64 blocks
/// per worker, blocks of 2^6 to 2^[`MAX_BLOCK_BITS`] states.
pub(crate) fn block_bits(n: u64, peers: usize) -> u32 {
    let per = (n / (64 * peers as u64)).max(1);
    (63 - per.leading_zeros()).clamp(6, MAX_BLOCK_BITS)
}

/// How the blocks of `2^shift` consecutive indices are dealt to `peers` workers in turn:
/// block `b` goes to worker `b % peers`, as its block number `b / peers` of its own.
#[derive(Clone, Copy)]
pub(crate) struct Deal {
    peers: u64,
    shift: u32,
    /// `log2(peers)` when `peers` is a power of two: the division is then a shift (a
    /// division per successor was a tenth of a worker's time on the reference grid).
    pow: Option<u32>,
}

impl Deal {
    fn new(shift: u32, peers: usize) -> Self {
        Self {
            peers: peers as u64,
            shift,
            pow: peers.is_power_of_two().then(|| peers.trailing_zeros()),
        }
    }

    /// The owner of index `i`.
    #[inline]
    fn owner(self, i: u64) -> usize {
        let b = i >> self.shift;
        match self.pow {
            Some(p) => (b & ((1 << p) - 1)) as usize,
            None => (b % self.peers) as usize,
        }
    }

    /// The position of index `i` in its owner's slice.
    #[inline]
    fn local(self, i: u64) -> u64 {
        let b = i >> self.shift;
        let own = match self.pow {
            Some(p) => b >> p,
            None => b / self.peers,
        };
        own << self.shift | (i & ((1 << self.shift) - 1))
    }

    /// The index at position `l` of worker `me`'s slice.
    #[inline]
    fn global(self, l: u64, me: usize) -> u64 {
        (((l >> self.shift) * self.peers + me as u64) << self.shift) | (l & ((1 << self.shift) - 1))
    }
}

/// The visited set of one worker: its slice of the bitmap over the index space (the blocks
/// of [`block_bits`] bits it owns, back to back) when the shared-memory engine would use a
/// bitmap, else an exact hash set of the states it owns.
pub(crate) enum Local<S: Packed> {
    /// Bits of the owned blocks.
    Dense { bits: Vec<u64>, deal: Deal },
    /// The owned states.
    Sparse(HashSet<Key<S>, Mix>),
}

impl<S: Packed> Local<S> {
    pub(crate) fn new(dense: Option<u64>, peers: usize) -> Self {
        match dense {
            Some(n) => {
                let shift = block_bits(n, peers);
                let blocks = (n >> shift) / peers as u64 + 1;
                Local::Dense {
                    bits: vec![0; (blocks << shift) as usize / 64],
                    deal: Deal::new(shift, peers),
                }
            }
            None => Local::Sparse(HashSet::default()),
        }
    }

    /// The owner worker of `s` among `peers`.
    #[inline]
    pub(crate) fn owner(&self, s: S, peers: usize) -> usize {
        match self {
            Local::Dense { deal, .. } => deal.owner(s.index()),
            Local::Sparse(_) => owner(s, peers),
        }
    }

    /// Inserts `s`, which this worker owns; whether it was new.
    #[inline]
    pub(crate) fn insert(&mut self, s: S) -> bool {
        match self {
            Local::Dense { bits, deal } => {
                let local = deal.local(s.index());
                let (w, b) = ((local >> 6) as usize, 1u64 << (local & 63));
                let new = bits[w] & b == 0;
                bits[w] |= b;
                new
            }
            Local::Sparse(set) => set.insert(Key(s)),
        }
    }

    /// Whether `s`, which this worker owns, is in the set.
    #[inline]
    pub(crate) fn contains(&self, s: S) -> bool {
        match self {
            Local::Dense { bits, deal } => {
                let local = deal.local(s.index());
                bits.get((local >> 6) as usize)
                    .is_some_and(|w| w & (1u64 << (local & 63)) != 0)
            }
            Local::Sparse(set) => set.contains(&Key(s)),
        }
    }

    /// The words of the dense slice (0 for a hash set).
    pub(crate) fn words(&self) -> usize {
        match self {
            Local::Dense { bits, .. } => bits.len(),
            Local::Sparse(_) => 0,
        }
    }

    /// Appends to `out`, in increasing order, the states of the dense slice of worker `me`
    /// that are not in `known` (a plain copy of the slice as of the last read, or with
    /// [`Local::know`]'s states), and brings `known` up to date: the shared engine's
    /// `read_new`, over the owned blocks. Nothing for a hash set.
    pub(crate) fn read_new(&self, known: &mut [u64], me: usize, out: &mut Vec<S>) {
        let Local::Dense { bits, deal } = self else {
            return;
        };
        for (k, (&now, old)) in bits.iter().zip(known.iter_mut()).enumerate() {
            let mut fresh = now & !*old;
            if fresh == 0 {
                continue;
            }
            *old = now;
            while fresh != 0 {
                let l = ((k as u64) << 6) + u64::from(fresh.trailing_zeros());
                out.push(S::from_index(deal.global(l, me)));
                fresh &= fresh - 1;
            }
        }
    }

    /// Records `s`, which this worker owns, in `known` (see [`Local::read_new`]).
    #[inline]
    pub(crate) fn know(&self, known: &mut [u64], s: S) {
        if let Local::Dense { deal, .. } = self {
            let l = deal.local(s.index());
            known[(l >> 6) as usize] |= 1 << (l & 63);
        }
    }

    pub(crate) fn bytes(&self) -> u64 {
        match self {
            Local::Dense { bits, .. } => 8 * bits.len() as u64,
            Local::Sparse(set) => set.capacity() as u64 * ShardedSet::<S>::SLOT_BYTES,
        }
    }
}

/// What a worker has sent to the other workers, so that a state crosses to its owner once
/// instead of once per predecessor (on the reference grid a state is the successor of 13.7
/// others). A state found here was sent before, in this round or an earlier one, so its owner
/// has it and it need not cross again. Repeats are dropped, never a first send: the search is
/// unchanged, only fewer states cross.
pub(crate) enum Sent<S> {
    /// Every state is sent.
    Off,
    /// The last state sent from each slot of a mixed hash (hash ownership: a state's copies
    /// come from predecessors anywhere, and a small cache of recent sends catches most).
    Cache { slots: Vec<Option<S>>, shift: u32 },
    /// One bit per state of every other worker's blocks, exact (dense ownership, while the
    /// visited sets with these bits stay within twice the shared engine's: see
    /// [`Sent::for_slices`]).
    Slices { bits: Vec<Vec<u64>>, deal: Deal },
}

impl<S: Packed> Sent<S> {
    /// The most slots of a cache: 2^[`Sent::MAX_BITS`] (1 MiB for one-word states).
    pub(crate) const MAX_BITS: u32 = 16;

    /// A cache of 2^10 slots, grown by [`Sent::fit`].
    pub(crate) fn cache() -> Self {
        Sent::Cache {
            slots: vec![None; 1 << 10],
            shift: 64 - 10,
        }
    }

    /// What suits `local`: a cache for a hash set; for a slice, the other workers' bits when
    /// there are at most 3 workers, else nothing. The shared engine keeps 2 bits per potential
    /// state (its bitmap and its copy); the workers keep 1 together for their slices and 1
    /// for their copies, and these bits add `peers - 1`: 2x the shared engine's at 3 workers.
    /// (A cache in front of a slice cost more in misses than it saved: on the reference grid it
    /// took a third of a worker's time and saved a quarter of the states sent.)
    pub(crate) fn for_slices(local: &Local<S>, peers: usize, me: usize) -> Self {
        match local {
            Local::Sparse(_) => Self::cache(),
            Local::Dense { bits, deal } if peers <= 3 => Sent::Slices {
                bits: (0..peers)
                    .map(|o| {
                        if o == me {
                            Vec::new()
                        } else {
                            vec![0; bits.len()]
                        }
                    })
                    .collect(),
                deal: *deal,
            },
            Local::Dense { .. } => Sent::Off,
        }
    }

    /// Grows a cache to the power of two at or above `frontier` (2^10 to
    /// 2^[`Sent::MAX_BITS`] slots), forgetting what was sent: a small model keeps a small
    /// cache.
    pub(crate) fn fit(&mut self, frontier: usize) {
        if let Sent::Cache { slots, shift } = self {
            let bits =
                (frontier.max(1).next_power_of_two().trailing_zeros()).clamp(10, Self::MAX_BITS);
            if 1usize << bits > slots.len() {
                *slots = vec![None; 1 << bits];
                *shift = 64 - bits;
            }
        }
    }

    /// Whether `s`, owned by worker `to`, must be sent (and from now on counts as sent).
    #[inline]
    pub(crate) fn first(&mut self, s: S, to: usize) -> bool {
        match self {
            Sent::Off => true,
            Sent::Cache { slots, shift } => {
                let h = s.hash64().wrapping_mul(0x9E37_79B9_7F4A_7C15);
                let slot = &mut slots[(h >> *shift) as usize];
                if *slot == Some(s) {
                    return false;
                }
                *slot = Some(s);
                true
            }
            Sent::Slices { bits, deal } => {
                let l = deal.local(s.index());
                let (w, b) = ((l >> 6) as usize, 1u64 << (l & 63));
                let word = &mut bits[to][w];
                let new = *word & b == 0;
                *word |= b;
                new
            }
        }
    }

    pub(crate) fn bytes(&self) -> u64 {
        match self {
            Sent::Off => 0,
            Sent::Cache { slots, .. } => (slots.len() * std::mem::size_of::<Option<S>>()) as u64,
            Sent::Slices { bits, .. } => bits.iter().map(|b| 8 * b.len() as u64).sum(),
        }
    }
}

/// Appends the words of `s`.
#[inline]
pub(crate) fn encode<S: Packed>(s: S, out: &mut Vec<u64>) {
    for i in 0..S::WORDS {
        out.push(s.word(i));
    }
}

/// The state of `S::WORDS` words.
#[inline]
pub(crate) fn decode<S: Packed>(w: &[u64]) -> S {
    let mut s = S::from_index(w[0]);
    for (i, &x) in w.iter().enumerate().skip(1) {
        s.add(i, x);
    }
    s
}

/// One exchange channel used in rounds: records sent during a round are all received, by
/// their target workers, when [`Rounds::finish`] returns.
pub(super) struct Rounds {
    input: InputHandle<u64, CapacityContainerBuilder<Vec<Rec>>>,
    probe: ProbeHandle<u64>,
    inbox: Inbox,
    time: u64,
    process: usize,
    per_process: usize,
    /// Bytes of records sent to workers of other processes.
    remote_bytes: u64,
    /// Received records' buffers, for the next full records sent (no allocation, no page
    /// fault, no growth by doubling per record).
    spare: Vec<Vec<u64>>,
}

impl Rounds {
    fn new(worker: &mut Worker, per_process: usize) -> Self {
        let mut input = InputHandle::new();
        let inbox: Inbox = Rc::new(RefCell::new(Vec::new()));
        let sink = Rc::clone(&inbox);
        let probe = worker.dataflow::<u64, _, _>(|scope| {
            scope
                .input_from(&mut input)
                .unary::<CapacityContainerBuilder<Vec<()>>, _, _, _>(
                    Exchange::new(|r: &Rec| u64::from(r.0)),
                    "Inbox",
                    move |_, _| {
                        move |input, _output| {
                            input.for_each_stamp(|cap, data| {
                                let t = cap.stamp().iter().copied().min().unwrap_or_default();
                                let mut sink = sink.borrow_mut();
                                for c in data {
                                    sink.push((t, std::mem::take(c)));
                                }
                            });
                        }
                    },
                )
                .probe()
                .0
        });
        let process = worker.index() / per_process;
        Self {
            input,
            probe,
            inbox,
            time: 0,
            process,
            per_process,
            remote_bytes: 0,
            spare: Vec::new(),
        }
    }

    /// Sends the full record `buf` to `to` and leaves in `buf` an empty buffer of at least the
    /// same capacity: a received record's when one is spare.
    pub(super) fn send_full(&mut self, to: usize, buf: &mut Vec<u64>) {
        let cap = buf.capacity();
        let fresh = match self.spare.pop() {
            Some(mut v) if v.capacity() >= cap => {
                v.clear();
                v
            }
            _ => Vec::with_capacity(cap),
        };
        let full = std::mem::replace(buf, fresh);
        self.send(to, full);
    }

    /// Keeps a received record's buffer for [`Rounds::send_full`].
    pub(super) fn recycle(&mut self, v: Vec<u64>) {
        if self.spare.len() < 64 && v.capacity() >= BATCH {
            self.spare.push(v);
        }
    }

    pub(super) fn send(&mut self, to: usize, words: Vec<u64>) {
        if to / self.per_process != self.process {
            self.remote_bytes += RECORD_OVERHEAD + 8 * words.len() as u64;
        }
        self.input.send((to as u32, words));
    }

    /// The words of the records of the current round that have arrived so far (taken: the
    /// round's [`Rounds::finish`] returns only the rest).
    pub(super) fn arrived(&mut self) -> Vec<Vec<u64>> {
        let t = self.time;
        let mut inbox = self.inbox.borrow_mut();
        if inbox.iter().all(|(rt, _)| *rt != t) {
            return Vec::new();
        }
        let mut now = Vec::new();
        inbox.retain_mut(|(rt, c)| {
            if *rt == t {
                now.extend(std::mem::take(c).into_iter().map(|(_, w)| w));
                false
            } else {
                true
            }
        });
        now
    }

    /// Ends the round: the words of every record sent to this worker during it.
    pub(super) fn finish(&mut self, worker: &mut Worker) -> Vec<Vec<u64>> {
        let t = self.time;
        self.time += 1;
        self.input.advance_to(self.time);
        let (probe, time) = (&self.probe, self.time);
        // Step, yielding the core between steps (the workers this one waits for may need it:
        // parking costs a scheduler wake-up per round, milliseconds on a loaded machine), and
        // park briefly only after a long wait.
        let start = Instant::now();
        while probe.less_than(&time) {
            worker.step();
            if !probe.less_than(&time) {
                break;
            }
            if start.elapsed() < Duration::from_millis(50) {
                std::thread::yield_now();
            } else {
                worker.step_or_park(Some(Duration::from_micros(500)));
            }
        }
        let mut inbox = self.inbox.borrow_mut();
        let mut now = Vec::new();
        let mut later = Vec::new();
        for (rt, c) in inbox.drain(..) {
            if rt == t {
                now.extend(c.into_iter().map(|(_, w)| w));
            } else {
                later.push((rt, c));
            }
        }
        *inbox = later;
        now
    }
}

/// What one worker's run needs.
pub(crate) struct Job<'a, 'b, M: Model> {
    pub(crate) model: &'a M,
    pub(crate) config: &'a Config,
    pub(crate) invariants: &'a [Invariant<'b, M::State>],
    pub(crate) progress: Option<&'a (dyn Fn(&Progress) + Sync)>,
    /// Gather every state at the first worker of each process (nonblocking or convergence
    /// are decided there); else only the violations' paths are rebuilt.
    pub(crate) gather: bool,
    /// Decide nonblocking here, by a backward search over the model's predecessors across
    /// the workers (when the search is complete).
    pub(crate) backward: bool,
    /// Decide convergence here, with these exempt self-loop labels, by peeling the cyclic
    /// core across the workers (`converge`; when the search is complete).
    pub(crate) convergence: Option<&'a [u32]>,
    /// Whether the shared-memory engine would use a bitmap (its index space check and its
    /// memory budget formula are applied as it does).
    pub(crate) dense: bool,
    /// The shared-memory engine's fixed bytes (the bitmaps) for its memory budget check.
    pub(crate) fixed_bytes: u64,
    /// The shared-memory engine's bytes per state for its memory budget check.
    pub(crate) per_state: u64,
    /// Workers per process.
    pub(crate) per_process: usize,
    pub(crate) t0: Instant,
}

/// The outcome of the search, the same on every worker; plus, at the first worker of every
/// process when gathered, every reachable state level by level.
pub(crate) struct Outcome<S> {
    /// The sizes of the levels kept.
    pub(crate) levels: Vec<u64>,
    pub(crate) transitions: u64,
    /// The level and the least state of the first level with a deadlock.
    pub(crate) deadlock: Option<(usize, S)>,
    /// The same for every invariant's bad states.
    pub(crate) hits: Vec<Option<(usize, S)>>,
    pub(crate) incomplete: Option<String>,
    /// Summed over every worker: bytes of the visited sets, of the state tables, sent between
    /// processes, and the states sent between processes.
    pub(crate) visited_bytes: u64,
    pub(crate) table_bytes: u64,
    pub(crate) remote_bytes: u64,
    pub(crate) remote_states: u64,
    /// Seconds of the forward search.
    pub(crate) seconds: f64,
    /// Every level, each in increasing order (first worker of each process, when gathered).
    pub(crate) gathered: Option<Vec<Vec<S>>>,
    /// Otherwise, the states of the violations' shortest paths, level by level (first worker
    /// of each process).
    pub(crate) paths: Option<Vec<Vec<S>>>,
    /// The first blocking state and its level, when nonblocking was decided here.
    pub(crate) blocking: Option<Option<(usize, S)>>,
    /// The first lasso of the cyclic core, when convergence was decided here.
    pub(crate) lasso: Option<Option<Lasso<S>>>,
}

/// A level's summary as sent to every worker: counters, then each optional state as a flag
/// word and its words.
fn summary<S: Packed>(counters: &[u64], states: &[Option<S>]) -> Vec<u64> {
    let mut v = counters.to_vec();
    for s in states {
        match s {
            Some(s) => {
                v.push(1);
                encode(*s, &mut v);
            }
            None => {
                v.push(0);
                v.extend(std::iter::repeat_n(0, S::WORDS));
            }
        }
    }
    v
}

/// Sends `counters` and `states` to every worker; returns the sums of the counters and the
/// least of each state over every worker.
pub(super) fn all_reduce<S: Packed>(
    net: &mut Rounds,
    worker: &mut Worker,
    counters: &[u64],
    states: &[Option<S>],
) -> (Vec<u64>, Vec<Option<S>>) {
    let msg = summary(counters, states);
    for w in 0..worker.peers() {
        net.send(w, msg.clone());
    }
    let got = net.finish(worker);
    let mut sums = vec![0u64; counters.len()];
    let mut mins: Vec<Option<S>> = vec![None; states.len()];
    for m in &got {
        for (s, x) in sums.iter_mut().zip(m) {
            *s = s.wrapping_add(*x);
        }
        for (i, slot) in mins.iter_mut().enumerate() {
            let at = counters.len() + i * (1 + S::WORDS);
            if m[at] == 1 {
                let s: S = decode(&m[at + 1..at + 1 + S::WORDS]);
                *slot = Some(slot.map_or(s, |x| x.min(s)));
            }
        }
    }
    (sums, mins)
}

/// Inserts the states of a received record into `visited`; returns how many were new, and
/// pushes them onto `next` unless the level is read back from the slice (`scan`).
fn take_in<S: Packed>(words: &[u64], visited: &mut Local<S>, scan: bool, next: &mut Vec<S>) -> u64 {
    let mut fresh = 0;
    for c in words.chunks_exact(S::WORDS) {
        let t: S = decode(c);
        if visited.insert(t) {
            fresh += 1;
            if !scan {
                next.push(t);
            }
        }
    }
    fresh
}

fn first_hits<M: Model>(job: &Job<'_, '_, M>, level: &[M::State]) -> Vec<Option<M::State>> {
    job.invariants
        .iter()
        .map(|inv| level.iter().copied().find(|&s| (inv.bad)(s)))
        .collect()
}

/// The search on one worker.
pub(crate) fn work<M: Model>(worker: &mut Worker, job: &Job<'_, '_, M>) -> Outcome<M::State> {
    let model = job.model;
    let me = worker.index();
    let peers = worker.peers();
    let mut net = Rounds::new(worker, job.per_process);
    let n_inv = job.invariants.len();

    let mut init = Vec::new();
    model.init_states(&mut init);
    init.sort_unstable();
    init.dedup();
    let space = model.index_space();
    let mut incomplete = None;
    if let Some(k) = space.and_then(|n| init.iter().position(|s| s.index() >= n)) {
        incomplete = Some(format!(
            "the model's initial state {:?} lies outside its index space",
            init[k]
        ));
        init.truncate(k);
    }
    // As in shared memory: when not even the initial states fit beside what every process
    // holds already, nothing is allocated for them.
    let budget = job.config.memory_budget;
    let resident = memory::resident();
    let over =
        resident.is_some_and(|r| r.saturating_add(init.len() as u64 * job.per_state) > budget);
    let (sums, largest) = all_reduce::<u64>(
        &mut net,
        worker,
        &[u64::from(over)],
        &[resident.map(|r| !r)],
    );
    if sums[0] > 0 {
        incomplete = Some(format!(
            "memory budget of {budget} bytes exceeded after 0 states ({} MiB resident)",
            largest[0].map_or(0, |r| !r) >> 20
        ));
        init.clear();
    }
    let mut visited: Local<M::State> = Local::new(space.filter(|_| job.dense), peers);
    let mine: Vec<M::State> = init
        .iter()
        .copied()
        .filter(|&s| visited.owner(s, peers) == me)
        .collect();
    // A plain copy of the dense slice as of the last level read (the shared engine's `known`).
    let mut known = vec![0u64; visited.words()];
    let mut sent = Sent::for_slices(&visited, peers, me);
    for &s in &mine {
        visited.insert(s);
        visited.know(&mut known, s);
    }
    let mut levels: Vec<Vec<M::State>> = vec![mine];
    let mut sizes: Vec<u64> = vec![init.len() as u64];
    let mut total = init.len() as u64;
    drop(init);
    let max_states = job.config.max_states.unwrap_or(u64::MAX);
    if incomplete.is_none() && total > max_states {
        incomplete = Some(format!(
            "state budget exceeded: more than {max_states} states"
        ));
    }
    let space_end = if job.dense {
        space.unwrap_or(u64::MAX)
    } else {
        u64::MAX
    };
    let mut transitions = 0u64;
    let mut deadlock: Option<(usize, M::State)> = None;
    let mut hits: Vec<Option<(usize, M::State)>> = vec![None; n_inv];
    let mut remote_states = 0u64;
    let mut expanded_last = false;
    let mut buf = Vec::new();
    let w = M::State::WORDS;

    while incomplete.is_none() {
        let d = sizes.len() - 1;
        if sizes[d] == 0 {
            sizes.pop();
            levels.pop();
            break;
        }
        if let Some(cb) = job.progress.filter(|_| me == 0) {
            cb(&Progress {
                depth: d,
                states: total,
                transitions,
                frontier: sizes[d],
                seconds: job.t0.elapsed().as_secs_f64(),
            });
        }
        let mut out: Vec<Vec<u64>> = vec![Vec::new(); peers];
        let mut next: Vec<M::State> = Vec::new();
        let frontier = &levels[d];
        // As in shared memory: read the next level back from the slice when scanning its
        // words costs less than sorting, judged by this worker's share of the level.
        let scan = visited.words() > 0 && visited.words() <= 8 * frontier.len();
        let mut fresh = 0u64;
        sent.fit(frontier.len());
        let mut level_transitions = 0u64;
        let mut level_deadlock = None;
        let mut outside = None;
        for &s in frontier {
            buf.clear();
            model.successors(s, &mut buf);
            if buf.is_empty() && level_deadlock.is_none() {
                level_deadlock = Some(s);
            }
            level_transitions += buf.len() as u64;
            for &(_, t) in &buf {
                if t.index() >= space_end {
                    outside = Some(outside.map_or(t.index(), |o: u64| o.min(t.index())));
                    continue;
                }
                let o = visited.owner(t, peers);
                if o == me {
                    if visited.insert(t) {
                        fresh += 1;
                        if !scan {
                            next.push(t);
                        }
                    }
                } else if sent.first(t, o) {
                    let b = &mut out[o];
                    encode(t, b);
                    if b.len() >= BATCH * w {
                        if o / job.per_process != me / job.per_process {
                            remote_states += BATCH as u64;
                        }
                        net.send_full(o, b);
                        // Let the records flow while the level is expanded, and take in
                        // what the others sent so far (the exchange overlaps the work).
                        worker.step();
                        for words in net.arrived() {
                            fresh += take_in(&words, &mut visited, scan, &mut next);
                            net.recycle(words);
                        }
                    }
                }
            }
        }
        let level_hits = first_hits(job, frontier);
        for (o, b) in out.into_iter().enumerate() {
            if !b.is_empty() {
                if o / job.per_process != me / job.per_process {
                    remote_states += (b.len() / w) as u64;
                }
                net.send(o, b);
            }
        }
        for words in net.finish(worker) {
            fresh += take_in(&words, &mut visited, scan, &mut next);
            net.recycle(words);
        }
        if scan {
            next.reserve_exact(fresh as usize);
            visited.read_new(&mut known, me, &mut next);
        } else {
            next.sort_unstable();
            for &t in &next {
                visited.know(&mut known, t);
            }
        }
        debug_assert_eq!(next.len() as u64, fresh);
        // The budget holds against each process's resident set, the level just found
        // included (`crate::memory`); where it cannot be read, against the estimate.
        let resident = memory::resident();
        let over = resident.is_some_and(|r| r > job.config.memory_budget);
        let mut states = vec![level_deadlock];
        states.extend(&level_hits);
        let (sums, mins) = all_reduce(
            &mut net,
            worker,
            &[
                next.len() as u64,
                level_transitions,
                u64::from(outside.is_some()),
                u64::from(over),
            ],
            &states,
        );
        // The largest resident set of the cluster, for the reason (a minimum of complements).
        let largest = if sums[3] > 0 {
            let (_, m) = all_reduce::<u64>(&mut net, worker, &[], &[resident.map(|r| !r)]);
            m[0].map_or(0, |r| !r)
        } else {
            0
        };
        let outside_min = if sums[2] > 0 {
            let (_, m) = all_reduce::<u64>(&mut net, worker, &[], &[outside]);
            m[0]
        } else {
            None
        };
        let found = sums[0];
        let now = total + found;
        if let Some(t) = outside_min {
            incomplete = Some(format!(
                "the model produced state {t} outside its index space {}",
                space.unwrap_or(0)
            ));
        } else if now > max_states
            || sums[3] > 0
            || (resident.is_none()
                && job.fixed_bytes + now * job.per_state > job.config.memory_budget)
        {
            incomplete = Some(if now > max_states {
                format!("state budget exceeded: more than {max_states} states")
            } else if sums[3] > 0 {
                format!(
                    "memory budget of {} bytes exceeded after {now} states ({} MiB resident)",
                    job.config.memory_budget,
                    largest >> 20
                )
            } else {
                format!(
                    "memory budget of {} bytes exceeded after {now} states",
                    job.config.memory_budget
                )
            });
        }
        if incomplete.is_some() {
            for (h, m) in hits.iter_mut().zip(&mins[1..]) {
                if h.is_none() {
                    *h = m.map(|s| (d, s));
                }
            }
            expanded_last = true;
            break;
        }
        total = now;
        transitions += sums[1];
        if deadlock.is_none() {
            deadlock = mins[0].map(|s| (d, s));
        }
        for (h, m) in hits.iter_mut().zip(&mins[1..]) {
            if h.is_none() {
                *h = m.map(|s| (d, s));
            }
        }
        levels.push(next);
        sizes.push(found);
    }
    if incomplete.is_some() && !expanded_last {
        // Stopped before expanding the last level: its invariants are still decided exactly.
        let d = sizes.len() - 1;
        let local = first_hits(job, &levels[d]);
        let (_, mins) = all_reduce(&mut net, worker, &[], &local);
        for (h, m) in hits.iter_mut().zip(mins) {
            if h.is_none() {
                *h = m.map(|s| (d, s));
            }
        }
    }
    let seconds = job.t0.elapsed().as_secs_f64();
    // The copy of the slice counts as the shared engine counts its own.
    let visited_bytes = visited.bytes() + 8 * known.len() as u64 + sent.bytes();
    drop(known);
    drop(sent);
    let table_bytes: u64 = levels
        .iter()
        .map(|l| (l.capacity() * std::mem::size_of::<M::State>()) as u64)
        .sum();
    let sent = net.remote_bytes;
    let (sums, _) = all_reduce::<u64>(
        &mut net,
        worker,
        &[visited_bytes, table_bytes, sent, remote_states],
        &[],
    );
    let blocking = (job.backward && incomplete.is_none())
        .then(|| first_blocking(&mut net, worker, job, &levels, &visited));
    let lasso = job
        .convergence
        .filter(|_| incomplete.is_none())
        .map(|exempt| first_lasso(&mut net, worker, model, &mut levels, &visited, exempt));
    // Without nonblocking and convergence, only the violations' paths are needed: rebuilt
    // across the workers, level by level, by the shared engine's rule.
    let paths = (!job.gather).then(|| {
        let mut chosen: Vec<Vec<M::State>> = vec![Vec::new(); sizes.len()];
        let starts = lasso.iter().flatten().map(|l| (l.level, l.start));
        let violations = deadlock.iter().chain(hits.iter().flatten()).copied();
        let blocked = blocking.iter().flatten().copied();
        for (l, s) in violations.chain(blocked).chain(starts) {
            for (k, p) in rebuild(&mut net, worker, job, &levels, l, s)
                .into_iter()
                .enumerate()
            {
                chosen[k].push(p);
            }
        }
        for c in &mut chosen {
            c.sort_unstable();
            c.dedup();
        }
        chosen
    });
    let gathered = job.gather.then(|| {
        let leaders: Vec<usize> = (0..peers).step_by(job.per_process).collect();
        for (l, level) in levels.iter().enumerate() {
            for chunk in level.chunks(BATCH) {
                let mut v = Vec::with_capacity(1 + chunk.len() * w);
                v.push(l as u64);
                for &s in chunk {
                    encode(s, &mut v);
                }
                for &leader in &leaders {
                    net.send(leader, v.clone());
                }
            }
        }
        let mut all: Vec<Vec<M::State>> = vec![Vec::new(); sizes.len()];
        for v in net.finish(worker) {
            let l = v[0] as usize;
            all[l].extend(v[1..].chunks_exact(w).map(decode::<M::State>));
        }
        for l in &mut all {
            l.sort_unstable();
        }
        all
    });
    let gathered = if me % job.per_process == 0 {
        gathered
    } else {
        None
    };
    let paths = paths.filter(|_| me % job.per_process == 0);
    Outcome {
        levels: sizes,
        transitions,
        deadlock,
        hits,
        incomplete,
        visited_bytes: sums[0],
        table_bytes: sums[1],
        remote_bytes: sums[2],
        remote_states: sums[3],
        seconds,
        gathered,
        paths,
        blocking,
        lasso,
    }
}

/// Nonblocking across the workers: a level-synchronous backward search from the reachable
/// marked states over [`Model::predecessors`], each predecessor sent to its owner, which keeps
/// it when it reached it forward and had not kept it yet (the set of states that can reach a
/// marked state does not depend on the order). Returns the first reachable state, in
/// exploration order, outside that set (the least state of the first level that has one),
/// with its level: what `crate::backward` finds.
fn first_blocking<M: Model>(
    net: &mut Rounds,
    worker: &mut Worker,
    job: &Job<'_, '_, M>,
    levels: &[Vec<M::State>],
    reach: &Local<M::State>,
) -> Option<(usize, M::State)> {
    let model = job.model;
    let (me, peers) = (worker.index(), worker.peers());
    let w = M::State::WORDS;
    let space = model.index_space().filter(|_| job.dense);
    let mut co: Local<M::State> = Local::new(space, peers);
    let mut frontier: Vec<M::State> = levels
        .iter()
        .flatten()
        .copied()
        .filter(|&s| model.is_marked(s))
        .collect();
    for &s in &frontier {
        co.insert(s);
    }
    let mut buf = Vec::new();
    let mut sent = Sent::for_slices(&co, peers, me);
    loop {
        let mut out: Vec<Vec<u64>> = vec![Vec::new(); peers];
        let mut next = Vec::new();
        sent.fit(frontier.len());
        let keep = |p: M::State, co: &mut Local<M::State>, next: &mut Vec<M::State>| {
            if reach.contains(p) && co.insert(p) {
                next.push(p);
            }
        };
        for &s in &frontier {
            buf.clear();
            model.predecessors(s, &mut buf);
            for &p in &buf {
                if space.is_some_and(|n| p.index() >= n || (1..w).any(|i| p.word(i) != 0)) {
                    continue;
                }
                let o = reach.owner(p, peers);
                if o == me {
                    keep(p, &mut co, &mut next);
                } else if sent.first(p, o) {
                    encode(p, &mut out[o]);
                    if out[o].len() >= BATCH * w {
                        net.send_full(o, &mut out[o]);
                        worker.step();
                        for words in net.arrived() {
                            for c in words.chunks_exact(w) {
                                keep(decode(c), &mut co, &mut next);
                            }
                            net.recycle(words);
                        }
                    }
                }
            }
        }
        for (o, b) in out.into_iter().enumerate() {
            if !b.is_empty() {
                net.send(o, b);
            }
        }
        for words in net.finish(worker) {
            for c in words.chunks_exact(w) {
                keep(decode(c), &mut co, &mut next);
            }
        }
        let (sums, _) = all_reduce::<u64>(net, worker, &[next.len() as u64], &[]);
        if sums[0] == 0 {
            break;
        }
        frontier = next;
    }
    // The first level with a state outside `co`, then its least such state.
    let mine = levels
        .iter()
        .position(|l| l.iter().any(|&s| !co.contains(s)))
        .map(|l| l as u64);
    let (_, level) = all_reduce::<u64>(net, worker, &[], &[mine]);
    let level = level[0]? as usize;
    let least = levels[level].iter().copied().find(|&s| !co.contains(s));
    let (_, least) = all_reduce(net, worker, &[], &[least]);
    least[0].map(|s| (level, s))
}

/// The shortest path to state `s` of level `l`, one state per level from an initial state: at
/// each level, the least state of the previous level that has the current one as a successor
/// (`crate::explore`'s `path_to`), found by every worker in its own share and reduced.
fn rebuild<M: Model>(
    net: &mut Rounds,
    worker: &mut Worker,
    job: &Job<'_, '_, M>,
    levels: &[Vec<M::State>],
    l: usize,
    s: M::State,
) -> Vec<M::State> {
    let mut path = vec![s];
    let mut buf = Vec::new();
    for k in (0..l).rev() {
        let target = *path.last().expect("nonempty");
        let mine = levels[k].iter().copied().find(|&p| {
            buf.clear();
            job.model.successors(p, &mut buf);
            buf.iter().any(|&(_, t)| t == target)
        });
        let (_, min) = all_reduce(net, worker, &[], &[mine]);
        path.push(min[0].expect("a state of level d has a predecessor in level d-1"));
    }
    path.reverse();
    path
}
