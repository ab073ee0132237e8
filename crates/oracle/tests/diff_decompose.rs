//! Differential test of the direct decomposability test (issue 3) against libFAUDES: on 500
//! random deterministic automata with random two-agent event splits (and 100 with three agents),
//! our verdict `A ≅ P_1(A) || ... || P_n(A)` with observer projections against libFAUDES's
//! `LanguageEquality(A, Parallel(Project(A, E_1), ..., Project(A, E_n)))` on generated languages;
//! libFAUDES also compares its composition's languages with ours. Zero disagreements are allowed.
//! Without a libFAUDES set-up the test prints `oracle::SKIP_MESSAGE` and passes, unless
//! `AVIARY_REQUIRE_ORACLE=1` (`cargo xtask test`).
//!
//! `AVIARY_ORACLE_CASES` overrides the number of two-agent cases (default 500).

use des::Automaton;
use des::arbitrary::{Params, automaton};
use des::compose::sync;
use des::decompose::{Agents, Options, Projection, check};
use oracle::{Batch, Op, Oracle, Report};

use proptest::test_runner::TestRunner;

mod common;
use common::{cases, draw, runner};

/// Case `i`: mostly small automata (where decomposability is decided by few strings), one in
/// five up to 20 states; 3 to 5 events, all used.
fn params(i: usize) -> Params {
    let states = if i % 5 == 0 { 20 } else { 6 };
    Params {
        full_alphabet: true,
        ..Params::deterministic(3 + (i / 5) % 3, states)
    }
}

/// A random split of `a`'s events between `n` agents: every event goes to one agent (chance
/// `2n/(2n+1)`, uniformly) or to all (shared events are rarer, so that fewer cases are
/// trivially decomposable).
fn split(a: &Automaton, runner: &mut TestRunner, n: usize) -> Vec<Vec<String>> {
    let mut sets = vec![Vec::new(); n];
    for e in a.alphabet().names() {
        let roll = draw(runner, 0..=2 * n);
        let who = if roll == 2 * n { n } else { roll % n };
        for (i, set) in sets.iter_mut().enumerate() {
            if who == n || who == i {
                set.push(e.to_string());
            }
        }
    }
    sets
}

fn compare(tag: &str, agents: usize, count: usize) {
    let Some(faudes) = Oracle::for_tests() else {
        return;
    };
    let mut r = runner(tag);
    let mut batch = Batch::new(tag).expect("a batch directory");
    let mut ours = Vec::new();
    for i in 0..count {
        let a = draw(&mut r, automaton(params(i)));
        let sets = split(&a, &mut r, agents);
        let resolved = Agents::new(&a, &sets).expect("every event is in a set");
        let report = check(&a, &resolved, &Options::default()).expect("deterministic");
        let team = sync(&report.observer.locals.iter().collect::<Vec<_>>());
        let job = batch
            .push_compared(Op::DecomposableDirect(sets), &[&a], &team)
            .expect("the case files are written");
        ours.push((
            job,
            report.observer.direct.holds(),
            report.conditions_hold(Projection::Observer),
        ));
    }
    let outcomes = faudes
        .run(&mut batch)
        .unwrap_or_else(|e| panic!("oracle run failed: {e}"));
    let mut rep = Report::new();
    let mut decomposable = 0;
    for (job, holds, conditions) in ours {
        let o = &outcomes[job];
        rep.case();
        if let Some(err) = &o.error {
            rep.disagree(job, format!("libFAUDES raised: {err}"));
            continue;
        }
        decomposable += usize::from(holds);
        rep.check(job, o.generated == Some(holds), || {
            format!("direct test: ours {holds}, libFAUDES {:?}", o.generated)
        });
        rep.check(job, o.generated_equal == Some(true), || {
            "our observer team and libFAUDES's Parallel(Project...) differ in language".into()
        });
        rep.check(job, conditions == holds, || {
            format!("observer-form DC1-DC4 {conditions}, direct test {holds}")
        });
    }
    eprintln!("oracle: {tag}: {decomposable} of {count} cases decomposable");
    rep.finish(
        &format!("decomposable_direct ({agents} agents)"),
        &mut batch,
    );
}

#[test]
fn direct_test_agrees_with_libfaudes_two_agents() {
    compare("decompose-2", 2, cases());
}

#[test]
fn direct_test_agrees_with_libfaudes_three_agents() {
    compare("decompose-3", 3, 100);
}
