//! Criterion benchmark of obligation 6 on the refined closed loop (exploration from every safe
//! tuple of regions, transition graph, nonblocking, convergence) for the corrected design at a
//! few sizes, on 1 and 2 threads (DESIGN.md section 9). The growth table over the whole
//! `(n_r, n_theta, N)` grid is `examples/growth.rs`; this bench derives its parameters the
//! same way (`d_alarm = d_safe + largest region diameter + 1 m`, offsets scaled until the first
//! circles are `d_alarm + 1 m` apart) and loads them through `Scenario::parse`.

// The binaries' allocator (`cli`), so that this measures what they run.
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use formation::Partition;
use formation::closedloop::ClosedLoop;
use formation::closedloop::all_safe_tuples;
use formation::design::{Design, corrected::Corrected};
use formation::obligations::check_closed_loop;
use formation::scenario::Scenario;

/// The corrected design's closed loop for `n` followers (the paper's phase-1 offsets or the
/// triangle of `models/three.toml`, scaled) on the `(50 m, n_r, n_theta)` partition.
fn loop_of(n: usize, n_r: usize, n_theta: usize) -> ClosedLoop {
    let p = Partition::new(50.0, n_r, n_theta).expect("valid partition");
    let d_safe = 3.0;
    let d_alarm = d_safe + p.max_diameter() + 1.0;
    let (base, d_min): (&[[f64; 2]], f64) = if n == 2 {
        (&[[12.0, 10.0], [-12.0, -10.0]], 24.0f64.hypot(20.0))
    } else {
        (
            &[[0.0, 20.0], [-20.0, -10.0], [20.0, -10.0]],
            20.0f64.hypot(30.0),
        )
    };
    let r1 = 50.0 / (n_r - 1) as f64;
    let scale = ((d_alarm + 2.0 * r1 + 1.0) / d_min).max(1.0);
    let list = |v: Vec<[f64; 2]>| {
        v.iter()
            .map(|o| format!("[{:?}, {:?}]", o[0], o[1]))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let text = format!(
        "name = \"bench\"\ndesigns = [\"corrected\"]\n\
         [partition]\nr_max = 50.0\nn_r = {n_r}\nn_theta = {n_theta}\n\
         [safety]\nd_safe = {d_safe:?}\nd_alarm = {d_alarm:?}\nu_max = 1.5\n\
         [[formation]]\nname = \"f\"\noffsets = [{}]\ninitial = [{}]\n",
        list(base.iter().map(|o| [o[0] * scale, o[1] * scale]).collect()),
        list(vec![[1.0, 1.0]; n])
    );
    let s = Scenario::parse(&text).expect("the derived scenario passes validation");
    let g = s.geometry(&s.formations[0]).expect("a valid formation");
    let initial = all_safe_tuples(&g);
    Corrected
        .narrow_closed_loop(g, &initial)
        .expect("closed loop fits")
}

fn growth(c: &mut Criterion) {
    let mut group = c.benchmark_group("closed_loop");
    group
        .sample_size(10)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(3));
    for (n, n_r, n_theta) in [(2, 6, 9), (2, 11, 17), (2, 11, 33), (3, 6, 9)] {
        let cl = loop_of(n, n_r, n_theta);
        for threads in [1, 2] {
            group.bench_function(format!("N{n}_nr{n_r}_nt{n_theta}_t{threads}"), |b| {
                b.iter(|| {
                    check_closed_loop(&cl, threads, None, None)
                        .expect("runs")
                        .stats
                        .states
                })
            });
        }
    }
    group.finish();
}

criterion_group!(benches, growth);
criterion_main!(benches);
