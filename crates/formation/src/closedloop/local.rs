//! The corrected design's local supervisor `P_k(K_C')` of one side of a pair, as a
//! [`checker::Component`] of the decentralized closed loop: its state is the other follower's
//! region as it knows it (from the other's move commands, when it observes them) and whether it
//! has seen an alarm of the pair; its own follower's region and crossing it reads from its own
//! plant. The rule is [`LocalState::step`], shown equal to the projection of `K_C'` by
//! [`crate::split::direct_test`].

use std::sync::Arc;

use checker::Component;
use des::Event;

use crate::corrected::Plan;
use crate::geometry::Geometry;
use crate::models::{Mode, RefinedLayout};
use crate::partition::{Direction, Partition};
use crate::split::{LocalState, PairAlphabet, PairEvent, Sharing};

/// The local supervisor of one side of a pair.
pub(super) struct LocalSupervisor {
    name: String,
    geometry: Arc<Geometry>,
    k: usize,
    l: usize,
    side: usize,
    plan: Plan,
    layout: RefinedLayout,
    /// The observed events, and what each is in the pair's alphabet.
    events: Vec<Event>,
    kinds: Vec<PairEvent>,
}

/// A printable state: the other's region as known, and whether an alarm was seen.
pub(super) fn describe(p: &Partition, own: u32) -> String {
    let other = p.region(own as usize / 2);
    if own % 2 == 1 {
        format!("other {other}, alarm seen")
    } else {
        format!("other {other}")
    }
}

impl LocalSupervisor {
    /// The local supervisor of `side` (0 for `k`, 1 for `l`) of pair `(k, l)`, observing the
    /// events of `alphabet` that `sharing` gives it.
    pub(super) fn new(
        g: &Arc<Geometry>,
        (k, l): (usize, usize),
        side: usize,
        plan: Plan,
        alphabet: &PairAlphabet,
        sharing: &Sharing,
    ) -> Self {
        let mut events = Vec::new();
        let mut kinds = Vec::new();
        for e in (0..alphabet.len()).filter(|&e| sharing.observes(side, e)) {
            let kind = alphabet.kind(e);
            let name = alphabet.name(e).to_string();
            events.push(match kind {
                PairEvent::Move(..) | PairEvent::Hover(_) | PairEvent::StopOrRelease => {
                    Event::controllable(name)
                }
                PairEvent::Detect(..) | PairEvent::Alarm | PairEvent::Clear => {
                    Event::uncontrollable(name)
                }
            });
            kinds.push(kind);
        }
        let f = if side == 0 { k } else { l };
        Self {
            name: format!("P_{}(K_C'{}{})", f + 1, k + 1, l + 1),
            geometry: Arc::clone(g),
            k,
            l,
            side,
            plan,
            layout: RefinedLayout {
                n: g.followers(),
                k: f,
            },
            events,
            kinds,
        }
    }
}

impl Component for LocalSupervisor {
    fn name(&self) -> &str {
        &self.name
    }

    fn num_states(&self) -> u32 {
        2 * self.geometry.partition().num_regions() as u32
    }

    fn initial(&self) -> Vec<u32> {
        vec![0]
    }

    fn events(&self) -> Vec<Event> {
        self.events.clone()
    }

    fn state_label(&self, own: u32) -> String {
        describe(self.geometry.partition(), own)
    }

    fn step(&self, own: u32, global: &[u32], event: usize, out: &mut Vec<u32>) {
        let p = self.geometry.partition();
        let f = if self.side == 0 { self.k } else { self.l };
        let (r, m) = self.layout.decode(p, global[f] as usize);
        let state = LocalState {
            own: p.index(r),
            crossing: match m {
                Mode::Moving(d) => 1 + d.index(),
                _ => 0,
            },
            other: own as usize / 2,
            seen: own % 2 == 1,
        };
        let permits = |rs: [usize; 2], seen: bool, who: usize, d: Direction| {
            p.neighbour(p.region(rs[who]), d).is_some()
                && self.plan.permits(
                    &self.geometry,
                    self.k,
                    self.l,
                    p.region(rs[0]),
                    p.region(rs[1]),
                    seen,
                    who,
                    d,
                )
        };
        let destination = |r: usize, d: Direction| p.neighbour(p.region(r), d).map(|n| p.index(n));
        if let Some(s) = state.step(self.side, self.kinds[event], permits, destination) {
            out.push(2 * s.other as u32 + u32::from(s.seen));
        }
    }
}
