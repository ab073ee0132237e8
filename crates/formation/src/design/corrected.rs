//! The corrected design of this project: for every pair, the collision avoidance `K_C'` of
//! [`crate::corrected`] (its rules and plans), with its own rows of DESIGN.md section 5:
//! obligation 3 by the direct test of [`crate::split`] and obligation 5 by the lockstep of the
//! refined closed loops ([`crate::closedloop::lockstep_locals`]); obligations 2 and 4 are decided
//! on the refined closed loop ([`Design::decided_on_closed_loop`]), `K_C'` having no finite
//! abstract form.

use std::collections::HashMap;
use std::time::Instant;

use des::Verdict;

use super::{Alias, Design, Finding, Input, Local, LocalRule, pairs};
use crate::closedloop::{AnyDecentralized, ClosedLoop, PairSupervisor, all_safe_tuples};
use crate::corrected::Plan;
use crate::error::FormationError;
use crate::geometry::Geometry;
use crate::models::{Names, reach_keep, refined_plant};
use crate::obligation::Obligation;
use crate::partition::Region;
use crate::split::{self, LocalState, PairAlphabet, Sharing};
use crate::witness::Witness;

/// The corrected design.
#[derive(Clone, Copy, Debug)]
pub struct Corrected;

impl Corrected {
    /// The design's supervisor of every pair on a geometry: `K_C'` of every pair `k < l`, in
    /// lexicographic order.
    fn supervisors(g: &Geometry) -> Vec<PairSupervisor> {
        pairs(g.followers())
            .into_iter()
            .map(|(k, l)| PairSupervisor::Corrected(Plan::new(g, k, l)))
            .collect()
    }
}

impl Design for Corrected {
    fn name(&self) -> &'static str {
        "corrected"
    }

    fn supervisor(&self) -> &'static str {
        "K_C'"
    }

    fn pair_supervisors(&self, geometry: &Geometry) -> Option<Vec<PairSupervisor>> {
        Some(Self::supervisors(geometry))
    }

    /// The triples of the direct test of every pair, with the move commands shared.
    fn decomposable_certificate(
        &self,
        geometry: &Geometry,
        source: (&str, &[u8]),
        formation: &str,
        config: &checker::Config,
    ) -> Option<Result<Vec<u8>, FormationError>> {
        Some(crate::certificate::write_decomposable(
            geometry, source, formation, config,
        ))
    }

    /// The local supervisors `P_k(K_C')` of every pair, observing each other's move commands
    /// ([`Sharing::moves`]): what its obligation-5 row flies.
    fn decentralized(
        &self,
        central: &ClosedLoop,
    ) -> Option<Result<AnyDecentralized, FormationError>> {
        Some(
            crate::closedloop::decentralized(central, &Sharing::moves)
                .map(AnyDecentralized::Narrow),
        )
    }

    fn own_rows(&self) -> &'static [Obligation] {
        &[Obligation::Decomposable, Obligation::Bisimilar]
    }

    /// For every formation and pair, the direct test `K_C' ≅ P_k(K_C') || P_l(K_C')` from
    /// every initial pair with the move commands shared (and the paper's sharing and each of
    /// the eight extra observations shown insufficient and necessary); then the refined closed
    /// loop flown with the local supervisors against the centralized one.
    fn rows(&self, input: &Input) -> Result<Vec<Finding>, FormationError> {
        let n = input.names.followers();
        let jobs: Vec<(usize, (usize, usize))> = (0..input.formations.len())
            .flat_map(|f| pairs(n).into_iter().map(move |pair| (f, pair)))
            .collect();
        let per_root = sharing_budget(input.max_states);
        // One job at a time, so that each row's time is its own.
        let found: Vec<Option<PairSearch>> = input.pool()?.install(|| {
            jobs.iter()
                .map(|&(f, pair)| search(&input.formations[f].1, pair, input.max_states, per_root))
                .collect()
        });
        let mut out = Vec::new();
        for (fi, (name, g)) in input.formations.iter().enumerate() {
            let searches: Vec<((usize, usize), Option<&PairSearch>)> = jobs
                .iter()
                .zip(&found)
                .filter(|((f, _), _)| *f == fi)
                .map(|(&(_, pair), s)| (pair, s.as_ref()))
                .collect();
            let dc = decomposable(name, &searches, per_root);
            let verdict = dc.verdict.clone();
            if input.wanted(Obligation::Decomposable) {
                out.push(dc);
            }
            if input.wanted(Obligation::Bisimilar) {
                out.push(bisimilar(input, name, g, &verdict));
            }
        }
        Ok(out)
    }

    fn decided_on_closed_loop(&self) -> &'static [Alias] {
        &[
            Alias {
                closed_loop: Obligation::ClosedLoopControllable,
                row: Obligation::KcControllable,
                note: "decided on the refined closed loop (K_C' has no finite abstract form): \
                       no supervisor disables an uncontrollable event the plants or the monitor \
                       offer",
            },
            Alias {
                closed_loop: Obligation::Nonblocking,
                row: Obligation::Nonconflicting,
                note: "decided on the refined closed loop (K_C' has no finite abstract form): \
                       G_k || K_Fk || K_C' || monitor is nonblocking",
            },
        ]
    }

    /// Follower `k` runs `G_k`, `K_Fk` and its local supervisor `P_k(K_C')`
    /// ([`split::LocalState`], the one obligations 3 and 5 prove equal to the projection and
    /// flying like `K_C'`): it observes the other follower's move commands (shared in this
    /// design), refuses any move while its own follower crosses, and follows the rules of
    /// [`crate::corrected`] at the regions it knows.
    fn local_supervisors(
        &self,
        geometry: &Geometry,
        initial: &[Region],
    ) -> Result<Vec<Local>, FormationError> {
        let p = geometry.partition();
        let names = Names::new(2);
        let plan = Plan::new(geometry, 0, 1);
        let alphabet = PairAlphabet::new(&names, 0, 1, p);
        let ids: HashMap<String, usize> = (0..alphabet.len())
            .map(|e| (alphabet.name(e).to_string(), e))
            .collect();
        let mut out = Vec::new();
        for (k, &start) in initial.iter().enumerate() {
            let rule = PairLocal {
                k,
                plan: plan.clone(),
                geometry: geometry.clone(),
                sharing: Sharing::moves(&alphabet),
                alphabet: alphabet.clone(),
                ids: ids.clone(),
                state: LocalState {
                    own: p.index(initial[k]),
                    crossing: 0,
                    other: p.index(initial[1 - k]),
                    seen: false,
                },
            };
            out.push(Local {
                automata: vec![
                    refined_plant(&names, k, p, &[start]),
                    reach_keep(&names, k, p, start.is_first_circle()),
                ],
                rule: Some(Box::new(rule)),
            });
        }
        Ok(out)
    }
}

/// Follower `k`'s local supervisor `P_k(K_C')` of the pair `{0, 1}`, beyond its own `G_k` and
/// `K_Fk`: what it knows of both followers, updated from the events it observes.
struct PairLocal {
    /// The follower (0-based).
    k: usize,
    plan: Plan,
    geometry: Geometry,
    alphabet: PairAlphabet,
    sharing: Sharing,
    /// Event name -> the pair's event id.
    ids: HashMap<String, usize>,
    state: LocalState,
}

impl PairLocal {
    /// The pair's id of `event` when this local supervisor observes it.
    fn observed(&self, event: &str) -> Option<usize> {
        self.ids
            .get(event)
            .copied()
            .filter(|&e| self.sharing.observes(self.k, e))
    }

    /// The local supervisor's state after the pair event `e`, `None` when it refuses it.
    fn next(&self, e: usize) -> Option<LocalState> {
        let p = self.geometry.partition();
        let permits = |r: [usize; 2], seen: bool, who: usize, d| {
            p.neighbour(p.region(r[who]), d).is_some()
                && self.plan.permits(
                    &self.geometry,
                    0,
                    1,
                    p.region(r[0]),
                    p.region(r[1]),
                    seen,
                    who,
                    d,
                )
        };
        let destination = |r: usize, d| p.neighbour(p.region(r), d).map(|n| p.index(n));
        self.state
            .step(self.k, self.alphabet.kind(e), permits, destination)
    }
}

impl LocalRule for PairLocal {
    fn observes(&self, event: &str) -> bool {
        self.observed(event).is_some()
    }

    fn permits(&self, event: &str) -> bool {
        self.observed(event).is_none_or(|e| self.next(e).is_some())
    }

    fn step(&mut self, event: &str) {
        if let Some(next) = self.observed(event).and_then(|e| self.next(e)) {
            self.state = next;
        }
    }

    fn name(&self) -> String {
        format!("P_{}(K_C')", self.k + 1)
    }
}

/// The searches of obligation 3 for one pair of one formation.
struct PairSearch {
    /// The direct test with the move commands shared.
    direct: split::SplitOutcome,
    /// The direct test with the paper's sharing.
    paper: Verdict<split::SplitWitness>,
    /// Each of the extra observations, dropped.
    needed: Vec<split::Needed>,
    /// The initial pairs searched from.
    roots: usize,
    seconds: f64,
}

/// The searches of obligation 3 for the pair `(k, l)` on `g`; `None` when `K_C'` cannot be
/// built (too many regions). Each search is parallel inside; the three run side by side.
fn search(
    g: &Geometry,
    (k, l): (usize, usize),
    max_states: Option<u64>,
    per_root: u64,
) -> Option<PairSearch> {
    let t = Instant::now();
    let plan = Plan::new(g, k, l);
    let kc = split::KcPrime::new(g, &plan, k, l)?;
    let roots = split::roots(g, k, l);
    let sharing = Sharing::moves(kc.alphabet());
    let (direct, (paper, needed)) = rayon::join(
        || split::direct_test(&kc, &sharing, &roots, true, max_states),
        || {
            rayon::join(
                || split::paper_sharing(&kc, &roots, per_root),
                || split::necessity(&kc, &roots, per_root),
            )
        },
    );
    Some(PairSearch {
        direct,
        paper,
        needed,
        roots: roots.len(),
        seconds: t.elapsed().as_secs_f64(),
    })
}

/// Obligation 3 of formation `name` from its pairs' searches: the first violation decides,
/// else the first unknown; the note gives every pair's searches.
fn decomposable(
    name: &str,
    searches: &[((usize, usize), Option<&PairSearch>)],
    per_root: u64,
) -> Finding {
    let mut verdict = Verdict::Holds;
    let (mut states, mut transitions, mut secs) = (0u64, 0u64, 0.0f64);
    let mut lines = Vec::new();
    for &((k, l), s) in searches {
        let pair = format!("K_C'{}{}", k + 1, l + 1);
        let Some(s) = s else {
            verdict = Verdict::Unknown(format!(
                "{pair}: the partition has more than {} regions",
                split::MAX_REGIONS
            ));
            continue;
        };
        states += s.direct.states;
        transitions += s.direct.transitions;
        secs += s.seconds;
        match &s.direct.verdict {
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
        lines.push(pair_line(&pair, s));
    }
    Finding::new(
        Obligation::Decomposable,
        Some(name),
        verdict,
        (states, transitions),
        secs,
        format!(
            "K_C' (one initial state per initial pair) = P_k(K_C') || P_l(K_C') from every \
             initial pair that is not a collision, by lockstep subset construction (DC1-DC4 are \
             sufficient conditions for this equality; it is decided directly); the local \
             supervisors flown are these projections; the sharing searches try one initial \
             pair at a time, at most {per_root} triples each (the smaller of {SHARING_TRIPLES} \
             and --max-states); {}",
            lines.join("; ")
        ),
    )
}

/// One pair's searches in the note of obligation 3.
fn pair_line(pair: &str, s: &PairSearch) -> String {
    let shown = s.needed.iter().filter(|x| x.verdict.is_violated()).count();
    let example = s
        .needed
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
    format!(
        "{pair}: {} roots, {} triples; with the paper's sharing {}; each follower observes the \
         other's 4 move commands ({} extra observations), {shown} of them shown necessary \
         ({example})",
        s.roots,
        s.direct.states,
        match &s.paper {
            Verdict::Violated(w) => format!("not decomposable ({})", split_line(w)),
            Verdict::Holds => "decomposable".to_string(),
            Verdict::Unknown(r) => format!("undecided ({r})"),
        },
        s.needed.len()
    )
}

/// Obligation 5 of formation `name`: the refined closed loop flown with the local supervisors
/// in lockstep with the one under `K_C'`, from every initial tuple; unknown when obligation 3
/// (`decomposable`) is violated and the lockstep holds.
fn bisimilar(input: &Input, name: &str, g: &Geometry, decomposable: &Verdict<Witness>) -> Finding {
    let t = Instant::now();
    let initial = all_safe_tuples(g);
    let flown = Corrected
        .closed_loop(g.clone(), &initial)
        .and_then(|central| {
            crate::with_width!(&central, c => {
                crate::closedloop::lockstep_locals(c, &Sharing::moves, input.max_states)
            })
        });
    let (v, explored, moves, note) = match flown {
        Ok((v, pairs, moves)) => {
            let v = match v {
                Verdict::Holds => Verdict::Holds,
                Verdict::Unknown(r) => Verdict::Unknown(r),
                Verdict::Violated(d) => Verdict::Violated(Witness::of_string(
                    format!(
                        "the refined closed loops with K_C' and with its local supervisors \
                         differ: {}",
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
    let v = if decomposable.is_violated() && v.holds() {
        Verdict::Unknown("obligation 3 fails: the local supervisors are not the projections".into())
    } else {
        v
    };
    Finding::new(
        Obligation::Bisimilar,
        Some(name),
        v,
        (explored, moves),
        t.elapsed().as_secs_f64(),
        format!(
            "refined closed loop G_k || K_Fk || P_k(K_C') || monitor (local supervisors \
             observing each other's move commands) in lockstep with G_k || K_Fk || K_C' || \
             monitor from all {} initial tuples ({note}); deterministic, so equal behaviour \
             with marking is bisimulation",
            initial.len()
        ),
    )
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

/// The triples each root-by-root search of the sharing (the paper's sharing, each of the eight
/// removals) may explore before it moves on to the next initial pair: a disagreement, when
/// there is one, is near its root, so a small budget per root finds it sooner.
const SHARING_TRIPLES: u64 = 20_000;

/// The per-root budget of the sharing searches: [`SHARING_TRIPLES`], or the user's state budget
/// when that is smaller.
fn sharing_budget(max_states: Option<u64>) -> u64 {
    max_states.map_or(SHARING_TRIPLES, |m| m.min(SHARING_TRIPLES))
}
