//! Obligation 3's certificates: the triples of the corrected design's direct test, and those of
//! the paper design's (its `A_C` in the observer form), are accepted, and corrupted ones are
//! rejected, each for the condition that fails.
//!
//! The models are `tests/data/small.toml`, the corrected design on a 54-region partition, two
//! followers, one pair, and `tests/data/small_paper.toml`, the paper's design on it.

mod common;
use common::{data, encode, outcome, scenario_bytes, scenario_path};

use certify::conditions::{
    AutomatonPair, Classes, CorrectedPair, Decomposed, Split, closed_under_quotient_steps,
    global_implies_joint, joint_implies_global, sets_are_the_quotient_classes,
};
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

/// The corrected design's triples read as the paper design's: without the quotient form they
/// are bad input, with the flag they are triples of `K_C'`, not of the paper's `A_C`; `K_C'`
/// has no quotient form; the synthesized design has no obligation 3 to certify.
#[test]
fn a_certificate_is_read_for_its_own_design() {
    let bytes = written();
    let mut c = read(&bytes).unwrap();
    c.header.design = "paper".into();
    let e = outcome(&encode(&c)).unwrap_err();
    assert!(e.contains("both projection forms"), "{e}");
    c.header.quotient = true;
    assert!(matches!(outcome(&encode(&c)), Ok(Outcome::Invalid(_))));
    c.header.design = "corrected".into();
    let e = outcome(&encode(&c)).unwrap_err();
    assert!(e.contains("no quotient form"), "{e}");
    c.header.quotient = false;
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
            // Both forms: every state of A_C is in a triple of each, some in two (their sets
            // differ).
            assert!(h.quotient);
            let mut states: Vec<(u64, u64)> = c.triples.iter().map(|t| (t.0, t.1)).collect();
            states.dedup();
            assert_eq!(states.len(), 2 * kc.num_states(), "{h:?}");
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

/// The quotient form's part (the triples of pair index 1): a class widened, a successor's
/// triple removed, and the part missing are each caught.
#[test]
fn a_corrupted_quotient_form_is_caught() {
    let c = read(&paper_written()).unwrap();
    let (kc, agents) = paper_pair(&c);
    let quotient = |c: &Certificate| -> Vec<usize> {
        (0..c.triples.len())
            .filter(|&i| c.triples[i].0 == 1)
            .collect()
    };
    let part = quotient(&c);
    assert!(!part.is_empty());
    // Side 0's class of a triple widened by a state of another class (still closed under what
    // side 0 does not observe: the union of two classes).
    let i = part[0];
    let t = c.triples[i];
    let other = c
        .triples
        .iter()
        .filter(|u| u.0 == 1)
        .find(|u| c.sets[u.2 as usize] != c.sets[t.2 as usize])
        .expect("side 0 tells two states apart");
    let mut union = [&c.sets[t.2 as usize], &c.sets[other.2 as usize]].concat();
    union.sort_unstable();
    union.dedup();
    let mut bad = c.clone();
    bad.sets.push(&union);
    bad.header.sets += 1;
    bad.triples[i].2 = (bad.sets.len() - 1) as u64;
    bad.triples.sort_unstable();
    assert_eq!(failing(&bad), Some("sets_are_the_quotient_classes"));
    let pair = AutomatonPair::new(&kc, &agents);
    let classes = Classes::new(&pair);
    assert!(
        sets_are_the_quotient_classes(&Split::new(&pair, &c.triples[part[0]..], &c.sets), &classes)
            .is_ok()
    );
    // A quotient triple other than the root's removed: some triple steps to it.
    let root = u64::from(kc.initial()[0].as_u32());
    let j = *part.iter().find(|&&j| c.triples[j].1 != root).unwrap();
    let mut bad = c.clone();
    bad.triples.remove(j);
    assert!(
        matches!(
            failing(&bad),
            Some("closed_under_quotient_steps" | "contains_every_root")
        ),
        "{:?}",
        failing(&bad)
    );
    // The quotient form's triples gone, and the header saying so: bad input.
    let mut bad = c.clone();
    bad.triples.retain(|t| t.0 == 0);
    assert_eq!(failing(&bad), Some("contains_the_quotient_root"));
    bad.header.quotient = false;
    let e = outcome(&encode(&bad)).unwrap_err();
    assert!(e.contains("both projection forms"), "{e}");
}

/// The quotient form's own conditions, on its part alone: a triple whose class of side 0 lacks
/// an event `A_C` enables, and the part without one of its triples.
#[test]
fn the_quotient_forms_conditions_catch_what_they_state() {
    let c = read(&paper_written()).unwrap();
    let (kc, agents) = paper_pair(&c);
    let pair = AutomatonPair::new(&kc, &agents);
    let classes = Classes::new(&pair);
    let from = c.triples.partition_point(|t| t.0 < 1);
    let part = &c.triples[from..];
    assert!(global_implies_joint(&Split::new(&pair, part, &c.sets)).is_ok());
    assert!(closed_under_quotient_steps(&Split::new(&pair, part, &c.sets), &classes).is_ok());
    // A class of side 0 that enables none of an event side 0 observes and the state enables.
    let enables = |set: &[u32], e: usize| set.iter().any(|&p| pair.step(p, e).is_some());
    let (t, c0) = part
        .iter()
        .find_map(|t| {
            let mut on = Vec::new();
            pair.candidates(t.1 as u32, &mut on);
            on.into_iter()
                .filter(|&e| pair.observes(0, e))
                .find_map(|e| {
                    part.iter()
                        .map(|u| u.2)
                        .find(|&j| !enables(&c.sets[j as usize], e))
                })
                .map(|j| (t, j))
        })
        .expect("a class of side 0 refuses an event some state enables");
    let bogus = [(t.0, t.1, c0, t.3)];
    let f = global_implies_joint(&Split::new(&pair, &bogus, &c.sets)).unwrap_err();
    assert_eq!(f.condition, "global_implies_joint");
    // In a certificate: a triple of a state with another class of side 0, one that allows
    // nothing `A_C` refuses there but refuses something it allows.
    let candidates = part
        .iter()
        .flat_map(|t| part.iter().map(move |u| (t.0, t.1, u.2, t.3)));
    let bogus = candidates
        .filter(|b| !part.contains(b))
        .find(|b| {
            let one = [*b];
            let split = Split::new(&pair, &one, &c.sets);
            joint_implies_global(&split).is_ok() && global_implies_joint(&split).is_err()
        })
        .expect("a class of side 0 that refuses more than the state");
    let mut bad = c.clone();
    bad.triples.push(bogus);
    bad.triples.sort_unstable();
    assert_eq!(failing(&bad), Some("global_implies_joint"));
    // One triple fewer (not the root's): a triple steps to it.
    let root = u64::from(kc.initial()[0].as_u32());
    let keep: Vec<_> = {
        let drop = part.iter().rposition(|t| t.1 != root).unwrap();
        part.iter()
            .enumerate()
            .filter(|&(i, _)| i != drop)
            .map(|(_, t)| *t)
            .collect()
    };
    let f = closed_under_quotient_steps(&Split::new(&pair, &keep, &c.sets), &classes).unwrap_err();
    assert_eq!(f.condition, "closed_under_quotient_steps");
}
