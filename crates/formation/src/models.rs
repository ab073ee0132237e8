//! The paper's automata (sections III and IV), as DESIGN.md section 4 reconstructs them, for
//! `N` followers: event names, the abstract plants `A_k`, the refined plants `G_k`, the
//! reaching-and-keeping modules `K_Fk` and the collision-avoidance supervisor `K_C` of one pair.
//!
//! ## Events (1-based follower numbers)
//! - commands `Cr+_k`, `Cr-_k`, `Ct+_k`, `Ct-_k` and `C0_k` (controllable);
//! - detections `d_k(i,j)`: follower `k` entered region `R_ij` (uncontrollable);
//! - for every pair, handler `h` and other `o`: alarms `Ca_hoF` / `Ca_hoN` ("`o` entered the
//!   alarm zone of `h`", in front / not in front; uncontrollable), `Clr_ho` (the alarm is removed;
//!   ours, the paper has none; uncontrollable), the release `R_ho` (`h` releases `o`;
//!   controllable) and the stop request (`h` stops `o`; controllable), called `Stop_o` for two
//!   followers as in the paper and `Stop_ho` for more.
//!
//! `E_k` is the follower's own commands and detections plus the events of every pair that
//! involves `k` (the paper's `Ex` for two followers, with `Clr_12`, `Clr_21` added).
//!
//! ## Choices where the paper is silent (see also `SOUNDNESS.md`)
//! - `A_k` marks `R_k` (a follower between crossings); supervisors mark every state.
//! - `K_Fk` accepts every uncontrollable event in every state (the paper's argument for its
//!   controllability: it "does not disable any uncontrollable event"): detections update whether
//!   the follower is in ring 1; any alarm of a pair involving `k` frees it until a release of `k`
//!   or by `k`.
//! - `K_C` likewise accepts every uncontrollable event in every state; alarms and `Clr` events
//!   that its branch does not use are self-loops (never reachable in the refined closed loop,
//!   where the monitor raises at most one alarm per pair until its `Clr`). While a branch runs,
//!   both followers may hover (`C0`), the held one may do nothing else.

use des::{Alphabet, Automaton, AutomatonBuilder, Event, EventId, StateId};

use crate::partition::{Direction, Partition, Region};

/// Event names of a team of `n` followers.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Names {
    n: usize,
}

impl Names {
    /// The names for `n` followers.
    pub fn new(n: usize) -> Self {
        Self { n }
    }

    /// The number of followers.
    pub fn followers(&self) -> usize {
        self.n
    }

    /// `Cr+_k`, `Cr-_k`, `Ct+_k`, `Ct-_k` (0-based `k` in, 1-based name out).
    pub fn command(&self, k: usize, dir: Direction) -> String {
        format!("{}_{}", dir.command(), k + 1)
    }

    /// `C0_k`.
    pub fn hover(&self, k: usize) -> String {
        format!("C0_{}", k + 1)
    }

    /// `d_k(i,j)`.
    pub fn detection(&self, k: usize, r: Region) -> String {
        format!("d_{}({},{})", k + 1, r.ring, r.sector)
    }

    /// `Ca_hoF` or `Ca_hoN`.
    pub fn alarm(&self, h: usize, o: usize, front: bool) -> String {
        format!("Ca_{}{}{}", h + 1, o + 1, if front { 'F' } else { 'N' })
    }

    /// `Clr_ho`.
    pub fn clear(&self, h: usize, o: usize) -> String {
        format!("Clr_{}{}", h + 1, o + 1)
    }

    /// The request of `h` that `o` stop: `Stop_o` (two followers) or `Stop_ho`.
    pub fn stop(&self, h: usize, o: usize) -> String {
        if self.n == 2 {
            format!("Stop_{}", o + 1)
        } else {
            format!("Stop_{}{}", h + 1, o + 1)
        }
    }

    /// `R_ho`: `h` releases `o`.
    pub fn release(&self, h: usize, o: usize) -> String {
        format!("R_{}{}", h + 1, o + 1)
    }

    /// The events of the pair `{k, l}` (both orders), with their flags.
    pub fn pair_events(&self, k: usize, l: usize) -> Vec<Event> {
        let mut v = Vec::new();
        for (h, o) in [(k, l), (l, k)] {
            v.push(Event::uncontrollable(self.alarm(h, o, true)));
            v.push(Event::uncontrollable(self.alarm(h, o, false)));
        }
        for (h, o) in [(k, l), (l, k)] {
            v.push(Event::controllable(self.stop(h, o)));
        }
        for (h, o) in [(k, l), (l, k)] {
            v.push(Event::controllable(self.release(h, o)));
        }
        for (h, o) in [(k, l), (l, k)] {
            v.push(Event::uncontrollable(self.clear(h, o)));
        }
        v
    }

    /// Follower `k`'s own events: commands, `C0_k`, detections.
    pub fn own_events(&self, k: usize, p: &Partition) -> Vec<Event> {
        let mut v: Vec<Event> = Direction::ALL
            .iter()
            .map(|&d| Event::controllable(self.command(k, d)))
            .collect();
        v.push(Event::controllable(self.hover(k)));
        v.extend(
            p.regions()
                .map(|r| Event::uncontrollable(self.detection(k, r))),
        );
        v
    }

    /// `E_k`: own events and the events of every pair involving `k`.
    pub fn local_events(&self, k: usize, p: &Partition) -> Vec<Event> {
        let mut v = self.own_events(k, p);
        for l in (0..self.n).filter(|&l| l != k) {
            v.extend(self.pair_events(k.min(l), k.max(l)));
        }
        v
    }
}

fn id(a: &Alphabet, name: &str) -> EventId {
    a.get(name).expect("event of the alphabet built above")
}

/// The paper's abstract plant `A_k` (section III): states `R_k` (initial, marked) and `O_k`;
/// commands go `R_k -> O_k`, detections `O_k -> R_k`, `C0_k` self-loops on `R_k`, and every
/// pair event of `E_k` self-loops on both.
pub fn abstract_plant(names: &Names, k: usize, p: &Partition) -> Automaton {
    let alphabet = Alphabet::from_events(names.local_events(k, p));
    let mut b = AutomatonBuilder::new(format!("A_{}", k + 1), alphabet.clone());
    let r = b.add_state(Some(format!("R_{}", k + 1)));
    let o = b.add_state(Some(format!("O_{}", k + 1)));
    b.add_initial(r);
    b.set_marked(r, true);
    for d in Direction::ALL {
        b.add_transition(r, id(&alphabet, &names.command(k, d)), o);
    }
    b.add_transition(r, id(&alphabet, &names.hover(k)), r);
    for reg in p.regions() {
        b.add_transition(o, id(&alphabet, &names.detection(k, reg)), r);
    }
    for l in (0..names.followers()).filter(|&l| l != k) {
        for e in names.pair_events(k.min(l), k.max(l)) {
            let e = id(&alphabet, &e.name);
            b.add_transition(r, e, r);
            b.add_transition(o, e, o);
        }
    }
    b.build()
}

/// The mode of a refined plant `G_k`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Mode {
    /// Between crossings (the paper's `R_k`).
    Idle,
    /// Crossing towards the neighbour in this direction (the paper's `O_k`).
    Moving(Direction),
    /// Hovering on request of the followers in this bit set (bit `h` for follower `h`).
    Held(u8),
}

/// The layout of the refined plant's states: `index = region * modes + mode`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RefinedLayout {
    /// The number of followers.
    pub n: usize,
    /// The follower.
    pub k: usize,
}

impl RefinedLayout {
    /// Modes per region: idle, four moving, one held per nonempty set of other followers.
    pub fn modes(&self) -> usize {
        5 + (1usize << (self.n - 1)) - 1
    }

    /// The bit of follower `h` (not `k`) in a held set, compacted to `n - 1` bits.
    fn bit(&self, h: usize) -> u8 {
        let i = if h < self.k { h } else { h - 1 };
        1 << i
    }

    /// The mode number of `m`.
    pub fn mode_index(&self, m: Mode) -> usize {
        match m {
            Mode::Idle => 0,
            Mode::Moving(d) => 1 + d.index(),
            Mode::Held(set) => 4 + set as usize,
        }
    }

    /// The mode of number `i`.
    pub fn mode(&self, i: usize) -> Mode {
        match i {
            0 => Mode::Idle,
            1..=4 => Mode::Moving(Direction::ALL[i - 1]),
            _ => Mode::Held((i - 4) as u8),
        }
    }

    /// The state number of `(region, mode)`.
    pub fn state(&self, p: &Partition, r: Region, m: Mode) -> usize {
        p.index(r) * self.modes() + self.mode_index(m)
    }

    /// The region and mode of state number `s`.
    pub fn decode(&self, p: &Partition, s: usize) -> (Region, Mode) {
        (p.region(self.region_index(s)), self.mode(s % self.modes()))
    }

    /// The partition index of state `s`'s region ([`Partition::index`]), without the mode.
    pub fn region_index(&self, s: usize) -> usize {
        s / self.modes()
    }

    /// [`RefinedLayout::region_index`] of every state of the plant on `p`, by state: what the
    /// closed loop's collision invariant and geometry monitors read for each state, one load
    /// instead of a division by [`RefinedLayout::modes`] (the same for every follower `k`).
    pub fn region_table(&self, p: &Partition) -> Vec<u32> {
        let modes = self.modes();
        (0..p.num_regions() * modes)
            .map(|s| (s / modes) as u32)
            .collect()
    }
}

/// A printable name of a mode: `idle`, `Cr-` (moving), `held`.
pub fn mode_name(m: Mode) -> String {
    match m {
        Mode::Idle => "idle".into(),
        Mode::Moving(d) => format!("moving {}", d.command()),
        Mode::Held(_) => "held".into(),
    }
}

/// The refined plant `G_k` (DESIGN.md section 4): state `(region, mode)`; `Idle --C_dir-->
/// Moving(dir)` where the neighbour exists; `Moving(dir) --d_k(neighbour)--> Idle`; `C0_k`
/// self-loops on `Idle` and `Held`; the stop request of any other follower `h` takes `Idle` or
/// `Moving` (or `Held` by others) to `Held` in the same region (the pending crossing is
/// cancelled); `h`'s release removes `h` from the holders, and the last release returns to `Idle`.
///
/// Initial states: `(r, Idle)` for every `r` in `initial`. All `(region in ring 1, Idle or Held)`
/// states are marked.
pub fn refined_plant(names: &Names, k: usize, p: &Partition, initial: &[Region]) -> Automaton {
    let n = names.followers();
    let lay = RefinedLayout { n, k };
    let mut events = names.own_events(k, p);
    for h in (0..n).filter(|&h| h != k) {
        events.push(Event::controllable(names.stop(h, k)));
        events.push(Event::controllable(names.release(h, k)));
    }
    let alphabet = Alphabet::from_events(events);
    let mut b = AutomatonBuilder::new(format!("G_{}", k + 1), alphabet.clone());
    let total = p.num_regions() * lay.modes();
    b.add_states(total);
    for s in 0..total {
        let (r, m) = lay.decode(p, s);
        let q = StateId::new(s);
        b.set_state_name(q, Some(format!("{} {}", r, mode_name(m))));
        if r.is_first_circle() && !matches!(m, Mode::Moving(_)) {
            b.set_marked(q, true);
        }
        let at = |m: Mode| StateId::new(lay.state(p, r, m));
        match m {
            Mode::Idle => {
                for (d, _) in p.neighbours(r) {
                    b.add_transition(q, id(&alphabet, &names.command(k, d)), at(Mode::Moving(d)));
                }
                b.add_transition(q, id(&alphabet, &names.hover(k)), q);
            }
            Mode::Moving(d) => {
                // Moving towards a missing neighbour is unreachable: no transition.
                if let Some(to) = p.neighbour(r, d) {
                    let target = StateId::new(lay.state(p, to, Mode::Idle));
                    b.add_transition(q, id(&alphabet, &names.detection(k, to)), target);
                }
            }
            Mode::Held(_) => b.add_transition(q, id(&alphabet, &names.hover(k)), q),
        }
        for h in (0..n).filter(|&h| h != k) {
            let bit = lay.bit(h);
            let set = match m {
                Mode::Held(set) => set,
                _ => 0,
            };
            if set & bit == 0 {
                b.add_transition(
                    q,
                    id(&alphabet, &names.stop(h, k)),
                    at(Mode::Held(set | bit)),
                );
            } else {
                let rest = set & !bit;
                let next = if rest == 0 {
                    Mode::Idle
                } else {
                    Mode::Held(rest)
                };
                b.add_transition(q, id(&alphabet, &names.release(h, k)), at(next));
            }
        }
    }
    for &r in initial {
        b.add_initial(StateId::new(lay.state(p, r, Mode::Idle)));
    }
    b.build()
}

/// The states of `K_Fk` ([`reach_keep`]), in state-number order.
pub const KF_STATES: [&str; 5] = ["out", "wait", "in", "free-out", "free-in"];

/// The paper's reaching-and-keeping module `K_Fk` (section IV-A) over `E_k`: outside ring 1 it
/// enables `Cr-_k` (state `out`) and waits for the detection (`wait`); a detection in ring 1
/// (`D_Mk`) leads to `in`, where only `C0_k` is enabled. Any alarm of a pair involving `k` frees
/// it (`free-out` / `free-in`, every event of `E_k` allowed, detections still tracked) until a
/// release of or by `k`, then it resumes. `start_in_ring1` picks the initial state. All states
/// are marked.
pub fn reach_keep(names: &Names, k: usize, p: &Partition, start_in_ring1: bool) -> Automaton {
    let alphabet = Alphabet::from_events(names.local_events(k, p));
    let mut b = AutomatonBuilder::new(format!("K_F{}", k + 1), alphabet.clone());
    let [out, wait, inn, free_out, free_in] = KF_STATES.map(|s| b.add_state(Some(s.to_string())));
    for q in [out, wait, inn, free_out, free_in] {
        b.set_marked(q, true);
    }
    b.add_initial(if start_in_ring1 { inn } else { out });
    let e = |name: &str| id(&alphabet, name);
    b.add_transition(out, e(&names.command(k, Direction::RadialIn)), wait);
    b.add_transition(inn, e(&names.hover(k)), inn);
    for r in p.regions() {
        let d = e(&names.detection(k, r));
        let (normal, free) = if r.is_first_circle() {
            (inn, free_in)
        } else {
            (out, free_out)
        };
        for q in [out, wait, inn] {
            b.add_transition(q, d, normal);
        }
        for q in [free_out, free_in] {
            b.add_transition(q, d, free);
        }
    }
    for q in [free_out, free_in] {
        for d in Direction::ALL {
            b.add_transition(q, e(&names.command(k, d)), q);
        }
        b.add_transition(q, e(&names.hover(k)), q);
    }
    for l in (0..names.followers()).filter(|&l| l != k) {
        for (h, o) in [(k, l), (l, k)] {
            for front in [true, false] {
                let a = e(&names.alarm(h, o, front));
                b.add_transition(out, a, free_out);
                b.add_transition(wait, a, free_out);
                b.add_transition(inn, a, free_in);
                b.add_transition(free_out, a, free_out);
                b.add_transition(free_in, a, free_in);
            }
            let c = e(&names.clear(h, o));
            for q in [out, wait, inn, free_out, free_in] {
                b.add_transition(q, c, q);
            }
            for q in [free_out, free_in] {
                b.add_transition(q, e(&names.stop(h, o)), q);
            }
            let rel = e(&names.release(h, o));
            b.add_transition(free_out, rel, out);
            b.add_transition(free_in, rel, inn);
        }
    }
    b.build()
}

/// The paper's collision-avoidance specification `K_C` (section IV-B) for the pair `{k, l}`,
/// over the own events of both and the pair's events (for two followers: `E_1 ∪ E_2`).
///
/// State `normal`: both followers' commands and detections interleave freely. On `Ca_klF` the
/// handler `k` requests `Stop` of `l` (state `k.stop-F`), then turns anticlockwise (`Ct+_k`)
/// after every detection (`k.turn`, `k.turn-wait`) until `Clr_kl`, then releases `l` (`k.release`,
/// `R_kl`). On `Ca_klN` it keeps approaching (`Cr-_k`, states `k.approach`, `k.approach-wait`)
/// instead. A detection of `k` in ring 1 during avoidance leads to `k.ring1`, where `k` keeps
/// `C0_k`. The `Ca_lk*` branch mirrors it. All states are marked.
pub fn paper_collision_avoidance(names: &Names, k: usize, l: usize, p: &Partition) -> Automaton {
    let mut events = names.own_events(k, p);
    events.extend(names.own_events(l, p));
    events.extend(names.pair_events(k, l));
    let alphabet = Alphabet::from_events(events);
    let mut b = AutomatonBuilder::new(format!("K_C{}{}", k + 1, l + 1), alphabet.clone());
    let e = |name: &str| id(&alphabet, name);
    let normal = b.add_state(Some("normal".into()));
    b.add_initial(normal);
    b.set_marked(normal, true);
    // Uncontrollable events accepted everywhere unless a transition below says otherwise.
    let uncontrollable: Vec<EventId> = alphabet
        .ids()
        .filter(|&x| !alphabet.is_controllable(x))
        .collect();
    let mut states = vec![normal];
    let mut moves: Vec<(StateId, EventId, StateId)> = Vec::new();
    for d in Direction::ALL {
        for f in [k, l] {
            moves.push((normal, e(&names.command(f, d)), normal));
        }
    }
    for f in [k, l] {
        moves.push((normal, e(&names.hover(f)), normal));
    }
    for (h, o) in [(k, l), (l, k)] {
        let tag = h + 1;
        let mut st = |b: &mut AutomatonBuilder, s: &str| {
            let q = b.add_state(Some(format!("{tag}.{s}")));
            b.set_marked(q, true);
            states.push(q);
            q
        };
        let stop_f = st(&mut b, "stop-F");
        let stop_n = st(&mut b, "stop-N");
        let turn = st(&mut b, "turn");
        let turn_wait = st(&mut b, "turn-wait");
        let approach = st(&mut b, "approach");
        let approach_wait = st(&mut b, "approach-wait");
        let ring1 = st(&mut b, "ring1");
        let release = st(&mut b, "release");
        moves.push((normal, e(&names.alarm(h, o, true)), stop_f));
        moves.push((normal, e(&names.alarm(h, o, false)), stop_n));
        let stop = e(&names.stop(h, o));
        moves.push((stop_f, stop, turn));
        moves.push((stop_n, stop, approach));
        moves.push((
            turn,
            e(&names.command(h, Direction::AngularPlus)),
            turn_wait,
        ));
        moves.push((
            approach,
            e(&names.command(h, Direction::RadialIn)),
            approach_wait,
        ));
        for r in p.regions() {
            let d = e(&names.detection(h, r));
            for (from, back) in [
                (turn, turn),
                (turn_wait, turn),
                (approach, approach),
                (approach_wait, approach),
            ] {
                moves.push((from, d, if r.is_first_circle() { ring1 } else { back }));
            }
        }
        let clr = e(&names.clear(h, o));
        for q in [turn, turn_wait, approach, approach_wait, ring1] {
            moves.push((q, clr, release));
        }
        moves.push((release, e(&names.release(h, o)), normal));
        // Both may hover in every avoidance state.
        for q in [
            stop_f,
            stop_n,
            turn,
            turn_wait,
            approach,
            approach_wait,
            ring1,
            release,
        ] {
            for f in [k, l] {
                moves.push((q, e(&names.hover(f)), q));
            }
        }
    }
    // Self-loops for every uncontrollable event a state does not already handle (a set of the
    // handled pairs: a scan of the moves for each made this the slowest part of the build).
    let handled: rustc_hash::FxHashSet<(StateId, EventId)> =
        moves.iter().map(|&(s, x, _)| (s, x)).collect();
    for &q in &states {
        for &u in &uncontrollable {
            if !handled.contains(&(q, u)) {
                moves.push((q, u, q));
            }
        }
    }
    for (s, x, t) in moves {
        b.add_transition(s, x, t);
    }
    b.build()
}

/// A deliberately broken collision avoidance for the pair `{k, l}`, for tests of the checker:
/// one state that lets every command, hover and uncontrollable event pass and never requests a
/// stop or a release (the alarms are ignored).
pub fn ignoring_collision_avoidance(names: &Names, k: usize, l: usize, p: &Partition) -> Automaton {
    let mut events = names.own_events(k, p);
    events.extend(names.own_events(l, p));
    events.extend(names.pair_events(k, l));
    let alphabet = Alphabet::from_events(events);
    let mut b = AutomatonBuilder::new(format!("K_C{}{}-ignoring", k + 1, l + 1), alphabet.clone());
    let q = b.add_state(Some("ignore".into()));
    b.add_initial(q);
    b.set_marked(q, true);
    let banned: Vec<String> = [(k, l), (l, k)]
        .iter()
        .flat_map(|&(h, o)| [names.stop(h, o), names.release(h, o)])
        .collect();
    for e in alphabet.ids() {
        if !banned.iter().any(|x| x == alphabet.name(e)) {
            b.add_transition(q, e, q);
        }
    }
    b.build()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn small() -> Partition {
        Partition::new(10.0, 3, 5).unwrap()
    }

    #[test]
    fn abstract_plant_shape() {
        let p = small();
        let a = abstract_plant(&Names::new(2), 0, &p);
        assert_eq!(a.num_states(), 2);
        // 4 commands + C0 + 8 detections + 2 x 10 pair self-loops.
        assert_eq!(a.num_transitions(), 4 + 1 + 8 + 20);
        assert!(a.is_deterministic());
    }

    #[test]
    fn refined_plant_moves_and_holds() {
        let p = small();
        let names = Names::new(2);
        let g = refined_plant(&names, 1, &p, &[Region::new(2, 1)]);
        assert!(g.is_deterministic());
        let q = g
            .run_names(&[
                "Cr-_2", "d_2(1,1)", "Ct+_2", "Stop_2", "C0_2", "R_12", "Ct+_2",
            ])
            .expect("a run of G_2");
        // The stop cancelled the pending crossing: still in (1,1).
        assert_eq!(g.state_label(q), "(1,1) moving Ct+");
        assert!(g.run_names(&["Cr-_2", "Cr-_2"]).is_none());
        assert!(
            g.run_names(&["Cr+_2", "d_2(3,1)"]).is_none(),
            "no outer ring 3"
        );
    }

    #[test]
    fn collision_avoidance_is_deterministic() {
        let p = small();
        let kc = paper_collision_avoidance(&Names::new(2), 0, 1, &p);
        assert!(kc.is_deterministic());
        assert_eq!(kc.num_states(), 17);
        assert!(
            kc.run_names(&["Ca_12F", "Stop_2", "Ct+_1", "d_1(2,2)", "Clr_12", "R_12"])
                .is_some()
        );
        assert!(kc.run_names(&["Ca_12F", "Cr-_2"]).is_none());
    }
}
