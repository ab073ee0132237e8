//! # formation: the paper's formation models
//!
//! The models of Karimoddini, Karimadini and Lin, "Decentralized Hybrid Formation Control of
//! Unmanned Aerial Vehicles" (sections III-V), as DESIGN.md section 4 reconstructs them:
//!
//! - [`partition`]: the polar partition `(R_m, n_r, n_theta)` of section III (MATH.md 1.1),
//!   regions `R_ij` as [`partition::Region`], neighbours, centroids, point lookup;
//! - [`geometry`]: the exact minimum distance between regions of two followers, collision and
//!   alarm pairs, the front / not-in-front classification of alarms.
//!
//! This crate does no IO: scenarios are parsed from strings.

#![deny(missing_docs)]

pub mod error;
pub mod geometry;
pub mod partition;

pub use error::FormationError;
pub use geometry::Geometry;
pub use partition::{CellBounds, Direction, Partition, Point, Region};
