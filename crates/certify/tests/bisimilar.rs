//! Obligation 5's certificates: the engine's relation of state pairs is accepted, and
//! corrupted ones are rejected, each for the condition that fails.
//!
//! The model is `tests/data/small.toml`: the corrected design on a 54-region partition, whose
//! closed loop flown with the local supervisors `P_k(K_C')` pairs up with the one under `K_C'`
//! one pair per state (5,401 pairs).

mod common;
use common::{encode, outcome, scenario_bytes, scenario_path};

use certify::{Certificate, Outcome, read};
use formation::closedloop::{ClosedLoop, all_safe_tuples};
use formation::design::corrected::Corrected;
use formation::design::{Design, DesignName};
use formation::scenario::Scenario;

fn closed_loop() -> ClosedLoop {
    let text = String::from_utf8(scenario_bytes()).unwrap();
    let s = Scenario::parse(&text).unwrap();
    let g = s.geometry(&s.formations[0]).unwrap();
    s.design(&DesignName::Corrected)
        .unwrap()
        .narrow_closed_loop(g.clone(), &all_safe_tuples(&g))
        .unwrap()
}

/// The engine's certificate of obligation 5.
fn written() -> Vec<u8> {
    let cl = closed_loop();
    let decentral = Corrected.decentralized(&cl).unwrap().unwrap();
    let path = scenario_path().display().to_string();
    formation::certificate::write_bisimilar(
        &cl,
        &decentral,
        (&path, &scenario_bytes()),
        "corrected",
        "f",
        &checker::Config::default(),
    )
    .unwrap()
}

fn failing(c: &Certificate) -> Option<&'static str> {
    match outcome(&encode(c)).expect("not bad input") {
        Outcome::Valid(_) => None,
        Outcome::Invalid(i) => Some(i.condition),
    }
}

#[test]
fn the_engines_relation_is_valid_and_one_pair_per_state() {
    let bytes = written();
    match outcome(&bytes).unwrap() {
        Outcome::Valid(h) => {
            assert_eq!(h.obligations, ["bisimilar"]);
            assert_eq!((h.states, h.width), (5401, 3));
        }
        Outcome::Invalid(i) => panic!("{i}"),
    }
    let c = read(&bytes).unwrap();
    let mut central: Vec<u64> = c.pairs.iter().map(|p| p.0).collect();
    central.dedup();
    assert_eq!(central.len(), 5401, "one pair per centralized state");
    assert_eq!(
        failing(&c),
        None,
        "the test's encoder writes what the engine writes"
    );
}

#[test]
fn a_removed_pair_is_caught() {
    let c = read(&written()).unwrap();
    let cl = closed_loop();
    let initial = cl.initial_states();
    let i = c
        .pairs
        .iter()
        .position(|p| !initial.contains(&p.0))
        .unwrap();
    let mut bad = c.clone();
    bad.pairs.remove(i);
    assert_eq!(failing(&bad), Some("closed_under_lockstep"));
    let i = c.pairs.iter().position(|p| p.0 == initial[0]).unwrap();
    let mut bad = c;
    bad.pairs.remove(i);
    assert_eq!(failing(&bad), Some("contains_every_initial_pair"));
}

#[test]
fn a_pair_that_disagrees_is_caught() {
    // A centralized state in the formation with the decentralized partner of one outside it.
    let c = read(&written()).unwrap();
    let cl = closed_loop();
    let marked = c.pairs.iter().find(|p| cl.in_formation(p.0)).unwrap().0;
    let unmarked = c.pairs.iter().find(|p| !cl.in_formation(p.0)).unwrap().1;
    let mut bad = c;
    let p = (marked, unmarked);
    let at = bad.pairs.binary_search(&p).unwrap_err();
    bad.pairs.insert(at, p);
    assert_eq!(failing(&bad), Some("pairs_agree"));
}

#[test]
fn a_malformed_header_is_bad_input() {
    let bytes = written();
    let text = String::from_utf8_lossy(&bytes).into_owned();
    let c = read(&bytes).unwrap();
    // Obligation 5 certified beside a closed-loop row.
    let mut mixed = c.clone();
    mixed.header.obligations.push("deadlock-free".into());
    let e = outcome(&encode(&mixed)).unwrap_err();
    assert!(e.contains("certifies 'bisimilar' alone"), "{e}");
    // A width the format does not have.
    assert!(text.contains("\"width\":3"));
    let mut wide = c;
    wide.header.width = 2;
    let bytes = formation::certificate::encode_entries(
        wide.header.clone(),
        2,
        &wide
            .pairs
            .iter()
            .flat_map(|&(x, (y, _))| [x, y])
            .collect::<Vec<_>>(),
        None,
        None,
        &[],
    );
    let e = outcome(&bytes).unwrap_err();
    assert!(e.contains("the header's width is 2"), "{e}");
}

/// The relation is checked against the local supervisors the design flies: local supervisors
/// that observe only the paper's shared events (not each other's move commands) do not behave
/// as `K_C'`, and the same certificate fails for them.
#[test]
fn local_supervisors_that_observe_less_are_caught() {
    let c = read(&written()).unwrap();
    let cl = closed_loop();
    let blind =
        formation::closedloop::decentralized(&cl, &formation::split::Sharing::paper).unwrap();
    let i = certify::check_bisimilar(&c, &cl, &blind).unwrap_err();
    assert!(
        ["pairs_agree", "closed_under_lockstep"].contains(&i.condition),
        "{i}"
    );
    assert!(
        i.to_string().starts_with("corrected / f bisimilar: "),
        "{i}"
    );
    let decentral = Corrected.decentralized(&cl).unwrap().unwrap();
    assert_eq!(certify::check_bisimilar(&c, &cl, &decentral), Ok(()));
}
