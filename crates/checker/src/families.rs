//! Named model families with pinned state counts (STYLE.md, after stateright's examples): they
//! are regression checks of the engine, and the models of the benchmarks and peer comparisons.
//!
//! - [`transfer_line`]: `n` machines `M_i` (`I --s_i--> W --f_i--> I`) and `n - 1` one-slot
//!   buffers `B_i` (`E --f_i--> F --s_{i+1}--> E`) between consecutive machines;
//! - [`philosophers`]: `n` dining philosophers who take the left fork, then the right one, and
//!   put both back; forks remember who holds them;
//! - [`Grid`]: agents on a polar grid of rings x sectors x layers (DESIGN.md section 9's
//!   reference model), a [`Model`] that is not a composition.

use des::families::{buffer, machine};
use des::{Alphabet, Automaton, AutomatonBuilder, Event};

use crate::model::Model;

/// The transfer line of `n` machines and `n - 1` buffers: machines first, then buffers. Every
/// tuple is reachable (`2^(2n-1)` states) and the line is nonblocking.
pub fn transfer_line(n: usize) -> Vec<Automaton> {
    // Components from `des::families`; machines first, so the lowest digits change most.
    let mut out: Vec<Automaton> = (1..=n).map(machine).collect();
    out.extend((1..n).map(buffer));
    out
}

/// `n` dining philosophers and `n` forks. Philosopher `i` takes fork `i` (`l_i`), then fork
/// `i + 1 mod n` (`r_i`), eats, and puts both back (`p_i`). Thinking philosophers and free forks
/// are marked. Every philosopher holding the left fork is a deadlock.
pub fn philosophers(n: usize) -> Vec<Automaton> {
    let mut out = Vec::with_capacity(2 * n);
    for i in 0..n {
        let alphabet = Alphabet::from_events([
            Event::controllable(format!("l{i}")),
            Event::controllable(format!("r{i}")),
            Event::uncontrollable(format!("p{i}")),
        ]);
        let mut b = AutomatonBuilder::new(format!("P{i}"), alphabet);
        let think = b.add_state(Some("T".into()));
        let left = b.add_state(Some("L".into()));
        let eat = b.add_state(Some("E".into()));
        b.add_initial(think);
        b.set_marked(think, true);
        b.add_transition(think, des::EventId::new(0), left);
        b.add_transition(left, des::EventId::new(1), eat);
        b.add_transition(eat, des::EventId::new(2), think);
        out.push(b.build());
    }
    for j in 0..n {
        // Fork j is philosopher j's left fork and philosopher j-1's right fork.
        let k = (j + n - 1) % n;
        let alphabet = Alphabet::from_events([
            Event::controllable(format!("l{j}")),
            Event::uncontrollable(format!("p{j}")),
            Event::controllable(format!("r{k}")),
            Event::uncontrollable(format!("p{k}")),
        ]);
        let mut b = AutomatonBuilder::new(format!("F{j}"), alphabet);
        let free = b.add_state(Some("free".into()));
        let by_left = b.add_state(Some(format!("P{j}")));
        let by_right = b.add_state(Some(format!("P{k}")));
        b.add_initial(free);
        b.set_marked(free, true);
        let id = |b: &AutomatonBuilder, e: String| b.alphabet().get(&e).expect("declared above");
        let (l, p, r, pk) = (
            id(&b, format!("l{j}")),
            id(&b, format!("p{j}")),
            id(&b, format!("r{k}")),
            id(&b, format!("p{k}")),
        );
        b.add_transition(free, l, by_left);
        b.add_transition(by_left, p, free);
        b.add_transition(free, r, by_right);
        b.add_transition(by_right, pk, free);
        out.push(b.build());
    }
    out
}

/// Agents on a polar grid of `rings x sectors x layers` slots: an agent moves one sector either
/// way (wrapping around), one ring in or out, or switches layer, never into a slot another
/// agent occupies. Agent `i` starts in ring 1, sector `i + 1`, layer 1.
///
/// A state packs the agents' slots in base `rings * sectors * layers`, agent 0 lowest; slot
/// `(layer * rings + ring) * sectors + sector`. Labels are `5 * agent + move` with moves
/// sector-, sector+, ring-, ring+, layer. The moves of every slot are tabulated once.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Grid {
    agents: u32,
    rings: u32,
    sectors: u32,
    layers: u32,
    /// For every slot, the slot each move leads to (`NONE` where the move does not exist).
    moves: Vec<[u32; 5]>,
}

const NONE: u32 = u32::MAX;

impl Grid {
    /// A grid of `agents` agents (at most 8, at most one per sector of ring 1) on `rings x
    /// sectors x layers` slots (layers 1 or 2: switching toggles between them).
    pub fn new(agents: u32, rings: u32, sectors: u32, layers: u32) -> Self {
        let agents = agents.clamp(1, 8).min(sectors.max(1));
        let (rings, sectors, layers) = (rings.max(1), sectors.max(1), layers.clamp(1, 2));
        let slot = |r: u32, c: u32, l: u32| (l * rings + r) * sectors + c;
        let mut moves = Vec::with_capacity((rings * sectors * layers) as usize);
        for l in 0..layers {
            for r in 0..rings {
                for c in 0..sectors {
                    let here = slot(r, c, l);
                    let cand = [
                        slot(r, (c + sectors - 1) % sectors, l),
                        slot(r, (c + 1) % sectors, l),
                        if r > 0 { slot(r - 1, c, l) } else { NONE },
                        if r + 1 < rings {
                            slot(r + 1, c, l)
                        } else {
                            NONE
                        },
                        if layers > 1 { slot(r, c, 1 - l) } else { NONE },
                    ];
                    // A move that stays in place (one sector around a one-sector ring) is none.
                    moves.push(cand.map(|t| if t == here { NONE } else { t }));
                }
            }
        }
        Grid {
            agents,
            rings,
            sectors,
            layers,
            moves,
        }
    }

    /// The reference model: 3 agents, 5 rings, 20 sectors, 2 layers (7,880,400 states).
    pub fn reference() -> Self {
        Self::new(3, 5, 20, 2)
    }

    /// The number of agents.
    pub fn agents(&self) -> u32 {
        self.agents
    }

    /// Rings, sectors and layers.
    pub fn shape(&self) -> (u32, u32, u32) {
        (self.rings, self.sectors, self.layers)
    }

    fn slots(&self) -> u64 {
        self.moves.len() as u64
    }

    /// The slot `(ring, sector, layer)` (0-based) of agent `i` in state `s`.
    pub fn position(&self, s: u64, i: u32) -> (u32, u32, u32) {
        let slot = ((s / self.slots().pow(i)) % self.slots()) as u32;
        let sector = slot % self.sectors;
        let ring = (slot / self.sectors) % self.rings;
        let layer = slot / (self.sectors * self.rings);
        (ring, sector, layer)
    }

    /// The number of reachable states when all slots are connected: the placements of distinct
    /// agents on distinct slots, `slots * (slots - 1) * ...`.
    pub fn placements(&self) -> u64 {
        (0..self.agents as u64).map(|i| self.slots() - i).product()
    }
}

impl Model for Grid {
    type State = u64;

    fn init_states(&self, out: &mut Vec<u64>) {
        let mut s = 0;
        for i in 0..self.agents {
            s += i as u64 * self.slots().pow(i);
        }
        out.push(s);
    }

    fn successors(&self, s: u64, out: &mut Vec<(u32, u64)>) {
        let k = self.agents as usize;
        let mut occupied = [u32::MAX; 8];
        // 32-bit division is several times cheaper than 64-bit; the reference grid fits.
        if let (Ok(mut rest), Ok(n)) = (u32::try_from(s), u32::try_from(self.slots())) {
            for o in occupied.iter_mut().take(k) {
                *o = rest % n;
                rest /= n;
            }
        } else {
            let n = self.slots();
            let mut rest = s;
            for o in occupied.iter_mut().take(k) {
                *o = (rest % n) as u32;
                rest /= n;
            }
        }
        let occ = &occupied[..k];
        let mut weight = 1u64;
        for (i, &slot) in occ.iter().enumerate() {
            let base = s - slot as u64 * weight;
            for (m, &to) in self.moves[slot as usize].iter().enumerate() {
                if to != NONE && !occ.contains(&to) {
                    out.push((5 * i as u32 + m as u32, base + to as u64 * weight));
                }
            }
            weight *= self.slots();
        }
    }

    fn index_space(&self) -> Option<u64> {
        Some(self.slots().pow(self.agents))
    }

    fn label_name(&self, label: u32) -> String {
        const MOVES: [&str; 5] = ["sector-", "sector+", "ring-", "ring+", "layer"];
        format!("a{}.{}", label / 5, MOVES[(label % 5) as usize])
    }

    fn state_name(&self, s: u64) -> String {
        (0..self.agents)
            .map(|i| {
                let (r, c, l) = self.position(s, i);
                format!("r{}s{}l{}", r + 1, c + 1, l + 1)
            })
            .collect::<Vec<_>>()
            .join("|")
    }
}
