//! Exploration across processes and machines on timely dataflow (issue 12; `docs/distributed.md`).
//!
//! A [`Cluster`] is this process's place in a group of processes started the timely way (one
//! `host:port` per process, `T` worker threads in each). Once [`install`]ed, every
//! [`crate::Checker::run`] of the process runs on the cluster instead of on the shared-memory
//! engine, and every process of the cluster must make the same sequence of runs (each run opens
//! its connections and closes them at its end).
//!
//! - The forward search is distributed (`bfs`): every worker owns the states that hash to
//!   it, keeps its own exact visited set and its share of every level, and the levels are
//!   exchanged in batches between the owners, level-synchronously, with timely's progress
//!   tracking closing every round.
//! - The counts, the deadlock and invariant verdicts, the budgets and the positions of the
//!   violations are reduced on every worker from the per-level summaries, by the rules of the
//!   shared-memory engine, so they are the same as its own.
//! - For a model that inverts its transitions, nonblocking is a backward search across the
//!   workers (`bfs`) and convergence peels the cyclic core across the workers (`converge`);
//!   the counterexamples of deadlocks, invariants, nonblocking and convergence are rebuilt
//!   across the workers, and the verdicts made by the shared-memory engine's own code
//!   (`Checker::decide`, `check::lasso`) on the paths' states.
//! - For a model that cannot invert its transitions, nonblocking and convergence are decided by
//!   the same code on every state: every worker sends its levels to the first worker of each
//!   process. This step holds every state in one process; `docs/distributed.md` says what that
//!   costs.
//! - The memory budget is each process's: every worker reads its process's resident set after
//!   every level, and the run stops with unknown, on every worker alike, when one process is
//!   over it (`crate::memory`; where the resident set cannot be read, the shared-memory
//!   engine's estimate for the whole cluster).
//!
//! The [`crate::Report`] is the same on every process; the binaries print it on process 0 only.

mod bfs;
mod converge;
mod net;

use std::path::Path;
use std::sync::Mutex;
use std::time::{Duration, Instant};

use timely_communication::Hooks;
use timely_communication::allocator::zero_copy::allocator::TcpBuilder;
use timely_communication::allocator::zero_copy::initialize::initialize_networking_from_sockets;
use timely_communication::allocator::{Allocator, ProcessBuilder};

use crate::check::{Checker, Report};
use crate::error::CheckError;
use crate::explore::{Exploration, Stats};
use crate::model::Model;
use crate::visited::{AtomicBitmap, ShardedSet};

pub use net::LOST_PROCESS_EXIT;

/// The default time to wait for every process of a cluster to connect.
pub const CONNECT_TIMEOUT: Duration = Duration::from_secs(30);

/// This process's place in a cluster.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Cluster {
    /// The index of this process (0 prints).
    pub process: usize,
    /// `host:port` of every process, in process order.
    pub addresses: Vec<String>,
    /// Worker threads in each process.
    pub threads: usize,
    /// How long to wait for the other processes to connect before giving up.
    pub timeout: Duration,
}

impl Cluster {
    /// One process with `threads` workers (timely's process allocator, no sockets).
    pub fn single(threads: usize) -> Self {
        Self {
            process: 0,
            addresses: vec!["localhost:0".into()],
            threads: threads.max(1),
            timeout: CONNECT_TIMEOUT,
        }
    }

    /// Process `process` of `processes`, with the addresses read from `hostfile` (timely's
    /// format: one `host:port` per line, in process order; blank lines are ignored, lines
    /// beyond `processes` too).
    pub fn from_hostfile(
        hostfile: &Path,
        processes: usize,
        process: usize,
        threads: usize,
    ) -> Result<Self, String> {
        let text = std::fs::read_to_string(hostfile)
            .map_err(|e| format!("{}: cannot read the hostfile: {e}", hostfile.display()))?;
        let addresses: Vec<String> = text
            .lines()
            .map(str::trim)
            .filter(|l| !l.is_empty())
            .take(processes)
            .map(String::from)
            .collect();
        if addresses.len() < processes {
            return Err(format!(
                "{}: {} addresses for {processes} processes",
                hostfile.display(),
                addresses.len()
            ));
        }
        if let Some(a) = addresses.iter().find(|a| !a.contains(':')) {
            return Err(format!("{}: '{a}' is not host:port", hostfile.display()));
        }
        Self::new(addresses, process, threads)
    }

    /// Process `process` of the processes at `addresses`.
    pub fn new(addresses: Vec<String>, process: usize, threads: usize) -> Result<Self, String> {
        if addresses.is_empty() {
            return Err("a cluster needs at least one process".into());
        }
        if process >= addresses.len() {
            return Err(format!(
                "process {process} does not exist among {} processes",
                addresses.len()
            ));
        }
        Ok(Self {
            process,
            addresses,
            threads: threads.max(1),
            timeout: CONNECT_TIMEOUT,
        })
    }

    /// The number of processes.
    pub fn processes(&self) -> usize {
        self.addresses.len()
    }

    /// The number of workers of the cluster.
    pub fn workers(&self) -> usize {
        self.processes() * self.threads
    }
}

static INSTALLED: Mutex<Option<Cluster>> = Mutex::new(None);

/// Makes every later [`crate::Checker::run`] of this process run on `cluster` (`None`: on the
/// shared-memory engine again).
pub fn install(cluster: Option<Cluster>) {
    *INSTALLED.lock().unwrap_or_else(|p| p.into_inner()) = cluster;
}

/// The installed cluster, if any.
pub fn installed() -> Option<Cluster> {
    INSTALLED.lock().unwrap_or_else(|p| p.into_inner()).clone()
}

/// What a distributed run exchanged (summed over the cluster), for the benchmark and the
/// sizing in `docs/distributed.md`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct NetStats {
    /// Workers of the cluster.
    pub workers: usize,
    /// States sent from a worker to a worker of another process during the forward search.
    pub remote_states: u64,
    /// Bytes of the records sent between processes (payload as bincode writes it, without
    /// timely's 48-byte message headers), the summaries included.
    pub remote_bytes: u64,
    /// Bytes of the visited sets of every worker together.
    pub visited_bytes: u64,
    /// Bytes of the state tables (the levels) of every worker together.
    pub table_bytes: u64,
    /// Seconds of the forward search.
    pub seconds: f64,
    /// Whether every state was gathered to decide the rest.
    pub gathered: bool,
}

static LAST: Mutex<Option<NetStats>> = Mutex::new(None);

/// The figures of this process's last distributed run.
pub fn last_run() -> Option<NetStats> {
    *LAST.lock().unwrap_or_else(|p| p.into_inner())
}

/// Whether the shared-memory engine would choose a bitmap for `model` (`crate::explore`'s rule),
/// and its bytes: for the same budget decisions.
fn shared_choice<M: Model>(model: &M, config: &crate::explore::Config) -> (bool, u64, u64) {
    let mut init = Vec::new();
    model.init_states(&mut init);
    init.sort_unstable();
    init.dedup();
    let space = model.index_space();
    let bitmap_bytes = space.map(|n| 2 * AtomicBitmap::bytes_for(n));
    let dense = config.visited.dense(
        bitmap_bytes,
        init.len(),
        config.dense_limit,
        config.memory_budget,
    );
    let key = std::mem::size_of::<M::State>() as u64;
    if dense {
        (dense, bitmap_bytes.unwrap_or(0), key)
    } else {
        (dense, 0, key + 2 * ShardedSet::<M::State>::SLOT_BYTES)
    }
}

/// Whether `model` inverts its transitions (`Model::predecessors`; the answer does not depend
/// on the state).
fn inverts<M: Model>(model: &M) -> bool {
    let mut init = Vec::new();
    model.init_states(&mut init);
    init.first()
        .is_some_and(|&s| model.predecessors(s, &mut Vec::new()))
}

/// The allocator of one worker, built in its thread (timely's own builder trait is private).
enum Builder {
    Process(ProcessBuilder),
    Tcp(TcpBuilder),
}

impl Builder {
    fn build(self) -> Allocator {
        match self {
            Builder::Process(p) => Allocator::Process(p.build()),
            Builder::Tcp(t) => Allocator::Tcp(t.build()),
        }
    }
}

/// Runs `checker` on `cluster` (this process's part of it): the same report as the
/// shared-memory [`crate::Checker::run`], on every process. [`install`] makes `run` itself
/// do this.
pub fn run_on<M: Model>(
    checker: Checker<'_, M>,
    cluster: &Cluster,
) -> Result<Report<M::State>, CheckError> {
    let t0 = Instant::now();
    let _running = net::Running::start();
    let per_process = cluster.threads.max(1);
    let hooks = Hooks::default();
    let (builders, guard): (Vec<Builder>, Option<Box<dyn std::any::Any + Send>>) = if cluster
        .processes()
        == 1
    {
        let b = ProcessBuilder::new_typed_vector(per_process, hooks.refill, hooks.spill)
            .into_iter()
            .map(Builder::Process)
            .collect();
        (b, None)
    } else {
        let sockets = net::connect(cluster).map_err(CheckError::Distributed)?;
        if std::env::var("AVIARY_TRACE").is_ok() {
            eprintln!("connected after {:.3} s", t0.elapsed().as_secs_f64());
        }
        let local = ProcessBuilder::new_typed_vector(
            per_process,
            hooks.refill.clone(),
            hooks.spill.clone(),
        );
        let (b, g) =
            initialize_networking_from_sockets(local, sockets, cluster.process, per_process, hooks)
                .map_err(|e| CheckError::Distributed(format!("cannot start the network: {e}")))?;
        (b.into_iter().map(Builder::Tcp).collect(), Some(Box::new(g)))
    };
    let (dense, fixed_bytes, per_state) = shared_choice(checker.model, &checker.config);
    // Nonblocking and convergence, for a model that inverts its transitions, are decided across
    // the workers; otherwise by the verdict code on every state gathered.
    let across = !checker.config.stored_graph && inverts(checker.model);
    let backward = checker.nonblocking && across;
    let convergence = checker.convergence.as_deref().filter(|_| across);
    let job = bfs::Job {
        model: checker.model,
        config: &checker.config,
        invariants: &checker.invariants,
        progress: checker.progress,
        gather: (checker.convergence.is_some() && !across) || (checker.nonblocking && !backward),
        backward,
        convergence,
        dense,
        fixed_bytes,
        per_state,
        per_process,
        t0,
    };
    let mut outcomes: Vec<bfs::Outcome<M::State>> = std::thread::scope(|scope| {
        let handles: Vec<_> = builders
            .into_iter()
            .map(|b| {
                let job = &job;
                scope.spawn(move || {
                    net::mark_worker();
                    let alloc = b.build();
                    let mut worker =
                        timely::worker::Worker::new(timely::WorkerConfig::default(), alloc, None);
                    let out = bfs::work(&mut worker, job);
                    // Let the dataflow shut down cleanly before the worker goes.
                    while worker.step_or_park(Some(Duration::from_millis(1))) {}
                    out
                })
            })
            .collect();
        handles
            .into_iter()
            .map(|h| {
                h.join()
                    .expect("a worker of the distributed search panicked")
            })
            .collect()
    });
    drop(guard);
    let first = outcomes.swap_remove(0);
    let bfs::Outcome {
        levels,
        transitions,
        deadlock,
        hits,
        incomplete,
        visited_bytes,
        table_bytes,
        remote_bytes,
        remote_states,
        seconds,
        gathered,
        paths,
        blocking,
        lasso,
    } = first;
    let net = NetStats {
        workers: cluster.workers(),
        remote_states,
        remote_bytes,
        visited_bytes,
        table_bytes,
        seconds,
        gathered: gathered.is_some(),
    };
    *LAST.lock().unwrap_or_else(|p| p.into_inner()) = Some(net);
    if cluster.process == 0 && std::env::var("AVIARY_TRACE").is_ok() {
        let n = levels.iter().sum::<u64>().max(1) as f64;
        eprintln!(
            "forward search: {:.3} s; {} states sent between processes ({:.2} per state), \
             {:.2} bytes per state; visited sets {:.2} bytes per state, state tables {:.2}",
            seconds,
            remote_states,
            remote_states as f64 / n,
            remote_bytes as f64 / n,
            visited_bytes as f64 / n,
            table_bytes as f64 / n,
        );
    }
    // The levels the verdict code reads: every state, or the violations' paths only (the
    // predecessor it then chooses at each level is the same: the least of the level).
    let gathered = gathered.or(paths.filter(|p| p.iter().any(|l| !l.is_empty())));
    let n: u64 = levels.iter().sum();
    let peak = visited_bytes + table_bytes;
    let stats = Stats {
        states: n,
        transitions,
        depth: levels.len().saturating_sub(1),
        seconds,
        states_per_second: if seconds > 0.0 {
            n as f64 / seconds
        } else {
            0.0
        },
        peak_bytes: peak,
        bytes_per_state: if n > 0 { peak as f64 / n as f64 } else { 0.0 },
        visited_bytes,
        dense,
        threads: cluster.workers(),
        complete: incomplete.is_none(),
    };
    // The exploration as the verdict code reads it: every state when gathered, the paths of
    // the violations, or only the counts (nothing there reads a state then: no violation, no
    // backward search).
    let (states, level_starts) = match &gathered {
        Some(all) => {
            let mut starts = vec![0usize];
            let mut states = Vec::with_capacity(n as usize);
            for l in all {
                states.extend_from_slice(l);
                starts.push(states.len());
            }
            (states, starts)
        }
        None => (Vec::new(), vec![0]),
    };
    let position = |(l, s): (usize, M::State)| -> usize {
        let all = gathered.as_ref().expect("a violation gathers the states");
        level_starts[l]
            + all[l]
                .binary_search(&s)
                .expect("the violating state is in its level")
    };
    let blocking = blocking.map(|b| b.map(position));
    let lasso = lasso.map(|l| l.map(|l| (position((l.level, l.start)), l)));
    let x = Exploration {
        deadlock: deadlock.map(position),
        hits: hits.into_iter().map(|h| h.map(position)).collect(),
        states,
        level_starts,
        incomplete,
        stats,
        bitmap: None,
        forward: None,
    };
    // Nonblocking found across the workers: its verdict from its path, by the verdict code.
    let mut checker = checker;
    let nonblocking = blocking.map(|b| crate::check::blocking_verdict(checker.model, &x, b));
    if nonblocking.is_some() {
        checker.nonblocking = false;
    }
    // Convergence found across the workers: the lasso of the path to the core's first state
    // and the walk, by the verdict code.
    let convergence = lasso.map(|l| match l {
        None => des::Verdict::Holds,
        Some((at, l)) => {
            let (states, labels) = x.path_to(checker.model, at);
            let exempt = checker.convergence.as_deref().unwrap_or_default();
            crate::check::lasso(checker.model, states, labels, &l.walk, l.cycle_at, exempt)
        }
    });
    if convergence.is_some() {
        checker.convergence = None;
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(per_process)
        .build()
        .map_err(|e| CheckError::ThreadPool(e.to_string()))?;
    let mut report = pool.install(|| checker.decide(x));
    if nonblocking.is_some() {
        report.nonblocking = nonblocking;
    }
    if convergence.is_some() {
        report.convergence = convergence;
    }
    report.stats.seconds = t0.elapsed().as_secs_f64();
    Ok(report)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Wide;

    #[test]
    fn wide_states_cross_the_wire_unchanged() {
        let s = Wide([u64::MAX, 3, 0, 1 << 63]);
        let mut words = Vec::new();
        bfs::encode(s, &mut words);
        bfs::encode(17u64, &mut words);
        assert_eq!(words.len(), 5);
        assert_eq!(bfs::decode::<Wide<4>>(&words[..4]), s);
        assert_eq!(bfs::decode::<u64>(&words[4..]), 17);
    }

    #[test]
    fn owners_share_consecutive_states_evenly() {
        for peers in [2, 3, 4] {
            let mut count = vec![0u32; peers];
            for s in 0..30_000u64 {
                count[bfs::owner(s, peers)] += 1;
            }
            let fair = 30_000 / peers as u32;
            assert!(
                count.iter().all(|&c| c.abs_diff(fair) < fair / 20),
                "{count:?}"
            );
        }
    }

    #[test]
    fn bitmap_slices_give_every_index_one_owner_and_one_bit() {
        for (n, peers) in [(1_000u64, 2usize), (300_000, 3), (5 << 20, 2)] {
            let mut slices: Vec<bfs::Local<u64>> = (0..peers)
                .map(|_| bfs::Local::new(Some(n), peers))
                .collect();
            let mut per = vec![0u64; peers];
            for i in 0..n {
                let o = slices[0].owner(i, peers);
                per[o] += 1;
                assert!(slices[o].insert(i), "{i} inserted once");
                assert!(!slices[o].insert(i));
            }
            let fair = n / peers as u64;
            assert!(per.iter().all(|&c| c.abs_diff(fair) <= fair / 8), "{per:?}");
            let bytes: u64 = slices.iter().map(bfs::Local::bytes).sum();
            assert!(
                bytes <= n / 8 + peers as u64 * (8 << bfs::MAX_BLOCK_BITS),
                "{bytes}"
            );
        }
    }

    #[test]
    fn a_slice_reads_back_its_new_states_in_order() {
        for (n, peers) in [(1_000u64, 2usize), (300_000, 3), (300_000, 4), (5 << 20, 2)] {
            for me in 0..peers {
                let mut slice: bfs::Local<u64> = bfs::Local::new(Some(n), peers);
                let mut known = vec![0u64; slice.words()];
                let deal: bfs::Local<u64> = bfs::Local::new(Some(n), peers);
                let mine = |i: u64| deal.owner(i, peers) == me;
                // Two levels: every third owned index, then every seventh not yet in;
                // the first level recorded by `know`, the second read back.
                let first: Vec<u64> = (0..n).step_by(3).filter(|&i| mine(i)).collect();
                for &i in &first {
                    assert!(slice.insert(i));
                    slice.know(&mut known, i);
                }
                let mut second: Vec<u64> = (0..n)
                    .step_by(7)
                    .filter(|&i| mine(i) && i % 3 != 0)
                    .collect();
                second.reverse();
                for &i in &second {
                    assert!(slice.insert(i));
                }
                second.reverse();
                let mut read = Vec::new();
                slice.read_new(&mut known, me, &mut read);
                assert_eq!(read, second, "{n} states, worker {me} of {peers}");
                read.clear();
                slice.read_new(&mut known, me, &mut read);
                assert!(read.is_empty());
            }
        }
    }

    #[test]
    fn the_sent_cache_drops_repeats_and_never_a_first_send() {
        let mut sent: bfs::Sent<u64> = bfs::Sent::cache();
        sent.fit(0);
        let mut seen = std::collections::HashSet::new();
        let (mut kept, mut dropped) = (0, 0);
        // Each state three times in a row, then in a window of 64 states, over many more
        // states than the cache's slots.
        for k in 0..200_000u64 {
            let s = if k < 100_000 {
                k / 3 * 7_919
            } else {
                (k % 64 + (k / 192) * 64) * 7_919
            };
            if sent.first(s, 1) {
                kept += 1;
                seen.insert(s);
            } else {
                dropped += 1;
                assert!(seen.contains(&s), "{s} dropped before it was ever sent");
            }
        }
        assert!(dropped > 100_000, "{kept} kept, {dropped} dropped");
    }

    #[test]
    fn a_hostfile_gives_one_address_per_process() {
        let dir = std::env::temp_dir().join(format!("aviary-hostfile-{}", std::process::id()));
        std::fs::write(&dir, "127.0.0.1:4000\n\n127.0.0.1:4001\n127.0.0.1:4002\n").unwrap();
        let c = Cluster::from_hostfile(&dir, 2, 1, 2).unwrap();
        assert_eq!(c.addresses, ["127.0.0.1:4000", "127.0.0.1:4001"]);
        assert_eq!(c.workers(), 4);
        let short = Cluster::from_hostfile(&dir, 4, 0, 1).unwrap_err();
        assert!(short.contains("3 addresses for 4 processes"), "{short}");
        assert!(Cluster::from_hostfile(&dir, 2, 2, 1).is_err());
        std::fs::remove_file(&dir).unwrap();
    }
}
