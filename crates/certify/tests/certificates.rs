//! The independent checker rejects corrupted certificates, each for the condition that fails,
//! and catches a deliberately broken engine whose verdict alone still reads `holds`.
//!
//! The model is `tests/data/small.toml`: the corrected design on a 54-region partition, where
//! every closed-loop row holds (5,401 states).

mod common;
use common::{encode, outcome, scenario_bytes, scenario_path};

use certify::{Certificate, Outcome, check_bytes, read};
use formation::closedloop::{ClosedLoop, all_safe_tuples};
use formation::design::DesignName;
use formation::obligation::Obligation;
use formation::scenario::Scenario;

fn closed_loop() -> ClosedLoop {
    let text = String::from_utf8(scenario_bytes()).unwrap();
    let s = Scenario::parse(&text).unwrap();
    let f = &s.formations[0];
    let g = s.geometry(f).unwrap();
    s.design(&DesignName::Corrected)
        .unwrap()
        .narrow_closed_loop(g.clone(), &all_safe_tuples(&g))
        .unwrap()
}

/// The certificate of `holds`, written by the engine under `config`.
fn written(holds: &[Obligation], config: &checker::Config) -> Vec<u8> {
    let path = scenario_path().display().to_string();
    formation::certificate::write(
        &closed_loop(),
        (&path, &scenario_bytes()),
        "corrected",
        "f",
        holds,
        config,
    )
    .unwrap()
}

fn all_rows() -> Vec<u8> {
    written(&Obligation::CLOSED_LOOP, &checker::Config::default())
}

/// The condition that fails for `bytes` (`None` when the certificate is valid).
fn failing(bytes: &[u8]) -> Option<&'static str> {
    match outcome(bytes).expect("not bad input") {
        Outcome::Valid(_) => None,
        Outcome::Invalid(i) => Some(i.condition),
    }
}

/// Removes the `i`-th state (and its ranks).
fn without(c: &Certificate, i: usize) -> Certificate {
    let mut c = c.clone();
    c.states.remove(i);
    for list in [&mut c.distance, &mut c.rank].into_iter().flatten() {
        list.remove(i);
    }
    c
}

#[test]
fn the_engines_certificate_is_valid() {
    let bytes = all_rows();
    match outcome(&bytes).unwrap() {
        Outcome::Valid(h) => {
            assert_eq!(h.states, 5401);
            assert_eq!(h.obligations.len(), 5);
        }
        Outcome::Invalid(i) => panic!("{i}"),
    }
    // The test's encoder writes what the engine writes, up to compression.
    let c = read(&bytes).unwrap();
    assert_eq!(failing(&encode(&c)), None);
}

#[test]
fn a_removed_state_is_a_successor_missing() {
    let c = read(&all_rows()).unwrap();
    let cl = closed_loop();
    let initial = cl.initial_states();
    let i = (0..c.states.len())
        .find(|&i| !initial.contains(&c.states[i]))
        .unwrap();
    assert_eq!(
        failing(&encode(&without(&c, i))),
        Some("closed_under_successors")
    );
    let i = c.states.binary_search(&initial[0]).unwrap();
    assert_eq!(
        failing(&encode(&without(&c, i))),
        Some("contains_every_initial_state")
    );
}

#[test]
fn a_rank_that_no_longer_decreases_is_caught() {
    let c = read(&all_rows()).unwrap();
    let cl = closed_loop();
    let q = (0..c.states.len())
        .find(|&i| !cl.in_formation(c.states[i]))
        .unwrap();
    let mut bad = c.clone();
    bad.rank.as_mut().unwrap()[q] = 0;
    assert_eq!(failing(&encode(&bad)), Some("rank_decreases"));
    let mut bad = c.clone();
    bad.distance.as_mut().unwrap()[q] += 1000;
    assert_eq!(failing(&encode(&bad)), Some("distance_decreases"));
    let mut bad = c;
    bad.distance = None;
    assert_eq!(failing(&encode(&bad)), Some("distance_decreases"));
}

#[test]
fn an_added_collision_is_caught() {
    let c = read(&all_rows()).unwrap();
    let cl = closed_loop();
    let g = cl.geometry().clone();
    let p = *g.partition();
    let regions: Vec<_> = p.regions().collect();
    let (a, b) = regions
        .iter()
        .flat_map(|&a| regions.iter().map(move |&b| (a, b)))
        .find(|&(a, b)| g.is_collision(0, a, 1, b))
        .expect("the partition has a collision pair");
    let s = cl.initial_state_of(&[a, b]).unwrap();
    let mut bad = c.clone();
    let at = bad.states.binary_search(&s).unwrap_err();
    bad.states.insert(at, s);
    for list in [&mut bad.distance, &mut bad.rank].into_iter().flatten() {
        list.insert(at, 1);
    }
    assert_eq!(failing(&encode(&bad)), Some("no_collision"));
    // Unsorted lists are refused as such.
    let mut bad = c;
    bad.states.swap(0, 1);
    let bytes = encode(&bad);
    assert!(read(&bytes).is_err());
    assert_eq!(failing(&bytes), Some("states_strictly_increasing"));
}

#[test]
fn a_flipped_byte_or_another_scenario_is_bad_input() {
    let bytes = all_rows();
    let body = bytes.len() - 10;
    let mut flipped = bytes.clone();
    flipped[body] ^= 0x20;
    let e = outcome(&flipped).unwrap_err();
    assert!(e.contains("does not decompress"), "{e}");
    // A byte of the header's hash.
    let at = bytes
        .windows(16)
        .position(|w| w == b"scenario_sha256\"")
        .unwrap()
        + 20;
    let mut flipped = bytes.clone();
    flipped[at] = if flipped[at] == b'0' { b'1' } else { b'0' };
    let e = outcome(&flipped).unwrap_err();
    assert!(e.contains("is not the scenario file certified"), "{e}");
    // The same certificate against another scenario file (d_safe changed).
    let other = String::from_utf8(scenario_bytes())
        .unwrap()
        .replace("d_safe = 3.0", "d_safe = 3.5");
    let e = check_bytes(&bytes, |_| Ok(other.clone().into_bytes())).unwrap_err();
    assert!(e.contains("is not the scenario file certified"), "{e}");
    assert!(
        read(b"aviary-certificate 2\n{}\n")
            .unwrap_err()
            .contains("not a certificate")
    );
}

/// A broken engine: the sparse visited set drops one new state in about a hundred (about 25 of
/// the model's 2,500 states that are not initial). Its verdict still reads `holds`; the
/// certificate it writes is rejected.
#[test]
fn a_planted_bug_in_the_engine_is_caught() {
    let broken = checker::Config {
        visited: checker::VisitedMode::Sparse,
        drop_one_in: Some(100),
        threads: 1,
        ..checker::Config::default()
    };
    let cl = closed_loop();
    let report = checker::Checker::new(&cl)
        .config(broken.clone())
        .invariant(checker::Invariant::new("collision-free", |s| {
            cl.collision(s).is_some()
        }))
        .run()
        .unwrap();
    assert!(report.invariant("collision-free").unwrap().holds());
    assert!(report.deadlock.holds());
    assert!(report.stats.states < 5401, "the broken engine lost states");
    let bytes = written(
        &[Obligation::CollisionFree, Obligation::DeadlockFree],
        &broken,
    );
    match outcome(&bytes).unwrap() {
        Outcome::Invalid(i) => {
            assert_eq!(i.condition, "closed_under_successors", "{i}");
            assert!(i.to_string().starts_with("corrected / f: "), "{i}");
        }
        Outcome::Valid(_) => panic!("the broken engine's certificate was accepted"),
    }
}
