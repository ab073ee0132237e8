//! Supervisors from automaton files (issue 17): an automaton written once over the paper's
//! vocabulary (DESIGN.md section 4) with placeholders for the followers, instantiated for every
//! pair or follower of a team, and the reverse, the built-in automata written in that form
//! (`verify --export`).
//!
//! A **pair supervisor** (the paper's `K_C`, section IV-B) names the pair's two followers
//! `{k}` and `{l}`: `Cr+_{k}`, `C0_{l}`, `d_{k}(i,j)`, `Ca_{k}{l}F`, `Ca_{l}{k}N`, `Clr_{k}{l}`,
//! `R_{k}{l}`, and the stop requests as the paper writes them for two followers, `Stop_{l}`
//! (`{k}` stops `{l}`) or with both followers, `Stop_{k}{l}`. It is instantiated for every pair
//! `k < l`.
//!
//! A **follower module** (the paper's `K_Fk`, section IV-A) names its follower `{k}` and any
//! other follower `{o}`: an event with `{o}` stands for that event with every other follower,
//! so a module written for two followers is the module of a larger team too (its transitions
//! with `{o}` are repeated for every other follower). It starts in its initial state, or, for a
//! follower that starts in ring 1, in its state named `in` when it has one (as `K_Fk` does).
//!
//! Whether an event is controllable is the closed loop's (commands, `C0`, stops and releases
//! are; detections, alarms and `Clr` are not), whatever the file says. Everything else is
//! checked when the template is read: every event must be one of the vocabulary (no follower
//! written by number, no placeholder other than the template's, no region outside the
//! partition), no two names may denote the same event, and the automaton must be
//! deterministic. Each problem is a [`TemplateError`] naming the event.

use des::{Alphabet, Automaton, AutomatonBuilder, Event, EventId, StateId};

use crate::models::Names;
use crate::partition::{Direction, Partition, Region};

/// Which follower a placeholder names.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Slot {
    /// `{k}`: the pair's first follower, or the module's own.
    K,
    /// `{l}`: the pair's second follower.
    L,
    /// `{o}`: any other follower (follower modules).
    O,
}

impl Slot {
    fn placeholder(self) -> &'static str {
        match self {
            Slot::K => "{k}",
            Slot::L => "{l}",
            Slot::O => "{o}",
        }
    }
}

/// What a template is written for: the placeholders it may use.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// A pair supervisor: `{k}` and `{l}`.
    Pair,
    /// A follower module: `{k}` and `{o}`.
    Module,
}

impl Kind {
    fn slots(self) -> [Slot; 2] {
        match self {
            Kind::Pair => [Slot::K, Slot::L],
            Kind::Module => [Slot::K, Slot::O],
        }
    }

    fn what(self) -> &'static str {
        match self {
            Kind::Pair => "a pair supervisor names its followers {k} and {l}",
            Kind::Module => "a follower module names its follower {k} and any other {o}",
        }
    }
}

/// One event of the vocabulary, with placeholders for the followers.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Term {
    /// `Cr+_x`, `Cr-_x`, `Ct+_x`, `Ct-_x`.
    Command(Slot, Direction),
    /// `C0_x`.
    Hover(Slot),
    /// `d_x(i,j)`.
    Detection(Slot, Region),
    /// `Ca_hoF` (front) or `Ca_hoN`.
    Alarm(Slot, Slot, bool),
    /// `Clr_ho`.
    Clear(Slot, Slot),
    /// `R_ho`.
    Release(Slot, Slot),
    /// `h` requests that `o` stop (`Stop_o`, `Stop_ho`).
    Stop(Slot, Slot),
}

impl Term {
    /// Whether the event is controllable in the closed loop.
    pub fn controllable(self) -> bool {
        matches!(
            self,
            Term::Command(..) | Term::Hover(_) | Term::Release(..) | Term::Stop(..)
        )
    }

    fn slots(self) -> Vec<Slot> {
        match self {
            Term::Command(s, _) | Term::Hover(s) | Term::Detection(s, _) => vec![s],
            Term::Alarm(h, o, _) | Term::Clear(h, o) | Term::Release(h, o) | Term::Stop(h, o) => {
                vec![h, o]
            }
        }
    }

    /// The concrete event of a team named by `names`, the slots mapped to 0-based followers.
    pub fn render(self, names: &Names, at: impl Fn(Slot) -> usize) -> String {
        match self {
            Term::Command(s, d) => names.command(at(s), d),
            Term::Hover(s) => names.hover(at(s)),
            Term::Detection(s, r) => names.detection(at(s), r),
            Term::Alarm(h, o, front) => names.alarm(at(h), at(o), front),
            Term::Clear(h, o) => names.clear(at(h), at(o)),
            Term::Release(h, o) => names.release(at(h), at(o)),
            Term::Stop(h, o) => names.stop(at(h), at(o)),
        }
    }

    /// The event in placeholder form (stops as the paper writes them for two followers).
    pub fn placeholder(self) -> String {
        match self {
            Term::Command(s, d) => format!("{}_{}", d.command(), s.placeholder()),
            Term::Hover(s) => format!("C0_{}", s.placeholder()),
            Term::Detection(s, r) => format!("d_{}({},{})", s.placeholder(), r.ring, r.sector),
            Term::Alarm(h, o, front) => format!(
                "Ca_{}{}{}",
                h.placeholder(),
                o.placeholder(),
                if front { 'F' } else { 'N' }
            ),
            Term::Clear(h, o) => format!("Clr_{}{}", h.placeholder(), o.placeholder()),
            Term::Release(h, o) => format!("R_{}{}", h.placeholder(), o.placeholder()),
            Term::Stop(_, o) => format!("Stop_{}", o.placeholder()),
        }
    }

    /// Every event of a template of `kind` over the partition `p`.
    pub fn all(kind: Kind, p: &Partition) -> Vec<Term> {
        let [a, b] = kind.slots();
        let own = |s: Slot| {
            let mut v: Vec<Term> = Direction::ALL
                .iter()
                .map(|&d| Term::Command(s, d))
                .collect();
            v.push(Term::Hover(s));
            v.extend(p.regions().map(|r| Term::Detection(s, r)));
            v
        };
        let mut v = own(a);
        if kind == Kind::Pair {
            v.extend(own(b));
        }
        for (h, o) in [(a, b), (b, a)] {
            v.extend([
                Term::Alarm(h, o, true),
                Term::Alarm(h, o, false),
                Term::Clear(h, o),
                Term::Release(h, o),
                Term::Stop(h, o),
            ]);
        }
        v
    }
}

/// A problem with a template: what is wrong and, when one event is at fault, its name as the
/// file writes it (so that the file's line can be found).
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{message}")]
pub struct TemplateError {
    /// The event at fault, as written in the file.
    pub event: Option<String>,
    /// Other names on the line at fault, when the event alone does not find it (the state and
    /// the second successor of a nondeterministic transition).
    pub near: Vec<String>,
    /// What is wrong (one line).
    pub message: String,
}

impl TemplateError {
    fn at(event: &str, message: String) -> Self {
        Self {
            event: Some(event.to_string()),
            near: Vec::new(),
            message,
        }
    }
}

/// Reads the placeholders at the start of `s`: the slots and the rest.
fn slots<'s>(name: &str, s: &'s str, kind: Kind) -> Result<(Vec<Slot>, &'s str), TemplateError> {
    let mut out = Vec::new();
    let mut rest = s;
    while let Some(after) = rest.strip_prefix('{') {
        let Some(end) = after.find('}') else {
            return Err(TemplateError::at(
                name,
                format!("event '{name}': a placeholder is not closed with '}}'"),
            ));
        };
        let word = &after[..end];
        let slot = match word {
            "k" => Slot::K,
            "l" if kind == Kind::Pair => Slot::L,
            "o" if kind == Kind::Module => Slot::O,
            _ => {
                return Err(TemplateError::at(
                    name,
                    format!(
                        "event '{name}': the placeholder {{{word}}} does not resolve ({})",
                        kind.what()
                    ),
                ));
            }
        };
        out.push(slot);
        rest = &after[end + 1..];
    }
    if out.is_empty() && rest.starts_with(|c: char| c.is_ascii_digit()) {
        return Err(TemplateError::at(
            name,
            format!(
                "event '{name}' names a follower by number: the file is written once, with \
                 placeholders ({})",
                kind.what()
            ),
        ));
    }
    Ok((out, rest))
}

/// The vocabulary's event `name` denotes, in a template of `kind` over `p`.
pub fn parse_term(name: &str, kind: Kind, p: &Partition) -> Result<Term, TemplateError> {
    let unknown = || {
        TemplateError::at(
            name,
            format!(
                "unknown event '{name}': the closed loop's events are Cr+_{{k}}, Cr-_{{k}}, \
                 Ct+_{{k}}, Ct-_{{k}}, C0_{{k}}, d_{{k}}(i,j), Ca_{{k}}{{l}}F, Ca_{{k}}{{l}}N, \
                 Clr_{{k}}{{l}}, R_{{k}}{{l}}, Stop_{{l}} (DESIGN.md section 4)"
            ),
        )
    };
    let one = |rest: &str| -> Result<(Slot, String), TemplateError> {
        let (s, tail) = slots(name, rest, kind)?;
        match s[..] {
            [x] => Ok((x, tail.to_string())),
            _ => Err(unknown()),
        }
    };
    let two = |rest: &str| -> Result<(Slot, Slot, String), TemplateError> {
        let (s, tail) = slots(name, rest, kind)?;
        match s[..] {
            [x, y] if x != y => Ok((x, y, tail.to_string())),
            [x, y] if x == y => Err(TemplateError::at(
                name,
                format!("event '{name}' names the same follower twice"),
            )),
            _ => Err(unknown()),
        }
    };
    let term = if let Some(rest) = name.strip_prefix("Stop_") {
        let (s, tail) = slots(name, rest, kind)?;
        if !tail.is_empty() {
            return Err(unknown());
        }
        match s[..] {
            [o] => {
                let [a, b] = kind.slots();
                Term::Stop(if o == a { b } else { a }, o)
            }
            [h, o] if h != o => Term::Stop(h, o),
            _ => return Err(unknown()),
        }
    } else if let Some(rest) = name.strip_prefix("C0_") {
        match one(rest)? {
            (s, t) if t.is_empty() => Term::Hover(s),
            _ => return Err(unknown()),
        }
    } else if let Some(rest) = name.strip_prefix("Ca_") {
        match two(rest)? {
            (h, o, t) if t == "F" || t == "N" => Term::Alarm(h, o, t == "F"),
            _ => return Err(unknown()),
        }
    } else if let Some(rest) = name.strip_prefix("Clr_") {
        match two(rest)? {
            (h, o, t) if t.is_empty() => Term::Clear(h, o),
            _ => return Err(unknown()),
        }
    } else if let Some(rest) = name.strip_prefix("R_") {
        match two(rest)? {
            (h, o, t) if t.is_empty() => Term::Release(h, o),
            _ => return Err(unknown()),
        }
    } else if let Some(rest) = name.strip_prefix("d_") {
        let (s, tail) = one(rest)?;
        let region = tail
            .strip_prefix('(')
            .and_then(|t| t.strip_suffix(')'))
            .and_then(|t| t.split_once(','))
            .and_then(|(i, j)| Some(Region::new(i.trim().parse().ok()?, j.trim().parse().ok()?)))
            .ok_or_else(unknown)?;
        if !p.contains(region) {
            return Err(TemplateError::at(
                name,
                format!(
                    "event '{name}': region {region} is not in the partition (n_r = {}, \
                     n_theta = {})",
                    p.n_r(),
                    p.n_theta()
                ),
            ));
        }
        Term::Detection(s, region)
    } else if let Some(d) = Direction::ALL
        .into_iter()
        .find(|d| name.starts_with(&format!("{}_", d.command())))
    {
        match one(&name[d.command().len() + 1..])? {
            (s, t) if t.is_empty() => Term::Command(s, d),
            _ => return Err(unknown()),
        }
    } else {
        return Err(unknown());
    };
    if kind == Kind::Module && !term.slots().contains(&Slot::K) {
        return Err(TemplateError::at(
            name,
            format!(
                "event '{name}' is not an event of follower {{k}}: a follower module sees its \
                 own events and those of its pairs"
            ),
        ));
    }
    Ok(term)
}

/// An automaton in placeholder form, read and checked ([`Template::new`]), ready to be
/// instantiated for any team.
#[derive(Clone, Debug)]
pub struct Template {
    kind: Kind,
    automaton: Automaton,
    /// The vocabulary's event of each of the automaton's events, by event index.
    terms: Vec<Term>,
}

impl Template {
    /// Reads `automaton` as a template of `kind` over the partition `p`, with the checks of the
    /// module documentation.
    pub fn new(kind: Kind, automaton: Automaton, p: &Partition) -> Result<Self, TemplateError> {
        let alphabet = automaton.alphabet();
        let mut terms = Vec::with_capacity(alphabet.len());
        let mut seen = rustc_hash::FxHashMap::<Term, &str>::default();
        for e in alphabet.ids() {
            let name = alphabet.name(e);
            let term = parse_term(name, kind, p)?;
            if let Some(first) = seen.insert(term, name) {
                return Err(TemplateError::at(
                    name,
                    format!("events '{first}' and '{name}' are the same event"),
                ));
            }
            terms.push(term);
        }
        match automaton.initial().len() {
            1 => {}
            n => {
                return Err(TemplateError {
                    event: None,
                    near: Vec::new(),
                    message: format!(
                        "automaton '{}' is not deterministic: it has {n} initial states",
                        automaton.name()
                    ),
                });
            }
        }
        for q in automaton.states() {
            for w in automaton.edges(q).windows(2) {
                if w[0].event == w[1].event {
                    let event = alphabet.name(w[0].event);
                    let mut e = TemplateError::at(
                        event,
                        format!(
                            "automaton '{}' is not deterministic: state '{}' has two successors \
                             under '{event}' ('{}' and '{}')",
                            automaton.name(),
                            automaton.state_label(q),
                            automaton.state_label(w[0].target),
                            automaton.state_label(w[1].target)
                        ),
                    );
                    e.near = vec![automaton.state_label(q), automaton.state_label(w[1].target)];
                    return Err(e);
                }
            }
        }
        Ok(Self {
            kind,
            automaton,
            terms,
        })
    }

    /// The automaton as read.
    pub fn automaton(&self) -> &Automaton {
        &self.automaton
    }

    /// What the template is written for.
    pub fn kind(&self) -> Kind {
        self.kind
    }

    /// The pair supervisor of the pair `k < l` of a team named by `names`, called `name`.
    pub fn pair(&self, names: &Names, k: usize, l: usize, name: String) -> Automaton {
        debug_assert_eq!(self.kind, Kind::Pair);
        self.instantiate(names, name, &[(Slot::K, k), (Slot::L, l)], &[])
    }

    /// The module of follower `k` of a team named by `names`, called `name`: every event with
    /// `{o}` once for each other follower.
    pub fn module(&self, names: &Names, k: usize, name: String) -> Automaton {
        debug_assert_eq!(self.kind, Kind::Module);
        let others: Vec<usize> = (0..names.followers()).filter(|&o| o != k).collect();
        self.instantiate(names, name, &[(Slot::K, k)], &others)
    }

    /// The automaton with each event rendered for the followers `fixed`, and the events with
    /// `{o}` once for every follower of `others`.
    fn instantiate(
        &self,
        names: &Names,
        name: String,
        fixed: &[(Slot, usize)],
        others: &[usize],
    ) -> Automaton {
        let a = &self.automaton;
        let at = |o: Option<usize>| {
            move |s: Slot| match s {
                Slot::O => o.expect("an event with {o} is rendered per other follower"),
                s => fixed.iter().find(|(f, _)| *f == s).expect("slot bound").1,
            }
        };
        let mut alphabet = Alphabet::new();
        // Per template event: its concrete events.
        let mut ids: Vec<Vec<EventId>> = Vec::with_capacity(self.terms.len());
        for &term in &self.terms {
            let variants: Vec<Option<usize>> = if term.slots().contains(&Slot::O) {
                others.iter().map(|&o| Some(o)).collect()
            } else {
                vec![None]
            };
            ids.push(
                variants
                    .into_iter()
                    .map(|o| {
                        let name = term.render(names, at(o));
                        alphabet.insert(if term.controllable() {
                            Event::controllable(name)
                        } else {
                            Event::uncontrollable(name)
                        })
                    })
                    .collect(),
            );
        }
        let mut b = AutomatonBuilder::new(name, alphabet);
        b.add_states(a.num_states());
        // State names may name the followers too (`{k}.turn`, as the paper's `K_C` does).
        let state_name = |n: &str| {
            fixed.iter().fold(n.to_string(), |n, (slot, f)| {
                n.replace(slot.placeholder(), &(f + 1).to_string())
            })
        };
        for q in a.states() {
            b.set_state_name(q, a.state_name(q).map(state_name));
            b.set_marked(q, a.is_marked(q));
            for edge in a.edges(q) {
                for &e in &ids[edge.event.index()] {
                    b.add_transition(q, e, edge.target);
                }
            }
        }
        for &q in a.initial() {
            b.add_initial(q);
        }
        b.build()
    }

    /// The state a follower module starts in: its initial state, or, for a follower starting
    /// in ring 1, its state named `in` when it has one.
    pub fn start(&self, in_ring1: bool) -> StateId {
        let initial = self.automaton.initial()[0];
        if !in_ring1 {
            return initial;
        }
        self.automaton
            .states()
            .find(|&q| self.automaton.state_name(q) == Some("in"))
            .unwrap_or(initial)
    }
}

/// A design from files (scenario table `[design.NAME]`): its name, its pair supervisor and,
/// optionally, its follower module; flown as the paper's design is, with these automata in
/// place of `K_C` and `K_Fk` ([`super::paper::Paper::from_files`]).
#[derive(Clone, Debug)]
pub struct FileDesign {
    /// The design's name in the scenario file.
    pub name: String,
    /// The pair supervisor, instantiated for every pair.
    pub pair: Template,
    /// The follower module, instantiated for every follower (the paper's `K_Fk` when `None`).
    pub module: Option<Template>,
}

impl FileDesign {
    /// The design `name` from its templates, which must be of the right kinds.
    pub fn new(
        name: impl Into<String>,
        pair: Template,
        module: Option<Template>,
    ) -> Result<Self, TemplateError> {
        let wrong = |what: &str| TemplateError {
            event: None,
            near: Vec::new(),
            message: format!("{what} template given where another kind was expected"),
        };
        if pair.kind != Kind::Pair {
            return Err(wrong("a follower-module"));
        }
        if module.as_ref().is_some_and(|m| m.kind != Kind::Module) {
            return Err(wrong("a pair-supervisor"));
        }
        Ok(Self {
            name: name.into(),
            pair,
            module,
        })
    }
}

/// `a`, an automaton of the built-in designs over the events of a two-follower team, written
/// in placeholder form as a template of `kind` (follower 1 is `{k}`; follower 2 is `{l}`, or
/// `{o}` in a module; so are the followers' numbers that begin state names, `1.turn` ->
/// `{k}.turn`): what `verify --export` writes, and what [`Template::new`] reads back.
/// `None` when an event of `a` is not one of a template of `kind`.
pub fn placeholder_form(a: &Automaton, kind: Kind, p: &Partition) -> Option<Automaton> {
    let names = Names::new(2);
    let [_, second] = kind.slots();
    let at = |s: Slot| usize::from(s == second);
    let by_name: rustc_hash::FxHashMap<String, Term> = Term::all(kind, p)
        .into_iter()
        .map(|t| (t.render(&names, at), t))
        .collect();
    let mut alphabet = Alphabet::new();
    for e in a.alphabet().events() {
        let term = by_name.get(&e.name)?;
        alphabet.insert(Event {
            name: term.placeholder(),
            controllable: term.controllable(),
            observable: true,
        });
    }
    let mut b = AutomatonBuilder::new(a.name(), alphabet);
    b.add_states(a.num_states());
    let state_name = |n: &str| match n.split_once('.') {
        Some(("1", rest)) => format!("{{k}}.{rest}"),
        Some(("2", rest)) => format!("{}.{rest}", second.placeholder()),
        _ => n.to_string(),
    };
    for q in a.states() {
        b.set_state_name(q, a.state_name(q).map(state_name));
        b.set_marked(q, a.is_marked(q));
        for edge in a.edges(q) {
            b.add_transition(q, EventId::new(edge.event.index()), edge.target);
        }
    }
    for &q in a.initial() {
        b.add_initial(q);
    }
    Some(b.build())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::models::{paper_collision_avoidance, reach_keep};

    fn p() -> Partition {
        Partition::new(50.0, 4, 6).unwrap()
    }

    fn message(name: &str, kind: Kind) -> String {
        parse_term(name, kind, &p()).unwrap_err().message
    }

    #[test]
    fn every_event_reads_back_from_its_placeholder_form() {
        for kind in [Kind::Pair, Kind::Module] {
            let terms = Term::all(kind, &p());
            for t in &terms {
                let name = t.placeholder();
                assert_eq!(parse_term(&name, kind, &p()).as_ref(), Ok(t), "{name}");
            }
            let distinct: rustc_hash::FxHashSet<_> = terms.iter().collect();
            assert_eq!(distinct.len(), terms.len());
        }
        // The stop request with both followers written is the same event.
        assert_eq!(
            parse_term("Stop_{k}{l}", Kind::Pair, &p()),
            Ok(Term::Stop(Slot::K, Slot::L))
        );
        assert_eq!(
            parse_term("Stop_{k}", Kind::Module, &p()),
            Ok(Term::Stop(Slot::O, Slot::K))
        );
    }

    #[test]
    fn bad_events_are_named() {
        assert!(message("Foo_{k}", Kind::Pair).starts_with("unknown event 'Foo_{k}'"));
        assert!(message("C0_1", Kind::Pair).contains("names a follower by number"));
        assert!(message("C0_{m}", Kind::Pair).contains("placeholder {m} does not resolve"));
        assert!(message("C0_{o}", Kind::Pair).contains("placeholder {o} does not resolve"));
        assert!(message("C0_{l}", Kind::Module).contains("placeholder {l} does not resolve"));
        assert!(message("C0_{o}", Kind::Module).contains("not an event of follower {k}"));
        assert!(message("d_{k}(9,2)", Kind::Pair).contains("not in the partition"));
        assert!(message("Ca_{k}{k}F", Kind::Pair).contains("same follower twice"));
        assert!(message("Ca_{k}{l}X", Kind::Pair).starts_with("unknown event"));
        assert!(message("C0_{k", Kind::Pair).contains("not closed"));
    }

    #[test]
    fn the_paper_automata_round_trip_through_their_placeholder_form() {
        let p = p();
        let names = Names::new(2);
        let kc = paper_collision_avoidance(&names, 0, 1, &p);
        let t = Template::new(
            Kind::Pair,
            placeholder_form(&kc, Kind::Pair, &p).unwrap(),
            &p,
        )
        .unwrap();
        let back = t.pair(&names, 0, 1, kc.name().to_string());
        assert_eq!(back.num_states(), kc.num_states());
        for q in kc.states() {
            assert_eq!(back.state_name(q), kc.state_name(q));
        }
        assert_eq!(t.automaton().state_name(StateId::new(3)), Some("{k}.turn"));
        assert!(des::bisim::bisimilar(&back, &kc).holds());
        assert_eq!(back.alphabet().events().len(), kc.alphabet().len());
        for e in kc.alphabet().events() {
            let id = back.alphabet().get(&e.name).expect(&e.name);
            assert_eq!(
                back.alphabet().is_controllable(id),
                e.controllable,
                "{}",
                e.name
            );
        }
        // A module written for two followers is the module of three.
        let kf = reach_keep(&names, 0, &p, false);
        let t = Template::new(
            Kind::Module,
            placeholder_form(&kf, Kind::Module, &p).unwrap(),
            &p,
        )
        .unwrap();
        let three = Names::new(3);
        for k in 0..3 {
            let built = t.module(&three, k, format!("K_F{}", k + 1));
            let paper = reach_keep(&three, k, &p, false);
            assert!(
                des::bisim::bisimilar(&built, &paper).holds(),
                "K_F{}",
                k + 1
            );
            assert_eq!(built.alphabet().len(), paper.alphabet().len());
        }
        assert_eq!(t.start(true), StateId::new(2), "the state named 'in'");
        // The pair supervisor of the pair (2, 3) of three followers.
        let t = Template::new(
            Kind::Pair,
            placeholder_form(&kc, Kind::Pair, &p).unwrap(),
            &p,
        )
        .unwrap();
        let built = t.pair(&three, 1, 2, "K_C23".into());
        let paper = paper_collision_avoidance(&three, 1, 2, &p);
        assert!(des::bisim::bisimilar(&built, &paper).holds());
        for q in paper.states() {
            assert_eq!(built.state_name(q), paper.state_name(q));
        }
    }

    #[test]
    fn a_nondeterministic_template_is_rejected_naming_its_event() {
        let a = des::automaton::from_lists(
            "K",
            &[("q0", "C0_{k}", "q1"), ("q0", "C0_{k}", "q2")],
            &["q0"],
            &[],
            &[],
        );
        let e = Template::new(Kind::Pair, a, &p()).unwrap_err();
        assert_eq!(e.event.as_deref(), Some("C0_{k}"));
        assert!(e.message.contains("not deterministic"), "{}", e.message);
    }
}
