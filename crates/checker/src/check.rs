//! The checker: one exploration, then every requested property as a three-valued verdict
//! (DESIGN.md sections 2 and 6; STYLE.md, after kani and stateright).
//!
//! - invariants: no reachable state satisfies a bad predicate; witness: a shortest trace to one;
//! - deadlock freedom: every reachable state has a successor; witness: a shortest trace to a
//!   deadlock;
//! - nonblocking: every reachable state can reach a marked state (backward search over the
//!   model's predecessors when it can invert its transitions and convergence is not requested,
//!   else over the inverse transition table of the explored graph); witness: a shortest trace
//!   to the first state, in exploration order, that cannot;
//! - convergence: no reachable cycle of unmarked states other than self-loops of exempt labels;
//!   witness: a lasso (a trace into the cycle, then the cycle).
//!
//! A run that hits its state or memory budget reports what it found so far: a violation found
//! is a real reachable violation with a real trace, every other property is unknown with the
//! reason. Nothing is reported as holding that was not explored exhaustively.

use des::Verdict;
use serde::Serialize;

use crate::backward;
use crate::error::CheckError;
use crate::explore::{Config, Exploration, Invariant, Progress, Stats, explore_recording};
use crate::graph::Graph;
use crate::implicit;
use crate::memory::Meter;
use crate::model::{Model, Packed};

/// A replayable counterexample over packed states `S`: the events of a path and the states it
/// visits.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct Counterexample<S = u64> {
    /// The events (transition labels), by name.
    pub events: Vec<String>,
    /// The states visited, by name, from an initial state (one more than `events`).
    pub states: Vec<String>,
    /// For a lasso: the index in `states` where the cycle begins; the last state equals it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub loop_start: Option<usize>,
    /// What is wrong at the last state, when there is more to say than the property's name.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub detail: Option<String>,
    /// The packed states of the path, for replay.
    #[serde(skip)]
    pub raw_states: Vec<S>,
    /// The labels of the path, for replay.
    #[serde(skip)]
    pub raw_labels: Vec<u32>,
}

impl<S: Packed> Counterexample<S> {
    fn new<M: Model<State = S>>(model: &M, raw_states: Vec<S>, raw_labels: Vec<u32>) -> Self {
        Self {
            events: raw_labels.iter().map(|&l| model.label_name(l)).collect(),
            states: raw_states.iter().map(|&s| model.state_name(s)).collect(),
            loop_start: None,
            detail: None,
            raw_states,
            raw_labels,
        }
    }

    /// The number of events.
    pub fn len(&self) -> usize {
        self.events.len()
    }

    /// Whether the trace has no event (the violation is at an initial state).
    pub fn is_empty(&self) -> bool {
        self.events.is_empty()
    }
}

impl<S> std::fmt::Display for Counterexample<S> {
    /// `s0 --e1--> s1 --e2--> s2`, with the cycle start marked `[loop]`.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        for (i, s) in self.states.iter().enumerate() {
            if i > 0 {
                write!(f, " --{}--> ", self.events[i - 1])?;
            }
            if self.loop_start == Some(i) {
                write!(f, "[loop] ")?;
            }
            write!(f, "({s})")?;
        }
        if let Some(d) = &self.detail {
            write!(f, ": {d}")?;
        }
        Ok(())
    }
}

/// The verdict of one property.
pub type PropertyVerdict<S = u64> = Verdict<Counterexample<S>>;

/// The outcome of a run over packed states `S`.
#[derive(Clone, Debug)]
pub struct Report<S = u64> {
    /// Statistics of the exploration.
    pub stats: Stats,
    /// Why the exploration stopped early, when it did.
    pub incomplete: Option<String>,
    /// Deadlock freedom.
    pub deadlock: PropertyVerdict<S>,
    /// Every invariant, by name, in the order given.
    pub invariants: Vec<(String, PropertyVerdict<S>)>,
    /// Nonblocking, when requested.
    pub nonblocking: Option<PropertyVerdict<S>>,
    /// Convergence, when requested.
    pub convergence: Option<PropertyVerdict<S>>,
}

impl<S> Report<S> {
    /// The verdict of the invariant called `name`.
    pub fn invariant(&self, name: &str) -> Option<&PropertyVerdict<S>> {
        self.invariants
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, v)| v)
    }
}

/// A configured run over one model; build it, then [`Checker::run`].
#[must_use = "a checker does nothing until run"]
pub struct Checker<'a, M: Model> {
    pub(crate) model: &'a M,
    pub(crate) config: Config,
    pub(crate) invariants: Vec<Invariant<'a, M::State>>,
    pub(crate) nonblocking: bool,
    pub(crate) convergence: Option<Vec<u32>>,
    pub(crate) progress: Option<&'a (dyn Fn(&Progress) + Sync)>,
}

impl<'a, M: Model> Checker<'a, M> {
    /// A checker of `model` with the default [`Config`]; deadlock freedom is always checked.
    pub fn new(model: &'a M) -> Self {
        Self {
            model,
            config: Config::default(),
            invariants: Vec::new(),
            nonblocking: false,
            convergence: None,
            progress: None,
        }
    }

    /// Replaces the configuration.
    pub fn config(mut self, config: Config) -> Self {
        self.config = config;
        self
    }

    /// Sets the number of worker threads (0: one per core).
    pub fn threads(mut self, threads: usize) -> Self {
        self.config.threads = threads;
        self
    }

    /// Sets the state budget.
    pub fn max_states(mut self, max_states: Option<u64>) -> Self {
        self.config.max_states = max_states;
        self
    }

    /// Adds an invariant.
    pub fn invariant(mut self, invariant: Invariant<'a, M::State>) -> Self {
        self.invariants.push(invariant);
        self
    }

    /// Also decides nonblocking.
    pub fn nonblocking(mut self) -> Self {
        self.nonblocking = true;
        self
    }

    /// Also decides convergence; self-loops labelled by `exempt` do not count as cycles.
    pub fn convergence(mut self, exempt: Vec<u32>) -> Self {
        self.convergence = Some(exempt);
        self
    }

    /// Reports progress after every BFS level.
    pub fn progress(mut self, callback: &'a (dyn Fn(&Progress) + Sync)) -> Self {
        self.progress = Some(callback);
        self
    }

    /// Explores the model and decides every property (on the installed cluster, when one is:
    /// `crate::distributed`, with the `distributed` feature).
    pub fn run(self) -> Result<Report<M::State>, CheckError> {
        // --- distributed hook (issue 12): the whole diversion is these lines.
        #[cfg(feature = "distributed")]
        if let Some(cluster) = crate::distributed::installed() {
            return crate::distributed::run_on(self, &cluster);
        }
        // --- end of the distributed hook.
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(self.config.threads)
            .build()
            .map_err(|e| CheckError::ThreadPool(e.to_string()))?;
        let threads = pool.current_num_threads();
        Ok(pool.install(|| self.run_in_pool(threads)))
    }

    fn run_in_pool(self, threads: usize) -> Report<M::State> {
        let model = self.model;
        // Nonblocking and convergence are decided over the transitions the exploration
        // records, where its visited set gives positions (`implicit`).
        let exempt = self.convergence.clone().unwrap_or_default();
        let record = ((self.nonblocking || self.convergence.is_some())
            && !self.config.stored_graph)
            .then_some(exempt.as_slice());
        let x = explore_recording(
            model,
            &self.config,
            &self.invariants,
            self.progress,
            threads,
            record,
        );
        self.decide(x)
    }

    /// Every verdict from the exploration `x` (also of a distributed search). Must run inside
    /// the thread pool of the run.
    pub(crate) fn decide(self, mut x: Exploration<M::State>) -> Report<M::State> {
        let model = self.model;
        let mut stats = x.stats.clone();
        let unknown = |what: &str| match &x.incomplete {
            Some(r) => Verdict::Unknown(format!("{what}: {r}")),
            None => Verdict::Holds,
        };
        let trace = |pos: usize| {
            let (s, l) = x.path_to(model, pos);
            Counterexample::new(model, s, l)
        };
        let deadlock = match x.deadlock {
            Some(p) => {
                let mut c = trace(p);
                c.detail = Some("no event is enabled".into());
                Verdict::Violated(c)
            }
            None => unknown("deadlock freedom"),
        };
        let invariants = self
            .invariants
            .iter()
            .zip(&x.hits)
            .map(|(inv, hit)| {
                let v = match hit {
                    Some(p) => {
                        let mut c = trace(*p);
                        c.detail = inv.explain.as_ref().map(|f| f(x.states[*p]));
                        Verdict::Violated(c)
                    }
                    None => unknown(&inv.name),
                };
                (inv.name.clone(), v)
            })
            .collect();
        let mut nonblocking = None;
        let mut convergence = None;
        // Without convergence, nonblocking needs no graph when the model inverts its
        // transitions: a backward search over its predecessors into its own bitmap.
        let mut backward_done = false;
        // The budget holds against what the process holds after the exploration (`memory`).
        let meter = Meter::new(self.config.memory_budget);
        if self.nonblocking
            && !self.config.stored_graph
            && backward::applies(model, &x)
            && !meter.exceeds(
                stats.peak_bytes + backward::estimate_bytes(&x),
                backward::estimate_bytes(&x),
            )
        {
            let t0 = std::time::Instant::now();
            let (co, bytes) = backward::coreachable(model, &x);
            let first = backward::first_blocking(&x, &co);
            nonblocking = Some(blocking_verdict(model, &x, first));
            stats.peak_bytes += bytes;
            stats.seconds += t0.elapsed().as_secs_f64();
            if stats.states > 0 {
                stats.bytes_per_state = stats.peak_bytes as f64 / stats.states as f64;
            }
            backward_done = true;
        }
        // Otherwise both over the reverse adjacency of the reachable states over positions,
        // without a stored graph (`implicit`): from the forward adjacency the exploration
        // recorded, or tabulated now over a rank index of the states.
        let wanted_implicit = (self.nonblocking && !backward_done) || self.convergence.is_some();
        if wanted_implicit
            && !self.config.stored_graph
            && implicit::applies(&x)
            && !meter.exceeds(
                implicit::estimate_bytes(&x),
                // The states (and the recorded adjacency) are resident already.
                implicit::estimate_bytes(&x).saturating_sub(
                    std::mem::size_of::<M::State>() as u64 * x.stats.states
                        + x.forward
                            .as_ref()
                            .map_or(0, |f| f.iter().map(implicit::Forward::bytes).sum::<u64>()),
                ),
            )
        {
            let t0 = std::time::Instant::now();
            let exempt = self.convergence.clone().unwrap_or_default();
            let key = std::mem::size_of::<M::State>() as u64;
            let n = x.states.len();
            let states_bytes = key * n as u64;
            let mut peak = states_bytes;
            let forward = match x.forward.take() {
                Some(f) => f,
                None => {
                    let index = implicit::Index::build(x.states.clone());
                    let f = implicit::forward_pass(
                        model,
                        &x.states,
                        |t| index.rank(t).map(|r| index.position(r) as u32),
                        &exempt,
                    );
                    let bytes: u64 = f.iter().map(implicit::Forward::bytes).sum();
                    peak = peak.max(states_bytes + index.bytes() + bytes);
                    f
                }
            };
            let rev = implicit::Reverse::from_forward(n, forward);
            // The unmarked states, the backward search's bits and the peels' bits.
            let bits = 3 * n as u64 / 8;
            let unmarked = implicit::unmarked(model, &x.states);
            let path = |p| implicit::path_to(model, &x.states, &rev, &x.level_starts, p);
            let first = (self.nonblocking && !backward_done)
                .then(|| implicit::first_blocking(&rev, &unmarked).map(path));
            let mut core_bytes = 0;
            let lasso_parts = self.convergence.is_some().then(|| {
                let core = implicit::cyclic_core(&rev, unmarked);
                core_bytes = core.bytes;
                core.first().map(|p| {
                    (
                        path(p),
                        core.walk_to_cycle(model, &x.states, &x.level_starts, p),
                    )
                })
            });
            peak = peak.max(states_bytes + rev.peak_bytes().max(rev.bytes() + bits + core_bytes));
            drop(rev);
            if let Some(first) = first {
                nonblocking = Some(blocking_path_verdict(model, first));
                backward_done = true;
            }
            if let Some(parts) = lasso_parts {
                convergence = Some(match parts {
                    None => Verdict::Holds,
                    Some(((states, labels), (walk, cycle_at))) => {
                        lasso(model, states, labels, &walk, cycle_at, &exempt)
                    }
                });
            }
            // The exploration's visited set is gone by now: the peak is the larger of the two.
            stats.peak_bytes = stats.peak_bytes.max(peak);
            stats.seconds += t0.elapsed().as_secs_f64();
            if stats.states > 0 {
                stats.bytes_per_state = stats.peak_bytes as f64 / stats.states as f64;
            }
        }
        let need_graph = (self.nonblocking && !backward_done)
            || (self.convergence.is_some() && convergence.is_none());
        if need_graph {
            let t0 = std::time::Instant::now();
            let graph = if x.incomplete.is_some() {
                Err("the exploration is incomplete".to_string())
            } else {
                let need = Graph::estimate_bytes(&x);
                meter.read();
                if meter.exceeds(stats.peak_bytes + need, need) {
                    Err(format!(
                        "the transition graph needs about {need} bytes, more than the memory \
                         budget of {} bytes leaves ({} MiB resident)",
                        self.config.memory_budget,
                        meter.last() >> 20
                    ))
                } else {
                    let exempt = self.convergence.clone().unwrap_or_default();
                    Ok(Graph::build(model, &x, &exempt))
                }
            };
            match graph {
                Err(reason) => {
                    let u = |what: &str| Some(Verdict::Unknown(format!("{what}: {reason}")));
                    if self.nonblocking && !backward_done {
                        nonblocking = u("nonblocking");
                    }
                    if self.convergence.is_some() && convergence.is_none() {
                        convergence = u("convergence");
                    }
                }
                Ok(g) => {
                    stats.peak_bytes += g.bytes();
                    if self.nonblocking && !backward_done {
                        nonblocking = Some(decide_nonblocking(model, &x, &g));
                    }
                    if self.convergence.is_some() && convergence.is_none() {
                        convergence = Some(decide_convergence(
                            model,
                            &x,
                            &g,
                            self.convergence.as_deref().unwrap_or_default(),
                        ));
                    }
                    stats.seconds += t0.elapsed().as_secs_f64();
                }
            }
            if stats.states > 0 {
                stats.bytes_per_state = stats.peak_bytes as f64 / stats.states as f64;
            }
        }
        Report {
            stats,
            incomplete: x.incomplete.clone(),
            deadlock,
            invariants,
            nonblocking,
            convergence,
        }
    }
}

fn decide_nonblocking<M: Model>(
    model: &M,
    x: &Exploration<M::State>,
    g: &Graph,
) -> PropertyVerdict<M::State> {
    blocking_verdict(model, x, g.coreachable().first_zero())
}

/// The nonblocking verdict given the position of the first state (in exploration order) that
/// cannot reach a marked state: a shortest trace to it.
pub(crate) fn blocking_verdict<M: Model>(
    model: &M,
    x: &Exploration<M::State>,
    first: Option<usize>,
) -> PropertyVerdict<M::State> {
    blocking_path_verdict(model, first.map(|p| x.path_to(model, p)))
}

/// The nonblocking verdict from a shortest path to the first state that blocks (`None`: no
/// state blocks).
fn blocking_path_verdict<M: Model>(
    model: &M,
    path: Option<(Vec<M::State>, Vec<u32>)>,
) -> PropertyVerdict<M::State> {
    match path {
        None => Verdict::Holds,
        Some((s, l)) => {
            let mut c = Counterexample::new(model, s, l);
            c.detail = Some("no marked state is reachable from here".into());
            Verdict::Violated(c)
        }
    }
}

/// The lasso of a shortest path to the core (`states`, `labels`) and a walk in it that closes
/// a cycle at `cycle_at`.
pub(crate) fn lasso<M: Model>(
    model: &M,
    mut states: Vec<M::State>,
    mut labels: Vec<u32>,
    walk: &[M::State],
    cycle_at: usize,
    exempt: &[u32],
) -> PropertyVerdict<M::State> {
    let loop_start = states.len() - 1 + cycle_at;
    let mut buf = Vec::new();
    for w in walk.windows(2) {
        let (from, to) = (w[0], w[1]);
        buf.clear();
        model.successors(from, &mut buf);
        // A self-loop step of the cycle takes a label that is not exempt.
        let l = buf
            .iter()
            .find(|&&(l, t)| t == to && (from != to || !exempt.contains(&l)))
            .map(|&(l, _)| l)
            .expect("the walk follows the model's successors");
        states.push(to);
        labels.push(l);
    }
    let mut c = Counterexample::new(model, states, labels);
    c.loop_start = Some(loop_start);
    c.detail = Some("a cycle of unmarked states".into());
    Verdict::Violated(c)
}

fn decide_convergence<M: Model>(
    model: &M,
    x: &Exploration<M::State>,
    g: &Graph,
    exempt: &[u32],
) -> PropertyVerdict<M::State> {
    let core = g.cyclic_core();
    let Some(start) = core.first_one() else {
        return Verdict::Holds;
    };
    let (states, labels) = x.path_to(model, start);
    let (walk, cycle_at) = g.walk_to_cycle(&core, start);
    let walk: Vec<M::State> = walk.iter().map(|&q| x.states[q]).collect();
    lasso(model, states, labels, &walk, cycle_at, exempt)
}

#[cfg(test)]
mod tests {
    use des::automaton::from_lists;

    use super::*;
    use crate::explore::VisitedMode;
    use crate::families::transfer_line;
    use crate::{CompositionBuilder, Role};

    /// The transfer line of 8 machines with a trap: the last machine's finish `f8` may also
    /// move the trap `T` to its unmarked state, where `f8` never occurs again. About 65,000
    /// states with levels of well over a thousand: large enough for the parallel level
    /// expansion, the bitmap scan and the parallel backward search, and blocking.
    fn trapped_line() -> crate::Composition {
        let mut automata = transfer_line(8);
        automata.push(from_lists(
            "T",
            &[("ok", "f8", "ok"), ("ok", "f8", "dead")],
            &["ok"],
            &["ok"],
            &[],
        ));
        automata
            .into_iter()
            .fold(CompositionBuilder::new(), |b, a| {
                b.automaton(a, Role::Other)
            })
            // First reached at depth 78 (1,192 states), 131 states into the level: a wrong
            // position of a parallel chunk changes the witness.
            .predicate("all busy", |t| t[..8].iter().all(|&q| q == 1) && t[14] == 1)
            .build()
            .expect("composes")
    }

    fn run(
        model: &crate::Composition,
        threads: usize,
        visited: VisitedMode,
        graph: bool,
    ) -> Report {
        let mut c = model
            .checker()
            .config(Config {
                threads,
                visited,
                ..Config::default()
            })
            .nonblocking();
        if graph {
            // Convergence needs the graph, so nonblocking is decided on it too.
            c = c.convergence(Vec::new());
        }
        c.run().expect("runs")
    }

    #[test]
    fn large_levels_give_the_same_results_on_every_thread_count_and_path() {
        let model = trapped_line();
        let reference = run(&model, 1, VisitedMode::Dense, false);
        let states = reference.stats.states;
        assert!(states > 60_000, "{states}");
        assert!(reference.stats.dense);
        let nb = reference.nonblocking.clone().expect("requested");
        let w = nb.witness().expect("the trap blocks");
        // The shortest way into the trap: one part through all 8 machines, `f8` last.
        assert_eq!(w.len(), 16);
        assert_eq!(w.events.last().map(String::as_str), Some("f8"));
        assert!(w.states.last().is_some_and(|s| s.ends_with("dead")));
        let busy = reference.invariant("all busy").and_then(|v| v.witness());
        assert_eq!(busy.map(|w| w.len()), Some(78));
        let print = |r: &Report| {
            format!(
                "{} {} {} {:?} {:?} {:?}",
                r.stats.states,
                r.stats.transitions,
                r.stats.depth,
                r.deadlock,
                r.nonblocking,
                r.invariants
            )
        };
        for threads in [1, 2, 4] {
            for (visited, graph) in [
                (VisitedMode::Dense, false),
                (VisitedMode::Dense, true),
                (VisitedMode::Sparse, true),
            ] {
                let r = run(&model, threads, visited, graph);
                assert_eq!(
                    print(&r),
                    print(&reference),
                    "{threads} threads, {visited:?}, graph {graph}"
                );
            }
        }
    }

    #[test]
    fn a_state_budget_keeps_whole_levels_on_every_thread_count() {
        let model = trapped_line();
        let full = crate::explore::explore(&model, &Config::default(), &[], None, 1);
        let budget = 10_000;
        // The levels found before the one that crosses the budget.
        let kept = full
            .level_starts
            .iter()
            .map(|&n| n as u64)
            .filter(|&n| n <= budget)
            .max();
        let mut first = None;
        for threads in [1, 2, 4] {
            for visited in [VisitedMode::Dense, VisitedMode::Sparse] {
                let r = model
                    .checker()
                    .config(Config {
                        threads,
                        visited,
                        max_states: Some(budget),
                        ..Config::default()
                    })
                    .nonblocking()
                    .run()
                    .expect("runs");
                assert!(!r.stats.complete);
                assert_eq!(Some(r.stats.states), kept, "{threads} threads, {visited:?}");
                assert!(matches!(r.nonblocking, Some(Verdict::Unknown(_))));
                let seen = format!(
                    "{} {:?} {:?}",
                    r.stats.transitions, r.deadlock, r.invariants
                );
                assert_eq!(first.get_or_insert(seen.clone()), &seen);
            }
        }
    }
}
