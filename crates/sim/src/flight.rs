//! The simulator (DESIGN.md section 7; the paper's section II kinematics and section VI
//! scenario).
//!
//! The leader flies a straight line at constant speed; each follower obeys `x' = u`,
//! `u = V_leader + V_rel` (equations 1 and 2), so in the leader frame its offset from its
//! desired position moves with `V_rel`, the region controller its local supervisor last chose.
//! Time advances in fixed RK4 steps; a step that leaves a follower's region is bisected to the
//! crossing, which fires the detection `d_k(i,j)` of the region entered. Discrete events then
//! happen in zero time, in this order, until nothing more is enabled:
//! 1. urgent environment events: the alarm `Ca_kl F/N` when a detection of `l` brings the pair
//!    of regions into an alarm pair (`dmin < d_alarm`), `Clr_kl` when a detection takes it out
//!    (the geometry monitor's rule, DESIGN.md section 4, computed here from the geometry, not
//!    taken from the model, so that the trace check tests it);
//! 2. each follower's local supervisor, taking turns (the follower that did not start the last
//!    move is asked first, so neither starves where a design allows one mover at a time): the
//!    shared commands it issues
//!    (`Stop_l`, `R_kl`, which the other follower's supervisor must also enable: they are
//!    exchanged), then, when the follower waits for a command, a move command, else `C0`.
//!
//! Every event is executed by each local supervisor that has it in its event set; a physical
//! event (a detection, an alarm) that a supervisor does not enable is recorded as an anomaly. The
//! real distance between the followers is sampled at every step and at every event.

use std::fmt;

use formation::{Geometry, Partition, Point, Region};

use crate::controller::{Controller, ControllerError, Edge, Gains, Law};
use crate::discrete::{Event, NoInitialState, Running};
use crate::flow::{locate_crossing, outside, rk4_step};
use crate::multiaffine::Cell;
#[cfg(test)]
use crate::trace::TraceVerdict;

/// The leader's path: `x_L(t) = start + t * velocity` (a straight line at constant speed).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Leader {
    /// The position at `t = 0`.
    pub start: Point,
    /// The constant velocity in m/s.
    pub velocity: Point,
}

impl Leader {
    /// The leader's position at time `t`.
    pub fn at(&self, t: f64) -> Point {
        Point::new(
            self.start.x + t * self.velocity.x,
            self.start.y + t * self.velocity.y,
        )
    }
}

/// One formation of the mission: from `start` on, the followers aim at `desired` (offsets from
/// the leader, leader frame).
#[derive(Clone, Debug, PartialEq)]
pub struct Phase {
    /// When the phase starts (s).
    pub start: f64,
    /// Each follower's desired offset from the leader.
    pub desired: Vec<Point>,
    /// Each follower's offset from its desired position when the phase starts; `None` keeps the
    /// followers where the previous phase left them (required for the first phase). A later
    /// phase that gives offsets flies the followers there first ([`PhaseSummary::switch`]).
    pub initial: Option<Vec<Point>>,
}

/// Everything a flight needs besides the design.
#[derive(Clone, Debug, PartialEq)]
pub struct FlightParams {
    /// The polar partition around each desired position.
    pub partition: Partition,
    /// The speed bound `|V_rel| <= u_max` (m/s).
    pub u_max: f64,
    /// The controller gains.
    pub gains: Gains,
    /// Region pairs closer than this are collision pairs (m).
    pub d_safe: f64,
    /// Region pairs closer than this are alarm pairs (m).
    pub d_alarm: f64,
    /// The leader's path.
    pub leader: Leader,
    /// The formations, in time order.
    pub phases: Vec<Phase>,
    /// When the flight ends (s).
    pub end_time: f64,
    /// The RK4 step (s).
    pub step: f64,
    /// The time tolerance of crossing location (s).
    pub tolerance: f64,
}

/// A follower's local supervisor: it decides on the events of its own event set `E_k` and
/// follows the shared events it receives (DESIGN.md section 4, "Local supervisors").
pub trait LocalSupervisor {
    /// Whether `event` is in the supervisor's event set.
    fn knows(&self, event: &str) -> bool;
    /// Whether the supervisor allows `event` now (events it does not know are allowed).
    fn enables(&self, event: &str) -> bool;
    /// Follows `event` if allowed; returns whether it was.
    fn step(&mut self, event: &str) -> bool;
    /// What refuses `event` now, for messages.
    fn blocker(&self, event: &str) -> Option<String>;
}

impl LocalSupervisor for Running {
    fn knows(&self, event: &str) -> bool {
        Running::knows(self, event)
    }

    fn enables(&self, event: &str) -> bool {
        Running::enables(self, event)
    }

    fn step(&mut self, event: &str) -> bool {
        Running::step(self, event)
    }

    fn blocker(&self, event: &str) -> Option<String> {
        Running::blocker(self, event).map(|a| a.name().to_string())
    }
}

/// The discrete models a flight runs and is checked against: the design the scenario names.
pub trait Design {
    /// Each follower's local supervisor (over its own event set `E_k`, with its own plant
    /// model), started for a phase whose followers begin in `initial`.
    fn local_supervisors(
        &self,
        geometry: &Geometry,
        initial: &[Region],
    ) -> Result<Vec<Box<dyn LocalSupervisor>>, DesignError>;

    /// The verified closed loop of the phase, ready to replay events from its initial state.
    fn closed_loop(
        &self,
        geometry: &Geometry,
        initial: &[Region],
    ) -> Result<Box<dyn Replay>, DesignError>;
}

/// Why a [`Design`] could not give the automata of a phase.
#[derive(Clone, Debug, thiserror::Error)]
pub enum DesignError {
    /// The design flies a different number of followers.
    #[error("the simulator flies two followers, not {given}")]
    Followers {
        /// The number of followers (or initial regions) given.
        given: usize,
    },
    /// The design gave the wrong number of local supervisors.
    #[error("the design gave {given} local supervisors for two followers")]
    Supervisors {
        /// The number it gave.
        given: usize,
    },
    /// The design could not give a follower's local supervisor.
    #[error(transparent)]
    Local(formation::FormationError),
    /// An automaton of a local supervisor or of the replay has no initial state.
    #[error(transparent)]
    NoInitialState(#[from] NoInitialState),
    /// The verified closed loop could not be built.
    #[error("the verified closed loop: {0}")]
    ClosedLoop(#[source] formation::FormationError),
}

/// A closed loop that replays a trace event by event (see [`crate::trace`]).
pub trait Replay {
    /// Executes `event` if the closed loop allows it now; returns whether it did.
    fn step(&mut self, event: &str) -> bool;
    /// The events the closed loop allows now, by name.
    fn enabled(&self) -> Vec<String>;
}

impl Replay for Running {
    fn step(&mut self, event: &str) -> bool {
        Running::step(self, event)
    }

    fn enabled(&self) -> Vec<String> {
        Running::enabled(self)
    }
}

/// Why a flight could not be flown.
#[derive(Clone, Debug, thiserror::Error)]
pub enum FlightError {
    /// The parameters do not fit together.
    #[error("{0}")]
    Parameter(String),
    /// A follower's position is outside its control horizon where a region is needed.
    #[error(
        "follower {follower} is outside its control horizon at t = {time:.2} s ({r:.2} m > R_m)"
    )]
    OutsideHorizon {
        /// The follower (1-based).
        follower: usize,
        /// When.
        time: f64,
        /// Its distance from its desired position.
        r: f64,
    },
    /// A controller was asked for where it does not exist.
    #[error(transparent)]
    Controller(#[from] ControllerError),
    /// The design could not build its automata (the message includes the design's, which is
    /// therefore not also a source: chained displays would print it twice).
    #[error("design: {0}")]
    Design(DesignError),
    /// The followers did not reach a phase's stated initial offsets before the phase ended.
    #[error(
        "formation {phase}: the followers did not reach their stated initial offsets (within \
         {TRANSIT_TOLERANCE} m) before t = {time:.2} s"
    )]
    Transit {
        /// The phase (1-based).
        phase: usize,
        /// When the phase ended.
        time: f64,
    },
    /// Discrete events kept enabling each other without time passing.
    #[error("no progress: more than {0} discrete events at t = {1:.3} s")]
    Zeno(usize, f64),
}

impl From<DesignError> for FlightError {
    fn from(e: DesignError) -> Self {
        FlightError::Design(e)
    }
}

/// One recorded discrete event.
#[derive(Clone, Debug, PartialEq)]
pub struct Logged {
    /// When it happened (s).
    pub time: f64,
    /// The index of the phase it belongs to.
    pub phase: usize,
    /// The event.
    pub event: Event,
    /// Who issued it: the follower (1-based) for commands and shared commands, 0 for physics and
    /// the environment (detections, alarms, clears).
    pub issuer: usize,
    /// The real distance between the followers at that moment (m).
    pub separation: f64,
}

/// A sample of the continuous state.
#[derive(Clone, Debug, PartialEq)]
pub struct Sample {
    /// The time (s).
    pub time: f64,
    /// The phase index.
    pub phase: usize,
    /// The leader's position.
    pub leader: Point,
    /// Each follower's position.
    pub followers: Vec<Point>,
    /// Each follower's region.
    pub regions: Vec<Region>,
    /// Each follower's current controller (held followers fly `C0`).
    pub laws: Vec<Controller>,
    /// The distance between the two followers.
    pub separation: f64,
}

/// Something the discrete side could not follow (the run then fails).
#[derive(Clone, Debug, PartialEq)]
pub struct Anomaly {
    /// When.
    pub time: f64,
    /// What happened.
    pub what: String,
}

/// The summary of one phase.
#[derive(Clone, Debug, PartialEq)]
pub struct PhaseSummary {
    /// When the phase started.
    pub start: f64,
    /// When it ended.
    pub end: f64,
    /// Each follower's region when the phase started.
    pub initial_regions: Vec<Region>,
    /// Each follower's offset from its desired position when the phase started.
    pub initial_offsets: Vec<Point>,
    /// For every phase but the first: where the switch found the followers.
    pub switch: Option<Switch>,
    /// Each follower's first entry into ring 1, seconds after the phase start (0 when it started
    /// there), or `None` if it never got there.
    pub reach: Vec<Option<f64>>,
}

/// A formation switch: where it found the followers, and their flight to the phase's stated
/// initial offsets when it gives some.
#[derive(Clone, Debug, PartialEq)]
pub struct Switch {
    /// When the switch happened (the phase's `start`, s).
    pub time: f64,
    /// Each follower's offset from its new desired position at the switch.
    pub offsets: Vec<Point>,
    /// How long the followers flew to the stated initial offsets before the phase started (s),
    /// `None` when the phase starts at the switch from where they were.
    pub transit: Option<f64>,
}

/// The largest distance (m) from its stated initial offset at which a follower flown there by
/// a transit starts its phase.
pub const TRANSIT_TOLERANCE: f64 = 0.05;

/// A flown mission.
#[derive(Clone, Debug)]
pub struct Flight {
    /// The parameters flown.
    pub params: FlightParams,
    /// Each phase's summary.
    pub phases: Vec<PhaseSummary>,
    /// Every discrete event in order.
    pub events: Vec<Logged>,
    /// The continuous samples (every step, and at every event).
    pub samples: Vec<Sample>,
    /// The smallest real distance between the followers, and when.
    pub min_separation: (f64, f64),
    /// What the discrete side could not follow.
    pub anomalies: Vec<Anomaly>,
    /// Each phase's geometry (the followers' partitions in the leader frame, region distances).
    pub geometries: Vec<Geometry>,
}

impl Flight {
    /// The events of phase `p`, in order.
    pub fn phase_events(&self, p: usize) -> Vec<&Logged> {
        self.events.iter().filter(|e| e.phase == p).collect()
    }
}

impl fmt::Display for Anomaly {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "t = {:.3} s: {}", self.time, self.what)
    }
}

/// The continuous and discrete state of one follower.
#[derive(Clone, Debug)]
struct Follower {
    /// Offset from the desired position, leader frame.
    x: [f64; 2],
    region: Region,
    /// The controller being flown.
    law: Controller,
    /// The exit command being executed (the plant's `Moving(dir)`).
    moving: Option<Controller>,
    held: bool,
    /// Waiting for a command (after a detection, a release, or at the start).
    waiting: bool,
}

/// The geometry monitor's state: the alarm in force, as (handler, other), 1-based.
type AlarmState = Option<(usize, usize)>;

struct Engine<'a> {
    params: &'a FlightParams,
    design: &'a dyn Design,
    time: f64,
    phase: usize,
    geometry: Geometry,
    followers: Vec<Follower>,
    supervisors: Vec<Box<dyn LocalSupervisor>>,
    alarm: AlarmState,
    /// The follower asked first for its next command (0-based).
    turn: usize,
    flight: Flight,
}

/// The largest number of zero-time events between two steps.
const MAX_ZERO_TIME_EVENTS: usize = 10_000;

/// Flies the mission `params` under `design`.
pub fn fly(params: &FlightParams, design: &dyn Design) -> Result<Flight, FlightError> {
    validate(params)?;
    let first = &params.phases[0];
    let geometry = Geometry::new(
        params.partition,
        first.desired.clone(),
        params.d_safe,
        params.d_alarm,
    );
    let mut engine = Engine {
        params,
        design,
        time: first.start,
        phase: 0,
        geometry,
        followers: Vec::new(),
        supervisors: Vec::new(),
        alarm: None,
        turn: 0,
        flight: Flight {
            params: params.clone(),
            phases: Vec::new(),
            events: Vec::new(),
            samples: Vec::new(),
            min_separation: (f64::INFINITY, first.start),
            anomalies: Vec::new(),
            geometries: Vec::new(),
        },
    };
    for p in 0..params.phases.len() {
        engine.start_phase(p)?;
        let end = params
            .phases
            .get(p + 1)
            .map_or(params.end_time, |next| next.start);
        engine.run_until(end)?;
        engine.flight.phases[p].end = end;
    }
    Ok(engine.flight)
}

fn validate(p: &FlightParams) -> Result<(), FlightError> {
    let bad = |m: String| Err(FlightError::Parameter(m));
    if p.phases.is_empty() {
        return bad("the mission needs at least one phase".into());
    }
    if p.phases[0].initial.is_none() {
        return bad("the first phase needs initial offsets".into());
    }
    for (i, ph) in p.phases.iter().enumerate() {
        if ph.desired.len() != 2 {
            return bad(format!(
                "phase {}: the simulator flies two followers, got {} desired offsets",
                i + 1,
                ph.desired.len()
            ));
        }
        if ph.initial.as_ref().is_some_and(|v| v.len() != 2) {
            return bad(format!("phase {}: need two initial offsets", i + 1));
        }
        if i > 0 && ph.start <= p.phases[i - 1].start {
            return bad(format!("phase {}: phases must start in time order", i + 1));
        }
    }
    let pos = |x: f64| x.is_finite() && x > 0.0;
    if !pos(p.step) || !pos(p.tolerance) || p.tolerance >= p.step {
        return bad(format!(
            "need 0 < tolerance < step, got tolerance {} and step {}",
            p.tolerance, p.step
        ));
    }
    if !pos(p.u_max) {
        return bad(format!("u_max must be positive, got {}", p.u_max));
    }
    if !(p.end_time.is_finite() && p.end_time > p.phases.last().map_or(0.0, |ph| ph.start)) {
        return bad("the end time must come after the last phase's start".into());
    }
    Ok(())
}

impl Engine<'_> {
    fn abs_position(&self, k: usize, t: f64) -> Point {
        let l = self.params.leader.at(t);
        let d = self.geometry.offsets()[k];
        let x = self.followers[k].x;
        Point::new(l.x + d.x + x[0], l.y + d.y + x[1])
    }

    fn separation(&self) -> f64 {
        self.abs_position(0, self.time)
            .dist(self.abs_position(1, self.time))
    }

    /// Follower `k`'s offset from `centre` (an offset from the leader) now.
    fn offset_from(&self, k: usize, centre: Point) -> Point {
        let l = self.params.leader.at(self.time);
        let a = self.abs_position(k, self.time);
        Point::new(a.x - l.x - centre.x, a.y - l.y - centre.y)
    }

    /// The region of `offset` in the partition, or the follower outside its horizon.
    fn locate(&self, k: usize, offset: Point) -> Result<Region, FlightError> {
        self.params
            .partition
            .locate(offset)
            .ok_or(FlightError::OutsideHorizon {
                follower: k + 1,
                time: self.time,
                r: offset.norm(),
            })
    }

    /// Places the followers at `offsets` from the current geometry's desired positions, idle.
    fn place(&mut self, offsets: &[Point]) -> Result<Vec<Region>, FlightError> {
        let regions = offsets
            .iter()
            .enumerate()
            .map(|(k, o)| self.locate(k, *o))
            .collect::<Result<Vec<_>, _>>()?;
        self.followers = offsets
            .iter()
            .zip(&regions)
            .map(|(o, r)| Follower {
                x: [o.x, o.y],
                region: *r,
                law: Controller::C0,
                moving: None,
                held: false,
                waiting: true,
            })
            .collect();
        Ok(regions)
    }

    /// Starts phase `p`. The first phase places the followers at its initial offsets; every
    /// later one keeps them where the previous phase left them (a continuous switch), after
    /// flying them to the phase's stated initial offsets first when it gives some.
    fn start_phase(&mut self, p: usize) -> Result<(), FlightError> {
        let params = self.params;
        let phase = &params.phases[p];
        self.time = phase.start;
        self.phase = p;
        let geometry = Geometry::new(
            self.params.partition,
            phase.desired.clone(),
            self.params.d_safe,
            self.params.d_alarm,
        );
        let offsets_now = |e: &Self| -> Vec<Point> {
            (0..2)
                .map(|k| e.offset_from(k, geometry.offsets()[k]))
                .collect()
        };
        let (offsets, switch) = if p == 0 {
            let initial = phase
                .initial
                .clone()
                .expect("validated: the first phase has offsets");
            (initial, None)
        } else {
            let found = offsets_now(self);
            let transit = match &phase.initial {
                Some(targets) => Some(self.transit(&geometry, targets, p)?),
                None => None,
            };
            let switch = Switch {
                time: phase.start,
                offsets: found,
                transit,
            };
            (offsets_now(self), Some(switch))
        };
        self.geometry = geometry;
        self.flight.geometries.push(self.geometry.clone());
        let regions = self.place(&offsets)?;
        self.supervisors = self.design.local_supervisors(&self.geometry, &regions)?;
        if self.supervisors.len() != 2 {
            return Err(DesignError::Supervisors {
                given: self.supervisors.len(),
            }
            .into());
        }
        self.flight.phases.push(PhaseSummary {
            start: self.time,
            end: self.time,
            initial_regions: regions.clone(),
            initial_offsets: offsets,
            switch,
            reach: regions
                .iter()
                .map(|r| r.is_first_circle().then_some(0.0))
                .collect(),
        });
        self.alarm = None;
        self.turn = 0;
        self.sample();
        // An initial pair that is already an alarm pair starts with its alarm at follower 1.
        if self.geometry.is_alarm(0, regions[0], 1, regions[1]) {
            self.raise_alarm(1, 2);
        }
        self.settle()
    }

    /// Flies the followers from where they are to within [`TRANSIT_TOLERANCE`] of their
    /// `targets` (offsets from `next`'s desired positions) before phase `p` starts: the same
    /// region controllers on a partition centred at each target, `Cr-` down to ring 1, then
    /// `C0` (`u = -k x` there). No supervisor runs and no event is logged; the separation is
    /// sampled. Returns how long it took.
    fn transit(
        &mut self,
        next: &Geometry,
        targets: &[Point],
        p: usize,
    ) -> Result<f64, FlightError> {
        let centres: Vec<Point> = next
            .offsets()
            .iter()
            .zip(targets)
            .map(|(d, t)| Point::new(d.x + t.x, d.y + t.y))
            .collect();
        let here: Vec<Point> = (0..2).map(|k| self.offset_from(k, centres[k])).collect();
        self.geometry = Geometry::new(
            self.params.partition,
            centres,
            self.params.d_safe,
            self.params.d_alarm,
        );
        self.place(&here)?;
        let start = self.time;
        let deadline = self
            .params
            .phases
            .get(p + 1)
            .map_or(self.params.end_time, |n| n.start);
        let homing = |f: &Follower| {
            if f.region.ring > 1 {
                Controller::RMinus
            } else {
                Controller::C0
            }
        };
        for f in &mut self.followers {
            f.law = homing(f);
        }
        while self
            .followers
            .iter()
            .any(|f| f.x[0].hypot(f.x[1]) > TRANSIT_TOLERANCE)
        {
            if self.time >= deadline - 1e-12 {
                return Err(FlightError::Transit {
                    phase: p + 1,
                    time: self.time,
                });
            }
            if let Some((k, edge)) = self.advance(deadline)? {
                let region = self.followers[k].region;
                let next = self.params.partition.neighbour(region, edge.direction());
                let f = &self.followers[k];
                let r = f.x[0].hypot(f.x[1]);
                let next = next.ok_or(FlightError::OutsideHorizon {
                    follower: k + 1,
                    time: self.time,
                    r,
                })?;
                let f = &mut self.followers[k];
                f.region = next;
                f.law = homing(f);
            }
            self.sample();
        }
        Ok(self.time - start)
    }

    fn law(&self, k: usize) -> Result<(Cell, Law), FlightError> {
        let f = &self.followers[k];
        let cell = Cell::of(&self.params.partition, f.region);
        let law = Law::new(
            &cell,
            self.params.partition.rings(),
            f.law,
            &self.params.gains,
        )?;
        Ok((cell, law))
    }

    /// One RK4 step of both followers under their laws, shortened to the first crossing out of
    /// a region within it; returns that crossing (the follower and the edge).
    fn advance(&mut self, end: f64) -> Result<Option<(usize, Edge)>, FlightError> {
        let h = self.params.step.min(end - self.time);
        let laws = [self.law(0)?, self.law(1)?];
        // The earliest crossing within this step, if any.
        let mut first: Option<(f64, usize, Edge)> = None;
        for (k, (cell, law)) in laws.iter().enumerate() {
            let x0 = self.followers[k].x;
            let next = rk4_step(|x| law.velocity(cell, x), x0, h);
            if outside(cell, next).is_some() {
                let c = locate_crossing(cell, law, x0, h, self.params.tolerance);
                if first.is_none_or(|(dt, _, _)| c.dt < dt) {
                    first = Some((c.dt, k, c.edge));
                }
            }
        }
        let dt = first.map_or(h, |(dt, _, _)| dt);
        for (k, (cell, law)) in laws.iter().enumerate() {
            let x0 = self.followers[k].x;
            self.followers[k].x = rk4_step(|x| law.velocity(cell, x), x0, dt);
        }
        self.time += dt;
        Ok(first.map(|(_, k, edge)| (k, edge)))
    }

    fn run_until(&mut self, end: f64) -> Result<(), FlightError> {
        while self.time < end - 1e-12 {
            if let Some((k, edge)) = self.advance(end)? {
                self.cross(k, edge)?;
                self.settle()?;
            }
            self.sample();
        }
        Ok(())
    }

    /// Follower `k` crossed `edge` of its region: the detection of the region entered.
    fn cross(&mut self, k: usize, edge: Edge) -> Result<(), FlightError> {
        let dir = edge.direction();
        let f = &self.followers[k];
        let Some(next) = self.params.partition.neighbour(f.region, dir) else {
            let r = f.x[0].hypot(f.x[1]);
            return Err(FlightError::OutsideHorizon {
                follower: k + 1,
                time: self.time,
                r,
            });
        };
        if f.moving != Some(Controller::of_direction(dir)) {
            let what = format!(
                "follower {} left {} by {} while flying {}",
                k + 1,
                f.region,
                edge.label(),
                f.law
            );
            self.anomaly(what);
        }
        let f = &mut self.followers[k];
        f.region = next;
        f.moving = None;
        f.waiting = true;
        if next.is_first_circle() {
            let summary = &mut self.flight.phases[self.phase];
            let start = summary.start;
            summary.reach[k].get_or_insert(self.time - start);
        }
        self.execute(
            Event::Detect {
                k: k + 1,
                region: next,
            },
            0,
        );
        self.monitor(k);
        Ok(())
    }

    /// The geometry monitor after a detection of follower `mover` (0-based).
    fn monitor(&mut self, mover: usize) {
        let (r1, r2) = (self.followers[0].region, self.followers[1].region);
        let alarm_pair = self.geometry.is_alarm(0, r1, 1, r2);
        match self.alarm {
            None if alarm_pair => {
                let l = mover + 1;
                self.raise_alarm(3 - l, l);
            }
            Some((k, l)) if !alarm_pair => {
                self.alarm = None;
                self.execute(Event::Clear { k, l }, 0);
            }
            _ => {}
        }
    }

    /// Raises `Ca_kl F/N`: follower `l` entered follower `k`'s alarm zone (1-based).
    fn raise_alarm(&mut self, k: usize, l: usize) {
        let rk = self.followers[k - 1].region;
        let rl = self.followers[l - 1].region;
        let front = self.geometry.in_front(k - 1, rk, l - 1, rl);
        self.alarm = Some((k, l));
        self.execute(Event::Alarm { k, l, front }, 0);
    }

    /// Zero-time events until no follower issues anything.
    fn settle(&mut self) -> Result<(), FlightError> {
        for _ in 0..MAX_ZERO_TIME_EVENTS {
            if !self.issue_one() {
                return Ok(());
            }
        }
        Err(FlightError::Zeno(MAX_ZERO_TIME_EVENTS, self.time))
    }

    /// Lets one follower issue one event; returns whether one did.
    fn issue_one(&mut self) -> bool {
        for k in [self.turn, 1 - self.turn] {
            let other = 1 - k;
            // Shared commands: stopping or releasing the other follower.
            let shared = [
                Event::Stop { k: other + 1 },
                Event::Release {
                    k: k + 1,
                    l: other + 1,
                },
            ];
            for ev in shared {
                let name = ev.name();
                let mine = &self.supervisors[k];
                if mine.knows(&name)
                    && mine.enables(&name)
                    && self.supervisors[other].enables(&name)
                {
                    self.execute(ev, k + 1);
                    return true;
                }
            }
            let f = &self.followers[k];
            if f.held {
                continue;
            }
            let partition = &self.params.partition;
            let enabled = |c: Controller| {
                let name = Event::Command {
                    k: k + 1,
                    controller: c,
                }
                .name();
                // A shared command also needs the other follower's supervisor (the corrected
                // design's local supervisors observe each other's move commands).
                self.supervisors[k].knows(&name)
                    && self.supervisors[k].enables(&name)
                    && self.supervisors[other].enables(&name)
            };
            // An idle follower (the plant's `R_k`) may start a move whenever one is enabled.
            let idle_moves = [
                Controller::RMinus,
                Controller::ThetaPlus,
                Controller::ThetaMinus,
                Controller::RPlus,
            ];
            let chosen = idle_moves.into_iter().find(|&c| {
                f.moving.is_none()
                    && c.direction()
                        .is_some_and(|d| partition.neighbour(f.region, d).is_some())
                    && enabled(c)
            });
            // A follower that needs a new law and has no move takes `C0`.
            let chosen = chosen.or_else(|| {
                (f.waiting && f.law != Controller::C0 && enabled(Controller::C0))
                    .then_some(Controller::C0)
            });
            if let Some(c) = chosen {
                if c != Controller::C0 {
                    // Zero-time choices rotate: the other follower is asked first next time.
                    self.turn = 1 - k;
                }
                self.execute(
                    Event::Command {
                        k: k + 1,
                        controller: c,
                    },
                    k + 1,
                );
                return true;
            }
            if f.waiting {
                // Nothing allowed now (say the other follower is crossing and the design lets one
                // move at a time): the follower hovers in its region, the plant's idle state,
                // until an event enables a command.
                let f = &mut self.followers[k];
                f.waiting = false;
                f.law = Controller::C0;
            }
        }
        false
    }

    /// Executes `ev` on the continuous state and in every local supervisor that knows it, and
    /// logs it.
    fn execute(&mut self, ev: Event, issuer: usize) {
        match ev {
            Event::Command { k, controller } => {
                let f = &mut self.followers[k - 1];
                f.law = controller;
                f.waiting = false;
                f.moving = controller.direction().map(|_| controller);
            }
            Event::Stop { k } => {
                let f = &mut self.followers[k - 1];
                f.held = true;
                f.moving = None;
                f.waiting = false;
                f.law = Controller::C0;
            }
            Event::Release { l, .. } => {
                let f = &mut self.followers[l - 1];
                f.held = false;
                f.waiting = true;
            }
            Event::Detect { .. } | Event::Alarm { .. } | Event::Clear { .. } => {}
        }
        let name = ev.name();
        for k in 0..self.supervisors.len() {
            let s = &mut self.supervisors[k];
            if s.knows(&name) && !s.step(&name) {
                let blocker = s.blocker(&name).unwrap_or_default();
                self.anomaly(format!(
                    "local supervisor {} ('{blocker}') does not allow {name}",
                    k + 1
                ));
            }
        }
        let separation = self.separation();
        self.note_separation(separation);
        self.flight.events.push(Logged {
            time: self.time,
            phase: self.phase,
            event: ev,
            issuer,
            separation,
        });
    }

    fn anomaly(&mut self, what: String) {
        self.flight.anomalies.push(Anomaly {
            time: self.time,
            what,
        });
    }

    fn note_separation(&mut self, d: f64) {
        if d < self.flight.min_separation.0 {
            self.flight.min_separation = (d, self.time);
        }
    }

    fn sample(&mut self) {
        let separation = self.separation();
        self.note_separation(separation);
        let s = Sample {
            time: self.time,
            phase: self.phase,
            leader: self.params.leader.at(self.time),
            followers: (0..2).map(|k| self.abs_position(k, self.time)).collect(),
            regions: self.followers.iter().map(|f| f.region).collect(),
            laws: self.followers.iter().map(|f| f.law).collect(),
            separation,
        };
        self.flight.samples.push(s);
    }
}

#[cfg(test)]
mod tests {
    use des::{Alphabet, Automaton, AutomatonBuilder, Event as DesEvent};

    use super::*;

    /// A reach-only design for testing the engine alone: outside ring 1 `Cr-`, in ring 1 `C0`
    /// (the paper's `K_F` without alarms), with no collision avoidance.
    struct ReachOnly;

    fn reach_supervisor(p: &Partition, k: usize, start_in_ring1: bool) -> Automaton {
        let mut a = Alphabet::new();
        for c in Controller::ALL {
            a.insert(DesEvent::controllable(
                Event::Command { k, controller: c }.name(),
            ));
        }
        for r in p.regions() {
            a.insert(DesEvent::uncontrollable(
                Event::Detect { k, region: r }.name(),
            ));
        }
        let mut b = AutomatonBuilder::new(format!("K_F{k}"), a);
        let out = b.add_state(Some("out".into()));
        let inside = b.add_state(Some("in".into()));
        b.add_initial(if start_in_ring1 { inside } else { out });
        let id = |b: &AutomatonBuilder, e: Event| b.alphabet().get(&e.name()).unwrap();
        let cr = id(
            &b,
            Event::Command {
                k,
                controller: Controller::RMinus,
            },
        );
        let c0 = id(
            &b,
            Event::Command {
                k,
                controller: Controller::C0,
            },
        );
        b.add_transition(out, cr, out);
        b.add_transition(inside, c0, inside);
        for r in p.regions() {
            let d = id(&b, Event::Detect { k, region: r });
            b.add_transition(out, d, if r.is_first_circle() { inside } else { out });
            if r.is_first_circle() {
                b.add_transition(inside, d, inside);
            }
        }
        b.build()
    }

    impl Design for ReachOnly {
        fn local_supervisors(
            &self,
            g: &Geometry,
            initial: &[Region],
        ) -> Result<Vec<Box<dyn LocalSupervisor>>, DesignError> {
            (0..2)
                .map(|k| {
                    let a = reach_supervisor(g.partition(), k + 1, initial[k].is_first_circle());
                    let r = Running::new(vec![a])?;
                    Ok(Box::new(r) as Box<dyn LocalSupervisor>)
                })
                .collect()
        }

        fn closed_loop(
            &self,
            g: &Geometry,
            initial: &[Region],
        ) -> Result<Box<dyn Replay>, DesignError> {
            let all = (0..2)
                .map(|k| reach_supervisor(g.partition(), k + 1, initial[k].is_first_circle()))
                .collect();
            Ok(Box::new(Running::new(all)?))
        }
    }

    fn paper_phase1() -> FlightParams {
        let partition = Partition::new(50.0, 11, 33).unwrap();
        FlightParams {
            partition,
            u_max: 1.5,
            gains: Gains::with_margin(&partition, 1.5, 0.9),
            d_safe: 3.0,
            d_alarm: 15.0,
            leader: Leader {
                start: Point::new(0.0, 0.0),
                velocity: Point::new(1.0, 0.0),
            },
            phases: vec![Phase {
                start: 0.0,
                desired: vec![Point::new(12.0, 10.0), Point::new(-12.0, -10.0)],
                initial: Some(vec![Point::new(-41.9, -0.9), Point::new(-17.5, 0.5)]),
            }],
            end_time: 50.0,
            step: 0.05,
            tolerance: 1e-9,
        }
    }

    #[test]
    fn reach_only_flight_reaches_ring_one_radially() {
        let params = paper_phase1();
        let flight = fly(&params, &ReachOnly).unwrap();
        assert!(flight.anomalies.is_empty(), "{:?}", flight.anomalies);
        let s = &flight.phases[0];
        assert_eq!(s.initial_regions, [Region::new(9, 17), Region::new(4, 16)]);
        // Radial Cr- at a = 0.9 * 1.5 / sqrt 2 from r0 down to r = 5 m.
        let a = params.gains.exit_speed;
        let r1 = (41.9f64).hypot(0.9);
        let r2 = (17.5f64).hypot(0.5);
        let t1 = s.reach[0].unwrap();
        let t2 = s.reach[1].unwrap();
        assert!((t1 - (r1 - 5.0) / a).abs() < 1e-6, "{t1}");
        assert!((t2 - (r2 - 5.0) / a).abs() < 1e-6, "{t2}");
        // Follower 1 crosses 8 ring boundaries, follower 2 three; every detection is radial.
        let detections: Vec<String> = flight
            .events
            .iter()
            .filter(|e| matches!(e.event, Event::Detect { .. }))
            .map(|e| e.event.name())
            .collect();
        assert_eq!(detections.len(), 11, "{detections:?}");
        assert_eq!(detections[0], "d_1(8,17)");
        assert!(detections.contains(&"d_1(1,17)".to_string()));
        assert!(crate::trace::check(&flight, &ReachOnly).is_consistent());
        assert!(flight.min_separation.0 > 3.0);
        // The speed bound holds along the flight (relative speed from the samples).
        for w in flight.samples.windows(2) {
            let dt = w[1].time - w[0].time;
            if dt > 1e-3 {
                for k in 0..2 {
                    let rel = |s: &Sample| s.followers[k] - s.leader;
                    let v = (rel(&w[1]) - rel(&w[0])).norm() / dt;
                    assert!(v <= 1.5 + 1e-9, "speed {v}");
                }
            }
        }
    }

    /// The paper's first formation, then a second one from t = 40 s (the desired offsets
    /// swapped), with or without stated initial offsets.
    fn two_phases(initial: Option<Vec<Point>>) -> FlightParams {
        let mut p = paper_phase1();
        p.phases.push(Phase {
            start: 40.0,
            desired: vec![Point::new(-12.0, -10.0), Point::new(12.0, 10.0)],
            initial,
        });
        p.end_time = 120.0;
        p
    }

    /// The largest speed of a follower relative to the leader between two samples.
    fn max_relative_speed(flight: &Flight) -> f64 {
        let mut top: f64 = 0.0;
        for w in flight.samples.windows(2) {
            let dt = w[1].time - w[0].time;
            if dt > 1e-6 {
                for k in 0..2 {
                    let rel = |s: &Sample| s.followers[k] - s.leader;
                    top = top.max((rel(&w[1]) - rel(&w[0])).norm() / dt);
                }
            }
        }
        top
    }

    #[test]
    fn a_switch_keeps_the_followers_where_they_are() {
        let flight = fly(&two_phases(None), &ReachOnly).unwrap();
        let first = &flight.samples.iter().rfind(|s| s.phase == 0).unwrap();
        let second = &flight.phases[1];
        let switch = second.switch.as_ref().unwrap();
        assert_eq!(
            (switch.time, switch.transit, second.start),
            (40.0, None, 40.0)
        );
        for k in 0..2 {
            // The offset from the new desired position is where the old formation left it.
            let d = flight.params.phases[1].desired[k];
            let at = first.followers[k] - first.leader - d;
            assert!((at - switch.offsets[k]).norm() < 1e-9, "{at:?}");
            assert_eq!(second.initial_offsets[k], switch.offsets[k]);
        }
        assert!(max_relative_speed(&flight) <= 1.5 + 1e-9);
        assert!(crate::trace::check(&flight, &ReachOnly).is_consistent());
    }

    #[test]
    fn stated_initial_offsets_are_flown_to_not_jumped_to() {
        let target = vec![Point::new(-20.0, 3.0), Point::new(15.0, -8.0)];
        let flight = fly(&two_phases(Some(target.clone())), &ReachOnly).unwrap();
        let second = &flight.phases[1];
        let transit = second.switch.as_ref().unwrap().transit.unwrap();
        assert!(transit > 5.0, "{transit}");
        assert!((second.start - (40.0 + transit)).abs() < 1e-9);
        for (at, want) in second.initial_offsets.iter().zip(&target) {
            assert!((*at - *want).norm() <= TRANSIT_TOLERANCE);
        }
        // Never faster than the region controllers allow: no teleport.
        assert!(max_relative_speed(&flight) <= 1.5 + 1e-9);
        // A target nobody can reach before the end of the flight is an error.
        let mut short = two_phases(Some(target));
        short.end_time = 41.0;
        assert!(matches!(
            fly(&short, &ReachOnly),
            Err(FlightError::Transit { phase: 2, .. })
        ));
    }

    #[test]
    fn a_foreign_event_is_reported_as_divergence() {
        let flight = fly(&paper_phase1(), &ReachOnly).unwrap();
        let mut bad = flight.clone();
        bad.events.insert(
            2,
            Logged {
                time: 1.0,
                phase: 0,
                event: Event::Command {
                    k: 1,
                    controller: Controller::ThetaPlus,
                },
                issuer: 1,
                separation: 0.0,
            },
        );
        match crate::trace::check(&bad, &ReachOnly) {
            TraceVerdict::Inconsistent(d) => {
                assert_eq!((d.index, d.event.as_str()), (2, "Ct+_1"));
                assert!(d.allowed.contains(&"Cr-_1".to_string()), "{:?}", d.allowed);
            }
            v => panic!("{v}"),
        }
    }

    #[test]
    fn bad_parameters_are_errors() {
        let mut p = paper_phase1();
        p.step = 0.0;
        assert!(matches!(
            fly(&p, &ReachOnly),
            Err(FlightError::Parameter(_))
        ));
        let mut p = paper_phase1();
        p.phases[0].initial = Some(vec![Point::new(60.0, 0.0), Point::new(1.0, 1.0)]);
        assert!(matches!(
            fly(&p, &ReachOnly),
            Err(FlightError::OutsideHorizon { follower: 1, .. })
        ));
    }
}
