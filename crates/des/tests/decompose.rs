//! Decomposability (the paper's Lemma 5, MATH.md 2.5): the unit automata with known answers,
//! their witness reports as snapshots, and the error cases.

use des::automaton::from_lists;
use des::compose::sync;
use des::decompose::{
    Agents, Direction, Options, Projection, Report, check, dc1, dc2, dc3, dc4, direct,
    local_automata,
};
use des::{Automaton, DesError, Verdict};

fn automaton(transitions: &[(&str, &str, &str)]) -> Automaton {
    from_lists("A", transitions, &["q0"], &[], &[])
}

fn report(a: &Automaton, sets: &[&[&str]]) -> Report {
    let sets: Vec<Vec<&str>> = sets.iter().map(|s| s.to_vec()).collect();
    let agents = Agents::new(a, &sets).expect("valid agents");
    check(a, &agents, &Options::default()).expect("deterministic automaton")
}

fn strings(s: &[&str]) -> Vec<String> {
    s.iter().map(|x| x.to_string()).collect()
}

/// The choice counterexample: `a` and `b` from the initial state and nothing after.
fn choice() -> Automaton {
    automaton(&[("q0", "a", "q1"), ("q0", "b", "q2")])
}

/// The order failure of MATH.md 2.5: `c` after `a b` but not after `b a`.
fn order() -> Automaton {
    automaton(&[
        ("q0", "a", "q1"),
        ("q1", "b", "q3"),
        ("q3", "c", "q4"),
        ("q0", "b", "q2"),
        ("q2", "a", "q5"),
    ])
}

/// The interleaving failure through the shared event `sigma`.
fn interleaving() -> Automaton {
    automaton(&[
        ("q0", "x", "q1"),
        ("q1", "sigma", "q2"),
        ("q0", "sigma", "q3"),
        ("q3", "y", "q4"),
    ])
}

/// The full diamond.
fn diamond() -> Automaton {
    automaton(&[
        ("q0", "a", "q1"),
        ("q1", "b", "q3"),
        ("q0", "b", "q2"),
        ("q2", "a", "q3"),
    ])
}

#[test]
fn choice_counterexample_fails_dc1() {
    let r = report(&choice(), &[&["a"], &["b"]]);
    let w = r.dc1.witness().expect("DC1 is violated");
    assert_eq!(w.state, "q0");
    assert!(w.reached_by.is_empty());
    assert_eq!((w.e1.as_str(), w.e2.as_str()), ("a", "b"));
    assert_eq!(w.e1_agents, vec![1]);
    assert_eq!(w.e2_agents, vec![2]);
    assert_eq!(
        w.missing,
        [["a", "b"], ["b", "a"]].map(|p| p.map(String::from))
    );
    // Neither order is defined, so DC2 (an equivalence) holds.
    assert!(r.dc2.holds());
    let w3 = r.observer.dc3.witness().expect("the team can do a b");
    assert_eq!(w3.trace, strings(&["a", "b"]));
    assert!(!w3.uses_shared);
    assert_eq!(
        w3.sources,
        vec![Some(strings(&["a"])), Some(strings(&["b"]))]
    );
    assert!(r.observer.dc4.holds());
    assert!(r.quotient.dc4.holds());
    for form in [&r.observer, &r.quotient] {
        let d = form.direct.witness().expect("not decomposable");
        assert_eq!(d.trace, strings(&["a", "b"]));
        assert_eq!(d.direction, Direction::TeamOnly);
        assert_eq!(d.state, "q1");
    }
    assert!(!r.conditions_hold(Projection::Quotient));
    assert_eq!(r.differences, vec![None, None]);
}

#[test]
fn order_failure_fails_dc2() {
    let r = report(&order(), &[&["a", "c"], &["b"]]);
    assert!(r.dc1.holds(), "both orders of a, b exist at q0");
    let w = r.dc2.witness().expect("DC2 is violated");
    assert_eq!(w.state, "q0");
    assert_eq!(w.defined, ["a".to_string(), "b".to_string()]);
    assert_eq!(w.undefined, ["b".to_string(), "a".to_string()]);
    assert_eq!(w.separating, strings(&["c"]));
    // The shortest illegal string is "a c": agent 1 does c after a without waiting for b.
    let w3 = r.observer.dc3.witness().expect("the team can do a c");
    assert_eq!(w3.trace, strings(&["a", "c"]));
    assert_eq!(w3.state, "q1");
    assert!(!w3.uses_shared);
    assert_eq!(
        w3.sources,
        vec![Some(strings(&["a", "b", "c"])), Some(Vec::new())]
    );
    assert_eq!(
        r.observer.direct.witness().map(|d| d.trace.clone()),
        Some(strings(&["a", "c"]))
    );
    // MATH.md's "b a c" is illegal too.
    let team = sync(&r.observer.locals.iter().collect::<Vec<_>>());
    assert!(team.run_names(&["b", "a", "c"]).is_some());
    assert!(order().run_names(&["b", "a", "c"]).is_none());
    assert!(!r.quotient.direct.holds());
}

#[test]
fn interleaving_through_a_shared_event_fails_dc3_and_quotient_dc4() {
    let a = interleaving();
    let r = report(&a, &[&["x", "sigma"], &["y", "sigma"]]);
    assert!(r.dc1.holds(), "only one private event is enabled anywhere");
    assert!(r.dc2.holds());
    for form in [&r.observer, &r.quotient] {
        let w = form.dc3.witness().expect("the team can do x sigma y");
        assert_eq!(w.trace, strings(&["x", "sigma", "y"]));
        assert_eq!(w.state, "q2");
        assert!(w.uses_shared);
        assert_eq!(
            w.projections,
            vec![strings(&["x", "sigma"]), strings(&["sigma", "y"])]
        );
        assert_eq!(
            w.sources,
            vec![
                Some(strings(&["x", "sigma"])),
                Some(strings(&["sigma", "y"]))
            ]
        );
        assert!(!form.direct.holds());
    }
    // The observer is deterministic; agent 2's quotient merges q0 and q1 (x is silent for it)
    // and branches on sigma into {q2} (dead) and {q3} (can do y).
    assert!(r.observer.dc4.holds());
    let w4 = r.quotient.dc4.witness().expect("P2(A) is nondeterministic");
    assert_eq!(w4.agent, 2);
    assert_eq!(w4.state, "{q0,q1}");
    assert_eq!(w4.event, "sigma");
    assert_eq!(w4.successors, ["{q2}".to_string(), "{q3}".to_string()]);
    assert_eq!(w4.separating, strings(&["y"]));
    assert_eq!(w4.defined_from, 1);
    // Observer states are named by the states of A they stand for.
    let o2 = &r.observer.locals[1];
    let labels: Vec<String> = o2.states().map(|q| o2.state_label(q)).collect();
    assert_eq!(labels, ["{q0,q1}", "{q2,q3}", "{q4}"]);
    let p2 = &r.quotient.locals[1];
    assert_eq!(p2.name(), "P2(A)");
    assert!(!p2.is_deterministic());
    assert!(r.quotient.locals[0].is_deterministic());
}

#[test]
fn full_diamond_is_decomposable() {
    let r = report(&diamond(), &[&["a"], &["b"]]);
    assert!(r.dc1.holds() && r.dc2.holds());
    for form in [Projection::Observer, Projection::Quotient] {
        assert!(r.conditions_hold(form));
        assert!(r.form(form).direct.holds());
        let locals = &r.form(form).locals;
        assert_eq!(locals.len(), 2);
        for l in locals {
            assert_eq!((l.num_states(), l.num_transitions()), (2, 1));
        }
    }
    assert_eq!(r.differences, vec![None, None]);
}

#[test]
fn quotient_over_approximation_is_reported() {
    // MATH.md 2.4: merging q1 ~ q2 (tau is silent) lets the quotient do "c d".
    let a = automaton(&[
        ("q0", "a", "q1"),
        ("q1", "tau", "q2"),
        ("q0", "c", "q2"),
        ("q1", "d", "q5"),
    ]);
    let r = report(&a, &[&["a", "c", "d"], &["tau"]]);
    let d = r.differences[0]
        .as_ref()
        .expect("the forms differ for agent 1");
    assert_eq!(d.trace, strings(&["c", "d"]));
    assert_eq!(d.direction, Direction::TeamOnly);
    // Agent 2 keeps only tau: its quotient merges every state, so tau loops.
    let d2 = r.differences[1]
        .as_ref()
        .expect("the forms differ for agent 2");
    assert_eq!(d2.trace, strings(&["tau", "tau"]));
    // Both teams can start with tau (agent 1 does not see it), which A cannot.
    for form in [&r.observer, &r.quotient] {
        let w = form.dc3.witness().expect("tau first is illegal");
        assert_eq!(w.trace, strings(&["tau"]));
        assert_eq!(
            w.sources,
            vec![Some(Vec::new()), Some(strings(&["a", "tau"]))]
        );
    }
}

#[test]
fn three_agents() {
    // The cube a, b, c in every order is decomposable into three single-event agents.
    let mut t = Vec::new();
    let states = ["q0", "qa", "qb", "qc", "qab", "qac", "qbc", "qabc"];
    let name = |bits: u8| {
        states[[0, 1, 2, 4, 3, 5, 6, 7]
            .iter()
            .position(|&x| x == bits)
            .unwrap()]
    };
    for bits in 0u8..8 {
        for (k, e) in ["a", "b", "c"].iter().enumerate() {
            if bits & (1 << k) == 0 {
                t.push((name(bits), *e, name(bits | (1 << k))));
            }
        }
    }
    let cube = automaton(&t);
    let r = report(&cube, &[&["a"], &["b"], &["c"]]);
    assert!(r.conditions_hold(Projection::Observer));
    assert!(r.conditions_hold(Projection::Quotient));
    assert!(r.observer.direct.holds() && r.quotient.direct.holds());
    // Without the corner abc, c cannot follow a b: the team can do a b c.
    let t2: Vec<_> = t.iter().copied().filter(|&(_, _, q)| q != "qabc").collect();
    let r2 = report(&automaton(&t2), &[&["a"], &["b"], &["c"]]);
    let w = r2.dc1.witness().expect("choice fails at qa");
    assert_eq!(w.state, "qa");
    assert_eq!((w.e1.as_str(), w.e2.as_str()), ("b", "c"));
    assert_eq!(
        w.missing,
        [["b", "c"], ["c", "b"]].map(|p| p.map(String::from))
    );
    let d = r2.observer.direct.witness().expect("not decomposable");
    assert_eq!(d.trace.len(), 3);
    // Agents 1 and 2 sharing b: the pair (a, b) is no longer constrained.
    let r3 = report(&automaton(&t2), &[&["a", "b"], &["b", "c"], &["c", "a"]]);
    assert!(
        r3.dc1.holds() && r3.dc2.holds(),
        "every pair of events is shared by an agent"
    );
}

#[test]
fn separate_checks_agree_with_the_report() {
    let a = interleaving();
    let agents = Agents::new(&a, &[vec!["x", "sigma"], vec!["y", "sigma"]]).unwrap();
    let o = Options::default();
    let locals = local_automata(&a, &agents, Projection::Quotient, &o).unwrap();
    let r = check(&a, &agents, &o).unwrap();
    assert_eq!(dc1(&a, &agents).unwrap(), r.dc1);
    assert_eq!(dc2(&a, &agents).unwrap(), r.dc2);
    assert_eq!(dc3(&a, &agents, &locals, &o).unwrap(), r.quotient.dc3);
    assert_eq!(dc4(&locals), r.quotient.dc4);
    assert_eq!(direct(&a, &agents, &locals, &o).unwrap(), r.quotient.direct);
}

#[test]
fn budget_hit_is_unknown() {
    let a = diamond();
    let agents = Agents::new(&a, &[vec!["a"], vec!["b"]]).unwrap();
    let r = check(
        &a,
        &agents,
        &Options {
            max_states: Some(1),
            limit: None,
        },
    )
    .unwrap();
    assert!(matches!(r.observer.direct, Verdict::Unknown(_)));
    assert!(
        matches!(r.quotient.direct, Verdict::Unknown(_)),
        "the team has 4 states"
    );
}

#[test]
fn event_in_no_agent_set_is_an_error() {
    let a = order();
    let err = Agents::new(&a, &[vec!["a"], vec!["b"]]).unwrap_err();
    assert!(matches!(err, DesError::Invalid(_)));
    assert_eq!(
        err.to_string(),
        "event 'c' of 'A' is in no agent's event set (decomposition needs E = E_1 ∪ ... ∪ E_n)"
    );
}

#[test]
fn unknown_event_is_an_error() {
    let err = Agents::new(&choice(), &[vec!["a"], vec!["b", "zz"]]).unwrap_err();
    assert_eq!(
        err.to_string(),
        "unknown event 'zz' (in the event set of agent 2; not an event of 'A')"
    );
    let none: &[Vec<&str>] = &[];
    assert!(Agents::new(&choice(), none).is_err());
}

#[test]
fn nondeterministic_automaton_is_an_error() {
    let a = automaton(&[("q0", "a", "q1"), ("q0", "a", "q2")]);
    let agents = Agents::new(&a, &[vec!["a"]]).unwrap();
    let err = check(&a, &agents, &Options::default()).unwrap_err();
    assert!(matches!(err, DesError::NotDeterministic { .. }));
    assert_eq!(
        err.to_string(),
        "automaton 'A' is not deterministic: state 'q0' has two successors under 'a' ('q1' and 'q2') (decomposition is defined for deterministic automata)"
    );
    assert!(dc1(&a, &agents).is_err());
}

#[test]
fn witness_reports() {
    let cases: [(&str, Automaton, &[&[&str]]); 4] = [
        ("choice", choice(), &[&["a"], &["b"]]),
        ("order", order(), &[&["a", "c"], &["b"]]),
        (
            "interleaving",
            interleaving(),
            &[&["x", "sigma"], &["y", "sigma"]],
        ),
        ("diamond", diamond(), &[&["a"], &["b"]]),
    ];
    for (name, a, sets) in cases {
        let r = report(&a, sets);
        for form in [Projection::Observer, Projection::Quotient] {
            insta::assert_snapshot!(format!("{name}_{}", form.word()), r.render(form));
        }
    }
}

/// The searches over pairs of states answer to the run's limit (its memory budget): a limit
/// that lets the team composition through (it is asked with ever more states) and stops the
/// next search it is asked by (the count starts again) makes the direct test and DC3 unknown
/// with its reason; an always stopping limit makes DC4's searches for separating strings
/// (over pairs of state sets) unknown.
#[test]
fn the_limit_stops_the_searches_over_pairs_with_unknown() {
    use des::decompose::dc4_within;
    use des::lockstep::Limit;
    use std::sync::atomic::{AtomicU64, Ordering};
    let second_search = || {
        let last = AtomicU64::new(0);
        Limit::new(1, move |met| {
            let before = last.swap(met, Ordering::Relaxed);
            (before > 0 && met <= before).then(|| "the second search".to_string())
        })
    };
    let a = diamond();
    let agents = Agents::new(&a, &[vec!["a"], vec!["b"]]).expect("valid agents");
    let free = Options {
        max_states: None,
        limit: None,
    };
    let locals = local_automata(&a, &agents, Projection::Observer, &free).unwrap();
    assert_eq!(direct(&a, &agents, &locals, &free).unwrap(), Verdict::Holds);
    assert_eq!(dc3(&a, &agents, &locals, &free).unwrap(), Verdict::Holds);
    let limited = || Options {
        max_states: None,
        limit: Some(second_search()),
    };
    for verdict in [
        direct(&a, &agents, &locals, &limited())
            .unwrap()
            .map(|_| ()),
        dc3(&a, &agents, &locals, &limited()).unwrap().map(|_| ()),
    ] {
        assert_eq!(
            verdict,
            Verdict::Unknown("the search over pairs of states stopped: the second search".into())
        );
    }
    let a = interleaving();
    let sets: &[&[&str]] = &[&["x", "sigma"], &["y", "sigma"]];
    let r = report(&a, sets);
    assert!(matches!(r.quotient.dc4, Verdict::Violated(_)));
    let always = Limit::new(1, |met| Some(format!("{met} met")));
    let Verdict::Unknown(why) = dc4_within(&r.quotient.locals, Some(&always)) else {
        panic!("the limit stops every search")
    };
    assert!(
        why.starts_with("the search for a separating string of agent "),
        "{why}"
    );
    assert!(
        why.ends_with("stopped: 0 met") || why.ends_with("stopped: 1 met"),
        "{why}"
    );
}
