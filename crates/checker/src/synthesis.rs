//! Supervisor synthesis over the engine's own exploration of a plant (DESIGN.md section 4,
//! "Beyond the paper": a supervisor synthesized for "no bad state, every follower reaches the
//! formation"), by fixpoints over the reachable states and their tabulated reverse adjacency
//! (`crate::implicit`), never over a product built by `des`.
//!
//! Every transition label has a [`Class`]: controllable or not, and two classes for a priority
//! rule (the closed loop's urgent stop requests): an *urgent* controllable event, once the
//! supervisor enables it, removes the *preempted* uncontrollable events of that state (the
//! composition's `CompositionBuilder::priority`, applied here after the supervisor's choice).
//! A supervisor is a state feedback: in each plant state it enables a set of controllable
//! events; uncontrollable events are never disabled, only preempted.
//!
//! Two supervisors are computed:
//! - **the supremal controllable nonblocking one** ([`Synthesis::supremal`]), the standard
//!   fixpoint (Wonham's `supcon`): remove the states from which an uncontrollable event leads
//!   to a removed state, remove the states that cannot reach a marked state through the
//!   remaining ones, and repeat until nothing changes. An urgent event is enabled exactly where
//!   the supervisor must preempt (where a preempted event leads to a removed state); without
//!   urgent and preempted labels this is `supcon` exactly (tested against `des::control`).
//! - **the convergent one** ([`Synthesis::rank`]): nonblocking still allows circling forever,
//!   so progress is made part of the problem by a *rank*, the attractor of the marked states
//!   (the controllable predecessor operator iterated, a least fixpoint): rank 0 is the largest
//!   set of safe marked states the supervisor can keep the plant in; a state gets rank `i + 1`
//!   when every uncontrollable event it cannot preempt leads to rank at most `i`, and either it
//!   can preempt through an urgent event into rank at most `i`, or nothing needs preempting and
//!   some event leads there. The supervisor enables exactly the controllable events into a
//!   strictly smaller rank (into rank 0 from rank 0): every transition outside rank 0 strictly
//!   decreases the rank, so the supervised plant has no cycle outside the marked states, never
//!   deadlocks outside them, and reaches them from every state with a rank. The states without
//!   a rank are exactly those from which no supervisor can force the marked states while
//!   avoiding the bad ones (the attractor is the winning region of this reachability game).
//!
//! [`Supervised`] is the plant under either supervisor, a [`Model`] the engine checks like any
//! other: the verdicts of the supervised plant are decided independently of the fixpoints.

use bitvec::prelude::*;
use rayon::prelude::*;

use crate::error::CheckError;
use crate::explore::{CHUNK, Config, explore};
use crate::implicit::{Index, Reverse};
use crate::model::{Model, Packed};

/// What a supervisor may do with a transition label.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Class {
    /// Controllable: the supervisor enables or disables it.
    Controllable,
    /// Controllable, and once enabled it preempts the [`Class::Preempted`] events.
    Urgent,
    /// Uncontrollable: always enabled where the plant enables it.
    Uncontrollable,
    /// Uncontrollable, but removed where an enabled urgent event preempts it.
    Preempted,
}

impl Class {
    fn controllable(self) -> bool {
        matches!(self, Class::Controllable | Class::Urgent)
    }
}

/// The class of every transition label of a plant (labels without a class are uncontrollable).
#[derive(Clone, Debug, Default)]
pub struct Controls {
    classes: Vec<Class>,
}

impl Controls {
    /// Every label below `labels` uncontrollable.
    pub fn new(labels: usize) -> Self {
        Self {
            classes: vec![Class::Uncontrollable; labels],
        }
    }

    /// Sets the class of `label`.
    pub fn set(&mut self, label: u32, class: Class) -> &mut Self {
        let i = label as usize;
        if i >= self.classes.len() {
            self.classes.resize(i + 1, Class::Uncontrollable);
        }
        self.classes[i] = class;
        self
    }

    /// The class of `label`.
    pub fn class(&self, label: u32) -> Class {
        self.classes
            .get(label as usize)
            .copied()
            .unwrap_or(Class::Uncontrollable)
    }
}

/// Rank of the states outside the convergent supervisor's domain.
pub const NO_RANK: u32 = u32::MAX;

/// Figures of one synthesis.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SynthesisStats {
    /// Reachable states of the plant.
    pub plant_states: u64,
    /// Transitions of the plant.
    pub plant_transitions: u64,
    /// Bad states among them.
    pub bad_states: u64,
    /// States kept by the supremal controllable nonblocking supervisor (reachable in the plant,
    /// not all of them reachable under the supervisor).
    pub supremal_states: u64,
    /// Rounds of the supremal fixpoint (each: controllability, then coreachability).
    pub supremal_rounds: u32,
    /// States with a rank (the convergent supervisor's domain).
    pub ranked_states: u64,
    /// The largest rank plus one (the attractor's levels).
    pub levels: u32,
    /// Peak bytes of the synthesis (exploration, index, adjacency, ranks).
    pub peak_bytes: u64,
    /// Seconds of the plant's exploration.
    pub explore_seconds: f64,
    /// Seconds of the index and the reverse adjacency.
    pub adjacency_seconds: f64,
    /// Seconds of the supremal fixpoint.
    pub supremal_seconds: f64,
    /// Seconds of the ranks.
    pub rank_seconds: f64,
    /// Seconds in all.
    pub seconds: f64,
}

/// The result of [`synthesize`]: the plant's reachable states with both supervisors.
pub struct Synthesis<S: Packed> {
    index: Index<S>,
    initial: Vec<S>,
    supremal: BitVec,
    rank: Vec<u32>,
    controls: Controls,
    /// Why the plant's exploration stopped early (no supervisor then: every state is out).
    pub incomplete: Option<String>,
    /// Figures.
    pub stats: SynthesisStats,
}

impl<S: Packed> std::fmt::Debug for Synthesis<S> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Synthesis")
            .field("stats", &self.stats)
            .field("incomplete", &self.incomplete)
            .finish()
    }
}

/// One state's transitions summarized against a set of "good" target states.
#[derive(Default)]
struct Summary {
    /// An uncontrollable, not preemptable event leads out of the set.
    unc_out: bool,
    /// A preempted event leads out of the set.
    pre_out: bool,
    /// An urgent event leads into the set.
    urgent_in: bool,
    /// A (non-urgent) controllable event leads into the set.
    ctrl_in: bool,
    /// Some uncontrollable or preempted event exists.
    any_unc: bool,
}

impl Summary {
    fn of<S: Packed>(succ: &[(u32, S)], controls: &Controls, inside: impl Fn(S) -> bool) -> Self {
        let mut x = Summary::default();
        for &(l, t) in succ {
            let ok = inside(t);
            match controls.class(l) {
                Class::Uncontrollable => {
                    x.any_unc = true;
                    x.unc_out |= !ok;
                }
                Class::Preempted => {
                    x.any_unc = true;
                    x.pre_out |= !ok;
                }
                Class::Urgent => x.urgent_in |= ok,
                Class::Controllable => x.ctrl_in |= ok,
            }
        }
        x
    }

    /// Whether the supervisor can keep this state's next step inside the set, with some step.
    fn can_stay(&self) -> bool {
        !self.unc_out && (self.urgent_in || !self.pre_out && (self.ctrl_in || self.any_unc))
    }

    /// Controllability of the supremal supervisor: no unpreventable event leaves the set, and
    /// where a preempted one does, an urgent event stays in it.
    fn controllable_ok(&self) -> bool {
        !self.unc_out && (!self.pre_out || self.urgent_in)
    }
}

/// Runs `f` on every rank of `ranks` with its successors, in parallel, keeping the ranks where
/// it returns `true`, in increasing order.
fn filter_ranks<M, F>(model: &M, index: &Index<M::State>, ranks: &[usize], f: F) -> Vec<usize>
where
    M: Model,
    F: Fn(usize, &[(u32, M::State)]) -> bool + Sync,
{
    let mut out: Vec<usize> = ranks
        .par_chunks(CHUNK)
        .flat_map_iter(|chunk| {
            let mut buf = Vec::new();
            let mut keep = Vec::new();
            for &r in chunk {
                buf.clear();
                model.successors(index.sorted[r], &mut buf);
                if f(r, &buf) {
                    keep.push(r);
                }
            }
            keep
        })
        .collect();
    out.sort_unstable();
    out
}

/// The predecessors of `ranks` that satisfy `keep`, each once, in increasing order.
fn predecessors(rev: &Reverse, ranks: &[usize], keep: impl Fn(usize) -> bool + Sync) -> Vec<usize> {
    let mut out: Vec<usize> = ranks
        .par_iter()
        .flat_map_iter(|&q| rev.sources(q).filter(|&p| keep(p)).collect::<Vec<_>>())
        .collect();
    out.par_sort_unstable();
    out.dedup();
    out
}

/// Explores `plant` and synthesizes both supervisors for "never a state where `bad` holds,
/// always able to reach a marked state" (the plant's `Model::is_marked`), with the classes
/// of `controls`. Runs on `config.threads` threads; an exploration cut short by the state or
/// memory budget gives a result with [`Synthesis::incomplete`] set and no state kept.
pub fn synthesize<M, B>(
    plant: &M,
    controls: Controls,
    bad: B,
    config: &Config,
) -> Result<Synthesis<M::State>, CheckError>
where
    M: Model,
    B: Fn(M::State) -> bool + Sync,
{
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(config.threads)
        .build()
        .map_err(|e| CheckError::ThreadPool(e.to_string()))?;
    let threads = pool.current_num_threads();
    Ok(pool.install(|| synthesize_in_pool(plant, controls, &bad, config, threads)))
}

fn synthesize_in_pool<M, B>(
    plant: &M,
    controls: Controls,
    bad: &B,
    config: &Config,
    threads: usize,
) -> Synthesis<M::State>
where
    M: Model,
    B: Fn(M::State) -> bool + Sync,
{
    let t0 = std::time::Instant::now();
    let mut initial = Vec::new();
    plant.init_states(&mut initial);
    initial.sort_unstable();
    initial.dedup();
    let mut x = explore(plant, config, &[], None, threads);
    let mut stats = SynthesisStats {
        plant_states: x.stats.states,
        plant_transitions: x.stats.transitions,
        explore_seconds: t0.elapsed().as_secs_f64(),
        ..SynthesisStats::default()
    };
    let key = std::mem::size_of::<M::State>() as u64;
    let n = x.states.len() as u64;
    // Index and adjacency (as `implicit`), ranks and two bit sets.
    let needed = (key + 4 + 4 + 4 + 4 + 1) * n + 4 * x.stats.transitions;
    // The states are resident already and move into the index (`crate::memory`).
    let meter = crate::memory::Meter::new(config.memory_budget);
    let incomplete = x.incomplete.clone().or_else(|| {
        (n >= u32::MAX as u64 || x.stats.transitions >= u32::MAX as u64)
            .then(|| "the plant has 2^32 states or transitions or more".to_string())
            .or_else(|| {
                meter.exceeds(needed, needed.saturating_sub(key * n)).then(|| {
                    format!(
                        "synthesis needs about {} MiB for {} states, over the memory budget of {} \
                         MiB ({} MiB resident)",
                        needed >> 20,
                        n,
                        config.memory_budget >> 20,
                        meter.last() >> 20
                    )
                })
            })
    });
    if incomplete.is_some() {
        stats.peak_bytes = x.stats.peak_bytes;
        stats.seconds = t0.elapsed().as_secs_f64();
        return Synthesis {
            index: Index::build(Vec::new()),
            initial,
            supremal: BitVec::new(),
            rank: Vec::new(),
            controls,
            incomplete,
            stats,
        };
    }
    let explore_peak = x.stats.peak_bytes;
    let mut index = Index::build(std::mem::take(&mut x.states));
    drop(x);
    // A dense rank table when it takes at most 32 bytes per reachable state and fits.
    let spare = config
        .memory_budget
        .saturating_sub(needed.max(meter.last() + needed.saturating_sub(key * n)));
    index.densify(plant.index_space(), spare.min(32 * n));
    let rev = Reverse::build(plant, &index, &[]);
    let n = index.len();
    stats.adjacency_seconds = t0.elapsed().as_secs_f64() - stats.explore_seconds;
    let t1 = std::time::Instant::now();
    let bad_set: BitVec = (0..n)
        .into_par_iter()
        .map(|r| bad(index.sorted[r]))
        .collect::<Vec<bool>>()
        .into_iter()
        .collect();
    stats.bad_states = bad_set.count_ones() as u64;
    let (supremal, rounds) = supremal_fixpoint(plant, &controls, &index, &rev, &bad_set);
    stats.supremal_states = supremal.count_ones() as u64;
    stats.supremal_rounds = rounds;
    stats.supremal_seconds = t1.elapsed().as_secs_f64();
    let t2 = std::time::Instant::now();
    let rank = attractor(plant, &controls, &index, &rev, &bad_set);
    stats.rank_seconds = t2.elapsed().as_secs_f64();
    stats.ranked_states = rank.iter().filter(|&&r| r != NO_RANK).count() as u64;
    stats.levels = rank
        .iter()
        .filter(|&&r| r != NO_RANK)
        .max()
        .map_or(0, |&m| m + 1);
    // The reverse adjacency while it is built, or with the tables of the fixpoint beside it.
    stats.peak_bytes = explore_peak.max(
        index.bytes()
            + rev
                .peak_bytes()
                .max(rev.bytes() + 4 * n as u64 + n as u64 / 4),
    );
    drop(rev);
    stats.seconds = t0.elapsed().as_secs_f64();
    Synthesis {
        index,
        initial,
        supremal,
        rank,
        controls,
        incomplete: None,
        stats,
    }
}

/// The supremal controllable nonblocking set of states and the number of rounds.
fn supremal_fixpoint<M: Model>(
    plant: &M,
    controls: &Controls,
    index: &Index<M::State>,
    rev: &Reverse,
    bad: &BitVec,
) -> (BitVec, u32) {
    let n = index.len();
    let mut good: BitVec = !bad.clone();
    let mut candidates: Vec<usize> = good.iter_ones().collect();
    let mut rounds = 0;
    loop {
        rounds += 1;
        // Controllability: drop the states whose uncontrollable events leave the set, until
        // none is left (only predecessors of dropped states can change).
        while !candidates.is_empty() {
            let g = &good;
            let dropped = filter_ranks(plant, index, &candidates, |r, succ| {
                g[r] && !Summary::of(succ, controls, |t| index.rank(t).is_some_and(|q| g[q]))
                    .controllable_ok()
            });
            for &r in &dropped {
                good.set(r, false);
            }
            let g = &good;
            candidates = predecessors(rev, &dropped, |p| g[p]);
        }
        // Coreachability: a backward search from the marked states of the set, over the
        // transitions the supervisor would allow.
        let mut co = bitvec![0; n];
        let g = &good;
        let mut frontier: Vec<usize> = (0..n)
            .into_par_iter()
            .filter(|&r| g[r] && plant.is_marked(index.sorted[r]))
            .collect();
        for &r in &frontier {
            co.set(r, true);
        }
        while !frontier.is_empty() {
            let c = &co;
            let cands = predecessors(rev, &frontier, |p| g[p] && !c[p]);
            frontier = filter_ranks(plant, index, &cands, |_, succ| {
                allows_into(succ, controls, index, g, c)
            });
            for &r in &frontier {
                co.set(r, true);
            }
        }
        let dropped: Vec<usize> = good.iter_ones().filter(|&r| !co[r]).collect();
        if dropped.is_empty() {
            return (good, rounds);
        }
        for &r in &dropped {
            good.set(r, false);
        }
        let g = &good;
        candidates = predecessors(rev, &dropped, |p| g[p]);
    }
}

/// Whether the supremal supervisor allows some transition from `s` into `target` (within the
/// set `good`): controllable ones into `good`, urgent ones only where it must preempt,
/// preempted ones only where it need not.
fn allows_into<S: Packed>(
    succ: &[(u32, S)],
    controls: &Controls,
    index: &Index<S>,
    good: &BitVec,
    target: &BitVec,
) -> bool {
    let in_good = |t: S| index.rank(t).is_some_and(|q| good[q]);
    let must_preempt = succ
        .iter()
        .any(|&(l, t)| controls.class(l) == Class::Preempted && !in_good(t));
    succ.iter().any(|&(l, t)| {
        let allowed = match controls.class(l) {
            Class::Controllable | Class::Uncontrollable => true,
            Class::Urgent => must_preempt,
            Class::Preempted => !must_preempt,
        };
        allowed && index.rank(t).is_some_and(|q| good[q] && target[q])
    })
}

/// The rank of every state (the attractor of the marked states; [`NO_RANK`] outside it).
fn attractor<M: Model>(
    plant: &M,
    controls: &Controls,
    index: &Index<M::State>,
    rev: &Reverse,
    bad: &BitVec,
) -> Vec<u32> {
    let n = index.len();
    // Rank 0: the largest set of safe marked states the supervisor can stay in (a greatest
    // fixpoint, as the controllability pass above).
    let mut zero: BitVec = (0..n)
        .into_par_iter()
        .map(|r| !bad[r] && plant.is_marked(index.sorted[r]))
        .collect::<Vec<bool>>()
        .into_iter()
        .collect();
    let mut candidates: Vec<usize> = zero.iter_ones().collect();
    while !candidates.is_empty() {
        let z = &zero;
        let dropped = filter_ranks(plant, index, &candidates, |r, succ| {
            z[r] && !Summary::of(succ, controls, |t| index.rank(t).is_some_and(|q| z[q])).can_stay()
        });
        for &r in &dropped {
            zero.set(r, false);
        }
        let z = &zero;
        candidates = predecessors(rev, &dropped, |p| z[p]);
    }
    let mut rank = vec![NO_RANK; n];
    let mut frontier: Vec<usize> = zero.iter_ones().collect();
    for &r in &frontier {
        rank[r] = 0;
    }
    let mut level = 0u32;
    while !frontier.is_empty() {
        level += 1;
        let rk = &rank;
        let cands = predecessors(rev, &frontier, |p| rk[p] == NO_RANK && !bad[p]);
        frontier = filter_ranks(plant, index, &cands, |_, succ| {
            Summary::of(succ, controls, |t| {
                index.rank(t).is_some_and(|q| rk[q] < level)
            })
            .can_stay()
        });
        for &r in &frontier {
            rank[r] = level;
        }
    }
    rank
}

/// Keeps the transitions of `v[from..]` for which `keep` holds, in order.
fn retain_from<S: Copy>(v: &mut Vec<(u32, S)>, from: usize, keep: impl Fn(u32, S) -> bool) {
    let mut w = from;
    for i in from..v.len() {
        let (l, t) = v[i];
        if keep(l, t) {
            v[w] = (l, t);
            w += 1;
        }
    }
    v.truncate(w);
}

/// Which supervisor [`Supervised`] applies.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Supervisor {
    /// The supremal controllable nonblocking supervisor.
    Supremal,
    /// The convergent supervisor of the ranks.
    Convergent,
}

impl<S: Packed> Synthesis<S> {
    /// The rank of a plant state ([`NO_RANK`] when it has none or was never reached).
    pub fn rank(&self, s: S) -> u32 {
        self.index.rank(s).map_or(NO_RANK, |r| self.rank[r])
    }

    /// Whether a plant state is kept by the supremal supervisor.
    pub fn supremal(&self, s: S) -> bool {
        self.index.rank(s).is_some_and(|r| self.supremal[r])
    }

    /// Whether `s` is in the domain of `which`.
    pub fn keeps(&self, which: Supervisor, s: S) -> bool {
        match which {
            Supervisor::Supremal => self.supremal(s),
            Supervisor::Convergent => self.rank(s) != NO_RANK,
        }
    }

    /// The plant's initial states outside the domain of `which`: those from which no such
    /// supervisor exists, in increasing order.
    pub fn excluded(&self, which: Supervisor) -> Vec<S> {
        self.initial
            .iter()
            .copied()
            .filter(|&s| !self.keeps(which, s))
            .collect()
    }

    /// The plant's initial states (sorted, without duplicates).
    pub fn initial(&self) -> &[S] {
        &self.initial
    }

    /// The label classes the synthesis used.
    pub fn controls(&self) -> &Controls {
        &self.controls
    }

    /// Keeps in `succ` (the plant's transitions from `s`) those that `which` allows: the
    /// uncontrollable ones, the controllable ones it enables, minus the preempted ones where
    /// it enables an urgent event.
    pub fn restrict(&self, which: Supervisor, s: S, succ: &mut Vec<(u32, S)>) {
        self.restrict_from(which, s, succ, 0);
    }

    /// [`Synthesis::restrict`] on `succ[from..]`, leaving `succ[..from]` alone.
    fn restrict_from(&self, which: Supervisor, s: S, succ: &mut Vec<(u32, S)>, from: usize) {
        let controls = &self.controls;
        match which {
            Supervisor::Convergent => {
                convergent_rule(controls, s, self.rank(s), |t| self.rank(t), succ, from);
            }
            Supervisor::Supremal => {
                let must_preempt = succ[from..]
                    .iter()
                    .any(|&(l, t)| controls.class(l) == Class::Preempted && !self.supremal(t));
                retain_from(succ, from, |l, t| match controls.class(l) {
                    Class::Controllable => self.supremal(t),
                    Class::Urgent => must_preempt && self.supremal(t),
                    Class::Uncontrollable | Class::Preempted => true,
                });
                priority_rule(controls, succ, from);
            }
        }
    }
}

/// The convergent supervisor's rule, the design it flies: of the plant's transitions
/// `succ[from..]` leaving state `s` of rank `r`, it keeps the uncontrollable ones, and a
/// controllable one when its target's rank (`rank_of`, [`NO_RANK`] for none) is below `r`;
/// at rank 0 (the formation), a controllable self-loop, and a controllable move to another
/// state of rank 0 only where the state has no controllable self-loop. So where the team can
/// hover in the formation it only hovers: a stop and its release, both from rank 0 to rank 0,
/// would otherwise alternate forever in zero time. Then the priority rule ([`priority_rule`]).
/// `succ[..from]` is left alone. Crate `certify` applies it to the ranks a certificate carries.
pub fn convergent_rule<S: Copy + PartialEq>(
    controls: &Controls,
    s: S,
    r: u32,
    rank_of: impl Fn(S) -> u32,
    succ: &mut Vec<(u32, S)>,
    from: usize,
) {
    let hovers = r == 0
        && succ[from..]
            .iter()
            .any(|&(l, t)| t == s && controls.class(l).controllable());
    retain_from(succ, from, |l, t| {
        !controls.class(l).controllable() || {
            let q = rank_of(t);
            q != NO_RANK && (q < r || r == 0 && q == 0 && (t == s || !hovers))
        }
    });
    priority_rule(controls, succ, from);
}

/// The priority rule of every closed loop of this project (DESIGN.md section 4): where an
/// urgent event (a stop request) is kept in `succ[from..]`, the preempted ones (detections) do
/// not occur.
pub fn priority_rule<S: Copy>(controls: &Controls, succ: &mut Vec<(u32, S)>, from: usize) {
    if succ[from..]
        .iter()
        .any(|&(l, _)| controls.class(l) == Class::Urgent)
    {
        retain_from(succ, from, |l, _| controls.class(l) != Class::Preempted);
    }
}

/// The plant under one of the synthesized supervisors, from the initial states in its domain.
pub struct Supervised<'a, M: Model> {
    plant: &'a M,
    synthesis: &'a Synthesis<M::State>,
    which: Supervisor,
}

impl<'a, M: Model> Supervised<'a, M> {
    /// `plant` (the one `synthesis` was computed for) under `which`.
    pub fn new(plant: &'a M, synthesis: &'a Synthesis<M::State>, which: Supervisor) -> Self {
        Self {
            plant,
            synthesis,
            which,
        }
    }
}

impl<M: Model> Model for Supervised<'_, M> {
    type State = M::State;

    fn init_states(&self, out: &mut Vec<M::State>) {
        out.extend(
            self.synthesis
                .initial
                .iter()
                .copied()
                .filter(|&s| self.synthesis.keeps(self.which, s)),
        );
    }

    fn successors(&self, state: M::State, out: &mut Vec<(u32, M::State)>) {
        let from = out.len();
        self.plant.successors(state, out);
        self.synthesis.restrict_from(self.which, state, out, from);
    }

    fn index_space(&self) -> Option<u64> {
        self.plant.index_space()
    }

    fn is_marked(&self, state: M::State) -> bool {
        self.plant.is_marked(state)
    }

    fn label_name(&self, label: u32) -> String {
        self.plant.label_name(label)
    }

    fn state_name(&self, state: M::State) -> String {
        self.plant.state_name(state)
    }
}
