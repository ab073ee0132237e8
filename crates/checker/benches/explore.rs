//! States per second and bytes per state of the engine on 1 and 2 threads (DESIGN.md section 9):
//! the grid-of-agents reference model through the generic [`Model`] interface, and the
//! ten-machine transfer line as a composition with its nonblocking verdict.
//!
//! Besides criterion's timings, every benchmark prints one line with the model's states,
//! transitions, states per second (median of the samples) and peak bytes per state.

// The binaries' allocator (`cli`), so that this measures what they run.
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

use checker::families::{Grid, transfer_line};
use checker::{Checker, Composition, Model, Report};
use criterion::{Criterion, criterion_group, criterion_main};

fn summary(name: &str, space: u64, reports: &mut [Report]) {
    if reports.is_empty() {
        return;
    }
    reports.sort_by(|a, b| a.stats.seconds.total_cmp(&b.stats.seconds));
    let r = &reports[reports.len() / 2];
    println!(
        "{name}: {} states, {} transitions, median {:.4} s, {:.2} M states/s, {:.3} bytes/state \
         ({} visited bytes, {:.3} bits per potential state)",
        r.stats.states,
        r.stats.transitions,
        r.stats.seconds,
        r.stats.states_per_second / 1e6,
        r.stats.bytes_per_state,
        r.stats.visited_bytes,
        r.stats.visited_bytes as f64 * 8.0 / space as f64,
    );
}

/// Runs `model` on 1 and 2 threads; every run must find exactly `pinned` (states, transitions).
fn bench_model<M: Model<State = u64>>(
    c: &mut Criterion,
    name: &str,
    model: &M,
    nonblocking: bool,
    pinned: (u64, u64),
) {
    for threads in [1, 2] {
        let id = format!("{name}/{threads}t");
        let mut reports = Vec::new();
        c.bench_function(&id, |b| {
            b.iter(|| {
                let mut ch = Checker::new(model).threads(threads);
                if nonblocking {
                    ch = ch.nonblocking();
                }
                let r = ch.run().expect("runs");
                assert_eq!((r.stats.states, r.stats.transitions), pinned, "{name}");
                assert!(r.deadlock.holds());
                assert!(!nonblocking || r.nonblocking.as_ref().is_some_and(|v| v.holds()));
                reports.push(r);
            })
        });
        summary(&id, model.index_space().unwrap_or(0), &mut reports);
    }
}

fn benches(c: &mut Criterion) {
    // The reference grid: every placement of 3 distinct agents on 200 slots.
    bench_model(
        c,
        "grid",
        &Grid::reference(),
        false,
        (7_880_400, 107_656_560),
    );
    let line = transfer_line(10);
    let model = Composition::of(&line.iter().collect::<Vec<_>>()).expect("composes");
    bench_model(
        c,
        "transfer_line_nonblocking",
        &model,
        true,
        (524_288, 2_883_584),
    );
}

criterion_group! {
    name = group;
    config = Criterion::default().sample_size(10);
    targets = benches
}
criterion_main!(group);
