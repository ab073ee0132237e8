//! Visited sets of the breadth-first search (DESIGN.md section 6): a bitmap over the mixed-radix
//! index with atomic test-and-set when the index space fits the memory budget, else an exact
//! sharded hash set. Both are exact: a proof needs every state, never a lossy fingerprint.

use std::collections::HashSet;
use std::hash::{BuildHasherDefault, Hasher};
use std::sync::Mutex;
use std::sync::atomic::{AtomicU64, Ordering};

use crate::model::Packed;

/// A concurrent bitmap of `len` bits.
pub(crate) struct AtomicBitmap {
    words: Vec<AtomicU64>,
}

impl AtomicBitmap {
    /// A zeroed bitmap of `len` bits.
    pub(crate) fn new(len: u64) -> Self {
        Self {
            words: crate::memory::zeroed(len.div_ceil(64) as usize),
        }
    }

    /// The bytes the bitmap of `len` bits takes.
    pub(crate) fn bytes_for(len: u64) -> u64 {
        len.div_ceil(64) * 8
    }

    /// Sets bit `i` and returns whether it was clear. A plain load first keeps the common
    /// "already visited" case free of read-modify-write traffic.
    #[inline]
    pub(crate) fn test_and_set(&self, i: u64) -> bool {
        let w = &self.words[(i >> 6) as usize];
        let bit = 1u64 << (i & 63);
        if w.load(Ordering::Relaxed) & bit != 0 {
            return false;
        }
        w.fetch_or(bit, Ordering::Relaxed) & bit == 0
    }

    /// Whether bit `i` is set.
    #[inline]
    pub(crate) fn get(&self, i: u64) -> bool {
        self.words[(i >> 6) as usize].load(Ordering::Relaxed) & (1u64 << (i & 63)) != 0
    }

    /// The words, for scans.
    pub(crate) fn words(&self) -> &[AtomicU64] {
        &self.words
    }

    /// The memory taken, in bytes.
    pub(crate) fn bytes(&self) -> u64 {
        self.words.len() as u64 * 8
    }
}

/// A multiplicative hasher for `u64` keys (the keys are already well spread mixed-radix
/// indices; SipHash would cost more than the rest of an insert).
#[derive(Default, Clone, Copy)]
pub(crate) struct MixHasher(u64);

impl Hasher for MixHasher {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 = (self.0.rotate_left(8) ^ b as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15);
        }
    }
    fn write_u64(&mut self, x: u64) {
        let h = (x ^ (x >> 29)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        self.0 = h ^ (h >> 32);
    }
}

/// The hasher builder of the hash sets and maps of this crate.
pub(crate) type Mix = BuildHasherDefault<MixHasher>;

/// The number of shards of [`ShardedSet`].
pub(crate) const SHARDS: usize = 64;

/// A hash set key: the packed state, hashed through [`Packed::hash64`] (one `write_u64`, as
/// the `u64` keys always were, instead of the byte-wise hashing of arrays).
#[derive(Clone, Copy, PartialEq, Eq)]
pub(crate) struct Key<S>(pub(crate) S);

impl<S: Packed> std::hash::Hash for Key<S> {
    #[inline]
    fn hash<H: Hasher>(&self, state: &mut H) {
        state.write_u64(self.0.hash64());
    }
}

/// An exact concurrent set of packed states (the whole key is stored: never a fingerprint):
/// 64 mutex-guarded shards chosen by hash.
pub(crate) struct ShardedSet<S: Packed> {
    shards: Vec<Mutex<HashSet<Key<S>, Mix>>>,
}

impl<S: Packed> ShardedSet<S> {
    pub(crate) fn new() -> Self {
        Self {
            shards: (0..SHARDS)
                .map(|_| Mutex::new(HashSet::default()))
                .collect(),
        }
    }

    /// Inserts the distinct states `xs`, none of which is in the set yet, in parallel, after
    /// making room for all of them (a model's initial states: millions for the closed loop):
    /// a block at a time, its states sorted by shard in parallel chunks, then every shard
    /// filled under one lock (a lock per state cost more than the insertions on two threads).
    pub(crate) fn insert_distinct(&self, xs: &[S]) {
        use rayon::prelude::*;
        /// States sorted by shard at a time (so the copy takes at most 8 MB a word).
        const BLOCK: usize = 1 << 20;
        let per_shard = xs.len() / SHARDS + xs.len() / (4 * SHARDS) + 16;
        self.shards.par_iter().for_each(|s| {
            s.lock()
                .unwrap_or_else(|p| p.into_inner())
                .reserve(per_shard);
        });
        for block in xs.chunks(BLOCK) {
            let buckets: Vec<Vec<Vec<S>>> = block
                .par_chunks(4096)
                .map(|c| {
                    let mut b = vec![Vec::new(); SHARDS];
                    for &x in c {
                        b[Self::shard_of(x)].push(x);
                    }
                    b
                })
                .collect();
            self.shards.par_iter().enumerate().for_each(|(i, s)| {
                let mut set = s.lock().unwrap_or_else(|p| p.into_inner());
                for b in &buckets {
                    set.extend(b[i].iter().map(|&x| Key(x)));
                }
            });
        }
    }

    /// The shard of `x`: bits 40..46 of its hash. The tables take their bucket from the low
    /// bits and their control byte from the top 7, which must stay spread within a shard (a
    /// shard chosen by the top bits left the control bytes two values, and every probe
    /// compared half a group of keys).
    #[inline]
    pub(crate) fn shard_of(x: S) -> usize {
        let mut h = MixHasher::default();
        h.write_u64(x.hash64());
        (h.finish() >> 40) as usize % SHARDS
    }

    /// Inserts `x`; returns whether it was new.
    #[cfg(test)]
    pub(crate) fn insert(&self, x: S) -> bool {
        // A poisoned shard only means another worker panicked; the set itself is intact.
        let mut set = self.shards[Self::shard_of(x)]
            .lock()
            .unwrap_or_else(|p| p.into_inner());
        set.insert(Key(x))
    }

    /// Inserts the states `xs`, all of shard `shard` ([`ShardedSet::shard_of`]), under one
    /// lock, appending the new ones to `new`; returns how many were new.
    pub(crate) fn insert_shard(&self, shard: usize, xs: &[S], new: &mut Vec<S>) -> u64 {
        let mut set = self.shards[shard].lock().unwrap_or_else(|p| p.into_inner());
        let before = new.len();
        for &x in xs {
            debug_assert_eq!(Self::shard_of(x), shard);
            if set.insert(Key(x)) {
                new.push(x);
            }
        }
        (new.len() - before) as u64
    }

    /// The bytes per slot of the tables: the key and one control byte.
    pub(crate) const SLOT_BYTES: u64 = 8 * S::WORDS as u64 + 1;

    /// The memory taken by the tables, in bytes (capacity times key size, plus control bytes).
    pub(crate) fn bytes(&self) -> u64 {
        self.shards
            .iter()
            .map(|s| {
                let set = s.lock().unwrap_or_else(|p| p.into_inner());
                set.capacity() as u64 * Self::SLOT_BYTES
            })
            .sum()
    }
}

/// The most a [`WordSet`] is filled, as a fraction: three quarters of its slots (linear
/// probing's expected probes for a new state are then 8.5, a cache line or two).
const WORD_LOAD: (u64, u64) = (3, 4);

/// States of a batch whose home slots are loaded together before they are probed.
const WORD_GROUP: usize = 32;

/// The fewest slots of a [`WordSet`].
const WORD_MIN_SLOTS: usize = 1 << 10;

/// An exact concurrent set of one-word states ([`Packed::WORDS`] = 1): one open-addressing
/// table of atomic words, probed linearly and filled by compare-and-swap, without locks. The
/// word itself is stored (never a fingerprint); the word 0, the empty slot, is a flag beside.
///
/// States go in by batches ([`WordSet::insert_batch`]): a batch first reserves room for all
/// of its states, and when that would take the table past [`WORD_LOAD`], the table doubles
/// under a write lock (batches hold the read lock) and is refilled by `threads` threads.
/// Against [`ShardedSet`] on the formation closed loop's 1.07 M successors, 2 threads: no
/// sorting of successors by shard, no lock per shard, and one cache miss per probe instead
/// of a control byte's and a key's.
pub(crate) struct WordSet<S> {
    table: std::sync::RwLock<Vec<AtomicU64>>,
    /// The states in the table, plus those the batches in flight reserved room for.
    reserved: AtomicU64,
    /// Whether the state whose word is 0 is in the set.
    zero: std::sync::atomic::AtomicBool,
    /// The most bytes both tables held at once during a doubling, since the last
    /// [`WordSet::take_transient`].
    transient: AtomicU64,
    threads: usize,
    state: std::marker::PhantomData<S>,
}

/// Why a batch was not inserted: the table had to double, and the memory did not allow it.
#[derive(Debug, PartialEq, Eq)]
pub(crate) struct NoRoom;

impl<S: Packed> WordSet<S> {
    /// An empty set with room for `states` states without doubling; `threads` refill it when
    /// it doubles.
    pub(crate) fn new(states: usize, threads: usize) -> Self {
        debug_assert_eq!(S::WORDS, 1);
        Self {
            table: std::sync::RwLock::new(crate::memory::zeroed(Self::slots_for(states as u64))),
            reserved: AtomicU64::new(0),
            zero: std::sync::atomic::AtomicBool::new(false),
            transient: AtomicU64::new(0),
            threads: threads.max(1),
            state: std::marker::PhantomData,
        }
    }

    /// The bytes per state of the table at its emptiest, just after doubling (three eighths
    /// full): for the memory estimate where the resident set cannot be measured.
    pub(crate) const MAX_BYTES_PER_STATE: u64 = 8 * 2 * WORD_LOAD.1 / WORD_LOAD.0 + 1;

    /// The fewest slots (a power of two) that hold `states` states within [`WORD_LOAD`].
    fn slots_for(states: u64) -> usize {
        let want = (states * WORD_LOAD.1).div_ceil(WORD_LOAD.0);
        (want.next_power_of_two() as usize).max(WORD_MIN_SLOTS)
    }

    /// The most states a table of `slots` slots holds within [`WORD_LOAD`].
    fn limit(slots: usize) -> u64 {
        slots as u64 * WORD_LOAD.0 / WORD_LOAD.1
    }

    /// The slot where the probe for word `w` starts in a table of `mask + 1` slots: the high
    /// bits of a multiplicative hash (the low bits of the closed loop's bit fields vary least).
    #[inline]
    fn home(w: u64, mask: usize) -> usize {
        let mut h = MixHasher::default();
        h.write_u64(w);
        let bits = (mask + 1).trailing_zeros();
        (h.finish().wrapping_mul(0x9E37_79B9_7F4A_7C15) >> (64 - bits)) as usize
    }

    /// Puts word `w` (not 0) into `table`; returns whether it was new.
    #[inline]
    fn put(table: &[AtomicU64], w: u64) -> bool {
        let mask = table.len() - 1;
        let mut i = Self::home(w, mask);
        loop {
            let slot = &table[i];
            let mut cur = slot.load(Ordering::Relaxed);
            if cur == 0 {
                match slot.compare_exchange(0, w, Ordering::Relaxed, Ordering::Relaxed) {
                    Ok(_) => return true,
                    Err(other) => cur = other,
                }
            }
            if cur == w {
                return false;
            }
            i = (i + 1) & mask;
        }
    }

    /// Inserts `x`; returns whether it was new. The caller reserved room for it.
    #[inline]
    fn insert_reserved(&self, table: &[AtomicU64], x: S) -> bool {
        match x.word(0) {
            0 => !self.zero.load(Ordering::Relaxed) && !self.zero.swap(true, Ordering::Relaxed),
            w => Self::put(table, w),
        }
    }

    /// Inserts the states `xs`, appending the new ones to `new`; returns how many were new.
    /// When the table must double first and `room` (asked with the bytes of the larger table)
    /// refuses, nothing is inserted: [`NoRoom`].
    pub(crate) fn insert_batch(
        &self,
        xs: &[S],
        new: &mut Vec<S>,
        room: impl Fn(u64) -> bool,
    ) -> Result<u64, NoRoom> {
        let k = xs.len() as u64;
        loop {
            {
                let table = self.table.read().unwrap_or_else(|p| p.into_inner());
                if self.reserved.fetch_add(k, Ordering::Relaxed) + k <= Self::limit(table.len()) {
                    let before = new.len();
                    let mask = table.len() - 1;
                    for group in xs.chunks(WORD_GROUP) {
                        // Plain loads of every home slot first, without a branch between
                        // them, so that their cache misses overlap; the probes then hit.
                        let mut touched = 0u64;
                        for &x in group {
                            touched |= table[Self::home(x.word(0), mask)].load(Ordering::Relaxed);
                        }
                        std::hint::black_box(touched);
                        for &x in group {
                            if self.insert_reserved(&table, x) {
                                new.push(x);
                            }
                        }
                    }
                    let fresh = (new.len() - before) as u64;
                    self.reserved.fetch_sub(k - fresh, Ordering::Relaxed);
                    return Ok(fresh);
                }
                self.reserved.fetch_sub(k, Ordering::Relaxed);
            }
            let mut table = self.table.write().unwrap_or_else(|p| p.into_inner());
            // No batch is in flight under the write lock: `reserved` counts the states.
            let len = self.reserved.load(Ordering::Relaxed);
            if len + k > Self::limit(table.len()) {
                let slots = Self::slots_for(len + k).max(2 * table.len());
                if !room(8 * slots as u64) {
                    return Err(NoRoom);
                }
                let both = Self::grow(&mut table, slots, self.threads);
                self.transient.fetch_max(both, Ordering::Relaxed);
            }
        }
    }

    /// Moves every state of `table` into a new table of `slots` slots, on `threads` threads of
    /// their own (not the pool's: the pool's workers wait on the lock held here); returns the
    /// bytes both tables held.
    fn grow(table: &mut Vec<AtomicU64>, slots: usize, threads: usize) -> u64 {
        let bigger = crate::memory::zeroed(slots);
        let step = table.len().div_ceil(threads);
        std::thread::scope(|scope| {
            for part in table.chunks(step) {
                let bigger = &bigger;
                scope.spawn(move || {
                    for slot in part {
                        let w = slot.load(Ordering::Relaxed);
                        if w != 0 {
                            Self::put(bigger, w);
                        }
                    }
                });
            }
        });
        let both = 8 * (table.len() + slots) as u64;
        *table = bigger;
        both
    }

    /// Inserts the distinct states `xs`, none of which is in the set yet, in parallel, after
    /// making room for all of them (a model's initial states: millions for the closed loop).
    pub(crate) fn insert_distinct(&mut self, xs: &[S]) {
        use rayon::prelude::*;
        let table = self.table.get_mut().unwrap_or_else(|p| p.into_inner());
        let len = *self.reserved.get_mut() + xs.len() as u64;
        if len > Self::limit(table.len()) {
            let both = Self::grow(table, Self::slots_for(len), self.threads);
            self.transient.fetch_max(both, Ordering::Relaxed);
        }
        let (zero, table) = (&self.zero, &*table);
        xs.par_iter().for_each(|&x| match x.word(0) {
            0 => zero.store(true, Ordering::Relaxed),
            w => {
                Self::put(table, w);
            }
        });
        *self.reserved.get_mut() = len;
    }

    /// The most bytes both tables held at once while the table doubled since the last call
    /// (0 when it did not double).
    pub(crate) fn take_transient(&self) -> u64 {
        self.transient.swap(0, Ordering::Relaxed)
    }

    /// The memory taken by the table, in bytes.
    pub(crate) fn bytes(&self) -> u64 {
        8 * self.table.read().unwrap_or_else(|p| p.into_inner()).len() as u64
    }
}

/// The visited set of one run.
pub(crate) enum Visited<S: Packed> {
    /// One bit per potential state; `known` is `seen` as of the last numbered level (a plain
    /// copy, updated between levels), so that a level is read back in index order as the bits
    /// of `seen` beyond `known`, without sorting and without a second atomic bitmap.
    Dense { seen: AtomicBitmap, known: Vec<u64> },
    /// Exact hash set of keys.
    Sparse(ShardedSet<S>),
    /// Exact table of one-word keys.
    Words(WordSet<S>),
}

impl<S: Packed> Visited<S> {
    /// The memory taken, in bytes.
    pub(crate) fn bytes(&self) -> u64 {
        match self {
            Visited::Dense { seen, known } => seen.bytes() + 8 * known.len() as u64,
            Visited::Sparse(set) => set.bytes(),
            Visited::Words(set) => set.bytes(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bitmap_test_and_set_reports_first_insert_only() {
        let b = AtomicBitmap::new(130);
        assert!(b.test_and_set(129));
        assert!(!b.test_and_set(129));
        assert!(b.test_and_set(128));
        assert_eq!(b.bytes(), 24);
    }

    #[test]
    fn sharded_set_is_exact() {
        let s = ShardedSet::<u64>::new();
        for x in 0..10_000u64 {
            assert!(s.insert(x * 7919));
        }
        for x in 0..10_000u64 {
            assert!(!s.insert(x * 7919));
        }
    }

    /// The initial states go in by shard and block: every one of them is in the set afterwards
    /// and nothing else is (also across blocks of 2^20).
    #[test]
    fn distinct_states_are_inserted_exactly() {
        let xs: Vec<u64> = (0..(1u64 << 20) + 5_000).map(|x| x * 7919).collect();
        let s = ShardedSet::<u64>::new();
        s.insert_distinct(&xs);
        let mut by_shard = vec![Vec::new(); SHARDS];
        for &x in &xs {
            by_shard[ShardedSet::<u64>::shard_of(x)].push(x);
        }
        let mut new = Vec::new();
        for (shard, ys) in by_shard.iter().enumerate() {
            assert_eq!(s.insert_shard(shard, ys, &mut new), 0, "shard {shard}");
        }
        assert!(s.insert(1) && s.insert(7918));
    }

    /// The one-word table stores every state exactly, the word 0 (its empty slot) included,
    /// across many doublings from its smallest size, batches racing on two threads.
    #[test]
    fn word_set_is_exact_across_doublings() {
        let set = WordSet::<u64>::new(0, 2);
        let xs: Vec<u64> = (0..200_000u64)
            .map(|x| x.wrapping_mul(0x9E37_79B9) >> 7)
            .collect();
        let news: Vec<Vec<u64>> = std::thread::scope(|scope| {
            let hs: Vec<_> = [0, 1]
                .map(|t| {
                    let (set, xs) = (&set, &xs);
                    scope.spawn(move || {
                        let mut new = Vec::new();
                        // Both threads insert every state, in batches of 1000 from either end.
                        let batches: Vec<&[u64]> = xs.chunks(1000).collect();
                        let order: Vec<_> = if t == 0 {
                            batches
                        } else {
                            batches.into_iter().rev().collect()
                        };
                        for b in order {
                            set.insert_batch(b, &mut new, |_| true).unwrap();
                        }
                        new
                    })
                })
                .into();
            hs.into_iter().map(|h| h.join().unwrap()).collect()
        });
        let mut all: Vec<u64> = news.concat();
        all.sort_unstable();
        let mut want = xs.clone();
        want.sort_unstable();
        want.dedup();
        assert_eq!(all, want, "each state reported new exactly once");
        assert!(want.contains(&0));
        assert!(set.bytes() >= 8 * want.len() as u64 * 4 / 3);
        assert!(set.take_transient() > 0, "it doubled");
        let mut new = Vec::new();
        assert_eq!(set.insert_batch(&xs, &mut new, |_| true), Ok(0));
    }

    /// A doubling the memory does not allow inserts nothing; the initial states go in at once.
    #[test]
    fn word_set_refuses_a_doubling_without_room() {
        let mut set = WordSet::<u64>::new(0, 1);
        let first: Vec<u64> = (1..=700).collect();
        set.insert_distinct(&first);
        let mut new = Vec::new();
        let more: Vec<u64> = (701..=1000).collect();
        assert_eq!(set.insert_batch(&more, &mut new, |_| false), Err(NoRoom));
        assert!(new.is_empty());
        // A batch reserves room for all of its states, new or not: 50 more fit 1024 slots.
        assert_eq!(set.insert_batch(&first[..50], &mut new, |_| false), Ok(0));
        assert_eq!(set.insert_batch(&more, &mut new, |_| true), Ok(300));
        assert_eq!(new, more);
    }
}
