//! The conditions a certificate must meet, one function each, checked state by state against
//! the closed loop's own successor function and predicates (crate `formation`). `set` is the
//! certificate's list of states, strictly increasing; membership is a binary search. Each
//! returns the first state, in the list's order, at which it fails.

use formation::closedloop::ClosedLoop;

use crate::Failure;

/// Whether `s` is in `set`.
fn member(set: &[u64], s: u64) -> bool {
    set.binary_search(&s).is_ok()
}

fn failure(condition: &'static str, state: u64, detail: String) -> Failure {
    Failure {
        condition,
        state: Some(state),
        detail,
    }
}

/// Every initial state of the closed loop (one per initial tuple of regions that is not a
/// collision) is in the set.
pub fn contains_every_initial_state(cl: &ClosedLoop, set: &[u64]) -> Result<(), Failure> {
    match cl.initial_states().iter().find(|&&s| !member(set, s)) {
        None => Ok(()),
        Some(&s) => Err(failure(
            "contains_every_initial_state",
            s,
            "an initial state is not in the certificate".into(),
        )),
    }
}

/// Every successor of every state in the set is in the set. With the initial states in it,
/// the set holds every reachable state: it is an inductive invariant.
pub fn closed_under_successors(cl: &ClosedLoop, set: &[u64]) -> Result<(), Failure> {
    let mut out = Vec::new();
    for &s in set {
        out.clear();
        cl.step(s, &mut out);
        if let Some(&(l, t)) = out.iter().find(|&&(_, t)| !member(set, t)) {
            return Err(failure(
                "closed_under_successors",
                s,
                format!(
                    "its successor under {} is not in the certificate: {}",
                    cl.label_name_of(l),
                    cl.describe(t)
                ),
            ));
        }
    }
    Ok(())
}

/// `collision-free`: no state in the set puts two followers in a collision pair of regions.
pub fn no_collision(cl: &ClosedLoop, set: &[u64]) -> Result<(), Failure> {
    match set.iter().find_map(|&s| cl.collision(s).map(|p| (s, p))) {
        None => Ok(()),
        Some((s, (k, l))) => Err(failure(
            "no_collision",
            s,
            format!("followers {} and {} are in a collision pair", k + 1, l + 1),
        )),
    }
}

/// `closed-loop-controllable`: in no state of the set does a supervisor disable an
/// uncontrollable event that the plant offers.
pub fn no_disabled_uncontrollable(cl: &ClosedLoop, set: &[u64]) -> Result<(), Failure> {
    match set
        .iter()
        .find_map(|&s| cl.disabled_uncontrollable(s).map(|x| (s, x)))
    {
        None => Ok(()),
        Some((s, (e, who))) => Err(failure(
            "no_disabled_uncontrollable",
            s,
            format!("{who} disables the uncontrollable {e}"),
        )),
    }
}

/// `deadlock-free`: every state of the set has a successor.
pub fn every_state_has_a_successor(cl: &ClosedLoop, set: &[u64]) -> Result<(), Failure> {
    let mut out = Vec::new();
    for &s in set {
        out.clear();
        cl.step(s, &mut out);
        if out.is_empty() {
            return Err(failure(
                "every_state_has_a_successor",
                s,
                "no event is enabled".into(),
            ));
        }
    }
    Ok(())
}

/// `nonblocking`: `distance[i]` (of the `i`-th state) is 0 exactly for the states in the
/// formation, and every other state has a successor whose distance is one less. Following
/// such successors from any state of the set reaches the formation in `distance` steps.
pub fn distance_decreases(cl: &ClosedLoop, set: &[u64], distance: &[u64]) -> Result<(), Failure> {
    let mut out = Vec::new();
    for (&s, &d) in set.iter().zip(distance) {
        let marked = cl.in_formation(s);
        if marked != (d == 0) {
            return Err(failure(
                "distance_decreases",
                s,
                format!(
                    "distance {d}, but the state is {}in the formation",
                    if marked { "" } else { "not " }
                ),
            ));
        }
        if d == 0 {
            continue;
        }
        out.clear();
        cl.step(s, &mut out);
        let closer = out.iter().any(|&(_, t)| {
            set.binary_search(&t)
                .is_ok_and(|i| distance[i].checked_add(1) == Some(d))
        });
        if !closer {
            return Err(failure(
                "distance_decreases",
                s,
                format!("distance {d}, but no successor has distance {}", d - 1),
            ));
        }
    }
    Ok(())
}

/// `convergence`: along every transition leaving a state outside the formation, except the
/// self-loop of a hover command `C0_k`, the rank strictly decreases. Ranks are natural
/// numbers, so no path outside the formation is longer than its first state's rank: every
/// cycle outside the formation is a hover self-loop.
pub fn rank_decreases(cl: &ClosedLoop, set: &[u64], rank: &[u64]) -> Result<(), Failure> {
    let hover = cl.hover_labels();
    let mut out = Vec::new();
    for (&s, &r) in set.iter().zip(rank) {
        if cl.in_formation(s) {
            continue;
        }
        out.clear();
        cl.step(s, &mut out);
        for &(l, t) in &out {
            if t == s && hover.contains(&l) {
                continue;
            }
            let rt = set.binary_search(&t).map(|i| rank[i]);
            if rt.is_ok_and(|rt| rt < r) {
                continue;
            }
            return Err(failure(
                "rank_decreases",
                s,
                match rt {
                    Ok(rt) => format!(
                        "rank {r}, and its successor under {} has rank {rt}",
                        cl.label_name_of(l)
                    ),
                    Err(_) => format!(
                        "its successor under {} is not in the certificate",
                        cl.label_name_of(l)
                    ),
                },
            ));
        }
    }
    Ok(())
}
