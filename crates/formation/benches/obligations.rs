//! Criterion benchmark of the slowest rows of `verify` on the built-in paper scenario
//! (`models/paper.toml`): obligation 1 (`kf-controllable`), obligation 3 of the corrected design
//! (`decomposable`, the direct test of [`formation::split`] with the sharing searches) and
//! obligation 5 (`bisimilar`) of both designs, each as [`formation::obligations::run`] computes
//! the row (one formation, one design, that obligation only), on the default thread count; and
//! obligation 6 on phase 1 (`collision-free`, whose run decides every obligation-6 property:
//! the exploration, nonblocking and convergence) of both designs on 1 and 2 threads (issue 10's
//! target: the paper design's 510,592 states).

// The binaries' allocator (`cli`), so that this measures what they run.
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use formation::design::DesignName as Design;
use formation::obligation::Obligation;
use formation::obligations::{Options, run};
use formation::scenario::Scenario;

/// The paper scenario reduced to `design` and the formation `formation` (`None`: all).
fn scenario(design: Design, formation: Option<&str>) -> Scenario {
    let mut s = Scenario::paper();
    s.designs = vec![design];
    if let Some(f) = formation {
        s.formations.retain(|x| x.name == f);
    }
    s
}

fn rows(c: &mut Criterion) {
    let mut group = c.benchmark_group("obligations");
    group
        .sample_size(10)
        .warm_up_time(Duration::from_millis(100))
        .measurement_time(Duration::from_secs(2));
    let cases = [
        (
            "kf_controllable",
            Design::Paper,
            None,
            Obligation::KfControllable,
            0,
        ),
        (
            "decomposable_corrected_phase1",
            Design::Corrected,
            Some("phase1"),
            Obligation::Decomposable,
            0,
        ),
        (
            "bisimilar_paper",
            Design::Paper,
            None,
            Obligation::Bisimilar,
            0,
        ),
        (
            "bisimilar_corrected_phase1",
            Design::Corrected,
            Some("phase1"),
            Obligation::Bisimilar,
            0,
        ),
        (
            "closed_loop_paper_phase1_t1",
            Design::Paper,
            Some("phase1"),
            Obligation::CollisionFree,
            1,
        ),
        (
            "closed_loop_paper_phase1_t2",
            Design::Paper,
            Some("phase1"),
            Obligation::CollisionFree,
            2,
        ),
        (
            "closed_loop_corrected_phase1_t1",
            Design::Corrected,
            Some("phase1"),
            Obligation::CollisionFree,
            1,
        ),
        (
            "closed_loop_corrected_phase1_t2",
            Design::Corrected,
            Some("phase1"),
            Obligation::CollisionFree,
            2,
        ),
    ];
    for (id, design, formation, only, threads) in cases {
        let s = scenario(design, formation);
        let options = Options {
            threads,
            max_states: None,
            only: vec![only],
            progress: None,
            vertex_conditions: None,
        };
        group.bench_function(id, |b| {
            b.iter(|| {
                let report = run(&s, &options).expect("the paper scenario runs");
                assert!(report.rows.iter().all(|r| r.meets_expectation));
                report.rows.len()
            })
        });
    }
    group.finish();
}

criterion_group!(benches, rows);
criterion_main!(benches);
