//! Obligation 3's certificates: the triples of the corrected design's direct test, and those of
//! the paper design's (its `A_C` in the observer form), are accepted, and corrupted ones are
//! rejected, each for the condition that fails.
//!
//! The models are `tests/data/small.toml`, the corrected design on a 54-region partition, two
//! followers, one pair, and `tests/data/small_paper.toml`, the paper's design on it.

mod common;
use common::{data, encode, outcome, scenario_bytes, scenario_path};

use certify::conditions::{AutomatonPair, CorrectedPair, Split, joint_implies_global};
use certify::{Certificate, Outcome, PairSupervisors, read};
use formation::corrected::Plan;
use formation::design::DesignName;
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
    let pair = CorrectedPair::new(&kc, (0, 1));
    let split = Split::new(&pair, &t, &sets);
    let f = joint_implies_global(&split).unwrap_err();
    assert_eq!(f.condition, "joint_implies_global");
    assert!(f.detail.contains("K_C'12 does not"), "{}", f.detail);
    // The engine's own triples pass the same condition.
    assert!(joint_implies_global(&Split::new(&pair, &c.triples, &c.sets)).is_ok());
}

/// The corrected design's triples read as the paper design's: they are triples of `K_C'`, not
/// of the paper's `A_C`. The synthesized design has no obligation 3 to certify.
#[test]
fn a_certificate_is_read_for_its_own_design() {
    let bytes = written();
    let mut c = read(&bytes).unwrap();
    c.header.design = "paper".into();
    assert!(matches!(outcome(&encode(&c)), Ok(Outcome::Invalid(_))));
    c.header.design = "synthesized".into();
    let e = outcome(&encode(&c)).unwrap_err();
    assert!(
        e.contains("not certified for the synthesized design"),
        "{e}"
    );
}

/// `tests/data/small_paper.toml`: its path and bytes.
fn paper_scenario() -> (String, Vec<u8>) {
    let path = data("small_paper.toml");
    let bytes = std::fs::read(&path).unwrap();
    (path.display().to_string(), bytes)
}

/// The engine's certificate of the paper design's obligation 3 on `small_paper.toml`.
fn paper_written() -> Vec<u8> {
    let (path, bytes) = paper_scenario();
    let s = Scenario::parse(std::str::from_utf8(&bytes).unwrap()).unwrap();
    let g = s.geometry(&s.formations[0]).unwrap();
    s.design(&DesignName::Paper)
        .unwrap()
        .decomposable_certificate(&g, (&path, &bytes), "f", &checker::Config::default())
        .expect("the paper's design certifies its obligation 3")
        .unwrap()
}

/// The paper's `A_C` and its two followers, as `certify` rebuilds them.
fn paper_pair(c: &Certificate) -> (des::Automaton, des::decompose::Agents) {
    match certify::pair_supervisors(c, &paper_scenario().1).unwrap() {
        PairSupervisors::Automata(mut v) => {
            assert_eq!(v.len(), 1);
            let (kl, kc, agents) = v.pop().unwrap();
            assert_eq!(kl, (0, 1));
            (kc, agents)
        }
        PairSupervisors::Corrected(_) => panic!("the paper's design has automata"),
    }
}

#[test]
fn the_paper_designs_triples_are_valid() {
    let bytes = paper_written();
    let c = read(&bytes).unwrap();
    assert_eq!(c.header.design, "paper");
    let (kc, _) = paper_pair(&c);
    match outcome(&bytes).unwrap() {
        Outcome::Valid(h) => {
            assert_eq!(h.obligations, ["decomposable"]);
            // Every state of A_C is in a triple, some in two (their sets differ).
            let mut states: Vec<u64> = c.triples.iter().map(|t| t.1).collect();
            states.dedup();
            assert_eq!(states.len(), kc.num_states(), "{h:?}");
            assert!(h.states > states.len() as u64, "{h:?}");
        }
        Outcome::Invalid(i) => panic!("{i}"),
    }
    assert_eq!(failing(&c), None);
}

#[test]
fn a_corrupted_paper_certificate_is_caught() {
    let c = read(&paper_written()).unwrap();
    let (kc, agents) = paper_pair(&c);
    // The root's triples removed: A_C's initial state has none.
    let root = u64::from(kc.initial()[0].as_u32());
    let mut bad = c.clone();
    bad.triples.retain(|t| t.1 != root);
    assert_eq!(failing(&bad), Some("contains_every_root"));
    // Any other state's triples removed: a triple steps to it.
    let other = c.triples.iter().map(|t| t.1).find(|&q| q != root).unwrap();
    let mut bad = c.clone();
    bad.triples.retain(|t| t.1 != other);
    assert_eq!(failing(&bad), Some("closed_under_projected_steps"));
    // A set shrunk to the triple's own state, where a follower cannot tell it from others.
    let (i, t) = c
        .triples
        .iter()
        .enumerate()
        .find(|(_, t)| c.sets[t.2 as usize].len() > 1)
        .expect("a follower does not see everything");
    let mut bad = c.clone();
    bad.sets.push(&[t.1 as u32]);
    bad.header.sets += 1;
    bad.triples[i].2 = (bad.sets.len() - 1) as u64;
    bad.triples.sort_unstable();
    assert_eq!(failing(&bad), Some("sets_hold_the_state_and_are_closed"));
    // A triple whose sets are every state of A_C: the projections then allow whatever some
    // state allows, and A_C does not at the triple's state.
    let all: Vec<u32> = (0..kc.num_states() as u32).collect();
    let mut sets = c.sets.clone();
    sets.push(&all);
    let full = (sets.len() - 1) as u64;
    let t = [(0, root, full, full)];
    let pair = AutomatonPair::new(&kc, &agents);
    let f = joint_implies_global(&Split::new(&pair, &t, &sets)).unwrap_err();
    assert!(f.detail.contains("K_C12 does not"), "{}", f.detail);
    assert!(joint_implies_global(&Split::new(&pair, &c.triples, &c.sets)).is_ok());
    // The same claim for every state, one triple each: closed under every step, and only
    // decomposability itself fails.
    let mut bad = c.clone();
    bad.sets = sets.clone();
    bad.header.sets = sets.len() as u64;
    bad.triples = (0..kc.num_states() as u64)
        .map(|q| (0, q, full, full))
        .collect();
    assert_eq!(failing(&bad), Some("joint_implies_global"));
    // A triple naming a state that A_C does not have.
    let mut bad = c.clone();
    let last = *bad.triples.last().unwrap();
    bad.triples
        .push((0, kc.num_states() as u64 + 5, last.2, last.3));
    assert!(failing(&bad).is_some());
}
