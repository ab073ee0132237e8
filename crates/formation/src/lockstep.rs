//! Obligation 5's lockstep search ([`checker::lockstep`]: two deterministic models, pairs of
//! states that must enable the same labels and agree on marking) with the successors of the
//! pairs computed in parallel.
//!
//! The result is exactly that of the sequential search (the same pairs, transitions, first
//! difference and shortest path, the same point where a budget stops it): the pairs are met
//! in breadth-first order, and rounds of [`ROUND`] consecutive pairs of that order are
//! expanded in parallel on the current rayon pool, then merged into the visited set one pair
//! after the other, in order, as the sequential search would have. Only the merge is
//! sequential: it is one hash-table probe per successor.

use checker::lockstep::{Difference, Lockstep, Stepped};
use des::Verdict;
use rayon::prelude::*;
use rustc_hash::FxHashMap;

/// Pairs expanded per parallel round, and per task of a round.
const ROUND: usize = 1 << 14;
const TASK: usize = 256;

/// What a task of a round found: the successor pairs `(label, x, y)` of its pairs, one after
/// the other, and what each pair found.
type Task<X, Y> = (Vec<(u32, X, Y)>, Vec<Found>);

/// What the expansion of one pair found.
enum Found {
    /// The pair agrees: its successor pairs with their labels (of the first model), in label
    /// order, are in the task's list up to this end.
    Agrees(usize),
    /// A model is nondeterministic here.
    Nondeterministic,
    /// The pair differs (the detail of the difference).
    Differs(String),
}

/// Explores `a` and `b` in lockstep, as [`checker::lockstep::lockstep`] does (same arguments,
/// same result), expanding the pairs in parallel.
pub fn lockstep<A, B>(
    a: &A,
    b: &B,
    translate: &(dyn Fn(u32) -> Option<u32> + Sync),
    max_pairs: Option<u64>,
) -> Lockstep
where
    A: Stepped + Sync,
    B: Stepped + Sync,
    A::State: Send + Sync,
    B::State: Send + Sync,
{
    let unknown = |why: String, pairs: u64, transitions: u64| Lockstep {
        verdict: Verdict::Unknown(why),
        pairs,
        transitions,
    };
    let (mut ia, mut ib) = (Vec::new(), Vec::new());
    a.initial(&mut ia);
    b.initial(&mut ib);
    if ia.len() != ib.len() {
        return unknown(
            format!(
                "the models have {} and {} initial states",
                ia.len(),
                ib.len()
            ),
            0,
            0,
        );
    }
    // Pairs in the order met, the index of each, and the parent link of each.
    let mut pairs: Vec<(A::State, B::State)> = Vec::new();
    let mut index: FxHashMap<(A::State, B::State), u32> = FxHashMap::default();
    let mut parent: Vec<(u32, u32)> = Vec::new();
    const ROOT: u32 = u32::MAX;
    for (&x, &y) in ia.iter().zip(&ib) {
        if let std::collections::hash_map::Entry::Vacant(v) = index.entry((x, y)) {
            v.insert(pairs.len() as u32);
            pairs.push((x, y));
            parent.push((ROOT, 0));
        }
    }
    let path_to = |parent: &[(u32, u32)], mut at: usize| {
        let mut events = Vec::new();
        while parent[at].0 != ROOT {
            events.push(a.label(parent[at].1));
            at = parent[at].0 as usize;
        }
        events.reverse();
        events
    };
    let mut transitions = 0u64;
    let mut at = 0usize;
    while at < pairs.len() {
        let end = pairs.len().min(at + ROUND);
        let rounds: Vec<Task<A::State, B::State>> = pairs[at..end]
            .par_chunks(TASK)
            .map_init(
                || (Vec::new(), Vec::new(), Vec::new()),
                |(sa, sb, nb), chunk| {
                    let mut succ = Vec::new();
                    let mut found = Vec::with_capacity(chunk.len());
                    for &(x, y) in chunk {
                        found.push(expand(a, b, translate, x, y, sa, sb, nb, &mut succ));
                    }
                    (succ, found)
                },
            )
            .collect();
        for (succ, found) in rounds {
            let mut from = 0;
            for f in found {
                let explored = index.len() as u64;
                if let Some(m) = max_pairs.filter(|&m| explored > m) {
                    return unknown(format!("more than {m} state pairs"), explored, transitions);
                }
                let end = match f {
                    Found::Agrees(end) => end,
                    Found::Nondeterministic => {
                        return unknown(
                            "a model is nondeterministic".into(),
                            explored,
                            transitions,
                        );
                    }
                    Found::Differs(detail) => {
                        return Lockstep {
                            verdict: Verdict::Violated(Difference {
                                events: path_to(&parent, at),
                                detail,
                            }),
                            pairs: explored,
                            transitions,
                        };
                    }
                };
                transitions += (end - from) as u64;
                for &(label, x, y) in &succ[from..end] {
                    if let std::collections::hash_map::Entry::Vacant(v) = index.entry((x, y)) {
                        v.insert(pairs.len() as u32);
                        pairs.push((x, y));
                        parent.push((at as u32, label));
                    }
                }
                from = end;
                at += 1;
            }
        }
    }
    Lockstep {
        verdict: Verdict::Holds,
        pairs: index.len() as u64,
        transitions,
    }
}

/// The expansion of pair `(x, y)` (the body of the sequential search's loop), its successors
/// appended to `succ`.
#[allow(clippy::too_many_arguments)]
fn expand<A: Stepped, B: Stepped>(
    a: &A,
    b: &B,
    translate: &(dyn Fn(u32) -> Option<u32> + Sync),
    x: A::State,
    y: B::State,
    sa: &mut Vec<(u32, A::State)>,
    sb: &mut Vec<(u32, B::State)>,
    nb: &mut Vec<(Option<u32>, B::State)>,
    succ: &mut Vec<(u32, A::State, B::State)>,
) -> Found {
    sa.clear();
    sb.clear();
    a.step(x, sa);
    b.step(y, sb);
    nb.clear();
    nb.extend(sb.iter().map(|&(l, t)| (translate(l), t)));
    sa.sort_unstable();
    nb.sort_unstable();
    if sa.windows(2).any(|w| w[0].0 == w[1].0) || nb.windows(2).any(|w| w[0].0 == w[1].0) {
        return Found::Nondeterministic;
    }
    let same = sa.len() == nb.len() && sa.iter().zip(nb.iter()).all(|(p, q)| Some(p.0) == q.0);
    if !same || a.marked(x) != b.marked(y) {
        let only_a: Vec<String> = sa
            .iter()
            .filter(|p| !nb.iter().any(|q| q.0 == Some(p.0)))
            .map(|p| a.label(p.0))
            .collect();
        let in_a: std::collections::HashSet<u32> = sa.iter().map(|p| p.0).collect();
        let only_b: Vec<String> = sb
            .iter()
            .filter(|q| translate(q.0).is_none_or(|l| !in_a.contains(&l)))
            .map(|q| b.label(q.0))
            .collect();
        return Found::Differs(format!(
            "only the first enables {only_a:?}, only the second {only_b:?} (marked: {} / {})",
            a.marked(x),
            b.marked(y)
        ));
    }
    succ.extend(sa.iter().zip(nb.iter()).map(|(p, q)| (p.0, p.1, q.1)));
    Found::Agrees(succ.len())
}
