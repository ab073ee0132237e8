//! Visited sets of the breadth-first search (DESIGN.md section 6): a bitmap over the mixed-radix
//! index with atomic test-and-set when the index space fits the memory budget, else an exact
//! sharded hash set. Both are exact: a proof needs every state, never a lossy fingerprint.

use std::collections::HashSet;
use std::hash::{BuildHasherDefault, Hasher};
use std::sync::Mutex;
use std::sync::atomic::{AtomicU32, AtomicU64, Ordering};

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

/// The most a [`PositionTable`] is filled, as a fraction: three quarters of its slots.
const POSITION_LOAD: (u64, u64) = (3, 4);

/// States whose home slots are loaded together before they are probed.
const POSITION_GROUP: usize = 32;

/// The fewest slots of a [`PositionTable`].
const POSITION_MIN_SLOTS: usize = 1 << 10;

/// An exact table of the states found so far, by their positions in the exploration's state
/// table (`states`): open addressing over 32-bit slots, probed linearly, each slot holding a
/// position plus one (0 is the empty slot); a slot is compared by loading the state at its
/// position, so the whole state is compared (never a fingerprint).
///
/// A lookup ([`PositionTable::find_all`]) gives the state's position: the exploration records
/// its transitions by position (the forward adjacency of `crate::implicit`) without a second
/// pass over the successors. Lookups run while a level is expanded and only read the table;
/// the level's new states go in between levels, once sorted and numbered
/// ([`PositionTable::insert_from`]). Half the bytes of a table of one-word keys: 4 bytes per
/// slot, at most three quarters of the slots filled.
pub(crate) struct PositionTable {
    slots: Vec<AtomicU32>,
}

impl PositionTable {
    /// An empty table with room for `states` states.
    pub(crate) fn new(states: usize) -> Self {
        Self {
            slots: crate::memory::zeroed(Self::slots_for(states as u64)),
        }
    }

    /// The bytes per state of the table at its emptiest, just after growing (three eighths
    /// full): for the memory estimate where the resident set cannot be measured.
    pub(crate) const MAX_BYTES_PER_STATE: u64 = 4 * 2 * POSITION_LOAD.1 / POSITION_LOAD.0 + 1;

    /// The fewest slots (a power of two) that hold `states` states within [`POSITION_LOAD`].
    fn slots_for(states: u64) -> usize {
        let want = (states * POSITION_LOAD.1).div_ceil(POSITION_LOAD.0);
        (want.next_power_of_two() as usize).max(POSITION_MIN_SLOTS)
    }

    /// The most states a table of `slots` slots holds within [`POSITION_LOAD`].
    fn limit(slots: usize) -> u64 {
        slots as u64 * POSITION_LOAD.0 / POSITION_LOAD.1
    }

    /// The slot where the probe for `x` starts in a table of `mask + 1` slots: the high bits
    /// of a multiplicative hash (the low bits of the closed loop's bit fields vary least).
    #[inline]
    fn home<S: Packed>(x: S, mask: usize) -> usize {
        let mut h = MixHasher::default();
        h.write_u64(x.hash64());
        let bits = (mask + 1).trailing_zeros();
        (h.finish().wrapping_mul(0x9E37_79B9_7F4A_7C15) >> (64 - bits)) as usize
    }

    /// The position of `x` in `states`, probing from slot `i`.
    #[inline]
    fn probe<S: Packed>(&self, states: &[S], x: S, mut i: usize) -> Option<u32> {
        let mask = self.slots.len() - 1;
        loop {
            match self.slots[i].load(Ordering::Relaxed) {
                0 => return None,
                p if states[p as usize - 1] == x => return Some(p - 1),
                _ => i = (i + 1) & mask,
            }
        }
    }

    /// The position of `x` in `states`, `None` when `x` is not in the table.
    #[cfg(test)]
    pub(crate) fn find<S: Packed>(&self, states: &[S], x: S) -> Option<u32> {
        self.probe(states, x, Self::home(x, self.slots.len() - 1))
    }

    /// The position of every state of `xs` in `states` ([`u32::MAX`] for one not in the
    /// table), appended to `out`: a group at a time, first the home slots loaded, then the
    /// states they point to, then the probes, each stage's loads independent of each other so
    /// that their cache misses overlap (the table and the states are beyond the second-level
    /// cache on the closed loop).
    pub(crate) fn find_all<S: Packed>(&self, states: &[S], xs: &[S], out: &mut Vec<u32>) {
        let mask = self.slots.len() - 1;
        let mut homes = [0usize; POSITION_GROUP];
        let mut first = [0u32; POSITION_GROUP];
        for group in xs.chunks(POSITION_GROUP) {
            for ((h, f), &x) in homes.iter_mut().zip(&mut first).zip(group) {
                *h = Self::home(x, mask);
                *f = self.slots[*h].load(Ordering::Relaxed);
            }
            let mut touched = 0u64;
            for &f in &first[..group.len()] {
                // The state at the slot's position, when the slot is not empty.
                if let Some(s) = states.get((f as usize).wrapping_sub(1)) {
                    touched ^= s.hash64();
                }
            }
            std::hint::black_box(touched);
            for (&h, &x) in homes.iter().zip(group) {
                out.push(self.probe(states, x, h).unwrap_or(u32::MAX));
            }
        }
    }

    /// Puts position `p` (of a state not in the table) into its first empty slot.
    #[inline]
    fn put<S: Packed>(slots: &[AtomicU32], states: &[S], p: u32) {
        let mask = slots.len() - 1;
        let mut i = Self::home(states[p as usize], mask);
        loop {
            if slots[i]
                .compare_exchange(0, p + 1, Ordering::Relaxed, Ordering::Relaxed)
                .is_ok()
            {
                return;
            }
            i = (i + 1) & mask;
        }
    }

    /// Puts the positions `first..states.len()` into the table (their states distinct and not
    /// in it yet), in parallel; when they take it past [`POSITION_LOAD`], first rebuilds it
    /// larger from all of `states`, if `room` allows the larger table's bytes (else
    /// [`NoRoom`], and nothing changes).
    pub(crate) fn insert_from<S: Packed>(
        &mut self,
        states: &[S],
        first: usize,
        room: impl Fn(u64) -> bool,
    ) -> Result<(), NoRoom> {
        use rayon::prelude::*;
        assert!(states.len() < u32::MAX as usize, "positions are 32-bit");
        let mut from = first;
        if states.len() as u64 > Self::limit(self.slots.len()) {
            let slots = Self::slots_for(states.len() as u64).max(2 * self.slots.len());
            if !room(4 * slots as u64) {
                return Err(NoRoom);
            }
            // The old table goes first: the new one is filled from the states alone.
            self.slots = Vec::new();
            self.slots = crate::memory::zeroed(slots);
            from = 0;
        }
        let slots = &self.slots;
        (from..states.len())
            .into_par_iter()
            .with_min_len(4096)
            .for_each(|p| Self::put(slots, states, p as u32));
        Ok(())
    }

    /// The memory taken by the table, in bytes.
    pub(crate) fn bytes(&self) -> u64 {
        4 * self.slots.len() as u64
    }
}

/// Why the table did not grow: the memory did not allow the larger table.
#[derive(Debug, PartialEq, Eq)]
pub(crate) struct NoRoom;

/// The visited set of one run.
pub(crate) enum Visited<S: Packed> {
    /// One bit per potential state; `known` is `seen` as of the last numbered level (a plain
    /// copy, updated between levels), so that a level is read back in index order as the bits
    /// of `seen` beyond `known`, without sorting and without a second atomic bitmap.
    Dense { seen: AtomicBitmap, known: Vec<u64> },
    /// Exact hash set of keys.
    Sparse(ShardedSet<S>),
    /// Exact table of the positions of one-word states.
    Positions(PositionTable),
}

impl<S: Packed> Visited<S> {
    /// The memory taken, in bytes.
    pub(crate) fn bytes(&self) -> u64 {
        match self {
            Visited::Dense { seen, known } => seen.bytes() + 8 * known.len() as u64,
            Visited::Sparse(set) => set.bytes(),
            Visited::Positions(table) => table.bytes(),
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

    /// The position table finds every state inserted, at its position, and nothing else,
    /// across many rebuilds from its smallest size, and refuses a rebuild without room.
    #[test]
    fn position_table_is_exact_across_growth() {
        let mut states: Vec<u64> = Vec::new();
        let mut table = PositionTable::new(0);
        let mut all: Vec<u64> = (0..200_000u64)
            .map(|x| x.wrapping_mul(0x9E37_79B9) >> 7)
            .collect();
        all.sort_unstable();
        all.dedup();
        for batch in all.chunks(7_000) {
            let first = states.len();
            states.extend_from_slice(batch);
            table.insert_from(&states, first, |_| true).unwrap();
        }
        assert!(table.bytes() >= 4 * states.len() as u64 * 4 / 3);
        let mut got = Vec::new();
        table.find_all(&states, &states, &mut got);
        assert_eq!(got, (0..states.len() as u32).collect::<Vec<_>>());
        let absent: Vec<u64> = all
            .iter()
            .map(|&x| x + 1)
            .filter(|x| all.binary_search(x).is_err())
            .take(5_000)
            .collect();
        got.clear();
        table.find_all(&states, &absent, &mut got);
        assert!(got.iter().all(|&p| p == u32::MAX));
        assert_eq!(table.find(&states, states[12_345]), Some(12_345));

        let mut small = PositionTable::new(0);
        let xs: Vec<u64> = (1..=700).collect();
        small.insert_from(&xs, 0, |_| false).unwrap();
        let more: Vec<u64> = (1..=1000).collect();
        assert_eq!(small.insert_from(&more, 700, |_| false), Err(NoRoom));
        assert_eq!(small.find(&more, 800), None, "nothing went in");
        small.insert_from(&more, 700, |_| true).unwrap();
        assert_eq!(small.find(&more, 800), Some(799));
    }
}
