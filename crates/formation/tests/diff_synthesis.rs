//! Synthesis by the engine against known answers on tiny formations (issue 11, "How it is
//! checked"): on random small partitions with N = 2 and N = 3 followers, the engine's supremal
//! controllable nonblocking supervisor over the plant of synthesis (`AnyClosedLoop::plant`: the
//! plants `G_k` and the geometry monitors) equals `des::control::supcon` and libFAUDES's
//! `SupCon` (the nonblocking one, libFAUDES's `SupConNB`) of the explicitly built plant and
//! specification, state by state and transition by transition.
//!
//! The plant is explored here, sequentially and independently of the engine's parallel search,
//! into a `des` automaton over the plant's own successor function. The specification is that
//! automaton without its collision states; its marked states are the plant's (the formation).
//! Both are entered from a fresh unmarked root through a chain of unmarked states (`next`),
//! each with a controllable `enter` into one plant state: with every plant state entered,
//! supcon keeps every state the fixpoint keeps, not only those reachable under the supervisor
//! from the initial tuples, so the state sets themselves are compared (each supervisor state
//! found by walking the result in lockstep with the plant). A second form enters only the
//! initial tuples: the supervised closed loop that `verify` explores, from the tuples kept.
//! The event classes are written down here from the event names, not read from
//! `formation::synthesis::controls`.
//!
//! Two classings of the events are compared:
//! - **Standard classes**: stops controllable and detections uncontrollable, without the
//!   priority, through `checker::synthesis::synthesize` on the same plant. Here the engine's
//!   supremal supervisor is Wonham's, and supcon must agree exactly: the set of kept plant
//!   states, and the transitions of the supervised plant from every kept state (entered from
//!   every state) and from the initial tuples (the engine's own exploration of
//!   `Supervised`, states and transitions, and the excluded tuples).
//! - **The classes `verify` uses** (`formation::synthesis::synthesize_on`: stops urgent,
//!   detections preempted by an enabled stop). Standard supervisory control has no priority,
//!   so the preemption is encoded in the explicit plant: a state where a stop and a detection
//!   are both possible becomes an unmarked choice, `free` (controllable) into a copy without
//!   the stops, or `commit.<stop>` (controllable, one per stop) into a copy without the
//!   detections where that stop is uncontrollable (`enabled.<stop>`, it has been enabled) and
//!   the other events keep their classes; the copies carry the state's marking. SupCon of
//!   this plant is the most permissive state feedback of the priority game for "no collision,
//!   formation reachable". The engine's supremal supervisor enables a stop only where it must
//!   preempt a detection, so it is a valid supervisor of that game but not the most
//!   permissive one: the transitions differ by design (SupCon also enables stops where they
//!   are harmless). What is compared is the set of kept plant states, which must be equal
//!   (on this plant a stop never helps to reach the formation but by preempting), and that
//!   every transition the engine's supervised plant takes is one SupCon's allows.
//!
//! Not compared: the convergent supervisor's ranks, which `verify` flies (no libFAUDES
//! operation computes an attractor); they are tested against a naive attractor, with and
//! without the priority rule, in `crates/checker/tests/synthesis.rs`. Nor, in effect, the
//! fixpoint's coreachability pass and later rounds: on these plants every state that survives
//! the first controllability pass reaches the formation, so the fixpoint ends after one round
//! (the test prints the rounds); the random plants of `crates/checker/tests/synthesis.rs`
//! exercise them.
//!
//! libFAUDES sees every supcon of the two-follower geometries and the priority's encoding of
//! the three-follower ones (it reads about 200,000 transitions a second; `des` checks all).
//! Without a libFAUDES set-up that half prints `oracle::SKIP_MESSAGE` and the test compares
//! the engine with `des` alone, unless `AVIARY_REQUIRE_ORACLE=1` (`cargo xtask test`).
//! `AVIARY_ORACLE_CASES` overrides the number of geometries (default 6; the last quarter,
//! rounded down, with three followers). The test lives in `formation`, which has `oracle` as
//! a dev-dependency already.

use std::collections::{BTreeSet, HashMap, VecDeque};

use checker::synthesis::{Class, Controls, Supervised, Supervisor, Synthesis, synthesize};
use checker::{Checker, Config, Model};
use des::{Alphabet, Automaton, AutomatonBuilder, Event, EventId, StateId};
use formation::closedloop::{ClosedLoop, all_safe_tuples};
use formation::synthesis::{AnySynthesized, synthesize_on};
use formation::{Geometry, Partition, Point};
use oracle::{Batch, Op, Oracle, Outcome, Report};
use proptest::strategy::{Strategy, ValueTree};
use proptest::test_runner::{Config as ProptestConfig, RngAlgorithm, TestRng, TestRunner};

/// The number of geometries: `AVIARY_ORACLE_CASES`, else 6.
fn cases() -> usize {
    std::env::var("AVIARY_ORACLE_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(6)
}

fn config() -> Config {
    Config {
        threads: 2,
        ..Config::default()
    }
}

/// A random tiny geometry with `n` followers: radius 8 to 20, 1 to 3 rings and 3 to 5 sectors
/// (one ring of three for three followers, whose plant is far larger), followers placed so
/// that their partitions overlap, `d_safe` and `d_alarm` drawn. Redrawn until some pair of
/// regions collides and some tuple does not.
fn geometry(runner: &mut TestRunner, n: usize) -> Geometry {
    let (rings, sectors, steps, extra) = if n == 2 {
        (2usize..=3, 4usize..=6, 0.3f64..1.6, 1.0f64..10.0)
    } else {
        (2usize..=2, 4usize..=4, 1.4f64..1.9, 0.1f64..1.5)
    };
    let s = (
        8.0f64..20.0,
        rings,
        sectors,
        proptest::collection::vec((steps, 0.0f64..std::f64::consts::TAU), n - 1),
        0.5f64..3.0,
        extra,
    );
    loop {
        let (r, n_r, n_theta, steps, d_safe, extra) = s
            .new_tree(runner)
            .expect("plain ranges always generate")
            .current();
        let p = Partition::new(r, n_r, n_theta).expect("a valid partition");
        // Each follower a random step (0.3 to 1.6 radii) from the previous one.
        let mut offsets = vec![Point::new(0.0, 0.0)];
        for (len, angle) in steps {
            let last = *offsets.last().expect("one offset");
            offsets.push(Point::new(
                last.x + len * r * angle.cos(),
                last.y + len * r * angle.sin(),
            ));
        }
        let g = Geometry::new(p, offsets, d_safe, d_safe + extra);
        let collides = (0..n).any(|k| {
            (k + 1..n).any(|l| {
                p.regions()
                    .any(|a| p.regions().any(|b| g.is_collision(k, a, l, b)))
            })
        });
        if collides && !all_safe_tuples(&g).is_empty() {
            return g;
        }
    }
}

/// The plant's reachable part, explored here breadth first over its successor function.
struct Explicit {
    states: Vec<u64>,
    /// Per state: (label, target state number), in the plant's order.
    edges: Vec<Vec<(u32, usize)>>,
    initial: Vec<usize>,
    marked: Vec<bool>,
    bad: Vec<bool>,
}

fn explore(plant: &ClosedLoop<u64>) -> Explicit {
    let mut number: HashMap<u64, usize> = HashMap::new();
    let mut states = Vec::new();
    let mut queue = VecDeque::new();
    let mut init = Vec::new();
    plant.init_states(&mut init);
    let mut initial = Vec::new();
    for s in init {
        let i = *number.entry(s).or_insert_with(|| {
            states.push(s);
            queue.push_back(s);
            states.len() - 1
        });
        if !initial.contains(&i) {
            initial.push(i);
        }
    }
    let mut edges = Vec::new();
    let mut succ = Vec::new();
    while let Some(s) = queue.pop_front() {
        succ.clear();
        plant.successors(s, &mut succ);
        let row = succ
            .iter()
            .map(|&(l, t)| {
                let j = *number.entry(t).or_insert_with(|| {
                    states.push(t);
                    queue.push_back(t);
                    states.len() - 1
                });
                (l, j)
            })
            .collect();
        edges.push(row);
    }
    let marked = states.iter().map(|&s| plant.is_marked(s)).collect();
    let bad = states
        .iter()
        .map(|&s| plant.collision(s).is_some())
        .collect();
    Explicit {
        states,
        edges,
        initial,
        marked,
        bad,
    }
}

/// How the explicit plant is entered from its root.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Entry {
    /// One controllable event into every plant state.
    Every,
    /// One controllable event into every initial state.
    Initial,
}

/// The explicit plant as a `des` automaton, with its specification (without the collision
/// states) and the automaton state of every plant state (where it is entered).
struct Encoded {
    plant: Automaton,
    spec: Automaton,
    /// The plant state each automaton state stands for (`None`: the root).
    origin: Vec<Option<usize>>,
    /// The plant label each automaton event stands for (`None`: an entry or choice event).
    label: Vec<Option<u32>>,
}

/// The explicit plant under `classes`: with `priority`, stops (urgent) and detections
/// (preempted) are encoded as the module doc says; without, urgent events are controllable and
/// preempted ones uncontrollable.
fn encode(
    x: &Explicit,
    names: &[String],
    classes: &Controls,
    entry: Entry,
    priority: bool,
) -> Encoded {
    let class = |l: u32| {
        let c = classes.class(l);
        match (priority, c) {
            (false, Class::Urgent) => Class::Controllable,
            (false, Class::Preempted) => Class::Uncontrollable,
            _ => c,
        }
    };
    let controllable = |c: Class| matches!(c, Class::Controllable | Class::Urgent);
    let mut events: Vec<Event> = names
        .iter()
        .enumerate()
        .map(|(l, n)| {
            if controllable(class(l as u32)) {
                Event::controllable(n.clone())
            } else {
                Event::uncontrollable(n.clone())
            }
        })
        .collect();
    let mut label: Vec<Option<u32>> = (0..names.len() as u32).map(Some).collect();
    // The choice events of the priority's encoding.
    let urgent: Vec<u32> = (0..names.len() as u32)
        .filter(|&l| class(l) == Class::Urgent)
        .collect();
    let (mut commit, mut enabled) = (HashMap::new(), HashMap::new());
    let free = EventId::new(events.len());
    if priority {
        events.push(Event::controllable("free"));
        label.push(None);
        for &u in &urgent {
            commit.insert(u, EventId::new(events.len()));
            events.push(Event::controllable(format!("commit.{}", names[u as usize])));
            label.push(None);
            enabled.insert(u, EventId::new(events.len()));
            events.push(Event::uncontrollable(format!(
                "enabled.{}",
                names[u as usize]
            )));
            label.push(Some(u));
        }
    }
    let entered: Vec<usize> = match entry {
        Entry::Every => (0..x.states.len()).collect(),
        Entry::Initial => x.initial.clone(),
    };
    let (enter, next) = (EventId::new(events.len()), EventId::new(events.len() + 1));
    events.push(Event::controllable("enter"));
    events.push(Event::controllable("next"));
    label.extend([None, None]);
    let alphabet = Alphabet::from_events(events);
    let mut b = AutomatonBuilder::new("plant", alphabet);
    let root = b.add_state(Some("root".into()));
    b.add_initial(root);
    let mut origin = vec![None];
    // Entry states first, then the copies of split states.
    let split: Vec<bool> = x
        .edges
        .iter()
        .map(|row| {
            priority
                && row.iter().any(|&(l, _)| class(l) == Class::Urgent)
                && row.iter().any(|&(l, _)| class(l) == Class::Preempted)
        })
        .collect();
    let entry_state: Vec<StateId> = (0..x.states.len())
        .map(|i| {
            let q = b.add_state(Some(format!("s{i}")));
            b.set_marked(q, x.marked[i] && !split[i]);
            origin.push(Some(i));
            q
        })
        .collect();
    // The root starts a chain of unmarked states, one per entered plant state, each with
    // `enter` into its plant state and `next` to the following one: two events, however many
    // states are entered (libFAUDES's language comparison slows down with the alphabet).
    let mut link = root;
    for (k, &i) in entered.iter().enumerate() {
        if k > 0 {
            let q = b.add_state(None);
            origin.push(None);
            b.add_transition(link, next, q);
            link = q;
        }
        b.add_transition(link, enter, entry_state[i]);
    }
    for (i, row) in x.edges.iter().enumerate() {
        let edge = |b: &mut AutomatonBuilder, from: StateId, l: u32, t: usize| {
            b.add_transition(from, EventId::new(l as usize), entry_state[t]);
        };
        if !split[i] {
            for &(l, t) in row {
                edge(&mut b, entry_state[i], l, t);
            }
            continue;
        }
        let copy = |b: &mut AutomatonBuilder, origin: &mut Vec<Option<usize>>, tag: &str| {
            let q = b.add_state(Some(format!("s{i}.{tag}")));
            b.set_marked(q, x.marked[i]);
            origin.push(Some(i));
            q
        };
        let f = copy(&mut b, &mut origin, "free");
        b.add_transition(entry_state[i], free, f);
        for &(l, t) in row {
            if class(l) != Class::Urgent {
                edge(&mut b, f, l, t);
            }
        }
        for &u in row
            .iter()
            .map(|(l, _)| l)
            .filter(|&&l| class(l) == Class::Urgent)
        {
            let c = copy(&mut b, &mut origin, &names[u as usize]);
            b.add_transition(entry_state[i], commit[&u], c);
            for &(l, t) in row {
                match class(l) {
                    Class::Preempted => {}
                    _ if l == u => b.add_transition(c, enabled[&u], entry_state[t]),
                    _ => edge(&mut b, c, l, t),
                }
            }
        }
    }
    let plant = b.build();
    let keep: Vec<bool> = origin.iter().map(|o| o.is_none_or(|i| !x.bad[i])).collect();
    let (spec, _) = plant.restrict(&keep);
    let spec = spec.with_name("spec");
    Encoded {
        plant,
        spec,
        origin,
        label,
    }
}

/// A supervisor (a supcon result) read against the encoded plant: the plant's automaton states
/// it keeps and its transitions between them, found by walking both in lockstep from the root.
#[derive(Debug, PartialEq, Eq)]
struct Kept {
    states: BTreeSet<u32>,
    transitions: BTreeSet<(u32, String, u32)>,
}

/// A supervisor over the plant's own states and labels: the plant states it keeps, and its
/// transitions `(state, label, state)`.
#[derive(Debug, Default, PartialEq, Eq)]
struct OnPlant {
    states: BTreeSet<usize>,
    transitions: BTreeSet<(usize, u32, usize)>,
}

impl Kept {
    /// The part of the supervisor on the plant: its states with their plant state, and the
    /// transitions between them on the plant's labels (those of the entry chain and of the
    /// priority's choices left out, a stop's `enabled.` copy read as the stop).
    fn on_plant(&self, e: &Encoded) -> OnPlant {
        OnPlant {
            states: self
                .states
                .iter()
                .filter_map(|&q| e.origin[q as usize])
                .collect(),
            transitions: self
                .transitions
                .iter()
                .filter_map(|(q, name, t)| {
                    let l = e.label[e.plant.alphabet().get(name)?.index()]?;
                    Some((e.origin[*q as usize]?, l, e.origin[*t as usize]?))
                })
                .collect(),
        }
    }
}

fn kept(result: &Automaton, e: &Encoded) -> Result<Kept, String> {
    let mut out = Kept {
        states: BTreeSet::new(),
        transitions: BTreeSet::new(),
    };
    let Some(r0) = result.initial_state() else {
        return Ok(out);
    };
    let mut map: HashMap<StateId, StateId> = HashMap::from([(r0, StateId::new(0))]);
    let mut queue = VecDeque::from([r0]);
    out.states.insert(0);
    while let Some(r) = queue.pop_front() {
        let q = map[&r];
        for edge in result.edges(r) {
            let name = result.alphabet().name(edge.event);
            let ev = e
                .plant
                .alphabet()
                .get(name)
                .ok_or_else(|| format!("event {name} is not the plant's"))?;
            let t = e
                .plant
                .successor(q, ev)
                .ok_or_else(|| format!("the plant has no {name} from {}", q.index()))?;
            match map.insert(edge.target, t) {
                Some(u) if u != t => {
                    return Err(format!("result state {:?} is two states", edge.target));
                }
                Some(_) => {}
                None => queue.push_back(edge.target),
            }
            out.states.insert(t.as_u32());
            out.transitions
                .insert((q.as_u32(), name.to_string(), t.as_u32()));
        }
    }
    Ok(out)
}

/// One compared supcon: the encoded plant, des's result read against it, and the engine's
/// answer in the same terms.
struct Job {
    what: String,
    /// Whether libFAUDES computes it too (for three followers only the priority's encoding:
    /// libFAUDES reads about 200,000 transitions a second).
    faudes: bool,
    encoded: Encoded,
    ours: Automaton,
    kept: Kept,
}

#[test]
fn synthesis_agrees_with_supcon_and_libfaudes_on_tiny_formations() {
    let faudes = Oracle::for_tests();
    let mut runner = TestRunner::new_with_rng(
        ProptestConfig::default(),
        TestRng::from_seed(RngAlgorithm::ChaCha, &[11u8; 32]),
    );
    let total = cases();
    let mut jobs: Vec<Job> = Vec::new();
    let started = std::time::Instant::now();
    for case in 0..total {
        // Three in four geometries with two followers, the last quarter with three.
        let n = if case < total - total / 4 { 2 } else { 3 };
        let g = geometry(&mut runner, n);
        let init = all_safe_tuples(&g);
        jobs.extend(compare_case(case, &g, &init));
    }
    let engine_seconds = started.elapsed().as_secs_f64();
    let Some(faudes) = faudes else { return };
    let mut batch = Batch::new("synthesis").unwrap();
    let jobs: Vec<Job> = jobs.into_iter().filter(|j| j.faudes).collect();
    for job in &jobs {
        batch
            .push(Op::SupCon, &[&job.encoded.plant, &job.encoded.spec])
            .unwrap();
    }
    let outcomes = faudes
        .run(&mut batch)
        .unwrap_or_else(|e| panic!("oracle run failed: {e}"));
    let mut report = Report::new();
    for (i, (o, job)) in outcomes.iter().zip(&jobs).enumerate() {
        report.case();
        check_faudes(&mut report, i, o, job);
    }
    eprintln!(
        "synthesis: {} supcons, engine and des {engine_seconds:.1} s, libFAUDES {:.1} s",
        jobs.len(),
        started.elapsed().as_secs_f64() - engine_seconds
    );
    report.finish("synthesis vs SupCon", &mut batch);
}

fn check_faudes(report: &mut Report, i: usize, o: &Outcome, job: &Job) {
    if let Some(e) = &o.error {
        return report.disagree(i, format!("{}: libFAUDES raised: {e}", job.what));
    }
    report.check(
        i,
        o.states == Some(job.ours.num_states())
            && o.transitions == Some(job.ours.num_transitions()),
        || {
            format!(
                "{}: {:?} states, {:?} transitions; ours {}, {}",
                job.what,
                o.states,
                o.transitions,
                job.ours.num_states(),
                job.ours.num_transitions()
            )
        },
    );
    match o.output.as_ref().map(|a| kept(a, &job.encoded)) {
        Some(Ok(k)) => report.check(i, k == job.kept, || {
            format!(
                "{}: libFAUDES keeps {} states, {} transitions; des {}, {}",
                job.what,
                k.states.len(),
                k.transitions.len(),
                job.kept.states.len(),
                job.kept.transitions.len()
            )
        }),
        Some(Err(e)) => report.disagree(i, format!("{}: {e}", job.what)),
        None => report.disagree(i, format!("{}: no result generator", job.what)),
    }
}

/// The class of a plant event by its name: stops urgent, detections preempted, commands,
/// `C0` and releases controllable, alarms and `Clr` uncontrollable.
fn class_of(name: &str) -> Class {
    let starts = |prefixes: &[&str]| prefixes.iter().any(|p| name.starts_with(p));
    if starts(&["Stop_"]) {
        Class::Urgent
    } else if starts(&["d_"]) {
        Class::Preempted
    } else if starts(&["Cr+_", "Cr-_", "Ct+_", "Ct-_", "C0_", "R_"]) {
        Class::Controllable
    } else if starts(&["Ca_", "Clr_"]) {
        Class::Uncontrollable
    } else {
        panic!("an event of no known kind: {name}")
    }
}

/// Runs the engine and des on one geometry (panicking on a disagreement between them) and
/// returns the supcons for libFAUDES.
fn compare_case(case: usize, g: &Geometry, init: &formation::closedloop::Tuples) -> Vec<Job> {
    let p = g.partition();
    let tag = format!(
        "case {case} (N = {}, R = {:.1}, n_r = {}, n_theta = {}, offsets {:?}, d_safe {:.2}, d_alarm {:.2})",
        g.followers(),
        p.r_max(),
        p.n_r(),
        p.n_theta(),
        g.offsets(),
        g.d_safe(),
        g.d_alarm()
    );
    // What `verify` runs: the classes of `formation::synthesis::controls`, with the priority.
    let AnySynthesized::Narrow(synthesized) = synthesize_on(g.clone(), init, &config()).unwrap()
    else {
        panic!("{tag}: a tiny plant fits one word");
    };
    let plant = synthesized.plant();
    let x = explore(plant);
    let st = &synthesized.synthesis().stats;
    assert_eq!(
        (st.plant_states, st.plant_transitions),
        (
            x.states.len() as u64,
            x.edges.iter().map(Vec::len).sum::<usize>() as u64
        ),
        "{tag}: the engine's plant against the explicit one"
    );
    let bad = x.bad.iter().filter(|&&b| b).count();
    assert!(bad > 0, "{tag}: no collision state");
    let names: Vec<String> = (0..plant.alphabet().len() as u32)
        .map(|l| plant.label_name(l))
        .collect();
    // The classes written down here from the event names (DESIGN.md section 4), not read from
    // `formation::synthesis::controls`: a wrong class there makes the engine and supcon differ.
    let classes = {
        let mut c = Controls::new(names.len());
        for (l, name) in names.iter().enumerate() {
            c.set(l as u32, class_of(name));
        }
        c
    };
    let mut jobs = Vec::new();

    // Standard classes: the engine's fixpoint must be supcon's exactly.
    let standard = {
        let mut c = Controls::new(names.len());
        for l in 0..names.len() as u32 {
            c.set(
                l,
                match classes.class(l) {
                    Class::Urgent | Class::Controllable => Class::Controllable,
                    Class::Preempted | Class::Uncontrollable => Class::Uncontrollable,
                },
            );
        }
        c
    };
    let (mut rounds, mut standard_kept) = (0, 0);
    {
        let syn = synthesize(plant, standard, |s| plant.collision(s).is_some(), &config()).unwrap();
        assert!(syn.incomplete.is_none());
        let sup = Supervised::new(plant, &syn, Supervisor::Supremal);
        for entry in [Entry::Every, Entry::Initial] {
            let what = format!("{tag}, standard classes, {entry:?}");
            let e = encode(&x, &names, &classes, entry, false);
            assert!(
                e.plant.is_deterministic(),
                "{what}: the plant is deterministic"
            );
            let ours = des::control::supcon(&e.plant, &e.spec).expect("deterministic");
            let k = kept(&ours, &e).unwrap_or_else(|m| panic!("{what}: {m}"));
            let on_plant = k.on_plant(&e);
            let engine = engine_on_plant(&x, &syn, &sup, entry);
            assert_eq!(
                (on_plant.states.len(), on_plant.transitions.len()),
                (engine.states.len(), engine.transitions.len()),
                "{what}: des supcon against the engine"
            );
            assert_eq!(on_plant, engine, "{what}");
            if entry == Entry::Every {
                assert_eq!(
                    engine.states.len() as u64,
                    syn.stats.supremal_states,
                    "{what}"
                );
                rounds = syn.stats.supremal_rounds;
                standard_kept = engine.states.len();
            } else {
                // The engine's own exploration of the supervised plant, and the excluded tuples.
                let r = Checker::new(&sup).config(config()).run().unwrap();
                assert_eq!(
                    (r.stats.states, r.stats.transitions),
                    (engine.states.len() as u64, engine.transitions.len() as u64),
                    "{what}: the engine's supervised closed loop against des supcon"
                );
                let kept_initial = x
                    .initial
                    .iter()
                    .filter(|&&i| on_plant.states.contains(&i))
                    .count();
                assert_eq!(
                    syn.excluded(Supervisor::Supremal).len(),
                    x.initial.len() - kept_initial,
                    "{what}: excluded tuples"
                );
            }
            jobs.push(Job {
                what,
                faudes: g.followers() == 2,
                encoded: e,
                ours,
                kept: k,
            });
        }
    }

    // The classes `verify` uses, the priority encoded in the plant: the same kept plant states.
    let e = encode(&x, &names, &classes, Entry::Every, true);
    assert!(
        e.plant.is_deterministic(),
        "{tag}: the encoding is deterministic"
    );
    let ours = des::control::supcon(&e.plant, &e.spec).expect("deterministic");
    let k = kept(&ours, &e).unwrap_or_else(|m| panic!("{tag}: {m}"));
    let syn = synthesized.synthesis();
    let on_plant = k.on_plant(&e);
    let engine_states: BTreeSet<usize> = (0..x.states.len())
        .filter(|&i| syn.supremal(x.states[i]))
        .collect();
    assert_eq!(
        on_plant.states.len(),
        engine_states.len(),
        "{tag}, priority: kept plant states, des supcon against the engine"
    );
    assert_eq!(on_plant.states, engine_states, "{tag}, priority");
    // Every transition of the engine's supervised plant is one SupCon allows.
    let sup = synthesized.supremal_closed_loop();
    let mut succ = Vec::new();
    let index: HashMap<u64, usize> = x.states.iter().enumerate().map(|(i, &s)| (s, i)).collect();
    for &i in &engine_states {
        succ.clear();
        sup.successors(x.states[i], &mut succ);
        for &(l, t) in &succ {
            assert!(
                on_plant.transitions.contains(&(i, l, index[&t])),
                "{tag}, priority: the engine takes {} from {i}, which SupCon does not allow",
                names[l as usize]
            );
        }
    }
    eprintln!(
        "{tag}: plant {} states, {} transitions, {bad} bad; supremal {} in {} rounds (standard classes: {standard_kept} in {rounds}), priority's encoding {} states",
        x.states.len(),
        st.plant_transitions,
        engine_states.len(),
        syn.stats.supremal_rounds,
        e.plant.num_states()
    );
    jobs.push(Job {
        what: format!("{tag}, priority"),
        faudes: true,
        encoded: e,
        ours,
        kept: k,
    });
    jobs
}

/// The engine's supremal supervisor `sup` (of `syn`) on the plant: from every state of the
/// supremal set (`Entry::Every`) or from the initial states in it, the states the supervised
/// plant reaches and its transitions.
fn engine_on_plant<M: Model<State = u64>>(
    x: &Explicit,
    syn: &Synthesis<u64>,
    sup: &Supervised<'_, M>,
    entry: Entry,
) -> OnPlant {
    let index: HashMap<u64, usize> = x.states.iter().enumerate().map(|(i, &s)| (s, i)).collect();
    let mut start = Vec::new();
    match entry {
        Entry::Every => start.extend(x.states.iter().copied().filter(|&s| syn.supremal(s))),
        Entry::Initial => sup.init_states(&mut start),
    }
    let mut out = OnPlant::default();
    let mut queue = VecDeque::new();
    for s in start {
        if out.states.insert(index[&s]) {
            queue.push_back(s);
        }
    }
    let mut succ = Vec::new();
    while let Some(s) = queue.pop_front() {
        succ.clear();
        sup.successors(s, &mut succ);
        for &(l, t) in &succ {
            let j = index[&t];
            out.transitions.insert((index[&s], l, j));
            if out.states.insert(j) {
                queue.push_back(t);
            }
        }
    }
    out
}
