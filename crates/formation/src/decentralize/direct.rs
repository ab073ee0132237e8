//! The direct test `K ≅ P_1(K) || ... || P_N(K)` (the hypothesis of the paper's Theorem 1) and
//! obligation 5's lockstep, as one search over nodes `(state of K, state of every P_k)`
//! (`des::lockstep`).
//!
//! The team `P_1(K) || ... || P_N(K)` enables a label when every follower that observes it
//! enables it in its projection. `K` is deterministic and every projection is (observer form),
//! so the team is, and `K` and the team are equal from a root exactly when no reachable node
//! has a label enabled on one side only. `L(K) ⊆ L(team)` always holds; a disagreement is a
//! string the team allows and `K` does not.
//!
//! With a plant ([`Team::flown`]) the search is obligation 5's: the decentralized closed loop,
//! the plant `G_1 || .. || G_N || monitors` with the local supervisors `P_k(K)` and the
//! priority rule (an enabled stop preempts every detection), in lockstep with `K`, the plant
//! under the team supervisor.

use checker::Packed;
use checker::synthesis::{Class, Controls};
use des::lockstep::{Expand, Step};

use super::explicit::Explicit;
use super::projection::Projection;
use crate::closedloop::ClosedLoop;

/// The most followers a node holds.
pub const MAX_FOLLOWERS: usize = 7;

/// A node: `K`'s state, then the state of each follower's projection (unused slots zero).
pub type Node = [u32; MAX_FOLLOWERS + 1];

/// Where the two sides part: on `label`, enabled by the team (`team`) or by `K` only.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Part {
    /// The label.
    pub label: u32,
    /// Whether the team (or the decentralized closed loop) enables it; `K` does the opposite.
    pub team: bool,
}

/// The plant and its classes, for obligation 5.
struct Flown<'a, S: Packed> {
    plant: &'a ClosedLoop<S>,
    controls: &'a Controls,
    offered: Vec<(u32, S)>,
}

/// `K` and the projections of every follower, explored in lockstep.
pub struct Team<'a, S: Packed> {
    k: &'a Explicit<S>,
    sides: Vec<Projection<'a, S>>,
    flown: Option<Flown<'a, S>>,
    candidates: Vec<u32>,
    enabled: Vec<(u32, Node)>,
}

impl<'a, S: Packed> Team<'a, S> {
    /// The direct test of `k` with follower `i` observing the labels `masks[i]` marks.
    pub fn new(k: &'a Explicit<S>, masks: Vec<Vec<bool>>) -> Self {
        assert!(
            masks.len() <= MAX_FOLLOWERS,
            "at most {MAX_FOLLOWERS} followers"
        );
        Self {
            k,
            sides: masks.into_iter().map(|m| Projection::new(k, m)).collect(),
            flown: None,
            candidates: Vec::new(),
            enabled: Vec::new(),
        }
    }

    /// Obligation 5's lockstep instead: the decentralized closed loop over `plant` (whose
    /// states are `K`'s) with the classes `controls`.
    pub fn flown(mut self, plant: &'a ClosedLoop<S>, controls: &'a Controls) -> Self {
        self.flown = Some(Flown {
            plant,
            controls,
            offered: Vec::new(),
        });
        self
    }

    /// The node of root `q`: every projection at the closure of `{q}`.
    pub fn root(&mut self, q: u32) -> Node {
        let mut node = [0; MAX_FOLLOWERS + 1];
        node[0] = q;
        for (i, side) in self.sides.iter_mut().enumerate() {
            node[1 + i] = side.root(q);
        }
        node
    }

    /// The states every follower's projection met, in follower order.
    pub fn projection_states(&self) -> Vec<usize> {
        self.sides.iter().map(Projection::states).collect()
    }

    /// The team's node after `label` from `node` (`K`'s slot left as it is), when every
    /// follower observing it enables it.
    fn team_step(&mut self, node: &Node, label: u32) -> Option<Node> {
        let mut next = *node;
        for (i, side) in self.sides.iter_mut().enumerate() {
            if side.observes(label) {
                next[1 + i] = side.after(node[1 + i], label)?;
            }
        }
        Some(next)
    }
}

impl<S: Packed> Expand for Team<'_, S> {
    type Node = Node;
    type Label = u32;
    type Found = Part;

    fn expand(&mut self, node: &Node, push: &mut dyn FnMut(u32, Node)) -> Step<Part> {
        let q = node[0];
        let mut cands = std::mem::take(&mut self.candidates);
        cands.clear();
        cands.extend(self.k.edges(q).iter().map(|&(l, _)| l));
        for (i, side) in self.sides.iter().enumerate() {
            side.enabled(node[1 + i], &mut cands);
        }
        if let Some(f) = &mut self.flown {
            // The decentralized closed loop moves only where the plant does.
            f.offered.clear();
            f.plant.step(self.k.state(q), &mut f.offered);
            let offered = &f.offered;
            cands.retain(|l| offered.iter().any(|(m, _)| m == l));
        }
        cands.sort_unstable();
        cands.dedup();
        let mut enabled = std::mem::take(&mut self.enabled);
        enabled.clear();
        for &l in &cands {
            if let Some(next) = self.team_step(node, l) {
                enabled.push((l, next));
            }
        }
        if let Some(f) = &self.flown
            && enabled
                .iter()
                .any(|&(l, _)| f.controls.class(l) == Class::Urgent)
        {
            enabled.retain(|&(l, _)| f.controls.class(l) != Class::Preempted);
        }
        let mut step = Step::Go;
        let ours = self.k.edges(q);
        if let Some(&(label, _)) = enabled
            .iter()
            .find(|&&(l, _)| !ours.iter().any(|&(m, _)| m == l))
        {
            step = Step::Stop(Part { label, team: true });
        } else if let Some(&(label, _)) = ours
            .iter()
            .find(|&&(l, _)| !enabled.iter().any(|&(m, _)| m == l))
        {
            step = Step::Stop(Part { label, team: false });
        } else {
            for (&(l, t), &(_, mut next)) in ours.iter().zip(&enabled) {
                next[0] = t;
                push(l, next);
            }
        }
        self.candidates = cands;
        self.enabled = enabled;
        step
    }
}
