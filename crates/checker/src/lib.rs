//! # checker: on-the-fly parallel explicit-state exploration
//!
//! Explores the synchronous product of components (automata from `des` and components written
//! in Rust) without building it, and decides invariants, deadlock freedom, nonblocking,
//! convergence and closed-loop controllability, each as a three-valued verdict with a shortest
//! replayable counterexample (DESIGN.md section 6).
//!
//! - [`Model`]: the generic interface (initial states, successors over packed `u64` states), in
//!   the spirit of stateright; [`Composition`] is the implementation for compositions
//!   (the paper's Definition 2 on the fly), [`families::Grid`] one that is not a composition.
//! - [`Checker`]: the builder of a run; [`Report`] its verdicts and [`Stats`].
//! - The engine: level-synchronous BFS with `rayon`, a visited bitmap with atomic test-and-set
//!   over the mixed-radix index (or an exact sharded hash set), each level numbered in state
//!   order so that results are identical for every thread count.
//! - [`lockstep`]: two deterministic models explored in lockstep (bisimulation with marking).
//! - [`promela`]: export of a composition for SPIN.
//!
//! ## Example
//! ```
//! use checker::{Composition, families::transfer_line};
//! let line = transfer_line(3);
//! let model = Composition::of(&line.iter().collect::<Vec<_>>()).unwrap();
//! let report = model.checker().threads(1).nonblocking().run().unwrap();
//! assert_eq!(report.stats.states, 32);
//! assert!(report.deadlock.holds());
//! assert!(report.nonblocking.unwrap().holds());
//! ```

mod backward;
mod check;
mod compose;
#[cfg(feature = "distributed")]
pub mod distributed;
mod error;
pub mod evidence;
mod explore;
pub mod families;
mod graph;
mod implicit;
pub mod lockstep;
pub mod memory;
mod model;
pub mod promela;
pub mod synthesis;
mod visited;

pub use check::{Checker, Counterexample, PropertyVerdict, Report};
pub use compose::{Component, Composition, CompositionBuilder, MAX_COMPONENTS, Role};
pub use error::CheckError;
pub use explore::{
    BITMAP_BYTES_PER_INITIAL_STATE, Config, DEFAULT_DENSE_LIMIT, Invariant, Progress, SMALL_BITMAP,
    Stats, VisitedMode, largest_auto_bitmap_space,
};
pub use model::{MAX_WORDS, Model, Packed, Wide};
