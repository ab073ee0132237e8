//! The closed-loop rows of obligation 6 (`collision-free`, `deadlock-free`, `nonblocking`,
//! `convergence`, `closed-loop-controllable`): the refined closed loop of a design and
//! formation, from every initial tuple that is not a collision, explored once by `checker`
//! with the invariants, nonblocking and convergence; the counterexamples as witnesses in the
//! paper's vocabulary, found again for the simulator ([`closed_loop_counterexamples`]).

use std::time::Instant;

use checker::{Checker, Config, Counterexample, Invariant, Model, Packed, VisitedMode};
use des::Verdict;

use super::Ctx;
use crate::closedloop::{ClosedLoop, all_safe_tuples};
use crate::design::{DesignName, Finding};
use crate::error::FormationError;
use crate::obligation::Obligation;
use crate::scenario::{Formation, Scenario};
use crate::with_width;
use crate::witness::{Witness, WitnessStep, regions_text};

/// Converts a checker counterexample of the closed loop into a witness.
pub fn closed_loop_witness<S: Packed>(
    cl: &ClosedLoop<S>,
    c: &Counterexample<S>,
    summary: String,
) -> Witness {
    let regions = |s: S| regions_text(cl.positions(s).into_iter().map(|(r, _)| r));
    let steps = c
        .raw_labels
        .iter()
        .zip(c.raw_states.iter().skip(1))
        .map(|(&l, &s)| WitnessStep {
            event: cl.label_name(l),
            regions: Some(regions(s)),
        })
        .collect();
    Witness {
        summary,
        initial: c.raw_states.first().map(|&s| regions(s)),
        steps,
        loop_start: c.loop_start,
        last_state: c.raw_states.last().map(|&s| cl.state_name(s)),
        path: c
            .raw_states
            .iter()
            .map(|&s| cl.positions(s).iter().map(|(r, _)| *r).collect())
            .collect(),
    }
}

/// Runs the checker on a closed loop with the invariants of obligation 6.
pub fn check_closed_loop<S: Packed>(
    cl: &ClosedLoop<S>,
    threads: usize,
    max_states: Option<u64>,
    progress: Option<&(dyn Fn(&checker::Progress) + Sync)>,
) -> Result<checker::Report<S>, FormationError> {
    check_model(cl, cl, None, threads, max_states, progress)
}

/// [`check_closed_loop`] on `model`, which explores `cl`'s states (`cl` itself, `cl` from
/// other initial states, or `cl` under a supervisor outside it); `control` replaces the
/// `closed-loop-controllable` invariant of the composition's supervisors.
pub(crate) fn check_model<'a, S: Packed, M: Model<State = S>>(
    model: &'a M,
    cl: &'a ClosedLoop<S>,
    control: Option<Invariant<'a, S>>,
    threads: usize,
    max_states: Option<u64>,
    progress: Option<&'a (dyn Fn(&checker::Progress) + Sync)>,
) -> Result<checker::Report<S>, FormationError> {
    let collision = Invariant::explained(
        Obligation::CollisionFree.name(),
        |s| cl.collision(s).is_some(),
        |s| {
            let (k, l) = cl.collision(s).expect("bad state");
            let pos = cl.positions(s);
            format!(
                "collision pair: UAV{} in {} and UAV{} in {} are {:.2} m apart (d_safe = {})",
                k + 1,
                pos[k].0,
                l + 1,
                pos[l].0,
                cl.geometry().dmin(k, pos[k].0, l, pos[l].0),
                cl.geometry().d_safe()
            )
        },
    );
    let control = control.unwrap_or_else(|| {
        Invariant::explained(
            Obligation::ClosedLoopControllable.name(),
            |s| cl.disabled_uncontrollable(s).is_some(),
            |s| {
                let (e, who) = cl.disabled_uncontrollable(s).expect("bad state");
                format!("{who} disables the uncontrollable {e}, which the plant offers")
            },
        )
    });
    let config = Config {
        threads,
        max_states,
        // Never a bitmap: the closed loop's reachable states are a sliver of its packed index
        // space (most tuples of regions, modes and supervisor states are unreachable), so a
        // bitmap over a small partition's space took 2,200-10,500 bytes per reachable state
        // and its properties the model's predecessors; the position table of one-word states
        // takes about 27 and records the forward adjacency (`benches/formation/growth.md`).
        visited: VisitedMode::Sparse,
        ..Config::default()
    };
    let mut c = Checker::new(model)
        .config(config)
        .invariant(collision)
        .invariant(control)
        .nonblocking()
        .convergence(cl.hover_labels());
    if let Some(p) = progress {
        c = c.progress(p);
    }
    c.run().map_err(FormationError::Check)
}

/// What a counterexample of closed-loop obligation `obligation` shows when the checker gives no
/// detail.
fn what_fails(obligation: Obligation) -> &'static str {
    match obligation {
        Obligation::CollisionFree => "collision",
        Obligation::DeadlockFree => "deadlock: no event is enabled",
        Obligation::Nonblocking => "blocking: the formation can no longer be reached",
        Obligation::Convergence => "a cycle outside the formation",
        Obligation::ClosedLoopControllable => "a supervisor disables an uncontrollable event",
        _ => "not a closed-loop obligation",
    }
}

/// The verdict of closed-loop obligation `obligation` (see [`Obligation::CLOSED_LOOP`]) in a checker
/// report (`None` for the other obligations).
pub(crate) fn property<S>(
    report: &checker::Report<S>,
    obligation: Obligation,
) -> Option<&checker::PropertyVerdict<S>> {
    match obligation {
        Obligation::DeadlockFree => Some(&report.deadlock),
        Obligation::Nonblocking => report.nonblocking.as_ref(),
        Obligation::Convergence => report.convergence.as_ref(),
        Obligation::CollisionFree | Obligation::ClosedLoopControllable => {
            report.invariant(obligation.name())
        }
        _ => None,
    }
}

/// A checker verdict of closed-loop obligation `obligation` of `cl` as a row's verdict: a
/// counterexample becomes a witness whose summary is the checker's detail, or what fails.
pub(crate) fn witnessed<S: Packed>(
    cl: &ClosedLoop<S>,
    verdict: &checker::PropertyVerdict<S>,
    obligation: Obligation,
) -> Verdict<Witness> {
    match verdict {
        Verdict::Holds => Verdict::Holds,
        Verdict::Unknown(r) => Verdict::Unknown(r.clone()),
        Verdict::Violated(c) => {
            let summary = c
                .detail
                .clone()
                .unwrap_or_else(|| what_fails(obligation).to_string());
            Verdict::Violated(closed_loop_witness(cl, c, summary))
        }
    }
}

/// The verdicts of the closed-loop rows (obligation 6) of one design and formation, found again
/// by the same exploration as [`super::run`] (the checker's results do not depend on the thread count,
/// so each counterexample is the same shortest trace `verify` prints, with its typed
/// [`Witness::path`]): each obligation of [`Obligation::CLOSED_LOOP`], in order.
pub fn closed_loop_counterexamples(
    scenario: &Scenario,
    design: &DesignName,
    formation: &str,
    threads: usize,
    max_states: Option<u64>,
) -> Result<Vec<(Obligation, Verdict<Witness>)>, FormationError> {
    let Some(f) = scenario.formations.iter().find(|f| f.name == formation) else {
        let known: Vec<&str> = scenario
            .formations
            .iter()
            .map(|f| f.name.as_str())
            .collect();
        return Err(FormationError::Parameter(format!(
            "the scenario has no formation '{formation}' (it has: {})",
            known.join(", ")
        )));
    };
    let g = scenario.geometry(f)?;
    let initial = all_safe_tuples(&g);
    let any = scenario.design(design)?.closed_loop(g, &initial)?;
    with_width!(&any, cl => counterexamples_of(cl, threads, max_states))
}

/// [`closed_loop_counterexamples`] on one closed loop.
fn counterexamples_of<S: Packed>(
    cl: &ClosedLoop<S>,
    threads: usize,
    max_states: Option<u64>,
) -> Result<Vec<(Obligation, Verdict<Witness>)>, FormationError> {
    let report = check_closed_loop(cl, threads, max_states, None)?;
    Ok(Obligation::CLOSED_LOOP
        .iter()
        .map(|&obligation| {
            let verdict = match property(&report, obligation) {
                None => Verdict::Unknown("not checked".into()),
                Some(v) => witnessed(cl, v, obligation),
            };
            (obligation, verdict)
        })
        .collect())
}

/// The rows' closed loop `cl` from the scenario's own initial regions only (the flight the paper
/// simulates), summarised in one sentence for the rows' note. The same model, restarted from
/// that one state: nothing is built again, and the search runs on the user's threads.
fn from_scenario_start<S: Packed>(
    cx: &Ctx,
    f: &Formation,
    cl: &ClosedLoop<S>,
) -> Result<String, FormationError> {
    let g = cl.geometry();
    let Some(start) = cx.scenario.initial_regions(f)? else {
        return Ok(format!(
            "formation '{}' states no initial regions: it starts where the previous formation \
             left the followers",
            f.name
        ));
    };
    let shown = regions_text(start.iter().copied());
    let n = start.len();
    if (0..n).any(|k| (k + 1..n).any(|l| g.is_collision(k, start[k], l, start[l]))) {
        return Ok(format!(
            "the scenario's own initial regions {shown} are already a collision pair"
        ));
    }
    let restarted = Restarted {
        cl,
        initial: cl.initial_state_of(&start)?,
    };
    let r = check_model(
        &restarted,
        cl,
        None,
        cx.options.threads,
        cx.options.max_states,
        None,
    )?;
    let word = |v: Option<&checker::PropertyVerdict<S>>| v.map_or("unknown", |v| v.word());
    Ok(format!(
        "from the scenario's own initial regions {shown} alone: collision-free {}, nonblocking \
         {}, convergence {} ({} states)",
        word(r.invariant(Obligation::CollisionFree.name())),
        word(r.nonblocking.as_ref()),
        word(r.convergence.as_ref()),
        r.stats.states
    ))
}

/// A closed loop started from one of its initial states only.
struct Restarted<'a, S: Packed> {
    cl: &'a ClosedLoop<S>,
    initial: S,
}

impl<S: Packed> Model for Restarted<'_, S> {
    type State = S;

    fn init_states(&self, out: &mut Vec<S>) {
        out.push(self.initial);
    }

    fn successors(&self, state: S, out: &mut Vec<(u32, S)>) {
        self.cl.successors(state, out);
    }

    fn index_space(&self) -> Option<u64> {
        self.cl.index_space()
    }

    fn predecessors(&self, state: S, out: &mut Vec<S>) -> bool {
        self.cl.predecessors(state, out)
    }

    fn is_marked(&self, state: S) -> bool {
        self.cl.is_marked(state)
    }

    fn label_name(&self, label: u32) -> String {
        self.cl.label_name(label)
    }

    fn state_name(&self, state: S) -> String {
        self.cl.state_name(state)
    }
}

/// The closed-loop rows of `design` on formation `f`, and the rows the design decides on them
/// ([`crate::design::Design::decided_on_closed_loop`]).
pub(super) fn rows(cx: &mut Ctx, design: &DesignName, f: &Formation) -> Result<(), FormationError> {
    let t = Instant::now();
    let g = cx.input.formations[formation_index(cx.scenario, f)]
        .1
        .clone();
    let initial = all_safe_tuples(&g);
    let any = cx.scenario.design(design)?.closed_loop(g, &initial)?;
    with_width!(&any, cl => rows_of(cx, design, f, cl, t))
}

/// The index of formation `f` in the scenario.
fn formation_index(scenario: &Scenario, f: &Formation) -> usize {
    scenario
        .formations
        .iter()
        .position(|x| x.name == f.name)
        .expect("a formation of the scenario")
}

/// [`rows`] on one closed loop, built since `t`.
fn rows_of<S: Packed>(
    cx: &mut Ctx,
    name: &DesignName,
    f: &Formation,
    cl: &ClosedLoop<S>,
    t: Instant,
) -> Result<(), FormationError> {
    let design = cx.scenario.design(name)?;
    let what = format!("{} / {}", name.word(), f.name);
    let user = cx.options.progress;
    let cb = move |p: &checker::Progress| {
        if let Some(u) = user {
            u(&what, p.states);
        }
    };
    let report = check_closed_loop(cl, cx.options.threads, cx.options.max_states, Some(&cb))?;
    let secs = t.elapsed().as_secs_f64();
    let counts = (report.stats.states, report.stats.transitions);
    let initial = cl.initial_states().len();
    let note = format!(
        "refined closed loop G_k || K_Fk || {} || monitor from all {initial} initial tuples \
         that are not collisions",
        design.supervisor()
    );
    let note = format!("{note}; {}", from_scenario_start(cx, f, cl)?);
    let missing = Verdict::Unknown("not requested".into());
    let aliases = design.decided_on_closed_loop();
    for obligation in Obligation::CLOSED_LOOP {
        let verdict = property(&report, obligation).unwrap_or(&missing);
        let verdict = witnessed(cl, verdict, obligation);
        for alias in aliases.iter().filter(|a| a.closed_loop == obligation) {
            if cx.wanted(alias.row) {
                let row = Finding::new(
                    alias.row,
                    Some(&f.name),
                    verdict.clone(),
                    counts,
                    secs,
                    alias.note.to_string(),
                );
                cx.push(name, row);
            }
        }
        if cx.wanted(obligation) {
            let row = Finding::new(
                obligation,
                Some(&f.name),
                verdict,
                counts,
                secs,
                note.clone(),
            );
            cx.push(name, row);
        }
    }
    Ok(())
}
