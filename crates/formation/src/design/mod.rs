//! The supervisor designs `verify` checks and `simulate` flies, as the trait [`Design`]: what a
//! design is to the rest of the tool, with one file per design ([`paper`], [`corrected`],
//! [`synthesized`]).
//!
//! A design says
//! - which of the rows every design shares it takes ([`Design::shared_rows`]: the synthesized
//!   design has no modules `K_Fk` and decides obligation 6 on its own supervised loop);
//! - its name ([`Design::name`]) and its supervisor's symbol in notes ([`Design::supervisor`]);
//! - how its refined closed loop (DESIGN.md section 4) is built on a geometry, as a whole loop
//!   ([`Design::closed_loop`], [`Design::narrow_closed_loop`]): nothing here assumes that a
//!   design is a list of pair supervisors, so a supervisor that reads the whole team's state
//!   fits as well;
//! - which rows of DESIGN.md section 5 it decides itself and how ([`Design::own_rows`],
//!   [`Design::rows`], [`Design::decided_on_closed_loop`]): the rows every design shares
//!   (obligations 1, 6 and 7) are run by [`crate::obligations`];
//! - what the simulator flies for it: each follower's local supervisor
//!   ([`Design::local_supervisors`]);
//! - when it is pairwise (the paper's and the corrected designs are), its supervisor of every
//!   pair ([`Design::pair_supervisors`], for the Promela export and the tests).
//!
//! Scenario files name designs by [`DesignName`], the one place that lists the built-in ones;
//! a scenario's `[design.NAME]` tables add designs from automaton files ([`mod@file`], run as
//! [`paper::Paper::from_files`]), resolved by [`crate::scenario::Scenario::design`].

pub mod corrected;
pub mod file;
pub mod paper;
pub mod synthesized;

use std::sync::Arc;

use des::{Automaton, Verdict};
use serde::{Deserialize, Serialize};

use crate::closedloop::Tuples;
use crate::closedloop::{
    AnyClosedLoop, AnyDecentralized, ClosedLoop, FollowerModule, PairSupervisor,
};
use crate::error::FormationError;
use crate::geometry::Geometry;
use crate::models::Names;
use crate::obligation::Obligation;
use crate::partition::{Partition, Region};
use crate::witness::{Conditions, Witness};

/// A supervisor design: its closed loop, its own rows and its local supervisors (see the
/// module documentation).
pub trait Design: Sync {
    /// The design's name in scenario files and reports (`paper`, `corrected`, or a file
    /// design's).
    fn name(&self) -> &str;

    /// The collision-avoidance supervisor's symbol in the rows' notes (`K_C`, `K_C'`).
    fn supervisor(&self) -> &'static str;

    /// The refined closed loop of the design on `geometry`, started from every tuple of
    /// regions in `initial`, over the narrowest packed state that holds it (obligation 6 runs
    /// on it). By default the closed loop of its pair supervisors and follower modules
    /// ([`Design::pair_supervisors`], [`Design::follower_modules`]); a design that is not
    /// pairwise builds its own.
    fn closed_loop(
        &self,
        geometry: Geometry,
        initial: &Tuples,
    ) -> Result<AnyClosedLoop, FormationError> {
        let (modules, sups) = self.pairwise(&geometry)?;
        AnyClosedLoop::with_modules(geometry, modules, sups, initial)
    }

    /// [`Design::closed_loop`] over `u64` states, an error when it needs more than 64 bits
    /// (what the lockstep of obligation 5 and the simulator's replay run on).
    fn narrow_closed_loop(
        &self,
        geometry: Geometry,
        initial: &Tuples,
    ) -> Result<ClosedLoop, FormationError> {
        let (modules, sups) = self.pairwise(&geometry)?;
        ClosedLoop::with_modules(geometry, modules, sups, initial)
    }

    /// The design's verified closed loop from the one tuple of regions `initial`, stepped by
    /// event name: what the simulator replays a flight's trace on. By default
    /// [`Design::narrow_closed_loop`] from that tuple.
    fn replay(
        &self,
        geometry: Geometry,
        initial: &[Region],
    ) -> Result<Box<dyn Replayed>, FormationError> {
        let model = self.narrow_closed_loop(geometry, &Tuples::from(vec![initial.to_vec()]))?;
        let state = *model.initial_states().first().ok_or_else(|| {
            FormationError::Parameter("the closed loop has no initial state".into())
        })?;
        Ok(Box::new(ModelReplay { model, state }))
    }

    /// The decentralized closed loop that obligation 5 flies in lockstep with `central` (the
    /// design's [`Design::narrow_closed_loop`]), from the same initial tuples, when the
    /// design's obligation 5 flies one: the certificate of obligation 5 is a relation over the
    /// two (issue 15, `docs/certificates.md`). `None` by default.
    fn decentralized(
        &self,
        _central: &ClosedLoop,
    ) -> Option<Result<AnyDecentralized, FormationError>> {
        None
    }

    /// The certificate of obligation 3 on `geometry` (formation `formation` of the scenario
    /// file `source`: its path and bytes), when the design's obligation 3 is decided by a
    /// search whose relation can be certified (issue 15; the corrected design's direct test,
    /// [`crate::certificate::write_decomposable`]). `None` by default.
    fn decomposable_certificate(
        &self,
        _geometry: &Geometry,
        _source: (&str, &[u8]),
        _formation: &str,
        _config: &checker::Config,
    ) -> Option<Result<Vec<u8>, FormationError>> {
        None
    }

    /// The design as one supervisor per pair of followers, when it is one (`None` by default:
    /// a design need not be pairwise). The default closed loops, the Promela export and tests
    /// build closed loops from them.
    fn pair_supervisors(&self, _geometry: &Geometry) -> Option<Vec<PairSupervisor>> {
        None
    }

    /// The module of every follower in the closed loop, when it is not the paper's `K_Fk`
    /// (`None` by default).
    fn follower_modules(&self, _names: &Names, _p: &Partition) -> Option<Vec<FollowerModule>> {
        None
    }

    /// The follower modules and pair supervisors of a pairwise design, an error for a design
    /// that is not pairwise.
    fn pairwise(
        &self,
        geometry: &Geometry,
    ) -> Result<(Option<Vec<FollowerModule>>, Vec<PairSupervisor>), FormationError> {
        let sups = self.pair_supervisors(geometry).ok_or_else(|| {
            FormationError::Parameter(format!(
                "design '{}' is not pairwise and builds no closed loop of pair supervisors",
                self.name()
            ))
        })?;
        let names = Names::new(geometry.followers());
        Ok((self.follower_modules(&names, geometry.partition()), sups))
    }

    /// The obligations [`Design::rows`] decides: it is run when one of them is wanted.
    fn own_rows(&self) -> &'static [Obligation];

    /// Follower `k`'s module `K_Fk` over `E_k`, started as for a follower in ring 1
    /// (`in_ring1`) or not: what obligation 1 checks (the paper's by default,
    /// [`crate::models::reach_keep`]).
    fn module(&self, names: &Names, k: usize, p: &Partition, in_ring1: bool) -> Automaton {
        crate::models::reach_keep(names, k, p, in_ring1)
    }

    /// Whether [`Design::module`] is the design's own rather than the paper's `K_Fk`
    /// (obligation 1 is then checked for it instead of copied from another design).
    fn own_module(&self) -> bool {
        false
    }

    /// The rows every design shares that [`crate::obligations`] runs for this one: obligation
    /// 1 on its modules `K_Fk`, the closed-loop rows of obligation 6 on
    /// [`Design::closed_loop`], obligation 7 (all of them by default, [`SHARED_ROWS`]).
    fn shared_rows(&self) -> &'static [Obligation] {
        &SHARED_ROWS
    }

    /// The design's own rows (those of [`Design::own_rows`] that `input` wants).
    fn rows(&self, input: &Input) -> Result<Vec<Finding>, FormationError>;

    /// The rows the design decides on the closed-loop rows of obligation 6, found by the same
    /// exploration (none by default).
    fn decided_on_closed_loop(&self) -> &'static [Alias] {
        &[]
    }

    /// Each follower's local supervisor for a flight of two followers that begin in `initial`
    /// (what the simulator runs, crate `sim`).
    fn local_supervisors(
        &self,
        geometry: &Geometry,
        initial: &[Region],
    ) -> Result<Vec<Local>, FormationError>;
}

/// The rows every design shares (see [`Design::shared_rows`]).
pub const SHARED_ROWS: [Obligation; 7] = [
    Obligation::KfControllable,
    Obligation::CollisionFree,
    Obligation::DeadlockFree,
    Obligation::Nonblocking,
    Obligation::Convergence,
    Obligation::ClosedLoopControllable,
    Obligation::VertexConditions,
];

/// The designs a scenario can name: the built-in ones, in the order reports list them, and
/// the scenario's designs from files (`[design.NAME]`), by name.
#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum DesignName {
    /// The paper's supervisors `A_Fk`, `A_C` as DESIGN.md section 4 reconstructs them
    /// ([`paper`]).
    Paper,
    /// The corrected collision avoidance of this project ([`corrected`]).
    Corrected,
    /// The team supervisor synthesized by the engine ([`synthesized`]).
    Synthesized,
    /// A design from automaton files, by its name in the scenario's `[design.NAME]` table
    /// ([`mod@file`]).
    File(Arc<str>),
}

impl DesignName {
    /// Every built-in design, in order.
    pub const ALL: [DesignName; 3] = [
        DesignName::Paper,
        DesignName::Corrected,
        DesignName::Synthesized,
    ];

    /// The built-in design (`None` for a design from files, which the scenario resolves:
    /// [`crate::scenario::Scenario::design`]).
    pub fn builtin(&self) -> Option<&'static dyn Design> {
        match self {
            DesignName::Paper => Some(&paper::PAPER),
            DesignName::Corrected => Some(&corrected::Corrected),
            DesignName::Synthesized => Some(&synthesized::Synthesized),
            DesignName::File(_) => None,
        }
    }

    /// The design's name in scenario files and reports: `paper`, `corrected`, `synthesized`
    /// or the file design's.
    pub fn word(&self) -> &str {
        match self {
            DesignName::Paper => "paper",
            DesignName::Corrected => "corrected",
            DesignName::Synthesized => "synthesized",
            DesignName::File(name) => name,
        }
    }

    /// The design named `word`: a built-in one, else a design from files of that name.
    pub fn from_word(word: &str) -> Self {
        DesignName::ALL
            .into_iter()
            .find(|d| d.word() == word)
            .unwrap_or_else(|| DesignName::File(word.into()))
    }
}

impl std::fmt::Display for DesignName {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.word())
    }
}

impl Serialize for DesignName {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.word())
    }
}

impl<'de> Deserialize<'de> for DesignName {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let word = String::deserialize(d)?;
        Ok(DesignName::from_word(&word))
    }
}

/// What a design's own rows are decided on: the scenario's partition and formations, and the
/// run's options.
pub struct Input<'a> {
    /// The scenario's partition.
    pub partition: Partition,
    /// The event names of the scenario's followers.
    pub names: Names,
    /// Each formation's name and geometry, in the scenario's order.
    pub formations: Vec<(String, Geometry)>,
    /// Worker threads of the parallel searches (0: one per core).
    pub threads: usize,
    /// State budget of every exploration (verdict unknown beyond it).
    pub max_states: Option<u64>,
    /// Only these obligations (all when empty).
    pub only: &'a [Obligation],
}

impl Input<'_> {
    /// Whether the run wants the row of `obligation`.
    pub fn wanted(&self, obligation: Obligation) -> bool {
        self.only.is_empty() || self.only.contains(&obligation)
    }

    /// The worker pool of the searches that run in parallel, with the requested threads.
    pub fn pool(&self) -> Result<rayon::ThreadPool, FormationError> {
        rayon::ThreadPoolBuilder::new()
            .num_threads(self.threads)
            .build()
            .map_err(|e| FormationError::ThreadPool {
                threads: self.threads,
                source: std::sync::Arc::new(e),
            })
    }
}

/// One row as a design (or a shared obligation) decides it; the report adds the design, the
/// obligation's number and the scenario's expectation.
#[derive(Clone, Debug)]
pub struct Finding {
    /// The obligation.
    pub obligation: Obligation,
    /// The formation, for rows that depend on the geometry.
    pub formation: Option<String>,
    /// The verdict with its witness or reason.
    pub verdict: Verdict<Witness>,
    /// States explored.
    pub states: u64,
    /// Transitions explored.
    pub transitions: u64,
    /// Wall-clock seconds.
    pub seconds: f64,
    /// What exactly was checked.
    pub note: String,
    /// The conditions the verdict rests on, when decided one by one.
    pub conditions: Option<Conditions>,
}

impl Finding {
    /// A row without conditions.
    pub fn new(
        obligation: Obligation,
        formation: Option<&str>,
        verdict: Verdict<Witness>,
        (states, transitions): (u64, u64),
        seconds: f64,
        note: String,
    ) -> Self {
        Self {
            obligation,
            formation: formation.map(str::to_string),
            verdict,
            states,
            transitions,
            seconds,
            note,
            conditions: None,
        }
    }
}

/// A row a design decides on one of the closed-loop rows of obligation 6: the verdict, counts
/// and time of `closed_loop`, reported as `row` with `note`.
#[derive(Clone, Copy, Debug)]
pub struct Alias {
    /// The closed-loop row whose verdict is taken.
    pub closed_loop: Obligation,
    /// The row reported.
    pub row: Obligation,
    /// The row's note.
    pub note: &'static str,
}

/// A follower's local supervisor, as the simulator runs it: automata run in synchrony (its own
/// plant, its module, and for some designs its local collision supervisor), and, for a design
/// whose local supervisor is not an automaton, a [`LocalRule`].
pub struct Local {
    /// The automata, run in synchrony over their own events.
    pub automata: Vec<Automaton>,
    /// The rest of the local supervisor, when it is not an automaton.
    pub rule: Option<Box<dyn LocalRule>>,
}

/// The part of a follower's local supervisor that is not an automaton: a state machine over
/// the events it observes (besides the automata's).
pub trait LocalRule {
    /// Whether the rule observes `event`.
    fn observes(&self, event: &str) -> bool;
    /// Whether the rule permits `event` now (every event it does not observe is permitted).
    fn permits(&self, event: &str) -> bool;
    /// Follows `event`, permitted, which every automaton that knows it enables.
    fn step(&mut self, event: &str);
    /// The rule's name in messages (what refuses an event).
    fn name(&self) -> String;
}

/// A verified closed loop replayed event by event from one state (see [`Design::replay`]).
pub trait Replayed {
    /// Executes `event` if the closed loop allows it now; whether it did.
    fn step(&mut self, event: &str) -> bool;
    /// The events the closed loop allows now, by name, sorted.
    fn enabled(&self) -> Vec<String>;
}

/// Any deterministic model over `u64` states with named labels, replayed from `state`.
pub struct ModelReplay<M: checker::Model<State = u64>> {
    /// The model.
    pub model: M,
    /// The current state.
    pub state: u64,
}

impl<M: checker::Model<State = u64>> Replayed for ModelReplay<M> {
    fn step(&mut self, event: &str) -> bool {
        let mut out = Vec::new();
        self.model.successors(self.state, &mut out);
        match out
            .iter()
            .find(|&&(l, _)| self.model.label_name(l) == event)
        {
            Some(&(_, next)) => {
                self.state = next;
                true
            }
            None => false,
        }
    }

    fn enabled(&self) -> Vec<String> {
        let mut out = Vec::new();
        self.model.successors(self.state, &mut out);
        let mut names: Vec<String> = out.iter().map(|&(l, _)| self.model.label_name(l)).collect();
        names.sort();
        names.dedup();
        names
    }
}

/// The pairs `k < l` of `n` followers, in lexicographic order (the order of every per-pair
/// list: supervisors, monitors, rows' notes, certificates).
pub fn pairs(n: usize) -> Vec<(usize, usize)> {
    (0..n)
        .flat_map(|k| (k + 1..n).map(move |l| (k, l)))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_design_is_named_as_its_file_says() {
        let names: Vec<&str> = DesignName::ALL.iter().map(|d| d.word()).collect();
        assert_eq!(names, ["paper", "corrected", "synthesized"]);
        for d in DesignName::ALL {
            assert_eq!(d.builtin().map(|b| b.name()), Some(d.word()));
        }
        assert_eq!(
            DesignName::from_word("mine"),
            DesignName::File("mine".into())
        );
        for d in DesignName::ALL {
            let text = format!("d = \"{}\"", d.word());
            #[derive(Deserialize)]
            struct T {
                d: DesignName,
            }
            assert_eq!(toml::from_str::<T>(&text).unwrap().d, d);
        }
    }
}
