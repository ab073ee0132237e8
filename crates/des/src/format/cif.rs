//! CIF (Eclipse ESCET) for plain automata: modules written as CIF specifications, and that same
//! subset read back (issue 13; described in `docs/des.md`).
//!
//! ```text
//! controllable s1;
//! uncontrollable f1;
//!
//! plant automaton M1:
//!   alphabet s1, f1;
//!   location I:
//!     initial;
//!     marked;
//!     edge s1 goto W;
//!   location W:
//!     edge f1 goto I;
//! end
//! ```
//!
//! The subset: top-level `controllable`, `uncontrollable` and `event` declarations (a plain
//! `event` is read as uncontrollable); automata `plant automaton`, `requirement automaton`,
//! `supervisor automaton` and kindless `automaton` (kinds plant, spec, supervisor, property);
//! an optional `alphabet` (otherwise the alphabet is the events of the edges); `location NAME:`
//! with `initial;`, `marked;` and `edge E1, E2 goto TARGET;` (an edge without `goto` is a
//! self-loop). Names are CIF identifiers; a name that is a CIF keyword is escaped with `$`.
//! `//` and `/* */` comments are skipped. Anything else (variables, guards, updates, groups,
//! imports, invariants, ...) is refused with its line.
//!
//! CIF has no unobservable events, no module name (the caller gives it, normally the file stem)
//! and no automaton without a location: writing those is refused, as is an event name that is
//! not an identifier. An automaton name that is not an identifier is written with `_` for each
//! other character; states get the writers' shared unique names.

use std::collections::HashMap;
use std::fmt::Write as _;

use crate::alphabet::{Alphabet, Event};
use crate::automaton::AutomatonBuilder;
use crate::error::{DesError, Result};
use crate::format::names::unique_state_names;
use crate::id::StateId;
use crate::module::{Component, Kind, Module};

/// CIF's keywords (escaped with `$` when used as names).
const KEYWORDS: &[&str] = &[
    "abs",
    "acos",
    "acosh",
    "alg",
    "alphabet",
    "and",
    "any",
    "asin",
    "asinh",
    "atan",
    "atanh",
    "automaton",
    "bernoulli",
    "beta",
    "binomial",
    "bool",
    "case",
    "cbrt",
    "ceil",
    "code",
    "constant",
    "const",
    "cont",
    "controllable",
    "cos",
    "cosh",
    "def",
    "del",
    "der",
    "disc",
    "dist",
    "div",
    "do",
    "edge",
    "elif",
    "else",
    "empty",
    "end",
    "enum",
    "equation",
    "erlang",
    "event",
    "exp",
    "exponential",
    "export",
    "false",
    "fill",
    "final",
    "floor",
    "format",
    "func",
    "gamma",
    "geometric",
    "goto",
    "group",
    "if",
    "import",
    "in",
    "initial",
    "input",
    "int",
    "invariant",
    "ln",
    "location",
    "log",
    "lognormal",
    "marked",
    "max",
    "min",
    "mod",
    "monitor",
    "needs",
    "normal",
    "not",
    "now",
    "or",
    "plant",
    "poisson",
    "pop",
    "pow",
    "print",
    "printfile",
    "random",
    "real",
    "requirement",
    "return",
    "round",
    "scale",
    "self",
    "sign",
    "sin",
    "sinh",
    "size",
    "sqrt",
    "string",
    "sub",
    "supervisor",
    "svgcopy",
    "svgfile",
    "svgin",
    "svgmove",
    "svgout",
    "switch",
    "tan",
    "tanh",
    "tau",
    "text",
    "time",
    "to",
    "triangle",
    "true",
    "tuple",
    "type",
    "uncontrollable",
    "uniform",
    "urgent",
    "value",
    "void",
    "weibull",
    "when",
    "where",
    "while",
    "with",
];

fn is_identifier(s: &str) -> bool {
    let mut chars = s.chars();
    chars
        .next()
        .is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
}

fn escaped(name: &str) -> String {
    if KEYWORDS.contains(&name) {
        format!("${name}")
    } else {
        name.to_string()
    }
}

fn cif_kind(k: Kind) -> &'static str {
    match k {
        Kind::Plant => "plant automaton",
        Kind::Spec => "requirement automaton",
        Kind::Supervisor => "supervisor automaton",
        Kind::Property => "automaton",
    }
}

/// Writes a module as a CIF specification.
pub fn write(m: &Module) -> Result<String> {
    let refuse = |why: String| DesError::Invalid(format!("cannot write CIF: {why}"));
    let events = m.events();
    for e in &events {
        if !is_identifier(&e.name) {
            return Err(refuse(format!(
                "event '{}' is not a CIF identifier",
                e.name
            )));
        }
        if !e.observable {
            return Err(refuse(format!(
                "event '{}' is unobservable and CIF has no unobservable events",
                e.name
            )));
        }
    }
    let mut out = format!("// Module '{}', written by des.\n", m.name());
    for (keyword, controllable) in [("controllable", true), ("uncontrollable", false)] {
        let names: Vec<String> = events
            .iter()
            .filter(|e| e.controllable == controllable)
            .map(|e| escaped(&e.name))
            .collect();
        if !names.is_empty() {
            let _ = writeln!(out, "{keyword} {};", names.join(", "));
        }
    }
    let mut taken = std::collections::HashSet::new();
    for c in m.components() {
        let mut name = identifier_for(c.name());
        while !taken.insert(name.clone()) {
            name.push('_');
        }
        write_automaton(&mut out, c, &name).map_err(refuse)?;
    }
    Ok(out)
}

/// An automaton name as a CIF identifier: other characters become `_`, and a leading digit gets
/// a `_` before it (`supcon(M1||M2,B)` is written `supcon_M1__M2_B_`).
fn identifier_for(name: &str) -> String {
    let mut out: String = name
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect();
    if !out.starts_with(|c: char| c.is_ascii_alphabetic() || c == '_') {
        out.insert(0, '_');
    }
    out
}

fn write_automaton(out: &mut String, c: &Component, name: &str) -> std::result::Result<(), String> {
    let a = &c.automaton;
    if a.num_states() == 0 {
        return Err(format!(
            "automaton '{}' has no state and a CIF automaton needs a location",
            a.name()
        ));
    }
    let ab = a.alphabet();
    let names = unique_state_names(a, "s", is_identifier);
    let alphabet: Vec<String> = ab.names().map(escaped).collect();
    let _ = write!(out, "\n{} {}:\n  alphabet", cif_kind(c.kind), escaped(name));
    if !alphabet.is_empty() {
        let _ = write!(out, " {}", alphabet.join(", "));
    }
    out.push_str(";\n");
    for q in a.states() {
        let _ = writeln!(out, "  location {}:", escaped(&names[q.index()]));
        if a.is_initial(q) {
            out.push_str("    initial;\n");
        }
        if a.is_marked(q) {
            out.push_str("    marked;\n");
        }
        let mut by_target: Vec<(StateId, Vec<String>)> = Vec::new();
        for x in a.edges(q) {
            match by_target.iter_mut().find(|(t, _)| *t == x.target) {
                Some((_, events)) => events.push(escaped(ab.name(x.event))),
                None => by_target.push((x.target, vec![escaped(ab.name(x.event))])),
            }
        }
        for (t, events) in by_target {
            let _ = writeln!(
                out,
                "    edge {} goto {};",
                events.join(", "),
                escaped(&names[t.index()])
            );
        }
    }
    out.push_str("end\n");
    Ok(())
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Tok<'a> {
    /// An identifier as written (an escaped one without its `$`), and whether it was escaped.
    Ident(&'a str, bool),
    Punct(char),
}

struct Lexer<'a> {
    tokens: Vec<(usize, Tok<'a>)>,
    at: usize,
    last_line: usize,
}

fn err(line: usize, message: impl Into<String>) -> DesError {
    DesError::Format {
        line: Some(line),
        message: message.into(),
    }
}

fn lex(text: &str) -> Result<Lexer<'_>> {
    let bytes = text.as_bytes();
    let (mut i, mut line) = (0, 1);
    let mut tokens = Vec::new();
    while i < bytes.len() {
        let c = bytes[i];
        if c == b'\n' {
            line += 1;
            i += 1;
        } else if c.is_ascii_whitespace() {
            i += 1;
        } else if text[i..].starts_with("//") {
            i += text[i..].find('\n').unwrap_or(text.len() - i);
        } else if text[i..].starts_with("/*") {
            let Some(end) = text[i + 2..].find("*/") else {
                return Err(err(line, "unterminated /* comment"));
            };
            line += text[i..i + 2 + end].matches('\n').count();
            i += end + 4;
        } else if matches!(c, b':' | b';' | b',') {
            tokens.push((line, Tok::Punct(c as char)));
            i += 1;
        } else if c == b'$' || c.is_ascii_alphabetic() || c == b'_' {
            let start = i + usize::from(c == b'$');
            let mut j = start;
            while j < bytes.len() && (bytes[j].is_ascii_alphanumeric() || bytes[j] == b'_') {
                j += 1;
            }
            if j == start {
                return Err(err(line, "'$' must be followed by an identifier"));
            }
            tokens.push((line, Tok::Ident(&text[start..j], c == b'$')));
            i = j;
        } else {
            let ch = text[i..].chars().next().unwrap_or('?');
            return Err(err(
                line,
                format!("'{ch}' is outside the CIF subset des reads (plain automata)"),
            ));
        }
    }
    Ok(Lexer {
        tokens,
        at: 0,
        last_line: line,
    })
}

impl<'a> Lexer<'a> {
    fn peek(&self) -> Option<Tok<'a>> {
        self.tokens.get(self.at).map(|t| t.1)
    }

    fn line(&self) -> usize {
        self.tokens.get(self.at).map_or(self.last_line, |t| t.0)
    }

    fn next(&mut self, expected: &str) -> Result<Tok<'a>> {
        let t = self.peek().ok_or_else(|| {
            err(
                self.line(),
                format!("the file ends where {expected} belongs"),
            )
        })?;
        self.at += 1;
        Ok(t)
    }

    /// Consumes the keyword `k` (unescaped) if it comes next.
    fn keyword(&mut self, k: &str) -> bool {
        let hit = self.peek() == Some(Tok::Ident(k, false));
        self.at += usize::from(hit);
        hit
    }

    fn punct(&mut self, p: char) -> Result<()> {
        let line = self.line();
        match self.next(&format!("'{p}'"))? {
            Tok::Punct(q) if q == p => Ok(()),
            other => Err(err(line, format!("expected '{p}', found {}", show(other)))),
        }
    }

    /// A name: an identifier that is not a keyword, or an escaped one.
    fn name(&mut self, what: &str) -> Result<&'a str> {
        let line = self.line();
        match self.next(what)? {
            Tok::Ident(n, escaped) if escaped || !KEYWORDS.contains(&n) => Ok(n),
            other => Err(err(line, format!("expected {what}, found {}", show(other)))),
        }
    }

    /// `name (, name)*`, up to (not including) the `;` or keyword after it.
    fn names(&mut self, what: &str) -> Result<Vec<(usize, &'a str)>> {
        let mut out = vec![(self.line(), self.name(what)?)];
        while self.peek() == Some(Tok::Punct(',')) {
            self.at += 1;
            out.push((self.line(), self.name(what)?));
        }
        Ok(out)
    }
}

fn show(t: Tok<'_>) -> String {
    match t {
        Tok::Ident(n, true) => format!("'${n}'"),
        Tok::Ident(n, false) => format!("'{n}'"),
        Tok::Punct(p) => format!("'{p}'"),
    }
}

/// Parses the CIF subset above into a module called `name`.
pub fn parse(text: &str, name: &str) -> Result<Module> {
    let mut lx = lex(text)?;
    let mut events: HashMap<&str, Event> = HashMap::new();
    let mut components = Vec::new();
    while lx.peek().is_some() {
        let line = lx.line();
        let controllable = if lx.keyword("controllable") {
            Some(true)
        } else if lx.keyword("uncontrollable") || lx.keyword("event") {
            Some(false)
        } else {
            None
        };
        if let Some(controllable) = controllable {
            for (l, n) in lx.names("an event name")? {
                let e = Event {
                    name: n.to_string(),
                    controllable,
                    observable: true,
                };
                if events.insert(n, e).is_some() {
                    return Err(err(l, format!("event '{n}' is declared twice")));
                }
            }
            lx.punct(';')?;
            continue;
        }
        let kind = if lx.keyword("plant") {
            Kind::Plant
        } else if lx.keyword("requirement") {
            Kind::Spec
        } else if lx.keyword("supervisor") {
            Kind::Supervisor
        } else {
            Kind::Property
        };
        if !lx.keyword("automaton") {
            let found = lx.next("a declaration")?;
            return Err(err(
                line,
                format!(
                    "{} is outside the CIF subset des reads (event declarations and plain automata)",
                    show(found)
                ),
            ));
        }
        components.push(automaton(&mut lx, kind, &events)?);
    }
    Module::new(name, components).map_err(|e| err(lx.last_line, e.to_string()))
}

struct Edges<'a> {
    source: StateId,
    events: Vec<(usize, &'a str)>,
    target: Option<(usize, &'a str)>,
}

fn automaton<'a>(
    lx: &mut Lexer<'a>,
    kind: Kind,
    events: &HashMap<&str, Event>,
) -> Result<Component> {
    let name = lx.name("an automaton name")?;
    lx.punct(':')?;
    let declared = |(l, n): (usize, &str)| {
        events
            .get(n)
            .cloned()
            .ok_or_else(|| err(l, format!("event '{n}' is not declared")))
    };
    let explicit = if lx.keyword("alphabet") {
        let list = if lx.peek() == Some(Tok::Punct(';')) {
            Vec::new()
        } else {
            lx.names("an event name")?
        };
        lx.punct(';')?;
        Some(list.into_iter().map(declared).collect::<Result<Vec<_>>>()?)
    } else {
        None
    };
    let mut b = AutomatonBuilder::new(
        name,
        Alphabet::from_events(explicit.clone().unwrap_or_default()),
    );
    let mut index: HashMap<&str, StateId> = HashMap::new();
    let mut edges = Vec::new();
    while lx.keyword("location") {
        let line = lx.line();
        let loc = lx.name("a location name")?;
        if index.contains_key(loc) {
            return Err(err(
                line,
                format!("location '{loc}' is declared twice in '{name}'"),
            ));
        }
        let q = b.add_state(Some(loc.to_string()));
        index.insert(loc, q);
        if lx.peek() == Some(Tok::Punct(';')) {
            lx.at += 1;
            continue;
        }
        lx.punct(':')?;
        location_body(lx, &mut b, q, &mut edges)?;
    }
    let line = lx.line();
    if !lx.keyword("end") {
        let found = lx.next("'end'")?;
        return Err(err(
            line,
            format!(
                "{} is outside the CIF subset des reads (in automaton '{name}': alphabet, location, initial, marked, edge, end)",
                show(found)
            ),
        ));
    }
    if index.is_empty() {
        return Err(err(line, format!("automaton '{name}' has no location")));
    }
    for e in edges {
        let t = match e.target {
            None => e.source,
            Some((l, t)) => *index
                .get(t)
                .ok_or_else(|| err(l, format!("location '{t}' is not a location of '{name}'")))?,
        };
        for (l, n) in e.events {
            let id = match b.alphabet().get(n) {
                Some(id) => id,
                None if explicit.is_some() => {
                    return Err(err(
                        l,
                        format!("event '{n}' is on an edge of '{name}' but not in its alphabet"),
                    ));
                }
                None => {
                    let ev = declared((l, n))?;
                    b.alphabet_mut().insert(ev)
                }
            };
            b.add_transition(e.source, id, t);
        }
    }
    Ok(Component {
        kind,
        automaton: b.build(),
    })
}

fn location_body<'a>(
    lx: &mut Lexer<'a>,
    b: &mut AutomatonBuilder,
    q: StateId,
    edges: &mut Vec<Edges<'a>>,
) -> Result<()> {
    loop {
        if lx.keyword("initial") {
            b.add_initial(q);
        } else if lx.keyword("marked") {
            b.set_marked(q, true);
        } else if lx.keyword("edge") {
            let events = lx.names("an event name")?;
            let target = if lx.keyword("goto") {
                Some((lx.line(), lx.name("a location name")?))
            } else {
                None
            };
            edges.push(Edges {
                source: q,
                events,
                target,
            });
        } else {
            return Ok(());
        }
        lx.punct(';')?;
    }
}
