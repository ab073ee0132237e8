//! The geometry monitor of one pair `k < l` (DESIGN.md section 4, "Alarms"), a
//! [`checker::Component`] with nine states: quiet, alarm active (handled by `k` or `l`), one of
//! the pair's four alarms pending, or one of its two `Clr` events pending.
//!
//! It takes part in every detection of every follower. A detection of `m` in `{k, l}` that
//! brings the pair into an alarm pair makes the alarm pending at the other follower `h`, as
//! `Ca_hmF` when `m` lies in front of `h` ([`Geometry::in_front`]) else `Ca_hmN`; one that takes
//! an active pair out of the alarm pairs makes `Clr` pending. While any monitor has an event
//! pending, every monitor refuses every detection: alarms and `Clr` are urgent. An initial
//! alarm pair starts with its alarm pending at the lower-numbered follower.

use checker::Component;
use des::Event;

use crate::geometry::Geometry;
use crate::models::{Names, RefinedLayout};
use crate::partition::Region;

/// The monitor's statuses (its component state), shared with [`crate::promela`].
pub(crate) const QUIET: u32 = 0;
pub(crate) const ACTIVE_KL: u32 = 1;
pub(crate) const ACTIVE_LK: u32 = 2;
pub(crate) const PEND_KL_F: u32 = 3;
pub(crate) const PEND_KL_N: u32 = 4;
pub(crate) const PEND_LK_F: u32 = 5;
pub(crate) const PEND_LK_N: u32 = 6;
pub(crate) const CLR_KL: u32 = 7;
pub(crate) const CLR_LK: u32 = 8;
const STATES: u32 = 9;

/// The monitor's own events after the detections, in this order: `Ca_klF`, `Ca_klN`,
/// `Ca_lkF`, `Ca_lkN`, `Clr_kl`, `Clr_lk`.
pub(super) const PENDING: usize = 6;

/// Bits of [`Monitor::table`].
const ALARM: u8 = 1;
const K_SEES_L_IN_FRONT: u8 = 2;
const L_SEES_K_IN_FRONT: u8 = 4;

/// What one of the monitor's events is.
#[derive(Clone, Copy, Debug)]
enum Kind {
    /// A detection of `follower` in the region of this index.
    Detection { follower: usize, region: usize },
    /// The pending event of this index into [`PENDING`]'s order.
    Pending(usize),
}

/// The geometry monitor of one pair.
pub(super) struct Monitor {
    name: String,
    k: usize,
    l: usize,
    /// The component indices of every pair's monitor (any pending event blocks detections).
    monitors: Vec<usize>,
    events: Vec<Event>,
    kinds: Vec<Kind>,
    /// Per region pair `rk * regions + rl`: [`ALARM`], [`K_SEES_L_IN_FRONT`],
    /// [`L_SEES_K_IN_FRONT`].
    table: Vec<u8>,
    regions: usize,
    /// The region index of every plant state ([`RefinedLayout::region_table`]).
    region_of: Vec<u32>,
}

/// The initial status of the pair's monitor at regions `(rk, rl)`.
pub(super) fn initial(g: &Geometry, k: usize, rk: Region, l: usize, rl: Region) -> u32 {
    if !g.is_alarm(k, rk, l, rl) {
        QUIET
    } else if g.in_front(k, rk, l, rl) {
        PEND_KL_F
    } else {
        PEND_KL_N
    }
}

/// The index into [`PENDING`] of the event pending in `status`.
fn pending(status: u32) -> Option<usize> {
    match status {
        PEND_KL_F..=CLR_LK => Some((status - PEND_KL_F) as usize),
        _ => None,
    }
}

/// The name of pending event `e` of pair `(k, l)`.
pub(super) fn pending_name(names: &Names, k: usize, l: usize, e: usize) -> String {
    match e {
        0 => names.alarm(k, l, true),
        1 => names.alarm(k, l, false),
        2 => names.alarm(l, k, true),
        3 => names.alarm(l, k, false),
        4 => names.clear(k, l),
        _ => names.clear(l, k),
    }
}

/// A printable status: `quiet`, `alarm at K`, `pending Ca_12F`.
pub(super) fn describe(status: u32, k: usize, l: usize, name: impl Fn(usize) -> String) -> String {
    match status {
        QUIET => "quiet".into(),
        ACTIVE_KL => format!("alarm at {}", k + 1),
        ACTIVE_LK => format!("alarm at {}", l + 1),
        s => format!("pending {}", name(pending(s).expect("a pending status"))),
    }
}

impl Monitor {
    /// The monitor of pair `(k, l)`; `monitors` are the component indices of all monitors.
    pub(super) fn new(
        g: &Geometry,
        names: &Names,
        (k, l): (usize, usize),
        monitors: Vec<usize>,
    ) -> Self {
        let p = g.partition();
        let n = g.followers();
        let mut events = Vec::new();
        let mut kinds = Vec::new();
        for follower in 0..n {
            for r in p.regions() {
                events.push(Event::uncontrollable(names.detection(follower, r)));
                kinds.push(Kind::Detection {
                    follower,
                    region: p.index(r),
                });
            }
        }
        for e in 0..PENDING {
            events.push(Event::uncontrollable(pending_name(names, k, l, e)));
            kinds.push(Kind::Pending(e));
        }
        let regions = p.num_regions();
        let mut table = vec![0u8; regions * regions];
        for rk in p.regions() {
            for rl in p.regions() {
                let mut bits = 0;
                if g.is_alarm(k, rk, l, rl) {
                    bits |= ALARM;
                }
                if g.in_front(k, rk, l, rl) {
                    bits |= K_SEES_L_IN_FRONT;
                }
                if g.in_front(l, rl, k, rk) {
                    bits |= L_SEES_K_IN_FRONT;
                }
                table[p.index(rk) * regions + p.index(rl)] = bits;
            }
        }
        Self {
            name: format!("monitor{}{}", k + 1, l + 1),
            k,
            l,
            monitors,
            events,
            kinds,
            table,
            regions,
            region_of: RefinedLayout { n, k }.region_table(p),
        }
    }

    /// The region index of follower `f` in the tuple `global`.
    fn region(&self, global: &[u32], f: usize) -> usize {
        self.region_of[global[f] as usize] as usize
    }

    /// The status after a detection of `m` (in `{k, l}`) that leaves the pair in regions
    /// `(rk, rl)`, from `status` (not pending).
    fn after_detection(&self, status: u32, m: usize, rk: usize, rl: usize) -> u32 {
        let bits = self.table[rk * self.regions + rl];
        let alarm = bits & ALARM != 0;
        match status {
            QUIET if alarm => {
                // The other follower handles the alarm.
                if m == self.l {
                    if bits & K_SEES_L_IN_FRONT != 0 {
                        PEND_KL_F
                    } else {
                        PEND_KL_N
                    }
                } else if bits & L_SEES_K_IN_FRONT != 0 {
                    PEND_LK_F
                } else {
                    PEND_LK_N
                }
            }
            ACTIVE_KL if !alarm => CLR_KL,
            ACTIVE_LK if !alarm => CLR_LK,
            s => s,
        }
    }

    /// The status after the pending event `e` occurs in `status`, `None` when `e` is not the
    /// one pending.
    fn after_pending(status: u32, e: usize) -> Option<u32> {
        (pending(status) == Some(e)).then_some(match status {
            PEND_KL_F | PEND_KL_N => ACTIVE_KL,
            PEND_LK_F | PEND_LK_N => ACTIVE_LK,
            _ => QUIET,
        })
    }
}

impl Component for Monitor {
    fn name(&self) -> &str {
        &self.name
    }

    fn num_states(&self) -> u32 {
        STATES
    }

    fn initial(&self) -> Vec<u32> {
        vec![QUIET]
    }

    fn events(&self) -> Vec<Event> {
        self.events.clone()
    }

    fn state_label(&self, own: u32) -> String {
        describe(own, self.k, self.l, |e| format!("#{e}"))
    }

    fn step(&self, own: u32, global: &[u32], event: usize, out: &mut Vec<u32>) {
        out.extend(self.step_single(own, global, event));
    }

    fn single(&self) -> bool {
        true
    }

    /// A pending monitor refuses every detection and enables only its pending event.
    fn may_enable(&self, own: u32, event: usize) -> bool {
        match self.kinds[event] {
            Kind::Detection { .. } => pending(own).is_none(),
            Kind::Pending(e) => pending(own) == Some(e),
        }
    }

    fn step_single(&self, own: u32, global: &[u32], event: usize) -> Option<u32> {
        match self.kinds[event] {
            Kind::Detection { follower, region } => {
                if self.monitors.iter().any(|&c| pending(global[c]).is_some()) {
                    return None; // urgent: an alarm or Clr goes first
                }
                if follower != self.k && follower != self.l {
                    return Some(own);
                }
                let new = |f: usize| {
                    if f == follower {
                        region
                    } else {
                        self.region(global, f)
                    }
                };
                Some(self.after_detection(own, follower, new(self.k), new(self.l)))
            }
            Kind::Pending(e) => Self::after_pending(own, e),
        }
    }

    fn predecessors(&self, own: u32, global: &[u32], event: usize, out: &mut Vec<u32>) {
        match self.kinds[event] {
            Kind::Detection { follower, .. } => {
                if follower != self.k && follower != self.l {
                    out.push(own);
                    return;
                }
                // `global` is after the detection: it holds the pair's new regions.
                let (rk, rl) = (self.region(global, self.k), self.region(global, self.l));
                out.extend((0..STATES).filter(|&q| {
                    pending(q).is_none() && self.after_detection(q, follower, rk, rl) == own
                }));
            }
            Kind::Pending(e) => {
                out.extend((0..STATES).filter(|&q| Self::after_pending(q, e) == Some(own)))
            }
        }
    }
}
