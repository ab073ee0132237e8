//! Two deterministic models explored in lockstep (the paper's Definition 4, strong
//! bisimulation with marking, decided for deterministic systems): a breadth-first search over
//! pairs of states, the `i`-th initial state of the first model with the `i`-th of the second,
//! in which every pair must enable the same labels and agree on marking. It is the search behind
//! obligation 5 (the decentralized closed loop against the centralized one, DESIGN.md
//! section 5).
//!
//! The first pair that differs, in breadth-first order, is returned with a shortest path to it.

use std::collections::VecDeque;
use std::collections::hash_map::Entry;

use des::Verdict;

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

/// Parent links: a pair, the pair and label it was first reached from.
type Parents<X, Y> = rustc_hash::FxHashMap<(X, Y), Option<((X, Y), u32)>>;

/// The labels of the path of parent links from an initial pair to `at`.
fn path_to<X: Copy + Eq + std::hash::Hash, Y: Copy + Eq + std::hash::Hash>(
    parent: &Parents<X, Y>,
    mut at: (X, Y),
    name: impl Fn(u32) -> String,
) -> Vec<String> {
    let mut events = Vec::new();
    while let Some(Some((from, l))) = parent.get(&at) {
        events.push(name(*l));
        at = *from;
    }
    events.reverse();
    events
}

/// Explores `a` and `b` in lockstep. `translate` maps a label of `b` to the same event's
/// label in `a` (`None`: `a` has no such event, which is a difference as soon as `b` enables
/// it). At most `max_pairs` pairs are explored.
pub fn lockstep<A: Stepped, B: Stepped>(
    a: &A,
    b: &B,
    translate: &dyn Fn(u32) -> Option<u32>,
    max_pairs: Option<u64>,
) -> Lockstep {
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
    let mut parent = Parents::<A::State, B::State>::default();
    let mut queue = VecDeque::new();
    for (&x, &y) in ia.iter().zip(&ib) {
        if parent.insert((x, y), None).is_none() {
            queue.push_back((x, y));
        }
    }
    let (mut sa, mut sb) = (Vec::new(), Vec::<(u32, B::State)>::new());
    let mut nb: Vec<(Option<u32>, B::State)> = Vec::new();
    let mut transitions = 0u64;
    while let Some((x, y)) = queue.pop_front() {
        let pairs = parent.len() as u64;
        if let Some(m) = max_pairs.filter(|&m| pairs > m) {
            return unknown(format!("more than {m} state pairs"), pairs, transitions);
        }
        sa.clear();
        sb.clear();
        a.step(x, &mut sa);
        b.step(y, &mut sb);
        nb.clear();
        nb.extend(sb.iter().map(|&(l, t)| (translate(l), t)));
        sa.sort_unstable();
        nb.sort_unstable();
        if sa.windows(2).any(|w| w[0].0 == w[1].0) || nb.windows(2).any(|w| w[0].0 == w[1].0) {
            return unknown("a model is nondeterministic".into(), pairs, transitions);
        }
        let same = sa.len() == nb.len() && sa.iter().zip(&nb).all(|(p, q)| Some(p.0) == q.0);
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
            return Lockstep {
                verdict: Verdict::Violated(Difference {
                    events: path_to(&parent, (x, y), |l| a.label(l)),
                    detail: format!(
                        "only the first enables {only_a:?}, only the second {only_b:?} \
                         (marked: {} / {})",
                        a.marked(x),
                        b.marked(y)
                    ),
                }),
                pairs,
                transitions,
            };
        }
        transitions += sa.len() as u64;
        for (p, q) in sa.iter().zip(&nb) {
            let next = (p.1, q.1);
            if let Entry::Vacant(v) = parent.entry(next) {
                v.insert(Some(((x, y), p.0)));
                queue.push_back(next);
            }
        }
    }
    Lockstep {
        verdict: Verdict::Holds,
        pairs: parent.len() as u64,
        transitions,
    }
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
