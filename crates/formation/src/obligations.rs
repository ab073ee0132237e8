//! The proof obligations of DESIGN.md section 5, run on a scenario for each design, as rows of
//! verdicts with counts and counterexamples in the paper's vocabulary.
//!
//! The obligations, their numbers and what each checks: [`crate::obligation`].
//!
//! The library does no IO: progress goes to a callback, the report is a value.

use std::time::Instant;

use checker::{Checker, Config, Counterexample, Invariant, Model, Packed};
use des::decompose::{Agents, Options as DcOptions, Projection};
use des::{Automaton, Verdict};
use serde::Serialize;

use crate::closedloop::{AnyClosedLoop, ClosedLoop, PairSupervisor, all_safe_tuples};
use crate::corrected::Plan;
use crate::error::FormationError;
use crate::geometry::Geometry;
use crate::models::{Names, abstract_plant, paper_collision_avoidance, reach_keep, refined_plant};
use crate::obligation::Obligation;
use crate::partition::{Partition, Region};
use crate::scenario::{Design, Expected, Formation, Scenario};
use crate::split;
use crate::with_closed_loop;

/// One step of a counterexample: the event and the followers' regions after it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct WitnessStep {
    /// The event, by name.
    pub event: String,
    /// The regions of the followers after the event (`(i,j) / (i,j)`), when the witness lives
    /// in the refined closed loop.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub regions: Option<String>,
}

/// A counterexample or other witness, printable in the paper's vocabulary.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Witness {
    /// One line: what goes wrong.
    pub summary: String,
    /// The initial regions (refined closed loop) or state.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub initial: Option<String>,
    /// The events, in order.
    pub steps: Vec<WitnessStep>,
    /// For a lasso, the step index (0-based) where the cycle starts.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub loop_start: Option<usize>,
    /// The full state at the end of the trace, when known.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub last_state: Option<String>,
    /// Each follower's region at the start and after every step, when the witness lives in the
    /// refined closed loop (empty otherwise): the trace typed, for replay (`simulate
    /// --counterexample` flies it).
    #[serde(skip)]
    pub path: Vec<Vec<Region>>,
}

impl Witness {
    fn of_string(summary: String, events: &[String]) -> Self {
        Self {
            summary,
            initial: None,
            steps: events
                .iter()
                .map(|e| WitnessStep {
                    event: e.clone(),
                    regions: None,
                })
                .collect(),
            loop_start: None,
            last_state: None,
            path: Vec::new(),
        }
    }
}

/// One row of the table. `verify --json` and the proof files are this type serialized (and
/// [`Report`]), so a new field shows in both.
#[derive(Clone, Debug, Serialize)]
pub struct Row {
    /// DESIGN.md section 5 number.
    pub number: u8,
    /// The obligation (serialized by name).
    pub obligation: Obligation,
    /// The design.
    pub design: String,
    /// The formation, for obligations that depend on the geometry (`null` otherwise).
    pub formation: Option<String>,
    /// The verdict with its witness or reason (a violation's reason is its summary).
    #[serde(serialize_with = "serialize_verdict")]
    pub verdict: Verdict<Witness>,
    /// States explored (the checked product's size).
    pub states: u64,
    /// Transitions explored.
    pub transitions: u64,
    /// Wall-clock seconds.
    pub seconds: f64,
    /// What the scenario expects, if it says.
    pub expected: Option<Expected>,
    /// Whether the verdict meets the expectation (`true` when there is none).
    pub meets_expectation: bool,
    /// What exactly was checked.
    pub note: String,
    /// The conditions the row's verdict rests on, each decided on its own (the paper design's
    /// `decomposable` row: DC1-DC4 and the direct test); the expectation applies to the row.
    #[serde(flatten, skip_serializing_if = "Option::is_none")]
    pub conditions: Option<Conditions>,
}

/// The conditions of Lemma 5 for the paper's `A_C` of every pair (DESIGN.md section 5,
/// obligation 3), each with its verdict and witness: the first pair that violates it, or that
/// leaves it unknown, decides. DC3 and DC4 depend on the projection form and are decided in
/// both (observer and the paper's quotient).
#[derive(Clone, Debug, Serialize)]
pub struct Conditions {
    /// DC1 (choice): two events no agent shares, both enabled, can happen in both orders.
    #[serde(serialize_with = "serialize_verdict")]
    pub dc1: Verdict<Witness>,
    /// DC2 (order): what follows does not depend on the order of such two events.
    #[serde(serialize_with = "serialize_verdict")]
    pub dc2: Verdict<Witness>,
    /// DC3 (interleaving): `L(P_1(A_C) || P_2(A_C)) ⊆ L(A_C)`, both projection forms.
    #[serde(serialize_with = "serialize_verdict")]
    pub dc3: Verdict<Witness>,
    /// DC4 (determinism): each `P_k(A_C)` deterministic up to the languages of its successors,
    /// both projection forms.
    #[serde(serialize_with = "serialize_verdict")]
    pub dc4: Verdict<Witness>,
    /// The direct test `A_C ≅ P_1(A_C) || P_2(A_C)` with observer projections.
    #[serde(serialize_with = "serialize_verdict")]
    pub direct_observer: Verdict<Witness>,
    /// The direct test with the paper's quotient projections.
    #[serde(serialize_with = "serialize_verdict")]
    pub direct_quotient: Verdict<Witness>,
}

impl Conditions {
    /// Every condition as (field name, label in the paper's words, verdict), in table order.
    pub fn named(&self) -> [(&'static str, &'static str, &Verdict<Witness>); 6] {
        [
            ("dc1", "DC1 (choice)", &self.dc1),
            ("dc2", "DC2 (order)", &self.dc2),
            ("dc3", "DC3 (interleaving)", &self.dc3),
            ("dc4", "DC4 (determinism)", &self.dc4),
            (
                "direct_observer",
                "A_C ≅ ||P_k(A_C), observer",
                &self.direct_observer,
            ),
            (
                "direct_quotient",
                "A_C ≅ ||P_k(A_C), quotient",
                &self.direct_quotient,
            ),
        ]
    }

    /// The conditions of the pairs' decomposition reports (pair, report).
    fn of_reports(reports: &[((usize, usize), des::decompose::Report)]) -> Conditions {
        use des::decompose::Projection::{Observer, Quotient};
        fn first<'r, W: std::fmt::Display + 'r>(
            verdicts: impl Iterator<Item = (String, &'r Verdict<W>, Vec<String>)>,
        ) -> Verdict<Witness> {
            let mut unknown = None;
            for (label, v, events) in verdicts {
                match v {
                    Verdict::Violated(w) => {
                        return Verdict::Violated(Witness::of_string(
                            format!("{label}: {w}"),
                            &events,
                        ));
                    }
                    Verdict::Unknown(r) => {
                        unknown.get_or_insert_with(|| format!("{label}: {r}"));
                    }
                    Verdict::Holds => {}
                }
            }
            unknown.map_or(Verdict::Holds, Verdict::Unknown)
        }
        let label =
            |r: &des::decompose::Report, form: Option<des::decompose::Projection>| match form {
                Some(f) => format!("{} ({} projection)", r.automaton, f.word()),
                None => r.automaton.clone(),
            };
        let both = [Observer, Quotient];
        Conditions {
            dc1: first(reports.iter().map(|(_, r)| {
                let ev = r
                    .dc1
                    .witness()
                    .map(|w| w.reached_by.clone())
                    .unwrap_or_default();
                (label(r, None), &r.dc1, ev)
            })),
            dc2: first(reports.iter().map(|(_, r)| {
                let ev = r
                    .dc2
                    .witness()
                    .map(|w| w.reached_by.clone())
                    .unwrap_or_default();
                (label(r, None), &r.dc2, ev)
            })),
            dc3: first(reports.iter().flat_map(|(_, r)| {
                both.iter().map(move |&f| {
                    let v = &r.form(f).dc3;
                    let ev = v.witness().map(|w| w.trace.clone()).unwrap_or_default();
                    (label(r, Some(f)), v, ev)
                })
            })),
            dc4: first(reports.iter().flat_map(|(_, r)| {
                both.iter().map(move |&f| {
                    let v = &r.form(f).dc4;
                    let ev = v
                        .witness()
                        .map(|w| w.reached_by.clone())
                        .unwrap_or_default();
                    (label(r, Some(f)), v, ev)
                })
            })),
            direct_observer: first(reports.iter().map(|(_, r)| {
                let v = &r.observer.direct;
                let ev = v.witness().map(|w| w.trace.clone()).unwrap_or_default();
                (label(r, Some(Observer)), v, ev)
            })),
            direct_quotient: first(reports.iter().map(|(_, r)| {
                let v = &r.quotient.direct;
                let ev = v.witness().map(|w| w.trace.clone()).unwrap_or_default();
                (label(r, Some(Quotient)), v, ev)
            })),
        }
    }
}

/// A row's verdict in the project's JSON convention (`des::Verdict`'s), with the violation in
/// words as the reason of a violated verdict.
fn serialize_verdict<S: serde::Serializer>(v: &Verdict<Witness>, s: S) -> Result<S::Ok, S::Error> {
    use serde::ser::SerializeStruct as _;
    let mut out = s.serialize_struct("Verdict", 3)?;
    out.serialize_field("verdict", v.word())?;
    out.serialize_field("witness", &v.witness())?;
    let reason = match v {
        Verdict::Holds => None,
        Verdict::Violated(w) => Some(w.summary.as_str()),
        Verdict::Unknown(r) => Some(r.as_str()),
    };
    out.serialize_field("reason", &reason)?;
    out.end()
}

/// Whether `verdict` meets the expectation (`true` when there is none).
fn meets(expected: Option<Expected>, verdict: &Verdict<Witness>) -> bool {
    expected.is_none_or(|e| e.word() == verdict.word())
}

/// The progress callback of a run: what is being explored, states found so far.
pub type ProgressFn<'a> = &'a (dyn Fn(&str, u64) + Sync);

/// The vertex-condition check of obligation 7: the verdict and the number of conditions.
pub type VertexFn<'a> = &'a dyn Fn(&Scenario) -> (Verdict<Witness>, u64);

/// Options of a run.
#[derive(Default)]
pub struct Options<'a> {
    /// Worker threads for the closed-loop explorations (0: one per core).
    pub threads: usize,
    /// State budget of every exploration (verdict unknown beyond it).
    pub max_states: Option<u64>,
    /// Only these obligations (all when empty).
    pub only: Vec<Obligation>,
    /// Progress of long explorations: (what, states so far).
    pub progress: Option<ProgressFn<'a>>,
    /// The vertex-condition check of obligation 7, when the simulator provides one: it gets the
    /// scenario and returns the verdict with a count of conditions checked.
    pub vertex_conditions: Option<VertexFn<'a>>,
}

/// The whole report of a scenario.
#[derive(Clone, Debug, Serialize)]
pub struct Report {
    /// The scenario's name.
    pub scenario: String,
    /// Partition and thresholds, for the reader.
    pub parameters: String,
    /// Whether every row meets its expectation.
    pub result: bool,
    /// Remarks about the scenario (see [`Scenario::warnings`]).
    pub warnings: Vec<String>,
    /// Every row, in table order.
    pub rows: Vec<Row>,
}

struct Ctx<'a, 'b> {
    scenario: &'a Scenario,
    options: &'a Options<'b>,
    partition: Partition,
    names: Names,
    rows: Vec<Row>,
    /// The rows of obligations 1 and 7, which do not depend on the collision-avoidance
    /// design: computed for the first design, copied for the others ([`Ctx::reuse_shared`]).
    shared: Vec<Row>,
    /// The geometry of each formation, in the scenario's order (computed once).
    geometries: Vec<Geometry>,
}

impl Ctx<'_, '_> {
    /// The geometry of formation `f` of the scenario.
    fn geometry(&self, f: &Formation) -> Geometry {
        let i = self
            .scenario
            .formations
            .iter()
            .position(|x| x.name == f.name)
            .expect("a formation of the scenario");
        self.geometries[i].clone()
    }

    fn wanted(&self, obligation: Obligation) -> bool {
        self.options.only.is_empty() || self.options.only.contains(&obligation)
    }

    /// Copies the row of `obligation` computed for an earlier design, if there is one, for
    /// `design`.
    fn reuse_shared(&mut self, obligation: Obligation, design: Design) -> bool {
        let Some(row) = self.shared.iter().find(|r| r.obligation == obligation) else {
            return false;
        };
        let mut row = row.clone();
        row.design = design.word().to_string();
        row.expected = self.scenario.expected(design, obligation, "");
        row.meets_expectation = meets(row.expected, &row.verdict);
        row.note = format!("{} (shared by every design)", row.note);
        self.rows.push(row);
        true
    }

    /// Keeps the row just pushed for the other designs (see [`Ctx::reuse_shared`]).
    fn share_last(&mut self) {
        self.shared.extend(self.rows.last().cloned());
    }

    #[allow(clippy::too_many_arguments)]
    fn push(
        &mut self,
        obligation: Obligation,
        design: Design,
        formation: Option<&str>,
        verdict: Verdict<Witness>,
        states: u64,
        transitions: u64,
        seconds: f64,
        note: String,
    ) {
        let expected = self
            .scenario
            .expected(design, obligation, formation.unwrap_or(""));
        let meets_expectation = meets(expected, &verdict);
        self.rows.push(Row {
            number: obligation.number(),
            obligation,
            design: design.word().to_string(),
            formation: formation.map(str::to_string),
            verdict,
            states,
            transitions,
            seconds,
            expected,
            meets_expectation,
            note,
            conditions: None,
        });
    }
}

fn pairs(n: usize) -> Vec<(usize, usize)> {
    (0..n)
        .flat_map(|k| (k + 1..n).map(move |l| (k, l)))
        .collect()
}

/// Runs every requested obligation of every design of the scenario.
pub fn run(scenario: &Scenario, options: &Options) -> Result<Report, FormationError> {
    let partition = scenario.partition()?;
    let n = scenario.followers();
    let geometries = scenario
        .formations
        .iter()
        .map(|f| scenario.geometry(f))
        .collect::<Result<_, _>>()?;
    let mut cx = Ctx {
        scenario,
        options,
        partition,
        names: Names::new(n),
        rows: Vec::new(),
        shared: Vec::new(),
        geometries,
    };
    for &design in &scenario.designs {
        run_design(&mut cx, design)?;
    }
    let s = &scenario.safety;
    let mut rows = cx.rows;
    rows.sort_by_key(|r| {
        (
            scenario.designs.iter().position(|d| d.word() == r.design),
            r.obligation,
            r.formation
                .as_ref()
                .and_then(|f| scenario.formations.iter().position(|x| &x.name == f)),
        )
    });
    Ok(Report {
        scenario: scenario.name.clone(),
        parameters: format!(
            "N = {n}, R_m = {}, n_r = {}, n_theta = {} ({} regions per follower), d_safe = {}, \
             d_alarm = {}, u_max = {}",
            partition.r_max(),
            partition.n_r(),
            partition.n_theta(),
            partition.num_regions(),
            s.d_safe,
            s.d_alarm,
            s.u_max
        ),
        result: rows.iter().all(|r| r.meets_expectation),
        warnings: scenario.warnings(),
        rows,
    })
}

fn run_design(cx: &mut Ctx, design: Design) -> Result<(), FormationError> {
    if cx.wanted(Obligation::KfControllable) {
        kf_controllable(cx, design)?;
    }
    match design {
        Design::Paper => {
            if cx.wanted(Obligation::KcControllable) {
                kc_controllable(cx)?;
            }
            if cx.wanted(Obligation::Decomposable)
                || cx.wanted(Obligation::Bisimilar)
                || cx.wanted(Obligation::Nonconflicting)
            {
                paper_abstract(cx)?;
            }
        }
        Design::Corrected => {
            if cx.wanted(Obligation::Decomposable) || cx.wanted(Obligation::Bisimilar) {
                corrected_split(cx)?;
            }
        }
    }
    let corrected_shared = [Obligation::KcControllable, Obligation::Nonconflicting];
    if Obligation::CLOSED_LOOP.iter().any(|&o| cx.wanted(o))
        || (design == Design::Corrected && corrected_shared.iter().any(|&o| cx.wanted(o)))
    {
        for f in cx.scenario.formations.clone() {
            closed_loop_rows(cx, design, &f)?;
        }
    }
    if cx.wanted(Obligation::VertexConditions)
        && !cx.reuse_shared(Obligation::VertexConditions, design)
    {
        let t = Instant::now();
        let (verdict, count) = match cx.options.vertex_conditions {
            Some(check) => check(cx.scenario),
            None => (
                Verdict::Unknown(
                    "vertex checks not built (the simulator's check is not linked)".into(),
                ),
                0,
            ),
        };
        cx.push(
            Obligation::VertexConditions,
            design,
            None,
            verdict,
            count,
            0,
            t.elapsed().as_secs_f64(),
            "Belta-Habets vertex conditions of every region controller (DESIGN.md section 7)"
                .into(),
        );
        cx.share_last();
    }
    Ok(())
}

/// `G_k` with every event of `E_k` it lacks self-looped (what the rest of the team and the
/// monitor may do at any time), over every state of `G_k` and without an initial state: the
/// plant of obligation 1 from region `r` is it started in `r`'s idle state and restricted to
/// what is accessible from there ([`plant_from`]).
fn plant_in_context(cx: &Ctx, k: usize) -> Automaton {
    let g = refined_plant(&cx.names, k, &cx.partition, &[]);
    let local = cx.names.local_events(k, &cx.partition);
    let mut alphabet = g.alphabet().clone();
    let extra: Vec<_> = local
        .iter()
        .filter(|e| !alphabet.contains(&e.name))
        .cloned()
        .collect();
    for e in &extra {
        alphabet.insert(e.clone());
    }
    let ids: Vec<des::EventId> = g
        .alphabet()
        .ids()
        .map(|e| alphabet.get(g.alphabet().name(e)).expect("copied"))
        .collect();
    let extra: Vec<des::EventId> = extra
        .iter()
        .map(|e| alphabet.get(&e.name).expect("added"))
        .collect();
    let mut b = des::AutomatonBuilder::new(g.name(), alphabet);
    b.add_states(g.num_states());
    for q in g.states() {
        b.set_state_name(q, g.state_name(q).map(str::to_string));
        b.set_marked(q, g.is_marked(q));
        for edge in g.edges(q) {
            b.add_transition(q, ids[edge.event.index()], edge.target);
        }
        for &e in &extra {
            b.add_transition(q, e, q);
        }
    }
    b.build()
}

/// The plant of obligation 1 from region `r`: [`plant_in_context`] started in `r`'s idle state
/// `start`, restricted to what is accessible from there (state numbers keep their order, so
/// every search over it meets states and events as over a plant built from `r` alone).
fn plant_from(full: &Automaton, start: des::StateId) -> Automaton {
    let g = full.with_initial(&[start]);
    let keep = des::reach::accessible_mask(&g);
    if keep.iter().all(|&x| x) {
        g
    } else {
        g.restrict(&keep).0
    }
}

/// The worker pool of the searches that run in parallel, with the requested threads.
fn pool(cx: &Ctx) -> Result<rayon::ThreadPool, FormationError> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(cx.options.threads)
        .build()
        .map_err(|e| FormationError::ThreadPool {
            threads: cx.options.threads,
            source: std::sync::Arc::new(e),
        })
}

fn controllability_witness(w: &des::control::ControllabilityWitness) -> Witness {
    Witness::of_string(
        format!(
            "after this string the plant (at {}) can do the uncontrollable {}, which the \
             specification (at {}) disables",
            w.plant_state, w.event, w.spec_state
        ),
        &w.string,
    )
}

fn kf_controllable(cx: &mut Ctx, design: Design) -> Result<(), FormationError> {
    if cx.reuse_shared(Obligation::KfControllable, design) {
        return Ok(());
    }
    let t = Instant::now();
    let workers = pool(cx)?;
    let n = cx.names.followers();
    let mut states = 0u64;
    let mut transitions = 0u64;
    let mut verdict = Verdict::Holds;
    'all: for k in 0..n {
        let a = abstract_plant(&cx.names, k, &cx.partition);
        for start in [false, true] {
            let spec = reach_keep(&cx.names, k, &cx.partition, start);
            states += (a.num_states() * spec.num_states()) as u64;
            transitions += a.num_transitions() as u64;
            if let Verdict::Violated(w) = des::control::is_controllable(&a, &spec)? {
                let mut w = controllability_witness(&w);
                w.summary = format!("K_F{} w.r.t. L(A_{}): {}", k + 1, k + 1, w.summary);
                verdict = Verdict::Violated(w);
                break 'all;
            }
        }
        let specs = [
            reach_keep(&cx.names, k, &cx.partition, false),
            reach_keep(&cx.names, k, &cx.partition, true),
        ];
        // The regions are checked in parallel and their results read in order: the counts and
        // the first violation are those of checking them one after the other.
        let full = plant_in_context(cx, k);
        let layout = crate::models::RefinedLayout { n, k };
        let regions: Vec<(Region, des::StateId)> = cx
            .partition
            .regions()
            .map(|r| {
                let idle = layout.state(&cx.partition, r, crate::models::Mode::Idle);
                (r, des::StateId::new(idle))
            })
            .collect();
        let checks = workers.install(|| {
            use rayon::prelude::*;
            regions
                .par_iter()
                .map(|&(r, start)| {
                    let g = plant_from(&full, start);
                    let spec = &specs[usize::from(r.is_first_circle())];
                    let v = des::control::is_controllable(&g, spec);
                    (g.num_states() as u64, g.num_transitions() as u64, v)
                })
                .collect::<Vec<_>>()
        });
        for ((r, _), (s, tr, v)) in regions.iter().zip(checks) {
            states += s;
            transitions += tr;
            if let Verdict::Violated(w) = v? {
                let mut w = controllability_witness(&w);
                w.summary = format!(
                    "K_F{} w.r.t. L(G_{}) from {}: {}",
                    k + 1,
                    k + 1,
                    r,
                    w.summary
                );
                verdict = Verdict::Violated(w);
                break 'all;
            }
        }
    }
    cx.push(
        Obligation::KfControllable,
        design,
        None,
        verdict,
        states,
        transitions,
        t.elapsed().as_secs_f64(),
        format!(
            "K_Fk against A_k (both initial states) and against G_k from each of the {} regions",
            cx.partition.num_regions()
        ),
    );
    cx.share_last();
    Ok(())
}

fn kc_controllable(cx: &mut Ctx) -> Result<(), FormationError> {
    let t = Instant::now();
    let n = cx.names.followers();
    let mut states = 0u64;
    let mut transitions = 0u64;
    let mut verdict = Verdict::Holds;
    for (k, l) in pairs(n) {
        let plant = des::compose::sync(&[
            &abstract_plant(&cx.names, k, &cx.partition),
            &abstract_plant(&cx.names, l, &cx.partition),
        ]);
        let kc = paper_collision_avoidance(&cx.names, k, l, &cx.partition);
        states += (plant.num_states() * kc.num_states()) as u64;
        transitions += (plant.num_transitions() + kc.num_transitions()) as u64;
        if let Verdict::Violated(w) = des::control::is_controllable(&plant, &kc)? {
            let mut w = controllability_witness(&w);
            w.summary = format!("{}: {}", kc.name(), w.summary);
            verdict = Verdict::Violated(w);
            break;
        }
    }
    cx.push(
        Obligation::KcControllable,
        Design::Paper,
        None,
        verdict,
        states,
        transitions,
        t.elapsed().as_secs_f64(),
        "K_C of every pair against L(A_k || A_l) and E_uc".into(),
    );
    Ok(())
}

/// Obligations 3, 4, 5 of the paper's design on the abstract plants.
fn paper_abstract(cx: &mut Ctx) -> Result<(), FormationError> {
    let n = cx.names.followers();
    let p = cx.partition;
    let plants: Vec<Automaton> = (0..n).map(|k| abstract_plant(&cx.names, k, &p)).collect();
    let modules: Vec<Automaton> = (0..n)
        .map(|k| reach_keep(&cx.names, k, &p, false))
        .collect();
    let kcs: Vec<((usize, usize), Automaton)> = pairs(n)
        .into_iter()
        .map(|(k, l)| ((k, l), paper_collision_avoidance(&cx.names, k, l, &p)))
        .collect();
    // Obligation 3.
    let t = Instant::now();
    let mut reports = Vec::new();
    let mut dc_verdict = Verdict::Holds;
    let mut dc_states = 0u64;
    let mut dc_transitions = 0u64;
    for ((k, l), kc) in &kcs {
        let sets: Vec<Vec<String>> = [*k, *l]
            .iter()
            .map(|&f| {
                cx.names
                    .local_events(f, &p)
                    .into_iter()
                    .map(|e| e.name)
                    .filter(|e| kc.alphabet().contains(e))
                    .collect()
            })
            .collect();
        let agents = Agents::new(kc, &sets)?;
        let report = des::decompose::check(kc, &agents, &DcOptions::default())?;
        dc_states += kc.num_states() as u64;
        dc_transitions += kc.num_transitions() as u64;
        if dc_verdict.holds() {
            for form in [Projection::Observer, Projection::Quotient] {
                let ok = report.conditions_hold(form) && report.form(form).direct.holds();
                if !ok {
                    let text = report.render(form);
                    dc_verdict = if report.form(form).direct.is_violated()
                        || !report.conditions_hold(form)
                            && [
                                report.dc1.is_violated(),
                                report.dc2.is_violated(),
                                report.form(form).dc3.is_violated(),
                                report.form(form).dc4.is_violated(),
                            ]
                            .iter()
                            .any(|&b| b)
                    {
                        Verdict::Violated(Witness {
                            summary: format!("{} ({} projection)", kc.name(), form.word()),
                            initial: None,
                            steps: Vec::new(),
                            loop_start: None,
                            last_state: Some(text),
                            path: Vec::new(),
                        })
                    } else {
                        Verdict::Unknown(text)
                    };
                    break;
                }
            }
        }
        reports.push(((*k, *l), report));
    }
    let differ = reports
        .iter()
        .flat_map(|(_, r)| r.differences.iter())
        .filter(|d| d.is_some())
        .count();
    if cx.wanted(Obligation::Decomposable) {
        cx.push(
            Obligation::Decomposable,
            Design::Paper,
            None,
            dc_verdict,
            dc_states,
            dc_transitions,
            t.elapsed().as_secs_f64(),
            format!(
                "DC1-DC4 and the direct test for A_C of every pair, observer and quotient \
                 projections; the two forms differ for {differ} local supervisor(s)"
            ),
        );
        if let Some(row) = cx.rows.last_mut() {
            row.conditions = Some(Conditions::of_reports(&reports));
        }
    }
    // Obligation 4.
    if cx.wanted(Obligation::Nonconflicting) {
        let t = Instant::now();
        let mut ops: Vec<&Automaton> = plants.iter().collect();
        ops.extend(modules.iter());
        ops.extend(kcs.iter().map(|(_, a)| a));
        let limit = cx.options.max_states.map(|m| m as usize);
        let composed = des::compose::sync_with(
            &ops,
            &des::compose::ComposeOptions {
                name_states: false,
                max_states: limit,
            },
        );
        let (states, transitions) = composed
            .as_ref()
            .map(|c| (c.num_states() as u64, c.num_transitions() as u64))
            .unwrap_or((0, 0));
        let verdict = des::nonblocking::nonconflicting_with(&ops, limit).map(|w| {
            Witness::of_string(format!("blocking state {}", w.blocking_state()), &w.events)
        });
        cx.push(
            Obligation::Nonconflicting,
            Design::Paper,
            None,
            verdict,
            states,
            transitions,
            t.elapsed().as_secs_f64(),
            "A_1 || .. || A_N || A_F1 || .. || A_FN || A_C nonblocking (A_k marks R_k)".into(),
        );
    }
    // Obligation 5.
    if cx.wanted(Obligation::Bisimilar) {
        let t = Instant::now();
        let mut ops: Vec<&Automaton> = plants.iter().collect();
        ops.extend(modules.iter());
        ops.extend(kcs.iter().map(|(_, a)| a));
        let central = des::compose::sync(&ops);
        let mut verdict = Verdict::Holds;
        let mut states = central.num_states() as u64;
        let mut transitions = central.num_transitions() as u64;
        for form in [Projection::Observer, Projection::Quotient] {
            // Local supervisors of follower f: its projection of every pair's A_C.
            let mut team = Vec::new();
            for f in 0..n {
                let mut local: Vec<&Automaton> = vec![&plants[f], &modules[f]];
                for ((k, l), r) in &reports {
                    let locals = &r.form(form).locals;
                    if locals.is_empty() {
                        continue;
                    }
                    if f == *k {
                        local.push(&locals[0]);
                    } else if f == *l {
                        local.push(&locals[1]);
                    }
                }
                team.push(des::compose::sync(&local));
            }
            let refs: Vec<&Automaton> = team.iter().collect();
            let decentral = des::compose::sync(&refs);
            states += decentral.num_states() as u64;
            transitions += decentral.num_transitions() as u64;
            if reports.iter().any(|(_, r)| r.form(form).locals.is_empty()) {
                verdict =
                    Verdict::Unknown(format!("the {} projections were not built", form.word()));
                break;
            }
            if let Verdict::Violated(w) = des::bisim::bisimilar(&central, &decentral) {
                verdict = Verdict::Violated(Witness::of_string(
                    format!(
                        "centralized and decentralized ({} projections) closed loops differ: {:?}",
                        form.word(),
                        w.ending
                    ),
                    &w.trace().iter().map(|s| s.to_string()).collect::<Vec<_>>(),
                ));
                break;
            }
        }
        let mut refined = Vec::new();
        if verdict.holds() {
            for f in cx.scenario.formations.clone() {
                for form in [Projection::Observer, Projection::Quotient] {
                    // Quotient locals bisimilar to the observer ones fly the same closed loop.
                    if form == Projection::Quotient && differ == 0 {
                        refined.push(format!(
                            "{}: quotient = observer (the local supervisors are bisimilar)",
                            f.name
                        ));
                        continue;
                    }
                    let locals: Vec<_> =
                        reports.iter().map(|(_, r)| &r.form(form).locals).collect();
                    if locals
                        .iter()
                        .any(|l| l.iter().any(|a| !a.is_deterministic()))
                    {
                        refined.push(format!(
                            "{}: {} projections nondeterministic, not flown",
                            f.name,
                            form.word()
                        ));
                        continue;
                    }
                    let g = cx.geometry(&f);
                    let initial = all_safe_tuples(&g);
                    let central = match AnyClosedLoop::new(
                        g.clone(),
                        pair_supervisors(Design::Paper, &g),
                        &initial,
                    ) {
                        Ok(c) => c,
                        Err(e) => {
                            refined.push(format!("{}: {} not flown ({e})", f.name, form.word()));
                            continue;
                        }
                    };
                    let sups = locals
                        .iter()
                        .map(|l| {
                            PairSupervisor::Decentralized(Box::new((l[0].clone(), l[1].clone())))
                        })
                        .collect();
                    // The refined comparison is evidence beyond the paper's (abstract) claim:
                    // when it cannot be built, say so in the note and keep the abstract verdict.
                    let decentral = match AnyClosedLoop::new(g, sups, &initial) {
                        Ok(d) => d,
                        Err(e) => {
                            refined.push(format!("{}: {} not flown ({e})", f.name, form.word()));
                            continue;
                        }
                    };
                    let max = cx.options.max_states;
                    let (v, pairs) = with_closed_loop!(&central, a => {
                        with_closed_loop!(&decentral, b => crate::closedloop::lockstep(a, b, max))
                    });
                    states += pairs;
                    refined.push(match &v {
                        Verdict::Unknown(r) => format!("{}: {} unknown ({r})", f.name, form.word()),
                        _ => format!("{}: {} {}", f.name, form.word(), v.word()),
                    });
                    match v {
                        Verdict::Holds => {}
                        // Budget hit or nondeterminism: evidence missing, noted above.
                        Verdict::Unknown(_) => {}
                        Verdict::Violated(d) => {
                            verdict = Verdict::Violated(Witness::of_string(
                                format!(
                                    "refined closed loops of {} with K_C and with the {} local supervisors differ: {}",
                                    f.name,
                                    form.word(),
                                    d.detail
                                ),
                                &d.events,
                            ));
                        }
                    }
                }
            }
        }
        cx.push(
            Obligation::Bisimilar,
            Design::Paper,
            None,
            verdict,
            states,
            transitions,
            t.elapsed().as_secs_f64(),
            format!(
                "||_k (A_k || A_Fk || P_k(A_C)) bisimilar to A_1 || .. || A_Fk .. || A_C, both \
                 projection forms; refined closed loops with the local supervisors against K_C \
                 from every initial pair: {}",
                refined.join(", ")
            ),
        );
    }
    Ok(())
}

/// The region pairs of followers `k`, `l` that are not collision pairs (the roots of
/// [`split::direct_test`]).
fn safe_pairs(g: &Geometry, k: usize, l: usize) -> Vec<(Region, Region)> {
    let p = g.partition();
    p.regions()
        .flat_map(|rk| p.regions().map(move |rl| (rk, rl)))
        .filter(|&(rk, rl)| !g.is_collision(k, rk, l, rl))
        .collect()
}

/// A decomposition witness in the paper's vocabulary.
fn split_witness(w: &split::SplitWitness, summary: String) -> Witness {
    Witness {
        initial: Some(format!("{} / {}", w.initial.0, w.initial.1)),
        last_state: Some(format!("regions {}", w.regions)),
        ..Witness::of_string(format!("{summary}: {}", w.detail), &w.events)
    }
}

/// One line for a decomposition witness: `from (i,j) / (i,j) after a b c: detail`.
fn split_line(w: &split::SplitWitness) -> String {
    format!(
        "from {} / {} after [{}]: {}",
        w.initial.0,
        w.initial.1,
        w.events.join(" "),
        w.detail
    )
}

/// Obligations 3 and 5 for the corrected design ([`crate::split`]): for every formation and
/// pair, the direct test `K_C' ≅ P_k(K_C') || P_l(K_C')` from every initial pair with the
/// move commands shared (and the paper's sharing and each of the eight extra observations
/// shown insufficient and necessary); then the refined closed loop flown with the local
/// supervisors against the centralized one.
fn corrected_split(cx: &mut Ctx) -> Result<(), FormationError> {
    struct Job {
        formation: usize,
        k: usize,
        l: usize,
    }
    let n = cx.names.followers();
    let formations = cx.scenario.formations.clone();
    let geometries: Vec<Geometry> = formations.iter().map(|f| cx.geometry(f)).collect();
    let jobs: Vec<Job> = (0..formations.len())
        .flat_map(|f| {
            pairs(n)
                .into_iter()
                .map(move |(k, l)| Job { formation: f, k, l })
        })
        .collect();
    let max_states = cx.options.max_states;
    let per_root = sharing_budget(max_states);
    type Found = (
        split::SplitOutcome,
        Verdict<split::SplitWitness>,
        Vec<split::Needed>,
        usize,
        f64,
    );
    let run = |job: &Job| -> Option<Found> {
        let t = Instant::now();
        let g = &geometries[job.formation];
        let plan = Plan::new(g, job.k, job.l);
        let kc = split::KcPrime::new(g, &plan, job.k, job.l)?;
        let roots = safe_pairs(g, job.k, job.l);
        let sharing = split::Sharing::moves(kc.alphabet());
        // Each search is parallel inside; the three run side by side.
        let (out, (paper, needed)) = rayon::join(
            || split::direct_test(&kc, &sharing, &roots, true, max_states),
            || {
                rayon::join(
                    || split::paper_sharing(&kc, &roots, per_root),
                    || split::necessity(&kc, &roots, per_root),
                )
            },
        );
        Some((out, paper, needed, roots.len(), t.elapsed().as_secs_f64()))
    };
    // One job at a time, so that each row's time is its own.
    let found: Vec<Option<Found>> = pool(cx)?.install(|| jobs.iter().map(run).collect());
    for (fi, f) in formations.iter().enumerate() {
        let mut verdict = Verdict::Holds;
        let (mut states, mut transitions, mut secs) = (0u64, 0u64, 0.0f64);
        let mut lines = Vec::new();
        for (job, r) in jobs.iter().zip(&found).filter(|(j, _)| j.formation == fi) {
            let pair = format!("K_C'{}{}", job.k + 1, job.l + 1);
            let Some((out, paper, needed, roots, t)) = r else {
                verdict = Verdict::Unknown(format!(
                    "{pair}: the partition has more than {} regions",
                    split::MAX_REGIONS
                ));
                continue;
            };
            states += out.states;
            transitions += out.transitions;
            secs += t;
            match &out.verdict {
                Verdict::Holds => {}
                Verdict::Violated(w) => {
                    if !verdict.is_violated() {
                        verdict = Verdict::Violated(split_witness(
                            w,
                            format!("{pair} is not decomposable with the move commands shared"),
                        ));
                    }
                }
                Verdict::Unknown(r) => {
                    if verdict.holds() {
                        verdict = Verdict::Unknown(format!("{pair}: {r}"));
                    }
                }
            }
            let shown = needed.iter().filter(|x| x.verdict.is_violated()).count();
            let example = needed
                .iter()
                .find_map(|x| match &x.verdict {
                    Verdict::Violated(w) => Some(format!(
                        "without UAV{} observing {}: {}",
                        x.observer + 1,
                        x.event,
                        split_line(w)
                    )),
                    _ => None,
                })
                .unwrap_or_default();
            lines.push(format!(
                "{pair}: {} roots, {} triples; with the paper's sharing {}; each follower \
                 observes the other's 4 move commands ({} extra observations), {shown} of them \
                 shown necessary ({example})",
                roots,
                out.states,
                match paper {
                    Verdict::Violated(w) => format!("not decomposable ({})", split_line(w)),
                    Verdict::Holds => "decomposable".to_string(),
                    Verdict::Unknown(r) => format!("undecided ({r})"),
                },
                needed.len()
            ));
        }
        if cx.wanted(Obligation::Decomposable) {
            cx.push(
                Obligation::Decomposable,
                Design::Corrected,
                Some(&f.name),
                verdict.clone(),
                states,
                transitions,
                secs,
                format!(
                    "K_C' (one initial state per initial pair) = P_k(K_C') || P_l(K_C') from \
                     every initial pair that is not a collision, by lockstep subset \
                     construction (DC1-DC4 are sufficient conditions for this equality; it is \
                     decided directly); the local supervisors flown are these projections; \
                     the sharing searches try one initial pair at a time, at most {per_root} \
                     triples each (the smaller of {SHARING_TRIPLES} and --max-states); {}",
                    lines.join("; ")
                ),
            );
        }
        if cx.wanted(Obligation::Bisimilar) {
            let t = Instant::now();
            let g = geometries[fi].clone();
            let initial = all_safe_tuples(&g);
            // The lockstep runs on 64-bit states: a closed loop that needs more is not flown.
            let flown =
                ClosedLoop::new(g.clone(), pair_supervisors(Design::Corrected, &g), &initial)
                    .and_then(|central| {
                        crate::closedloop::lockstep_locals(
                            &central,
                            &split::Sharing::moves,
                            cx.options.max_states,
                        )
                    });
            let (v, explored, moves, note) = match flown {
                Ok((v, pairs, moves)) => {
                    let v = match v {
                        Verdict::Holds => Verdict::Holds,
                        Verdict::Unknown(r) => Verdict::Unknown(r),
                        Verdict::Violated(d) => Verdict::Violated(Witness::of_string(
                            format!(
                                "the refined closed loops with K_C' and with its local \
                                     supervisors differ: {}",
                                d.detail
                            ),
                            &d.events,
                        )),
                    };
                    (v, pairs, moves, format!("{pairs} state pairs"))
                }
                Err(e) => (
                    Verdict::Unknown(format!("the decentralized closed loop is not flown: {e}")),
                    0,
                    0,
                    "not flown".to_string(),
                ),
            };
            let v = if verdict.is_violated() && v.holds() {
                Verdict::Unknown(
                    "obligation 3 fails: the local supervisors are not the projections".into(),
                )
            } else {
                v
            };
            cx.push(
                Obligation::Bisimilar,
                Design::Corrected,
                Some(&f.name),
                v,
                explored,
                moves,
                t.elapsed().as_secs_f64(),
                format!(
                    "refined closed loop G_k || K_Fk || P_k(K_C') || monitor (local supervisors \
                     observing each other's move commands) in lockstep with G_k || K_Fk || K_C' \
                     || monitor from all {} initial tuples ({note}); deterministic, so equal \
                     behaviour with marking is bisimulation",
                    initial.len()
                ),
            );
        }
    }
    Ok(())
}

/// The triples each root-by-root search of the sharing (the paper's sharing, each of the eight
/// removals) may explore before it moves on to the next initial pair: a disagreement, when
/// there is one, is near its root, so a small budget per root finds it sooner.
const SHARING_TRIPLES: u64 = 20_000;

/// The per-root budget of the sharing searches: [`SHARING_TRIPLES`], or the user's state budget
/// when that is smaller.
fn sharing_budget(max_states: Option<u64>) -> u64 {
    max_states.map_or(SHARING_TRIPLES, |m| m.min(SHARING_TRIPLES))
}

/// The pair supervisors of a design on a geometry.
pub fn pair_supervisors(design: Design, g: &Geometry) -> Vec<PairSupervisor> {
    let names = Names::new(g.followers());
    pairs(g.followers())
        .into_iter()
        .map(|(k, l)| match design {
            Design::Paper => {
                PairSupervisor::Centralized(paper_collision_avoidance(&names, k, l, g.partition()))
            }
            Design::Corrected => PairSupervisor::Corrected(Plan::new(g, k, l)),
        })
        .collect()
}

/// The refined closed loop of `design` on formation `f`, from every tuple of regions that is
/// not a collision, over the narrowest packed state that holds it (obligation 6 runs on it).
pub fn any_closed_loop(
    scenario: &Scenario,
    design: Design,
    f: &Formation,
) -> Result<AnyClosedLoop, FormationError> {
    any_closed_loop_on(scenario.geometry(f)?, design)
}

/// [`any_closed_loop`] on geometry `g`.
fn any_closed_loop_on(g: Geometry, design: Design) -> Result<AnyClosedLoop, FormationError> {
    let sups = pair_supervisors(design, &g);
    let initial = all_safe_tuples(&g);
    AnyClosedLoop::new(g, sups, &initial)
}

/// The refined closed loop of `design` on formation `f`, from every tuple of regions that is
/// not a collision, over `u64` states (an error when it needs more than 64 bits).
pub fn closed_loop(
    scenario: &Scenario,
    design: Design,
    f: &Formation,
) -> Result<ClosedLoop, FormationError> {
    closed_loop_on(scenario.geometry(f)?, design)
}

/// The refined closed loop of `design` on geometry `g`, from every safe tuple.
fn closed_loop_on(g: Geometry, design: Design) -> Result<ClosedLoop, FormationError> {
    let sups = pair_supervisors(design, &g);
    let initial = all_safe_tuples(&g);
    ClosedLoop::new(g, sups, &initial)
}

/// Converts a checker counterexample of the closed loop into a witness.
pub fn closed_loop_witness<S: Packed>(
    cl: &ClosedLoop<S>,
    c: &Counterexample<S>,
    summary: String,
) -> Witness {
    let regions = |s: S| {
        cl.positions(s)
            .iter()
            .map(|(r, _)| r.to_string())
            .collect::<Vec<_>>()
            .join(" / ")
    };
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
    check_model(cl, cl, threads, max_states, progress)
}

/// [`check_closed_loop`] on `model`, which explores `cl`'s states (`cl` itself, or `cl` from
/// other initial states).
fn check_model<S: Packed, M: Model<State = S>>(
    model: &M,
    cl: &ClosedLoop<S>,
    threads: usize,
    max_states: Option<u64>,
    progress: Option<&(dyn Fn(&checker::Progress) + Sync)>,
) -> Result<checker::Report<S>, FormationError> {
    let collision = Invariant {
        name: Obligation::CollisionFree.name().into(),
        bad: Box::new(|s| cl.collision(s).is_some()),
        explain: Some(Box::new(|s| {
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
        })),
    };
    let control = Invariant {
        name: Obligation::ClosedLoopControllable.name().into(),
        bad: Box::new(|s| cl.disabled_uncontrollable(s).is_some()),
        explain: Some(Box::new(|s| {
            let (e, who) = cl.disabled_uncontrollable(s).expect("bad state");
            format!("{who} disables the uncontrollable {e}, which the plant offers")
        })),
    };
    let config = Config {
        threads,
        max_states,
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
fn property<S>(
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

/// The verdicts of the closed-loop rows (obligation 6) of one design and formation, found again
/// by the same exploration as [`run`] (the checker's results do not depend on the thread count,
/// so each counterexample is the same shortest trace `verify` prints, with its typed
/// [`Witness::path`]): each obligation of [`Obligation::CLOSED_LOOP`], in order.
pub fn closed_loop_counterexamples(
    scenario: &Scenario,
    design: Design,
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
    let any = any_closed_loop(scenario, design, f)?;
    with_closed_loop!(&any, cl => counterexamples_of(cl, threads, max_states))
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
                Some(Verdict::Holds) => Verdict::Holds,
                Some(Verdict::Unknown(r)) => Verdict::Unknown(r.clone()),
                Some(Verdict::Violated(c)) => {
                    let summary = c
                        .detail
                        .clone()
                        .unwrap_or_else(|| what_fails(obligation).to_string());
                    Verdict::Violated(closed_loop_witness(cl, c, summary))
                }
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
    let shown = start
        .iter()
        .map(|r| r.to_string())
        .collect::<Vec<_>>()
        .join(" / ");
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

fn closed_loop_rows(cx: &mut Ctx, design: Design, f: &Formation) -> Result<(), FormationError> {
    let t = Instant::now();
    let any = any_closed_loop_on(cx.geometry(f), design)?;
    with_closed_loop!(&any, cl => closed_loop_rows_of(cx, design, f, cl, t))
}

/// [`closed_loop_rows`] on one closed loop, built since `t`.
fn closed_loop_rows_of<S: Packed>(
    cx: &mut Ctx,
    design: Design,
    f: &Formation,
    cl: &ClosedLoop<S>,
    t: Instant,
) -> Result<(), FormationError> {
    let what = format!("{} / {}", design.word(), f.name);
    let user = cx.options.progress;
    let cb = move |p: &checker::Progress| {
        if let Some(u) = user {
            u(&what, p.states);
        }
    };
    let report = check_closed_loop(cl, cx.options.threads, cx.options.max_states, Some(&cb))?;
    let secs = t.elapsed().as_secs_f64();
    let states = report.stats.states;
    let transitions = report.stats.transitions;
    let initial = cl.initial_states().len();
    let conv = |v: &checker::PropertyVerdict<S>, what: &str| -> Verdict<Witness> {
        match v {
            Verdict::Holds => Verdict::Holds,
            Verdict::Unknown(r) => Verdict::Unknown(r.clone()),
            Verdict::Violated(c) => Verdict::Violated(closed_loop_witness(
                cl,
                c,
                c.detail.clone().unwrap_or_else(|| what.to_string()),
            )),
        }
    };
    let note = format!(
        "refined closed loop G_k || K_Fk || {} || monitor from all {initial} initial tuples \
         that are not collisions",
        match design {
            Design::Paper => "K_C",
            Design::Corrected => "K_C'",
        }
    );
    let note = format!("{note}; {}", from_scenario_start(cx, f, cl)?);
    let missing = Verdict::Unknown("not requested".into());
    let rows: Vec<(Obligation, Verdict<Witness>)> = Obligation::CLOSED_LOOP
        .iter()
        .map(|&obligation| {
            let verdict = property(&report, obligation).unwrap_or(&missing);
            (obligation, conv(verdict, what_fails(obligation)))
        })
        .collect();
    for (obligation, verdict) in rows {
        if cx.wanted(obligation) {
            cx.push(
                obligation,
                design,
                Some(&f.name),
                verdict.clone(),
                states,
                transitions,
                secs,
                note.clone(),
            );
        }
        // The corrected design's obligations 2 and 4 are decided on the refined closed loop.
        if design == Design::Corrected {
            let alias = match obligation {
                Obligation::ClosedLoopControllable => Some(Obligation::KcControllable),
                Obligation::Nonblocking => Some(Obligation::Nonconflicting),
                _ => None,
            };
            if let Some(alias) = alias.filter(|&a| cx.wanted(a)) {
                cx.push(
                    alias,
                    design,
                    Some(&f.name),
                    verdict,
                    states,
                    transitions,
                    secs,
                    format!(
                        "decided on the refined closed loop (K_C' has no finite abstract form): {}",
                        if alias == Obligation::KcControllable {
                            "no supervisor disables an uncontrollable event the plants or the monitor offer"
                        } else {
                            "G_k || K_Fk || K_C' || monitor is nonblocking"
                        }
                    ),
                );
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use des::automaton::from_lists;
    use des::decompose::{Agents, Options as DcOptions, check};

    use super::*;

    fn report(transitions: &[(&str, &str, &str)]) -> des::decompose::Report {
        let a = from_lists("A_C12", transitions, &["q0"], &[], &[]);
        let agents = Agents::new(&a, &[vec!["a"], vec!["b"]]).unwrap();
        check(&a, &agents, &DcOptions::default()).unwrap()
    }

    #[test]
    fn each_condition_is_decided_on_its_own_with_its_witness() {
        // The choice counterexample: `a` and `b` enabled, neither order possible. DC1 fails
        // with the state's string; DC2 holds (no order is defined to differ).
        let choice = report(&[("q0", "a", "q1"), ("q0", "b", "q2")]);
        let diamond = report(&[
            ("q0", "a", "q1"),
            ("q1", "b", "q3"),
            ("q0", "b", "q2"),
            ("q2", "a", "q3"),
        ]);
        let c = Conditions::of_reports(&[((0, 1), diamond.clone()), ((0, 1), choice)]);
        let dc1 = c.dc1.witness().expect("DC1 is violated");
        assert!(dc1.summary.starts_with("A_C12: "), "{}", dc1.summary);
        assert!(dc1.steps.is_empty(), "reached by the empty string");
        assert!(c.dc2.holds());
        assert!(c.direct_observer.is_violated() && c.direct_quotient.is_violated());
        let names: Vec<&str> = c.named().iter().map(|(n, _, _)| *n).collect();
        assert_eq!(
            names,
            [
                "dc1",
                "dc2",
                "dc3",
                "dc4",
                "direct_observer",
                "direct_quotient"
            ]
        );
        // The full diamond alone satisfies everything.
        let c = Conditions::of_reports(&[((0, 1), diamond)]);
        assert!(c.named().iter().all(|(_, _, v)| v.holds()));
    }
}
