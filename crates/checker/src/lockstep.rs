//! Two deterministic models explored in lockstep (the paper's Definition 4, strong
//! bisimulation with marking, decided for deterministic systems): a breadth-first search over
//! pairs of states, the `i`-th initial state of the first model with the `i`-th of the second,
//! in which every pair must enable the same labels and agree on marking. It is the search behind
//! obligation 5 (the decentralized closed loop against the centralized one, DESIGN.md
//! section 5).
//!
//! The first pair that differs, in breadth-first order, is returned with a shortest path to it.
//! The pairs of each breadth-first round are expanded in parallel and merged in order, so the
//! answer is the sequential search's for any number of threads.

use des::Verdict;
use rayon::prelude::*;
use rustc_hash::FxHashMap;

use crate::model::Model;

/// A difference found by [`lockstep`]: the events from an initial pair to a pair of states
/// that enable different labels or disagree on marking.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Difference {
    /// The events of the path, named by the first model.
    pub events: Vec<String>,
    /// What differs at its end.
    pub detail: String,
}

/// What [`lockstep`] found.
#[derive(Clone, Debug, PartialEq)]
pub struct Lockstep {
    /// Holds when every reachable pair agrees; violated with the first difference; unknown
    /// when a model is nondeterministic, the initial states do not pair up, or the budget is
    /// hit.
    pub verdict: Verdict<Difference>,
    /// The state pairs explored.
    pub pairs: u64,
    /// The transitions of the pairs explored (of either model: they agree).
    pub transitions: u64,
}

/// What [`lockstep`] needs of a model. Every [`Model`] has it, with its packed states; a model
/// whose states are not packed (a pair of states of two models, for example) implements it
/// directly.
pub trait Stepped {
    /// A state.
    type State: Copy + Eq + Ord + std::hash::Hash;
    /// Appends the initial states to `out`, in a fixed order.
    fn initial(&self, out: &mut Vec<Self::State>);
    /// Appends the transitions `(label, successor)` leaving `s` to `out`.
    fn step(&self, s: Self::State, out: &mut Vec<(u32, Self::State)>);
    /// Whether `s` is marked.
    fn marked(&self, s: Self::State) -> bool;
    /// A printable name of a label.
    fn label(&self, label: u32) -> String;
}

impl<M: Model> Stepped for M {
    type State = M::State;
    fn initial(&self, out: &mut Vec<M::State>) {
        self.init_states(out);
    }
    fn step(&self, s: M::State, out: &mut Vec<(u32, M::State)>) {
        self.successors(s, out);
    }
    fn marked(&self, s: M::State) -> bool {
        self.is_marked(s)
    }
    fn label(&self, label: u32) -> String {
        self.label_name(label)
    }
}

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

/// Explores `a` and `b` in lockstep. `translate` maps a label of `b` to the same event's
/// label in `a` (`None`: `a` has no such event, which is a difference as soon as `b` enables
/// it). At most `max_pairs` pairs are explored.
///
/// The pairs are met in breadth-first order; rounds of `ROUND` consecutive pairs of that order
/// are expanded in parallel on the current rayon pool, then merged into the visited set one pair
/// after the other, in order. So the result (pairs, transitions, the first difference and its
/// shortest path, where a budget stops the search) is that of a sequential breadth-first
/// search, whatever the number of threads. Only the merge is sequential: one hash-table probe
/// per successor.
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
    search(a, b, translate, max_pairs).0
}

/// The state pairs of a lockstep of `A` and `B`.
pub type Relation<A, B> = Vec<(<A as Stepped>::State, <B as Stepped>::State)>;

/// [`lockstep`], with the pairs it explored: when the verdict holds, they are every reachable
/// pair, a relation that contains the initial pairs and is closed under the lockstep (the
/// certificate of obligation 5, issue 15). The pairs are in the order met.
pub fn lockstep_relation<A, B>(
    a: &A,
    b: &B,
    translate: &(dyn Fn(u32) -> Option<u32> + Sync),
    max_pairs: Option<u64>,
) -> (Lockstep, Relation<A, B>)
where
    A: Stepped + Sync,
    B: Stepped + Sync,
    A::State: Send + Sync,
    B::State: Send + Sync,
{
    search(a, b, translate, max_pairs)
}

/// The search of [`lockstep`] and [`lockstep_relation`].
fn search<A, B>(
    a: &A,
    b: &B,
    translate: &(dyn Fn(u32) -> Option<u32> + Sync),
    max_pairs: Option<u64>,
) -> (Lockstep, Relation<A, B>)
where
    A: Stepped + Sync,
    B: Stepped + Sync,
    A::State: Send + Sync,
    B::State: Send + Sync,
{
    let unknown = |why: String, pairs: u64, transitions: u64| {
        (
            Lockstep {
                verdict: Verdict::Unknown(why),
                pairs,
                transitions,
            },
            Vec::new(),
        )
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
                        let found = Lockstep {
                            verdict: Verdict::Violated(Difference {
                                events: path_to(&parent, at),
                                detail,
                            }),
                            pairs: explored,
                            transitions,
                        };
                        return (found, Vec::new());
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
    drop(index);
    let found = Lockstep {
        verdict: Verdict::Holds,
        pairs: pairs.len() as u64,
        transitions,
    };
    (found, pairs)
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

#[cfg(test)]
mod tests {
    use des::automaton::from_lists;

    use super::*;
    use crate::Composition;

    fn one(a: &des::Automaton) -> Composition {
        Composition::of(&[a]).expect("composes")
    }

    fn same_names(a: &Composition, b: &Composition) -> impl Fn(u32) -> Option<u32> {
        let map: Vec<Option<u32>> = b
            .alphabet()
            .ids()
            .map(|e| a.alphabet().get(b.alphabet().name(e)).map(|x| x.as_u32()))
            .collect();
        move |l| map[l as usize]
    }

    #[test]
    fn a_model_and_its_minimal_form_agree() {
        // Two states doing the same thing: bisimilar to one state.
        let a = from_lists(
            "A",
            &[("p", "x", "q"), ("q", "x", "p")],
            &["p"],
            &["p", "q"],
            &[],
        );
        let b = from_lists("B", &[("s", "x", "s")], &["s"], &["s"], &[]);
        let (ca, cb) = (one(&a), one(&b));
        let r = lockstep(&ca, &cb, &same_names(&ca, &cb), None);
        assert_eq!(r.verdict, Verdict::Holds);
        assert_eq!((r.pairs, r.transitions), (2, 2));
        // The relation: each of A's two states with B's one.
        let (r2, pairs) = lockstep_relation(&ca, &cb, &same_names(&ca, &cb), None);
        assert_eq!(r2, r);
        let (ia, ib) = (ca.initial_states()[0], cb.initial_states()[0]);
        assert_eq!(pairs.len(), 2);
        assert_eq!(pairs[0], (ia, ib));
        assert!(pairs[1].0 != ia && pairs[1].1 == ib);
    }

    #[test]
    fn the_first_difference_has_a_shortest_path() {
        let a = from_lists(
            "A",
            &[("0", "x", "1"), ("1", "y", "2"), ("2", "z", "0")],
            &["0"],
            &["0", "1", "2"],
            &[],
        );
        let b = from_lists(
            "B",
            &[("0", "x", "1"), ("1", "y", "2")],
            &["0"],
            &["0", "1", "2"],
            &[],
        );
        let (ca, cb) = (one(&a), one(&b));
        let r = lockstep(&ca, &cb, &same_names(&ca, &cb), None);
        let Verdict::Violated(d) = r.verdict else {
            panic!("differs: {:?}", r.verdict)
        };
        assert_eq!(d.events, ["x", "y"]);
        assert!(
            d.detail.contains(r#"only the first enables ["z"]"#),
            "{}",
            d.detail
        );
    }

    #[test]
    fn marking_differences_and_budgets_are_reported() {
        let a = from_lists("A", &[("0", "x", "1")], &["0"], &["0", "1"], &[]);
        let b = from_lists("B", &[("0", "x", "1")], &["0"], &["0"], &[]);
        let (ca, cb) = (one(&a), one(&b));
        let r = lockstep(&ca, &cb, &same_names(&ca, &cb), None);
        assert!(matches!(&r.verdict, Verdict::Violated(d) if d.events == ["x"]));
        let r = lockstep(&ca, &ca, &Some, Some(1));
        assert!(matches!(r.verdict, Verdict::Unknown(_)), "{:?}", r.verdict);
    }
}
