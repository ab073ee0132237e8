//! Decomposability of a global automaton into local automata by natural projection: the
//! hypothesis `A ≅ P_1(A) || ... || P_n(A)` of the paper's Theorem 1 and its Lemma 5 (Karimadini
//! & Lin 2011, Theorem 4: the decomposability conditions DC1-DC4), after DESIGN.md section 3 and
//! MATH.md section 2.
//!
//! Given a deterministic `A` over `E = E_1 ∪ ... ∪ E_n` and the agents' event sets
//! ([`Agents`]), this module
//!
//! - computes the local automata `P_i(A)` in both projection forms of MATH.md 2.4
//!   ([`Projection::Observer`], the subset construction with `L(P_i(A)) = p_i(L(A))`, and
//!   [`Projection::Quotient`], the paper's merge of epsilon-related states);
//! - decides `A ≅ P_1(A) || ... || P_n(A)` directly ([`direct`]): a breadth-first search over
//!   the pairs (state of `A`, state of the team) that finds a pair where the two enable different
//!   events. For a deterministic `A` that is exactly strong bisimulation (the paper's
//!   Definition 4), also when the team is nondeterministic (quotient form); for the observer
//!   form it is the language test `L(||P_i(A)) ⊆ L(A)` of MATH.md 2.5 ("overall exact
//!   decision"). The witness is a shortest distinguishing string;
//! - checks each condition on its own, with a witness in the paper's vocabulary:
//!   [`dc1`] (choice), [`dc2`] (order), [`dc3`] (interleaving of synchronized strings, decided
//!   exactly by `L(P_1(A) || ... || P_n(A)) ⊆ L(A)`) and [`dc4`] (determinism of the local
//!   automata up to language equivalence).
//!
//! For two agents the conditions are the printed DC1-DC4 (DC3 in its exact finite form). For `n`
//! agents DC1 and DC2 range over pairs of events that no agent shares (for two agents these are
//! exactly the pairs `e1 ∈ E1\E2, e2 ∈ E2\E1`), DC3 is the inclusion for the whole team and DC4
//! is checked for every agent; `docs/decompose.md` states what is proved about them.
//!
//! "`∀ q ∈ Q`" is read as every *reachable* state (MATH.md 2.2). Marking is ignored throughout:
//! supervisors are all-marked (MATH.md 2.4).

use std::collections::HashSet;
use std::fmt;

use serde::Serialize;

use crate::automaton::{Automaton, AutomatonBuilder};
use crate::compose::{ComposeOptions, sync_with};
use crate::error::{DesError, Result};
use crate::id::{EventId, StateId};
use crate::lockstep::{Budget, End, Limit, Outcome, PairSeen, Search, Step, from_fn};
use crate::minimize::language_classes;
use crate::project::{epsilon_classes, project_observer_within, project_quotient_ids};
use crate::verdict::Verdict;

/// Which natural projection builds the local automata `P_i(A)` (MATH.md 2.4).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Projection {
    /// The standard projection (epsilon-closure and subset construction): deterministic, with
    /// `L(P_i(A)) = p_i(L(A))` exactly.
    Observer,
    /// The paper's projection: events outside `E_i` become epsilon moves and epsilon-related
    /// states are merged; may be nondeterministic and may over-approximate `p_i(L(A))`.
    Quotient,
}

impl Projection {
    /// The word used in reports: `observer` or `quotient`.
    pub fn word(self) -> &'static str {
        match self {
            Projection::Observer => "observer",
            Projection::Quotient => "quotient",
        }
    }
}

/// The agents' event sets `E_1, ..., E_n`, resolved against the alphabet of `A`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Agents {
    /// `member[i][e]`: whether event `e` of `A` is in `E_{i+1}`.
    member: Vec<Vec<bool>>,
    /// The names of every agent's events, in the order of `A`'s alphabet.
    names: Vec<Vec<String>>,
}

impl Agents {
    /// Resolves the event sets (given by name) against the alphabet of `a`.
    ///
    /// Errors: no agent at all; a name that is not an event of `a`; an event of `a` that is in no
    /// agent's set (the theorem needs `E = E_1 ∪ ... ∪ E_n`).
    pub fn new<S: AsRef<str>>(a: &Automaton, sets: &[Vec<S>]) -> Result<Agents> {
        if sets.is_empty() {
            return Err(DesError::Invalid(
                "decomposition needs at least one agent event set".into(),
            ));
        }
        let alphabet = a.alphabet();
        let mut member = vec![vec![false; alphabet.len()]; sets.len()];
        for (i, set) in sets.iter().enumerate() {
            for name in set {
                let name = name.as_ref();
                let e = alphabet.get(name).ok_or_else(|| DesError::UnknownEvent {
                    event: name.to_string(),
                    context: format!(
                        " (in the event set of agent {}; not an event of '{}')",
                        i + 1,
                        a.name()
                    ),
                })?;
                member[i][e.index()] = true;
            }
        }
        for e in alphabet.ids() {
            if !member.iter().any(|m| m[e.index()]) {
                return Err(DesError::Invalid(format!(
                    "event '{}' of '{}' is in no agent's event set (decomposition needs E = E_1 ∪ ... ∪ E_n)",
                    alphabet.name(e),
                    a.name()
                )));
            }
        }
        let names = member
            .iter()
            .map(|m| {
                alphabet
                    .ids()
                    .filter(|e| m[e.index()])
                    .map(|e| alphabet.name(e).to_string())
                    .collect()
            })
            .collect();
        Ok(Agents { member, names })
    }

    /// The number of agents `n`.
    pub fn len(&self) -> usize {
        self.member.len()
    }

    /// Whether there are no agents (never true for a value built by [`Agents::new`]).
    pub fn is_empty(&self) -> bool {
        self.member.is_empty()
    }

    /// The event names of agent `i` (0-based), in the order of `A`'s alphabet.
    pub fn events(&self, i: usize) -> &[String] {
        &self.names[i]
    }

    /// Whether event `e` of `A` is in the event set of agent `i` (0-based).
    pub fn contains(&self, i: usize, e: EventId) -> bool {
        self.member[i][e.index()]
    }

    /// The membership mask of agent `i` (0-based) over the events of `A`.
    pub fn mask(&self, i: usize) -> &[bool] {
        &self.member[i]
    }

    /// The agents (1-based, as in reports) whose event sets contain `e`.
    pub fn owners(&self, e: EventId) -> Vec<usize> {
        (0..self.len())
            .filter(|&i| self.contains(i, e))
            .map(|i| i + 1)
            .collect()
    }

    /// Whether some agent's event set contains both events (then DC1 and DC2 do not constrain
    /// the pair: one agent decides its order).
    pub fn share(&self, e1: EventId, e2: EventId) -> bool {
        self.member.iter().any(|m| m[e1.index()] && m[e2.index()])
    }

    /// Whether `e` is shared: in the event sets of at least two agents.
    pub fn is_shared(&self, e: EventId) -> bool {
        self.member.iter().filter(|m| m[e.index()]).count() >= 2
    }
}

/// Limits of the checks.
#[derive(Clone, Debug)]
pub struct Options {
    /// The largest observer projection or team composition built; beyond it the verdicts that
    /// need it are [`Verdict::Unknown`].
    pub max_states: Option<usize>,
    /// Asked with the number of states built so far by the observer projections and the team
    /// compositions (a run's memory budget: `checker::memory::des_limit`); when it gives a
    /// reason, the verdicts that need them are [`Verdict::Unknown`] with it.
    pub limit: Option<Limit>,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            max_states: Some(1 << 20),
            limit: None,
        }
    }
}

/// A DC1 (choice) violation: at a reachable state two events no agent shares are both enabled,
/// but one of the orders `e1 e2`, `e2 e1` is missing.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct ChoiceWitness {
    /// The state `q` of `A`.
    pub state: String,
    /// A shortest string from the initial state to `q`.
    pub reached_by: Vec<String>,
    /// The first event (for two agents, the one of `E1 \ E2`).
    pub e1: String,
    /// The agents (1-based) whose event sets contain `e1`.
    pub e1_agents: Vec<usize>,
    /// The second event (for two agents, the one of `E2 \ E1`).
    pub e2: String,
    /// The agents (1-based) whose event sets contain `e2`.
    pub e2_agents: Vec<usize>,
    /// The orders that are undefined at `q` (`[e1, e2]`, `[e2, e1]` or both).
    pub missing: Vec<[String; 2]>,
}

/// A DC2 (order) violation: `δ(q, defined s)!` but not `δ(q, undefined s)!`, where `defined`
/// and `undefined` are the two orders of `e1`, `e2`.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct OrderWitness {
    /// The state `q` of `A`.
    pub state: String,
    /// A shortest string from the initial state to `q`.
    pub reached_by: Vec<String>,
    /// The first event (for two agents, the one of `E1 \ E2`).
    pub e1: String,
    /// The second event (for two agents, the one of `E2 \ E1`).
    pub e2: String,
    /// The order after which `s` is defined.
    pub defined: [String; 2],
    /// The order after which `s` is not defined.
    pub undefined: [String; 2],
    /// The shortest separating string `s` (empty when one order itself is undefined).
    pub separating: Vec<String>,
}

/// A DC3 (interleaving) violation: a string `t` the team of local automata can perform, whose
/// last event `A` refuses, with for every agent the local string `p_i(t)` and a string `s_i` of
/// `A` it comes from.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct InterleavingWitness {
    /// The illegal interleaving `t` (every proper prefix is in `L(A)`).
    pub trace: Vec<String>,
    /// The state of `A` reached by `t` without its last event, where that event is undefined.
    pub state: String,
    /// `p_i(t)` for every agent.
    pub projections: Vec<Vec<String>>,
    /// For every agent a shortest string `s_i ∈ L(A)` with `p_i(s_i) = p_i(t)`; `None` when
    /// there is none, i.e. `p_i(t)` is in `L(P_i(A))` only because the quotient projection
    /// over-approximates `p_i(L(A))`.
    pub sources: Vec<Option<Vec<String>>>,
    /// Whether `t` contains a shared event; an illegal string without one is a failure of choice
    /// or order (DC1/DC2), not of the synchronization DC3 is about.
    pub uses_shared: bool,
}

/// A DC4 violation: a local state with two successors under one event whose future local
/// languages differ.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct LocalWitness {
    /// The agent (1-based).
    pub agent: usize,
    /// The local state `x` of `P_i(A)`.
    pub state: String,
    /// A shortest local string from the initial local state to `x`.
    pub reached_by: Vec<String>,
    /// The event `e`.
    pub event: String,
    /// The two `e`-successors `x1 ≠ x2`.
    pub successors: [String; 2],
    /// A shortest local string `t` defined from exactly one of them.
    pub separating: Vec<String>,
    /// Which successor (0 or 1) can perform `t`.
    pub defined_from: usize,
}

/// Which side of a comparison can do a distinguishing string.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Direction {
    /// The team (or the second automaton) can perform the string, `A` cannot.
    TeamOnly,
    /// `A` (or the first automaton) can perform the string, but after its prefix the team can be
    /// in a state that refuses the last event (only possible for a nondeterministic team).
    AutomatonOnly,
}

/// Why `A ≇ P_1(A) || ... || P_n(A)`: a shortest distinguishing string.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct DirectWitness {
    /// The distinguishing string; every proper prefix is possible on both sides.
    pub trace: Vec<String>,
    /// Which side can perform the whole string.
    pub direction: Direction,
    /// The state of `A` after the prefix.
    pub state: String,
    /// The team state after the prefix (a tuple of local states) that disagrees with `A`.
    pub team_state: String,
}

/// Where the quotient projection of one agent differs from the observer projection (DESIGN.md
/// section 3: "report when they differ"); the observer is exact, so this is where the paper's
/// projection over-approximates `p_i(L(A))` or branches nondeterministically.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct FormDifference {
    /// The agent (1-based).
    pub agent: usize,
    /// A shortest distinguishing local string.
    pub trace: Vec<String>,
    /// [`Direction::TeamOnly`]: the quotient can perform the string, `p_i(L(A))` does not contain
    /// it. [`Direction::AutomatonOnly`]: the string is in `p_i(L(A))` but the quotient can reach,
    /// by its prefix, a state that refuses the last event.
    pub direction: Direction,
}

/// The local automata and the projection-dependent verdicts of one projection form.
#[derive(Clone, Debug)]
pub struct FormReport {
    /// The projection form.
    pub form: Projection,
    /// `P_1(A), ..., P_n(A)` (empty when they could not be built within the budget).
    pub locals: Vec<Automaton>,
    /// DC3: `L(P_1(A) || ... || P_n(A)) ⊆ L(A)`.
    pub dc3: Verdict<InterleavingWitness>,
    /// DC4: every local automaton deterministic up to language equivalence of its successors.
    pub dc4: Verdict<LocalWitness>,
    /// `A ≅ P_1(A) || ... || P_n(A)`.
    pub direct: Verdict<DirectWitness>,
}

impl FormReport {
    /// Whether DC3 and DC4 of this form and the given DC1, DC2 all hold.
    pub fn conditions_hold(
        &self,
        dc1: &Verdict<ChoiceWitness>,
        dc2: &Verdict<OrderWitness>,
    ) -> bool {
        dc1.holds() && dc2.holds() && self.dc3.holds() && self.dc4.holds()
    }
}

/// Every check of this module on one automaton and one set of agents, in both projection forms.
#[derive(Clone, Debug)]
pub struct Report {
    /// The name of `A`.
    pub automaton: String,
    /// The agents' event sets, by name.
    pub agents: Vec<Vec<String>>,
    /// DC1 (choice), independent of the projection form.
    pub dc1: Verdict<ChoiceWitness>,
    /// DC2 (order), independent of the projection form.
    pub dc2: Verdict<OrderWitness>,
    /// DC3, DC4 and the direct test with observer projections.
    pub observer: FormReport,
    /// DC3, DC4 and the direct test with the paper's quotient projections.
    pub quotient: FormReport,
    /// For every agent, where its quotient projection differs from its observer projection
    /// (`None`: bisimilar); empty when the observer projections were not built.
    pub differences: Vec<Option<FormDifference>>,
}

impl Report {
    /// The report of one projection form.
    pub fn form(&self, form: Projection) -> &FormReport {
        match form {
            Projection::Observer => &self.observer,
            Projection::Quotient => &self.quotient,
        }
    }

    /// Whether DC1-DC4 all hold in the given projection form.
    pub fn conditions_hold(&self, form: Projection) -> bool {
        self.form(form).conditions_hold(&self.dc1, &self.dc2)
    }

    /// A human-readable report for one projection form: each condition's verdict with its
    /// witness, the direct verdict, the other form's direct verdict and the differences between
    /// the forms.
    pub fn render(&self, form: Projection) -> String {
        let mut out = String::new();
        let n = self.agents.len();
        out.push_str(&format!(
            "decomposition of '{}' into {n} agent{} ({} projections)\n",
            self.automaton,
            if n == 1 { "" } else { "s" },
            form.word()
        ));
        let fr = self.form(form);
        for (i, set) in self.agents.iter().enumerate() {
            out.push_str(&format!("  E{} = {{{}}}", i + 1, set.join(", ")));
            if let Some(l) = fr.locals.get(i) {
                out.push_str(&format!(
                    "; P{}(A): {} state{}, {} transition{}{}",
                    i + 1,
                    l.num_states(),
                    plural(l.num_states()),
                    l.num_transitions(),
                    plural(l.num_transitions()),
                    if l.is_deterministic() {
                        ""
                    } else {
                        ", nondeterministic"
                    }
                ));
            }
            out.push('\n');
        }
        let line = |out: &mut String, label: &str, word: &str, text: String| {
            out.push_str(&format!("{label:<20}{word}"));
            if !text.is_empty() {
                out.push_str(": ");
                out.push_str(&text);
            }
            out.push('\n');
        };
        line(
            &mut out,
            "DC1 (choice)",
            self.dc1.word(),
            verdict_text(&self.dc1, |w| w.to_string()),
        );
        line(
            &mut out,
            "DC2 (order)",
            self.dc2.word(),
            verdict_text(&self.dc2, |w| w.to_string()),
        );
        line(
            &mut out,
            "DC3 (interleaving)",
            fr.dc3.word(),
            verdict_text(&fr.dc3, |w| w.to_string()),
        );
        let dc4_text = match (&fr.dc4, form) {
            (Verdict::Holds, Projection::Observer) => {
                "the observer projections are deterministic, so DC4 holds trivially".to_string()
            }
            _ => verdict_text(&fr.dc4, |w| w.to_string()),
        };
        line(&mut out, "DC4 (determinism)", fr.dc4.word(), dc4_text);
        let team = (1..=n)
            .map(|i| format!("P{i}(A)"))
            .collect::<Vec<_>>()
            .join(" || ");
        let other = match form {
            Projection::Observer => &self.quotient,
            Projection::Quotient => &self.observer,
        };
        for r in [fr, other] {
            line(
                &mut out,
                &format!("direct ({})", r.form.word()),
                r.direct.word(),
                direct_text(&r.direct, &team),
            );
        }
        let all = self.conditions_hold(form);
        out.push_str(&format!(
            "conditions DC1-DC4 {}; direct test {}{}\n",
            if all { "all hold" } else { "do not all hold" },
            fr.direct.word(),
            match (all, fr.direct.holds()) {
                (true, false) | (false, true) if !matches!(fr.direct, Verdict::Unknown(_)) => {
                    " (they disagree: the direct test is the one to trust)"
                }
                _ => "",
            }
        ));
        for d in self.differences.iter().flatten() {
            out.push_str(&format!("forms differ: {d}\n"));
        }
        out
    }
}

fn plural(n: usize) -> &'static str {
    if n == 1 { "" } else { "s" }
}

fn verdict_text<W>(v: &Verdict<W>, show: impl Fn(&W) -> String) -> String {
    match v {
        Verdict::Holds => String::new(),
        Verdict::Violated(w) => show(w),
        Verdict::Unknown(r) => r.clone(),
    }
}

fn direct_text(v: &Verdict<DirectWitness>, team: &str) -> String {
    match v {
        Verdict::Holds => format!("A ≅ {team}"),
        Verdict::Violated(w) => format!("A ≇ {team}: {w}"),
        Verdict::Unknown(r) => format!("A ≅ {team} undecided: {r}"),
    }
}

/// A string for reports: events separated by spaces, `ε` when empty.
pub fn show_string(s: &[String]) -> String {
    if s.is_empty() {
        "ε".into()
    } else {
        s.join(" ")
    }
}

fn agents_text(agents: &[usize]) -> String {
    let v: Vec<String> = agents.iter().map(|i| i.to_string()).collect();
    if v.len() == 1 {
        format!("agent {}", v[0])
    } else {
        format!("agents {}", v.join(","))
    }
}

impl fmt::Display for ChoiceWitness {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let missing: Vec<String> = self
            .missing
            .iter()
            .map(|[x, y]| format!("δ({}, {x} {y}) is undefined", self.state))
            .collect();
        write!(
            f,
            "at state {} (reached by {}) the private events {} ({}) and {} ({}) are both enabled, but {}",
            self.state,
            show_string(&self.reached_by),
            self.e1,
            agents_text(&self.e1_agents),
            self.e2,
            agents_text(&self.e2_agents),
            missing.join(" and ")
        )
    }
}

impl fmt::Display for OrderWitness {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let s = if self.separating.is_empty() {
            String::new()
        } else {
            format!(" {}", self.separating.join(" "))
        };
        write!(
            f,
            "at state {} (reached by {}) δ({}, {} {}{s})! but not δ({}, {} {}{s})!; separating string s = {}",
            self.state,
            show_string(&self.reached_by),
            self.state,
            self.defined[0],
            self.defined[1],
            self.state,
            self.undefined[0],
            self.undefined[1],
            show_string(&self.separating)
        )
    }
}

impl fmt::Display for InterleavingWitness {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let last = self.trace.last().map(String::as_str).unwrap_or("");
        write!(
            f,
            "the team can do {}, A cannot ({last} is undefined at {})",
            show_string(&self.trace),
            self.state
        )?;
        let two = self.sources.len() == 2;
        let mut parts = Vec::new();
        for (i, (p, s)) in self.projections.iter().zip(&self.sources).enumerate() {
            let name = if two {
                ["s", "s'"][i].to_string()
            } else {
                format!("s{}", i + 1)
            };
            parts.push(match s {
                Some(s) => format!(
                    "p{}({name}) = {} for {name} = {} in L(A)",
                    i + 1,
                    show_string(p),
                    show_string(s)
                ),
                None => format!(
                    "p{}(t) = {} is in L(P{}(A)) but is the projection of no string of A (the quotient over-approximates)",
                    i + 1,
                    show_string(p),
                    i + 1
                ),
            });
        }
        write!(f, "; it interleaves {}", parts.join(", "))?;
        if !self.uses_shared {
            write!(
                f,
                "; it uses no shared event: a choice/order failure (see DC1/DC2)"
            )?;
        }
        Ok(())
    }
}

impl fmt::Display for LocalWitness {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let (yes, no) = if self.defined_from == 0 {
            (&self.successors[0], &self.successors[1])
        } else {
            (&self.successors[1], &self.successors[0])
        };
        write!(
            f,
            "in P{}(A) the local state {} (reached by {}) has two {}-successors {} and {}; t = {} separates them: δ{}({yes}, t)! but not δ{}({no}, t)!",
            self.agent,
            self.state,
            show_string(&self.reached_by),
            self.event,
            self.successors[0],
            self.successors[1],
            show_string(&self.separating),
            self.agent,
            self.agent
        )
    }
}

/// A witness string as its prefix (shown) and its last event (`ε` and nothing when empty).
fn split_trace(trace: &[String]) -> (String, &str) {
    match trace.split_last() {
        Some((l, p)) => (show_string(p), l.as_str()),
        None => ("ε".into(), ""),
    }
}

impl fmt::Display for DirectWitness {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let (prefix, last) = split_trace(&self.trace);
        match self.direction {
            Direction::TeamOnly => write!(
                f,
                "the team can do {}, A cannot ({last} is undefined at {})",
                show_string(&self.trace),
                self.state
            ),
            Direction::AutomatonOnly => write!(
                f,
                "A can do {}, but after {prefix} the team can be in state {} which refuses {last}",
                show_string(&self.trace),
                self.team_state
            ),
        }
    }
}

impl fmt::Display for FormDifference {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let (prefix, last) = split_trace(&self.trace);
        match self.direction {
            Direction::TeamOnly => write!(
                f,
                "the quotient P{}(A) can do {}, which is not in p{}(L(A))",
                self.agent,
                show_string(&self.trace),
                self.agent
            ),
            Direction::AutomatonOnly => write!(
                f,
                "after {prefix} the quotient P{}(A) can be in a state that refuses {last}, although {} is in p{}(L(A))",
                self.agent,
                show_string(&self.trace),
                self.agent
            ),
        }
    }
}

/// The reachable states of a deterministic automaton in breadth-first order, with parent links
/// for shortest paths.
struct Tree {
    order: Vec<StateId>,
    parent: Vec<Option<(StateId, EventId)>>,
}

impl Tree {
    fn new(a: &Automaton) -> Tree {
        let n = a.num_states();
        let mut seen = vec![false; n];
        let mut parent = vec![None; n];
        let mut order = Vec::new();
        for &q in a.initial() {
            if !seen[q.index()] {
                seen[q.index()] = true;
                order.push(q);
            }
        }
        let mut i = 0;
        while i < order.len() {
            let q = order[i];
            for x in a.edges(q) {
                if !seen[x.target.index()] {
                    seen[x.target.index()] = true;
                    parent[x.target.index()] = Some((q, x.event));
                    order.push(x.target);
                }
            }
            i += 1;
        }
        Tree { order, parent }
    }

    fn path(&self, mut q: StateId) -> Vec<EventId> {
        let mut out = Vec::new();
        while let Some((p, e)) = self.parent[q.index()] {
            out.push(e);
            q = p;
        }
        out.reverse();
        out
    }
}

fn names(a: &Automaton, s: &[EventId]) -> Vec<String> {
    s.iter()
        .map(|&e| a.alphabet().name(e).to_string())
        .collect()
}

fn require_deterministic(a: &Automaton) -> Result<()> {
    a.require_deterministic().map_err(|e| match e {
        DesError::NotDeterministic { automaton, detail } => DesError::NotDeterministic {
            automaton,
            detail: format!("{detail} (decomposition is defined for deterministic automata)"),
        },
        other => other,
    })
}

fn check_agents(a: &Automaton, agents: &Agents) -> Result<()> {
    if agents.member.iter().any(|m| m.len() != a.alphabet().len()) {
        return Err(DesError::Invalid(format!(
            "the agents' event sets were resolved against another alphabet than that of '{}'",
            a.name()
        )));
    }
    Ok(())
}

/// The pairs `(e1, e2)` of events no agent shares, `e1` first in the paper's orientation (for two
/// agents `e1 ∈ E1 \ E2`).
fn private_pairs(a: &Automaton, agents: &Agents) -> Vec<(EventId, EventId)> {
    let ids: Vec<EventId> = a.alphabet().ids().collect();
    // The first agent owning each event, for the orientation.
    let first: Vec<Option<usize>> = ids
        .iter()
        .map(|&e| (0..agents.len()).find(|&i| agents.contains(i, e)))
        .collect();
    let mut out = Vec::new();
    for (k, &x) in ids.iter().enumerate() {
        for &y in &ids[k + 1..] {
            if !agents.share(x, y) {
                // Orient by the first agent that owns one of them.
                if first[y.index()] < first[x.index()] {
                    out.push((y, x));
                } else {
                    out.push((x, y));
                }
            }
        }
    }
    out
}

/// The transition function of a deterministic automaton as a dense table when it is small
/// (DC1 and DC2 look up every private pair at every state), else by binary search.
struct Delta<'a> {
    a: &'a Automaton,
    k: usize,
    table: Option<Vec<u32>>,
}

impl<'a> Delta<'a> {
    const DENSE_LIMIT: usize = 1 << 24;

    fn new(a: &'a Automaton) -> Self {
        let k = a.alphabet().len();
        let table = (a.num_states().saturating_mul(k) <= Self::DENSE_LIMIT).then(|| {
            let mut t = vec![u32::MAX; a.num_states() * k];
            for (q, e, x) in a.transitions() {
                t[q.index() * k + e.index()] = x.as_u32();
            }
            t
        });
        Delta { a, k, table }
    }

    #[inline]
    fn get(&self, q: StateId, e: EventId) -> Option<StateId> {
        match &self.table {
            Some(t) => {
                let x = t[q.index() * self.k + e.index()];
                (x != u32::MAX).then(|| StateId::from_u32(x))
            }
            None => self.a.successor(q, e),
        }
    }

    #[inline]
    fn run2(&self, q: StateId, e1: EventId, e2: EventId) -> Option<StateId> {
        self.get(self.get(q, e1)?, e2)
    }
}

/// DC1 (choice): at every reachable state `q`, for all events `e1`, `e2` that no agent shares
/// (for two agents `e1 ∈ E1\E2`, `e2 ∈ E2\E1`), `δ(q,e1)! ∧ δ(q,e2)! ⇒ δ(q,e1e2)! ∧ δ(q,e2e1)!`.
///
/// Cost `O(n·p)` for `n` reachable states and `p` private pairs; the first violation in
/// breadth-first order of the states is reported.
pub fn dc1(a: &Automaton, agents: &Agents) -> Result<Verdict<ChoiceWitness>> {
    require_deterministic(a)?;
    check_agents(a, agents)?;
    let pairs = private_pairs(a, agents);
    let tree = Tree::new(a);
    let delta = Delta::new(a);
    for &q in &tree.order {
        for &(e1, e2) in &pairs {
            if delta.get(q, e1).is_none() || delta.get(q, e2).is_none() {
                continue;
            }
            let mut missing = Vec::new();
            for (x, y) in [(e1, e2), (e2, e1)] {
                if delta.run2(q, x, y).is_none() {
                    missing.push([
                        a.alphabet().name(x).to_string(),
                        a.alphabet().name(y).to_string(),
                    ]);
                }
            }
            if !missing.is_empty() {
                return Ok(Verdict::Violated(ChoiceWitness {
                    state: a.state_label(q),
                    reached_by: names(a, &tree.path(q)),
                    e1: a.alphabet().name(e1).to_string(),
                    e1_agents: agents.owners(e1),
                    e2: a.alphabet().name(e2).to_string(),
                    e2_agents: agents.owners(e2),
                    missing,
                }));
            }
        }
    }
    Ok(Verdict::Holds)
}

/// DC2 (order): at every reachable state `q`, for all events `e1`, `e2` that no agent shares and
/// every string `s`, `δ(q, e1 e2 s)! ⇔ δ(q, e2 e1 s)!`.
///
/// Finite form (MATH.md 2.5): `δ(q,e1e2)! ⇔ δ(q,e2e1)!`, and when both are defined the two
/// states are language-equivalent, tested in `O(1)` on the classes of
/// [`language_classes`]; the witness `s` is a shortest separating string (breadth-first search
/// over pairs of states).
pub fn dc2(a: &Automaton, agents: &Agents) -> Result<Verdict<OrderWitness>> {
    require_deterministic(a)?;
    check_agents(a, agents)?;
    let pairs = private_pairs(a, agents);
    if pairs.is_empty() {
        return Ok(Verdict::Holds);
    }
    let classes = language_classes(a, false)?;
    let tree = Tree::new(a);
    let delta = Delta::new(a);
    let name = |e: EventId| a.alphabet().name(e).to_string();
    for &q in &tree.order {
        for &(e1, e2) in &pairs {
            let q12 = delta.run2(q, e1, e2);
            let q21 = delta.run2(q, e2, e1);
            let found = match (q12, q21) {
                (None, None) => None,
                (Some(_), None) => Some((true, Vec::new())),
                (None, Some(_)) => Some((false, Vec::new())),
                (Some(x), Some(y)) => {
                    if classes[x.index()] == classes[y.index()] {
                        None
                    } else {
                        let (s, first) = separating_det(a, x, y).expect(
                            "states of different language classes have a separating string",
                        );
                        Some((first, s))
                    }
                }
            };
            if let Some((first_defined, s)) = found {
                let (d, u) = if first_defined {
                    ([name(e1), name(e2)], [name(e2), name(e1)])
                } else {
                    ([name(e2), name(e1)], [name(e1), name(e2)])
                };
                return Ok(Verdict::Violated(OrderWitness {
                    state: a.state_label(q),
                    reached_by: names(a, &tree.path(q)),
                    e1: name(e1),
                    e2: name(e2),
                    defined: d,
                    undefined: u,
                    separating: names(a, &s),
                }));
            }
        }
    }
    Ok(Verdict::Holds)
}

/// A shortest string defined from exactly one of the states `x`, `y` of a deterministic
/// automaton, with whether it is defined from `x`; `None` when they are language-equivalent.
fn separating_det(a: &Automaton, x: StateId, y: StateId) -> Option<(Vec<EventId>, bool)> {
    let mut expand = from_fn(
        |&(p, q): &(StateId, StateId), push: &mut dyn FnMut(EventId, (StateId, StateId))| {
            for e in a.alphabet().ids() {
                match (a.successor(p, e), a.successor(q, e)) {
                    (None, None) => {}
                    (Some(_), None) => return Step::Stop((e, true)),
                    (None, Some(_)) => return Step::Stop((e, false)),
                    (Some(p2), Some(q2)) => push(e, (p2, q2)),
                }
            }
            Step::Go
        },
    );
    separated(Search::default().run(&mut expand, [(x, y)]))
}

/// The separating string of a search stopped on its last event `e`, defined from the left
/// state when `left`.
fn separated<N>(out: Outcome<N, EventId, (EventId, bool)>) -> Option<(Vec<EventId>, bool)> {
    match out.end {
        End::Differs {
            mut trace,
            found: (e, left),
            ..
        } => {
            trace.push(e);
            Some((trace, left))
        }
        End::Agrees | End::Budget(_) | End::Limit(_) => None,
    }
}

/// A shortest string defined from exactly one of the states `x`, `y` of a possibly
/// nondeterministic automaton (`δ(x, t)!` meaning some path labelled `t` leaves `x`), with whether
/// it is defined from `x`; `None` when their future languages are equal. Breadth-first search
/// over pairs of state sets (the subset construction run on both sides at once, so it may meet
/// exponentially many), under `limit`: `Err` with its reason when the limit stops it.
fn separating_nfa(
    a: &Automaton,
    x: StateId,
    y: StateId,
    limit: Option<&Limit>,
) -> std::result::Result<Option<(Vec<EventId>, bool)>, String> {
    type Pair = (Vec<StateId>, Vec<StateId>);
    let step = |s: &[StateId], e: EventId| -> Vec<StateId> {
        let mut out: Vec<StateId> = s
            .iter()
            .flat_map(|&q| a.edges_on(q, e).iter().map(|x| x.target))
            .collect();
        out.sort_unstable();
        out.dedup();
        out
    };
    let mut expand = from_fn(|(s, t): &Pair, push: &mut dyn FnMut(EventId, Pair)| {
        for e in a.alphabet().ids() {
            let (s1, s2) = (step(s, e), step(t, e));
            if s1.is_empty() != s2.is_empty() {
                return Step::Stop((e, !s1.is_empty()));
            }
            if !s1.is_empty() {
                push(e, (s1, s2));
            }
        }
        Step::Go
    });
    let out = Search::default()
        .limit(limit.cloned())
        .run(&mut expand, [(vec![x], vec![y])]);
    match out.end {
        End::Limit(why) => Err(why),
        _ => Ok(separated(out)),
    }
}

/// The result of comparing a deterministic automaton with a (possibly nondeterministic) one over
/// the same event names: a shortest string on which they disagree.
struct Disagreement {
    trace: Vec<EventId>,
    direction: Direction,
    state: StateId,
    other_state: StateId,
}

/// Breadth-first search over the pairs `(q, t)` reachable together from the initial states of the
/// deterministic `a` and of `b`, stopping at the first pair where an event is enabled on one side
/// only; every event of `b` must be an event of `a` (true of local automata and of the team).
/// With `inclusion_only`, only events `b` enables and `a` refuses count (this decides
/// `L(b) ⊆ L(a)`); otherwise both directions count, which decides strong bisimilarity for a
/// deterministic `a` (docs/decompose.md: every reachable pair of a bisimulation is in it, and the
/// reachable pairs with equal enabled sets form one).
///
/// `limit` (a run's memory budget) bounds the search: `Related::Stopped` with its reason.
fn compare(a: &Automaton, b: &Automaton, inclusion_only: bool, limit: Option<&Limit>) -> Related {
    relate(a, b, inclusion_only, false, limit)
}

/// How a search over pairs of states of [`relate`] ended.
enum Related {
    /// No pair differs: the pairs visited, when they were kept.
    Agree(Vec<(StateId, StateId)>),
    /// A shortest string on which the two sides differ.
    Differ(Disagreement),
    /// The limit stopped the search first, with its reason.
    Stopped(String),
}

/// The search of [`compare`], which, when the automata agree, returns the pairs it visited: the
/// pairs `(q, t)` reachable together, `t` a state of `b` (none when `a` has no initial state).
fn relate(
    a: &Automaton,
    b: &Automaton,
    inclusion_only: bool,
    keep: bool,
    limit: Option<&Limit>,
) -> Related {
    let Some(q0) = a.initial_state() else {
        return Related::Agree(Vec::new());
    };
    // For every event of `a`, its id in `b` (events are matched by name).
    let to_b: Vec<Option<EventId>> = a.alphabet().names().map(|n| b.alphabet().get(n)).collect();
    let mut expand = from_fn(
        |&(q, t): &(StateId, StateId), push: &mut dyn FnMut(EventId, (StateId, StateId))| {
            for e in a.alphabet().ids() {
                let qa = a.successor(q, e);
                let tb = to_b[e.index()].map(|eb| b.edges_on(t, eb)).unwrap_or(&[]);
                match (qa, tb.is_empty()) {
                    (None, true) => {}
                    (None, false) => return Step::Stop((e, Direction::TeamOnly)),
                    (Some(_), true) if !inclusion_only => {
                        return Step::Stop((e, Direction::AutomatonOnly));
                    }
                    (Some(_), true) => {}
                    (Some(q2), false) => tb.iter().for_each(|x| push(e, (q2, x.target))),
                }
            }
            Step::Go
        },
    );
    let mut search = Search::with_seen(PairSeen::of_states(a.num_states(), b.num_states()))
        .limit(limit.cloned());
    if keep {
        search = search.keep_nodes();
    }
    let out = search.run(&mut expand, b.initial().iter().map(|&t0| (q0, t0)));
    match out.end {
        End::Differs {
            mut trace,
            node: (state, other_state),
            found: (e, direction),
            ..
        } => {
            trace.push(e);
            Related::Differ(Disagreement {
                trace,
                direction,
                state,
                other_state,
            })
        }
        End::Limit(why) => {
            Related::Stopped(format!("the search over pairs of states stopped: {why}"))
        }
        // No node budget is set.
        End::Agrees | End::Budget(_) => Related::Agree(out.kept),
    }
}

/// The team `P_1(A) || ... || P_n(A)` with named tuple states, or the reason it was not built.
fn team(locals: &[Automaton], options: &Options) -> std::result::Result<Automaton, String> {
    let refs: Vec<&Automaton> = locals.iter().collect();
    sync_with(
        &refs,
        &ComposeOptions {
            name_states: true,
            max_states: options.max_states,
            limit: options.limit.clone(),
        },
    )
    .map_err(|e| format!("the team composition was not built: {e}"))
}

/// DC3 (interleaving of synchronized strings), decided exactly by
/// `L(P_1(A) || ... || P_n(A)) ⊆ L(A)` (MATH.md 2.5): the literal condition quantifies over
/// infinitely many pairs of strings; the team's language is the union of the synchronous
/// products `p_1(s_1) | ... | p_n(s_n)` over the local strings the projections admit. The
/// witness is a shortest illegal string `t`, with a string `s_i` of `A` behind every `p_i(t)`.
///
/// `locals` are the agents' local automata in either projection form (see [`local_automata`]).
pub fn dc3(
    a: &Automaton,
    agents: &Agents,
    locals: &[Automaton],
    options: &Options,
) -> Result<Verdict<InterleavingWitness>> {
    require_deterministic(a)?;
    check_agents(a, agents)?;
    let team = match team(locals, options) {
        Ok(t) => t,
        Err(reason) => return Ok(Verdict::Unknown(reason)),
    };
    let d = match compare(a, &team, true, options.limit.as_ref()) {
        Related::Agree(_) => return Ok(Verdict::Holds),
        Related::Stopped(why) => return Ok(Verdict::Unknown(why)),
        Related::Differ(d) => d,
    };
    // Every event of the team is an event of `A` (locals are over subsets of E).
    let t = d.trace;
    let mut projections = Vec::new();
    let mut sources = Vec::new();
    for i in 0..agents.len() {
        let p: Vec<EventId> = t
            .iter()
            .copied()
            .filter(|&e| agents.contains(i, e))
            .collect();
        sources.push(lift(a, agents.mask(i), &p).map(|s| names(a, &s)));
        projections.push(names(a, &p));
    }
    Ok(Verdict::Violated(InterleavingWitness {
        uses_shared: t.iter().any(|&e| agents.is_shared(e)),
        trace: names(a, &t),
        state: a.state_label(d.state),
        projections,
        sources,
    }))
}

/// A shortest string `s ∈ L(A)` whose projection onto the events of `mask` is `w`.
fn lift(a: &Automaton, mask: &[bool], w: &[EventId]) -> Option<Vec<EventId>> {
    let q0 = a.initial_state()?;
    // A node is a state of `A` and how much of `w` the string to it has projected to.
    let mut expand = from_fn(
        |&(q, pos): &(StateId, usize), push: &mut dyn FnMut(EventId, (StateId, usize))| {
            if pos == w.len() {
                return Step::Stop(());
            }
            for x in a.edges(q) {
                if !mask[x.event.index()] {
                    push(x.event, (x.target, pos));
                } else if w[pos] == x.event {
                    push(x.event, (x.target, pos + 1));
                }
            }
            Step::Go
        },
    );
    match Search::default().run(&mut expand, [(q0, 0)]).end {
        End::Differs { trace, .. } => Some(trace),
        End::Agrees | End::Budget(_) | End::Limit(_) => None,
    }
}

/// DC4: in every local automaton `P_i(A)`, any two successors `x1 ≠ x2` of one local state
/// under one event have the same future local language (`δ_i(x1,t)! ⇔ δ_i(x2,t)!` for all
/// `t ∈ E_i*`), i.e. `P_i(A)` is bisimilar to a deterministic automaton.
///
/// With observer projections the local automata are deterministic and DC4 holds trivially; the
/// check still runs. The witness names the agent, the local state, the event, the two
/// successors and a shortest separating local string.
pub fn dc4(locals: &[Automaton]) -> Verdict<LocalWitness> {
    dc4_within(locals, None)
}

/// [`dc4`] under `limit` (a run's memory budget), which bounds each search for a separating
/// string over pairs of state sets: [`Verdict::Unknown`] with its reason when it stops one.
pub fn dc4_within(locals: &[Automaton], limit: Option<&Limit>) -> Verdict<LocalWitness> {
    for (i, l) in locals.iter().enumerate() {
        let tree = Tree::new(l);
        // Pairs already found language-equivalent: quotients repeat the same pair of successors
        // under many events (self-loops of merged classes).
        let mut equivalent: HashSet<(StateId, StateId)> = HashSet::new();
        for &x in &tree.order {
            let edges = l.edges(x);
            for (k, e1) in edges.iter().enumerate() {
                for e2 in &edges[k + 1..] {
                    if e2.event != e1.event {
                        break;
                    }
                    if equivalent.contains(&(e1.target, e2.target)) {
                        continue;
                    }
                    let separating = match separating_nfa(l, e1.target, e2.target, limit) {
                        Ok(s) => s,
                        Err(why) => {
                            return Verdict::Unknown(format!(
                                "the search for a separating string of agent {} stopped: {why}",
                                i + 1
                            ));
                        }
                    };
                    if let Some((t, first)) = separating {
                        return Verdict::Violated(LocalWitness {
                            agent: i + 1,
                            state: l.state_label(x),
                            reached_by: names(l, &tree.path(x)),
                            event: l.alphabet().name(e1.event).to_string(),
                            successors: [l.state_label(e1.target), l.state_label(e2.target)],
                            separating: names(l, &t),
                            defined_from: if first { 0 } else { 1 },
                        });
                    }
                    equivalent.insert((e1.target, e2.target));
                }
            }
        }
    }
    Verdict::Holds
}

/// The direct test `A ≅ P_1(A) || ... || P_n(A)` (strong bisimulation, the paper's
/// Definition 4), with a shortest distinguishing string when it fails.
///
/// `A` is deterministic, so a bisimulation relates every string's state of `A` to every team
/// state the same string reaches; the test searches the reachable pairs for one where the two
/// sides enable different events. With observer projections this is
/// `L(P_1(A) || ... || P_n(A)) ⊆ L(A)` (the other inclusion always holds); with quotient
/// projections the team may be nondeterministic, and a team state that refuses an event `A`
/// allows is also a difference ([`Direction::AutomatonOnly`]).
pub fn direct(
    a: &Automaton,
    agents: &Agents,
    locals: &[Automaton],
    options: &Options,
) -> Result<Verdict<DirectWitness>> {
    require_deterministic(a)?;
    check_agents(a, agents)?;
    let team = match team(locals, options) {
        Ok(t) => t,
        Err(reason) => return Ok(Verdict::Unknown(reason)),
    };
    Ok(match compare(a, &team, false, options.limit.as_ref()) {
        Related::Agree(_) => Verdict::Holds,
        Related::Stopped(why) => Verdict::Unknown(why),
        Related::Differ(d) => Verdict::Violated(DirectWitness {
            trace: names(a, &d.trace),
            direction: d.direction,
            state: a.state_label(d.state),
            team_state: team.state_label(d.other_state),
        }),
    })
}

/// The local automata `P_1(A), ..., P_n(A)` in the given projection form, each over its agent's
/// events and named `P<i>(<name of A>)`.
///
/// Both forms are taken of the accessible part of `A` (the conditions speak of reachable
/// states). Local states are named by the states of `A` they stand for: `{q1,q2}` is the class
/// (quotient) or the unobservable reach (observer) holding `q1` and `q2`. Errors: a
/// nondeterministic `A`; [`DesError::TooLarge`] when an observer projection exceeds
/// `options.max_states`, [`DesError::Stopped`] when `options.limit` stops one.
pub fn local_automata(
    a: &Automaton,
    agents: &Agents,
    form: Projection,
    options: &Options,
) -> Result<Vec<Automaton>> {
    Ok(locals_with_sets(a, agents, form, options)?
        .into_iter()
        .map(|(local, _)| local)
        .collect())
}

/// The local automata of [`local_automata`], each with the set of states of `A` every one of
/// its states stands for (the observer's subset or the quotient's class, sorted, in `A`'s ids:
/// those of the accessible part are `A`'s reachable states in increasing order).
fn locals_with_sets(
    a: &Automaton,
    agents: &Agents,
    form: Projection,
    options: &Options,
) -> Result<Vec<(Automaton, Vec<Vec<StateId>>)>> {
    require_deterministic(a)?;
    check_agents(a, agents)?;
    let acc = named_accessible(a);
    let mut reachable = Tree::new(a).order;
    reachable.sort_unstable();
    let mut out = Vec::with_capacity(agents.len());
    for i in 0..agents.len() {
        let keep: Vec<EventId> = acc
            .alphabet()
            .ids()
            .filter(|&e| agents.contains(i, e))
            .collect();
        let name = format!("P{}({})", i + 1, a.name());
        let (local, sets) = match form {
            Projection::Observer => {
                let budget = Budget {
                    max_states: options.max_states,
                    limit: options.limit.clone(),
                };
                let o = project_observer_within(&acc, &keep, &budget)?;
                let sets = observer_sets(&acc, agents.mask(i), &o);
                (o, sets)
            }
            Projection::Quotient => {
                let q = project_quotient_ids(&acc, &keep)?;
                let mut members = vec![Vec::new(); q.num_states()];
                for (s, c) in epsilon_classes(&acc, &keep)?.into_iter().enumerate() {
                    members[c.index()].push(StateId::new(s));
                }
                (q, members)
            }
        };
        let labels: Vec<String> = sets
            .iter()
            .map(|set| set_label(&set.iter().map(|&q| acc.state_label(q)).collect::<Vec<_>>()))
            .collect();
        let sets = sets
            .into_iter()
            .map(|set| set.into_iter().map(|q| reachable[q.index()]).collect())
            .collect();
        out.push((relabel(&local, name, &labels), sets));
    }
    Ok(out)
}

fn set_label(members: &[String]) -> String {
    format!("{{{}}}", members.join(","))
}

/// For every state of the observer `o` of `acc` (kept events `mask`), the set of states of
/// `acc` it stands for: the states reachable by strings whose projection is a string leading to
/// it (in increasing order).
fn observer_sets(acc: &Automaton, mask: &[bool], o: &Automaton) -> Vec<Vec<StateId>> {
    // The events of `o` in `acc`'s ids (same names, kept order).
    let to_acc: Vec<EventId> = o
        .alphabet()
        .names()
        .map(|n| acc.alphabet().get(n).expect("kept events are events of A"))
        .collect();
    let closure = |set: &mut Vec<bool>| {
        let mut stack: Vec<StateId> = acc.states().filter(|q| set[q.index()]).collect();
        while let Some(q) = stack.pop() {
            for x in acc.edges(q) {
                if !mask[x.event.index()] && !set[x.target.index()] {
                    set[x.target.index()] = true;
                    stack.push(x.target);
                }
            }
        }
    };
    // Breadth first along a spanning tree of `o`: a state's set is the closed successor set of
    // its parent's (the observer's own construction, replayed once per state).
    let tree = Tree::new(o);
    let mut sets: Vec<Vec<bool>> = vec![Vec::new(); o.num_states()];
    let mut out = vec![Vec::new(); o.num_states()];
    for &x in &tree.order {
        let mut set = vec![false; acc.num_states()];
        match tree.parent[x.index()] {
            None => {
                for &q in acc.initial() {
                    set[q.index()] = true;
                }
            }
            Some((p, e)) => {
                let ea = to_acc[e.index()];
                for q in acc.states().filter(|q| sets[p.index()][q.index()]) {
                    for y in acc.edges_on(q, ea) {
                        set[y.target.index()] = true;
                    }
                }
            }
        }
        closure(&mut set);
        out[x.index()] = acc.states().filter(|q| set[q.index()]).collect();
        sets[x.index()] = set;
    }
    out
}

/// The evidence of a direct test that holds ([`direct_relation`]): the pairs it visited, each
/// as a state of `A` and, per agent, the states of `A` its local state stands for.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct DirectRelation {
    /// Per agent, the sets of states of `A` that its local automaton's states stand for (each
    /// sorted), in the local automaton's state order: the observer's subsets, or the quotient's
    /// classes.
    pub sets: Vec<Vec<Vec<StateId>>>,
    /// The pairs reachable together: a state of `A` and, per agent, the index of its set in
    /// that agent's `sets`, in the search's order (breadth first).
    pub pairs: Vec<(StateId, Vec<usize>)>,
}

/// The direct test `A ≅ P_1(A) || ... || P_n(A)` in projection form `form` ([`direct`]'s
/// search), with its evidence when it holds: every pair of a state of `A` and a team state
/// reachable together, the team state as the sets of states of `A` its agents' local states
/// stand for (observer: the subsets; quotient: the classes). `None` when the test does not
/// hold or the team was not built within `options.max_states` (call [`direct`] for the verdict
/// and its witness). Errors: those of [`local_automata`].
///
/// On such a relation the test can be checked again without the projections: every set is
/// closed under the events its agent does not observe and holds its pair's state (quotient:
/// only the initial pair's, since the quotients may step nondeterministically into classes
/// that do not), the events every observing agent finds enabled in its set are those enabled
/// at the pair's state, and the relation is closed under the steps of `A` (observer: one pair
/// holds the moved sets; quotient: a pair for every choice of the moved states' classes).
/// `certify` checks these.
pub fn direct_relation(
    a: &Automaton,
    agents: &Agents,
    form: Projection,
    options: &Options,
) -> Result<Option<DirectRelation>> {
    let (locals, sets): (Vec<Automaton>, Vec<Vec<Vec<StateId>>>) =
        locals_with_sets(a, agents, form, options)?
            .into_iter()
            .unzip();
    let refs: Vec<&Automaton> = locals.iter().collect();
    let compose = ComposeOptions {
        name_states: false,
        max_states: options.max_states,
        limit: options.limit.clone(),
    };
    let Ok((team, tuples)) = crate::compose::sync_tuples(&refs, &compose) else {
        return Ok(None);
    };
    let n = locals.len();
    let visited = match relate(a, &team, false, true, options.limit.as_ref()) {
        Related::Agree(visited) => Some(visited),
        Related::Differ(_) | Related::Stopped(_) => None,
    };
    Ok(visited.map(|visited| DirectRelation {
        sets,
        pairs: visited
            .into_iter()
            .map(|(q, t)| {
                let tuple = &tuples[t.index() * n..(t.index() + 1) * n];
                (q, tuple.iter().map(|x| x.index()).collect())
            })
            .collect(),
    }))
}

/// `a` renamed, with state `q` named `labels[q]`.
fn relabel(a: &Automaton, name: String, labels: &[String]) -> Automaton {
    let mut b = AutomatonBuilder::new(name, a.alphabet().clone());
    for q in a.states() {
        let nq = b.add_state(Some(labels[q.index()].clone()));
        b.set_marked(nq, a.is_marked(q));
    }
    for &q in a.initial() {
        b.add_initial(q);
    }
    for (q, e, t) in a.transitions() {
        b.add_transition(q, e, t);
    }
    b.build()
}

/// A copy of the accessible part of `a` in which every state is named by its label in `a`, so
/// that local states read as sets of states of `A` in reports.
fn named_accessible(a: &Automaton) -> Automaton {
    let tree = Tree::new(a);
    let mut map = vec![None; a.num_states()];
    let mut b = AutomatonBuilder::new(a.name(), a.alphabet().clone());
    let mut reachable: Vec<StateId> = tree.order.clone();
    reachable.sort_unstable();
    for &q in &reachable {
        let nq = b.add_state(Some(a.state_label(q)));
        b.set_marked(nq, a.is_marked(q));
        map[q.index()] = Some(nq);
    }
    for &q in a.initial() {
        if let Some(nq) = map[q.index()] {
            b.add_initial(nq);
        }
    }
    for (q, e, t) in a.transitions() {
        if let (Some(nq), Some(nt)) = (map[q.index()], map[t.index()]) {
            b.add_transition(nq, e, nt);
        }
    }
    b.build()
}

/// Runs every check on `A`: DC1 and DC2, and in both projection forms the local automata, DC3,
/// DC4 and the direct test, with the differences between the forms.
///
/// Errors: a nondeterministic `A`, or agents resolved against another alphabet. A budget hit
/// (`options.max_states`) or a stop of the limit (`options.limit`) makes the affected verdicts
/// [`Verdict::Unknown`].
pub fn check(a: &Automaton, agents: &Agents, options: &Options) -> Result<Report> {
    require_deterministic(a)?;
    check_agents(a, agents)?;
    let form_report = |form: Projection| -> Result<FormReport> {
        let locals = match local_automata(a, agents, form, options) {
            Ok(l) => l,
            Err(e @ (DesError::TooLarge { .. } | DesError::Stopped(_))) => {
                let reason = format!("the {} projections were not built: {e}", form.word());
                return Ok(FormReport {
                    form,
                    locals: Vec::new(),
                    dc3: Verdict::Unknown(reason.clone()),
                    dc4: Verdict::Unknown(reason.clone()),
                    direct: Verdict::Unknown(reason),
                });
            }
            Err(e) => return Err(e),
        };
        Ok(FormReport {
            form,
            dc3: dc3(a, agents, &locals, options)?,
            dc4: dc4_within(&locals, options.limit.as_ref()),
            direct: direct(a, agents, &locals, options)?,
            locals,
        })
    };
    let observer = form_report(Projection::Observer)?;
    let quotient = form_report(Projection::Quotient)?;
    let differences = if observer.locals.is_empty() {
        Vec::new()
    } else {
        observer
            .locals
            .iter()
            .zip(&quotient.locals)
            .enumerate()
            .map(|(i, (o, q))| {
                // Two projections of one agent, each within the state budget: not limited.
                match compare(o, q, false, None) {
                    Related::Differ(d) => Some(FormDifference {
                        agent: i + 1,
                        trace: names(o, &d.trace),
                        direction: d.direction,
                    }),
                    Related::Agree(_) | Related::Stopped(_) => None,
                }
            })
            .collect()
    };
    Ok(Report {
        automaton: a.name().to_string(),
        agents: agents.names.clone(),
        dc1: dc1(a, agents)?,
        dc2: dc2(a, agents)?,
        observer,
        quotient,
        differences,
    })
}
