//! The previous, hand-written refined closed loop, kept only for the differential test of its
//! replacement [`crate::closedloop`] (to be deleted once they agree). The refined closed loop of DESIGN.md section 4, explored by the `checker` engine: the refined
//! plants `G_k`, the modules `K_Fk`, the collision avoidance of every pair (centralized `K_C`,
//! its local supervisors `P_k(K_C)`, or the corrected design) and the geometry monitor.
//!
//! It implements [`checker::Model`] directly (rather than through `checker::Composition`)
//! because its semantics has one rule a plain synchronous product lacks: *urgency*.
//! - The monitor's alarms and `Clr` events are urgent: while one is pending no detection occurs
//!   (DESIGN.md section 4, "Alarms are urgent").
//! - Stop requests are urgent too: while a stop request is enabled, no detection occurs (the
//!   supervisor reacts before the next crossing completes). This is the paper's intent ("first,
//!   `UAV_1` asks `UAV_2` to stop") and it is written down in `SOUNDNESS.md`.
//!
//! ## The geometry monitor
//! One per pair `k < l`, a function of the pair's regions (read from the plants' states; the
//! monitor observes every detection) and a status: quiet, alarm active (handled by `k` or `l`),
//! alarm pending, `Clr` pending. A detection of `m` that brings the pair into an alarm pair makes
//! the alarm pending at the other follower `h`, as `Ca_hmF` when `m` lies in front of `h` (see
//! [`crate::geometry::Geometry::in_front`]) else `Ca_hmN`; one that takes an active pair out of
//! the alarm pairs makes `Clr` pending. An initial alarm pair starts with its alarm pending at the
//! lower-numbered follower.
//!
//! States are packed into a `u64` as a mixed-radix number over the components' states.

use des::{Automaton, EventId, StateId};

use crate::corrected::Plan;
use crate::geometry::Geometry;
use crate::models::{Mode, Names, RefinedLayout, mode_name};
use crate::partition::{Direction, Partition, Region};
use crate::split::{LocalState, PairAlphabet, Sharing};

/// One automaton taking part in the closed loop, with its event maps.
#[derive(Clone, Debug)]
struct Part {
    automaton: Automaton,
    /// Global event id -> local event id.
    to_local: Vec<Option<EventId>>,
    /// Local event id -> global event id.
    to_global: Vec<u32>,
}

impl Part {
    fn new(automaton: Automaton, global: &des::Alphabet) -> Self {
        let a = automaton.alphabet();
        let mut to_local = vec![None; global.len()];
        let to_global = a
            .ids()
            .map(|e| {
                let g = global.get(a.name(e)).expect("global alphabet is the union");
                to_local[g.index()] = Some(e);
                g.as_u32()
            })
            .collect();
        Self {
            automaton,
            to_local,
            to_global,
        }
    }

    fn step(&self, q: u32, e: u32) -> Step {
        match self.to_local[e as usize] {
            None => Step::NotInvolved,
            Some(x) => match self.automaton.successor(StateId::from_u32(q), x) {
                Some(t) => Step::To(t.as_u32()),
                None => Step::Refused,
            },
        }
    }
}

enum Step {
    NotInvolved,
    To(u32),
    Refused,
}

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
}

#[derive(Clone, Debug)]
enum PairSup {
    Automata(Vec<Part>),
    Corrected(Plan),
}

/// The local supervisors of the corrected design for one pair ([`LocalState`], shown equal to
/// the projections `P_k(K_C')` by [`crate::split::direct_test`]), with the pair's alphabet.
#[derive(Clone, Debug)]
struct Locals {
    alphabet: PairAlphabet,
    sharing: Sharing,
    /// Global event id -> the pair's event id.
    to_pair: Vec<Option<usize>>,
}

/// Monitor statuses.
const QUIET: u32 = 0;
const ACTIVE_KL: u32 = 1;
const ACTIVE_LK: u32 = 2;
const PEND_KL_F: u32 = 3;
const PEND_KL_N: u32 = 4;
const PEND_LK_F: u32 = 5;
const PEND_LK_N: u32 = 6;
const CLR_KL: u32 = 7;
const CLR_LK: u32 = 8;
const MONITOR_STATES: u32 = 9;

/// The most digits (components) of a closed loop: 4 followers with two local supervisors per
/// pair need 26.
const MAX_DIGITS: usize = 40;

#[derive(Clone, Debug)]
struct Pair {
    k: usize,
    l: usize,
    sup: PairSup,
    /// Global ids: Ca_klF, Ca_klN, Ca_lkF, Ca_lkN, Clr_kl, Clr_lk.
    ca: [u32; 4],
    clr: [u32; 2],
}

/// What the closed loop's digits are.
#[derive(Clone, Copy, Debug)]
enum Digit {
    Plant(usize),
    Module(usize),
    Monitor(usize),
    /// Pair `p`, automaton `i` of its supervisor (or the corrected design's alarm-seen flag).
    Sup(usize, usize),
}

/// The refined closed loop of one design on one geometry.
#[derive(Clone, Debug)]
pub struct ClosedLoop {
    geometry: Geometry,
    names: Names,
    alphabet: des::Alphabet,
    plants: Vec<Part>,
    layouts: Vec<RefinedLayout>,
    modules: Vec<Part>,
    pairs: Vec<Pair>,
    digits: Vec<Digit>,
    radix: Vec<u64>,
    initial: Vec<u64>,
    /// Global ids of stop requests (urgent).
    is_stop: Vec<bool>,
    /// Global ids of detections: `Some((follower, region))`.
    detection: Vec<Option<(usize, Region)>>,
    uncontrollable: Vec<bool>,
    hover: Vec<u32>,
    /// Global ids of commands: `Some((follower, direction))`.
    command: Vec<Option<(usize, Direction)>>,
    /// Global ids of releases.
    is_release: Vec<bool>,
    /// Digit of each pair's monitor.
    mon_at: Vec<usize>,
    /// Digits of each pair's supervisor automata (or flag).
    sup_at: Vec<Vec<usize>>,
}

/// Errors building a closed loop.
pub type BuildError = crate::error::FormationError;

impl ClosedLoop {
    /// The closed loop of `G_k || K_Fk` for every follower, the given pair supervisors (one per
    /// pair `k < l`, in lexicographic order) and the monitor, started from every tuple of
    /// regions in `initial` (each follower idle, `K_Fk` in `in` or `out` by ring).
    pub fn new(
        geometry: Geometry,
        pair_supervisors: Vec<PairSupervisor>,
        initial: &[Vec<Region>],
    ) -> Result<Self, BuildError> {
        let p = *geometry.partition();
        let n = geometry.followers();
        let names = Names::new(n);
        let pairs_idx: Vec<(usize, usize)> = (0..n)
            .flat_map(|k| (k + 1..n).map(move |l| (k, l)))
            .collect();
        if pair_supervisors.len() != pairs_idx.len() {
            return Err(BuildError::Parameter(format!(
                "{} pair supervisors given for {} pairs",
                pair_supervisors.len(),
                pairs_idx.len()
            )));
        }
        let plants_a: Vec<Automaton> = (0..n)
            .map(|k| crate::models::refined_plant(&names, k, &p, &[]))
            .collect();
        let modules_a: Vec<[Automaton; 2]> = (0..n)
            .map(|k| {
                [
                    crate::models::reach_keep(&names, k, &p, false),
                    crate::models::reach_keep(&names, k, &p, true),
                ]
            })
            .collect();
        let mut all: Vec<&Automaton> = plants_a.iter().collect();
        all.extend(modules_a.iter().map(|m| &m[0]));
        for s in &pair_supervisors {
            match s {
                PairSupervisor::Centralized(a) => all.push(a),
                PairSupervisor::Decentralized(ab) => {
                    all.push(&ab.0);
                    all.push(&ab.1);
                }
                PairSupervisor::Corrected(_) => {}
            }
        }
        let (mut alphabet, _) = des::Alphabet::union(all.iter().map(|a| a.alphabet()));
        for &(k, l) in &pairs_idx {
            for e in names.pair_events(k, l) {
                alphabet.insert(e);
            }
        }
        for a in &all {
            for e in a.alphabet().events() {
                let g = alphabet.get(&e.name).expect("in the union");
                if alphabet.is_controllable(g) != e.controllable {
                    return Err(BuildError::Parameter(format!(
                        "event '{}' is controllable in one automaton and not in another ('{}')",
                        e.name,
                        a.name()
                    )));
                }
            }
        }
        let g = |name: &str| alphabet.get(name).expect("pair event").as_u32();
        let pairs: Vec<Pair> = pairs_idx
            .iter()
            .zip(pair_supervisors)
            .map(|(&(k, l), s)| Pair {
                k,
                l,
                sup: match s {
                    PairSupervisor::Centralized(a) => {
                        PairSup::Automata(vec![Part::new(a, &alphabet)])
                    }
                    PairSupervisor::Decentralized(ab) => {
                        let (a, b) = *ab;
                        PairSup::Automata(vec![Part::new(a, &alphabet), Part::new(b, &alphabet)])
                    }
                    PairSupervisor::Corrected(plan) => PairSup::Corrected(plan),
                },
                ca: [
                    g(&names.alarm(k, l, true)),
                    g(&names.alarm(k, l, false)),
                    g(&names.alarm(l, k, true)),
                    g(&names.alarm(l, k, false)),
                ],
                clr: [g(&names.clear(k, l)), g(&names.clear(l, k))],
            })
            .collect();
        let plants: Vec<Part> = plants_a
            .into_iter()
            .map(|a| Part::new(a, &alphabet))
            .collect();
        let modules: Vec<Part> = modules_a
            .into_iter()
            .map(|[out, _]| Part::new(out, &alphabet))
            .collect();
        let layouts: Vec<RefinedLayout> = (0..n).map(|k| RefinedLayout { n, k }).collect();
        let mut digits = Vec::new();
        let mut radix = Vec::new();
        for (k, plant) in plants.iter().enumerate() {
            digits.push(Digit::Plant(k));
            radix.push(plant.automaton.num_states() as u64);
        }
        for (k, m) in modules.iter().enumerate() {
            digits.push(Digit::Module(k));
            radix.push(m.automaton.num_states() as u64);
        }
        for (i, pair) in pairs.iter().enumerate() {
            digits.push(Digit::Monitor(i));
            radix.push(MONITOR_STATES as u64);
            match &pair.sup {
                PairSup::Automata(parts) => {
                    for (j, part) in parts.iter().enumerate() {
                        digits.push(Digit::Sup(i, j));
                        radix.push(part.automaton.num_states() as u64);
                    }
                }
                PairSup::Corrected(_) => {
                    digits.push(Digit::Sup(i, 0));
                    radix.push(2);
                }
            }
        }
        if n > 4 || digits.len() > MAX_DIGITS {
            return Err(BuildError::Parameter(format!(
                "{n} followers: the closed loop supports at most 4"
            )));
        }
        if radix
            .iter()
            .try_fold(1u64, |acc, &r| acc.checked_mul(r))
            .is_none()
        {
            return Err(BuildError::Parameter(format!(
                "the closed loop's state tuple does not fit in 64 bits ({} components)",
                radix.len()
            )));
        }
        let mut detection = vec![None; alphabet.len()];
        for k in 0..n {
            for r in p.regions() {
                detection[g(&names.detection(k, r)) as usize] = Some((k, r));
            }
        }
        let mut is_stop = vec![false; alphabet.len()];
        let mut is_release = vec![false; alphabet.len()];
        for &(k, l) in &pairs_idx {
            for (h, o) in [(k, l), (l, k)] {
                is_stop[g(&names.stop(h, o)) as usize] = true;
                is_release[g(&names.release(h, o)) as usize] = true;
            }
        }
        let mut command = vec![None; alphabet.len()];
        for k in 0..n {
            for dir in Direction::ALL {
                command[g(&names.command(k, dir)) as usize] = Some((k, dir));
            }
        }
        let uncontrollable = alphabet
            .ids()
            .map(|e| !alphabet.is_controllable(e))
            .collect();
        let hover = (0..n).map(|k| g(&names.hover(k))).collect();
        let mut mon_at = vec![0; pairs.len()];
        let mut sup_at = vec![Vec::new(); pairs.len()];
        for (at, digit) in digits.iter().enumerate() {
            match *digit {
                Digit::Monitor(i) => mon_at[i] = at,
                Digit::Sup(i, _) => sup_at[i].push(at),
                _ => {}
            }
        }
        let mut cl = Self {
            geometry,
            names,
            alphabet,
            plants,
            layouts,
            modules,
            pairs,
            digits,
            radix,
            initial: Vec::new(),
            is_stop,
            detection,
            uncontrollable,
            hover,
            command,
            is_release,
            mon_at,
            sup_at,
        };
        for regions in initial {
            let s = cl.initial_state(regions)?;
            cl.initial.push(s);
        }
        Ok(cl)
    }

    fn initial_state(&self, regions: &[Region]) -> Result<u64, BuildError> {
        let p = self.geometry.partition();
        let n = self.geometry.followers();
        if regions.len() != n || regions.iter().any(|r| !p.contains(*r)) {
            return Err(BuildError::Parameter(format!(
                "an initial tuple needs {n} regions of the partition"
            )));
        }
        let mut d = vec![0u32; self.digits.len()];
        for (i, digit) in self.digits.iter().enumerate() {
            d[i] = match *digit {
                Digit::Plant(k) => self.layouts[k].state(p, regions[k], Mode::Idle) as u32,
                // `K_F` state 0 is `out`, 2 is `in` (models::KF_STATES).
                Digit::Module(k) => {
                    if regions[k].ring == 1 {
                        2
                    } else {
                        0
                    }
                }
                Digit::Monitor(i) => {
                    let pr = &self.pairs[i];
                    let (k, l) = (pr.k, pr.l);
                    if self.geometry.is_alarm(k, regions[k], l, regions[l]) {
                        if self.geometry.in_front(k, regions[k], l, regions[l]) {
                            PEND_KL_F
                        } else {
                            PEND_KL_N
                        }
                    } else {
                        QUIET
                    }
                }
                Digit::Sup(i, j) => match &self.pairs[i].sup {
                    PairSup::Automata(parts) => parts[j]
                        .automaton
                        .initial_state()
                        .map(|q| q.as_u32())
                        .ok_or_else(|| {
                            BuildError::Parameter(format!(
                                "supervisor '{}' has no single initial state",
                                parts[j].automaton.name()
                            ))
                        })?,
                    PairSup::Corrected(_) => 0,
                },
            };
        }
        Ok(self.encode(&d))
    }

    /// The digits of packed state `s` (for the differential test against the composition).
    pub fn digits(&self, s: u64) -> Vec<u32> {
        let mut d = vec![0u32; self.digits.len()];
        self.decode(s, &mut d);
        d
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
        &self.alphabet
    }

    /// The labels of the hover commands `C0_k` (exempt self-loops for convergence).
    pub fn hover_labels(&self) -> Vec<u32> {
        self.hover.clone()
    }

    /// The packed initial states.
    pub fn initial_states(&self) -> &[u64] {
        &self.initial
    }

    fn encode(&self, d: &[u32]) -> u64 {
        let mut s = 0u64;
        for (i, &x) in d.iter().enumerate().rev() {
            s = s * self.radix[i] + x as u64;
        }
        s
    }

    fn decode(&self, mut s: u64, d: &mut [u32]) {
        for (i, x) in d.iter_mut().enumerate() {
            *x = (s % self.radix[i]) as u32;
            s /= self.radix[i];
        }
    }

    fn plant_digit(&self, k: usize) -> usize {
        k
    }

    fn module_digit(&self, k: usize) -> usize {
        self.geometry.followers() + k
    }

    /// The region and mode of every follower in packed state `s`.
    pub fn positions(&self, s: u64) -> Vec<(Region, Mode)> {
        let mut d = vec![0u32; self.digits.len()];
        self.decode(s, &mut d);
        let p = self.geometry.partition();
        (0..self.geometry.followers())
            .map(|k| self.layouts[k].decode(p, d[self.plant_digit(k)] as usize))
            .collect()
    }

    /// The first pair of followers in a collision pair in state `s`, if any.
    pub fn collision(&self, s: u64) -> Option<(usize, usize)> {
        let mut d = [0u32; MAX_DIGITS];
        let d = &mut d[..self.digits.len()];
        self.decode(s, d);
        let p = self.geometry.partition();
        let n = self.geometry.followers();
        let mut pos = [Region::new(1, 1); 4];
        for (k, slot) in pos.iter_mut().enumerate().take(n) {
            *slot = self.layouts[k].decode(p, d[self.plant_digit(k)] as usize).0;
        }
        (0..n)
            .flat_map(|k| (k + 1..n).map(move |l| (k, l)))
            .find(|&(k, l)| self.geometry.is_collision(k, pos[k], l, pos[l]))
    }

    /// Whether some supervisor disables an uncontrollable event that the plants and the monitor
    /// offer in state `s`; the event and the supervisor when so.
    pub fn disabled_uncontrollable(&self, s: u64) -> Option<(String, String)> {
        let mut d = vec![0u32; self.digits.len()];
        self.decode(s, &mut d);
        for e in self.offered_uncontrollable(&d) {
            if let Some(who) = self.supervisor_refusal(&d, e) {
                return Some((self.alphabet.name(EventId::from_u32(e)).to_string(), who));
            }
        }
        None
    }

    fn any_pending(&self, d: &[u32]) -> bool {
        self.pairs.iter().enumerate().any(|(i, _)| {
            let m = d[self.monitor_digit(i)];
            m >= PEND_KL_F
        })
    }

    fn monitor_digit(&self, i: usize) -> usize {
        self.mon_at[i]
    }

    fn sup_digit(&self, i: usize, j: usize) -> usize {
        self.sup_at[i][j]
    }

    fn offered_uncontrollable(&self, d: &[u32]) -> Vec<u32> {
        let mut out = Vec::new();
        if !self.any_pending(d) {
            for k in 0..self.geometry.followers() {
                let part = &self.plants[k];
                for edge in part
                    .automaton
                    .edges(StateId::from_u32(d[self.plant_digit(k)]))
                {
                    let g = part.to_global[edge.event.index()];
                    if self.uncontrollable[g as usize] {
                        out.push(g);
                    }
                }
            }
        }
        for (i, pair) in self.pairs.iter().enumerate() {
            if let Some(e) = pending_event(pair, d[self.monitor_digit(i)]) {
                out.push(e);
            }
        }
        out
    }

    /// The name of a supervisor (module or pair supervisor) that refuses `e` in `d`, if any.
    fn supervisor_refusal(&self, d: &[u32], e: u32) -> Option<String> {
        for (k, m) in self.modules.iter().enumerate() {
            if let Step::Refused = m.step(d[self.module_digit(k)], e) {
                return Some(m.automaton.name().to_string());
            }
        }
        for (i, pair) in self.pairs.iter().enumerate() {
            match &pair.sup {
                PairSup::Automata(parts) => {
                    for (j, part) in parts.iter().enumerate() {
                        if let Step::Refused = part.step(d[self.sup_digit(i, j)], e) {
                            return Some(part.automaton.name().to_string());
                        }
                    }
                }
                PairSup::Corrected(_) => {
                    if !self.corrected_allows(i, d, e) {
                        return Some(format!("K_C'{}{}", pair.k + 1, pair.l + 1));
                    }
                }
            }
        }
        None
    }

    /// The corrected design's local supervisors of every pair ([`Locals`]) on event `e` from
    /// the closed-loop state `before` (digits) with their own states `y` (two digits per pair:
    /// the other's region as announced, times 2, plus the alarm flag), updated in place; `Err`
    /// names the one that refuses.
    fn locals_step(
        &self,
        locals: &[Locals],
        before: &[u32],
        y: &mut [u32],
        e: u32,
    ) -> Result<(), String> {
        let p = self.geometry.partition();
        for (i, (pair, loc)) in self.pairs.iter().zip(locals).enumerate() {
            let PairSup::Corrected(plan) = &pair.sup else {
                continue;
            };
            let Some(pe) = loc.to_pair[e as usize] else {
                continue;
            };
            let (k, l) = (pair.k, pair.l);
            let kind = loc.alphabet.kind(pe);
            for (side, f) in [k, l].into_iter().enumerate() {
                if !loc.sharing.observes(side, pe) {
                    continue;
                }
                let (r, m) = self.layouts[f].decode(p, before[self.plant_digit(f)] as usize);
                let digit = y[2 * i + side];
                let state = LocalState {
                    own: p.index(r),
                    crossing: match m {
                        Mode::Moving(d) => 1 + d.index(),
                        _ => 0,
                    },
                    other: (digit / 2) as usize,
                    seen: digit % 2 == 1,
                };
                let permits = |rs: [usize; 2], seen: bool, who: usize, d: Direction| {
                    p.neighbour(p.region(rs[who]), d).is_some()
                        && plan.permits(
                            &self.geometry,
                            k,
                            l,
                            p.region(rs[0]),
                            p.region(rs[1]),
                            seen,
                            who,
                            d,
                        )
                };
                let destination =
                    |r: usize, d: Direction| p.neighbour(p.region(r), d).map(|n| p.index(n));
                match state.step(side, kind, permits, destination) {
                    Some(s) => y[2 * i + side] = 2 * s.other as u32 + u32::from(s.seen),
                    None => return Err(format!("P_{}(K_C'{}{})", f + 1, k + 1, l + 1)),
                }
            }
        }
        Ok(())
    }

    /// Whether the corrected design of pair `i` allows the controllable event `e`.
    fn corrected_allows(&self, i: usize, d: &[u32], e: u32) -> bool {
        let pair = &self.pairs[i];
        let PairSup::Corrected(plan) = &pair.sup else {
            return true;
        };
        if self.uncontrollable[e as usize] {
            return true; // K_C' restricts commands only
        }
        if self.is_stop[e as usize] || self.is_release[e as usize] {
            return false;
        }
        let p = self.geometry.partition();
        let (k, l) = (pair.k, pair.l);
        let (rk, mk) = self.layouts[k].decode(p, d[self.plant_digit(k)] as usize);
        let (rl, ml) = self.layouts[l].decode(p, d[self.plant_digit(l)] as usize);
        let Some((who, dir)) = self.command[e as usize] else {
            return true; // hover and events of other followers
        };
        let other_moving = if who == k {
            matches!(ml, Mode::Moving(_))
        } else if who == l {
            matches!(mk, Mode::Moving(_))
        } else {
            return true;
        };
        if other_moving {
            return false; // one mover at a time
        }
        let seen = d[self.sup_digit(i, 0)] == 1;
        plan.permits(
            &self.geometry,
            k,
            l,
            rk,
            rl,
            seen,
            if who == k { 0 } else { 1 },
            dir,
        )
    }

    /// Steps every participant except the plants; `None` when one refuses.
    fn step_others(&self, d: &mut [u32], e: u32) -> Option<()> {
        for (k, m) in self.modules.iter().enumerate() {
            let at = self.module_digit(k);
            match m.step(d[at], e) {
                Step::NotInvolved => {}
                Step::To(t) => d[at] = t,
                Step::Refused => return None,
            }
        }
        let p = *self.geometry.partition();
        for i in 0..self.pairs.len() {
            let pair = &self.pairs[i];
            // Monitor.
            let md = self.monitor_digit(i);
            let status = d[md];
            if let Some((m, _)) = self.detection[e as usize] {
                if m == pair.k || m == pair.l {
                    let (rk, _) =
                        self.layouts[pair.k].decode(&p, d[self.plant_digit(pair.k)] as usize);
                    let (rl, _) =
                        self.layouts[pair.l].decode(&p, d[self.plant_digit(pair.l)] as usize);
                    // The plants have already moved: (rk, rl) is the new pair.
                    let alarm = self.geometry.is_alarm(pair.k, rk, pair.l, rl);
                    d[md] = match status {
                        QUIET if alarm => {
                            // The other follower handles the alarm.
                            if m == pair.l {
                                if self.geometry.in_front(pair.k, rk, pair.l, rl) {
                                    PEND_KL_F
                                } else {
                                    PEND_KL_N
                                }
                            } else if self.geometry.in_front(pair.l, rl, pair.k, rk) {
                                PEND_LK_F
                            } else {
                                PEND_LK_N
                            }
                        }
                        ACTIVE_KL if !alarm => CLR_KL,
                        ACTIVE_LK if !alarm => CLR_LK,
                        s => s,
                    };
                }
            } else if pair.ca.contains(&e) || pair.clr.contains(&e) {
                if pending_event(pair, status) != Some(e) {
                    return None;
                }
                d[md] = match status {
                    PEND_KL_F | PEND_KL_N => ACTIVE_KL,
                    PEND_LK_F | PEND_LK_N => ACTIVE_LK,
                    _ => QUIET,
                };
            }
            match &pair.sup {
                PairSup::Automata(parts) => {
                    for (j, part) in parts.iter().enumerate() {
                        let at = self.sup_digit(i, j);
                        match part.step(d[at], e) {
                            Step::NotInvolved => {}
                            Step::To(t) => d[at] = t,
                            Step::Refused => return None,
                        }
                    }
                }
                PairSup::Corrected(_) => {
                    // Commands were checked on the state before them (see `successors`).
                    if pair.ca.contains(&e) {
                        d[self.sup_digit(i, 0)] = 1;
                    }
                }
            }
        }
        Some(())
    }
}

fn pending_event(pair: &Pair, status: u32) -> Option<u32> {
    match status {
        PEND_KL_F => Some(pair.ca[0]),
        PEND_KL_N => Some(pair.ca[1]),
        PEND_LK_F => Some(pair.ca[2]),
        PEND_LK_N => Some(pair.ca[3]),
        CLR_KL => Some(pair.clr[0]),
        CLR_LK => Some(pair.clr[1]),
        _ => None,
    }
}

impl checker::Model for ClosedLoop {
    fn init_states(&self, out: &mut Vec<u64>) {
        out.extend_from_slice(&self.initial);
    }

    fn successors(&self, state: u64, out: &mut Vec<(u32, u64)>) {
        self.expand(state, out, None);
    }

    fn index_space(&self) -> Option<u64> {
        self.radix.iter().try_fold(1u64, |a, &r| a.checked_mul(r))
    }

    fn is_marked(&self, state: u64) -> bool {
        let mut d = [0u32; MAX_DIGITS];
        let d = &mut d[..self.digits.len()];
        self.decode(state, d);
        let p = self.geometry.partition();
        (0..self.geometry.followers()).all(|k| {
            let (r, m) = self.layouts[k].decode(p, d[self.plant_digit(k)] as usize);
            r.ring == 1 && !matches!(m, Mode::Moving(_))
        })
    }

    fn label_name(&self, label: u32) -> String {
        self.alphabet.name(EventId::from_u32(label)).to_string()
    }

    fn state_name(&self, state: u64) -> String {
        let mut d = vec![0u32; self.digits.len()];
        self.decode(state, &mut d);
        let p = self.geometry.partition();
        let mut parts: Vec<String> = (0..self.geometry.followers())
            .map(|k| {
                let (r, m) = self.layouts[k].decode(p, d[self.plant_digit(k)] as usize);
                format!("UAV{} {} {}", k + 1, r, mode_name(m))
            })
            .collect();
        for (k, m) in self.modules.iter().enumerate() {
            parts.push(format!(
                "K_F{} {}",
                k + 1,
                m.automaton
                    .state_label(StateId::from_u32(d[self.module_digit(k)]))
            ));
        }
        for (i, pair) in self.pairs.iter().enumerate() {
            let status = d[self.monitor_digit(i)];
            let (k, l) = (pair.k + 1, pair.l + 1);
            let mon = match status {
                QUIET => "quiet".to_string(),
                ACTIVE_KL => format!("alarm at {k}"),
                ACTIVE_LK => format!("alarm at {l}"),
                _ => format!(
                    "pending {}",
                    self.label_name(pending_event(pair, status).expect("pending"))
                ),
            };
            parts.push(format!("monitor{k}{l} {mon}"));
            match &pair.sup {
                PairSup::Automata(sups) => {
                    for (j, s) in sups.iter().enumerate() {
                        parts.push(format!(
                            "{} {}",
                            s.automaton.name(),
                            s.automaton
                                .state_label(StateId::from_u32(d[self.sup_digit(i, j)]))
                        ));
                    }
                }
                PairSup::Corrected(_) => {
                    let seen = d[self.sup_digit(i, 0)] == 1;
                    parts.push(format!(
                        "K_C'{k}{l} {}",
                        if seen { "planning" } else { "free" }
                    ));
                }
            }
        }
        parts.join(", ")
    }
}

impl ClosedLoop {
    /// The successors of `state`; with `external`, the corrected pair supervisors' decisions
    /// on commands are replaced by `external(before, event)` (the local supervisors of
    /// [`lockstep_locals`]).
    fn expand(&self, state: u64, out: &mut Vec<(u32, u64)>, external: Option<CommandFilter>) {
        let mut d = [0u32; MAX_DIGITS];
        let d = &mut d[..self.digits.len()];
        self.decode(state, d);
        let start = out.len();
        let pending = self.any_pending(d);
        let mut urgent_stop = false;
        let mut next = [0u32; MAX_DIGITS];
        // Plant-generated events.
        for k in 0..self.geometry.followers() {
            let part = &self.plants[k];
            for edge in part
                .automaton
                .edges(StateId::from_u32(d[self.plant_digit(k)]))
            {
                let e = part.to_global[edge.event.index()];
                if pending && self.detection[e as usize].is_some() {
                    continue;
                }
                let nx = &mut next[..d.len()];
                nx.copy_from_slice(d);
                nx[self.plant_digit(k)] = edge.target.as_u32();
                let refused = match external {
                    None => self.corrected_refuses_command(d, e),
                    Some(allow) => !allow(d, e),
                };
                if refused {
                    continue;
                }
                if self.step_others(nx, e).is_some() {
                    urgent_stop |= self.is_stop[e as usize];
                    out.push((e, self.encode(nx)));
                }
            }
        }
        // Monitor-generated events.
        for (i, pair) in self.pairs.iter().enumerate() {
            if let Some(e) = pending_event(pair, d[self.monitor_digit(i)]) {
                let nx = &mut next[..d.len()];
                nx.copy_from_slice(d);
                if external.is_none_or(|allow| allow(d, e)) && self.step_others(nx, e).is_some() {
                    out.push((e, self.encode(nx)));
                }
            }
        }
        if urgent_stop {
            let mut i = start;
            while i < out.len() {
                if self.detection[out[i].0 as usize].is_some() {
                    out.remove(i);
                } else {
                    i += 1;
                }
            }
        }
    }

    /// For a command of the corrected design, the rule is evaluated on the state before the
    /// command (`before`); `true` when a corrected pair supervisor refuses it.
    fn corrected_refuses_command(&self, before: &[u32], e: u32) -> bool {
        if self.uncontrollable[e as usize] {
            return false;
        }
        self.pairs.iter().enumerate().any(|(i, pair)| {
            matches!(pair.sup, PairSup::Corrected(_)) && !self.corrected_allows(i, before, e)
        })
    }
}

/// The regions of the partition as all tuples of `n` regions that are not collision pairs.
pub fn all_safe_tuples(g: &Geometry) -> Vec<Vec<Region>> {
    let p: &Partition = g.partition();
    let n = g.followers();
    let regions: Vec<Region> = p.regions().collect();
    let mut out = Vec::new();
    let mut cur = Vec::with_capacity(n);
    fn rec(
        g: &Geometry,
        regions: &[Region],
        n: usize,
        cur: &mut Vec<Region>,
        out: &mut Vec<Vec<Region>>,
    ) {
        if cur.len() == n {
            out.push(cur.clone());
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
    rec(g, &regions, n, &mut cur, &mut out);
    out
}

/// Parent links of [`lockstep`]: a pair of states, the pair and label it was reached from.
type Parents = rustc_hash::FxHashMap<(u64, u64), Option<((u64, u64), u32)>>;

/// The labels of the path of [`Parents`] links from an initial pair to `at`.
fn path_to(parent: &Parents, mut at: (u64, u64), name: impl Fn(u32) -> String) -> Vec<String> {
    let mut events = Vec::new();
    while let Some(Some((from, l))) = parent.get(&at) {
        events.push(name(*l));
        at = *from;
    }
    events.reverse();
    events
}

/// A decision on a command taken instead of the corrected pair supervisors: `(state digits
/// before the command, command) -> allowed`.
type CommandFilter<'a> = &'a dyn Fn(&[u32], u32) -> bool;

/// A difference between two closed loops found by [`lockstep`]: the events from an initial
/// state to a pair of states that enable different events or disagree on marking.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Difference {
    /// The events of the path.
    pub events: Vec<String>,
    /// What differs at its end.
    pub detail: String,
}

/// Whether two deterministic closed loops over the same initial tuples generate the same
/// behaviour: a breadth-first search over pairs of states (the `i`-th initial state of `a` with
/// the `i`-th of `b`) in which every pair must enable the same events and agree on marking. For
/// deterministic systems this is strong bisimulation (the paper's Definition 4) with marking.
/// Returns the verdict and the number of pairs explored; unknown when a state has two successors
/// under one event or the budget is hit.
pub fn lockstep(
    a: &ClosedLoop,
    b: &ClosedLoop,
    max_pairs: Option<u64>,
) -> (des::Verdict<Difference>, u64) {
    use checker::Model as _;
    if a.initial.len() != b.initial.len() {
        return (
            des::Verdict::Unknown("the closed loops have different initial tuples".into()),
            0,
        );
    }
    let mut parent = Parents::default();
    let mut queue = std::collections::VecDeque::new();
    for (&x, &y) in a.initial.iter().zip(&b.initial) {
        if parent.insert((x, y), None).is_none() {
            queue.push_back((x, y));
        }
    }
    let mut to_a = Vec::with_capacity(b.alphabet.len());
    for e in b.alphabet.ids() {
        match a.alphabet.get(b.alphabet.name(e)) {
            Some(x) => to_a.push(x.as_u32()),
            None => {
                return (
                    des::Verdict::Unknown(format!(
                        "event {} of the second closed loop is not in the first",
                        b.alphabet.name(e)
                    )),
                    0,
                );
            }
        }
    }
    let (mut sa, mut sb) = (Vec::new(), Vec::new());
    while let Some((x, y)) = queue.pop_front() {
        if max_pairs.is_some_and(|m| parent.len() as u64 > m) {
            return (
                des::Verdict::Unknown(format!(
                    "more than {} state pairs",
                    max_pairs.unwrap_or_default()
                )),
                parent.len() as u64,
            );
        }
        sa.clear();
        sb.clear();
        a.successors(x, &mut sa);
        b.successors(y, &mut sb);
        // Alphabets may number events differently: compare and pair in `a`'s numbering.
        let mut na: Vec<(u32, u64)> = sa.clone();
        let mut nb: Vec<(u32, u64)> = sb.iter().map(|&(l, t)| (to_a[l as usize], t)).collect();
        na.sort_unstable();
        nb.sort_unstable();
        if na.windows(2).any(|w| w[0].0 == w[1].0) || nb.windows(2).any(|w| w[0].0 == w[1].0) {
            return (
                des::Verdict::Unknown("a closed loop is nondeterministic".into()),
                parent.len() as u64,
            );
        }
        let same = na.len() == nb.len() && na.iter().zip(&nb).all(|(p, q)| p.0 == q.0);
        if !same || a.is_marked(x) != b.is_marked(y) {
            let only_a: Vec<String> = na
                .iter()
                .filter(|p| !nb.iter().any(|q| q.0 == p.0))
                .map(|p| a.label_name(p.0))
                .collect();
            let only_b: Vec<String> = nb
                .iter()
                .filter(|q| !na.iter().any(|p| p.0 == q.0))
                .map(|q| a.label_name(q.0))
                .collect();
            return (
                des::Verdict::Violated(Difference {
                    events: path_to(&parent, (x, y), |l| a.label_name(l)),
                    detail: format!(
                        "only the first enables {only_a:?}, only the second {only_b:?} \
                         (marked: {} / {})",
                        a.is_marked(x),
                        b.is_marked(y)
                    ),
                }),
                parent.len() as u64,
            );
        }
        for (p, q) in na.iter().zip(&nb) {
            let next = (p.1, q.1);
            if let std::collections::hash_map::Entry::Vacant(v) = parent.entry(next) {
                v.insert(Some(((x, y), p.0)));
                queue.push_back(next);
            }
        }
    }
    (des::Verdict::Holds, parent.len() as u64)
}

/// Obligation 5 for the corrected design: the refined closed loop flown with the local
/// supervisors `P_k(K_C')` of every pair (each knowing its own follower's region and crossing,
/// tracking the other's region from the other's move commands: [`LocalState`]) in lockstep with
/// the same closed loop under the centralized `K_C'` (`central`, built with
/// [`PairSupervisor::Corrected`] for every pair), from every initial tuple.
///
/// The decentralized closed loop is the same plants, modules and monitors with every command
/// decided by the local supervisors instead of `K_C'`; its state is the central one's with the
/// local supervisors' states in a second word (so three and four followers fit). Every pair of
/// states must enable the same events and agree on marking; both are deterministic, so this is
/// bisimulation. `sharing` says which events each local supervisor observes
/// ([`Sharing::moves`] for the corrected design; with less, the local supervisors lose track of
/// each other and the loops differ). Returns the verdict, the number of state pairs and the
/// number of transitions of the pairs explored.
pub fn lockstep_locals(
    central: &ClosedLoop,
    sharing: &dyn Fn(&PairAlphabet) -> Sharing,
    max_pairs: Option<u64>,
) -> Result<(des::Verdict<Difference>, u64, u64), BuildError> {
    use checker::Model as _;
    let p = *central.geometry.partition();
    let mut locals = Vec::new();
    for pair in &central.pairs {
        if !matches!(pair.sup, PairSup::Corrected(_)) {
            return Err(BuildError::Parameter(
                "the local supervisors are those of the corrected design".into(),
            ));
        }
        let alphabet = PairAlphabet::new(&central.names, pair.k, pair.l, &p);
        let mut to_pair = vec![None; central.alphabet.len()];
        for e in 0..alphabet.len() {
            let g = central.alphabet.get(alphabet.name(e)).ok_or_else(|| {
                BuildError::Parameter(format!("event {} not in the closed loop", alphabet.name(e)))
            })?;
            to_pair[g.index()] = Some(e);
        }
        locals.push(Locals {
            sharing: sharing(&alphabet),
            alphabet,
            to_pair,
        });
    }
    let radix = 2 * p.num_regions() as u64;
    let width = 2 * locals.len();
    if (0..width)
        .try_fold(1u64, |a, _| a.checked_mul(radix))
        .is_none()
    {
        return Err(BuildError::Parameter(format!(
            "the {width} local supervisors' states do not fit in 64 bits"
        )));
    }
    let encode = |y: &[u32]| y.iter().rev().fold(0u64, |a, &x| a * radix + u64::from(x));
    let decode = |mut v: u64, y: &mut [u32]| {
        for x in y.iter_mut() {
            *x = (v % radix) as u32;
            v /= radix;
        }
    };
    let mut d = vec![0u32; central.digits.len()];
    let mut y = vec![0u32; width];
    let mut parent = Parents::default();
    let mut queue = std::collections::VecDeque::new();
    for &x in &central.initial {
        central.decode(x, &mut d);
        for (i, pair) in central.pairs.iter().enumerate() {
            let region = |f: usize| {
                let (r, _) = central.layouts[f].decode(&p, d[central.plant_digit(f)] as usize);
                2 * p.index(r) as u32
            };
            y[2 * i] = region(pair.l);
            y[2 * i + 1] = region(pair.k);
        }
        let node = (x, encode(&y));
        if parent.insert(node, None).is_none() {
            queue.push_back(node);
        }
    }
    let (mut sa, mut sb) = (Vec::new(), Vec::new());
    let mut y2 = vec![0u32; width];
    let mut transitions = 0u64;
    while let Some((x, yv)) = queue.pop_front() {
        if max_pairs.is_some_and(|m| parent.len() as u64 > m) {
            return Ok((
                des::Verdict::Unknown(format!(
                    "more than {} state pairs",
                    max_pairs.unwrap_or_default()
                )),
                parent.len() as u64,
                transitions,
            ));
        }
        decode(yv, &mut y);
        sa.clear();
        sb.clear();
        central.successors(x, &mut sa);
        let allow = |before: &[u32], e: u32| {
            let mut scratch = y.clone();
            central
                .locals_step(&locals, before, &mut scratch, e)
                .is_ok()
        };
        central.expand(x, &mut sb, Some(&allow));
        sa.sort_unstable();
        sb.sort_unstable();
        let same = sa.len() == sb.len() && sa.iter().zip(&sb).all(|(a, b)| a.0 == b.0);
        if !same {
            let names = |v: &[(u32, u64)], w: &[(u32, u64)]| -> Vec<String> {
                v.iter()
                    .filter(|a| !w.iter().any(|b| b.0 == a.0))
                    .map(|a| central.label_name(a.0))
                    .collect()
            };
            return Ok((
                des::Verdict::Violated(Difference {
                    events: path_to(&parent, (x, yv), |l| central.label_name(l)),
                    detail: format!(
                        "only K_C' enables {:?}, only the local supervisors {:?}",
                        names(&sa, &sb),
                        names(&sb, &sa)
                    ),
                }),
                parent.len() as u64,
                transitions,
            ));
        }
        central.decode(x, &mut d);
        transitions += sb.len() as u64;
        for &(e, x2) in &sb {
            y2.copy_from_slice(&y);
            central
                .locals_step(&locals, &d, &mut y2, e)
                .map_err(|who| BuildError::Parameter(format!("{who} refused an allowed event")))?;
            let next = (x2, encode(&y2));
            if let std::collections::hash_map::Entry::Vacant(v) = parent.entry(next) {
                v.insert(Some(((x, yv), e)));
                queue.push_back(next);
            }
        }
    }
    Ok((des::Verdict::Holds, parent.len() as u64, transitions))
}
