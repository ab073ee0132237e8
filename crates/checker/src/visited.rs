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
        let n = len.div_ceil(64) as usize;
        Self {
            words: (0..n).map(|_| AtomicU64::new(0)).collect(),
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

/// The visited set of one run.
pub(crate) enum Visited<S: Packed> {
    /// One bit per potential state; `known` is `seen` as of the last numbered level (a plain
    /// copy, updated between levels), so that a level is read back in index order as the bits
    /// of `seen` beyond `known`, without sorting and without a second atomic bitmap.
    Dense { seen: AtomicBitmap, known: Vec<u64> },
    /// Exact hash set of keys.
    Sparse(ShardedSet<S>),
}

impl<S: Packed> Visited<S> {
    /// The memory taken, in bytes.
    pub(crate) fn bytes(&self) -> u64 {
        match self {
            Visited::Dense { seen, known } => seen.bytes() + 8 * known.len() as u64,
            Visited::Sparse(set) => set.bytes(),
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
}
