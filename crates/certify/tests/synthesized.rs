//! The synthesized design's certificates: the plant under the team supervisor the certificate
//! carries (its rank of every state), checked by `certify` on its own rule.
//!
//! The model is `tests/data/small_synthesized.toml`: the synthesized design on the 54-region
//! partition of `small.toml`, where every closed-loop row holds (6,724 states; 6,976 before the
//! rank-0 rule of 2026-12-24) and no initial tuple is excluded.

mod common;
use common::{data, encode, outcome};

use certify::{Certificate, Outcome, read};
use formation::closedloop::{AnyClosedLoop, all_safe_tuples};
use formation::obligation::Obligation;
use formation::scenario::Scenario;
use formation::synthesis::{AnySynthesized, synthesize_on};

fn scenario() -> (String, Vec<u8>) {
    let path = data("small_synthesized.toml");
    (path.display().to_string(), std::fs::read(&path).unwrap())
}

fn geometry() -> formation::Geometry {
    let s = Scenario::parse(std::str::from_utf8(&scenario().1).unwrap()).unwrap();
    s.geometry(&s.formations[0]).unwrap()
}

/// The engine's certificate of every closed-loop row.
fn written() -> Vec<u8> {
    let g = geometry();
    let AnySynthesized::Narrow(team) =
        synthesize_on(g.clone(), &all_safe_tuples(&g), &checker::Config::default()).unwrap()
    else {
        panic!("one word");
    };
    let (path, bytes) = scenario();
    formation::certificate::write_synthesized(
        &team,
        (&path, &bytes),
        "f",
        &Obligation::CLOSED_LOOP,
        &checker::Config::default(),
    )
    .unwrap()
}

fn failing(bytes: &[u8]) -> Option<&'static str> {
    match outcome(bytes).expect("not bad input") {
        Outcome::Valid(_) => None,
        Outcome::Invalid(i) => Some(i.condition),
    }
}

fn plant_initial() -> Vec<u64> {
    let g = geometry();
    let AnyClosedLoop::Narrow(plant) =
        AnyClosedLoop::plant(g.clone(), &all_safe_tuples(&g)).unwrap()
    else {
        panic!("one word");
    };
    plant.initial_states().to_vec()
}

#[test]
fn the_engines_certificate_carries_its_supervisor_and_is_valid() {
    let bytes = written();
    let c = read(&bytes).unwrap();
    assert!(c.header.supervisor);
    assert_eq!(c.header.excluded, 0);
    assert_eq!(c.supervisor.as_ref().unwrap().len(), 6724);
    match outcome(&bytes).unwrap() {
        Outcome::Valid(h) => {
            assert_eq!(h.states, 6724);
            assert_eq!(h.obligations.len(), 5);
        }
        Outcome::Invalid(i) => panic!("{i}"),
    }
    // The test's encoder writes what the engine writes, up to compression.
    assert_eq!(failing(&encode(&c)), None);
}

/// With every rank equal (and not 0), the supervisor enables no command at all: a follower
/// idle outside the formation has nothing left to do (a deadlock the engine's supervisor does
/// not have).
#[test]
fn another_supervisor_is_another_closed_loop() {
    let mut c: Certificate = read(&written()).unwrap();
    c.supervisor.as_mut().unwrap().fill(7);
    assert_eq!(failing(&encode(&c)), Some("every_state_has_a_successor"));
}

/// The rule is applied to the certificate's ranks, state by state: lowering one state's rank
/// to 0 outside the formation disables every command that leaves it for another rank.
#[test]
fn a_lowered_rank_disables_the_commands_that_leave_a_state() {
    let c = read(&written()).unwrap();
    let ranks = c.supervisor.as_ref().unwrap();
    let failures: Vec<Option<&str>> = (0..c.states.len())
        .filter(|&i| ranks[i] > 0)
        .take(40)
        .map(|i| {
            let mut bad = c.clone();
            bad.supervisor.as_mut().unwrap()[i] = 0;
            failing(&encode(&bad))
        })
        .collect();
    // Some such state then reaches the formation no more by the certified distances.
    assert!(
        failures.contains(&Some("distance_decreases")),
        "{failures:?}"
    );
    assert!(
        failures.iter().flatten().all(|f| [
            "distance_decreases",
            "every_state_has_a_successor",
            "rank_decreases"
        ]
        .contains(f)),
        "{failures:?}"
    );
}

#[test]
fn excluded_states_must_be_initial() {
    let c = read(&written()).unwrap();
    let initial = plant_initial();
    let mut bad = c.clone();
    let other = *c.states.iter().find(|s| !initial.contains(s)).unwrap();
    bad.excluded = vec![other];
    assert_eq!(failing(&encode(&bad)), Some("excluded_are_initial_states"));
    // Excluding an initial state weakens the claim (the header counts it) and stays valid;
    // the initial state is then no longer needed in the list.
    let mut weaker = c.clone();
    weaker.excluded = vec![initial[0]];
    let bytes = encode(&weaker);
    assert_eq!(read(&bytes).unwrap().header.excluded, 1);
    assert_eq!(failing(&bytes), None);
    // Without the exclusion, a missing initial state is caught.
    let mut missing = c;
    let i = missing.states.binary_search(&initial[0]).unwrap();
    missing.states.remove(i);
    for l in [&mut missing.distance, &mut missing.rank]
        .into_iter()
        .flatten()
    {
        l.remove(i);
    }
    missing.supervisor.as_mut().unwrap().remove(i);
    assert_eq!(
        failing(&encode(&missing)),
        Some("contains_every_initial_state")
    );
}

#[test]
fn a_certificate_without_its_supervisor_or_with_one_it_should_not_have_is_bad_input() {
    let c = read(&written()).unwrap();
    let mut bare = c.clone();
    bare.supervisor = None;
    let e = outcome(&encode(&bare)).unwrap_err();
    assert!(e.contains("carries its supervisor"), "{e}");
    let mut other = c.clone();
    other.header.design = "corrected".into();
    let e = outcome(&encode(&other)).unwrap_err();
    assert!(e.contains("carries its supervisor"), "{e}");
    let mut huge = c;
    huge.supervisor.as_mut().unwrap()[0] = u32::MAX;
    let e = outcome(&encode(&huge)).unwrap_err();
    assert!(e.contains("not below 2^32 - 1"), "{e}");
}
