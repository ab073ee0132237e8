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
use des::language::{Lang, is_included, language_equal};
use oracle::{Batch, Op, Oracle, Outcome, Report};
use std::io::Write as _;

use proptest::test_runner::TestRunner;

mod common;
use common::{cases, draw, runner};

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

/// One case of a generator-producing operation: the inputs, libFAUDES's operation, our result,
/// and whether both sides build the same construction (then state and transition counts must be
/// equal too).
struct Case {
    op: Op,
    inputs: Vec<Automaton>,
    ours: Automaton,
    same_counts: bool,
}

/// Draws `cases()` cases with `make`, runs them through libFAUDES in one batch and compares:
/// libFAUDES's `LanguageEquality` of its result and ours (marked and generated), our own
/// `language_equal` of the two the other way (marked and generated), and the counts.
///
/// Returns the number of cases whose result has at least one state (`None` when skipped).
fn compare_generators(
    tag: &str,
    what: &str,
    mut make: impl FnMut(usize, &mut TestRunner) -> Case,
) -> Option<usize> {
    let faudes = oracle()?;
    let mut r = runner(tag);
    let mut batch = Batch::new(tag).unwrap();
    let mut all = Vec::new();
    for i in 0..cases() {
        let case = make(i, &mut r);
        let refs: Vec<&Automaton> = case.inputs.iter().collect();
        batch
            .push_compared(case.op.clone(), &refs, &case.ours)
            .unwrap();
        all.push(case);
    }
    let outcomes = run(&faudes, &mut batch);
    let mut report = Report::new();
    let (mut states, mut largest, mut nonempty) = (0, 0, 0);
    for (job, (o, case)) in outcomes.iter().zip(&all).enumerate() {
        check_result(&mut report, job, o, case);
        states += case.ours.num_states();
        nonempty += usize::from(case.ours.num_states() > 0);
        largest = largest.max(
            case.inputs
                .iter()
                .map(Automaton::num_states)
                .max()
                .unwrap_or(0),
        );
    }
    let _ = writeln!(
        std::io::stderr(),
        "oracle: {what}: largest input {largest} states, {states} result states in all, \
         {nonempty} nonempty results"
    );
    report.finish(what, &mut batch);
    Some(nonempty)
}

/// Checks a generator-producing job (see [`compare_generators`]).
fn check_result(report: &mut Report, job: usize, o: &Outcome, case: &Case) {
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
    let theirs = o.output.as_ref().expect("a result generator was read back");
    for which in [Lang::Marked, Lang::Generated] {
        let v = language_equal(theirs, &case.ours, which);
        report.check(job, v.holds(), || {
            format!("{which:?} languages differ (our language_equal): {v:?}")
        });
    }
    if case.same_counts {
        let theirs = (o.states, o.transitions);
        let mine = (
            Some(case.ours.num_states()),
            Some(case.ours.num_transitions()),
        );
        report.check(job, theirs == mine, || {
            format!("states/transitions: ours {mine:?}, libFAUDES {theirs:?}")
        });
    }
}

/// Runs boolean cases: `make` gives the inputs, libFAUDES's operation and our verdicts (marked
/// answer, and generated answer where libFAUDES reports one); both verdicts must occur.
fn compare_verdicts(
    tag: &str,
    what: &str,
    mut make: impl FnMut(usize, &mut TestRunner) -> (Op, Vec<Automaton>, bool, Option<bool>),
) {
    let Some(faudes) = oracle() else { return };
    let mut r = runner(tag);
    let mut batch = Batch::new(tag).unwrap();
    let mut ours = Vec::new();
    for i in 0..cases() {
        let (op, inputs, verdict, generated) = make(i, &mut r);
        let refs: Vec<&Automaton> = inputs.iter().collect();
        batch.push(op, &refs).unwrap();
        ours.push((verdict, generated));
    }
    let outcomes = run(&faudes, &mut batch);
    let mut report = Report::new();
    for (job, (o, &(verdict, generated))) in outcomes.iter().zip(&ours).enumerate() {
        report.case();
        if let Some(e) = &o.error {
            report.disagree(job, format!("libFAUDES raised: {e}"));
            continue;
        }
        report.check(job, o.result == Some(verdict), || {
            format!("ours {verdict}, libFAUDES {:?}", o.result)
        });
        if generated.is_some() {
            report.check(job, o.generated == generated, || {
                format!("generated: ours {generated:?}, libFAUDES {:?}", o.generated)
            });
        }
    }
    let holds = ours.iter().filter(|v| v.0).count();
    let _ = writeln!(
        std::io::stderr(),
        "oracle: {what}: ours holds in {holds} of {} cases",
        ours.len()
    );
    assert!(
        ours.is_empty() || (holds > 0 && holds < ours.len()),
        "{what}: the cases must exercise both verdicts ({holds} of {} hold)",
        ours.len()
    );
    report.finish(what, &mut batch);
}

#[test]
fn sync_agrees_with_parallel() {
    compare_generators("sync", "sync vs Parallel", |i, r| {
        let det = i % 3 != 2;
        let a = draw(r, automaton(params(i, 60, det)));
        let b = draw(r, automaton(params(i + 7, 60, det)));
        let ours = des::compose::sync(&[&a, &b]);
        Case {
            op: Op::Parallel,
            inputs: vec![a, b],
            ours,
            same_counts: true,
        }
    });
}

#[test]
fn sync_of_three_agrees_with_parallel() {
    compare_generators("sync3", "sync of three vs Parallel", |i, r| {
        let inputs: Vec<Automaton> = (0..3)
            .map(|k| draw(r, automaton(params(i + k, 15, i % 4 != 3))))
            .collect();
        let refs: Vec<&Automaton> = inputs.iter().collect();
        let ours = des::compose::sync(&refs);
        Case {
            op: Op::Parallel,
            inputs,
            ours,
            same_counts: true,
        }
    });
}

#[test]
fn product_agrees_with_product() {
    compare_generators("product", "product vs Product", |i, r| {
        let det = i % 3 != 2;
        let a = draw(r, automaton(params(i, 60, det)));
        let b = draw(r, automaton(params(i + 3, 60, det)));
        let ours = des::compose::product(&a, &b);
        Case {
            op: Op::Product,
            inputs: vec![a, b],
            ours,
            same_counts: true,
        }
    });
}

#[test]
fn trim_agrees_with_trim() {
    compare_generators("trim", "trim vs Trim", |i, r| {
        let a = draw(r, automaton(params(i, 300, i % 2 == 0)));
        let ours = des::reach::trim(&a);
        Case {
            op: Op::Trim,
            inputs: vec![a],
            ours,
            same_counts: true,
        }
    });
}

#[test]
fn determinize_agrees_with_deterministic() {
    compare_generators("determinize", "determinize vs Deterministic", |i, r| {
        // Nondeterministic inputs (several initial states, several successors per event), with
        // a deterministic one every fifth case; large ones sparse so that subsets stay few.
        let mut p = params(i, 120, i % 5 == 4);
        if p.max_states > 50 && !p.deterministic {
            p.density = 12;
        }
        let a = draw(r, automaton(p));
        let ours = des::determinize::determinize(&a);
        Case {
            op: Op::Deterministic,
            inputs: vec![a],
            ours,
            same_counts: true,
        }
    });
}

#[test]
fn minimize_agrees_with_statemin() {
    compare_generators("minimize", "minimize vs StateMin", |i, r| {
        let mut p = params(i, 300, true);
        // Few events and much marking give many equivalent states.
        if i % 2 == 0 {
            p.pool = des::arbitrary::pool(2);
        }
        let a = draw(r, automaton(p));
        let ours = des::minimize::minimize(&a).expect("deterministic input");
        Case {
            op: Op::StateMin,
            inputs: vec![a],
            ours,
            same_counts: true,
        }
    });
}

/// The events of `a` kept by a projection: a pseudo-random nonempty proper subset when there are
/// at least two events (bit `k` of `pick` keeps event `k`).
fn kept_events(a: &Automaton, pick: u64) -> Vec<String> {
    let names: Vec<String> = a.alphabet().names().map(str::to_string).collect();
    let mut kept: Vec<String> = names
        .iter()
        .enumerate()
        .filter(|(k, _)| pick >> k & 1 == 1)
        .map(|(_, n)| n.clone())
        .collect();
    if kept.is_empty() {
        kept.push(names[0].clone());
    }
    if kept.len() == names.len() && names.len() > 1 {
        kept.pop();
    }
    kept
}

#[test]
fn project_observer_agrees_with_project() {
    compare_generators("project", "project (observer) vs Project", |i, r| {
        let mut p = params(i, 200, i % 3 != 2);
        if p.max_states > 50 && !p.deterministic {
            p.density = 10;
        }
        let a = draw(r, automaton(p));
        let pick = draw(r, 0..u64::MAX);
        let kept = kept_events(&a, pick);
        let names: Vec<&str> = kept.iter().map(String::as_str).collect();
        let ours = des::project::project_observer(&a, &names).expect("kept events are a's");
        // libFAUDES's Project numbers its subsets differently (sometimes more, sometimes fewer
        // states than the plain observer): compare the languages here, the minimal sizes below.
        Case {
            op: Op::Project(kept),
            inputs: vec![a],
            ours,
            same_counts: false,
        }
    });
}

#[test]
fn minimized_projection_agrees_with_project_then_statemin() {
    compare_generators(
        "project-min",
        "minimize(project) vs StateMin(Project)",
        |i, r| {
            let a = draw(r, automaton(params(i, 200, i % 3 != 2)));
            let pick = draw(r, 0..u64::MAX);
            let kept = kept_events(&a, pick);
            let names: Vec<&str> = kept.iter().map(String::as_str).collect();
            let observer = des::project::project_observer(&a, &names).expect("kept events are a's");
            let ours = des::minimize::minimize(&observer).expect("the observer is deterministic");
            Case {
                op: Op::ProjectStateMin(kept),
                inputs: vec![a],
                ours,
                same_counts: true,
            }
        },
    );
}

/// A plant over the whole event pool and a specification over part of it (lifted by both sides).
/// Plants are marked more often and specifications are denser than the default, so that many
/// supervisors are nonempty.
fn plant_and_spec(i: usize, r: &mut TestRunner) -> (Automaton, Automaton) {
    let mut pp = params(i, 80, true);
    pp.full_alphabet = true;
    pp.marked_percent = 60;
    let plant = draw(r, automaton(pp));
    let mut sp = params(i + 5, 40, true);
    sp.pool = plant.alphabet().clone();
    sp.full_alphabet = i % 2 == 0;
    sp.density = 75;
    sp.marked_percent = 60;
    let spec = draw(r, automaton(sp));
    (plant, spec)
}

#[test]
fn supcon_agrees_with_supcon() {
    let nonempty = compare_generators("supcon", "supcon vs SupCon", |i, r| {
        let (plant, spec) = plant_and_spec(i, r);
        let ours = des::control::supcon(&plant, &spec).expect("deterministic inputs");
        Case {
            op: Op::SupCon,
            inputs: vec![plant, spec],
            ours,
            same_counts: true,
        }
    });
    // Random specifications often leave no supervisor; enough cases must have one.
    if let Some(n) = nonempty {
        assert!(
            n >= cases() / 4,
            "only {n} of {} supervisors are nonempty",
            cases()
        );
    }
}

#[test]
fn is_controllable_agrees_with_is_controllable() {
    compare_verdicts(
        "controllable",
        "is_controllable vs IsControllable",
        |i, r| {
            let (plant, spec) = plant_and_spec(i, r);
            // Random specifications are rarely controllable: mix in supervisors (always controllable)
            // and sub-behaviours of the plant.
            let spec = match i % 4 {
                0 => des::control::supcon(&plant, &spec).expect("deterministic inputs"),
                1 => des::compose::product(&plant, &spec.with_events(plant.alphabet().events())),
                _ => spec,
            };
            let v = des::control::is_controllable(&plant, &spec).expect("deterministic inputs");
            (Op::IsControllable, vec![plant, spec], v.holds(), None)
        },
    );
}

#[test]
fn is_nonblocking_agrees_with_is_nonblocking() {
    compare_verdicts("nonblocking", "is_nonblocking vs IsNonblocking", |i, r| {
        let mut p = params(i, 300, i % 2 == 0);
        // Few marked states so that both verdicts are common.
        p.marked_percent = [3, 10, 40][i % 3];
        let a = draw(r, automaton(p));
        let v = des::nonblocking::is_nonblocking(&a).holds();
        (Op::IsNonblocking, vec![a], v, None)
    });
}

/// Two automata whose languages are often equal: the second is drawn at random, or is a
/// language-preserving rewrite of the first (determinized, minimized, or composed with itself).
fn language_pair(i: usize, r: &mut TestRunner) -> (Automaton, Automaton) {
    let mut p = params(i, 60, i % 2 == 0);
    if i % 7 == 0 {
        p.pool = des::arbitrary::pool(1);
    }
    let a = draw(r, automaton(p.clone()));
    let b = match i % 4 {
        0 => des::determinize::determinize(&a),
        1 => des::compose::sync(&[&a, &des::determinize::determinize(&a)]),
        _ => {
            p.max_states = p.max_states.min(4);
            draw(r, automaton(p))
        }
    };
    (a, b)
}

#[test]
fn language_equality_agrees_with_language_equality() {
    compare_verdicts("equality", "language_equal vs LanguageEquality", |i, r| {
        let (a, b) = language_pair(i, r);
        let m = language_equal(&a, &b, Lang::Marked).holds();
        let g = language_equal(&a, &b, Lang::Generated).holds();
        (Op::LanguageEquality, vec![a, b], m, Some(g))
    });
}

#[test]
fn language_inclusion_agrees_with_language_inclusion() {
    compare_verdicts("inclusion", "is_included vs LanguageInclusion", |i, r| {
        let (a, b) = language_pair(i, r);
        // A sub-behaviour of b on the left half of the time.
        let a = if i % 3 == 0 {
            des::compose::product(&a, &b)
        } else {
            a
        };
        let m = is_included(&a, &b, Lang::Marked).holds();
        let g = is_included(&a, &b, Lang::Generated).holds();
        (Op::LanguageInclusion, vec![a, b], m, Some(g))
    });
}
