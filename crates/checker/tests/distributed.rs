//! The distributed search (`checker::distributed`, issue 12) against the shared-memory engine:
//! the same counts, verdicts and counterexamples, for 1 process x 2 workers and for 2 and 3
//! processes on loopback (threads of this test standing for the processes).

use checker::distributed::{Cluster, last_run, run_on};
use checker::families::{Grid, philosophers, transfer_line};
use checker::{Checker, Composition, Config, Invariant, Model, Report, VisitedMode};
use des::automaton::from_lists;

fn composition(automata: &[des::Automaton]) -> Composition {
    Composition::of(&automata.iter().collect::<Vec<_>>()).expect("composes")
}

/// Everything a report says except the times and the engine's memory figures.
fn summary<S: std::fmt::Debug>(r: &Report<S>) -> String {
    format!(
        "states {} transitions {} depth {} complete {} incomplete {:?}\ndeadlock {:?}\n\
         invariants {:?}\nnonblocking {:?}\nconvergence {:?}",
        r.stats.states,
        r.stats.transitions,
        r.stats.depth,
        r.stats.complete,
        r.incomplete,
        r.deadlock,
        r.invariants,
        r.nonblocking,
        r.convergence
    )
}

/// Free loopback addresses for `n` processes.
fn loopback(n: usize) -> Vec<String> {
    let listeners: Vec<_> = (0..n)
        .map(|_| std::net::TcpListener::bind("127.0.0.1:0").expect("a free port"))
        .collect();
    listeners
        .iter()
        .map(|l| l.local_addr().expect("bound").to_string())
        .collect()
}

/// The reports of `processes` processes of `threads` workers each, for the checker `make`
/// builds (once per process, as every process builds its own).
fn cluster_run<M, F>(processes: usize, threads: usize, make: F) -> Vec<String>
where
    M: Model + 'static,
    F: Fn() -> Checker<'static, M> + Sync,
    M::State: std::fmt::Debug,
{
    let addresses = loopback(processes);
    std::thread::scope(|s| {
        let handles: Vec<_> = (0..processes)
            .map(|p| {
                let cluster = Cluster::new(addresses.clone(), p, threads).expect("a cluster");
                let make = &make;
                s.spawn(move || summary(&run_on(make(), &cluster).expect("runs")))
            })
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().expect("joins"))
            .collect()
    })
}

/// Checks that every cluster shape gives the shared-memory report of `make()`.
fn agree<M, F>(make: F) -> String
where
    M: Model + 'static,
    F: Fn() -> Checker<'static, M> + Sync,
    M::State: std::fmt::Debug,
{
    let shared = summary(&make().threads(2).run().expect("runs"));
    let single = summary(&run_on(make(), &Cluster::single(2)).expect("runs"));
    assert_eq!(single, shared, "1 process x 2 workers");
    for (p, t) in [(2, 1), (2, 2), (3, 1)] {
        let r = cluster_run(p, t, &make);
        for (i, r) in r.iter().enumerate() {
            assert_eq!(r, &shared, "{p} processes x {t} workers, process {i}");
        }
    }
    shared
}

fn leak<T>(x: T) -> &'static T {
    Box::leak(Box::new(x))
}

#[test]
fn the_transfer_line_is_explored_alike() {
    let model = leak(composition(&transfer_line(8)));
    let s = agree(|| model.checker().nonblocking());
    assert!(s.starts_with("states 32768 transitions 147456 "), "{s}");
    // Two processes of one worker: some successors cross, most stay (blocks of consecutive
    // indices keep the low digits' changes at home).
    let net = two_processes(|| model.checker());
    assert!(!net.gathered);
    assert!(net.remote_bytes >= 8 * net.remote_states);
    let crossing = net.remote_states as f64 / 147_456.0;
    assert!((0.01..0.7).contains(&crossing), "{crossing}");
}

/// Process 0's figures of a run on 2 processes x 1 worker.
fn two_processes<M, F>(make: F) -> checker::distributed::NetStats
where
    M: Model + 'static,
    F: Fn() -> Checker<'static, M> + Sync,
{
    let addresses = loopback(2);
    let make = &make;
    let stats: Vec<_> = std::thread::scope(|s| {
        let h: Vec<_> = (0..2)
            .map(|p| {
                let c = Cluster::new(addresses.clone(), p, 1).expect("a cluster");
                s.spawn(move || {
                    run_on(make(), &c).expect("runs");
                    last_run().expect("a distributed run")
                })
            })
            .collect();
        h.into_iter().map(|h| h.join().expect("joins")).collect()
    });
    stats[0]
}

#[test]
fn a_state_crosses_to_its_owner_once_however_many_predecessors_it_has() {
    // The grid's states have about 13 predecessors each, and without the sent filter
    // (`bfs::Sent`) 3 of them per state cross on 2 processes. With it, each of the two workers
    // sends a state of the other's at most once.
    let grid = leak(Grid::new(3, 3, 6, 2));
    let states = grid.placements();
    let net = two_processes(|| Checker::new(grid));
    assert!(net.remote_states > states / 10, "{}", net.remote_states);
    assert!(
        net.remote_states <= states,
        "{} of {states}",
        net.remote_states
    );
    // Hash ownership (a cache of recent sends): fewer than one per transition still.
    let sparse = Config {
        visited: VisitedMode::Sparse,
        ..Config::default()
    };
    let hashed = two_processes(|| Checker::new(grid).config(sparse.clone()));
    let r = Checker::new(grid)
        .config(sparse.clone())
        .run()
        .expect("runs");
    assert!(
        hashed.remote_states < r.stats.transitions / 3,
        "{} of {} transitions",
        hashed.remote_states,
        r.stats.transitions
    );
}

#[test]
fn the_philosophers_deadlock_and_block_alike() {
    let model = leak(composition(&philosophers(5)));
    let s = agree(|| model.checker().nonblocking().convergence(Vec::new()));
    assert!(s.starts_with("states 82 transitions 265 "), "{s}");
    assert!(s.contains("deadlock Violated"), "{s}");
}

#[test]
fn counterexamples_rebuilt_across_workers_are_the_shared_engines() {
    // No nonblocking, no convergence: the paths are rebuilt across the workers instead of
    // gathering every state.
    let model = leak(composition(&philosophers(6)));
    let s = agree(|| {
        model
            .checker()
            .invariant(Invariant::new("two eat", |s: u64| s % 11 == 3))
    });
    assert!(s.contains("deadlock Violated"), "{s}");
    assert!(s.contains("\"two eat\", Violated"), "{s}");
    let addresses = loopback(2);
    let gathered: Vec<bool> = std::thread::scope(|sc| {
        let h: Vec<_> = (0..2)
            .map(|p| {
                let c = Cluster::new(addresses.clone(), p, 1).expect("a cluster");
                sc.spawn(move || {
                    run_on(model.checker(), &c).expect("runs");
                    last_run().expect("a distributed run").gathered
                })
            })
            .collect();
        h.into_iter().map(|h| h.join().expect("joins")).collect()
    });
    assert_eq!(gathered, [false, false]);
}

#[test]
fn the_grid_is_explored_alike_with_and_without_a_violation() {
    let grid = leak(Grid::new(3, 3, 6, 2));
    let s = agree(|| Checker::new(grid));
    assert!(s.contains(&format!("states {} ", grid.placements())), "{s}");
    // A bad set first met deep in the search, by more than one state of its level.
    let g = grid;
    let s = agree(move || {
        Checker::new(g).invariant(Invariant::new("odd", move |s: u64| s % 5 == 1 && s > 1000))
    });
    assert!(s.contains("Violated"), "{s}");
}

#[test]
fn a_state_budget_stops_every_cluster_at_the_same_level_and_the_trap_blocks() {
    let model = leak(trapped_line());
    let s = agree(|| model.checker().max_states(Some(10_000)).nonblocking());
    assert!(s.contains("complete false"), "{s}");
    assert!(s.contains("state budget exceeded"), "{s}");
    // In full: blocking (the trap), decided by the backward search across the workers.
    let s = agree(|| model.checker().nonblocking());
    assert!(s.contains("nonblocking Some(Violated"), "{s}");
    let phil = leak(composition(&philosophers(5)));
    let s = agree(|| phil.checker().nonblocking());
    assert!(s.contains("nonblocking Some(Violated"), "{s}");
}

/// A counter that stops after 3 ticks, every state marked: composed with a small automaton, it
/// multiplies the states so that every worker owns some.
fn spread() -> des::Automaton {
    from_lists(
        "N",
        &[("0", "tick", "1"), ("1", "tick", "2"), ("2", "tick", "3")],
        &["0"],
        &["0", "1", "2", "3"],
        &[],
    )
}

/// The transfer line of 8 machines with a trap (`T` leaves its marked state on a finish of the
/// last machine and never returns): every state after the trap is unmarked, and the line
/// cycles there.
fn trapped_line() -> Composition {
    let mut automata = transfer_line(8);
    automata.push(from_lists(
        "T",
        &[("ok", "f8", "ok"), ("ok", "f8", "dead")],
        &["ok"],
        &["ok"],
        &[],
    ));
    composition(&automata)
}

/// Whether every process of a 2 x 1 cluster ran `make()` without gathering the states.
fn gathers<M, F>(make: F) -> Vec<bool>
where
    M: Model + 'static,
    F: Fn() -> Checker<'static, M> + Sync,
{
    let addresses = loopback(2);
    std::thread::scope(|sc| {
        let h: Vec<_> = (0..2)
            .map(|p| {
                let c = Cluster::new(addresses.clone(), p, 1).expect("a cluster");
                let make = &make;
                sc.spawn(move || {
                    run_on(make(), &c).expect("runs");
                    last_run().expect("a distributed run").gathered
                })
            })
            .collect();
        h.into_iter().map(|h| h.join().expect("joins")).collect()
    })
}

#[test]
fn convergence_is_peeled_across_the_workers_with_the_shared_engines_lasso() {
    let model = leak(trapped_line());
    for visited in [VisitedMode::Dense, VisitedMode::Sparse] {
        let config = move || Config {
            visited,
            ..Config::default()
        };
        let s = agree(|| {
            model
                .checker()
                .config(config())
                .nonblocking()
                .convergence(Vec::new())
        });
        assert!(s.contains("nonblocking Some(Violated"), "{s}");
        assert!(s.contains("convergence Some(Violated"), "{s}");
        assert!(s.contains("loop_start: Some("), "{s}");
        assert_eq!(
            gathers(|| model.checker().config(config()).convergence(Vec::new())),
            [false, false],
            "{visited:?}"
        );
    }
    // Without the trap the unmarked part of the line still cycles (a machine may start again
    // before the line is empty): the same lasso everywhere, or convergence everywhere.
    let line = leak(composition(&transfer_line(6)));
    let s = agree(|| line.checker().convergence(Vec::new()));
    assert!(s.contains("convergence Some("), "{s}");
}

#[test]
fn exempt_self_loops_are_not_cycles_across_the_workers() {
    // `wait` loops at `b`, unmarked; `go` leads on to the marked `a`. A second automaton, a
    // counter that stops, multiplies the states so that every worker owns some.
    let hover = from_lists(
        "H",
        &[("a", "leave", "b"), ("b", "wait", "b"), ("b", "go", "a")],
        &["a"],
        &["a"],
        &[],
    );
    let counter = spread();
    let model = leak(composition(&[hover, counter]));
    let wait = model.event_ids(&["wait"]).expect("declared");
    let strict = agree(|| model.checker().convergence(Vec::new()));
    assert!(strict.contains("convergence Some(Violated"), "{strict}");
    let wait = leak(wait);
    let lenient = agree(|| model.checker().convergence(wait.clone()));
    assert!(lenient.contains("convergence Some(Holds)"), "{lenient}");
}

#[test]
fn a_lead_in_to_a_cycle_is_not_part_of_the_core() {
    // `p` leads to the cycle `c1 c2` but lies on none, and comes before `c1` in its level: the
    // second peel removes it, so the lasso is the direct path into the cycle, not the walk
    // through `p` and `q`.
    let lead_in = from_lists(
        "L",
        &[
            ("a", "x", "p"),
            ("p", "y", "q"),
            ("q", "y", "c1"),
            ("a", "w", "c1"),
            ("c1", "z", "c2"),
            ("c2", "z", "c1"),
        ],
        &["a"],
        &["a"],
        &[],
    );
    let spread = spread();
    let model = leak(composition(&[lead_in, spread]));
    let s = agree(|| model.checker().convergence(Vec::new()));
    assert!(
        s.contains(r#"convergence Some(Violated(Counterexample { events: ["w", "z", "z"]"#),
        "{s}"
    );
}

#[test]
fn records_taken_in_while_a_level_is_expanded_are_the_shared_engines() {
    // Levels of thousands of states, so that full records of 4,096 states cross mid-level and
    // are taken in before the level ends, forwards and backwards.
    let grid = leak(Grid::new(3, 3, 10, 2));
    for visited in [VisitedMode::Dense, VisitedMode::Sparse] {
        let s = agree(move || {
            Checker::new(grid).config(Config {
                visited,
                ..Config::default()
            })
        });
        assert!(s.starts_with("states 205320 "), "{s}");
    }
    let mut automata = transfer_line(9);
    automata.push(from_lists(
        "T",
        &[("ok", "f9", "ok"), ("ok", "f9", "dead")],
        &["ok"],
        &["ok"],
        &[],
    ));
    let line = leak(composition(&automata));
    let s = agree(|| {
        line.checker()
            .config(Config {
                visited: VisitedMode::Sparse,
                ..Config::default()
            })
            .nonblocking()
            .convergence(Vec::new())
    });
    assert!(s.contains("nonblocking Some(Violated"), "{s}");
}
