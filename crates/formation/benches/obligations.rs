//! Criterion benchmark of the slowest rows of `verify` on the built-in paper scenario
//! (`models/paper.toml`): obligation 1 (`kf-controllable`), obligation 3 of the corrected design
//! (`decomposable`, the direct test of [`formation::split`] with the sharing searches) and
//! obligation 5 (`bisimilar`) of both designs, each as [`formation::obligations::run`] computes
//! the row (one formation, one design, that obligation only), on the default thread count.

use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use formation::obligations::{Options, run};
use formation::scenario::{Design, Scenario};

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
        ("kf_controllable", Design::Paper, None, "kf-controllable"),
        (
            "decomposable_corrected_phase1",
            Design::Corrected,
            Some("phase1"),
            "decomposable",
        ),
        ("bisimilar_paper", Design::Paper, None, "bisimilar"),
        (
            "bisimilar_corrected_phase1",
            Design::Corrected,
            Some("phase1"),
            "bisimilar",
        ),
    ];
    for (id, design, formation, only) in cases {
        let s = scenario(design, formation);
        let options = Options {
            threads: 0,
            max_states: None,
            only: vec![only.to_string()],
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
