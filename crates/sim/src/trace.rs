//! The trace check (DESIGN.md section 7): the discrete events of every phase of a flight are
//! replayed on the verified closed loop of that phase, from its initial state. The flight is
//! consistent when every event is allowed where it happened; otherwise the first event the model
//! does not allow is reported, with what the model allowed instead.

use std::fmt;

use serde::Serialize;

use crate::flight::{Design, Flight};

/// The first event of a flight that the verified model does not allow.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Divergence {
    /// The phase (0-based).
    pub phase: usize,
    /// The position of the event in the phase's trace (0-based).
    pub index: usize,
    /// When it happened (s).
    pub time: f64,
    /// The event's name.
    pub event: String,
    /// The events the model allowed at that point.
    pub allowed: Vec<String>,
}

impl fmt::Display for Divergence {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "phase {}, event {} at t = {:.2} s: {} is not allowed (the model allows: {})",
            self.phase + 1,
            self.index + 1,
            self.time,
            self.event,
            self.allowed.join(" ")
        )
    }
}

/// The verdict of the trace check.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(tag = "verdict", rename_all = "lowercase")]
pub enum TraceVerdict {
    /// Every event was allowed; `events` were replayed.
    Consistent {
        /// The number of events replayed.
        events: usize,
    },
    /// The first event the model does not allow.
    Inconsistent(Divergence),
    /// The model of some phase could not be built.
    Unknown {
        /// Why.
        reason: String,
    },
}

impl TraceVerdict {
    /// Whether the trace is consistent.
    pub fn is_consistent(&self) -> bool {
        matches!(self, TraceVerdict::Consistent { .. })
    }
}

impl fmt::Display for TraceVerdict {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            TraceVerdict::Consistent { .. } => f.write_str("consistent"),
            TraceVerdict::Inconsistent(d) => write!(f, "inconsistent: {d}"),
            TraceVerdict::Unknown { reason } => write!(f, "unknown: {reason}"),
        }
    }
}

/// Replays every phase of `flight` on `design`'s verified closed loop.
pub fn check(flight: &Flight, design: &dyn Design) -> TraceVerdict {
    let mut replayed = 0;
    for (p, (summary, geometry)) in flight.phases.iter().zip(&flight.geometries).enumerate() {
        let mut model = match design.closed_loop(geometry, &summary.initial_regions) {
            Ok(m) => m,
            Err(reason) => {
                return TraceVerdict::Unknown {
                    reason: format!("phase {}: {reason}", p + 1),
                };
            }
        };
        for (index, logged) in flight.phase_events(p).into_iter().enumerate() {
            let name = logged.event.name();
            if !model.step(&name) {
                return TraceVerdict::Inconsistent(Divergence {
                    phase: p,
                    index,
                    time: logged.time,
                    event: name,
                    allowed: model.enabled(),
                });
            }
            replayed += 1;
        }
    }
    TraceVerdict::Consistent { events: replayed }
}
