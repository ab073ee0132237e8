//! The distributed search against the shared-memory engine on the reference grid (issue 12):
//! states per second, the ratio to the shared-memory engine on 2 threads, and the bytes sent
//! between processes per state, for 1 process x 1 and x 2 workers and 2 processes x 1 worker
//! (two real processes on loopback: this binary starts itself again as process 1).
//!
//! `cargo bench -p checker --features distributed --bench distributed`. Prints one line per
//! configuration: the median rate, and the median of its ratios to a shared-memory run made
//! just before each of its runs (the shared engine's own rate moves by up to 2x between runs
//! on this machine); `docs/distributed.md` quotes them.

// The binaries' allocator (`cli`), so that this measures what they run.
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

use std::process::{Command, Stdio};
use std::time::Instant;

use checker::distributed::{Cluster, last_run, run_on};
use checker::families::Grid;
use checker::{Checker, Config, VisitedMode};

const RUNS: usize = 5;

/// `(states, transitions)` of the reference grid, pinned in `tests/families.rs`' spirit: every
/// run must find them.
fn pinned(r: &checker::Report) -> (u64, u64) {
    (r.stats.states, r.stats.transitions)
}

/// The hash-set visited sets (what sparse models such as the formation closed loop get).
fn sparse() -> Config {
    Config {
        threads: 2,
        visited: VisitedMode::Sparse,
        ..Config::default()
    }
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let grid = Grid::reference();
    // A child: process I of the cluster whose addresses are given.
    if let Ok(i) = std::env::var("AVIARY_BENCH_PROCESS") {
        let hosts: Vec<String> = std::env::var("AVIARY_BENCH_HOSTS")
            .expect("hosts")
            .split(',')
            .map(String::from)
            .collect();
        let cluster = Cluster::new(hosts, i.parse().expect("an index"), 1).expect("a cluster");
        for _ in 0..RUNS {
            run_on(Checker::new(&grid), &cluster).expect("runs");
        }
        run_on(Checker::new(&grid).config(sparse()), &cluster).expect("runs");
        return;
    }
    // `cargo bench` passes `--bench`; `cargo test --all-targets` runs this binary without it,
    // and then it only checks the pinned counts on a small grid, once each way.
    if !std::env::args().any(|a| a == "--bench") {
        let small = Grid::new(2, 3, 6, 2);
        let shared = Checker::new(&small).threads(2).run().expect("runs");
        let dist = run_on(Checker::new(&small), &Cluster::single(2)).expect("runs");
        assert_eq!(pinned(&shared), pinned(&dist));
        return;
    }
    let first = Checker::new(&grid).threads(2).run().expect("runs");
    let (states, transitions) = pinned(&first);
    let check = |r: &checker::Report| {
        assert_eq!(
            pinned(r),
            (states, transitions),
            "every run finds the same states"
        );
    };
    // The shared engine's own rate moves by a factor of up to 1.6 between runs on this
    // machine: every distributed run is paired with a shared-memory run just before it, and
    // each ratio is taken within its pair (a round runs shared, 1 x 1, shared, 1 x 2, shared,
    // 2 x 1).
    let shared_run = || {
        let r = Checker::new(&grid).threads(2).run().expect("runs");
        check(&r);
        r.stats.states_per_second
    };
    let ports: Vec<String> = (0..2)
        .map(|_| std::net::TcpListener::bind("127.0.0.1:0").expect("a port"))
        .collect::<Vec<_>>()
        .iter()
        .map(|l| l.local_addr().expect("bound").to_string())
        .collect();
    // Process 1 waits for each run's connection in 20 ms sleeps, taking no core meanwhile.
    let mut child = Command::new(std::env::current_exe().expect("this binary"))
        .env("AVIARY_BENCH_PROCESS", "1")
        .env("AVIARY_BENCH_HOSTS", ports.join(","))
        .stdout(Stdio::null())
        .spawn()
        .expect("starts process 1");
    let cluster = Cluster::new(ports, 0, 1).expect("a cluster");
    let single = [Cluster::single(1), Cluster::single(2)];
    let clusters = [&single[0], &single[1], &cluster];
    let names = [
        "1 process x 1 worker",
        "1 process x 2 workers",
        "2 processes x 1 worker",
    ];
    let mut shared: Vec<f64> = Vec::new();
    let mut rates: Vec<Vec<f64>> = vec![Vec::new(); 3];
    let mut ratios: Vec<Vec<f64>> = vec![Vec::new(); 3];
    let mut walls = Vec::new();
    let mut net = None;
    for _ in 0..RUNS {
        for (k, c) in clusters.iter().enumerate() {
            let base = shared_run();
            shared.push(base);
            let t = Instant::now();
            let r = run_on(Checker::new(&grid), c).expect("runs");
            let wall = t.elapsed().as_secs_f64();
            check(&r);
            rates[k].push(r.stats.states_per_second);
            ratios[k].push(r.stats.states_per_second / base);
            if k == 2 {
                walls.push(wall);
                net = last_run();
            }
        }
    }
    let base = median(shared.clone());
    println!(
        "grid: {states} states, {transitions} transitions; shared memory, 2 threads: {:.2} M states/s \
         (median of {} runs, {:.2} to {:.2})",
        base / 1e6,
        shared.len(),
        shared.iter().copied().fold(f64::INFINITY, f64::min) / 1e6,
        shared.iter().copied().fold(0.0, f64::max) / 1e6,
    );
    for k in 0..3 {
        let each: Vec<String> = ratios[k]
            .iter()
            .map(|r| format!("{:.0}%", 100.0 * r))
            .collect();
        println!(
            "{}: {:.2} M states/s; of the shared-memory run on 2 threads just before each: \
             median {:.0}% (runs: {})",
            names[k],
            median(rates[k].clone()) / 1e6,
            100.0 * median(ratios[k].clone()),
            each.join(", "),
        );
    }
    let hashed = run_on(Checker::new(&grid).config(sparse()), &cluster).expect("runs");
    check(&hashed);
    let hashed_net = last_run().expect("a distributed run");
    assert!(child.wait().expect("process 1 ends").success());
    let shared_hashed = Checker::new(&grid).config(sparse()).run().expect("runs");
    check(&shared_hashed);
    let net = net.expect("a distributed run");
    println!(
        "2 processes x 1 worker: median wall {:.2} s with connection",
        median(walls)
    );
    println!(
        "  sent between processes: {} states ({:.2} per state, {:.2} per transition), {} bytes: \
         {:.2} bytes per reachable state, {:.2} per state sent; visited sets {:.2} bytes per state, \
         state tables {:.2}",
        net.remote_states,
        net.remote_states as f64 / states as f64,
        net.remote_states as f64 / transitions as f64,
        net.remote_bytes,
        net.remote_bytes as f64 / states as f64,
        net.remote_bytes as f64 / net.remote_states.max(1) as f64,
        net.visited_bytes as f64 / states as f64,
        net.table_bytes as f64 / states as f64,
    );
    println!(
        "hash sets (sparse mode), one run: shared memory 2 threads {:.2} M states/s, visited set \
         {:.2} bytes per state; 2 processes x 1 worker {:.2} M states/s ({:.0}%), visited sets \
         {:.2} bytes per state, state tables {:.2}, {:.2} bytes sent per reachable state",
        shared_hashed.stats.states_per_second / 1e6,
        shared_hashed.stats.visited_bytes as f64 / states as f64,
        hashed.stats.states_per_second / 1e6,
        100.0 * hashed.stats.states_per_second / shared_hashed.stats.states_per_second,
        hashed_net.visited_bytes as f64 / states as f64,
        hashed_net.table_bytes as f64 / states as f64,
        hashed_net.remote_bytes as f64 / states as f64,
    );
}
