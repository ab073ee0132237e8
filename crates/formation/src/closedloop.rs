//! The refined closed loop of DESIGN.md section 4, as a [`checker::Composition`]: the refined
//! plants `G_k`, the modules `K_Fk`, the collision avoidance of every pair (centralized `K_C`,
//! its local supervisors `P_k(K_C)`, or the corrected design) and the geometry monitor of
//! every pair, explored by the engine's own packing, successor loop, visited sets and backward
//! searches.
//!
//! The components, in this order (a state is their tuple; [`ClosedLoop::positions`] and the
//! counterexamples read it):
//! 1. the plants `G_1 .. G_N` (automata, role plant);
//! 2. the modules `K_F1 .. K_FN` (automata, role supervisor);
//! 3. for each pair `k < l` in lexicographic order: its monitor (`monitor::Monitor`, a Rust
//!    component, role plant), then its supervisor: `K_C` (one automaton), `P_k(K_C)` and
//!    `P_l(K_C)` (two automata), or `K_C'` (`corrected::CorrectedSupervisor`, a Rust
//!    component reading both followers' regions).
//!
//! Two rules of the closed loop are *urgency* (DESIGN.md section 4, `SOUNDNESS.md`):
//! - the monitor's alarms and `Clr` events are urgent: while one is pending anywhere, no
//!   detection occurs (every monitor takes part in every detection and refuses it then);
//! - stop requests are urgent too: while a stop request is enabled, no detection occurs (the
//!   supervisor reacts before the next crossing completes), the composition's priority rule
//!   ([`checker::CompositionBuilder::priority`]).
//!
//! Obligation 5 compares two such compositions in lockstep ([`checker::lockstep`]): the
//! decentralized one replaces each pair supervisor by its local supervisors
//! (`local::LocalSupervisor` for the corrected design).

mod corrected;
mod local;
pub(crate) mod monitor;
mod tuples;

use std::sync::Arc;

use checker::lockstep::Lockstep;
use checker::{CheckError, Composition, CompositionBuilder, Model, Role};
use des::{Automaton, EventId, StateId, Verdict};
use rayon::prelude::*;

use crate::corrected::Plan;
use crate::error::FormationError;
use crate::geometry::Geometry;
use crate::models::{Mode, Names, RefinedLayout, mode_name};
use crate::partition::{Partition, Region};
use crate::split::{PairAlphabet, Sharing};
use checker::lockstep::{lockstep as run_lockstep, lockstep_embedded};

pub use checker::lockstep::Difference;
/// The packed state types of closed loops (`u64`, and [`Wide`] for wider ones), for code that
/// reads closed loops' states without depending on crate `checker` (crate `certify`).
pub use checker::{Packed, Wide};
pub use local::Decentralized;
pub use tuples::Tuples;

/// The collision-avoidance supervision of one pair.
#[derive(Clone, Debug)]
pub enum PairSupervisor {
    /// One automaton over both followers' events (the paper's `A_C`, or a broken variant).
    Centralized(Automaton),
    /// The local supervisors `P_k(A_C)`, `P_l(A_C)` (deterministic ones).
    Decentralized(Box<(Automaton, Automaton)>),
    /// The corrected design of [`crate::corrected`], centralized: one supervisor reading both
    /// followers' regions (its local supervisors are flown by [`lockstep_locals`]).
    Corrected(Plan),
    /// No supervisor of the pair's own: the pair is supervised by a supervisor of the whole
    /// team, applied outside the composition ([`crate::synthesis`]). A closed loop whose pairs
    /// are all `Team` is the *plant* of synthesis: the plants `G_k` and the monitors, without
    /// the modules `K_Fk` and without the priority of stop requests (the supervisor's
    /// choice decides which stops are enabled, so the priority is applied after it:
    /// `checker::synthesis`). See [`AnyClosedLoop::plant`].
    Team,
}

/// A follower's module `K_Fk` in the closed loop: the automaton over `E_k` and the states it
/// starts in for a follower outside ring 1 and in ring 1 ([`FollowerModule::paper`]: the
/// paper's `K_Fk`, in `out` or `in`).
#[derive(Clone, Debug)]
pub struct FollowerModule {
    /// The module.
    pub automaton: Automaton,
    /// Its state for a follower that starts outside ring 1, and in ring 1.
    pub start: [StateId; 2],
}

impl FollowerModule {
    /// The paper's `K_Fk` ([`crate::models::reach_keep`]), starting in `out` or `in`.
    pub fn paper(names: &Names, k: usize, p: &Partition) -> Self {
        // `K_F` state 0 is `out`, 2 is `in` (models::KF_STATES).
        Self {
            automaton: crate::models::reach_keep(names, k, p, false),
            start: [StateId::new(0), StateId::new(2)],
        }
    }

    /// The module started as for a follower in ring 1 (`in_ring1`) or not.
    pub fn started(&self, in_ring1: bool) -> Automaton {
        self.automaton
            .with_initial(&[self.start[usize::from(in_ring1)]])
    }
}

/// What a pair's supervisor components are.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum PairKind {
    /// Automata (one or two).
    Automata(usize),
    /// The corrected design's one component.
    Corrected,
}

/// The refined closed loop of one design on one geometry, over packed states `S` (`u64`, or
/// a [`checker::Wide`] when the tuple does not fit 64 bits: four followers and more;
/// [`AnyClosedLoop`] picks the narrowest).
pub struct ClosedLoop<S: Packed = u64> {
    geometry: Arc<Geometry>,
    names: Names,
    layouts: Vec<RefinedLayout>,
    composition: Composition<S>,
    /// Per pair `(k, l)`: the component index of its monitor and what its supervisor is.
    pairs: Vec<((usize, usize), usize, PairKind)>,
    /// What the closed loop was built from (for [`lockstep_locals`]).
    supervisors: Vec<PairSupervisor>,
    /// The initial tuples of regions (shared with the tuples it was built from).
    initial: Tuples,
    hover: Vec<u32>,
    /// Whether the modules `K_Fk` are components (all but the plant of synthesis).
    modules: bool,
    /// Each module's start outside ring 1 and in ring 1 (empty without modules).
    module_starts: Vec<[u32; 2]>,
    /// Per pair of `pairs`, in its order: the collision pairs of regions, one bit at
    /// `ik * regions + il` (the invariant reads them instead of the distance tables).
    collides: Vec<bitvec::vec::BitVec>,
    /// The region index of every plant state ([`RefinedLayout::region_table`], the same for
    /// every follower), which the collision invariant reads.
    region_of: Vec<u32>,
}

impl<S: Packed> std::fmt::Debug for ClosedLoop<S> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ClosedLoop")
            .field("followers", &self.geometry.followers())
            .field("components", &self.composition.len())
            .field("initial", &self.initial_states().len())
            .finish()
    }
}

impl ClosedLoop {
    /// The closed loop of `G_k || K_Fk` for every follower, the given pair supervisors (one per
    /// pair `k < l`, in lexicographic order) and the monitors, started from every tuple of
    /// regions in `initial` (each follower idle, `K_Fk` in `in` or `out` by ring), over `u64`
    /// states (an error when the tuple needs more than 64 bits: see [`AnyClosedLoop`]).
    pub fn new(
        geometry: Geometry,
        pair_supervisors: Vec<PairSupervisor>,
        initial: &Tuples,
    ) -> Result<Self, FormationError> {
        Self::with_modules(geometry, None, pair_supervisors, initial)
    }

    /// [`ClosedLoop::new`] with the given module of every follower in place of the paper's
    /// `K_Fk` (`None`: the paper's).
    pub fn with_modules(
        geometry: Geometry,
        modules: Option<Vec<FollowerModule>>,
        pair_supervisors: Vec<PairSupervisor>,
        initial: &Tuples,
    ) -> Result<Self, FormationError> {
        Self::build(Arc::new(geometry), modules, pair_supervisors, initial, true)
    }

    /// The closed loop over `u64` states; unless `decides`, the corrected pair supervisors
    /// leave the commands to the local supervisors of [`local::Decentralized`] (they still
    /// refuse stops and track alarms).
    fn build(
        geometry: Arc<Geometry>,
        modules: Option<Vec<FollowerModule>>,
        supervisors: Vec<PairSupervisor>,
        initial: &Tuples,
        decides: bool,
    ) -> Result<Self, FormationError> {
        Assembly::new(geometry, modules, supervisors, initial, decides)?.finish()
    }
}

/// One value per packed-state width: the narrowest of `u64`, [`Wide<2>`], [`Wide<3>`] and
/// [`Wide<4>`] that holds a model's tuple picks the variant. The closed loop, its decentralized
/// twin and the synthesized supervisor are each one of these ([`AnyClosedLoop`],
/// [`AnyDecentralized`], `synthesis::AnySynthesized`); [`with_width!`](crate::with_width) runs
/// code on the value inside, [`map_width!`](crate::map_width) maps it to the same width.
#[derive(Debug)]
pub enum ByWidth<N, W2, W3, W4> {
    /// One word.
    Narrow(N),
    /// Two words.
    Wide2(W2),
    /// Three words.
    Wide3(W3),
    /// Four words.
    Wide4(W4),
}

/// Runs `$body` with `$x` bound to the value inside a [`ByWidth`], whatever its width (the body
/// is monomorphized for each).
#[macro_export]
macro_rules! with_width {
    ($any:expr, $x:ident => $body:expr) => {
        match $any {
            $crate::closedloop::ByWidth::Narrow($x) => $body,
            $crate::closedloop::ByWidth::Wide2($x) => $body,
            $crate::closedloop::ByWidth::Wide3($x) => $body,
            $crate::closedloop::ByWidth::Wide4($x) => $body,
        }
    };
}

/// The [`ByWidth`] of the same width holding `$body`, with `$x` bound to the value inside
/// `$any` (a `?` in the body returns from the enclosing function).
#[macro_export]
macro_rules! map_width {
    ($any:expr, $x:ident => $body:expr) => {
        match $any {
            $crate::closedloop::ByWidth::Narrow($x) => $crate::closedloop::ByWidth::Narrow($body),
            $crate::closedloop::ByWidth::Wide2($x) => $crate::closedloop::ByWidth::Wide2($body),
            $crate::closedloop::ByWidth::Wide3($x) => $crate::closedloop::ByWidth::Wide3($body),
            $crate::closedloop::ByWidth::Wide4($x) => $crate::closedloop::ByWidth::Wide4($body),
        }
    };
}

/// The closed loop over the narrowest packed state that holds its tuple: `u64` wherever it
/// fits (so every count, verdict and witness is the one of [`ClosedLoop::new`]), else 2, 3 or
/// 4 words ([`CheckError::StateTooWide`] beyond).
pub type AnyClosedLoop =
    ByWidth<ClosedLoop<u64>, ClosedLoop<Wide<2>>, ClosedLoop<Wide<3>>, ClosedLoop<Wide<4>>>;

/// [`Decentralized`] over the narrowest packed state of its closed loop (the paper design's
/// observer projections make the flown closed loop wider than the centralized one: 14-state
/// local supervisors for three followers).
pub type AnyDecentralized = ByWidth<
    Decentralized<u64>,
    Decentralized<Wide<2>>,
    Decentralized<Wide<3>>,
    Decentralized<Wide<4>>,
>;

impl AnyDecentralized {
    /// The closed loop `any`, whose collision supervisors are already the local ones, flown as
    /// it is ([`Decentralized::of_closed_loop`]).
    pub fn of_closed_loop(any: AnyClosedLoop) -> Self {
        map_width!(any, c => Decentralized::of_closed_loop(c))
    }

    /// The 64-bit words of its closed loop's packed state.
    pub fn words(&self) -> usize {
        with_width!(self, d => d.closed_loop().composition.words())
    }
}

impl AnyClosedLoop {
    /// The closed loop of [`ClosedLoop::new`], over the narrowest state type that holds it.
    pub fn new(
        geometry: Geometry,
        pair_supervisors: Vec<PairSupervisor>,
        initial: &Tuples,
    ) -> Result<Self, FormationError> {
        Self::with_modules(geometry, None, pair_supervisors, initial)
    }

    /// [`AnyClosedLoop::new`] with the given module of every follower in place of the paper's
    /// `K_Fk` (`None`: the paper's).
    pub fn with_modules(
        geometry: Geometry,
        modules: Option<Vec<FollowerModule>>,
        pair_supervisors: Vec<PairSupervisor>,
        initial: &Tuples,
    ) -> Result<Self, FormationError> {
        let a = Assembly::new(Arc::new(geometry), modules, pair_supervisors, initial, true)?;
        Ok(match a.builder.words()? {
            1 => Self::Narrow(a.finish()?),
            2 => Self::Wide2(a.finish()?),
            3 => Self::Wide3(a.finish()?),
            _ => Self::Wide4(a.finish()?),
        })
    }

    /// The plant of synthesis (the closed loop of [`PairSupervisor::Team`] for every pair) over
    /// the narrowest state type.
    pub fn plant(geometry: Geometry, initial: &Tuples) -> Result<Self, FormationError> {
        let pairs = crate::design::pairs(geometry.followers()).len();
        Self::new(geometry, vec![PairSupervisor::Team; pairs], initial)
    }

    /// The 64-bit words of its packed state.
    pub fn words(&self) -> usize {
        with_width!(self, cl => cl.composition.words())
    }

    /// The number of initial states.
    pub fn initial_count(&self) -> usize {
        with_width!(self, cl => cl.initial_states().len())
    }
}

/// Everything of a closed loop but its packing: the composition's builder and what the
/// closed loop keeps beside it.
struct Assembly {
    geometry: Arc<Geometry>,
    names: Names,
    layouts: Vec<RefinedLayout>,
    builder: CompositionBuilder,
    pairs: Vec<((usize, usize), usize, PairKind)>,
    supervisors: Vec<PairSupervisor>,
    initial: Tuples,
    modules: bool,
    module_starts: Vec<[u32; 2]>,
}

impl Assembly {
    fn new(
        geometry: Arc<Geometry>,
        given: Option<Vec<FollowerModule>>,
        supervisors: Vec<PairSupervisor>,
        initial: &Tuples,
        decides: bool,
    ) -> Result<Self, FormationError> {
        let p = *geometry.partition();
        let n = geometry.followers();
        let names = Names::new(n);
        let pairs_idx = crate::design::pairs(n);
        if supervisors.len() != pairs_idx.len() {
            return Err(FormationError::Parameter(format!(
                "{} pair supervisors given for {} pairs",
                supervisors.len(),
                pairs_idx.len()
            )));
        }
        let layouts: Vec<RefinedLayout> = (0..n).map(|k| RefinedLayout { n, k }).collect();
        let team = supervisors
            .iter()
            .filter(|s| matches!(s, PairSupervisor::Team))
            .count();
        if team != 0 && team != supervisors.len() {
            return Err(FormationError::Parameter(
                "a team supervisor supervises every pair or none".into(),
            ));
        }
        let modules = team == 0 || supervisors.is_empty();
        // The followers' automata side by side.
        let mut automata: Vec<(Automaton, Role)> = (0..n)
            .into_par_iter()
            .map(|k| {
                (
                    crate::models::refined_plant(&names, k, &p, &[]),
                    Role::Plant,
                )
            })
            .collect();
        let followers: Vec<FollowerModule> = match given {
            _ if !modules => Vec::new(),
            None => (0..n)
                .into_par_iter()
                .map(|k| FollowerModule::paper(&names, k, &p))
                .collect(),
            Some(m) if m.len() == n => m,
            Some(m) => {
                return Err(FormationError::Parameter(format!(
                    "{} follower modules given for {n} followers",
                    m.len()
                )));
            }
        };
        let module_starts: Vec<[u32; 2]> = followers
            .iter()
            .map(|m| m.start.map(StateId::as_u32))
            .collect();
        automata.extend(
            followers
                .into_iter()
                .map(|m| (m.automaton, Role::Supervisor)),
        );
        check_controllability_flags(automata.iter().map(|(a, _)| a).chain(
            supervisors.iter().flat_map(|s| match s {
                PairSupervisor::Centralized(a) => vec![a],
                PairSupervisor::Decentralized(ab) => vec![&ab.0, &ab.1],
                PairSupervisor::Corrected(_) | PairSupervisor::Team => vec![],
            }),
        ))?;
        let mut b = automata.into_iter().fold(
            // Bit fields (digits read by shift and mask, not division) on every closed
            // loop: obligation 6's check never takes a bitmap (`obligations::closed_loop`),
            // so the padding of the index space costs it nothing.
            CompositionBuilder::new().bit_fields(0),
            |b, (a, role)| b.automaton(a, role),
        );
        let mut at = if modules { 2 * n } else { n };
        let monitors: Vec<usize> = (0..pairs_idx.len())
            .map(|i| {
                let m = at;
                at += 1 + supervisor_width(&supervisors[i]);
                m
            })
            .collect();
        let mut pairs = Vec::with_capacity(pairs_idx.len());
        for (i, (&(k, l), sup)) in pairs_idx.iter().zip(&supervisors).enumerate() {
            b = b.component(
                Box::new(monitor::Monitor::new(
                    &geometry,
                    &names,
                    (k, l),
                    monitors.clone(),
                )),
                Role::Plant,
            );
            let kind = match sup {
                PairSupervisor::Centralized(a) => {
                    b = b.automaton(a.clone(), Role::Supervisor);
                    PairKind::Automata(1)
                }
                PairSupervisor::Decentralized(ab) => {
                    b = b
                        .automaton(ab.0.clone(), Role::Supervisor)
                        .automaton(ab.1.clone(), Role::Supervisor);
                    PairKind::Automata(2)
                }
                PairSupervisor::Corrected(plan) => {
                    b = b.component(
                        Box::new(corrected::CorrectedSupervisor::new(
                            &geometry,
                            &names,
                            (k, l),
                            plan.clone(),
                            decides,
                        )),
                        Role::Supervisor,
                    );
                    PairKind::Corrected
                }
                PairSupervisor::Team => PairKind::Automata(0),
            };
            pairs.push(((k, l), monitors[i], kind));
        }
        let stops: Vec<String> = pairs_idx
            .iter()
            .flat_map(|&(k, l)| [names.stop(k, l), names.stop(l, k)])
            .collect();
        let detections: Vec<String> = (0..n)
            .flat_map(|k| p.regions().map(move |r| (k, r)))
            .map(|(k, r)| names.detection(k, r))
            .collect();
        if modules {
            b = b.priority(stops, detections);
        }
        let width = if modules { 2 * n } else { n }
            + supervisors
                .iter()
                .map(|s| 1 + supervisor_width(s))
                .sum::<usize>();
        let bad_tuple = || {
            FormationError::Parameter(format!(
                "an initial tuple needs {n} regions of the partition"
            ))
        };
        if !initial.is_empty() && initial.width() != n {
            return Err(bad_tuple());
        }
        // In parallel blocks (32.4 M tuples at the paper's resolution), each tuple into its
        // `width` entries of the flat table.
        const BLOCK: usize = 4096;
        let mut tuples = vec![0u32; initial.len() * width];
        if width > 0 && n > 0 {
            tuples
                .par_chunks_mut(width * BLOCK)
                .zip(initial.flat().par_chunks(n * BLOCK))
                .try_for_each(|(out, block)| {
                    let mut t = Vec::with_capacity(width);
                    for (o, regions) in out.chunks_mut(width).zip(block.chunks(n)) {
                        if regions.iter().any(|r| !p.contains(*r)) {
                            return Err(bad_tuple());
                        }
                        t.clear();
                        initial_tuple(
                            &geometry,
                            &layouts,
                            &supervisors,
                            &pairs,
                            &module_starts,
                            regions,
                            &mut t,
                        )?;
                        if t.len() != width {
                            return Err(FormationError::Parameter(format!(
                                "an initial tuple of {} components for a closed loop of {width}",
                                t.len()
                            )));
                        }
                        o.copy_from_slice(&t);
                    }
                    Ok(())
                })?;
        }
        Ok(Self {
            geometry,
            names,
            layouts,
            builder: b.initial_flat(tuples),
            pairs,
            supervisors,
            initial: initial.clone(),
            modules,
            module_starts,
        })
    }

    /// The closed loop over states `S`.
    fn finish<S: Packed>(self) -> Result<ClosedLoop<S>, FormationError> {
        let composition = self.builder.build_packed::<S>()?;
        let n = self.geometry.followers();
        let hover = (0..n)
            .map(|k| composition.event_ids(&[&self.names.hover(k)]).map(|v| v[0]))
            .collect::<Result<Vec<_>, CheckError>>()?;
        let p = self.geometry.partition();
        let collides = self
            .pairs
            .iter()
            .map(|&((k, l), _, _)| {
                let mut bits = bitvec::vec::BitVec::repeat(false, p.num_regions().pow(2));
                for rk in p.regions() {
                    for rl in p.regions() {
                        if self.geometry.is_collision(k, rk, l, rl) {
                            bits.set(p.index(rk) * p.num_regions() + p.index(rl), true);
                        }
                    }
                }
                bits
            })
            .collect();
        Ok(ClosedLoop {
            collides,
            region_of: self.layouts[0].region_table(p),
            geometry: self.geometry,
            names: self.names,
            layouts: self.layouts,
            composition,
            pairs: self.pairs,
            supervisors: self.supervisors,
            initial: self.initial,
            hover,
            modules: self.modules,
            module_starts: self.module_starts,
        })
    }
}

impl<S: Packed> ClosedLoop<S> {
    /// The closed loop of [`ClosedLoop::new`] over states of type `S` ([`AnyClosedLoop`]
    /// picks the narrowest; a wider one packs the same tuples and explores the same states).
    pub fn new_packed(
        geometry: Geometry,
        pair_supervisors: Vec<PairSupervisor>,
        initial: &Tuples,
    ) -> Result<Self, FormationError> {
        Assembly::new(Arc::new(geometry), None, pair_supervisors, initial, true)?.finish()
    }

    /// The event names.
    pub fn names(&self) -> &Names {
        &self.names
    }

    /// The geometry.
    pub fn geometry(&self) -> &Geometry {
        &self.geometry
    }

    /// The closed loop's alphabet (labels are its event ids).
    pub fn alphabet(&self) -> &des::Alphabet {
        self.composition.alphabet()
    }

    /// The composition the closed loop is.
    pub fn composition(&self) -> &Composition<S> {
        &self.composition
    }

    /// The successors of `state` as (label, state) pairs, as the engine explores them (the
    /// successor function a certificate is checked against, without the checker's `Model`
    /// trait: crate `certify`).
    pub fn step(&self, state: S, out: &mut Vec<(u32, S)>) {
        self.composition.successors(state, out);
    }

    /// The name of the event with `label`.
    pub fn label_name_of(&self, label: u32) -> String {
        <Self as Model>::label_name(self, label)
    }

    /// The state's name in counterexamples (each follower's region and mode, each module's,
    /// monitor's and supervisor's state).
    pub fn describe(&self, state: S) -> String {
        <Self as Model>::state_name(self, state)
    }

    /// Whether `state` is in the formation (every component marked: what nonblocking reaches
    /// and convergence ends in).
    pub fn in_formation(&self, state: S) -> bool {
        self.composition.is_marked(state)
    }

    /// The labels of the hover commands `C0_k` (exempt self-loops for convergence).
    pub fn hover_labels(&self) -> Vec<u32> {
        self.hover.clone()
    }

    /// The initial tuples of regions, one per initial state, in their order (shared, not
    /// copied).
    pub fn initial_tuples(&self) -> Tuples {
        self.initial.clone()
    }

    /// The packed initial states.
    pub fn initial_states(&self) -> &[S] {
        self.composition.initial_states()
    }

    /// The packed state this closed loop starts in from one tuple of regions (each follower
    /// idle), as [`ClosedLoop::new`] starts from each of its initial tuples.
    pub fn initial_state_of(&self, regions: &[Region]) -> Result<S, FormationError> {
        let mut t = Vec::new();
        initial_tuple(
            &self.geometry,
            &self.layouts,
            &self.supervisors,
            &self.pairs,
            &self.module_starts,
            regions,
            &mut t,
        )?;
        Ok(self.composition.encode(&t)?)
    }

    /// The plant part of packed state `s`: the states of `G_1 .. G_N`, then of every pair's
    /// monitor in pair order, as the plant of synthesis ([`AnyClosedLoop::plant`]) orders its
    /// components.
    pub fn plant_part(&self, s: S, out: &mut Vec<u32>) {
        let t = self.composition.decode(s);
        out.clear();
        out.extend_from_slice(&t[..self.geometry.followers()]);
        out.extend(self.pairs.iter().map(|&(_, m, _)| t[m]));
    }

    /// The region and mode of every follower in packed state `s`.
    pub fn positions(&self, s: S) -> Vec<(Region, Mode)> {
        let t = self.composition.decode(s);
        let p = self.geometry.partition();
        (0..self.geometry.followers())
            .map(|k| self.layouts[k].decode(p, t[k] as usize))
            .collect()
    }

    /// The first pair of followers in a collision pair in state `s`, if any.
    pub fn collision(&self, s: S) -> Option<(usize, usize)> {
        // The plants are components 0..n; only their regions are read.
        let n = self.geometry.followers();
        let regions = self.geometry.partition().num_regions();
        let mut at = [0usize; checker::MAX_COMPONENTS];
        for (k, a) in at.iter_mut().enumerate().take(n) {
            *a = self.region_of[self.composition.digit(s, k) as usize] as usize;
        }
        self.pairs
            .iter()
            .zip(&self.collides)
            .find(|(((k, l), _, _), bits)| {
                // The word and bit of the BitVec's default (`usize`, `Lsb0`) layout, read
                // directly: a third of the invariant's time went to its checked indexing.
                let i = at[*k] * regions + at[*l];
                bits.as_raw_slice()[i / usize::BITS as usize] >> (i % usize::BITS as usize) & 1 != 0
            })
            .map(|(&(kl, _, _), _)| kl)
    }

    /// Whether some supervisor disables an uncontrollable event that the plants and the monitor
    /// offer in state `s`; the event and the supervisor when so.
    pub fn disabled_uncontrollable(&self, s: S) -> Option<(String, String)> {
        self.composition
            .disabled_uncontrollable(s)
            .map(|(e, who)| (e.to_string(), who.to_string()))
    }
}

/// How many components a pair supervisor takes.
fn supervisor_width(s: &PairSupervisor) -> usize {
    match s {
        PairSupervisor::Decentralized(_) => 2,
        PairSupervisor::Centralized(_) | PairSupervisor::Corrected(_) => 1,
        PairSupervisor::Team => 0,
    }
}

/// Rejects automata that disagree on whether an event is controllable.
fn check_controllability_flags<'a>(
    automata: impl Iterator<Item = &'a Automaton>,
) -> Result<(), FormationError> {
    let mut flags = rustc_hash::FxHashMap::<String, (bool, String)>::default();
    for a in automata {
        for e in a.alphabet().events() {
            let (c, first) = flags
                .entry(e.name.clone())
                .or_insert_with(|| (e.controllable, a.name().to_string()));
            if *c != e.controllable {
                return Err(FormationError::Parameter(format!(
                    "event '{}' is controllable in '{first}' and not in '{}', or the reverse",
                    e.name,
                    a.name()
                )));
            }
        }
    }
    Ok(())
}

/// The tuple of one initial tuple of regions: each follower idle, each module (when there are
/// modules) in its start for the follower's ring (`K_Fk`: `in` or `out`), each monitor with the pair's alarm pending at the lower-numbered
/// follower when the pair starts as an alarm pair, each supervisor in its initial state.
fn initial_tuple(
    g: &Geometry,
    layouts: &[RefinedLayout],
    supervisors: &[PairSupervisor],
    pairs: &[((usize, usize), usize, PairKind)],
    module_starts: &[[u32; 2]],
    regions: &[Region],
    t: &mut Vec<u32>,
) -> Result<(), FormationError> {
    let p = g.partition();
    t.extend((0..regions.len()).map(|k| layouts[k].state(p, regions[k], Mode::Idle) as u32));
    t.extend(
        module_starts
            .iter()
            .zip(regions)
            .map(|(s, r)| s[usize::from(r.is_first_circle())]),
    );
    for (&((k, l), _, _), sup) in pairs.iter().zip(supervisors) {
        t.push(monitor::initial(g, k, regions[k], l, regions[l]));
        match sup {
            PairSupervisor::Centralized(a) => t.push(initial_of(a)?),
            PairSupervisor::Decentralized(ab) => {
                t.push(initial_of(&ab.0)?);
                t.push(initial_of(&ab.1)?);
            }
            PairSupervisor::Corrected(_) => t.push(0),
            PairSupervisor::Team => {}
        }
    }
    Ok(())
}

fn initial_of(a: &Automaton) -> Result<u32, FormationError> {
    a.initial_state().map(StateId::as_u32).ok_or_else(|| {
        FormationError::Parameter(format!(
            "supervisor '{}' has no single initial state",
            a.name()
        ))
    })
}

impl<S: Packed> Model for ClosedLoop<S> {
    type State = S;

    fn init_states(&self, out: &mut Vec<S>) {
        self.composition.init_states(out);
    }

    fn successors(&self, state: S, out: &mut Vec<(u32, S)>) {
        self.composition.successors(state, out);
    }

    fn predecessors(&self, state: S, out: &mut Vec<S>) -> bool {
        self.composition.predecessors(state, out)
    }

    fn index_space(&self) -> Option<u64> {
        self.composition.index_space()
    }

    fn is_marked(&self, state: S) -> bool {
        self.composition.is_marked(state)
    }

    fn label_name(&self, label: u32) -> String {
        self.composition
            .alphabet()
            .name(EventId::from_u32(label))
            .to_string()
    }

    fn state_name(&self, state: S) -> String {
        let t = self.composition.decode(state);
        let p = self.geometry.partition();
        let n = self.geometry.followers();
        let mut parts: Vec<String> = (0..n)
            .map(|k| {
                let (r, m) = self.layouts[k].decode(p, t[k] as usize);
                format!("UAV{} {} {}", k + 1, r, mode_name(m))
            })
            .collect();
        for k in (0..n).filter(|_| self.modules) {
            let a = self
                .composition
                .automaton(n + k)
                .expect("K_F is an automaton");
            parts.push(format!(
                "K_F{} {}",
                k + 1,
                a.state_label(StateId::from_u32(t[n + k]))
            ));
        }
        for &((k, l), m, kind) in &self.pairs {
            parts.push(format!(
                "monitor{}{} {}",
                k + 1,
                l + 1,
                monitor::describe(t[m], k, l, |e| self.names_of_pending(m, e))
            ));
            match kind {
                PairKind::Automata(w) => {
                    for (c, &q) in t.iter().enumerate().skip(m + 1).take(w) {
                        let a = self.composition.automaton(c).expect("an automaton");
                        parts.push(format!(
                            "{} {}",
                            a.name(),
                            a.state_label(StateId::from_u32(q))
                        ));
                    }
                }
                PairKind::Corrected => parts.push(format!(
                    "K_C'{}{} {}",
                    k + 1,
                    l + 1,
                    if t[m + 1] == 1 { "planning" } else { "free" }
                )),
            }
        }
        parts.join(", ")
    }
}

impl<S: Packed> ClosedLoop<S> {
    /// The name of the pending event `e` (an index into [`monitor::PENDING`]) of the monitor
    /// at component `m`.
    fn names_of_pending(&self, m: usize, e: usize) -> String {
        let ((k, l), _, _) = *self
            .pairs
            .iter()
            .find(|x| x.1 == m)
            .expect("a monitor component");
        monitor::pending_name(&self.names, k, l, e)
    }
}

/// The regions of the partition as all tuples of `n` regions that are not collision pairs, in
/// lexicographic order (those of each first region on a worker of their own, then joined).
pub fn all_safe_tuples(g: &Geometry) -> Tuples {
    let p: &Partition = g.partition();
    let n = g.followers();
    let regions: Vec<Region> = p.regions().collect();
    fn rec(
        g: &Geometry,
        regions: &[Region],
        n: usize,
        cur: &mut Vec<Region>,
        out: &mut Vec<Region>,
    ) {
        if cur.len() == n {
            out.extend_from_slice(cur);
            return;
        }
        let l = cur.len();
        for &r in regions {
            if (0..l).all(|k| !g.is_collision(k, cur[k], l, r)) {
                cur.push(r);
                rec(g, regions, n, cur, out);
                cur.pop();
            }
        }
    }
    if n == 0 {
        return Tuples::from_flat(0, Vec::new());
    }
    let parts: Vec<Vec<Region>> = regions
        .par_iter()
        .map(|&first| {
            let (mut cur, mut out) = (Vec::with_capacity(n), Vec::new());
            cur.push(first);
            rec(g, &regions, n, &mut cur, &mut out);
            out
        })
        .collect();
    Tuples::from_flat(n, parts.concat())
}

/// Maps the labels of `b` to the labels of `a` with the same event names.
fn translation<S: Packed, T: Packed>(a: &ClosedLoop<S>, b: &ClosedLoop<T>) -> Vec<Option<u32>> {
    b.alphabet()
        .ids()
        .map(|e| a.alphabet().get(b.alphabet().name(e)).map(|x| x.as_u32()))
        .collect()
}

/// Whether two deterministic closed loops over the same initial tuples generate the same
/// behaviour ([`checker::lockstep`]: every pair of states must enable the same events and
/// agree on marking; for deterministic systems this is strong bisimulation, the paper's
/// Definition 4, with marking). Returns the verdict and the number of pairs explored.
pub fn lockstep<S: Packed, T: Packed>(
    a: &ClosedLoop<S>,
    b: &ClosedLoop<T>,
    max_pairs: Option<u64>,
) -> (Verdict<Difference>, u64) {
    let map = translation(a, b);
    let r = run_lockstep(a, b, &|l| map[l as usize], max_pairs);
    (r.verdict, r.pairs)
}

/// The refined closed loop of `central` (built with [`PairSupervisor::Corrected`] for every
/// pair) flown with the local supervisors `P_k(K_C')` of every pair instead of `K_C'`
/// (`local::LocalSupervisor`: each knows its own follower's region and crossing and tracks the
/// other's region from the events `sharing` lets it observe), from the same initial tuples.
/// `S` is the closed loop's packed state and `Y` the local supervisors' (an error when they
/// need more words than `Y` has).
pub fn decentralized<S: Packed, Y: Packed>(
    central: &ClosedLoop<S>,
    sharing: &dyn Fn(&PairAlphabet) -> Sharing,
) -> Result<Decentralized<S, Y>, FormationError> {
    if central
        .supervisors
        .iter()
        .any(|s| !matches!(s, PairSupervisor::Corrected(_)))
    {
        return Err(FormationError::Parameter(
            "the local supervisors are those of the corrected design".into(),
        ));
    }
    let inner = Assembly::new(
        central.geometry.clone(),
        None,
        central.supervisors.clone(),
        &central.initial_tuples(),
        false,
    )?
    .finish::<S>()?;
    local::Decentralized::new(inner, sharing)
}

/// Maps the labels of the decentralized closed loop to those of `central` with the same event
/// names (what obligation 5's lockstep and its certificate compare by).
pub fn decentralized_translation<S: Packed, T: Packed, Y: Packed>(
    central: &ClosedLoop<S>,
    decentral: &Decentralized<T, Y>,
) -> Vec<Option<u32>> {
    translation(central, decentral.closed_loop())
}

/// Obligation 5 for the corrected design: the refined closed loop flown with the local
/// supervisors of every pair ([`decentralized`]) in lockstep with the same closed loop under
/// the centralized `K_C'` (`central`, built with [`PairSupervisor::Corrected`] for every pair),
/// from every initial tuple. Both are deterministic, so agreement is bisimulation.
/// [`Sharing::moves`] is the corrected design's sharing; with less, the local supervisors lose
/// track of each other and the loops differ. Returns the verdict, the number of state pairs and
/// the number of transitions of the pairs explored. The decentralized closed loop's state is the
/// centralized one's with the local supervisors' beside it (their `K_C'` components move alike:
/// commands leave them alone in both), so a pair is stored as the decentralized state alone
/// ([`checker::lockstep::lockstep_embedded`]). The local supervisors' states take one word, or
/// two where one does not hold them (four followers on 24 regions and more).
pub fn lockstep_locals<S: Packed>(
    central: &ClosedLoop<S>,
    sharing: &dyn Fn(&PairAlphabet) -> Sharing,
    max_pairs: Option<u64>,
) -> Result<(Verdict<Difference>, u64, u64), FormationError> {
    // Two local supervisors per pair.
    let locals = 2 * central.pairs.len();
    if local::locals_fit::<u64>(locals, local::radix(central.geometry.partition())) {
        flown_locals::<S, u64>(central, sharing, max_pairs)
    } else {
        flown_locals::<S, Wide<2>>(central, sharing, max_pairs)
    }
}

/// [`lockstep_locals`] with the local supervisors' states in `Y`.
fn flown_locals<S: Packed, Y: Packed>(
    central: &ClosedLoop<S>,
    sharing: &dyn Fn(&PairAlphabet) -> Sharing,
    max_pairs: Option<u64>,
) -> Result<(Verdict<Difference>, u64, u64), FormationError> {
    let decentral: Decentralized<S, Y> = decentralized(central, sharing)?;
    let map = decentralized_translation(central, &decentral);
    let Lockstep {
        verdict,
        pairs,
        transitions,
    } = lockstep_embedded(central, &decentral, &|l| map[l as usize], max_pairs);
    let verdict = match verdict {
        Verdict::Violated(d) => Verdict::Violated(Difference {
            detail: d
                .detail
                .replace("only the first", "only K_C'")
                .replace("only the second", "only the local supervisors"),
            events: d.events,
        }),
        v => v,
    };
    Ok((verdict, pairs, transitions))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::design::{Design, corrected::Corrected};
    use crate::partition::Point;

    /// The local supervisors' states in one word or in two: the same lockstep, pair for pair,
    /// whether it holds (`K_C'`'s sharing) or not (the paper's, which hides the other's
    /// commands). Two followers 36 m apart on 32 regions (the integration tests' small geometry):
    /// their two digits stay in the first word of `Wide<2>`, so this checks the two-word type's
    /// path, not the spill into the second word (`tests/wide_loops.rs`, five followers, and
    /// `local`'s packing proptest do).
    #[test]
    fn the_local_supervisors_fly_alike_in_one_word_and_in_two() {
        let p = Partition::new(20.0, 4, 9).unwrap();
        let g = Geometry::new(
            p,
            vec![Point::new(0.0, 0.0), Point::new(36.0, 0.0)],
            1.0,
            17.0,
        );
        let central = Corrected
            .narrow_closed_loop(g.clone(), &all_safe_tuples(&g))
            .unwrap();
        let sharings: [&dyn Fn(&PairAlphabet) -> Sharing; 2] = [&Sharing::moves, &Sharing::paper];
        for (sharing, holds) in sharings.into_iter().zip([true, false]) {
            let one = flown_locals::<u64, u64>(&central, sharing, None).unwrap();
            let two = flown_locals::<u64, Wide<2>>(&central, sharing, None).unwrap();
            assert_eq!(one, two);
            assert_eq!(one.0.holds(), holds, "{:?}", one.0);
        }
    }

    /// Digits of radix 48 (24 regions): 11 to a word, so four followers' 12 local supervisors
    /// need two; radix 16 fills a word exactly with 16.
    #[test]
    fn local_supervisor_digits_fill_whole_words() {
        assert!(local::locals_fit::<u64>(11, 48));
        assert!(!local::locals_fit::<u64>(12, 48));
        assert!(local::locals_fit::<Wide<2>>(22, 48));
        assert!(!local::locals_fit::<Wide<2>>(23, 48));
        assert!(local::locals_fit::<u64>(16, 16));
        assert!(!local::locals_fit::<u64>(17, 16));
    }
}
