//! Rust components, several initial tuples, exempt self-loops and thread-count independence on
//! the named families.
//!
//! The grid of agents is built twice: as the hand-written [`Grid`] model, and as a composition of
//! one automaton per agent (free moves on the slots) with a Rust component that forbids moving
//! into an occupied slot, a guard that depends on the other components' states (like the
//! geometry monitor of DESIGN.md section 4). Both must give the same states, transitions and
//! depth.

use checker::families::{Grid, philosophers};
use checker::{
    Checker, Component, Composition, CompositionBuilder, Config, Model, Role, VisitedMode,
};
use des::automaton::from_lists;
use des::{Alphabet, AutomatonBuilder, Event, EventId, StateId, Verdict};

const MOVES: [&str; 5] = ["sector-", "sector+", "ring-", "ring+", "layer"];

/// The free moves of one agent on `rings x sectors x layers` slots (slot numbering of [`Grid`]).
fn agent(i: usize, rings: u32, sectors: u32, layers: u32) -> des::Automaton {
    let alphabet = Alphabet::from_events(
        MOVES
            .iter()
            .map(|m| Event::controllable(format!("a{i}.{m}"))),
    );
    let mut b = AutomatonBuilder::new(format!("agent{i}"), alphabet);
    let n = rings * sectors * layers;
    b.add_states(n as usize);
    let slot = |r: u32, c: u32, l: u32| (l * rings + r) * sectors + c;
    for l in 0..layers {
        for r in 0..rings {
            for c in 0..sectors {
                let here = slot(r, c, l);
                let targets = [
                    Some(slot(r, (c + sectors - 1) % sectors, l)),
                    Some(slot(r, (c + 1) % sectors, l)),
                    r.checked_sub(1).map(|r| slot(r, c, l)),
                    (r + 1 < rings).then(|| slot(r + 1, c, l)),
                    (layers > 1).then(|| slot(r, c, 1 - l)),
                ];
                for (m, t) in targets.iter().enumerate() {
                    if let Some(t) = *t {
                        if t != here {
                            b.add_transition(
                                StateId::new(here as usize),
                                EventId::new(m),
                                StateId::new(t as usize),
                            );
                        }
                    }
                }
            }
        }
    }
    b.add_initial(StateId::new(i));
    b.set_marked(StateId::new(i), true);
    b.build()
}

/// Forbids a move into a slot that another agent occupies. It has one state; it needs the
/// agents' automata to know where a move leads.
struct NoCollision {
    agents: Vec<des::Automaton>,
}

impl Component for NoCollision {
    fn name(&self) -> &str {
        "no-collision"
    }
    fn num_states(&self) -> u32 {
        1
    }
    fn initial(&self) -> Vec<u32> {
        vec![0]
    }
    fn events(&self) -> Vec<Event> {
        (0..self.agents.len())
            .flat_map(|i| {
                MOVES
                    .iter()
                    .map(move |m| Event::controllable(format!("a{i}.{m}")))
            })
            .collect()
    }
    fn step(&self, own: u32, global: &[u32], event: usize, out: &mut Vec<u32>) {
        let (i, m) = (event / 5, event % 5);
        let Some(to) = self.agents[i].successor(StateId::from_u32(global[i]), EventId::new(m))
        else {
            return;
        };
        let taken = (0..self.agents.len()).any(|k| k != i && global[k] == to.as_u32());
        if !taken {
            out.push(own);
        }
    }
}

#[test]
fn grid_as_a_composition_with_a_rust_monitor_equals_the_grid_model() {
    let (agents, rings, sectors, layers) = (3, 3, 6, 2);
    let grid = Grid::new(agents, rings, sectors, layers);
    let direct = Checker::new(&grid).threads(2).run().unwrap();
    let automata: Vec<des::Automaton> = (0..agents as usize)
        .map(|i| agent(i, rings, sectors, layers))
        .collect();
    let mut b = CompositionBuilder::new();
    for a in &automata {
        b = b.automaton(a.clone(), Role::Plant);
    }
    let model = b
        .component(
            Box::new(NoCollision {
                agents: automata.clone(),
            }),
            Role::Other,
        )
        .predicate("two agents in one slot", |t| {
            t[0] == t[1] || t[1] == t[2] || t[0] == t[2]
        })
        .build()
        .unwrap();
    for threads in [1, 2, 4] {
        let composed = model.checker().threads(threads).run().unwrap();
        assert_eq!(composed.stats.states, 42_840);
        assert_eq!(composed.stats.states, grid.placements());
        assert_eq!(composed.stats.states, direct.stats.states);
        assert_eq!(composed.stats.transitions, direct.stats.transitions);
        assert_eq!(composed.stats.depth, direct.stats.depth);
        assert!(composed.deadlock.holds());
        assert!(
            composed
                .invariant("two agents in one slot")
                .unwrap()
                .holds()
        );
    }
    // Every agent's moves: 36 slots with 156 directed moves in all; for each agent,
    // 156 * 35 * 34 moves minus 2 * 156 * 34 into the other two agents: 3 * 175,032.
    assert_eq!(direct.stats.transitions, 525_096);
    // Without the monitor the agents collide: the invariant is violated by a shortest trace.
    let free = Composition::of(&automata.iter().collect::<Vec<_>>()).unwrap();
    let collide = Checker::new(&free)
        .invariant(checker::Invariant::new("collision", |s| {
            let t = free.decode(s);
            t[0] == t[1] || t[1] == t[2] || t[0] == t[2]
        }))
        .run()
        .unwrap();
    let w = collide.invariants[0]
        .1
        .witness()
        .expect("agents can collide");
    assert_eq!(w.len(), 1);
    // The first violating state in state order: agent 2 moves onto agent 1's slot.
    assert_eq!(w.events, ["a2.sector-"]);
}

#[test]
fn reference_grid_counts_small_variants() {
    // Transitions by hand: a slot set with D directed moves and n agents on S slots gives
    // n * (D * (S-1)...(S-n+1) - (n-1) * D * (S-2)...(S-n+1)); for one agent on the reference
    // rings, 200 * 3 sector/layer moves plus 40 * 8 ring moves.
    for (g, states, transitions) in [
        (Grid::new(1, 5, 20, 2), 200, 920),
        (Grid::new(2, 2, 3, 1), 30, 144),
        (Grid::new(2, 3, 4, 2), 552, 4_576),
    ] {
        let r = Checker::new(&g).run().unwrap();
        assert_eq!(r.stats.states, states, "{g:?}");
        assert_eq!(r.stats.states, g.placements());
        assert_eq!(r.stats.transitions, transitions, "{g:?}");
    }
}

#[test]
fn philosophers_are_the_same_on_every_thread_count_and_visited_set() {
    let ph = philosophers(5);
    let refs: Vec<&des::Automaton> = ph.iter().collect();
    let product = des::compose::sync(&refs);
    let model = Composition::of(&refs).unwrap();
    let mut seen = None;
    for (threads, visited) in [
        (1, VisitedMode::Auto),
        (2, VisitedMode::Auto),
        (4, VisitedMode::Auto),
        (2, VisitedMode::Sparse),
    ] {
        let r = model
            .checker()
            .config(Config {
                threads,
                visited,
                ..Config::default()
            })
            .nonblocking()
            .convergence(Vec::new())
            .run()
            .unwrap();
        assert_eq!(r.stats.states, 82);
        assert_eq!(r.stats.transitions, 265);
        assert_eq!(r.stats.states as usize, product.num_states());
        assert_eq!(r.stats.transitions as usize, product.num_transitions());
        let key = format!("{:?} {:?} {:?}", r.deadlock, r.nonblocking, r.convergence);
        if let Some(k) = &seen {
            assert_eq!(&key, k);
        }
        seen = Some(key);
    }
}

#[test]
fn several_initial_tuples_and_exempt_self_loops() {
    // A worker that waits (a self-loop) in an unmarked state before finishing.
    let w = from_lists(
        "W",
        &[
            ("idle", "start", "busy"),
            ("busy", "wait", "busy"),
            ("busy", "done", "idle"),
        ],
        &["idle"],
        &["idle"],
        &["start"],
    );
    let v = from_lists(
        "V",
        &[
            ("idle", "start2", "busy"),
            ("busy", "wait2", "busy"),
            ("busy", "done2", "idle"),
        ],
        &["idle"],
        &["idle"],
        &["start2"],
    );
    let model = CompositionBuilder::new()
        .automaton(w.clone(), Role::Plant)
        .automaton(v, Role::Plant)
        .initial_tuples(vec![vec![0, 0], vec![1, 0]])
        .build()
        .unwrap();
    assert_eq!(model.initial_states().len(), 2);
    let wait = model.event_ids(&["wait", "wait2"]).unwrap();
    let strict = model.checker().convergence(Vec::new()).run().unwrap();
    let c = strict.convergence.unwrap();
    let lasso = c
        .witness()
        .expect("the wait self-loop is a cycle outside the marked states");
    // The second initial tuple already has W busy: the lasso is just the self-loop.
    assert_eq!(lasso.events, ["wait"]);
    assert_eq!(lasso.loop_start, Some(0));
    assert_eq!(lasso.states, ["busy|idle", "busy|idle"]);
    let half = model
        .checker()
        .convergence(model.event_ids(&["wait"]).unwrap())
        .run()
        .unwrap();
    let c = half.convergence.unwrap();
    assert_eq!(
        c.witness().expect("V still waits").events.last().unwrap(),
        "wait2"
    );
    let lenient = model
        .checker()
        .convergence(wait)
        .nonblocking()
        .run()
        .unwrap();
    // Without the self-loops there is still a cycle: V starts and finishes while W stays busy.
    let c = lenient.convergence.unwrap();
    let lasso = c.witness().expect("V cycles while W is busy");
    let cycle = &lasso.events[lasso.loop_start.unwrap()..];
    assert_eq!(cycle.len(), 2);
    assert!(
        cycle
            .iter()
            .all(|e| e.ends_with('2') && !e.starts_with("wait"))
    );
    assert!(lenient.nonblocking.unwrap().holds());
    assert_eq!(lenient.stats.states, 4);
    // An initial tuple out of range is an error, not a panic.
    let bad = CompositionBuilder::new()
        .automaton(w, Role::Plant)
        .initial_tuples(vec![vec![5]])
        .build();
    assert!(bad.is_err());
}

#[test]
fn closed_loop_controllability_names_the_event_and_the_supervisor() {
    let plant = from_lists(
        "G",
        &[("0", "a", "1"), ("1", "u", "0")],
        &["0"],
        &["0"],
        &["a"],
    );
    // The supervisor allows `a` but never `u` (uncontrollable): a violation after `a`.
    let sup = from_lists(
        "S",
        &[("s", "a", "t"), ("t", "x", "s")],
        &["s"],
        &["s"],
        &["a", "x"],
    );
    let sup = sup.with_events([&Event::uncontrollable("u")]);
    let model = CompositionBuilder::new()
        .automaton(plant, Role::Plant)
        .automaton(sup, Role::Supervisor)
        .build()
        .unwrap();
    let r = model
        .checker()
        .invariant(model.controllability())
        .run()
        .unwrap();
    let Verdict::Violated(c) = r.invariant("controllability").unwrap() else {
        panic!("expected a violation");
    };
    assert_eq!(c.events, ["a"]);
    assert_eq!(c.states, ["0|s", "1|t"]);
    let detail = c.detail.as_deref().unwrap();
    assert!(detail.contains("'u'") && detail.contains("'S'"), "{detail}");
    assert!(model.is_marked(model.initial_states()[0]));
}

#[test]
fn many_events_take_the_wide_mask_and_the_maskless_paths() {
    // An idle automaton with many private events that are never enabled changes nothing, whether
    // the union alphabet needs two mask words (> 64 events) or more than the masks cover.
    let base = philosophers(3);
    for extra in [70, 1100] {
        let alphabet =
            Alphabet::from_events((0..extra).map(|i| Event::controllable(format!("x{i}"))));
        let mut b = AutomatonBuilder::new("idle", alphabet);
        let q = b.add_state(None);
        b.add_initial(q);
        b.set_marked(q, true);
        let mut automata = base.clone();
        automata.push(b.build());
        let model = Composition::of(&automata.iter().collect::<Vec<_>>()).unwrap();
        let r = model.checker().nonblocking().run().unwrap();
        assert_eq!(
            (r.stats.states, r.stats.transitions),
            (14, 27),
            "{extra} events"
        );
        assert_eq!(r.deadlock.witness().unwrap().events, ["l0", "l1", "l2"]);
    }
}
