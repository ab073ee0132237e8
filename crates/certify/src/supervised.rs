//! The synthesized design's closed loop as its certificate defines it: the plant of synthesis
//! (`formation::closedloop::AnyClosedLoop::plant`, the followers' plants and the geometry
//! monitors) under the team supervisor whose rank of every listed state the certificate
//! carries, flown by the supervisor's rule (`formation::synthesis::convergent_rule`: a
//! controllable event is enabled when it leads to a listed state of lower rank, or moves inside
//! the formation; the stops preempt the detections), from the plant's initial states that the
//! certificate does not list as excluded.
//!
//! A state the certificate does not list has no rank, so no controllable event leads to it:
//! the certificate defines a supervisor over every plant state, and the conditions check the
//! plant under it. On the listed states it is the engine's supervisor whenever the list is the
//! engine's reachable set (a controllable transition the engine enables reaches a listed state).

use formation::closedloop::{ClosedLoop, Packed};
use formation::synthesis::{Controls, NO_RANK, controls, convergent_rule, dropped_uncontrollable};

use crate::conditions::{System, position};

/// The plant under the certificate's supervisor.
pub struct Supervised<'a, S: Packed> {
    plant: &'a ClosedLoop<S>,
    controls: Controls,
    set: &'a [S],
    ranks: &'a [u32],
    excluded: &'a [S],
}

impl<'a, S: Packed> Supervised<'a, S> {
    /// `plant` under the supervisor of rank `ranks[i]` at `set[i]` (the certificate's states
    /// and supervisor column), from the initial states not in `excluded`.
    pub fn new(
        plant: &'a ClosedLoop<S>,
        set: &'a [S],
        ranks: &'a [u32],
        excluded: &'a [S],
    ) -> Self {
        Self {
            plant,
            controls: controls(plant),
            set,
            ranks,
            excluded,
        }
    }

    /// The supervisor's rank of `s` ([`NO_RANK`] when the certificate does not list it).
    fn rank(&self, s: S) -> u32 {
        position(self.set, s).map_or(NO_RANK, |i| self.ranks[i])
    }

    /// Keeps of the plant's transitions `out[from..]` from `s` those the supervisor's rule
    /// allows.
    fn restrict_from(&self, s: S, out: &mut Vec<(u32, S)>, from: usize) {
        convergent_rule(&self.controls, s, self.rank(s), |t| self.rank(t), out, from);
    }
}

impl<S: Packed> System<S> for Supervised<'_, S> {
    fn initial_states(&self) -> Vec<S> {
        self.plant
            .initial_states()
            .iter()
            .copied()
            .filter(|s| !self.excluded.contains(s))
            .collect()
    }

    fn step(&self, s: S, out: &mut Vec<(u32, S)>) {
        let from = out.len();
        self.plant.step(s, out);
        self.restrict_from(s, out, from);
    }

    fn collision(&self, s: S) -> Option<(usize, usize)> {
        self.plant.collision(s)
    }

    /// The plant's own (its composition has no supervisor), else an uncontrollable event the
    /// plant offers that the supervisor's rule drops
    /// (`formation::synthesis::dropped_uncontrollable`: a detection preempted by an enabled
    /// stop is not dropped by the supervisor).
    fn disabled_uncontrollable(&self, s: S) -> Option<(String, String)> {
        if let Some(x) = self.plant.disabled_uncontrollable(s) {
            return Some(x);
        }
        let mut offered = Vec::new();
        self.plant.step(s, &mut offered);
        let mut kept = offered.clone();
        self.restrict_from(s, &mut kept, 0);
        dropped_uncontrollable(&self.controls, &offered, &kept).map(|l| {
            (
                self.plant.label_name_of(l),
                "the synthesized supervisor".to_string(),
            )
        })
    }

    fn in_formation(&self, s: S) -> bool {
        self.plant.in_formation(s)
    }

    fn hover_labels(&self) -> Vec<u32> {
        self.plant.hover_labels()
    }

    fn describe(&self, s: S) -> String {
        self.plant.describe(s)
    }

    fn label_name_of(&self, l: u32) -> String {
        self.plant.label_name_of(l)
    }
}
