//! Obligation 5's certificates: the engine's relation of state pairs is accepted, and
//! corrupted ones are rejected, each for the condition that fails.
//!
//! The model is `tests/data/small.toml`: the corrected design on a 54-region partition, whose
//! closed loop flown with the local supervisors `P_k(K_C')` pairs up with the one under `K_C'`
//! one pair per state (5,401 pairs).

mod common;
use common::{encode, outcome, scenario_bytes, scenario_path};

use certify::conditions::Pair;
use certify::{Certificate, Outcome, read};
use formation::closedloop::{AnyDecentralized, ClosedLoop, Decentralized, all_safe_tuples};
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

/// The corrected design's decentralized closed loop (64-bit states here).
fn flown(cl: &ClosedLoop) -> Decentralized {
    match Corrected.decentralized(cl).unwrap().unwrap() {
        AnyDecentralized::Narrow(d) => d,
        _ => panic!("one word"),
    }
}

/// The certificate's pairs.
fn typed(c: &Certificate) -> Vec<Pair> {
    certify::pairs::<u64>(c).unwrap()
}

/// `c` with the pairs `pairs` instead of its own.
fn with(c: &Certificate, pairs: &[Pair]) -> Certificate {
    let mut c = c.clone();
    c.pairs = pairs.iter().flat_map(|&(x, (y, v))| [x, y, v]).collect();
    c
}

/// The engine's certificate of obligation 5.
fn written() -> Vec<u8> {
    let cl = closed_loop();
    let decentral = flown(&cl);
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
    let mut central: Vec<u64> = typed(&c).iter().map(|p| p.0).collect();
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
    let pairs = typed(&c);
    let i = pairs.iter().position(|p| !initial.contains(&p.0)).unwrap();
    let mut bad = pairs.clone();
    bad.remove(i);
    assert_eq!(failing(&with(&c, &bad)), Some("closed_under_lockstep"));
    let i = pairs.iter().position(|p| p.0 == initial[0]).unwrap();
    let mut bad = pairs;
    bad.remove(i);
    assert_eq!(
        failing(&with(&c, &bad)),
        Some("contains_every_initial_pair")
    );
}

#[test]
fn a_pair_that_disagrees_is_caught() {
    // A centralized state in the formation with the decentralized partner of one outside it.
    let c = read(&written()).unwrap();
    let cl = closed_loop();
    let mut pairs = typed(&c);
    let marked = pairs.iter().find(|p| cl.in_formation(p.0)).unwrap().0;
    let unmarked = pairs.iter().find(|p| !cl.in_formation(p.0)).unwrap().1;
    let p = (marked, unmarked);
    let at = pairs.binary_search(&p).unwrap_err();
    pairs.insert(at, p);
    assert_eq!(failing(&with(&c, &pairs)), Some("pairs_agree"));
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
    let pairs = typed(&c);
    let mut wide = c;
    wide.header.width = 2;
    let bytes = formation::certificate::encode_entries(
        wide.header.clone(),
        2,
        &pairs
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
    let set = typed(&c);
    let i = certify::check_bisimilar(&c, &set, &cl, &blind).unwrap_err();
    assert!(
        ["pairs_agree", "closed_under_lockstep"].contains(&i.condition),
        "{i}"
    );
    assert!(
        i.to_string().starts_with("corrected / f bisimilar: "),
        "{i}"
    );
    assert_eq!(certify::check_bisimilar(&c, &set, &cl, &flown(&cl)), Ok(()));
}
