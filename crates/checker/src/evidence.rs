//! Evidence for certificates (issue 15): a model's reachable states, sorted, and the ranks that
//! show it nonblocking and convergent, found by the engine's exploration and handed to a
//! certificate writer; an independent checker then re-establishes every property from them
//! (crate `certify`), without this crate's searches.
//!
//! - The sorted reachable set is an inductive invariant: it holds the initial states and is
//!   closed under successors (checked by [`evidence`] before any rank is computed).
//! - The nonblocking rank of a state is its distance to a marked state, by a backward breadth
//!   first search over the reverse adjacency of `implicit`: every unmarked state has a
//!   successor one closer.
//! - The convergence rank of an unmarked state is the length of its longest path to a marked
//!   state, exempt self-loops aside (0 for marked states): it strictly decreases along every
//!   other transition leaving an unmarked state. It exists exactly when no cycle stays outside
//!   the marked states, and is found by peeling: a state is ranked once every successor is.

use rayon::prelude::*;

use crate::error::CheckError;
use crate::explore::{Config, explore};
use crate::implicit::{Index, Reverse};
use crate::model::{Model, Packed};

/// No rank: the state is not reached by the search that ranks (blocking, or on a cycle).
pub const UNRANKED: u32 = u32::MAX;

/// What a certificate is written from.
#[derive(Clone, Debug)]
pub struct Evidence<S> {
    /// The reachable states, sorted (the order of the ranks).
    pub states: Vec<S>,
    /// Every state's distance to a marked state, when every state has one.
    pub distance: Option<Vec<u32>>,
    /// Every state's convergence rank, when no cycle stays outside the marked states.
    pub rank: Option<Vec<u32>>,
    /// Why the evidence is incomplete (a budget, or a successor outside the states: then no
    /// rank is computed), `None` when it is complete.
    pub incomplete: Option<String>,
}

/// The evidence of `model` under `config`: the states and, with `ranks`, the distances and
/// convergence ranks; `exempt` labels of self-loops do not count as cycles for convergence
/// (the hover commands `C0_k`). Without `ranks` the states are handed over as explored, with
/// no check of their own (the certificate's checker does it).
pub fn evidence<M: Model>(
    model: &M,
    exempt: &[u32],
    ranks: bool,
    config: &Config,
) -> Result<Evidence<M::State>, CheckError> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(config.threads)
        .build()
        .map_err(|e| CheckError::ThreadPool(e.to_string()))?;
    let threads = pool.current_num_threads();
    Ok(pool.install(|| evidence_in_pool(model, exempt, ranks, config, threads)))
}

fn evidence_in_pool<M: Model>(
    model: &M,
    exempt: &[u32],
    with_ranks: bool,
    config: &Config,
    threads: usize,
) -> Evidence<M::State> {
    let mut x = explore(model, config, &[], None, threads);
    let incomplete = x.incomplete.clone().or_else(|| {
        (x.states.len() as u64 >= u64::from(u32::MAX)).then(|| "2^32 states or more".to_string())
    });
    let index = Index::build(std::mem::take(&mut x.states));
    drop(x);
    let none = |index: Index<M::State>, why: Option<String>| Evidence {
        states: index.sorted,
        distance: None,
        rank: None,
        incomplete: why,
    };
    if incomplete.is_some() || !with_ranks {
        return none(index, incomplete);
    }
    // The set must be closed under successors before the reverse adjacency is tabulated
    // (an engine that lost a state would otherwise leave a transition without a source).
    let n = index.len();
    let open = (0..n).into_par_iter().find_any(|&r| {
        let mut out = Vec::new();
        model.successors(index.sorted[r], &mut out);
        out.iter().any(|&(_, t)| index.rank(t).is_none())
    });
    if let Some(r) = open {
        let why = format!(
            "a successor of state {} is not among the explored states",
            model.state_name(index.sorted[r])
        );
        return none(index, Some(why));
    }
    let rev = Reverse::build(model, &index, exempt);
    let marked: Vec<bool> = index
        .sorted
        .par_iter()
        .map(|&s| model.is_marked(s))
        .collect();
    let distance = distances(&index, &rev, &marked);
    let rank = ranks(model, &index, &rev, &marked, exempt);
    Evidence {
        states: index.sorted,
        distance,
        rank,
        incomplete: None,
    }
}

/// The distance of every state to a marked one (breadth first, backwards), `None` when some
/// state has none.
fn distances<S: Packed>(index: &Index<S>, rev: &Reverse, marked: &[bool]) -> Option<Vec<u32>> {
    let n = index.len();
    let mut d = vec![UNRANKED; n];
    let mut frontier: Vec<usize> = (0..n).filter(|&q| marked[q]).collect();
    for &q in &frontier {
        d[q] = 0;
    }
    let mut level = 0u32;
    while !frontier.is_empty() {
        level += 1;
        let mut next = Vec::new();
        for q in frontier {
            for p in rev.sources(q) {
                if d[p] == UNRANKED {
                    d[p] = level;
                    next.push(p);
                }
            }
        }
        frontier = next;
    }
    d.iter().all(|&x| x != UNRANKED).then_some(d)
}

/// The convergence rank of every state (see the module documentation), `None` when a cycle
/// stays outside the marked states.
fn ranks<M: Model>(
    model: &M,
    index: &Index<M::State>,
    rev: &Reverse,
    marked: &[bool],
    exempt: &[u32],
) -> Option<Vec<u32>> {
    let n = index.len();
    let mut rank = vec![UNRANKED; n];
    // Per unmarked state: its transitions to unmarked states not yet ranked (exempt
    // self-loops aside; any other self-loop keeps it pending forever, a cycle).
    let mut pending = vec![0u32; n];
    let mut out = Vec::new();
    let mut ready = Vec::new();
    for q in 0..n {
        if marked[q] {
            rank[q] = 0;
            continue;
        }
        out.clear();
        let s = index.sorted[q];
        model.successors(s, &mut out);
        let count = out
            .iter()
            .filter(|&&(l, t)| {
                let exempt_loop = t == s && exempt.contains(&l);
                !exempt_loop && !marked[index.rank(t).expect("closed under successors")]
            })
            .count();
        pending[q] = count as u32;
        if count == 0 {
            ready.push(q);
        }
    }
    while let Some(q) = ready.pop() {
        let s = index.sorted[q];
        out.clear();
        model.successors(s, &mut out);
        let top = out
            .iter()
            .filter(|&&(l, t)| !(t == s && exempt.contains(&l)))
            .map(|&(_, t)| rank[index.rank(t).expect("closed under successors")])
            .max()
            .unwrap_or(0);
        rank[q] = top + 1;
        // Each transition into `q` from an unmarked state is one fewer pending there (the
        // reverse adjacency holds one source per transition, self-loops excluded).
        for p in rev.sources(q) {
            if !marked[p] {
                pending[p] -= 1;
                if pending[p] == 0 {
                    ready.push(p);
                }
            }
        }
    }
    rank.iter().all(|&x| x != UNRANKED).then_some(rank)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// States `0..=n`: `s -> s + 1` (label 0), `n` marked with a self-loop (label 1), and,
    /// with `back`, `back -> 0` (label 2), a cycle outside the marked state.
    struct Chain {
        n: u64,
        back: Option<u64>,
    }

    impl Model for Chain {
        type State = u64;
        fn init_states(&self, out: &mut Vec<u64>) {
            out.push(0);
        }
        fn successors(&self, s: u64, out: &mut Vec<(u32, u64)>) {
            if s < self.n {
                out.push((0, s + 1));
            } else {
                out.push((1, s));
            }
            if self.back == Some(s) {
                out.push((2, 0));
            }
        }
        fn is_marked(&self, s: u64) -> bool {
            s == self.n
        }
    }

    #[test]
    fn a_chain_has_both_ranks() {
        let e = evidence(&Chain { n: 5, back: None }, &[], true, &Config::default()).unwrap();
        assert_eq!(e.states, [0, 1, 2, 3, 4, 5]);
        assert_eq!(e.distance.as_deref(), Some(&[5, 4, 3, 2, 1, 0][..]));
        assert_eq!(e.rank.as_deref(), Some(&[5, 4, 3, 2, 1, 0][..]));
        assert!(e.incomplete.is_none());
    }

    #[test]
    fn a_cycle_outside_the_marked_states_has_no_convergence_rank() {
        let e = evidence(
            &Chain {
                n: 5,
                back: Some(3),
            },
            &[],
            true,
            &Config::default(),
        )
        .unwrap();
        assert_eq!(e.distance.as_deref(), Some(&[5, 4, 3, 2, 1, 0][..]));
        assert_eq!(e.rank, None);
    }

    #[test]
    fn exempt_self_loops_are_no_cycle() {
        // The marked state's self-loop is label 1; a self-loop on an unmarked state breaks
        // convergence unless its label is exempt.
        struct Hover;
        impl Model for Hover {
            type State = u64;
            fn init_states(&self, out: &mut Vec<u64>) {
                out.push(0);
            }
            fn successors(&self, s: u64, out: &mut Vec<(u32, u64)>) {
                if s == 0 {
                    out.extend([(7, 0), (0, 1)]);
                }
            }
            fn is_marked(&self, s: u64) -> bool {
                s == 1
            }
        }
        let cfg = Config::default();
        assert_eq!(evidence(&Hover, &[], true, &cfg).unwrap().rank, None);
        assert_eq!(
            evidence(&Hover, &[7], true, &cfg).unwrap().rank.as_deref(),
            Some(&[1, 0][..])
        );
    }
}
