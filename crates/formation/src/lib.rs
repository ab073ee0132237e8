//! # formation: the paper's formation models
//!
//! The models of Karimoddini, Karimadini and Lin, "Decentralized Hybrid Formation Control of
//! Unmanned Aerial Vehicles" (sections III-V), as DESIGN.md section 4 reconstructs them:
//!
//! - [`partition`]: the polar partition `(R_m, n_r, n_theta)` of section III (MATH.md 1.1),
//!   regions `R_ij` as [`partition::Region`], neighbours, centroids, point lookup;
//! - [`geometry`]: the exact minimum distance between regions of two followers, collision and
//!   alarm pairs, the front / not-in-front classification of alarms;
//! - [`scenario`]: TOML scenarios with validation, the built-in paper scenario;
//! - [`obligation`]: the proof obligations of DESIGN.md section 5 as a typed enum, with their table;
//! - [`models`]: event names and the automata `A_k`, `G_k`, `K_Fk`, `K_C`;
//! - [`corrected`]: the corrected collision avoidance `K_C'` and its plans;
//! - [`split`]: `K_C'` as an automaton, its decomposition into local supervisors (obligation 3);
//! - [`closedloop`]: the refined closed loop with the geometry monitor, a `checker::Model`;
//! - [`synthesis`]: the synthesized design, a team supervisor synthesized on the closed loop's
//!   plant by the engine;
//! - [`decentralize`]: the synthesized supervisor split into local supervisors, with the
//!   observations each needs (obligations 3 and 5);
//! - [`design`]: the designs as a trait, one file per design (`paper`, `corrected`);
//! - [`witness`]: the witnesses of the obligations' verdicts (counterexamples, conditions);
//! - [`obligations`]: the proof obligations of DESIGN.md section 5 run for every design, as a
//!   report;
//! - [`promela`]: the refined closed loop in Promela, for SPIN's independent state count.
//!
//! This crate does no IO: scenarios are parsed from strings.

#![deny(missing_docs)]

pub mod certificate;
pub mod closedloop;
pub mod corrected;
pub mod decentralize;
pub mod design;
pub mod error;
pub mod geometry;
pub mod models;
pub mod obligation;
pub mod obligations;
pub mod partition;
pub mod promela;
pub mod scenario;
pub mod split;
pub mod synthesis;
pub mod witness;

pub use error::FormationError;
pub use geometry::Geometry;
pub use partition::{CellBounds, Direction, Partition, Point, Region};
