//! Obligation 3's certificates: the triples of the corrected design's direct test are
//! accepted, and corrupted ones are rejected, each for the condition that fails.
//!
//! The model is `tests/data/small.toml`: the corrected design on a 54-region partition, two
//! followers, one pair.

mod common;
use common::{encode, outcome, scenario_bytes, scenario_path};

use certify::conditions::{Split, joint_implies_global};
use certify::{Certificate, Outcome, read};
use formation::corrected::Plan;
use formation::scenario::Scenario;
use formation::split::KcPrime;

fn geometry() -> formation::geometry::Geometry {
    let text = String::from_utf8(scenario_bytes()).unwrap();
    let s = Scenario::parse(&text).unwrap();
    s.geometry(&s.formations[0]).unwrap()
}

/// The engine's certificate of obligation 3.
fn written() -> Vec<u8> {
    let path = scenario_path().display().to_string();
    formation::certificate::write_decomposable(
        &geometry(),
        (&path, &scenario_bytes()),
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
fn the_engines_triples_are_valid() {
    let bytes = written();
    let c = read(&bytes).unwrap();
    match outcome(&bytes).unwrap() {
        Outcome::Valid(h) => {
            assert_eq!(h.obligations, ["decomposable"]);
            assert_eq!(h.width, 4);
            assert_eq!(h.states, c.triples.len() as u64);
            assert!(h.states > 1000 && h.sets > 0, "{h:?}");
        }
        Outcome::Invalid(i) => panic!("{i}"),
    }
    assert_eq!(
        failing(&c),
        None,
        "the test's encoder writes what the engine writes"
    );
}

#[test]
fn a_removed_triple_or_a_shrunk_set_is_caught() {
    let c = read(&written()).unwrap();
    // The last triple of the list: some triple steps to it, or it is a root's.
    let mut bad = c.clone();
    bad.triples.pop();
    assert!(
        matches!(
            failing(&bad),
            Some("closed_under_projected_steps" | "contains_every_root")
        ),
        "{:?}",
        failing(&bad)
    );
    // Every triple of one state of K_C' removed, a root's state: no triple starts there.
    let g = geometry();
    let plan = Plan::new(&g, 0, 1);
    let kc = KcPrime::new(&g, &plan, 0, 1).unwrap();
    let (rk, rl) = formation::split::roots(&g, 0, 1)[0];
    let root = u64::from(kc.root(rk, rl));
    let mut bad = c.clone();
    bad.triples.retain(|t| t.1 != root);
    assert_eq!(failing(&bad), Some("contains_every_root"));
    // A set of two states without the triple's own state.
    let (i, t) = c
        .triples
        .iter()
        .enumerate()
        .find(|(_, t)| c.sets[t.2 as usize].len() == 2)
        .expect("a set of two states");
    let mut bad = c.clone();
    let other: Vec<u32> = c.sets[t.2 as usize]
        .iter()
        .copied()
        .filter(|&x| u64::from(x) != t.1)
        .collect();
    bad.sets.push(&other);
    bad.header.sets += 1;
    bad.triples[i].2 = (bad.sets.len() - 1) as u64;
    bad.triples.sort_unstable();
    assert_eq!(failing(&bad), Some("sets_hold_the_state_and_are_closed"));
}

/// Sets that claim more than the follower can know: a triple's two sets replaced by their
/// union with those of a triple whose state enables an event this one's does not. The
/// projections would then allow it, and `K_C'` does not.
#[test]
fn projections_that_allow_more_than_k_c_are_caught() {
    let c = read(&written()).unwrap();
    let g = geometry();
    let plan = Plan::new(&g, 0, 1);
    let kc = KcPrime::new(&g, &plan, 0, 1).unwrap();
    let enabled = |q: u64| {
        let mut v = Vec::new();
        kc.candidates(q as u32, &mut v);
        v.sort_unstable();
        v
    };
    let (a, b) = c
        .triples
        .iter()
        .flat_map(|a| c.triples.iter().take(200).map(move |b| (a, b)))
        .find(|(a, b)| enabled(b.1).iter().any(|e| !enabled(a.1).contains(e)))
        .unwrap();
    let union = |x: u64, y: u64| {
        let mut s = [&c.sets[x as usize], &c.sets[y as usize]].concat();
        s.sort_unstable();
        s.dedup();
        s
    };
    let mut sets = c.sets.clone();
    sets.push(&union(a.2, b.2));
    sets.push(&union(a.3, b.3));
    let t = [(a.0, a.1, (sets.len() - 2) as u64, (sets.len() - 1) as u64)];
    let split = Split::new(&kc, &t, &sets);
    let f = joint_implies_global(&split).unwrap_err();
    assert_eq!(f.condition, "joint_implies_global");
    assert!(f.detail.contains("K_C' does not"), "{}", f.detail);
    // The engine's own triples pass the same condition.
    assert!(joint_implies_global(&Split::new(&kc, &c.triples, &c.sets)).is_ok());
}

#[test]
fn only_the_corrected_design_is_certified() {
    let bytes = written();
    let mut c = read(&bytes).unwrap();
    c.header.design = "paper".into();
    let e = outcome(&encode(&c)).unwrap_err();
    assert!(e.contains("corrected design only"), "{e}");
}
