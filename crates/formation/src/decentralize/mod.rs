//! The synthesized design split into one local supervisor per follower (issue 11,
//! "Decentralization"; the paper's Theorem 1 and obligations 3 and 5 of DESIGN.md section 5).
//!
//! `K` is the plant under the synthesized team supervisor, explicit ([`explicit`]). Follower
//! `k`'s local supervisor is the projection `P_k(K)` on what it observes ([`observe`]): its own
//! events and its pairs' events, plus the observations it is given. Which observations it
//! needs is a result ([`decentralize`]): starting from a broadcast of everything, each
//! observation is dropped in turn, for good when the direct test `K ≅ P_1(K) || ... || P_N(K)`
//! ([`direct`]) still holds without it, and kept, with the string that tells why, when it does
//! not. What remains is minimal: no single observation of it can be dropped (not necessarily
//! the fewest: the drops are tried round robin over the followers, each follower's in the order
//! of [`Observed`]).
//!
//! Observing an event means taking part in it, as in the paper's parallel composition
//! (Definition 2) and the corrected design's local supervisors: the team enables an event when
//! every follower that observes it enables it, so a follower that observes another's command
//! may refuse it.
//!
//! Obligation 3 is the direct test with those observations; obligation 5 flies the
//! decentralized closed loop (the plant with the local supervisors and the priority rule) in
//! lockstep with `K` ([`direct::Team::flown`]). The local supervisors are explored in full for
//! their size and their `.gen` files ([`locals`]), and the simulator flies them
//! ([`locals::ProjectionRule`]).

pub mod direct;
pub mod explicit;
pub mod locals;
pub mod observe;
pub mod projection;

use checker::Packed;
use des::Verdict;
use des::lockstep::{End, Search};

use crate::error::FormationError;
use crate::synthesis::{Synthesized, controls};
use crate::witness::{Witness, WitnessStep, regions_text};
use direct::{MAX_FOLLOWERS, Node, Part, Team};
use explicit::Explicit;
use locals::{LocalSize, materialize};
pub use observe::{Events, Observations, Observed};

/// One observation the drops kept: who needs it, and the string that fails without it.
#[derive(Clone, Debug)]
pub struct Needed {
    /// The observer (0-based).
    pub follower: usize,
    /// The observation.
    pub observed: Observed,
    /// Without it: the verdict of the direct test (violated with the string; unknown when the
    /// budget ran out, and the observation is kept).
    pub without: Verdict<Witness>,
}

/// What [`decentralize`] found for one formation.
#[derive(Clone, Debug)]
pub struct Decentralized {
    /// States and transitions of `K`, and its roots (the initial tuples kept).
    pub k: (u64, u64, usize),
    /// The observations each follower needs.
    pub observations: Observations,
    /// The direct test with them (obligation 3), and the nodes and edges it explored.
    pub direct: (Verdict<Witness>, u64, u64),
    /// The observations kept, each with its reason.
    pub needed: Vec<Needed>,
    /// The observations dropped, in the order they were.
    pub dropped: Vec<(usize, Observed)>,
    /// Each follower's local supervisor `P_k(K)`, explored from every root.
    pub locals: Vec<LocalSize>,
    /// The decentralized closed loop against `K` (obligation 5), with its nodes and edges.
    pub bisimilar: (Verdict<Witness>, u64, u64),
}

/// The outcome of one search of a [`Team`].
type Run = des::lockstep::Outcome<Node, u32, Part>;

/// Decentralizes the synthesized supervisor of `team`: `K` explored, the observations found,
/// obligations 3 and 5 decided, the local supervisors explored. `config.max_states` bounds `K`
/// and every search, in nodes, and `config.memory_budget` every search's resident memory
/// (unknown beyond); past `K`'s bound, the reason. `K` is returned beside the findings, for
/// [`local_automata`] and the simulator's [`locals::ProjectionRule`]. Unless `config.threads`
/// is 1, each trial runs beside the next one as it will be if this one's drop holds (the
/// observations found, witnesses and counts are those of the trials one after the other).
/// Errors: more followers than a node holds.
pub fn decentralize<S: Packed>(
    team: &Synthesized<S>,
    config: &checker::Config,
) -> Result<Result<(Decentralized, Explicit<S>), String>, FormationError> {
    let max_states = config.max_states;
    let plant = team.plant();
    let n = plant.geometry().followers();
    if n > MAX_FOLLOWERS {
        return Err(FormationError::Parameter(format!(
            "the synthesized design is decentralized for at most {MAX_FOLLOWERS} followers, not {n}"
        )));
    }
    let limit = checker::memory::des_limit(config.memory_budget, "nodes");
    let k = match Explicit::explore(&team.closed_loop(), max_states, limit) {
        Ok(k) => k,
        Err(explicit::TooLarge::States(m)) => {
            return Ok(Err(format!(
                "the supervised closed loop has more than {m} states (--max-states)"
            )));
        }
        Err(explicit::TooLarge::Limit(why)) => {
            return Ok(Err(format!(
                "the supervised closed loop was not built: {why}"
            )));
        }
    };
    let events = Events::new(
        plant.alphabet(),
        plant.names(),
        plant.geometry().partition(),
    )?;
    let show = Show { team, k: &k };
    let controls = controls(plant);
    let run = |obs: &Observations, flown: bool| -> Run {
        let mut t = Team::new(&k, obs.mask(&events));
        if flown {
            t = t.flown(plant, &controls);
        }
        let roots: Vec<Node> = k.roots().iter().map(|&q| t.root(q)).collect();
        Search::default()
            .max_nodes(max_states)
            .limit(checker::memory::des_limit(config.memory_budget, "nodes"))
            .run(&mut t, roots)
    };
    let agrees = |r: &Run| matches!(r.end, End::Agrees);
    let parallel = config.threads != 1 && rayon::current_num_threads() > 1;
    let mut obs = Observations::broadcast(n);
    let mut last: Option<Run> = None;
    let (mut needed, mut dropped) = (Vec::new(), Vec::new());
    // Round robin over the followers (each one's first observation, then each one's second...),
    // so that no follower is stripped of everything before the others are tried.
    let lists: Vec<Vec<Observed>> = (0..n).map(|f| obs.given(f).collect()).collect();
    let longest = lists.iter().map(Vec::len).max().unwrap_or(0);
    let lists = &lists;
    let candidates: Vec<(usize, Observed)> = (0..longest)
        .flat_map(|i| (0..n).filter_map(move |f| Some(f).zip(lists[f].get(i).copied())))
        .collect();
    let mut i = 0;
    while i < candidates.len() {
        let (f, o) = candidates[i];
        i += 1;
        let trial = obs.without(f, o);
        // The next trial as it will be if this drop holds, run beside this one.
        let ahead = candidates
            .get(i)
            .filter(|_| parallel)
            .map(|&(g, p)| ((g, p), trial.without(g, p)));
        let (r, next) = match &ahead {
            Some((_, both)) => {
                let (r, next) = rayon::join(|| run(&trial, false), || run(both, false));
                (r, Some(next))
            }
            None => (run(&trial, false), None),
        };
        if !agrees(&r) {
            needed.push(Needed {
                follower: f,
                observed: o,
                without: show.verdict(&r, "team"),
            });
            continue;
        }
        obs = trial;
        dropped.push((f, o));
        last = Some(r);
        let (Some(((g, p), both)), Some(next)) = (ahead, next) else {
            continue;
        };
        i += 1;
        if agrees(&next) {
            obs = both;
            dropped.push((g, p));
            last = Some(next);
        } else {
            needed.push(Needed {
                follower: g,
                observed: p,
                without: show.verdict(&next, "team"),
            });
        }
    }
    let last = last.unwrap_or_else(|| run(&obs, false));
    let masks = obs.mask(&events);
    let locals = masks
        .into_iter()
        .map(|m| materialize(&k, m, None).0)
        .collect();
    let flown = run(&obs, true);
    let found = Decentralized {
        k: (k.len() as u64, k.transitions() as u64, k.roots().len()),
        direct: (show.verdict(&last, "team"), last.nodes, last.edges),
        bisimilar: (
            show.verdict(&flown, "decentralized closed loop"),
            flown.nodes,
            flown.edges,
        ),
        observations: obs,
        needed,
        dropped,
        locals,
    };
    Ok(Ok((found, k)))
}

/// The local supervisors over `k` (the plant under `team`'s supervisor, as [`decentralize`]
/// returns it) under `obs` as automata `P<k>(K)`, one initial state per root (what `verify
/// --export` writes).
pub fn local_automata<S: Packed>(
    team: &Synthesized<S>,
    k: &Explicit<S>,
    obs: &Observations,
) -> Result<Vec<des::Automaton>, FormationError> {
    let plant = team.plant();
    let events = Events::new(
        plant.alphabet(),
        plant.names(),
        plant.geometry().partition(),
    )?;
    Ok(obs
        .mask(&events)
        .into_iter()
        .enumerate()
        .filter_map(|(f, m)| {
            materialize(k, m, Some((plant.alphabet(), format!("P{}(K)", f + 1)))).1
        })
        .collect())
}

/// The synthesized design's local supervisors on geometry `g`, from every initial tuple that is
/// not a collision: the observations [`decentralize`] finds and the automata `P1(K)`, ..,
/// `PN(K)` over them (what `verify --export` writes), with `config`'s limits.
pub fn export(
    g: &crate::Geometry,
    config: &checker::Config,
) -> Result<(Observations, Vec<des::Automaton>), FormationError> {
    let initial = crate::closedloop::all_safe_tuples(g);
    let team = crate::synthesis::synthesize_on(g.clone(), &initial, config)?;
    crate::with_width!(&team, s => {
        if let Some(why) = &s.synthesis().incomplete {
            return Err(FormationError::Parameter(format!("synthesis did not finish: {why}")));
        }
        let (d, k) = decentralize(s, config)?.map_err(FormationError::Parameter)?;
        let automata = local_automata(s, &k, &d.observations)?;
        Ok((d.observations, automata))
    })
}

/// Witnesses in the paper's vocabulary: regions from `K`'s states.
struct Show<'a, S: Packed> {
    team: &'a Synthesized<S>,
    k: &'a Explicit<S>,
}

impl<S: Packed> Show<'_, S> {
    fn regions(&self, q: u32) -> String {
        regions_text(
            self.team
                .plant()
                .positions(self.k.state(q))
                .into_iter()
                .map(|(r, _)| r),
        )
    }

    /// The verdict of a search: holds, violated with the string, unknown past the budget.
    fn verdict(&self, r: &Run, side: &str) -> Verdict<Witness> {
        match &r.end {
            End::Agrees => Verdict::Holds,
            End::Budget(m) => Verdict::Unknown(format!("more than {m} nodes (--max-states)")),
            End::Limit(why) => Verdict::Unknown(why.clone()),
            End::Differs {
                trace,
                root,
                node,
                found,
            } => {
                let plant = self.team.plant();
                let path = self.k.walk(root[0], trace);
                let event = plant.label_name_of(found.label);
                let summary = if found.team {
                    format!("the {side} allows {event} here, K does not")
                } else {
                    format!("K allows {event} here, the {side} does not")
                };
                Verdict::Violated(Witness {
                    summary,
                    initial: Some(self.regions(root[0])),
                    steps: trace
                        .iter()
                        .zip(&path[1..])
                        .map(|(&l, &q)| WitnessStep {
                            event: plant.label_name_of(l),
                            regions: Some(self.regions(q)),
                        })
                        .collect(),
                    loop_start: None,
                    last_state: Some(plant.describe(self.k.state(node[0]))),
                    path: path
                        .iter()
                        .map(|&q| {
                            plant
                                .positions(self.k.state(q))
                                .into_iter()
                                .map(|(r, _)| r)
                                .collect()
                        })
                        .collect(),
                })
            }
        }
    }
}
