//! The decomposition of the corrected design `K_C'` into local supervisors: obligation 3 (the
//! paper's `A_C ≅ P_1(A_C) || P_2(A_C)`, section V and Theorem 1) for the corrected design, and
//! the local supervisors that obligation 5 flies.
//!
//! [`crate::corrected`] states `K_C'` as rules over the pair's regions. Here it is an automaton
//! over the pair's events `E_k ∪ E_l` ([`KcPrime`]): a state is what the rules read, namely both
//! followers' regions, whether each is crossing (and in which direction) and whether an alarm of
//! the pair has been seen. Its uncontrollable events are those the plants and the monitor can
//! produce (a detection only at the end of a crossing, alarms and `Clr` at any time); its
//! commands follow the rules (one mover at a time, free flight while no alarm has been seen and
//! the pair is not an alarm pair, the plan otherwise); it never requests `Stop` nor releases. It
//! has one initial state per initial region pair (the team starts knowing where everyone is:
//! `SOUNDNESS.md`), so decomposability is decided from every initial pair at once.
//!
//! **The direct test from every root** ([`direct_test`]). Each follower observes its own events,
//! the pair's events (alarms, `Clr`, `Stop`, releases: the paper's shared `Ex`) and the events of
//! the other follower that a [`Sharing`] gives it. The projections `P_k(K_C')` are built on the
//! fly by subset construction over the unobserved events and explored in lockstep with `K_C'`: a
//! breadth-first search over triples (state of `K_C'`, state of `P_k`, state of `P_l`) from every
//! root, `des::lockstep`'s search in parallel rounds (this module writes only the expansion of a
//! triple and its visited set, keyed by `K_C'`'s state). `P_k || P_l` enables an event when every follower observing it enables it in its
//! projection; the search fails with a shortest string after which `P_k(K_C') || P_l(K_C')` and
//! `K_C'` disagree. Both sides are deterministic, so language equality from every root is what
//! holds when the search ends without a disagreement.
//!
//! **The sharing.** With the paper's sharing ([`Sharing::paper`]) `K_C'` is not decomposable: a
//! follower cannot tell when the other's crossing ends, nor where the other is. Sharing each
//! follower's four move commands with the other ([`Sharing::moves`], eight extra observations) is
//! enough: the follower that is not moving refuses the other's commands while it is itself
//! crossing, and each tracks the other's region from its commands. [`necessity`] shows that none
//! of the eight can be dropped, each with a witness.
//!
//! **The local supervisors.** [`LocalState`] is a follower's local supervisor written by hand
//! (own region and crossing, the other's region as its commands announce it, the alarm flag).
//! With `check_locals`, the search also checks that it enables exactly what the projection
//! enables in every reachable triple, so the local supervisors [`crate::closedloop`] flies are
//! the projections `P_k(K_C')`.

use std::collections::HashSet;

use des::Verdict;
use des::lockstep::{Batch, End, ExpandShared, Search, SeenAmong, SetStore, Step};
use rustc_hash::FxHashMap;

use crate::corrected::Plan;
use crate::geometry::Geometry;
use crate::models::Names;
use crate::partition::{Direction, Partition, Region};

/// The largest partition the packed states of this module hold (10 bits of region index).
pub const MAX_REGIONS: usize = 1 << 10;

/// What an event of a pair's alphabet is; side 0 is follower `k`, side 1 follower `l`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PairEvent {
    /// A move command (`Cr+`, `Cr-`, `Ct+`, `Ct-`) of a side.
    Move(usize, Direction),
    /// `C0` of a side.
    Hover(usize),
    /// A detection of a side, by region index.
    Detect(usize, usize),
    /// One of the pair's four alarms.
    Alarm,
    /// One of the pair's two `Clr` events.
    Clear,
    /// A stop request or a release (`K_C'` never uses them).
    StopOrRelease,
}

/// The alphabet `E_k ∪ E_l` of a pair, numbered: for each side its four moves, `C0` and its
/// detections, then the pair's events in the order of [`Names::pair_events`].
#[derive(Clone, Debug)]
pub struct PairAlphabet {
    names: Vec<String>,
    kinds: Vec<PairEvent>,
    regions: usize,
}

impl PairAlphabet {
    /// The alphabet of pair `(k, l)` of a team with `names`, over partition `p`.
    pub fn new(names: &Names, k: usize, l: usize, p: &Partition) -> Self {
        let mut out = Self {
            names: Vec::new(),
            kinds: Vec::new(),
            regions: p.num_regions(),
        };
        for (side, f) in [k, l].into_iter().enumerate() {
            for d in Direction::ALL {
                out.names.push(names.command(f, d));
                out.kinds.push(PairEvent::Move(side, d));
            }
            out.names.push(names.hover(f));
            out.kinds.push(PairEvent::Hover(side));
            for (i, r) in p.regions().enumerate() {
                out.names.push(names.detection(f, r));
                out.kinds.push(PairEvent::Detect(side, i));
            }
        }
        for (i, e) in names.pair_events(k, l).into_iter().enumerate() {
            out.names.push(e.name);
            out.kinds.push(match i {
                0..4 => PairEvent::Alarm,
                4..8 => PairEvent::StopOrRelease,
                _ => PairEvent::Clear,
            });
        }
        out
    }

    /// The number of events.
    pub fn len(&self) -> usize {
        self.names.len()
    }

    /// Whether the alphabet is empty (never: every pair has its own events).
    pub fn is_empty(&self) -> bool {
        self.names.is_empty()
    }

    /// The event's name.
    pub fn name(&self, e: usize) -> &str {
        &self.names[e]
    }

    /// What the event is.
    pub fn kind(&self, e: usize) -> PairEvent {
        self.kinds[e]
    }

    fn side_base(&self, side: usize) -> usize {
        side * (5 + self.regions)
    }

    /// The id of a side's move command.
    pub fn move_id(&self, side: usize, d: Direction) -> usize {
        self.side_base(side) + d.index()
    }

    fn hover_id(&self, side: usize) -> usize {
        self.side_base(side) + 4
    }

    fn detect_id(&self, side: usize, region: usize) -> usize {
        self.side_base(side) + 5 + region
    }

    fn pair_base(&self) -> usize {
        2 * (5 + self.regions)
    }

    /// The side that owns the event (`None` for the pair's events).
    pub fn owner(&self, e: usize) -> Option<usize> {
        match self.kinds[e] {
            PairEvent::Move(s, _) | PairEvent::Hover(s) | PairEvent::Detect(s, _) => Some(s),
            _ => None,
        }
    }
}

/// Which events each follower of a pair observes: its own, the pair's, and the other's events
/// this sharing gives it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Sharing {
    observes: [Vec<bool>; 2],
}

impl Sharing {
    /// The paper's sharing: `E_k ∩ E_l` is the pair's events.
    pub fn paper(a: &PairAlphabet) -> Self {
        let side = |s: usize| (0..a.len()).map(|e| a.owner(e) != Some(1 - s)).collect();
        Self {
            observes: [side(0), side(1)],
        }
    }

    /// The corrected design's sharing: the paper's, and each follower observes the other's four
    /// move commands.
    pub fn moves(a: &PairAlphabet) -> Self {
        let mut s = Self::paper(a);
        for side in 0..2 {
            for d in Direction::ALL {
                s.observes[side][a.move_id(1 - side, d)] = true;
            }
        }
        s
    }

    /// This sharing with event `e` no longer observed by `side`.
    pub fn without(&self, side: usize, e: usize) -> Self {
        let mut s = self.clone();
        s.observes[side][e] = false;
        s
    }

    /// Whether `side` observes `e`.
    pub fn observes(&self, side: usize, e: usize) -> bool {
        self.observes[side][e]
    }

    /// The other follower's events each side observes: `(side, event)`.
    pub fn extra(&self, a: &PairAlphabet) -> Vec<(usize, usize)> {
        (0..2)
            .flat_map(|s| {
                (0..a.len())
                    .filter(move |&e| a.owner(e) == Some(1 - s) && self.observes[s][e])
                    .map(move |e| (s, e))
            })
            .collect()
    }
}

/// A state of `K_C'`: regions (by index), crossings (0 idle, `1 + direction` crossing), alarm
/// seen. Packed into 27 bits.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Joint {
    r: [usize; 2],
    mv: [usize; 2],
    seen: bool,
}

impl Joint {
    fn pack(self) -> u32 {
        (self.r[0]
            | self.r[1] << 10
            | self.mv[0] << 20
            | self.mv[1] << 23
            | usize::from(self.seen) << 26) as u32
    }

    fn unpack(q: u32) -> Self {
        let q = q as usize;
        Self {
            r: [q & 0x3ff, (q >> 10) & 0x3ff],
            mv: [(q >> 20) & 7, (q >> 23) & 7],
            seen: (q >> 26) & 1 == 1,
        }
    }
}

/// The state of a follower's local supervisor under [`Sharing::moves`] (the hand-written form
/// of `P_k(K_C')`): its own region and crossing, the other's region as the other's commands
/// announce it, and whether an alarm of the pair has been seen. Regions are indices of the
/// partition; `crossing` is 0 when idle, `1 + direction` while crossing.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LocalState {
    /// Own region.
    pub own: usize,
    /// Own crossing (0 idle, `1 + Direction::index` crossing).
    pub crossing: usize,
    /// The other follower's region, or the end of its crossing once commanded.
    pub other: usize,
    /// Whether an alarm of the pair has been seen.
    pub seen: bool,
}

impl LocalState {
    fn pack(self) -> u32 {
        (self.own | self.crossing << 10 | self.other << 13 | usize::from(self.seen) << 23) as u32
    }

    fn unpack(h: u32) -> Self {
        let h = h as usize;
        Self {
            own: h & 0x3ff,
            crossing: (h >> 10) & 7,
            other: (h >> 13) & 0x3ff,
            seen: (h >> 23) & 1 == 1,
        }
    }

    /// The transition of the local supervisor of `side` (0 for `k`, 1 for `l`) on an event it
    /// observes, `None` when it refuses it. `permits(regions, seen, who, d)` is the rule of
    /// `K_C'` ([`crate::corrected::Plan::permits`] with the neighbour existing) and
    /// `destination(r, d)` the region a crossing in `d` from `r` ends in.
    ///
    /// It refuses a move of either follower while its own follower is crossing (the other
    /// follower's supervisor cannot see that crossing end), and a move the rule forbids at the
    /// regions it knows; it tracks the other's region from the other's commands.
    pub fn step(
        self,
        side: usize,
        kind: PairEvent,
        permits: impl Fn([usize; 2], bool, usize, Direction) -> bool,
        destination: impl Fn(usize, Direction) -> Option<usize>,
    ) -> Option<Self> {
        let mut s = self;
        let mut regions = [0; 2];
        regions[side] = s.own;
        regions[1 - side] = s.other;
        match kind {
            PairEvent::Move(who, d) => {
                if s.crossing != 0 || !permits(regions, s.seen, who, d) {
                    return None;
                }
                if who == side {
                    s.crossing = 1 + d.index();
                } else {
                    s.other = destination(s.other, d)?;
                }
            }
            PairEvent::Hover(_) => {
                if s.crossing != 0 {
                    return None;
                }
            }
            PairEvent::Detect(_, x) => {
                let d = Direction::ALL[s.crossing.checked_sub(1)?];
                if destination(s.own, d) != Some(x) {
                    return None;
                }
                s.own = x;
                s.crossing = 0;
            }
            PairEvent::Alarm => s.seen = true,
            PairEvent::Clear => {}
            PairEvent::StopOrRelease => return None,
        }
        Some(s)
    }
}

/// The corrected design of one pair as an automaton over the pair's events.
#[derive(Clone, Debug)]
pub struct KcPrime<'a> {
    geometry: &'a Geometry,
    k: usize,
    l: usize,
    alphabet: PairAlphabet,
    /// The rules tabulated: bit `4 * who + direction` of `permitted[2 * (r0 * n + r1) + seen]`.
    permitted: Vec<u8>,
    /// `destination[4 * r + direction]`: the region a crossing ends in (`u16::MAX`: none).
    destination: Vec<u16>,
    /// The pair's events enabled in every state (alarms and `Clr`).
    always: Vec<usize>,
}

impl<'a> KcPrime<'a> {
    /// `K_C'` of pair `(k, l)` of `geometry` with its `plan`; `None` when the partition has
    /// more than [`MAX_REGIONS`] regions.
    pub fn new(geometry: &'a Geometry, plan: &'a Plan, k: usize, l: usize) -> Option<Self> {
        let p = geometry.partition();
        let n = p.num_regions();
        if n > MAX_REGIONS {
            return None;
        }
        let mut destination = vec![u16::MAX; 4 * n];
        for (i, r) in p.regions().enumerate() {
            for (d, to) in p.neighbours(r) {
                destination[4 * i + d.index()] = p.index(to) as u16;
            }
        }
        let mut permitted = vec![0u8; 2 * n * n];
        for (i0, r0) in p.regions().enumerate() {
            for (i1, r1) in p.regions().enumerate() {
                for seen in [false, true] {
                    let mut bits = 0u8;
                    for (who, r) in [(0, r0), (1, r1)] {
                        for (d, _) in p.neighbours(r) {
                            if plan.permits(geometry, k, l, r0, r1, seen, who, d) {
                                bits |= 1 << (4 * who + d.index());
                            }
                        }
                    }
                    permitted[2 * (i0 * n + i1) + usize::from(seen)] = bits;
                }
            }
        }
        let alphabet = PairAlphabet::new(&Names::new(geometry.followers()), k, l, p);
        let always = (alphabet.pair_base()..alphabet.len())
            .filter(|&e| alphabet.kind(e) != PairEvent::StopOrRelease)
            .collect();
        Some(Self {
            geometry,
            k,
            l,
            alphabet,
            permitted,
            destination,
            always,
        })
    }

    /// The pair's alphabet.
    pub fn alphabet(&self) -> &PairAlphabet {
        &self.alphabet
    }

    fn partition(&self) -> &Partition {
        self.geometry.partition()
    }

    fn region(&self, i: usize) -> Region {
        self.partition().region(i)
    }

    /// Whether the rules let `who` start a crossing in `d` with the pair at regions `r`.
    fn permits(&self, r: [usize; 2], seen: bool, who: usize, d: Direction) -> bool {
        let n = self.alphabet.regions;
        self.permitted[2 * (r[0] * n + r[1]) + usize::from(seen)] & (1 << (4 * who + d.index()))
            != 0
    }

    /// The region a crossing in `d` from region `r` ends in.
    fn destination(&self, r: usize, d: Direction) -> Option<usize> {
        let t = self.destination[4 * r + d.index()];
        (t != u16::MAX).then_some(t as usize)
    }

    /// The pair's followers `(k, l)`.
    pub fn pair(&self) -> (usize, usize) {
        (self.k, self.l)
    }

    /// The initial state of `K_C'` with the pair in regions `rk`, `rl` (idle, no alarm seen).
    pub fn root(&self, rk: Region, rl: Region) -> u32 {
        let p = self.partition();
        Joint {
            r: [p.index(rk), p.index(rl)],
            mv: [0, 0],
            seen: false,
        }
        .pack()
    }

    /// The transition of `K_C'` from packed state `q` on event `e` (`None`: not enabled).
    #[inline]
    pub fn step(&self, q: u32, e: usize) -> Option<u32> {
        let mut j = Joint::unpack(q);
        match self.alphabet.kind(e) {
            PairEvent::Move(s, d) => {
                if j.mv != [0, 0] || !self.permits(j.r, j.seen, s, d) {
                    return None;
                }
                j.mv[s] = 1 + d.index();
            }
            PairEvent::Hover(s) => {
                if j.mv[s] != 0 {
                    return None;
                }
            }
            PairEvent::Detect(s, x) => {
                let d = Direction::ALL[j.mv[s].checked_sub(1)?];
                if self.destination(j.r[s], d) != Some(x) {
                    return None;
                }
                j.r[s] = x;
                j.mv[s] = 0;
            }
            PairEvent::Alarm => j.seen = true,
            PairEvent::Clear => {}
            PairEvent::StopOrRelease => return None,
        }
        Some(j.pack())
    }

    /// The events enabled at `q`, appended to `out` (the `Clr` self-loops included; stop
    /// requests and releases, never enabled, left out).
    #[inline]
    pub fn candidates(&self, q: u32, out: &mut Vec<usize>) {
        let j = Joint::unpack(q);
        let a = &self.alphabet;
        let n = a.regions;
        let bits = if j.mv == [0, 0] {
            self.permitted[2 * (j.r[0] * n + j.r[1]) + usize::from(j.seen)]
        } else {
            0
        };
        for s in 0..2 {
            for d in Direction::ALL {
                if bits & (1 << (4 * s + d.index())) != 0 {
                    out.push(a.move_id(s, d));
                }
            }
            if j.mv[s] == 0 {
                out.push(a.hover_id(s));
            } else if let Some(x) = self.destination(j.r[s], Direction::ALL[j.mv[s] - 1]) {
                out.push(a.detect_id(s, x));
            }
        }
        out.extend_from_slice(&self.always);
    }

    /// The events enabled at `q` that `side` does not observe, appended to `out` (what
    /// [`Self::candidates`] gives, without the observed events).
    #[inline]
    fn unobserved(&self, q: u32, sharing: &Sharing, side: usize, out: &mut Vec<usize>) {
        let j = Joint::unpack(q);
        let a = &self.alphabet;
        let n = a.regions;
        let bits = if j.mv == [0, 0] {
            self.permitted[2 * (j.r[0] * n + j.r[1]) + usize::from(j.seen)]
        } else {
            0
        };
        let mut push = |e: usize| {
            if !sharing.observes(side, e) {
                out.push(e);
            }
        };
        for s in 0..2 {
            if bits != 0 {
                for d in Direction::ALL {
                    if bits & (1 << (4 * s + d.index())) != 0 {
                        push(a.move_id(s, d));
                    }
                }
            }
            if j.mv[s] == 0 {
                push(a.hover_id(s));
            } else if let Some(x) = self.destination(j.r[s], Direction::ALL[j.mv[s] - 1]) {
                push(a.detect_id(s, x));
            }
        }
        for &e in &self.always {
            push(e);
        }
    }

    fn local_root(&self, side: usize, rk: Region, rl: Region) -> u32 {
        let p = self.partition();
        let r = [p.index(rk), p.index(rl)];
        LocalState {
            own: r[side],
            crossing: 0,
            other: r[1 - side],
            seen: false,
        }
        .pack()
    }

    /// The hand-written local supervisor of `side` ([`LocalState::step`]) on packed states.
    fn local(&self, side: usize, h: u32, e: usize) -> Option<u32> {
        LocalState::unpack(h)
            .step(
                side,
                self.alphabet.kind(e),
                |r, seen, who, d| self.permits(r, seen, who, d),
                |r, d| self.destination(r, d),
            )
            .map(LocalState::pack)
    }

    /// The state's name: the pair's regions.
    pub fn describe(&self, q: u32) -> String {
        let j = Joint::unpack(q);
        format!("{} / {}", self.region(j.r[0]), self.region(j.r[1]))
    }
}

/// The region pairs of followers `k`, `l` that are not collision pairs: the roots of
/// [`direct_test`] for obligation 3.
pub fn roots(g: &Geometry, k: usize, l: usize) -> Vec<(Region, Region)> {
    let p = g.partition();
    p.regions()
        .flat_map(|rk| p.regions().map(move |rl| (rk, rl)))
        .filter(|&(rk, rl)| !g.is_collision(k, rk, l, rl))
        .collect()
}

/// A triple of [`direct_relation`]: the state of `K_C'` and the two projections' states, each
/// a set of states of `K_C'` (sorted).
pub type Triple = (u32, Vec<u32>, Vec<u32>);

/// A disagreement found by [`direct_test`].
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SplitWitness {
    /// The initial regions of the pair.
    pub initial: (Region, Region),
    /// The events from there.
    pub events: Vec<String>,
    /// The regions of the pair after them (as `K_C'` knows them).
    pub regions: String,
    /// What disagrees after them.
    pub detail: String,
}

/// What [`direct_test`] found.
#[derive(Clone, Debug)]
pub struct SplitOutcome {
    /// Holds when `K_C' ≅ P_k(K_C') || P_l(K_C')` from every root (and, when asked, the
    /// hand-written local supervisors equal the projections).
    pub verdict: Verdict<SplitWitness>,
    /// Triples explored.
    pub states: u64,
    /// Transitions of the triples.
    pub transitions: u64,
}

/// The states of one projection met so far: sets of states of `K_C'`, closed under the
/// unobserved events. A set of one or two states is its own code (the common case under
/// [`Sharing::moves`]); larger sets are interned in a [`SetStore`] and coded by id with the top
/// bit set.
#[derive(Default)]
struct Sets(SetStore);

const LARGE: u64 = 1 << 63;

impl Sets {
    /// The code of a nonempty `set` (sorted, without duplicates).
    fn encode(&mut self, set: &[u32]) -> u64 {
        self.code(set)
            .unwrap_or_else(|| LARGE | u64::from(self.0.intern(set)))
    }

    /// The code of a nonempty `set` (sorted, without duplicates) when it is small or already
    /// interned.
    fn code(&self, set: &[u32]) -> Option<u64> {
        match *set {
            [a] => Some(u64::from(a)),
            [a, b] => Some(u64::from(a) | (u64::from(b) + 1) << 32),
            _ => self.0.get(set).map(|id| LARGE | u64::from(id)),
        }
    }

    /// The members of the set coded `code`, into `out` (cleared first).
    fn members(&self, code: u64, out: &mut Vec<u32>) {
        out.clear();
        if code & LARGE != 0 {
            out.extend_from_slice(self.0.members((code & !LARGE) as u32));
        } else {
            out.push(code as u32);
            let b = code >> 32;
            if b != 0 {
                out.push((b - 1) as u32);
            }
        }
    }
}

/// The closure of `set` under the events `side` does not observe, sorted and without
/// duplicates. Sets are small under [`Sharing::moves`] (at most a crossing of the other
/// follower is unobserved), so membership is a scan until a set grows large.
fn closure(kc: &KcPrime, sharing: &Sharing, side: usize, set: &mut Vec<u32>, buf: &mut Vec<usize>) {
    set.sort_unstable();
    set.dedup();
    let mut big: Option<HashSet<u32>> = None;
    let mut i = 0;
    while i < set.len() {
        let q = set[i];
        i += 1;
        buf.clear();
        kc.unobserved(q, sharing, side, buf);
        for &e in buf.iter() {
            let Some(t) = kc.step(q, e) else { continue };
            let new = match &mut big {
                Some(h) => h.insert(t),
                None => !set.contains(&t),
            };
            if new {
                set.push(t);
                if big.is_none() && set.len() > 32 {
                    big = Some(set.iter().copied().collect());
                }
            }
        }
    }
    set.sort_unstable();
    set.dedup();
}

/// A triple of the lockstep search: `K_C'`'s state with the first local supervisor's (bits
/// 32..), the two projections' set codes, the second local supervisor's state.
type Node = [u64; 4];

/// A set code of a successor not interned yet (a set of three or more states met by a worker
/// of [`direct_test`]): the index of the set in the task's notes. Bit 62 is free in both other
/// forms of code (a state of `K_C'` has 27 bits).
const PENDING: u64 = 1 << 62;

/// The triples met so far, found by `K_C'`'s state in the search's list of them: a dense table
/// of chain heads indexed by the state (or a hash map of them when the table would be large for
/// the budget), chained through `next`. The search's visited set ([`SeenAmong`]): a triple is
/// held once, in the search's list.
struct Visited {
    heads: Heads,
    next: Vec<u32>,
    regions: usize,
}

enum Heads {
    Dense(Vec<u32>),
    Sparse(FxHashMap<u32, u32>),
}

const NIL: u32 = u32::MAX;

impl Visited {
    fn new(regions: usize, max_states: Option<u64>) -> Self {
        let slots = regions * regions * 50;
        // A bounded search touches a few of the slots: a hash map is cheaper to start.
        let heads = if max_states.is_none_or(|m| m.saturating_mul(8) >= slots as u64) {
            Heads::Dense(vec![NIL; slots])
        } else {
            Heads::Sparse(FxHashMap::default())
        };
        Self {
            heads,
            next: Vec::new(),
            regions,
        }
    }

    /// The slot of `K_C'`'s packed state `q`.
    fn slot(&self, q: u32) -> usize {
        let j = Joint::unpack(q);
        (((j.r[0] * self.regions + j.r[1]) * 5 + j.mv[0]) * 5 + j.mv[1]) * 2 + usize::from(j.seen)
    }
}

impl SeenAmong<Node> for Visited {
    fn insert(&mut self, met: &[Node], node: &Node) -> bool {
        let slot = self.slot(node[0] as u32);
        let head = match &mut self.heads {
            Heads::Dense(v) => &mut v[slot],
            Heads::Sparse(m) => m.entry(slot as u32).or_insert(NIL),
        };
        let mut i = *head;
        while i != NIL {
            let x = &met[i as usize];
            // Field by field: the first differs most often, and no call to `memcmp`.
            if x[0] == node[0] && x[1] == node[1] && x[2] == node[2] && x[3] == node[3] {
                return false;
            }
            i = self.next[i as usize];
        }
        self.next.push(*head);
        *head = met.len() as u32;
        true
    }
}

/// The scratch buffers of a worker.
struct Scratch {
    buf: Vec<usize>,
    events: Vec<usize>,
    mark: Vec<bool>,
    members: [Vec<u32>; 2],
    next_set: Vec<u32>,
    /// Per triple and side: the successor sets (before closure) already coded, as ranges of
    /// `memo_keys`, with their codes.
    memo: [Vec<(usize, usize, u64)>; 2],
    memo_keys: Vec<u32>,
}

impl Scratch {
    fn new(events: usize) -> Self {
        Self {
            buf: Vec::new(),
            events: Vec::new(),
            mark: vec![false; events],
            members: [Vec::new(), Vec::new()],
            next_set: Vec::new(),
            memo: [Vec::new(), Vec::new()],
            memo_keys: Vec::new(),
        }
    }
}

/// Whether two short sets are equal (element by element: they have one or two states most
/// of the time, shorter than a call to `memcmp`).
#[inline]
fn same(a: &[u32], b: &[u32]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x == y)
}

/// The code of the closed set `set`: its [`Sets`] code when it is small or already interned,
/// else a [`PENDING`] code of `pending`.
fn code_of(store: &Sets, set: &[u32], pending: &mut Vec<Vec<u32>>) -> u64 {
    store.code(set).unwrap_or_else(|| {
        pending.push(set.to_vec());
        PENDING | (pending.len() - 1) as u64
    })
}

/// The lockstep of [`direct_test`] as a search of [`des::lockstep`] (in rounds): a node is a
/// triple of `K_C'`'s state, the projections' states and, with `check_locals`, the local
/// supervisors' states; the projections' sets are interned in `store`.
struct Lockstep<'a> {
    kc: &'a KcPrime<'a>,
    sharing: &'a Sharing,
    check_locals: bool,
    store: [Sets; 2],
}

impl Lockstep<'_> {
    /// The triple of the initial regions `(rk, rl)`.
    fn root(&mut self, rk: Region, rl: Region) -> Node {
        let q = self.kc.root(rk, rl);
        let (mut set, mut buf) = (Vec::new(), Vec::new());
        let mut s = [0u64; 2];
        for (side, code) in s.iter_mut().enumerate() {
            set.clear();
            set.push(q);
            closure(self.kc, self.sharing, side, &mut set, &mut buf);
            *code = self.store[side].encode(&set);
        }
        let h = if self.check_locals {
            [self.kc.local_root(0, rk, rl), self.kc.local_root(1, rk, rl)]
        } else {
            [NIL, NIL]
        };
        [
            u64::from(q) | u64::from(h[0]) << 32,
            s[0],
            s[1],
            u64::from(h[1]),
        ]
    }

    /// The events enabled somewhere in either projection's state (`x.members`) that its
    /// follower observes, sorted, into `x.events` (the candidates of a state in both sets
    /// computed once).
    fn events(&self, x: &mut Scratch) {
        x.events.clear();
        let [m0, m1] = &x.members;
        for (i, &p) in m0.iter().chain(m1.iter()).enumerate() {
            let first = i < m0.len();
            if !first && m0.contains(&p) {
                continue;
            }
            let sides = [first, !first || m1.contains(&p)];
            x.buf.clear();
            self.kc.candidates(p, &mut x.buf);
            for &e in &x.buf {
                if !x.mark[e] && (0..2).any(|side| sides[side] && self.sharing.observes(side, e)) {
                    x.mark[e] = true;
                    x.events.push(e);
                }
            }
        }
        x.events.sort_unstable();
        for &e in &x.events {
            x.mark[e] = false;
        }
    }

    /// The step on `e` (which `side` observes) of that side's projection state `code`, whose
    /// members are in `x.members[side]`: the code of the closed successor set, `None` when no
    /// member has `e`. `q`, a member, steps to `global`.
    fn project(
        &self,
        side: usize,
        e: usize,
        (q, global): (u32, Option<u32>),
        code: u64,
        x: &mut Scratch,
        pending: &mut Vec<Vec<u32>>,
    ) -> Option<u64> {
        x.next_set.clear();
        x.next_set.extend(
            x.members[side]
                .iter()
                .filter_map(|&p| if p == q { global } else { self.kc.step(p, e) }),
        );
        x.next_set.sort_unstable();
        x.next_set.dedup();
        if x.next_set.is_empty() {
            return None;
        }
        if same(&x.next_set, &x.members[side]) {
            return Some(code); // a self-loop on every state of the (closed) set
        }
        if let Some(&(_, _, c)) = x.memo[side]
            .iter()
            .find(|&&(at, len, _)| same(&x.memo_keys[at..at + len], &x.next_set))
        {
            return Some(c); // alarms: several events lead to the same set
        }
        let at = x.memo_keys.len();
        x.memo_keys.extend_from_slice(&x.next_set);
        closure(self.kc, self.sharing, side, &mut x.next_set, &mut x.buf);
        let c = code_of(&self.store[side], &x.next_set, pending);
        x.memo[side].push((at, x.memo_keys.len() - at, c));
        Some(c)
    }

    /// The disagreement of `side`'s local supervisor (allowing `e` when `local`) with its
    /// projection.
    fn local_differs(&self, side: usize, e: usize, local: bool) -> String {
        let uav = [self.kc.k, self.kc.l][side] + 1;
        let verb = |allows: bool| if allows { "allows" } else { "refuses" };
        format!(
            "the local supervisor of UAV{uav} {} {} but P_{uav}(K_C') {} it",
            verb(local),
            self.kc.alphabet.name(e),
            verb(!local),
        )
    }

    /// The disagreement of the team (allowing `e` when `joint`) with `K_C'`.
    fn joint_differs(&self, e: usize, joint: bool) -> String {
        let (k, l, name) = (self.kc.k + 1, self.kc.l + 1, self.kc.alphabet.name(e));
        if joint {
            format!("P_{k}(K_C') || P_{l}(K_C') allows {name}, K_C' does not")
        } else {
            format!("K_C' allows {name}, P_{k}(K_C') || P_{l}(K_C') does not")
        }
    }

    /// The witness of a disagreement `detail` at `node`, reached from `root` on `trace`.
    fn witness(&self, trace: &[u32], root: Node, node: Node, detail: String) -> SplitWitness {
        let r = Joint::unpack(root[0] as u32);
        SplitWitness {
            initial: (self.kc.region(r.r[0]), self.kc.region(r.r[1])),
            events: trace
                .iter()
                .map(|&e| self.kc.alphabet.name(e as usize).to_string())
                .collect(),
            regions: self.kc.describe(node[0] as u32),
            detail,
        }
    }

    /// `node` as a [`Triple`].
    fn triple(&self, node: &Node, m: &mut [Vec<u32>; 2]) -> Triple {
        self.store[0].members(node[1], &mut m[0]);
        self.store[1].members(node[2], &mut m[1]);
        (node[0] as u32, m[0].clone(), m[1].clone())
    }
}

impl ExpandShared for Lockstep<'_> {
    type Node = Node;
    type Label = u32;
    type Found = String;
    type Scratch = Scratch;
    /// Sets of three or more states met and not interned yet.
    type Notes = Vec<Vec<u32>>;

    fn scratch(&self) -> Scratch {
        Scratch::new(self.kc.alphabet.len())
    }

    /// Expands one triple: its successors in event order, and the first disagreement at it.
    fn expand(
        &self,
        &node: &Node,
        x: &mut Scratch,
        out: &mut Batch<Node, u32, Vec<Vec<u32>>>,
    ) -> Step<String> {
        let [qh, s0, s1, h1] = node;
        let (q, h0) = (qh as u32, (qh >> 32) as u32);
        x.memo[0].clear();
        x.memo[1].clear();
        x.memo_keys.clear();
        self.store[0].members(s0, &mut x.members[0]);
        self.store[1].members(s1, &mut x.members[1]);
        self.events(x);
        // The first alarm's observers and whether it was a transition: every alarm does the
        // same to K_C', the projections and the local supervisors (they read only that it is
        // an alarm), so a later alarm seen by the same followers leads to the same triple.
        let mut alarm: Option<([bool; 2], bool)> = None;
        for i in 0..x.events.len() {
            let e = x.events[i];
            let kind = self.kc.alphabet.kind(e);
            if kind == PairEvent::Clear {
                // A self-loop of every state of K_C' and of the local supervisors (see `step`
                // and `local`), hence of every projection state: the triple itself.
                out.met(1);
                continue;
            }
            if kind == PairEvent::Alarm {
                let observers = [self.sharing.observes(0, e), self.sharing.observes(1, e)];
                if let Some((first, counted)) = alarm
                    && first == observers
                {
                    out.met(u64::from(counted));
                    continue;
                }
                alarm = Some((observers, false));
            }
            let global = self.kc.step(q, e);
            let mut t = [Some(s0), Some(s1)];
            let mut h = [h0, h1 as u32];
            for side in 0..2 {
                if !self.sharing.observes(side, e) {
                    continue;
                }
                let code = [s0, s1][side];
                t[side] = self.project(side, e, (q, global), code, x, &mut out.notes);
                if self.check_locals {
                    let local = self.kc.local(side, h[side], e);
                    if local.is_some() != t[side].is_some() {
                        return Step::Stop(self.local_differs(side, e, local.is_some()));
                    }
                    if let Some(l) = local {
                        h[side] = l;
                    }
                }
            }
            let joint = t[0].is_some() && t[1].is_some();
            if joint != global.is_some() {
                return Step::Stop(self.joint_differs(e, joint));
            }
            let (Some(g), Some(t0), Some(t1)) = (global, t[0], t[1]) else {
                continue;
            };
            if let Some((_, counted)) = alarm.as_mut()
                && kind == PairEvent::Alarm
            {
                *counted = true;
            }
            let next = [
                u64::from(g) | u64::from(h[0]) << 32,
                t0,
                t1,
                u64::from(h[1]),
            ];
            if next == node {
                out.met(1);
            } else {
                out.push(e as u32, next);
            }
        }
        Step::Go
    }

    /// Interns the sets a worker left [`PENDING`], in the search's order.
    fn settle(&mut self, pending: &Vec<Vec<u32>>, node: &mut Node) {
        for side in 0..2 {
            let code = node[1 + side];
            if code & PENDING != 0 && code & LARGE == 0 {
                node[1 + side] = self.store[side].encode(&pending[(code & !PENDING) as usize]);
            }
        }
    }
}

/// Decides `K_C' ≅ P_k(K_C') || P_l(K_C')` under `sharing` from every root in `roots` (see the
/// module docs); with `check_locals` also that [`LocalState::step`] is the projection (only for
/// [`Sharing::moves`]). `max_states` bounds the triples (verdict unknown beyond).
///
/// The search is [`des::lockstep`]'s breadth-first search in rounds ([`Search::run_rounds`]):
/// its result (counts, the first disagreement and its shortest witness, where a budget stops
/// it) is that of the sequential search that expands the triples one by one in the order they
/// were met. Rounds of 2^15 consecutive triples are expanded in parallel on the current rayon
/// pool, then their successors are merged into the visited set in that order, one triple after
/// the other.
pub fn direct_test(
    kc: &KcPrime,
    sharing: &Sharing,
    roots: &[(Region, Region)],
    check_locals: bool,
    max_states: Option<u64>,
) -> SplitOutcome {
    search(kc, sharing, roots, check_locals, max_states, false).0
}

/// [`direct_test`] without the local supervisors' check, with the triples it explored: when
/// the verdict holds, every reachable triple, a relation that contains the roots' triples and
/// is closed under the lockstep (the certificate of obligation 3, issue 15), in the order met.
pub fn direct_relation(
    kc: &KcPrime,
    sharing: &Sharing,
    roots: &[(Region, Region)],
    max_states: Option<u64>,
) -> (SplitOutcome, Vec<Triple>) {
    search(kc, sharing, roots, false, max_states, true)
}

/// The search of [`direct_test`] and [`direct_relation`] (the triples kept with `keep`, when
/// it holds).
fn search(
    kc: &KcPrime,
    sharing: &Sharing,
    roots: &[(Region, Region)],
    check_locals: bool,
    max_states: Option<u64>,
    keep: bool,
) -> (SplitOutcome, Vec<Triple>) {
    let mut lockstep = Lockstep {
        kc,
        sharing,
        check_locals,
        store: [Sets::default(), Sets::default()],
    };
    let roots: Vec<Node> = roots.iter().map(|&(k, l)| lockstep.root(k, l)).collect();
    let mut search = Search::with_seen(Visited::new(kc.alphabet.regions, max_states));
    if keep {
        search = search.keep_nodes();
    }
    let out = search
        .max_nodes(max_states)
        .limit(checker::memory::des_limit(
            checker::memory::budget(),
            "nodes",
        ))
        .run_rounds(&mut lockstep, roots);
    let verdict = match out.end {
        End::Agrees => Verdict::Holds,
        End::Differs {
            trace,
            root,
            node,
            found,
        } => Verdict::Violated(lockstep.witness(&trace, root, node, found)),
        End::Budget(_) => Verdict::Unknown(format!(
            "more than {} triples",
            max_states.unwrap_or_default()
        )),
        End::Limit(why) => Verdict::Unknown(why),
    };
    let mut m = [Vec::new(), Vec::new()];
    let triples = match verdict {
        Verdict::Holds => out
            .kept
            .iter()
            .map(|n| lockstep.triple(n, &mut m))
            .collect(),
        _ => Vec::new(),
    };
    let found = SplitOutcome {
        verdict,
        states: out.nodes,
        transitions: out.edges,
    };
    (found, triples)
}

/// Why one observation of [`Sharing::moves`] is needed: the event, the follower that observes
/// it, and the disagreement once it does not.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Needed {
    /// The follower (0-based, of the team) that observes the event.
    pub observer: usize,
    /// The event.
    pub event: String,
    /// The verdict of [`direct_test`] without that observation, from the first root that
    /// gives a disagreement (unknown when none of the roots tried did within the budget).
    pub verdict: Verdict<SplitWitness>,
}

/// For every extra observation of [`Sharing::moves`], the direct test without it, tried root by
/// root (each with at most `per_root` triples) until one disagrees.
///
/// The eight searches run in parallel on the current rayon pool.
pub fn necessity(kc: &KcPrime, roots: &[(Region, Region)], per_root: u64) -> Vec<Needed> {
    use rayon::prelude::*;
    let a = &kc.alphabet;
    let full = Sharing::moves(a);
    full.extra(a)
        .into_par_iter()
        .map(|(side, e)| {
            let reduced = full.without(side, e);
            Needed {
                observer: [kc.k, kc.l][side],
                event: a.name(e).to_string(),
                verdict: first_disagreement(kc, &reduced, roots, per_root),
            }
        })
        .collect()
}

/// The direct test under the paper's sharing, root by root until one disagrees (as
/// [`necessity`]).
pub fn paper_sharing(
    kc: &KcPrime,
    roots: &[(Region, Region)],
    per_root: u64,
) -> Verdict<SplitWitness> {
    first_disagreement(kc, &Sharing::paper(&kc.alphabet), roots, per_root)
}

/// The direct test under `sharing` from one root at a time (each with at most `per_root`
/// triples) until one disagrees; unknown when none does.
fn first_disagreement(
    kc: &KcPrime,
    sharing: &Sharing,
    roots: &[(Region, Region)],
    per_root: u64,
) -> Verdict<SplitWitness> {
    for &root in roots {
        let out = direct_test(kc, sharing, &[root], false, Some(per_root));
        if out.verdict.is_violated() {
            return out.verdict;
        }
    }
    Verdict::Unknown(format!(
        "no disagreement from the {} initial pairs tried ({per_root} triples each)",
        roots.len()
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::partition::Point;

    fn small() -> Geometry {
        let p = Partition::new(20.0, 4, 9).unwrap();
        Geometry::new(
            p,
            vec![Point::new(0.0, 0.0), Point::new(14.0, 0.0)],
            1.0,
            9.0,
        )
    }

    fn roots(g: &Geometry) -> Vec<(Region, Region)> {
        crate::closedloop::all_safe_tuples(g)
            .into_iter()
            .map(|t| (t[0], t[1]))
            .collect()
    }

    #[test]
    fn moves_sharing_decomposes_and_locals_are_the_projections() {
        let g = small();
        let plan = Plan::new(&g, 0, 1);
        let kc = KcPrime::new(&g, &plan, 0, 1).unwrap();
        let out = direct_test(&kc, &Sharing::moves(kc.alphabet()), &roots(&g), true, None);
        assert!(out.verdict.holds(), "{:?}", out.verdict);
        assert!(out.states > 1000);
    }

    #[test]
    fn paper_sharing_does_not_decompose() {
        let g = small();
        let plan = Plan::new(&g, 0, 1);
        let kc = KcPrime::new(&g, &plan, 0, 1).unwrap();
        let rs = roots(&g);
        let all = direct_test(&kc, &Sharing::paper(kc.alphabet()), &rs, false, None);
        let Verdict::Violated(w) = all.verdict else {
            panic!("decomposable under the paper's sharing: {:?}", all.verdict)
        };
        // The shortest disagreement is immediate: a follower that cannot see the other's
        // crossings allows what the rules forbid (a second mover, or a step off the plan).
        assert!(w.events.len() <= 1, "{w:?}");
        assert!(w.detail.contains("allows"), "{w:?}");
        assert!(paper_sharing(&kc, &rs, 10_000).is_violated());
    }

    #[test]
    fn every_shared_move_is_needed() {
        let g = small();
        let plan = Plan::new(&g, 0, 1);
        let kc = KcPrime::new(&g, &plan, 0, 1).unwrap();
        let needed = necessity(&kc, &roots(&g), 20_000);
        assert_eq!(needed.len(), 8);
        for n in &needed {
            assert!(n.verdict.is_violated(), "{n:?}");
        }
    }

    #[test]
    fn a_wrong_local_supervisor_is_caught() {
        // UAV1 no longer observes Ct+_2, but its hand-written local supervisor still assumes
        // the full sharing: it and P_1(K_C') part ways. The direct test alone also fails under
        // this sharing (with another witness), so the test asserts that the local-supervisor
        // check is what reports it.
        let g = small();
        let plan = Plan::new(&g, 0, 1);
        let kc = KcPrime::new(&g, &plan, 0, 1).unwrap();
        let a = kc.alphabet();
        let reduced = Sharing::moves(a).without(0, a.move_id(1, Direction::AngularPlus));
        let rs = roots(&g);
        let Verdict::Violated(local) = direct_test(&kc, &reduced, &rs, true, None).verdict else {
            panic!("the local supervisor agrees with the reduced projection");
        };
        assert!(
            local.detail.starts_with("the local supervisor of UAV1 "),
            "{local:?}"
        );
        let Verdict::Violated(direct) = direct_test(&kc, &reduced, &rs, false, None).verdict else {
            panic!("the reduced sharing decomposes");
        };
        assert!(direct.detail.contains("K_C'"), "{direct:?}");
        assert_ne!(local, direct);
    }
}
