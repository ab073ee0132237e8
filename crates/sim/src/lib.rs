//! # sim: the continuous leader-follower simulator
//!
//! Flies the paper's formation (Karimoddini, Karimadini, Lin, section VI) in continuous time and
//! checks every discrete step against the verified model (DESIGN.md section 7):
//!
//! - [`multiaffine`]: bilinear interpolation of polar velocities on a polar cell (MATH.md 1.2-1.3);
//! - [`controller`]: the region controllers `C0`, `Cr+-`, `Ct+-` of every region (MATH.md 1.6-1.7);
//! - [`vertex`]: the exact check of their vertex conditions in every region (obligation 7);
//! - [`flow`]: RK4 integration inside a cell and bisection of the crossing out of it;
//! - [`discrete`]: typed events and their names, automata run as a composition on the fly;
//! - [`design`]: the designs of `formation::design` (paper, corrected), flown;
//! - [`flight`]: the leader, the followers, their local supervisors and the geometry monitor,
//!   flown through the phases of a mission;
//! - [`scenario`]: the `[simulation]` table of a scenario file;
//! - [`trace`]: the replay of a flight's events on the verified closed loop;
//! - [`counterexample`]: a closed-loop counterexample flown, and classified as real, spurious
//!   or diverged.
//!
//! This crate does no IO.

#![deny(missing_docs)]

pub mod controller;
pub mod counterexample;
pub mod design;
pub mod discrete;
pub mod flight;
pub mod flow;
pub mod multiaffine;
pub mod scenario;
pub mod trace;
pub mod vertex;

pub use controller::{Controller, Gains, Law};
pub use discrete::{Event, Running};
pub use flight::{
    Design, DesignError, Flight, FlightError, FlightParams, Leader, LocalSupervisor, Phase, Replay,
    fly,
};
pub use multiaffine::{Cell, Polar, VertexField};
pub use trace::TraceVerdict;
pub use vertex::{VertexReport, VertexViolation, check_all};
