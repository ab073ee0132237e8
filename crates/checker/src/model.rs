//! The generic model interface of the engine (DESIGN.md section 6), in the spirit of
//! stateright's `Model`: a model is a set of initial states and a successor function over states
//! packed into one `u64`.
//!
//! A [`crate::Composition`] of automata and Rust components is one implementation; a model that
//! is not a composition at all (the grid of agents in [`crate::families`]) is another.

/// A finite transition system over packed `u64` states with `u32` transition labels.
///
/// # Determinism contract
/// [`Model::init_states`] and [`Model::successors`] must be pure functions of their arguments:
/// the same state always yields the same successors in the same order. The engine relies on this
/// for results that do not depend on the thread count, and to rebuild counterexamples by
/// re-running successors instead of storing a parent link per state.
pub trait Model: Sync {
    /// Appends the initial states to `out` (duplicates are allowed and removed).
    fn init_states(&self, out: &mut Vec<u64>);

    /// Appends the transitions `(label, successor)` leaving `state` to `out`.
    fn successors(&self, state: u64, out: &mut Vec<(u32, u64)>);

    /// `Some(n)` when every state is below `n`: the engine may then use a bitmap of `n` bits as
    /// its visited set. `None` when states are sparse 64-bit keys.
    fn index_space(&self) -> Option<u64> {
        None
    }

    /// Appends to `out` every state that has a transition to `state` (duplicates and states
    /// that are not reachable are allowed: the engine keeps only the reachable ones), and
    /// returns `true`; or returns `false`, leaving `out` alone, when the model cannot invert
    /// its transitions (the default). The answer must not depend on `state`. When supported,
    /// nonblocking is decided by a backward search over these predecessors instead of over a
    /// stored transition graph (DESIGN.md section 6).
    fn predecessors(&self, _state: u64, _out: &mut Vec<u64>) -> bool {
        false
    }

    /// Whether `state` is marked (for nonblocking and convergence); every state by default.
    fn is_marked(&self, _state: u64) -> bool {
        true
    }

    /// A printable name of a transition label.
    fn label_name(&self, label: u32) -> String {
        format!("#{label}")
    }

    /// A printable name of a state.
    fn state_name(&self, state: u64) -> String {
        state.to_string()
    }
}
