//! The smallest disagreements between Lemma 5's conditions and the direct test found by
//! `decompose_theorem.rs`, pinned as named cases (docs/decompose.md, "Findings").

use des::automaton::from_lists;
use des::decompose::{Agents, Direction, Options, Projection, Report, check};
use des::{Automaton, Verdict};

fn report(a: &Automaton, sets: &[&[&str]]) -> Report {
    let sets: Vec<Vec<&str>> = sets.iter().map(|s| s.to_vec()).collect();
    check(a, &Agents::new(a, &sets).unwrap(), &Options::default()).unwrap()
}

fn strings(s: &[&str]) -> Vec<String> {
    s.iter().map(|x| x.to_string()).collect()
}

/// Finding 1: DC4 is not necessary. Agent 1 sees every event, so its local automaton is `A`
/// itself and masks the nondeterminism of agent 2's quotient: `A ≅ P1(A) || P2(A)` in both
/// forms although DC4 fails (random case: 3 states, 5 transitions).
fn dc4_not_necessary() -> Automaton {
    from_lists(
        "dc4_not_necessary",
        &[
            ("q0", "a", "q1"),
            ("q0", "b", "q1"),
            ("q0", "c", "q2"),
            ("q1", "b", "q2"),
            ("q2", "b", "q2"),
        ],
        &["q0"],
        &[],
        &[],
    )
}

#[test]
fn finding_dc4_is_not_necessary() {
    let r = report(&dc4_not_necessary(), &[&["a", "b", "c"], &["b", "c"]]);
    assert!(r.dc1.holds() && r.dc2.holds());
    assert!(r.quotient.dc3.holds());
    let w = r.quotient.dc4.witness().expect("P2(A) branches on b");
    assert_eq!(w.agent, 2);
    assert_eq!(w.state, "{q0,q1}");
    assert_eq!(w.event, "b");
    assert_eq!(w.separating, strings(&["c"]));
    assert!(!r.conditions_hold(Projection::Quotient));
    assert!(
        r.quotient.direct.holds(),
        "yet A is bisimilar to the quotient team"
    );
    assert!(r.observer.direct.holds());
    assert!(r.conditions_hold(Projection::Observer));
    insta::assert_snapshot!(r.render(Projection::Quotient));
}

/// Finding 2: the printed conditions, with DC3 read on the strings of `A` (as printed) and DC4 on
/// the paper's quotient projections, all hold, yet `A ≇ P1(A) || P2(A)` for the quotient
/// projections: each quotient collapses to one state and lets the team do `a c`. With observer
/// projections `A` is decomposable (random case: 2 states, 5 transitions).
fn quotient_not_sufficient() -> Automaton {
    from_lists(
        "quotient_not_sufficient",
        &[
            ("q0", "c", "q0"),
            ("q0", "a", "q1"),
            ("q0", "b", "q1"),
            ("q1", "a", "q1"),
            ("q1", "b", "q1"),
        ],
        &["q0"],
        &[],
        &[],
    )
}

#[test]
fn finding_printed_conditions_are_not_sufficient_for_the_quotient_projection() {
    let r = report(&quotient_not_sufficient(), &[&["a", "c"], &["b", "c"]]);
    assert!(r.dc1.holds() && r.dc2.holds());
    // DC3 on the strings of A (the observer team's language is L(A)) and DC4 on the quotients.
    assert!(r.observer.dc3.holds());
    assert!(r.quotient.dc4.holds());
    for l in &r.quotient.locals {
        assert_eq!((l.num_states(), l.num_transitions()), (1, 2));
    }
    let d = r
        .quotient
        .direct
        .witness()
        .expect("the quotient team can do a c");
    assert_eq!(d.trace, strings(&["a", "c"]));
    assert_eq!(d.direction, Direction::TeamOnly);
    // Our DC3 in the quotient form (the exact inclusion for those automata) does catch it.
    let w = r.quotient.dc3.witness().expect("a c is illegal");
    assert_eq!(w.trace, strings(&["a", "c"]));
    assert_eq!(w.sources[0], None, "a c is no projection of a string of A");
    assert!(r.observer.direct.holds());
    assert_eq!(r.differences.iter().filter(|d| d.is_some()).count(), 2);
    assert!(matches!(r.quotient.direct, Verdict::Violated(_)));
    insta::assert_snapshot!(r.render(Projection::Quotient));
}
