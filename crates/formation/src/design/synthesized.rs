//! The synthesized design (issue 11): the team supervisor of [`crate::synthesis`], computed by
//! the engine for each formation on the plant `G_1 || .. || G_N || monitors`. It decides its
//! own rows:
//! - `synthesis`: the fixpoints' figures, the initial tuples it excludes, and the containment of
//!   the corrected design. Every state the corrected closed loop reaches from a tuple that is
//!   not excluded must lie in the synthesized domain: that domain is the winning region, so a
//!   state outside it means one of the two designs is wrong, or the corrected one fails
//!   obligation 6 there. The two designs' permissiveness is printed side by side;
//! - the closed-loop rows of obligation 6 on the supervised plant, from the tuples it does not
//!   exclude, decided by the engine like any other design's. `closed-loop-controllable` checks
//!   that the supervisor disables no uncontrollable event, detections preempted by an enabled
//!   stop aside.
//!
//! - obligations 3 and 5 on its decentralization ([`crate::decentralize`]): the observations
//!   each follower's local supervisor `P_k(K)` needs, found by dropping broadcast ones while
//!   `K ≅ P_1(K) || .. || P_N(K)` holds, and the plant flown with those local supervisors in
//!   lockstep with the plant under the team supervisor.
//!
//! It has no modules `K_Fk`, so obligation 1 does not apply. The simulator flies its local
//! supervisors (each follower's `G_k` and `P_k(K)`) and replays the trace on the plant under
//! the team supervisor ([`Design::replay`]).

use std::time::Instant;

use checker::synthesis::Supervisor;
use checker::{Checker, Config, Invariant, Model, Packed};
use des::Verdict;

use super::{Design, Finding, Input, Local, ModelReplay, Replayed};
use crate::closedloop::Tuples;
use crate::closedloop::{AnyClosedLoop, ClosedLoop, all_safe_tuples};
use crate::decentralize::locals::ProjectionRule;
use crate::decentralize::{Decentralized, Events, decentralize};
use crate::error::FormationError;
use crate::geometry::Geometry;
use crate::models::refined_plant;
use crate::obligation::Obligation;
use crate::obligations::{check_model, closed_loop_witness, property, witnessed};
use crate::partition::Region;
use crate::synthesis::{
    Permissiveness, Synthesized as Team, dropped_uncontrollable, permissiveness, synthesize_on,
};
use crate::with_width;
use crate::witness::{Witness, regions_text};

/// The synthesized design.
#[derive(Clone, Copy, Debug)]
pub struct Synthesized;

/// Why the synthesized design has no [`ClosedLoop`] of its own.
fn no_closed_loop() -> FormationError {
    FormationError::Parameter(
        "the synthesized design's closed loop is its plant under a table supervisor over the \
         whole team's state (formation::synthesis), not a composition of automata: verify \
         checks it, and the simulator replays it through Design::replay"
            .into(),
    )
}

impl Design for Synthesized {
    fn name(&self) -> &'static str {
        "synthesized"
    }

    fn supervisor(&self) -> &'static str {
        "the synthesized team supervisor"
    }

    fn closed_loop(
        &self,
        _geometry: Geometry,
        _initial: &Tuples,
    ) -> Result<AnyClosedLoop, FormationError> {
        Err(no_closed_loop())
    }

    fn narrow_closed_loop(
        &self,
        _geometry: Geometry,
        _initial: &Tuples,
    ) -> Result<ClosedLoop, FormationError> {
        Err(no_closed_loop())
    }

    fn own_rows(&self) -> &'static [Obligation] {
        &[
            Obligation::Decomposable,
            Obligation::Bisimilar,
            Obligation::Synthesis,
            Obligation::CollisionFree,
            Obligation::DeadlockFree,
            Obligation::Nonblocking,
            Obligation::Convergence,
            Obligation::ClosedLoopControllable,
        ]
    }

    fn shared_rows(&self) -> &'static [Obligation] {
        &[Obligation::VertexConditions]
    }

    /// For every formation: synthesis, the containment of the corrected design, and the
    /// closed-loop rows of the supervised plant.
    fn rows(&self, input: &Input) -> Result<Vec<Finding>, FormationError> {
        let mut out = Vec::new();
        for (name, g) in &input.formations {
            let t = Instant::now();
            let initial = all_safe_tuples(g);
            let config = Config {
                threads: input.threads,
                max_states: input.max_states,
                ..Config::default()
            };
            let team = synthesize_on(g.clone(), &initial, &config)?;
            with_width!(&team, s => formation_rows(input, name, g, s, &config, t, &mut out))?;
        }
        Ok(out)
    }

    /// Follower `k` runs its plant `G_k` and its local supervisor `P_k(K)`
    /// ([`crate::decentralize::locals::ProjectionRule`]) with the observations that obligation 3
    /// found, from every initial tuple that is not a collision (what `verify` decided), started
    /// at the root of `initial`.
    fn local_supervisors(
        &self,
        geometry: &Geometry,
        initial: &[Region],
    ) -> Result<Vec<Local>, FormationError> {
        let team = synthesize_on(
            geometry.clone(),
            &all_safe_tuples(geometry),
            &Config::default(),
        )?;
        with_width!(&team, s => flown_locals(s, initial))
    }

    /// The plant under the team supervisor, synthesized from `initial` alone: the ranks of a
    /// state depend only on the states it reaches, so this is the closed loop `verify`
    /// checked, from that tuple.
    fn replay(
        &self,
        geometry: Geometry,
        initial: &[Region],
    ) -> Result<Box<dyn Replayed>, FormationError> {
        let tuples = Tuples::from(vec![initial.to_vec()]);
        let team = synthesize_on(geometry, &tuples, &Config::default())?;
        match team {
            crate::closedloop::ByWidth::Narrow(s) => {
                let state = *s.plant().initial_states().first().ok_or_else(|| {
                    FormationError::Parameter("the plant has no initial state".into())
                })?;
                if s.synthesis().rank(state) == checker::synthesis::NO_RANK {
                    return Err(FormationError::Parameter(format!(
                        "the synthesized supervisor excludes the initial regions {}",
                        tuple_text(initial)
                    )));
                }
                Ok(Box::new(TeamReplay { team: s, state }))
            }
            _ => Err(FormationError::Parameter(
                "the plant of synthesis needs more than 64 bits: not replayed".into(),
            )),
        }
    }
}

/// The initial regions `(i,j) / (i,j)`.
fn tuple_text(t: &[Region]) -> String {
    regions_text(t.iter().copied())
}

/// The local supervisors of `s` started at the root of `initial`.
fn flown_locals<S: Packed>(s: &Team<S>, initial: &[Region]) -> Result<Vec<Local>, FormationError> {
    let plant = s.plant();
    let (d, k) = decentralize(s, &Config::default())?.map_err(FormationError::Parameter)?;
    let k = std::sync::Arc::new(k);
    let start = plant.initial_state_of(initial)?;
    let root = *k
        .roots()
        .iter()
        .find(|&&q| k.state(q) == start)
        .ok_or_else(|| {
            FormationError::Parameter(format!(
                "the synthesized supervisor excludes the initial regions {}",
                tuple_text(initial)
            ))
        })?;
    let p = plant.geometry().partition();
    let events = Events::new(plant.alphabet(), plant.names(), p)?;
    let ids: std::sync::Arc<rustc_hash::FxHashMap<String, u32>> = std::sync::Arc::new(
        plant
            .alphabet()
            .ids()
            .map(|e| (plant.alphabet().name(e).to_string(), e.as_u32()))
            .collect(),
    );
    Ok(d.observations
        .mask(&events)
        .into_iter()
        .enumerate()
        .map(|(f, mask)| Local {
            automata: vec![refined_plant(plant.names(), f, p, &[initial[f]])],
            rule: Some(Box::new(ProjectionRule::new(
                k.clone(),
                ids.clone(),
                mask,
                f,
                root,
            ))),
        })
        .collect())
}

/// The plant under the team supervisor, replayed.
struct TeamReplay {
    team: Team<u64>,
    state: u64,
}

impl Replayed for TeamReplay {
    fn step(&mut self, event: &str) -> bool {
        let mut r = ModelReplay {
            model: self.team.closed_loop(),
            state: self.state,
        };
        let done = r.step(event);
        self.state = r.state;
        done
    }

    fn enabled(&self) -> Vec<String> {
        ModelReplay {
            model: self.team.closed_loop(),
            state: self.state,
        }
        .enabled()
    }
}

/// The rows of one formation, synthesized since `t`.
fn formation_rows<S: Packed>(
    input: &Input,
    formation: &str,
    g: &Geometry,
    s: &Team<S>,
    config: &Config,
    t: Instant,
    out: &mut Vec<Finding>,
) -> Result<(), FormationError> {
    let syn = s.synthesis();
    let st = &syn.stats;
    if let Some(reason) = &syn.incomplete {
        let why = format!("synthesis did not finish: {reason}");
        for &o in Synthesized.own_rows() {
            if input.wanted(o) {
                out.push(Finding::new(
                    o,
                    Some(formation),
                    Verdict::Unknown(why.clone()),
                    (st.plant_states, st.plant_transitions),
                    t.elapsed().as_secs_f64(),
                    "the plant G_k || monitor was not explored in full".into(),
                ));
            }
        }
        return Ok(());
    }
    let excluded = s.excluded(Supervisor::Convergent);
    let all = syn.initial().len();
    let kept_note = format!(
        "the plant G_k || monitor under the synthesized team supervisor (crate::synthesis: the \
         ranks of the formation's attractor) from the {} initial tuples it does not exclude \
         ({} excluded of {all} that are not collisions)",
        all - excluded.len(),
        excluded.len()
    );
    let synthesis_time = t.elapsed().as_secs_f64();
    let wanted_closed = Obligation::CLOSED_LOOP.iter().any(|&o| input.wanted(o));
    if wanted_closed {
        let t1 = Instant::now();
        let cl = s.closed_loop();
        let control = controllability(s);
        let report = check_model(
            &cl,
            s.plant(),
            Some(control),
            input.threads,
            input.max_states,
            None,
        )?;
        let secs = synthesis_time + t1.elapsed().as_secs_f64();
        for obligation in Obligation::CLOSED_LOOP {
            if !input.wanted(obligation) {
                continue;
            }
            let verdict = match property(&report, obligation) {
                None => Verdict::Unknown("not requested".into()),
                Some(v) => witnessed(s.plant(), v, obligation),
            };
            out.push(Finding::new(
                obligation,
                Some(formation),
                verdict,
                (report.stats.states, report.stats.transitions),
                secs,
                kept_note.clone(),
            ));
        }
    }
    if input.wanted(Obligation::Decomposable) || input.wanted(Obligation::Bisimilar) {
        let t3 = Instant::now();
        let d = decentralize(s, config)?.map(|(d, _)| d);
        let secs = synthesis_time + t3.elapsed().as_secs_f64();
        for finding in decentral_rows(formation, d, secs) {
            if input.wanted(finding.obligation) {
                out.push(finding);
            }
        }
    }
    if input.wanted(Obligation::Synthesis) {
        let t2 = Instant::now();
        let mut finding = synthesis_row(formation, g, s, &excluded, config)?;
        finding.seconds = synthesis_time + t2.elapsed().as_secs_f64();
        out.push(finding);
    }
    Ok(())
}

/// The invariant "the synthesized supervisor disables an uncontrollable event the plant offers
/// here" (a detection preempted by an enabled stop is not disabled: the priority rule).
fn controllability<S: Packed>(s: &Team<S>) -> Invariant<'_, S> {
    let plant = s.plant();
    let controls = s.synthesis().controls();
    let disabled = move |x: S| -> Option<String> {
        let (mut offered, mut kept) = (Vec::new(), Vec::new());
        plant.successors(x, &mut offered);
        s.closed_loop().successors(x, &mut kept);
        dropped_uncontrollable(controls, &offered, &kept).map(|l| plant.label_name(l))
    };
    let explain = disabled;
    Invariant::explained(
        Obligation::ClosedLoopControllable.name(),
        move |x| disabled(x).is_some(),
        move |x| {
            format!(
                "the synthesized supervisor disables the uncontrollable {}, which the plant \
                 offers",
                explain(x).expect("bad state")
            )
        },
    )
}

/// The `synthesis` row of one formation: the supervisor exists for some initial tuple, and the
/// corrected design's closed loop from the tuples it does not exclude stays in its domain.
fn synthesis_row<S: Packed>(
    formation: &str,
    g: &Geometry,
    s: &Team<S>,
    excluded: &[Vec<Region>],
    config: &Config,
) -> Result<Finding, FormationError> {
    let syn = s.synthesis();
    let st = &syn.stats;
    let all = syn.initial().len();
    let tuple = tuple_text;
    let mut note = format!(
        "team supervisor synthesized on the plant G_k || monitor ({} states, {} transitions, {} \
         of them collisions): supremal controllable nonblocking {} states (fixpoint rounds: {}), \
         convergent (ranks) {} states (levels: {}); {} of {all} initial tuples excluded",
        st.plant_states,
        st.plant_transitions,
        st.bad_states,
        st.supremal_states,
        st.supremal_rounds,
        st.ranked_states,
        st.levels,
        excluded.len()
    );
    if let Some(e) = excluded.first() {
        note.push_str(&format!(" (the first: {})", tuple(e)));
    }
    let names = *s.plant().names();
    let ours = permissiveness(&s.closed_loop(), s.plant().alphabet(), &names, config)?;
    // The corrected design from the tuples the synthesized one keeps.
    let excluded_set: std::collections::HashSet<&[Region]> =
        excluded.iter().map(Vec::as_slice).collect();
    let kept = all_safe_tuples(g).filter(|t| !excluded_set.contains(t));
    let verdict = if all == excluded.len() {
        Verdict::Violated(Witness {
            summary: "no initial tuple admits a collision-free supervisor that forces the \
                      formation"
                .into(),
            initial: excluded.first().map(|t| tuple(t)),
            steps: Vec::new(),
            loop_start: None,
            last_state: None,
            path: Vec::new(),
        })
    } else {
        let corrected = super::corrected::Corrected.closed_loop(g.clone(), &kept)?;
        with_width!(&corrected, c => containment(s, c, ours, &names, config, &mut note))?
    };
    Ok(Finding::new(
        Obligation::Synthesis,
        Some(formation),
        verdict,
        (st.plant_states, st.plant_transitions),
        0.0,
        note,
    ))
}

/// Explores the corrected closed loop `c` for a state outside the synthesized domain, and adds
/// both designs' permissiveness to `note`.
fn containment<S: Packed, T: Packed>(
    s: &Team<S>,
    c: &ClosedLoop<T>,
    ours: Option<Permissiveness>,
    names: &crate::models::Names,
    config: &Config,
    note: &mut String,
) -> Result<Verdict<Witness>, FormationError> {
    let r = Checker::new(c)
        .config(config.clone())
        .invariant(s.outside(c))
        .run()?;
    let theirs = permissiveness(c, c.alphabet(), names, config)?;
    let show = |p: Option<Permissiveness>| {
        p.map_or("not explored in full".to_string(), |p| {
            format!(
                "{} states, {} transitions, {:.2} commands per state",
                p.states, p.transitions, p.commands_per_state
            )
        })
    };
    note.push_str(&format!(
        "; permissiveness: synthesized {}, corrected {}",
        show(ours),
        show(theirs)
    ));
    Ok(match &r.invariants[0].1 {
        Verdict::Holds => {
            note.push_str(&format!(
                "; every state the corrected design reaches ({}) lies in the synthesized domain",
                r.stats.states
            ));
            Verdict::Holds
        }
        Verdict::Unknown(why) => {
            Verdict::Unknown(format!("containment of the corrected design: {why}"))
        }
        Verdict::Violated(x) => Verdict::Violated(closed_loop_witness(
            c,
            x,
            "the corrected design reaches a state outside the synthesized domain: one of the \
             two is wrong, or the corrected design fails obligation 6 from here"
                .into(),
        )),
    })
}

/// The rows of obligations 3 and 5 of one formation from its decentralization `d` (or the
/// reason it did not run), `secs` since synthesis began.
fn decentral_rows(formation: &str, d: Result<Decentralized, String>, secs: f64) -> Vec<Finding> {
    let d = match d {
        Ok(d) => d,
        Err(why) => {
            return [Obligation::Decomposable, Obligation::Bisimilar]
                .into_iter()
                .map(|o| {
                    Finding::new(
                        o,
                        Some(formation),
                        Verdict::Unknown(why.clone()),
                        (0, 0),
                        secs,
                        "the supervised closed loop was not built".into(),
                    )
                })
                .collect();
        }
    };
    let (states, transitions, roots) = d.k;
    let locals: Vec<String> = d
        .locals
        .iter()
        .enumerate()
        .map(|(f, l)| {
            format!(
                "P_{}(K) {} states, {} transitions",
                f + 1,
                l.states,
                l.transitions
            )
        })
        .collect();
    let kept: Vec<String> = d
        .needed
        .iter()
        .map(|x| {
            let why = match &x.without {
                Verdict::Violated(w) => format!(
                    "without it, after [{}]: {}",
                    w.steps
                        .iter()
                        .map(|s| s.event.as_str())
                        .collect::<Vec<_>>()
                        .join(" "),
                    w.summary
                ),
                Verdict::Unknown(r) => format!("undecided without it ({r})"),
                Verdict::Holds => "kept".into(),
            };
            format!("UAV{} needs {} ({why})", x.follower + 1, x.observed)
        })
        .collect();
    let (direct, dn, de) = d.direct;
    let decomposable = Finding::new(
        Obligation::Decomposable,
        Some(formation),
        direct.clone(),
        (dn, de),
        secs,
        format!(
            "K, the plant under the synthesized team supervisor ({states} states, {transitions} \
             transitions, {roots} roots: the initial tuples kept), = P_1(K) || .. || P_N(K) from \
             every root, by lockstep subset construction (crate::decentralize; observing an \
             event is taking part in it); observations: {}; {} of the {} broadcast \
             observations dropped, {} kept: {}; local supervisors: {}",
            d.observations.summary(),
            d.dropped.len(),
            d.dropped.len() + d.needed.len(),
            d.needed.len(),
            if kept.is_empty() {
                "none".to_string()
            } else {
                kept.join("; ")
            },
            locals.join(", ")
        ),
    );
    let (flown, bn, be) = d.bisimilar;
    let flown = if !direct.holds() && flown.holds() {
        Verdict::Unknown("obligation 3 fails: the local supervisors are not the projections".into())
    } else {
        flown
    };
    let bisimilar = Finding::new(
        Obligation::Bisimilar,
        Some(formation),
        flown,
        (bn, be),
        secs,
        format!(
            "the plant G_k || monitor with the local supervisors P_k(K) of obligation 3 and the \
             priority rule, in lockstep with the plant under the team supervisor, from all \
             {roots} initial tuples kept; both deterministic with the plant's marking, so equal \
             behaviour is bisimulation"
        ),
    );
    vec![decomposable, bisimilar]
}
