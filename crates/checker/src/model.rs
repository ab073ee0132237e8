//! The generic model interface of the engine (DESIGN.md section 6), in the spirit of
//! stateright's `Model`: a model is a set of initial states and a successor function over
//! packed states ([`Packed`]: one `u64`, or a fixed number of words for models whose packed
//! tuple does not fit 64 bits).
//!
//! A [`crate::Composition`] of automata and Rust components is one implementation; a model that
//! is not a composition at all (the grid of agents in [`crate::families`]) is another.

use std::fmt::Debug;
use std::hash::Hash;

/// A packed state: `u64`, or [`Wide`] with a fixed number of 64-bit words. The engine is
/// generic over it and monomorphized per type, so the `u64` path is the code it always was.
///
/// A state is a sequence of [`Packed::WORDS`] words; a composition packs each component's
/// digit into one word (mixed radix within the word, no digit straddles two words). The dense
/// visited bitmap is indexed by [`Packed::index`] (word 0) and is used only when the model
/// has an index space ([`Model::index_space`]), which implies every other word is zero.
pub trait Packed: Copy + Eq + Ord + Hash + Send + Sync + Debug + Default + 'static {
    /// The number of 64-bit words.
    const WORDS: usize;
    /// Word `i` (`i < WORDS`).
    fn word(self, i: usize) -> u64;
    /// Adds `delta` to word `i`, modulo 2^64 (a digit's change: target minus source times the
    /// digit's weight).
    fn add(&mut self, i: usize, delta: u64);
    /// The state whose word 0 is `i` and whose other words are zero.
    fn from_index(i: u64) -> Self;
    /// Word 0: the position in a dense bitmap when the model has an index space.
    fn index(self) -> u64;
    /// A well-spread 64-bit hash of all words (for the hash sets; the sets store the state
    /// itself, never only this).
    fn hash64(self) -> u64;
    /// The state's most significant bits in its order: `a <= b` implies
    /// `a.order_key() <= b.order_key()` (the rank index's directory buckets states by it).
    fn order_key(self) -> u128;
}

impl Packed for u64 {
    const WORDS: usize = 1;
    #[inline(always)]
    fn word(self, _i: usize) -> u64 {
        self
    }
    #[inline(always)]
    fn add(&mut self, _i: usize, delta: u64) {
        *self = self.wrapping_add(delta);
    }
    #[inline(always)]
    fn from_index(i: u64) -> Self {
        i
    }
    #[inline(always)]
    fn index(self) -> u64 {
        self
    }
    #[inline(always)]
    fn hash64(self) -> u64 {
        self
    }
    #[inline(always)]
    fn order_key(self) -> u128 {
        self as u128
    }
}

/// A finite transition system over packed states with `u32` transition labels.
///
/// # Determinism contract
/// [`Model::init_states`] and [`Model::successors`] must be pure functions of their arguments:
/// the same state always yields the same successors in the same order. The engine relies on this
/// for results that do not depend on the thread count, and to rebuild counterexamples by
/// re-running successors instead of storing a parent link per state.
pub trait Model: Sync {
    /// The packed state type.
    type State: Packed;

    /// Appends the initial states to `out` (duplicates are allowed and removed).
    fn init_states(&self, out: &mut Vec<Self::State>);

    /// Appends the transitions `(label, successor)` leaving `state` to `out`.
    fn successors(&self, state: Self::State, out: &mut Vec<(u32, Self::State)>);

    /// `Some(n)` when every state is below `n` (as [`Packed::index`], every other word zero):
    /// the engine may then use a bitmap of `n` bits as its visited set. `None` when states are
    /// sparse keys.
    fn index_space(&self) -> Option<u64> {
        None
    }

    /// Appends to `out` every state that has a transition to `state` (duplicates and states
    /// that are not reachable are allowed: the engine keeps only the reachable ones), and
    /// returns `true`; or returns `false`, leaving `out` alone, when the model cannot invert
    /// its transitions (the default). The answer must not depend on `state`. When supported,
    /// nonblocking is decided by a backward search over these predecessors instead of over a
    /// stored transition graph (DESIGN.md section 6).
    fn predecessors(&self, _state: Self::State, _out: &mut Vec<Self::State>) -> bool {
        false
    }

    /// Whether `state` is marked (for nonblocking and convergence); every state by default.
    fn is_marked(&self, _state: Self::State) -> bool {
        true
    }

    /// A printable name of a transition label.
    fn label_name(&self, label: u32) -> String {
        format!("#{label}")
    }

    /// A printable name of a state.
    fn state_name(&self, state: Self::State) -> String {
        format!("{state:?}")
    }
}

/// The most 64-bit words a packed state may have ([`Wide<4>`]: 256 bits).
pub const MAX_WORDS: usize = 4;

/// A packed state of `N` 64-bit words, for models whose packed tuple does not fit one word
/// (the formation closed loop for four followers and more). Ordered as the number whose
/// most significant word is the last one, so that a state whose upper words are zero compares
/// like its word 0 as a `u64`. Hash sets store all `N` words (`8 N` bytes per key).
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub struct Wide<const N: usize>(pub [u64; N]);

impl<const N: usize> Default for Wide<N> {
    fn default() -> Self {
        Self([0; N])
    }
}

impl<const N: usize> PartialOrd for Wide<N> {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}

impl<const N: usize> Ord for Wide<N> {
    #[inline]
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        self.0.iter().rev().cmp(other.0.iter().rev())
    }
}

impl<const N: usize> Hash for Wide<N> {
    #[inline]
    fn hash<H: std::hash::Hasher>(&self, state: &mut H) {
        state.write_u64(self.hash64());
    }
}

impl<const N: usize> Packed for Wide<N> {
    const WORDS: usize = N;
    #[inline(always)]
    fn word(self, i: usize) -> u64 {
        self.0[i]
    }
    #[inline(always)]
    fn add(&mut self, i: usize, delta: u64) {
        self.0[i] = self.0[i].wrapping_add(delta);
    }
    #[inline(always)]
    fn from_index(i: u64) -> Self {
        let mut w = [0; N];
        w[0] = i;
        Self(w)
    }
    #[inline(always)]
    fn index(self) -> u64 {
        self.0[0]
    }
    #[inline]
    fn hash64(self) -> u64 {
        self.0[1..].iter().fold(self.0[0], |h, &w| {
            (h.rotate_left(23) ^ w).wrapping_mul(0x9E37_79B9_7F4A_7C15)
        })
    }
    /// The two most significant words (the last two).
    #[inline(always)]
    fn order_key(self) -> u128 {
        match N {
            0 => 0,
            1 => self.0[0] as u128,
            _ => (self.0[N - 1] as u128) << 64 | self.0[N - 2] as u128,
        }
    }
}

/// A pair of packed states is a packed state: the words of the first, then those of the
/// second. It is the state of a search over pairs of states of two models (the lockstep of
/// [`crate::lockstep`]), which the engine explores like any other model. Pairs have no index
/// space: their visited set is the hash set, which stores both states whole.
impl<A: Packed, B: Packed> Packed for (A, B) {
    const WORDS: usize = A::WORDS + B::WORDS;
    #[inline(always)]
    fn word(self, i: usize) -> u64 {
        if i < A::WORDS {
            self.0.word(i)
        } else {
            self.1.word(i - A::WORDS)
        }
    }
    #[inline(always)]
    fn add(&mut self, i: usize, delta: u64) {
        if i < A::WORDS {
            self.0.add(i, delta);
        } else {
            self.1.add(i - A::WORDS, delta);
        }
    }
    #[inline(always)]
    fn from_index(i: u64) -> Self {
        (A::from_index(i), B::default())
    }
    #[inline(always)]
    fn index(self) -> u64 {
        self.0.index()
    }
    #[inline]
    fn hash64(self) -> u64 {
        (self.0.hash64().rotate_left(23) ^ self.1.hash64()).wrapping_mul(0x9E37_79B9_7F4A_7C15)
    }
    /// The first state's (pairs are ordered by it first).
    #[inline(always)]
    fn order_key(self) -> u128 {
        self.0.order_key()
    }
}
