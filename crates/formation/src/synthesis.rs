//! The synthesized design (DESIGN.md section 4, "Beyond the paper"): a supervisor of the whole
//! team synthesized on the refined closed loop's plant by the engine (`checker::synthesis`)
//! for "no collision pair, every follower reaches ring 1, no circling outside the formation".
//!
//! - **The plant** is [`AnyClosedLoop::plant`]: the refined plants `G_k` and the geometry
//!   monitors with their urgent alarms and `Clr` events, without the modules `K_Fk` and
//!   without any pair supervisor.
//! - **Control**: commands, `C0`, stop requests and releases are controllable; detections,
//!   alarms and `Clr` are not. Stop requests are urgent as in every closed loop of this
//!   project: where the supervisor enables one, no detection occurs (the priority rule of
//!   DESIGN.md section 4, applied after the supervisor's choice).
//! - **Specification**: the bad states are the collision pairs; the marked states are those
//!   of the formation (every follower in ring 1 and not moving).
//! - **Progress** is part of the problem through a rank (`checker::synthesis`, the attractor
//!   of the formation): the supervisor enables exactly the controllable events that strictly
//!   lower the rank, and in the formation only `C0` (the team hovers; see
//!   `checker::synthesis::convergent_rule`), so every obligation-6 property holds by
//!   construction, and the engine
//!   checks them again on the supervised closed loop. The initial tuples without a rank are
//!   those from which *no* supervisor over this plant avoids collisions and reaches the
//!   formation: they are excluded, and reported.
//!
//! The supremal controllable nonblocking supervisor (Wonham's `supcon`, the standard fixpoint)
//! is computed alongside and reported: it is larger, but nonblocking alone allows circling.

/// The label classes, the rule the synthesized supervisor flies, and the rank of no state, for
/// crate `certify` (which depends on this crate, not on `checker`).
pub use checker::synthesis::{Class, Controls, NO_RANK, convergent_rule};
use checker::synthesis::{Supervised, Supervisor, Synthesis, synthesize};
use checker::{Config, Packed, Wide};

use crate::closedloop::Tuples;
use crate::closedloop::{AnyClosedLoop, ClosedLoop};
use crate::error::FormationError;
use crate::geometry::Geometry;
use crate::partition::Region;

/// The synthesized design on one geometry: the plant and the synthesis over its states.
pub struct Synthesized<S: Packed> {
    plant: ClosedLoop<S>,
    synthesis: Synthesis<S>,
}

impl<S: Packed> std::fmt::Debug for Synthesized<S> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Synthesized")
            .field("plant", &self.plant)
            .field("synthesis", &self.synthesis)
            .finish()
    }
}

/// [`Synthesized`] over the narrowest packed state of its plant.
pub type AnySynthesized = crate::closedloop::ByWidth<
    Synthesized<u64>,
    Synthesized<Wide<2>>,
    Synthesized<Wide<3>>,
    Synthesized<Wide<4>>,
>;

/// The classes of the plant's events: stops urgent, detections preempted, the other events by
/// their controllable flag.
pub fn controls<S: Packed>(plant: &ClosedLoop<S>) -> Controls {
    let names = plant.names();
    let n = names.followers();
    let a = plant.alphabet();
    let stops: Vec<String> = (0..n)
        .flat_map(|h| (0..n).filter(move |&o| o != h).map(move |o| (h, o)))
        .map(|(h, o)| names.stop(h, o))
        .collect();
    let detections: Vec<String> = (0..n)
        .flat_map(|k| {
            plant
                .geometry()
                .partition()
                .regions()
                .map(move |r| names.detection(k, r))
        })
        .collect();
    let mut c = Controls::new(a.len());
    for e in a.ids() {
        let name = a.name(e);
        let class = if stops.iter().any(|s| s == name) {
            Class::Urgent
        } else if detections.iter().any(|d| d == name) {
            Class::Preempted
        } else if a.is_controllable(e) {
            Class::Controllable
        } else {
            Class::Uncontrollable
        };
        c.set(e.as_u32(), class);
    }
    c
}

/// The label of the first of the plant's transitions `offered` (from one state) that carries
/// an uncontrollable event and is missing from `kept`, the supervised closed loop's transitions
/// from that state; a detection counts as uncontrollable unless a stop is kept (the priority
/// rule preempts it then, not the supervisor). What `closed-loop-controllable` asks of the
/// synthesized design, in the engine and in crate `certify`.
pub fn dropped_uncontrollable<S: PartialEq>(
    controls: &Controls,
    offered: &[(u32, S)],
    kept: &[(u32, S)],
) -> Option<u32> {
    let stop = kept
        .iter()
        .any(|&(l, _)| controls.class(l) == Class::Urgent);
    offered
        .iter()
        .find(|(l, t)| {
            let uncontrollable = match controls.class(*l) {
                Class::Uncontrollable => true,
                Class::Preempted => !stop,
                Class::Controllable | Class::Urgent => false,
            };
            uncontrollable && !kept.iter().any(|(m, u)| m == l && u == t)
        })
        .map(|&(l, _)| l)
}

/// Synthesizes the team's supervisor on geometry `g`, from the initial tuples `initial`, with
/// the engine's limits `config` (an exploration cut short leaves
/// [`checker::synthesis::Synthesis::incomplete`] set).
pub fn synthesize_on(
    g: Geometry,
    initial: &Tuples,
    config: &Config,
) -> Result<AnySynthesized, FormationError> {
    fn run<S: Packed>(
        plant: ClosedLoop<S>,
        config: &Config,
    ) -> Result<Synthesized<S>, FormationError> {
        let c = controls(&plant);
        let synthesis = synthesize(&plant, c, |s| plant.collision(s).is_some(), config)?;
        Ok(Synthesized { plant, synthesis })
    }
    Ok(crate::map_width!(AnyClosedLoop::plant(g, initial)?, p => run(p, config)?))
}

impl<S: Packed> Synthesized<S> {
    /// The plant (the closed loop without supervisors).
    pub fn plant(&self) -> &ClosedLoop<S> {
        &self.plant
    }

    /// The synthesis: both supervisors, ranks and figures.
    pub fn synthesis(&self) -> &Synthesis<S> {
        &self.synthesis
    }

    /// The closed loop under the synthesized (convergent) supervisor, from the initial tuples
    /// it does not exclude: what obligation 6 checks.
    pub fn closed_loop(&self) -> Supervised<'_, ClosedLoop<S>> {
        Supervised::new(&self.plant, &self.synthesis, Supervisor::Convergent)
    }

    /// The closed loop under the supremal controllable nonblocking supervisor.
    pub fn supremal_closed_loop(&self) -> Supervised<'_, ClosedLoop<S>> {
        Supervised::new(&self.plant, &self.synthesis, Supervisor::Supremal)
    }

    /// The initial tuples of regions from which `which` does not exist, in increasing order
    /// of their packed states.
    pub fn excluded(&self, which: Supervisor) -> Vec<Vec<Region>> {
        self.synthesis
            .excluded(which)
            .into_iter()
            .map(|s| {
                self.plant
                    .positions(s)
                    .into_iter()
                    .map(|(r, _)| r)
                    .collect()
            })
            .collect()
    }
}

/// How permissive a closed loop is: its reachable states and transitions, and the commands
/// (the move commands and `C0` of every follower) it enables per state on average.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Permissiveness {
    /// Reachable states.
    pub states: u64,
    /// Transitions.
    pub transitions: u64,
    /// Command transitions per reachable state.
    pub commands_per_state: f64,
}

/// A model whose successors count the command transitions they return (each state is expanded
/// once by a plain exploration, so the count is exact).
struct Counting<'a, M: checker::Model> {
    model: &'a M,
    command: Vec<bool>,
    count: std::sync::atomic::AtomicU64,
}

impl<M: checker::Model> checker::Model for Counting<'_, M> {
    type State = M::State;

    fn init_states(&self, out: &mut Vec<M::State>) {
        self.model.init_states(out);
    }

    fn successors(&self, state: M::State, out: &mut Vec<(u32, M::State)>) {
        let from = out.len();
        self.model.successors(state, out);
        let c = out[from..]
            .iter()
            .filter(|&&(l, _)| self.command.get(l as usize).copied().unwrap_or(false))
            .count();
        self.count
            .fetch_add(c as u64, std::sync::atomic::Ordering::Relaxed);
    }

    fn index_space(&self) -> Option<u64> {
        self.model.index_space()
    }
}

/// The [`Permissiveness`] of `model`, a closed loop over the alphabet `alphabet` of followers
/// named by `names` (explored once more, with `config`'s limits; `None` when that exploration
/// is cut short).
pub fn permissiveness<M: checker::Model>(
    model: &M,
    alphabet: &des::Alphabet,
    names: &crate::models::Names,
    config: &Config,
) -> Result<Option<Permissiveness>, FormationError> {
    let commands: Vec<String> = (0..names.followers())
        .flat_map(|k| {
            crate::partition::Direction::ALL
                .iter()
                .map(move |&d| names.command(k, d))
                .chain(std::iter::once(names.hover(k)))
        })
        .collect();
    let command = alphabet
        .ids()
        .map(|e| commands.iter().any(|c| c == alphabet.name(e)))
        .collect();
    let counting = Counting {
        model,
        command,
        count: std::sync::atomic::AtomicU64::new(0),
    };
    let r = checker::Checker::new(&counting)
        .config(config.clone())
        .run()?;
    if r.incomplete.is_some() {
        return Ok(None);
    }
    let commands = counting.count.load(std::sync::atomic::Ordering::Relaxed);
    Ok(Some(Permissiveness {
        states: r.stats.states,
        transitions: r.stats.transitions,
        commands_per_state: commands as f64 / r.stats.states.max(1) as f64,
    }))
}

impl<S: Packed> Synthesized<S> {
    /// The invariant "this state of `other` (a closed loop of another design on the same
    /// geometry) projects to a plant state outside the synthesized supervisor's domain": a
    /// reachable such state is a state from which the other design does something no
    /// converging, collision-free supervisor can, so either it fails obligation 6 there or
    /// one of the two is wrong.
    pub fn outside<'a, T: Packed>(&'a self, other: &'a ClosedLoop<T>) -> checker::Invariant<'a, T> {
        checker::Invariant::new("inside the synthesized domain", move |t| {
            let mut tuple = Vec::new();
            other.plant_part(t, &mut tuple);
            match self.plant.composition().encode(&tuple) {
                Ok(s) => self.synthesis.rank(s) == checker::synthesis::NO_RANK,
                Err(_) => true,
            }
        })
    }
}
