//! Explores a named model and prints one JSON line of statistics and verdicts; used by
//! `benches/checker/compare.py` to run the peers on the same model in the same run.
//!
//! `cargo run --release -p checker --example explore -- MODEL THREADS [--gen DIR] [--promela FILE]`
//! where MODEL is `grid` (the reference grid of agents), `line N` (transfer line of N machines)
//! or `philosophers N`. `--gen DIR` also writes the components as libFAUDES `.gen` files,
//! `--promela FILE` the Promela export (compositions only).

// The binaries' allocator (`cli`), so that this measures what they run.
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

use std::time::Instant;

use checker::families::{Grid, philosophers, transfer_line};
use checker::{Checker, Composition, Model, Report, promela};

fn print(report: &Report, wall: f64) {
    let s = &report.stats;
    let word = |v: Option<&checker::PropertyVerdict>| v.map(|v| v.word()).unwrap_or("-");
    println!(
        "{{\"states\": {}, \"transitions\": {}, \"depth\": {}, \"seconds\": {:.6}, \"wall\": {:.6}, \
         \"states_per_second\": {:.0}, \"bytes_per_state\": {:.3}, \"visited_bytes\": {}, \
         \"threads\": {}, \"deadlock\": \"{}\", \"nonblocking\": \"{}\"}}",
        s.states,
        s.transitions,
        s.depth,
        s.seconds,
        wall,
        s.states_per_second,
        s.bytes_per_state,
        s.visited_bytes,
        s.threads,
        report.deadlock.word(),
        word(report.nonblocking.as_ref())
    );
}

fn run<M: Model<State = u64>>(model: &M, threads: usize, nonblocking: bool) -> Report {
    let t0 = Instant::now();
    let mut c = Checker::new(model).threads(threads);
    if nonblocking {
        c = c.nonblocking();
    }
    let r = c.run().expect("the checker starts");
    print(&r, t0.elapsed().as_secs_f64());
    r
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let usage = "usage: explore grid|line N|philosophers N THREADS [--gen DIR] [--promela FILE]";
    let (automata, rest) = match args.first().map(String::as_str) {
        Some("grid") => {
            let threads = args.get(1).and_then(|t| t.parse().ok()).expect(usage);
            run(&Grid::reference(), threads, false);
            return;
        }
        Some("line") => (transfer_line(args[1].parse().expect(usage)), &args[2..]),
        Some("philosophers") => (philosophers(args[1].parse().expect(usage)), &args[2..]),
        _ => panic!("{usage}"),
    };
    let threads: usize = rest.first().and_then(|t| t.parse().ok()).expect(usage);
    let model = Composition::of(&automata.iter().collect::<Vec<_>>()).expect("composes");
    let mut i = 1;
    while i + 1 < rest.len() {
        match rest[i].as_str() {
            "--gen" => {
                std::fs::create_dir_all(&rest[i + 1]).expect("creates the directory");
                for a in &automata {
                    let path = format!("{}/{}.gen", rest[i + 1], a.name());
                    std::fs::write(&path, des::format::faudes::write(a).expect("writable"))
                        .expect("writes");
                }
            }
            "--promela" => {
                std::fs::write(&rest[i + 1], promela::export(&model).expect("exports"))
                    .expect("writes");
            }
            other => panic!("unknown option {other}: {usage}"),
        }
        i += 2;
    }
    run(&model, threads, true);
}
