//! Differential tests of the `des` operations against libFAUDES (issue 2, "How it is checked"):
//! for every operation, at least 500 random automata (deterministic seed), our result and
//! libFAUDES's on the same `.gen` files, compared by language (libFAUDES's `LanguageEquality` on
//! marked and generated languages), by verdict and, where both sides build the same construction,
//! by state and transition counts. Zero disagreements are allowed; a disagreement fails with the
//! case files' paths and contents. Without a libFAUDES set-up the tests print
//! `oracle::SKIP_MESSAGE` and pass, unless `AVIARY_REQUIRE_ORACLE=1` (`cargo xtask test`).
//!
//! `AVIARY_ORACLE_CASES` overrides the number of cases per operation (default 500).

use des::Automaton;
use des::arbitrary::{Params, automaton};
use oracle::{Batch, Op, Oracle, Outcome, Report};
use proptest::strategy::{Strategy, ValueTree};
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};

fn cases() -> usize {
    std::env::var("AVIARY_ORACLE_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(500)
}

/// A runner with a fixed seed per operation, so every run draws the same automata.
fn runner(tag: &str) -> TestRunner {
    let mut seed = [0u8; 32];
    for (i, b) in tag.bytes().enumerate() {
        seed[i % 32] ^= b;
    }
    TestRunner::new_with_rng(
        Config::default(),
        TestRng::from_seed(RngAlgorithm::ChaCha, &seed),
    )
}

fn draw<S: Strategy>(runner: &mut TestRunner, s: S) -> S::Value {
    s.new_tree(runner)
        .expect("automaton strategies always generate")
        .current()
}

/// The size mix of case `i`: mostly small automata (where the corner cases live), a quarter
/// medium and one in ten large, up to `large` states.
fn max_states(i: usize, large: usize) -> usize {
    match i % 10 {
        0 => large,
        1..=3 => (large / 6).max(8),
        _ => 6,
    }
}

/// Event pools of 2 to 6 events (`b` and `e` uncontrollable, the rest controllable).
fn events(i: usize) -> usize {
    2 + (i / 10) % 5
}

fn params(i: usize, large: usize, deterministic: bool) -> Params {
    let mut p = if deterministic {
        Params::deterministic(events(i), max_states(i, large))
    } else {
        Params::nondeterministic(events(i), max_states(i, large))
    };
    // Sparser large automata keep the languages interesting (not everything reaches everything).
    if max_states(i, large) > 50 {
        p.density = if deterministic { 35 } else { 25 };
    }
    p
}

fn oracle() -> Option<Oracle> {
    Oracle::for_tests()
}

fn run(faudes: &Oracle, batch: &mut Batch) -> Vec<Outcome> {
    faudes
        .run(batch)
        .unwrap_or_else(|e| panic!("oracle run failed: {e}"))
}

/// Checks a generator-producing job: libFAUDES ran, its result has our languages (its own
/// `LanguageEquality`, marked and generated) and, when `counts` is set, our state and transition
/// counts.
fn check_result(report: &mut Report, job: usize, o: &Outcome, ours: &Automaton, counts: bool) {
    report.case();
    if let Some(e) = &o.error {
        report.disagree(job, format!("libFAUDES raised: {e}"));
        return;
    }
    report.check(job, o.marked_equal == Some(true), || {
        "marked languages differ (libFAUDES LanguageEquality)".into()
    });
    report.check(job, o.generated_equal == Some(true), || {
        "generated languages differ (libFAUDES LanguageEquality)".into()
    });
    if counts {
        let theirs = (o.states, o.transitions);
        let mine = (Some(ours.num_states()), Some(ours.num_transitions()));
        report.check(job, theirs == mine, || {
            format!("states/transitions: ours {mine:?}, libFAUDES {theirs:?}")
        });
    }
}

/// Checks a boolean job against our verdict.
fn check_verdict(report: &mut Report, job: usize, o: &Outcome, what: &str, ours: bool) {
    report.case();
    match (&o.error, o.result) {
        (Some(e), _) => report.disagree(job, format!("libFAUDES raised: {e}")),
        (None, theirs) => report.check(job, theirs == Some(ours), || {
            format!("{what}: ours {ours}, libFAUDES {theirs:?}")
        }),
    }
}

#[test]
fn sync_agrees_with_parallel() {
    let Some(faudes) = oracle() else { return };
    let mut r = runner("sync");
    let mut batch = Batch::new("sync").unwrap();
    let mut ours = Vec::new();
    for i in 0..cases() {
        let det = i % 3 != 2;
        let a = draw(&mut r, automaton(params(i, 60, det)));
        let b = draw(&mut r, automaton(params(i + 7, 60, det)));
        let s = des::compose::sync(&[&a, &b]);
        batch.push_compared(Op::Parallel, &[&a, &b], &s).unwrap();
        ours.push(s);
    }
    let outcomes = run(&faudes, &mut batch);
    let mut report = Report::new();
    for (job, (o, s)) in outcomes.iter().zip(&ours).enumerate() {
        check_result(&mut report, job, o, s, true);
    }
    report.finish("sync vs Parallel", &mut batch);
}

#[test]
fn sync_of_three_agrees_with_parallel() {
    let Some(faudes) = oracle() else { return };
    let mut r = runner("sync3");
    let mut batch = Batch::new("sync3").unwrap();
    let mut ours = Vec::new();
    for i in 0..cases() {
        let ops: Vec<Automaton> = (0..3)
            .map(|k| draw(&mut r, automaton(params(i + k, 15, true))))
            .collect();
        let refs: Vec<&Automaton> = ops.iter().collect();
        let s = des::compose::sync(&refs);
        batch.push_compared(Op::Parallel, &refs, &s).unwrap();
        ours.push(s);
    }
    let outcomes = run(&faudes, &mut batch);
    let mut report = Report::new();
    for (job, (o, s)) in outcomes.iter().zip(&ours).enumerate() {
        check_result(&mut report, job, o, s, true);
    }
    report.finish("sync of three vs Parallel", &mut batch);
}

#[test]
fn product_agrees_with_product() {
    let Some(faudes) = oracle() else { return };
    let mut r = runner("product");
    let mut batch = Batch::new("product").unwrap();
    let mut ours = Vec::new();
    for i in 0..cases() {
        let det = i % 3 != 2;
        let a = draw(&mut r, automaton(params(i, 60, det)));
        let b = draw(&mut r, automaton(params(i + 3, 60, det)));
        let p = des::compose::product(&a, &b);
        batch.push_compared(Op::Product, &[&a, &b], &p).unwrap();
        ours.push(p);
    }
    let outcomes = run(&faudes, &mut batch);
    let mut report = Report::new();
    for (job, (o, p)) in outcomes.iter().zip(&ours).enumerate() {
        check_result(&mut report, job, o, p, true);
    }
    report.finish("product vs Product", &mut batch);
}

#[test]
fn trim_agrees_with_trim() {
    let Some(faudes) = oracle() else { return };
    let mut r = runner("trim");
    let mut batch = Batch::new("trim").unwrap();
    let mut ours = Vec::new();
    for i in 0..cases() {
        let a = draw(&mut r, automaton(params(i, 300, i % 2 == 0)));
        let t = des::reach::trim(&a);
        batch.push_compared(Op::Trim, &[&a], &t).unwrap();
        ours.push(t);
    }
    let outcomes = run(&faudes, &mut batch);
    let mut report = Report::new();
    for (job, (o, t)) in outcomes.iter().zip(&ours).enumerate() {
        check_result(&mut report, job, o, t, true);
    }
    report.finish("trim vs Trim", &mut batch);
}

#[test]
fn is_nonblocking_agrees_with_is_nonblocking() {
    let Some(faudes) = oracle() else { return };
    let mut r = runner("nonblocking");
    let mut batch = Batch::new("nonblocking").unwrap();
    let mut ours = Vec::new();
    for i in 0..cases() {
        let mut p = params(i, 300, i % 2 == 0);
        // Few marked states so that both verdicts are common.
        p.marked_percent = [3, 10, 40][i % 3];
        let a = draw(&mut r, automaton(p));
        batch.push(Op::IsNonblocking, &[&a]).unwrap();
        ours.push(des::nonblocking::is_nonblocking(&a).holds());
    }
    let outcomes = run(&faudes, &mut batch);
    let mut report = Report::new();
    for (job, (o, &nb)) in outcomes.iter().zip(&ours).enumerate() {
        check_verdict(&mut report, job, o, "nonblocking", nb);
    }
    let holds = ours.iter().filter(|&&b| b).count();
    assert!(
        holds > 0 && holds < ours.len(),
        "the cases must exercise both verdicts"
    );
    report.finish("is_nonblocking vs IsNonblocking", &mut batch);
}
