//! The designs of the formation models, flown (DESIGN.md section 4; `formation::models`,
//! `formation::corrected`, `formation::closedloop`).
//!
//! - `paper`: follower `k` runs its refined plant `G_k`, its module `K_Fk` and its local
//!   collision supervisor `A_Ck = P_{E_k}(K_C)` (the observer projection, deterministic), on
//!   `E_k`; the shared events `Ex` (alarms, `Clr`, `Stop`, `R`) are exchanged.
//! - `corrected`: follower `k` runs `G_k`, `K_Fk` and its local supervisor `P_k(K_C')`
//!   (`formation::split::LocalState`, the one obligations 3 and 5 prove equal to the projection
//!   and flying like `K_C'`): it observes the other follower's move commands (shared in that
//!   design), refuses any move while its own follower crosses, and follows the rules of
//!   `formation::corrected` at the regions it knows.
//!
//! The trace is replayed on `formation::closedloop::ClosedLoop` (the model `verify` explores for
//! obligation 6), started from the phase's initial pair of regions.

use std::collections::HashMap;

use checker::Model;
use des::Automaton;
use formation::Geometry;
use formation::closedloop::ClosedLoop;
use formation::corrected::Plan;
use formation::models::{Names, paper_collision_avoidance, reach_keep, refined_plant};
use formation::obligations::pair_supervisors;
use formation::scenario::Design as DesignName;
use formation::split::{LocalState, PairAlphabet, Sharing};
use formation::{Partition, Region};

use crate::discrete::Running;
use crate::flight::{Design, DesignError, LocalSupervisor, Replay};

/// A design of the formation models, by name.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FormationDesign(pub DesignName);

fn own_automata(names: &Names, k: usize, p: &Partition, initial: Region) -> [Automaton; 2] {
    [
        refined_plant(names, k, p, &[initial]),
        reach_keep(names, k, p, initial.is_first_circle()),
    ]
}

impl Design for FormationDesign {
    fn local_supervisors(
        &self,
        geometry: &Geometry,
        initial: &[Region],
    ) -> Result<Vec<Box<dyn LocalSupervisor>>, DesignError> {
        if geometry.followers() != 2 || initial.len() != 2 {
            return Err(DesignError::Followers {
                given: geometry.followers().max(initial.len()),
            });
        }
        let p = geometry.partition();
        let names = Names::new(2);
        let mut out: Vec<Box<dyn LocalSupervisor>> = Vec::new();
        match self.0 {
            DesignName::Paper => {
                let kc = paper_collision_avoidance(&names, 0, 1, p);
                for (k, &start) in initial.iter().enumerate() {
                    let keep: Vec<String> = names
                        .local_events(k, p)
                        .into_iter()
                        .map(|e| e.name)
                        .collect();
                    let keep: Vec<&str> = keep.iter().map(String::as_str).collect();
                    let local = des::project::project_observer(&kc, &keep)
                        .map_err(|source| DesignError::Projection {
                            follower: k + 1,
                            source,
                        })?
                        .with_name(format!("A_C{}", k + 1));
                    let [g, kf] = own_automata(&names, k, p, start);
                    let r = Running::new(vec![g, kf, local])?;
                    out.push(Box::new(r));
                }
            }
            DesignName::Corrected => {
                let plan = Plan::new(geometry, 0, 1);
                let alphabet = PairAlphabet::new(&names, 0, 1, p);
                let ids: HashMap<String, usize> = (0..alphabet.len())
                    .map(|e| (alphabet.name(e).to_string(), e))
                    .collect();
                for (k, &start) in initial.iter().enumerate() {
                    let own = Running::new(own_automata(&names, k, p, start).into())?;
                    out.push(Box::new(CorrectedLocal {
                        k,
                        own,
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
                    }));
                }
            }
        }
        Ok(out)
    }

    fn closed_loop(
        &self,
        geometry: &Geometry,
        initial: &[Region],
    ) -> Result<Box<dyn Replay>, DesignError> {
        let sups = pair_supervisors(self.0, geometry);
        let model = ClosedLoop::new(geometry.clone(), sups, &[initial.to_vec()])
            .map_err(DesignError::ClosedLoop)?;
        let state = *model
            .initial_states()
            .first()
            .ok_or(DesignError::NoClosedLoopState)?;
        Ok(Box::new(ModelReplay { model, state }))
    }
}

/// Follower `k`'s local supervisor `P_k(K_C')` of the corrected design, with its own `G_k` and
/// `K_Fk`.
struct CorrectedLocal {
    /// The follower (0-based; the pair is `{0, 1}`).
    k: usize,
    own: Running,
    plan: Plan,
    geometry: Geometry,
    alphabet: PairAlphabet,
    sharing: Sharing,
    /// Event name -> the pair's event id.
    ids: HashMap<String, usize>,
    state: LocalState,
}

impl CorrectedLocal {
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

impl LocalSupervisor for CorrectedLocal {
    fn knows(&self, event: &str) -> bool {
        self.own.knows(event) || self.observed(event).is_some()
    }

    fn enables(&self, event: &str) -> bool {
        self.own.enables(event) && self.observed(event).is_none_or(|e| self.next(e).is_some())
    }

    fn step(&mut self, event: &str) -> bool {
        if !self.enables(event) {
            return false;
        }
        if self.own.knows(event) {
            self.own.step(event);
        }
        if let Some(next) = self.observed(event).and_then(|e| self.next(e)) {
            self.state = next;
        }
        true
    }

    fn blocker(&self, event: &str) -> Option<String> {
        match self.own.blocker(event) {
            Some(a) => Some(a.name().to_string()),
            None if !self.enables(event) => Some(format!("P_{}(K_C')", self.k + 1)),
            None => None,
        }
    }
}

/// The verified closed loop, replayed from one state.
struct ModelReplay {
    model: ClosedLoop,
    state: u64,
}

impl Replay for ModelReplay {
    fn step(&mut self, event: &str) -> bool {
        let Some(label) = self.model.alphabet().get(event) else {
            return false;
        };
        let mut out = Vec::new();
        self.model.successors(self.state, &mut out);
        match out.iter().find(|(l, _)| *l == label.as_u32()) {
            Some(&(_, next)) => {
                self.state = next;
                true
            }
            None => false,
        }
    }

    fn enabled(&self) -> Vec<String> {
        let mut out = Vec::new();
        self.model.successors(self.state, &mut out);
        let mut names: Vec<String> = out.iter().map(|&(l, _)| self.model.label_name(l)).collect();
        names.sort();
        names.dedup();
        names
    }
}
