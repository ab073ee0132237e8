//! The designs of the formation models, flown (DESIGN.md section 4; `formation::models`,
//! `formation::corrected`, `formation::closedloop`).
//!
//! - `paper`: follower `k` runs its refined plant `G_k`, its module `K_Fk` and its local
//!   collision supervisor `A_Ck = P_{E_k}(K_C)` (the observer projection, deterministic), on
//!   `E_k`; the shared events `Ex` (alarms, `Clr`, `Stop`, `R`) are exchanged.
//! - `corrected`: follower `k` runs `G_k`, `K_Fk` and its half of the corrected `K_C'`, which
//!   also observes the other follower's commands and detections (shared in that design) and so
//!   knows the region pair: one mover at a time, free flight until the pair's first alarm while
//!   not an alarm pair, then the pair's shortest collision-free plan (`formation::corrected`).
//!
//! The trace is replayed on `formation::closedloop::ClosedLoop` (the model `verify` explores for
//! obligation 6), started from the phase's initial pair of regions.

use checker::Model;
use des::Automaton;
use formation::Geometry;
use formation::closedloop::ClosedLoop;
use formation::corrected::Plan;
use formation::models::{Names, paper_collision_avoidance, reach_keep, refined_plant};
use formation::obligations::pair_supervisors;
use formation::scenario::Design as DesignName;
use formation::{Partition, Region};

use crate::controller::Controller;
use crate::discrete::{Event, Running};
use crate::flight::{Design, LocalSupervisor, Replay};

/// A design of the formation models, by name.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FormationDesign(pub DesignName);

fn own_automata(names: &Names, k: usize, p: &Partition, initial: Region) -> [Automaton; 2] {
    [
        refined_plant(names, k, p, &[initial]),
        reach_keep(names, k, p, initial.ring == 1),
    ]
}

impl Design for FormationDesign {
    fn local_supervisors(
        &self,
        geometry: &Geometry,
        initial: &[Region],
    ) -> Result<Vec<Box<dyn LocalSupervisor>>, String> {
        if geometry.followers() != 2 || initial.len() != 2 {
            return Err("the simulator flies two followers".into());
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
                        .map_err(|e| e.to_string())?
                        .with_name(format!("A_C{}", k + 1));
                    let [g, kf] = own_automata(&names, k, p, start);
                    let r = Running::new(vec![g, kf, local]).map_err(|e| e.to_string())?;
                    out.push(Box::new(r));
                }
            }
            DesignName::Corrected => {
                let plan = Plan::new(geometry, 0, 1);
                for (k, &start) in initial.iter().enumerate() {
                    let own = Running::new(own_automata(&names, k, p, start).into())
                        .map_err(|e| e.to_string())?;
                    out.push(Box::new(CorrectedLocal {
                        k,
                        own,
                        plan: plan.clone(),
                        geometry: geometry.clone(),
                        regions: [initial[0], initial[1]],
                        moving: [false; 2],
                        seen: false,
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
    ) -> Result<Box<dyn Replay>, String> {
        let sups = pair_supervisors(self.0, geometry);
        let model = ClosedLoop::new(geometry.clone(), sups, &[initial.to_vec()])
            .map_err(|e| e.to_string())?;
        let state = *model
            .initial_states()
            .first()
            .ok_or("the closed loop has no initial state")?;
        Ok(Box::new(ModelReplay { model, state }))
    }
}

/// Follower `k`'s half of the corrected design `K_C'`, with its own `G_k` and `K_Fk`.
struct CorrectedLocal {
    /// The follower (0-based; the pair is `{0, 1}`).
    k: usize,
    own: Running,
    plan: Plan,
    geometry: Geometry,
    /// Both followers' regions, from the shared detections.
    regions: [Region; 2],
    /// Whether each follower is crossing, from the shared commands and detections.
    moving: [bool; 2],
    /// Whether the pair has had an alarm.
    seen: bool,
}

impl CorrectedLocal {
    /// Whether `K_C'` allows the event (the rules of `formation::corrected`).
    fn allows(&self, event: &Event) -> bool {
        match *event {
            Event::Stop { .. } | Event::Release { .. } => false,
            Event::Command { k, controller } if controller != Controller::C0 => {
                let who = k - 1;
                if self.moving[1 - who] {
                    return false;
                }
                let p = self.geometry.partition();
                let [r0, r1] = self.regions;
                if !self.seen && !self.geometry.is_alarm(0, r0, 1, r1) {
                    return true;
                }
                let dir = controller.direction().expect("an exit controller");
                self.plan.next(p, r0, r1) == Some((who, dir))
            }
            _ => true,
        }
    }

    /// Whether the event is one the corrected design shares: the other's commands and
    /// detections.
    fn observes(&self, event: &Event) -> bool {
        matches!(*event, Event::Command { k, .. } | Event::Detect { k, .. } if k - 1 != self.k)
    }
}

impl LocalSupervisor for CorrectedLocal {
    fn knows(&self, event: &str) -> bool {
        self.own.knows(event) || Event::parse(event).is_some_and(|e| self.observes(&e))
    }

    fn enables(&self, event: &str) -> bool {
        self.own.enables(event) && Event::parse(event).is_none_or(|e| self.allows(&e))
    }

    fn step(&mut self, event: &str) -> bool {
        if !self.enables(event) {
            return false;
        }
        if self.own.knows(event) {
            self.own.step(event);
        }
        match Event::parse(event) {
            Some(Event::Command { k, controller }) => {
                self.moving[k - 1] = controller != Controller::C0;
            }
            Some(Event::Detect { k, region }) => {
                self.regions[k - 1] = region;
                self.moving[k - 1] = false;
            }
            Some(Event::Alarm { .. }) => self.seen = true,
            _ => {}
        }
        true
    }

    fn blocker(&self, event: &str) -> Option<String> {
        match self.own.blocker(event) {
            Some(a) => Some(a.name().to_string()),
            None if !self.enables(event) => Some(format!("K_C'{}", self.k + 1)),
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
