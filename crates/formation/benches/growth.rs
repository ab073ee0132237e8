//! Criterion benchmark of the refined closed loop's exploration (states per second) on small
//! partitions, N = 2 and 3; the full growth table comes from `examples/growth.rs`.

use criterion::{Criterion, criterion_group, criterion_main};
use formation::closedloop::{ClosedLoop, all_safe_tuples};
use formation::obligations::{check_closed_loop, pair_supervisors};
use formation::scenario::Design;
use formation::{Geometry, Partition, Point};

fn loop_of(offsets: &[Point], r_max: f64, n_r: usize, n_theta: usize) -> ClosedLoop {
    let p = Partition::new(r_max, n_r, n_theta).expect("valid partition");
    let g = Geometry::new(p, offsets.to_vec(), 3.0, 4.0 + p.max_diameter());
    ClosedLoop::new(
        g.clone(),
        pair_supervisors(Design::Paper, &g),
        &all_safe_tuples(&g),
    )
    .expect("closed loop fits")
}

fn growth(c: &mut Criterion) {
    let two = [Point::new(12.0, 10.0), Point::new(-12.0, -10.0)];
    let three = [
        Point::new(0.0, 20.0),
        Point::new(-20.0, -10.0),
        Point::new(20.0, -10.0),
    ];
    let mut group = c.benchmark_group("closed_loop");
    group.sample_size(10);
    for (name, cl) in [
        ("N2_nr6_nt9", loop_of(&two, 50.0, 6, 9)),
        ("N2_nr11_nt17", loop_of(&two, 50.0, 11, 17)),
        ("N3_nr4_nt9", loop_of(&three, 24.0, 4, 9)),
    ] {
        for threads in [1, 2] {
            group.bench_function(format!("{name}_t{threads}"), |b| {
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
