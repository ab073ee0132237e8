//! The conditions a certificate must meet, one function each, checked state by state against
//! the closed loop's own successor function and predicates (crate `formation`). `set` is the
//! certificate's list of states, strictly increasing; membership is a binary search. Closed loops of any width are read
//! (`u64` states, or `Wide` ones of several words). Each
//! returns the first state, in the list's order, at which it fails.

use des::decompose::Agents;
use des::{Automaton, EventId, StateId};
use formation::closedloop::{ClosedLoop, Decentralized, Packed};
use formation::split::{KcPrime, Sharing};

use crate::{Failure, Sets};

/// What the closed-loop conditions read of the system certified: a closed loop of
/// `formation::closedloop` ([`ClosedLoop`]), or the synthesized design's plant under the
/// supervisor its certificate carries ([`crate::supervised::Supervised`]).
pub trait System<S: Packed> {
    /// The initial states.
    fn initial_states(&self) -> Vec<S>;
    /// The successors of `s`, as (label, state) pairs, appended to `out`.
    fn step(&self, s: S, out: &mut Vec<(u32, S)>);
    /// The first pair of followers in a collision pair in `s`, if any.
    fn collision(&self, s: S) -> Option<(usize, usize)>;
    /// An uncontrollable event the plant offers in `s` that a supervisor disables, and who.
    fn disabled_uncontrollable(&self, s: S) -> Option<(String, String)>;
    /// Whether `s` is in the formation.
    fn in_formation(&self, s: S) -> bool;
    /// The hover commands' labels (their self-loops are exempt from convergence).
    fn hover_labels(&self) -> Vec<u32>;
    /// The state's name.
    fn describe(&self, s: S) -> String;
    /// The event's name.
    fn label_name_of(&self, l: u32) -> String;
}

impl<S: Packed> System<S> for ClosedLoop<S> {
    fn initial_states(&self) -> Vec<S> {
        ClosedLoop::initial_states(self).to_vec()
    }
    fn step(&self, s: S, out: &mut Vec<(u32, S)>) {
        ClosedLoop::step(self, s, out);
    }
    fn collision(&self, s: S) -> Option<(usize, usize)> {
        ClosedLoop::collision(self, s)
    }
    fn disabled_uncontrollable(&self, s: S) -> Option<(String, String)> {
        ClosedLoop::disabled_uncontrollable(self, s)
    }
    fn in_formation(&self, s: S) -> bool {
        ClosedLoop::in_formation(self, s)
    }
    fn hover_labels(&self) -> Vec<u32> {
        ClosedLoop::hover_labels(self)
    }
    fn describe(&self, s: S) -> String {
        ClosedLoop::describe(self, s)
    }
    fn label_name_of(&self, l: u32) -> String {
        ClosedLoop::label_name_of(self, l)
    }
}

/// The position of `s` in `set`, which is sorted by its states' words in order (the
/// certificate's order, for states of any width).
pub(crate) fn position<S: Packed>(set: &[S], s: S) -> Result<usize, usize> {
    set.binary_search_by(|x| {
        (0..S::WORDS)
            .map(|i| x.word(i))
            .cmp((0..S::WORDS).map(|i| s.word(i)))
    })
}

/// Whether `s` is in `set`.
fn member<S: Packed>(set: &[S], s: S) -> bool {
    position(set, s).is_ok()
}

fn failure<S: Packed>(
    cl: &impl System<S>,
    condition: &'static str,
    state: S,
    detail: String,
) -> Failure {
    Failure {
        condition,
        state: Some(cl.describe(state)),
        detail,
    }
}

/// Every initial state of the closed loop (one per initial tuple of regions that is not a
/// collision) is in the set.
pub fn contains_every_initial_state<S: Packed>(
    cl: &impl System<S>,
    set: &[S],
) -> Result<(), Failure> {
    match cl.initial_states().into_iter().find(|&s| !member(set, s)) {
        None => Ok(()),
        Some(s) => Err(failure(
            cl,
            "contains_every_initial_state",
            s,
            "an initial state is not in the certificate".into(),
        )),
    }
}

/// Every successor of every state in the set is in the set. With the initial states in it,
/// the set holds every reachable state: it is an inductive invariant.
pub fn closed_under_successors<S: Packed>(cl: &impl System<S>, set: &[S]) -> Result<(), Failure> {
    let mut out = Vec::new();
    for &s in set {
        out.clear();
        cl.step(s, &mut out);
        if let Some(&(l, t)) = out.iter().find(|&&(_, t)| !member(set, t)) {
            return Err(failure(
                cl,
                "closed_under_successors",
                s,
                format!(
                    "its successor under {} is not in the certificate: {}",
                    cl.label_name_of(l),
                    cl.describe(t)
                ),
            ));
        }
    }
    Ok(())
}

/// `collision-free`: no state in the set puts two followers in a collision pair of regions.
pub fn no_collision<S: Packed>(cl: &impl System<S>, set: &[S]) -> Result<(), Failure> {
    match set.iter().find_map(|&s| cl.collision(s).map(|p| (s, p))) {
        None => Ok(()),
        Some((s, (k, l))) => Err(failure(
            cl,
            "no_collision",
            s,
            format!("followers {} and {} are in a collision pair", k + 1, l + 1),
        )),
    }
}

/// `closed-loop-controllable`: in no state of the set does a supervisor disable an
/// uncontrollable event that the plant offers.
pub fn no_disabled_uncontrollable<S: Packed>(
    cl: &impl System<S>,
    set: &[S],
) -> Result<(), Failure> {
    match set
        .iter()
        .find_map(|&s| cl.disabled_uncontrollable(s).map(|x| (s, x)))
    {
        None => Ok(()),
        Some((s, (e, who))) => Err(failure(
            cl,
            "no_disabled_uncontrollable",
            s,
            format!("{who} disables the uncontrollable {e}"),
        )),
    }
}

/// `deadlock-free`: every state of the set has a successor.
pub fn every_state_has_a_successor<S: Packed>(
    cl: &impl System<S>,
    set: &[S],
) -> Result<(), Failure> {
    let mut out = Vec::new();
    for &s in set {
        out.clear();
        cl.step(s, &mut out);
        if out.is_empty() {
            return Err(failure(
                cl,
                "every_state_has_a_successor",
                s,
                "no event is enabled".into(),
            ));
        }
    }
    Ok(())
}

/// `nonblocking`: `distance[i]` (of the `i`-th state) is 0 exactly for the states in the
/// formation, and every other state has a successor whose distance is one less. Following
/// such successors from any state of the set reaches the formation in `distance` steps.
pub fn distance_decreases<S: Packed>(
    cl: &impl System<S>,
    set: &[S],
    distance: &[u64],
) -> Result<(), Failure> {
    let mut out = Vec::new();
    for (&s, &d) in set.iter().zip(distance) {
        let marked = cl.in_formation(s);
        if marked != (d == 0) {
            return Err(failure(
                cl,
                "distance_decreases",
                s,
                format!(
                    "distance {d}, but the state is {}in the formation",
                    if marked { "" } else { "not " }
                ),
            ));
        }
        if d == 0 {
            continue;
        }
        out.clear();
        cl.step(s, &mut out);
        let closer = out
            .iter()
            .any(|&(_, t)| position(set, t).is_ok_and(|i| distance[i].checked_add(1) == Some(d)));
        if !closer {
            return Err(failure(
                cl,
                "distance_decreases",
                s,
                format!("distance {d}, but no successor has distance {}", d - 1),
            ));
        }
    }
    Ok(())
}

/// `convergence`: along every transition leaving a state outside the formation, except the
/// self-loop of a hover command `C0_k`, the rank strictly decreases. Ranks are natural
/// numbers, so no path outside the formation is longer than its first state's rank: every
/// cycle outside the formation is a hover self-loop.
pub fn rank_decreases<S: Packed>(
    cl: &impl System<S>,
    set: &[S],
    rank: &[u64],
) -> Result<(), Failure> {
    let hover = cl.hover_labels();
    let mut out = Vec::new();
    for (&s, &r) in set.iter().zip(rank) {
        if cl.in_formation(s) {
            continue;
        }
        out.clear();
        cl.step(s, &mut out);
        for &(l, t) in &out {
            if t == s && hover.contains(&l) {
                continue;
            }
            let rt = position(set, t).map(|i| rank[i]);
            if rt.is_ok_and(|rt| rt < r) {
                continue;
            }
            return Err(failure(
                cl,
                "rank_decreases",
                s,
                match rt {
                    Ok(rt) => format!(
                        "rank {r}, and its successor under {} has rank {rt}",
                        cl.label_name_of(l)
                    ),
                    Err(_) => format!(
                        "its successor under {} is not in the certificate",
                        cl.label_name_of(l)
                    ),
                },
            ));
        }
    }
    Ok(())
}

/// The two closed loops of obligation 5 (the centralized one and the decentralized one flown
/// with the local supervisors) and the map between their labels by event name.
pub struct Lockstep<'a, S: Packed = u64> {
    /// The closed loop under the design's centralized supervisors.
    pub central: &'a ClosedLoop,
    /// The closed loop flown with the local supervisors (`S`: its packed state).
    pub decentral: &'a Decentralized<S>,
    /// A label of the decentralized closed loop -> the centralized one's label of the same
    /// event (`None`: the centralized one has no such event).
    translate: Vec<Option<u32>>,
}

impl<'a, S: Packed> Lockstep<'a, S> {
    /// The two closed loops, their labels matched by event name.
    pub fn new(central: &'a ClosedLoop, decentral: &'a Decentralized<S>) -> Self {
        let (a, b) = (central.alphabet(), decentral.closed_loop().alphabet());
        let translate = b
            .ids()
            .map(|e| a.get(b.name(e)).map(|x| x.as_u32()))
            .collect();
        Self {
            central,
            decentral,
            translate,
        }
    }

    fn failure(&self, condition: &'static str, (x, y): Pair<S>, detail: String) -> Failure {
        Failure {
            condition,
            state: Some(format!(
                "centralized: {}; decentralized: {}",
                self.central.describe(x),
                self.decentral.describe(y)
            )),
            detail,
        }
    }

    /// The transitions of both sides of `(x, y)`, each sorted by the centralized label (the
    /// decentralized side's translated; an event the centralized side lacks sorts last).
    fn steps(&self, (x, y): Pair<S>) -> (Vec<(u32, u64)>, Vec<Translated<S>>) {
        let (mut sa, mut sb) = (Vec::new(), Vec::new());
        self.central.step(x, &mut sa);
        self.decentral.step(y, &mut sb);
        let mut nb: Vec<Translated<S>> = sb
            .into_iter()
            .map(|(l, t)| (self.translate[l as usize], t))
            .collect();
        sa.sort_unstable();
        nb.sort_unstable_by_key(|&(l, t)| (l.is_none(), l, t));
        (sa, nb)
    }
}

/// A transition of the decentralized closed loop, its label translated to the centralized
/// one's.
type Translated<S> = (Option<u32>, (S, u64));

/// A state pair of obligation 5's certificate: the centralized closed loop's state and the
/// decentralized one's (its closed loop's packed state `S` and its local supervisors' word).
pub type Pair<S = u64> = (u64, (S, u64));

/// The words of a pair in order: the certificate's order of pairs.
fn pair_words<S: Packed>((x, (y, v)): Pair<S>) -> impl Iterator<Item = u64> {
    std::iter::once(x)
        .chain((0..S::WORDS).map(move |i| y.word(i)))
        .chain(std::iter::once(v))
}

/// Whether `p` is in `set`, which is sorted by its pairs' words in order.
fn pair_member<S: Packed>(set: &[Pair<S>], p: Pair<S>) -> bool {
    set.binary_search_by(|&q| pair_words(q).cmp(pair_words(p)))
        .is_ok()
}

/// Obligation 5: both closed loops have one initial state per initial tuple, in the same
/// order, and every pair of the `i`-th initial states is in the relation.
pub fn contains_every_initial_pair<S: Packed>(
    ls: &Lockstep<S>,
    set: &[Pair<S>],
) -> Result<(), Failure> {
    let (ia, ib) = (ls.central.initial_states(), ls.decentral.initial_states());
    if ia.len() != ib.len() {
        return Err(Failure {
            condition: "contains_every_initial_pair",
            state: None,
            detail: format!(
                "the closed loops have {} and {} initial states",
                ia.len(),
                ib.len()
            ),
        });
    }
    match ia
        .iter()
        .zip(ib)
        .map(|(&x, &y)| (x, y))
        .find(|&p| !pair_member(set, p))
    {
        None => Ok(()),
        Some(p) => Err(ls.failure(
            "contains_every_initial_pair",
            p,
            "an initial pair is not in the certificate".into(),
        )),
    }
}

/// Obligation 5: in every pair of the relation, both sides are deterministic (no event twice),
/// enable the same events and agree on marking (the formation).
pub fn pairs_agree<S: Packed>(ls: &Lockstep<S>, set: &[Pair<S>]) -> Result<(), Failure> {
    for &(x, y) in set {
        let (sa, nb) = ls.steps((x, y));
        let fail = |detail: String| Err(ls.failure("pairs_agree", (x, y), detail));
        if sa.windows(2).any(|w| w[0].0 == w[1].0) || nb.windows(2).any(|w| w[0].0 == w[1].0) {
            return fail("a closed loop enables an event twice (nondeterministic)".into());
        }
        let (la, lb): (Vec<_>, Vec<_>) = (
            sa.iter().map(|t| Some(t.0)).collect(),
            nb.iter().map(|t| t.0).collect(),
        );
        if la != lb {
            let name = |l: Option<u32>| {
                l.map_or("an event the centralized one lacks".into(), |l| {
                    ls.central.label_name_of(l)
                })
            };
            let only = |p: &[Option<u32>], q: &[Option<u32>]| -> Vec<String> {
                p.iter()
                    .filter(|l| !q.contains(l))
                    .map(|&l| name(l))
                    .collect()
            };
            return fail(format!(
                "only the centralized closed loop enables {:?}, only the decentralized {:?}",
                only(&la, &lb),
                only(&lb, &la)
            ));
        }
        let (ma, mb) = (ls.central.in_formation(x), ls.decentral.marked(y));
        if ma != mb {
            return fail(format!("marked: {ma} (centralized) / {mb} (decentralized)"));
        }
    }
    Ok(())
}

/// Obligation 5: for every pair of the relation and every event both enable, the pair of
/// successors is in the relation. With the two conditions above, the relation is a
/// bisimulation with marking that relates the initial states: the decentralized closed loop
/// behaves as the centralized one from every initial tuple.
pub fn closed_under_lockstep<S: Packed>(ls: &Lockstep<S>, set: &[Pair<S>]) -> Result<(), Failure> {
    for &(x, y) in set {
        let (sa, nb) = ls.steps((x, y));
        for (&(l, x2), &(m, y2)) in sa.iter().zip(&nb) {
            if Some(l) != m || !pair_member(set, (x2, y2)) {
                return Err(ls.failure(
                    "closed_under_lockstep",
                    (x, y),
                    format!(
                        "its pair of successors under {} is not in the certificate",
                        ls.central.label_name_of(l)
                    ),
                ));
            }
        }
    }
    Ok(())
}

/// A triple of obligation 3's certificate: the pair's index, the state of its supervisor, and
/// the indices of the two projections' sets of the supervisor's states.
pub type Triple = (u64, u64, u64, u64);

/// A pair's supervisor as obligation 3 reads it: a deterministic automaton over the pair's
/// events, and which of the two followers (side 0 or 1) observes each event. The corrected
/// design's `K_C'` ([`CorrectedPair`]) and the paper's (or a file design's) `A_C`
/// ([`AutomatonPair`]) are two.
pub trait Decomposed {
    /// The supervisor's name in messages (`K_C'12`, `K_C12`).
    fn name(&self) -> String;
    /// How many events the pair has (they are `0..events()`).
    fn events(&self) -> usize;
    /// The name of event `e`.
    fn event_name(&self, e: usize) -> String;
    /// The state after `e` from `q`, when the supervisor enables `e` there.
    fn step(&self, q: u32, e: usize) -> Option<u32>;
    /// Appends to `out` (at least) every event enabled in `q`.
    fn candidates(&self, q: u32, out: &mut Vec<usize>);
    /// The state's name.
    fn describe(&self, q: u32) -> String;
    /// Whether the follower of side `side` observes event `e`.
    fn observes(&self, side: usize, e: usize) -> bool;
}

/// The corrected design's `K_C'` of a pair, its followers observing each other's move commands
/// ([`Sharing::moves`], the sharing its obligation 3 decides).
pub struct CorrectedPair<'a> {
    kc: &'a KcPrime<'a>,
    sharing: Sharing,
    name: String,
}

impl<'a> CorrectedPair<'a> {
    /// The pair `(k, l)`'s `K_C'`.
    pub fn new(kc: &'a KcPrime<'a>, (k, l): (usize, usize)) -> Self {
        Self {
            kc,
            sharing: Sharing::moves(kc.alphabet()),
            name: format!("K_C'{}{}", k + 1, l + 1),
        }
    }
}

impl Decomposed for CorrectedPair<'_> {
    fn name(&self) -> String {
        self.name.clone()
    }
    fn events(&self) -> usize {
        self.kc.alphabet().len()
    }
    fn event_name(&self, e: usize) -> String {
        self.kc.alphabet().name(e).to_string()
    }
    fn step(&self, q: u32, e: usize) -> Option<u32> {
        self.kc.step(q, e)
    }
    fn candidates(&self, q: u32, out: &mut Vec<usize>) {
        self.kc.candidates(q, out);
    }
    fn describe(&self, q: u32) -> String {
        self.kc.describe(q)
    }
    fn observes(&self, side: usize, e: usize) -> bool {
        self.sharing.observes(side, e)
    }
}

/// A pair's supervisor given as a deterministic automaton (the paper design's `A_C`, or a file
/// design's pair supervisor), each follower observing the events of its agent
/// (`formation::design::paper::pair_agents`: its own events that the automaton has).
pub struct AutomatonPair<'a> {
    kc: &'a Automaton,
    agents: &'a Agents,
}

impl<'a> AutomatonPair<'a> {
    /// The automaton `kc`, observed by the two `agents`.
    pub fn new(kc: &'a Automaton, agents: &'a Agents) -> Self {
        Self { kc, agents }
    }

    /// The automaton.
    pub fn automaton(&self) -> &'a Automaton {
        self.kc
    }
}

/// The classes of the quotient form (the paper's projection) of a pair's `A_C`: per side, the
/// smallest equivalence on `A_C`'s states holding every move on an event that side does not
/// observe, each state named by its class's representative (a union-find over `A_C`'s
/// transitions, with the class sizes).
pub struct Classes {
    root: [Vec<u32>; 2],
    size: [Vec<u32>; 2],
}

impl Classes {
    /// The classes of both sides of `pair`.
    pub fn new(pair: &AutomatonPair) -> Self {
        let a = pair.automaton();
        let side = |side: usize| {
            let mut parent: Vec<u32> = (0..a.num_states() as u32).collect();
            fn find(parent: &mut [u32], mut x: u32) -> u32 {
                while parent[x as usize] != x {
                    parent[x as usize] = parent[parent[x as usize] as usize];
                    x = parent[x as usize];
                }
                x
            }
            for (q, e, t) in a.transitions() {
                if !pair.observes(side, e.index()) {
                    let (x, y) = (find(&mut parent, q.as_u32()), find(&mut parent, t.as_u32()));
                    parent[x.max(y) as usize] = x.min(y);
                }
            }
            let root: Vec<u32> = (0..a.num_states() as u32)
                .map(|x| find(&mut parent, x))
                .collect();
            let mut size = vec![0u32; a.num_states()];
            for &r in &root {
                size[r as usize] += 1;
            }
            (root, size)
        };
        let ((r0, s0), (r1, s1)) = (side(0), side(1));
        Self {
            root: [r0, r1],
            size: [s0, s1],
        }
    }

    /// The class of state `q` on `side` (its representative), `None` for a state `A_C` lacks.
    fn of(&self, side: usize, q: u32) -> Option<u32> {
        self.root[side].get(q as usize).copied()
    }
}

impl Decomposed for AutomatonPair<'_> {
    fn name(&self) -> String {
        self.kc.name().to_string()
    }
    fn events(&self) -> usize {
        self.kc.alphabet().len()
    }
    fn event_name(&self, e: usize) -> String {
        self.kc.alphabet().name(EventId::new(e)).to_string()
    }
    fn step(&self, q: u32, e: usize) -> Option<u32> {
        let q = StateId::from_u32(q);
        (q.index() < self.kc.num_states())
            .then(|| self.kc.successor(q, EventId::new(e)))
            .flatten()
            .map(StateId::as_u32)
    }
    fn candidates(&self, q: u32, out: &mut Vec<usize>) {
        let q = StateId::from_u32(q);
        if q.index() < self.kc.num_states() {
            out.extend(self.kc.edges(q).iter().map(|x| x.event.index()));
        }
    }
    fn describe(&self, q: u32) -> String {
        let q = StateId::from_u32(q);
        if q.index() < self.kc.num_states() {
            self.kc.state_label(q)
        } else {
            format!(
                "{} (not a state: it has {})",
                q.index(),
                self.kc.num_states()
            )
        }
    }
    fn observes(&self, side: usize, e: usize) -> bool {
        self.agents.contains(side, EventId::new(e))
    }
}

/// One pair's part of obligation 3's certificate: its supervisor `K` with the followers'
/// observations ([`Decomposed`]), its triples (sorted) and the certificate's sets.
///
/// The triples claim the direct test `K ≅ P_k(K) || P_l(K)` from every root: `(q, A, B)` says
/// that after some string `K` is in `q` and every state `K` may be in after a string that
/// follower `k` (`l`) cannot tell apart from it is in `A` (`B`). The sets may be larger than
/// the projections' states (the subset construction's), never smaller: the conditions below
/// then show `L(P_k(K) || P_l(K)) ⊆ L(K)`, by induction on the length of a string, and the
/// other inclusion always holds.
pub struct Split<'a, D: Decomposed> {
    kc: &'a D,
    triples: &'a [Triple],
    sets: &'a Sets,
}

impl<'a, D: Decomposed> Split<'a, D> {
    /// The pair's part: `triples` are those of its index.
    pub fn new(kc: &'a D, triples: &'a [Triple], sets: &'a Sets) -> Self {
        Self { kc, triples, sets }
    }

    fn failure(&self, condition: &'static str, q: u64, detail: String) -> Failure {
        Failure {
            condition,
            state: Some(format!(
                "{} at {}",
                self.kc.name(),
                self.kc.describe(q as u32)
            )),
            detail,
        }
    }

    /// The sets of a triple, by side.
    fn sets_of(&self, t: &Triple) -> [&'a [u32]; 2] {
        [&self.sets[t.2 as usize], &self.sets[t.3 as usize]]
    }

    /// Whether some state of `set` enables `e`.
    fn enables(&self, set: &[u32], e: usize) -> bool {
        set.iter().any(|&p| self.kc.step(p, e).is_some())
    }

    /// The listed triples whose state is `q`.
    fn at(&self, q: u64) -> &'a [Triple] {
        let from = self.triples.partition_point(|t| t.1 < q);
        let to = self.triples.partition_point(|t| t.1 <= q);
        &self.triples[from..to]
    }
}

/// Whether sorted `small` is a subset of sorted `big`.
fn subset(small: &[u32], big: &[u32]) -> bool {
    small.iter().all(|x| big.binary_search(x).is_ok())
}

/// Obligation 3: every event of the pair is observed by one of the followers at least (an
/// event neither observes would be allowed by `P_k(K) || P_l(K)` everywhere).
pub fn every_event_observed<D: Decomposed>(s: &Split<D>) -> Result<(), Failure> {
    match (0..s.kc.events()).find(|&e| !s.kc.observes(0, e) && !s.kc.observes(1, e)) {
        None => Ok(()),
        Some(e) => Err(Failure {
            condition: "every_event_observed",
            state: None,
            detail: format!("neither follower observes {}", s.kc.event_name(e)),
        }),
    }
}

/// Obligation 3: for every root (an initial state of the supervisor: for `K_C'`, its state at
/// each pair of regions that is not a collision pair), a triple with that state is listed.
pub fn contains_every_root<D: Decomposed>(s: &Split<D>, roots: &[u32]) -> Result<(), Failure> {
    for &q in roots {
        if s.at(u64::from(q)).is_empty() {
            return Err(s.failure(
                "contains_every_root",
                u64::from(q),
                "no triple starts from this root".into(),
            ));
        }
    }
    Ok(())
}

/// Obligation 3: in every triple `(q, A, B)`, `q` is in `A` and in `B`, and `A` (`B`) holds
/// every successor of its states under the events follower `k` (`l`) does not observe: it
/// holds every state `K` may move to unseen by that follower.
pub fn sets_hold_the_state_and_are_closed<D: Decomposed>(s: &Split<D>) -> Result<(), Failure> {
    let mut enabled = Vec::new();
    for t in s.triples {
        for (side, set) in s.sets_of(t).into_iter().enumerate() {
            if set.binary_search(&(t.1 as u32)).is_err() {
                return Err(s.failure(
                    "sets_hold_the_state_and_are_closed",
                    t.1,
                    format!("the set of side {side} does not hold the state"),
                ));
            }
            for &p in set {
                enabled.clear();
                s.kc.candidates(p, &mut enabled);
                for &e in enabled.iter().filter(|&&e| !s.kc.observes(side, e)) {
                    let next = s.kc.step(p, e);
                    if next.is_some_and(|x| set.binary_search(&x).is_err()) {
                        return Err(s.failure(
                            "sets_hold_the_state_and_are_closed",
                            t.1,
                            format!(
                                "the set of side {side} lacks the successor of {} under {}",
                                s.kc.describe(p),
                                s.kc.event_name(e)
                            ),
                        ));
                    }
                }
            }
        }
    }
    Ok(())
}

/// Obligation 3, decomposability itself: in every triple `(q, A, B)`, an event that every
/// follower observing it finds enabled in some state of its set is enabled by `K` in `q`
/// (what `P_k(K) || P_l(K)` allows, `K` allows).
pub fn joint_implies_global<D: Decomposed>(s: &Split<D>) -> Result<(), Failure> {
    let mut enabled = Vec::new();
    for t in s.triples {
        let sets = s.sets_of(t);
        enabled.clear();
        for (side, set) in sets.iter().enumerate() {
            for &p in *set {
                let at = enabled.len();
                s.kc.candidates(p, &mut enabled);
                // Keep the events this side observes: those it could allow.
                let mut i = at;
                while i < enabled.len() {
                    if s.kc.observes(side, enabled[i]) {
                        i += 1;
                    } else {
                        enabled.swap_remove(i);
                    }
                }
            }
        }
        enabled.sort_unstable();
        enabled.dedup();
        for &e in &enabled {
            let joint = (0..2)
                .filter(|&side| s.kc.observes(side, e))
                .all(|side| s.enables(sets[side], e));
            if joint && s.kc.step(t.1 as u32, e).is_none() {
                return Err(s.failure(
                    "joint_implies_global",
                    t.1,
                    format!(
                        "the local supervisors P_k || P_l allow {}, {} does not",
                        s.kc.event_name(e),
                        s.kc.name()
                    ),
                ));
            }
        }
    }
    Ok(())
}

/// Obligation 3: for every triple `(q, A, B)` and every event `e` that `K` enables in `q`, a
/// triple `(q', A', B')` is listed with `q'` the successor of `q`, and `A'` holding the
/// successors of `A`'s states under `e` when follower `k` observes `e`, else `A` itself
/// (likewise `B'`).
pub fn closed_under_projected_steps<D: Decomposed>(s: &Split<D>) -> Result<(), Failure> {
    let mut enabled = Vec::new();
    let mut next: [Vec<u32>; 2] = [Vec::new(), Vec::new()];
    for t in s.triples {
        let sets = s.sets_of(t);
        enabled.clear();
        s.kc.candidates(t.1 as u32, &mut enabled);
        for &e in &enabled {
            let Some(q2) = s.kc.step(t.1 as u32, e) else {
                continue;
            };
            for side in 0..2 {
                next[side].clear();
                if s.kc.observes(side, e) {
                    next[side].extend(sets[side].iter().filter_map(|&p| s.kc.step(p, e)));
                    next[side].sort_unstable();
                    next[side].dedup();
                } else {
                    next[side].extend_from_slice(sets[side]);
                }
            }
            let listed = s.at(u64::from(q2)).iter().any(|u| {
                let [a, b] = s.sets_of(u);
                subset(&next[0], a) && subset(&next[1], b)
            });
            if !listed {
                return Err(s.failure(
                    "closed_under_projected_steps",
                    t.1,
                    format!("no listed triple follows it under {}", s.kc.event_name(e)),
                ));
            }
        }
    }
    Ok(())
}

/// Obligation 3, quotient form: every set of every triple is exactly one class of its side
/// ([`Classes`]): the triples' sets are then the quotient's states, which the quotient form's
/// conditions read as the team `P_k(A_C) || P_l(A_C)` of the quotients.
pub fn sets_are_the_quotient_classes(s: &Split<AutomatonPair>, c: &Classes) -> Result<(), Failure> {
    for t in s.triples {
        for (side, set) in s.sets_of(t).into_iter().enumerate() {
            let class = set.first().and_then(|&p| c.of(side, p));
            let exact = class.is_some_and(|r| {
                set.iter().all(|&p| c.of(side, p) == Some(r))
                    && set.len() == c.size[side][r as usize] as usize
            });
            if !exact {
                return Err(s.failure(
                    "sets_are_the_quotient_classes",
                    t.1,
                    format!("the set of side {side} is not a class of the quotient"),
                ));
            }
        }
    }
    Ok(())
}

/// Obligation 3, quotient form: a triple at `A_C`'s initial state whose two sets hold it (the
/// team's initial state: the class of the initial state for each follower). Other triples'
/// sets need not hold their state: the quotients may step nondeterministically into classes
/// that do not, and bisimilarity asks only that the enabled events agree.
pub fn contains_the_quotient_root(s: &Split<AutomatonPair>, root: u32) -> Result<(), Failure> {
    let holds = |set: &[u32]| set.binary_search(&root).is_ok();
    if s.at(u64::from(root)).iter().any(|t| {
        let [a, b] = s.sets_of(t);
        holds(a) && holds(b)
    }) {
        Ok(())
    } else {
        Err(s.failure(
            "contains_the_quotient_root",
            u64::from(root),
            "no triple at the initial state has both sets holding it".into(),
        ))
    }
}

/// Obligation 3, quotient form: in every triple `(q, A, B)`, an event that `A_C` enables in `q`
/// is enabled by some state of the set of every follower observing it (what `A_C` allows, the
/// team of the quotients allows; with [`joint_implies_global`], they enable the same events).
pub fn global_implies_joint(s: &Split<AutomatonPair>) -> Result<(), Failure> {
    let mut enabled = Vec::new();
    for t in s.triples {
        let sets = s.sets_of(t);
        enabled.clear();
        s.kc.candidates(t.1 as u32, &mut enabled);
        for &e in &enabled {
            if let Some(side) =
                (0..2).find(|&side| s.kc.observes(side, e) && !s.enables(sets[side], e))
            {
                return Err(s.failure(
                    "global_implies_joint",
                    t.1,
                    format!(
                        "{} allows {}, the quotient of side {side} does not",
                        s.kc.name(),
                        s.kc.event_name(e)
                    ),
                ));
            }
        }
    }
    Ok(())
}

/// Obligation 3, quotient form: for every triple `(q, A, B)`, every event `e` that `A_C`
/// enables in `q`, and every choice, for each side observing `e`, of the class of a successor
/// under `e` of a state of its set (for a side that does not observe `e`, its set itself), a
/// triple of `q`'s successor with those classes is listed. With the other conditions the
/// triples are a bisimulation between `A_C` and the team of its quotients, which may be
/// nondeterministic: every successor the team may take is related to `A_C`'s.
pub fn closed_under_quotient_steps(s: &Split<AutomatonPair>, c: &Classes) -> Result<(), Failure> {
    let mut enabled = Vec::new();
    let mut choices: [Vec<u32>; 2] = [Vec::new(), Vec::new()];
    for t in s.triples {
        let sets = s.sets_of(t);
        enabled.clear();
        s.kc.candidates(t.1 as u32, &mut enabled);
        for &e in &enabled {
            let Some(q2) = s.kc.step(t.1 as u32, e) else {
                continue;
            };
            for side in 0..2 {
                choices[side].clear();
                if s.kc.observes(side, e) {
                    choices[side].extend(
                        sets[side]
                            .iter()
                            .filter_map(|&p| s.kc.step(p, e))
                            .filter_map(|p2| c.of(side, p2)),
                    );
                } else {
                    choices[side].extend(sets[side].first().and_then(|&p| c.of(side, p)));
                }
                choices[side].sort_unstable();
                choices[side].dedup();
            }
            let listed = s.at(u64::from(q2));
            for &c0 in &choices[0] {
                for &c1 in &choices[1] {
                    let found = listed.iter().any(|u| {
                        let [a, b] = s.sets_of(u);
                        a.first().and_then(|&p| c.of(0, p)) == Some(c0)
                            && b.first().and_then(|&p| c.of(1, p)) == Some(c1)
                    });
                    if !found {
                        return Err(s.failure(
                            "closed_under_quotient_steps",
                            t.1,
                            format!(
                                "no listed triple follows it under {} to the classes of {} and {}",
                                s.kc.event_name(e),
                                s.kc.describe(c0),
                                s.kc.describe(c1)
                            ),
                        ));
                    }
                }
            }
        }
    }
    Ok(())
}

/// The synthesized design: every initial state the certificate excludes is an initial state
/// of the plant (the rows are then claimed from all the others).
pub fn excluded_are_initial_states<S: Packed>(
    plant: &ClosedLoop<S>,
    excluded: &[S],
) -> Result<(), Failure> {
    match excluded
        .iter()
        .find(|s| !plant.initial_states().contains(s))
    {
        None => Ok(()),
        Some(&s) => Err(failure(
            plant,
            "excluded_are_initial_states",
            s,
            "the certificate excludes a state that is not initial".into(),
        )),
    }
}
