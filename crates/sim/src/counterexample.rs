//! Counterexample flights: a counterexample `verify` finds in the refined closed loop
//! (obligation 6), flown in continuous time to see whether it happens in the air or only
//! between regions (DESIGN.md section 7; the abstraction of section III is conservative: two
//! regions `0.00 m` apart can hold UAVs metres apart).
//!
//! The followers start at the points of closest approach of the counterexample's initial
//! regions ([`closest_points`]). The flight is the ordinary simulator ([`crate::flight::fly`])
//! with each follower's local supervisor put under the counterexample's script: during the
//! trace it allows exactly the trace's next command, stop or release; after it, the design's
//! own local supervisor decides. Detections, alarms and clears are what the flight produces. Then the flight's events are compared with
//! the trace event by event:
//!
//! - [`Classification::Diverged`]: an event differs from the trace (or the next one never
//!   happens within the bounded flight); the index says where;
//! - for a collision: [`Classification::Real`] when the trace is reproduced and the real
//!   separation drops below `d_safe`, [`Classification::Spurious`] when it stays at least
//!   `d_safe`, measured over the trace and, after it, while the team flying on under the
//!   design's own local supervisors stays in the trace's last regions (the collision pair; at
//!   most [`HOVER_AFTER`] s);
//! - for a blocking state (`nonblocking`): [`Classification::Real`] when the trace is
//!   reproduced and the team, flying on under the design's own local supervisors, does not
//!   reach the formation (every follower in ring 1) within [`BLOCKING_FLIGHT`] s; reaching it
//!   is a departure from what the model says;
//! - for the others (a lasso of `convergence`, a bad state of the other invariants):
//!   [`Classification::Real`] when the trace is reproduced, a lasso's cycle [`LAPS`] times.
//!
//! Only a collision can be spurious: for the others what fails is the discrete behaviour
//! itself, which the flight either reproduces or leaves.

use formation::obligation::Obligation;
use formation::witness::Witness;
use formation::{Geometry, Point, Region};
use serde::Serialize;

use crate::discrete::Event;
use crate::flight::{
    Design, DesignError, Flight, FlightError, FlightParams, LocalSupervisor, Logged, Phase, Replay,
    fly,
};
use crate::multiaffine::Cell;

/// How many times a lasso's cycle is flown.
pub const LAPS: usize = 2;

/// The longest time (s) a collision counterexample's flight is followed after its trace while the
/// team stays in the trace's last regions.
pub const HOVER_AFTER: f64 = 20.0;

/// How long (s) a blocking counterexample's team flies on after its trace, under the design's
/// own local supervisors, without reaching the formation for the flight to be `real`.
pub const BLOCKING_FLIGHT: f64 = 100.0;

/// The longest time (s) the flight waits for each event of the trace before it counts as not
/// happening (every exit controller of the paper's scenario leaves within 7.7 s).
pub const WAIT_PER_EVENT: f64 = 60.0;

/// One event of a counterexample and every follower's region after it.
#[derive(Clone, Debug, PartialEq)]
pub struct ScriptStep {
    /// The event.
    pub event: Event,
    /// Each follower's region after it.
    pub regions: Vec<Region>,
}

impl Ending {
    /// The ending of a counterexample of closed-loop obligation `obligation`.
    pub fn of_obligation(obligation: Obligation) -> Ending {
        match obligation {
            Obligation::CollisionFree => Ending::Collision,
            Obligation::Nonblocking => Ending::Blocking,
            _ => Ending::Trace,
        }
    }
}

/// A counterexample of the refined closed loop, as the flight follows it.
#[derive(Clone, Debug, PartialEq)]
pub struct Script {
    /// Each follower's initial region.
    pub initial: Vec<Region>,
    /// The events in order.
    pub steps: Vec<ScriptStep>,
    /// For a lasso, the index of the cycle's first event.
    pub loop_start: Option<usize>,
    /// What the trace's end means.
    pub ending: Ending,
}

/// What is wrong at the end of a counterexample, which decides how its flight is judged.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Ending {
    /// The followers are in a collision pair (`collision-free`): judged by the real separation.
    Collision,
    /// The formation can no longer be reached (`nonblocking`): the team flies on under the
    /// design's own local supervisors for [`BLOCKING_FLIGHT`] s and must not reach it.
    Blocking,
    /// Anything else (a lasso of `convergence`, a bad state of the other invariants): judged by
    /// the trace alone.
    Trace,
}

impl Script {
    /// The script of a closed-loop witness of `verify` (its events and its typed
    /// [`Witness::path`]).
    pub fn of_witness(w: &Witness, ending: Ending) -> Result<Script, FlightError> {
        let bad = |m: String| FlightError::Parameter(format!("the counterexample {m}"));
        if w.path.len() != w.steps.len() + 1 {
            return Err(bad(format!(
                "has {} steps but {} region tuples: it is not a closed-loop witness",
                w.steps.len(),
                w.path.len()
            )));
        }
        let steps = w
            .steps
            .iter()
            .zip(&w.path[1..])
            .map(|(step, regions)| {
                let event = Event::parse(&step.event)
                    .ok_or_else(|| bad(format!("event '{}' cannot be flown", step.event)))?;
                Ok(ScriptStep {
                    event,
                    regions: regions.clone(),
                })
            })
            .collect::<Result<_, FlightError>>()?;
        Ok(Script {
            initial: w.path[0].clone(),
            steps,
            loop_start: w.loop_start,
            ending,
        })
    }

    /// The steps the flight must reproduce: the trace, and for a lasso its cycle again until it
    /// has been flown [`LAPS`] times.
    pub fn unrolled(&self) -> Vec<&ScriptStep> {
        let mut out: Vec<&ScriptStep> = self.steps.iter().collect();
        if let Some(start) = self.loop_start.filter(|&s| s < self.steps.len()) {
            for _ in 1..LAPS {
                out.extend(&self.steps[start..]);
            }
        }
        out
    }
}

/// What the flight says about a counterexample.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Classification {
    /// The trace is reproduced, and for a collision the UAVs come closer than `d_safe`.
    Real,
    /// The trace is reproduced, but the UAVs stay at least `d_safe` apart.
    Spurious,
    /// The flight leaves the trace.
    Diverged,
}

impl Classification {
    /// The word: `real`, `spurious` or `diverged`.
    pub fn word(self) -> &'static str {
        match self {
            Classification::Real => "real",
            Classification::Spurious => "spurious",
            Classification::Diverged => "diverged",
        }
    }
}

/// Where a flight left its trace.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Departure {
    /// The index (0-based) of the first trace event not reproduced.
    pub index: usize,
    /// That event.
    pub expected: String,
    /// What the flight did instead, `None` when nothing happened until the flight's end.
    pub happened: Option<String>,
    /// When (s): the differing event's time, or the end of the bounded flight.
    pub time: f64,
}

/// One trace event and whether, when and at which separation the flight reproduced it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FlownStep {
    /// The trace's event.
    pub event: String,
    /// The trace's regions after it (`(i,j) / (i,j)`).
    pub regions: String,
    /// When the flight did it (s), `None` when it did not.
    pub time: Option<f64>,
    /// The real distance between the followers then (m).
    pub separation: Option<f64>,
}

/// A flown counterexample.
#[derive(Clone, Debug)]
pub struct CounterexampleFlight {
    /// The flight, cut where the comparison ends (the last reproduced event, plus the hover of a
    /// collision; the departure of a diverged one).
    pub flight: Flight,
    /// The script flown.
    pub script: Script,
    /// Each follower's starting offset from its desired position.
    pub start: Vec<Point>,
    /// The trace's events, unrolled ([`Script::unrolled`]), as flown.
    pub steps: Vec<FlownStep>,
    /// Where the flight left the trace.
    pub departure: Option<Departure>,
    /// The smallest real separation over the compared flight, and when (s).
    pub min_separation: (f64, f64),
    /// The verdict.
    pub classification: Classification,
}

/// The points, one in each of the two followers' regions, closest to each other in the leader
/// frame: the best pair of a 21 x 21 grid of each region's normalized coordinates, 1% inside its
/// edges (so each point lies strictly inside its region). Returned as offsets from each
/// follower's desired position.
pub fn closest_points(geometry: &Geometry, regions: &[Region]) -> [Point; 2] {
    const N: usize = 21;
    let p = geometry.partition();
    let grid = |k: usize| -> Vec<(Point, Point)> {
        let cell = Cell::of(p, regions[k]);
        let d = geometry.offsets()[k];
        let at = |i: usize| 0.01 + 0.98 * i as f64 / (N - 1) as f64;
        (0..N)
            .flat_map(|i| (0..N).map(move |j| (at(i), at(j))))
            .map(|(a, b)| {
                let r = cell.r_lo + a * cell.dr();
                let t = cell.theta_lo + b * cell.dtheta();
                let o = Point::new(r * t.cos(), r * t.sin());
                (o, Point::new(d.x + o.x, d.y + o.y))
            })
            .collect()
    };
    let (g0, g1) = (grid(0), grid(1));
    let mut best = (f64::INFINITY, g0[0].0, g1[0].0);
    for &(o0, a0) in &g0 {
        for &(o1, a1) in &g1 {
            let d = a0.dist(a1);
            if d < best.0 {
                best = (d, o0, o1);
            }
        }
    }
    [best.1, best.2]
}

/// A follower's local supervisor under the script: during the trace it allows exactly the
/// trace's next command, stop or release, and follows every event (the design's own local
/// supervisor, run beside it, follows the events it knows); after the trace the design's own
/// supervisor decides, so the team flies on as the design would. After the first event that
/// differs from the trace it allows nothing more.
struct ScriptSupervisor {
    own: Box<dyn LocalSupervisor>,
    expected: Vec<String>,
    next: usize,
    left: bool,
}

impl ScriptSupervisor {
    fn in_trace(&self) -> bool {
        !self.left && self.next < self.expected.len()
    }
}

impl LocalSupervisor for ScriptSupervisor {
    fn knows(&self, event: &str) -> bool {
        self.in_trace() || self.own.knows(event)
    }

    fn enables(&self, event: &str) -> bool {
        if self.left {
            false
        } else if self.in_trace() {
            self.expected[self.next] == event
        } else {
            self.own.enables(event)
        }
    }

    fn step(&mut self, event: &str) -> bool {
        if self.in_trace() {
            if self.expected[self.next] == event {
                self.next += 1;
            } else {
                self.left = true;
            }
        }
        !self.own.knows(event) || self.own.step(event)
    }

    fn blocker(&self, event: &str) -> Option<String> {
        self.own.blocker(event)
    }
}

/// The script as a design: the design's own local supervisors under the script, and its
/// verified closed loop for the trace check.
struct ScriptDesign<'a> {
    expected: Vec<String>,
    verified: &'a dyn Design,
}

impl Design for ScriptDesign<'_> {
    fn local_supervisors(
        &self,
        geometry: &Geometry,
        initial: &[Region],
    ) -> Result<Vec<Box<dyn LocalSupervisor>>, DesignError> {
        Ok(self
            .verified
            .local_supervisors(geometry, initial)?
            .into_iter()
            .map(|own| {
                Box::new(ScriptSupervisor {
                    own,
                    expected: self.expected.clone(),
                    next: 0,
                    left: false,
                }) as Box<dyn LocalSupervisor>
            })
            .collect())
    }

    fn closed_loop(
        &self,
        geometry: &Geometry,
        initial: &[Region],
    ) -> Result<Box<dyn Replay>, DesignError> {
        self.verified.closed_loop(geometry, initial)
    }
}

fn regions_text(regions: &[Region]) -> String {
    formation::witness::regions_text(regions.iter().copied())
}

/// Flies `script` on formation `desired` (desired offsets from the leader) with the parameters
/// of `base` (partition, gains, thresholds, leader, step; its phases and end time are replaced),
/// and classifies it. `verified` is the design the counterexample belongs to (for the trace
/// check of [`crate::trace::check`] on the result).
pub fn fly_script(
    base: &FlightParams,
    desired: &[Point],
    script: &Script,
    verified: &dyn Design,
) -> Result<CounterexampleFlight, FlightError> {
    if desired.len() != 2 || script.initial.len() != 2 {
        return Err(FlightError::Parameter(
            "counterexample flights fly two followers".into(),
        ));
    }
    let geometry = Geometry::new(base.partition, desired.to_vec(), base.d_safe, base.d_alarm);
    let start = closest_points(&geometry, &script.initial).to_vec();
    let unrolled = script.unrolled();
    let expected: Vec<String> = unrolled.iter().map(|s| s.event.name()).collect();
    let params = FlightParams {
        phases: vec![Phase {
            start: 0.0,
            desired: desired.to_vec(),
            initial: Some(start.clone()),
        }],
        end_time: WAIT_PER_EVENT * (expected.len() + 1) as f64 + BLOCKING_FLIGHT,
        ..base.clone()
    };
    let design = ScriptDesign {
        expected: expected.clone(),
        verified,
    };
    let mut flight = fly(&params, &design)?;
    let matched = flight
        .events
        .iter()
        .zip(&expected)
        .take_while(|(l, e)| l.event.name() == **e)
        .count();
    let departure = (matched < expected.len()).then(|| {
        let happened = flight.events.get(matched);
        Departure {
            index: matched,
            expected: expected[matched].clone(),
            happened: happened.map(|l| l.event.name()),
            time: happened.map_or(params.end_time, |l| l.time),
        }
    });
    let last = matched
        .checked_sub(1)
        .map_or(0.0, |i| flight.events[i].time);
    let at_end = unrolled.last().map_or(&script.initial, |s| &s.regions);
    let departure = match (departure, script.ending) {
        (None, Ending::Blocking) => reached_formation(&flight, last, expected.len()),
        (d, _) => d,
    };
    let end = match (&departure, script.ending) {
        (Some(d), _) => d.time,
        (None, Ending::Collision) => stay_until(&flight, last, at_end),
        (None, Ending::Blocking) => last + BLOCKING_FLIGHT,
        (None, Ending::Trace) => last,
    };
    let kept = match &departure {
        Some(d) if d.index < expected.len() => matched + 1,
        _ => flight.events.iter().filter(|l| l.time <= end).count(),
    };
    cut(&mut flight, end, kept);
    let steps = unrolled
        .iter()
        .enumerate()
        .map(|(i, s)| {
            let flown = flight.events.get(i).filter(|_| i < matched);
            FlownStep {
                event: s.event.name(),
                regions: regions_text(&s.regions),
                time: flown.map(|l| l.time),
                separation: flown.map(|l| l.separation),
            }
        })
        .collect();
    let min_separation = flight.min_separation;
    let classification = match (&departure, script.ending) {
        (Some(_), _) => Classification::Diverged,
        (None, Ending::Collision) if min_separation.0 < base.d_safe => Classification::Real,
        (None, Ending::Collision) => Classification::Spurious,
        (None, _) => Classification::Real,
    };
    Ok(CounterexampleFlight {
        flight,
        script: script.clone(),
        start,
        steps,
        departure,
        min_separation,
        classification,
    })
}

/// The departure of a blocking counterexample's flight: the first moment after the trace (which
/// ended at `from` after `events` events) when every follower is in ring 1, the formation the
/// model says cannot be reached, within [`BLOCKING_FLIGHT`] s.
fn reached_formation(flight: &Flight, from: f64, events: usize) -> Option<Departure> {
    flight
        .samples
        .iter()
        .find(|s| {
            s.time >= from
                && s.time <= from + BLOCKING_FLIGHT
                && s.regions.iter().all(|r| r.ring == 1)
        })
        .map(|s| Departure {
            index: events,
            expected: "(the formation is never reached)".into(),
            happened: Some("every follower in ring 1".into()),
            time: s.time,
        })
}

/// When the team, flying on as the design would after the trace ended at `from`, leaves the
/// trace's last regions `regions`; at most [`HOVER_AFTER`] s later.
fn stay_until(flight: &Flight, from: f64, regions: &[Region]) -> f64 {
    let bound = from + HOVER_AFTER;
    flight
        .samples
        .iter()
        .find(|s| s.time > from && (s.time >= bound || s.regions != regions))
        .map_or(bound, |s| s.time.min(bound))
}

/// Cuts `flight` at time `end`, keeping its first `events` events, and recomputes the minimum
/// separation over what is left.
fn cut(flight: &mut Flight, end: f64, events: usize) {
    flight.events.truncate(events);
    flight.samples.retain(|s| s.time <= end + 1e-9);
    if let Some(p) = flight.phases.last_mut() {
        p.end = end;
    }
    flight.params.end_time = end;
    flight.anomalies.retain(|a| a.time <= end + 1e-9);
    let samples = flight.samples.iter().map(|s| (s.separation, s.time));
    let logged = flight
        .events
        .iter()
        .map(|l: &Logged| (l.separation, l.time));
    flight.min_separation = samples
        .chain(logged)
        .fold((f64::INFINITY, 0.0), |m, x| if x.0 < m.0 { x } else { m });
}
