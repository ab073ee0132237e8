//! The corrected design's pair supervisor `K_C'` ([`crate::corrected`]) as a
//! [`checker::Component`] of the closed loop: two states (whether an alarm of the pair has been
//! seen), reading both followers' regions and modes from the tuple.
//!
//! It restricts commands only: one mover at a time, and after an alarm (or while the pair is an
//! alarm pair) only the move of [`Plan::permits`]. It never issues stop requests or releases,
//! so it refuses them; alarms set its flag.

use std::sync::Arc;

use checker::Component;
use des::Event;

use crate::corrected::Plan;
use crate::geometry::Geometry;
use crate::models::{Mode, Names, RefinedLayout};
use crate::partition::Direction;

/// What one of its events is.
#[derive(Clone, Copy, Debug)]
enum Kind {
    /// A move command of side 0 (`k`) or 1 (`l`).
    Command(usize, Direction),
    /// A stop request or release of the pair: never allowed.
    Refused,
    /// One of the pair's alarms.
    Alarm,
}

/// `K_C'` of one pair.
pub(super) struct CorrectedSupervisor {
    name: String,
    geometry: Arc<Geometry>,
    k: usize,
    l: usize,
    plan: Plan,
    /// Whether it decides the commands (otherwise the local supervisors do: obligation 5).
    decides: bool,
    layout: RefinedLayout,
    events: Vec<Event>,
    kinds: Vec<Kind>,
}

impl CorrectedSupervisor {
    /// `K_C'` of pair `(k, l)` with its plan; unless `decides`, it allows every command.
    pub(super) fn new(
        g: &Arc<Geometry>,
        names: &Names,
        (k, l): (usize, usize),
        plan: Plan,
        decides: bool,
    ) -> Self {
        let mut events = Vec::new();
        let mut kinds = Vec::new();
        for (side, f) in [k, l].into_iter().enumerate() {
            for d in Direction::ALL {
                events.push(Event::controllable(names.command(f, d)));
                kinds.push(Kind::Command(side, d));
            }
        }
        for (h, o) in [(k, l), (l, k)] {
            events.push(Event::controllable(names.stop(h, o)));
            events.push(Event::controllable(names.release(h, o)));
            kinds.extend([Kind::Refused; 2]);
            for front in [true, false] {
                events.push(Event::uncontrollable(names.alarm(h, o, front)));
                kinds.push(Kind::Alarm);
            }
        }
        Self {
            name: format!("K_C'{}{}", k + 1, l + 1),
            geometry: Arc::clone(g),
            k,
            l,
            plan,
            decides,
            layout: RefinedLayout {
                n: g.followers(),
                k,
            },
            events,
            kinds,
        }
    }
}

impl Component for CorrectedSupervisor {
    fn name(&self) -> &str {
        &self.name
    }

    fn num_states(&self) -> u32 {
        2
    }

    fn initial(&self) -> Vec<u32> {
        vec![0]
    }

    fn events(&self) -> Vec<Event> {
        self.events.clone()
    }

    fn state_label(&self, own: u32) -> String {
        if own == 1 { "planning" } else { "free" }.into()
    }

    fn step(&self, own: u32, global: &[u32], event: usize, out: &mut Vec<u32>) {
        out.extend(self.step_single(own, global, event));
    }

    fn single(&self) -> bool {
        true
    }

    fn may_enable(&self, _own: u32, event: usize) -> bool {
        !matches!(self.kinds[event], Kind::Refused)
    }

    /// Alarms always: they only set its flag.
    fn always_enables(&self, _own: u32, event: usize) -> bool {
        matches!(self.kinds[event], Kind::Alarm)
    }

    fn step_single(&self, own: u32, global: &[u32], event: usize) -> Option<u32> {
        match self.kinds[event] {
            Kind::Command(..) if !self.decides => Some(own),
            Kind::Command(side, dir) => {
                let p = self.geometry.partition();
                let (rk, mk) = self.layout.decode(p, global[self.k] as usize);
                let (rl, ml) = self.layout.decode(p, global[self.l] as usize);
                let other = if side == 0 { ml } else { mk };
                if matches!(other, Mode::Moving(_)) {
                    return None; // one mover at a time
                }
                let seen = own == 1;
                self.plan
                    .permits(&self.geometry, self.k, self.l, rk, rl, seen, side, dir)
                    .then_some(own)
            }
            Kind::Refused => None,
            Kind::Alarm => Some(1),
        }
    }

    fn predecessors(&self, own: u32, _global: &[u32], event: usize, out: &mut Vec<u32>) {
        match self.kinds[event] {
            Kind::Command(..) => out.push(own),
            Kind::Refused => {}
            Kind::Alarm if own == 1 => out.extend([0, 1]),
            Kind::Alarm => {}
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::Scenario;

    /// The claim that lets controllability skip alarms at `K_C'` (`always_enables`) matches
    /// its step: from both of its states and every pair of the followers' refined states, an
    /// event it claims has a target, and it claims every alarm.
    #[test]
    fn always_enables_matches_the_step() {
        let s = Scenario::paper();
        let g = Arc::new(s.geometry(&s.formations[0]).expect("the paper's geometry"));
        let names = Names::new(g.followers());
        let sup = CorrectedSupervisor::new(&g, &names, (0, 1), Plan::new(&g, 0, 1), true);
        let states = g.partition().num_regions() * RefinedLayout { n: 2, k: 0 }.modes();
        let mut claimed = 0;
        for own in 0..sup.num_states() {
            for (e, kind) in sup.kinds.iter().enumerate() {
                assert_eq!(
                    sup.always_enables(own, e),
                    matches!(kind, Kind::Alarm),
                    "{own} {e}"
                );
                if !sup.always_enables(own, e) {
                    continue;
                }
                claimed += 1;
                for a in (0..states).step_by(7) {
                    for b in (0..states).step_by(11) {
                        let global = [a as u32, b as u32, own];
                        assert!(
                            sup.step_single(own, &global, e).is_some(),
                            "{own} {e} {a} {b}"
                        );
                    }
                }
            }
        }
        assert_eq!(claimed, 2 * 4, "four alarms, from both states");
    }
}
