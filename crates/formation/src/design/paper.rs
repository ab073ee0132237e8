//! The paper's design (DESIGN.md section 4): the modules `K_Fk` and, for every pair, the
//! collision avoidance `K_C` (`A_C`) of [`crate::models`], with its own rows of DESIGN.md
//! section 5: obligation 2 against `L(A_k || A_l)`, and obligations 3, 4 and 5 on the abstract
//! plants (Lemma 5, Lemma 4, Theorem 1), obligation 5 also on the refined closed loops.
//!
//! A design from files ([`super::file::FileDesign`], issue 17) is a design of the same shape:
//! [`Paper::from_files`] runs every row above with its pair supervisor in place of `K_C` and,
//! when it has one, its follower module in place of `K_Fk`.

use std::sync::Arc;
use std::time::Instant;

use des::decompose::{Agents, Options as DcOptions, Projection, Report as DcReport};
use des::{Automaton, Verdict};

use super::file::FileDesign;
use super::{Design, Finding, Input, Local, pairs};
use crate::closedloop::{
    AnyClosedLoop, AnyDecentralized, ClosedLoop, FollowerModule, PairSupervisor, all_safe_tuples,
};
use crate::error::FormationError;
use crate::geometry::Geometry;
use crate::models::{Names, abstract_plant, paper_collision_avoidance, reach_keep, refined_plant};
use crate::obligation::Obligation;
use crate::partition::{Partition, Region};
use crate::with_width;
use crate::witness::{Conditions, Witness, controllability_witness};

/// The paper's design, or a design of its shape from files.
#[derive(Clone, Debug)]
pub struct Paper {
    /// The files' automata (`None`: the paper's own).
    files: Option<Arc<FileDesign>>,
}

/// The paper's design.
pub static PAPER: Paper = Paper { files: None };

impl Paper {
    /// The design from files `d`: the paper's rows with its automata.
    pub fn from_files(d: FileDesign) -> Self {
        Self {
            files: Some(Arc::new(d)),
        }
    }

    /// The design's files, when it is a design from files.
    pub fn files(&self) -> Option<&FileDesign> {
        self.files.as_deref()
    }

    /// The collision avoidance of the pair `k < l` of a team named by `names`: the paper's
    /// `K_C`, or the file's pair supervisor instantiated for the pair.
    pub fn kc(&self, names: &Names, k: usize, l: usize, p: &Partition) -> Automaton {
        match &self.files {
            None => paper_collision_avoidance(names, k, l, p),
            Some(f) => f.pair.pair(names, k, l, format!("K_C{}{}", k + 1, l + 1)),
        }
    }

    /// The module of follower `k`: the paper's `K_Fk`, or the file's.
    pub fn module(&self, names: &Names, k: usize, p: &Partition) -> FollowerModule {
        match self.files.as_ref().and_then(|f| f.module.as_ref()) {
            None => FollowerModule::paper(names, k, p),
            Some(t) => FollowerModule {
                automaton: t.module(names, k, format!("K_F{}", k + 1)),
                start: [t.start(false), t.start(true)],
            },
        }
    }

    /// The module of follower `k` started as for a follower in ring 1 or not.
    fn kf(&self, names: &Names, k: usize, p: &Partition, in_ring1: bool) -> Automaton {
        match self.files.as_ref().and_then(|f| f.module.as_ref()) {
            None => reach_keep(names, k, p, in_ring1),
            Some(_) => self.module(names, k, p).started(in_ring1),
        }
    }

    /// The design's supervisor of every pair on a geometry: `K_C` of every pair `k < l`, in
    /// lexicographic order.
    fn supervisors(&self, g: &Geometry) -> Vec<PairSupervisor> {
        let names = Names::new(g.followers());
        pairs(g.followers())
            .into_iter()
            .map(|(k, l)| PairSupervisor::Centralized(self.kc(&names, k, l, g.partition())))
            .collect()
    }
}

impl Design for Paper {
    fn name(&self) -> &str {
        self.files.as_ref().map_or("paper", |f| f.name.as_str())
    }

    fn own_module(&self) -> bool {
        self.files.as_ref().is_some_and(|f| f.module.is_some())
    }

    fn module(&self, names: &Names, k: usize, p: &Partition, in_ring1: bool) -> Automaton {
        self.kf(names, k, p, in_ring1)
    }

    fn supervisor(&self) -> &'static str {
        "K_C"
    }

    /// The closed loop flown with the observer projections `P_k(A_C)` of every pair's `A_C`
    /// (the local supervisors obligation 5 flies first, and the simulator flies), from the
    /// same initial tuples.
    fn decentralized(
        &self,
        central: &ClosedLoop,
    ) -> Option<Result<AnyDecentralized, FormationError>> {
        let g = central.geometry();
        let (p, names) = (g.partition(), Names::new(g.followers()));
        let flown = || -> Result<AnyDecentralized, FormationError> {
            let mut locals = Vec::new();
            for (k, l) in pairs(g.followers()) {
                let kc = self.kc(&names, k, l, p);
                let agents = pair_agents(&names, p, (k, l), &kc)?;
                let pair = des::decompose::local_automata(
                    &kc,
                    &agents,
                    Projection::Observer,
                    &DcOptions::default(),
                )?;
                if pair.iter().any(|a| !a.is_deterministic()) {
                    return Err(FormationError::Parameter(format!(
                        "the observer projections of K_C{}{} are nondeterministic",
                        k + 1,
                        l + 1
                    )));
                }
                locals.push(pair);
            }
            let inner = AnyClosedLoop::with_modules(
                g.clone(),
                self.follower_modules(&names, p),
                flown_supervisors(locals.iter()),
                &central.initial_tuples(),
            )?;
            Ok(AnyDecentralized::of_closed_loop(inner))
        };
        Some(flown())
    }

    fn pair_supervisors(&self, geometry: &Geometry) -> Option<Vec<PairSupervisor>> {
        Some(self.supervisors(geometry))
    }

    /// The direct test of every pair's `A_C` in both projection forms (the part of obligation
    /// 3 that is certified: not DC1-DC4).
    fn decomposable_certificate(
        &self,
        geometry: &Geometry,
        source: (&str, &[u8]),
        formation: &str,
        _config: &checker::Config,
    ) -> Option<Result<Vec<u8>, FormationError>> {
        let (p, names) = (geometry.partition(), Names::new(geometry.followers()));
        let pairs = || -> Result<Vec<(Automaton, Agents)>, FormationError> {
            pairs(geometry.followers())
                .into_iter()
                .map(|(k, l)| {
                    let kc = self.kc(&names, k, l, p);
                    let agents = pair_agents(&names, p, (k, l), &kc)?;
                    Ok((kc, agents))
                })
                .collect()
        };
        Some(pairs().and_then(|pairs| {
            crate::certificate::write_decomposable_automata(source, self.name(), formation, &pairs)
        }))
    }

    /// The file's module for every follower; `None` for the paper's `K_Fk`.
    fn follower_modules(&self, names: &Names, p: &Partition) -> Option<Vec<FollowerModule>> {
        self.files.as_ref()?.module.as_ref()?;
        Some(
            (0..names.followers())
                .map(|k| Paper::module(self, names, k, p))
                .collect(),
        )
    }

    fn own_rows(&self) -> &'static [Obligation] {
        &[
            Obligation::KcControllable,
            Obligation::Decomposable,
            Obligation::Nonconflicting,
            Obligation::Bisimilar,
        ]
    }

    fn rows(&self, input: &Input) -> Result<Vec<Finding>, FormationError> {
        let mut out = Vec::new();
        if input.wanted(Obligation::KcControllable) {
            out.push(kc_controllable(self, input)?);
        }
        if [
            Obligation::Decomposable,
            Obligation::Bisimilar,
            Obligation::Nonconflicting,
        ]
        .into_iter()
        .any(|o| input.wanted(o))
        {
            abstract_rows(self, input, &mut out)?;
        }
        Ok(out)
    }

    /// Follower `k` runs its refined plant `G_k`, its module `K_Fk` and its local collision
    /// supervisor `A_Ck = P_{E_k}(K_C)` (the observer projection, deterministic), on `E_k`.
    fn local_supervisors(
        &self,
        geometry: &Geometry,
        initial: &[Region],
    ) -> Result<Vec<Local>, FormationError> {
        let p = geometry.partition();
        let names = Names::new(2);
        let kc = self.kc(&names, 0, 1, p);
        let mut out = Vec::new();
        for (k, &start) in initial.iter().enumerate() {
            let keep: Vec<String> = names
                .local_events(k, p)
                .into_iter()
                .map(|e| e.name)
                .collect();
            let keep: Vec<&str> = keep.iter().map(String::as_str).collect();
            let local = des::project::project_observer(&kc, &keep)
                .map_err(|source| FormationError::LocalSupervisor {
                    follower: k + 1,
                    source,
                })?
                .with_name(format!("A_C{}", k + 1));
            out.push(Local {
                automata: vec![
                    refined_plant(&names, k, p, &[start]),
                    self.kf(&names, k, p, start.is_first_circle()),
                    local,
                ],
                rule: None,
            });
        }
        Ok(out)
    }
}

/// Obligation 2: `K_C` of every pair against `L(A_k || A_l)` and `E_uc`.
fn kc_controllable(design: &Paper, input: &Input) -> Result<Finding, FormationError> {
    let t = Instant::now();
    let n = input.names.followers();
    let mut states = 0u64;
    let mut transitions = 0u64;
    let mut verdict = Verdict::Holds;
    for (k, l) in pairs(n) {
        let plant = des::compose::sync(&[
            &abstract_plant(&input.names, k, &input.partition),
            &abstract_plant(&input.names, l, &input.partition),
        ]);
        let kc = design.kc(&input.names, k, l, &input.partition);
        states += (plant.num_states() * kc.num_states()) as u64;
        transitions += (plant.num_transitions() + kc.num_transitions()) as u64;
        if let Verdict::Violated(w) = des::control::is_controllable(&plant, &kc)? {
            let mut w = controllability_witness(&w);
            w.summary = format!("{}: {}", kc.name(), w.summary);
            verdict = Verdict::Violated(w);
            break;
        }
    }
    Ok(Finding::new(
        Obligation::KcControllable,
        None,
        verdict,
        (states, transitions),
        t.elapsed().as_secs_f64(),
        "K_C of every pair against L(A_k || A_l) and E_uc".into(),
    ))
}

/// The abstract models of obligations 3, 4 and 5: each follower's `A_k` and `K_Fk`, and
/// every pair's `K_C`.
struct Abstract {
    plants: Vec<Automaton>,
    modules: Vec<Automaton>,
    kcs: Vec<((usize, usize), Automaton)>,
}

impl Abstract {
    fn new(design: &Paper, input: &Input) -> Self {
        let n = input.names.followers();
        let p = input.partition;
        Self {
            plants: (0..n)
                .map(|k| abstract_plant(&input.names, k, &p))
                .collect(),
            modules: (0..n)
                .map(|k| design.kf(&input.names, k, &p, false))
                .collect(),
            kcs: pairs(n)
                .into_iter()
                .map(|(k, l)| ((k, l), design.kc(&input.names, k, l, &p)))
                .collect(),
        }
    }

    /// `A_1 || .. || A_N || A_F1 || .. || A_FN || A_C` (every pair's), as operands.
    fn operands(&self) -> Vec<&Automaton> {
        let mut ops: Vec<&Automaton> = self.plants.iter().collect();
        ops.extend(self.modules.iter());
        ops.extend(self.kcs.iter().map(|(_, a)| a));
        ops
    }
}

/// The decomposition reports of every pair's `A_C`, with what obligation 3 reads from them.
struct Decompositions {
    /// Per pair, its report.
    reports: Vec<((usize, usize), DcReport)>,
    /// Obligation 3's verdict: the first pair and projection form that fails decides.
    verdict: Verdict<Witness>,
    states: u64,
    transitions: u64,
    /// The local supervisors whose observer and quotient projections differ.
    differ: usize,
}

/// Obligations 3, 4 and 5 of the paper's design on the abstract plants.
fn abstract_rows(
    design: &Paper,
    input: &Input,
    out: &mut Vec<Finding>,
) -> Result<(), FormationError> {
    let models = Abstract::new(design, input);
    let t = Instant::now();
    let dc = decompositions(input, &models)?;
    if input.wanted(Obligation::Decomposable) {
        let mut row = Finding::new(
            Obligation::Decomposable,
            None,
            dc.verdict.clone(),
            (dc.states, dc.transitions),
            t.elapsed().as_secs_f64(),
            format!(
                "DC1-DC4 and the direct test for A_C of every pair, observer and quotient \
                 projections; the two forms differ for {} local supervisor(s)",
                dc.differ
            ),
        );
        row.conditions = Some(conditions_of(&dc.reports));
        out.push(row);
    }
    if input.wanted(Obligation::Nonconflicting) {
        out.push(nonconflicting(input, &models));
    }
    if input.wanted(Obligation::Bisimilar) {
        out.push(bisimilar(design, input, &models, &dc));
    }
    Ok(())
}

/// Obligation 3: DC1-DC4 and the direct test for `A_C` of every pair, both projection forms.
fn decompositions(input: &Input, models: &Abstract) -> Result<Decompositions, FormationError> {
    let mut dc = Decompositions {
        reports: Vec::new(),
        verdict: Verdict::Holds,
        states: 0,
        transitions: 0,
        differ: 0,
    };
    for ((k, l), kc) in &models.kcs {
        let agents = pair_agents(&input.names, &input.partition, (*k, *l), kc)?;
        let report = des::decompose::check(kc, &agents, &DcOptions::default())?;
        dc.states += kc.num_states() as u64;
        dc.transitions += kc.num_transitions() as u64;
        if dc.verdict.holds() {
            if let Some(v) = failed_form(kc, &report) {
                dc.verdict = v;
            }
        }
        dc.reports.push(((*k, *l), report));
    }
    dc.differ = dc
        .reports
        .iter()
        .flat_map(|(_, r)| r.differences.iter())
        .filter(|d| d.is_some())
        .count();
    Ok(dc)
}

/// The two followers of pair `(k, l)` as the agents of its `kc`: each observes its own events
/// that `kc` has (the paper's `E_k ∩ E_C`). Obligation 3's row and its certificate
/// (`certify`) read the observations from here.
pub fn pair_agents(
    names: &Names,
    p: &Partition,
    (k, l): (usize, usize),
    kc: &Automaton,
) -> Result<Agents, FormationError> {
    let sets: Vec<Vec<String>> = [k, l]
        .iter()
        .map(|&f| {
            names
                .local_events(f, p)
                .into_iter()
                .map(|e| e.name)
                .filter(|e| kc.alphabet().contains(e))
                .collect()
        })
        .collect();
    Ok(Agents::new(kc, &sets)?)
}

/// The pair supervisors of a closed loop flown with the local supervisors `locals` of every
/// pair (in pair order, two per pair) instead of `K_C`.
fn flown_supervisors<'a>(locals: impl Iterator<Item = &'a Vec<Automaton>>) -> Vec<PairSupervisor> {
    locals
        .map(|l| PairSupervisor::Decentralized(Box::new((l[0].clone(), l[1].clone()))))
        .collect()
}

/// The verdict of the first projection form (observer, then quotient) under which `kc`'s
/// report does not show it decomposable: violated when a condition or the direct test is
/// violated, unknown otherwise; `None` when both forms hold.
fn failed_form(kc: &Automaton, report: &DcReport) -> Option<Verdict<Witness>> {
    let form = [Projection::Observer, Projection::Quotient]
        .into_iter()
        .find(|&form| !(report.conditions_hold(form) && report.form(form).direct.holds()))?;
    let text = report.render(form);
    let violated = report.form(form).direct.is_violated()
        || !report.conditions_hold(form)
            && [
                report.dc1.is_violated(),
                report.dc2.is_violated(),
                report.form(form).dc3.is_violated(),
                report.form(form).dc4.is_violated(),
            ]
            .iter()
            .any(|&b| b);
    Some(if violated {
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
    })
}

/// The options of the explicit products of obligations 4 and 5 (anonymous states): the run's
/// state budget and its memory budget (`checker::memory::des_limit`), so that a product too
/// large for the budget ends its row with unknown and the reason.
fn explicit(input: &Input) -> des::compose::ComposeOptions {
    des::compose::ComposeOptions {
        name_states: false,
        max_states: input
            .max_states
            .map(|m| usize::try_from(m).unwrap_or(usize::MAX)),
        limit: checker::memory::des_limit(checker::memory::budget(), "product states"),
    }
}

/// Obligation 4: the abstract closed loop of every module and supervisor is nonblocking
/// (Lemma 4).
fn nonconflicting(input: &Input, models: &Abstract) -> Finding {
    let t = Instant::now();
    let ops = models.operands();
    let (verdict, counts) = des::nonblocking::nonconflicting_counted(&ops, &explicit(input));
    let counts = counts.map_or((0, 0), |(s, t)| (s as u64, t as u64));
    let verdict = verdict
        .map(|w| Witness::of_string(format!("blocking state {}", w.blocking_state()), &w.events));
    Finding::new(
        Obligation::Nonconflicting,
        None,
        verdict,
        counts,
        t.elapsed().as_secs_f64(),
        "A_1 || .. || A_N || A_F1 || .. || A_FN || A_C nonblocking (A_k marks R_k)".into(),
    )
}

/// Obligation 5: the abstract decentralized closed loop bisimilar to the centralized one
/// (both projection forms), then, as further evidence, the refined closed loops in lockstep.
fn bisimilar(design: &Paper, input: &Input, models: &Abstract, dc: &Decompositions) -> Finding {
    let t = Instant::now();
    let (mut verdict, mut states, transitions) =
        abstract_bisimilar(models, &dc.reports, &explicit(input));
    let mut refined = Vec::new();
    if verdict.holds() {
        for (name, g) in &input.formations {
            for form in [Projection::Observer, Projection::Quotient] {
                let (line, pairs, violated) = refined_lockstep(design, input, name, g, form, dc);
                states += pairs;
                refined.push(line);
                if let Some(w) = violated {
                    verdict = Verdict::Violated(w);
                }
            }
        }
    }
    Finding::new(
        Obligation::Bisimilar,
        None,
        verdict,
        (states, transitions),
        t.elapsed().as_secs_f64(),
        format!(
            "||_k (A_k || A_Fk || P_k(A_C)) bisimilar to A_1 || .. || A_Fk .. || A_C, both \
             projection forms; refined closed loops with the local supervisors against K_C \
             from every initial pair: {}",
            refined.join(", ")
        ),
    )
}

/// `||_k (A_k || A_Fk || P_k(A_C))` against `A_1 || .. || A_Fk .. || A_C`, observer then
/// quotient projections: the verdict and the states and transitions of the closed loops built
/// (each under `options`, and so is the bisimulation's search over pairs of their states: a
/// closed loop or a search beyond its budget or limit makes the verdict unknown).
fn abstract_bisimilar(
    models: &Abstract,
    reports: &[((usize, usize), DcReport)],
    options: &des::compose::ComposeOptions,
) -> (Verdict<Witness>, u64, u64) {
    let not_built =
        |what: &str, e: des::DesError| Verdict::Unknown(format!("the {what} was not built: {e}"));
    let central = match des::compose::sync_with(&models.operands(), options) {
        Ok(c) => c,
        Err(e) => return (not_built("centralized closed loop", e), 0, 0),
    };
    let mut states = central.num_states() as u64;
    let mut transitions = central.num_transitions() as u64;
    for form in [Projection::Observer, Projection::Quotient] {
        let decentral = match decentralized(models, reports, form, options) {
            Ok(d) => d,
            Err(e) => {
                let what = format!("decentralized closed loop ({} projections)", form.word());
                return (not_built(&what, e), states, transitions);
            }
        };
        states += decentral.num_states() as u64;
        transitions += decentral.num_transitions() as u64;
        if reports.iter().any(|(_, r)| r.form(form).locals.is_empty()) {
            let v = Verdict::Unknown(format!("the {} projections were not built", form.word()));
            return (v, states, transitions);
        }
        let budget = des::lockstep::Budget {
            max_states: options.max_states,
            limit: options.limit.clone(),
        };
        let strong = des::bisim::BisimOptions::default();
        match des::bisim::bisimilar_within(&central, &decentral, &strong, &budget) {
            Verdict::Holds => {}
            Verdict::Unknown(why) => {
                let what = format!("decentralized ({} projections)", form.word());
                let v = Verdict::Unknown(format!("centralized against {what}: {why}"));
                return (v, states, transitions);
            }
            Verdict::Violated(w) => {
                let v = Verdict::Violated(Witness::of_string(
                    format!(
                        "centralized and decentralized ({} projections) closed loops differ: {:?}",
                        form.word(),
                        w.ending
                    ),
                    &w.trace().iter().map(|s| s.to_string()).collect::<Vec<_>>(),
                ));
                return (v, states, transitions);
            }
        }
    }
    (Verdict::Holds, states, transitions)
}

/// `||_k (A_k || A_Fk || P_k(A_C))` with the `form` projections: follower `f`'s local
/// supervisors are its projections of every pair's `A_C`; every product under `options`.
fn decentralized(
    models: &Abstract,
    reports: &[((usize, usize), DcReport)],
    form: Projection,
    options: &des::compose::ComposeOptions,
) -> Result<Automaton, des::DesError> {
    let team: Vec<Automaton> = (0..models.plants.len())
        .map(|f| {
            let mut local: Vec<&Automaton> = vec![&models.plants[f], &models.modules[f]];
            for ((k, l), r) in reports {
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
            des::compose::sync_with(&local, options)
        })
        .collect::<Result<_, _>>()?;
    let refs: Vec<&Automaton> = team.iter().collect();
    des::compose::sync_with(&refs, options)
}

/// The refined closed loop of formation `name` flown with the `form` local supervisors in
/// lockstep with the one under `K_C`, from every initial pair: the note's phrase, the state
/// pairs explored, and the witness when they differ. The refined comparison is evidence
/// beyond the paper's (abstract) claim: when it cannot be built, the phrase says so and the
/// abstract verdict stands.
fn refined_lockstep(
    design: &Paper,
    input: &Input,
    name: &str,
    g: &Geometry,
    form: Projection,
    dc: &Decompositions,
) -> (String, u64, Option<Witness>) {
    // Quotient locals bisimilar to the observer ones fly the same closed loop.
    if form == Projection::Quotient && dc.differ == 0 {
        let line = format!("{name}: quotient = observer (the local supervisors are bisimilar)");
        return (line, 0, None);
    }
    let locals: Vec<_> = dc
        .reports
        .iter()
        .map(|(_, r)| &r.form(form).locals)
        .collect();
    if locals
        .iter()
        .any(|l| l.iter().any(|a| !a.is_deterministic()))
    {
        let line = format!(
            "{name}: {} projections nondeterministic, not flown",
            form.word()
        );
        return (line, 0, None);
    }
    let initial = all_safe_tuples(g);
    let not_flown =
        |e: FormationError| (format!("{name}: {} not flown ({e})", form.word()), 0, None);
    let central = match design.closed_loop(g.clone(), &initial) {
        Ok(c) => c,
        Err(e) => return not_flown(e),
    };
    let sups = flown_supervisors(locals.iter().copied());
    let modules = design.follower_modules(&Names::new(g.followers()), g.partition());
    let decentral = match AnyClosedLoop::with_modules(g.clone(), modules, sups, &initial) {
        Ok(d) => d,
        Err(e) => return not_flown(e),
    };
    let max = input.max_states;
    let (v, pairs) = with_width!(&central, a => {
        with_width!(&decentral, b => crate::closedloop::lockstep(a, b, max))
    });
    let line = match &v {
        Verdict::Unknown(r) => format!("{name}: {} unknown ({r})", form.word()),
        _ => format!("{name}: {} {}", form.word(), v.word()),
    };
    let violated = match v {
        // Budget hit or nondeterminism: evidence missing, noted in the line.
        Verdict::Holds | Verdict::Unknown(_) => None,
        Verdict::Violated(d) => Some(Witness::of_string(
            format!(
                "refined closed loops of {name} with K_C and with the {} local supervisors differ: {}",
                form.word(),
                d.detail
            ),
            &d.events,
        )),
    };
    (line, pairs, violated)
}

/// The conditions of the pairs' decomposition reports (pair, report): for each, the first pair
/// (and projection form) that violates it decides, else the first that leaves it unknown.
fn conditions_of(reports: &[((usize, usize), DcReport)]) -> Conditions {
    use des::decompose::Projection::{Observer, Quotient};
    fn first<'r, W: std::fmt::Display + 'r>(
        verdicts: impl Iterator<Item = (String, &'r Verdict<W>, Vec<String>)>,
    ) -> Verdict<Witness> {
        let mut unknown = None;
        for (label, v, events) in verdicts {
            match v {
                Verdict::Violated(w) => {
                    return Verdict::Violated(Witness::of_string(format!("{label}: {w}"), &events));
                }
                Verdict::Unknown(r) => {
                    unknown.get_or_insert_with(|| format!("{label}: {r}"));
                }
                Verdict::Holds => {}
            }
        }
        unknown.map_or(Verdict::Holds, Verdict::Unknown)
    }
    let label = |r: &DcReport, form: Option<Projection>| match form {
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

#[cfg(test)]
mod tests {
    use des::automaton::from_lists;
    use des::decompose::{Agents, Options as DcOptions, check};

    use super::*;

    fn report(transitions: &[(&str, &str, &str)]) -> DcReport {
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
        let c = conditions_of(&[((0, 1), diamond.clone()), ((0, 1), choice)]);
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
        let c = conditions_of(&[((0, 1), diamond)]);
        assert!(c.named().iter().all(|(_, _, v)| v.holds()));
    }
}
