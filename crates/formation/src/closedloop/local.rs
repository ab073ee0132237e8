//! The corrected design's decentralized closed loop (obligation 5): the local supervisor
//! `P_k(K_C')` of each side of each pair ([`LocalSupervisor`], a [`checker::Component`]) decides
//! the commands instead of `K_C'`. Its state is the other follower's region as it knows it
//! (from the other's move commands, when it observes them) and whether it has seen an alarm of
//! the pair; its own follower's region and crossing it reads from its own plant. The rule is
//! [`LocalState::step`], shown equal to the projection of `K_C'` by
//! [`crate::split::direct_test`].
//!
//! The local supervisors' states do not fit the composition's 64-bit state beside the rest for
//! three followers, so [`Decentralized`] keeps them in words of their own (one, or two for four
//! followers on 24 regions): a state is the closed loop's (with `K_C'` leaving the commands
//! alone) and the local supervisors' tuple, and every transition of the closed loop is kept when
//! each local supervisor observing it allows it.

use std::sync::Arc;

use checker::lockstep::Stepped;
use checker::{Component, Model, Packed};
use des::Event;

use super::ClosedLoop;
use crate::corrected::Plan;
use crate::error::FormationError;
use crate::geometry::Geometry;
use crate::models::{Mode, RefinedLayout};
use crate::partition::{Direction, Partition};
use crate::split::{LocalState, PairAlphabet, PairEvent, Sharing};

/// The decentralized closed loop that obligation 5 flies against the centralized one. For the
/// corrected design a state is the closed loop's state (its `K_C'` components leave commands
/// alone) and the packed states of the local supervisors (two per pair, in pair order); for a
/// design whose local supervisors are automata of the closed loop itself (the paper's
/// `P_k(A_C)`, [`Decentralized::of_closed_loop`]) there are no local supervisors beside it and
/// the second word is 0.
///
/// The local supervisors' states are digits of radix `2 n` (`n` regions) packed into `Y`: as
/// many digits in a word as fit, no digit across two words, so `u64` for up to three followers
/// and `Wide<2>` for four on a partition of 24 regions (`models/four_fine.toml`).
pub struct Decentralized<S: Packed = u64, Y: Packed = u64> {
    inner: ClosedLoop<S>,
    locals: Vec<LocalSupervisor>,
    /// Per local supervisor: the closed loop's label -> its own event index.
    observes: Vec<Vec<Option<usize>>>,
    radix: u64,
    /// The weight of each digit position within a word: `radix^i`, as many as fit a word.
    weights: Vec<u64>,
    initial: Vec<(S, Y)>,
}

/// The weights `radix^i` of the digit positions of one 64-bit word, as many as fit: positions
/// `0..k` fit when `radix^k <= 2^64` (the largest value, `radix^k - 1`, is a `u64`).
fn weights(radix: u64) -> Vec<u64> {
    let radix = u128::from(radix.max(2));
    let (mut w, mut cur) = (Vec::new(), 1u128);
    while cur * radix <= 1u128 << 64 {
        w.push(cur as u64);
        cur *= radix;
    }
    w
}

/// The radix of a local supervisor's state on partition `p`: the other follower's region as it
/// knows it, times whether it has seen an alarm (`2 * region + seen`).
pub(crate) fn radix(p: &Partition) -> u64 {
    2 * p.num_regions() as u64
}

/// Whether `locals` digits of radix `radix` fit the words of `Y`.
pub(crate) fn locals_fit<Y: Packed>(locals: usize, radix: u64) -> bool {
    locals <= weights(radix).len() * Y::WORDS
}

impl<S: Packed, Y: Packed> Decentralized<S, Y> {
    /// The local supervisors of every pair of `inner` (built with every pair corrected and
    /// `decides` off), observing what `sharing` gives them.
    pub(crate) fn new(
        inner: ClosedLoop<S>,
        sharing: &dyn Fn(&PairAlphabet) -> Sharing,
    ) -> Result<Self, FormationError> {
        let p = *inner.geometry.partition();
        let mut locals = Vec::new();
        for (pair, sup) in inner.pairs.iter().zip(&inner.supervisors) {
            let super::PairSupervisor::Corrected(plan) = sup else {
                return Err(FormationError::Parameter(
                    "the local supervisors are those of the corrected design".into(),
                ));
            };
            let (k, l) = pair.0;
            let alphabet = PairAlphabet::new(&inner.names, k, l, &p);
            let sharing = sharing(&alphabet);
            for side in 0..2 {
                locals.push(LocalSupervisor::new(
                    &inner.geometry,
                    (k, l),
                    side,
                    plan.clone(),
                    &alphabet,
                    &sharing,
                ));
            }
        }
        let alphabet = inner.alphabet();
        let observes = locals
            .iter()
            .map(|loc| {
                let mut map = vec![None; alphabet.len()];
                for (i, e) in loc.events.iter().enumerate() {
                    if let Some(g) = alphabet.get(&e.name) {
                        map[g.index()] = Some(i);
                    }
                }
                map
            })
            .collect();
        let radix = radix(&p);
        if !locals_fit::<Y>(locals.len(), radix) {
            return Err(FormationError::Parameter(format!(
                "the {} local supervisors' states do not fit in {} bits",
                locals.len(),
                64 * Y::WORDS
            )));
        }
        let mut me = Self {
            inner,
            locals,
            observes,
            radix,
            weights: weights(radix),
            initial: Vec::new(),
        };
        me.initial = me
            .inner
            .initial
            .iter()
            .zip(me.inner.initial_states())
            .map(|(regions, &x)| {
                // Each tracks the other's region (times 2: no alarm seen).
                let y: Vec<u32> = me
                    .inner
                    .pairs
                    .iter()
                    .flat_map(|&((k, l), _, _)| [regions[l], regions[k]])
                    .map(|r| 2 * p.index(r) as u32)
                    .collect();
                (x, me.encode(&y))
            })
            .collect();
        Ok(me)
    }

    /// A closed loop whose collision supervisors are already the local ones (built with
    /// [`super::PairSupervisor::Decentralized`]), as a decentralized closed loop with no local
    /// supervisors beside it.
    pub fn of_closed_loop(inner: ClosedLoop<S>) -> Self {
        let initial = inner
            .initial_states()
            .iter()
            .map(|&x| (x, Y::default()))
            .collect();
        Self {
            inner,
            locals: Vec::new(),
            observes: Vec::new(),
            radix: 1,
            weights: vec![1],
            initial,
        }
    }

    /// The closed loop the local supervisors fly.
    pub fn closed_loop(&self) -> &ClosedLoop<S> {
        &self.inner
    }

    /// The initial states, one per initial tuple of the closed loop, in its order.
    pub fn initial_states(&self) -> &[(S, Y)] {
        &self.initial
    }

    /// The successors of `state` as (label, state) pairs: the closed loop's transitions that
    /// every local supervisor observing them allows, with the local supervisors' next states
    /// (what obligation 5's lockstep explores and its certificate is checked against).
    pub fn step(&self, (x, yv): (S, Y), out: &mut Vec<(u32, (S, Y))>) {
        let mut next = Vec::new();
        self.inner.step(x, &mut next);
        if self.locals.is_empty() {
            out.extend(next.into_iter().map(|(label, x2)| (label, (x2, yv))));
            return;
        }
        let before = self.inner.composition.decode(x);
        let mut y = Vec::new();
        self.decode(yv, &mut y);
        let mut y2 = Vec::with_capacity(y.len());
        let mut buf = Vec::new();
        'transitions: for (label, x2) in next {
            y2.clear();
            y2.extend_from_slice(&y);
            for (i, loc) in self.locals.iter().enumerate() {
                let Some(le) = self.observes[i][label as usize] else {
                    continue;
                };
                buf.clear();
                loc.step(y[i], &before, le, &mut buf);
                match buf.first() {
                    Some(&q) => y2[i] = q,
                    None => continue 'transitions,
                }
            }
            out.push((label, (x2, self.encode(&y2))));
        }
    }

    /// Whether `state` is marked (its closed-loop state is in the formation).
    pub fn marked(&self, (x, _): (S, Y)) -> bool {
        self.inner.in_formation(x)
    }

    /// The state's name: the closed loop's, then each local supervisor's.
    pub fn describe(&self, (x, yv): (S, Y)) -> String {
        let mut text = self.inner.describe(x);
        let mut y = Vec::new();
        self.decode(yv, &mut y);
        let p = self.inner.geometry.partition();
        for (loc, &own) in self.locals.iter().zip(&y) {
            text.push_str(&format!(", {} {}", loc.name, describe(p, own)));
        }
        text
    }

    fn encode(&self, y: &[u32]) -> Y {
        pack(y, &self.weights)
    }

    fn decode(&self, v: Y, y: &mut Vec<u32>) {
        unpack(v, self.locals.len(), self.radix, &self.weights, y);
    }
}

/// Digits packed into `Y`: digit `i` in word `i / k` at position `i % k` (`k` = the number of
/// `weights`, the digits to a word), so with one word it is `sum y_i radix^i`.
fn pack<Y: Packed>(y: &[u32], weights: &[u64]) -> Y {
    let k = weights.len();
    let mut v = Y::default();
    for (i, &d) in y.iter().enumerate() {
        v.add(i / k, u64::from(d) * weights[i % k]);
    }
    v
}

/// The `n` digits of radix `radix` that [`pack`] packed into `v`, into `y`.
fn unpack<Y: Packed>(v: Y, n: usize, radix: u64, weights: &[u64], y: &mut Vec<u32>) {
    let k = weights.len();
    y.clear();
    y.extend((0..n).map(|i| (v.word(i / k) / weights[i % k] % radix) as u32));
}

impl<S: Packed, Y: Packed> Stepped for Decentralized<S, Y> {
    type State = (S, Y);

    fn initial(&self, out: &mut Vec<(S, Y)>) {
        out.extend_from_slice(&self.initial);
    }

    fn step(&self, state: (S, Y), out: &mut Vec<(u32, (S, Y))>) {
        Decentralized::step(self, state, out);
    }

    fn marked(&self, state: (S, Y)) -> bool {
        Decentralized::marked(self, state)
    }

    fn label(&self, label: u32) -> String {
        self.inner.label_name(label)
    }
}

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
        out.extend(self.step_single(own, global, event));
    }

    fn single(&self) -> bool {
        true
    }

    fn step_single(&self, own: u32, global: &[u32], event: usize) -> Option<u32> {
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
        state
            .step(self.side, self.kinds[event], permits, destination)
            .map(|s| 2 * s.other as u32 + u32::from(s.seen))
    }
}

#[cfg(test)]
mod tests {
    use checker::Wide;
    use proptest::prelude::*;

    use super::*;

    proptest! {
        /// Twelve digits of radix 48 (four followers' local supervisors on 24 regions) fill a
        /// word with eleven and spill the twelfth into the second: they come back unchanged,
        /// and the first eleven alone pack as `sum y_i 48^i` in one word.
        #[test]
        fn local_states_pack_into_words_and_back(y in prop::collection::vec(0u32..48, 12)) {
            let w = weights(48);
            prop_assert_eq!(w.len(), 11);
            let v: Wide<2> = pack(&y, &w);
            prop_assert_eq!(v.0[1], u64::from(y[11]));
            let mut back = Vec::new();
            unpack(v, 12, 48, &w, &mut back);
            prop_assert_eq!(&back, &y);
            let one: u64 = pack(&y[..11], &w);
            let sum = y[..11].iter().rev().fold(0u64, |a, &d| a * 48 + u64::from(d));
            prop_assert_eq!(one, sum);
            prop_assert_eq!(one, v.0[0]);
        }
    }
}
