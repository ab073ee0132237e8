//! The parallel checker against libFAUDES (issue 4, "How it is checked"): on 200 random
//! compositions of 2 to 6 automata (deterministic seed; half of them nondeterministic), the
//! reachable states and transitions of the on-the-fly exploration must equal those of
//! libFAUDES's `Parallel`, and the checker's nonblocking verdict must equal `IsNonblocking` of
//! that product. Without a libFAUDES set-up the test prints `oracle::SKIP_MESSAGE` and passes,
//! unless `AVIARY_REQUIRE_ORACLE=1`.
//!
//! `AVIARY_ORACLE_CASES` overrides the number of compositions (default 200).

use checker::Composition;
use des::Automaton;
use des::arbitrary::{Params, automaton};
use oracle::{Batch, Op, Oracle, Report};
use proptest::strategy::{Strategy, ValueTree};
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};

fn cases() -> usize {
    std::env::var("AVIARY_ORACLE_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(200)
}

fn composition(runner: &mut TestRunner, i: usize) -> Vec<Automaton> {
    let n = 2 + i % 5;
    let mut p = if i % 2 == 0 {
        Params::deterministic(3 + i % 4, 4 + i % 5)
    } else {
        Params::nondeterministic(3 + i % 4, 4 + i % 5)
    };
    p.density = 70;
    p.marked_percent = 85;
    (0..n)
        .map(|k| {
            automaton(p.clone())
                .new_tree(runner)
                .expect("automaton strategies always generate")
                .current()
                .with_name(format!("A{k}"))
        })
        .collect()
}

#[test]
fn checker_agrees_with_libfaudes_parallel_and_is_nonblocking() {
    let Some(faudes) = Oracle::for_tests() else {
        return;
    };
    let mut runner = TestRunner::new_with_rng(
        Config::default(),
        TestRng::from_seed(RngAlgorithm::ChaCha, &[4u8; 32]),
    );
    let mut batch = Batch::new("checker").unwrap();
    let mut ours = Vec::new();
    for i in 0..cases() {
        let automata = composition(&mut runner, i);
        let refs: Vec<&Automaton> = automata.iter().collect();
        let model = Composition::of(&refs).expect("small compositions fit");
        let report = model.checker().threads(2).nonblocking().run().unwrap();
        batch.push(Op::ParallelStats, &refs).unwrap();
        ours.push(report);
    }
    let outcomes = faudes
        .run(&mut batch)
        .unwrap_or_else(|e| panic!("oracle run failed: {e}"));
    let mut report = Report::new();
    let mut blocking = 0;
    let mut states = 0;
    for (job, (o, r)) in outcomes.iter().zip(&ours).enumerate() {
        report.case();
        report.check(job, o.error.is_none(), || {
            format!("libFAUDES: {:?}", o.error)
        });
        report.check(job, o.states == Some(r.stats.states as usize), || {
            format!(
                "states: libFAUDES {:?}, checker {}",
                o.states, r.stats.states
            )
        });
        report.check(
            job,
            o.transitions == Some(r.stats.transitions as usize),
            || {
                format!(
                    "transitions: libFAUDES {:?}, checker {}",
                    o.transitions, r.stats.transitions
                )
            },
        );
        let nb = r.nonblocking.as_ref().expect("requested");
        blocking += nb.is_violated() as usize;
        states += r.stats.states;
        report.check(job, !matches!(nb, des::Verdict::Unknown(_)), || {
            format!("checker nonblocking unknown: {nb:?}")
        });
        report.check(job, o.result == Some(nb.holds()), || {
            format!(
                "nonblocking: libFAUDES {:?}, checker {}",
                o.result,
                nb.word()
            )
        });
    }
    eprintln!(
        "diff_checker: {} compositions, {blocking} blocking, {states} states in all",
        report.cases()
    );
    report.finish("checker vs Parallel + IsNonblocking", &mut batch);
}
