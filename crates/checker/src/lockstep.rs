//! Two deterministic models explored in lockstep (the paper's Definition 4, strong
//! bisimulation with marking, decided for deterministic systems): a breadth-first search over
//! pairs of states, the `i`-th initial state of the first model with the `i`-th of the second,
//! in which every pair must enable the same labels and agree on marking. It is the search behind
//! obligation 5 (the decentralized closed loop against the centralized one, DESIGN.md
//! section 5).
//!
//! The pairs are a model of their own (`Pairs`), explored by the engine's parallel
//! breadth-first search with its visited set and budgets, not by a search of this module's own.
//! The first pair that differs, the least of the shallowest level that has one, is returned
//! with a shortest path to it; the answer is the same for any number of threads.
//!
//! It does not run on `des::lockstep`, the pair search that `des` and `formation::split` share
//! (issue 11): the engine is the shared mechanism here, visited set, order and parent walk
//! included (the path is the engine's counterexample path), and it is what makes this search
//! fast: a bitmap or sharded visited set filled by every thread, where
//! `des::lockstep` merges each round on one thread (this module's own search of that kind held
//! 13.5 GB after 4.5 minutes on three followers, `docs/checker.md`), and the memory budget and
//! distributed runs of every model. Only the rule for a difference (a self-loop on a label no
//! model uses, forbidden by the one invariant) is this module's.

use des::Verdict;

use crate::explore::{Config, Invariant, explore};
use crate::model::{Model, Packed};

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
    /// A state (a pair of packed states is packed too).
    type State: Packed;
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

/// The label of the pair model's transition from a pair that differs to itself.
const DIFFERS: u32 = u32::MAX;
/// The label of the pair model's transition from a pair where a model is nondeterministic.
const NONDETERMINISTIC: u32 = u32::MAX - 1;
/// The label of the pair model's transition from a pair whose successor cannot be stored by
/// its representation ([`Embedded`]: the second model's state no longer extends the first's).
const DIVERGED: u32 = u32::MAX - 2;
/// The translated label of an event of the second model that the first does not have (no
/// label of the first model is this large: the three labels above are the pair model's own).
const UNTRANSLATED: u32 = u32::MAX - 3;

/// How the search stores a pair of states: the pair model's packed state.
trait Representation<A: Stepped, B: Stepped>: Sync {
    /// The stored pair.
    type State: Packed;
    /// The stored form of `(x, y)`, or `None` when this representation cannot hold it.
    fn join(&self, x: A::State, y: B::State) -> Option<Self::State>;
    /// The pair a stored form stands for.
    fn split(&self, s: Self::State) -> (A::State, B::State);
}

/// Both states, whole: any two models.
struct Whole;

impl<A: Stepped, B: Stepped> Representation<A, B> for Whole {
    type State = (A::State, B::State);
    #[inline(always)]
    fn join(&self, x: A::State, y: B::State) -> Option<Self::State> {
        Some((x, y))
    }
    #[inline(always)]
    fn split(&self, s: Self::State) -> (A::State, B::State) {
        s
    }
}

/// The second model's state alone, when it is the first model's state with more beside it
/// (`(x, e)`): the pair `(x, (x, e))` is stored as `(x, e)`, a third smaller than whole for
/// obligation 5, where the decentralized closed loop is the centralized one's state and the
/// local supervisors' (`formation::closedloop::Decentralized`). A pair whose second state does
/// not extend its first cannot be stored, and ends the search with unknown.
struct Embedded;

impl<A, B, E> Representation<A, B> for Embedded
where
    A: Stepped,
    B: Stepped<State = (A::State, E)>,
    E: Packed,
{
    type State = B::State;
    #[inline(always)]
    fn join(&self, x: A::State, y: B::State) -> Option<Self::State> {
        (y.0 == x).then_some(y)
    }
    #[inline(always)]
    fn split(&self, s: Self::State) -> (A::State, B::State) {
        (s.0, s)
    }
}

/// The pairs of states of `a` and `b` as one model, which the engine explores like any other
/// (one search, not a twin: its parallel levels, its visited set, its budgets, its shortest
/// paths), each pair stored as `R` says. A pair that agrees has the pairs of its successors
/// under the same labels, in label order; a pair that differs, where a model is
/// nondeterministic, or with a successor `R` cannot store, has one transition to itself under
/// a label no model uses, which the invariant of [`search`] forbids. The initial pairs are the
/// `i`-th initial states of both models (not stored: millions for the closed loop).
struct Pairs<'m, A: Stepped, B: Stepped, R> {
    a: &'m A,
    b: &'m B,
    translate: &'m (dyn Fn(u32) -> Option<u32> + Sync),
    rep: R,
}

/// What the expansion of one pair found.
enum Found {
    /// The pair agrees: its successor pairs are appended.
    Agrees,
    /// A model is nondeterministic here.
    Nondeterministic,
    /// The pair differs (the detail of the difference).
    Differs(String),
    /// A successor pair cannot be stored by the representation.
    Diverged,
}

impl<A: Stepped, B: Stepped, R: Representation<A, B>> Pairs<'_, A, B, R> {
    /// Expands the stored pair `s`, appending its successor pairs to `out` when it agrees.
    /// `detail`: whether to describe a difference (only once, for the counterexample).
    fn expand(&self, s: R::State, out: &mut Vec<(u32, R::State)>, detail: bool) -> Found {
        let (a, b) = (self.a, self.b);
        let (x, y) = self.rep.split(s);
        let (mut sa, mut sb) = (Vec::with_capacity(8), Vec::with_capacity(8));
        a.step(x, &mut sa);
        b.step(y, &mut sb);
        // The second model's labels, translated in place (its own are needed only to describe
        // a difference, and are found again then).
        for t in &mut sb {
            t.0 = (self.translate)(t.0).unwrap_or(UNTRANSLATED);
        }
        sa.sort_unstable();
        sb.sort_unstable();
        if sa.windows(2).any(|w| w[0].0 == w[1].0) || sb.windows(2).any(|w| w[0].0 == w[1].0) {
            return Found::Nondeterministic;
        }
        let same = sa.len() == sb.len() && sa.iter().zip(&sb).all(|(p, q)| p.0 == q.0);
        if !same || a.marked(x) != b.marked(y) {
            return if detail {
                Found::Differs(self.difference(x, y))
            } else {
                Found::Differs(String::new())
            };
        }
        let start = out.len();
        for (p, q) in sa.iter().zip(&sb) {
            let Some(t) = self.rep.join(p.1, q.1) else {
                out.truncate(start);
                return Found::Diverged;
            };
            out.push((p.0, t));
        }
        Found::Agrees
    }

    /// What differs at the pair `(x, y)`: the labels only one model enables, and the marking.
    fn difference(&self, x: A::State, y: B::State) -> String {
        let (a, b) = (self.a, self.b);
        let (mut sa, mut sb) = (Vec::new(), Vec::new());
        a.step(x, &mut sa);
        b.step(y, &mut sb);
        let in_a: std::collections::HashSet<u32> = sa.iter().map(|p| p.0).collect();
        let in_b: std::collections::HashSet<u32> =
            sb.iter().filter_map(|q| (self.translate)(q.0)).collect();
        let only_a: Vec<String> = sa
            .iter()
            .filter(|p| !in_b.contains(&p.0))
            .map(|p| a.label(p.0))
            .collect();
        let only_b: Vec<String> = sb
            .iter()
            .filter(|q| (self.translate)(q.0).is_none_or(|l| !in_a.contains(&l)))
            .map(|q| b.label(q.0))
            .collect();
        format!(
            "only the first enables {only_a:?}, only the second {only_b:?} (marked: {} / {})",
            a.marked(x),
            b.marked(y)
        )
    }
}

impl<A, B, R> Model for Pairs<'_, A, B, R>
where
    A: Stepped + Sync,
    B: Stepped + Sync,
    R: Representation<A, B>,
{
    type State = R::State;

    /// The `i`-th initial states of both models, paired (a pair the representation cannot
    /// store is left out: [`search`] has ended with unknown before exploring then).
    fn init_states(&self, out: &mut Vec<Self::State>) {
        let (mut ia, mut ib) = (Vec::new(), Vec::new());
        self.a.initial(&mut ia);
        self.b.initial(&mut ib);
        out.extend(
            ia.into_iter()
                .zip(ib)
                .filter_map(|(x, y)| self.rep.join(x, y)),
        );
    }

    fn successors(&self, s: Self::State, out: &mut Vec<(u32, Self::State)>) {
        match self.expand(s, out, false) {
            Found::Agrees => {}
            Found::Nondeterministic => out.push((NONDETERMINISTIC, s)),
            Found::Differs(_) => out.push((DIFFERS, s)),
            Found::Diverged => out.push((DIVERGED, s)),
        }
    }

    fn label_name(&self, label: u32) -> String {
        self.a.label(label)
    }
}

/// Explores `a` and `b` in lockstep. `translate` maps a label of `b` to the same event's
/// label in `a` (`None`: `a` has no such event, which is a difference as soon as `b` enables
/// it). At most `max_pairs` pairs are explored.
///
/// The pairs are explored by the engine's parallel breadth-first search on the current rayon
/// pool (`search`), so the result (pairs, transitions, the first difference and its shortest
/// path) does not depend on the number of threads. The search is bounded by `max_pairs` and by
/// the engine's default memory budget ([`Config::memory_budget`]); beyond either, the verdict is
/// unknown.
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
    search(a, b, translate, max_pairs, Whole).0
}

/// [`lockstep`] of a model `a` and a model `b` whose state is `a`'s with more beside it
/// (`(x, e)`, the centralized closed loop's state and the local supervisors' in obligation 5),
/// storing each pair as `b`'s state alone (16 bytes instead of 24 for one-word states). The
/// search is the same and so is its answer, as long as every reachable pair `(x, (x', e))` has
/// `x' = x`; at the first pair that does not, the verdict is unknown (a difference of the
/// representation, not of the models' behaviour).
pub fn lockstep_embedded<A, B, E>(
    a: &A,
    b: &B,
    translate: &(dyn Fn(u32) -> Option<u32> + Sync),
    max_pairs: Option<u64>,
) -> Lockstep
where
    A: Stepped + Sync,
    B: Stepped<State = (A::State, E)> + Sync,
    E: Packed,
{
    search(a, b, translate, max_pairs, Embedded).0
}

/// The state pairs of a lockstep of `A` and `B`.
pub type Relation<A, B> = Vec<(<A as Stepped>::State, <B as Stepped>::State)>;

/// [`lockstep`], with the pairs it explored: when the verdict holds, they are every reachable
/// pair, a relation that contains the initial pairs and is closed under the lockstep (the
/// certificate of obligation 5, issue 15). The pairs are in breadth-first order, each level
/// in increasing order.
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
    search(a, b, translate, max_pairs, Whole)
}

/// The search of [`lockstep`] and [`lockstep_relation`]: the engine's breadth-first
/// exploration (`crate::explore`) of the pair model [`Pairs`] on the current rayon pool, with
/// one invariant, "no pair differs", and an end at the first level that has a difference.
/// The first difference is the least differing pair of the shallowest level that has one, with
/// the engine's shortest path to it; the counts of a search that holds are those of every
/// reachable pair.
fn search<A, B, R>(
    a: &A,
    b: &B,
    translate: &(dyn Fn(u32) -> Option<u32> + Sync),
    max_pairs: Option<u64>,
    rep: R,
) -> (Lockstep, Relation<A, B>)
where
    A: Stepped + Sync,
    B: Stepped + Sync,
    R: Representation<A, B>,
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
    if let Some(i) = ia
        .iter()
        .zip(&ib)
        .position(|(&x, &y)| rep.join(x, y).is_none())
    {
        return unknown(
            format!("the second model's initial state {i} does not extend the first's"),
            0,
            0,
        );
    }
    drop((ia, ib));
    let model = Pairs {
        a,
        b,
        translate,
        rep,
    };
    let config = Config {
        max_states: max_pairs,
        stop_at_violation: true,
        ..Config::default()
    };
    let differs = [Invariant::never_enables(
        "the pairs agree",
        vec![DIFFERS, NONDETERMINISTIC, DIVERGED],
    )];
    let x = explore(
        &model,
        &config,
        &differs,
        None,
        rayon::current_num_threads(),
    );
    let (pairs, transitions) = (x.stats.states, x.stats.transitions);
    if let Some(pos) = x.hits[0] {
        let at = x.states[pos];
        return match model.expand(at, &mut Vec::new(), true) {
            Found::Differs(detail) => {
                let (_, labels) = x.path_to(&model, pos);
                let found = Lockstep {
                    verdict: Verdict::Violated(Difference {
                        events: labels.iter().map(|&l| a.label(l)).collect(),
                        detail,
                    }),
                    pairs,
                    transitions,
                };
                (found, Vec::new())
            }
            Found::Diverged => unknown(
                "the second model's state no longer extends the first's".into(),
                pairs,
                transitions,
            ),
            _ => unknown("a model is nondeterministic".into(), pairs, transitions),
        };
    }
    if let Some(why) = x.incomplete {
        return unknown(why, pairs, transitions);
    }
    let found = Lockstep {
        verdict: Verdict::Holds,
        pairs,
        transitions,
    };
    let relation = x.states.into_iter().map(|s| model.rep.split(s)).collect();
    (found, relation)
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

    /// Two states doing the same thing, `x` back and forth.
    fn two_cycle() -> des::Automaton {
        from_lists(
            "A",
            &[("p", "x", "q"), ("q", "x", "p")],
            &["p"],
            &["p", "q"],
            &[],
        )
    }

    #[test]
    fn a_model_and_its_minimal_form_agree() {
        // Two states doing the same thing: bisimilar to one state.
        let a = two_cycle();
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

    /// A 3-cycle `x y z` and the line `x y` over the same states: they differ after `x y`.
    fn cycle_and_line() -> (Composition, Composition) {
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
        (one(&a), one(&b))
    }

    #[test]
    fn the_first_difference_has_a_shortest_path() {
        let (ca, cb) = cycle_and_line();
        let r = lockstep(&ca, &cb, &same_names(&ca, &cb), None);
        // The same answer with a step counter beside the line's state, stored whole or embedded.
        let counted = Counted {
            a: &cb,
            m: 2,
            stray: false,
        };
        let whole = lockstep(&ca, &counted, &same_names(&ca, &cb), None);
        assert_eq!(whole.verdict, r.verdict);
        assert_eq!(
            lockstep_embedded(&ca, &counted, &same_names(&ca, &cb), None),
            whole
        );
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

    /// `a` with the number of its steps modulo `m` beside its state: the form of obligation 5's
    /// decentralized closed loop (the centralized state and more). With `stray`, every
    /// successor's first part is an initial state of `a`, which no longer extends `a`'s state.
    struct Counted<'a> {
        a: &'a Composition,
        m: u64,
        stray: bool,
    }

    impl Stepped for Counted<'_> {
        type State = (u64, u64);
        fn initial(&self, out: &mut Vec<(u64, u64)>) {
            out.extend(self.a.initial_states().iter().map(|&x| (x, 0)));
        }
        fn step(&self, (x, c): (u64, u64), out: &mut Vec<(u32, (u64, u64))>) {
            let mut next = Vec::new();
            Stepped::step(self.a, x, &mut next);
            let home = self.a.initial_states()[0];
            out.extend(
                next.into_iter()
                    .map(|(l, t)| (l, (if self.stray { home } else { t }, (c + 1) % self.m))),
            );
        }
        fn marked(&self, (x, _): (u64, u64)) -> bool {
            Stepped::marked(self.a, x)
        }
        fn label(&self, label: u32) -> String {
            Stepped::label(self.a, label)
        }
    }

    #[test]
    fn an_embedded_lockstep_is_the_whole_one_stored_smaller() {
        // A 2-cycle against itself with a step counter modulo 3: 6 pairs, 6 transitions.
        let a = two_cycle();
        let ca = one(&a);
        let counted = Counted {
            a: &ca,
            m: 3,
            stray: false,
        };
        let whole = lockstep(&ca, &counted, &Some, None);
        let embedded = lockstep_embedded(&ca, &counted, &Some, None);
        assert_eq!(whole, embedded);
        assert_eq!(
            (embedded.verdict, embedded.pairs, embedded.transitions),
            (Verdict::Holds, 6, 6)
        );
        // A second state that strays from the first: unknown, never a difference.
        let stray = Counted {
            a: &ca,
            m: 3,
            stray: true,
        };
        assert_eq!(lockstep(&ca, &stray, &Some, None).verdict, Verdict::Holds);
        let r = lockstep_embedded(&ca, &stray, &Some, None);
        assert!(
            matches!(&r.verdict, Verdict::Unknown(w) if w.contains("no longer extends")),
            "{:?}",
            r.verdict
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
