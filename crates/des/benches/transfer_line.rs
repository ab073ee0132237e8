//! The ten-machine transfer line of issue 2 (DESIGN.md section 9): build the 524,288-state
//! product of ten machines `I -s_i-> W -f_i-> I` (`s_i` controllable) and nine one-slot buffers
//! (`f_i` fills buffer `i`, `s_{i+1}` empties it), and decide its nonblocking.
//!
//! libFAUDES takes about 22 s for the two on this kind of machine (10.4 s `Parallel`, 11.5 s
//! `IsNonblocking`); `benches/compare_faudes.py` runs both on the same files in one run and prints
//! the ratio. The counts are pinned here and in `crates/oracle/tests/known_answers.rs`.

// The binaries' allocator (`cli`), so that this measures what they run.
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

use criterion::{Criterion, criterion_group, criterion_main};
use des::Automaton;
use des::compose::sync;
use des::families::transfer_line;
use des::nonblocking::is_nonblocking;

fn bench(c: &mut Criterion) {
    let line = transfer_line(10);
    let refs: Vec<&Automaton> = line.iter().collect();
    let product = sync(&refs);
    assert_eq!(product.num_states(), 524_288);
    assert_eq!(product.num_transitions(), 2_883_584);
    assert!(is_nonblocking(&product).holds());

    let mut g = c.benchmark_group("transfer_line_10");
    g.sample_size(20);
    g.bench_function("sync", |b| b.iter(|| sync(&refs)));
    g.bench_function("is_nonblocking", |b| b.iter(|| is_nonblocking(&product)));
    g.bench_function("sync_and_is_nonblocking", |b| {
        b.iter(|| is_nonblocking(&sync(&refs)).holds())
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
