//! # des: the algebra of discrete-event automata
//!
//! The automata core of Aviary: everything the paper (Karimoddini, Karimadini, Lin,
//! "Decentralized Hybrid Formation Control of Unmanned Aerial Vehicles") does with automata, as
//! exact algorithms on explicit finite automata.
//!
//! - [`Automaton`] is the paper's Definition 1 `(Q, q0, E, delta, Qm)`, with a nondeterministic
//!   form; [`Alphabet`] carries the controllable and observable flags; [`StateId`] and
//!   [`EventId`] are dense `u32` newtypes.
//! - [`compose::sync`] is the paper's Definition 2 (parallel composition), [`compose::product`]
//!   the meet.
//! - [`reach`], [`determinize`], [`minimize`], [`project`] (both natural projections),
//!   [`language`], [`bisim`] (Definition 4), [`control`] (controllability and `supcon`,
//!   Lemma 1), [`nonblocking`] (Lemma 2), [`decompose`] (Lemma 5, DC1-DC4).
//! - [`lockstep`]: the breadth-first search over product nodes with shortest traces that every
//!   lockstep comparison of the workspace shares.
//! - [`Module`]: named components with their kinds (plant, spec, supervisor, property), as
//!   Supremica and CIF files hold them.
//! - [`mod@format`]: libFAUDES `.gen`, JSON, DOT, DESUMA `.fsm`, Waters `.wmod`, CIF.
//!
//! This crate does no IO: formats go to and from strings.
//!
//! ## Example
//! ```
//! use des::{automaton::from_lists, compose::sync};
//! let m1 = from_lists("M1", &[("I", "s1", "W"), ("W", "f1", "I")], &["I"], &["I"], &["s1"]);
//! let m2 = from_lists("M2", &[("I", "s2", "W"), ("W", "f2", "I")], &["I"], &["I"], &["s2"]);
//! let both = sync(&[&m1, &m2]);
//! assert_eq!(both.num_states(), 4);
//! assert_eq!(both.num_transitions(), 8);
//! ```

pub mod alphabet;
#[cfg(feature = "arbitrary")]
pub mod arbitrary;
pub mod automaton;
pub mod bisim;
pub mod compose;
pub mod control;
pub mod decompose;
pub mod determinize;
pub mod error;
pub mod families;
pub mod format;
pub mod id;
pub mod language;
pub mod lockstep;
pub mod minimize;
pub mod module;
pub mod nonblocking;
pub mod project;
pub mod reach;
pub mod verdict;

pub use alphabet::{Alphabet, Event};
pub use automaton::{Automaton, AutomatonBuilder, Edge};
pub use error::{DesError, Result};
pub use id::{EventId, StateId};
pub use module::{Component, Kind, Module};
pub use verdict::Verdict;
